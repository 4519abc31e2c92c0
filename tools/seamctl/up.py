"""``seamctl up``: the closed loop in one command.

Brings up vcan0 (natively, or by running itself again inside
``tools/vbus/vbus``, which gives the command a vcan0 in a QEMU microVM where
the kernel has no SocketCAN), starts a bus logger (candump ``-L`` or
``seamctl log``), ``seamctl-controller`` and ``seamctl-sim`` (lockstep),
waits until each is ready (the controller's first CTRL_STATUS on the bus,
then the simulator's first JOINT_STATE), runs a task file or a Python script
with the engine of ``seamctl run`` (:func:`seamctl.run.run_on`) or holds the
bus until SIGINT/SIGTERM, stops everything (SIGTERM, a bounded wait, then
SIGKILL) and says where the logs are.

The defaults are those of the acceptance tests (tests/integration), which
hold in the ~10x slower microVM: controller ``--timeout-us 500000``,
simulator ``--cmd-timeout-ms 500``, ``--heartbeat 10``.
"""

from __future__ import annotations

import _thread
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

from seamctl import bus as busmod
from seamctl import cliargs
from seamctl import procs
from seamctl import run as runmod
from seamctl import secoc

__all__ = ["UpError", "Plan", "resolve", "add_parser", "run_cli", "CTRL_TIMEOUT_US", "SIM_CMD_TIMEOUT_MS",
           "HEARTBEAT_S", "READY_TIMEOUT_S", "STOP_TIMEOUT_S"]

PROG = "seamctl up"
#: The defaults of tests/integration (tools/demo/task.py's plan uses the same simulator timeout).
CTRL_TIMEOUT_US = 500000
SIM_CMD_TIMEOUT_MS = 500
HEARTBEAT_S = 10.0
READY_TIMEOUT_S = 120.0
STOP_TIMEOUT_S = 20.0
SCENES = procs.REPO / "sim/scenes"
CONFIGS = procs.REPO / "config"
EXAMPLES = procs.REPO / "tools/examples"
#: ``--task`` without a file: the scene's example task.
EXAMPLE_TASK = "<example>"
#: The files of a log directory, removed before a run so that none is left from an older one.
LOG_FILES = ("bus.log", "truth.jsonl", "controller.txt", "sim.txt", "logger.txt", "up.json")


