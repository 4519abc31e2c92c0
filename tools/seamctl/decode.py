"""Decoding seamctl bus logs: ``seamctl decode`` and the reader behind
``seamctl plot``.

Any log python-can reads (``.blf``, ``.asc``, ``.log`` = candump ``-L``,
``.csv``, ``.trc``, ``.mf4`` where python-can supports it, gzipped variants)
is read with ``can.LogReader``; every frame is checked end to end against the
DBC (known 11-bit ID, CAN FD where the format records it, the DBC's length,
the CRC) and decoded with cantools into physical units. Bad frames are
:class:`BadFrame` records (timestamp, ID, kind, text), never exceptions; the
alive counters are followed per ID and their repeats and gaps counted.

CSV output (:func:`write_csv`): columns ``timestamp`` (as the log stores it:
seconds since the epoch for candump, BLF and ASC logs), ``t`` (seconds since
the log's first frame), ``frame_id`` (hex), ``message``, then one column per
DBC signal of the selected messages, named ``MESSAGE.signal``, in physical
units (the DBC's unit) with the signal's resolution; a row fills only its own
message's columns (``--fill`` carries the last value of every column forward).
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import re
import sys
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from seamctl import bus as busmod
from seamctl import cliargs

if TYPE_CHECKING:
    import can
    from cantools.database.can import Database, Message

__all__ = ["Frame", "BadFrame", "BadLine", "LogFile", "DecodeStats", "LogError", "read_messages", "iter_frames",
           "decode_log", "write_csv", "columns", "BAD_KINDS"]

#: Kinds of bad frames, in the order the summary lists them ("line": a line of a
#: text log that is not a frame at all).
BAD_KINDS = ("crc", "length", "unknown_id", "classic", "extended_id", "remote", "error_frame", "line")
_KIND_TEXT = {"crc": "CRC error", "length": "wrong length", "unknown_id": "unknown ID",
              "classic": "classic (non-FD) frame", "extended_id": "29-bit ID",
              "remote": "remote frame", "error_frame": "error frame", "line": "unreadable line"}


class LogError(busmod.SeamctlError):
    """The log file cannot be read (the text names the file)."""


@dataclass(frozen=True)
class Frame:
    """One valid frame: `signals` in physical units, rounded to each signal's
    resolution; value-table signals as numbers, or as cantools'
    NamedSignalValue when decoded with ``decode_choices``."""
    timestamp: float
    frame_id: int
    name: str
    signals: dict[str, Any]
    counter_verdict: str = "OK"   #: FIRST, OK, REPEATED or SKIPPED


@dataclass(frozen=True)
class BadFrame:
    """A frame that failed the checks, or (kind ``line``, timestamp NaN,
    frame_id -1) a line of a text log that is no frame; `text` says why and
    names the frame; `line`: its line in a text log (None: a binary log)."""
    timestamp: float
    frame_id: int
    kind: str
    text: str
    line: int | None = None

    def where(self, label: str) -> str:
        """``FILE:LINE: t=TIME`` (what the log tells of this frame's place)."""
        head = label if self.line is None else f"{label}:{self.line}"
        return head if math.isnan(self.timestamp) else f"{head}: t={self.timestamp:.6f}"


@dataclass(frozen=True)
class BadLine:
    """A line of a text log that python-can cannot read as a frame."""
    line: int
    text: str


@dataclass
class DecodeStats:
    """Counts of one pass over a log."""
    frames: int = 0                                  #: frames read
    decoded: Counter[str] = field(default_factory=Counter)   #: valid frames per message name
    bad: Counter[str] = field(default_factory=Counter)       #: bad frames per kind
    repeated: Counter[str] = field(default_factory=Counter)  #: repeated alive counters per message
    lost: Counter[str] = field(default_factory=Counter)      #: frames lost (counter gaps) per message
    first_timestamp: float | None = None
    last_timestamp: float | None = None

    @property
    def bad_total(self) -> int:
        return sum(self.bad.values())

    def summary(self) -> str:
        """One paragraph: decoded per message, bad frames per kind, counters."""
        parts = [f"{self.frames} frames"]
        if self.first_timestamp is not None and self.last_timestamp is not None:
            parts[0] += f" over {self.last_timestamp - self.first_timestamp:.3f} s"
        dec = ", ".join(f"{n} {k}" for k, n in sorted(self.decoded.items()))
        parts.append(f"decoded {sum(self.decoded.values())}" + (f" ({dec})" if dec else ""))
        if self.bad_total:
            bad = ", ".join(f"{self.bad[k]} {_KIND_TEXT.get(k, k)}" for k in BAD_KINDS if self.bad[k])
            parts.append(f"skipped {self.bad_total} bad ({bad})")
        else:
            parts.append("no bad frames")
        if self.repeated or self.lost:
            cnt = ", ".join(f"{k}: {self.lost[k]} lost, {self.repeated[k]} repeated"
                            for k in sorted(set(self.repeated) | set(self.lost)))
            parts.append(f"alive counters: {cnt}")
        return "; ".join(parts)


def _fd_known(path: str) -> bool:
    """Whether the format records the FD flag (python-can's CSV does not)."""
    name = path.lower().removesuffix(".gz")
    return not name.endswith(".csv")


#: Text formats read line by line, so that one bad line is reported and skipped:
#: suffix -> (python-can reader name, what a line looks like).
_LINE_FORMATS = {
    ".log": ("CanutilsLogReader", "a candump -L line: (TIME) IFACE ID#DATA or ID##FLAGSDATA"),
    ".csv": ("CSVReader", "a python-can CSV line: timestamp,arbitration_id,extended,remote,error,dlc,data"),
}
_CANDUMP_ID = re.compile(r"^\s*\([^)]*\)\s+\S+\s+([^#\s]*)#")


def _candump_problem(text: str) -> str | None:
    """What is wrong with a candump line that python-can would misread: bytes
    that are not UTF-8, or an ID that is not 3 (11-bit) or 8 (29-bit) hex
    digits (python-can takes ``FFFFFFFFFFFF`` for an error frame)."""
    if "\ufffd" in text:
        return "not UTF-8 text"
    m = _CANDUMP_ID.match(text)
    if m is None:
        return None
    ident = m.group(1)
    if len(ident) not in (3, 8) or not all(c in "0123456789abcdefABCDEF" for c in ident):
        return f"CAN ID {ident[:20]!r} is not 3 hex digits (11-bit) or 8 (29-bit)"
    return None


#: The longest line of a text log (a candump -L line of a CAN FD frame is under 200 characters).
MAX_LOG_LINE = 4096


class _Lines:
    """The lines of a text log, counted; candump lines that python-can would
    misread are held back in `bad`. :meth:`push_blank` makes the next line an
    empty one (a resumed reader skips it as a blank line or a CSV header)."""

    def __init__(self, fh: IO[str], candump: bool, name: str) -> None:
        self.fh = fh
        self._it = cliargs.bounded_lines(fh, MAX_LOG_LINE, name)
        self.line = 0
        self.text = ""
        self.bad: list[BadLine] = []
        self._candump = candump
        self._blank = False

    def __iter__(self) -> _Lines:
        return self

    def __next__(self) -> str:
        if self._blank:
            self._blank = False
            return "\n"
        while True:
            try:
                text = next(self._it)
            except cliargs.InputFileError as exc:
                raise LogError(str(exc)) from None
            self.line += 1
            self.text = text
            problem = _candump_problem(text) if self._candump else ("not UTF-8 text" if "\ufffd" in text else None)
            if problem is None:
                return text
            self.bad.append(BadLine(self.line, problem))

    def push_blank(self) -> None:
        self._blank = True

    def drain(self) -> list[BadLine]:
        out, self.bad = self.bad, []
        return out

    def close(self) -> None:
        self.fh.close()


class LogFile:
    """The frames of a log: iterating yields ``can.Message`` objects and, for
    a line of a text log (candump ``.log``, ``.csv``, stdin) that is no frame,
    a :class:`BadLine`, after which reading goes on; :attr:`line` is the line
    of the last item (None for binary formats). A log that cannot be read on
    (a corrupt ``.gz`` or BLF, a missing file, a directory) raises LogError
    naming the file."""

    def __init__(self, path: str | Path, stdin: IO[str] | None = None) -> None:
        self.path = str(path)
        self.name = "<stdin>" if self.path == "-" else self.path
        self.line: int | None = None
        self._stdin = stdin
        if self.path != "-":
            p = Path(self.path)
            if p.is_dir():
                raise LogError(f"{self.path}: is a directory, not a log file")
            if not p.exists():
                raise LogError(f"{self.path}: no such file")

    def __iter__(self) -> Iterator[can.Message | BadLine]:
        import can
        p = self.path
        suffix = "." + p.lower().removesuffix(".gz").rsplit(".", 1)[-1] if p != "-" else ".log"
        try:
            if p == "-" or suffix in _LINE_FORMATS:
                yield from self._lines(can, suffix)
                return
            kwargs: dict[str, Any] = {"relative_timestamp": False} if suffix == ".asc" else {}
            try:
                reader = can.LogReader(p, **kwargs)
            except ValueError as exc:
                raise LogError(f"{p}: {exc} (python-can reads .blf .asc .log .csv .trc .mf4)") from None
            try:
                yield from reader
            finally:
                reader.stop()
        except LogError:
            raise
        except PermissionError as exc:
            raise LogError(f"{self.name}: cannot read: {exc.strerror}") from None
        except Exception as exc:  # the formats' readers raise many types (BadGzipFile, EOFError, zlib, struct, ...)
            raise LogError(f"{self.name}: not a readable {suffix.lstrip('.').upper()} log: "
                           f"{exc or type(exc).__name__}") from None

    def _lines(self, can: Any, suffix: str) -> Iterator[can.Message | BadLine]:
        reader_name, shape = _LINE_FORMATS[suffix]
        make = getattr(can, reader_name)
        p = self.path
        if p == "-":
            src = self._stdin if self._stdin is not None else sys.stdin
            buf = getattr(src, "buffer", None)
            fh: IO[str] = io.TextIOWrapper(buf, encoding="utf-8", errors="replace") if buf is not None else src
        elif p.lower().endswith(".gz"):
            fh = gzip.open(p, "rt", encoding="utf-8", errors="replace")
        else:
            fh = open(p, encoding="utf-8", errors="replace")
        lines = _Lines(fh, candump=suffix == ".log", name=self.name)
        failed_at = -1
        try:
            while True:
                try:
                    for msg in make(lines):
                        for bad in lines.drain():
                            self.line = bad.line
                            yield bad
                        self.line = lines.line
                        yield msg
                except (ValueError, IndexError, TypeError, KeyError):
                    if lines.line == failed_at:   # the file itself fails, not a line: give up
                        raise
                    failed_at = lines.line
                    for bad in lines.drain():
                        self.line = bad.line
                        yield bad
                    self.line = lines.line
                    yield BadLine(lines.line, f"not {shape}: {lines.text.strip()[:40]!r}")
                    lines.push_blank()
                    continue
                for bad in lines.drain():
                    self.line = bad.line
                    yield bad
                return
        finally:
            if p != "-":
                fh.close()


def read_messages(path: str | Path, stdin: IO[str] | None = None) -> LogFile:
    """The frames of a log (:class:`LogFile`; ``"-"`` reads a candump ``-L``
    log from `stdin`). Raises LogError naming the file (missing, a directory,
    unknown format, unreadable)."""
    return LogFile(path, stdin)


def iter_frames(messages: Iterable[can.Message | BadLine], db: Database, *, select: set[int] | None = None,
                stats: DecodeStats | None = None, fd_known: bool = True,
                check_crc: bool = True, decode_choices: bool = False) -> Iterator[Frame | BadFrame]:
    """Check and decode every frame of `messages`: a :class:`Frame` for each
    valid frame whose ID is in `select` (None: all), a :class:`BadFrame` for
    each bad one (whatever its ID) and for each :class:`BadLine`. `stats` (if
    given) is updated. Values are rounded to their signal's resolution; with
    `decode_choices` a value-table signal is cantools' NamedSignalValue (its
    DBC name). With ``check_crc=False`` the CRC is not checked (for logs of
    other tools). `messages` may say the line of each item (``line``, as a
    :class:`LogFile` does): bad frames then carry it."""
    st = stats if stats is not None else DecodeStats()
    counters = busmod.AliveCounters()
    for msg in messages:
        line = getattr(messages, "line", None)
        if isinstance(msg, BadLine):
            st.bad["line"] += 1
            yield BadFrame(math.nan, -1, "line", msg.text, msg.line)
            continue
        st.frames += 1
        ts = float(msg.timestamp)
        if st.first_timestamp is None:
            st.first_timestamp = ts
        st.last_timestamp = ts
        err = busmod.frame_error(db, msg, fd_known=fd_known)
        if err is not None and not (err[0] == "crc" and not check_crc):
            st.bad[err[0]] += 1
            yield BadFrame(ts, msg.arbitration_id, err[0], err[1], line)
            continue
        m = db.get_message_by_frame_id(msg.arbitration_id)
        try:
            signals = busmod.decode_frame(m, msg.data, decode_choices=decode_choices)
        except Exception as exc:  # a decode failure of a checked length is a DBC problem
            st.bad["length"] += 1
            yield BadFrame(ts, msg.arbitration_id, "length", f"{m.name}: cannot decode: {exc}", line)
            continue
        verdict, lost = counters.check(m.frame_id, int(signals["counter"]))
        if verdict == "REPEATED":
            st.repeated[m.name] += 1
        elif verdict == "SKIPPED":
            st.lost[m.name] += lost
        if select is not None and m.frame_id not in select:
            continue
        st.decoded[m.name] += 1
        yield Frame(ts, m.frame_id, m.name, signals, verdict)


def decode_log(path: str | Path, db: Database, *, select: set[int] | None = None,
               stats: DecodeStats | None = None, check_crc: bool = True, decode_choices: bool = False,
               stdin: IO[str] | None = None) -> Iterator[Frame | BadFrame]:
    """:func:`iter_frames` over the log file `path` (see :func:`read_messages`)."""
    yield from iter_frames(read_messages(path, stdin), db, select=select, stats=stats,
                           fd_known=_fd_known(str(path)), check_crc=check_crc, decode_choices=decode_choices)


def columns(messages: Sequence[Message], e2e: bool = True) -> list[tuple[str, Message, Any]]:
    """(column name ``MESSAGE.signal``, message, signal) for every signal of
    `messages` in DBC order; without `e2e`, counter and crc are left out."""
    cols = []
    for m in messages:
        for s in m.signals:
            if not e2e and s.name in ("counter", "crc"):
                continue
            cols.append((f"{m.name}.{s.name}", m, s))
    return cols


def write_csv(frames: Iterable[Frame | BadFrame], messages: Sequence[Message], out: IO[str], *,
              e2e: bool = True, fill: bool = False, t0: float | None = None,
              on_bad: Any = None) -> int:
    """Write the CSV described in the module doc; `on_bad(BadFrame)` is
    called for each bad frame. Returns the number of rows written."""
    cols = columns(messages, e2e)
    fmt = {name: busmod.signal_decimals(sig) for name, _, sig in cols}
    by_msg: dict[int, list[tuple[str, str]]] = {}
    for name, m, sig in cols:
        by_msg.setdefault(m.frame_id, []).append((name, sig.name))
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["timestamp", "t", "frame_id", "message"] + [c[0] for c in cols])
    index = {c[0]: 4 + i for i, c in enumerate(cols)}
    last = [""] * (4 + len(cols))
    rows = 0
    for fr in frames:
        if isinstance(fr, BadFrame):
            if on_bad is not None:
                on_bad(fr)
            continue
        if t0 is None:
            t0 = fr.timestamp
        row = list(last) if fill else [""] * (4 + len(cols))
        row[0] = f"{fr.timestamp:.6f}"
        row[1] = f"{fr.timestamp - t0:.6f}"
        row[2] = f"0x{fr.frame_id:03X}"
        row[3] = fr.name
        for col, sig in by_msg.get(fr.frame_id, ()):
            v = fr.signals[sig]
            d = fmt[col]
            if not isinstance(v, (int, float)):       # a value name (NamedSignalValue)
                row[index[col]] = str(v)
            else:
                row[index[col]] = str(int(round(v))) if d == 0 else f"{v:.{d}f}"
        if fill:
            last = row
        writer.writerow(row)
        rows += 1
    return rows


