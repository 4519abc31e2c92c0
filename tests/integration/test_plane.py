"""The classic task-frame case: one contact on a plate, pressing 5 N while
sliding 20 mm along the contact frame's x, then 20 mm along y, then turning
about the normal."""

from __future__ import annotations

from conftest import check_moving_force_rms, metrics_of

NAME = "plane"


def test_slides_in_the_plane_while_pressing(runs):
    m = metrics_of(runs, NAME)
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    assert m["contact_lost_cycles"] == [0]
    for name in ("slide_x", "slide_y"):
        ph = m["phases"][name]
        assert abs(ph["tcp_path_m"] - 0.02) <= 0.001, (name, ph)   # 1 s at 20 mm/s
        assert abs(ph["tcp_displacement_m"][2]) <= 2e-4, (name, ph)  # stays on the plate (z)
    rms, sp = m["force_rms_error_N"][0], m["force_setpoint_N"][0]
    assert rms <= 0.05 * sp, f"true force RMS error {rms:.3f} N > 5 % of {sp:g} N"


def test_turns_about_the_normal_in_place(runs):
    m = metrics_of(runs, NAME)
    ph = m["phases"]["turn"]
    assert ph["orientation_drift_deg"] > 5.0, ph      # 0.5 s at 0.3 rad/s: 8.6 deg
    assert ph["tcp_path_m"] < 0.003, ph               # about the contact point: the tcp 4 mm above barely moves


def test_force_rms_while_moving_within_2_percent(runs):
    """the classic task frame, sliding and turning: at most 2 % (0.6 % measured)"""
    check_moving_force_rms(metrics_of(runs, NAME), ("slide_x", "slide_y", "turn"), 2.0)



def test_task_normal_20_degrees_off_is_a_guess(runs):
    """`plane_guess`: the same task with its TASK_NORMAL 20 degrees off the
    plate (issue 13 item 4): no fault, the contact held, the tracked normal
    within 2 degrees of the truth from 0.5 s after contact on, and the
    motions as accurate as with the true normal"""
    m = metrics_of(runs, "plane_guess")
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    assert m["contact_lost_cycles"] == [0]
    assert m["normal_error_deg"][0] >= 15.0, "the task normal was not off: the test would be vacuous"
    assert m["normal_error_after_converge_deg"][0] <= 2.0, m["normal_error_after_converge_deg"]
    for name in ("slide_x", "slide_y"):
        ph = m["phases"][name]
        assert abs(ph["tcp_path_m"] - 0.02) <= 0.001, (name, ph)
        assert abs(ph["tcp_displacement_m"][2]) <= 2e-4, (name, ph)
    check_moving_force_rms(m, ("slide_x", "slide_y", "turn"), 2.0)