class UpError(busmod.SeamctlError):
    """A launch that cannot go on; ``code`` is its exit status (cliargs)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


@dataclass
class Plan:
    """Everything one launch needs, resolved to absolute paths."""
    name: str
    scene: str
    config: str
    task: str | None
    logdir: str
    channel: str = "vcan0"
    sim: str = str(procs.SIM)
    ctrl: str = str(procs.CTRL)
    logger: str = "auto"
    timeout_us: int = CTRL_TIMEOUT_US
    cmd_timeout_ms: int = SIM_CMD_TIMEOUT_MS
    heartbeat: float = HEARTBEAT_S
    ready_timeout: float = READY_TIMEOUT_S
    stop_timeout: float = STOP_TIMEOUT_S
    duration: float | None = None
    progress: float = 1.0
    on_interrupt: str = "abort"
    quiet: bool = False
    extra: list[str] = field(default_factory=list)
    keys: str = ""


def _names(d: Path, suffix: str) -> str:
    return ", ".join(sorted(p.stem for p in d.glob(f"*{suffix}"))) or "none"


def _file(text: str, what: str) -> str:
    p = Path(text)
    if p.is_dir():
        raise UpError(f"{what} {text}: is a directory", cliargs.EXIT_USAGE)
    if not p.is_file():
        raise UpError(f"{what} {text}: no such file", cliargs.EXIT_USAGE)
    return str(p.resolve())


def resolve(args: argparse.Namespace) -> Plan:
    """The Plan of the command line: SCENE is a name (``sim/scenes/NAME.scene``)
    or a path; the configuration defaults to ``config/NAME.conf``, ``--task``
    without a file to ``tools/examples/NAME.task``; the log directory to
    ``build/up/NAME``. Raises UpError (exit 2 for bad input, 1 for missing
    programs)."""
    scene_arg: str = args.scene
    if "/" in scene_arg or scene_arg.endswith(".scene"):
        scene = _file(scene_arg, "scene")
    else:
        p = SCENES / f"{scene_arg}.scene"
        if not p.is_file():
            raise UpError(f"unknown scene {scene_arg!r} (sim/scenes has: {_names(SCENES, '.scene')}; "
                          "or give a path to a .scene file)", cliargs.EXIT_USAGE)
        scene = str(p)
    name = Path(scene).stem
    if args.config is not None:
        config = _file(args.config, "--config")
    else:
        p = CONFIGS / f"{name}.conf"
        if not p.is_file():
            raise UpError(f"no config/{name}.conf for scene {name!r}: give --config FILE", cliargs.EXIT_USAGE)
        config = str(p)
    task: str | None = None
    if args.task == EXAMPLE_TASK:
        p = EXAMPLES / f"{name}.task"
        if not p.is_file():
            raise UpError(f"--task: no tools/examples/{name}.task for scene {name!r} (examples: "
                          f"{_names(EXAMPLES, '.task')}): give --task FILE", cliargs.EXIT_USAGE)
        task = str(p)
    elif args.task is not None:
        task = _file(args.task, "--task")
    if task is not None and args.duration is not None:
        raise UpError("--duration: only without --task (a task ends by itself)", cliargs.EXIT_USAGE)
    extra = list(getattr(args, "args", None) or [])
    if extra and extra[0] == "--":
        extra = extra[1:]
    if extra and (task is None or not task.endswith(".py")):
        raise UpError(f"arguments after -- go to a Python --task script, not here: {' '.join(extra)}",
                      cliargs.EXIT_USAGE)
    logdir = Path(args.logdir) if args.logdir else procs.REPO / "build/up" / name
    for prog, what in ((args.sim, "--sim"), (args.ctrl, "--ctrl")):
        if not (Path(prog).is_file() and os.access(prog, os.X_OK)):
            hint = ": run make" if prog in (str(procs.SIM), str(procs.CTRL)) else ""
            raise UpError(f"{what} {prog}: no such program{hint}", cliargs.EXIT_ENV)
    try:
        # a development checkout's launcher: without --keys or SEAMCTL_KEYS, the checkout's build/keys
        keys = secoc.key_dir(args.keys) if args.keys or os.environ.get(secoc.ENV) else \
            secoc.dev_keys(procs.REPO / "build")
        for k in ("operator", "drive"):   # sensor.key only where the sensor streams are authenticated
            secoc.load_key(keys, k)
    except secoc.KeyFileError as exc:
        raise UpError(str(exc), cliargs.EXIT_USAGE) from None
    logger = args.logger
    if logger == "auto":
        logger = "candump" if shutil.which("candump") else "seamctl"
    elif logger == "candump" and not shutil.which("candump"):
        raise UpError("--logger candump: candump is not installed (apt package can-utils); "
                      "--logger seamctl records with seamctl log", cliargs.EXIT_ENV)
    return Plan(name=name, scene=scene, config=config, task=task, logdir=str(logdir.resolve()),
                channel=args.channel, sim=str(Path(args.sim).resolve()), ctrl=str(Path(args.ctrl).resolve()),
                logger=logger, timeout_us=args.timeout_us, cmd_timeout_ms=args.cmd_timeout_ms,
                heartbeat=args.heartbeat, ready_timeout=args.ready_timeout, stop_timeout=args.stop_timeout,
                duration=args.duration, progress=args.progress, on_interrupt=args.on_interrupt, quiet=args.quiet,
                extra=extra, keys=str(keys.resolve()))


def _check_scene(plan: Plan) -> None:
    """The simulator's own check of the scene (``--check``), before any bus."""
    r = subprocess.run([plan.sim, "--scene", plan.scene, "--check"], capture_output=True, text=True,
                       errors="replace", stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        last = next((s for s in reversed(r.stderr.splitlines()) if s.strip()), f"exit {r.returncode}")
        raise UpError(f"scene {plan.scene}: {last}", cliargs.EXIT_USAGE)


def _argv(plan: Plan) -> list[str]:
    """The command line that runs `plan` again (inside vbus)."""
    a = [sys.executable, "-m", "seamctl.cli", "up", plan.scene, "--config", plan.config, "--logdir", plan.logdir,
         "--can", plan.channel, "--sim", plan.sim, "--ctrl", plan.ctrl, "--logger", plan.logger,
         "--timeout-us", str(plan.timeout_us), "--cmd-timeout-ms", str(plan.cmd_timeout_ms),
         "--heartbeat", repr(plan.heartbeat), "--ready-timeout", repr(plan.ready_timeout),
         "--stop-timeout", repr(plan.stop_timeout), "--progress", repr(plan.progress),
         "--on-interrupt", plan.on_interrupt, "--keys", plan.keys]
    if plan.task is not None:
        a += ["--task", plan.task]
    if plan.duration is not None:
        a += ["--duration", repr(plan.duration)]
    if plan.quiet:
        a.append("--quiet")
    if plan.extra:
        a += ["--", *plan.extra]
    return a


def _say(text: str) -> None:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def _in_vbus(plan: Plan, problem: str) -> int:
    """Run `plan` again inside tools/vbus/vbus; its exit status."""
    if not procs.VBUS.is_file():
        raise UpError(f"{plan.channel}: {problem}, and there is no tools/vbus/vbus to provide one "
                      "(seamctl up needs the repository)", cliargs.EXIT_ENV)
    rw = [] if Path(plan.logdir).is_relative_to(procs.REPO) else ["--rw", plan.logdir]
    Path(plan.logdir).mkdir(parents=True, exist_ok=True)
    _say(f"{plan.channel}: {problem}: running again inside tools/vbus/vbus (docs/vbus.md: natively where it can "
         "create vcan0, else in a QEMU microVM: about 10 s to boot, everything ~10x slower)")
    cmd = [str(procs.VBUS), *rw, "--", *_argv(plan)]
    old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL)
        signal.signal(signal.SIGTERM, lambda *_: p.send_signal(signal.SIGTERM))
        code = p.wait()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if code == 125:
        raise UpError("tools/vbus/vbus could not provide vcan0 (its message above says why)", cliargs.EXIT_ENV)
    if code == 124:
        return cliargs.EXIT_TIMEOUT
    if code > 128:
        return cliargs.EXIT_INTERRUPTED
    return code


