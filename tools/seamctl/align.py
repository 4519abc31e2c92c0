"""The one rule that puts a bus log and the simulator's ground truth on a
common step axis (used by ``seamctl plot``, ``seamctl export`` and the demo's
metrics, tools/demo/metrics.py; docs/tools.md, "Aligning the truth").

The truth log counts simulator steps (``step``; simulated time ``t = step *
step_s``); the bus log has receive timestamps, and in lockstep the two clocks
differ (the simulator waits for each command). Every JOINT_CMD carries the
``step`` of the JOINT_STATE it answers, and the controller sends it first and
then, in the same cycle, CTRL_STATUS and CTRL_MODEL. So:

    a frame belongs to the step of the last JOINT_CMD at or before it
    (a JOINT_CMD to its own step); a log without JOINT_CMD uses JOINT_STATE.

Not the last JOINT_STATE: the simulator's next JOINT_STATE may be logged
between a cycle's JOINT_CMD and its reports (another node, another queue),
and the reports would then be one step late. Bus step numbers are 16 bits:
they are unwrapped along the log (a backward jump of less than half the
range stays backward), and with a truth log the wrap count is chosen so that
the log's steps fall inside the truth's steps. Truth steps between two
step-carrying frames get a bus time by linear interpolation.

Pure Python (no numpy): the export and the demo use it without the ``plot``
extra.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass, field

__all__ = ["MODULUS", "unwrap", "StepTrack"]

#: Bus step numbers wrap at this value (JOINT_STATE.step, JOINT_CMD.step are 16 bits).
MODULUS = 65536


def unwrap(steps: Sequence[float], modulus: int = MODULUS) -> list[int]:
    """Unwrap step numbers that wrap at `modulus` (a backward jump of less
    than half the modulus stays backward)."""
    out: list[int] = []
    for s in steps:
        s = int(s)
        if not out:
            out.append(s)
            continue
        prev = out[-1]
        d = (s - prev % modulus) % modulus
        if d > modulus // 2:
            d -= modulus
        out.append(prev + d)
    return out


@dataclass
class StepTrack:
    """The step-carrying frames of one bus log: their times (any monotonic
    key, e.g. receive timestamps) and unwrapped step numbers."""
    times: list[float] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)

    @classmethod
    def from_frames(cls, joint_cmd: tuple[Sequence[float], Sequence[float]],
                    joint_state: tuple[Sequence[float], Sequence[float]] = ((), ()),
                    truth_range: tuple[int, int] | None = None) -> StepTrack:
        """The track of (times, 16-bit steps) of JOINT_CMD, or of JOINT_STATE
        when the log has no JOINT_CMD. With `truth_range` (first and last
        truth step) the wrap count is chosen to fall inside it."""
        times, raw = joint_cmd if len(joint_cmd[0]) else joint_state
        steps = unwrap(raw)
        if steps and truth_range is not None:
            lo, hi = truth_range
            best, best_k = -1, 0
            probes = (steps[0], steps[len(steps) // 2], steps[-1])
            for k in range(0, max(1, (hi - steps[0]) // MODULUS + 2)):
                inside = sum(1 for s in probes if lo <= s + k * MODULUS <= hi)
                if inside > best:
                    best, best_k = inside, k
            steps = [s + best_k * MODULUS for s in steps]
        return cls(list(map(float, times)), steps)

    def __len__(self) -> int:
        return len(self.steps)

    def step_at(self, t: float) -> int | None:
        """The step of the last step-carrying frame at or before `t` (None before the first)."""
        i = bisect.bisect_right(self.times, t) - 1
        return self.steps[i] if i >= 0 else None

    def bus_times(self, steps: Sequence[int]) -> tuple[list[int], list[float]]:
        """Those of `steps` that lie within the track, and their bus times
        (linear interpolation of (step, time); a step carried by several
        frames takes the first)."""
        if len(self.steps) < 2:
            return [], []
        pairs = sorted(zip(self.steps, self.times), key=lambda p: p[0])
        ks, ts = [p[0] for p in pairs], [p[1] for p in pairs]
        sel, out = [], []
        for s in steps:
            if not ks[0] <= s <= ks[-1]:
                continue
            i = bisect.bisect_left(ks, s)
            if ks[i] == s or i == 0:
                out.append(ts[i])
            else:
                f = (s - ks[i - 1]) / (ks[i] - ks[i - 1])
                out.append(ts[i - 1] + f * (ts[i] - ts[i - 1]))
            sel.append(s)
        return sel, out
