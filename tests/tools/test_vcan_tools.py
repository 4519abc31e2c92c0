"""The bus tools on a real (virtual) SocketCAN interface, in one boot of the
tools/vbus microVM where the kernel has no SocketCAN:

    tools/vbus/vbus -- .venv/bin/python -m pytest -q tests/tools -k vcan

- `seamctl log` as a process records frames sent with python-can over
  socketcan and stops on SIGTERM; the .log keeps the FD flags and is read by
  python-can's LogReader and by `python -m cantools decode`, and
  `python -m can.player --fd` replays it onto the bus (and, where can-utils
  is installed, candump -L sees the FD frames and canplayer replays the file);
- `seamctl log --fail-on-loss` stopped (SIGSTOP) under a flood: the
  kernel's drop count (SO_RXQ_OVFL / SO_MEMINFO) is reported while it runs
  and in the summary, frames written + dropped = frames sent, the .blf left
  by SIGHUP is complete, exit 3;
- the scripting API over socketcan against the fake controller;
- `seamctl status --once` as a process;
- the closed loop (skipped when the binaries are not built): seamctl-sim and
  seamctl-controller on vcan0, `seamctl log` recording, `seamctl run
  tools/examples/vgroove.task` driving the task, then `seamctl plot` with the
  truth log. Artifacts stay in $SEAMCTL_VCAN_ARTIFACTS (default: pytest's
  tmp_path); with $SEAMCTL_VCAN_ANALYSE_ON_HOST=1 (make test-tools-vcan) the
  decoding and plotting are left to tests/tools/test_closed_loop_artifacts.py on
  the host.

Skipped with the reason when AF_CAN is unavailable or the interface
$SC_CAN_IF (default vcan0) is missing.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fake_controller import FakeController, sealed

ROOT = Path(__file__).resolve().parents[2]
IFNAME = os.environ.get("SC_CAN_IF", "vcan0")
SIM = ROOT / "build" / "sim" / "seamctl-sim"
CTRL = ROOT / "build" / "bin" / "seamctl-controller"


def _bus_reason() -> str | None:
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.close()
    except (OSError, AttributeError) as exc:
        return f"AF_CAN unsupported by this kernel ({exc}); run through tools/vbus/vbus"
    try:
        socket.if_nametoindex(IFNAME)
    except OSError:
        return f"no interface {IFNAME} (ip link add dev {IFNAME} type vcan; ip link set {IFNAME} mtu 72 up)"
    return None


REASON = _bus_reason()
pytestmark = [pytest.mark.skipif(REASON is not None, reason=REASON or ""), pytest.mark.vcan]


def seamctl_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "seamctl.cli", *args]


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "tools") + os.pathsep + e.get("PYTHONPATH", "")
    e["MPLBACKEND"] = "Agg"
    return e


def wait_file(path: Path, proc: subprocess.Popen, seconds: float = 60.0) -> None:
    end = time.monotonic() + seconds
    while not path.exists():
        assert proc.poll() is None, f"{proc.args} exited early with {proc.returncode}"
        assert time.monotonic() < end, f"{path} not created within {seconds} s"
        time.sleep(0.1)


def stop(proc: subprocess.Popen, timeout: float = 30.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


@pytest.fixture
def artifacts(tmp_path: Path) -> Path:
    d = Path(os.environ.get("SEAMCTL_VCAN_ARTIFACTS", str(tmp_path)))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _send_raw(n: int) -> None:
    """n CAN FD frames (CTRL_MODEL's ID and length, the index in the first bytes) as fast as the socket takes them."""
    import errno
    import struct
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FD_FRAMES, 1)
    s.bind((IFNAME,))
    try:
        for i in range(n):
            cf = struct.pack("=IBB2x", 0x210, 48, 0x01) + i.to_bytes(4, "little") + bytes(60)
            while True:
                try:
                    s.send(cf)
                    break
                except OSError as exc:
                    if exc.errno != errno.ENOBUFS:
                        raise
                    time.sleep(0.0005)
    finally:
        s.close()


