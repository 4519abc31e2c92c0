#!/usr/bin/env python3
"""Generate include/seamctl/protocol_wire.h, the wire limits, from the DBC.

For every scaled signal (scale other than 1) the header defines, in the
signal's physical unit:

  SC_PROTO_<MSG>_<SIG>_RES       the resolution (the DBC's scale)
  SC_PROTO_<MSG>_<SIG>_MIN/_MAX  the DBC's [min|max]
  SC_PROTO_<MSG>_<SIG>_SAFE_MAX  max - RES: the largest magnitude a sender
                                 clamps to (symmetrically for a signed
                                 signal) so that rounding to RES never
                                 leaves [min|max]

For every message with a `fv` and a `mac` signal (SecOC-secured,
docs/security.md) it defines the byte offsets of the two fields

  SC_PROTO_<MSG>_FV_BYTE, SC_PROTO_<MSG>_MAC_BYTE

and SC_PROTO_SECURED_TABLE(X), one X(MSG) per secured message in DBC
order; the script stops when the fields are not whole bytes, the 4-byte
freshness value is not right before the 8-byte tag, or the tag does not end
where the CRC's two last bytes begin (at most padding between).

A message with the attribute SeamctlSecuredOf = "BASE" is the secured
variant of BASE (a sensor stream sent authenticated, docs/security.md): it
must carry every signal of BASE but the CRC with the same definition at the
same bit, then fv, mac and its CRC. So BASE's decoder reads it and BASE's
limits are its limits (none are generated for it); the header defines

  SC_PROTO_SECURED_VARIANT_TABLE(X), one X(VARIANT, BASE) per variant

and the script stops, naming the signal, when a variant's layout differs.

Signals that differ only by a trailing index (qd1..qd6, f1..f3, n1x..n3z)
share one name (QD, F, N) when their scale and range agree; the script stops
with the signal's name when they do not. Numbers are copied as exact decimals
(Python's Decimal of the DBC's text), so `(sc_real)SC_PROTO_..._SAFE_MAX` is
the same literal a hand-written constant would be.

  gen_wire.py --out include/seamctl/protocol_wire.h src/protocol/seamctl.dbc
  gen_wire.py --check include/seamctl/protocol_wire.h src/protocol/seamctl.dbc

--check exits 1 (naming the file) when the committed header is not what the
DBC gives; `make test-protocol` runs it.
"""
from __future__ import annotations

import argparse
import re
import sys
from decimal import Decimal
from typing import Dict, List, Tuple

SGPOS = re.compile(r"^\s*SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@")
BOLEN = re.compile(r"^BO_\s+\d+\s+(\w+)\s*:\s*(\d+)")
SG = re.compile(r"^\s*SG_\s+(\w+)\s*:\s*\d+\|\d+@[01][+-]\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]")
BO = re.compile(r"^BO_\s+\d+\s+(\w+)\s*:")
BOID = re.compile(r"^BO_\s+(\d+)\s+(\w+)\s*:")
SGDEF = re.compile(r"^\s*SG_\s+(\w+)\s*:\s*(.*?)\s*\"[^\"]*\"\s*\w+\s*$")
VARIANT = re.compile(r'^BA_\s+"SeamctlSecuredOf"\s+BO_\s+(\d+)\s+"(\w+)"\s*;')


def variants(path: str) -> List[Tuple[str, str]]:
    """(variant, base) of every message with SeamctlSecuredOf, in DBC order,
    after checking that the variant carries its base's signals unchanged."""
    names: Dict[int, str] = {}
    sigs: Dict[str, Dict[str, str]] = {}
    order: List[str] = []
    of: Dict[str, str] = {}
    msg = None
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            m = BOID.match(line)
            if m:
                msg = m.group(2)
                names[int(m.group(1))] = msg
                sigs[msg] = {}
                order.append(msg)
                continue
            m = SGDEF.match(line)
            if m and msg is not None:
                sigs[msg][m.group(1)] = m.group(2)
                continue
            m = VARIANT.match(line)
            if m:
                of[names[int(m.group(1))]] = m.group(2)
    rows = []
    for name in order:
        base = of.get(name)
        if not base:
            continue
        if base not in sigs or base in of:
            raise SystemExit(f"gen_wire: {name}: SeamctlSecuredOf names {base!r}, not a plain message of the DBC")
        for sig, definition in sigs[base].items():
            if sig != "crc" and sigs[name].get(sig) != definition:
                raise SystemExit(f"gen_wire: {name}.{sig}: must be {base}.{sig} unchanged ({definition})")
        extra = set(sigs[name]) - set(sigs[base])
        if extra != {"fv", "mac"}:
            raise SystemExit(f"gen_wire: {name}: may add fv and mac to {base}'s signals only, adds {sorted(extra)}")
        rows.append((name, base))
    return rows


def fmt(d: Decimal) -> str:
    s = format(d.normalize(), "f")
    return s if "." in s or "e" in s else s + ".0"


def parse(path: str) -> List[Tuple[str, str, Decimal, Decimal, Decimal]]:
    rows = []
    msg = None
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            m = BO.match(line)
            if m:
                msg = m.group(1)
                continue
            m = SG.match(line)
            if m and msg is not None:
                name, scale, offset, lo, hi = m.groups()
                if Decimal(offset) != 0:
                    raise SystemExit(f"gen_wire: {msg}.{name}: offset {offset} not supported")
                if Decimal(scale) != 1:
                    rows.append((msg, name, Decimal(scale), Decimal(lo), Decimal(hi)))
    return rows


