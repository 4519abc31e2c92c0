"""``seamctl plot``: PNG plots of a bus log, optionally with the simulator's
ground truth.

Files written to the output directory (those whose data the log holds):

| file | what |
|---|---|
| ``forces.png`` | CTRL_STATUS f1..f3 against the set-points CTRL_MODEL fsp1..fsp3; with ``--truth`` the true normal forces of the expected contacts (dashed) |
| ``twist.png`` | CTRL_MODEL qd1..qd6: the commanded twist in the active model's basis, angular and linear columns apart |
| ``seam.png`` | CTRL_MODEL sigma, d1, d2 (while the two-point model is in contact) |
| ``normals.png`` | (``--truth``) angle between the estimated normals CTRL_MODEL n1..n3 and the true normals of the expected contacts |
| ``timing.png`` | CTRL_STATUS exec_us, and the inter-arrival time of JOINT_STATE frames against the nominal period, over time and as histograms |
| ``path.png`` | (``--truth``) the tool point (``tcp``) of the truth log: 3-D path, its largest projection, x, y, z and the rotation over time |

**One time base.** Every time axis is simulated time by default: a frame's
step (by the rule of :mod:`seamctl.align`) times the simulator's step
(``step_s`` of the truth header, else :data:`DEFAULT_STEP_S`), so a plot of
the bus log and one of the truth agree, however slowly a lockstep run went.
``time="log"`` (``--time log``) uses seconds since the log's first frame
instead; a log without JOINT_CMD or JOINT_STATE frames has only that. The
background shows the controller's state (CTRL_STATUS.state).

**Slots** are numbered 1..3 as on the wire (f1..f3, fsp1..fsp3, n1..n3); a
slot that no frame uses (no set-point, force, contact bit or expected
contact) is left out. **Gaps**, not zeros, where there is no data: sigma, d1
and d2 outside CONTACT with the two-point model, a slot's normal error
before its first contact (the controller's first estimate).

**Aligning the truth**: :mod:`seamctl.align` (a frame belongs to the step of
the last JOINT_CMD at or before it).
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

from seamctl import align
from seamctl import bus as busmod
from seamctl import cliargs
from seamctl import decode as decmod

__all__ = ["BusData", "Truth", "load_bus", "load_truth", "bus_steps", "normal_errors", "plot_all",
           "add_parser", "run_cli", "PLOTS", "NEEDS_TRUTH", "DEFAULT_STEP_S", "MissingExtra", "require_extra"]

PLOTS = ("forces", "twist", "seam", "normals", "timing", "path")
#: The plots drawn from the truth log only (``--truth``).
NEEDS_TRUTH = ("normals", "path")
#: Simulated time per step without a truth log (s): the simulator's and the controller's default period.
DEFAULT_STEP_S = 0.001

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


class MissingExtra(busmod.SeamctlError):
    """An optional dependency of a command is not installed (names the extra)."""


def require_extra(command: str, extra: str, modules: tuple[str, ...]) -> None:
    """Raise MissingExtra naming the pip extra if one of `modules` cannot be imported."""
    import importlib.util
    for m in modules:
        try:
            found = importlib.util.find_spec(m) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            raise MissingExtra(f"{command.removeprefix('seamctl ')} needs {m}, which is not installed: "
                               f"pip install 'seamctl[{extra}]' (the `{extra}` extra)")


@dataclass
class Series:
    """Columns of one message: ``t`` (s since the log start), ``x`` (the
    plots' time base, see :func:`set_time_base`; ``t`` until then) and signals."""
    t: list[float] = field(default_factory=list)
    cols: dict[str, list[float]] = field(default_factory=dict)
    x: list[float] = field(default_factory=list)

    def add(self, t: float, signals: dict[str, float], names: tuple[str, ...]) -> None:
        self.t.append(t)
        self.x.append(t)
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
    time_base: str = "log"        #: "sim" or "log", set by set_time_base
    step_s: float = DEFAULT_STEP_S
    track: align.StepTrack = field(default_factory=align.StepTrack)

    def series(self) -> tuple[Series, ...]:
        return (self.status, self.model, self.joint_state, self.joint_cmd)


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
    # a secured variant (JOINT_STATE_SEC where the sensor streams are authenticated) is its base's series
    base = {v: b for v, b in busmod.secured_variants(db).items() if b in _WANT}
    ids = {db.get_message_by_name(n).frame_id: n for n in [*_WANT, *base]}
    target = {"CTRL_STATUS": data.status, "CTRL_MODEL": data.model, "JOINT_STATE": data.joint_state,
              "JOINT_CMD": data.joint_cmd}
    target.update({v: target[b] for v, b in base.items()})
    first = None
    for fr in decmod.decode_log(path, db, select=set(ids), stats=data.stats):
        if first is None:
            first = data.stats.first_timestamp
        if isinstance(fr, decmod.BadFrame):
            data.bad.append(fr)
            continue
        target[fr.name].add(fr.timestamp - (first or 0.0), fr.signals, _WANT[base.get(fr.name, fr.name)])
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
    #: the tcp's rotation, row-major (9 numbers; empty where the record has none)
    rot: list[tuple[float, ...]] = field(default_factory=list)
    #: per slot: step -> (normal, surface name, in contact, force)
    vertex: list[dict[int, tuple[tuple[float, float, float], str | None, bool, float]]] = field(default_factory=list)


#: The longest truth record: SIM_TRUTH_MAX of sim/truth.h.
MAX_TRUTH_LINE = 16384


def load_truth(path: str) -> Truth:
    """Read a seamctl-sim ``--truth`` log (JSON lines: a header, then one
    record per step). PlotError names the file and line of a bad line; a
    truncated last line (a killed run) is ignored."""
    p = Path(path)
    if p.is_dir():
        raise PlotError(f"{path}: is a directory, not a truth log")
    try:
        with p.open(encoding="utf-8") as fh:
            lines = list(cliargs.bounded_lines(fh, MAX_TRUTH_LINE, path))
    except cliargs.InputFileError as exc:
        raise PlotError(f"{exc}: not a truth log") from None
    except OSError as exc:
        raise PlotError(f"{path}: cannot read the truth log: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise PlotError(f"{path}: not a truth log (not UTF-8 text: {exc.reason} at byte {exc.start})") from None
    truth: Truth | None = None
    for no, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except (json.JSONDecodeError, RecursionError) as exc:
            if no == len(lines):
                break  # a partial last line
            why = exc.msg if isinstance(exc, json.JSONDecodeError) else "nested too deeply"
            raise PlotError(f"{path}:{no}: not JSON: {why}") from None
        if not isinstance(rec, dict):
            raise PlotError(f"{path}:{no}: expected a JSON object, got {type(rec).__name__}")
        if truth is None:
            if "scene" not in rec or "expect" not in rec:
                raise PlotError(f"{path}:{no}: expected the truth header (scene, expect, ...) first")
            try:
                expect = sorted((int(e["vertex"]), str(e["surface"])) for e in rec["expect"])
            except (KeyError, TypeError, ValueError) as exc:
                raise PlotError(f"{path}:{no}: bad truth header: expect: missing or bad {exc}") from None
            truth = Truth(path, rec, expect, vertex=[{} for _ in expect])
            continue
        try:
            step = int(rec["step"])
            tcp = tuple(float(c) for c in rec["tcp"]["p"])
            rot = tuple(float(c) for c in rec["tcp"].get("R", ()))
            if len(tcp) != 3 or len(rot) not in (0, 9):
                raise ValueError("tcp")
            verts = {int(v["v"]): v for v in rec["vertices"]}
            per = []
            for vid, _surface in truth.expect:
                v = verts.get(vid)
                if v is None:
                    per.append(None)
                    continue
                n = v.get("normal")
                per.append((tuple(float(c) for c in n) if n else (math.nan,) * 3,
                            v.get("surface"), bool(v.get("contact")), float(v.get("force") or 0.0)))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise PlotError(f"{path}:{no}: not a truth record: missing or bad {exc}") from None
        truth.steps.append(step)
        truth.tcp.append(tcp)  # type: ignore[arg-type]
        truth.rot.append(rot)  # type: ignore[arg-type]
        for k, rec_k in enumerate(per):
            if rec_k is not None:
                truth.vertex[k][step] = rec_k  # type: ignore[assignment]
    if truth is None:
        raise PlotError(f"{path}: empty truth log")
    return truth


# ---- alignment and the time base ------------------------------------------------------------

unwrap = align.unwrap


def step_track(data: BusData, truth: Truth | None = None) -> align.StepTrack:
    """The log's step track (:mod:`seamctl.align`), on the log-relative times ``t``."""
    rng = (min(truth.steps), max(truth.steps)) if truth is not None and truth.steps else None
    return align.StepTrack.from_frames((data.joint_cmd.t, data.joint_cmd.cols.get("step", [])),
                                       (data.joint_state.t, data.joint_state.cols.get("step", [])), rng)


def bus_steps(data: BusData, truth_range: tuple[int, int] | None = None) -> tuple[list[float], list[int]]:
    """(times, unwrapped step numbers) of the frames that carry the step of
    a cycle: JOINT_CMD if the log has it, else JOINT_STATE. With
    `truth_range`, the wrap count is chosen to fall inside it."""
    tr = align.StepTrack.from_frames((data.joint_cmd.t, data.joint_cmd.cols.get("step", [])),
                                     (data.joint_state.t, data.joint_state.cols.get("step", [])), truth_range)
    return tr.times, tr.steps


def set_time_base(data: BusData, truth: Truth | None = None, time: str = "sim") -> str:
    """Set every series' ``x`` to simulated time (``time="sim"``: the frame's
    step times ``step_s``) or to log time (``"log"``); returns the base used
    ("log" when the log carries no steps). Frames before the first
    step-carrying frame have no simulated time and get NaN."""
    data.track = step_track(data, truth)
    if truth is not None:
        data.step_s = float(truth.header.get("step_s") or DEFAULT_STEP_S)
    if time == "log" or not len(data.track):
        for ser in data.series():
            ser.x = list(ser.t)
        data.time_base = "log"
        return "log"
    for ser in data.series():
        xs = []
        for t in ser.t:
            st = data.track.step_at(t)
            xs.append(st * data.step_s if st is not None else math.nan)
        ser.x = xs
    data.time_base = "sim"
    return "sim"


def time_label(data: BusData) -> str:
    if data.time_base == "sim":
        return f"simulated time, step x {data.step_s * 1e3:g} ms (s)"
    return "time since log start (s)"


def step_x(data: BusData, steps: list[int]) -> tuple[list[int], list[float]]:
    """Those of the (truth) `steps` within the bus log, and their places on the plots' time axis."""
    sel, t_bus = data.track.bus_times(steps) if len(data.track) else ([], [])
    if data.time_base == "sim":
        return sel, [s * data.step_s for s in sel]
    return sel, t_bus


def step_of(times: list[float], steps: list[int], t: float) -> int | None:
    """The step of the last step-carrying frame at or before time `t`."""
    return align.StepTrack(times, steps).step_at(t)


def first_contact(data: BusData, slot: int) -> float | None:
    """Log time of the first CTRL_STATUS with the contact bit of `slot` (0-based) set."""
    for t, c in zip(data.status.t, data.status.cols.get("contacts", [])):
        if int(c) >> slot & 1:
            return t
    return None


def normal_errors(data: BusData, truth: Truth) -> list[tuple[list[float], list[float], list[bool]]]:
    """Per expected slot: (log times, angle error in degrees, in contact) of
    every CTRL_MODEL frame from the slot's first contact on (before it the
    controller has no estimate of its own) whose step the truth has and
    whose estimate is non-zero, where the truth vertex faces its expected
    surface."""
    track = data.track if len(data.track) else step_track(data, truth)
    out = []
    for k, (_vid, surface) in enumerate(truth.expect[:3]):
        ts: list[float] = []
        errs: list[float] = []
        contact: list[bool] = []
        t_first = first_contact(data, k)
        nx, ny, nz = (data.model.cols.get(f"n{k + 1}{a}", []) for a in "xyz")
        for i, t in enumerate(data.model.t):
            if t_first is None or t < t_first:
                continue
            s = track.step_at(t)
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


def used_slots(data: BusData, truth: Truth | None = None) -> list[int]:
    """0-based slots some frame uses: a set-point, a force, a contact bit, or an expected contact."""
    used = set(range(min(3, len(truth.expect)))) if truth is not None else set()
    for k in range(3):
        if any(abs(v) > 1e-9 for v in data.status.cols.get(f"f{k + 1}", [])) or \
           any(abs(v) > 1e-9 for v in data.model.cols.get(f"fsp{k + 1}", [])) or \
           any(int(c) >> k & 1 for c in data.status.cols.get("contacts", [])):
            used.add(k)
    return sorted(used)


def _at_status(data: BusData, t: float) -> tuple[str | None, int | None]:
    """(state name, model) of the last CTRL_STATUS at or before log time `t`."""
    import bisect
    i = bisect.bisect_right(data.status.t, t) - 1
    if i < 0:
        return None, None
    return (data.states.get(int(data.status.cols["state"][i])), int(data.status.cols["model"][i]))


def seam_values(data: BusData) -> dict[str, list[float]]:
    """CTRL_MODEL sigma, d1, d2 where the two-point model is in contact (the
    last CTRL_STATUS says CONTACT, model 2); NaN elsewhere."""
    out: dict[str, list[float]] = {n: [] for n in ("sigma", "d1", "d2")}
    for i, t in enumerate(data.model.t):
        state, model = _at_status(data, t)
        ok = state == "CONTACT" and model == 2
        for n in out:
            out[n].append(data.model.cols[n][i] if ok else math.nan)
    return out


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
            x0 = st.x[start]
            x1 = st.x[i] if i < len(names) else st.x[-1]
            if color and not (math.isnan(x0) or math.isnan(x1)):
                label = names[start] if legend and names[start] not in seen else None
                seen.add(names[start])
                ax.axvspan(x0, x1, color=color, alpha=0.8, lw=0, zorder=0, label=label)
            start = i


def _marks(ax: Any, data: BusData, marks: dict[str, int] | None, label: bool = False) -> None:
    """Vertical lines at the steps of `marks` (e.g. the start of each task phase)."""
    for name, step in (marks or {}).items():
        _sel, xs = step_x(data, [step])
        for x in xs:
            ax.axvline(x, color="grey", lw=0.7, ls="--", zorder=1)
            if label:
                ax.text(x, 1.0, name, transform=ax.get_xaxis_transform(), va="bottom", fontsize=7)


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


def plot_forces(plt: Any, data: BusData, out: Path, written: list[Path], truth: Truth | None,
                marks: dict[str, int] | None = None) -> None:
    if not len(data.status):
        return
    fig, ax = plt.subplots(figsize=(12.5, 5.5))
    _shade(ax, data, legend=True)
    _marks(ax, data, marks, label=True)
    for k in used_slots(data, truth):
        f = data.status.cols[f"f{k + 1}"]
        sp = data.model.cols.get(f"fsp{k + 1}", [])
        ax.plot(data.status.x, f, color=SLOT_COLORS[k], lw=1.2, label=f"slot {k + 1}: f{k + 1} identified (CTRL_STATUS)")
        if sp:
            ax.plot(data.model.x, sp, color=SLOT_COLORS[k], lw=1.0, ls=":", label=f"slot {k + 1}: fsp{k + 1} set-point")
    if truth is not None:
        for k in range(min(3, len(truth.expect))):
            have = sorted(truth.vertex[k])
            steps, xs = step_x(data, have)
            vals = [truth.vertex[k][s][3] for s in steps]
            if vals:
                ax.plot(xs, vals, color=SLOT_COLORS[k], lw=0.8, ls="--", alpha=0.8,
                        label=f"slot {k + 1}: true normal force (v{truth.expect[k][0]} on {truth.expect[k][1]})")
    ax.set_xlabel(time_label(data))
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
        ax.plot(data.model.x, vals, lw=1.2, label=label)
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
    ax_v.set_xlabel(time_label(data))
    ax_w.set_title(_title(data, f"Commanded twist in the model's basis (CTRL_MODEL qd1..qd6; model {model}: "
                            + ", ".join(n for n, _ in cols) + ")"), fontsize=10)
    _finish(fig, out / "twist.png", written)


def plot_seam(plt: Any, data: BusData, out: Path, written: list[Path]) -> None:
    if not len(data.model):
        return
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    m = data.model
    v = seam_values(data)
    specs = [([math.degrees(x) for x in v["sigma"]], "sigma (deg)", "seam angle sigma"),
             ([x * 1e3 for x in v["d1"]], "d1 (mm)", "d1: signed distance of contact 1 from the seam"),
             ([x * 1e3 for x in v["d2"]], "d2 (mm)", "d2: distance of contact 2 from the seam")]
    for i, (ax, (vals, ylabel, label)) in enumerate(zip(axes, specs)):
        _shade(ax, data, legend=i == 0)
        ax.plot(m.x, vals, color="tab:purple", lw=1.2, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel(time_label(data))
    axes[0].set_title(_title(data, "Seam geometry of the two-point model (CTRL_MODEL; gaps: not in CONTACT "
                                   "with model 2)"), fontsize=10)
    _finish(fig, out / "seam.png", written)


def _x_of(data: BusData, ser: Series, ts: list[float]) -> list[float]:
    """Plot-axis values of the log times `ts` of frames of `ser`."""
    lookup = dict(zip(ser.t, ser.x))
    return [lookup.get(t, math.nan) for t in ts]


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
        xs = _x_of(data, data.model, ts)
        on = [v if c else math.nan for v, c in zip(e, contact)]
        off = [v if not c else math.nan for v, c in zip(e, contact)]
        ax.plot(xs, on, color=SLOT_COLORS[k], lw=1.3, label=f"slot {k + 1}: n{k + 1} (v{vid} on {surface}), in contact")
        ax.plot(xs, off, color=SLOT_COLORS[k], lw=0.8, ls=":", label=f"slot {k + 1}: n{k + 1}, not in contact")
    ax.set_xlabel(time_label(data))
    ax.set_ylabel("angle between estimate and true normal (deg)")
    ax.set_title(_title(data, "Normal estimation error (CTRL_MODEL n1..n3 vs truth, from each slot's first "
                              "contact; aligned by step)"), fontsize=10)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
    _finish(fig, out / "normals.png", written)


def robust_limits(values: Any, nominal: float | None = None, lo_pct: float = 0.5,
                  hi_pct: float = 99.5) -> tuple[float, float, int]:
    """(bottom, top, points above top) of an axis that shows the bulk of
    `values` (percentiles `lo_pct`..`hi_pct`, widened by 10 %, and `nominal`)
    so that a few outliers do not set the scale."""
    import numpy as np
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return 0.0, 1.0, 0
    lo, hi = (float(x) for x in np.percentile(v, [lo_pct, hi_pct]))
    if nominal is not None:
        lo, hi = min(lo, nominal), max(hi, nominal)
    pad = max((hi - lo) * 0.1, abs(hi) * 0.02, 1e-9)
    bottom, top = max(0.0, lo - pad), hi + pad
    return bottom, top, int(np.sum(v > top))


def plot_timing(plt: Any, data: BusData, out: Path, written: list[Path]) -> None:
    if not len(data.status) and len(data.joint_state) < 2:
        return
    import numpy as np
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), gridspec_kw={"width_ratios": [3, 1]})
    ex = data.status.cols.get("exec_us", [])
    if ex:
        lo, hi, above = robust_limits(ex)
        _shade(axes[0][0], data)
        axes[0][0].plot(data.status.x, ex, ".", ms=2, color="tab:red", label="CTRL_STATUS exec_us")
        axes[0][0].set_ylim(lo, hi)
        axes[0][0].set_ylabel("cycle execution time (us)")
        axes[0][0].legend(loc="upper right", fontsize=8,
                          title=f"{above} above the axis" if above else None, title_fontsize=7)
        axes[0][1].hist(ex, bins=40, range=(lo, hi), color="tab:red", alpha=0.8)
        axes[0][1].set_xlabel("exec_us (us)")
        axes[0][1].set_ylabel("CTRL_STATUS frames")
        med, p99 = np.percentile(ex, [50, 99])
        axes[0][1].set_title(f"median {med:.1f} us, p99 {p99:.1f} us, max {max(ex):.1f}", fontsize=9)
    js = data.joint_state.t
    if len(js) >= 2:
        dt = np.diff(np.asarray(js)) * 1e3     # always on the receive clock: this is the bus's timing
        nominal = data.step_s * 1e3
        lo, hi, above = robust_limits(dt, nominal)
        _shade(axes[1][0], data)
        axes[1][0].plot(data.joint_state.x[1:], dt, ".", ms=2, color="tab:blue", label="JOINT_STATE inter-arrival")
        axes[1][0].axhline(nominal, color="k", lw=1.0, ls="--", label=f"nominal period {nominal:g} ms")
        axes[1][0].set_ylim(lo, hi)
        axes[1][0].set_ylabel("inter-arrival time, receive clock (ms)")
        axes[1][0].legend(loc="upper right", fontsize=8,
                          title=f"{above} above the axis" if above else None, title_fontsize=7)
        axes[1][1].hist(np.clip(dt, lo, hi), bins=40, range=(lo, hi), color="tab:blue", alpha=0.8, log=True)
        axes[1][1].axvline(nominal, color="k", lw=1.0, ls="--")
        axes[1][1].set_xlabel("inter-arrival (ms; outliers in the last bin)")
        axes[1][1].set_ylabel("frames (log)")
        med, p99 = np.percentile(dt, [50, 99])
        axes[1][1].set_title(f"median {med:.3f} ms, p99 {p99:.3f} ms", fontsize=9)
    for row in axes:
        for ax in row:
            ax.grid(True, alpha=0.3)
    axes[1][0].set_xlabel(time_label(data))
    fig.suptitle(_title(data, "Cycle timing"))
    _finish(fig, out / "timing.png", written)


def _rot_angle_deg(r: tuple[float, ...], r0: tuple[float, ...]) -> float:
    """Angle (deg) of the rotation R R0^T between two row-major rotation matrices."""
    tr = sum(r[3 * i + j] * r0[3 * i + j] for i in range(3) for j in range(3))   # trace(R R0^T)
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0))))


