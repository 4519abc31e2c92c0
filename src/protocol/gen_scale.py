#!/usr/bin/env python3
"""Generate the float build's exact signal scaling (seamctl_scale.h) from the DBC.

The cantools-generated codec (build/gen/seamctl_dbc.c) scales every signal
in double: raw = round(v / scale), v = raw * scale. A Cortex-M4F has no
double-precision FPU, so the float build (SC_REAL_FLOAT) scales with the
integer and single-precision routines of src/protocol/scale.h instead, fed
with per-signal constants that this script computes from the DBC through
cantools' Python database API. The constants make the float routines give
exactly what the double build gives for every float input:

* ``above``, ``below``: frames.c's double build accepts a value v when
  ``v > decode(LO) - 0.49 lsb`` and ``v < decode(HI) + 0.49 lsb`` (LO, HI the
  limits of the raw field's C type, the arithmetic in double). For a float v
  these are ``v > above`` and ``v < below`` with ``above`` the largest float
  not above the double threshold and ``below`` the smallest float not below
  it (computed here, in Python's IEEE double arithmetic, the same operations).
* ``pow10``: the scale must be 10^-k (offset 0); the routine computes
  round(|v| 10^k) exactly in integers.
* ``tie_toward_zero_from``: at an exact tie (|v| 10^k = n + 1/2), the double
  build's result depends on the representation error of the scale's double
  s_d: v / s_d = x (s / s_d). If s_d < s the quotient lies beyond the tie
  (round() goes away from zero). If s_d > s it lies below the tie by
  x (1 - s/s_d), and the division returns x itself (then round() goes away
  from zero) exactly when that is less than half an ulp of x, i.e. when the
  mantissa m of x (1 <= m < 2) is below T = 2^-53 / (1 - s/s_d); otherwise
  the double just below x, which rounds toward zero. The constant is
  ceil(T 2^43) (compared with x's mantissa as a 44-bit integer), or 0 when no
  tie rounds toward zero (s_d < s, or T >= 2).

Decoding needs no constant beyond 10^k: (float)raw / 10^k is correctly
rounded for |raw| <= 2^24, and so is the wide routine above that; the double
build's (float)(raw * s_d) equals the correctly rounded value unless raw / 10^k
is exactly halfway between two floats, which needs an odd 25-bit multiple of
5^k and so |raw| >= 5^k 2^24. The script checks that no signal's range allows
that, and every other precondition of the routines, and stops with the
signal's name if one fails. tests/protocol/test_scale.c then checks the
routines against the cantools-generated double functions, signal by signal.

  gen_scale.py --out build/gen/seamctl_scale.h src/protocol/seamctl.dbc
"""
from __future__ import annotations

import argparse
import math
import struct
from fractions import Fraction
from typing import Dict, List, Tuple

import cantools
from cantools.database.can.c_source import camel_to_snake_case

PREFIX = "seamctl_dbc"


