"""What every ``seamctl`` subcommand shares on its command line.

- The exit statuses (:data:`EXIT_OK` ... :data:`EXIT_BROKEN_PIPE`), one
  convention for all subcommands (docs/tools.md, "Exit statuses").
- :class:`Parser`: argparse with a one-line error (``seamctl run: --heartbeat:
  expected a positive number of seconds, got 'nan' (see seamctl run --help)``)
  and exit status 2.
- Argument validators (``type=`` of argparse): :func:`seconds`,
  :func:`integer`, :func:`output_file`, :func:`output_dir`. Every number a
  command takes goes through one of them: NaN, infinities, zero or negative
  values are refused where they make no sense, never silently accepted.
- :func:`add_bus_arguments` and :func:`bus_config`: python-can's bus options
  (``-i/--interface``, ``-c/--channel``, ``--fd``, ``-b/--bitrate``,
  ``--data-bitrate``; ``--can IFACE`` = ``-i socketcan -c IFACE``), with
  python-can's configuration (``CAN_INTERFACE``, ``CAN_CHANNEL``,
  ``~/.canrc``, ...) where the command line says nothing.
- :func:`atomic_output`: an output file that appears only complete (written
  to a temporary file next to it, renamed on success, removed on failure).
- :func:`read_input`: a whole input file (a task, a model's JSON) read with
  kvconf's limits (at most :data:`MAX_INPUT_BYTES`, no NUL byte:
  ``/dev/zero`` is refused at once); :func:`checked_float` and
  :func:`checked_number`: a task's number literals checked for overflow,
  underflow and integers beyond 64 bits.

Nothing here imports python-can at import time (``seamctl model`` starts fast).
"""

from __future__ import annotations

import argparse
import math
import os
import secrets
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, NoReturn

__all__ = ["EXIT_OK", "EXIT_ENV", "EXIT_USAGE", "EXIT_FAILED", "EXIT_TIMEOUT", "EXIT_CHECK",
           "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE", "EXIT_STATUS_TEXT", "Parser", "seconds", "integer",
           "output_file", "output_dir", "add_bus_arguments", "bus_config", "atomic_output", "MAX_INPUT_BYTES",
           "InputFileError", "read_input", "bounded_lines", "checked_float", "checked_number"]

# ---- exit statuses ----------------------------------------------------------------------------

EXIT_OK = 0             #: done
EXIT_ENV = 1            #: the environment: the bus cannot be opened or failed, the DBC or the core library is missing
EXIT_USAGE = 2          #: bad arguments or bad input (a file that cannot be read or parsed, an output that cannot be created)
EXIT_FAILED = 3         #: the job ran and failed: a controller fault, a core failure status, bad frames with --strict, frames lost with log --fail-on-loss
EXIT_TIMEOUT = 4        #: a wait timed out, or the peer went silent
EXIT_CHECK = 5          #: a check of a task failed
EXIT_INTERRUPTED = 130  #: SIGINT or SIGTERM (128 + SIGINT)
EXIT_BROKEN_PIPE = 141  #: the reader of stdout went away (`| head`; 128 + SIGPIPE), quietly

#: One line per status, for --help texts and docs/tools.md.
EXIT_STATUS_TEXT = {
    EXIT_OK: "done",
    EXIT_ENV: "environment: the bus cannot be opened or failed, no DBC, no core library",
    EXIT_USAGE: "bad arguments or bad input (the message names the file, line or field)",
    EXIT_FAILED: "the job ran and failed (controller fault, core failure status, --strict, log --fail-on-loss)",
    EXIT_TIMEOUT: "a wait timed out or the controller went silent",
    EXIT_CHECK: "a task's check step failed",
    EXIT_INTERRUPTED: "interrupted (SIGINT, SIGTERM)",
    EXIT_BROKEN_PIPE: "stdout was closed by its reader (e.g. `| head`)",
}


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line naming the argument, exit 2."""

    def error(self, message: str) -> NoReturn:
        message = message.removeprefix("argument ")
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


# ---- validators -------------------------------------------------------------------------------


def _named(fn: Callable[[str], Any], name: str) -> Callable[[str], Any]:
    fn.__name__ = name   # argparse names the type in its fallback message
    return fn


def _shown(text: str) -> str:
    """`text` for a message: quoted, cut to 64 characters."""
    return repr(text) if len(text) <= 64 else repr(text[:64]) + "..."


def seconds(*, zero: bool = False, maximum: float | None = None) -> Callable[[str], float]:
    """A finite number of seconds, > 0 (``zero``: >= 0), at most `maximum`."""
    what = "a number of seconds >= 0" if zero else "a positive number of seconds"
    if maximum is not None:
        what += f" up to {maximum:g}"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v) or v < 0 or (v == 0 and not zero) or (maximum is not None and v > maximum):
            raise argparse.ArgumentTypeError(f"expected {what}, got {_shown(text)}")
        return v
    return _named(parse, "seconds")


def integer(minimum: int, maximum: int | None = None, what: str = "an integer") -> Callable[[str], int]:
    """A whole number in ``[minimum, maximum]``."""
    bounds = f">= {minimum}" if maximum is None else f"from {minimum} to {maximum}"

    def parse(text: str) -> int:
        try:
            v = int(text, 10)
        except ValueError:
            v = None
        if v is None or v < minimum or (maximum is not None and v > maximum):
            raise argparse.ArgumentTypeError(f"expected {what} {bounds}, got {_shown(text)}")
        return v
    return _named(parse, "integer")


def output_file(text: str) -> str:
    """A file to create or replace ('-' = stdout): not a directory, in an existing directory."""
    if text == "-":
        return text
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory (give a file name)")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: no such directory {str(parent)!r}")
    return text


def output_dir(text: str) -> str:
    """A directory to write into (created if missing): not an existing file."""
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: exists and is not a directory")
    for parent in p.parents:
        if parent.exists() and not parent.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: {parent} is not a directory")
    return text


# ---- the bus options of python-can's tools ------------------------------------------------------


class _SocketcanAlias(argparse.Action):
    """``--can IFACE``: the channel IFACE on SocketCAN (unless -i says otherwise)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        namespace.channel = values
        namespace.can_alias = True


