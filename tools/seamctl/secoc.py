"""SecOC-style authentication on the seamctl bus (docs/security.md).

Every frame that can move the arm or change the controller's state (the
TASK_* frames, JOINT_CMD) carries a freshness value ``fv`` and the first 8
bytes of an AES-128-CMAC (``mac``), as the DBC's signals of those names say:

    tag = CMAC(key, ID lo, ID hi, epoch (4 bytes LE), payload[0 .. mac byte - 1])[:8]

``epoch`` is the receiver's: the controller announces its own in
CTRL_STATUS.epoch, the drives theirs in DRIVE_STATUS.epoch. The E2E CRC is
computed over the tag too, so it is re-sealed after signing. The same
layout and rule as ``include/seamctl/secoc.h``; tests/tools/test_secoc.py
checks one against the other.

- :func:`keygen`, :func:`load_key`, :func:`key_dir`: the key directory
  (``operator.key``, ``drive.key``: 32 hex digits and a newline, mode
  0600, made by ``seamctl keygen DIR``), found through ``SEAMCTL_KEYS``.
- :class:`Signer`: a sender's freshness counter and key, for one receiver.
- :class:`Verifier`: a receiver's check (freshness per ID, then the tag).
"""
from __future__ import annotations

import os
import secrets
import stat
import threading
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .bus import SeamctlError, seal

if TYPE_CHECKING:
    from cantools.database import Database

__all__ = ["KEY_FILES", "KEY_LEN", "TAG_LEN", "KeyFileError", "key_dir", "load_key", "keygen", "dev_keys", "layout",
           "tag", "Signer", "Verifier"]

#: key name -> file name in a key directory
KEY_FILES = {"operator": "operator.key", "drive": "drive.key", "sensor": "sensor.key"}
KEY_LEN = 16
TAG_LEN = 8
#: the environment variable naming the key directory (the C programs read it too)
ENV = "SEAMCTL_KEYS"


class KeyFileError(SeamctlError):
    """A key directory or key file is missing, not private, or malformed."""


def key_dir(given: str | os.PathLike[str] | None = None) -> Path:
    """The key directory: `given`, else ``$SEAMCTL_KEYS``; raises KeyFileError naming both when neither is set."""
    d = given if given not in (None, "") else os.environ.get(ENV, "")
    if not d:
        raise KeyFileError(f"no key directory: give --keys DIR or set {ENV} (make one with: seamctl keygen DIR)")
    return Path(d)


def load_key(directory: str | os.PathLike[str], name: str) -> bytes:
    """The 16-byte key `name` ("operator", "drive" or "sensor") of `directory`: a regular file
    of the user's with no permission for group or others, 32 hex digits and a newline."""
    path = Path(directory) / KEY_FILES[name]
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise KeyFileError(f"{path}: {exc.strerror} (make the keys with: seamctl keygen {directory})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise KeyFileError(f"{path}: not a regular file")
        if st.st_uid != os.geteuid() and os.geteuid() != 0:  # root (e.g. in the microVM) may read anyone's
            raise KeyFileError(f"{path}: owned by another user")
        if st.st_mode & 0o077:
            raise KeyFileError(f"{path}: mode {stat.S_IMODE(st.st_mode):04o}, must be 0600 (chmod 600 {path})")
        text = os.read(fd, 65)
    finally:
        os.close(fd)
    body = text[:-1] if text.endswith(b"\n") else text
    try:
        if len(body) != 2 * KEY_LEN:
            raise ValueError
        return bytes.fromhex(body.decode("ascii"))
    except (ValueError, UnicodeDecodeError):
        raise KeyFileError(f"{path}: not a key: 32 hexadecimal digits and a newline expected") from None


def keygen(directory: str | os.PathLike[str], force: bool = False) -> list[Path]:
    """Make `directory` (mode 0700) with a fresh random key per link (mode
    0600, written to a temporary name and renamed, so no reader sees half a
    key). Existing keys are kept unless `force`: raises KeyFileError naming
    them. Returns the files written."""
    d = Path(directory)
    targets = [d / f for f in KEY_FILES.values()]
    present = [p for p in targets if p.exists()]
    if present and not force:
        raise KeyFileError(f"{present[0]}: exists (keep it, or replace every key with --force)")
    try:
        d.mkdir(mode=0o700, parents=True, exist_ok=True)
        if d.stat().st_mode & 0o077:
            os.chmod(d, 0o700)
        for p in targets:
            tmp = p.with_name(p.name + f".tmp{os.getpid()}")
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            try:
                os.write(fd, (secrets.token_bytes(KEY_LEN).hex() + "\n").encode())
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, p)
    except OSError as exc:
        raise KeyFileError(f"{exc.filename or d}: {exc.strerror}") from None
    return targets


