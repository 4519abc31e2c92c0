"""`seamctl export`: bus logs written as MCAP and read back with the mcap
reader. The signal topics must hold every frame of the log with the values
it was encoded with; the transforms must be the core's forward kinematics
of each JOINT_STATE and the truth's tool pose; the scene must draw the
estimated normals where the truth has the contacts. Errors leave no file."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import can
import pytest

mcap_reader = pytest.importorskip("mcap.reader")
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform  # noqa: E402
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate  # noqa: E402

import test_plot  # noqa: E402  (the synthetic lockstep session with its truth)
from frames import known_frames  # noqa: E402
from seamctl import _core, cli  # noqa: E402
from seamctl import export as exportmod  # noqa: E402

T0 = 1_700_000_100.0


def read(path: Path) -> tuple[dict[str, tuple[str, str, str]], list[tuple[str, int, bytes]]]:
    """({topic: (schema name, schema encoding, message encoding)}, [(topic, log_time, data)])."""
    with path.open("rb") as fh:
        r = mcap_reader.make_reader(fh)
        summary = r.get_summary()
        chans = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding,
                           c.message_encoding) for c in summary.channels.values()}
        msgs = [(ch.topic, m.log_time, m.data) for _s, ch, m in r.iter_messages(log_time_order=False)]
        assert summary.statistics.message_count == len(msgs)
    return chans, msgs


def rotate(q, v):
    """v rotated by the quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    r = ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
         (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
         (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))
    return tuple(sum(r[i][j] * v[j] for j in range(3)) for i in range(3))


@pytest.fixture
def known_log(db, tmp_path):
    """A .log of known frames of every DBC message (a JOINT_STATE with real joint angles)."""
    frames = known_frames(db, n=4)
    log = tmp_path / "known.log"
    with can.CanutilsLogWriter(str(log), channel="vcan0") as w:
        for i, (_name, _values, m) in enumerate(frames):
            m.timestamp = T0 + i * 0.000125
            m.channel = "vcan0"
            w.on_message_received(m)
    return log, frames


def test_every_frame_on_its_topic_with_its_values(db, known_log, tmp_path):
    log, frames = known_log
    out = tmp_path / "known.mcap"
    assert cli.main(["export", str(log), "-o", str(out)]) == 0
    chans, msgs = read(out)
    for m in db.messages:
        assert chans[f"/seamctl/{m.name}"] == (f"seamctl.{m.name}", "jsonschema", "json")
    assert chans["/tf"] == ("foxglove.FrameTransform", "protobuf", "protobuf")
    assert chans["/seamctl/scene"] == ("foxglove.SceneUpdate", "protobuf", "protobuf")
    counts = Counter(t for t, _, _ in msgs)
    want = Counter(f"/seamctl/{name}" for name, _, _ in frames)
    assert {t: n for t, n in counts.items() if t in want} == want
    # one flange pose per JOINT_STATE (and per JOINT_STATE_SEC, its authenticated variant)
    assert counts["/tf"] == want["/seamctl/JOINT_STATE"] + want["/seamctl/JOINT_STATE_SEC"]
    assert counts["/seamctl/scene"] == want["/seamctl/CTRL_MODEL"]  # one scene per CTRL_MODEL
    signal_msgs = [(t, lt, json.loads(d)) for t, lt, d in msgs if t in want]
    assert len(signal_msgs) == len(frames)
    for (name, values, m), (topic, log_time, doc) in zip(frames, signal_msgs):
        assert topic == f"/seamctl/{name}" and log_time == round(m.timestamp * 1e9)
        msg = db.get_message_by_name(name)
        for s in msg.signals:
            if s.name in values:
                assert doc[s.name] == pytest.approx(values[s.name], abs=s.scale / 2), (name, s.name)
                # rounded to the signal's resolution: no 7.8500000000000005
                dec = max(0, -math.floor(math.log10(s.scale) + 1e-9))
                assert repr(doc[s.name]) == repr(round(doc[s.name], dec)), (name, s.name, doc[s.name])
            if s.choices:
                label = s.choices.get(int(doc[s.name]))
                assert doc[f"{s.name}_name"] == (str(label) if label is not None else str(int(doc[s.name])))
        assert set(doc) >= {s.name for s in msg.signals}
    # the schema describes what the messages hold
    with out.open("rb") as fh:
        summary = mcap_reader.make_reader(fh).get_summary()
    schema = next(json.loads(s.data) for s in summary.schemas.values() if s.name == "seamctl.CTRL_STATUS")
    assert set(schema["properties"]) >= {"state", "state_name", "f1", "crc"}


