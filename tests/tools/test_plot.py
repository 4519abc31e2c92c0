"""`seamctl plot`: a synthetic lockstep session (JOINT_STATE, FT_SENSOR,
JOINT_CMD every step; CTRL_STATUS and CTRL_MODEL every 10 steps) whose bus
step numbers wrap at 65536 and whose bus clock runs 3x slower than the
simulated one, with a truth log whose true normals differ from the
estimates by a known, step-dependent angle. The normal error must come out
as that angle, which it only does when the truth is aligned by step (not by
time) and by the JOINT_CMD of the same cycle (the next JOINT_STATE is
sometimes logged before the cycle's CTRL_MODEL). Every PNG is written."""

from __future__ import annotations

import json
import math
from pathlib import Path

import can
import pytest

from fake_controller import sealed
from seamctl import cli
from seamctl import plot as plotmod

N0 = 65000          # first simulator step: the bus's 16-bit step wraps during the run
STEPS = 1500
BUS_DT = 0.003      # bus time per step (lockstep: slower than the simulated 1 ms)
S = math.sqrt(0.5)
EST = ((0.0, -S, S), (0.0, S, S))      # the controller's estimates (constant)


def true_angle(n: int) -> float:
    """The true normal is the estimate rotated by this angle about base x."""
    return 0.003 * ((n - N0) % 300)


def rot_x(v: tuple[float, float, float], a: float) -> tuple[float, float, float]:
    x, y, z = v
    return (x, y * math.cos(a) - z * math.sin(a), y * math.sin(a) + z * math.cos(a))


def state_of(n: int) -> int:
    k = n - N0
    return 0 if k < 100 else 1 if k < 200 else 2 if k < 500 else 3 if k < 1300 else 4


def write_session(db, tmp_path: Path) -> tuple[Path, Path]:
    log = tmp_path / "session.log"
    truth = tmp_path / "session.truth.jsonl"
    counters: dict[str, int] = {}

    def frame(name: str, t: float, **values) -> can.Message:
        c = counters.get(name, 0)
        counters[name] = (c + 1) % 256
        m = sealed(db, name, c, **values)
        m.timestamp = t
        m.channel = "vcan0"
        return m

    frames = []
    t0 = 1_700_000_000.0
    for k in range(STEPS):
        n = N0 + k
        t = t0 + k * BUS_DT
        st = state_of(n)
        contact = st == 3
        js = frame("JOINT_STATE", t, step=n % 65536, q1=0.1 + 1e-4 * k)
        cycle = [frame("FT_SENSOR", t + 0.0001, step=n % 65536, fz=5.0),
                 frame("JOINT_CMD", t + 0.0002, step=n % 65536, mode=1 if st in (2, 3, 4) else 0)]
        if k % 10 == 0:
            f = 8.0 + 0.5 * math.sin(k / 50) if contact else 0.0
            cycle.append(frame("CTRL_STATUS", t + 0.0003, state=st, model=2 if contact else 0, contacts=3 if contact else 0,
                               f1=f, f2=f * 0.9, cycle=k, exec_us=2.0 + (k % 7), travel=0.001 * k / STEPS))
            cycle.append(frame("CTRL_MODEL", t + 0.0004, sigma=math.pi / 2 if contact else 0, d1=0.024 if contact else 0,
                               d2=0.024 if contact else 0, qd4=0.01 if 800 < k < 1200 else 0,
                               qd6=-0.02 if st == 2 else 0, fsp1=8, fsp2=8,
                               n1x=EST[0][0], n1y=EST[0][1], n1z=EST[0][2], n2x=EST[1][0], n2y=EST[1][1], n2z=EST[1][2]))
        frames.append(js)
        frames.extend(cycle)
    # the race: now and then the next JOINT_STATE is logged before this cycle's
    # CTRL_MODEL (a receiver may see them so); JOINT_CMD still precedes it
    reordered: list[can.Message] = []
    i = 0
    while i < len(frames):
        m = frames[i]
        nxt = frames[i + 1] if i + 1 < len(frames) else None
        if m.arbitration_id == 0x210 and nxt is not None and nxt.arbitration_id == 0x100 and len(reordered) % 3 == 0:
            nxt_ts, m_ts = nxt.timestamp, m.timestamp
            nxt.timestamp, m.timestamp = m_ts, nxt_ts - 1e-6
            reordered.extend([nxt, m])
            i += 2
            continue
        reordered.append(m)
        i += 1
    reordered.sort(key=lambda m: m.timestamp)
    with can.CanutilsLogWriter(str(log), channel="vcan0") as w:
        for m in reordered:
            w.on_message_received(m)

    with truth.open("w") as fh:
        fh.write(json.dumps({"scene": "synthetic", "scene_file": "x.scene", "tool_file": "fork2.tool",
                             "step_s": 0.001, "substeps": 1, "expect": [{"vertex": 0, "surface": "groove.left"},
                                                                        {"vertex": 1, "surface": "groove.right"}],
                             "approach": [0, 0, -1]}) + "\n")
        for k in range(-50, STEPS + 50):           # the truth covers more than the bus log
            n = N0 + k
            a = true_angle(n)
            contact = state_of(n) == 3 if 0 <= k < STEPS else False
            verts = [{"v": v, "contact": contact, "surface": ("groove.left", "groove.right")[v],
                      "normal": list(rot_x(EST[v], a)), "force": 8.1 if contact else 0.0,
                      "point": [-0.45 + 1e-5 * k, -0.13 + (0.01, -0.01)[v], 0.115]} for v in (0, 1)]
            fh.write(json.dumps({"step": n, "t": n * 0.001, "tcp": {"p": [-0.45 + 1e-5 * k, -0.13, 0.125 - 1e-5 * min(k, 500)],
                                                                     "R": [1, 0, 0, 0, 1, 0, 0, 0, 1]},
                                 "vertices": verts}) + "\n")
        fh.write('{"step": 99999, "t"')            # a truncated last line, as after a kill
    return log, truth


