"""The DBC against the rules the C layer relies on, and protocol.h against
the DBC: IDs, lengths, cycle times, value tables (enums), the E2E layout
(counter byte, CRC in the last two bytes little-endian), CAN FD with BRS,
and every [min|max] representable in its signal's bits."""

from __future__ import annotations

import re

import pytest
from conftest import ROOT

PROTOCOL_H = (ROOT / "include" / "seamctl" / "protocol.h").read_text()
# the reject reasons are the controller's (controller.h): its enum is checked as well
CONTROLLER_H = (ROOT / "include" / "seamctl" / "controller.h").read_text()

# VAL_ table (message, signal) -> enumerator prefix in protocol.h
ENUMS = {
    ("JOINT_CMD", "mode"): "SC_JOINT_MODE_",
    ("CTRL_STATUS", "state"): "SC_CTRL_STATE_",
    ("CTRL_STATUS", "fault"): "SC_CTRL_FAULT_",
    ("CTRL_STATUS", "reset_refused"): "SC_CTRL_FAULT_",
    ("CTRL_STATUS", "reject_reason"): "SC_REJECT_",
    ("TASK_CMD", "command"): "SC_TASK_COMMAND_",
    ("TASK_CONFIG", "motion_mode"): "SC_MOTION_MODE_",
    ("TASK_MOTION", "mode"): "SC_MOTION_MODE_",
    ("DRIVE_STATUS", "reject_reason"): "SC_REJECT_",
    ("CTRL_MODEL", "program_error"): "SC_PROGRAM_",
    **{("TASK_SEGMENT", f"kind{k}"): "SC_COND_" for k in (1, 2, 3)},
    **{("TASK_SEGMENT", f"action{k}"): "SC_THEN_" for k in (1, 2, 3)},
}
# the SecOC-secured messages (docs/security.md): everything that can move the arm or change the controller's state
SECURED = {"JOINT_CMD", "JOINT_STATE_SEC", "FT_SENSOR_SEC", "TASK_CMD", "TASK_CONFIG", "TASK_NORMAL", "TASK_FORCE",
           "TASK_MOTION", "TASK_SEGMENT"}
#: the secured variants of the sensor streams and their base messages (attribute SeamctlSecuredOf)
VARIANTS = {"JOINT_STATE_SEC": "JOINT_STATE", "FT_SENSOR_SEC": "FT_SENSOR"}


def header_enum(prefix: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2))
            for m in re.finditer(rf"\b{prefix}(\w+) = (\d+)", PROTOCOL_H + CONTROLLER_H)}


def test_every_value_table_is_an_enum_in_protocol_h(db):
    tables = {(m.name, s.name) for m in db.messages for s in m.signals if s.choices}
    assert tables == set(ENUMS), "a VAL_ table without an enum in protocol.h (or the reverse)"
    for (msg, sig), prefix in ENUMS.items():
        choices = db.get_message_by_name(msg).get_signal_by_name(sig).choices
        dbc = {str(name): int(value) for value, name in choices.items()}
        assert header_enum(prefix) == dbc, (msg, sig)


def test_ids_lengths_and_cycle_times(db, codec):
    info = {}
    for line in codec.info():
        name, frame_id, length, cycle = line.split()
        info[name] = (int(frame_id, 16), int(length), int(cycle))
    assert set(info) == {m.name for m in db.messages}
    for m in db.messages:
        assert info[m.name] == (m.frame_id, m.length, m.cycle_time or 0), m.name
        hid = re.search(rf"#define SC_PROTO_{m.name}_ID (0x[0-9A-Fa-f]+)u", PROTOCOL_H)
        hlen = re.search(rf"#define SC_PROTO_{m.name}_LEN (\d+)u", PROTOCOL_H)
        assert hid and int(hid.group(1), 16) == m.frame_id, m.name
        assert hlen and int(hlen.group(1)) == m.length, m.name


@pytest.mark.parametrize("attr", ["fd", "brs", "standard"])
def test_every_frame_is_standard_can_fd_with_brs(db, attr):
    for m in db.messages:
        if attr == "fd":
            assert m.is_fd, m.name
        elif attr == "brs":
            assert m.dbc.attributes["CANFD_BRS"].value == 1, m.name
        else:
            assert not m.is_extended_frame and m.frame_id <= 0x7FF, m.name
    # a valid CAN FD payload length
    assert all(m.length in (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64) for m in db.messages)


def test_e2e_layout(db):
    for m in db.messages:
        crc = m.get_signal_by_name("crc")
        counter = m.get_signal_by_name("counter")
        assert (crc.start, crc.length, crc.byte_order, crc.is_signed) == (8 * (m.length - 2), 16, "little_endian", False), m.name
        assert (counter.length, counter.is_signed, counter.scale, counter.offset) == (8, False, 1, 0), m.name
        assert counter.start % 8 == 0 and counter.start < crc.start, m.name
        assert (counter.minimum, counter.maximum) == (0, 255), m.name
        # the counter and the CRC are the only E2E signals, the SecOC fields follow the counter; nothing overlaps them
        others = [s for s in m.signals if s.name not in ("crc", "counter", "fv", "mac")]
        for s in others:
            assert s.byte_order == "little_endian", (m.name, s.name)
            assert s.start + s.length <= counter.start, (m.name, s.name)


