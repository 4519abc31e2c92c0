"""The C codec (include/seamctl/protocol.h) against cantools, both directions,
every message: C-encoded bytes equal cantools' encoding of the same physical
values with the same counter and an independently computed CRC; frames made
by cantools decode in C to cantools' own decoding. Values are random and in
range (a fixed seed), plus every signal at both ends of its range.

Every test runs over the double build and over the float build (the
firmware's codec: scale.h, no double). For the float build the physical
values are rounded to float32 first (what its sc_real holds), cantools
encodes those very values, and a decoded value must equal cantools' decoding
rounded to float32 exactly. An exact rounding tie is moved one float32 step
toward zero: there Python's round() (half to even) and the C code's round()
(half away) legitimately differ; tests/protocol/test_scale.c checks every tie
against the cantools C functions."""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
from conftest import Codec, e2e_crc, f32, f32_step

E2E = {"counter", "crc", "fv", "mac"}  # set by the E2E and SecOC layers, not the encoder
N_RANDOM = 150


def raw_limits(sig) -> tuple[int, int]:
    """Raw integer range of a signal's DBC [min|max]."""
    lo = round((sig.minimum - sig.offset) / sig.scale)
    hi = round((sig.maximum - sig.offset) / sig.scale)
    return lo, hi


def random_value(sig, rng: random.Random, where: str = "random") -> float | int:
    """A physical value inside [min|max], never near a rounding tie."""
    lo, hi = raw_limits(sig)
    if where == "min":
        raw = lo
    elif where == "max":
        raw = hi
    elif sig.choices and rng.random() < 0.8:
        raw = rng.choice(sorted(int(k) for k in sig.choices))
    else:
        raw = rng.randint(lo, hi)
    if sig.scale == 1 and sig.offset == 0:
        return int(raw)
    value = raw * sig.scale + sig.offset
    if where == "random":
        # off-grid by up to 0.3 steps, inside the range
        value += rng.uniform(-0.3, 0.3) * sig.scale
        value = min(max(value, sig.minimum), sig.maximum)
    return value


def as_float32(sig, value):
    """A physical value as the float build holds it (integers unchanged), moved
    off an exact rounding tie (see the module text)."""
    if sig.scale == 1 and sig.offset == 0:
        return value
    v = f32(value)
    if (Fraction(v) / Fraction(repr(sig.scale))).denominator == 2:
        v = f32_step(v, v < 0)
    return v


def for_codec(codec: Codec, msg, values: dict) -> dict:
    """The values the codec under test works with."""
    if codec.precision == "double":
        return values
    sigs = {s.name: s for s in msg.signals}
    return {k: as_float32(sigs[k], v) for k, v in values.items()}


def cantools_frame(db, msg, values: dict, counter: int, strict: bool = True) -> bytes:
    """cantools encoding with counter and the E2E CRC filled in. (strict=False
    for float32 values: at a range end those may lie a hair outside [min|max]
    while still rounding onto it.)"""
    values = {**{s.name: 0 for s in msg.signals if s.name in ("fv", "mac")}, **values}
    data = msg.encode({**values, "counter": counter, "crc": 0}, strict=strict)
    crc = e2e_crc(msg.frame_id, data)
    data = msg.encode({**values, "counter": counter, "crc": crc}, strict=strict)
    # the DBC's crc signal is exactly the last two bytes, little-endian
    assert data[-2:] == crc.to_bytes(2, "little"), msg.name
    return bytes(data)


def c_encode(codec: Codec, msg, values: dict, counter: int) -> str:
    args = " ".join(f"{k}={v!r}" for k, v in values.items())
    return codec.ask(f"E {msg.name} {counter} {args}")


def parse_decoded(answer: str) -> tuple[str, int, dict[str, float]]:
    parts = answer.split()
    assert parts[0] == "OK", answer
    values = {k: float(v) for k, v in (p.split("=", 1) for p in parts[3:])}
    return parts[1], int(parts[2]), values


def value_sets(msg, rng: random.Random):
    sigs = [s for s in msg.signals if s.name not in E2E]
    yield {s.name: random_value(s, rng, "min") for s in sigs}
    yield {s.name: random_value(s, rng, "max") for s in sigs}
    for _ in range(N_RANDOM):
        yield {s.name: random_value(s, rng) for s in sigs}


def message_names():
    import cantools

    from conftest import DBC

    return [m.name for m in cantools.database.load_file(str(DBC)).messages]