class _Stopped(Exception):
    """A child died before its time (the message names it and its last line)."""


class Session:
    """The running programs of one launch (native vcan0)."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.dir = Path(plan.logdir)
        self.children: dict[str, procs.Proc] = {}
        self.files: list[IO[str]] = []
        self.record: dict[str, Any] = {"plan": asdict(plan), "ready_s": {}, "exit": {}, "error": None}
        self.t0 = time.monotonic()
        self.died: tuple[str, int, str] | None = None
        self.watching = threading.Event()

    # ---- starting ----------------------------------------------------------------------------

    def _start(self, name: str, argv: list[str], stdout: Any = subprocess.DEVNULL) -> procs.Proc:
        fh = open(self.dir / f"{name}.txt", "w", encoding="utf-8")
        self.files.append(fh)
        p = procs.Proc(argv, name, stdout=stdout, echo=not self.plan.quiet, stderr_file=fh)
        self.children[name] = p
        return p

    def _dead(self) -> tuple[str, int, str] | None:
        for name, p in self.children.items():
            code = p.p.poll()
            if code is not None:
                return name, code, p.last_line()
        return None

    def _died_text(self, when: str) -> str:
        assert self.died is not None
        name, code, last = self.died
        return f"{name} exited {code} {when}" + (f": {last}" if last else " (no message)")

    def _wait_frame(self, bus: Any, frame_id: int, who: str, what: str) -> None:
        t = time.monotonic()
        end = t + self.plan.ready_timeout
        while time.monotonic() < end:
            msg = bus.recv(0.2)
            if msg is not None and msg.arbitration_id == frame_id and not msg.is_error_frame:
                self.record["ready_s"][who] = round(time.monotonic() - t, 2)
                _say(f"{who} ready ({what} after {time.monotonic() - t:.1f} s)")
                return
            self.died = self._dead()
            if self.died is not None:
                raise _Stopped(self._died_text("before it was ready"))
        raise UpError(f"{who}: no {what} on {self.plan.channel} within {self.plan.ready_timeout:g} s "
                      "(--ready-timeout)", cliargs.EXIT_TIMEOUT)

    def up(self) -> None:
        """Logger, controller (ready: a CTRL_STATUS), simulator (ready: a JOINT_STATE)."""
        plan = self.plan
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in LOG_FILES:
            (self.dir / f).unlink(missing_ok=True)
        db = busmod.load_dbc()
        ids = {n: db.get_message_by_name(n).frame_id for n in ("CTRL_STATUS", "JOINT_STATE")}
        bus = busmod.open_bus(plan.channel, "socketcan",
                              can_filters=[{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in ids.values()])
        try:
            log = self.dir / "bus.log"
            if plan.logger == "candump":
                with open(log, "w") as out:
                    self._start("logger", [shutil.which("candump") or "candump", "-L", "-d", "-r", str(8 << 20),
                                           plan.channel], stdout=out)
            else:
                self._start("logger", [sys.executable, "-m", "seamctl.cli", "log", "--can", plan.channel,
                                       "-o", str(log), "--quiet"])
            end = time.monotonic() + plan.ready_timeout
            while plan.logger == "seamctl" and not log.exists() and time.monotonic() < end:
                self.died = self._dead()
                if self.died is not None:
                    raise _Stopped(self._died_text("before it was ready"))
                time.sleep(0.05)
            time.sleep(0.3)   # the logger's socket is bound before the first frame
            self.died = self._dead()
            if self.died is not None:
                raise _Stopped(self._died_text("before it was ready"))
            self._start("controller", [plan.ctrl, "--can", plan.channel, "--config", plan.config,
                                       "--keys", plan.keys, "--timeout-us", str(plan.timeout_us)])
            self._wait_frame(bus, ids["CTRL_STATUS"], "controller", "CTRL_STATUS")
            self._start("sim", [plan.sim, "--can", plan.channel, "--scene", plan.scene, "--keys", plan.keys, "--truth",
                                str(self.dir / "truth.jsonl"), "--cmd-timeout-ms", str(plan.cmd_timeout_ms)])
            self._wait_frame(bus, ids["JOINT_STATE"], "sim", "JOINT_STATE")
        finally:
            bus.shutdown()

    # ---- running -----------------------------------------------------------------------------

    def _watch(self) -> None:
        """While a task runs: a child that exits interrupts it."""
        while self.watching.is_set():
            dead = self._dead()
            if dead is not None:
                self.died = dead
                self.watching.clear()
                _thread.interrupt_main()
                return
            time.sleep(0.2)

    def run_task(self, task: runmod.Task | None) -> int:
        from seamctl import api
        plan = self.plan
        assert plan.task is not None
        ctl = api.connect(plan.channel, "socketcan", heartbeat_timeout=plan.heartbeat, keys=plan.keys)
        _say(f"running {plan.task}")
        self.watching.set()
        watcher = threading.Thread(target=self._watch, daemon=True)
        watcher.start()
        try:
            code = runmod.run_on(ctl, plan.task, task, plan.extra, progress=plan.progress,
                                 on_interrupt=plan.on_interrupt, prog=PROG)
        finally:
            self.watching.clear()
        if self.died is not None:
            raise _Stopped(self._died_text("during the task"))
        return code

    def hold(self) -> int:
        plan = self.plan
        until = f" for {plan.duration:g} s" if plan.duration is not None else ""
        _say(f"the bus is up on {plan.channel}{until}: seamctl-controller, seamctl-sim and the logger run; "
             "Ctrl-C or SIGTERM stops them")
        if os.environ.get("SEAMCTL_VBUS_PATH") == "vm":
            _say("(in the microVM nothing outside reaches vcan0: give a script as --task SCRIPT.py)")
        end = None if plan.duration is None else time.monotonic() + plan.duration
        try:
            while end is None or time.monotonic() < end:
                self.died = self._dead()
                if self.died is not None:
                    raise _Stopped(self._died_text("while holding the bus"))
                time.sleep(0.2)
        except KeyboardInterrupt:
            _say("stopping (signal)")
        return cliargs.EXIT_OK

    # ---- stopping ----------------------------------------------------------------------------

    def down(self) -> None:
        """Controller (SIGTERM: it sends one STOP), simulator, logger, each
        within --stop-timeout, then SIGKILL; the logs, where they are."""
        order = [("controller", signal.SIGTERM), ("sim", signal.SIGTERM),
                 ("logger", signal.SIGINT if self.plan.logger == "candump" else signal.SIGTERM)]
        for name, sig in order:
            p = self.children.get(name)
            if p is None:
                continue
            if name == "logger":
                time.sleep(0.3)   # the controller's last STOP reaches the log
            self.record["exit"][name] = p.stop(sig, self.plan.stop_timeout)
        for fh in self.files:
            fh.close()
        self.record["wall_s"] = round(time.monotonic() - self.t0, 2)

    def summary(self) -> str:
        parts = []
        for f in LOG_FILES:
            p = self.dir / f
            if not p.exists():
                continue
            if f in ("bus.log", "truth.jsonl"):
                with open(p, "rb") as fh:
                    n = sum(1 for _ in fh)
                parts.append(f"{f} ({n} {'frames, candump -L' if f == 'bus.log' else 'lines'})")
            else:
                parts.append(f)
        return f"logs in {self.dir}/: " + ", ".join(parts)


def bring_up(plan: Plan, task: runmod.Task | None) -> int:
    """Run `plan` on a usable native `plan.channel`; the exit status."""
    s = Session(plan)

    def on_term(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt
    old = signal.signal(signal.SIGTERM, on_term)
    code = cliargs.EXIT_OK
    try:
        try:
            s.up()
            code = s.run_task(task) if plan.task is not None else s.hold()
        except KeyboardInterrupt:
            _say("interrupted")
            code = cliargs.EXIT_INTERRUPTED
        except _Stopped as exc:
            s.record["error"] = str(exc)
            _say(f"{exc}; stopping the others")
            code = cliargs.EXIT_FAILED
        except UpError as exc:
            s.record["error"] = str(exc)
            _say(str(exc))
            code = exc.code
        except (busmod.BusError, busmod.DbcError) as exc:
            s.record["error"] = str(exc)
            _say(str(exc))
            code = cliargs.EXIT_ENV
        finally:
            # a second Ctrl-C must not cut the clean stop short
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, signal.SIG_IGN)
            s.down()
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, old)
    bad = {n: c for n, c in s.record["exit"].items() if c != 0}
    if bad and s.died is None:
        _say("stopped with a non-zero exit: " + ", ".join(
            f"{n} {c}: {s.children[n].last_line()}" for n, c in bad.items()))
        if code == cliargs.EXIT_OK:
            code = cliargs.EXIT_FAILED
    s.record["code"] = code
    (s.dir / "up.json").write_text(json.dumps(s.record, indent=1) + "\n")
    _say(s.summary())
    if (Path(plan.logdir) / "truth.jsonl").exists():
        d = Path(plan.logdir)
        _say(f"then: seamctl plot {d}/bus.log --truth {d}/truth.jsonl -o {d}/plots")
    return code


# ---- the command line ------------------------------------------------------------------------------

DESCRIPTION = """\
The closed loop in one command: vcan0, the simulator, the controller and a
bus logger, a task, a clean stop, the logs.

