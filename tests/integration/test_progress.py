"""The progress lines of the closed-loop runs (tools/demo/progress.py), without a bus:
a fake clock and fake CTRL_STATUS frames; the runner's relay of a group's
output; the terminal writer of the session fixture past pytest's capture."""

from __future__ import annotations

import io
import re
import subprocess
import sys
import textwrap
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

import progress
import runner

HERE = Path(__file__).resolve().parent


@dataclass
class St:
    """The fields of a CTRL_STATUS the reporter reads."""
    state: str
    cycle: int
    fault: str = "NONE"


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


LINE = re.compile(r"progress: (\S+) (\d+)/(\d+) \| ([^|]+) \| sim ([\d.]+) s \| (\S+) steps/s \| (.+)")


def parse(text: str) -> dict[str, str]:
    m = LINE.fullmatch(text)
    assert m, text
    return dict(zip(("name", "k", "n", "phase", "sim", "rate", "left"), m.groups()))


def drive(p: progress.Progress, clock: Clock, script: list[tuple[str | None, str | None, str | None, float]],
          steps_per_s: float, dt: float = 0.2) -> list[tuple[float, str]]:
    """Run `script` [(label, action, state, wall seconds)] with updates every
    `dt` s, the cycle growing at `steps_per_s`; returns (time, line) of each line."""
    out = []
    cycle = 0.0
    for label, action, state, dur in script:
        end = clock.t + dur
        while True:
            st = St(state, int(cycle)) if state else None
            text = p.update(label, action, st)
            if text:
                out.append((clock.t, text))
            if clock.t >= end - 1e-9:
                break
            clock.t += dt
            if state:
                cycle += steps_per_s * dt
    return out


DEMO = [(None, None, None, 2.0), ("contact", "wait CONTACT", "ARMED", 1.0),
        ("contact", "wait CONTACT", "APPROACH", 25.0), ("contact", "wait CONTACT", "CONTACT", 0.0),
        ("settle", "hold", "CONTACT", 3.0), ("slide", "motion", "CONTACT", 0.0), ("slide", "hold", "CONTACT", 47.0),
        ("retract", "command", "CONTACT", 0.0), ("retract", "wait IDLE", "RETRACT", 12.0),
        ("retract", "wait IDLE", "IDLE", 0.5)]


