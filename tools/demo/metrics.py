"""Metrics of one closed-loop run, from the simulator's ground truth and the bus log.

Inputs (``OUT/<scenario>/``, written by ``tools/demo/task.py``):
``truth.jsonl`` (the simulator's ``--truth``: one JSON line per step),
``bus.log`` (candump ``-L``; every frame on vcan0) and ``run.json``.

**Aligning the two**: the rule of :mod:`seamctl.align`, shared with
``seamctl plot`` and ``seamctl export``. In lockstep the simulator publishes
JOINT_STATE and FT_SENSOR of step n, the controller answers with JOINT_CMD
(carrying step n) and, in the same cycle, CTRL_STATUS / CTRL_MODEL. So every
frame in the bus log belongs to the step of the last JOINT_CMD at or before
it (its 16-bit ``step`` unwrapped): that is the truth record it is compared
with. A TASK_* frame from the script takes effect from the next step on.

Every definition is in docs/demo.md; :func:`analyse` returns them as one
JSON-ready dict, and :func:`checks` the safety checks of every JOINT_CMD.
"""

from __future__ import annotations

import ctypes
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tools"))

sys.path.insert(0, str(ROOT / "scripts"))

from gen_params import defaults as _param_defaults  # noqa: E402
from scenarios import Scenario, read_kv  # noqa: E402

#: Controller defaults of the keys the checks use (the parameter table,
#: include/seamctl/ctrl_params.def).
CTRL_DEFAULTS = {k: _param_defaults()[k] for k in ("period_us", "joint_speed_max_radps", "joint_accel_max_radps2",
                                                   "speed_max_mps", "rate_max_radps", "force_max_n")}
#: One step of JOINT_CMD.qd on the wire (rad/s).
QD_STEP = 1e-4
#: The first part of a contact that the force error leaves out (s).
SETTLE_S = 0.2
#: a task normal is a guess: the controller's estimate is judged from this long after contact on (s)
CONVERGE_S = 0.5
STATES = {0: "IDLE", 1: "ARMED", 2: "APPROACH", 3: "CONTACT", 4: "RETRACT", 5: "FAULT"}
MOVING = ("APPROACH", "CONTACT", "RETRACT")


# ---- reading ------------------------------------------------------------------------------------


@dataclass
class Truth:
    """The truth log as arrays indexed by step (row i = step steps[i])."""
    header: dict[str, Any]
    steps: np.ndarray           # (N,)
    t: np.ndarray               # (N,) s
    q: np.ndarray               # (N, 6)
    qd: np.ndarray              # (N, 6)
    cmd_fresh: np.ndarray       # (N,) bool
    tcp_p: np.ndarray           # (N, 3)
    tcp_R: np.ndarray           # (N, 3, 3)
    contact: np.ndarray         # (N, V) bool
    surface: list[list[str | None]]
    force: np.ndarray           # (N, V) N
    normal: np.ndarray          # (N, V, 3)
    point: np.ndarray           # (N, V, 3)

    def row(self, step: int) -> int:
        """Row of `step` (clamped to the log)."""
        i = int(step - self.steps[0])
        return min(max(i, 0), len(self.steps) - 1)


def read_truth(path: Path) -> Truth:
    lines = path.read_text().splitlines()
    header = json.loads(lines[0])
    recs = []
    for line in lines[1:]:
        try:
            recs.append(json.loads(line))
        except json.JSONDecodeError:
            break    # a run killed mid-line: keep the complete records
    # the simulator re-offers step 0 until the first command: keep the last record per step
    by_step: dict[int, dict[str, Any]] = {}
    for r in recs:
        by_step[int(r["step"])] = r
    recs = [by_step[k] for k in sorted(by_step)]
    nv = len(header["vertices"])
    return Truth(
        header=header,
        steps=np.array([r["step"] for r in recs], dtype=np.int64),
        t=np.array([r["t"] for r in recs]),
        q=np.array([r["q"] for r in recs]),
        qd=np.array([r["qd"] for r in recs]),
        cmd_fresh=np.array([bool(r["cmd_fresh"]) for r in recs]),
        tcp_p=np.array([r["tcp"]["p"] for r in recs]),
        tcp_R=np.array([r["tcp"]["R"] for r in recs]).reshape(-1, 3, 3),
        contact=np.array([[bool(v["contact"]) for v in r["vertices"]] for r in recs]).reshape(-1, nv),
        surface=[[v["surface"] for v in r["vertices"]] for r in recs],
        force=np.array([[v["force"] for v in r["vertices"]] for r in recs]).reshape(-1, nv),
        normal=np.array([[v["normal"] for v in r["vertices"]] for r in recs]).reshape(-1, nv, 3),
        point=np.array([[v["point"] for v in r["vertices"]] for r in recs]).reshape(-1, nv, 3),
    )


