#!/usr/bin/env bash
# Command-line checks of seamctl-sim that need no CAN interface: help,
# --check of every shipped scene (valid JSON lines with the expected
# fields), refused scenes (message names key and line, exit 2), usage
# errors (exit 2), and a missing or unavailable interface (exit 1 with the
# port's message). Prints "N passed, M failed".
set -u
SIM=${SEAMCTL_SIM:-build/sim/seamctl-sim}
PY=${PYTHON:-python3}
pass=0
fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$SIM" --help > "$tmp/help" 2>&1 && grep -q -- "--watchdog-steps" "$tmp/help" && ok || bad "--help"

for s in sim/scenes/*.scene; do
    if "$SIM" --scene "$s" --check > "$tmp/check.jsonl" 2> "$tmp/err"; then
        if "$PY" - "$tmp/check.jsonl" <<'PYEOF'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
assert len(lines) == 2, lines
head, rec = (json.loads(l) for l in lines)
assert {"scene", "surfaces", "expect", "q0", "vertices", "approach"} <= set(head), head.keys()
assert rec["step"] == 0 and len(rec["q"]) == 6 and len(rec["wrench_true"]) == 6
assert {"flange", "tcp", "sensor_pose", "vertices", "wrench_meas", "drive_status"} <= set(rec)
for v in rec["vertices"]:
    assert v["contact"] is False and v["distance"] > 0, v
names = {s["name"] for s in head["surfaces"]}
assert all(e["surface"] in names for e in head["expect"])
PYEOF
        then ok; else bad "--check $s: bad JSON"; fi
    else
        bad "--check $s: $(cat "$tmp/err")"
    fi
done

# a refused scene: exit 2 (bad input), the message names the key and its line
sed 's/^angle_deg    = 90 /angle_deg    = 200/' sim/scenes/vgroove.scene > "$tmp/bad.scene"
sed -i "s#\.\./tools/fork2.tool#$PWD/sim/tools/fork2.tool#" "$tmp/bad.scene"
line=$(grep -n '^angle_deg' "$tmp/bad.scene" | cut -d: -f1)
"$SIM" --scene "$tmp/bad.scene" --check > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "bad.scene:$line: surface.groove.angle_deg = 200 is outside \[10, 170\]" "$tmp/err" && ok \
    || bad "bad value: rc=$rc $(cat "$tmp/err")"
sed 's/^angle_deg    = 200/angel_deg = 90/' "$tmp/bad.scene" > "$tmp/typo.scene"
"$SIM" --scene "$tmp/typo.scene" --check > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "missing required key 'surface.groove.angle_deg'" "$tmp/err" && ok \
    || bad "typo: rc=$rc $(cat "$tmp/err")"
sed 's/^angle_deg    = 200/angle_deg = 90\nangel_deg = 90/' "$tmp/bad.scene" > "$tmp/typo2.scene"
line=$(grep -n '^angel_deg' "$tmp/typo2.scene" | cut -d: -f1)
"$SIM" --scene "$tmp/typo2.scene" --check > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "typo2.scene:$line: unknown key 'surface.groove.angel_deg'" "$tmp/err" && ok \
    || bad "unknown key: rc=$rc $(cat "$tmp/err")"

# refuse CODE PATTERN ARGS...: exit CODE within 2 s (timeout's 124 otherwise), exactly one
# stderr line and it matches PATTERN, nothing on stdout
refuse() {
    local code=$1 pattern=$2
    shift 2
    timeout 2 "$SIM" "$@" > "$tmp/out" 2> "$tmp/err"; rc=$?
    if [ $rc -eq "$code" ] && [ "$(wc -l < "$tmp/err")" -eq 1 ] && [ ! -s "$tmp/out" ] &&
        grep -Eq -- "$pattern" "$tmp/err"; then ok; else bad "$* -> rc=$rc $(cat "$tmp/out" "$tmp/err")"; fi
}

# scenes that are not text, or break the limits: refused at once with file and line, never read forever
refuse 2 '^seamctl-sim: /dev/zero:1: NUL byte in column 1' --scene /dev/zero --check
sed "s#\.\./tools/fork2.tool#$PWD/sim/tools/fork2.tool#" sim/scenes/vgroove.scene > "$tmp/ok.scene"
line=$(grep -n '^angle_deg' "$tmp/ok.scene" | cut -d: -f1)
sed "${line}s/^/\x00/" "$tmp/ok.scene" > "$tmp/nul.scene"   # dropping this line would still load
refuse 2 "nul.scene:$line: NUL byte in column 1" --scene "$tmp/nul.scene" --check
{ cat "$tmp/ok.scene"; printf '#%.0s' $(seq 600); echo; } > "$tmp/long.scene"
refuse 2 "long.scene:$(($(wc -l < "$tmp/ok.scene") + 1)): line longer than 511 characters" --scene "$tmp/long.scene" --check
{ cat "$tmp/ok.scene"; yes '# forty characters of comment, and more' | head -c 1100000; } > "$tmp/huge.scene"
refuse 2 'huge.scene:[0-9]+: file larger than 1048576 bytes' --scene "$tmp/huge.scene" --check
# numbers that underflow, overflow or leave the range name the key and its line
for v in 1e-400 1e999 12345678901234567890123; do
    sed "s/^angle_deg    = 90 /angle_deg    = $v /" "$tmp/ok.scene" > "$tmp/num.scene"
    case $v in 1e-400) why='nonzero but below the smallest double \(underflow\)' ;; *) why='outside \[10, 170\]' ;; esac
    refuse 2 "num.scene:$line: surface.groove.angle_deg = $v is $why" --scene "$tmp/num.scene" --check
done
sed 's/^seed *=.*/seed = 99999999999999999999999/' "$tmp/ok.scene" > "$tmp/seed.scene"
refuse 2 "seed.scene:[0-9]+: sensor.seed = 99999999999999999999999 is outside \[0, 2147483647\]" \
    --scene "$tmp/seed.scene" --check

