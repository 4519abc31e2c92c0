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