def test_flange_transforms_are_the_cores_forward_kinematics(db, known_log, tmp_path):
    log, frames = known_log
    out = tmp_path / "known.mcap"
    assert cli.main(["export", str(log), "-o", str(out)]) == 0
    _, msgs = read(out)
    tfs = [FrameTransform.FromString(d) for t, _, d in msgs if t == "/tf"]
    states = [v for name, v, _ in frames if name in ("JOINT_STATE", "JOINT_STATE_SEC")]
    assert len(tfs) == len(states)
    for tf, v in zip(tfs, states):
        assert (tf.parent_frame_id, tf.child_frame_id) == ("base", "flange")
        fk = _core.ur5e_fk_jacobian([v[f"q{i}"] for i in range(1, 7)]).flange
        assert (tf.translation.x, tf.translation.y, tf.translation.z) == pytest.approx(fk.origin, abs=1e-6)
        q = (tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w)
        for c in range(3):   # the quaternion turns base axis c into the flange's axis c
            axis = tuple(fk.rot[r][c] for r in range(3))
            assert rotate(q, tuple(float(i == c) for i in range(3))) == pytest.approx(axis, abs=1e-6)


def test_truth_session_transforms_and_scene(db, tmp_path):
    log, truth = test_plot.write_session(db, tmp_path)
    out = tmp_path / "session.mcap"
    assert cli.main(["export", str(log), "--truth", str(truth), "-o", str(out)]) == 0
    _, msgs = read(out)
    tfs = [(lt, FrameTransform.FromString(d)) for t, lt, d in msgs if t == "/tf"]
    tcp = [(lt, tf) for lt, tf in tfs if tf.child_frame_id == "tcp"]
    assert len(tcp) == test_plot.STEPS           # the truth steps within the log's (the truth covers more)
    recs = [json.loads(line) for line in truth.read_text().splitlines()[1:-1]]
    by_step = {r["step"]: r for r in recs}
    js_times = sorted(lt for t, lt, _ in msgs if t == "/seamctl/JOINT_CMD")
    for k, (lt, tf) in enumerate(tcp):
        p = by_step[test_plot.N0 + k]["tcp"]["p"]
        assert (tf.translation.x, tf.translation.y, tf.translation.z) == pytest.approx(p, abs=1e-9)
        assert lt == js_times[k]                 # at the bus time of its step's JOINT_CMD
    scenes = [SceneUpdate.FromString(d) for t, _, d in msgs if t == "/seamctl/scene"]
    assert len(scenes) == test_plot.STEPS // 10
    in_contact = 0
    for sc in scenes:
        ents = {e.id: e for e in sc.entities}
        assert set(ents) >= {"normal/estimate/1", "normal/estimate/2", "contact/1", "seam", "twist/commanded"}
        if ents["contact/1"].spheres:   # the truth's contact is the controller's CONTACT in this session
            in_contact += 1
            for k in range(2):
                (arrow,) = ents[f"normal/estimate/{k + 1}"].arrows
                o = arrow.pose.orientation
                d = rotate((o.x, o.y, o.z, o.w), (1.0, 0.0, 0.0))
                assert d == pytest.approx(test_plot.EST[k], abs=1e-9)
                (sphere,) = ents[f"contact/{k + 1}"].spheres          # the estimate drawn at the true point
                assert (arrow.pose.position.x, arrow.pose.position.y, arrow.pose.position.z) == pytest.approx(
                    (sphere.pose.position.x, sphere.pose.position.y, sphere.pose.position.z))
            (line,) = ents["seam"].lines
            a, b = ((p.x, p.y, p.z) for p in line.points)
            axis = [bi - ai for ai, bi in zip(a, b)]
            n1, n2 = test_plot.EST
            assert abs(sum(x * y for x, y in zip(axis, n1))) < 1e-9 and abs(sum(x * y for x, y in zip(axis, n2))) < 1e-9
        else:
            assert not ents["seam"].lines
    assert 0 < in_contact < len(scenes)


