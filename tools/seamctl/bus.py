"""The bus side shared by every seamctl tool: the DBC, end-to-end protection,
opening a python-can bus.

- :func:`dbc_path`, :func:`load_dbc`: the one wire format,
  ``src/protocol/seamctl.dbc``, looked up as ``$SEAMCTL_DBC``, then in the
  repository this package lives in, then as the package's own copy (an
  installed wheel: ``seamctl/data/seamctl.dbc``), then in
  ``<prefix>/share/seamctl/seamctl.dbc``. Never a hard-coded layout: every
  signal position, scale and range comes from the DBC through cantools.
- :func:`crc16_ccitt_false`, :func:`e2e_crc`, :func:`seal`, :func:`check_frame`,
  :class:`AliveCounters`: the E2E rules of docs/protocol.md. Every frame ends
  with an alive counter byte and a CRC-16/CCITT-FALSE (poly 0x1021, init
  0xFFFF, no reflection, no final XOR: ``binascii.crc_hqx``) over the ID's low
  byte, the ID's high byte and payload bytes 0..len-3, stored little-endian in
  the last two bytes.
- :class:`Encoder`: physical values to sealed ``can.Message`` objects, with
  one alive counter per ID and range checks that name the field.
- :func:`open_bus`: SocketCAN by interface name (CAN FD, MTU checked first),
  or python-can's in-process ``virtual`` interface for tests.

Errors are :class:`SeamctlError` subclasses whose text names the file, the
frame or the field that was wrong.
"""

from __future__ import annotations

import binascii
import math
import os
import secrets
import socket
import sys
from collections.abc import Iterable, Mapping, Sequence
from decimal import Decimal
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # python-can and cantools are imported when first used: the CLI starts fast
    import can
    from cantools.database.can import Database, Message

__all__ = ["secured_variants", 
    "SeamctlError", "BusError", "FieldError", "DbcError",
    "dbc_path", "load_dbc", "crc16_ccitt_false", "e2e_crc", "seal", "check_frame",
    "frame_error", "AliveCounters", "Encoder", "resolve_bus", "open_bus", "fd_interface_problem",
    "choices", "choice_code", "message_label", "signal_decimals", "decode_frame",
]

DBC_ENV = "SEAMCTL_DBC"
_REPO_DBC = Path(__file__).resolve().parent.parent.parent / "src" / "protocol" / "seamctl.dbc"
#: The copy a wheel carries as package data (tools/setup.py puts it there).
_PACKAGED_DBC = Path(__file__).resolve().parent / "data" / "seamctl.dbc"


# ---- errors ------------------------------------------------------------------------


class SeamctlError(Exception):
    """Base of every error the seamctl bus tools raise."""


class BusError(SeamctlError):
    """The bus could not be opened or failed (the text names the interface)."""


class DbcError(SeamctlError):
    """The DBC is missing or does not follow the rules the tools rely on."""


