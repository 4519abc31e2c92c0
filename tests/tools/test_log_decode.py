"""`seamctl log` -> file -> `seamctl decode` -> CSV, for every format: frames
encoded from the DBC with known physical values go over the virtual bus,
`seamctl log` records them, and the CSV gives back the same physical
values; CAN FD flags survive; bad frames are reported with their timestamp
and skipped; the .log is readable by python-can's LogReader and by
`python -m cantools decode` (the can-utils / cantools interoperability)."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
import threading
import time
from pathlib import Path

import can
import pytest

from frames import known_frames
from seamctl import bus as busmod
from seamctl import cli
from seamctl import decode as decmod
from seamctl import log as logmod

ROOT = Path(__file__).resolve().parents[2]


def record_over_virtual_bus(channel: str, path: Path, messages: list[can.Message], db) -> logmod.LogStats:
    """Run seamctl log's recorder on `channel` while a peer sends `messages`."""
    rx = busmod.open_bus(channel, "virtual")
    stop = logmod.StopFlag()
    result: dict[str, logmod.LogStats] = {}
    err = io.StringIO()
    th = threading.Thread(target=lambda: result.setdefault("st", logmod.record(rx, path, stop=stop, status=err, db=db)))
    th.start()
    with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as tx:
        for m in messages:
            tx.send(m)
    time.sleep(0.2)               # the recorder drains the virtual bus's queue
    stop.request("test")
    th.join(5)
    rx.shutdown()
    st = result["st"]
    assert st.stopped_by == "test" and "seamctl log:" in err.getvalue()
    return st


@pytest.fixture(scope="module")
def frames(db):
    return known_frames(db, n=3)


@pytest.mark.parametrize("suffix", [".log", ".blf", ".asc"])
def test_round_trip_physical_values(db, channel, tmp_path, frames, suffix):
    path = tmp_path / f"run{suffix}"
    st = record_over_virtual_bus(channel, path, [m for _, _, m in frames], db)
    assert st.frames == len(frames)
    back = list(can.LogReader(str(path)))
    assert len(back) == len(frames)
    assert all(m.is_fd and m.bitrate_switch and not m.is_extended_id for m in back)
    out = tmp_path / "out.csv"
    assert cli.main(["decode", str(path), "-o", str(out), "-q"]) == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == len(frames)
    for row, (name, values, msg) in zip(rows, frames):
        assert row["message"] == name and row["frame_id"] == f"0x{msg.arbitration_id:03X}"
        m = db.get_message_by_name(name)
        for s in m.signals:
            if s.name in values:
                cell = row[f"{name}.{s.name}"]
                if s.choices and int(values[s.name]) in s.choices:     # a value table: the DBC's name
                    assert cell == str(s.choices[int(values[s.name])]), (name, s.name)
                    continue
                assert float(cell) == pytest.approx(values[s.name], abs=s.scale / 2 + 1e-12), (name, s.name)
                decimals = cell.partition(".")[2]
                # the signal's resolution, no float noise (7.85, not 7.8500000000000005)
                assert len(decimals) == busmod.signal_decimals(s), (name, s.name, cell)
        # columns of other messages stay empty
        other = next(x for x in db.messages if x.name != name)
        assert row[f"{other.name}.{other.signals[0].name}"] == ""
    ts = [float(r["t"]) for r in rows]
    assert ts[0] == 0.0 and ts == sorted(ts)


def test_decode_csv_log_and_message_selection(db, tmp_path, frames):
    path = tmp_path / "other.csv"             # a CSV log written by python-can (no FD flag kept)
    with can.CSVWriter(str(path)) as w:
        t = 1000.0
        for _, _, m in frames:
            m = can.Message(timestamp=t, arbitration_id=m.arbitration_id, data=m.data, is_fd=True,
                            is_extended_id=False)
            w.on_message_received(m)
            t += 0.001
    out = io.StringIO()
    stats = decmod.decode_to_csv(str(path), db, out, messages=busmod.parse_ids(db, ["CTRL_STATUS"]), e2e=False)
    rows = list(csv.DictReader(io.StringIO(out.getvalue())))
    assert {r["message"] for r in rows} == {"CTRL_STATUS"} and len(rows) == 3
    assert "CTRL_STATUS.counter" not in rows[0] and "CTRL_STATUS.f1" in rows[0]
    assert stats.bad_total == 0 and stats.decoded["CTRL_STATUS"] == 3
    assert float(rows[0]["timestamp"]) == pytest.approx(1000.0 + 0.001 * [n for n, _, _ in frames].index("CTRL_STATUS"))


