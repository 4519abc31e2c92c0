"""End to end on a real (virtual) CAN FD bus: seamctl-sim, seamctl-controller
and a task script (python-can, cantools, an independent CRC-16/CCITT-FALSE).

Needs an interface vcan0 (MTU 72): ``make e2e-ctrl`` runs it through the
microVM runner (``tools/vbus/vbus``). The script configures the V-groove task,
arms, starts, waits for the two-point contact, slides along the seam, stops,
waits for IDLE (sending the task heartbeat, TASK_CMD NONE, while it waits).
Then a second script process (the seamctl API, whose keepalive thread is the
heartbeat) starts the task again and is killed with SIGKILL in CONTACT: the
controller must stop the arm on its own (fault TASK_TIMEOUT, JOINT_CMD STOP).
Last, SIGTERM to the controller, which must send one JOINT_CMD STOP and exit
0. Exit status 0 when every check passed.
"""

from __future__ import annotations

import argparse
import math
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
from seamctl import secoc  # noqa: E402  (the keys and the tag of the authenticated TASK_* frames)
STATES = ["IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT", "FAULT"]


def crc16_ccitt_false(data: bytes) -> int:
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


class Script:
    """Sends TASK_* frames with alive counters and CRCs, reads CTRL_STATUS."""

    def __init__(self, bus: can.BusABC, db: cantools.database.Database) -> None:
        self.bus = bus
        self.db = db
        self.counters: dict[str, int] = {}
        self.status: dict | None = None
        self.cmds = 0
        self.last_cmd: dict | None = None
        self.task_seen: list[float] = []  # arrival of other scripts' TASK_CMD frames (the API's heartbeat)
        self.signer = secoc.Signer(secoc.load_key(secoc.key_dir(), "operator"), db)

    def send(self, name: str, **signals: float) -> None:
        msg = self.db.get_message_by_name(name)
        values = {s.name: 0 for s in msg.signals}
        values.update(signals)
        values["counter"] = self.counters.get(name, 0)
        self.counters[name] = (values["counter"] + 1) % 256
        values["crc"] = 0
        data = bytearray(msg.encode(values, scaling=True, strict=True))
        # SecOC: fv and the tag for the controller's epoch (CTRL_STATUS), then the CRC over all of it
        self.signer.epoch = int(self.status["epoch"]) if self.status else 0
        data = bytearray(self.signer.sign(msg.frame_id, data))
        crc = crc16_ccitt_false(bytes([msg.frame_id & 0xFF, (msg.frame_id >> 8) & 0xFF]) + bytes(data[:-2]))
        if crc != int.from_bytes(data[-2:], "little"):  # this script's own CRC against the tools'
            got = int.from_bytes(data[-2:], "little")
            raise AssertionError(f"0x{msg.frame_id:03X}: secoc.Signer sealed CRC 0x{got:04X}, expected 0x{crc:04X}")
        self.bus.send(can.Message(arbitration_id=msg.frame_id, data=bytes(data), is_fd=True,
                                  bitrate_switch=True, is_extended_id=False))

    def poll(self, seconds: float, heartbeat: bool = True) -> None:
        end = time.monotonic() + seconds
        beat = 0.0
        while time.monotonic() < end:
            if heartbeat and self.counters and time.monotonic() - beat > 0.2:
                self.send("TASK_CMD", command=0)  # NONE: the task heartbeat (task_timeout_ms)
                beat = time.monotonic()
            m = self.bus.recv(timeout=0.05)
            if m is None or m.is_error_frame:
                continue
            if m.arbitration_id == 0x200:
                self.status = self.db.decode_message(0x200, m.data, decode_choices=False)
            elif m.arbitration_id == 0x300:
                self.task_seen.append(m.timestamp)
            elif m.arbitration_id == 0x080:
                self.cmds += 1
                self.last_cmd = self.db.decode_message(0x080, m.data, decode_choices=False)

    def wait_state(self, state: str, seconds: float, heartbeat: bool = True) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.poll(0.2, heartbeat)
            if self.status is not None:
                if STATES[int(self.status["state"])] == state:
                    return True
                if STATES[int(self.status["state"])] == "FAULT" and state != "FAULT":
                    return False
        return False

    def describe(self) -> str:
        if self.status is None:
            return "no CTRL_STATUS"
        s = self.status
        return (f"state {STATES[int(s['state'])]} fault {int(s['fault'])} model {int(s['model'])} "
                f"f {s['f1']:.2f} {s['f2']:.2f} residual {s['residual']:.2f} cycle {int(s['cycle'])} "
                f"stale {int(s['stale'])} late {int(s['late'])} exec {s['exec_us']:.1f} us")


CHILD = r"""
import sys, time, math, seamctl
s = math.sqrt(0.5)
with seamctl.connect(sys.argv[1], "socketcan", heartbeat_timeout=None) as c:
    c.configure(model=2, vertices=0b11, normals=[[0, -s, s], [0, s, s]], forces=[8, 8], approach_dir=[0, 0, -1],
                approach_speed=0.02, travel_max=0.05, force_max=40, speed_max=0.05)
    c.arm()
    c.wait_for(state="ARMED", timeout=120)
    c.start()
    c.wait_for(state="CONTACT", timeout=300)
    print("CONTACT", flush=True)
    time.sleep(3600)  # alive only through the keepalive thread, until killed
"""


