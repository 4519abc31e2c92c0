#!/usr/bin/env python3
"""Bit-accurate worst-case CAN FD bus load of a DBC.

Usage:
    .venv/bin/python scripts/busload.py src/protocol/seamctl.dbc [--json out.json]
        [--arbitration-bitrate 1000000] [--data-bitrate 5000000]
        [--event TASK_MOTION=100] [--limit 40]

Reads the frames, payload lengths, cycle times (GenMsgCycleTime), frame
formats (VFrameFormat) and CANFD_BRS of every message from the DBC with
cantools' parser, and the bit rates from its Baudrate and BaudrateCANFD
attributes (the options override them), computes each frame's worst-case length on the wire, and
prints per frame the bits at each bit rate, the time on the bus and its share
of the load, then the total and the highest cycle rate the bus would allow.
Exits 1 when the total exceeds --limit percent.

The frame model (ISO 11898-1:2015, CAN FD with ISO CRC), base format:

  arbitration phase, nominal bit rate:
    SOF 1, identifier 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1          = 17
    (extended format: SOF, 11, SRR, IDE, 18, RRS, FDF, res, BRS       = 36)
  data phase, data bit rate (nominal rate when BRS is off):
    ESI 1, DLC 4, data 8*n
    stuff count 4 (3-bit Gray count + parity), CRC 17 (n <= 16) or 21,
    fixed stuff bits: one before the stuff count and one after every
    4 bits of stuff count + CRC: ceil((4 + 17)/4) = 6 or ceil(25/4) = 7,
    CRC delimiter 1
  after the data phase, nominal bit rate:
    ACK slot 1, ACK delimiter 1, EOF 7, intermission 3               = 12

  Dynamic stuffing covers SOF up to the end of the data field. Worst case
  (the classic bound, Tindell/Davis): a stuff bit after the 5th equal bit and
  then after every 4 more, i.e. floor((L - 1) / 4) stuff bits over the L bits
  of the region, counting the one after the last bit. The stuff bits that
  fall within the arbitration field (floor((17 - 1) / 4) = 4) are counted at
  the nominal rate, the rest at the data rate.

  Assumptions: BRS's own bit and a stuff bit right after it at the nominal
  rate (the switch happens at BRS's sample point), the CRC delimiter at the
  data rate (the switch back is at its sample point): the two roughly
  cancel. The transmitter's 1-bit ACK slot (receivers accept 2). No error
  frames, no overload frames, no bus idle: a saturated, error-free bus.
  Classic CAN frames: 34 + 8n stuffable bits (54 + 8n extended), 15-bit CRC,
  then CRC delimiter, ACK 2, EOF 7, intermission 3.

A secured variant (attribute SeamctlSecuredOf = "BASE": a sensor stream
sent authenticated, docs/security.md) is sent instead of BASE, never with
it: by default it is left out (the plain protocol), with --secured it takes
BASE's place (the protocol with every variant in use).

Event frames (GenMsgCycleTime 0) count with the rate given by --event
NAME=HZ (default: TASK_MOTION streamed at 100 Hz) and as negligible
otherwise. The highest cycle rate scales every cyclic frame together
(keeping their ratios; the fastest one at the reported rate) with the event
frames unchanged.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
DEFAULT_EVENTS = {"TASK_MOTION": 100.0}


@dataclass
class FrameBits:
    """Worst-case length of one frame, split by bit rate."""

    nominal: int                  # bits at the arbitration (nominal) bit rate
    data: int                     # bits at the data bit rate (0 for classic / no BRS: counted in nominal)
    parts: dict[str, int] = field(default_factory=dict)  # named fields, for the record

    @property
    def total(self) -> int:
        return self.nominal + self.data


def worst_stuff_bits(n_bits: int) -> int:
    """Worst-case dynamic stuff bits over a region of n_bits: floor((n - 1) / 4)."""
    return max(0, (n_bits - 1) // 4)


def fd_frame_bits(payload: int, extended: bool = False, brs: bool = True) -> FrameBits:
    """Worst-case bits of a CAN FD data frame with `payload` bytes (ISO CRC)."""
    if payload not in FD_LENGTHS:
        raise ValueError(f"{payload} is not a CAN FD payload length")
    arb = 36 if extended else 17
    stuff_arb = worst_stuff_bits(arb)
    control = 1 + 4  # ESI, DLC
    data = 8 * payload
    stuff_total = worst_stuff_bits(arb + control + data)
    stuff_data = stuff_total - stuff_arb
    crc = 17 if payload <= 16 else 21
    stuff_count = 4
    fixed_stuff = math.ceil((stuff_count + crc) / 4)
    crc_delim = 1
    tail = 1 + 1 + 7 + 3  # ACK slot, ACK delimiter, EOF, intermission
    parts = {
        "arbitration": arb, "arbitration_stuff": stuff_arb, "esi_dlc": control, "data": data,
        "data_stuff": stuff_data, "stuff_count": stuff_count, "crc": crc, "fixed_stuff": fixed_stuff,
        "crc_delimiter": crc_delim, "ack_eof_ifs": tail,
    }
    nominal = arb + stuff_arb + tail
    fast = control + data + stuff_data + stuff_count + crc + fixed_stuff + crc_delim
    if not brs:
        return FrameBits(nominal + fast, 0, parts)
    return FrameBits(nominal, fast, parts)


def classic_frame_bits(payload: int, extended: bool = False) -> FrameBits:
    """Worst-case bits of a classic CAN data frame (0..8 bytes)."""
    if not 0 <= payload <= 8:
        raise ValueError(f"{payload} is not a classic CAN payload length")
    stuffable = (54 if extended else 34) + 8 * payload  # SOF .. end of CRC
    stuff = worst_stuff_bits(stuffable)
    tail = 1 + 2 + 7 + 3  # CRC delimiter, ACK slot + delimiter, EOF, intermission
    parts = {"stuffable": stuffable, "stuff": stuff, "tail": tail}
    return FrameBits(stuffable + stuff + tail, 0, parts)


@dataclass
class Message:
    """One BO_ of the DBC, with the attributes that matter for bus load."""

    frame_id: int
    name: str
    length: int
    sender: str
    cycle_ms: int = 0
    extended: bool = False
    fd: bool = False
    brs: bool = False
    variant_of: str = ""


def select_variants(messages: list[Message], secured: bool) -> list[Message]:
    """The messages on the bus: each secured variant instead of its base
    (`secured`), or the bases alone."""
    replaced = {m.variant_of for m in messages if m.variant_of}
    if secured:
        return [m for m in messages if m.name not in replaced]
    return [m for m in messages if not m.variant_of]


def _load(path: Path) -> object:
    import cantools
    try:
        return cantools.database.load_file(str(path))
    except OSError:
        raise
    except Exception as exc:  # cantools raises several unrelated types
        raise ValueError(f"{path}: cannot load the DBC: {exc}") from None


def _attribute(db: object, owner: object, name: str) -> object | None:
    """A DBC attribute of `owner` (a message's or the database's ``dbc``
    specifics), else its BA_DEF_DEF_ default; an ENUM value as its name."""
    definition = db.dbc.attribute_definitions.get(name)  # type: ignore[attr-defined]
    attr = owner.attributes.get(name) if owner is not None else None  # type: ignore[attr-defined]
    value = attr.value if attr is not None else (definition.default_value if definition is not None else None)
    if definition is not None and definition.choices and isinstance(value, int):
        return definition.choices[value] if value < len(definition.choices) else str(value)
    return value


def parse_dbc(path: Path) -> list[Message]:
    """The messages of a DBC file with their cycle time and frame format (cantools)."""
    db = _load(path)
    out = []
    for m in db.messages:  # type: ignore[attr-defined]
        brs = m.is_fd and str(_attribute(db, m.dbc, "CANFD_BRS")) == "1"
        out.append(Message(m.frame_id, m.name, m.length, m.senders[0] if m.senders else "",
                           cycle_ms=int(m.cycle_time or 0), extended=m.is_extended_frame, fd=m.is_fd, brs=brs,
                           variant_of=str(_attribute(db, m.dbc, "SeamctlSecuredOf") or "")))
    return sorted(out, key=lambda x: x.frame_id)


def dbc_bitrates(path: Path) -> tuple[float | None, float | None]:
    """(arbitration, data) bit rates of the DBC's Baudrate and BaudrateCANFD attributes (None if absent)."""
    db = _load(path)
    rates = []
    for name in ("Baudrate", "BaudrateCANFD"):
        v = _attribute(db, db.dbc, name)  # type: ignore[attr-defined]
        rates.append(float(v) if v is not None else None)
    return rates[0], rates[1]


