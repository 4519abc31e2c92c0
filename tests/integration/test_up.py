"""``seamctl up`` for real: through tools/vbus (a microVM boot each here,
about 10 s, or a native vcan0), the plane scene with its example task, a
controller that dies early, and a timed hold with ``seamctl log`` as the
logger. The logs must exist and decode. Outputs in build/integration/up/."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SEAMCTL = [sys.executable, "-m", "seamctl.cli"]
OUT = ROOT / "build/integration/up"

pytestmark = pytest.mark.skipif(not (ROOT / "build/sim/seamctl-sim").is_file()
                                or not (ROOT / "build/bin/seamctl-controller").is_file(),
                                reason="seamctl-sim / seamctl-controller not built (make)")


def up(*argv: str, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SEAMCTL, "up", *argv], cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def decode(log: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SEAMCTL, "decode", str(log), "-o", str(log.with_suffix(".csv")), *extra],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_up_plane_runs_its_example_task_and_the_logs_decode():
    d = OUT / "plane"
    r = up("plane", "--task", "tools/examples/plane.task", "--logdir", str(d), "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert "check ok" in r.stdout and "seamctl run: plane: done" in r.stdout
    assert f"seamctl up: logs in {d}/: bus.log" in r.stderr
    rec = json.loads((d / "up.json").read_text())
    assert rec["exit"] == {"controller": 0, "sim": 0, "logger": 0} and rec["code"] == 0
    assert set(rec["ready_s"]) == {"controller", "sim"}
    dec = decode(d / "bus.log", "--messages", "CTRL_STATUS", "--strict")
    assert dec.returncode == 0, dec.stderr
    with open(d / "bus.csv", newline="") as fh:
        states = [row["CTRL_STATUS.state"] for row in csv.DictReader(fh)]
    assert {"IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT"} <= set(states) and states[-1] == "IDLE"
    truth = (d / "truth.jsonl").read_text().splitlines()
    assert len(truth) > 1000 and all(json.loads(t) for t in truth[:3])
    assert "ARMED" in (d / "controller.txt").read_text()


def test_up_a_controller_that_dies_early_is_named_and_the_rest_stopped():
    d = OUT / "bad_config"
    d.mkdir(parents=True, exist_ok=True)
    conf = d / "bad.conf"
    conf.write_text((ROOT / "config/plane.conf").read_text() + "\nno_such_key = 1\n")
    r = up("plane", "--config", str(conf), "--logdir", str(d / "logs"), "--quiet")
    assert r.returncode == 3, r.stderr[-3000:]
    line = next(s for s in r.stderr.splitlines() if "exited" in s)
    assert line.startswith("seamctl up: controller exited 2 before it was ready: seamctl-controller: ")
    assert "no_such_key" in line and line.endswith("; stopping the others")
    rec = json.loads((d / "logs/up.json").read_text())
    assert rec["exit"]["controller"] == 2 and rec["exit"]["logger"] == 0 and "sim" not in rec["exit"]


def test_up_holds_the_bus_for_a_duration_with_seamctl_log():
    d = OUT / "hold"
    r = up("vgroove", "--duration", "5", "--logger", "seamctl", "--logdir", str(d), "--quiet")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "the bus is up on vcan0 for 5 s" in r.stderr
    rec = json.loads((d / "up.json").read_text())
    assert rec["exit"] == {"controller": 0, "sim": 0, "logger": 0}
    dec = decode(d / "bus.log", "--messages", "JOINT_STATE,JOINT_CMD")
    assert dec.returncode == 0, dec.stderr
    assert len((d / "bus.csv").read_text().splitlines()) > 100