def kill_script(sc: Script, channel: str) -> list[str]:
    """A task script that dies in CONTACT: the arm must stop on its own."""
    child = subprocess.Popen([sys.executable, "-c", CHILD, channel], stdout=subprocess.PIPE, text=True)
    try:
        line = child.stdout.readline() if child.stdout else ""
        if line.strip() != "CONTACT":
            return [f"the API script did not reach CONTACT: {line!r}, {sc.describe()}"]
        sc.task_seen.clear()
        sc.poll(3.0, heartbeat=False)  # the keepalive alone keeps the task going
        gaps = [b - a for a, b in zip(sc.task_seen, sc.task_seen[1:])]
        print(f"API heartbeat: {len(sc.task_seen)} frames in 3 s, largest gap "
              f"{max(gaps) if gaps else float('nan'):.3f} s", flush=True)
        if sc.status is None or STATES[int(sc.status["state"])] != "CONTACT":
            return [f"the task did not survive on the API's heartbeat: {sc.describe()}"]
        child.kill()
        t0 = time.monotonic()
        if not sc.wait_state("FAULT", 120, heartbeat=False):
            return [f"no FAULT after the script was killed: {sc.describe()}"]
        print(f"killed script: FAULT after {time.monotonic() - t0:.1f} s: {sc.describe()}", flush=True)
        sc.poll(0.5, heartbeat=False)
        if int(sc.status["fault"]) != 17:  # TASK_TIMEOUT
            return [f"the fault is not TASK_TIMEOUT: {sc.describe()}"]
        if sc.last_cmd is None or int(sc.last_cmd["mode"]) != 0:
            return [f"the arm is not stopped: {sc.last_cmd}"]
        return []
    finally:
        if child.poll() is None:
            child.kill()
        child.wait(timeout=10)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", default=str(ROOT / "build/sim/seamctl-sim"))
    ap.add_argument("--ctrl", default=str(ROOT / "build/bin/seamctl-controller"))
    ap.add_argument("--channel", default=os.environ.get("SC_CAN_IF", "vcan0"))
    ap.add_argument("--log", default=str(ROOT / "build/ctrl-e2e.log"))
    args = ap.parse_args()
    keys = secoc.keygen(tempfile.mkdtemp(prefix="seamctl-keys-"))[0].parent  # this run's own keys
    os.environ["SEAMCTL_KEYS"] = str(keys)

    db = cantools.database.load_file(str(ROOT / "src/protocol/seamctl.dbc"))
    bus = can.Bus(interface="socketcan", channel=args.channel, fd=True,
                  can_filters=[{"can_id": 0x200, "can_mask": 0x7FF}, {"can_id": 0x080, "can_mask": 0x7FF},
                               {"can_id": 0x300, "can_mask": 0x7FF}])
    # lockstep: the controller steps when a pair is in; a slow (emulated) machine
    # must not turn into stale cycles, hence the long timeout
    ctrl = subprocess.Popen([args.ctrl, "--can", args.channel, "--config", str(ROOT / "config/vgroove.conf"),
                             "--timeout-us", "500000", "--log", args.log])
    time.sleep(0.5)
    sim = subprocess.Popen([args.sim, "--can", args.channel, "--scene", str(ROOT / "sim/scenes/vgroove.scene"),
                            "--cmd-timeout-ms", "500", "--quiet"])
    sc = Script(bus, db)
    failures: list[str] = []
    s = math.sqrt(0.5)
    try:
        sc.poll(1.0)
        sc.send("TASK_CMD", command=5)  # RESET: a clean start whatever came before
        sc.send("TASK_CONFIG", model=2, vertices=3, base_i=0, motion_mode=0, approach_speed=0.02,
                approach_x=0, approach_y=0, approach_z=-1, travel_max=0.05, force_max=40, speed_max=0.05)
        sc.send("TASK_NORMAL", slot=0, vertex=0, nx=0, ny=-s, nz=s)
        sc.send("TASK_NORMAL", slot=1, vertex=1, nx=0, ny=s, nz=s)
        sc.send("TASK_FORCE", f1=8, f2=8, f3=0)
        sc.send("TASK_CMD", command=1)  # ARM
        if not sc.wait_state("ARMED", 120):
            failures.append(f"not ARMED: {sc.describe()}")
        sc.send("TASK_CMD", command=2)  # START
        if not failures and not sc.wait_state("CONTACT", 300):
            failures.append(f"no CONTACT: {sc.describe()}")
        if not failures:
            sc.poll(5.0)
            print("contact:", sc.describe(), flush=True)
            sc.send("TASK_MOTION", mode=0, slot=0, mask=15, v1=0, v2=0, v3=0, v4=0.01, v5=0, v6=0)
            sc.poll(10.0)
            print("sliding:", sc.describe(), flush=True)
            st = sc.status or {}
            if STATES[int(st.get("state", 5))] != "CONTACT" or int(st.get("model", 0)) != 2:
                failures.append(f"not in two-point contact while sliding: {sc.describe()}")
            elif abs(st["f1"] - 8) > 1.5 or abs(st["f2"] - 8) > 1.5:
                failures.append(f"forces off the set-points: {sc.describe()}")
            sc.send("TASK_CMD", command=3)  # STOP
            if not sc.wait_state("IDLE", 300):
                failures.append(f"no IDLE after STOP: {sc.describe()}")
        if not failures:
            failures += kill_script(sc, args.channel)
        ctrl.send_signal(signal.SIGTERM)
        code = ctrl.wait(timeout=30)
        if code != 0:
            failures.append(f"controller exit status {code} after SIGTERM")
        sc.poll(0.5)
        if sc.last_cmd is None or int(sc.last_cmd["mode"]) != 0:
            failures.append(f"the last JOINT_CMD is not STOP: {sc.last_cmd}")
        print("commands seen:", sc.cmds, flush=True)
    finally:
        for p in (ctrl, sim):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
        bus.shutdown()
    for f in failures:
        print("FAIL:", f, file=sys.stderr)
    if not failures:
        print("vcan e2e: ok")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
