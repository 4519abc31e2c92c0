#!/usr/bin/env python3
"""vbus: run a command with a live virtual CAN (FD) interface `vcan0`.

(The `vbus` shell script beside this file finds a Python 3 and runs this.)

    tools/vbus/vbus [--fd | --no-fd] [--timeout S] [--rw DIR]... -- CMD ARGS...
    tools/vbus/vbus --check

CMD runs with `vcan0` up (MTU 72, CAN FD, unless --no-fd: MTU 16), stdin
/dev/null, stdout and stderr passed through, and vbus exits with CMD's exit
status (128+N if a signal N ended it, 127 if CMD was not found). vbus's own
statuses: 124 when --timeout expired (CMD is killed), 125 when vbus could not
give CMD a vcan0 at all (the message says why).

Two ways to get there, the same for the caller:

native  the kernel has SocketCAN: `modprobe vcan`, `ip link add dev vcan0 type
        vcan`, set the MTU, set it up, run CMD, delete vcan0 afterwards if vbus
        created it. Needs root, CAP_NET_ADMIN or password-less sudo, unless a
        usable vcan0 is already up (then nothing is changed).
vm      otherwise: CMD runs in a QEMU microVM (TCG, no KVM needed) booted from
        Debian's kernel with a busybox initramfs (tools/vbus/mkimage.py,
        cached under build/vbus/). The host's / is the guest's root, read-only
        over virtio-9p; the work tree (the git repository around the current
        directory, or the current directory, plus every --rw DIR) is shared
        writable at the same path, so host programs and the repo's .venv run
        unchanged, only about ten times slower. /tmp, /run, /dev/shm are
        guest-private tmpfs (/tmp only when nothing the command needs lives
        under /tmp). The caller's environment and directory are carried over.

`--check` prints which path would be used and why. SEAMCTL_VBUS=native|vm
forces a path (auto, the default, prefers native). See docs/vbus.md.
"""

from __future__ import annotations

import argparse
import errno
import fcntl
import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import tempfile
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import mkimage  # noqa: E402  (tools/vbus/mkimage.py, beside this file)

IFNAME = "vcan0"
MTU_FD = 72          # sizeof(struct canfd_frame)
MTU_CLASSIC = 16     # sizeof(struct can_frame)
ARPHRD_CAN = 280
IFF_UP = 0x1
CAP_NET_ADMIN = 12

EXIT_TIMEOUT = 124
EXIT_RUNNER = 125
EXIT_NOT_FOUND = 127

BOOT_TIMEOUT_S = 120.0
POLL_S = 0.02
KILL_GRACE_S = 2.0

#: Caller variables not carried into the VM: shell bookkeeping and handles to
#: host resources (sockets, displays, terminals) that do not exist there.
ENV_DROP = frozenset({
    "PWD", "OLDPWD", "SHLVL", "_", "SEAMCTL_VBUS",
    "DISPLAY", "WAYLAND_DISPLAY", "XAUTHORITY", "XDG_RUNTIME_DIR", "XDG_SESSION_ID",
    "DBUS_SESSION_BUS_ADDRESS", "SSH_AUTH_SOCK", "SSH_AGENT_PID", "GPG_AGENT_INFO",
    "TMUX", "TMUX_PANE", "STY", "WINDOWID", "INVOCATION_ID", "JOURNAL_STREAM",
    "NOTIFY_SOCKET", "LISTEN_FDS", "LISTEN_PID", "LISTEN_FDNAMES",
})
#: Host paths the guest mounts its own file systems on; no share may live there.
GUEST_PRIVATE = ("/proc", "/sys", "/dev", "/run")


class RunnerError(Exception):
    """vbus cannot provide vcan0; exit EXIT_RUNNER with this message."""


def say(msg: str) -> None:
    """A line from vbus itself, always on stderr (stdout belongs to CMD)."""
    sys.stderr.write(f"vbus: {msg}\n")
    sys.stderr.flush()


def cache_dir() -> Path:
    return mkimage.default_cache()


# ---- privileges and host packages ------------------------------------------------

def has_cap_net_admin() -> bool:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("CapEff:"):
                return bool(int(line.split()[1], 16) >> CAP_NET_ADMIN & 1)
    except OSError:
        pass
    return False


_sudo_ok: bool | None = None


