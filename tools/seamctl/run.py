"""``seamctl run``: run a task file or a Python script against the controller.

Task files (``*.task`` or ``*.toml``: TOML; ``*.json``: the same structure in
JSON) are a list of steps run in order::

    [task]
    name = "vgroove"           # optional: a label for the progress lines
    channel = "vcan0"          # optional default of --can
    timeout = 30               # optional default timeout of every wait (s)

    [[step]]
    do = "reset"

    [[step]]
    do = "configure"           # the keyword arguments of Controller.configure
    model = 2
    vertices = 0b11
    normals = [[0, -0.7071, 0.7071], [0, 0.7071, 0.7071]]
    forces = [8, 8]
    approach_dir = [0, 0, -1]

    [[step]]
    do = "arm"
    wait = "ARMED"             # optional: wait for this state after the command
    timeout = 30

    [[step]]
    do = "motion"              # TASK_MOTION
    rates = [0, 0, 0, 0.01]    # BASIS_RATES (or mode = "local"/"distances" below)
    duration = 5               # optional: hold for 5 s, then zero rates

:data:`ACTIONS` lists every step kind with its keys; :func:`load` checks a
file completely before anything is sent (an unknown step, an unknown key, a
wrong type) and names the file, the step and the key. A Python script
(``*.py``) is executed as ``__main__`` with ``seamctl`` importable and ``ctl``
bound to a connected :class:`seamctl.Controller` (``args`` holds the extra
command-line arguments).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import secrets
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from seamctl import bus as busmod
from seamctl import cliargs
from seamctl import program as programmod
from seamctl import secoc

__all__ = ["TaskError", "CheckFailed", "Step", "Task", "ACTIONS", "load", "parse", "execute", "prepare",
           "run_on", "add_parser", "run_cli", "EXIT_TASK_ERROR", "EXIT_FAULT", "EXIT_TIMEOUT", "EXIT_CHECK",
           "EXIT_INTERRUPTED"]

EXIT_ENV = cliargs.EXIT_ENV                  #: the bus could not be opened, the DBC is missing
EXIT_TASK_ERROR = cliargs.EXIT_USAGE         #: the task file (or a value) is wrong: the message names file, step, key
EXIT_FAULT = cliargs.EXIT_FAILED             #: the controller faulted (the reason is printed)
EXIT_TIMEOUT = cliargs.EXIT_TIMEOUT          #: a wait timed out, or the controller went silent
EXIT_CHECK = cliargs.EXIT_CHECK              #: a check step failed
EXIT_INTERRUPTED = cliargs.EXIT_INTERRUPTED

_CONFIGURE_KEYS = ("model", "vertices", "base_i", "normals", "forces", "approach_dir", "approach_speed",
                   "travel_max", "force_max", "speed_max", "motion_mode")
_COMMANDS = ("reset", "arm", "start", "stop", "retract", "abort")

#: Step kinds: the keys each takes (``do`` itself aside) and what it does.
ACTIONS: dict[str, tuple[tuple[str, ...], str]] = {
    **{c: (("wait", "timeout"), f"TASK_CMD {c.upper()}; with wait = STATE, wait for that state")
       for c in _COMMANDS},
    "configure": (_CONFIGURE_KEYS, "TASK_CONFIG, TASK_NORMAL per slot, TASK_FORCE (Controller.configure)"),
    "forces": (("forces",), "TASK_FORCE: set-points of slots 0..2 (N)"),
    "program": (("segments",), "a task program the controller runs itself (seamctl.program): per segment "
                "[[step.segments]] with hold, forces, rates (or mode, values, targets, slot, mask) and until "
                "= [{made = 0}, {distance = 0.03, then = \"fault\"}, ...]; after configure, before arm"),
    "motion": (("mode", "rates", "values", "targets", "mask", "slot", "duration", "keep"),
               "TASK_MOTION; mode rates (default; key rates), local (slot, mask, values) or distances "
               "(targets); with duration: hold that long watching for faults, then zero (rates/local) "
               "unless keep = true"),
    "wait": (("state", "model", "contacts", "forces", "timeout"),
             "wait for a CTRL_STATUS with these values; forces = [[min, max], ...] per slot (settled forces)"),
    "hold": (("duration",), "let duration seconds pass, watching for faults"),
    "check": (("state", "model", "contacts", "fault", "forces", "residual_max"),
              "check the latest status: forces = [[min, max], ...] per slot; exit 5 if not met"),
    "say": (("text",), "print text"),
}
_TOP_KEYS = ("task", "step")
_TASK_KEYS = ("name", "description", "channel", "interface", "timeout")


class TaskError(busmod.SeamctlError, ValueError):
    """A malformed task file: the text names the file, the step and the key."""


class CheckFailed(busmod.SeamctlError):
    """A ``check`` step was not met."""


@dataclass(frozen=True)
class Step:
    """One validated step: `index` counts from 1; `args` are its keys."""
    index: int
    do: str
    args: Mapping[str, Any]

    def label(self) -> str:
        return f"step {self.index} ({self.do})"


@dataclass(frozen=True)
class Task:
    """A validated task file."""
    path: str
    name: str
    steps: tuple[Step, ...]
    channel: str | None = None
    interface: str | None = None
    timeout: float = 30.0
    description: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def _type(v: Any) -> str:
    return {bool: "boolean", str: "string", int: "integer", float: "number", list: "array",
            dict: "table"}.get(type(v), type(v).__name__)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_seconds(v: Any, zero: bool = False) -> bool:
    """A finite number of seconds, > 0 (>= 0 with `zero`)."""
    return _is_num(v) and math.isfinite(v) and (v >= 0 if zero else v > 0)


def _need(cond: bool, where: str, msg: str) -> None:
    if not cond:
        raise TaskError(f"{where}: {msg}")


def _num_list(v: Any, where: str, n: int | None = None, allow_none: bool = False) -> None:
    _need(isinstance(v, list), where, f"expected an array of numbers, got {_type(v)}")
    if n is not None:
        _need(len(v) == n, where, f"expected {n} numbers, got {len(v)}")
    for i, x in enumerate(v):
        _need(_is_num(x) or (allow_none and x is None), f"{where}[{i}]", f"expected a number, got {_type(x)}")


def parse(doc: Any, path: str = "<task>") -> Task:
    """Validate a decoded task document (see the module doc)."""
    _need(isinstance(doc, Mapping), path, f"expected a table with [task] and [[step]], got {_type(doc)}")
    for key in doc:
        _need(key in _TOP_KEYS, f"{path}: {key}", "unknown top-level key (expected [task] and [[step]])")
    head = doc.get("task", {})
    _need(isinstance(head, Mapping), f"{path}: task", f"expected a table, got {_type(head)}")
    for key in head:
        _need(key in _TASK_KEYS, f"{path}: task.{key}", f"unknown key (expected {', '.join(_TASK_KEYS)})")
    timeout = head.get("timeout", 30.0)
    _need(_is_seconds(timeout), f"{path}: task.timeout", f"expected a positive number, got {timeout!r}")
    for key in ("name", "description", "channel", "interface"):
        if key in head:
            _need(isinstance(head[key], str), f"{path}: task.{key}", f"expected a string, got {_type(head[key])}")
    raw = doc.get("step")
    _need(isinstance(raw, list) and len(raw) > 0, f"{path}: step",
          "no steps: add [[step]] tables (do = \"configure\", \"arm\", ...)")
    steps = []
    for i, st in enumerate(raw, start=1):
        where = f"{path}: step {i}"
        _need(isinstance(st, Mapping), where, f"expected a table, got {_type(st)}")
        _need("do" in st, where, "missing key 'do' (one of " + ", ".join(ACTIONS) + ")")
        do = st["do"]
        _need(isinstance(do, str) and do in ACTIONS, f"{where}: do",
              f"unknown action {do!r} (expected one of {', '.join(ACTIONS)})")
        where = f"{path}: step {i} ({do})"
        allowed = ACTIONS[do][0]
        args = {k: v for k, v in st.items() if k != "do"}
        for key in args:
            _need(key in allowed, f"{where}: {key}",
                  f"unknown key (expected {', '.join(allowed) if allowed else 'no keys'})")
        _check_step(do, args, where)
        steps.append(Step(i, do, args))
    return Task(path=path, name=str(head.get("name", Path(path).stem)), steps=tuple(steps),
                channel=head.get("channel"), interface=head.get("interface"), timeout=float(timeout),
                description=str(head.get("description", "")))


def _check_step(do: str, a: Mapping[str, Any], where: str) -> None:
    if "timeout" in a:
        _need(_is_seconds(a["timeout"]), f"{where}: timeout",
              f"expected a positive number of seconds, got {a['timeout']!r}")
    if "duration" in a:
        _need(_is_seconds(a["duration"], zero=True), f"{where}: duration",
              f"expected seconds >= 0, got {a['duration']!r}")
    for key in ("wait", "state"):
        if key in a:
            _need(isinstance(a[key], str), f"{where}: {key}", f"expected a state name, got {_type(a[key])}")
    for key in ("model", "contacts", "slot", "base_i"):
        if key in a:
            _need(isinstance(a[key], int) and not isinstance(a[key], bool), f"{where}: {key}",
                  f"expected an integer, got {_type(a[key])}")
    if do == "configure":
        _need("model" in a, f"{where}: model", "missing (the number of expected contacts, 0..3)")
        if "normals" in a:
            _need(isinstance(a["normals"], list), f"{where}: normals", f"expected an array of [x, y, z], got "
                  f"{_type(a['normals'])}")
            for k, n in enumerate(a["normals"]):
                _num_list(n, f"{where}: normals[{k}]", 3)
        for key in ("forces", "approach_dir"):
            if key in a:
                _num_list(a[key], f"{where}: {key}", 3 if key == "approach_dir" else None)
        for key in ("approach_speed", "travel_max", "force_max", "speed_max"):
            if key in a:
                _need(_is_num(a[key]), f"{where}: {key}", f"expected a number, got {_type(a[key])}")
        if "vertices" in a:
            v = a["vertices"]
            _need((isinstance(v, int) and not isinstance(v, bool)) or isinstance(v, list), f"{where}: vertices",
                  f"expected a bit mask (0b11) or an array of vertex indices, got {_type(v)}")
    elif do == "forces":
        _need("forces" in a, f"{where}: forces", "missing")
        _num_list(a["forces"], f"{where}: forces")
    elif do == "motion":
        mode = a.get("mode", "rates")
        _need(mode in ("rates", "local", "distances"), f"{where}: mode",
              f"expected rates, local or distances, got {mode!r}")
        key = {"rates": "rates", "local": "values", "distances": "targets"}[mode]
        _need(key in a, f"{where}: {key}", f"missing (mode {mode} takes its values in '{key}')")
        for other in ("rates", "values", "targets"):
            _need(other == key or other not in a, f"{where}: {other}", f"not used by mode {mode} (use '{key}')")
        if isinstance(a[key], Mapping) and mode == "local":
            for comp, v in a[key].items():
                _need(_is_num(v), f"{where}: {key}.{comp}", f"expected a number, got {_type(v)}")
        else:
            _num_list(a[key], f"{where}: {key}")
        _need(mode == "local" or "slot" not in a, f"{where}: slot", "only mode local takes a slot")
        if "mask" in a:
            m = a["mask"]
            _need((isinstance(m, int) and not isinstance(m, bool)) or isinstance(m, list), f"{where}: mask",
                  f"expected a bit mask or an array, got {_type(m)}")
        if "keep" in a:
            _need(isinstance(a["keep"], bool), f"{where}: keep", f"expected true or false, got {_type(a['keep'])}")
    elif do == "hold":
        _need("duration" in a, f"{where}: duration", "missing (seconds)")
    elif do == "wait":
        _need(any(k in a for k in ("state", "model", "contacts", "forces")), where,
              "give state, model, contacts or forces to wait for")
    if do in ("wait", "check"):
        if "forces" in a:
            f = a["forces"]
            _need(isinstance(f, list) and len(f) <= 3, f"{where}: forces", "expected up to 3 [min, max] pairs")
            for k, pair in enumerate(f):
                _num_list(pair, f"{where}: forces[{k}]", 2)
    if do == "check":
        if "residual_max" in a:
            _need(_is_num(a["residual_max"]), f"{where}: residual_max", "expected a number (N)")
        if "fault" in a:
            _need(isinstance(a["fault"], str), f"{where}: fault", "expected a fault name")
    if do == "say":
        _need(isinstance(a.get("text"), str), f"{where}: text", "expected a string")
    if do == "program":
        segs = a.get("segments")
        _need(isinstance(segs, list) and 1 <= len(segs) <= programmod.MAX_SEGMENTS, f"{where}: segments",
              f"expected 1..{programmod.MAX_SEGMENTS} [[step.segments]] tables")
        try:
            checked = [programmod.segment(seg, f"segments[{i}]") for i, seg in enumerate(segs)]
        except busmod.FieldError as exc:
            raise TaskError(f"{where}: {exc}") from None
        try:
            db = busmod.load_dbc()
        except busmod.SeamctlError:
            db = None   # no DBC here: the run reports that; the frames are checked when sent
        if db is not None:
            try:   # JUMP targets, axes, masks: before any step runs
                programmod.frames(db, checked, "segments")
            except busmod.FieldError as exc:
                raise TaskError(f"{where}: {exc}") from None


def _key_path(doc: Any, path: tuple[Any, ...]) -> str:
    """A key path of a task document as the messages of :func:`parse` name it:
    ``step 2 (configure): forces[1]``, ``task.timeout``."""
    head, rest = "", list(path)
    if len(rest) >= 2 and rest[0] == "step" and isinstance(rest[1], int):
        st = doc["step"][rest[1]]
        head = f"step {rest[1] + 1}" + (f" ({st['do']})" if isinstance(st, Mapping) and "do" in st else "")
        rest = rest[2:]
    tail = ""
    for k in rest:
        tail += f"[{k}]" if isinstance(k, int) else (f".{k}" if tail else str(k))
    return f"{head}: {tail}" if head and tail else head or tail


def load(path: str | Path) -> Task:
    """Read and validate a task file (TOML; ``.json``: JSON). TaskError
    names the file, the line (syntax) or the step and key."""
    p = Path(path)
    try:
        text = cliargs.read_input(str(p))
    except cliargs.InputFileError as exc:
        raise TaskError(str(exc)) from None
    try:
        if p.suffix.lower() == ".json":
            doc = json.loads(text, parse_float=cliargs.checked_float)
        else:
            doc = tomllib.loads(text, parse_float=cliargs.checked_float)
    except json.JSONDecodeError as exc:
        raise TaskError(f"{p}:{exc.lineno}: invalid JSON: {exc.msg}") from None
    except tomllib.TOMLDecodeError as exc:
        raise TaskError(f"{p}: invalid TOML: {exc}") from None
    except RecursionError:
        raise TaskError(f"{p}: nested too deeply (a task file is a table of steps)") from None
    except ValueError as exc:   # e.g. an integer literal longer than Python's digit limit
        raise TaskError(f"{p}: invalid {'JSON' if p.suffix.lower() == '.json' else 'TOML'}: {exc}") from None
    bad = cliargs.checked_number(doc)
    if bad is not None:
        raise TaskError(f"{p}: {_key_path(doc, bad[0])}: {bad[1]}")
    return parse(doc, str(p))


# ---- running ----------------------------------------------------------------------------


def _fmt_status(st: Any) -> str:
    if st is None:
        return "no status yet"
    f = ", ".join(f"{st.forces[k]:.2f}" for k in range(max(1, st.model))) if st.model else "-"
    return f"{st.state} model {st.model} forces {f} N residual {st.residual:.2f} N"


def _show(key: str, value: Any) -> str:
    """A step value for the progress line (bit masks in binary)."""
    if key in ("vertices", "mask", "contacts") and isinstance(value, int) and not isinstance(value, bool):
        return f"0b{value:b}"
    if key == "segments" and isinstance(value, list):
        return f"{len(value)} segments"
    return str(value)


class Runner:
    """Executes a Task on a Controller, printing progress lines to `out`."""

    def __init__(self, ctl: Any, task: Task, out: IO[str], *, progress_every: float = 1.0,
                 dry_run: bool = False) -> None:
        self.ctl = ctl
        self.task = task
        self.out = out
        self.every = progress_every
        self.dry = dry_run
        self._out_lock = threading.Lock()
        self._segment: int | None = None

    def say(self, text: str) -> None:
        with self._out_lock:
            self.out.write(text + "\n")
            self.out.flush()

    def _on_status(self, st: Any) -> None:
        """Each program segment transition as it happens (the Controller's
        receive thread calls this with every CTRL_STATUS)."""
        seg = getattr(st, "segment", None)
        if seg == self._segment:
            return
        old, self._segment = self._segment, seg
        why = programmod.describe_event(self.ctl.db, st.segment_event) if old is not None else "contact"
        if seg is None:
            self.say(f"    program: segment {old} done ({why}), now {st.state}")
        else:
            self.say(f"    program: segment {'-' if old is None else old} -> {seg} ({why}), "
                     f"cycle {st.cycle}: {_fmt_status(st)}")

    def _wait_state(self, step: Step, state: str, timeout: float) -> None:
        if self.dry:
            self.say(f"    (dry run: would wait up to {timeout:g} s for state {state})")
            return
        t0 = time.monotonic()
        st = self.ctl.wait_for(state=state, timeout=timeout)
        self.say(f"    {state} after {time.monotonic() - t0:.2f} s: {_fmt_status(st)}")

    def _hold(self, seconds: float, what: str) -> None:
        if self.dry:
            self.say(f"    (dry run: would hold {seconds:g} s)")
            return

        def progress(elapsed: float, st: Any) -> None:
            self.say(f"    {what} {elapsed:5.1f}/{seconds:g} s: {_fmt_status(st)}")
        self.ctl.wait(seconds, progress=progress if seconds >= 2 * self.every else None, every=self.every)

    def step(self, s: Step) -> None:
        a = s.args
        ctl = self.ctl
        timeout = float(a.get("timeout", self.task.timeout))
        if s.do in _COMMANDS:
            getattr(ctl, s.do)()
            if "wait" in a:
                self._wait_state(s, str(a["wait"]).upper(), timeout)
        elif s.do == "configure":
            kwargs = {k: a[k] for k in _CONFIGURE_KEYS if k in a}
            ctl.configure(**kwargs)
        elif s.do == "forces":
            ctl.set_forces(a["forces"])
        elif s.do == "program":
            ctl.load_program(a["segments"])
        elif s.do == "motion":
            mode = a.get("mode", "rates")
            slot = int(a.get("slot", 0))
            if mode == "rates":
                frame = ctl.set_motion(a["rates"], a.get("mask"))
            elif mode == "local":
                frame = ctl.set_local(slot, a.get("mask"), a["values"])
            else:
                frame = ctl.set_distances(a["targets"], a.get("mask"))
            if "duration" in a:
                self._hold(float(a["duration"]), "motion")
                if mode != "distances" and not a.get("keep", False):
                    mask = int(ctl.db.decode_message(frame.arbitration_id, frame.data)["mask"])
                    if mode == "rates":
                        ctl.set_motion([0.0] * 6, mask)
                    else:
                        ctl.set_local(slot, mask, [0.0] * 6)
                    self.say("    motion set to zero")
        elif s.do == "wait":
            what = ", ".join(f"{k} {_show(k, a[k])}" for k in ("state", "model", "contacts", "forces") if k in a)
            if self.dry:
                self.say(f"    (dry run: would wait up to {timeout:g} s for {what})")
                return
            state = str(a["state"]).upper() if "state" in a else None
            ranges = a.get("forces", [])

            def pred(st: Any) -> bool:
                return ((state is None or st.state == state) and ("model" not in a or st.model == a["model"])
                        and ("contacts" not in a or st.contacts == a["contacts"])
                        and all(lo <= st.forces[k] <= hi for k, (lo, hi) in enumerate(ranges)))
            t0 = time.monotonic()
            st = ctl.wait_until(pred, timeout, what, raise_on_fault=state != "FAULT")
            self.say(f"    {what} after {time.monotonic() - t0:.2f} s: {_fmt_status(st)}")
        elif s.do == "hold":
            self._hold(float(a["duration"]), "hold")
        elif s.do == "check":
            if self.dry:
                self.say("    (dry run: would check the latest status)")
                return
            self._check(s, ctl.status())
        elif s.do == "say":
            self.say(f"    {a['text']}")

    def _check(self, s: Step, st: Any) -> None:
        a = s.args
        problems = []
        if "state" in a and st.state != str(a["state"]).upper():
            problems.append(f"state {st.state}, expected {str(a['state']).upper()}")
        if "fault" in a and st.fault != str(a["fault"]).upper():
            problems.append(f"fault {st.fault}, expected {str(a['fault']).upper()}")
        if "model" in a and st.model != a["model"]:
            problems.append(f"model {st.model}, expected {a['model']}")
        if "contacts" in a and st.contacts != a["contacts"]:
            problems.append(f"contacts 0b{st.contacts:03b}, expected 0b{a['contacts']:03b}")
        for k, (lo, hi) in enumerate(a.get("forces", [])):
            if not lo <= st.forces[k] <= hi:
                problems.append(f"force of slot {k} {st.forces[k]:.2f} N outside [{lo:g}, {hi:g}] N")
        if "residual_max" in a and st.residual > a["residual_max"]:
            problems.append(f"residual {st.residual:.2f} N above {a['residual_max']:g} N")
        if problems:
            raise CheckFailed("; ".join(problems))
        self.say(f"    check ok: {_fmt_status(st)}")

    def run(self) -> None:
        n = len(self.task.steps)
        t_start = time.monotonic()
        self.say(f"seamctl run: {self.task.name}: {n} steps" + (" (dry run)" if self.dry else ""))
        listening = not self.dry and hasattr(self.ctl, "add_status_listener")
        if listening:
            self.ctl.add_status_listener(self._on_status)
        try:
            self._run_steps(n, t_start)
        finally:
            if listening:
                self.ctl.remove_status_listener(self._on_status)
        self.say(f"seamctl run: {self.task.name}: done in {time.monotonic() - t_start:.1f} s")

    def _run_steps(self, n: int, t_start: float) -> None:
        for s in self.task.steps:
            desc = ", ".join(f"{k} = {_show(k, v)}" for k, v in s.args.items())
            self.say(f"[{s.index}/{n}] {s.do}" + (f": {desc}" if desc else "")
                     + f"  (t = {time.monotonic() - t_start:.1f} s)")
            try:
                self.step(s)
            except busmod.FieldError as exc:
                raise TaskError(f"{self.task.path}: {s.label()}: {exc}") from exc
            except busmod.SeamctlError as exc:
                exc.args = (f"{self.task.path}: {s.label()}: {exc}",)
                raise


def execute(task: Task, ctl: Any, out: IO[str] | None = None, *, dry_run: bool = False,
            progress_every: float = 1.0) -> None:
    """Run `task` on `ctl`; raises ControllerFault, Timeout, CheckFailed,
    TaskError (a value the API refused: the text names file, step, key)."""
    Runner(ctl, task, out or sys.stdout, progress_every=progress_every, dry_run=dry_run).run()


def run_script(path: str, ctl: Any, argv: Sequence[str]) -> None:
    """Execute the Python script `path` as ``__main__`` with `ctl` and
    ``seamctl`` in its globals, `args` its extra arguments."""
    import seamctl
    code_text = Path(path).read_text(encoding="utf-8")
    code = compile(code_text, path, "exec")
    old_argv = sys.argv
    sys.argv = [path, *argv]
    try:
        exec(code, {"__name__": "__main__", "__file__": path, "seamctl": seamctl, "ctl": ctl,
                    "args": list(argv)})
    finally:
        sys.argv = old_argv


# ---- the command line ------------------------------------------------------------------------

DESCRIPTION = """\
Run a task file or a Python script against seamctl-controller on the bus.

