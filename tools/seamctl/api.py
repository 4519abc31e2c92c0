"""The scripting API of seamctl: drive ``seamctl-controller`` over CAN FD.

::

    import seamctl

    with seamctl.connect("vcan0") as ctl:                 # socketcan, CAN FD
        ctl.reset()
        ctl.configure(model=2, vertices=0b11,
                      normals=[[0, -0.7071, 0.7071], [0, 0.7071, 0.7071]],
                      forces=[8, 8], approach_dir=[0, 0, -1], approach_speed=0.02,
                      travel_max=0.05, force_max=40, speed_max=0.05)
        ctl.arm();   ctl.wait_for(state="ARMED", timeout=30)
        ctl.start(); ctl.wait_for(state="CONTACT", timeout=60)
        ctl.set_motion(rates=[0, 0, 0, 0.01])              # Slide at 10 mm/s
        ctl.wait(5.0)                                      # raises ControllerFault on a fault
        ctl.set_motion(rates=[0, 0, 0, 0])
        ctl.stop();  ctl.wait_for(state="IDLE", timeout=30)
        print(ctl.status().forces)

Frames are encoded with cantools from the DBC (never a hard-coded layout),
each with its own alive counter and the E2E CRC (:class:`seamctl.bus.Encoder`);
a value outside its DBC range raises :class:`FieldError` naming the argument
and the signal (``configure(forces[0]): -1 is outside [0, 327.67] N
(TASK_FORCE.f1)``). The Controller is a ``can.Listener``: a ``can.Notifier``
(its own, or one it shares with loggers on the same bus) hands it CTRL_STATUS
and CTRL_MODEL (``connect`` sets receive filters for just those two IDs); it
checks their CRC and alive counter (a repeated counter is stale data and
dropped, like the controller does) and keeps the latest of each, decoded to
the signals' resolution.

Waiting (:meth:`Controller.wait_for`, :meth:`Controller.wait_until`,
:meth:`Controller.wait`, :meth:`Controller.stream`) looks only at statuses
the controller sent after this script's last frame (by their bus
timestamps), so a status that predates a command is never taken for its
answer. While waiting, a status in state FAULT raises
:class:`ControllerFault` carrying the reason name from the DBC's VAL_ table
(``TRAVEL_LIMIT``, ``ABORTED``, ...); running out of time raises
:class:`Timeout` saying what was awaited and what was last seen; a
controller that sends no CTRL_STATUS at all for ``heartbeat_timeout`` seconds
raises :class:`ControllerLost` (a Timeout).

Thread safety: one script thread drives a Controller; the Notifier's thread
only updates the latest status under a lock.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import can
from cantools.database.can import Database

from seamctl import bus as busmod
from seamctl import program as programmod
from seamctl import secoc
from seamctl.bus import BusError, FieldError, SeamctlError

__all__ = ["connect", "Controller", "Status", "ModelReport", "ControllerFault", "Timeout",
           "ControllerLost", "CommandError", "SeamctlError", "FieldError", "BusError",
           "LOCAL_COMPONENTS", "MOVING_STATES"]

#: Components of a local set-point (TASK_MOTION mode LOCAL), bit c = component c.
LOCAL_COMPONENTS = ("wx", "wy", "wz", "vx", "vy", "vz")
#: States in which TASK_CONFIG and TASK_NORMAL are refused.
MOVING_STATES = ("APPROACH", "CONTACT", "RETRACT")
_STATUS_IDS = ("CTRL_STATUS", "CTRL_MODEL")
#: seconds between two task heartbeats (TASK_CMD NONE) at most, while a task moves
KEEPALIVE_S = 0.25
NO_SEGMENT = 255  #: CTRL_STATUS.segment / CTRL_MODEL.program_error_segment: none


# ---- errors -------------------------------------------------------------------------


class ControllerFault(SeamctlError):
    """The controller latched a fault while a script waited.

    ``reason``: the DBC's name of CTRL_STATUS.fault (``"TRAVEL_LIMIT"``, ...);
    ``code``: its number; ``status``: the :class:`Status` that reported it;
    ``awaited``: what the script was waiting for."""

    def __init__(self, status: Status, awaited: str) -> None:
        self.reason = status.fault
        self.code = status.fault_code
        self.status = status
        self.awaited = awaited
        super().__init__(f"controller fault {status.fault} (code {status.fault_code}) while waiting for "
                         f"{awaited}; {status.describe()}; send reset() to clear it")


class Timeout(SeamctlError, TimeoutError):
    """Nothing satisfied a wait in time. ``awaited``: what was awaited;
    ``seconds``: the timeout; ``last``: the last Status seen (or None)."""

    def __init__(self, awaited: str, seconds: float, last: Status | None, detail: str = "") -> None:
        self.awaited = awaited
        self.seconds = seconds
        self.last = last
        seen = "no CTRL_STATUS received yet" if last is None else f"last CTRL_STATUS: {last.describe()}"
        super().__init__(f"timed out after {seconds:g} s waiting for {awaited}; {seen}"
                         + (f"; {detail}" if detail else ""))


class ControllerLost(Timeout):
    """No CTRL_STATUS arrived for the heartbeat timeout while waiting."""


class CommandError(SeamctlError):
    """A command that the controller would refuse in its current state."""


# ---- decoded reports ----------------------------------------------------------------------


@dataclass(frozen=True)
class Status:
    """One decoded CTRL_STATUS (names from the DBC's VAL_ tables)."""
    state: str                      #: IDLE, ARMED, APPROACH, CONTACT, RETRACT, FAULT
    state_code: int
    model: int                      #: active contact model: number of made contacts
    fault: str                      #: latched fault reason, NONE when none
    fault_code: int
    contacts: int                   #: bit k: contact slot k made
    forces: tuple[float, float, float]  #: identified contact forces of slots 0..2 (N)
    residual: float                 #: force-identification residual (N)
    cycle: int                      #: controller cycle counter
    rx_errors: int                  #: frames the controller rejected (CRC, length, range, counter)
    stale: int                      #: cycles with a missing or stale sensor frame
    late: int                       #: cycles that overran the budget
    exec_us: float                  #: execution time of the last cycle (us)
    travel: float                   #: approach travel (m)
    rx_dropped: int                 #: frames the kernel dropped for the controller's socket (SO_RXQ_OVFL), saturating
    rejects: int                    #: frames rejected for any reason since start or CLEAR_DIAG
    reject_id: int                  #: CAN ID of the last rejected frame
    reject_reason: str              #: NONE, LENGTH, CRC, RANGE, COUNTER, MAC, FRESHNESS
    reject_window: int              #: rejects within the controller's reject window
    reset_refused: str              #: the fault whose cause blocked the last RESET (NONE: not refused)
    counter: int                    #: the frame's alive counter
    timestamp: float                #: bus timestamp (s since the epoch)
    received: float                 #: time.monotonic() when the frame was received
    epoch: int = 0                  #: the controller's SecOC epoch (TASK_* frames are authenticated for it)
    segment: int | None = None      #: the program segment running (None: no program runs)
    segment_event: int = 0          #: the last segment transition (seamctl.program.describe_event; 0: none)

    @property
    def made(self) -> list[int]:
        """Slots whose contact is made."""
        return [k for k in range(3) if self.contacts >> k & 1]

    def age(self) -> float:
        """Seconds since this status was received."""
        return time.monotonic() - self.received

    def describe(self) -> str:
        """One line: state, fault, model, contacts, forces, counters."""
        return (f"state {self.state}, fault {self.fault}, model {self.model}, contacts 0b{self.contacts:03b}, "
                f"forces {self.forces[0]:.2f} {self.forces[1]:.2f} {self.forces[2]:.2f} N, "
                f"residual {self.residual:.2f} N, cycle {self.cycle}, rx_errors {self.rx_errors}, "
                f"stale {self.stale}, late {self.late}, rx_dropped {self.rx_dropped}, rejects {self.rejects} (last {self.reject_reason} "
                f"0x{self.reject_id:03X}, window {self.reject_window})"
                + (f", RESET refused: {self.reset_refused} holds" if self.reset_refused != "NONE" else "")
                + (f", segment {self.segment}" if self.segment is not None else "")
                + f" ({self.age():.2f} s ago)")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``made`` and ``age`` added)."""
        d = asdict(self)
        d["forces"] = list(self.forces)
        d["made"] = self.made
        d["age"] = round(self.age(), 3)
        return d


@dataclass(frozen=True)
class ModelReport:
    """One decoded CTRL_MODEL: the contact model as the controller sees it."""
    sigma: float                                    #: seam angle (rad)
    d1: float                                       #: signed distance of contact 1 from the seam (m)
    d2: float                                       #: distance of contact 2 from the seam (m)
    rates: tuple[float, ...]                        #: commanded twist in the model's basis (qd1..qd6)
    normals: tuple[tuple[float, float, float], ...]  #: estimated normals of slots 0..2, base frame
    setpoints: tuple[float, float, float]           #: force set-points of slots 0..2 (N)
    model_status: int                               #: 0, or the sc_status why the named model is degenerate (the general model runs)
    timestamp: float
    received: float
    program_error: str = "NONE"                     #: why the last ARM refused the program: the field (NONE: it did not)
    program_error_segment: int | None = None        #: its segment (None: the program as a whole, or no error)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["rates"] = list(self.rates)
        d["normals"] = [list(n) for n in self.normals]
        d["setpoints"] = list(self.setpoints)
        return d


# ---- the controller --------------------------------------------------------------------------


def _item(field: str, i: int) -> str:
    """``f(x)`` + 2 -> ``f(x[2])``; ``x`` -> ``x[2]``."""
    return f"{field[:-1]}[{i}])" if field.endswith(")") else f"{field}[{i}]"


def _vec(value: Any, n: int | None, field: str, *, allow_none: bool = False) -> list[Any]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise FieldError(field, f"expected a list of {n if n else 'some'} numbers, got {type(value).__name__}")
    seq = list(value)
    if n is not None and len(seq) != n:
        raise FieldError(field, f"expected {n} numbers, got {len(seq)}")
    out: list[Any] = []
    for i, v in enumerate(seq):
        if v is None and allow_none:
            out.append(None)
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise FieldError(_item(field, i), f"expected a number, got {type(v).__name__}") from None
        if not math.isfinite(float(v)):
            raise FieldError(_item(field, i), f"{v} is not a finite number")
        out.append(float(v))
    return out


def _unit(value: Any, field: str) -> list[float]:
    v = _vec(value, 3, field)
    norm = math.sqrt(sum(c * c for c in v))
    if norm < 1e-9:
        raise FieldError(field, "is zero: expected a direction")
    return [c / norm for c in v]


def _bits(value: Any, field: str, width: int) -> int:
    """A bit mask from an int or a list of bit indices / component names."""
    if isinstance(value, bool):
        raise FieldError(field, f"expected a bit mask, got {value!r}")
    if isinstance(value, int):
        if not 0 <= value < (1 << width):
            raise FieldError(field, f"0b{value:b} is outside 0..0b{'1' * width}")
        return value
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise FieldError(field, f"expected a bit mask or a list of indices, got {type(value).__name__}")
    mask = 0
    for item in value:
        if isinstance(item, str):
            if width != 6 or item.lower() not in LOCAL_COMPONENTS:
                raise FieldError(field, f"unknown component {item!r} (expected {', '.join(LOCAL_COMPONENTS)})")
            mask |= 1 << LOCAL_COMPONENTS.index(item.lower())
        elif isinstance(item, int) and not isinstance(item, bool) and 0 <= item < width:
            mask |= 1 << item
        else:
            raise FieldError(field, f"{item!r} is not an index 0..{width - 1}")
    return mask


#: seconds a frame waits for the controller's epoch (its first CTRL_STATUS) when heartbeat_timeout is None
EPOCH_WAIT_S = 60.0


class Controller(can.Listener):
    """A seamctl controller on a python-can bus (see the module doc), and a
    ``can.Listener``: it takes CTRL_STATUS and CTRL_MODEL from a
    ``can.Notifier``, which it shares with any other listener on the bus (a
    logger, a ``can.BufferedReader``); it never reads the bus itself.

    `bus`: an open python-can bus (CAN FD); `db`: the DBC (default: the
    repository's); `keys`: the key directory whose ``operator.key``
    authenticates every TASK_* frame (default ``$SEAMCTL_KEYS``; made by
    ``seamctl keygen DIR``; docs/security.md), for the epoch the controller
    announces in CTRL_STATUS (a frame sent before the first CTRL_STATUS waits
    for it up to `heartbeat_timeout`); `counter_start`: first alive counter of every TASK_* ID
    (default random per ID); `heartbeat_timeout`: seconds without any
    CTRL_STATUS after which a wait raises ControllerLost (None: never);
    `owns_bus`: close() shuts the bus down; `keepalive`: while a task moves
    (after START, and while CTRL_STATUS says APPROACH or CONTACT) a TASK_CMD
    NONE is sent whenever nothing was sent for this many seconds, the task
    heartbeat the controller's task_timeout_ms watches (None: never; the
    default, 0.25 s, is a fraction of the default timeout, docs/controller.md);
    `notifier`: ``"auto"`` (default)
    joins the Notifier already running on `bus` or starts one (then
    :attr:`notifier`, which close() stops; add loggers to it), a
    ``can.Notifier`` to join, or None: the caller hands the Controller to a
    Notifier itself (``can.Notifier(bus, [ctl, logger])``)."""

    def __init__(self, bus: can.BusABC, db: Database | None = None, *, counter_start: int | None = None,
                 heartbeat_timeout: float | None = 2.0, owns_bus: bool = True, channel: str = "",
                 notifier: can.Notifier | str | None = "auto", keepalive: float | None = KEEPALIVE_S,
                 keys: str | bool | None = None) -> None:
        if keepalive is not None and not (keepalive > 0):
            raise ValueError(f"Controller(keepalive): expected seconds > 0 or None, got {keepalive!r}")
        self.bus = bus
        self.db = db if db is not None else busmod.load_dbc()
        self.encoder = busmod.Encoder(self.db, counter_start)
        #: signs the TASK_* frames with the operator key (raises KeyFileError here when it cannot be read);
        #: None for a read-only Controller (keys=False: status, monitoring), whose send() refuses
        self.signer = None if keys is False else secoc.Signer(
            secoc.load_key(secoc.key_dir(keys if isinstance(keys, str) else None), "operator"), self.db)
        self.heartbeat_timeout = heartbeat_timeout
        self.channel = channel or str(getattr(bus, "channel_info", "") or "")
        self.owns_bus = owns_bus
        self._states = busmod.choices(self.db, "CTRL_STATUS", "state")
        self._faults = busmod.choices(self.db, "CTRL_STATUS", "fault")
        self._reject_reasons = busmod.choices(self.db, "CTRL_STATUS", "reject_reason")
        self._program_errors = busmod.choices(self.db, "CTRL_MODEL", "program_error")
        self._listeners: list[Callable[[Status], None]] = []
        self._start_sent = 0.0
        self._commands = {v: k for k, v in busmod.choices(self.db, "TASK_CMD", "command").items()}
        self._status_msg = self.db.get_message_by_name("CTRL_STATUS")
        self._model_msg = self.db.get_message_by_name("CTRL_MODEL")
        self._status_id = self._status_msg.frame_id
        self._model_id = self._model_msg.frame_id
        self._cond = threading.Condition()
        self._status: Status | None = None
        self._model: ModelReport | None = None
        self._seq = 0
        self._since = 0.0            # bus time of the last frame this script sent
        self._started = time.monotonic()
        self._counters = busmod.AliveCounters()
        #: frames rejected here, by kind (crc, length, classic, counter_repeated)
        self.rx_rejected: dict[str, int] = {}
        self.frames_sent = 0
        #: valid frames received per message name (CTRL_STATUS, CTRL_MODEL)
        self.frames_received: dict[str, int] = {"CTRL_STATUS": 0, "CTRL_MODEL": 0}
        self._closed = threading.Event()
        self._send_lock = threading.Lock()  # the keepalive thread sends too
        self._task_live = False             # START sent, no end of the task seen yet
        self.keepalive = keepalive
        #: TASK_CMD NONE heartbeats sent by the keepalive thread
        self.heartbeats_sent = 0
        self._keepalive_thread: threading.Thread | None = None
        self._rx_error: BaseException | None = None
        #: the can.Notifier that feeds this Controller (None: the caller's, not known here)
        self.notifier: can.Notifier | None = None
        self._owns_notifier = False
        if isinstance(notifier, str):
            if notifier != "auto":
                raise ValueError(f"Controller(notifier): expected 'auto', a can.Notifier or None, got {notifier!r}")
            running = [n for n in can.Notifier.find_instances(bus) if not n.stopped]
            if running:
                running[0].add_listener(self)
                self.notifier = running[0]
            else:
                self.notifier = can.Notifier(bus, [self], timeout=0.05)
                self._owns_notifier = True
        elif notifier is not None:
            notifier.add_listener(self)
            self.notifier = notifier
        if keepalive is not None:
            self._keepalive_thread = threading.Thread(target=self._keepalive_loop, name="seamctl-keepalive",
                                                      daemon=True)
            self._keepalive_thread.start()

    def _keepalive_loop(self) -> None:
        """The task heartbeat: TASK_CMD NONE while a task moves and the
        script has sent nothing for `keepalive` seconds. A daemon thread:
        it dies with the script, and then the controller stops the arm."""
        assert self.keepalive is not None
        period = self.keepalive
        while not self._closed.wait(period / 4.0):
            st = self._status
            moving = st is not None and st.state in ("APPROACH", "CONTACT")
            if st is not None and st.state in ("IDLE", "FAULT") and st.received > self._start_sent:
                self._task_live = False
            if not (moving or self._task_live) or time.time() - self._since < period:
                continue
            try:
                self.command("NONE")
                self.heartbeats_sent += 1
            except BusError:
                pass  # the next wait of the script reports the bus
    # ---- receiving (can.Listener) ----------------------------------------------------------

    def on_message_received(self, msg: can.Message) -> None:
        """Take a CTRL_STATUS or CTRL_MODEL frame (others are ignored); called
        by the Notifier's thread."""
        if self._closed.is_set() or msg.arbitration_id not in (self._status_id, self._model_id):
            return
        self._take(msg)

    def on_error(self, exc: Exception) -> None:
        """The bus failed in the Notifier's thread: the waits raise BusError;
        a Notifier this Controller started is stopped (no busy retry loop)."""
        if self._closed.is_set():
            return
        with self._cond:
            self._rx_error = exc
            self._cond.notify_all()
        if self._owns_notifier and self.notifier is not None:
            threading.Thread(target=self.notifier.stop, name="seamctl-notifier-stop", daemon=True).start()

    def _notifier_stopping(self) -> bool:
        """Whether a Notifier feeding this Controller is being stopped (it
        calls ``stop()`` on every listener)."""
        return any(n.stopped and any(lst is self for lst in n.listeners)
                   for n in can.Notifier.find_instances(self.bus))

    def _take(self, msg: can.Message) -> None:
        err = busmod.frame_error(self.db, msg)
        if err is not None:
            self.rx_rejected[err[0]] = self.rx_rejected.get(err[0], 0) + 1
            return
        sig = busmod.decode_frame(self._status_msg if msg.arbitration_id == self._status_id else self._model_msg,
                                  msg.data)
        verdict, _ = self._counters.check(msg.arbitration_id, int(sig["counter"]))
        if verdict == "REPEATED":
            self.rx_rejected["counter_repeated"] = self.rx_rejected.get("counter_repeated", 0) + 1
            return
        now_wall = time.time()
        ts = float(msg.timestamp) if msg.timestamp and abs(msg.timestamp - now_wall) < 5.0 else now_wall
        recv = time.monotonic()
        if msg.arbitration_id == self._status_id:
            state, fault = int(sig["state"]), int(sig["fault"])
            st = Status(
                state=self._states.get(state, f"?{state}"), state_code=state, model=int(sig["model"]),
                fault=self._faults.get(fault, f"?{fault}"), fault_code=fault, contacts=int(sig["contacts"]),
                forces=(float(sig["f1"]), float(sig["f2"]), float(sig["f3"])), residual=float(sig["residual"]),
                cycle=int(sig["cycle"]), rx_errors=int(sig["rx_errors"]), stale=int(sig["stale"]),
                late=int(sig["late"]), exec_us=float(sig["exec_us"]), travel=float(sig["travel"]),
                rx_dropped=int(sig["rx_dropped"]),
                rejects=int(sig["rejects"]), reject_id=int(sig["reject_id"]),
                reject_reason=self._reject_reasons.get(int(sig["reject_reason"]), f"?{int(sig['reject_reason'])}"),
                reject_window=int(sig["reject_window"]),
                reset_refused=self._faults.get(int(sig["reset_refused"]), f"?{int(sig['reset_refused'])}"),
                counter=int(sig["counter"]), timestamp=ts, received=recv, epoch=int(sig["epoch"]),
                segment=None if int(sig["segment"]) == NO_SEGMENT else int(sig["segment"]),
                segment_event=int(sig["segment_event"]))
            with self._cond:
                listeners = list(self._listeners)
                if self.signer is not None:
                    if self.signer.epoch != st.epoch:
                        self.signer.epoch = st.epoch
                    # a script started after another continues above what the controller accepted
                    # (at_least: under the signer's lock, or a send on another thread could be undone)
                    self.signer.at_least(int(sig["task_fv"]))
                self._status = st
                self._seq += 1
                self.frames_received["CTRL_STATUS"] += 1
                self._cond.notify_all()
            for fn in listeners:
                fn(st)
        else:
            rep = ModelReport(
                sigma=float(sig["sigma"]), d1=float(sig["d1"]), d2=float(sig["d2"]),
                rates=tuple(float(sig[f"qd{i}"]) for i in range(1, 7)),
                normals=tuple((float(sig[f"n{k}x"]), float(sig[f"n{k}y"]), float(sig[f"n{k}z"])) for k in (1, 2, 3)),
                setpoints=(float(sig["fsp1"]), float(sig["fsp2"]), float(sig["fsp3"])),
                model_status=int(sig["model_status"]), timestamp=ts, received=recv,
                program_error=self._program_errors.get(int(sig["program_error"]), f"?{int(sig['program_error'])}"),
                program_error_segment=(None if int(sig["program_error"]) == 0
                                       or int(sig["program_error_segment"]) == NO_SEGMENT
                                       else int(sig["program_error_segment"])))
            with self._cond:
                self._model = rep
                self.frames_received["CTRL_MODEL"] += 1
                self._cond.notify_all()

    def add_status_listener(self, fn: Callable[[Status], None]) -> None:
        """Call `fn` with every CTRL_STATUS as it arrives (on the receive
        thread: keep it short; an exception it raises ends the reception
        like a bus error, and the next wait raises it)."""
        with self._cond:
            self._listeners.append(fn)

    def remove_status_listener(self, fn: Callable[[Status], None]) -> None:
        """Stop calling `fn` (added by add_status_listener); unknown: nothing happens."""
        with self._cond:
            if fn in self._listeners:
                self._listeners.remove(fn)

    # ---- sending ----------------------------------------------------------------------------

    def send(self, message: str, fields: Mapping[str, str] | None = None, **signals: Any) -> can.Message:
        """Encode (from the DBC, range-checked, counter and CRC) and send one
        frame; `fields` maps signal names to argument names for errors."""
        if self._closed.is_set():
            raise BusError("the controller connection is closed")
        with self._send_lock:
            if self.signer is None:
                raise SeamctlError("this Controller is read-only (keys=False): it sends nothing")
            msg = self.encoder.encode(message, fields, **signals)
            if self.signer.epoch is None:
                # a controller reports only when it steps: without sensor data that is once per
                # its --timeout-us, so a caller without a heartbeat timeout waits longer
                wait = self.heartbeat_timeout if self.heartbeat_timeout is not None else EPOCH_WAIT_S
                with self._cond:
                    self._cond.wait_for(lambda: self.signer.epoch is not None or self._rx_error is not None, wait)
                    self._raise_rx_error()
                if self.signer.epoch is None:
                    raise Timeout("a first CTRL_STATUS (its epoch authenticates the TASK_* frames)", wait, None,
                                  self._silence_hint())
            msg.data = bytearray(self.signer.sign(msg.arbitration_id, msg.data))
            self._transmit(msg)
        return msg

    def _transmit(self, msg: can.Message) -> None:
        self._since = time.time()
        try:
            self.bus.send(msg, timeout=0.5)
        except can.CanError as exc:
            raise BusError(f"{self.channel or 'bus'}: cannot send "
                           f"{busmod.message_label(self.db, msg.arbitration_id)}: {exc}") from exc
        self.frames_sent += 1

    def command(self, name: str, arg: int = 0) -> None:
        """Send TASK_CMD `name` (a DBC command name: ARM, START, STOP, ABORT,
        RESET, RETRACT, CLEAR_DIAG, PROGRAM, NONE) with argument `arg`."""
        code = busmod.choice_code(self.db, "TASK_CMD", "command", name)
        self.send("TASK_CMD", {"arg": "arg"}, command=code, arg=arg)

    def arm(self) -> None:
        """TASK_CMD ARM: validate the task, tare the sensor, then ARMED."""
        self.command("ARM")

    def start(self) -> None:
        """TASK_CMD START: APPROACH (CONTACT for model 0); during the tare it runs after it."""
        self._start_sent = time.monotonic()
        self._task_live = True
        self.command("START")

    def stop(self) -> None:
        """TASK_CMD STOP: from APPROACH/CONTACT retract, then IDLE; ARMED to IDLE.

        ``can.Notifier.stop()`` calls ``stop()`` on each of its listeners: called
        so, while the Notifier feeding this Controller stops, it sends nothing
        and the Controller stops listening (a wait then raises BusError)."""
        if self._notifier_stopping():
            with self._cond:
                if self._rx_error is None:
                    self._rx_error = RuntimeError("the can.Notifier feeding this Controller was stopped")
                self._cond.notify_all()
            return
        self.command("STOP")

    def retract(self) -> None:
        """TASK_CMD RETRACT: retract from APPROACH/CONTACT, then IDLE."""
        self.command("RETRACT")

    def abort(self) -> None:
        """TASK_CMD ABORT: stop at once, latched fault ABORTED."""
        self.command("ABORT")

    def reset(self) -> None:
        """TASK_CMD RESET: FAULT (or IDLE/ARMED) to IDLE, clearing the fault
        once its cause is gone (else the controller refuses:
        Status.reset_refused names the fault). The counters stay."""
        self.command("RESET")

    def clear_diag(self) -> None:
        """TASK_CMD CLEAR_DIAG: clear the controller's diagnostic counters
        (rx_errors, stale, late, rejects), which RESET keeps."""
        self.command("CLEAR_DIAG")

    def _refuse_if_moving(self, what: str) -> None:
        st = self._status
        if st is not None and st.timestamp >= self._since and st.state in MOVING_STATES and st.age() < 1.0:
            raise CommandError(f"{what}: the controller is in {st.state}; it takes TASK_CONFIG and TASK_NORMAL "
                               "only in IDLE, ARMED or FAULT: stop() and wait_for(state='IDLE') first")

    def configure(self, model: int, vertices: int | Iterable[int] | None = None, base_i: int = 0,
                  normals: Sequence[Sequence[float]] = (), forces: Sequence[float] | None = None,
                  approach_dir: Sequence[float] | None = None, approach_speed: float = 0.01,
                  travel_max: float = 0.05, force_max: float = 40.0, speed_max: float = 0.05,
                  motion_mode: int | str = "BASIS_RATES") -> list[can.Message]:
        """Send the task: TASK_CONFIG, one TASK_NORMAL per slot, and TASK_FORCE
        (when `forces` is given), in that order (a TASK_CONFIG clears the motion
        specification). Every value is checked before the first frame goes out.

        `model`: expected contacts 0..3; `vertices`: bit mask (``0b11``) or
        list of tool vertex indices, one per contact (default: vertices
        0..model-1), slot k = the k-th vertex in vertex order; `normals`: one
        outward normal per slot (base frame; normalised here);
        `forces`: set-points of slots 0..2 (N, >= 0; missing slots 0);
        `approach_dir`: unit direction of the guarded approach (base frame;
        normalised; required for model >= 1); speeds in m/s, travel in m,
        force in N; `motion_mode`: BASIS_RATES, LOCAL or DISTANCES (name or
        code). Returns the frames sent. Raises FieldError naming the argument,
        CommandError while the controller moves."""
        db = self.db
        cfg_sig = db.get_message_by_name("TASK_CONFIG").get_signal_by_name("model")
        if isinstance(model, bool) or not isinstance(model, int) or not (cfg_sig.minimum <= model <= cfg_sig.maximum):
            raise FieldError("configure(model)", f"expected the number of contacts "
                             f"{cfg_sig.minimum:g}..{cfg_sig.maximum:g}, got {model!r}")
        if vertices is None:
            mask = (1 << model) - 1
        else:
            mask = _bits(vertices, "configure(vertices)", 8)
        slot_vertex = [v for v in range(8) if mask >> v & 1]
        if len(slot_vertex) != model:
            raise FieldError("configure(vertices)", f"0b{mask:b} selects {len(slot_vertex)} vertices, "
                             f"model is {model}: one vertex per expected contact")
        normals = list(normals)
        if len(normals) != model:
            raise FieldError("configure(normals)", f"expected {model} normals (one per contact slot), got {len(normals)}")
        units = [_unit(n, f"configure(normals[{k}])") for k, n in enumerate(normals)]
        if approach_dir is None:
            if model >= 1:
                raise FieldError("configure(approach_dir)", "required for model >= 1 (the guarded approach direction)")
            approach = [0.0, 0.0, 0.0]
        else:
            approach = _unit(approach_dir, "configure(approach_dir)")
        mode = busmod.choice_code(db, "TASK_CONFIG", "motion_mode", motion_mode) if not isinstance(motion_mode, int) \
            else motion_mode
        config = dict(model=model, vertices=mask, base_i=base_i, motion_mode=mode, approach_speed=approach_speed,
                      approach_x=approach[0], approach_y=approach[1], approach_z=approach[2],
                      travel_max=travel_max, force_max=force_max, speed_max=speed_max)
        cfg_fields = {k: f"configure({k})" for k in config}
        cfg_fields.update(approach_x="configure(approach_dir[0])", approach_y="configure(approach_dir[1])",
                          approach_z="configure(approach_dir[2])")
        frames: list[tuple[str, dict[str, Any], dict[str, str]]] = [("TASK_CONFIG", config, cfg_fields)]
        for k, (v, n) in enumerate(zip(slot_vertex, units)):
            frames.append(("TASK_NORMAL", dict(slot=k, vertex=v, nx=n[0], ny=n[1], nz=n[2]),
                           {"nx": f"configure(normals[{k}][0])", "ny": f"configure(normals[{k}][1])",
                            "nz": f"configure(normals[{k}][2])", "slot": "configure(model)",
                            "vertex": "configure(vertices)"}))
        if forces is not None:
            f = _vec(forces, None, "configure(forces)")
            if len(f) > 3:
                raise FieldError("configure(forces)", f"expected at most 3 set-points, got {len(f)}")
            f += [0.0] * (3 - len(f))
            frames.append(("TASK_FORCE", dict(f1=f[0], f2=f[1], f3=f[2]),
                           {f"f{i + 1}": f"configure(forces[{i}])" for i in range(3)}))
        for name, values, fields in frames:         # check everything before sending anything
            self.encoder.check_values(name, values, fields)
        self._refuse_if_moving("configure")
        return [self.send(name, fields, **values) for name, values, fields in frames]

    def set_forces(self, forces: Sequence[float]) -> can.Message:
        """TASK_FORCE: set-points of slots 0..2 (N, >= 0); taken at any time."""
        f = _vec(forces, None, "set_forces(forces)")
        if len(f) > 3:
            raise FieldError("set_forces(forces)", f"expected at most 3 set-points, got {len(f)}")
        f += [0.0] * (3 - len(f))
        return self.send("TASK_FORCE", {f"f{i + 1}": f"set_forces(forces[{i}])" for i in range(3)},
                         f1=f[0], f2=f[1], f3=f[2])

    def _motion(self, mode: str, values: Sequence[float | None], mask: int | Iterable[Any] | None,
                slot: int, where: str) -> can.Message:
        vals = _vec(values, None, where, allow_none=True)
        if len(vals) > 6:
            raise FieldError(where, f"expected at most 6 values, got {len(vals)}")
        if mask is None:
            m = sum(1 << c for c, v in enumerate(vals) if v is not None)
        else:
            m = _bits(mask, f"{where.split('(')[0]}(mask)", 6)
        vals = [0.0 if v is None else v for v in vals] + [0.0] * (6 - len(vals))
        code = busmod.choice_code(self.db, "TASK_MOTION", "mode", mode)
        fields = {f"v{c + 1}": _item(where, c) for c in range(6)}
        fields["slot"] = f"{where.split('(')[0]}(slot)"
        return self.send("TASK_MOTION", fields, mode=code, slot=slot, mask=m,
                         **{f"v{c + 1}": vals[c] for c in range(6)})

    def set_motion(self, rates: Sequence[float | None], mask: int | Iterable[int] | None = None) -> can.Message:
        """TASK_MOTION BASIS_RATES: coordinates of the twist in the active
        model's basis (e.g. [Roll, Pitch, Yaw, Slide, Slip] for two contacts,
        Slip being the rotation about the line through both contacts; m/s or
        rad/s by column; a non-zero value beyond the model's columns is a
        COMMAND fault). A None entry (or a bit clear in `mask`) is a
        don't-care; by default the mask has a bit for every given value."""
        return self._motion("BASIS_RATES", rates, mask, 0, "set_motion(rates)")

    def set_local(self, slot: int, mask: int | Iterable[Any] | None,
                  values: Sequence[float | None] | Mapping[str, float]) -> can.Message:
        """TASK_MOTION LOCAL: set-points ``[wx wy wz vx vy vz]`` in the task
        frame of contact `slot`; `mask`: bit c (or component names like
        ``["vx", "wz"]``) marks the specified components (None: the non-None
        values); `values`: six numbers or a mapping component -> value."""
        if isinstance(values, Mapping):
            vals: list[float | None] = [None] * 6
            for key, v in values.items():
                if str(key).lower() not in LOCAL_COMPONENTS:
                    raise FieldError("set_local(values)", f"unknown component {key!r} "
                                     f"(expected {', '.join(LOCAL_COMPONENTS)})")
                vals[LOCAL_COMPONENTS.index(str(key).lower())] = v
            values = vals
        return self._motion("LOCAL", values, mask, slot, "set_local(values)")

    def load_program(self, segments: Sequence[programmod.Segment | Mapping[str, Any]]) -> list[can.Message]:
        """A task program (seamctl.program): per segment TASK_SEGMENT and its
        TASK_MOTION, then TASK_CMD PROGRAM with their count. Every field is
        checked before anything is sent; send it after configure() (a new
        TASK_CONFIG clears the program) and before arm(), which checks it
        on the controller (a refusal is a CONFIG fault, and
        ModelReport.program_error names the field). Not while moving."""
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Sequence):
            raise FieldError("load_program(segments)", "expected a list of segments")
        segs = [programmod.segment(s, f"load_program(segments[{i}])") for i, s in enumerate(segments)]
        frames = programmod.frames(self.db, segs, "load_program(segments)")
        for name, fields, values in frames:
            self.encoder.check_values(name, values, fields)
        self._refuse_if_moving("load_program")
        sent = [self.send(name, fields, **values) for name, fields, values in frames]
        self.command("PROGRAM", len(segs))
        return sent

    def clear_program(self) -> None:
        """TASK_CMD PROGRAM 0: the next task runs without a program."""
        self._refuse_if_moving("clear_program")
        self.command("PROGRAM", 0)

    def set_distances(self, targets: Sequence[float | None], mask: int | Iterable[int] | None = None) -> can.Message:
        """TASK_MOTION DISTANCES: position-level distance targets (m) of the
        two- or three-point model; None entries (or clear mask bits) are
        don't-cares."""
        return self._motion("DISTANCES", targets, mask, 0, "set_distances(targets)")

    # ---- the latest reports -----------------------------------------------------------------

    def status(self, timeout: float = 1.0) -> Status:
        """The latest CTRL_STATUS, waiting up to `timeout` s for the first one
        (Timeout if none comes)."""
        with self._cond:
            if self._status is None:
                self._cond.wait_for(lambda: self._status is not None or self._rx_error is not None, timeout)
            self._raise_rx_error()
            if self._status is None:
                raise Timeout("a first CTRL_STATUS", timeout, None, self._silence_hint())
            return self._status

    def model_report(self, timeout: float = 1.0) -> ModelReport:
        """The latest CTRL_MODEL (Timeout if none within `timeout` s)."""
        with self._cond:
            if self._model is None:
                self._cond.wait_for(lambda: self._model is not None or self._rx_error is not None, timeout)
            self._raise_rx_error()
            if self._model is None:
                raise Timeout("a first CTRL_MODEL", timeout, self._status, self._silence_hint())
            return self._model

    @property
    def latest(self) -> Status | None:
        """The latest CTRL_STATUS or None (never waits)."""
        return self._status

    @property
    def latest_model(self) -> ModelReport | None:
        """The latest CTRL_MODEL or None (never waits)."""
        return self._model

    def _raise_rx_error(self) -> None:
        if self._rx_error is not None:
            raise BusError(f"{self.channel or 'bus'}: receiving failed: {self._rx_error}") from self._rx_error

    def _silence_hint(self) -> str:
        return f"is seamctl-controller running on {self.channel or 'this bus'}?"

    # ---- waiting ------------------------------------------------------------------------------

    def wait_until(self, predicate: Callable[[Status], bool], timeout: float = 10.0, what: str = "a condition",
                   *, raise_on_fault: bool = True, since: float | None = None,
                   heartbeat_from: float | None = None) -> Status:
        """Wait until a CTRL_STATUS sent after this script's last frame (or
        after bus time `since`) satisfies `predicate`; return it. A FAULT
        status that does not satisfy the predicate raises ControllerFault
        (unless `raise_on_fault` is false); Timeout after `timeout` s;
        ControllerLost when no status at all came for heartbeat_timeout s
        (counted from the later of the last status and `heartbeat_from`, a
        time.monotonic() value, default: now)."""
        since = self._since if since is None else since
        start = time.monotonic()
        quiet_from = start if heartbeat_from is None else heartbeat_from
        deadline = start + timeout
        seen = -1
        with self._cond:
            while True:
                self._raise_rx_error()
                st = self._status
                if st is not None and self._seq != seen and st.timestamp >= since:
                    seen = self._seq
                    if predicate(st):
                        return st
                    if raise_on_fault and st.state == "FAULT":
                        raise ControllerFault(st, what)
                now = time.monotonic()
                if self.heartbeat_timeout is not None:
                    last = st.received if st is not None else self._started
                    silent = now - max(last, quiet_from)
                    if silent > self.heartbeat_timeout and now < deadline:
                        raise ControllerLost(what, timeout, st, f"no CTRL_STATUS for {silent:.1f} s; "
                                             + self._silence_hint())
                if now >= deadline:
                    raise Timeout(what, timeout, st, "" if st is not None else self._silence_hint())
                step = deadline - now
                if self.heartbeat_timeout is not None:
                    step = min(step, 0.1)
                self._cond.wait(step)

    def wait_for(self, state: str | None = None, *, model: int | None = None, contacts: int | None = None,
                 timeout: float = 10.0) -> Status:
        """Wait for a status with this `state` (a DBC name: IDLE, ARMED,
        APPROACH, CONTACT, RETRACT, FAULT), active `model` and `contacts`
        bits (each if given); see :meth:`wait_until`."""
        conds: list[str] = []
        if state is not None:
            name = str(state).upper()
            if name not in self._states.values():
                raise FieldError("wait_for(state)", f"{state!r} is not one of {', '.join(self._states.values())}")
            conds.append(f"state {name}")
        else:
            name = None
        if model is not None:
            conds.append(f"model {model}")
        if contacts is not None:
            conds.append(f"contacts 0b{contacts:03b}")
        if not conds:
            raise FieldError("wait_for", "give a state, a model or contacts to wait for")

        def pred(st: Status) -> bool:
            return ((name is None or st.state == name) and (model is None or st.model == model)
                    and (contacts is None or st.contacts == contacts))
        return self.wait_until(pred, timeout, " and ".join(conds), raise_on_fault=name != "FAULT")

    def wait(self, seconds: float, *, progress: Callable[[float, Status | None], None] | None = None,
             every: float = 1.0) -> Status | None:
        """Let `seconds` pass while watching the controller: a FAULT status
        (sent after this script's last frame) raises ControllerFault, a silent
        controller ControllerLost. `progress(elapsed, status)` is called every
        `every` s. Returns the latest status."""
        start = time.monotonic()
        end = start + seconds
        since = self._since
        next_progress = start + every
        what = f"{seconds:g} s to pass"
        while True:
            now = time.monotonic()
            if now >= end:
                return self._status
            step = min(end - now, 0.05)
            try:
                self.wait_until(lambda st: False, step, what, since=since, heartbeat_from=start)
            except ControllerLost:
                raise
            except Timeout:
                pass
            if progress is not None and time.monotonic() >= next_progress:
                progress(time.monotonic() - start, self._status)
                next_progress += every

    def stream(self, setpoints: Iterable[Any], rate_hz: float = 50.0, *, mode: str = "BASIS_RATES",
               slot: int = 0, mask: int | Iterable[Any] | None = None, zero_at_end: bool | None = None) -> int:
        """Send TASK_MOTION set-points from `setpoints` (any iterable, e.g. a
        generator) at `rate_hz` (absolute deadlines; at most 1000 Hz, the bus
        budget plans for 100 Hz). Each item is a list of values for `mode`
        (BASIS_RATES, LOCAL with `slot`, DISTANCES) or a mapping of
        set_local-style component values. A fault while streaming raises
        ControllerFault. When the iterable ends, rates (and local set-points)
        are set to zero unless `zero_at_end` is False (default: True for rates
        and LOCAL, False for DISTANCES). Returns the number of frames sent."""
        if not (isinstance(rate_hz, (int, float)) and 0 < rate_hz <= 1000):
            raise FieldError("stream(rate_hz)", f"expected 0 < rate_hz <= 1000, got {rate_hz!r}")
        mode_name = busmod.choices(self.db, "TASK_MOTION", "mode")[busmod.choice_code(self.db, "TASK_MOTION",
                                                                                         "mode", mode)]
        if zero_at_end is None:
            zero_at_end = mode_name != "DISTANCES"
        period = 1.0 / rate_hz
        since = time.time()
        t_next = started = time.monotonic()
        sent = 0
        last_mask: int | None = None
        try:
            for item in setpoints:
                if isinstance(item, Mapping):
                    frame = self.set_local(slot, mask, item) if mode_name == "LOCAL" else \
                        self._motion(mode_name, [item.get(f"v{c + 1}") for c in range(6)], mask, slot, "stream(item)")
                else:
                    frame = self._motion(mode_name, item, mask, slot, "stream(item)")
                last_mask = int(self.db.decode_message(frame.arbitration_id, frame.data)["mask"])
                sent += 1
                t_next += period
                while True:
                    now = time.monotonic()
                    if now >= t_next:
                        break
                    try:
                        self.wait_until(lambda st: False, t_next - now, "the set-point stream", since=since,
                                        heartbeat_from=started)
                    except ControllerLost:
                        raise
                    except Timeout:
                        pass
                if time.monotonic() - t_next > 5 * period:   # fell behind (a slow machine): do not burst
                    t_next = time.monotonic()
        finally:
            if zero_at_end and last_mask is not None:
                self._motion(mode_name, [0.0] * 6, last_mask, slot, "stream(zero)")
        return sent

    # ---- life cycle --------------------------------------------------------------------------

    def close(self) -> None:
        """Leave the Notifier (and stop it when this Controller started it);
        shut the bus down when this object owns it."""
        if self._closed.is_set():
            return
        self._closed.set()
        if self._keepalive_thread is not None and self._keepalive_thread is not threading.current_thread():
            self._keepalive_thread.join(timeout=1.0)
        if self.notifier is not None:
            try:
                self.notifier.remove_listener(self)
            except ValueError:
                pass
            if self._owns_notifier:
                self.notifier.stop(timeout=1.0)
        if self.owns_bus:
            self.bus.shutdown()

    def __enter__(self) -> Controller:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        st = self._status
        return f"<seamctl.Controller on {self.channel or self.bus!r}: {st.state if st else 'no status yet'}>"