class FieldError(SeamctlError, ValueError):
    """A value that cannot go on the bus; ``field`` names it (e.g.
    ``"TASK_CONFIG.approach_speed"`` or an API argument such as ``"forces[0]"``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


# ---- the DBC -------------------------------------------------------------------------


def dbc_path(path: str | os.PathLike[str] | None = None) -> Path:
    """Where the DBC is: `path` if given, else ``$SEAMCTL_DBC``, else the
    repository's ``src/protocol/seamctl.dbc`` (a development checkout), else
    the package's copy ``seamctl/data/seamctl.dbc`` (an installed wheel), else
    an installed copy in ``<sys.prefix>/share/seamctl/``. Raises DbcError
    naming what was tried."""
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise DbcError(f"{p}: no such DBC file")
        return p
    env = os.environ.get(DBC_ENV)
    if env:
        p = Path(env)
        if not p.is_file():
            raise DbcError(f"{p}: no such DBC file (from ${DBC_ENV})")
        return p
    tried = [_REPO_DBC, _PACKAGED_DBC, Path(sys.prefix) / "share" / "seamctl" / "seamctl.dbc"]
    for p in tried:
        if p.is_file():
            return p
    raise DbcError("cannot find seamctl.dbc; tried " + ", ".join(str(p) for p in tried)
                   + f"; set ${DBC_ENV} or pass --dbc")


@lru_cache(maxsize=8)
def _load(path: str) -> Database:
    import cantools
    try:
        db = cantools.database.load_file(path, strict=True)
    except Exception as exc:  # cantools raises several unrelated types
        raise DbcError(f"{path}: cannot load the DBC: {exc}") from exc
    for msg in db.messages:
        _check_e2e_layout(msg, path)
    return db


def load_dbc(path: str | os.PathLike[str] | None = None) -> Database:
    """The DBC loaded with cantools (cached per path). Every message is
    checked to end in the E2E layout (``counter`` byte, ``crc`` in the last
    two bytes, little-endian); a DBC that breaks it raises DbcError."""
    return _load(str(dbc_path(path)))


def _check_e2e_layout(msg: Message, path: str) -> None:
    names = {s.name: s for s in msg.signals}
    crc, counter = names.get("crc"), names.get("counter")
    where = f"{path}: {msg.name} (0x{msg.frame_id:03X})"
    if crc is None or counter is None:
        raise DbcError(f"{where}: no 'counter' or 'crc' signal")
    if crc.start != (msg.length - 2) * 8 or crc.length != 16 or crc.byte_order != "little_endian":
        raise DbcError(f"{where}: 'crc' is not a little-endian 16-bit signal in the last two bytes")
    if counter.length != 8 or counter.start % 8 != 0 or counter.byte_order != "little_endian":
        raise DbcError(f"{where}: 'counter' is not a whole byte")


def secured_variants(db: Database) -> dict[str, str]:
    """{variant: base} of the DBC's secured variants (attribute
    SeamctlSecuredOf): JOINT_STATE_SEC carries JOINT_STATE's signals,
    authenticated, where the controller has sensor_auth (docs/security.md)."""
    out = {}
    for m in db.messages:
        attr = m.dbc.attributes.get("SeamctlSecuredOf") if m.dbc is not None else None
        if attr is not None and attr.value:
            out[m.name] = str(attr.value)
    return out


def choices(db: Database, message: str, signal: str) -> dict[int, str]:
    """The VAL_ table of a signal as {code: name} (e.g. CTRL_STATUS.state)."""
    sig = db.get_message_by_name(message).get_signal_by_name(signal)
    return {int(k): str(v) for k, v in (sig.choices or {}).items()}


def choice_code(db: Database, message: str, signal: str, value: int | str) -> int:
    """The code of a VAL_ name (case-insensitive) or a checked integer code;
    FieldError names ``MESSAGE.signal`` and lists the names otherwise."""
    table = choices(db, message, signal)
    field = f"{message}.{signal}"
    if isinstance(value, bool):
        raise FieldError(field, f"expected one of {', '.join(table.values())}, got {value!r}")
    if isinstance(value, int):
        if value not in table:
            raise FieldError(field, f"{value} is not one of {_table_text(table)}")
        return value
    if isinstance(value, str):
        for code, name in table.items():
            if name.lower() == value.strip().lower():
                return code
        raise FieldError(field, f"{value!r} is not one of {', '.join(table.values())}")
    raise FieldError(field, f"expected one of {', '.join(table.values())}, got {type(value).__name__}")


def _table_text(table: Mapping[int, str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in table.items())


def signal_decimals(sig: Any) -> int:
    """Decimal places of a signal's resolution: those of its scale and its
    offset (0.01 -> 2, 0.0625 -> 4, 1 -> 0), at most 12."""
    def places(x: float) -> int:
        if not x:
            return 0
        exponent = Decimal(repr(float(x))).normalize().as_tuple().exponent
        return max(0, -int(exponent))
    return min(12, max(places(sig.scale), places(sig.offset)))


@lru_cache(maxsize=64)
def _decimals_of(msg: Message) -> dict[str, int]:
    return {s.name: signal_decimals(s) for s in msg.signals}


def decode_frame(msg: Message, data: bytes | bytearray, *, decode_choices: bool = False) -> dict[str, Any]:
    """cantools' decoding of `data` as message `msg` in physical units, every
    number rounded to its signal's resolution (``7.85``, not
    ``7.8500000000000005``); with `decode_choices` a value-table signal is
    cantools' NamedSignalValue (``str()`` is the DBC's name, e.g. ``CONTACT``).
    Raises what cantools raises for data that does not decode."""
    values = msg.decode(data, decode_choices=decode_choices, scaling=True)
    places = _decimals_of(msg)
    return {k: round(v, places[k]) if isinstance(v, float) else v for k, v in values.items()}


def message_label(db: Database, frame_id: int) -> str:
    """``NAME`` of a known ID, else ``0x123``."""
    try:
        return db.get_message_by_frame_id(frame_id).name
    except KeyError:
        return f"0x{frame_id:03X}"


# ---- end-to-end protection ----------------------------------------------------------------


def crc16_ccitt_false(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, MSB first, no final
    XOR) continued from `crc`: the standard library's ``binascii.crc_hqx``
    (the same register, seeded with 0xFFFF); ``crc16_ccitt_false(b"123456789")
    == 0x29B1``. O(len)."""
    return binascii.crc_hqx(data, crc)