def frame_bits(msg: Message) -> FrameBits:
    if msg.fd:
        return fd_frame_bits(msg.length, msg.extended, msg.brs)
    return classic_frame_bits(msg.length, msg.extended)


def analyse(messages: list[Message], arb_bps: float, data_bps: float,
            events: dict[str, float], limit: float) -> dict:
    """The load table (a JSON-ready dict)."""
    rows = []
    for msg in messages:
        bits = frame_bits(msg)
        time_us = bits.nominal / arb_bps * 1e6 + bits.data / data_bps * 1e6
        if msg.cycle_ms > 0:
            rate, kind = 1000.0 / msg.cycle_ms, "cyclic"
        else:
            rate, kind = events.get(msg.name, 0.0), "event"
        rows.append({
            "name": msg.name, "id": msg.frame_id, "length": msg.length, "sender": msg.sender,
            "fd": msg.fd, "brs": msg.brs, "cycle_ms": msg.cycle_ms, "kind": kind, "rate_hz": rate,
            "bits_nominal": bits.nominal, "bits_data": bits.data, "bits_total": bits.total,
            "parts": bits.parts, "time_us": time_us, "load_percent": rate * time_us * 1e-4,
        })
    cyclic = sum(r["load_percent"] for r in rows if r["kind"] == "cyclic")
    event = sum(r["load_percent"] for r in rows if r["kind"] == "event")
    fastest_hz = max((r["rate_hz"] for r in rows if r["kind"] == "cyclic"), default=0.0)

    def max_rate(load_limit: float) -> float | None:
        if cyclic <= 0.0 or load_limit <= event:
            return None
        return fastest_hz * (load_limit - event) / cyclic

    return {
        "assumptions": {
            "arbitration_bitrate": arb_bps, "data_bitrate": data_bps,
            "stuffing": "worst case: floor((L-1)/4) dynamic stuff bits over SOF..data field; "
                        "those within the arbitration field at the nominal rate",
            "phases": "SOF..BRS and ACK slot..intermission at the nominal rate; "
                      "ESI..CRC delimiter at the data rate (with BRS)",
            "ack_slot_bits": 1, "intermission_bits": 3,
            "event_rates_hz": events, "other_event_frames": "negligible (0 Hz)",
            "bus": "saturated and error-free (no error, overload or idle bits)",
        },
        "frames": rows,
        "cyclic_load_percent": cyclic,
        "event_load_percent": event,
        "total_load_percent": cyclic + event,
        "limit_percent": limit,
        "within_limit": cyclic + event < limit,
        "fastest_cyclic_hz": fastest_hz,
        "max_fastest_cycle_hz": {"100": max_rate(100.0), str(int(limit)): max_rate(limit)},
    }


