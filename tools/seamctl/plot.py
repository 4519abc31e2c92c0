"""``seamctl plot``: PNG plots of a bus log, optionally with the simulator's
ground truth.

Files written to the output directory (those whose data the log holds):

| file | what |
|---|---|
| ``forces.png`` | CTRL_STATUS f1..f3 against the set-points CTRL_MODEL fsp1..fsp3; with ``--truth`` the true normal forces of the expected contacts (dashed) |
| ``twist.png`` | CTRL_MODEL qd1..qd6: the commanded twist in the active model's basis, angular and linear columns apart |
| ``seam.png`` | CTRL_MODEL sigma, d1, d2 |
| ``normals.png`` | (``--truth``) angle between the estimated normals CTRL_MODEL n1..n3 and the true normals of the expected contacts |
| ``timing.png`` | CTRL_STATUS exec_us, and the inter-arrival time of JOINT_STATE frames, over time and as histograms |
| ``path.png`` | (``--truth``) the tool point (``tcp``) of the truth log: 3-D path and x, y, z over time |

Every time axis is seconds since the log's first frame; the background
shows the controller's state (CTRL_STATUS.state).

**Aligning the truth.** The truth log counts simulator steps (``step``, with
``t = step * step_s`` in simulated time); the bus log has receive
timestamps, and in lockstep the two clocks differ (the simulator waits for
each command). They are matched by step number: every JOINT_CMD carries the
``step`` of the JOINT_STATE it answers, and the controller sends JOINT_CMD
first and then, in the same cycle, CTRL_STATUS and CTRL_MODEL. So a
CTRL_MODEL frame belongs to the step of the last JOINT_CMD before it (if the
log has no JOINT_CMD: of the last JOINT_STATE). Bus step numbers wrap at
65536; they are unwrapped along the log, and the wrap count is chosen so
that the log's steps fall inside the truth log's range. Truth records of
other steps are put on the bus time axis by linear interpolation of
(step, timestamp) of those frames.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from seamctl import bus as busmod
from seamctl import cliargs
from seamctl import decode as decmod

__all__ = ["BusData", "Truth", "load_bus", "load_truth", "bus_steps", "normal_errors", "plot_all",
           "add_parser", "run_cli", "PLOTS"]

PLOTS = ("forces", "twist", "seam", "normals", "timing", "path")

#: Display names of the basis columns per active model (docs/controller.md 4.1):
#: (name, angular?) per column.
BASIS_COLUMNS: dict[int, list[tuple[str, bool]]] = {
    0: [("wx", True), ("wy", True), ("wz", True), ("vx", False), ("vy", False), ("vz", False)],
    1: [("wx", True), ("wy", True), ("wz", True), ("vx", False), ("vy", False)],
    2: [("Roll", True), ("Pitch", True), ("Yaw", True), ("Slide", False)],
    3: [("Slide_ij", False), ("Slide_ik", False), ("Rot_i", True)],
}
STATE_COLORS = {"IDLE": None, "ARMED": "#eeeeee", "APPROACH": "#fff2cc", "CONTACT": "#d9ead3",
                "RETRACT": "#cfe2f3", "FAULT": "#f4cccc"}
SLOT_COLORS = ("tab:blue", "tab:orange", "tab:green")


class PlotError(busmod.SeamctlError):
    """Nothing to plot, or a truth log that does not parse (names the file and line)."""


@dataclass
class Series:
    """Columns of one message: ``t`` (s since the log start) and signals."""
    t: list[float] = field(default_factory=list)
    cols: dict[str, list[float]] = field(default_factory=dict)

    def add(self, t: float, signals: dict[str, float], names: tuple[str, ...]) -> None:
        self.t.append(t)
        for n in names:
            self.cols.setdefault(n, []).append(float(signals[n]))

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class BusData:
    """What the plots need from a bus log."""
    path: str
    t0: float = 0.0
    status: Series = field(default_factory=Series)
    model: Series = field(default_factory=Series)
    joint_state: Series = field(default_factory=Series)
    joint_cmd: Series = field(default_factory=Series)
    stats: decmod.DecodeStats = field(default_factory=decmod.DecodeStats)
    states: dict[int, str] = field(default_factory=dict)
    bad: list[decmod.BadFrame] = field(default_factory=list)


_WANT = {
    "CTRL_STATUS": ("state", "model", "fault", "contacts", "f1", "f2", "f3", "residual", "exec_us"),
    "CTRL_MODEL": ("sigma", "d1", "d2", "qd1", "qd2", "qd3", "qd4", "qd5", "qd6", "n1x", "n1y", "n1z",
                   "n2x", "n2y", "n2z", "n3x", "n3y", "n3z", "fsp1", "fsp2", "fsp3"),
    "JOINT_STATE": ("step",),
    "JOINT_CMD": ("step",),
}


def load_bus(path: str, db: Any) -> BusData:
    """Decode the messages the plots use from the log `path` (bad frames
    are kept in ``bad`` and skipped)."""
    data = BusData(path)
    data.states = busmod.choices(db, "CTRL_STATUS", "state")
    ids = {db.get_message_by_name(n).frame_id: n for n in _WANT}
    target = {"CTRL_STATUS": data.status, "CTRL_MODEL": data.model, "JOINT_STATE": data.joint_state,
              "JOINT_CMD": data.joint_cmd}
    first = None
    for fr in decmod.decode_log(path, db, select=set(ids), stats=data.stats):
        if first is None:
            first = data.stats.first_timestamp
        if isinstance(fr, decmod.BadFrame):
            data.bad.append(fr)
            continue
        target[fr.name].add(fr.timestamp - (first or 0.0), fr.signals, _WANT[fr.name])
    data.t0 = first or 0.0
    return data


# ---- the truth log --------------------------------------------------------------------------


@dataclass
class Truth:
    """The parts of a ground-truth log the plots use."""
    path: str
    header: dict[str, Any]
    expect: list[tuple[int, str]]             #: (vertex, surface) per slot, in vertex order
    steps: list[int] = field(default_factory=list)
    tcp: list[tuple[float, float, float]] = field(default_factory=list)
    #: per slot: step -> (normal, surface name, in contact, force)
    vertex: list[dict[int, tuple[tuple[float, float, float], str | None, bool, float]]] = field(default_factory=list)


def load_truth(path: str) -> Truth:
    """Read a seamctl-sim ``--truth`` log (JSON lines: a header, then one
    record per step). PlotError names the file and line of a bad line; a
    truncated last line (a killed run) is ignored."""
    p = Path(path)
    try:
        fh = p.open(encoding="utf-8")
    except OSError as exc:
        raise PlotError(f"{path}: cannot read the truth log: {exc.strerror}") from None
    truth: Truth | None = None
    with fh:
        lines = fh.readlines()
    for no, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            if no == len(lines):
                break  # a partial last line
            raise PlotError(f"{path}:{no}: not JSON: {exc.msg}") from None
        if truth is None:
            if "scene" not in rec or "expect" not in rec:
                raise PlotError(f"{path}:{no}: expected the truth header (scene, expect, ...) first")
            expect = sorted((int(e["vertex"]), str(e["surface"])) for e in rec["expect"])
            truth = Truth(path, rec, expect, vertex=[{} for _ in expect])
            continue
        try:
            step = int(rec["step"])
            truth.steps.append(step)
            truth.tcp.append(tuple(float(c) for c in rec["tcp"]["p"]))  # type: ignore[arg-type]
            verts = {int(v["v"]): v for v in rec["vertices"]}
            for k, (vid, surface) in enumerate(truth.expect):
                v = verts.get(vid)
                if v is None:
                    continue
                n = v.get("normal")
                truth.vertex[k][step] = (tuple(float(c) for c in n) if n else (math.nan,) * 3,  # type: ignore[assignment]
                                         v.get("surface"), bool(v.get("contact")), float(v.get("force") or 0.0))
        except (KeyError, TypeError, ValueError) as exc:
            raise PlotError(f"{path}:{no}: not a truth record: missing or bad {exc}") from None
    if truth is None:
        raise PlotError(f"{path}: empty truth log")
    return truth


# ---- alignment ---------------------------------------------------------------------------------


def unwrap(steps: list[float], modulus: int = 65536) -> list[int]:
    """Unwrap step numbers that wrap at `modulus` (a backward jump of less
    than half the modulus stays backward)."""
    out: list[int] = []
    for s in steps:
        s = int(s)
        if not out:
            out.append(s)
            continue
        prev = out[-1]
        d = (s - prev % modulus) % modulus
        if d > modulus // 2:
            d -= modulus
        out.append(prev + d)
    return out


def bus_steps(data: BusData, truth_range: tuple[int, int] | None = None) -> tuple[list[float], list[int]]:
    """(times, unwrapped step numbers) of the frames that carry the step of
    a cycle: JOINT_CMD if the log has it, else JOINT_STATE. With
    `truth_range`, the wrap count is chosen to fall inside it."""
    src = data.joint_cmd if len(data.joint_cmd) else data.joint_state
    steps = unwrap(src.cols.get("step", []))
    if steps and truth_range is not None:
        lo, hi = truth_range
        best, best_k = -1, 0
        base = steps[0]
        for k in range(0, max(1, (hi - base) // 65536 + 2)):
            off = k * 65536
            inside = sum(1 for s in (steps[0], steps[len(steps) // 2], steps[-1]) if lo <= s + off <= hi)
            if inside > best:
                best, best_k = inside, k
        steps = [s + best_k * 65536 for s in steps]
    return list(src.t), steps


def step_of(times: list[float], steps: list[int], t: float) -> int | None:
    """The step of the last step-carrying frame at or before time `t`."""
    import bisect
    i = bisect.bisect_right(times, t) - 1
    return steps[i] if i >= 0 else None


def normal_errors(data: BusData, truth: Truth) -> list[tuple[list[float], list[float], list[bool]]]:
    """Per slot: (times, angle error in degrees, in contact) of every
    CTRL_MODEL frame whose step the truth has and whose estimate is
    non-zero, where the truth vertex faces its expected surface."""
    times, steps = bus_steps(data, (truth.steps[0], truth.steps[-1]) if truth.steps else None)
    out = []
    for k, (_vid, surface) in enumerate(truth.expect[:3]):
        ts, errs, contact = [], [], []
        nx, ny, nz = (data.model.cols.get(f"n{k + 1}{a}", []) for a in "xyz")
        for i, t in enumerate(data.model.t):
            s = step_of(times, steps, t)
            rec = truth.vertex[k].get(s) if s is not None else None
            if rec is None:
                continue
            tn, surf, in_contact, _ = rec
            est = (nx[i], ny[i], nz[i])
            ne = math.sqrt(sum(c * c for c in est))
            nt = math.sqrt(sum(c * c for c in tn))
            if ne < 0.5 or not nt > 0.5 or (surf is not None and surf != surface):
                continue
            c = sum(a * b for a, b in zip(est, tn)) / (ne * nt)
            ts.append(t)
            errs.append(math.degrees(math.acos(max(-1.0, min(1.0, c)))))
            contact.append(in_contact)
        out.append((ts, errs, contact))
    return out


def truth_on_bus_time(data: BusData, truth: Truth) -> tuple[list[int], list[float]]:
    """Truth steps that lie within the bus log, and their bus times."""
    import numpy as np
    times, steps = bus_steps(data, (truth.steps[0], truth.steps[-1]) if truth.steps else None)
    if len(steps) < 2:
        return [], []
    order = np.argsort(steps, kind="stable")
    s_arr = np.asarray(steps, dtype=float)[order]
    t_arr = np.asarray(times, dtype=float)[order]
    sel = [s for s in truth.steps if s_arr[0] <= s <= s_arr[-1]]
    return sel, list(np.interp(sel, s_arr, t_arr))


# ---- drawing ---------------------------------------------------------------------------------------


def _pyplot() -> Any:
    import matplotlib
    matplotlib.use("Agg")   # files only, never a display
    import matplotlib.pyplot as plt
    return plt


def _shade(ax: Any, data: BusData, legend: bool = False) -> None:
    """Background spans by controller state."""
    st = data.status
    if not len(st):
        return
    names = [data.states.get(int(c), str(int(c))) for c in st.cols["state"]]
    start = 0
    seen: set[str] = set()
    for i in range(1, len(names) + 1):
        if i == len(names) or names[i] != names[start]:
            color = STATE_COLORS.get(names[start])
            if color:
                end = st.t[i] if i < len(names) else st.t[-1]
                label = names[start] if legend and names[start] not in seen else None
                seen.add(names[start])
                ax.axvspan(st.t[start], end, color=color, alpha=0.8, lw=0, zorder=0, label=label)
            start = i


def _finish(fig: Any, path: Path, written: list[Path]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt
    plt.close(fig)
    written.append(path)


def _title(data: BusData, what: str) -> str:
    return f"{what} — {Path(data.path).name}"


def _dominant_model(data: BusData) -> int:
    st = data.status
    models = [int(m) for m, s in zip(st.cols.get("model", []), st.cols.get("state", []))
              if data.states.get(int(s)) == "CONTACT"]
    if not models:
        models = [int(m) for m in st.cols.get("model", [])]
    return Counter(models).most_common(1)[0][0] if models else 0


def plot_forces(plt: Any, data: BusData, out: Path, written: list[Path], truth: Truth | None) -> None:
    if not len(data.status):
        return
    fig, ax = plt.subplots(figsize=(12.5, 5.5))
    _shade(ax, data, legend=True)
    n_slots = 3
    for k in range(n_slots):
        f = data.status.cols[f"f{k + 1}"]
        sp = data.model.cols.get(f"fsp{k + 1}", [])
        if not any(abs(v) > 1e-9 for v in f) and not any(abs(v) > 1e-9 for v in sp) and k > 0:
            continue
        ax.plot(data.status.t, f, color=SLOT_COLORS[k], lw=1.2, label=f"f{k + 1}: slot {k} identified (CTRL_STATUS)")
        if sp:
            ax.plot(data.model.t, sp, color=SLOT_COLORS[k], lw=1.0, ls=":", label=f"fsp{k + 1}: slot {k} set-point")
    if truth is not None:
        steps, t_bus = truth_on_bus_time(data, truth)
        for k in range(min(3, len(truth.expect))):
            vals = [truth.vertex[k].get(s, (None, None, False, math.nan))[3] for s in steps]
            if vals:
                ax.plot(t_bus, vals, color=SLOT_COLORS[k], lw=0.8, ls="--", alpha=0.8,
                        label=f"slot {k} true normal force (v{truth.expect[k][0]} on {truth.expect[k][1]})")
    ax.set_xlabel("time since log start (s)")
    ax.set_ylabel("contact force (N)")
    ax.set_title(_title(data, "Contact forces and set-points"))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
    _finish(fig, out / "forces.png", written)


def plot_twist(plt: Any, data: BusData, out: Path, written: list[Path]) -> None:
    if not len(data.model):
        return
    model = _dominant_model(data)
    cols = BASIS_COLUMNS.get(model, BASIS_COLUMNS[0])
    fig, (ax_w, ax_v) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    any_w = any_v = False
    for c in range(6):
        series = data.model.cols[f"qd{c + 1}"]
        if c < len(cols):
            name, angular = cols[c]
            label = f"qd{c + 1}: {name}"
        else:
            # beyond the contact model's basis: a column of the general (free-motion)
            # basis used while contacts are missing, e.g. vz during the approach
            if not any(abs(v) > 0 for v in series):
                continue
            name, angular = BASIS_COLUMNS[0][c]
            label = f"qd{c + 1}: {name} of the free-motion basis (approach)"
        ax = ax_w if angular else ax_v
        vals = series if angular else [v * 1e3 for v in series]
        ax.plot(data.model.t, vals, lw=1.2, label=label)
        any_w |= angular
        any_v |= not angular
    _shade(ax_w, data, legend=True)
    _shade(ax_v, data)
    for ax in (ax_w, ax_v):
        ax.grid(True, alpha=0.3)
    ax_w.set_ylabel("angular rate (rad/s)")
    ax_v.set_ylabel("linear rate (mm/s)")
    if any_w:
        ax_w.legend(loc="best", fontsize=8)
    else:
        ax_w.text(0.5, 0.5, "no angular column in this basis", ha="center", va="center", transform=ax_w.transAxes)
    if any_v:
        ax_v.legend(loc="best", fontsize=8)
    ax_v.set_xlabel("time since log start (s)")
    ax_w.set_title(_title(data, f"Commanded twist in the model's basis (CTRL_MODEL qd1..qd6; model {model}: "
                            + ", ".join(n for n, _ in cols) + ")"), fontsize=10)
    _finish(fig, out / "twist.png", written)


def plot_seam(plt: Any, data: BusData, out: Path, written: list[Path]) -> None:
    if not len(data.model):
        return
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    m = data.model
    specs = [("sigma", [math.degrees(v) for v in m.cols["sigma"]], "sigma (deg)", "seam angle sigma"),
             ("d1", [v * 1e3 for v in m.cols["d1"]], "d1 (mm)", "d1: signed distance of contact 1 from the seam"),
             ("d2", [v * 1e3 for v in m.cols["d2"]], "d2 (mm)", "d2: distance of contact 2 from the seam")]
    for i, (ax, (_, vals, ylabel, label)) in enumerate(zip(axes, specs)):
        _shade(ax, data, legend=i == 0)
        ax.plot(m.t, vals, color="tab:purple", lw=1.2, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time since log start (s)")
    axes[0].set_title(_title(data, "Seam geometry of the two-point model (CTRL_MODEL)"))
    _finish(fig, out / "seam.png", written)


def plot_normals(plt: Any, data: BusData, truth: Truth, out: Path, written: list[Path]) -> None:
    if not len(data.model):
        return
    errs = normal_errors(data, truth)
    if not any(e[0] for e in errs):
        return
    fig, ax = plt.subplots(figsize=(12.5, 5))
    _shade(ax, data, legend=True)
    for k, (ts, e, contact) in enumerate(errs):
        if not ts:
            continue
        vid, surface = truth.expect[k]
        on = [v if c else math.nan for v, c in zip(e, contact)]
        off = [v if not c else math.nan for v, c in zip(e, contact)]
        ax.plot(ts, on, color=SLOT_COLORS[k], lw=1.3, label=f"slot {k} (v{vid} on {surface}), in contact")
        ax.plot(ts, off, color=SLOT_COLORS[k], lw=0.8, ls=":", label=f"slot {k}, not in contact")
    ax.set_xlabel("time since log start (s)")
    ax.set_ylabel("angle between estimate and true normal (deg)")
    ax.set_title(_title(data, "Normal estimation error (CTRL_MODEL n1..n3 vs truth; aligned by step)"))
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
    _finish(fig, out / "normals.png", written)


def plot_timing(plt: Any, data: BusData, out: Path, written: list[Path]) -> None:
    if not len(data.status) and len(data.joint_state) < 2:
        return
    import numpy as np
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), gridspec_kw={"width_ratios": [3, 1]})
    ex = data.status.cols.get("exec_us", [])
    if ex:
        _shade(axes[0][0], data)
        axes[0][0].plot(data.status.t, ex, ".", ms=2, color="tab:red", label="CTRL_STATUS exec_us")
        axes[0][0].set_ylabel("cycle execution time (us)")
        axes[0][0].legend(loc="upper right", fontsize=8)
        axes[0][1].hist(ex, bins=40, color="tab:red", alpha=0.8)
        axes[0][1].set_xlabel("exec_us (us)")
        axes[0][1].set_ylabel("CTRL_STATUS frames")
        med, p99 = np.percentile(ex, [50, 99])
        axes[0][1].set_title(f"median {med:.1f} us, p99 {p99:.1f} us", fontsize=9)
    js = data.joint_state.t
    if len(js) >= 2:
        dt = np.diff(np.asarray(js)) * 1e3
        _shade(axes[1][0], data)
        axes[1][0].plot(js[1:], dt, ".", ms=2, color="tab:blue", label="JOINT_STATE inter-arrival")
        axes[1][0].set_ylabel("inter-arrival time (ms)")
        axes[1][0].legend(loc="upper right", fontsize=8)
        axes[1][1].hist(dt, bins=40, color="tab:blue", alpha=0.8, log=True)
        axes[1][1].set_xlabel("inter-arrival (ms)")
        axes[1][1].set_ylabel("frames (log)")
        med, p99 = np.percentile(dt, [50, 99])
        axes[1][1].set_title(f"median {med:.3f} ms, p99 {p99:.3f} ms", fontsize=9)
    for row in axes:
        for ax in row:
            ax.grid(True, alpha=0.3)
    axes[1][0].set_xlabel("time since log start (s)")
    fig.suptitle(_title(data, "Cycle timing"))
    _finish(fig, out / "timing.png", written)


def plot_path(plt: Any, truth: Truth, out: Path, written: list[Path], data: BusData | None) -> None:
    if not truth.tcp:
        return
    import numpy as np
    p = np.asarray(truth.tcp) * 1e3
    fig = plt.figure(figsize=(11, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.2, label="tool point (tcp)")
    ax3.scatter(*p[0], color="tab:green", s=25, label="start")
    ax3.scatter(*p[-1], color="tab:red", s=25, label="end")
    centre = (p.max(axis=0) + p.min(axis=0)) / 2
    half = max(float((p.max(axis=0) - p.min(axis=0)).max()) / 2, 1.0)   # equal scales on the three axes
    ax3.set_xlim(centre[0] - half, centre[0] + half)
    ax3.set_ylim(centre[1] - half, centre[1] + half)
    ax3.set_zlim(centre[2] - half, centre[2] + half)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.legend(loc="upper left", fontsize=8)
    ax3.set_title("3-D path, base frame", fontsize=10)
    ax = fig.add_subplot(1, 2, 2)
    step_s = float(truth.header.get("step_s", 0.001))
    t = np.asarray(truth.steps) * step_s
    for c, name in enumerate("xyz"):
        ax.plot(t, p[:, c] - p[0, c], lw=1.2, label=f"{name} (start {p[0, c]:.1f} mm)")
    ax.set_xlabel("simulated time t = step x step_s (s)")
    ax.set_ylabel("displacement from start (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("tool point over time", fontsize=10)
    fig.suptitle(f"Tool path from the ground truth — {Path(truth.path).name} (scene {truth.header.get('scene')})")
    _finish(fig, out / "path.png", written)


def plot_all(data: BusData, out: Path, truth: Truth | None = None, only: set[str] | None = None) -> list[Path]:
    """Write every plot the data allows into `out`; returns the files."""
    plt = _pyplot()
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    want = only or set(PLOTS)
    if "forces" in want:
        plot_forces(plt, data, out, written, truth)
    if "twist" in want:
        plot_twist(plt, data, out, written)
    if "seam" in want:
        plot_seam(plt, data, out, written)
    if "normals" in want and truth is not None:
        plot_normals(plt, data, truth, out, written)
    if "timing" in want:
        plot_timing(plt, data, out, written)
    if "path" in want and truth is not None:
        plot_path(plt, truth, out, written, data)
    return written


# ---- the command line -----------------------------------------------------------------------------

DESCRIPTION = """\
Plot a seamctl bus log (any format `seamctl decode` reads) into PNG files:

  forces.png   CTRL_STATUS f1..f3 against the set-points CTRL_MODEL fsp1..3
               (with --truth: the true normal forces, dashed)
  twist.png    CTRL_MODEL qd1..qd6: the commanded twist in the active model's
               basis (Roll/Pitch/Yaw/Slide, Slide_ij/Slide_ik/Rot_i, ...)
  seam.png     CTRL_MODEL sigma, d1, d2 over time
  normals.png  (--truth) angle between the estimated normals n1..n3 and the
               true normals of the expected contacts
  timing.png   CTRL_STATUS exec_us and JOINT_STATE inter-arrival times
  path.png     (--truth) the tool point's path

