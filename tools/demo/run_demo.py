#!/usr/bin/env python3
"""``make demo``: the closed-loop seam-following demo.

Brings a CAN FD bus up (``tools/vbus/vbus``: vcan0 natively, or in a QEMU
microVM), starts the simulator (the 90-degree V-groove scene, lockstep), the
controller and a bus logger (``candump -L``), and runs the two-point task
with python-can (``tools/demo/task.py``): approach until both contacts are
made, slide 0.2 m along the seam at 20 mm/s pressing 10 N on each contact
with roll, pitch and yaw held (basis rates Slide = 0.02 m/s, Roll = Pitch =
Yaw = 0), retract. Then it computes the metrics from the simulator's ground
truth and the bus log (docs/demo.md), prints a summary table and writes

- ``build/demo/summary.json``: every metric;
- ``build/demo/bus.log``: the whole bus, candump ``-L`` format
  (``python -m can.player``, ``canplayer``, ``seamctl decode`` read it);
- ``build/demo/plots/``: ``seamctl plot bus.log --truth`` (seamctl.plot, the
  one plotting module) with the phase starts marked; ``forces.png`` and
  ``path.png`` are copied to ``build/demo/`` too;
- ``build/demo/vgroove_demo/``: everything of the run (truth.jsonl, the
  controller's own log ctrl.log, run.json, metrics.json).

Exit status 0 when the run completed (``--strict``: and every acceptance
criterion of the demo task held), 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import progress  # noqa: E402
import runner  # noqa: E402
import scenarios  # noqa: E402

#: The acceptance criteria of the demo task (tests/integration/test_vgroove.py checks the same).
FORCE_RMS_MAX_FRACTION = 0.05
ORIENTATION_DRIFT_MAX_DEG = 0.5


def ensure_candump() -> None:
    """can-utils' candump is the bus logger; install it when missing and we may (root)."""
    if shutil.which("candump"):
        return
    if os.geteuid() == 0 and shutil.which("apt-get"):
        print("demo: installing can-utils (candump, the bus logger)", file=sys.stderr)
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends", "can-utils"], env=env,
                       stdout=subprocess.DEVNULL, check=False)
    if not shutil.which("candump"):
        print("demo: candump not available (apt package can-utils): using the controller's own candump-format "
              "log as the bus log", file=sys.stderr)


def seamctl_plots(log: Path, truth: Path, out: Path, m: dict[str, Any]) -> list[Path]:
    """The plots of ``seamctl plot`` (forces, twist, seam, normals, timing,
    path) with the truth, the start of every task phase marked."""
    sys.path.insert(0, str(ROOT / "tools"))
    from seamctl import bus as busmod
    from seamctl import plot as splot
    marks = {label: int(s0) for label, (s0, _s1) in m.get("windows", {}).get("phases", {}).items()}
    try:
        data = splot.load_bus(str(log), busmod.load_dbc())
        return splot.plot_all(data, out, splot.load_truth(str(truth)), marks=marks)
    except busmod.SeamctlError as exc:
        print(f"demo: seamctl plot: {exc}", file=sys.stderr)
        return []


def summary(sc: scenarios.Scenario, m: dict[str, Any]) -> dict[str, Any]:
    """The summary.json of the demo (every metric defined in docs/demo.md)."""
    keys = ["scene", "scene_file", "config", "duration_s", "force_setpoint_N", "force_rms_error_N",
            "force_rms_error_pct", "force_mean_error_N", "force_max_error_N", "contact_lost_cycles",
            "orientation_drift_deg", "seam_distance_m", "normal_error_deg", "cycles", "sim_steps",
            "late_commands", "faults", "force_rms_error_by_phase_N", "ctrl_force_rms_error_N", "slide_steps",
            "force_window_steps", "checks", "wall_s", "run_ok", "run_error"]
    out = {k: m.get(k) for k in keys}
    out["task"] = {"slide_speed_mps": sc.tags.get("slide_speed_mps"),
                   "slide_distance_m": sc.tags.get("slide_distance_m"),
                   "force_setpoint_N": sc.tags.get("force_n"), "rates": "Slide 0.02 m/s, Roll = Pitch = Yaw = 0"}
    out["criteria"] = criteria(m)
    return out


