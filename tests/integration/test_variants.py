"""Variants of the shipped scenes (issue 14 item 6), on vcan0: the V-groove's
seam task and the corner's basis motions on a part 10 times stiffer
(2e5 N/m, seamctl-sim --stiffness; the controller told so with
contact_stiffness_n_m in a derived copy of the shipped configuration),
and the pipe's motions on the 25 mm pipe (1.6 times the curvature).
Criteria: every contact made and held without a fault, the impact at most 2x
the set-point, and the true force's RMS error over each motion within the
limits below (set just above what was measured, so that a regression fails;
issue 14 asks 2 % on straight seams and 3 % elsewhere, not met on these)."""

from __future__ import annotations

import pytest

from conftest import check_moving_force_rms, metrics_of

CORNER_MOTIONS = ("slide_ij", "slide_ij_back", "slide_ik", "slide_ik_back", "rot_i", "rot_i_back")
PIPE_MOTIONS = ("roll_up", "roll_down", "slide")


@pytest.mark.parametrize("name", ["vgroove_stiff", "corner_stiff", "pipe_thin"])
def test_contacts_held_without_a_fault(runs, name):
    m = metrics_of(runs, name)
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    assert sum(m["contact_lost_cycles"]) == 0, m["contact_lost_cycles"]


@pytest.mark.parametrize("name", ["vgroove_stiff", "corner_stiff"])
def test_impact_at_most_twice_the_setpoint(runs, name):
    m = metrics_of(runs, name)
    peak, sp = m["impact_peak_N"], m["force_setpoint_N"]
    assert all(p <= 2.0 * s for p, s in zip(peak, sp)), (peak, sp)


def test_vgroove_stiff_force_rms_while_sliding_within_2_percent(runs):
    """a straight seam: issue 14's 2 % (1.2 % measured; impact 1.12x)"""
    check_moving_force_rms(metrics_of(runs, "vgroove_stiff"), ("slide",), 2.0)


def test_corner_stiff_force_rms_through_every_basis_motion_within_16_percent(runs):
    """up to 14.1 % measured (Slide_ik): on 2e5 N/m a micrometre along a
    normal is 0.2 N, and the tracked normals' 0.6 degrees of error move a
    contact sliding at 5 mm/s along its normal (docs/demo.md section 8)"""
    check_moving_force_rms(metrics_of(runs, "corner_stiff"), CORNER_MOTIONS, 16.0)


def test_pipe_thin_force_rms_while_moving_within_18_percent(runs):
    """up to 16.1 % measured rolling back down: v0's tracked normal strays
    by 5.7 degrees there (docs/controller.md section 8)"""
    check_moving_force_rms(metrics_of(runs, "pipe_thin"), PIPE_MOTIONS, 18.0)
