#!/usr/bin/env python3
"""Message-authentication trace for the firmware replay (src/target/replay.h,
kind SC_REPLAY_CMAC): random AES-128 keys (test keys, made here and kept in
build/ only) and messages, every length 0..80 once, then LENGTH_RUNS
messages of 32 bytes (a JOINT_CMD's signed part) and of 48 bytes (a task
frame), each with a tag that is right (from Python's cryptography) or has
one bit flipped. The seed is fixed by default so the build is reproducible.
"""
from __future__ import annotations

import argparse
import random
import struct
from pathlib import Path

from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

MSG_MAX = 80   # SC_REPLAY_CMAC_MSG_MAX
KIND_CMAC = 3  # SC_REPLAY_CMAC
LENGTH_RUNS = 100
SECOC_TAG = 8  # bytes: the 64-bit tag on CAN FD


def cmac(key: bytes, msg: bytes) -> bytes:
    c = CMAC(algorithms.AES(key))
    c.update(msg)
    return c.finalize()


def record(rng: random.Random, n: int, tag_len: int) -> bytes:
    key = rng.randbytes(16)
    msg = rng.randbytes(n)
    tag = bytearray(cmac(key, msg)[:tag_len])
    if rng.random() < 0.5:
        bit = rng.randrange(8 * tag_len)
        tag[bit // 8] ^= 1 << (bit % 8)
    return (b"M" + bytes([n, tag_len]) + key + msg.ljust(MSG_MAX, b"\0") + bytes(tag).ljust(16, b"\0"))


def build(seed: int) -> bytes:
    rng = random.Random(seed)
    out = bytearray(b"SCTR" + struct.pack("<II", 1, KIND_CMAC))
    for n in range(MSG_MAX + 1):
        out += record(rng, n, rng.randrange(1, 17))
    for n in (32, 48):
        for _ in range(LENGTH_RUNS):
            out += record(rng, n, SECOC_TAG)
    out += b"E"
    return bytes(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="trace file to write")
    ap.add_argument("--seed", type=int, default=15, help="random seed (default 15)")
    args = ap.parse_args(argv)
    args.out.write_bytes(build(args.seed))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
