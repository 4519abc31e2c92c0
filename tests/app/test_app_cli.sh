#!/usr/bin/env bash
# The controller process's error paths, which need no SocketCAN: usage and
# configuration errors named by file, line and key (exit 2), and an
# interface that cannot be opened (exit 1; docs/tools.md, "Exit statuses"). Usage: test_app_cli.sh BIN
set -u
bin=${1:?usage: test_app_cli.sh path/to/seamctl-controller}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# expect CODE PATTERN ARGS...: exit status CODE and one stderr line matching PATTERN
expect() {
    local code=$1 pattern=$2
    shift 2
    "$bin" "$@" >"$tmp/out" 2>"$tmp/err"
    local got=$?
    if [ "$got" -ne "$code" ] || ! grep -Eq -- "$pattern" "$tmp/err" "$tmp/out"; then
        echo "FAIL: $bin $* -> exit $got (want $code), output:" >&2
        cat "$tmp/out" "$tmp/err" >&2
        fail=1
    else
        echo "ok: exit $code: $(head -n1 "$tmp/err" "$tmp/out" | grep -v '^==>' | grep -v '^$' | head -n1)"
    fi
}

expect 0 'usage: seamctl-controller --can IFACE --config FILE' --help
expect 2 'required' --can vcan0
expect 2 "unknown or incomplete argument '--bogus'" --bogus
expect 2 'timeout-us' --can vcan0 --config x --timeout-us abc
expect 2 "log-max-bytes: '100' is not 0 or a number of bytes >= 4096" --can vcan0 --config x --log-max-bytes 100
expect 2 "log-max-bytes: '-5'" --can vcan0 --config x --log-max-bytes -5
expect 2 "log-max-bytes: '99999999999999999999999'" --can vcan0 --config x --log-max-bytes 99999999999999999999999
expect 2 'nope.conf' --can vcan0 --config "$tmp/nope.conf"

printf 'tool = ../sim/tools/fork2.tool\nforce_gain_mps_per_n = 7\n' >"$tmp/bad.conf"
expect 2 'bad.conf:2: .*force_gain_mps_per_n' --can vcan0 --config "$tmp/bad.conf"

printf 'tool = %s/sim/tools/fork2.tool\nforce_gian = 1\n' "$PWD" >"$tmp/typo.conf"
expect 2 "typo.conf:2: .*force_gian" --can vcan0 --config "$tmp/typo.conf"

printf 'tool = missing.tool\n' >"$tmp/notool.conf"
expect 2 'missing.tool' --can vcan0 --config "$tmp/notool.conf"

printf '[tool]\nmass_kg = -1\n' >"$tmp/bad.tool"
printf 'tool = bad.tool\n' >"$tmp/badtool.conf"
expect 2 'bad.tool:2: .*tool.mass_kg' --can vcan0 --config "$tmp/badtool.conf"

# a valid configuration on an interface that does not exist (or no SocketCAN at all)
expect 1 'sc0nope' --can sc0nope --config config/vgroove.conf

exit $fail
