"""Host side of the closed-loop runs: plans, microVM boots, analysis.

:func:`run` writes a plan (``plan.json``) per group of scenarios and runs
``tools/demo/task.py`` on it through ``tools/vbus/vbus`` (one VM boot per
group; the groups run in parallel when vbus takes the VM path, where every
VM has its own vcan0; on the native path they share the host's vcan0, so
they run one after the other). Each scenario's files land in
``OUT/<name>/``; :func:`analyse_all` turns them into metrics
(``tools/demo/metrics.py``).

While the groups run, every line of their output goes to ``OUT/vbus<k>.log``
as it comes, and the lines meant for the user (``progress:``, ``task:`` and
``vbus:``: tools/demo/progress.py, the task script's and vbus's own
messages) are passed on at once to `echo` (default: stderr, flushed).
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import progress  # noqa: E402
from scenarios import Scenario  # noqa: E402

PYTHON = ROOT / ".venv/bin/python"
sys.path.insert(0, str(ROOT / "tools"))
from seamctl.procs import CTRL, SIM, VBUS, vbus_path  # noqa: E402,F401  (SIM, CTRL: the demo's defaults)
from seamctl import secoc  # noqa: E402
#: Lines of a group's output that are passed on to the user (the rest only go to its log).
ECHO_PREFIXES = (progress.PREFIX, "task:", "vbus:")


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


def relay(stream: Any, log: Any, echo: Callable[[str], None], lock: threading.Lock) -> None:
    """Copy every line of `stream` (bytes) to `log` as it comes, and pass
    the lines starting with one of ECHO_PREFIXES to `echo` (under `lock`,
    one line at a time)."""
    for raw in iter(stream.readline, b""):
        text = raw.decode("utf-8", "replace")
        log.write(text)
        log.flush()
        if text.startswith(ECHO_PREFIXES):
            with lock:
                try:
                    echo(text.rstrip("\n"))
                except (OSError, ValueError):
                    pass   # the user's terminal is gone: keep draining, or the group would block on a full pipe


def run(scenarios: Sequence[Scenario], out: Path, *, jobs: int = 2, sim: Path = SIM, ctrl: Path = CTRL,
        timeout_s: float = 1500.0, quiet: bool = False,
        echo: Callable[[str], None] = progress.stderr_line) -> dict[str, Any]:
    """Run `scenarios` (see the module doc); returns {"groups": [...], "wall_s": ...}.
    An `out` outside the work tree is shared with the VM writable (vbus --rw).
    `quiet`: no line at all."""
    secoc.dev_keys(ROOT / "build")  # one key directory for every group (made here, before they start)
    out.mkdir(parents=True, exist_ok=True)
    path = vbus_path()
    if path == "native":
        jobs = 1
    gs = groups(scenarios, jobs)
    procs = []
    lock = threading.Lock()
    say = (lambda _text: None) if quiet else echo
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
        with lock:
            say(progress.line(f"group {k}", f"boot ({path})", ", ".join(s.name for s in g),
                              f"{sum(s.sim_seconds for s in g):g} s simulated planned"))
        p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             stdin=subprocess.DEVNULL)
        th = threading.Thread(target=relay, args=(p.stdout, log, say, lock), daemon=True)
        th.start()
        procs.append((p, log, th, [s.name for s in g], time.monotonic()))
    result: dict[str, Any] = {"path": path, "groups": []}
    for k, (p, log, th, names, t) in enumerate(procs):
        code = p.wait()
        th.join()
        log.close()
        result["groups"].append({"scenarios": names, "exit": code, "wall_s": round(time.monotonic() - t, 1),
                                 "log": str(out / f"vbus{k}.log")})
        with lock:
            say(f"runner: group {k} exit {code} after {time.monotonic() - t:.0f} s ({out / f'vbus{k}.log'})")
    result["wall_s"] = round(time.monotonic() - t0, 1)
    (out / "runs.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def analyse_all(scenarios: Sequence[Scenario], out: Path,
                echo: Callable[[str], None] | None = None) -> dict[str, dict[str, Any]]:
    """Metrics of every scenario that ran (``OUT/<name>/metrics.json`` too);
    a progress line to `echo` at the start and then at most every
    progress.INTERVAL_S."""
    import metrics
    res = {}
    limit = progress.Limiter()
    for k, sc in enumerate(scenarios):
        if echo is not None and limit.due():
            echo(progress.line("analysis", "metrics", f"{k}/{len(scenarios)} scenarios done", sc.name))
        d = out / sc.name
        try:
            m = metrics.analyse(sc, d)
        except Exception as exc:  # a missing or broken run: say so in the result, never hide it
            m = {"scenario": sc.name, "error": f"{type(exc).__name__}: {exc}"}
        (d.mkdir(parents=True, exist_ok=True))
        (d / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
        res[sc.name] = m
    return res
