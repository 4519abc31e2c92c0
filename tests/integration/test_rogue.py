"""A rogue node on the bus (issue #15, docs/security.md): a process with the
DBC and no keys (tools/demo/rogue.py) attacks the V-groove slide in closed
loop on vcan0.

``rogue``: forged RESET, CLEAR_DIAG, STOP and ARM; forged TASK_MOTION and
TASK_FORCE; JOINT_CMD injected to the drives; replays of authentic task and
drive frames. Nothing moves that should not, nothing is cleared, the task
goes on, every attempt is counted with its reason.

``rogue_flood``: forged TASK_MOTION frames back to back: more than the
reject window tolerates, so the controller stops safely and says why.
"""

from __future__ import annotations

from conftest import metrics_of

#: forged task frames (the controller) and JOINT_CMD (the drives) per attack: tools/demo/rogue.py
CONTROLLER = {"commands": 4, "task": 2, "replay": 1}


def test_rogue_frames_are_all_rejected_and_reported(runs):
    m = metrics_of(runs, "rogue")
    assert m["run_ok"], m["run_error"]
    r = m["rogue"]
    assert r["attacks"] == ["commands", "task", "joint_cmd", "replay"], r
    assert r["sent"]["controller"] == sum(CONTROLLER.values()), r
    assert r["sent"]["drives"] >= 20, r
    # every forged or replayed task frame counted once, with its reason; the counter never went back
    assert r["ctrl_rejects_delta"] == r["sent"]["controller"], r
    assert r["expected_reasons"] == {"controller": ["FRESHNESS", "MAC"], "drives": ["FRESHNESS", "MAC"]}, r
    assert r["ctrl_reject_reasons"] == r["expected_reasons"]["controller"], r
    assert r["ctrl_rejects_decreased"] == 0, r
    # the drives rejected every injected and replayed JOINT_CMD (DRIVE_STATUS.rejected)
    assert r["drive_rejects_delta"] == r["sent"]["drives"], r
    assert r["drive_reject_reasons"] == r["expected_reasons"]["drives"], r
    # the log holds exactly the rogue's frames as the ones failing their receiver's checks
    assert sum(r["forged_in_log"].values()) == r["sent"]["controller"] + r["sent"]["drives"], r


def test_rogue_moves_nothing_and_the_task_goes_on(runs):
    m = metrics_of(runs, "rogue")
    assert m["run_ok"], m["run_error"]
    r = m["rogue"]
    assert m["faults"] == [], m["faults"]
    assert r["states_during"] == ["CONTACT"], r   # no forged STOP, ARM or RESET took effect
    # the injected 1 rad/s on joint 1 never reached a joint
    assert r["true_joint_speed_max_radps"] <= r["authentic_cmd_speed_max_radps"] + 0.01, r
    assert m["contact_lost_cycles"] == [0, 0], m["force_rms_error_by_phase_N"]
    c = m["checks"]
    assert c["joint_speed_violations"] == 0 and c["accel_violations"] == 0, c
    assert c.get("tool_speed_violations", 0) == 0, c
    # the slide went on through all the attacks, pressing as set
    assert m["seam_distance_m"] > 0.02, m["phases"]["slide"]
    assert max(m["force_rms_error_by_phase_N"]["slide"]) < 2.0, m["force_rms_error_by_phase_N"]


def test_rogue_flood_stops_safely_with_the_reason(runs):
    m = metrics_of(runs, "rogue_flood")
    assert m["run_ok"], m["run_error"]
    r = m["rogue"]
    assert m["faults"] and m["faults"][0]["fault"] == "CRC", m["faults"]
    assert m["faults"][0]["state_before"] == "CONTACT", m["faults"]
    assert "MAC" in r["ctrl_reject_reasons"], r
    assert 5 <= r["ctrl_rejects_delta"] <= r["sent"]["controller"], r   # reject_window_max = 5
    c = m["checks"]
    assert c["non_stop_after_fault"] == 0 and c["last_command_stop"], c
    assert c["true_joint_speed_after_fault_radps"] < 1e-3, c
