"""Task programs in the scripting API (seamctl.program, Controller.load_program)
against the fake controller: what goes on the wire (TASK_SEGMENT, TASK_MOTION
with its segment, TASK_CMD PROGRAM), the checks that run before anything is
sent (naming the segment and the key), the segment reported in CTRL_STATUS,
ARM's named refusal in CTRL_MODEL, and the task-file form."""

from __future__ import annotations

import time

import pytest

import seamctl
from seamctl import program
from seamctl.program import Condition, Segment

CORNER = dict(model=3, vertices=0b111, normals=[[1, 0, 0], [0, 0, 1], [0, 1, 0]], forces=[5, 5, 5],
              approach_dir=[0, -1, -1])
GROOVE_INTO_WALL = [
    Segment(hold=(1, 2), forces=(5, 5, 5), rates=(0, 0, 0, 0.01),
            until=(Condition("MADE", slot=0), Condition("DISTANCE", value=0.03, then="fault"))),
    Segment(hold=(0, 1, 2), forces=(5, 5, 5), rates=(0, 0, 0.05), until=(Condition("CYCLES", value=600),)),
    Segment(hold=(1, 2), forces=(5, 5, 5), rates=(0, 0, 0, -0.01),
            until=(Condition("LOST", slot=0), Condition("FORCE_ABOVE", axis="fx", value=12, then=0))),
]


def _wait_frames(f, name, n, timeout=2.0):
    deadline = time.monotonic() + timeout
    while len(f.names(name)) < n and time.monotonic() < deadline:
        time.sleep(0.01)
    return f.names(name)


def test_program_on_the_wire(fake, ctl):
    f = fake()
    ctl.status(timeout=2)
    ctl.configure(**CORNER)
    frames = ctl.load_program(GROOVE_INTO_WALL)
    assert [ctl.db.get_message_by_frame_id(m.arbitration_id).name for m in frames] == \
        ["TASK_SEGMENT", "TASK_MOTION"] * 3
    segs = _wait_frames(f, "TASK_SEGMENT", 3)
    cmds = _wait_frames(f, "TASK_CMD", 1)
    assert [int(s["index"]) for s in segs] == [0, 1, 2]
    assert [int(s["hold"]) for s in segs] == [0b110, 0b111, 0b110]
    kinds = {name: code for code, name in seamctl.bus.choices(ctl.db, "TASK_SEGMENT", "kind1").items()}
    assert int(segs[0]["kind1"]) == kinds["MADE"] and int(segs[0]["arg1"]) == 0 and int(segs[0]["action1"]) == 0
    assert int(segs[0]["kind2"]) == kinds["DISTANCE"] and segs[0]["value2"] == pytest.approx(0.03)
    assert int(segs[0]["action2"]) == 3                                  # FAULT
    assert int(segs[2]["kind2"]) == kinds["FORCE_ABOVE"] and int(segs[2]["arg2"]) == 0    # fx
    assert int(segs[2]["action2"]) == 1 and int(segs[2]["target2"]) == 0                   # JUMP 0
    motions = [m for m in f.names("TASK_MOTION") if int(m["segment"]) > 0]
    assert [int(m["segment"]) for m in motions] == [1, 2, 3]
    assert motions[0]["mask"] == 0b1111 and motions[0]["v4"] == pytest.approx(0.01)
    assert motions[1]["mask"] == 0b111 and motions[1]["v3"] == pytest.approx(0.05)
    assert cmds[-1]["command"] == 8 and cmds[-1]["arg"] == 3           # PROGRAM 3
    assert f.e2e_errors == []


def test_segments_reported_as_they_run(fake, ctl):
    fake(segment_s=0.05)
    ctl.configure(**CORNER)
    ctl.load_program(GROOVE_INTO_WALL[:2])
    ctl.arm()
    ctl.wait_for(state="ARMED", timeout=2)
    assert ctl.status().segment is None
    ctl.start()
    seen = set()
    st = ctl.wait_until(lambda s: seen.add(s.segment) or s.state == "IDLE", 5, "the program's end")
    assert {0, 1} <= seen and st.segment is None
    assert program.describe_event(ctl.db, st.segment_event) == "condition 1 CYCLES -> NEXT"