def format_table(result: dict) -> str:
    a = result["assumptions"]
    lines = [
        f"CAN FD bus load, arbitration {a['arbitration_bitrate'] / 1e6:g} Mbit/s, "
        f"data {a['data_bitrate'] / 1e6:g} Mbit/s, worst-case stuffing",
        f"{'ID':>5}  {'message':<15} {'len':>3} {'cycle':>7} {'rate/Hz':>8} "
        f"{'bits@arb':>8} {'bits@data':>9} {'time/us':>8} {'load/%':>7}",
    ]
    for r in result["frames"]:
        cycle = f"{r['cycle_ms']} ms" if r["kind"] == "cyclic" else "event"
        lines.append(
            f"0x{r['id']:03X}  {r['name']:<15} {r['length']:>3} {cycle:>7} {r['rate_hz']:>8.0f} "
            f"{r['bits_nominal']:>8} {r['bits_data']:>9} {r['time_us']:>8.1f} {r['load_percent']:>7.3f}"
        )
    limit = result["limit_percent"]
    lines += [
        f"cyclic load {result['cyclic_load_percent']:.2f} %, event load {result['event_load_percent']:.2f} % "
        f"(event rates: {', '.join(f'{k} {v:g} Hz' for k, v in a['event_rates_hz'].items()) or 'none'}; "
        f"other event frames negligible)",
        f"total load {result['total_load_percent']:.2f} % (limit {limit:g} %: "
        f"{'OK' if result['within_limit'] else 'EXCEEDED'})",
    ]
    fastest = result["fastest_cyclic_hz"]
    for key, value in result["max_fastest_cycle_hz"].items():
        if value is not None:
            lines.append(
                f"highest cycle rate at {key} % load: {value:.0f} Hz for the {fastest:g} Hz frames "
                f"(period {1e6 / value:.0f} us), the other cyclic frames scaled with them"
            )
    return "\n".join(lines)