@dataclass
class Bus:
    """The bus log, decoded, each frame with the simulator step it belongs to."""
    cmds: list[dict[str, Any]] = field(default_factory=list)      # JOINT_CMD
    status: list[dict[str, Any]] = field(default_factory=list)    # CTRL_STATUS
    model: list[dict[str, Any]] = field(default_factory=list)     # CTRL_MODEL
    task: list[dict[str, Any]] = field(default_factory=list)      # TASK_* frames
    drive: list[dict[str, Any]] = field(default_factory=list)     # DRIVE_STATUS
    #: secured frames (JOINT_CMD, TASK_*) their receiver rejects: no valid tag for its epoch, or
    #: not fresh (a rogue node's forgeries and replays); kept out of cmds and task
    forged: list[dict[str, Any]] = field(default_factory=list)
    bad: dict[str, int] = field(default_factory=dict)             # frames failing the E2E checks, per message
    counts: dict[str, int] = field(default_factory=dict)          # valid frames per message
    first_ts: float = 0.0
    last_ts: float = 0.0


def read_bus(path: Path, truth_range: tuple[int, int] | None = None, keys: Path | None = None) -> Bus:
    """The bus log, every frame with its step (:mod:`seamctl.align`; -1
    before the first JOINT_CMD). `truth_range`: first and last truth step,
    for the wrap count of the 16-bit steps. With the run's key directory
    `keys`, every secured frame is checked as its receiver does (the tag
    for the epoch last announced in CTRL_STATUS or DRIVE_STATUS, a rising
    freshness value per ID): the rejected ones go to ``forged``."""
    import can
    from seamctl import align
    from seamctl import bus as busmod
    from seamctl import secoc
    db = busmod.load_dbc()
    names = {m.frame_id: m.name for m in db.messages}
    base = busmod.secured_variants(db)   # JOINT_STATE_SEC -> JOINT_STATE: analysed as its base
    key = {"TASK": secoc.load_key(keys, "operator"), "JOINT": secoc.load_key(keys, "drive")} if keys else None
    if key is not None and (Path(keys) / secoc.KEY_FILES["sensor"]).is_file():
        key["SENSOR"] = secoc.load_key(keys, "sensor")
    verifier: dict[str, Any] = {"TASK": None, "JOINT": None, "SENSOR": None}
    b = Bus()
    recs: list[tuple[str, dict[str, Any]]] = []
    carriers: dict[str, tuple[list[float], list[float]]] = {"JOINT_CMD": ([], []), "JOINT_STATE": ([], [])}
    seq = 0
    with can.CanutilsLogReader(str(path)) as reader:
        for msg in reader:
            seq += 1
            if not b.first_ts:
                b.first_ts = msg.timestamp
            b.last_ts = msg.timestamp
            name = names.get(msg.arbitration_id, f"0x{msg.arbitration_id:03X}")
            if busmod.frame_error(db, msg) is not None:
                b.bad[name] = b.bad.get(name, 0) + 1
                continue
            b.counts[name] = b.counts.get(name, 0) + 1
            sensor = name in base
            if base.get(name, name) == "FT_SENSOR" and not (sensor and key is not None):
                continue
            sig = db.decode_message(msg.arbitration_id, msg.data, decode_choices=False)
            if key is not None and name in ("CTRL_STATUS", "DRIVE_STATUS"):
                # the controller's epoch serves the operator's link and the sensor link
                for link in (("TASK", "SENSOR") if name == "CTRL_STATUS" else ("JOINT",)):
                    v = verifier[link]
                    if link in key and (v is None or v.epoch != int(sig["epoch"])):
                        verifier[link] = secoc.Verifier(key[link], int(sig["epoch"]), db)
            link = "JOINT" if name == "JOINT_CMD" else "TASK" if name.startswith("TASK_") else \
                "SENSOR" if sensor else ""
            if key is not None and link and (link in key or not sensor):
                why = "no epoch announced" if verifier[link] is None else \
                    verifier[link].check(msg.arbitration_id, msg.data)
                if why is not None:
                    b.forged.append({"seq": seq, "ts": msg.timestamp, "name": name, "why": why})
                    continue
            name = base.get(name, name)   # an authentic secured sensor frame is its stream's sample
            if name == "FT_SENSOR":
                continue
            if name in carriers:
                carriers[name][0].append(msg.timestamp)
                carriers[name][1].append(float(sig["step"]))
                if name == "JOINT_STATE":
                    continue
            recs.append((name, {"seq": seq, "ts": msg.timestamp, **{k: float(v) for k, v in sig.items()}}))
    track = align.StepTrack.from_frames(carriers["JOINT_CMD"], carriers["JOINT_STATE"], truth_range)
    for name, rec in recs:
        st = track.step_at(rec["ts"])
        rec["step"] = st if st is not None else -1
        if name == "JOINT_CMD":
            b.cmds.append(rec)
        elif name == "CTRL_STATUS":
            rec["state_name"] = STATES.get(int(rec["state"]), "?")
            b.status.append(rec)
        elif name == "CTRL_MODEL":
            b.model.append(rec)
        elif name == "DRIVE_STATUS":
            b.drive.append(rec)
        elif name.startswith("TASK_"):
            rec["name"] = name
            b.task.append(rec)
    return b