def decode_to_csv(path: str, db: Database, out: IO[str], *, messages: Sequence[Message] | None = None,
                  e2e: bool = True, fill: bool = False, check_crc: bool = True, decode_choices: bool = True,
                  report: IO[str] | None = None, max_reports: int = 20,
                  stdin: IO[str] | None = None) -> DecodeStats:
    """Decode the log `path` to CSV on `out` (value-table signals by their
    DBC names unless not `decode_choices`); bad frames and unreadable lines
    are reported on `report` (``FILE:LINE: t=TIME: what: skipped``, at most
    `max_reports` lines, then a count), counted and skipped."""
    msgs = list(messages) if messages else list(db.messages)
    stats = DecodeStats()
    log = read_messages(path, stdin)
    frames = iter_frames(log, db, select={m.frame_id for m in msgs}, stats=stats, fd_known=_fd_known(path),
                         check_crc=check_crc, decode_choices=decode_choices)
    write_csv(frames, msgs, out, e2e=e2e, fill=fill,
              on_bad=None if report is None else _reporter(log.name, report, max_reports))
    if report is not None and stats.bad_total > max_reports:
        report.write(f"{log.name}: ... {stats.bad_total - max_reports} more bad frames not shown\n")
    return stats


def _reporter(label: str, out: IO[str], limit: int) -> Any:
    """on_bad for write_csv: the first `limit` bad frames, one line each."""
    shown = 0

    def on_bad(b: BadFrame) -> None:
        nonlocal shown
        shown += 1
        if shown <= limit:
            out.write(f"{b.where(label)}: {b.text}: skipped\n")
    return on_bad


