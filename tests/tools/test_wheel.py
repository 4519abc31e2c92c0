"""The wheel works outside the repository: `pip wheel --no-deps ./tools`
builds it with the DBC and libseamctl.so inside, it installs into a fresh
virtual environment (its two dependencies from the package index, or pip's
cache), and there, run from a directory outside the checkout with no
SEAMCTL_* variables, `seamctl model` and `seamctl decode` work while `seamctl
plot` and `seamctl export` name the extra they need (no numpy, matplotlib or
mcap in that environment)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import can
import pytest

from frames import known_frames

ROOT = Path(__file__).resolve().parents[2]
LIB = ROOT / "build" / "lib" / "libseamctl.so"


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)


@pytest.mark.skipif(not LIB.is_file(), reason="needs build/lib/libseamctl.so (run make)")
def test_wheel_installs_and_runs_outside_the_repository(db, tmp_path):
    wheels = tmp_path / "wheels"
    r = run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
             str(ROOT / "tools"), "-w", str(wheels)])
    assert r.returncode == 0, r.stderr
    (whl,) = wheels.glob("seamctl-*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    assert {"seamctl/data/seamctl.dbc", "seamctl/lib/libseamctl.so", "seamctl/py.typed"} <= names
    assert "-py3-none-any" not in whl.name                     # a native library: a platform wheel
    assert zipfile.ZipFile(whl).read("seamctl/data/seamctl.dbc") == (ROOT / "src/protocol/seamctl.dbc").read_bytes()

    venv = tmp_path / "venv"
    r = run([sys.executable, "-m", "venv", str(venv)])
    assert r.returncode == 0, r.stderr
    py = venv / "bin" / "python"
    r = run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(whl)])
    assert r.returncode == 0, r.stderr
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SEAMCTL_", "PYTHON"))}
    work = tmp_path / "elsewhere"
    work.mkdir()
    exe = str(venv / "bin" / "seamctl")

    where = run([str(py), "-c", "import seamctl, seamctl._core as c, seamctl.bus as b; "
                 "print(seamctl.__file__); print(c.library_path()); print(b.dbc_path())"], cwd=work, env=env)
    assert where.returncode == 0, where.stderr
    for line in where.stdout.split():
        assert line.startswith(str(venv)), where.stdout          # the installed copy, not the checkout's

    model = run([exe, "model", "--compact"], cwd=work, env=env,
                input='{"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 1]}]}')
    assert model.returncode == 0, model.stderr
    assert json.loads(model.stdout)["model"] == "one_point"

    log = work / "known.log"
    frames = known_frames(db, n=2)
    with can.CanutilsLogWriter(str(log), channel="vcan0") as w:
        for i, (_n, _v, m) in enumerate(frames):
            m.timestamp = 1_700_000_000.0 + i * 0.001
            w.on_message_received(m)
    dec = run([exe, "decode", str(log), "--messages", "CTRL_STATUS"], cwd=work, env=env)
    assert dec.returncode == 0, dec.stderr
    rows = dec.stdout.strip().splitlines()
    assert len(rows) == 1 + sum(1 for n, _, _ in frames if n == "CTRL_STATUS")

    for cmd, extra in ((["plot", str(log), "-o", str(work / "plots")], "plot"),
                       (["export", str(log), "-o", str(work / "x.mcap")], "export")):
        r = run([exe, *cmd], cwd=work, env=env)
        assert r.returncode == 1, (cmd, r.stdout, r.stderr)
        assert f"pip install 'seamctl[{extra}]'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert not (work / "plots").exists() and not (work / "x.mcap").exists()