def test_secoc_layout(db):
    """Secured messages carry a 32-bit freshness value right after the counter, then the
    64-bit tag, before the CRC; no other message has either (secoc.h)."""
    for m in db.messages:
        names = {s.name for s in m.signals}
        if m.name not in SECURED:
            assert not names & {"fv", "mac"}, m.name
            continue
        counter, fv, mac, crc = (m.get_signal_by_name(n) for n in ("counter", "fv", "mac", "crc"))
        assert (fv.start, fv.length, fv.is_signed) == (counter.start + 8, 32, False), m.name
        assert (mac.start, mac.length, mac.is_signed) == (fv.start + 32, 64, False), m.name
        assert mac.start + 64 <= crc.start, m.name
        assert fv.byte_order == mac.byte_order == "little_endian", m.name


def test_secured_variants_carry_their_base_unchanged(db):
    """A secured variant is its base message with fv and mac after the
    signals (the same bits, scales and ranges) and its own CRC at the end:
    the C layer decodes it with the base's code (gen_wire.py checks the same)."""
    got = {m.name: m.dbc.attributes["SeamctlSecuredOf"].value for m in db.messages
           if "SeamctlSecuredOf" in m.dbc.attributes and m.dbc.attributes["SeamctlSecuredOf"].value}
    assert got == VARIANTS
    for name, base in VARIANTS.items():
        v, b = db.get_message_by_name(name), db.get_message_by_name(base)
        assert v.senders == b.senders and v.cycle_time == b.cycle_time, name
        assert {s.name for s in v.signals} == {s.name for s in b.signals} | {"fv", "mac"}, name
        for s in b.signals:
            if s.name == "crc":
                continue
            t = v.get_signal_by_name(s.name)
            assert (t.start, t.length, t.is_signed, t.scale, t.offset, t.minimum, t.maximum) == \
                (s.start, s.length, s.is_signed, s.scale, s.offset, s.minimum, s.maximum), (name, s.name)
        assert v.get_signal_by_name("fv").start == b.get_signal_by_name("crc").start, name


def test_every_range_fits_its_bits(db):
    for m in db.messages:
        for s in m.signals:
            if s.name == "mac":  # the 64-bit tag: raw bytes, the whole range (a float cannot hold 2**64 - 1)
                assert (s.scale, s.offset, s.minimum, s.maximum) == (1, 0, 0, (1 << 64) - 1), m.name
                continue
            lo = round((s.minimum - s.offset) / s.scale)
            hi = round((s.maximum - s.offset) / s.scale)
            if s.is_signed:
                assert -(1 << (s.length - 1)) <= lo <= hi <= (1 << (s.length - 1)) - 1, (m.name, s.name)
            else:
                assert 0 <= lo <= hi <= (1 << s.length) - 1, (m.name, s.name)
            # the range's ends lie on the resolution grid
            assert abs(lo * s.scale + s.offset - s.minimum) < 1e-9 * max(1, abs(s.minimum)), (m.name, s.name)
            assert abs(hi * s.scale + s.offset - s.maximum) < 1e-9 * max(1, abs(s.maximum)), (m.name, s.name)
            # the C layer's integer fields carry scale-1 signals of exactly 8, 16 or 32 bits
            if s.scale == 1 and s.offset == 0:
                assert s.length in (8, 16, 32), (m.name, s.name)


def test_senders_and_receivers(db):
    nodes = {n.name for n in db.nodes}
    assert nodes == {"CTRL", "ARM", "FTS", "SCRIPT"}
    for m in db.messages:
        assert len(m.senders) == 1 and m.senders[0] in nodes, m.name
        receivers = {r for s in m.signals for r in s.receivers}
        assert receivers and receivers <= nodes and m.senders[0] not in receivers, m.name


def test_wire_limits_header_is_generated_from_the_dbc():
    """include/seamctl/protocol_wire.h is exactly what gen_wire.py makes of the DBC."""
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, str(ROOT / "src/protocol/gen_wire.py"), "--check",
         str(ROOT / "include/seamctl/protocol_wire.h"), str(ROOT / "src/protocol/seamctl.dbc")],
        capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_wire_limits_agree_with_cantools(db):
    """Each SAFE_MAX is one resolution step inside the DBC maximum, from cantools' own reading."""
    text = (ROOT / "include" / "seamctl" / "protocol_wire.h").read_text()
    defs = {m.group(1): float(m.group(2).strip("()").rstrip("u"))
            for m in re.finditer(r"#define (SC_PROTO_\w+) (\S+)", text)}
    sig = db.get_message_by_name("JOINT_CMD").get_signal_by_name("qd1")
    assert defs["SC_PROTO_JOINT_CMD_QD_RES"] == sig.scale
    assert defs["SC_PROTO_JOINT_CMD_QD_MAX"] == sig.maximum
    assert defs["SC_PROTO_JOINT_CMD_QD_MIN"] == sig.minimum
    for msg in db.messages:
        for s in msg.signals:
            if s.scale == 1:
                continue
            base = re.sub(r"\d+[xyz]?$", "", s.name).upper() or s.name.upper()
            key = f"SC_PROTO_{VARIANTS.get(msg.name, msg.name)}_{base}"   # a variant has its base's limits
            assert defs[key + "_MAX"] == pytest.approx(s.maximum, abs=1e-12)
            assert defs[key + "_SAFE_MAX"] == pytest.approx(s.maximum - s.scale, abs=1e-9)
