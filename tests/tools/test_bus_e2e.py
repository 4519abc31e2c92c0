"""seamctl.bus: the CRC and the alive counter (docs/protocol.md), the
encoder's range checks and field names, DBC lookup, bus opening errors."""

from __future__ import annotations

import socket

import can
import pytest

from fake_controller import crc16, frame_crc, sealed
from seamctl import bus


def test_crc_check_value_and_independent_implementation():
    assert bus.crc16_ccitt_false(b"123456789") == 0x29B1       # the catalogue's check value
    for data in (b"", b"\x00", bytes(range(48)), b"\xff" * 31):
        assert bus.crc16_ccitt_false(data) == crc16(data)


def test_crc_matches_the_c_codec_on_every_frame_type(db):
    """binascii.crc_hqx behind seal/frame_error against the C codec (build/tests/
    protocol/proto_codec, `make test-protocol` builds it): every DBC message,
    encoded in C with its CRC, is accepted here and sealed here to the same bytes."""
    import os
    import subprocess
    from pathlib import Path

    from frames import known_values
    codec = Path(os.environ.get("SEAMCTL_PROTO_CODEC",
                                Path(__file__).resolve().parents[2] / "build/tests/protocol/proto_codec"))
    if not codec.exists():
        pytest.skip(f"{codec} not built (make test-protocol)")
    lines, expect = [], []
    for msg in db.messages:
        for i in range(4):
            values = known_values(msg, i)
            lines.append(f"E {msg.name} {(i * 71 + 5) % 256} " + " ".join(f"{k}={v!r}" for k, v in values.items()))
            expect.append(msg)
    answers = subprocess.run([str(codec)], input="\n".join(lines) + "\n", capture_output=True, text=True,
                             timeout=60, check=True).stdout.splitlines()
    assert len(answers) == len(lines) == 4 * len(db.messages)
    for answer, msg in zip(answers, expect):
        ok, ident, length, data_hex = answer.split()
        data = bytes.fromhex(data_hex)
        assert (ok, int(ident, 16), int(length)) == ("OK", msg.frame_id, msg.length)
        assert bus.e2e_crc(msg.frame_id, data) == data[-2] | data[-1] << 8, msg.name
        assert bus.seal(msg.frame_id, data[:-2] + b"\0\0") == data
        assert bus.frame_error(db, can.Message(arbitration_id=msg.frame_id, data=data, is_fd=True,
                                               is_extended_id=False)) is None


def test_crc_matches_the_bitwise_reference_on_every_frame_type(db):
    """Frames of every DBC message sealed by the tests' own bit-by-bit CRC."""
    from frames import known_frames
    for name, _, m in known_frames(db, n=8):
        assert bus.check_frame(db, m) is None, name
        assert bus.e2e_crc(m.arbitration_id, m.data) == frame_crc(m.arbitration_id, m.data)


