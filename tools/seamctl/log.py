"""``seamctl log``: record the bus into a file python-can and can-utils read.

A passive listener: a raw CAN socket only receives (nothing is ever sent, a
vcan or a real controller never waits for it). One thread receives with a
short timeout and hands each frame straight to the writer, so the loop stays
tight: python-can's writers buffer (BLF compresses in blocks), and the
kernel's socket buffer (enlarged to 4 MiB where allowed) absorbs bursts.

Formats, by the output file's suffix, all keeping CAN FD frames with their
flags (``is_fd``, ``bitrate_switch``) and the frames' kernel timestamps:

- ``.log``: candump ``-L`` text (``(1712345678.123456) vcan0 200##1<hex> R``),
  python-can's ``CanutilsLogWriter``; read by ``candump``'s tools
  (``canplayer``, ``log2asc``), ``cantools decode``, ``python -m can.player``;
- ``.blf``: Vector binary logging format (``BLFWriter``, CAN_FD_MESSAGE_64);
- ``.asc``: Vector ASCII (``ASCWriter``, ``CANFD`` lines).

python-can's CSV writer drops the FD flags, so ``.csv`` is refused here
(``seamctl decode`` reads CSV logs written by other tools).
"""

from __future__ import annotations

import argparse
import signal
import socket
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from seamctl import bus as busmod
from seamctl import cliargs

if TYPE_CHECKING:
    import can
    from cantools.database.can import Database

__all__ = ["StopFlag", "LogStats", "open_writer", "record", "add_parser", "run_cli", "FORMATS"]

#: Output suffixes and the python-can writer behind each.
FORMATS = {".log": "CanutilsLogWriter (candump -L)", ".blf": "BLFWriter", ".asc": "ASCWriter"}
RCVBUF_BYTES = 4 << 20


class LogFormatError(busmod.SeamctlError):
    """The output file name has no supported suffix, or cannot be written."""


class StopFlag(threading.Event):
    """An Event that also says why it was set (shown in the summary)."""

    reason = ""

    def request(self, reason: str) -> None:
        """Set the flag (first reason wins); safe from a signal handler."""
        if not self.is_set():
            self.reason = reason
            self.set()


@dataclass
class LogStats:
    """What one recording saw."""
    frames: int = 0
    per_id: Counter[int] = field(default_factory=Counter)
    error_frames: int = 0
    started: float = 0.0      #: time.monotonic() at start
    seconds: float = 0.0      #: recording time
    stopped_by: str = ""      #: "duration", "signal SIGTERM", "stop", "count"


def open_writer(path: str | Path, channel: str = "vcan0") -> Any:
    """The python-can writer for `path`'s suffix (see :data:`FORMATS`);
    LogFormatError names the file otherwise."""
    import can
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in FORMATS:
        hint = (" (python-can's CSV writer drops the CAN FD flags; record .log, .blf or .asc and "
                "`seamctl decode` it to CSV)") if suffix == ".csv" else ""
        raise LogFormatError(f"{p}: unsupported log format {suffix or '(no suffix)'!r}: use "
                             + ", ".join(FORMATS) + hint)
    try:
        if suffix == ".log":
            return can.CanutilsLogWriter(str(p), channel=channel)
        if suffix == ".blf":
            return can.BLFWriter(str(p))
        return can.ASCWriter(str(p))
    except OSError as exc:
        raise LogFormatError(f"{p}: cannot write: {exc.strerror or exc}") from exc


def _enlarge_rcvbuf(bus: Any) -> None:
    sock = getattr(bus, "socket", None)
    if isinstance(sock, socket.socket):
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        except OSError:
            pass


