"""``seamctl log``: record the bus into a file python-can and can-utils read.

A passive listener: a raw CAN socket only receives (nothing is ever sent, a
vcan or a real controller never waits for it). One thread receives with a
short timeout and hands each frame straight to the writer, so the loop stays
tight: python-can's writers buffer (BLF compresses in blocks), and the
kernel's socket buffer (enlarged to 4 MiB where allowed) absorbs bursts.
There is no queue of our own between the socket and the writer: the
socket's queue is the only one, and what overflows it the kernel counts
(SO_RXQ_OVFL). python-can does not expose that count (its SocketCAN receive
accepts one control message, the time stamp), so on a SocketCAN bus the
frames are read here, from the bus's socket, with both control messages
(:class:`KernelReceiver`). A frame that could not be written (the writer
failed) is the other loss: counted, reported, and the recording stops.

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
import copy
import errno
import select
import signal
import socket
import struct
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

__all__ = ["StopFlag", "LogStats", "KernelReceiver", "open_writer", "record", "add_parser", "run_cli", "FORMATS",
           "STOP_SIGNALS"]

#: Output suffixes and the python-can writer behind each.
FORMATS = {".log": "CanutilsLogWriter (candump -L)", ".blf": "BLFWriter", ".asc": "ASCWriter"}
RCVBUF_BYTES = 4 << 20
#: The signals that stop a recording cleanly (the file is finalised).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: After a stop signal, the frames still queued in the socket are written
#: until it has been empty for DRAIN_IDLE_S (at most DRAIN_MAX_S).
DRAIN_IDLE_S = 0.05
DRAIN_MAX_S = 2.0
#: A growing loss count is reported at most this often (s).
LOSS_REPORT_S = 1.0

SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
SO_MEMINFO = getattr(socket, "SO_MEMINFO", 55)
_SK_MEMINFO_DROPS = 8            # index of the drop count in SO_MEMINFO's u32 array (Linux >= 4.18)
_CANFD_MTU = 72
_CAN_MTU = 16
_CAN_EFF_FLAG, _CAN_RTR_FLAG, _CAN_ERR_FLAG = 0x80000000, 0x40000000, 0x20000000
_CANFD_BRS, _CANFD_ESI = 0x01, 0x02
_FRAME_HEAD = struct.Struct("=IBB2x")
_TIMESPEC = struct.Struct("@ll")
_U32 = struct.Struct("=I")
_ANCILLARY = socket.CMSG_SPACE(_TIMESPEC.size) + socket.CMSG_SPACE(_U32.size)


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
    stopped_by: str = ""      #: "duration", "signal SIGTERM", "stop", "count", "write error"
    kernel_dropped: int | None = None  #: frames the kernel dropped for the socket (None: not known on this bus)
    write_dropped: int = 0    #: frames received but not written (the writer failed)
    write_error: str = ""     #: why the writer failed

    @property
    def lost(self) -> int:
        """Every frame known lost: the kernel's and our own."""
        return (self.kernel_dropped or 0) + self.write_dropped


