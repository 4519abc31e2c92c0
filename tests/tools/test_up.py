"""``seamctl up`` without a bus: resolving SCENE, --config and --task, the
command line it runs again inside vbus, every bad input (one line, its exit
status, no traceback, nothing started), and the child-process handling (a
program that dies early is named with its last stderr line; the others are
stopped, SIGKILL after the bound). The real run through tools/vbus is in
tests/integration/test_up.py."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from seamctl import cli, cliargs, procs
from seamctl import up as upmod

ROOT = Path(__file__).resolve().parents[2]
BUILT = procs.SIM.is_file() and procs.CTRL.is_file()
needs_build = pytest.mark.skipif(not BUILT, reason="seamctl-sim / seamctl-controller not built (make)")


def parse(*argv: str) -> argparse.Namespace:
    args, extra = cli.build_parser().parse_known_args(["up", *argv])
    if extra:
        args.args = extra
    return args


def run_up(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    try:
        code = cli.main(["up", *argv])
    except SystemExit as exc:   # argparse's own errors
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


@needs_build
def test_scene_name_gives_scene_config_example_and_logdir():
    plan = upmod.resolve(parse("vgroove", "--task"))
    assert plan.scene == str(ROOT / "sim/scenes/vgroove.scene")
    assert plan.config == str(ROOT / "config/vgroove.conf")
    assert plan.task == str(ROOT / "tools/examples/vgroove.task")
    assert plan.logdir == str(ROOT / "build/up/vgroove")
    assert (plan.timeout_us, plan.cmd_timeout_ms, plan.heartbeat) == (500000, 500, 10.0)   # the acceptance suite's


@needs_build
def test_without_task_holds_and_paths_are_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    plan = upmod.resolve(parse("sim/scenes/corner.scene", "--logdir", "build/x", "--duration", "2"))
    assert plan.task is None and plan.duration == 2.0
    assert plan.config == str(ROOT / "config/corner.conf")   # by the scene file's stem
    assert plan.logdir == str(ROOT / "build/x")
    monkeypatch.chdir(tmp_path)
    scene = tmp_path / "mine.scene"
    scene.write_text((ROOT / "sim/scenes/plane.scene").read_text())
    plan = upmod.resolve(parse("mine.scene", "--config", str(ROOT / "config/plane.conf"),
                               "--task", str(ROOT / "tools/examples/plane_local.py"), "--", "--radius", "0.01"))
    assert plan.scene == str(scene) and plan.extra == ["--radius", "0.01"]


@needs_build
def test_the_command_run_inside_vbus_gives_the_same_plan(tmp_path):
    plan = upmod.resolve(parse("plane", "--task", str(ROOT / "tools/examples/plane_local.py"), "--logdir",
                               str(tmp_path), "--heartbeat", "7.5", "--timeout-us", "123456", "--quiet",
                               "--on-interrupt", "stop", "--", "--x", "1"))
    argv = upmod._argv(plan)
    assert argv[:4] == [sys.executable, "-m", "seamctl.cli", "up"]
    assert upmod.resolve(parse(*argv[4:])) == plan


@pytest.mark.parametrize(("argv", "code", "words"), [
    (["nope"], 2, ["unknown scene 'nope'", "vgroove"]),
    (["plane", "--task", "missing.task"], 2, ["--task missing.task: no such file"]),
    (["plane", "--config", "missing.conf"], 2, ["--config missing.conf: no such file"]),
    (["plane", "--task", "--duration", "3"], 2, ["--duration: only without --task"]),
    (["plane", "--task", "tools/examples/plane.task", "--", "x"], 2, ["arguments after --"]),
    (["plane", "--heartbeat", "nan"], 2, ["--heartbeat", "'nan'"]),
    (["plane", "--duration", "-1"], 2, ["--duration", "'-1'"]),
    (["plane", "--timeout-us", "0"], 2, ["--timeout-us"]),
    (["plane", "--logdir", "README.md"], 2, ["README.md: exists and is not a directory"]),
    (["plane", "--logger", "xyz"], 2, ["--logger"]),
    (["plane", "--sim", "/nonexistent/sim"], 1, ["--sim /nonexistent/sim: no such program"]),
])
def test_bad_input_is_one_line_with_its_status(capsys, monkeypatch, argv, code, words):
    monkeypatch.chdir(ROOT)
    got, err = run_up(capsys, *argv)
    assert got == code, err
    assert len(err.strip().splitlines()) == 1, err
    for w in words:
        assert w in err


@needs_build
def test_scene_without_config_or_example(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.scene").write_text((ROOT / "sim/scenes/plane.scene").read_text())
    code, err = run_up(capsys, "mine.scene")
    assert code == 2 and "no config/mine.conf for scene 'mine': give --config FILE" in err
    code, err = run_up(capsys, "mine.scene", "--config", str(ROOT / "config/plane.conf"), "--task")
    assert code == 2 and "--task: no tools/examples/mine.task" in err


@needs_build
def test_bad_task_and_bad_scene_are_refused_before_any_bus(capsys, tmp_path, monkeypatch):
    """Checked on the host: nothing starts, no VM boots (the test would take seconds more)."""
    monkeypatch.setenv("PATH", "/nonexistent")   # no vbus, no candump reachable through PATH either
    task = tmp_path / "bad.task"
    task.write_text('[[step]]\ndo = "arm"\nwiat = "ARMED"\n')
    t0 = time.monotonic()
    code, err = run_up(capsys, "plane", "--task", str(task), "--logdir", str(tmp_path / "logs"))
    assert code == 2 and "step 1 (arm): wiat: unknown key" in err
    scene = tmp_path / "broken.scene"
    scene.write_text("[scene]\nname = broken\nstep_s = nonsense\n")
    code, err = run_up(capsys, str(scene), "--config", str(ROOT / "config/plane.conf"),
                       "--logdir", str(tmp_path / "logs"))
    assert code == 2 and f"scene {scene}:" in err and len(err.strip().splitlines()) == 1
    assert time.monotonic() - t0 < 10
    assert not (tmp_path / "logs").exists()


@needs_build
def test_no_vcan0_inside_vbus_or_another_channel_is_an_environment_error(capsys, tmp_path, monkeypatch):
    if procs.vcan_problem("vcan0") is None:
        pytest.skip("vcan0 is usable here: nothing to refuse")
    monkeypatch.setenv("SEAMCTL_VBUS_PATH", "vm")   # as inside vbus: never again into vbus
    code, err = run_up(capsys, "plane", "--logdir", str(tmp_path))
    assert code == 1 and err.startswith("seamctl up: vcan0: ") and len(err.strip().splitlines()) == 1
    monkeypatch.delenv("SEAMCTL_VBUS_PATH")
    code, err = run_up(capsys, "plane", "--can", "can7", "--logdir", str(tmp_path))
    assert code == 1 and err.startswith("seamctl up: can7: ")


# ---- the child processes --------------------------------------------------------------------------------


class SilentBus:
    def recv(self, timeout: float) -> Any:
        time.sleep(min(timeout, 0.05))
        return None


def session(tmp_path: Path, **kw: Any) -> upmod.Session:
    plan = upmod.Plan(name="t", scene="s", config="c", task=None, logdir=str(tmp_path), quiet=True, **kw)
    tmp_path.mkdir(parents=True, exist_ok=True)
    return upmod.Session(plan)


def test_a_child_that_dies_early_is_named_with_its_last_line(tmp_path):
    s = session(tmp_path, ready_timeout=20.0)
    s._start("logger", ["sleep", "60"])
    s._start("controller", ["sh", "-c", "echo starting >&2; echo 'cfg: bad key x' >&2; exit 2"])
    with pytest.raises(upmod._Stopped, match=r"^controller exited 2 before it was ready: cfg: bad key x$"):
        s._wait_frame(SilentBus(), 0x200, "controller", "CTRL_STATUS")
    s.down()
    assert s.record["exit"] == {"controller": 2, "logger": -signal.SIGTERM}
    assert (tmp_path / "controller.txt").read_text() == "starting\ncfg: bad key x\n"


def test_not_ready_in_time_is_a_timeout(tmp_path):
    s = session(tmp_path, ready_timeout=0.5)
    s._start("controller", ["sleep", "60"])
    with pytest.raises(upmod.UpError, match="controller: no CTRL_STATUS on vcan0 within 0.5 s") as e:
        s._wait_frame(SilentBus(), 0x200, "controller", "CTRL_STATUS")
    assert e.value.code == cliargs.EXIT_TIMEOUT
    s.down()
    assert s.record["exit"]["controller"] == -signal.SIGTERM


def test_stop_kills_after_the_bound(tmp_path):
    s = session(tmp_path, stop_timeout=0.5)
    s._start("sim", ["sh", "-c", "trap '' TERM; echo up >&2; while :; do sleep 0.1; done"])
    s.children["sim"].ready.wait(5)
    t0 = time.monotonic()
    s.down()
    assert s.record["exit"]["sim"] == -signal.SIGKILL
    assert 0.4 < time.monotonic() - t0 < 5


def test_hold_stops_when_a_child_dies(tmp_path):
    s = session(tmp_path, duration=30.0)
    s._start("sim", ["sh", "-c", "sleep 0.3; echo 'seamctl-sim: vcan0: receive failed' >&2; exit 1"])
    with pytest.raises(upmod._Stopped, match="sim exited 1 while holding the bus: seamctl-sim: vcan0: receive"):
        s.hold()
    s.down()


def test_hold_for_a_duration(tmp_path):
    s = session(tmp_path, duration=0.5)
    s._start("logger", ["sleep", "60"])
    t0 = time.monotonic()
    assert s.hold() == 0
    assert 0.5 <= time.monotonic() - t0 < 3
    s.down()


def test_the_demo_uses_the_same_helpers():
    sys.path.insert(0, str(ROOT / "tools/demo"))
    import runner
    import task
    assert task.Proc is procs.Proc and runner.vbus_path is procs.vbus_path and runner.SIM == procs.SIM


def test_help_lists_up(capsys):
    with pytest.raises(SystemExit):
        cli.main(["up", "--help"])
    out = capsys.readouterr().out
    assert "--task" in out and "exit status" in out and "--ready-timeout" in out
    r = subprocess.run([sys.executable, "-m", "seamctl.cli", "--help"], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT / "tools")))
    assert "seamctl up" in r.stdout