@pytest.mark.parametrize("name", message_names())
def test_c_encoder_matches_cantools(db, codec, name):
    msg = db.get_message_by_name(name)
    rng = random.Random(f"encode-{name}")
    for i, values in enumerate(value_sets(msg, rng)):
        counter = (i * 37 + 11) % 256
        values = for_codec(codec, msg, values)
        expect = cantools_frame(db, msg, values, counter, strict=codec.precision == "double")
        answer = c_encode(codec, msg, values, counter)
        assert answer == f"OK {msg.frame_id:03X} {msg.length} {expect.hex().upper()}", (values, counter)


@pytest.mark.parametrize("name", message_names())
def test_c_decoder_reads_cantools_frames(db, codec, name):
    msg = db.get_message_by_name(name)
    rng = random.Random(f"decode-{name}")
    signals = {s.name: s for s in msg.signals}
    for i, values in enumerate(value_sets(msg, rng)):
        counter = (i * 53 + 200) % 256
        values = for_codec(codec, msg, values)
        data = cantools_frame(db, msg, values, counter, strict=codec.precision == "double")
        got_name, got_counter, got = parse_decoded(codec.ask(f"D {msg.frame_id:X} {data.hex()}"))
        assert (got_name, got_counter) == (name, counter)
        ref = msg.decode(data, decode_choices=False, scaling=True)
        assert set(got) == set(ref) - E2E
        for k, v in got.items():
            integer = signals[k].scale == 1 and signals[k].offset == 0
            if codec.precision == "double" or integer:
                tol = 1e-12 * max(1.0, abs(ref[k]))
                assert abs(v - ref[k]) <= tol, (k, v, ref[k])
            else:  # exactly cantools' value rounded to float32
                tol = 2.0 ** -24 * abs(ref[k])
                assert v == f32(ref[k]), (k, v, ref[k])
            # and within half a step of what was sent
            assert abs(v - values[k]) <= 0.5 * signals[k].scale * (1 + 1e-9) + tol, (k, v, values[k])


@pytest.mark.parametrize("name", message_names())
def test_c_decoder_rejects_bad_crc_and_foreign_crc_scheme(db, codec, name):
    msg = db.get_message_by_name(name)
    rng = random.Random(f"reject-{name}")
    values = next(iter(value_sets(msg, rng)))
    data = bytearray(cantools_frame(db, msg, values, 5))
    # every single-byte corruption is a CRC error
    for pos in range(len(data)):
        bad = bytearray(data)
        bad[pos] ^= 1 << rng.randrange(8)
        assert codec.ask(f"D {msg.frame_id:X} {bad.hex()}") == "ERR SC_ERR_CRC"
    # a CRC over the payload only (without the ID bytes) is not accepted
    from conftest import crc16_ccitt_false

    no_id = crc16_ccitt_false(bytes(data[:-2]))
    if no_id != e2e_crc(msg.frame_id, data):
        data[-2:] = no_id.to_bytes(2, "little")
        assert codec.ask(f"D {msg.frame_id:X} {data.hex()}") == "ERR SC_ERR_CRC"


@pytest.mark.parametrize("name", message_names())
def test_c_encoder_refuses_out_of_range(db, codec, name):
    """One step beyond either end of a signal's range, or a non-finite value: no frame."""
    msg = db.get_message_by_name(name)
    for sig in msg.signals:
        if sig.name in E2E:
            continue
        lo, hi = raw_limits(sig)
        if sig.scale == 1 and sig.offset == 0:
            # an integer field of the signal's width: only values above the DBC max exist
            beyond = [str(hi + 1)] if hi < (1 << sig.length) - 1 else []
        elif codec.precision == "double":
            beyond = [repr((hi + 1) * sig.scale + sig.offset), repr((lo - 1) * sig.scale + sig.offset),
                      "nan", "inf", "-inf"]
        else:  # the nearest float32 values at or beyond one step outside
            up, down = f32((hi + 1) * sig.scale), f32((lo - 1) * sig.scale)
            up = up if up >= (hi + 1) * sig.scale else f32_step(up, True)
            down = down if down <= (lo - 1) * sig.scale else f32_step(down, False)
            beyond = [repr(up), repr(down), "nan", "inf", "-inf"]
        for text in beyond:
            answer = codec.ask(f"E {msg.name} 0 {sig.name}={text}")
            assert answer == "ERR SC_ERR_RANGE", (sig.name, text, answer)