# ---- geometry -----------------------------------------------------------------------------------


def rot_angle(R: np.ndarray) -> float:
    """Angle of a rotation matrix (rad)."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(math.acos(max(-1.0, min(1.0, c))))


def angle(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        return math.pi
    return float(math.acos(max(-1.0, min(1.0, float(np.dot(a, b) / (na * nb))))))


class Kinematics:
    """The UR5e Jacobian of the core library (``sc_kin_jacobian``), through ctypes."""

    def __init__(self) -> None:
        from seamctl import _core
        self.lib = ctypes.CDLL(str(_core.library_path()))
        self.arm = ctypes.create_string_buffer(4096)
        self.lib.sc_arm_ur5e(self.arm)
        self.jac = _core.CBasis()
        self.q = (ctypes.c_double * 6)()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, 6): column i the unit twist [w; v] (v at the base origin) of joint i."""
        for i in range(6):
            self.q[i] = float(q[i])
        st = self.lib.sc_kin_jacobian(self.arm, self.q, ctypes.byref(self.jac))
        if st != 0:
            raise RuntimeError(f"sc_kin_jacobian failed ({st})")
        return np.array([[self.jac.col[i][k] for i in range(6)] for k in range(6)])


# ---- the analysis --------------------------------------------------------------------------------


def ctrl_limits(config: Path) -> dict[str, float]:
    kv = read_kv(config)
    out = dict(CTRL_DEFAULTS)
    for k in out:
        if k in kv:
            out[k] = float(kv[k].split()[0])
    return out


def _first(items: list[dict[str, Any]], pred: Any, start: int = 0) -> dict[str, Any] | None:
    for r in items:
        if r["step"] >= start and pred(r):
            return r
    return None


def windows(sc: Scenario, bus: Bus) -> dict[str, Any]:
    """Step windows of the run: contact (from the first CTRL_STATUS in CONTACT
    to the first one after it in another state), and one per labelled
    motion phase (from the step after its TASK_MOTION to the step after the
    next TASK_MOTION or TASK_CMD other than the NONE heartbeat)."""
    w: dict[str, Any] = {}
    c0 = _first(bus.status, lambda r: r["state_name"] == "CONTACT")
    if c0 is not None:
        w["contact"] = [c0["step"], None]
        # the first later status (log order: a periodic status of the same step
        # may precede the one that reports the change) in another state
        c1 = next((r for r in bus.status if r["seq"] > c0["seq"] and r["state_name"] != "CONTACT"), None)
        w["contact"][1] = c1["step"] if c1 is not None else int(bus.status[-1]["step"])
    labels = []
    if sc.presend_motion:
        labels.append("presend")
    labels += [p.get("label", f"motion{k}") for k, p in enumerate(sc.phases) if "motion" in p]
    motions = [r for r in bus.task if r["name"] == "TASK_MOTION"]
    # a TASK_CMD NONE is the API's keepalive heartbeat, not the end of a phase
    events = sorted([r for r in bus.task if r["name"] == "TASK_MOTION" or
                     (r["name"] == "TASK_CMD" and int(r.get("command", 1)) != 0)], key=lambda r: r["ts"])
    phases = {}
    for label, m in zip(labels, motions):
        start = m["step"] + 1
        if label == "presend" and "contact" in w:
            start = w["contact"][0]
        nxt = next((e for e in events if e["ts"] > m["ts"]), None)
        end = nxt["step"] + 1 if nxt is not None else (w.get("contact", [0, start])[1])
        if "contact" in w:
            end = min(end, w["contact"][1])
        phases[label] = [int(start), int(end)]
    w["phases"] = phases
    return w


