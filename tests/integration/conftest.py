"""Closed-loop acceptance tests: seamctl-sim, seamctl-controller and a
python-can task script on a live CAN FD bus (tools/vbus/vbus), in lockstep.

The session fixture :func:`runs` runs every scenario of
``tools/demo/scenarios.py:acceptance()`` once, grouped to limit the microVM
boots (two groups in parallel on the VM path, one VM each; one after the
other on a native vcan0), then computes the metrics of each run from the
simulator's ground truth and the bus log (``tools/demo/metrics.py``,
definitions in docs/demo.md). The tests only read those metrics.

Outputs: ``build/integration/<scenario>/`` (truth.jsonl, bus.log in candump
-L format, ctrl.log, run.json, metrics.json) and
``build/integration/summary.json``.

While the runs and the analysis go on, their progress lines
(tools/demo/progress.py: one per scenario phase, and one every ~10 s) are
written to the terminal through pytest's terminal reporter, past the
output capture; the test results and pytest's summary follow as usual.

Environment: ``SEAMCTL_INTEGRATION_REUSE=1`` analyses the runs already in
build/integration instead of running them again (for working on the
checks); ``SEAMCTL_INTEGRATION_ONLY=name,name`` runs only those scenarios
(the tests of the others are skipped); ``SEAMCTL_INTEGRATION_JOBS=N`` sets
the number of parallel groups (default 2); ``SEAMCTL_INTEGRATION_OUT=DIR``
writes (or, with REUSE, reads) the runs there instead of build/integration.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools/demo"))

import runner  # noqa: E402
import scenarios  # noqa: E402

OUT = Path(os.environ.get("SEAMCTL_INTEGRATION_OUT", str(ROOT / "build/integration")))


def _selected() -> list[scenarios.Scenario]:
    only = [s for s in os.environ.get("SEAMCTL_INTEGRATION_ONLY", "").split(",") if s]
    return [s for s in scenarios.acceptance() if not only or s.name in only]


@contextlib.contextmanager
def terminal(config: pytest.Config) -> Iterator[Callable[[str], None]]:
    """A function that writes one line to the terminal at once, past
    pytest's capture (valid within the block, which suspends the capture)."""
    tr = config.pluginmanager.get_plugin("terminalreporter")
    capman = config.pluginmanager.get_plugin("capturemanager")
    if tr is None or capman is None:
        yield lambda text: print(text, file=sys.stderr, flush=True)
        return

    def write(text: str) -> None:
        tr.write_line(text)
        tr.flush()
    with capman.global_and_fixture_disabled():
        tr.ensure_newline()
        yield write


@pytest.fixture(scope="session")
def runs(request: pytest.FixtureRequest) -> dict[str, dict[str, Any]]:
    """name -> metrics of every selected scenario (see the module doc)."""
    sel = _selected()
    for b in (runner.SIM, runner.CTRL):
        if not b.is_file():
            pytest.fail(f"{b} is missing: run make first")
    t0 = time.monotonic()
    info: dict[str, Any] = {}
    with terminal(request.config) as echo:
        if os.environ.get("SEAMCTL_INTEGRATION_REUSE") != "1":
            info = runner.run(sel, OUT, jobs=int(os.environ.get("SEAMCTL_INTEGRATION_JOBS", "2")), echo=echo)
        res = runner.analyse_all(sel, OUT, echo)
    summary = {"runs": info, "wall_s": round(time.monotonic() - t0, 1),
               "scenarios": {k: {kk: vv for kk, vv in v.items() if kk != "windows"} for k, v in res.items()}}
    (OUT / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return res


def metrics_of(runs: dict[str, dict[str, Any]], name: str) -> dict[str, Any]:
    """The metrics of scenario `name`; skip when it was not selected, fail when it did not run."""
    if name not in runs:
        pytest.skip(f"{name} not selected (SEAMCTL_INTEGRATION_ONLY)")
    m = runs[name]
    if "error" in m:
        pytest.fail(f"{name}: no result: {m['error']}")
    return m


def check_moving_force_rms(m: dict[str, Any], phases: tuple[str, ...], limit_pct: float) -> None:
    """The true force's RMS error over each moving phase (the metrics'
    force_rms_error_by_phase_N, whole phases with their starts) at most
    `limit_pct` of each contact's set-point; every phase must be there."""
    by = m["force_rms_error_by_phase_N"]
    sp = m["force_setpoint_N"]
    for ph in phases:
        assert ph in by, f"phase {ph} missing: {sorted(by)}"
        pct = [100.0 * r / s for r, s in zip(by[ph], sp)]
        assert all(p <= limit_pct for p in pct), \
            f"{ph}: force RMS error {[round(p, 1) for p in pct]} % of the set-point, limit {limit_pct} %"