class KernelReceiver:
    """Receives from a SocketCAN raw socket (python-can's SocketcanBus's
    ``socket``) with the kernel's receive time stamp and its drop count
    (SO_RXQ_OVFL: the frames the socket's queue had no room for, cumulative
    since the socket was opened). ``recv(timeout)`` returns a ``can.Message``
    or None; ``dropped`` is the count so far. The kernel attaches the count
    to a frame queued after the drops, so :meth:`refresh` also asks for it
    directly (SO_MEMINFO), when the bus is idle and at the end: drops after
    the last frame are counted too. `sock` is anything with ``fileno``,
    ``setsockopt`` and ``recvmsg`` (the tests pass a fake)."""

    def __init__(self, sock: Any, channel: str) -> None:
        self.sock = sock
        self.channel = channel
        self.dropped = 0
        self._base: int | None = None
        sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)

    def refresh(self) -> None:
        """The socket's drop count now (SO_MEMINFO; unchanged where the kernel
        has no such option)."""
        try:
            raw = self.sock.getsockopt(socket.SOL_SOCKET, SO_MEMINFO, 4 * (_SK_MEMINFO_DROPS + 1))
        except (OSError, AttributeError):
            return
        if len(raw) >= 4 * (_SK_MEMINFO_DROPS + 1):
            self.dropped = max(self.dropped, _U32.unpack_from(raw, 4 * _SK_MEMINFO_DROPS)[0])

    def recv(self, timeout: float) -> can.Message | None:
        """The next frame within `timeout` seconds, or None."""
        import can
        ready, _, _ = select.select([self.sock], [], [], max(timeout, 0.0))
        if not ready:
            return None
        try:
            cf, ancillary, flags, _addr = self.sock.recvmsg(_CANFD_MTU, _ANCILLARY, socket.MSG_DONTWAIT)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError as exc:
            raise can.CanOperationError(f"Error receiving: {exc.strerror or exc}", exc.errno) from exc
        stamp = None
        for level, kind, data in ancillary:
            if level != socket.SOL_SOCKET:
                continue
            if kind == SO_TIMESTAMPNS and len(data) >= _TIMESPEC.size:
                sec, nsec = _TIMESPEC.unpack_from(data)
                stamp = sec + nsec * 1e-9
            elif kind == SO_RXQ_OVFL and len(data) >= _U32.size:
                self.dropped = _U32.unpack_from(data)[0]  # cumulative; the kernel sends it only once non-zero
        if len(cf) not in (_CAN_MTU, _CANFD_MTU):
            return None
        can_id, length, fd_flags = _FRAME_HEAD.unpack_from(cf)
        is_fd = len(cf) == _CANFD_MTU
        ext = bool(can_id & _CAN_EFF_FLAG)
        return can.Message(
            timestamp=stamp if stamp is not None else time.time(), channel=self.channel,
            arbitration_id=can_id & (0x1FFFFFFF if ext else 0x7FF), is_extended_id=ext,
            is_remote_frame=bool(can_id & _CAN_RTR_FLAG), is_error_frame=bool(can_id & _CAN_ERR_FLAG),
            is_fd=is_fd, is_rx=not bool(flags & socket.MSG_DONTROUTE),
            bitrate_switch=bool(is_fd and fd_flags & _CANFD_BRS),
            error_state_indicator=bool(is_fd and fd_flags & _CANFD_ESI),
            dlc=length, data=bytes(cf[8:8 + length]))


class _BusReceiver:
    """python-can's own receive (virtual and other interfaces): no drop count."""

    dropped = None

    def __init__(self, bus: can.BusABC) -> None:
        self.recv = bus.recv

    def refresh(self) -> None:
        """Nothing to ask."""


def kernel_receiver(bus: Any, channel: str) -> KernelReceiver | None:
    """A :class:`KernelReceiver` on `bus`'s socket if it is python-can's
    SocketCAN bus, else None (its own receive is used, drops unknown)."""
    sock = getattr(bus, "socket", None)
    if isinstance(sock, socket.socket) and sock.family == getattr(socket, "AF_CAN", -1):
        try:
            return KernelReceiver(sock, channel)
        except OSError:
            return None
    return None


def _blf_writer_class() -> Any:
    import can

    class BLFWriter(can.BLFWriter):  # type: ignore[misc,valid-type]
        """python-can's BLF writer, whose channel field is 16 bits: it reads a
        channel name's trailing digits as the channel number, so a name like
        ``seamctl-test-53ce242924`` (242924) would raise struct.error. Such a
        name gets the writer's own channel (1) instead; vcan0, can1 ... keep theirs."""

        def on_message_received(self, msg: Any) -> None:
            n = can.util.channel2int(msg.channel)
            if n is not None and not 0 <= n < 0xFFFF:
                msg = copy.copy(msg)
                msg.channel = None
            super().on_message_received(msg)

    return BLFWriter


def _BLFWriter(path: str) -> Any:  # noqa: N802 (a class, made on first use: python-can is imported lazily)
    return _blf_writer_class()(path)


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
            return _BLFWriter(str(p))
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
                       f"{': ' + per if per else ''}; stopped by {st.stopped_by}; {loss_text(st)}; "
                       f"wrote {self.target}\n")
        self.out.flush()