def test_arm_names_the_missing_segment(fake, ctl):
    fake()
    ctl.configure(**CORNER)
    ctl.load_program(GROOVE_INTO_WALL[:1])
    ctl.command("PROGRAM", 2)                  # a count beyond what was sent
    ctl.arm()
    with pytest.raises(seamctl.ControllerFault, match="CONFIG"):
        ctl.wait_for(state="ARMED", timeout=2)
    deadline = time.monotonic() + 2
    rep = ctl.model_report()
    while rep.program_error == "NONE" and time.monotonic() < deadline:
        time.sleep(0.02)
        rep = ctl.model_report()
    assert (rep.program_error, rep.program_error_segment) == ("MISSING", 1)


def test_program_checked_before_anything_is_sent(fake, ctl):
    fake()
    cases = [
        ([Segment(until=(Condition("MADE", slot=3),))], r"segments\[0\]\)\.until\[0\]\.slot: expected a contact slot"),
        ([Segment(until=(Condition("FORCE_ABOVE", axis="fw", value=1),))], r"until\[0\]\.axis: 'fw' is not a force axis"),
        ([Segment(until=(Condition("CYCLES", value=2.5),))], r"cycles must be a whole number"),
        ([Segment(until=(Condition("DISTANCE", value=0),))], r"distance must be at least 0.0001"),
        ([Segment(until=(Condition("MADE", slot=0, then=4),))], r"then: segment 4 is not in the program"),
        ([Segment(until=(Condition("SOON"),))], r"'SOON' is not one of"),
        ([Segment(forces=(5, 400))], r"forces\[1\]: 400 is outside"),
        ([Segment(rates=(0, 0, 0, 5000))], r"values\[3\]: 5000 is outside"),
        ([Segment()] * 17, r"at most 16 segments"),
        ([{"hold": [1], "until": [{"made": 0, "lost": 1}]}], r"expected exactly one of"),
        ([{"hold": [1], "speed": 3}], r"segments\[0\]\)\.speed: unknown key"),
        # what a task file or a caller may hand over: each a FieldError naming the field, never a traceback
        ([{"rates": 0.01}], r"segments\[0\]\)\.rates: expected a list, got float"),
        ([{"forces": 5}], r"\.forces: expected a list, got int"),
        ([{"hold": 1.5}], r"\.hold: expected a list, got float"),
        ([{"hold": 9}], r"\.hold: expected a slot mask 0..0b111, got 9"),
        ([{"until": [{"cycles": float("inf")}]}], r"until\[0\]\.cycles: inf is not a finite number"),
        ([{"until": [{"distance": 2e-5}]}], r"distance must be at least 0.0001 \(the wire's step\)"),
        ([{"mode": "local", "rates": [0.01]}], r"\.rates: mode local takes its values in 'values'"),
        ([{"mode": "distances", "values": [0.01]}], r"\.values: mode distances takes its values in 'targets'"),
        ([{"mode": "distances", "targets": [0.01] * 5}], r"mask: expected a bit mask 0..15 \(at most four distances\)"),
        ([Segment(hold=(-1,))], r"\.hold\[0\]: expected a contact slot 0..2, got -1"),
        ([Segment(hold="01")], r"\.hold: expected a list, got str"),
        ([Segment(until=(Condition(None),))], r"until\[0\]: None is not one of"),
        ([Segment(until=(Condition("DISTANCE", value=None),))], r"until\[0\]\.value: expected a number, got NoneType"),
        ([Segment(forces=None)], r"\.forces: expected a list, got NoneType"),
        ([Segment(until=None)], r"\.until: expected a list, got NoneType"),
        ([Segment(rates=("5",))], r"\.rates\[0\]: expected a number, got str"),
    ]
    for segs, text in cases:
        with pytest.raises(seamctl.FieldError, match=text):
            ctl.load_program(segs)
    assert ctl.frames_sent == 0


def test_task_file_form():
    s = program.segment({"hold": [1, 2], "forces": [5, 5, 5], "rates": [0, 0, 0, 0.01],
                         "until": [{"made": 0}, {"distance": 0.03, "then": "fault"},
                                   {"force_below": 1, "axis": "slot1", "then": 2}]}, "step 3")
    assert s.hold == (1, 2) and s.rates == (0, 0, 0, 0.01)
    assert s.until == (Condition("MADE", slot=0), Condition("DISTANCE", value=0.03, then="fault"),
                       Condition("FORCE_BELOW", value=1, axis="slot1", then=2))
    with pytest.raises(seamctl.FieldError, match=r"step 3\.until\[0\]: force_above needs an axis"):
        program.segment({"until": [{"force_above": 3}]}, "step 3")
    with pytest.raises(seamctl.FieldError, match=r"step 3\.mode: 'sideways' is not one of"):
        program.segment({"mode": "sideways"}, "step 3")