@pytest.fixture
def session(db, tmp_path):
    return write_session(db, tmp_path)


def test_unwrap():
    assert plotmod.unwrap([65534, 65535, 0, 1, 3]) == [65534, 65535, 65536, 65537, 65539]
    assert plotmod.unwrap([10, 9, 11]) == [10, 9, 11]             # a step back stays back


def test_normal_error_is_aligned_by_step(db, session):
    log, truth_path = session
    data = plotmod.load_bus(str(log), db)
    truth = plotmod.load_truth(str(truth_path))
    assert not data.bad and len(data.model) == STEPS // 10
    times, steps = plotmod.bus_steps(data, (truth.steps[0], truth.steps[-1]))
    assert steps[0] == N0 and steps[-1] == N0 + STEPS - 1       # unwrapped past 65535, offset chosen
    errs = plotmod.normal_errors(data, truth)
    assert len(errs) == 2
    first_contact = min(k for k in range(0, STEPS, 10) if state_of(N0 + k) == 3)
    for k, (ts, e, contact) in enumerate(errs):
        # no error before the slot's first contact (the controller's first estimate)
        assert len(ts) == (STEPS - first_contact) // 10
        assert min(ts) >= first_contact * BUS_DT
        for t, err in zip(ts, e):
            n = N0 + math.floor(t / BUS_DT)       # the cycle whose reports these are
            assert err == pytest.approx(math.degrees(true_angle(n)), abs=0.03), (k, t)
        assert any(contact) and not all(contact)