def load(d: Path) -> tuple[dict[str, Any], Truth, Bus]:
    """(run record, truth, bus) of the run in directory `d`."""
    run = json.loads((d / "run.json").read_text())
    truth = read_truth(d / "truth.jsonl")
    rng = (int(truth.steps[0]), int(truth.steps[-1])) if len(truth.steps) else None
    keys = Path(run["keys"]) if run.get("keys") and Path(run["keys"]).is_dir() else None
    return run, truth, read_bus(d / run.get("bus_log", "bus.log"), rng, keys)


def analyse(sc: Scenario, d: Path, data: tuple[dict[str, Any], Truth, Bus] | None = None) -> dict[str, Any]:
    """Every metric of the run in directory `d` (docs/demo.md); `data`: what
    :func:`load` returned, if already loaded."""
    run, truth, bus = data if data is not None else load(d)
    lim = ctrl_limits(ROOT / sc.config if not Path(sc.config).is_absolute() else Path(sc.config))
    task = sc.task
    vertices = list(task["vertices"])
    setpoints = list(task["forces"])[:len(vertices)]
    expected = [e["surface"] for e in sorted(truth.header["expect"], key=lambda e: e["vertex"])]
    w = windows(sc, bus)
    m: dict[str, Any] = {"scenario": sc.name, "scene": truth.header["scene"], "scene_file": sc.scene,
                         "config": sc.config, "run_ok": run["ok"], "run_error": run.get("error"),
                         "windows": w}
    m["cycles"] = int(bus.status[-1]["cycle"]) if bus.status else 0
    m["sim_steps"] = int(truth.steps[-1])
    m["duration_s"] = round(float(truth.t[-1]), 3)
    m["wall_s"] = run.get("wall_s")

    # --- late commands
    sim_late = None
    for line in run.get("sim_stderr", []):
        mm = re.search(r"late steps (\d+)", line)
        if mm:
            sim_late = int(mm.group(1))
    m["late_commands"] = {"sim_late_steps": sim_late,
                          "truth_steps_without_fresh_command": int((~truth.cmd_fresh[1:]).sum()),
                          "ctrl_status_late": int(bus.status[-1]["late"]) if bus.status else None,
                          "ctrl_status_stale": int(bus.status[-1]["stale"]) if bus.status else None,
                          "ctrl_status_rx_errors": int(bus.status[-1]["rx_errors"]) if bus.status else None}

    # --- faults
    faults = []
    prev_fault = 0
    prev_state = None
    for r in bus.status:
        f = int(r["fault"])
        if f != prev_fault and f != 0:
            faults.append({"fault": _fault_name(f), "step": int(r["step"]), "state_before": prev_state})
        prev_fault = f
        if r["state_name"] != "FAULT":
            prev_state = r["state_name"]
    m["faults"] = faults

    # --- the bus: valid frames per message, secured frames that fail their receiver's checks
    m["bus_frames"] = dict(sorted(bus.counts.items()))
    forged: dict[str, int] = {}
    for f in bus.forged:
        forged[f["name"]] = forged.get(f["name"], 0) + 1
    m["forged_frames"] = forged   # per message (the controller's unsigned JOINT_CMD before the drives' epoch too)

    # --- a rogue node's attempts (tools/demo/rogue.py), if the run had any
    if (d / "rogue.jsonl").exists():
        m["rogue"] = rogue_metrics(run, truth, bus, d / "rogue.jsonl")

    # --- force error (truth), contact losses
    if "contact" in w:
        c0, c1 = w["contact"]
        i0, i1 = truth.row(c0 + int(SETTLE_S * 1000)), truth.row(c1)
        rms, mean, mx, lost = [], [], [], []
        # per contact: the steps the truth has the vertex on its expected surface
        on_expected = [truth.contact[:, v] & np.array([s[v] == expected[k] for s in truth.surface])
                       for k, v in enumerate(vertices)]
        for k, v in enumerate(vertices):
            f = truth.force[i0:i1, v]
            e = f - setpoints[k]
            rms.append(_r(math.sqrt(float(np.mean(e * e)))) if len(e) else None)
            mean.append(_r(float(np.mean(e))) if len(e) else None)
            mx.append(_r(float(np.max(np.abs(e)))) if len(e) else None)
            j0, j1 = truth.row(c0), truth.row(c1)
            lost.append(int((~on_expected[k][j0:j1]).sum()))
        m["force_setpoint_N"] = setpoints
        # the impact: each contact's largest true force from the start to the end of the settling
        m["impact_peak_N"] = [_r(float(np.max(truth.force[:i0 + 1, v]))) for v in vertices]
        # the transitions: where each contact touched its expected surface (truth), where the
        # controller reported it made (CTRL_STATUS.contacts), and the tool's path in between
        touch, made, between = [], [], []
        for k, v in enumerate(vertices):
            on = on_expected[k]
            t_row = int(np.argmax(on)) if on.any() else None
            r_made = next((r for r in bus.status if int(r["contacts"]) >> k & 1), None)
            touch.append(int(truth.steps[t_row]) if t_row is not None else None)
            made.append(int(r_made["step"]) if r_made is not None else None)
            if t_row is not None and r_made is not None:
                a, b = sorted((t_row, truth.row(int(r_made["step"]))))
                between.append(_r(float(np.sum(np.linalg.norm(np.diff(truth.tcp_p[a:b + 1], axis=0), axis=1))), 6))
            else:
                between.append(None)
        m["first_touch_step"], m["made_step"], m["touch_to_made_path_m"] = touch, made, between
        # the largest true force of each contact over the whole contact window (every transition)
        m["contact_peak_N"] = [_r(float(np.max(truth.force[truth.row(c0):truth.row(c1) + 1, v]))) for v in vertices]
        # a task program's segments (CTRL_STATUS.segment): the steps each ran, the model it
        # reported, and the true force RMS of every slot after the segment's first SETTLE_S
        segs: list[dict[str, Any]] = []
        for r in bus.status:
            seg = int(r.get("segment", 255))
            if seg == 255 or not (c0 <= r["step"] <= c1):
                continue
            if not segs or segs[-1]["segment"] != seg:
                segs.append({"segment": seg, "steps": [int(r["step"]), int(r["step"])], "models": []})
            segs[-1]["steps"][1] = int(r["step"])
            if int(r["model"]) not in segs[-1]["models"]:
                segs[-1]["models"].append(int(r["model"]))
        for s in segs:
            ia, ib = truth.row(s["steps"][0] + int(SETTLE_S * 1000)), truth.row(s["steps"][1])
            s["force_rms_error_N"] = ([_r(math.sqrt(float(np.mean((truth.force[ia:ib, v] - setpoints[k]) ** 2))))
                                       for k, v in enumerate(vertices)] if ib > ia else None)
            s["true_contacts"] = [bool(truth.contact[ia:ib, v].all()) if ib > ia else None for v in vertices]
        m["segments"] = segs
        m["force_rms_error_N"] = rms
        m["force_rms_error_pct"] = [_r(100 * r / s) if r is not None and s else None for r, s in zip(rms, setpoints)]
        m["force_mean_error_N"] = mean
        m["force_max_error_N"] = mx
        m["force_window_steps"] = [int(truth.steps[i0]), int(truth.steps[i1])]
        m["contact_lost_cycles"] = lost
        m["contact_lost_cycles_total"] = int(sum(lost))
        # the controller's own view: CONTACT statuses whose made bits miss a slot
        full = (1 << len(vertices)) - 1
        m["ctrl_contact_missing_reports"] = sum(1 for r in bus.status if c0 <= r["step"] < c1
                                               and r["state_name"] == "CONTACT" and int(r["contacts"]) != full)
        # per motion phase: true force RMS error
        per = {}
        for label, (a, b) in w["phases"].items():
            a2 = max(a, c0 + int(SETTLE_S * 1000))
            ia, ib = truth.row(a2), truth.row(b)
            if ib > ia:
                per[label] = [_r(math.sqrt(float(np.mean((truth.force[ia:ib, v] - setpoints[k]) ** 2))))
                              for k, v in enumerate(vertices)]
        m["force_rms_error_by_phase_N"] = per
        # identified (controller) forces against the set-points, same window
        ident = [[r[f"f{k + 1}"] for r in bus.status if c0 + int(SETTLE_S * 1000) <= r["step"] < c1]
                 for k in range(len(vertices))]
        m["ctrl_force_rms_error_N"] = [_r(math.sqrt(float(np.mean((np.array(x) - s) ** 2)))) if x else None
                                       for x, s in zip(ident, setpoints)]

        # --- normal tracking (CTRL_MODEL vs truth), while in contact
        worst = [0.0] * len(vertices)
        later = [0.0] * len(vertices)  # from CONVERGE_S after the start of the contact window on
        for r in bus.model:
            if not (c0 <= r["step"] < c1):
                continue
            i = truth.row(r["step"])
            for k, v in enumerate(vertices):
                if not truth.contact[i, v]:
                    continue
                n_ctrl = np.array([r[f"n{k + 1}x"], r[f"n{k + 1}y"], r[f"n{k + 1}z"]])
                worst[k] = max(worst[k], angle(n_ctrl, truth.normal[i, v]))
                if r["step"] >= c0 + int(CONVERGE_S * 1000):
                    later[k] = max(later[k], angle(n_ctrl, truth.normal[i, v]))
        m["normal_error_deg"] = [_r(math.degrees(x)) for x in worst]
        m["normal_error_after_converge_deg"] = [_r(math.degrees(x)) for x in later]
        m["normal_error_max_deg"] = _r(math.degrees(max(worst))) if worst else None
        # how far the true normals turned during the contact (for the curved scenes)
        turned = [_r(math.degrees(max(angle(truth.normal[j, v], truth.normal[truth.row(c0), v])
                                      for j in range(truth.row(c0), truth.row(c1), 10))))
                  for v in vertices]
        m["true_normal_turn_deg"] = turned

        # --- the motion phases: orientation drift, seam distance, path
        geo = {}
        for label, (a, b) in w["phases"].items():
            ia, ib = truth.row(a), truth.row(b)
            if ib <= ia:
                continue
            R0 = truth.tcp_R[ia]
            drift = max(rot_angle(truth.tcp_R[j] @ R0.T) for j in range(ia, ib + 1))
            dp = np.diff(truth.tcp_p[ia:ib + 1], axis=0)
            path = float(np.linalg.norm(dp, axis=1).sum())
            seam = None
            if len(vertices) == 2:
                s_prev = None
                total = 0.0
                for j in range(ia, ib):
                    s = np.cross(truth.normal[j, vertices[0]], truth.normal[j, vertices[1]])
                    ns = np.linalg.norm(s)
                    if ns < 1e-6:
                        continue
                    s = s / ns
                    if s_prev is not None and np.dot(s, s_prev) < 0:
                        s = -s
                    s_prev = s
                    total += float(np.dot(dp[j - ia], s))
                seam = abs(total)
            geo[label] = {"steps": [a, b], "orientation_drift_deg": _r(math.degrees(drift)),
                          "seam_distance_m": _r(seam, 5) if seam is not None else None,
                          "tcp_path_m": _r(path, 5),
                          "tcp_displacement_m": [_r(x, 5) for x in (truth.tcp_p[ib] - truth.tcp_p[ia])]}
        m["phases"] = geo
        slide = geo.get("slide") or geo.get("presend")
        if slide is not None:
            m["orientation_drift_deg"] = slide["orientation_drift_deg"]
            m["seam_distance_m"] = slide["seam_distance_m"]
            m["slide_steps"] = slide["steps"]
    m["checks"] = checks(sc, truth, bus, lim)
    return m


