"""scripts/busload.py: the frame-length model against hand counts, its DBC
reader (cantools) on a DBC of known attributes, the load of seamctl.dbc under 40 %, and
docs/protocol.md quoting the script's current numbers."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys

import pytest
from conftest import DBC, ROOT

SCRIPT = ROOT / "scripts" / "busload.py"
spec = importlib.util.spec_from_file_location("busload", SCRIPT)
busload = importlib.util.module_from_spec(spec)
assert spec.loader is not None
sys.modules["busload"] = busload
spec.loader.exec_module(busload)


def test_joint_cmd_by_hand():
    """JOINT_CMD, 20 bytes, CRC-21, counted field by field.
    Nominal: SOF 1 + ID 11 + RRS 1 + IDE 1 + FDF 1 + res 1 + BRS 1 = 17, stuff
    bits after bits 5, 9, 13, 17 = 4, ACK 1 + ACK delim 1 + EOF 7 + IFS 3 = 12:
    33 bits. Data: ESI 1 + DLC 4 + 160 = 165; the dynamic stuff region is
    17 + 165 = 182 bits with floor(181/4) = 45 stuff bits, 4 of them in the
    arbitration field, 41 here; stuff count 4, CRC 21, fixed stuff bits
    ceil(25/4) = 7, CRC delimiter 1: 165 + 41 + 4 + 21 + 7 + 1 = 239 bits.
    Time: 33 us + 239 / 5 us = 80.8 us."""
    bits = busload.fd_frame_bits(20)
    assert (bits.nominal, bits.data) == (33, 239)
    assert bits.parts["data_stuff"] == 41 and bits.parts["fixed_stuff"] == 7
    assert bits.nominal / 1e6 + bits.data / 5e6 == pytest.approx(80.8e-6)


def test_task_cmd_by_hand():
    """TASK_CMD, 8 bytes, CRC-17: 17 + 4 + 12 = 33 nominal bits; data
    5 + 64 + (floor((17 + 69 - 1)/4) - 4 = 17) + 4 + 17 + ceil(21/4) = 6 + 1 = 114."""
    bits = busload.fd_frame_bits(8)
    assert (bits.nominal, bits.data) == (33, 114)
    assert bits.parts["crc"] == 17 and bits.parts["fixed_stuff"] == 6


def test_frame_model_properties():
    # one more byte never makes a frame shorter; CRC-21 starts above 16 bytes
    lengths = busload.FD_LENGTHS
    totals = [busload.fd_frame_bits(n).total for n in lengths]
    assert totals == sorted(totals)
    assert busload.fd_frame_bits(16).parts["crc"] == 17
    assert busload.fd_frame_bits(20).parts["crc"] == 21
    # without BRS everything runs at the nominal rate: same bits, all nominal
    a, b = busload.fd_frame_bits(48, brs=True), busload.fd_frame_bits(48, brs=False)
    assert a.total == b.total and b.data == 0
    # classic CAN, 8 bytes, standard ID: the textbook 47 + 64 + floor(97/4) = 135
    assert busload.classic_frame_bits(8).total == 135
    with pytest.raises(ValueError):
        busload.fd_frame_bits(9)


SMALL_DBC = """VERSION ""
NS_ :
BS_:
BU_: A B
BO_ 256 FD_BRS: 12 A
 SG_ x : 0|8@1+ (1,0) [0|255] "" B
BO_ 257 FD_NO_BRS: 64 A
 SG_ x : 0|8@1+ (1,0) [0|255] "" B
BO_ 2147484160 EXT_CLASSIC: 8 B
 SG_ x : 0|8@1+ (1,0) [0|255] "" A
