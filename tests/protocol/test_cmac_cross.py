"""AES-CMAC in C (include/seamctl/cmac.h, through build/tests/protocol/cmac_codec)
against Python's ``cryptography`` (OpenSSL's AES-CMAC) on random keys and
messages of random length 0..80, and the truncated verification on right and
wrong tags. The seed is random per run unless $SEAMCTL_CMAC_SEED is set; it is
printed (``pytest -s``) and named in every failure, so a failure replays."""

from __future__ import annotations

import os
import random
import subprocess
from pathlib import Path

import pytest

cmac_mod = pytest.importorskip("cryptography.hazmat.primitives.cmac",
                               reason="cryptography missing: make setup installs it (tools/pyproject.toml)")
algorithms = pytest.importorskip("cryptography.hazmat.primitives.ciphers.algorithms")

ROOT = Path(__file__).resolve().parents[2]
CMAC_CODEC = Path(os.environ.get("SEAMCTL_CMAC_CODEC",
                                 ROOT / "build" / "tests" / "protocol" / "cmac_codec")).resolve()
N_PAIRS = 10_000
MSG_MAX = 80


def ref_cmac(key: bytes, msg: bytes) -> bytes:
    c = cmac_mod.CMAC(algorithms.AES(key))
    c.update(msg)
    return c.finalize()


def run_codec(lines: list[str]) -> list[str]:
    if not CMAC_CODEC.exists():
        pytest.fail(f"{CMAC_CODEC} is missing: run `make test-protocol`")
    proc = subprocess.run([str(CMAC_CODEC)], input="".join(line + "\n" for line in lines),
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, f"cmac_codec exit {proc.returncode}: {proc.stderr.strip()}"
    return proc.stdout.splitlines()


def test_random_pairs_match_cryptography() -> None:
    seed = int(os.environ.get("SEAMCTL_CMAC_SEED", random.SystemRandom().randrange(2**32)))
    print(f"test_cmac_cross: seed {seed} (SEAMCTL_CMAC_SEED={seed} replays it)")
    rng = random.Random(seed)
    cases = []
    for i in range(N_PAIRS):
        key = rng.randbytes(16)
        # every length 0..80 appears; the block boundaries (0, 16, 32, 48, 64, 80) often
        n = i % (MSG_MAX + 1) if i < 4 * (MSG_MAX + 1) else rng.choice(
            [rng.randrange(MSG_MAX + 1), 16 * rng.randrange(6)])
        msg = rng.randbytes(n)
        mac = ref_cmac(key, msg)
        tag_len = rng.randrange(1, 17)
        kind = rng.randrange(3)  # 0 right tag, 1 one bit flipped, 2 random bytes
        tag = bytearray(mac[:tag_len])
        if kind == 1:
            bit = rng.randrange(8 * tag_len)
            tag[bit // 8] ^= 1 << (bit % 8)
        elif kind == 2:
            tag = bytearray(rng.randbytes(tag_len))
        cases.append((key, msg, mac, bytes(tag), tag == mac[:tag_len]))
    lines = [f"{k.hex()} {m.hex() if m else '-'} {t.hex()}" for k, m, _, t, _ in cases]
    answers = run_codec(lines)
    assert len(answers) == len(cases), f"seed {seed}: {len(answers)} answers to {len(cases)} lines"
    bad = []
    for (key, msg, mac, tag, valid), ans in zip(cases, answers):
        got_mac, got_valid = ans.split()
        if got_mac != mac.hex() or int(got_valid) != int(valid):
            bad.append(f"key {key.hex()} msg {msg.hex() or '-'} tag {tag.hex()}: C {ans}, "
                       f"cryptography {mac.hex()} {int(valid)}")
    assert not bad, f"seed {seed}: {len(bad)} of {len(cases)} differ, first: {bad[0]}"
    assert sum(c[4] for c in cases) > N_PAIRS // 4, "the mix should hold many valid tags"


def test_rfc4493_through_codec() -> None:
    key = "2b7e151628aed2a6abf7158809cf4f3c"
    msg = bytes.fromhex("6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e51")
    assert ref_cmac(bytes.fromhex(key), b"").hex() == "bb1d6929e95937287fa37d129b756746"
    assert run_codec([f"{key} - -", f"{key} {msg[:16].hex()} 070a16b4"]) == [
        "bb1d6929e95937287fa37d129b756746 0", "070a16b46b4d4144f79bdd9dd04a287c 1"]


@pytest.mark.parametrize("line, what", [
    ("00", "expected KEYHEX MSGHEX TAGHEX"),
    ("0011 - -", "key: 32 hex digits expected"),
    ("00" * 16 + " 0g -", "message: at most 160 hex digits"),
    ("00" * 16 + " " + "00" * 81 + " -", "message: at most 160 hex digits"),
    ("00" * 16 + " - " + "00" * 17, "tag: at most 32 hex digits"),
])
def test_codec_rejects_bad_lines(line: str, what: str) -> None:
    proc = subprocess.run([str(CMAC_CODEC)], input=line + "\n", capture_output=True, text=True,
                          timeout=30, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().startswith(f"cmac_codec: line 1: {what}"), proc.stderr
