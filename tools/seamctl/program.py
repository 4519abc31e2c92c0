"""Task programs: segments the controller runs itself (docs/controller.md, "Programs").

A program is up to 16 :class:`Segment` s. Each holds a motion specification
in the active model (the model of the made contacts), the contact slots it
holds, a force set-point per slot and up to three stop :class:`Condition` s,
checked in order in every cycle: the first that holds acts at once, on the
controller, with no round trip to the script::

    from seamctl.program import Segment, Condition
    ctl.load_program([
        Segment(hold=(1, 2), forces=(5, 5, 5), rates=(0, 0, 0, 0.01),
                until=(Condition("MADE", slot=0), Condition("DISTANCE", value=0.03, then="fault"))),
        Segment(hold=(0, 1, 2), forces=(5, 5, 5), rates=(0, 0, 0.05),
                until=(Condition("CYCLES", value=600),)),
    ])

The same in a task file (``seamctl run``)::

    [[step]]
    do = "program"
    [[step.segments]]
    hold = [1, 2]
    forces = [5, 5, 5]
    rates = [0, 0, 0, 0.01]
    until = [{made = 0}, {distance = 0.03, then = "fault"}]

:func:`segment` reads that mapping form; :func:`frames` turns segments into
the TASK_SEGMENT and TASK_MOTION frames (``segment = index + 1``);
:func:`describe_event` reads CTRL_STATUS.segment_event.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from cantools.database.can import Database

from seamctl import bus as busmod
from seamctl.bus import FieldError

__all__ = ["Condition", "Segment", "segment", "frames", "describe_event", "MAX_SEGMENTS", "MAX_CONDITIONS",
           "FORCE_AXES", "KINDS", "MODES"]

MAX_SEGMENTS = 16      #: TASK_SEGMENT.index 0..15
MAX_CONDITIONS = 3     #: kind1..kind3
#: FORCE_ABOVE / FORCE_BELOW axes: the environment's force (N) and moment about the tool point (N m)
#: on the tool, base axes, or the identified contact force of a slot (N)
FORCE_AXES = {"fx": 0, "fy": 1, "fz": 2, "mx": 3, "my": 4, "mz": 5, "slot0": 8, "slot1": 9, "slot2": 10}
#: condition kinds and what their value means
KINDS = {"MADE": "slot", "LOST": "slot", "FORCE_ABOVE": "N or N m", "FORCE_BELOW": "N or N m",
         "DISTANCE": "m of tool-point path", "CYCLES": "cycles", "RESIDUAL": "N"}
#: motion modes, as a task file names them
MODES = {"rates": "BASIS_RATES", "local": "LOCAL", "distances": "DISTANCES"}
_THEN = ("next", "retract", "fault")


@dataclass(frozen=True)
class Condition:
    """One stop condition: `kind` (a :data:`KINDS` name), its `slot`
    (MADE, LOST), `axis` (FORCE_*: a :data:`FORCE_AXES` name or code) or
    `value` (the threshold), and what follows: ``"next"`` (after the last
    segment: retract), ``"retract"``, ``"fault"`` (the CONDITION fault) or
    a segment index to jump to."""
    kind: str
    value: float = 0.0
    slot: int | None = None
    axis: str | int | None = None
    then: str | int = "next"


@dataclass(frozen=True)
class Segment:
    """One segment: `hold` the slots that must stay made (re-approached when
    lost; a made slot not held is released at the segment's start, and an
    unheld slot that touches joins the model), `forces` the set-points of
    slots 0..2 (N), the motion (`rates` in the active basis, or `mode`
    ``"local"`` with `slot` and `values`, or ``"distances"`` with
    `values`; None entries are don't-cares) and `until` its conditions."""
    hold: tuple[int, ...] = ()
    forces: tuple[float, ...] = ()
    rates: tuple[float | None, ...] = ()
    mode: str = "rates"
    values: tuple[float | None, ...] = ()
    slot: int = 0
    mask: int | None = None
    until: tuple[Condition, ...] = field(default_factory=tuple)


#: the wire's resolution of a condition's value (TASK_SEGMENT valueN)
VALUE_RES = 1e-4


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise FieldError(where, f"expected a number, got {type(v).__name__}")
    if not math.isfinite(v):
        raise FieldError(where, f"{v} is not a finite number")
    return float(v)


def _slot(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 2:
        raise FieldError(where, f"expected a contact slot 0..2, got {v!r}")
    return v


def _list(v: Any, where: str) -> list[Any]:
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence):
        raise FieldError(where, f"expected a list, got {type(v).__name__}")
    return list(v)


def _numbers(v: Any, where: str, *, none: bool = False) -> tuple[Any, ...]:
    return tuple(None if (none and x is None) else _number(x, f"{where}[{i}]") for i, x in enumerate(_list(v, where)))


def _hold(v: Any, where: str) -> tuple[int, ...]:
    if isinstance(v, int) and not isinstance(v, bool):
        if not 0 <= v <= 7:
            raise FieldError(where, f"expected a slot mask 0..0b111, got {v!r}")
        return tuple(k for k in range(3) if v >> k & 1)
    return tuple(_slot(h, f"{where}[{i}]") for i, h in enumerate(_list(v, where)))


def _condition(c: Any, where: str) -> Condition:
    if isinstance(c, Condition):
        return c
    if not isinstance(c, Mapping):
        raise FieldError(where, f"expected a table like {{made = 0}}, got {type(c).__name__}")
    kinds = [k for k in c if str(k).upper() in KINDS]
    if len(kinds) != 1:
        raise FieldError(where, "expected exactly one of " + ", ".join(k.lower() for k in KINDS)
                         + f", got {', '.join(map(str, c)) or 'none'}")
    unknown = [k for k in c if k not in (kinds[0], "then", "axis")]
    if unknown:
        raise FieldError(f"{where}.{unknown[0]}", "unknown key (expected the condition, then, axis)")
    kind = str(kinds[0]).upper()
    arg = c[kinds[0]]
    then = c.get("then", "next")
    if isinstance(then, bool) or not ((isinstance(then, int) and then >= 0)
                                      or (isinstance(then, str) and then.lower() in _THEN)):
        raise FieldError(f"{where}.then", f"expected one of {', '.join(_THEN)} or a segment index, got {then!r}")
    if kind in ("MADE", "LOST"):
        return Condition(kind, slot=_slot(arg, f"{where}.{kinds[0]}"), then=c.get("then", "next"))
    if kind.startswith("FORCE") and "axis" not in c:
        raise FieldError(where, f"{kinds[0]} needs an axis ({', '.join(FORCE_AXES)})")
    if not kind.startswith("FORCE") and "axis" in c:
        raise FieldError(f"{where}.axis", f"{kinds[0]} takes no axis")
    return _checked_condition(Condition(kind, value=_number(arg, f"{where}.{kinds[0]}"), axis=c.get("axis"),
                                        then=then), where)


def _checked_condition(c: Condition, where: str) -> Condition:
    """`c` with its fields' types and values checked (FieldError names `where`)."""
    if not isinstance(c.kind, str) or c.kind.upper() not in KINDS:
        raise FieldError(where, f"{c.kind!r} is not one of {', '.join(KINDS)}")
    kind = c.kind.upper()
    then = c.then
    if isinstance(then, bool) or not ((isinstance(then, int) and then >= 0)
                                      or (isinstance(then, str) and then.lower() in _THEN)):
        raise FieldError(f"{where}.then", f"expected one of {', '.join(_THEN)} or a segment index, got {then!r}")
    if kind in ("MADE", "LOST"):
        _slot(c.slot, f"{where}.slot")
        return c
    value = _number(c.value, f"{where}.value")
    if kind.startswith("FORCE"):
        _axis(c.axis, f"{where}.axis")
    elif not value >= VALUE_RES:
        raise FieldError(where, f"{kind.lower()} must be at least {VALUE_RES:g} (the wire's step), got {value}")
    if kind == "CYCLES" and value != int(value):
        raise FieldError(where, f"cycles must be a whole number, got {value}")
    return c


def segment(spec: Segment | Mapping[str, Any], where: str = "segment") -> Segment:
    """A :class:`Segment` from its task-file mapping (keys hold, forces,
    rates, mode, values, targets, slot, mask, until); a Segment is returned
    as it is. FieldError names `where` and the key."""
    if isinstance(spec, Segment):
        return _checked_segment(spec, where)
    if not isinstance(spec, Mapping):
        raise FieldError(where, f"expected a table, got {type(spec).__name__}")
    keys = ("hold", "forces", "rates", "mode", "values", "targets", "slot", "mask", "until")
    for k in spec:
        if k not in keys:
            raise FieldError(f"{where}.{k}", f"unknown key (expected {', '.join(keys)})")
    mode = str(spec.get("mode", "rates")).lower()
    if mode not in MODES:
        raise FieldError(f"{where}.mode", f"{spec.get('mode')!r} is not one of {', '.join(MODES)}")
    key = {"rates": "rates", "local": "values", "distances": "targets"}[mode]
    for other in ("rates", "values", "targets"):
        if other != key and other in spec:
            raise FieldError(f"{where}.{other}", f"mode {mode} takes its values in '{key}'")
    until = spec.get("until", ())
    if isinstance(until, Mapping):
        until = [until]
    until = _list(until, f"{where}.until")
    vals = _numbers(spec.get(key, ()), f"{where}.{key}", none=True)
    return _checked_segment(Segment(hold=_hold(spec.get("hold", ()), f"{where}.hold"),
                                    forces=_numbers(spec.get("forces", ()), f"{where}.forces"),
                                    rates=vals if mode == "rates" else (), mode=mode,
                                    values=vals if mode != "rates" else (),
                                    slot=_slot(spec.get("slot", 0), f"{where}.slot"), mask=spec.get("mask"),
                                    until=tuple(_condition(c, f"{where}.until[{i}]") for i, c in enumerate(until))),
                            where)


def _checked_segment(s: Segment, where: str) -> Segment:
    """`s` with its fields' types checked (FieldError names `where` and the field)."""
    _hold(s.hold, f"{where}.hold")
    _numbers(s.forces, f"{where}.forces")
    _numbers(s.rates, f"{where}.rates", none=True)
    _numbers(s.values, f"{where}.values", none=True)
    if not isinstance(s.mode, str) or s.mode.lower() not in MODES:
        raise FieldError(f"{where}.mode", f"{s.mode!r} is not one of {', '.join(MODES)}")
    if s.mode.lower() == "rates" and s.values:
        raise FieldError(f"{where}.values", "mode rates takes rates, not values")
    if s.mode.lower() != "rates" and s.rates:
        raise FieldError(f"{where}.rates", f"mode {s.mode} takes values, not rates")
    _slot(s.slot, f"{where}.slot")
    for i, c in enumerate(_list(s.until, f"{where}.until")):
        if not isinstance(c, Condition):
            raise FieldError(f"{where}.until[{i}]", f"expected a Condition, got {type(c).__name__}")
        _checked_condition(c, f"{where}.until[{i}]")
    return s


def _axis(a: Any, where: str) -> int:
    if isinstance(a, str) and a.lower() in FORCE_AXES:
        return FORCE_AXES[a.lower()]
    if isinstance(a, int) and not isinstance(a, bool) and a in FORCE_AXES.values():
        return a
    raise FieldError(where, f"{a!r} is not a force axis ({', '.join(FORCE_AXES)})")


def frames(db: Database, segments: Sequence[Segment], where: str = "program") \
        -> list[tuple[str, dict[str, str], dict[str, Any]]]:
    """The frames of a program: per segment its TASK_SEGMENT and its
    TASK_MOTION (segment = index + 1), as (message, fields, signals) for
    the encoder; every field checked here (FieldError names the segment
    and the key), the ranges by the encoder."""
    if len(segments) > MAX_SEGMENTS:
        raise FieldError(where, f"at most {MAX_SEGMENTS} segments, got {len(segments)}")
    out = []
    n = len(segments)
    for i, s in enumerate(segments):
        w = f"{where}[{i}]"
        _checked_segment(s, w)   # types, mode, every condition (a Segment built by hand too)
        if len(s.until) > MAX_CONDITIONS:
            raise FieldError(f"{w}.until", f"at most {MAX_CONDITIONS} conditions, got {len(s.until)}")
        if len(s.forces) > 3:
            raise FieldError(f"{w}.forces", f"at most 3 set-points, got {len(s.forces)}")
        forces = list(s.forces) + [0.0] * (3 - len(s.forces))
        sig: dict[str, Any] = {"index": i, "hold": sum(1 << h for h in set(_hold(s.hold, f"{w}.hold"))),
                               "f1": forces[0], "f2": forces[1], "f3": forces[2]}
        fields = {f"f{k + 1}": f"{w}.forces[{k}]" for k in range(3)}
        for j, c in enumerate(s.until):
            cw = f"{w}.until[{j}]"
            kind, then = c.kind.upper(), c.then   # checked by _checked_segment
            if isinstance(then, int) and not then < n:
                raise FieldError(f"{cw}.then", f"segment {then} is not in the program (0..{n - 1})")
            action = "JUMP" if isinstance(then, int) else then.upper()
            arg = 0
            if kind in ("MADE", "LOST"):
                arg = c.slot
            elif kind.startswith("FORCE"):
                arg = _axis(c.axis, f"{cw}.axis")
            k = j + 1
            sig.update({f"kind{k}": busmod.choice_code(db, "TASK_SEGMENT", f"kind{k}", kind), f"arg{k}": arg,
                        f"action{k}": busmod.choice_code(db, "TASK_SEGMENT", f"action{k}", action),
                        f"target{k}": then if isinstance(then, int) else 0, f"value{k}": c.value})
            fields[f"value{k}"] = f"{cw}.value"
        out.append(("TASK_SEGMENT", fields, sig))
        mode = MODES[s.mode.lower()]
        vals = list(s.rates if mode == "BASIS_RATES" else s.values)
        if len(vals) > 6:
            raise FieldError(f"{w}.values", f"at most 6 values, got {len(vals)}")
        mask = s.mask if s.mask is not None else sum(1 << c for c, v in enumerate(vals) if v is not None)
        if isinstance(mask, bool) or not isinstance(mask, int) or not 0 <= mask < (16 if mode == "DISTANCES" else 64):
            raise FieldError(f"{w}.mask", f"expected a bit mask 0..{15 if mode == 'DISTANCES' else 63} "
                             f"({'at most four distances' if mode == 'DISTANCES' else 'six values'}), got {mask!r}")
        vals = [0.0 if v is None else v for v in vals] + [0.0] * (6 - len(vals))
        msig = {"mode": busmod.choice_code(db, "TASK_MOTION", "mode", mode), "slot": s.slot, "mask": mask,
                "segment": i + 1, **{f"v{c + 1}": vals[c] for c in range(6)}}
        out.append(("TASK_MOTION", {f"v{c + 1}": f"{w}.values[{c}]" for c in range(6)}, msig))
    return out


def describe_event(db: Database, event: int) -> str:
    """CTRL_STATUS.segment_event as text: ``"condition 1 MADE -> NEXT"``
    (``"none"`` for 0)."""
    if event == 0:
        return "none"
    kinds = busmod.choices(db, "TASK_SEGMENT", "kind1")
    actions = busmod.choices(db, "TASK_SEGMENT", "action1")
    kind, number, action = event & 0x0F, (event >> 4) & 0x03, event >> 6
    return f"condition {number + 1} {kinds.get(kind, f'?{kind}')} -> {actions.get(action, f'?{action}')}"
