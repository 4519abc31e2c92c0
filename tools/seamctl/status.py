"""``seamctl status``: the controller, live (CTRL_STATUS and CTRL_MODEL).

On a terminal the block of lines is redrawn in place four times a second;
otherwise one summary line is printed per second (for logs). ``--once``
prints one snapshot as JSON and exits.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import IO, Any

from seamctl import program as programmod
from seamctl import bus as busmod
from seamctl import cliargs

__all__ = ["render", "snapshot", "add_parser", "run_cli"]

EXIT_TIMEOUT = cliargs.EXIT_TIMEOUT


def _status_name(code: int) -> str:
    """The core's name of a status code, or the number where the core library is not at hand."""
    try:
        from seamctl._core import status_name
        return status_name(code)
    except (ImportError, OSError, RuntimeError):  # RuntimeError: _core.LibraryError, no core library built
        return f"status {code}"


def snapshot(ctl: Any) -> dict[str, Any]:
    """The latest reports as a JSON-ready dict."""
    st, mo = ctl.latest, ctl.latest_model
    return {
        "channel": ctl.channel,
        "status": st.as_dict() if st is not None else None,
        "model": mo.as_dict() if mo is not None else None,
        "frames_received": dict(ctl.frames_received),
        "rx_rejected": dict(ctl.rx_rejected),
    }


def _vec(v: Any) -> str:
    return "(" + " ".join(f"{c:+.3f}" for c in v) + ")"


def render(ctl: Any, rate: float, color: bool = False) -> list[str]:
    """The lines of the live view."""
    st, mo = ctl.latest, ctl.latest_model
    head = f"seamctl status  {ctl.channel}  {time.strftime('%H:%M:%S')}"
    if st is None:
        return [head, f"waiting for CTRL_STATUS on {ctl.channel} ... (is seamctl-controller running?)"]
    age = st.age()
    head += f"  CTRL_STATUS {rate:.0f}/s, last {age:.2f} s ago" + ("  (SILENT)" if age > 1.0 else "")
    fault = st.fault
    if color and st.state == "FAULT":
        fault = f"\x1b[1;31m{fault}\x1b[0m"
    made = " ".join(str(k) for k in st.made) or "none"
    lines = [
        head,
        f"state    {st.state:<9} fault {fault:<14} model {st.model}  contacts 0b{st.contacts:03b} (made: {made})",
    ]
    sp = mo.setpoints if mo is not None else (math.nan,) * 3
    lines.append("forces   " + "   ".join(f"f{k + 1} {st.forces[k]:7.2f} N (set {sp[k]:6.2f})" for k in range(3))
                 + f"   residual {st.residual:.2f} N")
    if mo is not None:
        lines.append(f"seam     sigma {math.degrees(mo.sigma):6.2f} deg   d1 {mo.d1 * 1e3:8.3f} mm   "
                     f"d2 {mo.d2 * 1e3:8.3f} mm   travel {st.travel * 1e3:.1f} mm")
        lines.append("rates    " + " ".join(f"{r:+.4f}" for r in mo.rates) + "   (basis coordinates)")
        lines.append("normals  " + "  ".join(f"n{k + 1} {_vec(n)}" for k, n in enumerate(mo.normals)))
        if mo.model_status:
            lines.append(f"model    degenerate ({_status_name(mo.model_status)}): the general model of the same "
                         "contacts runs, LOCAL motion only")
        if mo.program_error != "NONE":
            where = "the program" if mo.program_error_segment is None else f"segment {mo.program_error_segment}"
            lines.append(f"program  refused at ARM: {mo.program_error} of {where}")
    else:
        lines.append(f"travel   {st.travel * 1e3:.1f} mm   (no CTRL_MODEL yet)")
    if st.segment is not None or st.segment_event:
        lines.append(f"program  segment {'-' if st.segment is None else st.segment}   last transition: "
                     f"{programmod.describe_event(ctl.db, st.segment_event)}")
    rej = ", ".join(f"{k} {v}" for k, v in ctl.rx_rejected.items())
    lines.append(f"counters cycle {st.cycle}  rx_errors {st.rx_errors}  rx_dropped {st.rx_dropped}  stale {st.stale}  late {st.late}  "
                 f"exec {st.exec_us:.1f} us" + (f"  (rejected here: {rej})" if rej else ""))
    lines.append(f"rejects  {st.rejects}  last {st.reject_reason} 0x{st.reject_id:03X}  window {st.reject_window}"
                 + (f"  RESET refused: {st.reset_refused} still holds" if st.reset_refused != "NONE" else ""))
    return lines


