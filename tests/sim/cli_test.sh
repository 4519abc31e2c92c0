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

# an interface that does not exist (or a kernel without SocketCAN): exit 1 with the port's reason
"$SIM" --can seamctl-none0 --scene sim/scenes/plane.scene --steps 1 > /dev/null 2> "$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "seamctl-none0" "$tmp/err" && ok || bad "no interface: rc=$rc $(cat "$tmp/err")"

echo "cli: $pass passed, $fail failed"
[ $fail -eq 0 ]