def test_vcan_log_reports_kernel_drops(tmp_path):
    import can
    import re
    out = tmp_path / "flood.blf"
    proc = subprocess.Popen(seamctl_cmd("log", "--can", IFNAME, "-m", "CTRL_MODEL", "-o", str(out), "--fail-on-loss"),
                            env=env(), stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    try:
        first = proc.stderr.readline()
        assert first.startswith("seamctl log: recording"), first
        proc.send_signal(signal.SIGSTOP)   # the socket's queue fills, then overflows
        _send_raw(20000)
        proc.send_signal(signal.SIGCONT)
        time.sleep(2.5)                    # it drains its queue and reports the loss
        proc.send_signal(signal.SIGHUP)
        err = first + proc.stderr.read()
        code = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert code == 3, err
    assert "frames lost so far" in err, err
    summary = [line for line in err.splitlines() if " frames in " in line][-1]
    assert "stopped by signal SIGHUP" in summary, err
    written = int(summary.split("seamctl log: ")[1].split(" frames")[0])
    dropped = int(re.search(r"lost (\d+) frames \((\d+) dropped by the kernel\)", summary).group(2))
    assert dropped > 0 and written + dropped == 20000, summary
    got = [m for m in can.LogReader(str(out))]
    assert len(got) == written
    idx = [int.from_bytes(bytes(m.data[:4]), "little") for m in got]
    assert idx == sorted(idx) and len(set(idx)) == written


def test_vcan_log_process_keeps_fd_and_interoperates(db, tmp_path):
    import can
    out = tmp_path / "x.log"
    proc = subprocess.Popen(seamctl_cmd("log", "--can", IFNAME, "-o", str(out)), env=env(),
                            stderr=subprocess.PIPE, text=True)
    wait_file(out, proc)
    sent = []
    with can.Bus(interface="socketcan", channel=IFNAME, fd=True) as bus:
        for i in range(20):
            m = sealed(db, "CTRL_STATUS", i, state=3, model=2, f1=8.0 + i * 0.01, f2=7.5, cycle=i)
            bus.send(m)
            sent.append(m)
            time.sleep(0.002)
        time.sleep(0.3)
    assert stop(proc) == 0
    err = proc.stderr.read() if proc.stderr else ""
    assert "stopped by signal SIGTERM" in err, err
    got = [m for m in can.LogReader(str(out)) if m.arbitration_id == 0x200]
    assert [bytes(m.data) for m in got] == [bytes(m.data) for m in sent]
    assert all(m.is_fd and m.bitrate_switch for m in got)
    assert all(b.timestamp >= a.timestamp for a, b in zip(got, got[1:]))
    dec = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line",
                          str(ROOT / "src/protocol/seamctl.dbc")], input=out.read_text(),
                         capture_output=True, text=True, timeout=120)
    assert dec.returncode == 0 and dec.stdout.count("CTRL_STATUS(") == 20, dec.stdout[-500:] + dec.stderr
    # replay the file onto the bus with python-can's player (and candump it where can-utils is installed)
    dump = None
    if shutil.which("candump"):
        dump = subprocess.Popen(["candump", "-L", IFNAME], stdout=subprocess.PIPE, text=True)
        time.sleep(0.5)
    replayed = []
    with can.Bus(interface="socketcan", channel=IFNAME, fd=True) as bus:
        player = subprocess.Popen([sys.executable, "-m", "can.player", "-i", "socketcan", "-c", IFNAME, "--fd",
                                   str(out)], env=env(), stdout=subprocess.DEVNULL)
        end = time.monotonic() + 120
        while len(replayed) < 20 and time.monotonic() < end:
            m = bus.recv(0.5)
            if m is not None:
                replayed.append(m)
        assert player.wait(timeout=60) == 0
    assert [bytes(m.data) for m in replayed] == [bytes(m.data) for m in sent]
    assert all(m.is_fd and m.bitrate_switch for m in replayed)
    if dump is not None:
        time.sleep(0.3)
        dump.send_signal(signal.SIGINT)
        text, _ = dump.communicate(timeout=10)
        lines = [line.split()[2] for line in text.splitlines() if line.split()[2:3] and "##" in line]
        # candump -L: ID##<flags nibble><data>; bit 0 of the flags is BRS (newer kernels add FDF, 4)
        assert len(lines) == 20 and all(int(x.split("##")[1][0], 16) & 1 for x in lines), text[-500:]
    if shutil.which("canplayer"):                       # can-utils replays seamctl log's file too
        with can.Bus(interface="socketcan", channel=IFNAME, fd=True) as bus:
            player = subprocess.Popen(["canplayer", "-I", str(out)])
            again = []
            end = time.monotonic() + 30
            while len(again) < 20 and time.monotonic() < end:
                m = bus.recv(0.5)
                if m is not None:
                    again.append(m)
            assert player.wait(timeout=30) == 0
        assert [bytes(m.data) for m in again] == [bytes(m.data) for m in sent]
        assert all(m.is_fd and m.bitrate_switch for m in again)


