"""pytest configuration of the protocol tests (tests/protocol).

Fixtures:
- ``db``: the DBC loaded with cantools (the reference implementation);
- ``codec``: one running ``proto_codec`` process (the C side: encode/decode
  through include/seamctl/protocol.h), path from $SEAMCTL_PROTO_CODEC or
  build/tests/protocol/proto_codec (``make test-protocol`` builds it); the
  fixture is parametrized: every test that uses it runs once with the double
  build and once with the float build ($SEAMCTL_PROTO_CODEC_F,
  build/tests/protocol/proto_codec_f: the firmware's codec, scale.h), whose
  ``precision`` is "float";

Shared helpers: ``crc16_ccitt_false`` (an independent Python CRC),
``e2e_crc`` (the frame CRC over ID low, ID high, payload[:-2]),
``f32`` / ``f32_step`` (float32 rounding and neighbours).
"""

from __future__ import annotations

import os
import struct
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "src" / "protocol" / "seamctl.dbc"
CODEC = Path(os.environ.get("SEAMCTL_PROTO_CODEC", ROOT / "build" / "tests" / "protocol" / "proto_codec")).resolve()
CODEC_F = Path(os.environ.get("SEAMCTL_PROTO_CODEC_F",
                              ROOT / "build" / "tests" / "protocol" / "proto_codec_f")).resolve()


def f32(x: float) -> float:
    """x rounded to the nearest float32 (what the float build's sc_real holds)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def f32_step(f: float, up: bool) -> float:
    """The float32 next to the float32 value f, towards +inf (up) or -inf."""
    bits = struct.unpack("<I", struct.pack("<f", f))[0]
    key = bits if bits < 0x80000000 else -(bits & 0x7FFFFFFF)
    key += 1 if up else -1
    bits = key if key >= 0 else (0x80000000 | -key)
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def crc16_ccitt_false(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE, bit by bit: poly 0x1021, init 0xFFFF, MSB first."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def e2e_crc(frame_id: int, data: bytes) -> int:
    """The seamctl E2E CRC of a frame: over ID low byte, ID high byte, payload[:-2]."""
    return crc16_ccitt_false(bytes([frame_id & 0xFF, (frame_id >> 8) & 0xFF]) + bytes(data[:-2]))


class Codec:
    """A line-oriented client of the proto_codec helper."""

    def __init__(self, path: Path, precision: str = "double") -> None:
        self.precision = precision
        self.proc = subprocess.Popen(
            [str(path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1
        )

    def ask(self, line: str) -> str:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline()
        if not answer:
            raise RuntimeError(f"proto_codec died (exit {self.proc.poll()}) on: {line}")
        return answer.rstrip("\n")

    def info(self) -> list[str]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write("I\n")
        self.proc.stdin.flush()
        lines = []
        while (line := self.proc.stdout.readline().rstrip("\n")) != "END":
            lines.append(line)
        return lines

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        assert self.proc.wait(timeout=30) == 0, "proto_codec failed (sanitizer report above?)"


@pytest.fixture(scope="session")
def db():
    cantools = pytest.importorskip("cantools", reason="cantools missing: make test-protocol installs it")
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="session", params=["double", "float"])
def codec(request) -> Iterator[Codec]:
    path = CODEC if request.param == "double" else CODEC_F
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make test-protocol`")
    c = Codec(path, request.param)
    yield c
    c.close()
