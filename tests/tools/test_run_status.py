"""`seamctl run` (task files and Python scripts), `seamctl status`, and the
--help text of every subcommand. Runs use the fake controller over the
virtual bus (`--interface virtual`)."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from seamctl import cli
from seamctl import run as runmod

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "tools" / "examples"
SCENES = ("vgroove", "pipe_plate", "pulley", "corner", "plane")

TASK = """
[task]
name = "short"
timeout = 3

[[step]]
do = "reset"

[[step]]
do = "configure"
model = 2
vertices = 0b11
normals = [[0, -0.7071, 0.7071], [0, 0.7071, 0.7071]]
forces = [8, 8]
approach_dir = [0, 0, -1]

[[step]]
do = "arm"
wait = "ARMED"

[[step]]
do = "start"
wait = "CONTACT"

[[step]]
do = "check"
state = "CONTACT"
model = 2
forces = [[7.5, 8.5], [7.5, 8.5]]

[[step]]
do = "motion"
rates = [0, 0, 0, 0.01]
duration = 0.3

[[step]]
do = "say"
text = "sliding done"

[[step]]
do = "stop"
wait = "IDLE"
"""


def write(tmp_path: Path, text: str, name: str = "t.task") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_every_scene_has_an_example_task_that_checks(capsys):
    for scene in SCENES:
        assert (ROOT / "sim" / "scenes" / f"{scene}.scene").exists()
        task = runmod.load(EXAMPLES / f"{scene}.task")
        kinds = [s.do for s in task.steps]
        assert kinds[:4] == ["reset", "configure", "arm", "start"] and kinds[-1] == "stop", scene
        assert cli.main(["run", str(EXAMPLES / f"{scene}.task"), "--dry-run"]) == 0, scene
    out = capsys.readouterr().out
    assert out.count("(dry run)") == len(SCENES)


def test_example_scripts_compile():
    scripts = sorted(EXAMPLES.glob("*.py"))
    assert len(scripts) >= 2
    for p in scripts:
        compile(p.read_text(), str(p), "exec")
        assert cli.main(["run", str(p), "--dry-run"]) == 0


def test_task_runs_against_the_controller(fake, channel, tmp_path, capsys):
    f = fake()
    path = write(tmp_path, TASK)
    assert cli.main(["run", str(path), "--interface", "virtual", "--can", channel, "--progress", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "[4/8] start: wait = CONTACT" in out and "CONTACT after" in out
    assert "check ok: CONTACT model 2 forces 8.00, 8.00 N" in out
    assert "motion set to zero" in out and "sliding done" in out and "done in" in out
    motions = f.names("TASK_MOTION")
    assert [m["v4"] for m in motions] == [pytest.approx(0.01), 0] and motions[1]["mask"] == 0b1111
    assert f.e2e_errors == []


PROGRAM_TASK = """
[task]
name = "groove into wall"
timeout = 3

[[step]]
do = "configure"
model = 3
vertices = 0b111
normals = [[1, 0, 0], [0, 0, 1], [0, 1, 0]]
approach_dir = [0, -1, -1]

[[step]]
do = "program"
[[step.segments]]
hold = [1, 2]
forces = [5, 5, 5]
rates = [0, 0, 0, 0.01]
until = [{cycles = 100}, {distance = 0.03, then = "fault"}]
[[step.segments]]
hold = [0, 1, 2]
rates = [0, 0, 0.05]
until = [{cycles = 600}]

[[step]]
do = "arm"
wait = "ARMED"