def test_vcan_api_and_status_once(db):
    import seamctl
    fake = FakeController(db, IFNAME, interface="socketcan")
    fake.start()
    try:
        with seamctl.connect(IFNAME, counter_start=0) as ctl:
            ctl.reset()
            ctl.configure(model=1, normals=[[0, 0, 1]], forces=[6], approach_dir=[0, 0, -1])
            ctl.arm()
            ctl.wait_for(state="ARMED", timeout=5)
            ctl.start()
            st = ctl.wait_for(state="CONTACT", timeout=5)
            assert st.model == 1 and abs(st.forces[0] - 6) < 0.01
            r = subprocess.run(seamctl_cmd("status", "--can", IFNAME, "--once", "--timeout", "30"), env=env(),
                               capture_output=True, text=True, timeout=120)
            assert r.returncode == 0, r.stderr
            snap = json.loads(r.stdout)
            assert snap["status"]["state"] == "CONTACT" and snap["status"]["model"] == 1
            ctl.stop()
            ctl.wait_for(state="IDLE", timeout=5)
        assert fake.e2e_errors == []
    finally:
        fake.stop()


@pytest.mark.skipif(not (SIM.exists() and CTRL.exists()), reason="seamctl-sim / seamctl-controller not built (make)")
def test_vcan_closed_loop_vgroove(db, artifacts):
    log = artifacts / "vgroove.log"
    truth = artifacts / "vgroove.truth.jsonl"
    for f in (log, truth, artifacts / "vgroove.done"):
        f.unlink(missing_ok=True)
    procs: list[subprocess.Popen] = []
    try:
        ctrl = subprocess.Popen([str(CTRL), "--can", IFNAME, "--config", str(ROOT / "config/vgroove.conf"),
                                 "--timeout-us", "500000", "--quiet"])
        procs.append(ctrl)
        logger = subprocess.Popen(seamctl_cmd("log", "--can", IFNAME, "-o", str(log), "--quiet"), env=env())
        procs.append(logger)
        wait_file(log, logger)
        sim = subprocess.Popen([str(SIM), "--can", IFNAME, "--scene", str(ROOT / "sim/scenes/vgroove.scene"),
                                "--truth", str(truth), "--cmd-timeout-ms", "500", "--quiet"])
        procs.append(sim)
        run = subprocess.run(seamctl_cmd("run", str(ROOT / "tools/examples/vgroove.task"), "--can", IFNAME,
                                         "--heartbeat", "10"),
                             env=env(), capture_output=True, text=True, timeout=600)
        (artifacts / "vgroove.run.txt").write_text(run.stdout + run.stderr)
        assert run.returncode == 0, run.stdout[-3000:] + run.stderr
        assert "check ok" in run.stdout
    finally:
        for p in reversed(procs):
            stop(p)
    assert log.stat().st_size > 0 and truth.stat().st_size > 0
    if os.environ.get(ANALYSE_ON_HOST) == "1":
        # make test-tools-vcan: decoding and plotting take minutes under the VM's
        # emulation; tests/tools/test_closed_loop_artifacts.py does them on the host at once
        (artifacts / "vgroove.done").write_text("ok\n")
        return
    check_closed_loop_artifacts(db, artifacts)


#: set to 1 by make test-tools-vcan: the closed loop's logs are analysed on the host afterwards
ANALYSE_ON_HOST = "SEAMCTL_VCAN_ANALYSE_ON_HOST"


def check_closed_loop_artifacts(db, artifacts: Path) -> None:
    """The closed loop's bus log and truth log (vgroove.log,
    vgroove.truth.jsonl in `artifacts`): valid frames, the truth-aligned
    plots, normal estimates within 10 degrees of the true flanks."""
    from seamctl import plot as plotmod
    data = plotmod.load_bus(str(artifacts / "vgroove.log"), db)
    truth_log = plotmod.load_truth(str(artifacts / "vgroove.truth.jsonl"))
    assert not data.bad and len(data.status) > 50 and len(data.joint_state) > 1000
    written = plotmod.plot_all(data, artifacts / "plots", truth_log, {"forces", "normals"})
    assert sorted(p.name for p in written) == ["forces.png", "normals.png"]
    assert all(p.stat().st_size > 10_000 for p in written)
    errs = plotmod.normal_errors(data, truth_log)
    in_contact = [e for ts, es, cs in errs for e, c in zip(es, cs) if c]
    assert in_contact and max(in_contact) < 10.0   # degrees: the estimates follow the true flanks