BA_DEF_ "Baudrate" INT 0 1000000;
BA_DEF_ "BaudrateCANFD" INT 0 16000000;
BA_DEF_ BO_ "VFrameFormat" ENUM "StandardCAN","ExtendedCAN","reserved","J1939PG","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";
BA_DEF_ BO_ "CANFD_BRS" ENUM "0","1";
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_DEF_ "Baudrate" 500000;
BA_DEF_DEF_ "BaudrateCANFD" 2000000;
BA_DEF_DEF_ "VFrameFormat" "StandardCAN_FD";
BA_DEF_DEF_ "CANFD_BRS" "1";
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_ "Baudrate" 250000;
BA_ "GenMsgCycleTime" BO_ 256 10;
BA_ "CANFD_BRS" BO_ 257 0;
BA_ "VFrameFormat" BO_ 2147484160 1;
BA_ "GenMsgCycleTime" BO_ 2147484160 100;
"""


def test_dbc_reader(tmp_path):
    """The attributes busload needs, through cantools' parser: per-message
    values, BA_DEF_DEF_ defaults (BRS), ENUM indices, extended IDs, classic
    frames, and the bit rates (a BA_ value, else the default)."""
    path = tmp_path / "small.dbc"
    path.write_text(SMALL_DBC)
    got = {m.name: m for m in busload.parse_dbc(path)}
    assert (got["FD_BRS"].frame_id, got["FD_BRS"].length, got["FD_BRS"].cycle_ms) == (256, 12, 10)
    assert got["FD_BRS"].fd and got["FD_BRS"].brs and not got["FD_BRS"].extended   # BRS by default
    assert got["FD_NO_BRS"].fd and not got["FD_NO_BRS"].brs and got["FD_NO_BRS"].cycle_ms == 0
    ext = got["EXT_CLASSIC"]
    assert (ext.frame_id, ext.extended, ext.fd, ext.brs, ext.cycle_ms, ext.sender) == (0x200, True, False, False, 100, "B")
    assert busload.dbc_bitrates(path) == (250000.0, 2000000.0)
    out = tmp_path / "small.json"
    r = subprocess.run([sys.executable, str(SCRIPT), str(path), "--json", str(out), "--event", "FD_NO_BRS=10"],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    a = json.loads(out.read_text())["assumptions"]
    assert (a["arbitration_bitrate"], a["data_bitrate"]) == (250000.0, 2000000.0)


def test_seamctl_dbc_attributes(db):
    """What CANdb++ and SavvyCAN read: the database name, the bit rates
    (1 Mbit/s arbitration, 5 Mbit/s data, as the DBC's comment says), and
    every message's send type agreeing with its cycle time."""
    assert [b.name for b in db.buses] == ["seamctl"] and db.buses[0].baudrate == 1_000_000
    assert db.dbc.attributes["DBName"].value == "seamctl"
    assert db.dbc.attributes["BaudrateCANFD"].value == 5_000_000
    assert busload.dbc_bitrates(DBC) == (1e6, 5e6)
    for m in db.messages:
        assert m.send_type == ("Cyclic" if m.cycle_time else "Event"), m.name


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("busload") / "out.json"
    proc = subprocess.run([sys.executable, str(SCRIPT), str(DBC), "--json", str(out)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "total load" in proc.stdout and "JOINT_STATE" in proc.stdout
    return json.loads(out.read_text())


def test_load_under_40_percent(result):
    assert result["total_load_percent"] < 40.0
    assert result["within_limit"]
    # the sum of the per-frame shares
    assert result["total_load_percent"] == pytest.approx(sum(r["load_percent"] for r in result["frames"]))
    # event frames: only TASK_MOTION counts, at 100 Hz
    events = {r["name"]: r["rate_hz"] for r in result["frames"] if r["kind"] == "event"}
    assert events.pop("TASK_MOTION") == 100.0 and set(events.values()) == {0.0}


def test_highest_cycle_rate_is_consistent(result):
    """Scaling every cyclic rate so that the fastest runs at the reported rate
    gives exactly the stated load."""
    for key, hz in result["max_fastest_cycle_hz"].items():
        scale = hz / result["fastest_cyclic_hz"]
        load = scale * result["cyclic_load_percent"] + result["event_load_percent"]
        assert load == pytest.approx(float(key))


def test_docs_quote_the_current_numbers(result):
    doc = (ROOT / "docs" / "protocol.md").read_text()
    total = f"{result['total_load_percent']:.2f} %"
    assert total in doc, f"docs/protocol.md does not quote the total load {total}: rerun scripts/busload.py"
    for r in result["frames"]:
        row = re.search(rf"\|\s*0x{r['id']:03X}\s*\|\s*{r['name']}\s*\|(.*)\n", doc)
        assert row, f"no bus-load row for {r['name']} in docs/protocol.md"
        cells = [c.strip() for c in row.group(1).split("|")]
        assert f"{r['bits_nominal']}" in cells and f"{r['bits_data']}" in cells, (r["name"], cells)
        assert f"{r['time_us']:.1f}" in cells, (r["name"], cells)
    for key, hz in result["max_fastest_cycle_hz"].items():
        assert f"{hz:.0f} Hz" in doc, f"docs/protocol.md does not quote the {key} % cycle rate"


def test_secured_variants_replace_their_base(tmp_path):
    """The secured sensor variants are counted only with --secured, and then
    instead of their base messages (one of the two is on the bus)."""
    msgs = busload.parse_dbc(DBC)
    plain = {m.name for m in busload.select_variants(msgs, False)}
    secured = {m.name for m in busload.select_variants(msgs, True)}
    variants = {m.name: m.variant_of for m in msgs if m.variant_of}
    assert variants == {"JOINT_STATE_SEC": "JOINT_STATE", "FT_SENSOR_SEC": "FT_SENSOR"}
    assert not plain & set(variants) and set(variants) <= secured
    assert not secured & set(variants.values())
    assert plain - set(variants.values()) == secured - set(variants)
    out = tmp_path / "secured.json"
    r = subprocess.run([sys.executable, str(SCRIPT), str(DBC), "--secured", "--json", str(out), "--limit", "100"],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    res = json.loads(out.read_text())
    rows = {f["name"]: f for f in res["frames"]}
    assert rows["JOINT_STATE_SEC"]["length"] == 64 and rows["FT_SENSOR_SEC"]["length"] == 48
    assert "JOINT_STATE" not in rows and res["secured_variants"]
