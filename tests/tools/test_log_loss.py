"""`seamctl log` loses nothing silently (issue 15, item 4), without a kernel:

- SIGINT, SIGTERM and SIGHUP each leave a complete, readable file in every
  format (.log, .blf, .asc) holding every frame sent before the signal
  (python-can's virtual bus, the real signal handlers of `run_cli`);
- the kernel's drop count (SO_RXQ_OVFL) read by `KernelReceiver` from a fake
  socket: the running report, the summary, `--fail-on-loss` (exit 3);
- a file that cannot be written (a .log linked to /dev/full): exit 1, named.

The real SO_RXQ_OVFL path on vcan0 is in test_vcan_tools.py.
"""

from __future__ import annotations

import io
import os
import signal
import socket
import struct
import threading
import time
from pathlib import Path
from typing import Any

import can
import pytest

from seamctl import bus as busmod
from seamctl import cli
from seamctl import log as logmod

N_FRAMES = 300


def _frame(i: int) -> can.Message:
    return can.Message(arbitration_id=0x100 + i % 16, is_extended_id=False, is_fd=True, bitrate_switch=True,
                       data=bytes([i & 0xFF, i >> 8]) + bytes(62))


@pytest.mark.parametrize("suffix", [".log", ".blf", ".asc"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=["SIGINT", "SIGTERM", "SIGHUP"])
def test_stop_signal_leaves_complete_file(tmp_path, channel, monkeypatch, capsys, signum, suffix):
    out = tmp_path / f"run{suffix}"
    opened = threading.Event()
    real_open = busmod.open_bus

    def open_bus(*a: Any, **k: Any) -> Any:
        b = real_open(*a, **k)
        opened.set()
        return b

    monkeypatch.setattr(busmod, "open_bus", open_bus)
    escaped: list[int] = []  # the test's own handler: run_cli must replace it while it records

    def ours(s: int, _f: Any) -> None:
        escaped.append(s)

    previous = signal.signal(signum, ours)

    def sender() -> None:
        assert opened.wait(10)
        end = time.monotonic() + 10  # run_cli installs its handlers just after opening the bus
        while signal.getsignal(signum) is ours and time.monotonic() < end:
            time.sleep(0.005)
        with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as tx:
            for i in range(N_FRAMES):
                tx.send(_frame(i))
        os.kill(os.getpid(), signum)

    t = threading.Thread(target=sender)
    t.start()
    try:
        code = cli.main(["log", "-i", "virtual", "-c", channel, "-o", str(out), "--duration", "10",
                         "--fail-on-loss"])
    finally:
        t.join()
        signal.signal(signum, previous)
    err = capsys.readouterr().err
    assert not escaped, "the signal reached the default handler"
    assert code == 0, err
    assert f"stopped by signal {signal.Signals(signum).name}" in err, err
    with can.LogReader(str(out)) as reader:
        got = [m for m in reader]
    assert len(got) == N_FRAMES, err
    for i, m in enumerate(got):
        assert m.arbitration_id == 0x100 + i % 16 and m.is_fd and m.bitrate_switch
        assert bytes(m.data[:2]) == bytes([i & 0xFF, i >> 8])


class FakeCanSocket:
    """Enough of a raw CAN socket for KernelReceiver: recvmsg hands out
    prepared frames with their control messages, then would block."""

    def __init__(self, frames: list[tuple[bytes, list[tuple[int, int, bytes]]]]) -> None:
        self.frames = list(frames)
        self.options: dict[tuple[int, int], int] = {}
        self.meminfo_drops: int | None = None  # None: a kernel without SO_MEMINFO
        self.r, self.w = os.pipe()
        os.write(self.w, b"x")  # always readable: recvmsg decides

    def fileno(self) -> int:
        return self.r

    def setsockopt(self, level: int, opt: int, value: int) -> None:
        self.options[(level, opt)] = value

    def getsockopt(self, level: int, opt: int, size: int) -> bytes:
        if self.meminfo_drops is None or (level, opt) != (socket.SOL_SOCKET, logmod.SO_MEMINFO):
            raise OSError(92, "Protocol not available")
        return struct.pack("=9I", 0, 0, 0, 0, 0, 0, 0, 0, self.meminfo_drops)[:size]

    def recvmsg(self, bufsize: int, ancbufsize: int, flags: int = 0) -> tuple[bytes, list, int, Any]:
        assert flags & socket.MSG_DONTWAIT
        assert ancbufsize >= socket.CMSG_SPACE(16) + socket.CMSG_SPACE(4)
        if not self.frames:
            time.sleep(0.01)
            raise BlockingIOError
        cf, anc = self.frames.pop(0)
        return cf, anc, 0, ("vcan0",)

    def close(self) -> None:
        os.close(self.r)
        os.close(self.w)


def _cf(can_id: int, data: bytes) -> bytes:
    return struct.pack("=IBB2x", can_id, len(data), 0x01) + data.ljust(64, b"\0")


def _drops_socket(counts: list[int]) -> FakeCanSocket:
    """One FD frame per entry; a non-zero count comes with SO_RXQ_OVFL (as the kernel sends it)."""
    frames = []
    for i, n in enumerate(counts):
        anc = [(socket.SOL_SOCKET, logmod.SO_TIMESTAMPNS, struct.pack("@ll", 1700000000 + i, 500000000))]
        if n:
            anc.append((socket.SOL_SOCKET, logmod.SO_RXQ_OVFL, struct.pack("=I", n)))
        frames.append((_cf(0x200, bytes([i]) * 8), anc))
    return FakeCanSocket(frames)


def test_kernel_drops_are_read_reported_and_summed(tmp_path, monkeypatch):
    sock = _drops_socket([0, 0, 5, 5, 12, 12])
    rx = logmod.KernelReceiver(sock, "vcan0")
    assert sock.options[(socket.SOL_SOCKET, logmod.SO_RXQ_OVFL)] == 1
    monkeypatch.setattr(logmod, "LOSS_REPORT_S", 0.0)
    err = io.StringIO()
    out = tmp_path / "drops.log"
    st = logmod.record(None, out, count=6, receiver=rx, status=err)  # type: ignore[arg-type]
    sock.close()
    assert st.frames == 6 and st.kernel_dropped == 12 and st.lost == 12
    text = err.getvalue()
    assert "5 frames lost so far (+5): 5 dropped by the kernel" in text, text
    assert "12 frames lost so far (+7)" in text, text
    assert "lost 12 frames (12 dropped by the kernel)" in text.splitlines()[-1], text
    with can.LogReader(str(out)) as reader:
        got = list(reader)
    assert [m.timestamp for m in got] == pytest.approx([1700000000.5 + i for i in range(6)])
    assert all(m.is_fd and m.bitrate_switch and m.arbitration_id == 0x200 for m in got)


@pytest.mark.parametrize("fail_on_loss, want", [(True, 3), (False, 0)])
def test_fail_on_loss_exit_status(tmp_path, channel, monkeypatch, capsys, fail_on_loss, want):
    sock = _drops_socket([0, 3, 3])
    monkeypatch.setattr(logmod, "kernel_receiver", lambda bus, ch: logmod.KernelReceiver(sock, ch))
    args = ["log", "-i", "virtual", "-c", channel, "-o", str(tmp_path / "x.blf"), "--count", "3", "--quiet"]
    code = cli.main(args + (["--fail-on-loss"] if fail_on_loss else []))
    sock.close()
    err = capsys.readouterr().err
    assert code == want, err
    # --quiet: no status, but the loss is still said
    assert "lost 3 frames (3 dropped by the kernel)" in err, err


def test_drops_after_the_last_frame_are_counted(tmp_path):
    """The kernel tells the count with the next frame queued; SO_MEMINFO tells it at the end anyway."""
    sock = _drops_socket([0, 2])
    sock.meminfo_drops = 9
    err = io.StringIO()
    st = logmod.record(None, tmp_path / "late.log", count=2,  # type: ignore[arg-type]
                       receiver=logmod.KernelReceiver(sock, "vcan0"), status=err)
    sock.close()
    assert st.kernel_dropped == 9
    assert "lost 9 frames (9 dropped by the kernel)" in err.getvalue()


def test_no_loss_summary_says_so(tmp_path, monkeypatch):
    sock = _drops_socket([0, 0])
    err = io.StringIO()
    st = logmod.record(None, tmp_path / "ok.asc", count=2,  # type: ignore[arg-type]
                       receiver=logmod.KernelReceiver(sock, "vcan0"), status=err)
    sock.close()
    assert st.lost == 0 and st.kernel_dropped == 0
    assert "lost 0 frames;" in err.getvalue()


def test_unwritable_file_exits_1_naming_it(tmp_path, channel, capsys):
    out = tmp_path / "full.log"
    out.symlink_to("/dev/full")
    t = threading.Timer(0.3, lambda: _send_many(channel, 400))
    t.start()
    code = cli.main(["log", "-i", "virtual", "-c", channel, "-o", str(out), "--duration", "1.5", "--quiet"])
    t.join()
    err = capsys.readouterr().err
    assert code == 1, err
    assert f"cannot write {out}" in err and "No space left on device" in err, err


def _send_many(channel: str, n: int) -> None:
    with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as tx:
        for i in range(n):
            tx.send(_frame(i))


@pytest.mark.parametrize("channel, want", [("seamctl-test-53ce242924", 0), ("vcan1", 1), ("vcan0", 0)])
def test_blf_takes_any_channel_name(tmp_path, channel, want):
    """python-can's BLF channel field is 16 bits and it reads a name's trailing
    digits as the number: a name ending in 242924 gets the writer's own
    channel instead of a struct.error; vcan1 keeps its number."""
    out = tmp_path / "x.blf"
    w = logmod.open_writer(out)
    m = can.Message(arbitration_id=0x100, data=bytes(48), is_fd=True, bitrate_switch=True, is_extended_id=False,
                    channel=channel, timestamp=1.0)
    w.on_message_received(m)
    w.stop()
    got = list(can.BLFReader(str(out)))
    assert len(got) == 1 and got[0].channel == want and bytes(got[0].data) == bytes(48)
    assert m.channel == channel   # the received message is not changed