def _loss_parts(st: LogStats) -> str:
    parts = []
    if st.kernel_dropped:
        parts.append(f"{st.kernel_dropped} dropped by the kernel")
    if st.write_dropped:
        parts.append(f"{st.write_dropped} not written: {st.write_error}")
    return ", ".join(parts)


def loss_text(st: LogStats) -> str:
    """``"lost 0 frames"``, ``"lost 12 frames (12 dropped by the kernel)"``, ..."""
    parts = _loss_parts(st)
    known = "" if st.kernel_dropped is not None else " (kernel drops not known on this interface)"
    return f"lost {st.lost} frames" + (f" ({parts})" if parts else "") + known


class _LossLine:
    """One line on `out` when the loss count has grown, at most every
    LOSS_REPORT_S (also with --quiet: a loss is never silent)."""

    def __init__(self, out: IO[str] | None) -> None:
        self.out = out
        self.reported = 0
        self.next = 0.0

    def maybe(self, st: LogStats, now: float, force: bool = False) -> None:
        """The line, if the count grew and (unless `force`) LOSS_REPORT_S has passed."""
        lost = st.lost
        if self.out is None or lost <= self.reported or (now < self.next and not force):
            return
        self.out.write(f"seamctl log: {now - st.started:.1f} s: {lost} frames lost so far "
                       f"(+{lost - self.reported}): {_loss_parts(st)}\n")
        self.out.flush()
        self.reported = lost
        self.next = now + LOSS_REPORT_S


def record(bus: can.BusABC, path: str | Path, *, duration: float | None = None,
           count: int | None = None, stop: threading.Event | None = None,
           status: IO[str] | None = None, db: Database | None = None, channel: str = "vcan0",
           on_frame: Callable[[can.Message], None] | None = None,
           receiver: Any = None, losses: IO[str] | None = None) -> LogStats:
    """Record `bus` into `path` until `duration` seconds have passed, `count`
    frames were written, or `stop` is set (the CLI sets it from SIGINT,
    SIGTERM and SIGHUP; the frames still queued in the socket are written
    first). `status`: the live status stream (None: quiet). `receiver`: what
    to receive from, an object with ``recv(timeout)``, ``dropped`` (int, or
    None: not known) and ``refresh()`` (default: :func:`kernel_receiver` on a
    SocketCAN bus, else the bus's own receive). `losses`: where a growing loss count is reported
    (default: `status`). A writer that fails stops the recording
    (``stopped_by`` "write error", the frame counted in ``write_dropped``).
    The writer is closed (BLF and ASC finalised) whatever ends the loop.
    Returns the stats."""
    writer = open_writer(path, channel)
    st = LogStats(started=time.monotonic())
    line = _StatusLine(status, db, str(path))
    loss = _LossLine(losses if losses is not None else status)
    stop = stop if stop is not None else threading.Event()
    end = st.started + duration if duration is not None else None
    rx = receiver if receiver is not None else (kernel_receiver(bus, channel) or _BusReceiver(bus))
    recv = rx.recv
    next_refresh = 0.0
    if rx.dropped is not None:
        st.kernel_dropped = 0

    def write(msg: can.Message) -> bool:
        try:
            writer.on_message_received(msg)
        except (OSError, ValueError) as exc:
            st.write_dropped += 1
            st.write_error = f"{path}: {getattr(exc, 'strerror', None) or exc}"
            st.stopped_by = "write error"
            return False
        st.frames += 1
        if msg.is_error_frame:
            st.error_frames += 1
        else:
            st.per_id[msg.arbitration_id] += 1
        if on_frame is not None:
            on_frame(msg)
        return True

    try:
        while True:
            msg = recv(0.05)
            now = time.monotonic()
            if msg is None or now >= next_refresh:
                rx.refresh()
                next_refresh = now + LOSS_REPORT_S / 2
            if rx.dropped is not None:
                st.kernel_dropped = rx.dropped
            if msg is not None:
                if not write(msg):
                    break
                if count is not None and st.frames >= count:
                    st.stopped_by = "count"
                    break
            if stop.is_set():
                st.stopped_by = getattr(stop, "reason", "") or "stop"
                drain_end = now + DRAIN_MAX_S
                while time.monotonic() < drain_end and (count is None or st.frames < count):
                    msg = recv(DRAIN_IDLE_S)
                    if msg is None or not write(msg):
                        break
                break
            if end is not None and now >= end:
                st.stopped_by = "duration"
                break
            loss.maybe(st, now)
            line.maybe(st, now)
    finally:
        st.seconds = time.monotonic() - st.started
        rx.refresh()
        if rx.dropped is not None:
            st.kernel_dropped = rx.dropped
        try:
            writer.stop()
        except (OSError, ValueError) as exc:
            if not st.write_error:
                st.write_error = f"{path}: {getattr(exc, 'strerror', None) or exc}"
                st.stopped_by = st.stopped_by or "write error"
    loss.maybe(st, time.monotonic(), force=True)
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
(--quiet turns it off). Stops on Ctrl-C / SIGINT, SIGTERM, SIGHUP, --duration
or --count; after a signal the frames already queued are written, and the
file is always closed cleanly (complete and readable in every format).