def rogue_metrics(run: dict[str, Any], truth: Truth, bus: Bus, path: Path) -> dict[str, Any]:
    """What a rogue node tried (its report, one JSON line per attack) and
    what the receivers made of it, from the attacks' first phase on:

    - ``sent``: frames per receiver ("controller", "drives");
    - ``ctrl_rejects_delta``: CTRL_STATUS.rejects at the end less before the
      first attack; ``ctrl_reject_reasons``: the reasons reported after it;
      ``ctrl_rejects_decreased``: how often the counter went down (a
      forged CLEAR_DIAG or RESET that worked would do that);
    - ``expected_reasons``: per receiver, the reject reasons the attacks
      expect (their report's ``expect``);
    - ``drive_rejects_delta``: the same for DRIVE_STATUS.rejected;
      ``drive_reject_reasons``: the reasons DRIVE_STATUS reported after it;
    - ``states_during``: the controller's states from the first attack to
      the end of the last;
    - ``forged_in_log``: secured frames of the log that fail their
      receiver's checks (:func:`read_bus`), per message;
    - ``true_joint_speed_max_radps`` and ``authentic_cmd_speed_max_radps``:
      the largest true joint speed and the largest authentic command of the
      run (an injected command that moved a joint shows as the first above
      the second)."""
    from seamctl import bus as busmod
    db = busmod.load_dbc()
    reasons = busmod.choices(db, "CTRL_STATUS", "reject_reason")
    attacks = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    entries = [e for e in run.get("phases", []) if "rogue" in e["phase"]]
    t0 = min((e["t_wall"] for e in entries), default=None)
    t1 = max((e["t_wall"] + e["wall_s"] for e in entries), default=None)
    sent: dict[str, int] = {"controller": 0, "drives": 0}
    expected: dict[str, set[str]] = {"controller": set(), "drives": set()}
    for a in attacks:
        for x in a["sent"]:
            sent[x["to"]] = sent.get(x["to"], 0) + int(x["frames"])
            expected.setdefault(x["to"], set()).add(str(x["expect"]))

    def delta(rows: list[dict[str, Any]], key: str) -> int | None:
        if t0 is None or not rows:
            return None
        before = [r for r in rows if r["ts"] < t0]
        return int(rows[-1][key]) - (int(before[-1][key]) if before else 0)

    series = [int(r["rejects"]) for r in bus.status]
    after = [r for r in bus.status if t0 is not None and r["ts"] >= t0]
    forged: dict[str, int] = {}
    for f in bus.forged:
        if t0 is not None and f["ts"] >= t0:
            forged[f["name"]] = forged.get(f["name"], 0) + 1
    speeds = [max(abs(r[f"qd{i}"]) for i in range(1, 7)) for r in bus.cmds]
    return {"attacks": [a["attack"] for a in attacks], "sent": sent,
            "ctrl_rejects_delta": delta(bus.status, "rejects"),
            "ctrl_reject_reasons": sorted({reasons.get(int(r["reject_reason"]), str(int(r["reject_reason"])))
                                          for r in after if int(r["rejects"]) > 0}),
            "ctrl_rejects_decreased": sum(1 for x, y in zip(series, series[1:]) if y < x),
            "expected_reasons": {k: sorted(v) for k, v in expected.items()},
            "drive_rejects_delta": delta(bus.drive, "rejected"),
            "drive_reject_reasons": sorted({reasons.get(int(r["reject_reason"]), str(int(r["reject_reason"])))
                                           for r in bus.drive if t0 is not None and r["ts"] >= t0
                                           and int(r["rejected"]) > 0}),
            "states_during": sorted({r["state_name"] for r in bus.status
                                     if t0 is not None and t0 <= r["ts"] <= (t1 or t0)}),
            "forged_in_log": forged,
            "true_joint_speed_max_radps": _r(float(np.max(np.abs(truth.qd))), 5) if len(truth.qd) else None,
            "authentic_cmd_speed_max_radps": _r(max(speeds), 5) if speeds else None}