class _StatusLine:
    """The live status on stderr: in place (``\\r``) on a terminal about
    twice a second, else one line every 5 s."""

    def __init__(self, out: IO[str] | None, db: Database | None, target: str) -> None:
        self.out = out
        self.db = db
        self.target = target
        self.tty = bool(out is not None and getattr(out, "isatty", lambda: False)())
        self.interval = 0.5 if self.tty else 5.0
        self.next = time.monotonic() + self.interval
        self.last_t = time.monotonic()
        self.last_counts: Counter[int] = Counter()
        self.width = 0

    def label(self, frame_id: int) -> str:
        return busmod.message_label(self.db, frame_id) if self.db is not None else f"0x{frame_id:03X}"

    def line(self, st: LogStats, now: float) -> str:
        dt = max(now - self.last_t, 1e-6)
        parts = [f"{now - st.started:6.1f} s {st.frames} frames"]
        for fid in sorted(st.per_id):
            rate = (st.per_id[fid] - self.last_counts[fid]) / dt
            parts.append(f"{self.label(fid)} {st.per_id[fid]} ({rate:.0f}/s)")
        if st.error_frames:
            parts.append(f"error frames {st.error_frames}")
        return " | ".join(parts) + f" -> {self.target}"

    def maybe(self, st: LogStats, now: float) -> None:
        if self.out is None or now < self.next:
            return
        text = self.line(st, now)
        self.last_t = now
        self.last_counts = Counter(st.per_id)
        self.next = now + self.interval
        if self.tty:
            self.out.write("\r" + text + "\x1b[K")
        else:
            self.out.write(text + "\n")
        self.out.flush()

    def finish(self, st: LogStats) -> None:
        if self.out is None:
            return
        if self.tty:
            self.out.write("\r\x1b[K")
        per = ", ".join(f"{self.label(f)} {n}" for f, n in sorted(st.per_id.items()))
        secs = max(st.seconds, 1e-9)
        self.out.write(f"seamctl log: {st.frames} frames in {st.seconds:.1f} s ({st.frames / secs:.0f}/s)"
                       f"{': ' + per if per else ''}; stopped by {st.stopped_by}; wrote {self.target}\n")
        self.out.flush()


def record(bus: can.BusABC, path: str | Path, *, duration: float | None = None,
           count: int | None = None, stop: threading.Event | None = None,
           status: IO[str] | None = None, db: Database | None = None, channel: str = "vcan0",
           on_frame: Callable[[can.Message], None] | None = None) -> LogStats:
    """Record `bus` into `path` until `duration` seconds have passed, `count`
    frames were written, or `stop` is set (the CLI sets it from SIGINT and
    SIGTERM). `status`: the live status stream (None: quiet). The writer is
    closed (BLF and ASC finalised) whatever ends the loop. Returns the stats."""
    writer = open_writer(path, channel)
    st = LogStats(started=time.monotonic())
    line = _StatusLine(status, db, str(path))
    stop = stop if stop is not None else threading.Event()
    end = st.started + duration if duration is not None else None
    recv = bus.recv
    try:
        while True:
            msg = recv(0.05)
            now = time.monotonic()
            if msg is not None:
                writer.on_message_received(msg)
                st.frames += 1
                if msg.is_error_frame:
                    st.error_frames += 1
                else:
                    st.per_id[msg.arbitration_id] += 1
                if on_frame is not None:
                    on_frame(msg)
                if count is not None and st.frames >= count:
                    st.stopped_by = "count"
                    break
            if stop.is_set():
                st.stopped_by = getattr(stop, "reason", "") or "stop"
                break
            if end is not None and now >= end:
                st.stopped_by = "duration"
                break
            line.maybe(st, now)
    finally:
        st.seconds = time.monotonic() - st.started
        writer.stop()
    line.finish(st)
    return st


# ---- the command line --------------------------------------------------------------------------

DESCRIPTION = """\
Record the CAN FD bus into a log file, as a passive listener (it never sends
and never slows the bus down). The format follows the output's suffix:

  .log  candump -L text ("(1712345678.123456) vcan0 200##1<hex>"), read by
        can-utils (canplayer, log2asc), cantools decode, python -m can.player
  .blf  Vector BLF (binary, compressed)
  .asc  Vector ASC (text)

All three keep CAN FD frames with their flags (FD, bit-rate switch) and the
kernel's receive timestamps. A one-line status on stderr shows frame counts
and rates per message (names from the DBC), refreshed about twice a second
(--quiet turns it off). Stops on Ctrl-C / SIGINT, SIGTERM, --duration or
--count; the file is always closed cleanly."""