A task file (.task or .toml: TOML; .json: JSON) is a list of steps:

  [task]                       name, description, channel, interface, timeout (s)
  [[step]] do = "reset"        also arm, start, stop, retract, abort; optional
                               wait = "STATE" and timeout = S after the command
  [[step]] do = "configure"    model, vertices, base_i, normals, forces,
                               approach_dir, approach_speed, travel_max,
                               force_max, speed_max, motion_mode
  [[step]] do = "forces"       forces = [f1, f2, f3]               (TASK_FORCE)
  [[step]] do = "motion"       rates = [...] | mode = "local", slot, mask,
                               values | mode = "distances", targets; mask;
                               duration = S (hold, then zero), keep = true
  [[step]] do = "wait"         state, model, contacts, timeout, forces =
                               [[min, max], ...] (wait for settled forces)
  [[step]] do = "hold"         duration = S (watching for faults)
  [[step]] do = "check"        state, model, contacts, fault, residual_max,
                               forces = [[min, max], ...]
  [[step]] do = "say"          text = "..."

The whole file is checked before anything is sent. A Python script (.py) runs
as __main__ with `seamctl` importable and `ctl` a connected
seamctl.Controller; extra arguments after the script are in `args` and
sys.argv. Progress lines (each step, and every second of long holds) go to
stdout. Ctrl-C or SIGTERM sends ABORT (--on-interrupt) and exits 130.
docs/tools.md describes the format and the API."""

EPILOG = """\
examples:
  seamctl run tools/examples/vgroove.task --can vcan0
  seamctl run tools/examples/plane.task --dry-run
  seamctl run tools/examples/vgroove_stream.py --can vcan0 -- --speed 0.005 --cycles 1
  tools/vbus/vbus -- seamctl run tools/examples/corner.task

