"""The V-groove seam task with authenticated sensor streams on vcan0: the
controller takes JOINT_STATE_SEC and FT_SENSOR_SEC only (sensor_auth = yes),
the simulator signs them with the run's sensor key once CTRL_STATUS has
announced the controller's epoch. The task runs as with the plain streams,
no plain sensor frame is on the bus, and every secured frame of the log
passes its receiver's check (tools/demo/metrics.py, read_bus)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from conftest import metrics_of

ROOT = Path(__file__).resolve().parents[2]


def _keys(path: Path) -> dict[str, str]:
    """key -> value text of a configuration file (comments dropped)."""
    out = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            k, v = (x.strip() for x in line.split("=", 1))
            out[k] = v
    return out


def test_config_differs_from_vgroove_only_by_sensor_auth():
    """The scenario's configuration names the fork tool and sensor_auth only,
    so every other key is at its default, as in config/vgroove.conf."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import gen_params
    defaults = gen_params.defaults()
    keys = _keys(ROOT / "config/vgroove.conf")
    assert keys.pop("tool") == "../sim/tools/fork2.tool"
    for k, v in keys.items():
        if k in defaults:
            assert float(v) == pytest.approx(defaults[k]), k
    ours = _keys(ROOT / "tests/integration/sensor_auth.conf")
    assert ours == {"tool": "../../sim/tools/fork2.tool", "sensor_auth": "yes"}


def test_sensor_auth_runs_the_seam_task(runs):
    m = metrics_of(runs, "sensor_auth")
    assert m["run_ok"], m["run_error"]
    assert m["faults"] == []
    frames = m["bus_frames"]
    assert frames.get("JOINT_STATE_SEC", 0) > 3000 and frames.get("FT_SENSOR_SEC", 0) > 3000, frames
    assert "JOINT_STATE" not in frames and "FT_SENSOR" not in frames, frames
    # every sensor frame authentic (the only frames failing a check: JOINT_CMD the controller sent
    # unsigned before the drives' first DRIVE_STATUS, which the drives rejected)
    assert set(m["forged_frames"]) <= {"JOINT_CMD"}, m["forged_frames"]
    assert m["contact_lost_cycles"] == [0, 0]
    assert abs(m["seam_distance_m"] - 0.04) <= 0.002, m["phases"]["slide"]
    for k, rms in enumerate(m["force_rms_error_by_phase_N"]["slide"]):
        assert rms <= 0.05 * m["force_setpoint_N"][k], m["force_rms_error_by_phase_N"]