def parse_events(items: list[str] | None) -> dict[str, float]:
    if items is None:
        return dict(DEFAULT_EVENTS)
    events = {}
    for item in items:
        name, sep, rate = item.partition("=")
        if not sep:
            raise argparse.ArgumentTypeError(f"--event wants NAME=HZ, got {item!r}")
        events[name] = float(rate)
    return events


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="See docs/protocol.md for the table of seamctl.dbc.")
    parser.add_argument("dbc", type=Path, help="the DBC file")
    parser.add_argument("--json", type=Path, help="also write the full result as JSON to this file")
    parser.add_argument("--arbitration-bitrate", type=float, metavar="BPS",
                        help="nominal bit rate (default: the DBC's Baudrate, else 1e6)")
    parser.add_argument("--data-bitrate", type=float, metavar="BPS",
                        help="data-phase bit rate with BRS (default: the DBC's BaudrateCANFD, else 5e6)")
    parser.add_argument("--event", action="append", metavar="NAME=HZ",
                        help="rate of an event frame (repeatable; default TASK_MOTION=100)")
    parser.add_argument("--secured", action="store_true",
                        help="the secured variants (SeamctlSecuredOf) instead of their base messages")
    parser.add_argument("--limit", type=float, default=40.0, metavar="PERCENT",
                        help="load limit; exit status 1 above it (default 40)")
    args = parser.parse_args(argv)
    try:
        events = parse_events(args.event)
        messages = select_variants(parse_dbc(args.dbc), args.secured)
        arb_dbc, data_dbc = dbc_bitrates(args.dbc)
    except (OSError, argparse.ArgumentTypeError, ValueError) as exc:
        print(f"busload: {exc}", file=sys.stderr)
        return 2
    unknown = set(events) - {m.name for m in messages}
    if unknown:
        print(f"busload: --event names no message of the DBC: {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    arb = args.arbitration_bitrate or arb_dbc or 1e6
    data = args.data_bitrate or data_dbc or 5e6
    result = analyse(messages, arb, data, events, args.limit)
    result["dbc"] = str(args.dbc)
    result["secured_variants"] = args.secured
    print(format_table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["within_limit"] else 1


if __name__ == "__main__":
    sys.exit(main())