exit status: 0 done; 1 the bus cannot be opened; 2 a malformed task file or
a value out of range (the message names file, step and key); 3 the
controller faulted (the reason is printed); 4 a wait timed out or the
controller went silent; 5 a check step failed; 130 interrupted."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser("run", help="run a task file (TOML/JSON steps) or a Python script",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("script", metavar="SCRIPT", help="a task file (.task .toml .json) or a Python script (.py)")
    cliargs.add_bus_arguments(p)
    cliargs.add_key_argument(p)
    p.add_argument("--dry-run", action="store_true",
                   help="check the task file and encode every frame, without a bus or waits")
    p.add_argument("--progress", type=cliargs.seconds(), default=1.0, metavar="S",
                   help="progress line every S seconds of a long hold (default 1)")
    p.add_argument("--on-interrupt", choices=("abort", "stop", "none"), default="abort",
                   help="what to send on Ctrl-C / SIGTERM (default abort: stop at once, latched)")
    p.add_argument("--heartbeat", type=cliargs.seconds(), default=2.0, metavar="S",
                   help="fail when no CTRL_STATUS arrives for S seconds while waiting (default 2)")
    p.add_argument("--dbc", metavar="FILE", help="the DBC (default: the repository's)")
    # arguments after `--` go to a Python script (cli.main passes them as args.args)
    p.set_defaults(func=run_cli, extra_args=True)