def test_plot_writes_every_png(db, session, tmp_path, capsys):
    log, truth = session
    out = tmp_path / "plots"
    assert cli.main(["plot", str(log), "--truth", str(truth), "-o", str(out)]) == 0
    listed = capsys.readouterr().out.split()
    for name in plotmod.PLOTS:
        png = out / f"{name}.png"
        assert str(png) in listed
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_without_truth_and_only(db, session, tmp_path):
    log, _ = session
    out = tmp_path / "p2"
    assert cli.main(["plot", str(log), "-o", str(out), "--only", "forces,timing"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["forces.png", "timing.png"]
    assert cli.main(["plot", str(log), "-o", str(out), "--only", "force"]) == 2


def test_plot_errors_name_file_and_line(db, session, tmp_path, capsys):
    log, truth = session
    bad = tmp_path / "bad.jsonl"
    lines = truth.read_text().splitlines()
    bad.write_text("\n".join(lines[:3] + ["{not json"] + lines[3:6]) + "\n")
    assert cli.main(["plot", str(log), "--truth", str(bad), "-o", str(tmp_path / "x")]) == 2
    assert "bad.jsonl:4: not JSON" in capsys.readouterr().err
    empty = tmp_path / "empty.log"
    empty.write_text("")
    assert cli.main(["plot", str(empty), "-o", str(tmp_path / "y")]) == 3
    assert "nothing to plot" in capsys.readouterr().err


def test_time_base_slots_and_gaps(db, session):
    log, truth_path = session
    data = plotmod.load_bus(str(log), db)
    truth = plotmod.load_truth(str(truth_path))
    assert plotmod.set_time_base(data, truth, "sim") == "sim"
    # simulated time: the step of the cycle x step_s (not the 3x slower bus clock)
    for t, x in zip(data.model.t, data.model.x):
        assert x == pytest.approx((N0 + math.floor(t / BUS_DT + 1e-9)) * 0.001)
    assert plotmod.set_time_base(data, truth, "log") == "log" and data.model.x == data.model.t
    # slot 3 carries nothing in this session: left out
    assert plotmod.used_slots(data) == [0, 1] and plotmod.used_slots(data, truth) == [0, 1]
    # sigma, d1, d2: NaN outside CONTACT, the reported value in it
    seam = plotmod.seam_values(data)
    for k, t in enumerate(data.model.t):
        in_contact = state_of(N0 + math.floor(t / BUS_DT + 1e-9)) == 3
        assert math.isnan(seam["d1"][k]) != in_contact
        if in_contact:
            assert seam["sigma"][k] == pytest.approx(math.pi / 2, abs=1e-3)


def test_robust_timing_axis():
    vals = [1.0] * 990 + [1.2] * 9 + [500.0]             # one outlier
    lo, hi, above = plotmod.robust_limits(vals, nominal=1.0)
    assert lo <= 1.0 < 1.2 < hi < 2.0 and above == 1
    lo, hi, above = plotmod.robust_limits([3.0] * 100, nominal=1.0)
    assert lo <= 1.0 and hi >= 3.0 and above == 0          # the nominal period is always on the axis


def test_plot_argument_errors_are_one_line(db, session, tmp_path, capsys, monkeypatch):
    log, truth = session
    assert cli.main(["plot", str(log), "-o", str(tmp_path / "n"), "--only", "normals"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "seamctl plot: --only normals: normals needs --truth (the simulator's ground-truth log)"
    f = tmp_path / "afile"
    f.write_text("x")
    assert cli.main(["plot", str(log), "-o", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"seamctl plot: -o {f}: exists and is not a directory"
    for name, content in (("list.jsonl", b'{"scene": "s", "expect": []}\n[1, 2]\n{}\n'),
                          ("latin1.jsonl", b'{"scene": "s\xe9", "expect": []}\n')):
        bad = tmp_path / name
        bad.write_bytes(content)
        assert cli.main(["plot", str(log), "--truth", str(bad), "-o", str(tmp_path / "p")]) == 2
        err = capsys.readouterr().err.strip()
        assert name in err and len(err.splitlines()) == 1 and "Traceback" not in err, err
    import importlib.util
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "matplotlib" else real(n, *a))
    assert cli.main(["plot", str(log), "-o", str(tmp_path / "q")]) == 1
    assert "pip install 'seamctl[plot]'" in capsys.readouterr().err