def e2e_crc(frame_id: int, data: bytes | bytearray) -> int:
    """The frame CRC of docs/protocol.md: over the ID's low byte, its high
    byte (the top 3 bits of an 11-bit ID) and payload bytes 0..len-3."""
    crc = crc16_ccitt_false(bytes((frame_id & 0xFF, (frame_id >> 8) & 0xFF)))
    return crc16_ccitt_false(memoryview(data)[:-2], crc)


def seal(frame_id: int, data: bytes | bytearray) -> bytes:
    """`data` with its last two bytes replaced by the E2E CRC (little-endian).
    The alive counter must already be in place (it is covered by the CRC)."""
    out = bytearray(data)
    if len(out) < 3:
        raise FieldError(f"frame 0x{frame_id:03X}", f"{len(out)} bytes: too short for a counter and a CRC")
    crc = e2e_crc(frame_id, out)
    out[-2] = crc & 0xFF
    out[-1] = crc >> 8
    return bytes(out)


def frame_error(db: Database, msg: can.Message, *, fd_known: bool = True) -> tuple[str, str] | None:
    """Why a received frame is not a valid seamctl frame, as (kind, text), or
    None when it is. Kinds: ``error_frame``, ``remote``, ``unknown_id``,
    ``extended_id``, ``classic`` (a non-FD frame; only when `fd_known`, i.e.
    the log format records the FD flag), ``length``, ``crc``. The text names
    the frame and says what was expected."""
    if msg.is_error_frame:
        return "error_frame", "error frame"
    if msg.is_remote_frame:
        return "remote", f"frame 0x{msg.arbitration_id:X}: remote frame"
    if msg.is_extended_id:
        return "extended_id", f"frame 0x{msg.arbitration_id:08X}: 29-bit ID (the protocol uses 11-bit IDs)"
    try:
        m = db.get_message_by_frame_id(msg.arbitration_id)
    except KeyError:
        return "unknown_id", f"frame 0x{msg.arbitration_id:03X}: unknown ID (not in the DBC)"
    if fd_known and not msg.is_fd:
        return "classic", f"{m.name} (0x{m.frame_id:03X}): classic CAN frame, expected CAN FD"
    if len(msg.data) != m.length:
        return "length", (f"{m.name} (0x{m.frame_id:03X}): {len(msg.data)} bytes, expected {m.length}")
    got = msg.data[-2] | (msg.data[-1] << 8)
    want = e2e_crc(m.frame_id, msg.data)
    if got != want:
        return "crc", f"{m.name} (0x{m.frame_id:03X}): CRC mismatch (frame has 0x{got:04X}, computed 0x{want:04X})"
    return None


def check_frame(db: Database, msg: can.Message) -> str | None:
    """The text of :func:`frame_error`, or None for a valid frame."""
    err = frame_error(db, msg)
    return None if err is None else err[1]


