"""The benchmark's peers compute what ours computes, and the replay is the recording.

Run by ``make test-bench`` (bench/module.mk), which builds the binaries and
the recorded inputs first and passes their paths in the environment:

* BENCH_PEERS: build/bench/bin/bench_peers (Eigen, KDL, Pinocchio and ours, bench/peers/)
* BENCH_INPUTS: build/bench/recordings/two_point.inputs (controller_step export)
* BENCH_STEP: build/bench/bin/controller_step; BENCH_RECORDINGS: build/bench/recordings

The agreement is checked stage by stage (flange pose, Jacobian, wrench,
contact forces, the two-point basis and its span, force-controlled twists,
projected and commanded twists, joint velocities) on every recorded cycle,
and for the kinematics also on random poses with twists far beyond the
limits, so that the Cartesian and joint speed limits act.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _path(var: str, default: str) -> Path:
    p = Path(os.environ.get(var, default))
    return p if p.is_absolute() else ROOT / p


PEERS = _path("BENCH_PEERS", "build/bench/bin/bench_peers")
INPUTS = _path("BENCH_INPUTS", "build/bench/recordings/two_point.inputs")
STEP = _path("BENCH_STEP", "build/bench/bin/controller_step")
RECORDINGS = _path("BENCH_RECORDINGS", "build/bench/recordings")

needs_peers = pytest.mark.skipif(not (PEERS.exists() and INPUTS.exists()),
                                 reason="run `make test-bench` (builds bench_peers and the inputs)")


@pytest.fixture(scope="module")
def check(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("peers") / "check.json"
    proc = subprocess.run([str(PEERS), "check", str(INPUTS), str(out)], cwd=ROOT, capture_output=True, text=True)
    assert out.exists(), proc.stderr
    result = json.loads(out.read_text())
    result["_exit"] = proc.returncode
    result["_stdout"] = proc.stdout
    return result


def read_inputs(path: Path) -> tuple[dict[str, list[float]], list[list[float]]]:
    cfg: dict[str, list[float]] = {}
    cycles: list[list[float]] = []
    for line in path.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        if key == "c":
            cycles.append([float(v) for v in vals])
        else:
            cfg[key] = [float(v) for v in vals]
    return cfg, cycles


@needs_peers
def test_every_quantity_agrees(check: dict) -> None:
    failing = {k: v for k, v in check["quantities"].items() if not v["pass"]}
    assert not failing, f"peers disagree with ours:\n{check['_stdout']}"
    assert check["pass"] is True and check["_exit"] == 0
    assert check["bad_status"] == 0


@needs_peers
def test_tolerance_is_tight(check: dict) -> None:
    # the tolerance is a relative 1e-9, not a loose one; and it covers every stage
    assert check["tolerance"] <= 1e-9
    expected = {"eigen.flange_rot", "eigen.jacobian", "eigen.wrench_env", "eigen.forces", "eigen.basis",
                "eigen.normal_twist", "eigen.twist_motion", "eigen.twist_cmd", "eigen.qd_cmd",
                "kdl.tool_rot", "kdl.tool_point", "kdl.jacobian", "kdl.qd",
                "random.kdl_jacobian", "random.kdl_qd", "random.eigen_qd",
                "pin.tool_rot", "pin.tool_point", "pin.jacobian", "pin.qd", "pin.ours_fk_jacobian",
                "random.pin_tool_rot", "random.pin_tool_point", "random.pin_jacobian", "random.pin_qd"}
    assert expected <= set(check["quantities"])


@needs_peers
def test_pinocchio_model_is_the_arm(check: dict) -> None:
    # Pinocchio's model is built independently from the DH table (joint
    # placements, a tool frame), also for an arm with non-zero joint offsets
    # (sc_arm_ur5e()'s are zero); an error in one placement or in the
    # [v; w] -> [w; v] swap shows at every random pose, not at rounding
    for k in ("random.pin_tool_rot", "random.pin_tool_point", "random.pin_jacobian",
              "offsets.pin_tool_rot", "offsets.pin_tool_point", "offsets.pin_jacobian",
              "offsets.kdl_tool_point", "offsets.kdl_jacobian"):
        assert check["quantities"][k]["max_rel"] <= 1e-12, k
    # ours' FK + Jacobian alone is exactly the kinematics' own first half
    assert check["quantities"]["random.pin_ours_fk_jacobian"]["max_abs"] == 0.0


@needs_peers
def test_two_point_spans_agree(check: dict) -> None:
    # sine of the largest principal angle between ours' and Eigen's J2, in the metric
    assert check["span_sine_max"] <= 1e-9


@needs_peers
def test_limits_were_exercised(check: dict) -> None:
    # recorded cycles run below the limits; the random twists far above them
    assert check["inputs"] == 2000
    assert check["random_poses_limited"] == check["random_poses"] > 0


@needs_peers
def test_ours_reproduces_the_controller(check: dict) -> None:
    # the pipeline's first stages are exactly the controller's own numbers
    for k in ("ctrl.twist_meas", "ctrl.wrench_env", "ctrl.tool_point", "ctrl.contact"):
        assert check["quantities"][k]["max_abs"] <= 1e-12, k


@pytest.mark.skipif(not INPUTS.exists(), reason="run `make test-bench`")
def test_inputs_are_a_two_point_contact() -> None:
    cfg, cycles = read_inputs(INPUTS)
    assert len(cycles) == int(cfg["cycles"][0]) == 2000
    for c in cycles:
        assert len(c) == 53
        n0, n1 = c[24:27], c[27:30]
        # tracked normals are unit vectors, two distinct planes (a seam exists)
        assert math.isclose(math.hypot(*n0), 1.0, rel_tol=1e-9)
        assert math.isclose(math.hypot(*n1), 1.0, rel_tol=1e-9)
        cross = [n0[1] * n1[2] - n0[2] * n1[1], n0[2] * n1[0] - n0[0] * n1[2], n0[0] * n1[1] - n0[1] * n1[0]]
        assert math.hypot(*cross) > 0.5
        assert c[30] == c[31] == 8.0  # the recorded task presses 8 N per flank
    # the arm is sc_arm_ur5e()'s
    assert cfg["arm_a"][1] == -0.425 and cfg["arm_d"][0] == 0.1625
    assert cfg["rates"] == [0.0, 0.0, 0.0, 0.01]  # Slide at 10 mm/s


@pytest.mark.skipif(not (STEP.exists() and RECORDINGS.exists()), reason="run `make test-bench`")
def test_replay_is_the_recording(tmp_path: Path) -> None:
    recs = [str(RECORDINGS / f"{t}.rec") for t in ("one_point", "two_point", "three_point")]
    proc = subprocess.run([str(STEP), "time", "--steps", "4000", "--out", str(tmp_path / "t"), *recs],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for t in ("one_point", "two_point", "three_point"):
        meta = dict(line.split(" ", 1) for line in (tmp_path / f"t_{t}.meta").read_text().splitlines())
        assert meta["mismatches"] == "0"
        assert int(meta["verified_steps"]) >= 4000
        raw = (tmp_path / f"t_{t}.u32").read_bytes()
        assert len(raw) == 4 * int(meta["steps"])