# ---- the command line ---------------------------------------------------------------------------

DESCRIPTION = """\
Decode a seamctl bus log into CSV: one row per frame, one column per DBC
signal in physical units (named MESSAGE.signal, e.g. CTRL_STATUS.f1 in N)
with the signal's resolution, value-table signals by their DBC names
(CTRL_STATUS.state = CONTACT; --no-decode-choices: numbers), plus timestamp
(as stored in the log), t (s since the first frame), frame_id and message.
Reads any log python-can reads: .blf, .asc, .log (candump -L, as written by
`seamctl log`, `candump -L` or seamctl-controller --log), .csv, gzipped
(.log.gz ...), and '-' for a candump -L log on stdin.

Every frame is checked against src/protocol/seamctl.dbc: known 11-bit ID, CAN
FD (where the format records it), the DBC's length, and the E2E CRC. A bad
frame, and a line of a text log that is no frame at all, is reported on
stderr as FILE:LINE: t=TIME: what, counted and skipped; the run goes on
(--strict: exit 3 at the end). A log that cannot be read on (a corrupt .gz or
BLF) stops the run with exit 2. The CSV file appears only complete: it is
written to a temporary file and renamed at the end (removed on failure). A
summary at the end counts decoded frames per message, bad frames and lines
per kind, and alive-counter gaps and repeats."""