def test_seam_point_lies_on_both_planes():
    s = math.sqrt(0.5)
    p1, n1, p2, n2 = (0.3, -0.01, 0.01), (0, -s, s), (0.2, 0.01, 0.01), (0, s, s)
    x = exportmod.seam_point(p1, n1, p2, n2)
    for p, n in ((p1, n1), (p2, n2)):
        assert sum(a * (b - c) for a, b, c in zip(n, x, p)) == pytest.approx(0, abs=1e-12)
    assert x[0] == pytest.approx(0.25)            # nearest the midpoint along the seam
    assert exportmod.seam_point(p1, n1, p2, n1) is None


def no_leftovers(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.suffix in (".mcap", ".tmp"))


def test_errors_are_one_line_and_leave_no_file(db, known_log, tmp_path, capsys, monkeypatch):
    log, _ = known_log
    out = tmp_path / "x.mcap"
    garbage = tmp_path / "garbage.log"
    garbage.write_text("(1700000000.000000) vcan0 200##1" + "00" * db.get_message_by_name("CTRL_STATUS").length
                       + "\nthis is not a candump line\n")
    bad_truth = tmp_path / "bad.jsonl"
    bad_truth.write_bytes(b'{"scene": "x", "expect": []}\n\xff\xfe\n')
    empty = tmp_path / "empty.log"
    empty.write_text("")
    cases = [([str(tmp_path / "missing.log")], 2, "no such file"),
             ([str(garbage)], 3, "garbage.log: no valid frames to export (skipped 2 bad (1 CRC error, "
                                 "1 unreadable line)"),
             ([str(log), "--truth", str(bad_truth)], 2, "not UTF-8"),
             ([str(empty)], 3, "no valid frames")]
    for argv, code, text in cases:
        assert cli.main(["export", *argv, "-o", str(out)]) == code, argv
        e = capsys.readouterr().err.strip()
        assert text in e and len(e.splitlines()) == 1 and "Traceback" not in e, e
        assert no_leftovers(tmp_path) == [], argv
    assert cli.main(["export", str(log), "-o", str(tmp_path / "nodir" / "x.mcap")]) == 2
    assert "no such directory" in capsys.readouterr().err
    # an error while writing removes the temporary file and keeps an older export
    out.write_bytes(b"old")
    monkeypatch.setattr(exportmod, "_scene", lambda *a: (_ for _ in ()).throw(OSError(28, "No space left")))
    assert cli.main(["export", str(log), "-o", str(out)]) == 2
    assert "No space left" in capsys.readouterr().err
    assert out.read_bytes() == b"old" and no_leftovers(tmp_path) == ["x.mcap"]


def test_missing_extra_names_it(db, known_log, tmp_path, capsys, monkeypatch):
    import importlib.util
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mcap" else real(name, *a))
    log, _ = known_log
    assert cli.main(["export", str(log), "-o", str(tmp_path / "x.mcap")]) == 1
    assert "pip install 'seamctl[export]'" in capsys.readouterr().err
    assert not (tmp_path / "x.mcap").exists()
