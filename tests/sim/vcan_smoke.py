"""Smoke run of seamctl-sim on a real (virtual) CAN FD bus.

Needs an interface vcan0 (MTU 72): run it through the microVM runner,
``make smoke-sim`` = ``tools/vbus/vbus -- .venv/bin/python tests/sim/vcan_smoke.py``.
An independent controller written with python-can and cantools (the DBC,
its own CRC-16/CCITT-FALSE) answers the simulator in lockstep, then goes
silent until the drive watchdog trips, then stops the simulator with
SIGTERM and checks that the ground-truth log is complete.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import can
import cantools

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from seamctl import secoc  # noqa: E402  (the keys and the tag of the authenticated JOINT_CMD)


def crc16_ccitt_false(data: bytes) -> int:
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def e2e_crc(frame_id: int, payload: bytes) -> int:
    return crc16_ccitt_false(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF]) + payload[:-2])


CMD_TIMEOUT_MS = 1000  # the simulator's wait for each step's command (the microVM's Python is slow)
WATCHDOG_STEPS = 10    # steps without a command after which the drives stop


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", default=str(ROOT / "build/sim/seamctl-sim"))
    ap.add_argument("--scene", default=str(ROOT / "sim/scenes/vgroove.scene"))
    ap.add_argument("--channel", default=os.environ.get("SC_CAN_IF", "vcan0"))
    ap.add_argument("--steps", type=int, default=500)
    # inside the microVM only the work tree is writable, so the log goes under build/
    ap.add_argument("--truth", default=str(ROOT / "build/sim/smoke-truth.jsonl"))
    args = ap.parse_args()

    db = cantools.database.load_file(str(ROOT / "src/protocol/seamctl.dbc"))
    cmd_msg = db.get_message_by_name("JOINT_CMD")
    keys = secoc.keygen(tempfile.mkdtemp(prefix="seamctl-keys-"))[0].parent  # this run's own keys
    os.environ["SEAMCTL_KEYS"] = str(keys)
    signer = secoc.Signer(secoc.load_key(keys, "drive"), db)  # its epoch: the drives', from DRIVE_STATUS
    bus = can.Bus(interface="socketcan", channel=args.channel, fd=True)
    sim = subprocess.Popen([args.sim, "--can", args.channel, "--scene", args.scene, "--truth", args.truth,
                            "--cmd-timeout-ms", str(CMD_TIMEOUT_MS), "--watchdog-steps", str(WATCHDOG_STEPS)])
    failures: list[str] = []
    counter = 0
    last_state = None
    first_q1 = None
    weight_fz = None
    crc_ok = 0
    try:
        answered = 0
        deadline = time.monotonic() + 60.0
        while answered < args.steps and time.monotonic() < deadline:
            msg = bus.recv(timeout=1.0)
            if msg is None:
                continue
            data = bytes(msg.data)
            if msg.arbitration_id == 0x120:
                signer.epoch = int(db.decode_message(0x120, data)["epoch"])
                continue
            if msg.arbitration_id not in (0x100, 0x110):
                continue
            if e2e_crc(msg.arbitration_id, data) != int.from_bytes(data[-2:], "little"):
                failures.append(f"bad CRC on 0x{msg.arbitration_id:x}")
                continue
            crc_ok += 1
            dec = db.decode_message(msg.arbitration_id, data)
            if msg.arbitration_id == 0x110:
                weight_fz = dec["fz"]
                continue
            last_state = dec
            if first_q1 is None:
                first_q1 = dec["q1"]
            payload = cmd_msg.encode({
                "qd1": 0.1, "qd2": 0.0, "qd3": 0.0, "qd4": 0.0, "qd5": 0.0, "qd6": 0.0,
                "step": dec["step"], "mode": 1, "counter": counter, "fv": 0, "mac": 0, "crc": 0})
            if signer.epoch is None:
                failures.append("no DRIVE_STATUS before the first JOINT_STATE")
                signer.epoch = 0
            payload = signer.sign(cmd_msg.frame_id, payload)
            if e2e_crc(cmd_msg.frame_id, payload) != int.from_bytes(payload[-2:], "little"):
                failures.append("secoc.Signer sealed JOINT_CMD with a CRC this test does not compute")
            bus.send(can.Message(arbitration_id=cmd_msg.frame_id, data=bytes(payload), is_fd=True,
                                 bitrate_switch=True, is_extended_id=False))
            counter = (counter + 1) & 0xFF
            answered += 1
        if answered < args.steps:
            failures.append(f"only {answered} steps answered")
        if last_state is None or first_q1 is None:
            failures.append("no JOINT_STATE")
        else:
            moved = last_state["q1"] - first_q1
            expect = 0.1 * (args.steps - 1) * 0.001
            if abs(moved - expect) > 2e-3:
                failures.append(f"joint 1 moved {moved:.5f} rad, expected about {expect:.5f}")
            if int(last_state["drive_status"]) != 1:
                failures.append(f"drive_status {last_state['drive_status']} while commanded")
        if weight_fz is None or abs(weight_fz - 1.2 * 9.81) > 0.5:
            failures.append(f"FT fz {weight_fz} is not the fork's weight 11.77 N")
        # go silent: the drives' watchdog must stop them after WATCHDOG_STEPS lockstep steps, each
        # waiting CMD_TIMEOUT_MS for a command; the margin is for a loaded microVM
        tripped = False
        deadline_s = WATCHDOG_STEPS * CMD_TIMEOUT_MS / 1000.0 + 20.0
        deadline = time.monotonic() + deadline_s
        while time.monotonic() < deadline and not tripped:
            msg = bus.recv(timeout=1.0)
            if msg is not None and msg.arbitration_id == 0x100:
                dec = db.decode_message(0x100, bytes(msg.data))
                tripped = (int(dec["drive_status"]) & 2) != 0
        if not tripped:
            failures.append(f"the watchdog did not trip within {deadline_s:.0f} s of silence")
    finally:
        sim.send_signal(signal.SIGTERM)
        try:
            rc = sim.wait(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            rc = -1
        bus.shutdown()
    if rc != 0:
        failures.append(f"seamctl-sim exited {rc} on SIGTERM")
    lines = Path(args.truth).read_text().splitlines()
    try:
        records = [json.loads(line) for line in lines]
    except json.JSONDecodeError as e:
        failures.append(f"truth log: a line is not complete JSON: {e}")
        records = []
    if records and "scene" not in records[0]:
        failures.append("truth log has no header")
    steps = [r["step"] for r in records[1:]]
    if steps != list(range(len(steps))) or len(steps) < args.steps:
        failures.append(f"truth log steps not 0..n: {steps[:3]}...{steps[-3:]}")
    print(f"smoke: {crc_ok} CRC-checked frames, {len(steps)} truth records, exit {rc}")
    for f in failures:
        print("FAIL:", f, file=sys.stderr)
    print(f"smoke: {0 if failures else 1} passed, {1 if failures else 0} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
