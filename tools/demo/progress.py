"""Progress lines of the closed-loop runs (``make demo``, ``make test-integration``).

One line per phase of a scenario, plus one every :data:`INTERVAL_S` of wall
time while a phase lasts, each flushed at once::

    progress: vgroove_demo 1/1 | slide | sim 6.30 s | 212 steps/s | ~44 s left

- the scenario and its place in its group (one group per microVM);
- the phase: ``start``, ``approach``, ``contact made``, then the task
  phase's label while in contact (``settle``, ``slide``, ``roll_up``, ...),
  ``retract``, ``idle``, ``fault REASON``; ``done``/``FAILED`` at the end.
  ``boot`` and ``metrics`` come from the host side (:func:`line`);
- simulated time: CTRL_STATUS.cycle x 1 ms (lockstep: one controller
  cycle is one simulator step);
- steps/s: simulator steps per second of wall time over the last
  :data:`WINDOW_S`;
- time left in the group, estimated from the plan: the simulated steps
  still to come (this scenario's ``Scenario.sim_seconds`` less the steps
  done, plus every later scenario's) at this scenario's mean steps/s
  since its first step (steadier than the last window on a loaded
  machine); once a scenario of the group has finished, the later ones are
  counted at the finished scenarios' overall rate (steps / wall time,
  start and stop included). The host's analysis afterwards is not counted.

:class:`Progress` formats and rate-limits; it reads only the clock it is
given. :class:`Watcher` feeds it from the task script: a thread that reads
the Controller's latest CTRL_STATUS (a plain attribute, no lock, no bus
access) and the phase the script is in, so a blocked output stream holds
back nothing but this thread.
"""

from __future__ import annotations

import math
import queue
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

PREFIX = "progress:"
#: A line at least this often while a phase lasts (s of wall time).
INTERVAL_S = 10.0
#: The steps/s is measured over this much wall time (s).
WINDOW_S = 10.0
#: Simulated time of one controller cycle (s).
CYCLE_S = 0.001


