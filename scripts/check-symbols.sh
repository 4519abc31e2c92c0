#!/usr/bin/env bash
# Usage: check-symbols.sh NAME 'ALLOWED...' FILE...
# Lists the undefined symbols of every FILE (archives or objects) that none
# of the FILEs defines, and fails on any that matches none of the ALLOWED
# patterns (extended regular expressions, each matched against the whole
# name). The portable code may use only what every libc and newlib have:
# the core math.h and memset/memcpy (which the compiler itself emits for
# struct assignment and zeroing); the controller step also the core and the
# protocol (src/*/module.mk and the Makefile give each list).
set -euo pipefail
name=$1
read -ra allowed <<<"$2"
shift 2
[ $# -gt 0 ] || { echo "$name: no files to check" >&2; exit 2; }
pattern="^($(IFS='|'; echo "${allowed[*]}"))\$"
defined=$(nm --defined-only --format=just-symbols "$@" 2>/dev/null | grep -v ':$' | sort -u)
bad=0
for f in "$@"; do
    syms=$(comm -23 <(nm -u --format=just-symbols "$f" | grep -v ':$' | grep -v '^$' | sort -u) \
                    <(printf '%s\n' "$defined"))
    for s in $syms; do
        if ! [[ $s =~ $pattern ]]; then
            echo "$name: $f uses '$s', which is not allowed" >&2
            bad=1
        fi
    done
    echo "$name: $f: $(echo $syms | wc -w) external symbols: $(echo $syms)"
done
exit $bad