def add_key_argument(p: argparse.ArgumentParser) -> None:
    """``--keys DIR``: the SecOC key directory (docs/security.md)."""
    p.add_argument("--keys", metavar="DIR",
                   help="key directory of the authenticated frames (operator.key, drive.key; made by "
                        "`seamctl keygen DIR`; default $SEAMCTL_KEYS; seamctl up: else the checkout's build/keys)")


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    """python-can's bus options (as ``python -m can.logger`` takes them) on `p`."""
    g = p.add_argument_group(
        "bus (python-can's options; what the command line does not give comes from python-can's "
        "configuration: CAN_INTERFACE, CAN_CHANNEL, ~/.canrc or /etc/can.conf; else socketcan vcan0)")
    g.add_argument("-i", "--interface", metavar="NAME",
                   help="python-can interface: socketcan (SocketCAN by name), virtual (in-process, tests), ...")
    g.add_argument("-c", "--channel", metavar="CHANNEL", help="the channel, e.g. vcan0 or can0 for socketcan")
    g.add_argument("--can", metavar="IFACE", action=_SocketcanAlias, dest="channel",
                   help="SocketCAN interface IFACE: the same as -i socketcan -c IFACE")
    g.add_argument("--fd", action="store_true",
                   help="CAN FD (accepted for python-can's tools: the bus is always opened for CAN FD)")
    g.add_argument("-b", "--bitrate", type=integer(1, what="a bit rate (bit/s)"), metavar="BITRATE",
                   help="nominal bit rate, for interfaces that set it (SocketCAN takes it from ip link)")
    g.add_argument("--data-bitrate", type=integer(1, what="a bit rate (bit/s)"), metavar="BITRATE",
                   help="CAN FD data-phase bit rate, for interfaces that set it")