def stderr_line(text: str) -> None:
    """Write one line to stderr and flush it."""
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def fmt_left(seconds: float | None) -> str:
    """``~44 s left``, ``~2 min 05 s left``; ``left ?`` when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "left ?"
    s = int(round(max(seconds, 0.0)))
    return f"~{s} s left" if s < 60 else f"~{s // 60} min {s % 60:02d} s left"


def line(what: str, phase: str, *fields: str) -> str:
    """One progress line: ``progress: WHAT | PHASE | FIELD | ...``."""
    return " | ".join([f"{PREFIX} {what}", phase, *fields])


def phase_name(label: str | None, action: str | None, state: str | None, fault: str | None = None,
               contact_seen: bool = False) -> str:
    """What the run is doing: from the controller's state, and in contact
    from the task phase: `action` is its key (``hold``, ``motion``, ...;
    ``wait STATE`` for a wait), `label` the label of the last phase that
    has one and is not a wait."""
    if state == "FAULT":
        return f"fault {fault}" if fault and fault != "NONE" else "fault"
    if state == "APPROACH":
        return "approach"
    if state == "RETRACT":
        return "retract"
    if state in (None, "IDLE", "ARMED"):
        return "idle" if contact_seen else "start"
    if state == "CONTACT":
        if action == "wait CONTACT" or label is None:
            return "contact made"
        if action == "wait_fault":
            return "until the fault"
        return label
    return state.lower()


class Limiter:
    """At most one line per change of a key, plus one per `interval_s` of
    `clock` while the key stays the same."""

    def __init__(self, clock: Callable[[], float] = time.monotonic, interval_s: float = INTERVAL_S) -> None:
        self.clock = clock
        self.interval_s = interval_s
        self.reset()

    def reset(self) -> None:
        """Forget the last key: the next line is due whatever its key."""
        self._key: object = object()
        self._last_t = -math.inf

    def due(self, key: object = None) -> bool:
        """Whether a line is due now for `key`; if so, counts it as written."""
        now = self.clock()
        if key == self._key and now - self._last_t < self.interval_s:
            return False
        self._key, self._last_t = key, now
        return True


class Progress:
    """The progress lines of one group of scenarios run one after the other.

    `plan`: (scenario name, planned simulated seconds) in run order.
    `write` takes each line; `clock` gives wall time in seconds."""

    def __init__(self, plan: Sequence[tuple[str, float]], write: Callable[[str], None] = stderr_line, *,
                 clock: Callable[[], float] = time.monotonic, interval_s: float = INTERVAL_S,
                 window_s: float = WINDOW_S) -> None:
        self.plan = [(name, max(0, int(round(s / CYCLE_S)))) for name, s in plan]
        self.write = write
        self.clock = clock
        self.window_s = window_s
        self.limit = Limiter(clock, interval_s)
        self.index = -1
        self.lines = 0
        self._samples: deque[tuple[float, int]] = deque()
        self._cycle = 0
        self._t_start = 0.0
        self._base: tuple[float, int] | None = None
        self._done_steps = 0
        self._done_wall = 0.0
        self._contact_seen = False

    # ---- measurements ---------------------------------------------------------------------

    def rate(self) -> float | None:
        """Steps per second of wall time over the last window; None before two samples."""
        if len(self._samples) < 2:
            return None
        (t0, c0), (t1, c1) = self._samples[0], self._samples[-1]
        return (c1 - c0) / (t1 - t0) if t1 > t0 and c1 >= c0 else None

    def mean_rate(self) -> float | None:
        """Steps per second of wall time since this scenario's first step."""
        if self._base is None or not self._samples:
            return None
        (t0, c0), (t1, c1) = self._base, self._samples[-1]
        return (c1 - c0) / (t1 - t0) if t1 > t0 and c1 > c0 else None

    def left_s(self) -> float | None:
        """Estimated wall seconds left in the group (see the module doc)."""
        r = self.mean_rate()
        if r is None or self.index < 0:
            return None
        here = max(self.plan[self.index][1] - self._cycle, 0) / r
        later = sum(steps for _, steps in self.plan[self.index + 1:])
        r_later = self._done_steps / self._done_wall if self._done_steps and self._done_wall > 0 else r
        return here + later / r_later

    def _what(self) -> str:
        return f"{self.plan[self.index][0]} {self.index + 1}/{len(self.plan)}"

    def _emit(self, text: str) -> None:
        self.lines += 1
        self.write(text)

    # ---- events -----------------------------------------------------------------------------

    def begin(self, index: int) -> None:
        """Scenario `index` of the plan starts (its controller counts from 0)."""
        now = self.clock()
        self.index = index
        self._samples.clear()
        self._base = None
        self._cycle = 0
        self._t_start = now
        self._contact_seen = False
        self.limit.reset()

    def update(self, label: str | None, action: str | None, status: Any) -> str | None:
        """The task phase (`label`, `action`) and the latest CTRL_STATUS
        (anything with ``state``, ``fault``, ``cycle``; or None); emits a
        line on a change of phase, else at most one per interval. Returns
        the line written, if any."""
        now = self.clock()
        state = getattr(status, "state", None)
        if status is not None:
            self._cycle = int(status.cycle)
            self._samples.append((now, self._cycle))
            if self._base is None or self._cycle == self._base[1]:
                self._base = (now, self._cycle)   # the last moment before the cycles moved
            while len(self._samples) > 2 and now - self._samples[1][0] >= self.window_s:
                self._samples.popleft()
        phase = phase_name(label, action, state, getattr(status, "fault", None), self._contact_seen)
        self._contact_seen = self._contact_seen or state in ("CONTACT", "RETRACT")
        if not self.limit.due(phase):
            return None
        r = self.rate()
        text = line(self._what(), phase, f"sim {self._cycle * CYCLE_S:.2f} s",
                    f"{r:.0f} steps/s" if r is not None else "- steps/s", fmt_left(self.left_s()))
        self._emit(text)
        return text

    def end(self, ok: bool) -> str:
        """The scenario ended (`ok`: ran to its end); always one line."""
        now = self.clock()
        wall = now - self._t_start
        self._done_steps += self._cycle
        self._done_wall += wall
        mean = self._cycle / wall if wall > 0 else None
        text = line(self._what(), "done" if ok else "FAILED", f"sim {self._cycle * CYCLE_S:.2f} s",
                    f"{mean:.0f} steps/s mean" if mean is not None else "- steps/s", f"{wall:.1f} s wall")
        self._emit(text)
        return text


class Watcher:
    """Feeds a :class:`Progress` from a running scenario, in a thread of its own.

    `latest` returns the Controller's latest status without waiting
    (``lambda: ctl.latest``). The task script calls :meth:`phase` when it
    enters a phase and after it, which queues the event with the status of
    that moment (never blocks); the thread applies the events in order and
    looks at `latest` every `poll_s` in between."""

    def __init__(self, progress: Progress, latest: Callable[[], Any], poll_s: float = 0.2) -> None:
        self.progress = progress
        self.latest = latest
        self.poll_s = poll_s
        self._label: str | None = None
        self._action: str | None = None
        self._events: queue.SimpleQueue[tuple[str | None, str | None, Any] | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="seamctl-progress", daemon=True)
        self._thread.start()

    def phase(self, ph: dict[str, Any] | None = None) -> None:
        """The script enters task phase `ph` (None: the same one, e.g. after its wait)."""
        if ph is not None:
            key = next((k for k in ph if k not in ("label", "mask", "mode", "slot")), None)
            self._action = f"wait {ph[key]}" if key == "wait" else key
            if key != "wait":
                self._label = ph.get("label", self._label)
        self._events.put((self._label, self._action, self.latest()))

    def close(self) -> None:
        """Apply what is queued and stop the thread."""
        self._events.put(None)
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        # between events the thread polls with the phase of the last event it
        # applied, never the script's newer one (still queued): lines stay in order
        label: str | None = None
        action: str | None = None
        while True:
            try:
                ev = self._events.get(timeout=self.poll_s)
            except queue.Empty:
                if self._events.empty():   # events queued meanwhile go first
                    self.progress.update(label, action, self.latest())
                continue
            if ev is None:
                return
            label, action = ev[0], ev[1]
            self.progress.update(*ev)
