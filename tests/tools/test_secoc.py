"""seamctl.secoc: key files (keygen, load_key's refusals), the signer and the
verifier of the SecOC fields, and the tag against cryptography's CMAC over
exactly the bytes secoc.h documents."""
from __future__ import annotations

import os
import stat

import pytest
from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

from seamctl import bus, cli, secoc


def test_keygen_makes_private_keys_and_keeps_them(tmp_path, capsys):
    d = tmp_path / "k"
    assert cli.main(["keygen", str(d)]) == 0
    assert stat.S_IMODE(d.stat().st_mode) == 0o700
    keys = {}
    for name, f in secoc.KEY_FILES.items():
        p = d / f
        assert stat.S_IMODE(p.stat().st_mode) == 0o600 and p.read_text().endswith("\n")
        keys[name] = secoc.load_key(d, name)
        assert len(keys[name]) == 16
    assert keys["operator"] != keys["drive"]
    # existing keys are kept unless --force
    assert cli.main(["keygen", str(d)]) == 2
    assert "exists" in capsys.readouterr().err
    assert secoc.load_key(d, "operator") == keys["operator"]
    assert cli.main(["keygen", str(d), "--force"]) == 0
    assert secoc.load_key(d, "operator") != keys["operator"]


def test_load_key_refuses_what_it_must(tmp_path, monkeypatch):
    d = tmp_path / "k"
    secoc.keygen(d)
    p = d / "drive.key"
    os.chmod(p, 0o644)
    with pytest.raises(secoc.KeyFileError, match="mode 0644, must be 0600"):
        secoc.load_key(d, "drive")
    os.chmod(p, 0o600)
    p.write_text("0123456789abcdef0123456789abcdeZ\n")
    with pytest.raises(secoc.KeyFileError, match="not a key"):
        secoc.load_key(d, "drive")
    p.unlink()
    with pytest.raises(secoc.KeyFileError, match="make the keys with: seamctl keygen"):
        secoc.load_key(d, "drive")
    (d / "drive.key").mkdir()
    with pytest.raises(secoc.KeyFileError, match="not a regular file|Is a directory"):
        secoc.load_key(d, "drive")
    monkeypatch.delenv(secoc.ENV, raising=False)
    with pytest.raises(secoc.KeyFileError, match="no key directory"):
        secoc.key_dir(None)


def test_sign_is_the_documented_cmac_and_verify_rejects_replay_forgery(db):
    key, other = bytes(range(16)), bytes(range(1, 17))
    frame = bus.Encoder(db, counter_start=3).encode("TASK_CMD", command=1)
    s = secoc.Signer(key, db)
    with pytest.raises(bus.SeamctlError, match="epoch"):
        s.sign(frame.arbitration_id, frame.data)
    s.epoch = 0xA1B2C3D4
    data = s.sign(frame.arbitration_id, frame.data)
    msg = db.get_message_by_name("TASK_CMD")
    fv_b, mac_b = msg.get_signal_by_name("fv").start // 8, msg.get_signal_by_name("mac").start // 8
    assert int.from_bytes(data[fv_b:fv_b + 4], "little") == 1
    c = CMAC(algorithms.AES(key))
    c.update(bytes((0x00, 0x03)) + bytes.fromhex("d4c3b2a1") + data[:mac_b])
    assert data[mac_b:mac_b + 8] == c.finalize()[:8]
    assert data[-2] | data[-1] << 8 == bus.e2e_crc(frame.arbitration_id, data)   # re-sealed over the tag
    v = secoc.Verifier(key, 0xA1B2C3D4, db)
    assert v.check(frame.arbitration_id, data) is None
    assert v.check(frame.arbitration_id, data) == "freshness"                      # replay
    assert secoc.Verifier(other, 0xA1B2C3D4, db).check(frame.arbitration_id, data) == "mac"
    assert secoc.Verifier(key, 0xA1B2C3D5, db).check(frame.arbitration_id, data) == "mac"  # another epoch
    assert secoc.Verifier(key, 0xA1B2C3D4, db).check(frame.arbitration_id, frame.data) == "mac"  # unsigned
    later = s.sign(frame.arbitration_id, frame.data)
    flipped = bytearray(later)
    flipped[0] ^= 1
    assert v.check(frame.arbitration_id, bytes(flipped)) == "mac"
    assert v.check(frame.arbitration_id, later) is None
    with pytest.raises(bus.SeamctlError, match="not a secured message"):
        s.sign(0x100, bytes(48))


def test_signer_freshness_never_repeats_while_another_thread_raises_it(db):
    """The API's receive thread raises the counter to CTRL_STATUS.task_fv
    (Signer.at_least) while a script thread signs: every signed frame must
    still carry a new, larger freshness value (a repeated one is a replay
    to the controller). Seen in a closed-loop log before at_least took the
    signer's lock: two TASK_CMD frames with one freshness value."""
    import threading
    frame = bus.Encoder(db).encode("TASK_CMD", command=0)
    msg = db.get_message_by_name("TASK_CMD")
    fv_b = msg.get_signal_by_name("fv").start // 8
    s = secoc.Signer(bytes(16), db)
    s.epoch = 1
    fvs: list[int] = []
    done = threading.Event()

    def status_thread() -> None:
        while not done.is_set():
            s.at_least(max(0, s.fv - 3))   # a CTRL_STATUS a few frames old: must change nothing

    t = threading.Thread(target=status_thread)
    t.start()
    try:
        for _ in range(3000):
            data = s.sign(frame.arbitration_id, frame.data)
            fvs.append(int.from_bytes(data[fv_b:fv_b + 4], "little"))
    finally:
        done.set()
        t.join()
    assert fvs == list(range(1, 3001))
    s.at_least(10_000)
    assert int.from_bytes(s.sign(frame.arbitration_id, frame.data)[fv_b:fv_b + 4], "little") == 10_001


def test_read_only_controller_sends_nothing(channel):
    import seamctl
    with seamctl.connect(channel, "virtual", keys=False, heartbeat_timeout=None) as ctl:
        assert ctl.signer is None
        with pytest.raises(seamctl.SeamctlError, match="read-only"):
            ctl.arm()
        assert ctl.frames_sent == 0