def dev_keys(build_dir: str | os.PathLike[str]) -> Path:
    """The keys of a checkout's demo and tests: ``$SEAMCTL_KEYS`` when set,
    else ``BUILD/keys`` (made on first use; the build directory is never
    committed), exported as ``SEAMCTL_KEYS`` so that every process started
    from here on (controller, simulator, scripts, the microVM's commands)
    finds it."""
    given = os.environ.get(ENV, "")
    d = Path(given) if given else Path(build_dir) / "keys"
    if not all((d / f).is_file() for f in KEY_FILES.values()):
        keygen(d, force=True)
    os.environ[ENV] = str(d.resolve())
    return d


def layout(db: Database, frame_id: int) -> tuple[int, int] | None:
    """(fv byte, mac byte) of a secured message, None for the others."""
    try:
        msg = db.get_message_by_frame_id(frame_id)
    except KeyError:
        return None
    sig = {s.name: s for s in msg.signals}
    if "fv" not in sig or "mac" not in sig:
        return None
    return sig["fv"].start // 8, sig["mac"].start // 8


@lru_cache(maxsize=8)
def _cmac(key: bytes) -> Any:
    """A CMAC context with the key schedule done, to copy per message."""
    from cryptography.hazmat.primitives.ciphers import algorithms
    from cryptography.hazmat.primitives.cmac import CMAC
    return CMAC(algorithms.AES(key))


def tag(key: bytes, frame_id: int, epoch: int, data: bytes | bytearray, mac_byte: int) -> bytes:
    """The 8-byte authenticator of `data` (a secured frame's payload) for `epoch`."""
    c = _cmac(bytes(key)).copy()
    c.update(bytes((frame_id & 0xFF, (frame_id >> 8) & 0xFF)) + (epoch & 0xFFFFFFFF).to_bytes(4, "little")
             + bytes(data[:mac_byte]))
    return c.finalize()[:TAG_LEN]


class Signer:
    """One sender's side of a link: its key and freshness counter (+1 per
    signed frame, never reused), for the receiver's :attr:`epoch` (None
    until the receiver announced it)."""

    def __init__(self, key: bytes, db: Database) -> None:
        if len(key) != KEY_LEN:
            raise KeyFileError(f"a key has {KEY_LEN} bytes, got {len(key)}")
        self._key = key
        self.db = db
        self.epoch: int | None = None
        self.fv = 0
        self._lock = threading.Lock()  # sign() and at_least() may run on different threads

    def at_least(self, fv: int) -> None:
        """Continue above `fv` (the receiver's last accepted value, e.g.
        CTRL_STATUS.task_fv); never goes back."""
        with self._lock:
            self.fv = max(self.fv, int(fv))

    def sign(self, frame_id: int, data: bytes | bytearray) -> bytes:
        """`data` with fv, tag and CRC filled in. Raises SeamctlError for a
        message that is not secured, before an epoch is known, or when the
        counter is exhausted (2**32 - 1 frames)."""
        where = layout(self.db, frame_id)
        if where is None:
            raise SeamctlError(f"0x{frame_id:03X} is not a secured message")
        if self.epoch is None:
            raise SeamctlError("cannot sign: the receiver has not announced its epoch yet")
        with self._lock:
            if self.fv >= 0xFFFFFFFF:
                raise SeamctlError("cannot sign: the freshness counter is exhausted (restart the receiver and sender)")
            self.fv += 1
            fv = self.fv
        fv_byte, mac_byte = where
        out = bytearray(data)
        out[fv_byte:fv_byte + 4] = fv.to_bytes(4, "little")
        out[mac_byte:mac_byte + TAG_LEN] = tag(self._key, frame_id, self.epoch, out, mac_byte)
        return seal(frame_id, out)


class Verifier:
    """One receiver's side: the key, its own epoch and the last accepted
    freshness value per ID. :meth:`check` gives None for an authentic,
    fresh frame (and remembers its fv), else ``"mac"`` or ``"freshness"``."""

    def __init__(self, key: bytes, epoch: int, db: Database) -> None:
        self._key = key
        self.epoch = epoch
        self.db = db
        self.last: dict[int, int] = {}

    def check(self, frame_id: int, data: bytes | bytearray) -> str | None:
        where = layout(self.db, frame_id)
        if where is None or len(data) != self.db.get_message_by_frame_id(frame_id).length:
            return "mac"
        fv_byte, mac_byte = where
        fv = int.from_bytes(bytes(data[fv_byte:fv_byte + 4]), "little")
        if fv == 0:
            return "mac"
        if fv <= self.last.get(frame_id, 0):
            return "freshness"
        if not secrets.compare_digest(tag(self._key, frame_id, self.epoch, data, mac_byte),
                                      bytes(data[mac_byte:mac_byte + TAG_LEN])):
            return "mac"
        self.last[frame_id] = fv
        return None