# numeric options: one line naming the option, the value and the range (the overflow of
# --start-timeout-ms in ns)
refuse 2 "bad value for --start-timeout-ms: '18446744073710' is outside \[0, 86400000\]" \
    --can vcan0 --scene sim/scenes/plane.scene --start-timeout-ms 18446744073710
refuse 2 "bad value for --steps: '99999999999999999999999' is outside \[0, 18446744073709551615\]" \
    --can vcan0 --scene sim/scenes/plane.scene --steps 99999999999999999999999
refuse 2 "bad value for --steps: '-1' is outside" --can vcan0 --scene sim/scenes/plane.scene --steps -1
refuse 2 "bad value for --drop: '1e-400' is nonzero but below the smallest double" \
    --can vcan0 --scene sim/scenes/plane.scene --drop 1e-400
refuse 2 "bad value for --corrupt: 'nan' is not a finite number" --can vcan0 --scene sim/scenes/plane.scene --corrupt nan
refuse 2 "bad value for --spike-size: '1e999' is outside" --can vcan0 --scene sim/scenes/plane.scene --spike-size 1e999
refuse 2 "bad value for --cmd-timeout-ms: '60001' is outside \[0, 60000\]" \
    --can vcan0 --scene sim/scenes/plane.scene --cmd-timeout-ms 60001
refuse 2 "bad value for --stuck-joint :S: '1x' is not an integer" \
    --can vcan0 --scene sim/scenes/plane.scene --stuck-joint 2:1x
refuse 2 "bad value for --spike-steps: '99999999999999999999999' is outside" \
    --can vcan0 --scene sim/scenes/plane.scene --spike-steps 5,99999999999999999999999
refuse 2 "bad value for --stiffness: '0.5' is outside \[1, 1e\+09\]" \
    --can vcan0 --scene sim/scenes/plane.scene --stiffness 0.5