SCENE is a name (sim/scenes/NAME.scene, with config/NAME.conf) or a path to
a .scene file. Where no usable vcan0 exists, seamctl up runs itself again
inside tools/vbus/vbus (docs/vbus.md), which creates vcan0 natively where it
can and otherwise boots a QEMU microVM (about 10 s; everything runs ~10x
slower there, and the defaults below allow for it).

Then, in this order, each waited for: the logger (candump -L, or seamctl
log), seamctl-controller (ready at its first CTRL_STATUS), seamctl-sim in
lockstep (ready at its first JOINT_STATE). With --task, the task file or
Python script runs as `seamctl run` runs it; without, the bus is held until
SIGINT/SIGTERM (or --duration). Then the controller (which sends one STOP),
the simulator and the logger get SIGTERM (candump SIGINT), are waited for
--stop-timeout seconds and killed after that. A program that exits early is
named with its last stderr line, and the others are stopped.

The log directory (default build/up/NAME) then holds bus.log (the whole bus,
candump -L: seamctl decode/plot/export read it), truth.jsonl (the
simulator's ground truth), controller.txt, sim.txt and logger.txt (each
program's stderr) and up.json (what ran, readiness times, exit statuses)."""

EPILOG = """\
examples:
  seamctl up plane --task                        # tools/examples/plane.task
  seamctl up vgroove --task tools/examples/vgroove.task --logdir build/run
  seamctl up vgroove --task tools/examples/vgroove_stream.py -- --cycles 1
  seamctl up sim/scenes/corner.scene --config config/corner.conf --duration 30

exit status: 0 done (a hold also after SIGINT/SIGTERM); 1 the environment (no
vcan0 and vbus could not give one, a program not built: run make, no DBC);
2 bad arguments or input (unknown scene, missing file, a bad task file or
scene, named); 3 a program exited early (named, with its last stderr line),
or the controller faulted, or a program exited non-zero at the stop; 4 a
program was not ready within --ready-timeout, or a task's wait timed out;
5 a task's check failed; 130 a task interrupted (SIGINT, SIGTERM)."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser("up", help="the closed loop: vcan0, simulator, controller, logger, a task, the logs",
                       description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", metavar="SCENE", help="a scene name (sim/scenes/NAME.scene) or a .scene file")
    p.add_argument("--config", metavar="FILE", help="controller configuration (default: config/NAME.conf)")
    p.add_argument("--task", metavar="FILE", nargs="?", const=EXAMPLE_TASK,
                   help="a task file (.task .toml .json) or a Python script (.py) to run, as seamctl run does; "
                        "--task alone: tools/examples/NAME.task; none: hold the bus until SIGINT/SIGTERM")
    p.add_argument("--logdir", metavar="DIR", type=cliargs.output_dir,
                   help="where the logs go (default: build/up/NAME; its older logs are replaced)")
    p.add_argument("--can", metavar="IFACE", dest="channel", default="vcan0",
                   help="SocketCAN interface (default vcan0; only vcan0 is provided by tools/vbus)")
    p.add_argument("--duration", type=cliargs.seconds(), metavar="S",
                   help="without --task: hold the bus S seconds, then stop")
    p.add_argument("--logger", choices=("auto", "candump", "seamctl"), default="auto",
                   help="bus logger: candump -L (can-utils) or seamctl log (default auto: candump if installed)")
    p.add_argument("--timeout-us", type=cliargs.integer(1, 10_000_000, "microseconds"), default=CTRL_TIMEOUT_US,
                   metavar="N", help=f"seamctl-controller --timeout-us (default {CTRL_TIMEOUT_US})")
    p.add_argument("--cmd-timeout-ms", type=cliargs.integer(1, 600_000, "milliseconds"),
                   default=SIM_CMD_TIMEOUT_MS, metavar="T",
                   help=f"seamctl-sim --cmd-timeout-ms (default {SIM_CMD_TIMEOUT_MS})")
    p.add_argument("--heartbeat", type=cliargs.seconds(), default=HEARTBEAT_S, metavar="S",
                   help=f"the task fails when no CTRL_STATUS comes for S seconds (default {HEARTBEAT_S:g})")
    p.add_argument("--ready-timeout", type=cliargs.seconds(), default=READY_TIMEOUT_S, metavar="S",
                   help=f"longest wait for each program to be ready (default {READY_TIMEOUT_S:g})")
    p.add_argument("--stop-timeout", type=cliargs.seconds(), default=STOP_TIMEOUT_S, metavar="S",
                   help=f"longest wait for each program to exit after its signal, then SIGKILL "
                        f"(default {STOP_TIMEOUT_S:g})")
    p.add_argument("--progress", type=cliargs.seconds(), default=1.0, metavar="S",
                   help="the task's progress line every S seconds of a long hold (default 1)")
    p.add_argument("--on-interrupt", choices=("abort", "stop", "none"), default="abort",
                   help="what the task sends on SIGINT/SIGTERM (default abort)")
    p.add_argument("--sim", default=str(procs.SIM), metavar="PROG",
                   help="the simulator (default build/sim/seamctl-sim)")
    cliargs.add_key_argument(p)
    p.add_argument("--ctrl", default=str(procs.CTRL), metavar="PROG",
                   help="the controller (default build/bin/seamctl-controller)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="do not echo the programs' stderr (it is in the log directory all the same)")
    p.set_defaults(func=run_cli, extra_args=True)


def run_cli(args: argparse.Namespace) -> int:
    try:
        plan = resolve(args)
        task = runmod.prepare(plan.task, plan.extra) if plan.task is not None else None
        _check_scene(plan)
        problem = procs.vcan_problem(plan.channel)
        if problem is not None:
            if plan.channel != "vcan0" or os.environ.get("SEAMCTL_VBUS_PATH"):
                raise UpError(f"{plan.channel}: {problem}", cliargs.EXIT_ENV)
            return _in_vbus(plan, problem)
        Path(plan.logdir).mkdir(parents=True, exist_ok=True)
    except UpError as exc:
        _say(str(exc))
        return exc.code
    except runmod.TaskError as exc:
        _say(str(exc))
        return cliargs.EXIT_USAGE
    except OSError as exc:
        _say(f"{exc.filename or ''}: {exc.strerror or exc}")
        return cliargs.EXIT_USAGE
    return bring_up(plan, task)