def f32_nearest(x: float) -> float:
    """x rounded to the nearest float32 (ties to even), as a Python float."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def f32_step(f: float, up: bool) -> float:
    """The float32 next to the float32 value f, towards +inf (up) or -inf."""
    bits = struct.unpack("<I", struct.pack("<f", f))[0]
    key = bits if bits < 0x80000000 else -(bits & 0x7FFFFFFF)  # monotonic in f
    if key == 0 and bits != 0:  # -0.0 orders as +0.0
        key = 0
    key += 1 if up else -1
    bits = key if key >= 0 else (0x80000000 | -key)
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def f32_down(t: float) -> float:
    """The largest float32 <= t."""
    f = f32_nearest(t)
    return f if f <= t else f32_step(f, False)


def f32_up(t: float) -> float:
    """The smallest float32 >= t."""
    f = f32_nearest(t)
    return f if f >= t else f32_step(f, True)


def c_float(f: float) -> str:
    """An exact C99 hexadecimal float literal of a float32 value."""
    if f == 0.0:
        return "-0.0f" if math.copysign(1.0, f) < 0 else "0.0f"
    return f.hex() + "f"


def c_type(sig) -> Tuple[str, int, int]:
    """The C type cantools gives the raw field, with its limits."""
    for bits in (8, 16, 32, 64):
        if sig.length <= bits:
            break
    if sig.is_signed:
        return "int%d_t" % bits, -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    return "uint%d_t" % bits, 0, (1 << bits) - 1


def decimal_exponent(msg, sig) -> int:
    """k with scale = 10^-k exactly (as the DBC writes it), or an error."""
    scale = Fraction(repr(sig.scale))
    for k in range(1, 7):
        if scale == Fraction(1, 10 ** k):
            return k
    raise SystemExit("gen_scale: %s.%s: scale %r is not 10^-k with 1 <= k <= 6"
                     % (msg.name, sig.name, sig.scale))


def tie_constant(k: int) -> int:
    """ceil(T 2^43) as explained in the module text, or 0 (no tie goes toward zero)."""
    s = Fraction(1, 10 ** k)
    s_d = Fraction(float("1e-%d" % k))  # the double the C literal becomes
    if s_d <= s:
        return 0
    eps = 1 - s / s_d
    t = Fraction(1, 1 << 53) / eps
    if t >= 2:
        return 0
    scaled = t * (1 << 43)
    if scaled.denominator == 1:
        raise SystemExit("gen_scale: 1e-%d: the tie threshold is exact; the rule needs a look" % k)
    return max(math.ceil(scaled), 1 << 43)


def params(msg, sig) -> Tuple[str, Tuple]:
    """(C type, parameter tuple) of one scaled signal; checks the preconditions."""
    name = "%s.%s" % (msg.name, sig.name)
    if sig.offset != 0 or sig.is_float:
        raise SystemExit("gen_scale: %s: offset or float signal: not supported" % name)
    k = decimal_exponent(msg, sig)
    ctype, lo, hi = c_type(sig)
    if ctype not in ("int16_t", "uint16_t", "int32_t"):
        raise SystemExit("gen_scale: %s: raw type %s: frames.c has no encoder for it" % (name, ctype))
    s_d = float("1e-%d" % k)
    # frames.c's double build: decode(LO) - 0.49 * (decode(1) - decode(0)), and + for HI
    lsb = (1.0 * s_d) - (0.0 * s_d)
    margin = 0.49 * lsb
    above = f32_down(float(lo) * s_d - margin)
    below = f32_up(float(hi) * s_d + margin)
    if not (abs(above) < 2.0 ** 23 and abs(below) < 2.0 ** 23):
        raise SystemExit("gen_scale: %s: |value| may reach 2^23: the encoder needs a look" % name)
    raw_lo = round((sig.minimum - sig.offset) / sig.scale)
    raw_hi = round((sig.maximum - sig.offset) / sig.scale)
    wide = max(abs(raw_lo), abs(raw_hi)) > (1 << 24)
    if wide and 5 ** k * (1 << 24) <= max(abs(raw_lo), abs(raw_hi)):
        raise SystemExit("gen_scale: %s: raw / 10^%d can be a float midpoint: decode needs a look" % (name, k))
    if 10 ** k >= (1 << 20):
        raise SystemExit("gen_scale: %s: 10^%d too large for the wide decoder" % (name, k))
    return ctype, (c_float(above), c_float(below), k, tie_constant(k))


def generate(dbc_path: str) -> str:
    db = cantools.database.load_file(dbc_path)
    sets: Dict[Tuple, int] = {}
    signals: List[Tuple[str, str, str, int, str, int, int]] = []
    for msg in db.messages:
        mname = camel_to_snake_case(msg.name)
        for sig in msg.signals:
            if sig.scale == 1 and sig.offset == 0:
                continue  # integer signals go through the generated code as they are
            ctype, p = params(msg, sig)
            key = (ctype,) + p
            idx = sets.setdefault(key, len(sets))
            raw_lo = round((sig.minimum - sig.offset) / sig.scale)
            raw_hi = round((sig.maximum - sig.offset) / sig.scale)
            signals.append((mname, camel_to_snake_case(sig.name), ctype, idx,
                            "%s.%s" % (msg.name, sig.name), raw_lo, raw_hi))
    out = [
        "/* Generated by src/protocol/gen_scale.py from %s: do not edit." % dbc_path,
        " * The float build's exact scaling constants of every scaled signal",
        " * (src/protocol/scale.h explains them); include scale.h first. */",
        "#ifndef SEAMCTL_SCALE_H",
        "#define SEAMCTL_SCALE_H",
        "",
        "/** One entry per distinct (raw type, scale) of the DBC's scaled signals. */",
        "static const sc_scale seamctl_scale_param[%d] = {" % len(sets),
    ]
    for key, idx in sorted(sets.items(), key=lambda kv: kv[1]):
        ctype, above, below, k, tie = key
        out.append("    /* %d: %s, scale 1e-%d */ {%s, %s, %d.0f, %du, UINT64_C(%d)}," %
                   (idx, ctype, k, above, below, 10 ** k, 10 ** k, tie))
    out.append("};")
    out.append("")
    out.append("/* per signal: its parameters (SEAMCTL_SCALE_<message>_<signal>) and raw C type (_T) */")
    for mname, sname, ctype, idx, _, _, _ in signals:
        out.append("#define SEAMCTL_SCALE_%s_%s (&seamctl_scale_param[%d])" % (mname, sname, idx))
        out.append("#define SEAMCTL_SCALE_%s_%s_T %s" % (mname, sname, ctype))
    out.append("")
    out.append("/** Number of scaled signals (the check table's length). */")
    out.append("#define SEAMCTL_SCALE_SIGNAL_COUNT %d" % len(signals))
    out.append("")
    out.append("#ifdef SEAMCTL_SCALE_CHECK")
    out.append("/* The test hook of tests/protocol/test_scale.c: every scaled signal with")
    out.append(" * its cantools-generated double functions (needs seamctl_dbc.h). */")
    for mname, sname, ctype, idx, _, _, _ in signals:
        f = "%s_%s_%s" % (PREFIX, mname, sname)
        out.append("static int64_t chk_enc_%s_%s(double v) { return (int64_t)%s_encode(v); }" % (mname, sname, f))
        out.append("static double chk_dec_%s_%s(int64_t r) { return %s_decode((%s)r); }" % (mname, sname, f, ctype))
        out.append("static int chk_rng_%s_%s(int64_t r) { return %s_is_in_range((%s)r) ? 1 : 0; }"
                   % (mname, sname, f, ctype))
    out.append("/** One scaled signal for the check: name, parameters, reference functions, limits. */")
    out.append("typedef struct {")
    out.append("    const char *name;            /**< MESSAGE.signal */")
    out.append("    const sc_scale *param;       /**< the float build's constants */")
    out.append("    int64_t (*enc)(double);      /**< cantools: round(v / scale) into the raw C type */")
    out.append("    double (*dec)(int64_t);      /**< cantools: raw * scale */")
    out.append("    int (*in_range)(int64_t);    /**< cantools: raw inside the DBC's [min|max] */")
    out.append("    int64_t type_lo, type_hi;    /**< limits of the raw C type */")
    out.append("    int64_t raw_lo, raw_hi;      /**< the DBC range as raw values */")
    out.append("} seamctl_scale_check;")
    out.append("static const seamctl_scale_check seamctl_scale_checks[SEAMCTL_SCALE_SIGNAL_COUNT] = {")
    for mname, sname, ctype, idx, full, raw_lo, raw_hi in signals:
        lo, hi = {"int16_t": ("INT16_MIN", "INT16_MAX"), "uint16_t": ("0", "UINT16_MAX"),
                  "int32_t": ("INT32_MIN", "INT32_MAX")}[ctype]
        n = "%s_%s" % (mname, sname)
        out.append('    {"%s", &seamctl_scale_param[%d], chk_enc_%s, chk_dec_%s, chk_rng_%s, %s, %s, '
                   'INT64_C(%d), INT64_C(%d)},' % (full, idx, n, n, n, lo, hi, raw_lo, raw_hi))
    out.append("};")
    out.append("#endif /* SEAMCTL_SCALE_CHECK */")
    out.append("")
    out.append("#endif /* SEAMCTL_SCALE_H */")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dbc", help="the DBC (src/protocol/seamctl.dbc)")
    ap.add_argument("--out", required=True, help="the header to write")
    args = ap.parse_args()
    text = generate(args.dbc)
    with open(args.out, "w", encoding="ascii") as f:
        f.write(text)


if __name__ == "__main__":
    main()