No loss is silent: on SocketCAN the kernel's count of frames dropped for the
socket (SO_RXQ_OVFL: the socket's queue was full) is read with every frame;
while it grows a line on stderr says so (at most once a second, also with
--quiet), and the summary names it ("lost 0 frames"). A frame the writer
could not write (disk full) stops the recording with exit 1.
--fail-on-loss exits 3 if any frame was lost."""

EPILOG = """\
examples:
  seamctl log --can vcan0 -o run.blf
  seamctl log --can vcan0 -o run.log --duration 30 --quiet
  seamctl log --can can0 -o status.asc --messages CTRL_STATUS,CTRL_MODEL
  tools/vbus/vbus -- seamctl log --can vcan0 -o build/run.log --duration 5

  then: seamctl decode run.blf -o run.csv;  seamctl plot run.log -o plots/
        python -m cantools decode src/protocol/seamctl.dbc < run.log

exit status: 0 recorded (also after SIGINT/SIGTERM/SIGHUP), 1 the interface
cannot be opened (the message says why: no SocketCAN in this kernel, no such
interface, not FD), no DBC, or the file could not be written, 2 bad
arguments (an unsupported suffix names the file), 3 frames were lost and
--fail-on-loss was given."""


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
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no start line, status line or summary (losses are still reported)")
    p.add_argument("--fail-on-loss", action="store_true",
                   help="exit 3 if any frame was lost (dropped by the kernel or not written)")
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
    import can
    _enlarge_rcvbuf(bus)
    stop = StopFlag()
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        def handler(signum: int, _frame: Any) -> None:
            stop.request(f"signal {signal.Signals(signum).name}")
        for s in STOP_SIGNALS:
            previous[s] = signal.signal(s, handler)
    try:
        if not args.quiet:
            print(f"seamctl log: recording {cfg['channel']} -> {args.output} (stop: Ctrl-C, SIGTERM, SIGHUP)",
                  file=err, flush=True)
        st = record(bus, args.output, duration=args.duration, count=args.count, stop=stop,
                    status=None if args.quiet else err, db=db, channel=cfg["channel"], losses=err)
    except LogFormatError as exc:
        print(f"seamctl log: {exc}", file=err)
        return cliargs.EXIT_USAGE
    except can.CanError as exc:
        print(f"seamctl log: {cfg['channel']}: receive failed: {exc}", file=err)
        return cliargs.EXIT_ENV
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        bus.shutdown()
    if args.quiet and st.lost:
        print(f"seamctl log: {loss_text(st)}; wrote {args.output}", file=err)
    if st.write_error:
        print(f"seamctl log: cannot write {st.write_error}; stopped after {st.frames} frames", file=err)
        return cliargs.EXIT_ENV
    if args.fail_on_loss and st.lost:
        return cliargs.EXIT_FAILED
    return 0
