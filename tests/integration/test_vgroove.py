"""The demo task on the 90-degree V-groove seam (tools/demo/scenarios.py:demo):
approach until both contacts are made, slide 0.2 m along the seam at 20 mm/s
with Roll = Pitch = Yaw = 0 pressing 10 N on each contact, retract.

Criteria: the true force's RMS error (after the first 0.2 s in contact) at
most 5 % of the set-point on each contact, no contact lost, the tool's
orientation within 0.5 degrees of its orientation at the start of the slide.
"""

from __future__ import annotations

from conftest import check_moving_force_rms, metrics_of

NAME = "vgroove"   # the demo task itself (scenarios.demo() under this name)


def test_force_rms_error_within_5_percent(runs):
    m = metrics_of(runs, NAME)
    for k, (rms, sp) in enumerate(zip(m["force_rms_error_N"], m["force_setpoint_N"])):
        assert rms <= 0.05 * sp, (f"contact {k}: true force RMS error {rms:.3f} N > 5 % of {sp:g} N "
                                  f"(mean {m['force_mean_error_N'][k]:+.3f} N, max {m['force_max_error_N'][k]:.3f} N, "
                                  f"by phase {m['force_rms_error_by_phase_N']})")


def test_no_contact_lost(runs):
    m = metrics_of(runs, NAME)
    assert m["contact_lost_cycles"] == [0, 0]
    assert m["ctrl_contact_missing_reports"] == 0


def test_orientation_drift_within_half_a_degree(runs):
    m = metrics_of(runs, NAME)
    assert m["orientation_drift_deg"] <= 0.5


def test_slid_the_commanded_distance_along_the_seam(runs):
    m = metrics_of(runs, NAME)
    # 10 s at 20 mm/s; the slide's first steps accelerate (joint_accel_max_radps2)
    assert abs(m["seam_distance_m"] - 0.2) <= 0.004, m["phases"]["slide"]
    dx, dy, dz = m["phases"]["slide"]["tcp_displacement_m"]
    assert abs(dy) < 0.001 and abs(dz) < 0.001     # along the seam (base x), nothing across it


def test_ran_to_the_end_without_a_fault(runs):
    m = metrics_of(runs, NAME)
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    assert m["checks"]["last_command_stop"]


def test_force_rms_while_sliding_within_2_percent(runs):
    """issue 14: at most 2 % on straight seams while moving (0.6 % measured)"""
    check_moving_force_rms(metrics_of(runs, NAME), ("slide",), 2.0)

