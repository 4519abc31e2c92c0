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
           "output_file", "output_dir", "add_bus_arguments", "bus_config", "atomic_output"]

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
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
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
            raise argparse.ArgumentTypeError(f"expected {what} {bounds}, got {text!r}")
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