EPILOG = """\
examples:
  seamctl log --can vcan0 -o run.blf
  seamctl log --can vcan0 -o run.log --duration 30 --quiet
  seamctl log --can can0 -o status.asc --messages CTRL_STATUS,CTRL_MODEL
  tools/vbus/vbus -- seamctl log --can vcan0 -o build/run.log --duration 5

  then: seamctl decode run.blf -o run.csv;  seamctl plot run.log -o plots/
        python -m cantools decode src/protocol/seamctl.dbc < run.log

exit status: 0 recorded (also after SIGINT/SIGTERM), 1 the interface cannot
be opened (the message says why: no SocketCAN in this kernel, no such
interface, not FD) or no DBC, 2 bad arguments (an unsupported suffix names
the file)."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser("log", help="record the bus into .log (candump), .blf or .asc",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    cliargs.add_bus_arguments(p)
    p.add_argument("-o", "--output", metavar="FILE", required=True, type=cliargs.output_file,
                   help="output: FILE.log, FILE.blf or FILE.asc")
    p.add_argument("--duration", type=cliargs.seconds(), metavar="S", help="stop after S seconds")
    p.add_argument("--count", type=cliargs.integer(1, what="a number of frames"), metavar="N",
                   help="stop after N frames")
    p.add_argument("-m", "--messages", action="append", metavar="NAMES",
                   help="record only these messages (names or IDs, comma separated; kernel filters)")
    p.add_argument("-q", "--quiet", action="store_true", help="no status line and no summary")
    p.add_argument("--dbc", metavar="FILE", help="the DBC for message names (default: the repository's)")
    p.set_defaults(func=run_cli)


def run_cli(args: Any) -> int:
    err = sys.stderr
    try:
        db = busmod.load_dbc(args.dbc)
        filters = None
        if args.messages:
            filters = [{"can_id": m.frame_id, "can_mask": 0x7FF, "extended": False}
                       for m in busmod.parse_ids(db, args.messages, "--messages")]
    except busmod.DbcError as exc:
        print(f"seamctl log: {exc}", file=err)
        return cliargs.EXIT_ENV
    except busmod.FieldError as exc:
        print(f"seamctl log: {exc}", file=err)
        return cliargs.EXIT_USAGE
    if args.output == "-":
        print("seamctl log: -o: give a file (FILE.log, FILE.blf or FILE.asc), not stdout", file=err)
        return cliargs.EXIT_USAGE
    suffix = Path(args.output).suffix.lower()
    if suffix not in FORMATS:
        try:
            open_writer(args.output)
        except LogFormatError as exc:
            print(f"seamctl log: {exc}", file=err)
            return cliargs.EXIT_USAGE
    try:
        cfg = cliargs.bus_config(args)
        bus = busmod.open_bus(can_filters=filters, **cfg)
    except busmod.BusError as exc:
        print(f"seamctl log: {exc}", file=err)
        return cliargs.EXIT_ENV
    _enlarge_rcvbuf(bus)
    stop = StopFlag()
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        def handler(signum: int, _frame: Any) -> None:
            stop.request(f"signal {signal.Signals(signum).name}")
        for s in (signal.SIGINT, signal.SIGTERM):
            previous[s] = signal.signal(s, handler)
    try:
        record(bus, args.output, duration=args.duration, count=args.count, stop=stop,
                    status=None if args.quiet else err, db=db, channel=cfg["channel"])
    except LogFormatError as exc:
        print(f"seamctl log: {exc}", file=err)
        return cliargs.EXIT_USAGE
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        bus.shutdown()
    return 0
