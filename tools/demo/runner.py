"""Host side of the closed-loop runs: plans, microVM boots, analysis.

:func:`run` writes a plan (``plan.json``) per group of scenarios and runs
``tools/demo/task.py`` on it through ``tools/vbus/vbus`` (one VM boot per
group; the groups run in parallel when vbus takes the VM path, where every
VM has its own vcan0; on the native path they share the host's vcan0, so
they run one after the other). Each scenario's files land in
``OUT/<name>/``; :func:`analyse_all` turns them into metrics
(``tools/demo/metrics.py``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

from scenarios import Scenario  # noqa: E402

PYTHON = ROOT / ".venv/bin/python"
sys.path.insert(0, str(ROOT / "tools"))
from seamctl.procs import CTRL, SIM, VBUS, vbus_path  # noqa: E402,F401  (SIM, CTRL: the demo's defaults)


def groups(scenarios: Sequence[Scenario], n: int) -> list[list[Scenario]]:
    """`scenarios` in at most `n` groups of about equal simulated time, each
    keeping the given order (longest first into the lightest group)."""
    n = max(1, min(n, len(scenarios)))
    bins: list[list[Scenario]] = [[] for _ in range(n)]
    load = [0.0] * n
    for sc in sorted(scenarios, key=lambda s: -s.sim_seconds):
        i = load.index(min(load))
        bins[i].append(sc)
        load[i] += sc.sim_seconds + 2.0
    order = {s.name: k for k, s in enumerate(scenarios)}
    return [sorted(b, key=lambda s: order[s.name]) for b in bins if b]


def run(scenarios: Sequence[Scenario], out: Path, *, jobs: int = 2, sim: Path = SIM, ctrl: Path = CTRL,
        timeout_s: float = 1500.0, quiet: bool = False) -> dict[str, Any]:
    """Run `scenarios` (see the module doc); returns {"groups": [...], "wall_s": ...}.
    An `out` outside the work tree is shared with the VM writable (vbus --rw)."""
    out.mkdir(parents=True, exist_ok=True)
    path = vbus_path()
    if path == "native":
        jobs = 1
    gs = groups(scenarios, jobs)
    procs = []
    t0 = time.monotonic()
    for k, g in enumerate(gs):
        plan = {"channel": "vcan0", "sim": str(sim), "ctrl": str(ctrl), "out": str(out),
                "scenarios": [s.to_json() for s in g]}
        plan_file = out / f"plan{k}.json"
        plan_file.write_text(json.dumps(plan, indent=1) + "\n")
        log = open(out / f"vbus{k}.log", "w")
        rw = [] if out.resolve().is_relative_to(ROOT) else ["--rw", str(out.resolve())]
        cmd = [str(VBUS), "--timeout", str(int(timeout_s)), *rw, "--", str(PYTHON), str(HERE / "task.py"),
               "--plan", str(plan_file)]
        p = subprocess.Popen(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        procs.append((p, log, [s.name for s in g], time.monotonic()))
        if not quiet:
            print(f"runner: group {k} ({path}): {', '.join(s.name for s in g)}", file=sys.stderr, flush=True)
    result: dict[str, Any] = {"path": path, "groups": []}
    for k, (p, log, names, t) in enumerate(procs):
        code = p.wait()
        log.close()
        result["groups"].append({"scenarios": names, "exit": code, "wall_s": round(time.monotonic() - t, 1),
                                 "log": str(out / f"vbus{k}.log")})
        if not quiet:
            print(f"runner: group {k} exit {code} after {time.monotonic() - t:.0f} s", file=sys.stderr, flush=True)
    result["wall_s"] = round(time.monotonic() - t0, 1)
    (out / "runs.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def analyse_all(scenarios: Sequence[Scenario], out: Path) -> dict[str, dict[str, Any]]:
    """Metrics of every scenario that ran (``OUT/<name>/metrics.json`` too)."""
    import metrics
    res = {}
    for sc in scenarios:
        d = out / sc.name
        try:
            m = metrics.analyse(sc, d)
        except Exception as exc:  # a missing or broken run: say so in the result, never hide it
            m = {"scenario": sc.name, "error": f"{type(exc).__name__}: {exc}"}
        (d.mkdir(parents=True, exist_ok=True))
        (d / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
        res[sc.name] = m
    return res
