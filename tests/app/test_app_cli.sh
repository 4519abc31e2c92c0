#!/usr/bin/env bash
# The controller process's error paths, which need no SocketCAN: usage and
# configuration errors named by file, line and key (exit 2), and an
# interface that cannot be opened (exit 1; docs/tools.md, "Exit statuses"). Usage: test_app_cli.sh BIN
set -u
bin=${1:?usage: test_app_cli.sh path/to/seamctl-controller}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# expect CODE PATTERN ARGS...: exit status CODE within 2 s (timeout's 124 otherwise) and a
# stderr line matching PATTERN; a refusal (CODE 2) is exactly one line on stderr and nothing on stdout
expect() {
    local code=$1 pattern=$2
    shift 2
    timeout 2 "$bin" "$@" >"$tmp/out" 2>"$tmp/err"
    local got=$?
    if [ "$got" -ne "$code" ] || ! grep -Eq -- "$pattern" "$tmp/err" "$tmp/out" ||
        { [ "$code" -eq 2 ] && { [ "$(wc -l <"$tmp/err")" -ne 1 ] || [ -s "$tmp/out" ]; }; }; then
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
expect 2 "bad value for --log-max-bytes: '100' is not 0 or at least 4096" --can vcan0 --config x --log-max-bytes 100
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

# numbers that overflow, underflow or leave the range: the file, the line, the key and what is wrong
fork="tool = $PWD/sim/tools/fork2.tool"
expect 2 "bad value for --timeout-us: '18446744073710' is outside \[1, 10000000\]" \
    --can vcan0 --config x --timeout-us 18446744073710
printf '%s\nforce_max_n = 1e-400\n' "$fork" >"$tmp/under.conf"
expect 2 'under.conf:2: force_max_n = 1e-400 is nonzero but below the smallest double \(underflow\)' \
    --can vcan0 --config "$tmp/under.conf"
printf '%s\nforce_max_n = 1e999\n' "$fork" >"$tmp/over.conf"
expect 2 'over.conf:2: force_max_n = 1e999 is outside \[' --can vcan0 --config "$tmp/over.conf"
printf '%s\n\nperiod_us = 12345678901234567890123\n' "$fork" >"$tmp/digits.conf"
expect 2 'digits.conf:3: period_us = 12345678901234567890123 is outside \[100, 100000\]' \
    --can vcan0 --config "$tmp/digits.conf"
printf '%s\nperiod_us = 4294967296\n' "$fork" >"$tmp/u32.conf"
expect 2 'u32.conf:2: period_us = 4294967296 is outside \[100, 100000\]' --can vcan0 --config "$tmp/u32.conf"
printf '%s\nft_sign = -9223372036854775809\n' "$fork" >"$tmp/sign.conf"
expect 2 'sign.conf:2: ft_sign = -9223372036854775809 is outside \[-1, 1\]' --can vcan0 --config "$tmp/sign.conf"

# bytes that are not a configuration: refused at once with the line, never skipped or read forever
expect 2 '/dev/zero:1: NUL byte in column 1' --can vcan0 --config /dev/zero
printf '%s\n\0force_max_n = 1e6\n' "$fork" >"$tmp/nul.conf"
expect 2 'nul.conf:2: NUL byte in column 1' --can vcan0 --config "$tmp/nul.conf"
printf '%s\nforce_max_n = 1\0e6\n' "$fork" >"$tmp/nulmid.conf"
expect 2 "nulmid.conf:2: NUL byte in column 16, after 'force_max_n = 1'" --can vcan0 --config "$tmp/nulmid.conf"
{ echo "$fork"; printf '#%.0s' $(seq 600); echo; } >"$tmp/long.conf"
expect 2 'long.conf:2: line longer than 511 characters' --can vcan0 --config "$tmp/long.conf"
{ echo "$fork"; yes '# a comment line of forty characters ...' | head -c 1100000; } >"$tmp/huge.conf"
expect 2 'huge.conf:[0-9]+: file larger than 1048576 bytes' --can vcan0 --config "$tmp/huge.conf"
expect 2 "$tmp:1: read error: Is a directory" --can vcan0 --config "$tmp"
printf '[tool]\n\0mass_kg = 1\n' >"$tmp/nul.tool"
printf 'tool = nul.tool\n' >"$tmp/nultool.conf"
expect 2 'nul.tool:2: NUL byte in column 1' --can vcan0 --config "$tmp/nultool.conf"

# SecOC keys (docs/security.md), made here: none, readable by others, malformed, one missing
keys="$tmp/keys"
(umask 077 && mkdir "$keys" && for k in operator drive; do od -An -tx1 -N16 /dev/urandom | tr -d ' \n' >"$keys/$k.key"; echo >>"$keys/$k.key"; done)
SEAMCTL_KEYS= expect 2 'no key directory: give --keys DIR or set SEAMCTL_KEYS' --can sc0nope --config config/vgroove.conf
mkdir -p "$tmp/k2" && cp "$keys/operator.key" "$tmp/k2/" && chmod 640 "$tmp/k2/operator.key"
expect 2 'k2/operator.key: mode 0640, must be 0600' --keys "$tmp/k2" --can sc0nope --config config/vgroove.conf
chmod 600 "$tmp/k2/operator.key"
expect 2 'k2/drive.key: No such file or directory \(make the keys with: seamctl keygen' --keys "$tmp/k2" --can sc0nope --config config/vgroove.conf
printf '0123456789abcdef0123456789abcdeZ\n' >"$tmp/k2/drive.key" && chmod 600 "$tmp/k2/drive.key"
expect 2 'k2/drive.key: not a key: 32 hexadecimal digits' --keys "$tmp/k2" --can sc0nope --config config/vgroove.conf
export SEAMCTL_KEYS="$keys"

# a valid configuration on an interface that does not exist (or no SocketCAN at all)
expect 1 'sc0nope' --can sc0nope --config config/vgroove.conf

exit $fail