class AliveCounters:
    """Receiver side of the alive counter, one reference per ID (like
    ``sc_e2e_rx``): :meth:`check` classifies each CRC-valid frame as
    ``FIRST``, ``OK`` (+1 mod 256), ``REPEATED`` (same value: stale data) or
    ``SKIPPED`` (a jump; ``lost`` = gap - 1). O(1) per frame."""

    def __init__(self) -> None:
        self._last: dict[int, int] = {}
        self.repeated: dict[int, int] = {}
        self.lost: dict[int, int] = {}

    def check(self, frame_id: int, counter: int) -> tuple[str, int]:
        """(verdict, frames lost) for the counter of one frame of `frame_id`."""
        last = self._last.get(frame_id)
        self._last[frame_id] = counter
        if last is None:
            return "FIRST", 0
        gap = (counter - last) % 256
        if gap == 1:
            return "OK", 0
        if gap == 0:
            self.repeated[frame_id] = self.repeated.get(frame_id, 0) + 1
            return "REPEATED", 0
        self.lost[frame_id] = self.lost.get(frame_id, 0) + gap - 1
        return "SKIPPED", gap - 1

    def reset(self) -> None:
        """Forget every reference (the next frame of each ID is FIRST)."""
        self._last.clear()


# ---- encoding ---------------------------------------------------------------------------------


def _signal_text(sig: Any) -> str:
    unit = f" {sig.unit}" if sig.unit else ""
    return f"[{_num(sig.minimum)}, {_num(sig.maximum)}]{unit}"


def _num(x: float | None) -> str:
    return "?" if x is None else f"{x:.10g}"


class Encoder:
    """Physical values to sealed CAN FD frames, one alive counter per ID.

    ``encode("TASK_FORCE", f1=10, f2=10)`` gives a ``can.Message`` (FD, BRS,
    11-bit ID) with every unnamed signal 0, the counter +1 (mod 256) per frame
    of that ID and the CRC in the last two bytes. A value outside the DBC
    range raises FieldError naming ``MESSAGE.signal`` (or the caller's name
    for it, through `fields`), the value and the range; like the C encoders
    a value within half a step outside a range end is rounded onto the end.
    NaN and infinities are refused. Counters start at `counter_start` (an int,
    the same for every ID) or, by default, at a random value per ID: a
    restarted script then almost never repeats the last counter of the
    previous one (a receiver discards a repeated counter as stale data).
    Cost: one cantools encode and one CRC per frame.
    """

    def __init__(self, db: Database, counter_start: int | None = None) -> None:
        self.db = db
        self._start = counter_start
        self._next: dict[int, int] = {}

    def next_counter(self, frame_id: int) -> int:
        """The counter the next frame of `frame_id` will carry (not consumed)."""
        if frame_id not in self._next:
            self._next[frame_id] = (self._start if self._start is not None else secrets.randbelow(256)) % 256
        return self._next[frame_id]

    def check_values(self, name: str, values: Mapping[str, Any],
                     fields: Mapping[str, str] | None = None) -> dict[str, float]:
        """Range-check `values` of message `name` (physical units); returns
        the values to encode (clamped within half a step of a range end)."""
        msg = self.db.get_message_by_name(name)
        out: dict[str, float] = {}
        known = {s.name: s for s in msg.signals}
        for key, value in values.items():
            sig = known.get(key)
            label = (fields or {}).get(key, f"{name}.{key}")
            if sig is None:
                raise FieldError(label, f"{name} has no signal {key!r} (signals: "
                                 + ", ".join(s.name for s in msg.signals) + ")")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                try:
                    value = float(value)
                except (TypeError, ValueError):
                    raise FieldError(label, f"expected a number, got {type(value).__name__}") from None
            v = float(value)
            where = "" if label == f"{name}.{key}" else f" ({name}.{key})"
            if not math.isfinite(v):
                raise FieldError(label, f"{v} is not a finite number{where}")
            lo, hi, step = sig.minimum, sig.maximum, sig.scale
            half = abs(step) / 2 if step else 0.0
            if lo is not None and v < lo:
                if v < lo - half:
                    raise FieldError(label, f"{value:.10g} is outside {_signal_text(sig)}{where}")
                v = lo
            if hi is not None and v > hi:
                if v > hi + half:
                    raise FieldError(label, f"{value:.10g} is outside {_signal_text(sig)}{where}")
                v = hi
            out[key] = v
        return out

    def encode(self, name: str, fields: Mapping[str, str] | None = None, **values: Any) -> can.Message:
        """A sealed frame of message `name` with `values` (physical units);
        `fields` maps signal names to the caller's names for error texts.
        The counter is consumed only when the frame could be encoded."""
        import can
        try:
            msg = self.db.get_message_by_name(name)
        except KeyError:
            raise FieldError(name, "no such message in the DBC") from None
        for own in ("counter", "crc", "fv", "mac"):
            if own in values:
                raise FieldError(f"{name}.{own}", "counter, crc, fv and mac are set by the encoder and the signer")
        signals = {s.name: 0.0 for s in msg.signals}
        signals.update(self.check_values(name, values, fields))
        counter = self.next_counter(msg.frame_id)
        signals["counter"] = counter
        signals["crc"] = 0
        try:
            data = msg.encode(signals, scaling=True, strict=True, padding=False)
        except Exception as exc:  # cantools' EncodeError, or ValueError from bitstruct
            raise FieldError(name, f"cannot encode: {exc}") from exc
        self._next[msg.frame_id] = (counter + 1) % 256
        return can.Message(arbitration_id=msg.frame_id, data=seal(msg.frame_id, data), is_fd=True,
                           bitrate_switch=True, is_extended_id=False)


