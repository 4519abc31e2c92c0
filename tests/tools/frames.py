"""Frames with known physical values for the log/decode tests: for every
DBC message, `n` frames whose signal values sweep each signal's range
(quantised to its step, so they survive encoding exactly), sealed with an
alive counter and the E2E CRC by the fake controller's independent sealer."""

from __future__ import annotations

import math
from typing import Any

from fake_controller import sealed

FRACTIONS = (0.0, 1.0, 0.5, 0.123, 0.987, 0.25, 0.75, 0.333)


def known_values(msg: Any, i: int) -> dict[str, float]:
    values: dict[str, float] = {}
    for j, s in enumerate(msg.signals):
        if s.name in ("counter", "crc", "fv", "mac"):  # set by the E2E and SecOC layers
            continue
        frac = FRACTIONS[(i + j) % len(FRACTIONS)]
        if s.scale == 1 and s.offset == 0:
            # integers, exactly (the 64-bit SecOC tag does not fit a float)
            lo_i, hi_i = int(s.minimum), int(s.maximum)
            values[s.name] = lo_i + (hi_i - lo_i) * int(frac * 1000) // 1000
            continue
        lo, hi = float(s.minimum), float(s.maximum)
        raw = math.floor((lo + (hi - lo) * frac) / s.scale + 0.5)
        v = raw * s.scale
        v = min(max(v, lo), hi)
        values[s.name] = round(v / s.scale) * s.scale
    return values


def known_frames(db: Any, n: int = 3) -> list[tuple[str, dict[str, float], Any]]:
    """[(message name, values, sealed can.Message)], interleaved by message."""
    out = []
    for i in range(n):
        for msg in db.messages:
            values = known_values(msg, i)
            out.append((msg.name, values, sealed(db, msg.name, i, **values)))
    return out