def secured(path: str) -> List[Tuple[str, int, int]]:
    """(message, fv byte, mac byte) of every message with fv and mac signals."""
    msgs: Dict[str, Dict[str, Tuple[int, int]]] = {}
    lens: Dict[str, int] = {}
    order: List[str] = []
    msg = None
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            m = BOLEN.match(line)
            if m:
                msg = m.group(1)
                lens[msg] = int(m.group(2))
                msgs[msg] = {}
                order.append(msg)
                continue
            m = SGPOS.match(line)
            if m and msg is not None:
                msgs[msg][m.group(1)] = (int(m.group(2)), int(m.group(3)))
    rows = []
    for name in order:
        sig = msgs[name]
        if "fv" not in sig and "mac" not in sig:
            continue
        fv, mac, crc = sig.get("fv"), sig.get("mac"), sig.get("crc")
        if fv is None or mac is None or crc is None:
            raise SystemExit(f"gen_wire: {name}: a secured message needs fv, mac and crc signals")
        if fv[1] != 32 or mac[1] != 64 or fv[0] % 8 or mac[0] != fv[0] + 32:
            raise SystemExit(f"gen_wire: {name}: fv (32 bits) must be whole bytes right before mac (64 bits)")
        if crc[0] != (lens[name] - 2) * 8 or mac[0] + 64 > crc[0]:
            raise SystemExit(f"gen_wire: {name}: mac must end before the crc in the last two bytes")
        rows.append((name, fv[0] // 8, mac[0] // 8))
    return rows


def render(dbc: str) -> str:
    groups: Dict[Tuple[str, str], Tuple[Decimal, Decimal, Decimal, str]] = {}
    order: List[Tuple[str, str]] = []
    var = variants(dbc)
    for msg, name, res, lo, hi in parse(dbc):
        if msg in {v for v, _ in var}:
            continue  # its base's limits
        base = re.sub(r"\d+[xyz]?$", "", name) or name
        key = (msg, base.upper())
        if key in groups:
            if groups[key][:3] != (res, lo, hi):
                raise SystemExit(f"gen_wire: {msg}.{name}: scale or range differs from {groups[key][3]}")
            continue
        groups[key] = (res, lo, hi, name)
        order.append(key)
    out = [
        "/* Generated by src/protocol/gen_wire.py from src/protocol/seamctl.dbc: do not edit.",
        " * The wire limits of every scaled signal, physical units (protocol.h, \"Wire limits\").",
        " * `make test-protocol` fails when this file is not what the DBC gives. */",
        "#ifndef SEAMCTL_PROTOCOL_WIRE_H",
        "#define SEAMCTL_PROTOCOL_WIRE_H",
        "",
    ]
    for msg, sig in order:
        res, lo, hi, first = groups[(msg, sig)]
        p = f"SC_PROTO_{msg}_{sig}"
        out.append(f"/* {msg}.{first}{' (and its siblings)' if sig != first.upper() else ''}: "
                   f"scale {fmt(res)}, [{fmt(lo)}|{fmt(hi)}] */")
        out.append(f"#define {p}_RES {fmt(res)}")
        out.append(f"#define {p}_MIN {'(' + fmt(lo) + ')' if lo < 0 else fmt(lo)}")
        out.append(f"#define {p}_MAX {fmt(hi)}")
        out.append(f"#define {p}_SAFE_MAX {fmt(hi - res)}")
    rows = secured(dbc)
    if rows:
        out += ["", "/* SecOC-secured messages: byte offsets of the freshness value (4 bytes LE) and", " * the truncated MAC (8 bytes) in the payload (docs/security.md). */"]
        for name, fvb, macb in rows:
            out.append(f"#define SC_PROTO_{name}_FV_BYTE {fvb}u")
            out.append(f"#define SC_PROTO_{name}_MAC_BYTE {macb}u")
        out.append("/* X(MSG) for every secured message, in DBC order. */")
        out.append("#define SC_PROTO_SECURED_TABLE(X) " + " ".join(f"X({n})" for n, _, _ in rows))
    if var:
        out += ["/* X(VARIANT, BASE) for every secured variant of a plain message (SeamctlSecuredOf):",
                " * BASE's signals at the same bits, then fv, mac and the CRC. */"]
        out.append("#define SC_PROTO_SECURED_VARIANT_TABLE(X) " + " ".join(f"X({v}, {b})" for v, b in var))
    out += ["", "#endif /* SEAMCTL_PROTOCOL_WIRE_H */", ""]
    return "\n".join(out)


def main(argv: List[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", help="write the header here")
    g.add_argument("--check", help="compare this header with the DBC's")
    ap.add_argument("dbc")
    a = ap.parse_args(argv)
    text = render(a.dbc)
    if a.out:
        with open(a.out + ".tmp", "w", encoding="utf-8") as fh:
            fh.write(text)
        import os
        os.replace(a.out + ".tmp", a.out)
        return 0
    try:
        with open(a.check, encoding="utf-8") as fh:
            have = fh.read()
    except OSError as e:
        print(f"gen_wire: {a.check}: {e.strerror}", file=sys.stderr)
        return 1
    if have != text:
        print(f"gen_wire: {a.check} differs from what {a.dbc} gives: run "
              f"python3 src/protocol/gen_wire.py --out {a.check} {a.dbc}", file=sys.stderr)
        return 1
    print(f"gen_wire: {a.check} matches {a.dbc}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