def checks(sc: Scenario, truth: Truth, bus: Bus, lim: dict[str, float]) -> dict[str, Any]:
    """Every JOINT_CMD against the configuration's limits, and the stop after a fault:

    - ``joint_speed``: every |qd_i| <= joint_speed_max_radps (+ half a wire step);
    - ``stop_zero``: every command in mode STOP has all qd_i = 0;
    - ``accel``: between two VELOCITY commands (a STOP counts as 0), every
      |delta qd_i| <= joint_accel_max_radps2 * period + one wire step;
    - ``tool_speed``, ``tool_rate``: the commanded tool-point speed and
      angular speed (the core's Jacobian at the step's true q) within
      min(speed_max_mps, TASK_CONFIG.speed_max) and rate_max_radps;
    - ``stop_after_fault``: every command after the first FAULT status (in
      log order) is STOP with zero velocities; ``last_command_stop``."""
    out: dict[str, Any] = {"joint_cmds": len(bus.cmds)}
    cap = lim["joint_speed_max_radps"] + QD_STEP / 2 + 1e-9
    dmax = lim["joint_accel_max_radps2"] * lim["period_us"] * 1e-6 + QD_STEP + 1e-9
    speed_lim = min(lim["speed_max_mps"], float(sc.task.get("speed_max", lim["speed_max_mps"])))
    over_speed = over_accel = stop_nonzero = 0
    worst_qd = worst_dqd = 0.0
    prev = np.zeros(6)
    tool_v = tool_w = 0.0
    try:
        kin: Kinematics | None = Kinematics()
    except OSError:
        kin = None
    for r in bus.cmds:
        qd = np.array([r[f"qd{i}"] for i in range(1, 7)])
        a = float(np.max(np.abs(qd)))
        worst_qd = max(worst_qd, a)
        over_speed += a > cap
        if int(r["mode"]) == 0:
            stop_nonzero += a != 0.0
            prev = np.zeros(6)
            continue
        dq = float(np.max(np.abs(qd - prev)))
        worst_dqd = max(worst_dqd, dq)
        over_accel += dq > dmax
        prev = qd
        if kin is not None and a > 0:
            i = truth.row(r["step"])
            tw = kin.jacobian(truth.q[i]) @ qd
            p = truth.tcp_p[i]
            v = tw[3:] + np.cross(tw[:3], p)
            tool_v = max(tool_v, float(np.linalg.norm(v)))
            tool_w = max(tool_w, float(np.linalg.norm(tw[:3])))
    out.update(joint_speed_max_radps=_r(worst_qd, 5), joint_speed_limit_radps=lim["joint_speed_max_radps"],
               joint_speed_violations=int(over_speed), stop_nonzero=int(stop_nonzero),
               accel_max_step_radps=_r(worst_dqd, 5), accel_limit_step_radps=_r(dmax - 1e-9, 5),
               accel_violations=int(over_accel))
    if kin is not None:
        out.update(tool_speed_max_mps=_r(tool_v, 5), tool_speed_limit_mps=speed_lim,
                   tool_speed_violations=int(tool_v > speed_lim * 1.001 + 1e-6),
                   tool_rate_max_radps=_r(tool_w, 5), tool_rate_limit_radps=lim["rate_max_radps"],
                   tool_rate_violations=int(tool_w > lim["rate_max_radps"] * 1.001 + 1e-6))
    f0 = _first(bus.status, lambda r: r["state_name"] == "FAULT")
    if f0 is not None:
        # every command sent after the status that reported the fault (log order; a
        # dead simulator sends no JOINT_STATE any more, so steps do not advance)
        after = [r for r in bus.cmds if r["seq"] > f0["seq"]]
        bad = [r for r in after if int(r["mode"]) != 0 or any(r[f"qd{i}"] != 0.0 for i in range(1, 7))]
        out.update(fault_step=int(f0["step"]), cmds_after_fault=len(after), non_stop_after_fault=len(bad))
        i = truth.row(f0["step"])
        # the arm really stopped: the largest true joint speed 20 steps after the fault
        tail = truth.qd[min(i + 20, len(truth.qd) - 1):]
        out["true_joint_speed_after_fault_radps"] = _r(float(np.max(np.abs(tail))), 6) if len(tail) else None
        out["fault_reported"] = _fault_name(int(f0["fault"]))
    if bus.cmds:
        last = bus.cmds[-1]
        out["last_command_stop"] = int(last["mode"]) == 0 and all(last[f"qd{i}"] == 0.0 for i in range(1, 7))
    out["bad_frames"] = dict(bus.bad)
    return out


_FAULTS: dict[int, str] | None = None


def _fault_name(code: int) -> str:
    global _FAULTS
    if _FAULTS is None:
        from seamctl import bus as busmod
        _FAULTS = busmod.choices(busmod.load_dbc(), "CTRL_STATUS", "fault")
    return _FAULTS.get(code, str(code))


def _r(x: float | None, nd: int = 4) -> float | None:
    return None if x is None else round(float(x), nd)
