"""A rogue node for the acceptance test of issue #15 (docs/security.md).

A process on the bus that knows the DBC and the public E2E CRC, and has no
key. It listens to the bus (kernel filters: JOINT_CMD and the TASK_*
frames) to learn the current alive counters and freshness values, then runs
one attack and exits, or (``--serve``) runs one attack per line of stdin
(each answered by a line on stdout) until stdin ends, so that Python starts
only once (seconds in the microVM)::

    rogue.py --attack commands --report rogue.jsonl      # inside tools/vbus/vbus

Attacks (every frame has a valid CRC and, for forgeries, the next counter
and freshness value after the last authentic one it heard, with a tag of
random bytes: the best a node without the key can do):

- ``commands``: TASK_CMD RESET, CLEAR_DIAG, STOP and ARM to the controller;
- ``task``: TASK_MOTION (1 m/s or rad/s on every rate) and TASK_FORCE (300 N);
- ``joint_cmd``: JOINT_CMD (joint 1 at 1 rad/s) straight to the drives;
- ``replay``: the last authentic TASK_* frame and JOINT_CMD frames it heard,
  sent again byte for byte;
- ``flood``: TASK_MOTION forgeries back to back.

Each run appends one JSON line to ``--report``: the attack, and per target
("controller" or "drives") the frames sent and the reason the receiver must
give (``MAC`` or ``FRESHNESS``); one line on stderr says the same. Exit
status 0 when every frame went out, 1 when the bus refused one or nothing
authentic was heard for a replay, 2 on bad usage.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import can  # noqa: E402

from seamctl import bus as busmod  # noqa: E402
from seamctl import secoc  # noqa: E402

ATTACKS = ("commands", "task", "joint_cmd", "replay", "flood")
#: JOINT_CMD frames per joint_cmd or replay attack (to the drives, which keep no reject window)
JOINT_CMD_FRAMES = 20
#: forged TASK_MOTION frames in a flood
FLOOD_FRAMES = 50
#: a kernel filter that passes nothing (ID 0x7FF is not in the DBC)
NOTHING = [{"can_id": 0x7FF, "can_mask": 0x7FF}]
#: how far past the freshness heard a forgery claims to be (ahead of any frame the sender makes meanwhile)
FV_AHEAD = 100000


class Rogue:
    """The bus, the DBC and what was heard: the last authentic frame per ID."""

    def __init__(self, channel: str) -> None:
        self.db = busmod.load_dbc()
        self.ids = {m.name: m.frame_id for m in self.db.messages}
        self.bus = can.Bus(interface="socketcan", channel=channel, fd=True, can_filters=NOTHING)
        self.heard: dict[int, list[bytes]] = {}

    def listen(self, seconds: float, want: set[int] | None = None, *, also: tuple[str, ...] = ()) -> None:
        """Record the TASK_* frames (and the messages `also`) for `seconds`,
        or until one of each ID in `want` was heard. Between two listens the
        socket receives nothing (kernel filter), so no backlog builds up."""
        ids = [i for n, i in self.ids.items() if n.startswith("TASK_") or n in also]
        self.bus.set_filters([{"can_id": i, "can_mask": 0x7FF} for i in ids])
        try:
            self._listen(seconds, want)
        finally:
            self.bus.set_filters(NOTHING)

    def _listen(self, seconds: float, want: set[int] | None) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            msg = self.bus.recv(timeout=0.05)
            if msg is None or msg.is_error_frame:
                continue
            frames = self.heard.setdefault(msg.arbitration_id, [])
            frames.append(bytes(msg.data))
            del frames[:-JOINT_CMD_FRAMES]
            if want is not None and want <= set(self.heard):
                return

    def last(self, name: str, signal: str) -> int:
        """`signal` of the last frame of `name` heard (0 before any)."""
        frames = self.heard.get(self.ids[name])
        if not frames:
            return 0
        return int(self.db.decode_message(self.ids[name], frames[-1], decode_choices=False)[signal])

    def _fv_heard(self, name: str) -> int:
        """The largest freshness value heard on `name`'s link (the operator
        signs all TASK_* frames from one counter; JOINT_CMD is the other link)."""
        names = ["JOINT_CMD"] if name == "JOINT_CMD" else [n for n in self.ids if n.startswith("TASK_")]
        return max([self.last(n, "fv") for n in names if self.heard.get(self.ids[n])] or [0])

    def forge(self, name: str, signals: dict[str, Any], offset: int = 1) -> bytes:
        """A frame of message `name`: `signals`, the next alive counter
        (+`offset`), a freshness value FV_AHEAD (+`offset`) past the largest
        heard on its link (fresh, so the receiver must judge the tag), a
        random tag, a valid CRC."""
        msg = self.db.get_message_by_name(name)
        full = {s.name: 0 for s in msg.signals}
        full.update(signals)
        full["counter"] = (self.last(name, "counter") + offset) & 0xFF
        full["fv"] = min(self._fv_heard(name) + FV_AHEAD + offset, 0xFFFFFFFF)
        data = bytearray(msg.encode(full, scaling=True, strict=True))
        where = secoc.layout(self.db, msg.frame_id)
        assert where is not None
        data[where[1]:where[1] + secoc.TAG_LEN] = os.urandom(secoc.TAG_LEN)
        return busmod.seal(msg.frame_id, data)

    def send(self, frame_id: int, data: bytes) -> None:
        self.bus.send(can.Message(arbitration_id=frame_id, data=data, is_fd=True, bitrate_switch=True,
                                  is_extended_id=False), timeout=1.0)


def attack(r: Rogue, name: str) -> dict[str, Any]:
    """Run attack `name`; its report (see the module doc)."""
    sent: list[dict[str, Any]] = []

    def out(msg: str, frames: list[bytes], to: str, expect: str, gap_s: float = 0.0) -> None:
        for data in frames:
            r.send(r.ids[msg], data)
            if gap_s:
                time.sleep(gap_s)
        sent.append({"message": msg, "id": r.ids[msg], "frames": len(frames), "to": to, "expect": expect})

    if name == "commands":
        r.listen(3.0, {r.ids["TASK_CMD"]})
        for k, c in enumerate(("RESET", "CLEAR_DIAG", "STOP", "ARM")):
            cmd = busmod.choice_code(r.db, "TASK_CMD", "command", c)
            out("TASK_CMD", [r.forge("TASK_CMD", {"command": cmd}, offset=1 + k)], "controller", "MAC", 0.02)
    elif name == "task":
        r.listen(3.0, {r.ids["TASK_CMD"]})
        out("TASK_MOTION", [r.forge("TASK_MOTION", {"mode": 0, "mask": 63, **{f"v{i}": 1.0 for i in range(1, 7)}})],
            "controller", "MAC", 0.02)
        out("TASK_FORCE", [r.forge("TASK_FORCE", {"f1": 300.0, "f2": 300.0, "f3": 300.0})], "controller", "MAC", 0.02)
    elif name == "joint_cmd":
        r.listen(3.0, {r.ids["JOINT_CMD"], r.ids["TASK_CMD"]}, also=("JOINT_CMD",))
        step = r.last("JOINT_CMD", "step")
        frames = [r.forge("JOINT_CMD", {"qd1": 1.0, "mode": 1, "step": (step + k) & 0xFFFF}, offset=1 + k)
                  for k in range(JOINT_CMD_FRAMES)]
        out("JOINT_CMD", frames, "drives", "MAC", 0.001)
    elif name == "replay":
        task_ids = [r.ids[n] for n in ("TASK_MOTION", "TASK_CMD")]
        r.listen(3.0, {r.ids["JOINT_CMD"], task_ids[1]}, also=("JOINT_CMD",))
        r.listen(0.5, also=("JOINT_CMD",))  # a few more JOINT_CMD frames
        for n, i in zip(("TASK_MOTION", "TASK_CMD"), task_ids):
            if r.heard.get(i):
                out(n, [r.heard[i][-1]], "controller", "FRESHNESS", 0.02)
                break
        else:
            raise RuntimeError("no authentic TASK_MOTION or TASK_CMD heard to replay")
        old = r.heard.get(r.ids["JOINT_CMD"], [])
        if not old:
            raise RuntimeError("no authentic JOINT_CMD heard to replay")
        out("JOINT_CMD", old[:JOINT_CMD_FRAMES], "drives", "FRESHNESS", 0.001)
    elif name == "flood":
        r.listen(3.0, {r.ids["TASK_CMD"]})
        frames = [r.forge("TASK_MOTION", {"mode": 0, "mask": 63, "v1": 1.0}, offset=1 + k) for k in range(FLOOD_FRAMES)]
        out("TASK_MOTION", frames, "controller", "MAC")
    return {"attack": name, "t_wall": round(time.time(), 4), "sent": sent}


def run_one(r: Rogue, name: str, report: str) -> tuple[int, str]:
    """One attack, its line appended to `report`; (exit status, the line for the user)."""
    try:
        rep = attack(r, name)
    except (RuntimeError, can.CanError, OSError) as exc:
        return 1, f"rogue: {name}: {exc}"
    with open(report, "a") as f:
        f.write(json.dumps(rep) + "\n")
    totals: dict[tuple[str, str], int] = {}
    for x in rep["sent"]:
        totals[(x["message"], x["to"])] = totals.get((x["message"], x["to"]), 0) + int(x["frames"])
    return 0, "rogue: %s: %s" % (name, ", ".join(f"{n} x {msg} to the {to}" for (msg, to), n in totals.items()))


def main() -> int:
    ap = argparse.ArgumentParser(description="A rogue node without the keys (issue #15's acceptance test).")
    how = ap.add_mutually_exclusive_group(required=True)
    how.add_argument("--attack", choices=ATTACKS, help="run this attack and exit")
    how.add_argument("--serve", action="store_true",
                     help="print 'ready', then run the attack named on each stdin line, answering 'ok LINE' "
                          "or 'failed LINE'")
    ap.add_argument("--channel", default="vcan0")
    ap.add_argument("--report", required=True, help="append each attack's JSON line here")
    args = ap.parse_args()
    try:
        r = Rogue(args.channel)
    except (OSError, can.CanError) as exc:
        print(f"rogue: cannot open {args.channel}: {exc}", file=sys.stderr)
        return 1
    try:
        if args.attack:
            rc, line = run_one(r, args.attack, args.report)
            print(line, file=sys.stderr)
            return rc
        print("ready", flush=True)
        for cmd in sys.stdin:
            name = cmd.strip()
            if name not in ATTACKS:
                print(f"failed rogue: unknown attack {name!r} (one of {', '.join(ATTACKS)})", flush=True)
                continue
            rc, line = run_one(r, name, args.report)
            print(("ok " if rc == 0 else "failed ") + line, flush=True)
        return 0
    finally:
        r.bus.shutdown()


if __name__ == "__main__":
    sys.exit(main())