def prepare(script: str, extra: Sequence[str]) -> Task | None:
    """Check `script` before anything is sent: a task file is loaded and
    validated (returns the Task), a Python script (``.py``, returns None)
    compiled. Raises TaskError naming the file (and line, step, key)."""
    if script.lower().endswith(".py"):
        if not Path(script).is_file():
            raise TaskError(f"{script}: no such file")
        try:
            compile(cliargs.read_input(script), script, "exec")
        except SyntaxError as exc:
            raise TaskError(f"{script}:{exc.lineno}: {exc.msg}") from None
        except cliargs.InputFileError as exc:
            raise TaskError(str(exc)) from None
        return None
    if extra:
        raise TaskError(f"{script}: a task file takes no extra arguments ({' '.join(extra)})")
    return load(script)


def run_on(ctl: Any, script: str, task: Task | None, extra: Sequence[str] = (), *, dry_run: bool = False,
           progress: float = 1.0, on_interrupt: str = "abort", prog: str = "seamctl run",
           err: IO[str] | None = None) -> int:
    """Run the prepared `script` (`task` from :func:`prepare`) on the
    connected `ctl`, reporting errors as one line on `err`; returns the exit
    status (docs/tools.md). SIGTERM is taken as an interrupt while it runs
    (in the main thread); `on_interrupt` (abort, stop, none) is sent then.
    Closes `ctl`."""
    from seamctl import api
    err = err or sys.stderr
    previous = None
    if threading.current_thread() is threading.main_thread():
        def on_term(signum: int, _frame: Any) -> None:
            raise KeyboardInterrupt
        previous = signal.signal(signal.SIGTERM, on_term)
    code = 0
    try:
        if task is None:
            run_script(script, ctl, extra)
        else:
            execute(task, ctl, sys.stdout, dry_run=dry_run, progress_every=progress)
    except KeyboardInterrupt:
        if on_interrupt != "none":
            try:
                getattr(ctl, on_interrupt)()
                print(f"{prog}: interrupted: sent {on_interrupt.upper()}", file=err)
            except busmod.SeamctlError as exc:
                print(f"{prog}: interrupted; could not send {on_interrupt.upper()}: {exc}", file=err)
        else:
            print(f"{prog}: interrupted", file=err)
        code = EXIT_INTERRUPTED
    except api.ControllerFault as exc:
        print(f"{prog}: {exc}", file=err)
        code = EXIT_FAULT
    except api.Timeout as exc:
        print(f"{prog}: {exc}", file=err)
        code = EXIT_TIMEOUT
    except CheckFailed as exc:
        print(f"{prog}: check failed: {exc}", file=err)
        code = EXIT_CHECK
    except (TaskError, busmod.FieldError, api.CommandError) as exc:
        print(f"{prog}: {exc}", file=err)
        code = EXIT_TASK_ERROR
    except busmod.BusError as exc:
        print(f"{prog}: {exc}", file=err)
        code = EXIT_ENV
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        ctl.close()
    return code