DESCRIPTION = """\
Show seamctl-controller live: state, active model, latched fault, contacts,
forces against their set-points, seam geometry, basis rates, estimated
normals, and the controller's counters (cycle, rx_errors, rx_dropped: the
frames the kernel dropped for its socket, stale, late, execution time), from CTRL_STATUS and CTRL_MODEL (CRC and alive counter
checked). Redraws in place on a terminal; --once prints one JSON snapshot:
{"channel", "status": {state, fault, model, contacts, forces, residual,
cycle, rx_errors, rx_dropped, stale, late, exec_us, travel, made, age, ...}, "model":
{sigma, d1, d2, rates, normals, setpoints, model_status, ...} or null, "frames_received",
"rx_rejected"}."""

EPILOG = """\
examples:
  seamctl status --can vcan0
  seamctl status --can vcan0 --once | python3 -m json.tool
  tools/vbus/vbus -- seamctl status --once --timeout 5

exit status: 0 (live: after Ctrl-C), 1 the interface cannot be opened,
4 --once: no CTRL_STATUS within --timeout."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser("status", help="show the controller live (or --once as JSON)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    cliargs.add_bus_arguments(p)
    p.add_argument("--once", action="store_true", help="print one snapshot as JSON and exit")
    p.add_argument("--timeout", type=cliargs.seconds(), default=2.0, metavar="S",
                   help="--once: wait at most S seconds for a CTRL_STATUS (default 2)")
    p.add_argument("--refresh", type=cliargs.seconds(), default=0.25, metavar="S",
                   help="redraw period (default 0.25 s; at least 0.05)")
    p.add_argument("--dbc", metavar="FILE", help="the DBC (default: the repository's)")
    p.set_defaults(func=run_cli)


def _live(ctl: Any, out: IO[str], refresh: float) -> None:
    tty = bool(getattr(out, "isatty", lambda: False)())
    shown = 0
    last_n, last_t = ctl.frames_received["CTRL_STATUS"], time.monotonic()
    rate = 0.0
    next_line = 0.0
    while True:
        time.sleep(refresh)
        now = time.monotonic()
        n = ctl.frames_received["CTRL_STATUS"]
        if now - last_t >= 1.0:
            rate = (n - last_n) / (now - last_t)
            last_n, last_t = n, now
        if tty:
            lines = render(ctl, rate, color=True)
            if shown:
                out.write(f"\x1b[{shown}F")
            for line in lines:
                out.write(line + "\x1b[K\n")
            for _ in range(shown - len(lines)):
                out.write("\x1b[K\n")
            shown = max(shown, len(lines))
            out.flush()
        elif now >= next_line:
            next_line = now + 1.0
            st = ctl.latest
            out.write((st.describe() if st is not None else f"waiting for CTRL_STATUS on {ctl.channel}") + "\n")
            out.flush()


def run_cli(args: Any) -> int:
    from seamctl import api
    err = sys.stderr
    try:
        ctl = api.connect(dbc=args.dbc, heartbeat_timeout=None, keys=False, **cliargs.bus_config(args))
    except (busmod.BusError, busmod.DbcError) as exc:
        print(f"seamctl status: {exc}", file=err)
        return cliargs.EXIT_ENV
    try:
        if args.once:
            try:
                ctl.status(timeout=args.timeout)
            except api.Timeout:
                print(f"seamctl status: no CTRL_STATUS on {ctl.channel} within {args.timeout:g} s "
                      "(is seamctl-controller running?)", file=err)
                return EXIT_TIMEOUT
            try:
                ctl.model_report(timeout=0.2)
            except api.Timeout:
                pass
            print(json.dumps(snapshot(ctl), indent=2))
            return 0
        try:
            _live(ctl, sys.stdout, max(0.05, args.refresh))
        except KeyboardInterrupt:
            return 0
    finally:
        ctl.close()
    return 0