# --stiffness sets every surface's k (the --check header reports it), the damping stays
"$SIM" --scene sim/scenes/vgroove.scene --stiffness 2e5 --check 2> "$tmp/err" | head -n 1 > "$tmp/stiff.json"
if "$PY" - "$tmp/stiff.json" <<'PYEOF'
import json, sys
h = json.loads(open(sys.argv[1]).readline())
assert [s["k"] for s in h["surfaces"]] == [2e5, 2e5] and [s["c"] for s in h["surfaces"]] == [300, 300], h["surfaces"]
PYEOF
then ok; else bad "--stiffness 2e5 --check: $(cat "$tmp/stiff.json" "$tmp/err")"; fi

# usage errors: exit 2
"$SIM" --scene sim/scenes/plane.scene > /dev/null 2>&1; [ $? -eq 2 ] && ok || bad "missing --can"
"$SIM" --can vcan0 > /dev/null 2>&1; [ $? -eq 2 ] && ok || bad "missing --scene"
"$SIM" --can vcan0 --scene sim/scenes/plane.scene --drop 2 > /dev/null 2>&1; [ $? -eq 2 ] && ok || bad "--drop 2"
for bad_ids in "0x800" "x110" "0x110," "1,2,3,4,5,6,7,8,9"; do
    "$SIM" --can vcan0 --scene sim/scenes/plane.scene --fault-ids "$bad_ids" > /dev/null 2> "$tmp/err"
    [ $? -eq 2 ] && grep -q "bad value for --fault-ids" "$tmp/err" && ok || bad "--fault-ids $bad_ids"
done
"$SIM" --can vcan0 --scene sim/scenes/plane.scene --fault-from-step 10 --fault-until-step 5 > /dev/null 2> "$tmp/err"
[ $? -eq 2 ] && grep -q "fault-until-step must be after" "$tmp/err" && ok || bad "--fault-until-step before from"
"$SIM" --can vcan0 --scene sim/scenes/plane.scene --stuck-joint 7:10 > /dev/null 2>&1; [ $? -eq 2 ] && ok || bad "--stuck-joint 7"
"$SIM" --frobnicate > /dev/null 2>&1; [ $? -eq 2 ] && ok || bad "unknown option"

# SecOC keys (docs/security.md): made here, never stored; refused when missing, readable by others or malformed
keys="$tmp/keys"
(umask 077 && mkdir "$keys" && for k in operator drive; do od -An -tx1 -N16 /dev/urandom | tr -d ' \n' > "$keys/$k.key"; echo >> "$keys/$k.key"; done)
SEAMCTL_KEYS= "$SIM" --can seamctl-none0 --scene sim/scenes/plane.scene --steps 1 > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "no key directory" "$tmp/err" && ok || bad "no keys: rc=$rc $(cat "$tmp/err")"
cp -p "$keys/drive.key" "$tmp/open.key"; mkdir -p "$tmp/open"; mv "$tmp/open.key" "$tmp/open/drive.key"; chmod 644 "$tmp/open/drive.key"
"$SIM" --keys "$tmp/open" --can seamctl-none0 --scene sim/scenes/plane.scene --steps 1 > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "drive.key: mode 0644, must be 0600" "$tmp/err" && ok || bad "key mode: rc=$rc $(cat "$tmp/err")"
chmod 600 "$tmp/open/drive.key"; echo "not a key" > "$tmp/open/drive.key"
"$SIM" --keys "$tmp/open" --can seamctl-none0 --scene sim/scenes/plane.scene --steps 1 > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q "drive.key: not a key" "$tmp/err" && [ "$(wc -l < "$tmp/err")" -eq 1 ] && ok || bad "bad key: rc=$rc $(cat "$tmp/err")"
export SEAMCTL_KEYS="$keys"

# an interface that does not exist (or a kernel without SocketCAN): exit 1 with the port's reason
"$SIM" --can seamctl-none0 --scene sim/scenes/plane.scene --steps 1 > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "seamctl-none0" "$tmp/err" && ok || bad "no interface: rc=$rc $(cat "$tmp/err")"

echo "cli: $pass passed, $fail failed"
[ $fail -eq 0 ]