def test_bad_frames_are_reported_skipped_and_counted(db, tmp_path, frames, capsys):
    good = [m for _, _, m in frames[:4]]
    corrupt = bytearray(good[1].data)
    corrupt[3] ^= 0x10
    msgs = [
        good[0],
        can.Message(arbitration_id=good[1].arbitration_id, data=bytes(corrupt), is_fd=True, is_extended_id=False),
        can.Message(arbitration_id=0x555, data=bytes(8), is_fd=True, is_extended_id=False),
        can.Message(arbitration_id=good[2].arbitration_id, data=bytes(good[2].data[:-4]), is_fd=True,
                    is_extended_id=False),
        good[3],
    ]
    path = tmp_path / "bad.log"
    with can.CanutilsLogWriter(str(path), channel="vcan0") as w:
        for i, m in enumerate(msgs):
            m.timestamp = 2000.0 + i * 0.5
            w.on_message_received(m)
    out = tmp_path / "bad.csv"
    assert cli.main(["decode", str(path), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    name1 = db.get_message_by_frame_id(good[1].arbitration_id).name
    name2 = db.get_message_by_frame_id(good[2].arbitration_id).name
    # FILE:LINE: t=TIME (one frame per line in a candump log)
    assert f"bad.log:2: t=2000.500000: {name1} (0x{good[1].arbitration_id:03X}): CRC mismatch" in err
    assert "bad.log:3: t=2001.000000: frame 0x555: unknown ID (not in the DBC): skipped" in err
    assert f"bad.log:4: t=2001.500000: {name2} (0x{good[2].arbitration_id:03X}): " in err and "expected" in err
    assert "skipped 3 bad (1 CRC error, 1 wrong length, 1 unknown ID)" in err
    assert len(list(csv.DictReader(out.open()))) == 2
    assert cli.main(["decode", str(path), "-o", str(out), "--strict", "-q"]) == 3


def test_decode_errors_name_the_file(tmp_path, capsys):
    assert cli.main(["decode", str(tmp_path / "none.blf")]) == 2
    assert "none.blf: no such file" in capsys.readouterr().err
    weird = tmp_path / "x.xyz"
    weird.write_text("hello")
    assert cli.main(["decode", str(weird)]) == 2
    assert "x.xyz:" in capsys.readouterr().err
    assert cli.main(["decode", str(weird), "--messages", "NOPE"]) == 2
    assert "--messages: no message 'NOPE'" in capsys.readouterr().err


def test_log_refuses_formats_that_drop_fd(tmp_path, capsys):
    assert cli.main(["log", "--interface", "virtual", "--can", "x", "-o", str(tmp_path / "a.csv")]) == 2
    err = capsys.readouterr().err
    assert "a.csv: unsupported log format '.csv'" in err and "drops the CAN FD flags" in err


def test_log_cli_duration_and_filters(db, channel, tmp_path, capsys):
    out = tmp_path / "f.log"
    result = {}
    th = threading.Thread(target=lambda: result.setdefault("rc", cli.main(
        ["log", "--interface", "virtual", "--can", channel, "-o", str(out), "--duration", "0.6",
         "--messages", "CTRL_STATUS"])))
    th.start()
    time.sleep(0.2)
    from fake_controller import sealed
    with can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD) as tx:
        for i in range(5):
            tx.send(sealed(db, "CTRL_STATUS", i, state=1))
            tx.send(sealed(db, "TASK_CMD", i, command=1))
    th.join(5)
    assert result["rc"] == 0
    err = capsys.readouterr().err
    assert "stopped by duration" in err and "CTRL_STATUS 5" in err
    assert [m.arbitration_id for m in can.LogReader(str(out))] == [0x200] * 5


def test_log_file_interoperates_with_python_can_and_cantools(db, channel, tmp_path, frames):
    path = tmp_path / "interop.log"
    record_over_virtual_bus(channel, path, [m for _, _, m in frames], db)
    text = path.read_text()
    first = text.splitlines()[0].split()
    assert first[1] == channel and "##1" in first[2]        # candump -L: (time) channel ID##<flags><data>
    assert len(list(can.LogReader(str(path)))) == len(frames)
    r = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line", str(ROOT / "src/protocol/seamctl.dbc")],
                       input=text, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    decoded = [line for line in r.stdout.splitlines() if " :: " in line]
    assert len(decoded) == len(frames)
    for line, (name, values, _) in zip(decoded, frames):
        assert f":: {name}(" in line
    # e.g. a CTRL_STATUS line carries its physical values with units
    status = next(line for line, f in zip(decoded, frames) if f[0] == "CTRL_STATUS")
    assert " N," in status and "state:" in status


def _af_can() -> bool:
    import socket
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        return True
    except (OSError, AttributeError):
        return False


@pytest.mark.skipif(_af_can(), reason="this kernel has SocketCAN: the refusal path is not reachable")
def test_bus_commands_name_the_interface_without_socketcan(tmp_path, capsys):
    for argv in (["log", "--can", "vcan0", "-o", str(tmp_path / "x.log")], ["status", "--can", "vcan0", "--once"],
                 ["run", str(ROOT / "tools/examples/plane.task"), "--can", "vcan0"]):
        assert cli.main(argv) == 1, argv
        err = capsys.readouterr().err
        assert "vcan0 (socketcan): this kernel has no SocketCAN" in err and "tools/vbus/vbus" in err, err


def test_live_status_line_names_messages_and_rates(db):
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    out = Tty()
    line = logmod._StatusLine(out, db, "run.blf")
    st = logmod.LogStats(started=100.0)
    st.frames = 300
    st.per_id.update({0x100: 200, 0x200: 100})
    line.last_t = 100.0
    line.next = 0.0
    line.maybe(st, 101.0)
    text = out.getvalue()
    assert text.startswith("\r") and text.endswith("\x1b[K")                  # redrawn in place
    assert "JOINT_STATE 200 (200/s)" in text and "CTRL_STATUS 100 (100/s)" in text and "-> run.blf" in text
    assert line.interval == 0.5                                                 # about twice a second