The background shows the controller state. The truth log (seamctl-sim
--truth) is aligned by step number: a CTRL_MODEL frame belongs to the step of
the JOINT_CMD before it (which answers that JOINT_STATE step); bus steps wrap
at 65536 and are unwrapped (docs/tools.md, "Aligning the truth")."""

EPILOG = """\
examples:
  seamctl plot run.log -o plots/
  seamctl plot run.blf --truth truth.jsonl -o plots/
  seamctl plot build/ctrl-e2e.log -o build/plots --only forces,timing

exit status: 0 plots written (their paths on stdout), 2 an unreadable log
or truth file (the message names the file and line), 3 nothing to plot."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser("plot", help="PNG plots of a bus log (forces, twist, seam, normals, timing, path)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", metavar="LOG", help="bus log (.blf .asc .log .csv)")
    p.add_argument("--truth", metavar="TRUTH.jsonl", help="ground-truth log of seamctl-sim (--truth)")
    p.add_argument("-o", "--output", metavar="DIR", required=True, type=cliargs.output_dir,
                   help="directory for the PNG files")
    p.add_argument("--only", metavar="NAMES", help="comma-separated subset of: " + ", ".join(PLOTS))
    p.add_argument("--dbc", metavar="FILE", help="the DBC (default: the repository's)")
    p.set_defaults(func=run_cli)