[[step]]
do = "start"
wait = "IDLE"
"""


def test_task_program_shows_each_transition(fake, channel, tmp_path, capsys):
    f = fake(segment_s=0.1)
    path = write(tmp_path, PROGRAM_TASK)
    assert cli.main(["run", str(path), "--interface", "virtual", "--can", channel]) == 0
    out = capsys.readouterr().out
    assert "[2/4] program" in out
    assert "program: segment - -> 0 (contact)" in out
    assert "program: segment 0 -> 1 (condition 1 CYCLES -> NEXT)" in out
    assert "program: segment 1 done (condition 1 CYCLES -> NEXT), now RETRACT" in out
    assert [int(s["index"]) for s in f.names("TASK_SEGMENT")] == [0, 1]
    assert f.e2e_errors == []


def test_program_example_checks_and_encodes(capsys):
    task = runmod.load(EXAMPLES / "corner_wall.task")
    (prog,) = [s for s in task.steps if s.do == "program"]
    assert len(prog.args["segments"]) == 4
    assert cli.main(["run", str(EXAMPLES / "corner_wall.task"), "--dry-run"]) == 0
    assert "[3/6] program: segments = 4 segments" in capsys.readouterr().out


def test_task_program_errors_name_the_segment(tmp_path, capsys):
    bad = PROGRAM_TASK.replace("until = [{cycles = 600}]", "until = [{cycles = 600, then = \"later\"}]")
    assert cli.main(["run", str(write(tmp_path, bad)), "--dry-run"]) == 2
    assert "step 2 (program): segments[1].until[0].then: expected one of next, retract, fault" in \
        capsys.readouterr().err
    bad = PROGRAM_TASK.replace("rates = [0, 0, 0.05]", "ratez = [0, 0, 0.05]")
    assert cli.main(["run", str(write(tmp_path, bad)), "--dry-run"]) == 2
    assert "step 2 (program): segments[1].ratez: unknown key" in capsys.readouterr().err
    # a JUMP beyond the program is refused when the file is read, before any step is sent
    bad = PROGRAM_TASK.replace("until = [{cycles = 600}]", "until = [{cycles = 600, then = 5}]")
    assert cli.main(["run", str(write(tmp_path, bad)), "--dry-run"]) == 2
    assert "step 2 (program): segments[1].until[0].then: segment 5 is not in the program (0..1)" in \
        capsys.readouterr().err


def test_task_fault_exits_3_naming_the_step(fake, channel, tmp_path, capsys):
    fake(scenario="travel_limit")
    path = write(tmp_path, TASK)
    assert cli.main(["run", str(path), "--interface", "virtual", "--can", channel]) == runmod.EXIT_FAULT
    err = capsys.readouterr().err
    assert f"{path}: step 4 (start): controller fault TRAVEL_LIMIT" in err


def test_task_timeout_exits_4(fake, channel, tmp_path, capsys):
    fake(scenario="never_arm")
    path = write(tmp_path, TASK.replace("timeout = 3", "timeout = 0.3"))
    assert cli.main(["run", str(path), "--interface", "virtual", "--can", channel]) == runmod.EXIT_TIMEOUT
    assert "step 3 (arm): timed out after 0.3 s waiting for state ARMED" in capsys.readouterr().err


def test_task_check_failure_exits_5(fake, channel, tmp_path, capsys):
    fake()
    path = write(tmp_path, TASK.replace("[[7.5, 8.5], [7.5, 8.5]]", "[[7.5, 8.5], [9, 10]]"))
    assert cli.main(["run", str(path), "--interface", "virtual", "--can", channel]) == runmod.EXIT_CHECK
    assert "step 5 (check): force of slot 1 8.00 N outside [9, 10] N" in capsys.readouterr().err


@pytest.mark.parametrize("edit, message", [
    (("do = \"arm\"", "do = \"arming\""), "step 3: do: unknown action 'arming'"),
    (("duration = 0.3", "duraton = 0.3"), "step 6 (motion): duraton: unknown key (expected mode, rates"),
    (("forces = [8, 8]", "forces = [8, \"x\"]"), "step 2 (configure): forces[1]: expected a number, got string"),
    (("rates = [0, 0, 0, 0.01]", "values = [0, 0, 0, 0.01]"), "step 6 (motion): rates: missing"),
    (("model = 2\nvertices", "vertices"), "step 2 (configure): model: missing"),
    (("forces = [8, 8]", "forces = [8, 800]"), "step 2 (configure): configure(forces[1]): 800 is outside [0, 327.67] N"),
    (("approach_dir = [0, 0, -1]", "approach_dir = [0, 0, 0]"), "step 2 (configure): configure(approach_dir): is zero"),
    (("timeout = 3", "timeout = -3"), "task.timeout: expected a positive number"),
    (("[[step]]\ndo = \"reset\"", "[[step]]\ndo = \"reset\"\nwait = 5"), "step 1 (reset): wait: expected a state name"),
])
def test_task_errors_name_file_step_and_key(tmp_path, capsys, edit, message):
    path = write(tmp_path, TASK.replace(*edit, 1))
    assert cli.main(["run", str(path), "--dry-run"]) == runmod.EXIT_TASK_ERROR
    err = capsys.readouterr().err
    assert f"{path}: {message}" in err, err


def test_task_syntax_and_json(tmp_path, capsys):
    bad = write(tmp_path, "[task\nname = 1\n")
    assert cli.main(["run", str(bad), "--dry-run"]) == 2
    assert "invalid TOML" in capsys.readouterr().err and "line 1" in str(runmod_load_error(bad))
    js = write(tmp_path, json.dumps({"step": [{"do": "reset"}, {"do": "hold", "duration": 0}]}), "t.json")
    assert cli.main(["run", str(js), "--dry-run"]) == 0
    nosteps = write(tmp_path, "[task]\nname = 'x'\n", "n.task")
    assert cli.main(["run", str(nosteps), "--dry-run"]) == 2
    assert "step: no steps" in capsys.readouterr().err


def runmod_load_error(path: Path) -> Exception:
    try:
        runmod.load(path)
    except runmod.TaskError as exc:
        return exc
    raise AssertionError("no error")


def test_python_script_gets_ctl_and_args(fake, channel, tmp_path, capsys):
    fake()
    script = write(tmp_path, """