def connect(channel: str | None = None, interface: str | None = None, *, dbc: str | None = None,
            counter_start: int | None = None, heartbeat_timeout: float | None = 2.0,
            keepalive: float | None = KEEPALIVE_S, keys: str | bool | None = None,
            **bus_kwargs: Any) -> Controller:
    """Open `channel` on `interface` (python-can's configuration where None:
    ``CAN_INTERFACE``, ``CAN_CHANNEL``, ``~/.canrc``; else socketcan vcan0,
    by interface name, CAN FD; ``virtual`` is python-can's in-process bus)
    with receive filters for CTRL_STATUS and CTRL_MODEL and return a
    :class:`Controller` that owns the bus and the Notifier reading it (use it
    as a context manager; add loggers with ``ctl.notifier.add_listener``).
    Raises BusError naming the interface and the reason."""
    if keepalive is not None and not (keepalive > 0):
        raise ValueError(f"connect(keepalive): expected seconds > 0 or None, got {keepalive!r}")
    db = busmod.load_dbc(dbc)
    key: str | bool = False if keys is False else str(secoc.key_dir(keys if isinstance(keys, str) else None))
    if key is not False:
        secoc.load_key(key, "operator")  # refused before the bus is opened
    filters = [{"can_id": db.get_message_by_name(n).frame_id, "can_mask": 0x7FF, "extended": False}
               for n in _STATUS_IDS]
    cfg = busmod.resolve_bus(channel, interface, **bus_kwargs)
    bus = busmod.open_bus(can_filters=filters, **cfg)
    try:
        return Controller(bus, db, counter_start=counter_start, heartbeat_timeout=heartbeat_timeout,
                          owns_bus=True, channel=cfg["channel"], keepalive=keepalive, keys=key)
    except BaseException:
        bus.shutdown()
        raise