def plot_path(plt: Any, truth: Truth, out: Path, written: list[Path], data: BusData | None,
              marks: dict[str, int] | None = None) -> None:
    if not truth.tcp:
        return
    import numpy as np
    p = np.asarray(truth.tcp) * 1e3
    step_s = float(truth.header.get("step_s") or DEFAULT_STEP_S)
    t = np.asarray(truth.steps) * step_s
    row = {s: i for i, s in enumerate(truth.steps)}
    fig = plt.figure(figsize=(12, 9))
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.2, label="tool point (tcp)")
    ax3.scatter(*p[0], color="tab:green", s=30, label="start")
    ax3.scatter(*p[-1], color="tab:red", marker="s", s=30, label="end")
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
    # the plane of the two largest extents
    a1, a2, _a3 = (int(i) for i in np.argsort(-(p.max(axis=0) - p.min(axis=0))))
    names = "xyz"
    ax2 = fig.add_subplot(2, 2, 2)
    ax2.plot(p[:, a1], p[:, a2], color="tab:blue", lw=1.0)
    ax2.plot(p[0, a1], p[0, a2], "o", color="tab:green", ms=6, label="start")
    ax2.plot(p[-1, a1], p[-1, a2], "s", color="tab:red", ms=6, label="end")
    for name, step in (marks or {}).items():
        i = row.get(step)
        if i is not None:
            ax2.plot(p[i, a1], p[i, a2], "^", color="grey", ms=5)
            ax2.annotate(name, (p[i, a1], p[i, a2]), fontsize=7)
    ax2.set_xlabel(f"tcp {names[a1]} (mm, base)")
    ax2.set_ylabel(f"tcp {names[a2]} (mm, base)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="best", fontsize=8)
    ax2.set_title(f"{names[a1]}-{names[a2]} plane (the two largest extents)", fontsize=10)
    ax = fig.add_subplot(2, 2, 3)
    for c, name in enumerate("xyz"):
        ax.plot(t, p[:, c] - p[0, c], lw=1.2, label=f"{name} (start {p[0, c]:.1f} mm)")
    ax.set_xlabel("simulated time t = step x step_s (s)")
    ax.set_ylabel("displacement from start (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("tool point over time", fontsize=10)
    axr = fig.add_subplot(2, 2, 4, sharex=ax)
    rots = [(i, r) for i, r in enumerate(truth.rot) if len(r) == 9]
    if rots:
        r0 = rots[0][1]
        axr.plot([t[i] for i, _ in rots], [_rot_angle_deg(r, r0) for _, r in rots], color="tab:purple", lw=1.0)
    for name, step in (marks or {}).items():
        for a in (ax, axr):
            a.axvline(step * step_s, color="grey", lw=0.7, ls="--")
        axr.text(step * step_s, 1.0, name, transform=axr.get_xaxis_transform(), va="bottom", fontsize=7)
    axr.set_xlabel("simulated time t = step x step_s (s)")
    axr.set_ylabel("rotation from the start (deg)")
    axr.grid(True, alpha=0.3)
    axr.set_title("tool orientation", fontsize=10)
    fig.suptitle(f"Tool path from the ground truth — {Path(truth.path).name} (scene {truth.header.get('scene')})")
    _finish(fig, out / "path.png", written)


def plot_all(data: BusData, out: Path, truth: Truth | None = None, only: set[str] | None = None, *,
             time: str = "sim", marks: dict[str, int] | None = None) -> list[Path]:
    """Write every plot the data allows into `out`; returns the files.
    `time`: "sim" or "log" (see :func:`set_time_base`); `marks`: labelled
    steps (e.g. the start of each task phase) drawn on forces and path."""
    require_extra("seamctl plot", "plot", ("numpy", "matplotlib"))
    plt = _pyplot()
    out.mkdir(parents=True, exist_ok=True)
    set_time_base(data, truth, time)
    written: list[Path] = []
    want = only or set(PLOTS)
    if "forces" in want:
        plot_forces(plt, data, out, written, truth, marks)
    if "twist" in want:
        plot_twist(plt, data, out, written)
    if "seam" in want:
        plot_seam(plt, data, out, written)
    if "normals" in want and truth is not None:
        plot_normals(plt, data, truth, out, written)
    if "timing" in want:
        plot_timing(plt, data, out, written)
    if "path" in want and truth is not None:
        plot_path(plt, truth, out, written, data, marks)
    return written


# ---- the command line -----------------------------------------------------------------------------

DESCRIPTION = """\
Plot a seamctl bus log (any format `seamctl decode` reads) into PNG files:

  forces.png   CTRL_STATUS f1..f3 against the set-points CTRL_MODEL fsp1..3
               (with --truth: the true normal forces, dashed)
  twist.png    CTRL_MODEL qd1..qd6: the commanded twist in the active model's
               basis (Roll/Pitch/Yaw/Slide, Slide_ij/Slide_ik/Rot_i, ...)
  seam.png     CTRL_MODEL sigma, d1, d2 over time (gaps outside contact)
  normals.png  (--truth) angle between the estimated normals n1..n3 and the
               true normals of the expected contacts
  timing.png   CTRL_STATUS exec_us and JOINT_STATE inter-arrival times,
               with the nominal period
  path.png     (--truth) the tool point's path, start and end marked

Time axes are simulated time (a frame's step x the simulator's step_s, from
the truth header, else 1 ms) unless --time log. Slots are numbered 1..3 as
on the wire (f1..f3, n1..n3); unused slots are left out. The background
shows the controller state. The truth log (seamctl-sim --truth) is aligned
by step number: a frame belongs to the step of the last JOINT_CMD at or
before it; bus steps wrap at 65536 and are unwrapped (docs/tools.md,
"Aligning the truth"). Needs the `plot` extra (matplotlib, numpy)."""

EPILOG = """\
examples:
  seamctl plot run.log -o plots/
  seamctl plot run.blf --truth truth.jsonl -o plots/
  seamctl plot build/ctrl-e2e.log -o build/plots --only forces,timing --time log

exit status: 0 plots written (their paths on stdout), 1 matplotlib or numpy
missing (pip install 'seamctl[plot]') or the DBC cannot be loaded, 2 bad
arguments (--only, an -o that is not a directory, a plot that needs
--truth without it) or an unreadable log or truth file (the message names
the file and line), 3 nothing to plot."""


def add_log_parser(sub: Any, name: str, help_text: str, description: str, epilog: str, output_metavar: str,
                   output_help: str) -> Any:
    """A subcommand parser reading a bus log and a truth log (plot, export), writing `-o`."""
    p = sub.add_parser(name, help=help_text, description=description, epilog=epilog,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", metavar="BUS_LOG", help="bus log (.blf .asc .log .csv)")
    p.add_argument("--truth", metavar="TRUTH.jsonl", help="ground-truth log of seamctl-sim (--truth)")
    p.add_argument("-o", "--output", metavar=output_metavar, required=True, help=output_help)
    return p


def add_parser(sub: Any) -> None:
    p = add_log_parser(sub, "plot", "PNG plots of a bus log (forces, twist, seam, normals, timing, path)",
                       DESCRIPTION, EPILOG, "DIR", "directory for the PNG files")
    p.add_argument("--only", metavar="NAMES", help="comma-separated subset of: " + ", ".join(PLOTS))
    p.add_argument("--time", choices=("sim", "log"), default="sim",
                   help="time axis: simulated time (default) or seconds since the log's first frame")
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
        need = sorted(only & set(NEEDS_TRUTH))
        if need and not args.truth:
            print(f"seamctl plot: --only {','.join(need)}: {' and '.join(need)} "
                  f"{'need' if len(need) > 1 else 'needs'} --truth (the simulator's ground-truth log)", file=err)
            return 2
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        print(f"seamctl plot: -o {args.output}: exists and is not a directory", file=err)
        return 2
    try:
        require_extra("seamctl plot", "plot", ("numpy", "matplotlib"))
    except MissingExtra as exc:
        print(f"seamctl plot: {exc}", file=err)
        return 1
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
    try:
        written = plot_all(data, out, truth, only, time=args.time)
    except OSError as exc:
        print(f"seamctl plot: -o {args.output}: cannot write: {exc.strerror}", file=err)
        return 2
    if not written:
        if only is not None and set(only) <= set(NEEDS_TRUTH) and len(data.model):
            what = "no CTRL_MODEL frame matches a truth record (check that the truth log is of this run)"
        else:
            what = "no CTRL_STATUS, CTRL_MODEL or JOINT_STATE frames" if not (
                len(data.status) or len(data.model) or len(data.joint_state)) else \
                f"none of the frames the plots {', '.join(sorted(only or PLOTS))} need"
        print(f"seamctl plot: {args.log}: nothing to plot ({what})", file=err)
        return 3
    for w in written:
        print(w)
    return 0