def sudo_works() -> bool:
    """Whether `sudo -n` runs commands without asking for a password."""
    global _sudo_ok
    if _sudo_ok is None:
        _sudo_ok = shutil.which("sudo") is not None and subprocess.run(
            ["sudo", "-n", "true"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL).returncode == 0
    return _sudo_ok


def as_root(cmd: list[str]) -> list[str]:
    return cmd if os.geteuid() == 0 else ["sudo", "-n", *cmd]


def find_tool(name: str) -> str | None:
    """`name` on PATH or in the usual sbin directories (not on a user's PATH)."""
    extra = os.pathsep.join(("/usr/local/sbin", "/usr/sbin", "/sbin", "/usr/bin", "/bin"))
    return shutil.which(name, path=os.environ.get("PATH", "") + os.pathsep + extra)


def ensure_packages(needs: dict[str, str]) -> None:
    """Install the Debian package of every missing tool ({tool: package}) with apt-get."""
    missing = sorted({pkg for tool, pkg in needs.items() if find_tool(tool) is None})
    if not missing:
        return
    if os.geteuid() != 0 and not sudo_works():
        raise RunnerError(f"missing {', '.join(missing)}; install with: "
                          f"sudo apt-get install {' '.join(missing)}")
    if find_tool("apt-get") is None:
        raise RunnerError(f"missing {', '.join(missing)} and there is no apt-get to install them")
    cache = cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    log = cache / "apt.log"
    # concurrent vbus runs on a fresh machine (the integration runner starts
    # two VMs at once) would race for apt's lock: one installs, the others
    # wait here and then find the tools present
    with open(cache / ".apt.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        missing = sorted({pkg for tool, pkg in needs.items() if find_tool(tool) is None})
        if not missing:
            return
        say(f"installing {' '.join(missing)} with apt-get (log: {log})")
        try:
            mkimage.apt_update(log, say)
            mkimage.run_logged(as_root(["apt-get", "install", "-y", "-q", "--no-install-recommends",
                                        *missing]), log)
        except mkimage.ImageError as e:
            raise RunnerError(str(e)) from None
    still = sorted(t for t in needs if find_tool(t) is None)
    if still:
        raise RunnerError(f"{', '.join(still)} still missing after installing {' '.join(missing)}")


# ---- the native path -------------------------------------------------------------

def _sysnet(attr: str) -> str | None:
    try:
        return (Path("/sys/class/net") / IFNAME / attr).read_text().strip()
    except OSError:
        return None


def can_sockets() -> str | None:
    """None if this kernel opens AF_CAN raw sockets, else why not."""
    if not hasattr(socket, "AF_CAN"):
        return f"this Python ({sys.executable}) has no AF_CAN"
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as e:
        return f"the kernel ({os.uname().release}) refuses AF_CAN raw sockets: {e.strerror}"
    return None


def vcan_module_available() -> bool:
    if Path("/sys/module/vcan").exists():
        return True
    mod = Path("/lib/modules") / os.uname().release
    for index in ("modules.dep", "modules.builtin"):
        try:
            if re.search(r"/vcan\.ko", (mod / index).read_text()):
                return True
        except OSError:
            pass
    return False


def probe_native(mtu: int) -> tuple[bool, str]:
    """(usable, why): whether the native path can give CMD a vcan0 with `mtu`."""
    why = can_sockets()
    if why:
        return False, why
    if _sysnet("type") is not None:
        if _sysnet("type") != str(ARPHRD_CAN):
            return False, f"{IFNAME} exists but is not a CAN interface"
        cur = int(_sysnet("mtu") or 0)
        up = int(_sysnet("flags") or "0", 16) & IFF_UP
        if up and cur == mtu:
            return True, f"{IFNAME} is already up with MTU {mtu}: used as it is"
        if not (os.geteuid() == 0 or has_cap_net_admin() or sudo_works()):
            return False, (f"{IFNAME} is {'up' if up else 'down'} with MTU {cur}, needs MTU {mtu} "
                           "up, and changing it needs root, CAP_NET_ADMIN or sudo")
        if up:
            return False, f"{IFNAME} is up with MTU {cur} (in use?), needs {mtu}; vbus will not change it"
        return True, f"{IFNAME} exists but is down: vbus sets MTU {mtu} and brings it up"
    if not (os.geteuid() == 0 or has_cap_net_admin() or sudo_works()):
        return False, ("creating vcan0 needs root, CAP_NET_ADMIN or password-less sudo "
                       "(or create it once yourself, see docs/vbus.md)")
    if not vcan_module_available():
        return False, f"the kernel ({os.uname().release}) has no vcan module"
    return True, "the kernel has SocketCAN and vcan: vbus creates vcan0 and deletes it afterwards"


def lock_dir() -> Path:
    """Where concurrent runs meet: /run/lock when writable, else the temp dir
    (which honours TMPDIR: inside the microVM /tmp may be the host's,
    read-only, when the work tree lives under /tmp)."""
    run_lock = Path("/run/lock")
    if run_lock.is_dir() and os.access(run_lock, os.W_OK):
        return run_lock
    return Path(tempfile.gettempdir())


class NativeBus:
    """vcan0 for the duration of a `with` block, created or configured only if needed.

    Concurrent vbus runs share one vcan0: each holds a shared flock on a lock
    file while CMD runs. The lock file records, for the ifindex vcan0 has,
    what vbus changed (created it, or brought it up and from which MTU); the
    last run out (the one that gets the lock exclusively) undoes that.
    """

    def __init__(self, mtu: int) -> None:
        self.mtu = mtu
        self.lockfd = -1

    def _ip(self, *args: str) -> None:
        ip = find_tool("ip") or "ip"
        need_root = not (os.geteuid() == 0 or has_cap_net_admin())
        cmd = ["sudo", "-n", ip, *args] if need_root else [ip, *args]
        p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True)
        if p.returncode != 0:
            raise RunnerError(f"`{' '.join(cmd)}` failed: {p.stderr.strip() or p.returncode}")

    def __enter__(self) -> NativeBus:
        path = Path(os.environ.get("SEAMCTL_VBUS_LOCK", str(lock_dir() / f".seamctl-vbus-{IFNAME}.lock")))
        old = os.umask(0)
        try:
            self.lockfd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        finally:
            os.umask(old)
        fcntl.flock(self.lockfd, fcntl.LOCK_EX)
        try:
            self._setup()
        except BaseException:
            os.close(self.lockfd)
            raise
        fcntl.flock(self.lockfd, fcntl.LOCK_SH)
        return self

    def _changes(self) -> dict[str, Any]:
        """What vbus changed on the vcan0 that exists now ({} if nothing)."""
        os.lseek(self.lockfd, 0, os.SEEK_SET)
        try:
            rec = json.loads(os.read(self.lockfd, 4096) or b"{}")
        except ValueError:
            return {}
        return rec if isinstance(rec, dict) and rec.get("ifindex") == _sysnet("ifindex") else {}

    def _record(self, rec: dict[str, Any]) -> None:
        os.ftruncate(self.lockfd, 0)
        os.pwrite(self.lockfd, json.dumps(rec).encode() if rec else b"", 0)

    def _setup(self) -> None:
        if _sysnet("type") is None:
            modprobe = find_tool("modprobe")
            if modprobe and (os.geteuid() == 0 or sudo_works()):
                subprocess.run(as_root([modprobe, "vcan"]), stdin=subprocess.DEVNULL,
                               capture_output=True)   # fails harmlessly if vcan is built in
            self._ip("link", "add", "dev", IFNAME, "type", "vcan")
            self._record({"ifindex": _sysnet("ifindex"), "created": True})
        up = int(_sysnet("flags") or "0", 16) & IFF_UP
        cur = int(_sysnet("mtu") or 0)
        if up and cur != self.mtu:
            raise RunnerError(f"{IFNAME} is up with MTU {cur}; this run needs {self.mtu} "
                              f"({'--no-fd' if cur == MTU_CLASSIC else '--fd'} would use it)")
        if not up:
            rec = self._changes() or {"ifindex": _sysnet("ifindex"), "created": False,
                                      "was_down": True, "mtu": cur}
            if cur != self.mtu:
                self._ip("link", "set", IFNAME, "mtu", str(self.mtu))
            self._ip("link", "set", "up", IFNAME)
            self._record(rec)

    def __exit__(self, *exc: object) -> None:
        try:
            fcntl.flock(self.lockfd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self.lockfd)       # another vbus run still uses vcan0
            return
        try:
            rec = self._changes()
            if rec.get("created"):
                self._ip("link", "del", "dev", IFNAME)
            elif rec.get("was_down"):
                self._ip("link", "set", "down", IFNAME)
                if rec.get("mtu") and int(_sysnet("mtu") or 0) != rec["mtu"]:
                    self._ip("link", "set", IFNAME, "mtu", str(rec["mtu"]))
            self._record({})
        except RunnerError as e:
            say(f"warning: cleaning up {IFNAME}: {e}")
        finally:
            os.close(self.lockfd)


def popen_group(cmd: list[str], *, die_with_us: bool = False,
                **kw: Any) -> subprocess.Popen[Any]:
    """Popen in a process group of its own (killed as a whole on timeout).

    `die_with_us`: the kernel kills the child (SIGKILL) if vbus dies, even
    by SIGKILL, so that no VM outlives its caller.
    """
    def child() -> None:
        os.setpgid(0, 0)
        if die_with_us:
            try:
                import ctypes
                ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
            except (OSError, AttributeError):
                pass
    return subprocess.Popen(cmd, preexec_fn=child, **kw)


def exit_status(rc: int) -> int:
    """A Popen return code as a shell reports it (128+N for signal N)."""
    return 128 - rc if rc < 0 else rc


def run_native(cmd: list[str], mtu: int, timeout: float | None) -> int:
    needs = {"ip": "iproute2"}
    if _sysnet("type") is None and (Path("/lib/modules") / os.uname().release).is_dir():
        needs["modprobe"] = "kmod"    # only useful where there are modules to load
    ensure_packages(needs)
    with NativeBus(mtu):
        env = dict(os.environ, SEAMCTL_VBUS_PATH="native")
        try:
            proc = popen_group(cmd, stdin=subprocess.DEVNULL, env=env)
        except FileNotFoundError:
            say(f"{cmd[0]}: command not found")
            return EXIT_NOT_FOUND
        except PermissionError:
            say(f"{cmd[0]}: permission denied")
            return 126

        def kill_group(sig: int) -> None:
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                pass

        with forward_signals(lambda sig: kill_group(sig)):
            try:
                rc = proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                kill_group(signal.SIGTERM)
                try:
                    proc.wait(timeout=KILL_GRACE_S)
                except subprocess.TimeoutExpired:
                    kill_group(signal.SIGKILL)
                    proc.wait()
                say(f"timeout: `{shlex.join(cmd)}` still running after {timeout:g} s; killed")
                return EXIT_TIMEOUT
        return exit_status(rc)


class forward_signals:
    """Within the block, SIGINT/SIGTERM/SIGHUP call `handler(sig)` instead of killing vbus."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __init__(self, handler: Callable[[int], None]) -> None:
        self.handler = handler
        self.old: dict[int, object] = {}
        self.received: int | None = None

    def __enter__(self) -> forward_signals:
        def on(sig: int, _frame: object) -> None:
            self.received = sig
            self.handler(sig)
        for s in self.SIGNALS:
            self.old[s] = signal.signal(s, on)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)  # type: ignore[arg-type]


# ---- the VM path ------------------------------------------------------------------

def work_tree(start: Path) -> Path:
    """The git work tree containing `start`, or `start` itself."""
    for d in (start, *start.parents):
        if (d / ".git").exists():
            return d
    return start


def _under(path: str, top: str) -> bool:
    return path == top or path.startswith(top.rstrip("/") + "/")


def writable_shares(cwd: Path, extra: list[str]) -> list[str]:
    """The host directories shared writable: the work tree and each --rw DIR."""
    cands = [str(work_tree(cwd))] + [os.path.realpath(e) for e in extra]
    out: list[str] = []
    for c in sorted(set(cands), key=len):
        if not os.path.isdir(c):
            raise RunnerError(f"--rw {c}: not a directory")
        if c == "/":
            say("warning: the work tree is /, which stays read-only in the VM; "
                "run from a project directory or pass --rw DIR")
            continue
        if any(_under(c, p) for p in GUEST_PRIVATE):
            raise RunnerError(f"cannot share {c}: {', '.join(GUEST_PRIVATE)} are the guest's own")
        if not any(_under(c, o) for o in out):
            out.append(c)
    return out


def host_paths_needed(cwd: Path, cmd: list[str], shares: list[str]) -> list[str]:
    """Host paths the command needs to see as they are (for the /tmp decision)."""
    paths = [str(cwd), *shares]
    venv = work_tree(cwd) / ".venv"
    if venv.exists():
        paths.append(os.path.realpath(venv))
        try:
            for line in (venv / "pyvenv.cfg").read_text().splitlines():
                key, _, val = line.partition("=")
                if key.strip() == "home":
                    paths.append(os.path.realpath(val.strip()))
        except OSError:
            pass
    exe = shutil.which(cmd[0]) if cmd else None
    if exe:
        paths += [os.path.abspath(exe), os.path.realpath(exe)]
    return paths


def qemu_escape(s: str) -> str:
    return s.replace(",", ",,")


def same_stream() -> bool:
    """Whether our stdout and stderr are the same file (a terminal, `2>&1`)."""
    try:
        a, b = os.fstat(1), os.fstat(2)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def write_run_files(rundir: Path, cmd: list[str], cwd: Path, mtu: int, shares: list[str],
                    tmpfs_tmp: bool, merge: bool) -> None:
    params = {
        "VBUS_MTU": str(mtu),
        "VBUS_TMPFS_TMP": "1" if tmpfs_tmp else "0",
        "VBUS_MERGE": "1" if merge else "0",
        "VBUS_MSIZE": "262144",
        "VBUS_ROOT_CACHE": os.environ.get("SEAMCTL_VBUS_ROOT_CACHE", "loose"),
        "VBUS_NSHARES": str(len(shares)),
        "VBUS_SHARE_CACHE": os.environ.get("SEAMCTL_VBUS_SHARE_CACHE", "loose"),
    }
    for i, s in enumerate(shares):
        params[f"VBUS_SHARE_{i}"] = s
    (rundir / "params").write_text("".join(f"{k}={shlex.quote(v)}\n" for k, v in params.items()))

    env = {k: v for k, v in os.environ.items()
           if k not in ENV_DROP and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k)}
    tmp = "/tmp" if tmpfs_tmp else "/run/tmp"
    if "TMPDIR" in env and not any(_under(os.path.realpath(env["TMPDIR"]), s) for s in shares):
        env["TMPDIR"] = tmp
    elif not tmpfs_tmp:
        env["TMPDIR"] = tmp
    env["SEAMCTL_VBUS_PATH"] = "vm"
    # run.sh is run by /bin/sh, so CMD runs exactly as `sh -c 'CMD ARGS'` would
    # run it, without a shell of its own in between (that would print "Killed"
    # for a signalled CMD, which the native path does not).
    lines = ["# written by tools/vbus/vbus for one run; executed by /bin/sh in the VM"]
    lines += [f"export {k}={shlex.quote(v)}" for k, v in sorted(env.items())]
    lines += [f"cd -- {shlex.quote(str(cwd))} || exit {EXIT_RUNNER}"]
    if "/" not in cmd[0]:     # the same message and status as the native path
        lines += [f"command -v {shlex.quote(cmd[0])} > /dev/null 2>&1 || "
                  f"{{ echo {shlex.quote(f'vbus: {cmd[0]}: command not found')} >&2; "
                  f"exit {EXIT_NOT_FOUND}; }}"]
    mask = os.umask(0)
    os.umask(mask)
    lines += [f"umask {mask:04o}"]
    if os.geteuid() != 0:
        # CMD runs as the caller, as it does natively (the guest's root would
        # pass checks, CAP_NET_ADMIN ones among them, that the caller fails).
        groups = ",".join(str(g) for g in os.getgroups() if g != os.getegid())
        who = [f"--reuid={os.geteuid()}", f"--regid={os.getegid()}",
               f"--groups={groups}" if groups else "--clear-groups"]
        lines += [f"exec setpriv {shlex.join(who)} -- {shlex.join(cmd)}", ""]
    else:
        lines += [f"exec {shlex.join(cmd)}", ""]
    (rundir / "run.sh").write_text("\n".join(lines))


def qemu_command(img: mkimage.Image, rundir: Path, shares: list[str], console: bool) -> list[str]:
    qemu = find_tool("qemu-system-x86_64") or "qemu-system-x86_64"
    accel = os.environ.get("SEAMCTL_VBUS_ACCEL", "tcg")
    # no_timer_check: under TCG on a loaded host the kernel's early check that
    # the timer interrupt arrives can fail and panic ("IO-APIC + timer doesn't
    # work"); the emulated timer is fine, so the check is skipped.
    append = "console=ttyS0 quiet panic=-1 mitigations=off nokaslr tsc=reliable i8042.noaux no_timer_check"
    if console:
        append += " loglevel=7 vbus.trace"
    append += " " + os.environ.get("SEAMCTL_VBUS_APPEND", "")
    argv = [
        qemu, "-accel", accel, "-M", "pc", "-cpu", os.environ.get("SEAMCTL_VBUS_CPU", "max"),
        "-m", os.environ.get("SEAMCTL_VBUS_MEM", "1024"),
        "-smp", os.environ.get("SEAMCTL_VBUS_SMP", "1"),
        "-nodefaults", "-no-user-config", "-display", "none", "-no-reboot",
        "-chardev", f"file,id=con,path={qemu_escape(str(rundir / 'console.log'))}",
        "-serial", "chardev:con",
        "-kernel", str(img.kernel), "-initrd", str(img.initrd), "-append", append.strip(),
        "-device", "virtio-rng-pci",
        "-fsdev", "local,id=root,path=/,security_model=none,readonly=on,multidevs=remap",
        "-device", "virtio-9p-pci,fsdev=root,mount_tag=vbusroot",
        "-fsdev", f"local,id=ctl,path={qemu_escape(str(rundir))},security_model=none",
        "-device", "virtio-9p-pci,fsdev=ctl,mount_tag=vbusctl",
    ]
    for i, s in enumerate(shares):
        argv += ["-fsdev", f"local,id=w{i},path={qemu_escape(s)},security_model=none,multidevs=remap",
                 "-device", f"virtio-9p-pci,fsdev=w{i},mount_tag=vbusw{i}"]
    argv += shlex.split(os.environ.get("SEAMCTL_VBUS_QEMU_ARGS", ""))
    return argv


class Tail:
    """Copies what a growing file gains to a stream."""

    def __init__(self, path: Path, out: object) -> None:
        self.path = path
        self.out = out
        self.fd = -1

    def pump(self) -> bool:
        """Copy what is new; True if anything was."""
        if self.fd < 0:
            try:
                self.fd = os.open(self.path, os.O_RDONLY)
            except FileNotFoundError:
                return False
        got = False
        while True:
            chunk = os.read(self.fd, 65536)
            if not chunk:
                return got
            got = True
            self.out.write(chunk)  # type: ignore[attr-defined]
            self.out.flush()  # type: ignore[attr-defined]

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def tail_lines(path: Path, n: int = 25) -> str:
    try:
        lines = path.read_text(errors="replace").replace("\r", "").splitlines()
    except OSError:
        return "  (no console log)"
    lines = [ln for ln in lines if ln.strip()][-n:]
    return "\n".join(f"  | {ln}" for ln in lines) or "  (empty console log)"


def run_vm(cmd: list[str], mtu: int, timeout: float | None, boot_timeout: float,
           rw: list[str], keep: bool, console: bool) -> int:
    ensure_packages({"qemu-system-x86_64": "qemu-system-x86", "ip": "iproute2"})
    cache = cache_dir()
    try:
        img = mkimage.ensure_image(cache, say)
    except mkimage.ImageError as e:
        raise RunnerError(f"cannot build the VM image: {e}") from None

    cwd = Path(os.getcwd())
    shares = writable_shares(cwd, rw)
    tmpfs_tmp = not any(_under(p, "/tmp") for p in host_paths_needed(cwd, cmd, shares))
    runs = cache / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    rundir = runs / f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    rundir.mkdir()
    # When the caller's stdout and stderr are one file, the guest writes both
    # to one file too, which keeps their order exactly.
    merge = same_stream()
    write_run_files(rundir, cmd, cwd, mtu, shares, tmpfs_tmp, merge)
    argv = qemu_command(img, rundir, shares, console)
    (rundir / "qemu.cmd").write_text(shlex.join(argv) + "\n")
    (rundir / "console.log").touch()

    t0 = time.monotonic()
    with open(rundir / "qemu.log", "wb") as qlog:
        qemu = popen_group(argv, die_with_us=True, stdin=subprocess.DEVNULL, stdout=qlog,
                           stderr=qlog)
    tails = [Tail(rundir / "stdout", sys.stdout.buffer), Tail(rundir / "stderr", sys.stderr.buffer)]
    con = Tail(rundir / "console.log", sys.stderr.buffer) if console else None

    def stop_qemu() -> None:
        if qemu.poll() is None:
            qemu.terminate()
            try:
                qemu.wait(KILL_GRACE_S)
            except subprocess.TimeoutExpired:
                qemu.kill()
                qemu.wait()

    def pump() -> None:
        for t in tails:
            t.pump()
        if con:
            con.pump()

    started: float | None = None
    outcome: int | None = None
    try:
        with forward_signals(lambda sig: None) as sigs:
            while True:
                pump()
                if sigs.received is not None:
                    stop_qemu()
                    pump()
                    say(f"interrupted by signal {sigs.received}; VM stopped")
                    outcome = 128 + sigs.received
                    break
                if qemu.poll() is not None:
                    pump()
                    break
                now = time.monotonic()
                if started is None and (rundir / "started").exists():
                    started = now
                    (rundir / "boot-seconds").write_text(f"{now - t0:.2f}\n")
                if started is None and now - t0 > boot_timeout:
                    stop_qemu()
                    raise RunnerError(f"the VM did not start the command within {boot_timeout:g} s; "
                                      f"console log {rundir / 'console.log'}:\n"
                                      + tail_lines(rundir / "console.log"))
                if started is not None and timeout is not None and now - started > timeout:
                    stop_qemu()
                    pump()
                    say(f"timeout: `{shlex.join(cmd)}` still running after {timeout:g} s; "
                        "VM killed")
                    outcome = EXIT_TIMEOUT
                    break
                time.sleep(POLL_S)
    finally:
        stop_qemu()
        for t in tails:
            t.close()
        if con:
            con.close()
            sys.stderr.write("\n")   # the console's last line has no newline
            sys.stderr.flush()
        try:
            shutil.copyfile(rundir / "console.log", cache / "console.log")
        except OSError:
            pass

    if outcome is None:
        status = (rundir / "status").read_text().strip() if (rundir / "status").exists() else ""
        if status.isdigit():
            outcome = int(status)
        else:
            err = (rundir / "error").read_text().strip() if (rundir / "error").exists() else ""
            qerr = (rundir / "qemu.log").read_text(errors="replace").strip()
            keep = True
            raise RunnerError(
                f"the VM stopped before the command finished"
                f"{': ' + err if err else ''} (qemu exit {qemu.returncode}; run files kept in {rundir})"
                + (f"\nqemu: {qerr}" if qerr else "")
                + f"\nconsole log:\n{tail_lines(rundir / 'console.log')}")
    if not keep:
        shutil.rmtree(rundir, ignore_errors=True)
    return outcome


# ---- choosing a path --------------------------------------------------------------

def probe_vm() -> tuple[bool, str]:
    """(usable, why) for the VM path, without installing or building anything."""
    parts = []
    qemu = find_tool("qemu-system-x86_64")
    can_install = os.geteuid() == 0 or sudo_works()
    if qemu:
        parts.append(f"qemu: {qemu}")
    elif can_install and find_tool("apt-get"):
        parts.append("qemu-system-x86 missing: vbus installs it with apt-get")
    else:
        return False, "qemu-system-x86_64 is missing and vbus cannot install it (no root/sudo/apt-get)"
    img = mkimage.cached_image(cache_dir())
    if img:
        parts.append(f"image: {img.kernel.name} from {img.kernel_package} (cached in {cache_dir()})")
    elif find_tool("apt-get") and find_tool("dpkg-deb"):
        parts.append(f"image: not built yet; built on first use into {cache_dir()}")
    else:
        return False, "no cached VM image and no apt-get/dpkg-deb to build one"
    parts.append(f"accel: {os.environ.get('SEAMCTL_VBUS_ACCEL', 'tcg')}")
    return True, "; ".join(parts)


def choose(mode: str, mtu: int, quiet: bool = False) -> tuple[str, str, str]:
    """(path, native reason, vm reason) for SEAMCTL_VBUS=`mode`."""
    if mode == "native":
        nok, nwhy = probe_native(mtu)
        return ("native" if nok else "none"), f"{nwhy} (forced by SEAMCTL_VBUS=native)", \
            "not considered (SEAMCTL_VBUS=native)"
    if mode == "vm":
        ok, why = probe_vm()
        return "vm", "not considered (SEAMCTL_VBUS=vm)", why
    nok, nwhy = probe_native(mtu)
    if nok:
        return "native", nwhy, "not needed"
    vok, vwhy = probe_vm()
    if vok and can_sockets() is None and not quiet:
        say(f"note: this kernel has SocketCAN, but {nwhy}; using the VM")
    return ("vm" if vok else "none"), nwhy, vwhy


def check(mode: str, mtu: int) -> int:
    path, nwhy, vwhy = choose(mode, mtu, quiet=True)
    print(f"path: {path}")
    print(f"  native: {nwhy}")
    print(f"  vm: {vwhy}")
    print(f"  {IFNAME} MTU: {mtu}")
    return 0 if path != "none" else 1


def parse(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    ap = argparse.ArgumentParser(
        prog="vbus", formatter_class=argparse.RawDescriptionHelpFormatter,
        usage="%(prog)s [options] -- CMD [ARGS...]\n       %(prog)s --check",
        description="Run CMD with a live virtual CAN interface vcan0 (natively if the kernel "
                    "allows, else in a QEMU microVM) and exit with CMD's status.",
        epilog="exit status: CMD's; 124 timeout; 125 vbus could not provide vcan0.\n"
               "environment: SEAMCTL_VBUS=auto|native|vm picks the path; see docs/vbus.md "
               "for the SEAMCTL_VBUS_* tuning variables.")
    fd = ap.add_mutually_exclusive_group()
    fd.add_argument("--fd", dest="fd", action="store_true", default=True,
                    help=f"CAN FD: vcan0 MTU {MTU_FD} (the default)")
    fd.add_argument("--no-fd", dest="fd", action="store_false",
                    help=f"classic CAN only: vcan0 MTU {MTU_CLASSIC}")
    ap.add_argument("--timeout", type=float, metavar="S",
                    help="kill CMD (the VM) when it has run S seconds (boot not counted); exit 124")
    ap.add_argument("--boot-timeout", type=float, metavar="S", default=BOOT_TIMEOUT_S,
                    help="VM only: give up when CMD has not started after S s (default %(default)g)")
    ap.add_argument("--rw", action="append", default=[], metavar="DIR",
                    help="VM only: share DIR writable too (repeatable); the work tree always is")
    ap.add_argument("--keep", action="store_true",
                    help="VM only: keep the run directory build/vbus/runs/<id>/ (console log, "
                         "qemu command, run.sh)")
    ap.add_argument("--console", action="store_true",
                    help="VM only: copy the VM's serial console to stderr while it runs")
    ap.add_argument("--check", action="store_true", help="print which path would be used and why")
    if "--" in argv:
        i = argv.index("--")
        opts, cmd = argv[:i], argv[i + 1:]
        args = ap.parse_args(opts)
    else:
        ap.add_argument("cmd", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
        args = ap.parse_args(argv)
        cmd = args.cmd
    if not args.check and not cmd:
        ap.error("no command given (vbus [options] -- CMD [ARGS...])")
    if args.timeout is not None and args.timeout <= 0:
        ap.error("--timeout must be positive")
    return args, cmd


def fail(msg: str) -> NoReturn:
    say(f"error: {msg}")
    sys.exit(EXIT_RUNNER)


def main(argv: list[str]) -> int:
    args, cmd = parse(argv)
    mtu = MTU_FD if args.fd else MTU_CLASSIC
    mode = os.environ.get("SEAMCTL_VBUS", "auto").strip().lower() or "auto"
    if mode not in ("auto", "native", "vm"):
        fail(f"SEAMCTL_VBUS={mode!r}: use auto, native or vm")
    if args.check:
        return check(mode, mtu)
    try:
        path, nwhy, vwhy = choose(mode, mtu)
        if path == "none":
            raise RunnerError(f"no way to provide {IFNAME}: native: {nwhy}; vm: {vwhy}")
        if path == "native":
            try:
                return run_native(cmd, mtu, args.timeout)
            except RunnerError as e:
                if mode == "native":
                    raise
                say(f"native path failed ({e}); using the VM")
        return run_vm(cmd, mtu, args.timeout, args.boot_timeout, args.rw, args.keep, args.console)
    except RunnerError as e:
        fail(str(e))
    except OSError as e:
        if e.errno == errno.ENOSPC:
            fail(f"no space left: {e}")
        raise


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
