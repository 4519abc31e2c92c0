#!/bin/sh
# Runs one libFuzzer target and prints what it did (docs/fuzzing.md):
#   tests/fuzz/run.sh NAME BINARY SECONDS MAX_LEN CORPUS [SEED_DIR...]
# The whole log goes to CORPUS/../NAME.log; printed are the executions and
# their rate, the coverage (libFuzzer's cov: edges, ft: features), the
# corpus, and the target's own lines (states, latches, statuses, kinds
# reached; the largest value / cap). A crash, a failed check or a timeout:
# the log's tail, the input is kept as build/fuzz/crash-NAME-*, exit 1.
set -u
name=$1 bin=$2 secs=$3 maxlen=$4 corpus=$5
shift 5
dir=$(dirname "$corpus")
log=$dir/$name.log
mkdir -p "$corpus"
"$bin" -max_total_time="$secs" -max_len="$maxlen" -timeout=60 -rss_limit_mb=2048 -entropic=0 \
    -detect_leaks=0 -print_final_stats=1 -artifact_prefix="$dir/crash-$name-" "$corpus" "$@" >"$log" 2>&1
rc=$?
if [ $rc -ne 0 ]; then
    tail -n 40 "$log" >&2
    echo "$name: FAILED (exit $rc); log $log, input $dir/crash-$name-*" >&2
    exit 1
fi
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
cov=$(grep -E '^#[0-9]+' "$log" | tail -n 1 | sed -n 's/.*\(cov: [0-9]* ft: [0-9]* corp: [^ ]*\).*/\1/p')
echo "$name: $execs executions in $secs s ($rate exec/s), $cov"
grep -E "^fuzz_[a-z_]*: " "$log"
