"""The three-plane corner: with all three contacts made, each basis motion of
the three-point model in turn (Slide_ij, Slide_ik, Rot_i, each there and
back). Criteria: all three contacts held throughout, each motion moved, the
true force's RMS error over each motion at most 6 % of the set-point."""

from __future__ import annotations

from conftest import check_moving_force_rms, metrics_of

NAME = "corner"
MOTIONS = ("slide_ij", "slide_ij_back", "slide_ik", "slide_ik_back", "rot_i", "rot_i_back")


def test_all_three_contacts_held_through_every_basis_motion(runs):
    m = metrics_of(runs, NAME)
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    assert m["contact_lost_cycles"] == [0, 0, 0], m["force_rms_error_by_phase_N"]
    assert m["ctrl_contact_missing_reports"] == 0


def test_every_basis_motion_moved_the_tool(runs):
    m = metrics_of(runs, NAME)
    for name in MOTIONS:
        ph = m["phases"][name]
        # each is a screw: the tool turns (a slide about the seam's axis, Rot_i about contact i's normal)
        assert ph["orientation_drift_deg"] > 0.5, (name, ph)


def test_force_rms_through_every_basis_motion_within_6_percent(runs):
    """up to 4.8 % measured (Rot_i back, the identification's error with
    friction); issue 14's 3 % is met by the slides, not yet by Rot_i back"""
    check_moving_force_rms(metrics_of(runs, NAME), MOTIONS, 6.0)



def test_corner_reached_one_contact_at_a_time(runs):
    """`corner_sequence` (issue 13 item 6c): the approach (-0.4, -0.6, -1)
    touches the floor, then wall_y, then wall_x, each at least 50 steps
    after the one before (the truth); the controller reports each made
    within 1 mm of tool travel after its touch, the force at most 1.5 times
    the set-point through every transition, no fault; then the corner's
    basis motions with the same criteria as `corner`"""
    m = metrics_of(runs, "corner_sequence")
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    floor, wall_y, wall_x = m["first_touch_step"][1], m["first_touch_step"][2], m["first_touch_step"][0]
    assert floor + 50 <= wall_y and wall_y + 50 <= wall_x, m["first_touch_step"]
    assert all(d is not None and d <= 1e-3 for d in m["touch_to_made_path_m"]), m["touch_to_made_path_m"]
    assert all(p <= 1.5 * s for p, s in zip(m["impact_peak_N"], m["force_setpoint_N"])), m["impact_peak_N"]
    assert m["contact_lost_cycles"] == [0, 0, 0], m["contact_lost_cycles"]
    check_moving_force_rms(m, MOTIONS, 6.0)
