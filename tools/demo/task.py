"""The task script: runs closed-loop scenarios on a live CAN FD bus.

Run inside ``tools/vbus/vbus`` (it needs vcan0)::

    tools/vbus/vbus -- .venv/bin/python tools/demo/task.py --plan build/demo/plan.json

The plan (JSON, written by ``tools/demo/runner.py``) names the simulator and
controller binaries, the output directory and the scenarios
(``tools/demo/scenarios.py``). For each scenario, one after the other on the
same bus, this script

1. starts the bus logger, ``candump -L vcan0`` (C, a passive raw socket: it
   never holds the 1 kHz loop back; its drop counter is on, ``-d``), writing
   ``bus.log``; where candump is missing the controller's own ``--log`` (also
   candump -L) is used;
2. starts ``seamctl-controller`` (``--log ctrl.log``) and waits until it is up;
3. sends the task with the scripting API (``seamctl.connect``): TASK_CONFIG,
   TASK_NORMAL, TASK_FORCE, an optional TASK_MOTION, ARM and START;
4. starts ``seamctl-sim`` in lockstep with ``--truth truth.jsonl``;
5. works through the phases, timed in controller cycles (CTRL_STATUS.cycle),
   printing a ``progress:`` line on stderr per phase and every ~10 s
   (``tools/demo/progress.py``, from a thread of its own);
6. ends: SIGTERM to the controller (it sends one JOINT_CMD STOP and exits
   0), to the simulator (its truth log ends with a complete line) and to
   the logger, and writes ``run.json``: what happened, exit statuses, the
   simulator's summary line, the phases' wall times.

Only the controller, the simulator and the logger touch the 1 kHz traffic;
this script receives just CTRL_STATUS and CTRL_MODEL (kernel filters), at
100 Hz of simulated time. Exit status 0 when every scenario ran to its end
(an expected fault included), 1 otherwise; the checks are the analysis's.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tools"))

from progress import Progress, Watcher  # noqa: E402
import scenarios  # noqa: E402
from scenarios import Scenario  # noqa: E402

import seamctl  # noqa: E402
from seamctl.api import ControllerFault, Timeout  # noqa: E402
from seamctl import secoc  # noqa: E402
from seamctl.procs import Proc  # noqa: E402


def _status_dict(st: Any) -> dict[str, Any] | None:
    return None if st is None else {k: v for k, v in st.as_dict().items() if k not in ("received", "age")}


def run_scenario(sc: Scenario, plan: dict[str, Any], dest: Path, progress: Progress | None = None) -> dict[str, Any]:
    """One scenario (see the module doc); returns the run record; its
    phases are reported to `progress` (tools/demo/progress.py). The logs
    are written to a scratch directory under $TMPDIR (a tmpfs in the VM,
    where writing the 2 kB-a-step truth log through the 9p work-tree share
    would slow the loop down) and moved to `dest` at the end."""
    keys = secoc.dev_keys(_abs("build"))  # the controller, the simulator and this script use one key directory
    dest.mkdir(parents=True, exist_ok=True)
    out = Path(tempfile.mkdtemp(prefix=f"seamctl-{sc.name}-"))
    channel = plan.get("channel", "vcan0")
    rec: dict[str, Any] = {"name": sc.name, "ok": False, "phases": [], "error": None,
                           "started": time.time(), "bus_log": "bus.log", "keys": str(keys)}
    t0 = time.monotonic()
    candump = shutil.which("candump")
    logger = None
    if candump:
        logf = open(out / "bus.log", "w")
        logger = Proc([candump, "-L", "-d", "-r", str(8 << 20), channel], "candump", stdout=logf, echo=True)
        logf.close()
    else:
        rec["bus_log"] = "ctrl.log"
        print("task: candump not found (apt package can-utils): the controller's --log is the bus log",
              file=sys.stderr)
    time.sleep(0.3)
    # the rogue node (if the scenario has one) is listening before the controller starts:
    # its Python start takes seconds of the microVM's CPU, and a controller without sensor
    # data for stale_cycles latches STATE_STALE even in IDLE
    rogue = Rogue(out / "rogue.jsonl", channel) if any("rogue" in ph for ph in sc.phases) else None
    if rogue is not None:
        try:
            rogue.wait_ready()
        except RuntimeError as exc:
            print(f"task: {sc.name}: {exc}", file=sys.stderr, flush=True)
    config = _abs(sc.config)
    if sc.config_overrides:
        config = out / "ctrl.conf"
        config.write_text(scenarios.derived_config(_abs(sc.config), sc.config_overrides))
    ctrl = Proc([plan["ctrl"], "--can", channel, "--config", str(config),
                 "--log", str(out / "ctrl.log"), "--timeout-us", str(plan.get("ctrl_timeout_us", 2000000)),
                 *sc.ctrl_args], "controller")
    sim: Proc | None = None
    ctl = None
    watch = Watcher(progress, lambda: ctl.latest if ctl is not None else None) if progress else None
    if watch:
        watch.phase()
    try:
        if not ctrl.ready.wait(20.0) or ctrl.p.poll() is not None:
            raise RuntimeError(f"the controller did not start: {ctrl.lines}")
        ctl = seamctl.connect(channel, heartbeat_timeout=None)
        # its first CTRL_STATUS (the epoch the task frames are signed for) comes with its first
        # step, which waits for the simulator's data or the controller's --timeout-us
        first = ctl.status(timeout=120.0)
        sim_cmd = [plan["sim"], "--can", channel, "--scene", str(_abs(sc.scene)), "--truth",
                   str(out / "truth.jsonl"), "--cmd-timeout-ms", str(plan.get("sim_cmd_timeout_ms", 500)),
                   *sc.sim_args]
        if sc.sim_first:
            sim = Proc(sim_cmd, "sim")
            # the loop runs on the simulator's data (not on the controller's --timeout-us)
            ctl.wait_until(lambda s: s.cycle >= first.cycle + 50, 120.0, "the simulator's data")
        task = dict(sc.task)
        ctl.configure(**task)
        if sc.program:
            ctl.load_program(sc.program)
        if sc.presend_motion:
            ctl.set_motion(**sc.presend_motion)
        ctl.arm()
        ctl.start()
        if sim is None:
            time.sleep(0.2)   # the controller has the task before the simulator's step 0
            sim = Proc(sim_cmd, "sim")
        rec["phases"] = run_phases(ctl, sc, sim, watch, rogue=rogue)
        if sc.expect_fault is not None and (ctl.latest is None or ctl.latest.state != "FAULT"):
            raise RuntimeError(f"expected a fault, got {ctl.latest.describe() if ctl.latest else 'no status'}")
        rec["ok"] = True
    except (ControllerFault, Timeout, RuntimeError, seamctl.SeamctlError) as exc:
        rec["error"] = f"{type(exc).__name__}: {exc}"
        print(f"task: {sc.name}: {rec['error']}", file=sys.stderr, flush=True)
    finally:
        if watch:
            watch.close()
        if rogue is not None:
            rec["rogue_exit"] = rogue.close()
        rec["final_status"] = _status_dict(ctl.latest) if ctl is not None else None
        rec["ctrl_exit"] = ctrl.stop()
        time.sleep(0.2)
        if sim is not None:
            rec["sim_exit"] = sim.stop()
            rec["sim_stderr"] = sim.lines
        if ctl is not None:
            ctl.close()
        if logger is not None:
            time.sleep(0.3)   # the controller's last STOP reaches the log
            rec["logger_exit"] = logger.stop(signal.SIGINT)
            rec["logger_stderr"] = logger.lines
        rec["ctrl_stderr"] = ctrl.lines
        rec["wall_s"] = round(time.monotonic() - t0, 2)
        for f in ("bus.log", "ctrl.log", "truth.jsonl", "rogue.jsonl"):
            (dest / f).unlink(missing_ok=True)
            if (out / f).exists():
                shutil.move(str(out / f), str(dest / f))
        shutil.rmtree(out, ignore_errors=True)
        (dest / "run.json").write_text(json.dumps(rec, indent=1) + "\n")
    return rec


class Rogue:
    """``tools/demo/rogue.py --serve``, a process without the keys (its
    environment has no SEAMCTL_KEYS), started once per scenario: Python's
    start takes seconds in the microVM."""

    #: wall seconds an attack (or the start) may take: the microVM under load is slow
    TIMEOUT_S = 300.0

    def __init__(self, report: Path, channel: str) -> None:
        env = {k: v for k, v in os.environ.items() if k != secoc.ENV}
        self.p = subprocess.Popen([sys.executable, str(HERE / "rogue.py"), "--serve", "--channel", channel,
                                   "--report", str(report)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  text=True, bufsize=1, env=env)
        self.ready = False
        self.failed: str | None = None   # why it did not start: said once, every later attack fails at once

    def _line(self) -> str:
        assert self.p.stdout is not None
        r, _, _ = select.select([self.p.stdout], [], [], self.TIMEOUT_S)
        line = self.p.stdout.readline() if r else ""
        if not line:
            raise RuntimeError(f"the rogue node gave no answer within {self.TIMEOUT_S:.0f} s "
                               f"(exit {self.p.poll()})")
        return line.strip()

    def wait_ready(self) -> None:
        """Until it is listening (RuntimeError when it does not start)."""
        if self.failed is not None:
            raise RuntimeError(self.failed)
        if not self.ready:
            try:
                line = self._line()
            except RuntimeError as exc:
                self.failed = str(exc)
                raise
            if line != "ready":
                self.failed = f"the rogue node did not start: {line}"
                raise RuntimeError(self.failed)
            self.ready = True

    def attack(self, name: str) -> str:
        """Run attack `name`; its line (RuntimeError when it failed)."""
        self.wait_ready()
        assert self.p.stdin is not None
        self.p.stdin.write(name + "\n")
        self.p.stdin.flush()
        line = self._line()
        if not line.startswith("ok "):
            raise RuntimeError(f"the rogue's {name} attack did not run: {line}")
        return line[3:]

    def close(self) -> int | None:
        try:
            if self.p.stdin is not None:
                self.p.stdin.close()
            return self.p.wait(timeout=30)
        except (subprocess.TimeoutExpired, OSError):
            self.p.kill()
            return self.p.wait()


def run_phases(ctl: Any, sc: Scenario, sim: Proc, watch: Watcher | None = None, *,
               rogue: Rogue | None = None) -> list[dict[str, Any]]:
    """Work through the scenario's phases; the record of each. Without an
    expected fault a FAULT status raises ControllerFault; with one, the
    first FAULT skips straight to the ``wait_fault`` phase. `watch` is told
    each phase as it starts and ends (it never blocks). A ``rogue`` phase
    runs one attack of `rogue` to its end."""
    done: list[dict[str, Any]] = []
    expect_fault = sc.expect_fault is not None
    faulted = False
    for ph in sc.phases:
        if faulted and "wait_fault" not in ph:
            continue
        t = time.monotonic()
        st0 = ctl.latest
        entry: dict[str, Any] = {"phase": dict(ph), "t_wall": round(time.time(), 4),
                                 "cycle_before": st0.cycle if st0 else None}
        if watch:
            watch.phase(ph)
        if "wait" in ph:
            want = ph["wait"]
            ctl.wait_until(lambda s, w=want: s.state == w or (expect_fault and s.state == "FAULT"),
                           sc.wall_timeout_s, f"state {want}", raise_on_fault=not expect_fault)
        elif "hold" in ph:
            n = int(ph["hold"])
            base = ctl.latest.cycle if ctl.latest else 0
            hold(ctl, lambda s, c=base + n: s.cycle >= c or (expect_fault and s.state == "FAULT"),
                 f"{n} cycles", raise_on_fault=not expect_fault)
        elif "motion" in ph:
            ctl.set_motion(ph["motion"], ph.get("mask"))
        elif "command" in ph:
            ctl.command(ph["command"])
        elif "rogue" in ph:
            if rogue is None:
                raise RuntimeError("a rogue phase without a rogue node")
            entry["rogue"] = rogue.attack(ph["rogue"])
            print(f"task: {sc.name}: {entry['rogue'].removeprefix('rogue: ')}", file=sys.stderr, flush=True)
        elif "kill_sim" in ph:
            sim.send(getattr(signal, ph["kill_sim"]))
        elif "wait_fault" in ph:
            st = ctl.wait_until(lambda s: s.state == "FAULT", sc.wall_timeout_s, "a fault",
                                raise_on_fault=False, since=0.0)
            entry["fault"] = st.fault
            # keep running a while: every command after the fault must be a STOP
            base = st.cycle
            try:
                ctl.wait_until(lambda s, c=base + sc.after_fault_cycles: s.cycle >= c, 10.0,
                               "cycles after the fault", raise_on_fault=False, since=0.0)
            except Timeout:
                pass   # no steps any more (the simulator is gone): the controller steps on its timeout
        else:
            raise RuntimeError(f"unknown phase {ph}")
        if watch:
            watch.phase()
        st = ctl.latest
        entry["cycle_after"] = st.cycle if st else None
        entry["state_after"] = st.state if st else None
        entry["wall_s"] = round(time.monotonic() - t, 3)
        done.append(entry)
        faulted = st is not None and st.state == "FAULT"
    return done


#: A hold fails when the controller's cycle count has not advanced for this long (s of wall time).
STALL_S = 60.0


def hold(ctl: Any, predicate: Any, what: str, *, raise_on_fault: bool, stall_s: float = STALL_S) -> Any:
    """Wait until `predicate` holds for a CTRL_STATUS, however long that
    takes while the cycles advance (a loaded machine only slows the
    lockstep loop down); Timeout once no cycle has passed for `stall_s`."""
    last = ctl.latest.cycle if ctl.latest else -1
    while True:
        try:
            return ctl.wait_until(predicate, stall_s, what, raise_on_fault=raise_on_fault, since=0.0)
        except Timeout:
            now = ctl.latest.cycle if ctl.latest else -1
            if now <= last:
                raise
            last = now


def _abs(p: str) -> Path:
    q = Path(p)
    return q if q.is_absolute() else ROOT / q


def main() -> int:
    ap = argparse.ArgumentParser(description="Run closed-loop scenarios on a live CAN FD bus (inside vbus).")
    ap.add_argument("--plan", required=True, help="the plan JSON written by tools/demo/runner.py")
    args = ap.parse_args()
    plan = json.loads(Path(args.plan).read_text())
    out = Path(plan["out"])
    scs = [Scenario.from_json(d) for d in plan["scenarios"]]
    progress = Progress([(sc.name, sc.sim_seconds) for sc in scs])
    ok = True
    for k, sc in enumerate(scs):
        progress.begin(k)
        rec = run_scenario(sc, plan, out / sc.name, progress)
        progress.end(rec["ok"])
        ok = ok and rec["ok"]
    return 0 if ok else 1


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