EPILOG = """\
examples:
  seamctl decode run.blf -o run.csv
  seamctl decode run.log -o status.csv --messages CTRL_STATUS,CTRL_MODEL
  seamctl decode run.asc --messages 0x200 --fill --no-e2e -o forces.csv
  candump -L vcan0 | seamctl decode - --messages CTRL_STATUS
  seamctl decode build/ctrl-e2e.log --messages JOINT_CMD | head

exit status: 0 decoded (bad frames and lines are reported, not an error),
1 no DBC, 2 a bad argument or a log that cannot be read (the message names
the file), 3 with --strict: some frames or lines were bad (the CSV is
complete), 141 stdout closed by its reader (| head)."""


def add_parser(sub: Any) -> None:
    import argparse
    p = sub.add_parser("decode", help="decode a bus log (.blf .asc .log .csv) into CSV",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", metavar="FILE", help="the log ('-': candump -L text on stdin)")
    p.add_argument("-o", "--output", metavar="OUT.csv", default="-", type=cliargs.output_file,
                   help="CSV output (default: stdout)")
    p.add_argument("-m", "--messages", action="append", metavar="NAMES",
                   help="only these messages: names or IDs, comma separated, repeatable (default: all)")
    p.add_argument("--fill", action="store_true",
                   help="carry every column's last value forward (a full row per frame)")
    p.add_argument("--no-e2e", action="store_true", help="leave out the counter and crc columns")
    p.add_argument("--no-decode-choices", action="store_true",
                   help="value-table signals (state, fault, command, mode) as numbers, not names")
    p.add_argument("--no-crc-check", action="store_true",
                   help="decode frames whose CRC is wrong instead of skipping them")
    p.add_argument("--max-reports", type=cliargs.integer(0, what="a number of reports"), default=20, metavar="N",
                   help="report at most N bad frames one by one (default 20; all are counted)")
    p.add_argument("--strict", action="store_true", help="exit 3 when any frame or line was bad")
    p.add_argument("--dbc", metavar="FILE", help="the DBC (default: the repository's, or $SEAMCTL_DBC)")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    p.set_defaults(func=run_cli)


def run_cli(args: Any) -> int:
    err = sys.stderr
    try:
        db = busmod.load_dbc(args.dbc)
    except busmod.DbcError as exc:
        print(f"seamctl decode: {exc}", file=err)
        return cliargs.EXIT_ENV
    try:
        msgs = busmod.parse_ids(db, args.messages or [], "--messages") or list(db.messages)
        label = read_messages(args.file).name      # a missing file or a directory: before any output
    except (busmod.FieldError, LogError) as exc:
        print(f"seamctl decode: {exc}", file=err)
        return cliargs.EXIT_USAGE
    try:
        with cliargs.atomic_output(args.output) as out:
            stats = decode_to_csv(args.file, db, out, messages=msgs, e2e=not args.no_e2e, fill=args.fill,
                                  check_crc=not args.no_crc_check, decode_choices=not args.no_decode_choices,
                                  report=err, max_reports=args.max_reports)
    except LogError as exc:
        print(f"seamctl decode: {exc}" + ("" if args.output == "-" else f" ({args.output} not written)"), file=err)
        return cliargs.EXIT_USAGE
    except BrokenPipeError:
        raise
    except OSError as exc:
        print(f"seamctl decode: -o {args.output}: {exc.strerror or exc}", file=err)
        return cliargs.EXIT_USAGE
    if not args.quiet:
        print(f"seamctl decode: {label}: {stats.summary()}", file=err)
    return cliargs.EXIT_FAILED if (args.strict and stats.bad_total) else cliargs.EXIT_OK