# ---- opening a bus --------------------------------------------------------------------------------


def fd_interface_problem(channel: str) -> str | None:
    """Why a SocketCAN interface cannot carry CAN FD, from sysfs (its MTU
    must be 72, ``struct canfd_frame``), or None when it can or when sysfs
    does not say (e.g. not Linux)."""
    mtu_file = Path("/sys/class/net") / channel / "mtu"
    try:
        mtu = int(mtu_file.read_text().strip())
    except (OSError, ValueError):
        return None
    if mtu < 72:
        return (f"{channel} has MTU {mtu}: it carries classic CAN only; CAN FD needs MTU 72 "
                f"(ip link set {channel} mtu 72)")
    return None


#: What a bus defaults to when neither the caller nor python-can's configuration names one.
DEFAULT_INTERFACE = "socketcan"
DEFAULT_CHANNEL = "vcan0"


def resolve_bus(channel: str | None = None, interface: str | None = None, **given: Any) -> dict[str, Any]:
    """The bus to open, as :func:`open_bus` keyword arguments: `channel`,
    `interface` and `given` (e.g. ``bitrate``) where not None, else what
    python-can's configuration says (``can.util.load_config``: ``can.rc``,
    ``CAN_INTERFACE``, ``CAN_CHANNEL``, ``CAN_BITRATE``, ``CAN_CONFIG``,
    ``~/.canrc``, ``/etc/can.conf``, ...), else socketcan on vcan0. Raises
    BusError for an interface python-can does not know, naming where it came
    from."""
    import can
    cfg = {k: v for k, v in dict(given, channel=channel, interface=interface).items() if v is not None}
    try:
        out = dict(can.util.load_config(config=dict(cfg)))
    except can.CanInterfaceNotImplementedError as exc:
        if "interface" in cfg:
            raise BusError(f"unknown python-can interface {cfg['interface']!r} (known: "
                           + ", ".join(sorted(can.VALID_INTERFACES)) + ")") from None
        if '"None"' not in str(exc):   # a bad name in the environment or a configuration file
            raise BusError(f"python-can's configuration ($CAN_INTERFACE, ~/.canrc, /etc/can.conf): {exc}") from None
        out = dict(can.util.load_config(config=dict(cfg, interface=DEFAULT_INTERFACE)))
    except (ValueError, TypeError) as exc:
        raise BusError(f"python-can's configuration: {exc}") from None
    if out.get("channel") in (None, ""):
        out["channel"] = DEFAULT_CHANNEL
    out["channel"] = str(out["channel"])
    out.pop("fd", None)   # always CAN FD (open_bus)
    return {k: v for k, v in out.items() if v is not None}