def criteria(m: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Pass/fail of the demo task's acceptance criteria."""
    sp = m.get("force_setpoint_N") or []
    rms = m.get("force_rms_error_N") or []
    out = {}
    out["force_rms_error <= 5 % of the set-point, each contact"] = {
        "value": rms, "limit": [FORCE_RMS_MAX_FRACTION * s for s in sp],
        "pass": bool(rms) and all(r is not None and r <= FORCE_RMS_MAX_FRACTION * s for r, s in zip(rms, sp))}
    lost = m.get("contact_lost_cycles")
    out["no contact lost"] = {"value": lost, "limit": 0, "pass": lost is not None and sum(lost) == 0}
    d = m.get("orientation_drift_deg")
    out["orientation drift <= 0.5 deg"] = {"value": d, "limit": ORIENTATION_DRIFT_MAX_DEG,
                                           "pass": d is not None and d <= ORIENTATION_DRIFT_MAX_DEG}
    out["no fault"] = {"value": [f["fault"] for f in m.get("faults", [])], "pass": not m.get("faults")}
    return out


def table(s: dict[str, Any]) -> str:
    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list):
            return ", ".join(fmt(x) for x in v)
        if isinstance(v, dict):
            return "; ".join(f"{k} {fmt(x)}" for k, x in v.items())
        return str(v)
    lc = s.get("late_commands") or {}
    rows = [
        ("scene", s["scene"]),
        ("simulated time", f"{fmt(s['duration_s'])} s ({s['sim_steps']} steps, {s['cycles']} controller cycles)"),
        ("force set-point", f"{fmt(s['force_setpoint_N'])} N"),
        ("force RMS error (true)", f"{fmt(s['force_rms_error_N'])} N = {fmt(s['force_rms_error_pct'])} %"),
        ("  while sliding", fmt((s.get('force_rms_error_by_phase_N') or {}).get('slide')) + " N"),
        ("force max error (true)", f"{fmt(s['force_max_error_N'])} N"),
        ("contact lost", f"{fmt(s['contact_lost_cycles'])} cycles"),
        ("orientation drift", f"{fmt(s['orientation_drift_deg'])} deg"),
        ("distance along the seam", f"{fmt(s['seam_distance_m'])} m"),
        ("normal error (max)", f"{fmt(s['normal_error_deg'])} deg"),
        ("late commands", f"simulator {lc.get('sim_late_steps')}, controller CTRL_STATUS.late "
                          f"{lc.get('ctrl_status_late')} (stale {lc.get('ctrl_status_stale')})"),
        ("faults", fmt([f["fault"] for f in s["faults"]]) or "none"),
        ("joint commands", f"{s['checks']['joint_cmds']}, max |qd| {fmt(s['checks']['joint_speed_max_radps'])} "
                           f"rad/s, limit violations {s['checks']['joint_speed_violations']}"
                           f" + {s['checks']['accel_violations']} (accel)"),
    ]
    w = max(len(r[0]) for r in rows)
    lines = [f"{'metric':<{w}}  value", f"{'-' * w}  {'-' * 40}"]
    lines += [f"{k:<{w}}  {v}" for k, v in rows]
    lines.append("")
    for name, c in s["criteria"].items():
        lines.append(f"{'PASS' if c['pass'] else 'FAIL'}  {name}: {fmt(c['value'])}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--out", default=str(ROOT / "build/demo"), help="output directory (default build/demo)")
    ap.add_argument("--sim", default=str(runner.SIM), help="the simulator binary")
    ap.add_argument("--ctrl", default=str(runner.CTRL), help="the controller binary")
    ap.add_argument("--distance", type=float, default=scenarios.DEMO_DISTANCE_M, help="slide distance (m)")
    ap.add_argument("--analyse-only", action="store_true", help="analyse the last run again, do not run")
    ap.add_argument("--strict", action="store_true", help="exit 1 when an acceptance criterion fails")
    args = ap.parse_args(argv)
    out = Path(args.out)
    sc = scenarios.demo()
    if args.distance != scenarios.DEMO_DISTANCE_M:
        sc = scenarios.seam_task(sc.name, sc.scene, sc.config, distance_m=args.distance)
    for b in (args.sim, args.ctrl):
        if not Path(b).is_file():
            print(f"demo: {b} is missing: run make first", file=sys.stderr)
            return 1
    if not args.analyse_only:
        ensure_candump()
        print(f"demo: {sc.name}: V-groove seam, slide {sc.tags['slide_distance_m']} m at "
              f"{sc.tags['slide_speed_mps'] * 1000:g} mm/s, {sc.tags['force_n']:g} N per contact "
              f"(simulator, controller and logger on vcan0 through tools/vbus/vbus)", file=sys.stderr)
        res = runner.run([sc], out, jobs=1, sim=Path(args.sim), ctrl=Path(args.ctrl))
        if res["groups"][0]["exit"] != 0:
            print(f"demo: the run failed (exit {res['groups'][0]['exit']}); see {res['groups'][0]['log']}",
                  file=sys.stderr)
    d = out / sc.name
    if not (d / "run.json").exists():
        print(f"demo: no run in {d}", file=sys.stderr)
        return 1
    import metrics
    progress.stderr_line(progress.line(sc.name, "metrics", "from the truth and the bus log"))
    data = metrics.load(d)
    m = metrics.analyse(sc, d, data)
    (d / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
    s = summary(sc, m)
    (out / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
    shutil.copyfile(d / data[0].get("bus_log", "bus.log"), out / "bus.log")
    progress.stderr_line(progress.line(sc.name, "plots", f"into {out / 'plots'}"))
    pngs = seamctl_plots(out / "bus.log", d / "truth.jsonl", out / "plots", m)
    for f in pngs:
        if f.name in ("forces.png", "path.png"):
            shutil.copyfile(f, out / f.name)
    print(table(s))
    print(f"\nwrote {out / 'summary.json'}, {out / 'bus.log'} (candump -L)"
          + (f", {len(pngs)} plots of `seamctl plot` in {out / 'plots'}/ (forces.png, path.png also in {out}/)"
             if pngs else "") + f"; the run's files in {d}/")
    if not m.get("run_ok"):
        return 1
    if args.strict and not all(c["pass"] for c in s["criteria"].values()):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
