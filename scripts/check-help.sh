#!/usr/bin/env bash
# `make help` must name every phony target of the build, and only those:
# compares the .PHONY list of make's database with the first word of every
# help line. Usage: check-help.sh [MAKE]
set -euo pipefail
cd "$(dirname "$0")/.."
make=${1:-make}
unset MAKEFLAGS MFLAGS MAKELEVEL
phony=$( { $make -pRrq : 2>/dev/null || true; } | sed -n 's/^\.PHONY: //p' | tr ' ' '\n' | grep -v '^$' | sort -u)
helped=$($make -s --no-print-directory help | awk '{print $1}' | sort -u)
[ -n "$phony" ] || { echo "check-help: no .PHONY targets found in make's database" >&2; exit 1; }
undocumented=$(comm -23 <(printf '%s\n' "$phony") <(printf '%s\n' "$helped"))
unknown=$(comm -13 <(printf '%s\n' "$phony") <(printf '%s\n' "$helped"))
status=0
if [ -n "$undocumented" ]; then
    echo "check-help: phony targets missing from make help: $(echo $undocumented)" >&2
    status=1
fi
if [ -n "$unknown" ]; then
    echo "check-help: make help names targets that are not phony: $(echo $unknown)" >&2
    status=1
fi
[ $status -ne 0 ] || echo "check-help: make help names all $(echo "$phony" | wc -l) phony targets"
exit $status
