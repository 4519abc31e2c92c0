"""A fake seamctl controller for the tool tests: a thread on a python-can bus
that answers TASK_* frames with CTRL_STATUS changes as docs/controller.md
section 5 describes the state machine (the command table, ARM's task
validation, faults latched until RESET), and sends CTRL_STATUS every
`report_s` and at once on a state or fault change, and CTRL_MODEL every
`report_s`.

It is written independently of the code under test: its own CRC-16/CCITT-
FALSE (bit by bit), cantools for the layouts, its own alive-counter check.
Every frame it receives is kept in `received` (decoded, in arrival order);
E2E problems go to `e2e_errors`, so a test can assert the script sealed every
frame correctly.

Timing is in seconds of wall time, shortened for tests: the tare takes
`tare_s`, the approach `approach_s`, the retract `retract_s`.

Scenarios (`scenario=`): ``None`` the nominal task; ``"travel_limit"`` the
approach never makes contact and faults TRAVEL_LIMIT; ``"never_arm"`` the tare
never ends (ARM is taken, the state stays IDLE); ``"silent"`` sends nothing.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import can

STATES = ("IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT", "FAULT")
FAULTS = {"NONE": 0, "TRAVEL_LIMIT": 10, "CONFIG": 12, "ABORTED": 13, "COMMAND": 16, "COUNTER": 3, "CRC": 4,
          "CONDITION": 18}
COMMANDS = ("NONE", "ARM", "START", "STOP", "ABORT", "RESET", "RETRACT", "CLEAR_DIAG", "PROGRAM")
TOOL_VERTICES = 3


def crc16(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def frame_crc(frame_id: int, data: bytes) -> int:
    return crc16(bytes([frame_id & 0xFF, frame_id >> 8]) + bytes(data[:-2]))


def sealed(db: Any, name: str, counter: int, **values: float) -> can.Message:
    msg = db.get_message_by_name(name)
    sig = {s.name: 0 for s in msg.signals}
    sig.update(values)
    sig["counter"] = counter
    sig["crc"] = 0
    data = bytearray(msg.encode(sig, scaling=True, strict=True))
    crc = frame_crc(msg.frame_id, bytes(data))
    data[-2], data[-1] = crc & 0xFF, crc >> 8
    return can.Message(arbitration_id=msg.frame_id, data=bytes(data), is_fd=True, bitrate_switch=True,
                       is_extended_id=False)


class FakeController(threading.Thread):
    def __init__(self, db: Any, channel: str, *, scenario: str | None = None, tare_s: float = 0.05,
                 approach_s: float = 0.1, retract_s: float = 0.08, report_s: float = 0.01,
                 interface: str = "virtual", rx_dropped: int = 0, model_status: int = 0,
                 segment_s: float = 0.05) -> None:
        super().__init__(name="fake-controller", daemon=True)
        self.db = db
        if interface == "virtual":
            self.bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False,
                               protocol=can.CanProtocol.CAN_FD)
        else:
            self.bus = can.Bus(interface=interface, channel=channel, fd=True)
        self.scenario = scenario
        self.tare_s, self.approach_s, self.retract_s, self.report_s = tare_s, approach_s, retract_s, report_s
        self.received: list[tuple[str, dict[str, float]]] = []
        self.received_at: list[float] = []
        self.e2e_errors: list[str] = []
        self.state = "IDLE"
        self.fault = "NONE"
        self.task: dict[str, float] | None = None
        self.normals: dict[int, dict[str, float]] = {}
        self.forces = [5.0, 5.0, 5.0]
        self.motion: dict[str, float] | None = None
        self.timer: float | None = None      # when the pending transition happens
        self.taring = False
        self.start_pending = False
        self.cycle = 0
        self.rx_errors = 0
        self.rx_dropped = rx_dropped         # CTRL_STATUS.rx_dropped: what a real controller's socket lost
        self.model_status = model_status     # CTRL_MODEL.model_status: a degenerate named model
        # a program: TASK_SEGMENT per index, PROGRAM's count; in CONTACT each segment runs segment_s
        # (its first condition taken as met), then the next; after the last, RETRACT
        self.segments: dict[int, dict[str, float]] = {}
        self.program_len = 0
        self.segment: int | None = None
        self.segment_event = 0
        self.segment_s = segment_s
        self.segment_until = 0.0
        self.program_error = 0
        self.program_error_segment = 255
        self.heartbeats = 0
        self.last_counter: dict[int, int] = {}
        self.tx_counter = {"CTRL_STATUS": 0, "CTRL_MODEL": 0}
        self.reported: tuple[str, str] | None = None
        self._halt = threading.Event()
        self.lock = threading.Lock()

    # ---- helpers --------------------------------------------------------------------
    def names(self, name: str) -> list[dict[str, float]]:
        with self.lock:
            return [s for n, s in self.received if n == name]

    def latch(self, fault: str) -> None:
        if self.state != "FAULT":
            self.segment = None
            self.state = "FAULT"
            self.fault = fault
            self.taring = False
            self.timer = None

    def validate_task(self) -> bool:
        t = self.task
        if t is None:
            return False
        model, vertices = int(t["model"]), int(t["vertices"])
        slots = [v for v in range(8) if vertices >> v & 1]
        if len(slots) != model or any(v >= TOOL_VERTICES for v in slots):
            return False
        if not (t["force_max"] > 0 and t["speed_max"] > 0 and int(t["base_i"]) < 3):
            return False
        if model >= 1:
            if math.hypot(t["approach_x"], t["approach_y"], t["approach_z"]) < 0.5:
                return False
            if not (0 < t["approach_speed"] <= t["speed_max"] and t["travel_max"] > 0):
                return False
        for k, v in enumerate(slots):
            n = self.normals.get(k)
            if n is None or int(n["vertex"]) != v or abs(math.hypot(n["nx"], n["ny"], n["nz"]) - 1) > 0.1:
                return False
        if not all(self.forces[k] <= t["force_max"] for k in range(model)):
            return False
        self.program_error, self.program_error_segment = 0, 255
        if self.program_len > 16:
            self.program_error = 1
            return False
        for i in range(self.program_len):
            if i not in self.segments:
                self.program_error, self.program_error_segment = 2, i  # MISSING
                return False
        return True

    # ---- the state machine (docs/controller.md, section 5) -------------------------------
    def command(self, cmd: str) -> None:
        s = self.state
        moving = s in ("APPROACH", "CONTACT")
        if cmd == "NONE":
            self.heartbeats += 1  # the task heartbeat
            return
        if cmd == "CLEAR_DIAG":
            self.rx_errors = 0
            return
        if cmd.startswith("PROGRAM"):
            if moving or s == "RETRACT":
                self.latch("COMMAND")
            else:
                self.program_len = int(cmd.split(":")[1])
            return
        if cmd == "ABORT":
            self.latch("ABORTED")
            return
        if s == "FAULT":
            if cmd == "RESET":
                self.state, self.fault = "IDLE", "NONE"
                self.last_counter.clear()  # the counters survive RESET (CLEAR_DIAG clears them)
            return
        if cmd == "ARM":
            if s in ("IDLE", "ARMED"):
                if not self.validate_task():
                    self.latch("CONFIG")
                else:
                    self.state = "IDLE"
                    self.taring = True
                    self.start_pending = False
                    self.timer = None if self.scenario == "never_arm" else time.monotonic() + self.tare_s
            elif moving or s == "RETRACT":
                self.latch("COMMAND")
        elif cmd == "START":
            if s == "ARMED":
                self.begin_motion()
            elif s == "IDLE":
                if self.taring:
                    self.start_pending = True
                else:
                    self.latch("COMMAND")
            elif s == "RETRACT":
                self.latch("COMMAND")
        elif cmd == "STOP":
            if s == "IDLE" and self.taring:
                self.taring = False
                self.timer = None
            elif s == "ARMED":
                self.state = "IDLE"
            elif moving:
                self.begin_retract()
        elif cmd == "RETRACT":
            if moving:
                self.begin_retract()
        elif cmd == "RESET":
            if s in ("IDLE", "ARMED"):
                self.state = "IDLE"
                self.taring = False
                self.timer = None
            elif moving or s == "RETRACT":
                self.latch("COMMAND")

    def begin_motion(self) -> None:
        assert self.task is not None
        if int(self.task["model"]) == 0:
            self.state = "CONTACT"
            self.timer = None
        else:
            self.state = "APPROACH"
            self.timer = time.monotonic() + self.approach_s

    def begin_retract(self) -> None:
        self.state = "RETRACT"
        self.segment = None
        self.timer = time.monotonic() + self.retract_s

    def advance(self) -> None:
        now = time.monotonic()
        if self.state == "CONTACT" and self.segment is not None and now >= self.segment_until:
            seg = self.segments[self.segment]
            self.segment_event = int(seg["kind1"]) | int(seg["action1"]) << 6
            if int(seg["action1"]) == 0 and self.segment + 1 < self.program_len:   # NEXT
                self.segment, self.segment_until = self.segment + 1, now + self.segment_s
            elif int(seg["action1"]) == 1:                                       # JUMP
                self.segment, self.segment_until = int(seg["target1"]), now + self.segment_s
            elif int(seg["action1"]) == 3:                                       # FAULT
                self.latch("CONDITION")
            else:
                self.begin_retract()
        if self.timer is None or now < self.timer:
            return
        self.timer = None
        if self.state == "IDLE" and self.taring:
            self.taring = False
            self.state = "ARMED"
            if self.start_pending:
                self.start_pending = False
                self.begin_motion()
        elif self.state == "APPROACH":
            if self.scenario == "travel_limit":
                self.latch("TRAVEL_LIMIT")
            else:
                self.state = "CONTACT"
                if self.program_len:
                    self.segment, self.segment_until = 0, now + self.segment_s
        elif self.state == "RETRACT":
            self.state = "IDLE"

    # ---- frames ---------------------------------------------------------------------
    def take(self, msg: can.Message) -> None:
        try:
            m = self.db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            return
        if not m.name.startswith("TASK_"):
            return
        if not msg.is_fd or len(msg.data) != m.length:
            self.e2e_errors.append(f"{m.name}: FD {msg.is_fd}, {len(msg.data)} bytes")
            self.rx_errors += 1
            return
        if frame_crc(m.frame_id, msg.data) != (msg.data[-2] | msg.data[-1] << 8):
            self.e2e_errors.append(f"{m.name}: CRC")
            self.rx_errors += 1
            return
        sig = m.decode(msg.data, decode_choices=False)
        last = self.last_counter.get(m.frame_id)
        self.last_counter[m.frame_id] = int(sig["counter"])
        if last is not None and (int(sig["counter"]) - last) % 256 != 1:
            self.e2e_errors.append(f"{m.name}: counter {last} -> {int(sig['counter'])}")
            if int(sig["counter"]) == last:
                return
        with self.lock:
            self.received.append((m.name, sig))
            self.received_at.append(time.monotonic())
        if m.name == "TASK_CMD":
            name = COMMANDS[int(sig["command"])]
            self.command(f"PROGRAM:{int(sig['arg'])}" if name == "PROGRAM" else name)
        elif m.name in ("TASK_CONFIG", "TASK_NORMAL"):
            if self.state in ("APPROACH", "CONTACT", "RETRACT"):
                return  # refused while moving
            if self.state == "ARMED":
                self.state = "IDLE"
            if m.name == "TASK_CONFIG":
                self.task = sig
                self.normals.clear()
                self.motion = None
                self.segments.clear()
                self.program_len = 0
            else:
                self.normals[int(sig["slot"])] = sig
        elif m.name == "TASK_FORCE":
            self.forces = [sig["f1"], sig["f2"], sig["f3"]]
            if self.task is not None and self.state != "IDLE" and any(f > self.task["force_max"] for f in self.forces):
                self.latch("CONFIG")
        elif m.name == "TASK_MOTION":
            if int(sig["segment"]) == 0:
                self.motion = sig
        elif m.name == "TASK_SEGMENT":
            if self.state not in ("APPROACH", "CONTACT", "RETRACT"):
                self.segments[int(sig["index"])] = sig

    def send_status(self) -> None:
        model = int(self.task["model"]) if self.task and self.state == "CONTACT" else 0
        contacts = (1 << model) - 1
        f = [self.forces[k] if contacts >> k & 1 else 0.0 for k in range(3)]
        self.bus.send(sealed(self.db, "CTRL_STATUS", self.tx_counter["CTRL_STATUS"],
                             state=STATES.index(self.state), model=model, fault=FAULTS[self.fault],
                             contacts=contacts, f1=f[0], f2=f[1], f3=f[2], residual=0.1, cycle=self.cycle,
                             rx_errors=self.rx_errors, stale=0, late=0, exec_us=2.5, travel=0.001,
                             rx_dropped=self.rx_dropped,
                             segment=255 if self.segment is None else self.segment,
                             segment_event=self.segment_event))
        self.tx_counter["CTRL_STATUS"] = (self.tx_counter["CTRL_STATUS"] + 1) % 256
        self.reported = (self.state, self.fault)

    def send_model(self) -> None:
        rates = {f"qd{i}": (self.motion[f"v{i}"] if self.motion else 0.0) for i in range(1, 7)}
        norms: dict[str, float] = {}
        for k in range(3):
            n = self.normals.get(k)
            for ax in "xyz":
                norms[f"n{k + 1}{ax}"] = n[f"n{ax}"] if n else 0.0
        self.bus.send(sealed(self.db, "CTRL_MODEL", self.tx_counter["CTRL_MODEL"], sigma=1.5708, d1=0.01, d2=0.012,
                             fsp1=self.forces[0], fsp2=self.forces[1], fsp3=self.forces[2],
                             model_status=self.model_status, program_error=self.program_error,
                             program_error_segment=self.program_error_segment, **rates, **norms))
        self.tx_counter["CTRL_MODEL"] = (self.tx_counter["CTRL_MODEL"] + 1) % 256

    def run(self) -> None:
        next_report = time.monotonic()
        while not self._halt.is_set():
            msg = self.bus.recv(timeout=0.001)
            if msg is not None:
                self.take(msg)
            self.advance()
            self.cycle += 1
            if self.scenario == "silent":
                continue
            now = time.monotonic()
            if self.reported != (self.state, self.fault):
                self.send_status()
            if now >= next_report:
                next_report = now + self.report_s
                self.send_status()
                self.send_model()

    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=2)
        self.bus.shutdown()
