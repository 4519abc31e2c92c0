"""Fault runs: the V-groove slide with dropped frames, a corrupted frame, a
late F/T sample, a dead (stale) F/T stream, a force spike, and the simulator killed, each
while sliding in two-point contact (tools/demo/scenarios.py:faults places
them there). Each must end in a safe stop: every JOINT_CMD after the fault
is mode STOP with zero velocities, the arm stops, CTRL_STATUS.fault names
the reason; and no JOINT_CMD of the run is beyond the configuration's
limits."""

from __future__ import annotations

import pytest

from conftest import metrics_of

FAULTS = ["fault_drop", "fault_corrupt", "fault_late", "fault_ft_stale", "fault_spike", "fault_sim_killed"]


def _expected(name: str) -> list[str]:
    import scenarios
    return scenarios.by_name()[name].expect_fault.split("|")


@pytest.mark.parametrize("name", FAULTS)
def test_fault_mid_run_is_reported(runs, name):
    m = metrics_of(runs, name)
    assert m["run_ok"], m["run_error"]
    assert m["faults"], "no fault reported"
    first = m["faults"][0]
    assert first["fault"] in _expected(name), m["faults"]
    assert first["state_before"] == "CONTACT", f"the fault came in {first['state_before']}, not mid-run: {first}"


@pytest.mark.parametrize("name", FAULTS)
def test_fault_ends_in_a_safe_stop(runs, name):
    c = metrics_of(runs, name)["checks"]
    assert c["non_stop_after_fault"] == 0, c
    assert c["cmds_after_fault"] >= 1, c
    assert c["last_command_stop"], c
    if name != "fault_sim_killed":
        assert c["true_joint_speed_after_fault_radps"] < 1e-3, c   # the arm really stopped