def open_bus(channel: str | None = None, interface: str | None = None, *,
             can_filters: Sequence[Mapping[str, int]] | None = None,
             receive_own_messages: bool = False, **kwargs: Any) -> can.BusABC:
    """Open a python-can bus for CAN FD; `channel`, `interface` and `kwargs`
    are resolved by :func:`resolve_bus` (python-can's configuration, else
    socketcan vcan0).

    ``interface="socketcan"``: the interface `channel` by name (``vcan0``,
    ``can0``), ``fd=True`` after checking its MTU, kernel timestamps (as
    python-can takes them), the receive filters `can_filters`
    (``[{"can_id": 0x200, "can_mask": 0x7FF}, ...]``; None: every frame).
    ``interface="virtual"``: python-can's in-process bus; every bus opened on
    the same `channel` name in this process sees the others' frames (for
    tests). Any other python-can interface name is passed through with
    ``fd=True``. Raises BusError naming the interface and the reason (no
    SocketCAN in this kernel, no such interface, not CAN FD)."""
    import can
    cfg = resolve_bus(channel, interface, **kwargs)
    channel, interface = cfg.pop("channel"), cfg.pop("interface")
    kwargs = cfg
    if interface == "virtual":
        try:
            return can.Bus(interface="virtual", channel=channel, receive_own_messages=receive_own_messages,
                           can_filters=list(can_filters) if can_filters else None,
                           protocol=can.CanProtocol.CAN_FD, ignore_config=True, **kwargs)
        except Exception as exc:
            raise BusError(f"virtual bus {channel!r}: {exc}") from exc
    if interface == "socketcan":
        if not hasattr(socket, "AF_CAN"):
            raise BusError(f"{channel}: this Python has no SocketCAN support (socket.AF_CAN); "
                           "SocketCAN needs Linux")
        problem = fd_interface_problem(channel)
        if problem:
            raise BusError(problem)
    try:
        return can.Bus(interface=interface, channel=channel, fd=True,
                       receive_own_messages=receive_own_messages,
                       can_filters=list(can_filters) if can_filters else None, ignore_config=True, **kwargs)
    except OSError as exc:
        raise BusError(_os_error_text(channel, interface, exc)) from exc
    except (can.CanError, ValueError, TypeError, ImportError, NotImplementedError) as exc:
        raise BusError(f"{channel} ({interface}): cannot open the bus: {exc}") from exc


def _os_error_text(channel: str, interface: str, exc: OSError) -> str:
    import errno
    if exc.errno == errno.EAFNOSUPPORT:
        return (f"{channel} ({interface}): this kernel has no SocketCAN (AF_CAN raw sockets are refused); "
                "run the command through tools/vbus/vbus -- ... to get a vcan0")
    if exc.errno == errno.ENODEV:
        return (f"{channel} ({interface}): no such CAN interface (create one: ip link add dev {channel} "
                f"type vcan && ip link set {channel} mtu 72 up)")
    if exc.errno == errno.ENETDOWN:
        return f"{channel} ({interface}): the interface is down (ip link set {channel} up)"
    return f"{channel} ({interface}): cannot open the bus: {exc.strerror or exc}"


def parse_ids(db: Database, names: Iterable[str], field: str = "--messages") -> list[Message]:
    """Messages selected by name (case-insensitive) or ID (``0x200``, ``512``);
    FieldError naming `field` and listing the DBC's messages otherwise."""
    out: list[Message] = []
    for raw in names:
        for item in str(raw).split(","):
            item = item.strip()
            if not item:
                continue
            msg = None
            try:
                msg = db.get_message_by_frame_id(int(item, 0))
            except (ValueError, KeyError):
                for m in db.messages:
                    if m.name.lower() == item.lower():
                        msg = m
                        break
            if msg is None:
                raise FieldError(field, f"no message {item!r} in the DBC (messages: "
                                 + ", ".join(m.name for m in db.messages) + ")")
            if msg not in out:
                out.append(msg)
    return out
