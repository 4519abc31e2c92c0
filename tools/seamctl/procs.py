"""The programs of a closed loop as child processes, and where the bus comes from.

Shared by ``seamctl up`` (:mod:`seamctl.up`) and the demo's task script
(``tools/demo/task.py``, ``tools/demo/runner.py``):

- :class:`Proc`: a child whose stderr is collected line by line (echoed with a
  prefix and copied to a file if asked), stopped by a signal, a bounded wait
  and then SIGKILL;
- :func:`vcan_problem`: why a SocketCAN interface cannot be used natively
  here (None when it can);
- :func:`vbus_path`: which path ``tools/vbus/vbus`` takes (native or vm);
- the repository's programs (:data:`SIM`, :data:`CTRL`, :data:`VBUS`).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

__all__ = ["REPO", "VBUS", "SIM", "CTRL", "Proc", "vcan_problem", "vbus_path"]

#: The repository this package lives in (a development checkout).
REPO = Path(__file__).resolve().parents[2]
VBUS = REPO / "tools/vbus/vbus"
SIM = REPO / "build/sim/seamctl-sim"
CTRL = REPO / "build/bin/seamctl-controller"


class Proc:
    """A child process whose stderr is collected in :attr:`lines` (echoed
    with a ``[name]`` prefix when `echo`, appended to `stderr_file` if
    given). :attr:`ready` is set at its first stderr line and at its end."""

    def __init__(self, argv: Sequence[str], name: str, stdout: Any = subprocess.DEVNULL, echo: bool = True,
                 stderr_file: IO[str] | None = None) -> None:
        self.name = name
        self.argv = list(argv)
        self.lines: list[str] = []
        self.ready = threading.Event()
        self.echo = echo
        self.stderr_file = stderr_file
        self.p = subprocess.Popen(self.argv, stdout=stdout, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                                  text=True, bufsize=1, errors="replace")
        self.t = threading.Thread(target=self._read, daemon=True)
        self.t.start()

    def _read(self) -> None:
        assert self.p.stderr is not None
        for line in self.p.stderr:
            line = line.rstrip("\n")
            self.lines.append(line)
            if self.echo:
                print(f"  [{self.name}] {line}", file=sys.stderr, flush=True)
            if self.stderr_file is not None:
                self.stderr_file.write(line + "\n")
                self.stderr_file.flush()
            self.ready.set()
        self.ready.set()

    def running(self) -> bool:
        return self.p.poll() is None

    def last_line(self) -> str:
        """The last non-empty stderr line, or '' (waits briefly for the reader after an exit)."""
        if not self.running():
            self.t.join(timeout=2.0)
        return next((s for s in reversed(self.lines) if s.strip()), "")

    def send(self, sig: int) -> None:
        if self.p.poll() is None:
            self.p.send_signal(sig)

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 20.0) -> int:
        """Send `sig`, wait up to `timeout` s, then SIGKILL; the exit status."""
        self.send(sig)
        try:
            code = self.p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            code = self.p.wait()
        self.t.join(timeout=2.0)
        return code


def vcan_problem(channel: str) -> str | None:
    """Why SocketCAN interface `channel` cannot carry the closed loop here
    (no AF_CAN, no such interface, down, not MTU 72), or None when it can."""
    if not hasattr(socket, "AF_CAN"):
        return "this Python has no SocketCAN support"
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.close()
    except OSError:
        return "this kernel has no SocketCAN"
    d = Path("/sys/class/net") / channel
    if not d.is_dir():
        return f"no interface {channel}"
    try:
        flags = int((d / "flags").read_text().strip(), 16)
        mtu = int((d / "mtu").read_text().strip())
    except (OSError, ValueError):
        return f"{channel}: cannot read its state in {d}"
    if not flags & 0x1:   # IFF_UP
        return f"{channel} is down"
    if mtu != 72:
        return f"{channel} has MTU {mtu}, not 72 (CAN FD)"
    return None


def vbus_path() -> str:
    """``native`` or ``vm``: which path vbus takes here (``SEAMCTL_VBUS``, else ``vbus --check``)."""
    forced = os.environ.get("SEAMCTL_VBUS", "auto")
    if forced in ("native", "vm"):
        return forced
    r = subprocess.run([str(VBUS), "--check"], capture_output=True, text=True)
    text = (r.stdout + r.stderr).lower()
    return "native" if "path: native" in text else "vm"