import sys
assert seamctl.connect and ctl is not None
ctl.configure(model=1, normals=[[0, 0, 1]], forces=[float(args[1])], approach_dir=[0, 0, -1])
ctl.arm(); ctl.wait_for(state="ARMED", timeout=2)
ctl.start(); st = ctl.wait_for(state="CONTACT", timeout=2)
print("forces", st.forces[0], sys.argv[1:])
ctl.stop(); ctl.wait_for(state="IDLE", timeout=2)
""", "s.py")
    assert cli.main(["run", str(script), "--interface", "virtual", "--can", channel, "--", "--force", "6.5"]) == 0
    assert "forces 6.5 ['--force', '6.5']" in capsys.readouterr().out


def test_python_script_fault_exits_3(fake, channel, tmp_path, capsys):
    fake(scenario="travel_limit")
    script = write(tmp_path, """
ctl.configure(model=1, normals=[[0, 0, 1]], approach_dir=[0, 0, -1])
ctl.arm(); ctl.start()
ctl.wait_for(state="CONTACT", timeout=3)
""", "f.py")
    assert cli.main(["run", str(script), "--interface", "virtual", "--can", channel]) == 3
    assert "controller fault TRAVEL_LIMIT" in capsys.readouterr().err


def test_status_once_prints_json(fake, channel, capsys):
    fake(rx_dropped=4321)
    assert cli.main(["status", "--interface", "virtual", "--can", channel, "--once"]) == 0
    snap = json.loads(capsys.readouterr().out)
    assert snap["status"]["state"] == "IDLE" and snap["status"]["fault"] == "NONE"
    assert set(snap["status"]) >= {"model", "contacts", "forces", "residual", "cycle", "rx_errors", "stale", "late",
                                   "exec_us", "travel", "made", "age", "rx_dropped"}
    assert snap["status"]["rx_dropped"] == 4321
    assert snap["model"]["setpoints"] == [5.0, 5.0, 5.0] and snap["channel"] == channel


def test_status_once_times_out(fake, channel, capsys):
    fake(scenario="silent")
    assert cli.main(["status", "--interface", "virtual", "--can", channel, "--once", "--timeout", "0.2"]) == 4
    assert f"no CTRL_STATUS on {channel} within 0.2 s" in capsys.readouterr().err


def test_status_render_lines(fake, ctl):
    from seamctl import status as statusmod
    fake(rx_dropped=17)
    ctl.status(timeout=2)
    ctl.model_report(timeout=2)
    lines = statusmod.render(ctl, 100.0)
    text = "\n".join(lines)
    assert "state    IDLE" in text and "fault NONE" in text and "f1    0.00 N (set   5.00)" in text
    assert "sigma  90.00 deg" in text and "counters cycle" in text and "exec 2.5 us" in text
    assert "rx_dropped 17" in text
    assert "degenerate" not in text


def test_status_render_degenerate_model(fake, ctl):
    """CTRL_MODEL.model_status names why the named model is degenerate (8: parallel planes)."""
    from seamctl import status as statusmod
    fake(model_status=8)
    ctl.model_report(timeout=2)
    assert ctl.model_report().model_status == 8
    text = "\n".join(statusmod.render(ctl, 100.0))
    assert "model    degenerate (SC_ERR_PARALLEL_PLANES): the general model" in text


def test_status_live_redraws_in_place(fake, channel, capsys, monkeypatch):
    from seamctl import status as statusmod
    fake()
    import seamctl

    class Tty:
        def __init__(self) -> None:
            self.parts: list[str] = []

        def write(self, s: str) -> None:
            self.parts.append(s)

        def flush(self) -> None:
            pass

        def isatty(self) -> bool:
            return True

    out = Tty()
    with seamctl.connect(channel, "virtual", heartbeat_timeout=None) as ctl:
        th = threading.Thread(target=lambda: _run_live(statusmod, ctl, out), daemon=True)
        th.start()
        time.sleep(0.5)
    text = "".join(out.parts)
    assert "\x1b[" in text and "F" in text and "state    IDLE" in text


def _run_live(statusmod, ctl, out) -> None:
    try:
        statusmod._live(ctl, out, 0.05)
    except Exception:
        pass


SUBCOMMANDS = ("model", "log", "decode", "plot", "run", "status")


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_every_subcommand(sub, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main([sub, "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert f"usage: seamctl {sub}" in out and "examples:" in out and "exit status" in out
    assert f"seamctl {sub}" in out.split("examples:")[1]


def test_top_level_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = capsys.readouterr().out
    for sub in SUBCOMMANDS:
        assert sub in out


def test_unknown_options_are_refused(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["decode", "x.log", "--bogus"])
    assert e.value.code == 2 and "unrecognized arguments: --bogus" in capsys.readouterr().err
