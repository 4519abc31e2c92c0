"""The demo's own helpers, without a bus (no VM boot): the task normals
against the simulator's geometry, the fault placement, the run grouping,
the task script's hold on a slow machine."""

from __future__ import annotations

import json
import math
import subprocess
import types

import pytest

import runner
import scenarios
from seamctl.api import Timeout


def _check_normals(scene) -> dict[str, list[float]]:
    """Outward normals the simulator reports at the start pose (``--check``)
    for every vertex whose nearest surface is a plane (planes: any point)."""
    r = subprocess.run([str(runner.SIM), "--scene", str(scene), "--check"], capture_output=True, text=True,
                       check=True)
    rec = json.loads(r.stdout.splitlines()[1])
    return {v["surface"]: v["normal"] for v in rec["vertices"]}


@pytest.mark.parametrize("scene", ["sim/scenes/vgroove.scene", "sim/scenes/plane.scene",
                                   *[str(scenarios.user_scene_path(a)) for a in scenarios.USER_ANGLES]])
def test_task_normals_are_the_simulators(scene):
    if not runner.SIM.is_file():
        pytest.skip("build/sim/seamctl-sim not built")
    _, surfaces, _ = scenarios.expected_contacts(scene)
    sim = _check_normals(scenarios.ROOT / scene)
    for surf, n in zip(surfaces, scenarios.scene_normals(scene)):
        assert abs(math.sqrt(sum(x * x for x in n)) - 1) < 1e-12
        if surf in sim:
            assert max(abs(a - b) for a, b in zip(n, sim[surf])) < 1e-9, (surf, n, sim[surf])


def test_faults_are_placed_while_sliding():
    for sc in scenarios.faults():
        step = sc.tags.get("fault_step")
        if step is not None:
            assert scenarios.FAULT_WINDOW[0] <= step <= scenarios.FAULT_WINDOW[1], (sc.name, sc.tags)
            assert step > scenarios.CONTACT_STEP


def test_groups_balance_and_keep_the_order():
    scs = scenarios.acceptance()
    gs = runner.groups(scs, 2)
    assert sorted(s.name for g in gs for s in g) == sorted(s.name for s in scs)
    order = [s.name for s in scs]
    for g in gs:
        idx = [order.index(s.name) for s in g]
        assert idx == sorted(idx)
    loads = [sum(s.sim_seconds for s in g) for g in gs]
    assert max(loads) - min(loads) <= max(s.sim_seconds for s in scs)


class _SlowController:
    """wait_until times out `timeouts` times, the cycle advancing by `step` each time, then succeeds."""

    def __init__(self, timeouts: int, step: int) -> None:
        self.timeouts, self.step, self.calls = timeouts, step, 0
        self.latest = types.SimpleNamespace(cycle=100)

    def wait_until(self, predicate, timeout, what, **kw):
        self.calls += 1
        if self.calls <= self.timeouts:
            self.latest = types.SimpleNamespace(cycle=self.latest.cycle + self.step)
            raise Timeout(what, timeout, None)
        return self.latest


def test_a_hold_waits_as_long_as_the_cycles_advance():
    import task
    ctl = _SlowController(timeouts=5, step=7)
    assert task.hold(ctl, lambda s: True, "x cycles", raise_on_fault=True, stall_s=0.01) is ctl.latest
    assert ctl.calls == 6


def test_a_hold_fails_when_the_cycles_stop():
    import task
    ctl = _SlowController(timeouts=3, step=0)
    with pytest.raises(Timeout):
        task.hold(ctl, lambda s: True, "x cycles", raise_on_fault=True, stall_s=0.01)
    assert ctl.calls == 1
