"""``seamctl export``: a bus log (and the simulator's truth) as an MCAP file
that Foxglove and PlotJuggler open.

Channels (every message at its bus receive time, log and publish time alike):

| topic | encoding, schema | what |
|---|---|---|
| ``/seamctl/<MESSAGE>`` | JSON, ``seamctl.<MESSAGE>`` (JSON Schema from the DBC) | one per DBC message in the log: every signal in physical units (rounded to its resolution), plus ``<signal>_name`` with the DBC's value name where it has one |
| ``/tf`` | protobuf ``foxglove.FrameTransform`` | ``base`` -> ``flange``: forward kinematics of each JOINT_STATE's q by the core (:func:`seamctl._core.ur5e_fk_jacobian`); with ``--truth`` ``base`` -> ``tcp``: the true tool point pose of each step |
| ``/seamctl/scene`` | protobuf ``foxglove.SceneUpdate`` | at each CTRL_MODEL: the estimated normals n1..n3 of the contacted slots (arrows), the seam axis n1 x n2 of the two-point model in CONTACT (a line), the commanded tool twist of the last JOINT_CMD (J(q) qd at the flange: linear and angular arrows); with ``--truth`` the true contact points (spheres) and normals, the estimates drawn at the true points |

Signals go as JSON so that any DBC needs no compiled schema; the 3-D data
uses Foxglove's own protobuf schemas (``foxglove-schemas-protobuf``), which
Foxglove draws in its 3-D panel and PlotJuggler parses. The truth is put on
the bus time axis by :mod:`seamctl.align`. The file is written to a
temporary name beside the output and renamed at the end, so an error leaves
no partial file. Needs the ``export`` extra (mcap, foxglove-schemas-protobuf).
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from seamctl import align
from seamctl import bus as busmod
from seamctl import decode as decmod
from seamctl import plot as plotmod

__all__ = ["ExportError", "ExportSummary", "export", "signal_schema", "add_parser", "run_cli",
           "TOPIC_PREFIX", "TF_TOPIC", "SCENE_TOPIC", "BASE_FRAME"]

TOPIC_PREFIX = "/seamctl/"
TF_TOPIC = "/tf"
SCENE_TOPIC = "/seamctl/scene"
BASE_FRAME = "base"
#: Length of a drawn unit normal (m), and of the commanded velocity arrows per m/s and per rad/s.
NORMAL_LENGTH_M = 0.05
TWIST_SCALE_S = 2.0
SEAM_HALF_LENGTH_M = 0.1
EXPORT_MODULES = ("mcap", "foxglove_schemas_protobuf", "google.protobuf")
SLOT_RGBA = ((0.12, 0.47, 0.71, 1.0), (1.0, 0.5, 0.05, 1.0), (0.17, 0.63, 0.17, 1.0))


class ExportError(busmod.SeamctlError):
    """The export cannot be written (the text names the file)."""


class NothingToExport(ExportError):
    """The log holds no valid frame."""


@dataclass
class ExportSummary:
    """What one export wrote: messages per topic, bad frames skipped, notes."""
    path: str
    messages: dict[str, int] = field(default_factory=dict)
    bad: int = 0
    notes: list[str] = field(default_factory=list)

    def line(self) -> str:
        total = sum(self.messages.values())
        topics = ", ".join(f"{t} {n}" for t, n in sorted(self.messages.items()))
        return f"{total} messages on {len(self.messages)} topics ({topics}); wrote {self.path}"


def signal_schema(msg: Any) -> dict[str, Any]:
    """The JSON Schema of a DBC message's JSON form: one number per signal
    (title with the unit), ``<signal>_name`` strings for value tables."""
    props: dict[str, Any] = {}
    for s in msg.signals:
        desc = s.comment or s.name
        props[s.name] = {"type": "number", "description": desc + (f" ({s.unit})" if s.unit else "")}
        if s.choices:
            props[f"{s.name}_name"] = {"type": "string", "description": f"value name of {s.name} (DBC VAL_)"}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": f"seamctl.{msg.name}",
            "description": msg.comment or msg.name, "type": "object", "properties": props}


def _signal_json(msg: Any, signals: dict[str, Any], decimals: dict[str, int]) -> bytes:
    out: dict[str, Any] = {}
    for s in msg.signals:
        raw = signals[s.name]
        v = float(raw)
        # integers stay exact (the 64-bit SecOC tag does not survive a float)
        out[s.name] = round(v, decimals[s.name]) if decimals[s.name] else (raw if isinstance(raw, int) else int(round(v)))
        if s.choices:
            name = s.choices.get(int(v))
            out[f"{s.name}_name"] = str(name) if name is not None else str(int(v))
    return json.dumps(out, separators=(",", ":")).encode()


def _descriptor_set(descriptor: Any) -> bytes:
    """A FileDescriptorSet of a protobuf message type and its imports (the MCAP protobuf schema)."""
    from google.protobuf import descriptor_pb2
    fds = descriptor_pb2.FileDescriptorSet()
    seen: set[str] = set()

    def add(fd: Any) -> None:
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        fd.CopyToProto(fds.file.add())

    add(descriptor.file)
    return fds.SerializeToString()


# ---- geometry -------------------------------------------------------------------------


def quat_from_matrix(r: Any) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix r[row][col]."""
    m00, m01, m02 = r[0]
    m10, m11, m12 = r[1]
    m20, m21, m22 = r[2]
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(sum(c * c for c in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quat_x_to(d: tuple[float, float, float]) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the shortest rotation taking +x onto the direction `d` (a Foxglove arrow points along +x)."""
    n = math.sqrt(sum(c * c for c in d))
    x, y, z = (c / n for c in d)
    if x < -1 + 1e-12:
        return (0.0, 0.0, 1.0, 0.0)
    w = 1.0 + x                       # half-angle form of the axis (1,0,0) x d, angle acos(x)
    q = (0.0, -z, y, w)
    k = math.sqrt(sum(c * c for c in q))
    return (q[0] / k, q[1] / k, q[2] / k, q[3] / k)


def _cross(a: Any, b: Any) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _norm(a: Any) -> float:
    return math.sqrt(sum(c * c for c in a))


def seam_point(p1: Any, n1: Any, p2: Any, n2: Any) -> tuple[float, float, float] | None:
    """The point of the seam line (the intersection of the planes (p1, n1)
    and (p2, n2)) nearest the midpoint of p1, p2; None if the planes are parallel."""
    s = _cross(n1, n2)
    ss = sum(c * c for c in s)
    if ss < 1e-12:
        return None
    m = tuple((a + b) / 2 for a, b in zip(p1, p2))
    h1 = sum(a * b for a, b in zip(n1, p1)) - sum(a * b for a, b in zip(n1, m))
    h2 = sum(a * b for a, b in zip(n2, p2)) - sum(a * b for a, b in zip(n2, m))
    # x = m + a n1 + b n2 with n1.x = n1.p1, n2.x = n2.p2 (the offset along s is 0)
    c11, c12, c22 = sum(a * a for a in n1), sum(a * b for a, b in zip(n1, n2)), sum(a * a for a in n2)
    det = c11 * c22 - c12 * c12
    a = (h1 * c22 - h2 * c12) / det
    b = (h2 * c11 - h1 * c12) / det
    return tuple(mi + a * u + b * v for mi, u, v in zip(m, n1, n2))  # type: ignore[return-value]


# ---- writing --------------------------------------------------------------------------


class _Writer:
    """The MCAP writer with the channels registered on first use."""

    def __init__(self, stream: Any, db: Any) -> None:
        from foxglove_schemas_protobuf import FrameTransform_pb2, SceneUpdate_pb2
        from mcap.writer import Writer
        self.pb_tf, self.pb_scene = FrameTransform_pb2, SceneUpdate_pb2
        self.db = db
        self.w = Writer(stream)
        self.w.start(profile="", library="seamctl export")
        self.channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def _channel(self, topic: str, schema_name: str, encoding: str, schema: bytes, msg_encoding: str) -> int:
        ch = self.channels.get(topic)
        if ch is None:
            sid = self.w.register_schema(name=schema_name, encoding=encoding, data=schema)
            ch = self.w.register_channel(topic=topic, message_encoding=msg_encoding, schema_id=sid)
            self.channels[topic] = ch
            self.counts[topic] = 0
        return ch

    def write(self, topic: str, ch: int, t: float, data: bytes) -> None:
        ns = int(round(t * 1e9))
        self.w.add_message(channel_id=ch, log_time=ns, publish_time=ns, data=data, sequence=self.counts[topic])
        self.counts[topic] += 1

    def signals(self, msg: Any, t: float, data: bytes) -> None:
        topic = TOPIC_PREFIX + msg.name
        ch = self._channel(topic, f"seamctl.{msg.name}", "jsonschema",
                           json.dumps(signal_schema(msg)).encode(), "json")
        self.write(topic, ch, t, data)

    def proto(self, topic: str, t: float, message: Any) -> None:
        d = message.DESCRIPTOR
        ch = self._channel(topic, d.full_name, "protobuf", _descriptor_set(d), "protobuf")
        self.write(topic, ch, t, message.SerializeToString())

    def transform(self, t: float, child: str, origin: Any, rot: Any) -> None:
        m = self.pb_tf.FrameTransform(parent_frame_id=BASE_FRAME, child_frame_id=child)
        m.timestamp.FromNanoseconds(int(round(t * 1e9)))
        m.translation.x, m.translation.y, m.translation.z = (float(c) for c in origin)
        q = quat_from_matrix(rot)
        m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w = q
        self.proto(TF_TOPIC, t, m)

    def finish(self) -> None:
        self.w.finish()


def _rgba(prim: Any, c: tuple[float, float, float, float]) -> None:
    prim.color.r, prim.color.g, prim.color.b, prim.color.a = c


def _arrow(entity: Any, origin: Any, vec: Any, length: float, color: tuple[float, float, float, float]) -> None:
    if not length > 1e-6:
        return
    a = entity.arrows.add()
    a.pose.position.x, a.pose.position.y, a.pose.position.z = (float(c) for c in origin)
    a.pose.orientation.x, a.pose.orientation.y, a.pose.orientation.z, a.pose.orientation.w = quat_x_to(vec)
    a.shaft_length = length * 0.8
    a.head_length = length * 0.2
    a.shaft_diameter = max(length * 0.04, 0.001)
    a.head_diameter = max(length * 0.1, 0.002)
    _rgba(a, color)


@dataclass
class _Cycle:
    """What the scene of one CTRL_MODEL frame is drawn from."""
    model: dict[str, float]
    state: str | None
    active_model: int | None
    contacts: int
    flange: tuple[float, float, float] | None
    twist: list[float] | None               #: [w; v] at the base origin
    truth: list[tuple[Any, Any, bool] | None] #: per slot (point, true normal, in contact)


def _scene(w: _Writer, t: float, c: _Cycle) -> None:
    upd = w.pb_scene.SceneUpdate()

    def entity(eid: str) -> Any:
        e = upd.entities.add()
        e.frame_id = BASE_FRAME
        e.id = eid
        e.timestamp.FromNanoseconds(int(round(t * 1e9)))
        return e

    est_normals: list[tuple[float, float, float] | None] = []
    anchors: list[Any] = []
    for k in range(3):
        n = (c.model[f"n{k + 1}x"], c.model[f"n{k + 1}y"], c.model[f"n{k + 1}z"])
        tr = c.truth[k] if k < len(c.truth) else None
        anchor = tr[0] if tr is not None and tr[0] is not None else c.flange
        est_normals.append(n if _norm(n) > 0.5 and c.contacts >> k & 1 else None)
        anchors.append(anchor)
        e = entity(f"normal/estimate/{k + 1}")
        if est_normals[k] is not None and anchor is not None:
            _arrow(e, anchor, n, NORMAL_LENGTH_M, SLOT_RGBA[k])
        e2 = entity(f"normal/true/{k + 1}")
        e3 = entity(f"contact/{k + 1}")
        if tr is not None and tr[0] is not None:
            if tr[1] is not None and _norm(tr[1]) > 0.5:
                _arrow(e2, tr[0], tr[1], NORMAL_LENGTH_M, (0.5, 0.5, 0.5, 0.8))
            if tr[2]:
                sp = e3.spheres.add()
                sp.pose.position.x, sp.pose.position.y, sp.pose.position.z = (float(x) for x in tr[0])
                sp.pose.orientation.w = 1.0
                sp.size.x = sp.size.y = sp.size.z = 0.006
                _rgba(sp, SLOT_RGBA[k])
    e = entity("seam")
    if c.state == "CONTACT" and c.active_model == 2 and est_normals[0] and est_normals[1]:
        s = _cross(est_normals[0], est_normals[1])
        ns = _norm(s)
        p = None
        if anchors[0] is not None and anchors[1] is not None and anchors[0] is not anchors[1]:
            p = seam_point(anchors[0], est_normals[0], anchors[1], est_normals[1])
        p = p if p is not None else anchors[0]
        if ns > 1e-6 and p is not None:
            line = e.lines.add()
            line.type = 0          # LINE_STRIP
            line.thickness = 0.002
            line.pose.orientation.w = 1.0
            for sign in (-1, 1):
                pt = line.points.add()
                pt.x, pt.y, pt.z = (pi + sign * SEAM_HALF_LENGTH_M * si / ns for pi, si in zip(p, s))
            _rgba(line, (0.58, 0.4, 0.74, 1.0))
    e = entity("twist/commanded")
    if c.twist is not None and c.flange is not None:
        wv, v0 = c.twist[:3], c.twist[3:]
        v = tuple(a + b for a, b in zip(v0, _cross(wv, c.flange)))     # velocity of the flange origin
        _arrow(e, c.flange, v, _norm(v) * TWIST_SCALE_S, (0.84, 0.15, 0.16, 1.0))
        _arrow(e, c.flange, wv, _norm(wv) * TWIST_SCALE_S * 0.1, (0.55, 0.34, 0.29, 1.0))
    w.proto(SCENE_TOPIC, t, upd)


def _truth_points(path: str, truth: plotmod.Truth) -> list[dict[int, tuple[float, float, float]]]:
    """Per expected slot: step -> true contact point (the truth records' vertices[].point)."""
    out: list[dict[int, tuple[float, float, float]]] = [{} for _ in truth.expect]
    with open(path, encoding="utf-8") as fh:
        next(fh, None)
        for line in fh:
            try:
                rec = json.loads(line)
                verts = {int(v["v"]): v for v in rec["vertices"]}
                step = int(rec["step"])
            except (ValueError, KeyError, TypeError, RecursionError):
                continue           # load_truth has checked every line but a partial last one
            for k, (vid, _s) in enumerate(truth.expect):
                pt = verts.get(vid, {}).get("point")
                if pt:
                    out[k][step] = tuple(float(x) for x in pt)  # type: ignore[assignment]
    return out


def export(log: str, out: str | Path, db: Any, truth_path: str | None = None, *,
           check_crc: bool = True) -> ExportSummary:
    """Write the MCAP file `out` from the bus log `log` (and the truth log).
    Raises decode.LogError, plot.PlotError or ExportError; `out` is then untouched."""
    plotmod.require_extra("seamctl export", "export", EXPORT_MODULES)
    from seamctl import _core
    truth = plotmod.load_truth(truth_path) if truth_path else None
    stats = decmod.DecodeStats()
    frames = [f for f in decmod.decode_log(log, db, stats=stats, check_crc=check_crc)]
    summary = ExportSummary(str(out), bad=stats.bad_total)
    good = [f for f in frames if isinstance(f, decmod.Frame)]
    out = Path(out)
    if out.is_dir():
        raise ExportError(f"-o {out}: is a directory")
    if not good:
        why = f" ({stats.summary().split('; ')[2]}; `seamctl decode` names each)" if stats.bad_total else ""
        raise NothingToExport(f"{log}: no valid frames to export{why}")
    decimals = {m.name: {s.name: busmod.signal_decimals(s) for s in m.signals} for m in db.messages}
    names = {m.name: m for m in db.messages}
    js_names = {"JOINT_STATE"} | {v for v, b in busmod.secured_variants(db).items() if b == "JOINT_STATE"}
    track = align.StepTrack.from_frames(
        ([f.timestamp for f in good if f.name == "JOINT_CMD"], [f.signals["step"] for f in good if f.name == "JOINT_CMD"]),
        ([f.timestamp for f in good if f.name in js_names], [f.signals["step"] for f in good if f.name in js_names]),
        (min(truth.steps), max(truth.steps)) if truth is not None and truth.steps else None)
    try:
        _core.load_library()
        kin = True
    except _core.LibraryError as exc:
        kin = False
        summary.notes.append(f"no forward kinematics ({exc}): no base -> flange transform, no twist arrows")
    points = _truth_points(truth_path, truth) if truth is not None and truth_path else []
    truth_events: list[tuple[float, int]] = []
    if truth is not None:
        sel, times = track.bus_times(sorted(set(truth.steps)))
        truth_events = list(zip(times, sel))
        if not sel:
            summary.notes.append(f"{truth_path}: no truth step falls within the bus log's steps: truth not exported")
    tcp_of = dict(zip(truth.steps, zip(truth.tcp, truth.rot))) if truth is not None else {}

    if not out.parent.is_dir():
        raise ExportError(f"-o {out}: no such directory {out.parent}")
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as stream:
            w = _Writer(stream, db)
            q: list[float] | None = None
            flange: tuple[float, float, float] | None = None
            jac: list[list[float]] | None = None
            twist: list[float] | None = None
            state, active, contacts = None, None, 0
            states = busmod.choices(db, "CTRL_STATUS", "state")
            ti = 0
            for f in good:
                while ti < len(truth_events) and truth_events[ti][0] <= f.timestamp:
                    tt, step = truth_events[ti]
                    p, r = tcp_of[step]
                    if len(r) == 9:
                        w.transform(tt, "tcp", p, (r[0:3], r[3:6], r[6:9]))
                    ti += 1
                w.signals(names[f.name], f.timestamp, _signal_json(names[f.name], f.signals, decimals[f.name]))
                if f.name in js_names and kin:
                    q = [f.signals[f"q{i}"] for i in range(1, 7)]
                    res = _core.ur5e_fk_jacobian(q)
                    if res.status == "SC_OK":
                        flange, jac = res.flange.origin, res.jacobian
                        w.transform(f.timestamp, "flange", res.flange.origin, res.flange.rot)
                elif f.name == "JOINT_CMD" and jac is not None:
                    qd = [f.signals[f"qd{i}"] for i in range(1, 7)]
                    twist = [sum(jac[i][r] * qd[i] for i in range(6)) for r in range(6)]
                elif f.name == "CTRL_STATUS":
                    state, active = states.get(int(f.signals["state"])), int(f.signals["model"])
                    contacts = int(f.signals["contacts"])
                elif f.name == "CTRL_MODEL":
                    per: list[tuple[Any, Any, bool] | None] = []
                    step = track.step_at(f.timestamp) if truth is not None else None
                    for k in range(len(truth.expect) if truth is not None else 0):
                        rec = truth.vertex[k].get(step) if step is not None else None  # type: ignore[union-attr]
                        pt = points[k].get(step) if step is not None else None
                        per.append((pt, rec[0], rec[2]) if rec is not None and pt is not None else None)
                    _scene(w, f.timestamp, _Cycle(f.signals, state, active, contacts, flange, twist, per))
            while ti < len(truth_events):
                tt, step = truth_events[ti]
                p, r = tcp_of[step]
                if len(r) == 9:
                    w.transform(tt, "tcp", p, (r[0:3], r[3:6], r[6:9]))
                ti += 1
            w.finish()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)    # mkstemp's 0600 -> what open() would have made
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    summary.messages = dict(w.counts)
    return summary


# ---- the command line -----------------------------------------------------------------------------

DESCRIPTION = """\
Export a seamctl bus log (any format `seamctl decode` reads) as an MCAP file
for Foxglove and PlotJuggler:

  /seamctl/<MESSAGE>  every DBC message as JSON, its signals in physical
                      units (and <signal>_name for value tables)
  /tf                 foxglove.FrameTransform: base -> flange (forward
                      kinematics of JOINT_STATE by the core), and with --truth
                      base -> tcp (the true tool pose)
  /seamctl/scene      foxglove.SceneUpdate at each CTRL_MODEL: estimated
                      normals, the seam axis, the commanded twist; with
                      --truth the true contacts and normals

Times are the bus log's receive times; the truth is aligned by step
(docs/tools.md, "Aligning the truth"). Bad frames (CRC, length, ...) are
skipped and counted. Needs the `export` extra (mcap,
foxglove-schemas-protobuf)."""

EPILOG = """\
examples:
  seamctl export run.blf -o run.mcap
  seamctl export build/vgroove.log --truth build/vgroove.truth.jsonl -o build/vgroove.mcap

exit status: 0 written (a summary on stderr), 1 the export extra is missing
(pip install 'seamctl[export]') or the DBC cannot be loaded, 2 an unreadable
log or truth file, or an output that cannot be written (nothing is left
behind), 3 no valid frame to export."""


def add_parser(sub: Any) -> None:
    p = plotmod.add_log_parser(sub, "export", "an MCAP file of a bus log for Foxglove and PlotJuggler",
                               DESCRIPTION, EPILOG, "FILE.mcap", "the MCAP file to write")
    p.add_argument("--no-e2e", action="store_true", help="do not check the CRC (logs of other tools)")
    p.add_argument("--dbc", metavar="FILE", help="the DBC (default: the repository's)")
    p.set_defaults(func=run_cli)


def run_cli(args: Any) -> int:
    err = sys.stderr
    try:
        plotmod.require_extra("seamctl export", "export", EXPORT_MODULES)
        db = busmod.load_dbc(args.dbc)
    except (plotmod.MissingExtra, busmod.DbcError) as exc:
        print(f"seamctl export: {exc}", file=err)
        return 1
    try:
        summary = export(args.log, args.output, db, args.truth, check_crc=not args.no_e2e)
    except (decmod.LogError, plotmod.PlotError) as exc:
        print(f"seamctl export: {exc}", file=err)
        return 2
    except ExportError as exc:
        print(f"seamctl export: {exc}", file=err)
        return 3 if isinstance(exc, NothingToExport) else 2
    except OSError as exc:
        print(f"seamctl export: -o {args.output}: cannot write: {exc.strerror or exc}", file=err)
        return 2
    for note in summary.notes:
        print(f"seamctl export: {note}", file=err)
    if summary.bad:
        print(f"seamctl export: {args.log}: {summary.bad} bad frames skipped", file=err)
    print(f"seamctl export: {summary.line()}", file=err)
    return 0