def run_cli(args: Any) -> int:
    err = sys.stderr
    only = None
    if args.only:
        only = {s.strip() for s in args.only.split(",") if s.strip()}
        bad = only - set(PLOTS)
        if bad:
            print(f"seamctl plot: --only: unknown plot {', '.join(sorted(bad))} (expected {', '.join(PLOTS)})",
                  file=err)
            return 2
    try:
        db = busmod.load_dbc(args.dbc)
    except busmod.DbcError as exc:
        print(f"seamctl plot: {exc}", file=err)
        return 1
    try:
        data = load_bus(args.log, db)
        truth = load_truth(args.truth) if args.truth else None
    except (decmod.LogError, PlotError) as exc:
        print(f"seamctl plot: {exc}", file=err)
        return 2
    for b in data.bad[:10]:
        print(f"seamctl plot: {args.log}: t={b.timestamp:.6f}: {b.text}: skipped", file=err)
    if len(data.bad) > 10:
        print(f"seamctl plot: {args.log}: ... {len(data.bad) - 10} more bad frames skipped", file=err)
    written = plot_all(data, Path(args.output), truth, only)
    if not written:
        print(f"seamctl plot: {args.log}: nothing to plot (no CTRL_STATUS, CTRL_MODEL or JOINT_STATE frames)",
              file=err)
        return 3
    for w in written:
        print(w)
    return 0