def test_seal_covers_id_counter_and_payload(db):
    m = bus.Encoder(db, counter_start=7).encode("TASK_FORCE", f1=10.0, f2=2.5)
    data = bytes(m.data)
    assert m.is_fd and m.bitrate_switch and not m.is_extended_id and len(data) == db.get_message_by_name("TASK_FORCE").length
    assert data[-2] | data[-1] << 8 == frame_crc(0x330, data)
    assert db.decode_message(0x330, data)["counter"] == 7
    assert bus.check_frame(db, m) is None
    # a valid payload under another ID of the same length (CTRL_STATUS and
    # TASK_MOTION are both 48 bytes) fails: the ID is covered by the CRC
    status = sealed(db, "CTRL_STATUS", 3, state=2)
    assert bus.frame_error(db, status) is None
    assert db.get_message_by_name("CTRL_STATUS").length == db.get_message_by_name("TASK_MOTION").length
    moved = can.Message(arbitration_id=0x340, data=bytes(status.data), is_fd=True, is_extended_id=False)
    assert bus.frame_error(db, moved)[0] == "crc"
    # every single-bit flip is caught (Hamming distance 4 at these lengths)
    for bit in range(len(data) * 8):
        flipped = bytearray(data)
        flipped[bit // 8] ^= 1 << (bit % 8)
        kind = bus.frame_error(db, can.Message(arbitration_id=0x330, data=bytes(flipped), is_fd=True, is_extended_id=False))
        assert kind is not None and kind[0] == "crc"


def test_frame_error_kinds(db):
    good = sealed(db, "CTRL_STATUS", 0, state=1)
    assert bus.frame_error(db, good) is None
    assert bus.frame_error(db, can.Message(arbitration_id=0x123, data=bytes(8), is_fd=True, is_extended_id=False))[0] == "unknown_id"
    assert bus.frame_error(db, can.Message(arbitration_id=0x200, data=bytes(good.data[:24]), is_fd=True, is_extended_id=False))[0] == "length"
    classic = can.Message(arbitration_id=0x300, data=bytes(8), is_fd=False, is_extended_id=False)
    assert bus.frame_error(db, classic)[0] == "classic"
    unknown_fd = can.Message(arbitration_id=0x300, data=bytes(db.get_message_by_name("TASK_CMD").length), is_fd=False,
                             is_extended_id=False)
    assert bus.frame_error(db, unknown_fd, fd_known=False)[0] == "crc"    # CSV logs do not record FD
    assert bus.frame_error(db, can.Message(is_error_frame=True))[0] == "error_frame"
    text = bus.check_frame(db, can.Message(arbitration_id=0x200, data=bytes(48), is_fd=True, is_extended_id=False))
    assert "CTRL_STATUS (0x200)" in text and "CRC mismatch" in text


def test_alive_counters_classify():
    c = bus.AliveCounters()
    assert c.check(0x200, 254) == ("FIRST", 0)
    assert c.check(0x200, 255) == ("OK", 0)
    assert c.check(0x200, 0) == ("OK", 0)           # wraps mod 256
    assert c.check(0x200, 0) == ("REPEATED", 0)
    assert c.check(0x200, 4) == ("SKIPPED", 3)
    assert c.check(0x210, 9) == ("FIRST", 0)         # one reference per ID
    assert c.lost[0x200] == 3 and c.repeated[0x200] == 1


def test_encoder_counters_per_id_and_wrap(db):
    enc = bus.Encoder(db, counter_start=254)
    counters = [db.decode_message(0x300, enc.encode("TASK_CMD", command=1).data)["counter"] for _ in range(4)]
    assert counters == [254, 255, 0, 1]
    assert db.decode_message(0x330, enc.encode("TASK_FORCE").data)["counter"] == 254
    rnd = bus.Encoder(db)
    assert 0 <= rnd.next_counter(0x300) <= 255


def test_encoder_range_errors_name_the_field(db):
    enc = bus.Encoder(db, counter_start=0)
    with pytest.raises(bus.FieldError) as e:
        enc.encode("TASK_FORCE", f1=-1.0)
    assert e.value.field == "TASK_FORCE.f1" and "[0, 327.67] N" in str(e.value)
    with pytest.raises(bus.FieldError) as e:
        enc.encode("TASK_CONFIG", fields={"approach_speed": "configure(approach_speed)"}, approach_speed=1.0)
    assert str(e.value).startswith("configure(approach_speed): 1 is outside [0, 0.65535] m/s")
    assert "TASK_CONFIG.approach_speed" in str(e.value)
    with pytest.raises(bus.FieldError, match="TASK_MOTION.v1: nan is not a finite number"):
        enc.encode("TASK_MOTION", v1=float("nan"))
    with pytest.raises(bus.FieldError, match="TASK_CMD has no signal 'comand'"):
        enc.encode("TASK_CMD", comand=1)
    with pytest.raises(bus.FieldError, match="counter, crc, fv and mac are set by the encoder"):
        enc.encode("TASK_CMD", counter=3)
    # a refused frame does not consume a counter
    assert db.decode_message(0x330, enc.encode("TASK_FORCE", f1=1).data)["counter"] == 0
    # within half a step outside a range end: rounded onto the end, like the C encoders
    m = enc.encode("TASK_FORCE", f1=327.674)
    assert db.decode_message(0x330, m.data)["f1"] == pytest.approx(327.67)


def test_choice_codes_from_the_dbc(db):
    assert bus.choice_code(db, "TASK_CMD", "command", "arm") == 1
    assert bus.choices(db, "CTRL_STATUS", "fault")[10] == "TRAVEL_LIMIT"
    with pytest.raises(bus.FieldError, match="TASK_CMD.command: 'JUMP' is not one of NONE, ARM"):
        bus.choice_code(db, "TASK_CMD", "command", "JUMP")


def test_dbc_lookup(tmp_path, monkeypatch):
    assert bus.dbc_path().name == "seamctl.dbc"
    monkeypatch.setenv("SEAMCTL_DBC", str(tmp_path / "none.dbc"))
    with pytest.raises(bus.DbcError, match="none.dbc: no such DBC file"):
        bus.dbc_path()
    bad = tmp_path / "bad.dbc"
    bad.write_text('VERSION ""\nBS_:\nBU_: A\nBO_ 1 M: 8 A\n SG_ x : 0|8@1+ (1,0) [0|255] "" A\n')
    with pytest.raises(bus.DbcError, match="M \\(0x001\\): no 'counter' or 'crc' signal"):
        bus.load_dbc(bad)


def test_parse_ids(db):
    names = [m.name for m in bus.parse_ids(db, ["ctrl_status,0x210", "512"])]
    assert names == ["CTRL_STATUS", "CTRL_MODEL"]
    with pytest.raises(bus.FieldError, match="--messages: no message 'CTRL_STATS'"):
        bus.parse_ids(db, ["CTRL_STATS"])


def _af_can() -> bool:
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        return True
    except (OSError, AttributeError):
        return False


@pytest.mark.skipif(_af_can(), reason="this kernel has SocketCAN: the refusal path is not reachable")
def test_open_bus_names_the_interface_without_socketcan():
    with pytest.raises(bus.BusError, match="vcan0 \\(socketcan\\): this kernel has no SocketCAN"):
        bus.open_bus("vcan0")


def test_open_virtual_bus_is_fd(channel):
    b = bus.open_bus(channel, "virtual")
    try:
        assert b.protocol == can.CanProtocol.CAN_FD
    finally:
        b.shutdown()