def bus_config(args: argparse.Namespace, fallback: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The bus of the command line as :func:`seamctl.bus.resolve_bus` keyword
    arguments: the options of :func:`add_bus_arguments`, then `fallback`
    (e.g. a task file's channel and interface), then python-can's
    configuration, then socketcan vcan0. Raises BusError (unknown interface)."""
    from seamctl import bus as busmod
    given: dict[str, Any] = {k: v for k, v in (fallback or {}).items() if v is not None}
    interface = getattr(args, "interface", None)
    channel = getattr(args, "channel", None)
    if channel is not None:
        given["channel"] = channel
        if getattr(args, "can_alias", False) and interface is None:
            given["interface"] = "socketcan"
    if interface is not None:
        given["interface"] = interface
    for key in ("bitrate", "data_bitrate"):
        if getattr(args, key, None) is not None:
            given[key] = getattr(args, key)
    return busmod.resolve_bus(**given)


# ---- output files -----------------------------------------------------------------------------------


@contextmanager
def atomic_output(path: str, *, encoding: str = "utf-8", newline: str | None = "") -> Iterator[IO[str]]:
    """`path` opened for writing text; '-' is stdout. The text goes to a
    temporary file in the same directory that replaces `path` when the block
    ends normally and is removed when it raises: a failed command leaves no
    partial or header-only file (and an older file at `path` untouched).
    OSError (cannot create) propagates with the path in ``filename``."""
    if path == "-":
        yield sys.stdout
        return
    target = Path(path)
    tmp = target.with_name(f".{target.name}.{os.getpid()}-{secrets.token_hex(4)}.part")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)   # the umask applies, as for open()
    try:
        with open(fd, "w", encoding=encoding, newline=newline) as fh:
            yield fh
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


# ---- input files ------------------------------------------------------------------------------------

#: The largest input file read whole (a task file, a model's JSON), in bytes: kvconf's SC_KV_MAX_FILE.
MAX_INPUT_BYTES = 1 << 20


class InputFileError(ValueError):
    """An input file that cannot be read as text; the message names the file (and line and column)."""


def read_input(path: str | None) -> str:
    """The UTF-8 text of `path` ('-' or None: stdin), read in at most
    MAX_INPUT_BYTES + 1 bytes, so that ``/dev/zero`` or an endless pipe ends at
    once. Raises InputFileError: cannot read, larger than MAX_INPUT_BYTES, a
    NUL byte (with its line and column), not UTF-8."""
    name = "<stdin>" if path in (None, "-") else str(path)
    try:
        if path in (None, "-"):
            data = sys.stdin.buffer.read(MAX_INPUT_BYTES + 1)
        else:
            with open(str(path), "rb") as fh:
                data = fh.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise InputFileError(f"{name}: cannot read: {exc.strerror}") from None
    nul = data.find(b"\0", 0, MAX_INPUT_BYTES)
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        column = nul - (data.rfind(b"\n", 0, nul) + 1) + 1
        raise InputFileError(f"{name}:{line}: NUL byte in column {column} (not a text file?)")
    if len(data) > MAX_INPUT_BYTES:
        raise InputFileError(f"{name}: file larger than {MAX_INPUT_BYTES} bytes (not a text input?)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputFileError(f"{name}:{line}: not UTF-8 text: {exc.reason}") from None


def bounded_lines(fh: IO[str], max_chars: int, name: str) -> Iterator[str]:
    """The lines of `fh`, each read in at most `max_chars` + 1 characters:
    InputFileError names the first line longer than `max_chars` (``/dev/zero``
    or a binary file ends there instead of filling the memory)."""
    no = 0
    while True:
        line = fh.readline(max_chars + 1)
        if not line:
            return
        no += 1
        if len(line) > max_chars and not line.endswith("\n"):
            raise InputFileError(f"{name}:{no}: line longer than {max_chars} characters (not a text file?)")
        yield line


class _Unrepresentable:
    """A number literal no float holds (returned by :func:`checked_float`, found by :func:`checked_number`)."""
    __slots__ = ("text", "why")

    def __init__(self, text: str, why: str) -> None:
        self.text = text
        self.why = why


def checked_float(text: str) -> Any:
    """``parse_float`` for json and tomllib: the float of `text`, or a marker
    that :func:`checked_number` reports when it overflows (``1e999``) or
    underflows (``1e-400``: nonzero, below the smallest double)."""
    v = float(text)
    if text.lstrip("+-").lower() in ("inf", "nan"):
        return v                               # TOML's own literals: the readers refuse them as non-finite
    if math.isinf(v):
        return _Unrepresentable(text, "too large for a double (overflow)")
    mantissa = text.lower().split("e")[0]
    if (v == 0.0 and any(c in "123456789" for c in mantissa)) or (v != 0.0 and abs(v) < sys.float_info.min):
        return _Unrepresentable(text, "nonzero but below the smallest double (underflow)")
    return v


_INT64 = (-(1 << 63), (1 << 63) - 1)


def checked_number(doc: Any, path: tuple[Any, ...] = ()) -> tuple[tuple[Any, ...], str] | None:
    """The first number in a decoded document (parsed with :func:`checked_float`)
    that does not fit: its key path and what is wrong; None when all fit.
    Integers must fit 64 bits (TOML's integers; the bus carries less)."""
    if isinstance(doc, _Unrepresentable):
        return path, f"{doc.text} is {doc.why}"
    if isinstance(doc, int) and not isinstance(doc, bool) and not _INT64[0] <= doc <= _INT64[1]:
        shown = str(doc) if abs(doc) < 10 ** 64 else f"an integer of {doc.bit_length()} bits"
        return path, f"{shown} is outside [{_INT64[0]}, {_INT64[1]}] (64 bits)"
    if isinstance(doc, Mapping):
        items: Any = doc.items()
    elif isinstance(doc, list):
        items = enumerate(doc)
    else:
        return None
    for key, value in items:
        found = checked_number(value, (*path, key))
        if found is not None:
            return found
    return None