def run_cli(args: Any) -> int:
    from seamctl import api
    err = sys.stderr
    script = args.script
    extra = list(getattr(args, "args", None) or [])
    if extra and extra[0] == "--":
        extra = extra[1:]
    try:
        task = prepare(script, extra)
    except TaskError as exc:
        print(f"seamctl run: {exc}", file=err)
        return EXIT_TASK_ERROR
    if args.dry_run and task is None:
        print(f"seamctl run: {script}: compiles; a Python script cannot be dry-run", file=err)
        return 0
    try:
        if args.dry_run:
            cfg: dict[str, Any] = {"channel": f"seamctl-dry-run-{id(args)}", "interface": "virtual"}
        else:
            cfg = cliargs.bus_config(args, {"channel": task.channel, "interface": task.interface} if task else None)
        if args.dry_run:
            # no controller to authenticate for: every frame is signed with a key of this run only
            ctl = api.connect(dbc=args.dbc, heartbeat_timeout=args.heartbeat, keys=False, **cfg)
            ctl.signer = secoc.Signer(secrets.token_bytes(secoc.KEY_LEN), ctl.db)
            ctl.signer.epoch = 0
        else:
            ctl = api.connect(dbc=args.dbc, heartbeat_timeout=args.heartbeat, keys=args.keys, **cfg)
    except secoc.KeyFileError as exc:
        print(f"seamctl run: {exc}", file=err)
        return cliargs.EXIT_USAGE
    except (busmod.BusError, busmod.DbcError) as exc:
        print(f"seamctl run: {exc}", file=err)
        return EXIT_ENV
    return run_on(ctl, script, task, extra, dry_run=args.dry_run, progress=args.progress,
                  on_interrupt=args.on_interrupt)