def test_one_line_per_phase_and_one_per_interval():
    clock = Clock()
    lines: list[str] = []
    p = progress.Progress([("vgroove_demo", 15.5)], lines.append, clock=clock)
    p.begin(0)
    got = drive(p, clock, DEMO, steps_per_s=200.0)
    assert [t for _, t in got] == lines
    phases = [parse(t)["phase"] for _, t in got]
    # every phase once, in order; a phase longer than the interval again every 10 s, never more often
    dedup = [ph for i, ph in enumerate(phases) if i == 0 or ph != phases[i - 1]]
    assert dedup == ["start", "approach", "contact made", "settle", "slide", "retract", "idle"]
    for ph, wall in (("approach", 25.0), ("slide", 47.0), ("retract", 12.0), ("settle", 3.0)):
        times = [t for t, text in got if parse(text)["phase"] == ph]
        assert len(times) == 1 + int(wall // progress.INTERVAL_S), (ph, times)
        assert all(b - a >= progress.INTERVAL_S - 1e-9 for a, b in zip(times, times[1:])), (ph, times)
    assert all(parse(t)["name"] == "vgroove_demo" and parse(t)["k"] == "1" for t in lines)


def test_simulated_time_and_steps_per_second():
    clock = Clock()
    p = progress.Progress([("a", 100.0)], lambda _t: None, clock=clock, interval_s=5.0)
    p.begin(0)
    got = drive(p, clock, [("slide", "hold", "CONTACT", 30.0)], steps_per_s=150.0, dt=0.5)
    last = parse(got[-1][1])
    assert float(last["sim"]) == pytest.approx(p._cycle / 1000)
    assert float(last["sim"]) == pytest.approx(4.5, abs=0.01)       # 30 s at 150 steps/s
    assert float(last["rate"]) == pytest.approx(150.0, abs=1)
    assert parse(got[0][1])["rate"] == "-"                           # one sample: no rate yet


def test_rate_follows_the_last_window_only():
    clock = Clock()
    p = progress.Progress([("a", 100.0)], lambda _t: None, clock=clock)
    p.begin(0)
    cycle = 0
    for _ in range(100):           # 20 s at 500 steps/s
        p.update("x", "hold", St("CONTACT", cycle))
        clock.t += 0.2
        cycle += 100
    for _ in range(100):           # then 20 s at 50 steps/s
        p.update("x", "hold", St("CONTACT", cycle))
        clock.t += 0.2
        cycle += 10
    assert p.rate() == pytest.approx(50.0, rel=0.05)
    # the time left is counted at the mean since the first step, not the last window's rate
    mean = p._cycle / (clock.t - 0.2 - 1000.0)
    assert p.mean_rate() == pytest.approx(mean)
    assert p.left_s() == pytest.approx((100000 - p._cycle) / mean)


def test_mean_rate_starts_at_the_first_step():
    """The seconds before the simulator's first step (start-up) do not count."""
    clock = Clock()
    p = progress.Progress([("a", 10.0)], lambda _t: None, clock=clock)
    p.begin(0)
    for _ in range(30):            # 6 s of start-up at cycle 0
        p.update(None, None, St("ARMED", 0))
        clock.t += 0.2
    assert p.mean_rate() is None and p.left_s() is None
    for c in range(1, 51):         # then 10 s at 100 steps/s
        p.update(None, None, St("APPROACH", 20 * c))
        clock.t += 0.2
    assert p.mean_rate() == pytest.approx(100.0)
    assert p.left_s() == pytest.approx((10000 - 1000) / 100.0)


def test_time_left_from_the_plan_and_the_measured_rate():
    clock = Clock()
    p = progress.Progress([("a", 20.0), ("b", 10.0)], lambda _t: None, clock=clock)
    assert p.left_s() is None
    p.begin(0)
    p.update("x", "hold", St("CONTACT", 0))
    assert p.left_s() is None                                        # no rate yet
    clock.t += 50.0
    text = p.update("y", "hold", St("CONTACT", 5000))                # 100 steps/s
    # (20 000 - 5000) steps of a, 10 000 of b, at 100 steps/s
    assert p.left_s() == pytest.approx(250.0)
    assert parse(text)["left"] == "~4 min 10 s left"
    clock.t += 150.0
    p.update("y", "hold", St("CONTACT", 21000))                      # past the plan: a itself adds nothing
    assert p.left_s() == pytest.approx(10000 / (21000 / 200.0))     # at the mean since the first step
    clock.t += 40.0                                                   # stopping a takes 40 s more
    end = p.end(True)
    assert "done" in end and "sim 21.00 s" in end and "240.0 s wall" in end
    p.begin(1)
    p.update(None, None, St("ARMED", 0))
    clock.t += 10.0
    p.update("x", "hold", St("CONTACT", 1000))                       # 100 steps/s now
    # b's 9000 steps left at the 100 steps/s measured; nothing after b
    assert p.left_s() == pytest.approx(90.0)


def test_later_scenarios_count_at_the_finished_ones_overall_rate():
    clock = Clock()
    p = progress.Progress([("a", 2.0), ("b", 3.0), ("c", 4.0)], lambda _t: None, clock=clock)
    p.begin(0)
    clock.t += 10.0      # 10 s of start-up
    p.update(None, None, St("APPROACH", 0))
    clock.t += 10.0
    p.update(None, None, St("APPROACH", 2000))
    clock.t += 5.0       # and 5 s to stop
    p.end(True)          # 2000 steps in 25 s: 80 steps/s overall
    p.begin(1)
    p.update(None, None, St("APPROACH", 0))
    clock.t += 10.0
    p.update(None, None, St("APPROACH", 1000))   # 100 steps/s while stepping
    assert p.left_s() == pytest.approx(2000 / 100 + 4000 / 80)


@pytest.mark.parametrize("seconds,text", [(None, "left ?"), (float("nan"), "left ?"), (-3, "~0 s left"),
                                          (59.4, "~59 s left"), (60, "~1 min 00 s left"),
                                          (3725, "~62 min 05 s left")])
def test_fmt_left(seconds, text):
    assert progress.fmt_left(seconds) == text


@pytest.mark.parametrize("label,action,state,fault,seen,name", [
    (None, None, None, None, False, "start"),
    ("contact", "wait CONTACT", "ARMED", None, False, "start"),
    ("contact", "wait CONTACT", "APPROACH", None, False, "approach"),
    ("contact", "wait CONTACT", "CONTACT", None, False, "contact made"),
    (None, None, "CONTACT", None, False, "contact made"),         # a slide sent with the task
    ("slide", "hold", "CONTACT", None, True, "slide"),
    ("fault", "wait_fault", "CONTACT", None, True, "until the fault"),
    ("fault", "wait_fault", "FAULT", "CRC", True, "fault CRC"),
    ("retract", "wait IDLE", "RETRACT", None, True, "retract"),
    ("retract", "wait IDLE", "IDLE", None, True, "idle"),
])
def test_phase_names(label, action, state, fault, seen, name):
    assert progress.phase_name(label, action, state, fault, seen) == name


def test_limiter():
    clock = Clock()
    lim = progress.Limiter(clock, 10.0)
    assert lim.due("a") and not lim.due("a")
    clock.t += 9.9
    assert not lim.due("a") and lim.due("b") and not lim.due("b")
    clock.t += 10.0
    assert lim.due("b")
    lim.reset()
    assert lim.due("b")


def test_watcher_reports_every_phase_the_script_enters():
    """Events carry the status of their moment, so a phase that lasts no
    wall time (contact made) still gets its line; the thread polls between."""
    lines: list[str] = []
    p = progress.Progress([("s", 15.0)], lines.append)
    status = {"st": None}
    w = progress.Watcher(p, lambda: status["st"], poll_s=0.01)
    p.begin(0)
    w.phase()
    phases = [{"wait": "CONTACT", "label": "contact"}, {"hold": 500, "label": "settle"},
              {"motion": [0, 0, 0, 0.02], "mask": 15, "label": "slide"}, {"hold": 10000}]
    status["st"] = St("APPROACH", 10)
    w.phase(phases[0])
    deadline = time.monotonic() + 5
    while not any("approach" in t for t in lines) and time.monotonic() < deadline:
        time.sleep(0.01)           # the thread sees APPROACH by polling
    status["st"] = St("CONTACT", 2803)
    w.phase()                      # the wait is over: CONTACT
    for ph in phases[1:]:
        w.phase(ph)
        w.phase()
    status["st"] = St("CONTACT", 3400)
    w.close()
    got = [parse(t)["phase"] for t in lines]
    assert got == ["start", "approach", "contact made", "settle", "slide"], lines
    assert parse(lines[2])["sim"] == "2.80"


def test_watcher_never_blocks_the_script_on_a_stuck_output():
    """A write that blocks stops only the watcher's thread: phase() returns at once."""
    gate = threading.Event()
    p = progress.Progress([("s", 1.0)], lambda _t: gate.wait(10))
    w = progress.Watcher(p, lambda: St("CONTACT", 1), poll_s=0.01)
    p.begin(0)
    t0 = time.monotonic()
    for k in range(1000):
        w.phase({"hold": 1, "label": f"p{k}"})
    assert time.monotonic() - t0 < 1.0
    gate.set()
    w.close()


def test_relay_logs_everything_and_passes_on_the_users_lines():
    lines = (b"vbus: booting\n", b"  [sim] step 0\n", b"progress: a 1/1 | start\n", b"task: a: Timeout: x\n",
             b"  [controller] up\n", b"progress: a 1/1 | done")
    log = io.StringIO()
    seen: list[str] = []
    runner.relay(io.BytesIO(b"".join(lines)), log, seen.append, threading.Lock())
    assert log.getvalue() == b"".join(lines).decode()
    assert seen == ["vbus: booting", "progress: a 1/1 | start", "task: a: Timeout: x", "progress: a 1/1 | done"]


def test_relay_keeps_draining_when_the_terminal_is_gone():
    def broken(_text: str) -> None:
        raise BrokenPipeError(32, "Broken pipe")
    log = io.StringIO()
    runner.relay(io.BytesIO(b"progress: a\nprogress: b\nother\n"), log, broken, threading.Lock())
    assert log.getvalue() == "progress: a\nprogress: b\nother\n"


def test_session_fixture_lines_reach_the_terminal_past_the_capture(tmp_path):
    """conftest.terminal() inside a session fixture: the lines are on pytest's
    stdout before the results, captured prints are not, the summary is last."""
    (tmp_path / "test_x.py").write_text(textwrap.dedent(f"""
        import importlib.util, sys
        import pytest
        sys.path.insert(0, {str(HERE.parents[1] / 'tools/demo')!r})
        spec = importlib.util.spec_from_file_location("integ_conftest", {str(HERE / 'conftest.py')!r})
        conf = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(conf)

        @pytest.fixture(scope="session")
        def slow(request):
            print("captured noise")
            with conf.terminal(request.config) as echo:
                echo("progress: fake 1/1 | approach")
                echo("progress: fake 1/1 | done")
            return 1

        def test_a(slow):
            assert slow == 1

        def test_b(slow):
            assert slow == 1
        """))
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path / "test_x.py")],
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    out = r.stdout.splitlines()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "progress: fake 1/1 | approach" in out and "progress: fake 1/1 | done" in out, r.stdout
    assert out.index("progress: fake 1/1 | done") < len(out) - 1
    assert "captured noise" not in r.stdout + r.stderr
    assert re.search(r"2 passed", out[-1]), out[-1]
