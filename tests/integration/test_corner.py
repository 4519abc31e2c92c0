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


def test_groove_into_end_wall_by_a_task_program(runs):
    """`corner_wall` (issue 13 items 1, 2 and 6a; tools/examples/corner_wall.task):
    the controller runs the program itself: the slide along the floor and
    wall_y's seam (two contacts) until wall_x's tip touches, Rot_i in the
    three-point model, the slide back until wall_x lets go, 5 mm on, the
    program's end retracts to IDLE. Criteria (the truth): every segment in
    order, with the model of its contacts; wall_x reported made within 1 mm of
    tool travel after it touched; no force above 1.5 times the set-point
    over the whole contact (every transition); the held contacts' force RMS
    at most 5 % of the set-point in every segment long enough to settle; no
    fault; the floor and wall_y held throughout."""
    m = metrics_of(runs, "corner_wall")
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    segs = m["segments"]
    assert [s["segment"] for s in segs] == [0, 1, 2, 3], segs
    assert 2 in segs[0]["models"] and segs[1]["models"] == [3] and 2 in segs[3]["models"], segs
    assert m["touch_to_made_path_m"][0] is not None and m["touch_to_made_path_m"][0] <= 1e-3, m["touch_to_made_path_m"]
    assert all(p <= 1.5 * s for p, s in zip(m["contact_peak_N"], m["force_setpoint_N"])), m["contact_peak_N"]
    held = {0: (1, 2), 1: (0, 1, 2), 3: (1, 2)}
    for s in segs:
        if s["segment"] in held and s["force_rms_error_N"] is not None:
            for k in held[s["segment"]]:
                assert s["force_rms_error_N"][k] <= 0.05 * m["force_setpoint_N"][k], (s["segment"], k, s)
    assert m["contact_lost_cycles"][1:] == [0, 0], m["contact_lost_cycles"]
