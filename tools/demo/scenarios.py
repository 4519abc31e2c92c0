"""Scenarios of the closed-loop demo and the integration tests.

A scenario is everything one closed-loop run needs, as plain JSON-ready data
(:class:`Scenario`): the simulator's scene and fault options, the
controller's configuration, the task (TASK_CONFIG, TASK_NORMAL, TASK_FORCE)
and a list of *phases* the task script (``tools/demo/task.py``) works
through, timed in controller cycles (= simulator steps in lockstep, 1 ms of
simulated time each), never in wall-clock time, so a run means the same on a
fast host and in the ~10x slower microVM.

Phases (each a dict with one action key):

- ``{"wait": "CONTACT"}``: until CTRL_STATUS reports that state;
- ``{"hold": N}``: until N more controller cycles have passed;
- ``{"motion": [v1..v6], "mask": M, "mode": "BASIS_RATES", "slot": 0}``:
  send TASK_MOTION (``label`` names the phase in the logs and the metrics);
- ``{"command": "STOP"}``: send a TASK_CMD;
- ``{"kill_sim": "SIGKILL"}``: send the simulator a signal;
- ``{"rogue": "commands"}``: run one attack of ``tools/demo/rogue.py``, a
  process without the keys (commands, task, joint_cmd, replay, flood);
- ``{"wait_fault": true}``: until CTRL_STATUS reports FAULT.

The task frames and ARM, START (and an optional first TASK_MOTION) go out
before the simulator starts, so everything up to the first phase that waits
on the controller happens at the same simulator step in every run (lockstep
is deterministic); fault steps (``--spike-steps``) can therefore be placed
inside the contact phase.

The task normals come from the scene file: planes and V-groove flanks are
computed from the surface keys (:func:`groove_normals`), the curved surfaces
of the shipped pipe and pulley scenes from their documented contact points.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]

#: The demo: two-point seam following in the 90-degree V-groove.
DEMO_FORCE_N = 10.0
DEMO_SPEED_MPS = 0.02
DEMO_DISTANCE_M = 0.2


@dataclass
class Scenario:
    """One closed-loop run (see the module doc)."""
    name: str
    scene: str                                   #: scene file (relative to the repository or absolute)
    config: str                                  #: controller configuration file
    task: dict[str, Any]                         #: configure() arguments: model, vertices, normals, forces, ...
    phases: list[dict[str, Any]]
    presend_motion: dict[str, Any] | None = None  #: a TASK_MOTION sent with the task, before START
    #: a task program sent with the task, before ARM (Controller.load_program; the task-file form)
    program: list[dict[str, Any]] | None = None
    #: start the simulator before the task is sent and wait for its data (the
    #: default sends the task before the simulator's step 0)
    sim_first: bool = False
    sim_args: list[str] = field(default_factory=list)
    ctrl_args: list[str] = field(default_factory=list)
    #: controller configuration keys set over `config`'s (the run uses a derived copy, derived_config())
    config_overrides: dict[str, str] = field(default_factory=dict)
    expect_fault: str | None = None              #: the fault reason(s) the run must end in, "A|B"
    after_fault_cycles: int = 100                #: cycles to keep running after a fault (stop checks)
    wall_timeout_s: float = 300.0                #: give up on a phase after this long (wall clock)
    sim_seconds: float = 0.0                     #: estimated simulated time (for grouping runs)
    tags: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Scenario:
        return cls(**d)


# ---- scene files ------------------------------------------------------------------------------


def read_kv(path: str | Path) -> dict[str, str]:
    """A kvconf file (scene, tool, controller configuration) as
    ``{"section.key": "value"}`` (keys before any section: ``"key"``);
    comments (``#`` to the end of the line) and blank lines skipped."""
    out: dict[str, str] = {}
    section = ""
    for raw in Path(path).read_text().splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"\[([^\]]+)\]", line)
        if m:
            section = m.group(1).strip()
            continue
        if "=" not in line:
            continue
        key, value = (s.strip() for s in line.split("=", 1))
        out[f"{section}.{key}" if section else key] = value
    return out


def _vec(text: str) -> list[float]:
    return [float(x) for x in text.replace(",", " ").split()]


def _unit(v: list[float]) -> list[float]:
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def _cross(a: list[float], b: list[float]) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def groove_normals(kv: dict[str, str], name: str) -> dict[str, list[float]]:
    """Outward normals of the flanks of V-groove surface `name`: the left
    flank lies on the side of ``l = opening x seam_axis``; with half angle
    h, ``n_left = sin(h) opening - cos(h) l`` and ``n_right = sin(h) opening
    + cos(h) l`` (90 degrees, opening +z, seam +x: (0, -0.7071, 0.7071) and
    (0, 0.7071, 0.7071), as config/vgroove.conf says)."""
    p = f"surface.{name}."
    axis = _unit(_vec(kv[p + "seam_axis"]))
    opening = _unit(_vec(kv[p + "opening"]))
    half = math.radians(float(kv[p + "angle_deg"])) / 2
    left = _unit(_cross(opening, axis))
    s, c = math.sin(half), math.cos(half)
    return {f"{name}.left": [s * o - c * l for o, l in zip(opening, left)],
            f"{name}.right": [s * o + c * l for o, l in zip(opening, left)]}


#: Contact normals of curved surfaces where the scene's approach touches them
#: (from the scene comments and config/*.conf): pipe 20 degrees below its
#: equator, the pulley's flanks at the top of the groove.
CURVED_NORMALS = {
    ("pipe_plate", "pipe"): [0.0, math.cos(math.radians(20)), -math.sin(math.radians(20))],
    ("pulley", "groove.plus"): [-math.sqrt(0.5), 0.0, math.sqrt(0.5)],
    ("pulley", "groove.minus"): [math.sqrt(0.5), 0.0, math.sqrt(0.5)],
}


def expected_contacts(scene: str | Path) -> tuple[list[int], list[str], list[float]]:
    """(vertices, surfaces, approach) of the scene's ``[expect]`` section, in vertex order."""
    kv = read_kv(_path(scene))
    pairs = sorted((int(k[len("expect.v"):]), v) for k, v in kv.items()
                   if re.fullmatch(r"expect\.v\d+", k))
    approach = _unit(_vec(kv["expect.approach"]))
    return [v for v, _ in pairs], [s for _, s in pairs], approach


def scene_normals(scene: str | Path) -> list[list[float]]:
    """The outward normal at each expected contact (slot order), base frame."""
    kv = read_kv(_path(scene))
    name = kv["scene.name"]
    _, surfaces, _ = expected_contacts(scene)
    out = []
    for surf in surfaces:
        base = surf.split(".")[0]
        kind = kv.get(f"surface.{base}.type")
        if (name, surf) in CURVED_NORMALS:
            out.append(CURVED_NORMALS[(name, surf)])
        elif kind == "plane":
            out.append(_unit(_vec(kv[f"surface.{base}.normal"])))
        elif kind == "vgroove":
            out.append(groove_normals(kv, base)[surf])
        else:
            raise ValueError(f"{scene}: no task normal for {surf} ({kind}): add it to CURVED_NORMALS")
    return out


def _path(p: str | Path) -> Path:
    q = Path(p)
    return q if q.is_absolute() else ROOT / q


def tilted(n: list[float], axis: list[float], angle_rad: float) -> list[float]:
    """`n` turned by `angle_rad` about the unit `axis` (Rodrigues)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    kxn, kn = _cross(axis, n), sum(a * b for a, b in zip(axis, n))
    return [n[i] * c + kxn[i] * s + axis[i] * kn * (1 - c) for i in range(3)]


def task_for(scene: str | Path, forces: list[float], approach_speed: float = 0.01,
             travel_max: float = 0.05, force_max: float = 40.0, speed_max: float = 0.05,
             base_i: int = 0, normal_tilt_rad: float = 0.0,
             tilt_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> dict[str, Any]:
    """configure() arguments for the scene's expected contacts (each task
    normal the true one turned by `normal_tilt_rad` about `tilt_axis`)."""
    vertices, _, approach = expected_contacts(scene)
    normals = [tilted(n, _unit(list(tilt_axis)), normal_tilt_rad) for n in scene_normals(scene)]
    return dict(model=len(vertices), vertices=vertices, base_i=base_i, normals=normals,
                forces=forces, approach_dir=approach, approach_speed=approach_speed,
                travel_max=travel_max, force_max=force_max, speed_max=speed_max,
                motion_mode="BASIS_RATES")


# ---- the scenarios ----------------------------------------------------------------------------


def seam_task(name: str, scene: str, config: str, *, force_n: float = DEMO_FORCE_N,
              speed_mps: float = DEMO_SPEED_MPS, distance_m: float = DEMO_DISTANCE_M,
              settle_cycles: int = 500) -> Scenario:
    """The demo task: approach until both contacts are made, settle, slide
    `distance_m` along the seam at `speed_mps` (Slide; Roll = Pitch = Yaw =
    0, all four specified) pressing `force_n` on each contact, stop, retract."""
    slide_cycles = int(round(distance_m / speed_mps * 1000))
    return Scenario(
        name=name, scene=scene, config=config,
        task=task_for(scene, [force_n, force_n]),
        phases=[
            {"wait": "CONTACT", "label": "contact"},
            {"hold": settle_cycles, "label": "settle"},
            {"motion": [0, 0, 0, speed_mps], "mask": 0b1111, "label": "slide"},
            {"hold": slide_cycles},
            {"motion": [0, 0, 0, 0], "mask": 0b1111, "label": "hold"},
            {"hold": 50},
            {"command": "STOP", "label": "retract"},
            {"wait": "IDLE", "label": "idle"},
        ],
        sim_seconds=2.5 + settle_cycles / 1000 + slide_cycles / 1000 + 2.5,
        tags={"slide_speed_mps": speed_mps, "slide_distance_m": distance_m, "force_n": force_n})


def demo() -> Scenario:
    """`make demo`: the V-groove seam, 0.2 m at 20 mm/s, 10 N per contact."""
    return seam_task("vgroove_demo", "sim/scenes/vgroove.scene", "config/vgroove.conf")


def _basis_runs(name: str, scene: str, config: str, forces: list[float],
                motions: list[tuple[str, list[float], int]], settle: int = 400,
                each: int = 1000) -> Scenario:
    """Approach, settle, then each (label, rates, cycles) in turn, then stop."""
    phases: list[dict[str, Any]] = [{"wait": "CONTACT", "label": "contact"}, {"hold": settle, "label": "settle"}]
    total = 0
    for label, rates, cycles in motions:
        phases.append({"motion": rates, "mask": (1 << len(rates)) - 1, "label": label})
        phases.append({"hold": cycles or each})
        total += cycles or each
    n = len(motions[0][1]) if motions else 4
    phases += [{"motion": [0.0] * n, "mask": (1 << n) - 1, "label": "hold"}, {"hold": 50},
               {"command": "STOP", "label": "retract"}, {"wait": "IDLE", "label": "idle"}]
    return Scenario(name=name, scene=scene, config=config, task=task_for(scene, forces), phases=phases,
                    sim_seconds=2.5 + settle / 1000 + total / 1000 + 2.5)


def pipe_plate() -> Scenario:
    """v0 rolls round the pipe (its normal turns by ~15 degrees and back), then slides along the seam."""
    return _basis_runs("pipe_plate", "sim/scenes/pipe_plate.scene", "config/pipe_plate.conf", [5.0, 5.0],
                       [("roll_up", [0.25, 0, 0, 0], 1000), ("roll_down", [-0.25, 0, 0, 0], 1000),
                        ("slide", [0, 0, 0, 0.02], 1000)])


def pulley() -> Scenario:
    """Slide along the pulley's curved seam (both normals turn)."""
    return _basis_runs("pulley", "sim/scenes/pulley.scene", "config/pulley.conf", [5.0, 5.0],
                       [("slide", [0, 0, 0, 0.01], 3000)])


def corner(v: float = 0.005, w: float = 0.1, each: int = 800, name: str = "corner") -> Scenario:
    """The three-point corner: Slide_ij, Slide_ik and Rot_i in turn, each
    both ways (`v`: the speed of base contact i along a slide, m/s; `w`: the
    rate of Rot_i, rad/s; `each` cycles per motion)."""
    return _basis_runs(name, "sim/scenes/corner.scene", "config/corner.conf", [5.0, 5.0, 5.0],
                       [("slide_ij", [v, 0, 0], each), ("slide_ij_back", [-v, 0, 0], each),
                        ("slide_ik", [0, v, 0], each), ("slide_ik_back", [0, -v, 0], each),
                        ("rot_i", [0, 0, w], each), ("rot_i_back", [0, 0, -w], each)])


def plane() -> Scenario:
    """The classic task frame: press 5 N on the plate, slide in it along x then y, turn about the normal."""
    return _basis_runs("plane", "sim/scenes/plane.scene", "config/plane.conf", [5.0],
                       [("slide_x", [0, 0, 0, 0.02, 0], 1000), ("slide_y", [0, 0, 0, 0, 0.02], 1000),
                        ("turn", [0, 0, 0.3, 0, 0], 500)])


STIFF_N_M = 2e5  #: the stiff variants' contact stiffness (10 times the shipped scenes')


def stiff(sc: Scenario, stiffness_n_m: float = STIFF_N_M) -> Scenario:
    """`sc` on a part `stiffness_n_m` stiff (every surface, seamctl-sim
    --stiffness), the controller told so (contact_stiffness_n_m, as a user
    with a stiff part sets it: the approach is slowed for it)."""
    sc.name = f"{sc.name}_stiff"
    sc.sim_args = [*sc.sim_args, "--stiffness", f"{stiffness_n_m:g}"]
    sc.config_overrides = {**sc.config_overrides, "contact_stiffness_n_m": f"{stiffness_n_m:g}"}
    sc.tags["stiffness_n_m"] = stiffness_n_m
    return sc


def derived_config(base: Path, overrides: dict[str, str]) -> str:
    """The text of configuration `base` with each key of `overrides` set
    (its line replaced, or appended), and the tool path made absolute, so
    that the copy can live anywhere."""
    out, seen = [], set()
    for line in base.read_text().splitlines():
        key, eq, rest = line.partition("=")
        k = key.strip()
        if eq and not k.startswith("#") and k in overrides:
            line = f"{k} = {overrides[k]}"
            seen.add(k)
        elif eq and k == "tool":
            line = f"tool = {(base.parent / rest.split('#', 1)[0].strip()).resolve()}"
        out.append(line)
    out += [f"{k} = {v}" for k, v in overrides.items() if k not in seen]
    return "\n".join(out) + "\n"


def corner_sequence() -> Scenario:
    """The corner reached one contact at a time (issue 13 item 6c): the
    approach (-0.4, -0.6, -1) meets the floor first, then wall_y, then
    wall_x; each made contact's model projects the approach on its twist
    space. Then the corner's basis motions."""
    sc = corner(name="corner_sequence")
    a = _unit([-0.4, -0.6, -1.0])
    sc.task = {**sc.task, "approach_dir": a}
    sc.tags["approach"] = a
    return sc


def corner_wall(speed: float = 0.01, rot: float = 0.05, rot_cycles: int = 600) -> Scenario:
    """The corner as a groove that ends in a wall, run by a task program
    (issue 13 item 6a; tools/examples/corner_wall.task): the approach
    (0, -1, -1) meets the floor and wall_y; segment 0 slides along their
    seam (two contacts, Slide) until wall_x's tip touches (MADE), segment 1
    turns Rot_i in the three-point model, segment 2 slides back until
    wall_x lets go (LOST), segment 3 goes `speed` x 0.5 s further and the
    program's end retracts to IDLE."""
    sc = corner(name="corner_wall")
    a = _unit([0.0, -1.0, -1.0])
    sc.task = {**sc.task, "approach_dir": a}
    f = list(sc.task["forces"])
    sc.program = [
        {"hold": [1, 2], "forces": f, "rates": [0, 0, 0, speed],
         "until": [{"made": 0}, {"distance": 0.03, "then": "fault"}]},
        {"hold": [0, 1, 2], "forces": f, "rates": [0, 0, rot], "until": [{"cycles": rot_cycles}]},
        {"hold": [1, 2], "forces": f, "rates": [0, 0, 0, -speed],
         "until": [{"lost": 0}, {"cycles": 3000, "then": "fault"}]},
        {"hold": [1, 2], "forces": f, "rates": [0, 0, 0, -speed], "until": [{"distance": 0.005}]},
    ]
    sc.phases = [{"wait": "CONTACT", "label": "contact"}, {"wait": "IDLE", "label": "program"}]
    sc.sim_seconds = 2.5 + 1.5 + rot_cycles / 1000 + 1.5 + 2.5
    sc.tags["approach"] = a
    return sc


def plane_guess(tilt_deg: float = 20.0) -> Scenario:
    """The plane's motions with a TASK_NORMAL `tilt_deg` off the plate (turned
    about base (1, 1, 0): a guess, issue 13 item 4)."""
    sc = plane()
    sc.name = "plane_guess"
    sc.task = task_for(sc.scene, [5.0], normal_tilt_rad=math.radians(tilt_deg),
                       tilt_axis=(math.sqrt(0.5), math.sqrt(0.5), 0.0))
    sc.tags["normal_tilt_deg"] = tilt_deg
    return sc


def pipe_thin() -> Scenario:
    """The pipe's motions on the 25 mm pipe (1.6 times the curvature)."""
    sc = pipe_plate()
    sc.name, sc.scene = "pipe_thin", "sim/scenes/pipe_thin.scene"
    return sc


def fault(name: str, sim_args: list[str], expect: str, *, kill: bool = False, slide: bool = True,
          config: str = "config/vgroove.conf", wall_timeout_s: float = 120.0) -> Scenario:
    """The V-groove task with a fault: the slide is sent with the task (it starts
    the moment both contacts are made), then the run waits for the fault."""
    phases: list[dict[str, Any]] = [{"wait": "CONTACT", "label": "contact"}]
    if kill:
        phases += [{"hold": 300, "label": "slide"}, {"kill_sim": "SIGKILL", "label": "kill"}]
    phases.append({"wait_fault": True, "label": "fault"})
    return Scenario(name=name, scene="sim/scenes/vgroove.scene", config=config,
                    task=task_for("sim/scenes/vgroove.scene", [DEMO_FORCE_N, DEMO_FORCE_N]),
                    presend_motion={"rates": [0, 0, 0, DEMO_SPEED_MPS], "mask": 0b1111} if slide else None,
                    phases=phases, sim_args=sim_args, expect_fault=expect,
                    wall_timeout_s=wall_timeout_s, sim_seconds=4.0)


#: The lockstep V-groove run with the task sent before the simulator's step 0:
#: tare 200 steps, approach 26 mm at 10 mm/s, both contacts made at step
#: 2803 (measured; the same in every run of one build), the slide starts
#: there at once.
#: Faults are placed inside FAULT_WINDOW, i.e. while sliding in two-point
#: contact (bursts and the spike from SPIKE_STEP on).
CONTACT_STEP = 2803
FAULT_WINDOW = (3100, 3900)
SPIKE_STEP = 3300
BURST_STEPS = 20   # steps of a bus-fault burst: more rejects than the reject window tolerates


def faults() -> list[Scenario]:
    """Dropped and corrupted frames, a late F/T sample, a dead F/T sensor, a
    force spike, the simulator killed; each while sliding in two-point contact."""
    # The controller tolerates single bad frames (reject_window_max within
    # reject_window_cycles, docs/controller.md): the bus faults are bursts of
    # BURST_STEPS steps from SPIKE_STEP on, every frame of one stream hit.
    burst = ["--fault-from-step", str(SPIKE_STEP), "--fault-until-step", str(SPIKE_STEP + BURST_STEPS)]
    out = [
        # JOINT_STATE lost from SPIKE_STEP on (a shorter gap is bridged, then TRACKING may latch instead)
        fault("fault_drop", ["--drop", "1", "--fault-ids", "0x100", "--fault-from-step", str(SPIKE_STEP)],
              "COUNTER|STATE_STALE"),
        fault("fault_corrupt", ["--corrupt", "1", "--fault-ids", "0x110", *burst], "CRC"),
        # every F/T sample of the burst 3 steps late: the alive counters skip, then the stream is stale
        fault("fault_late", ["--delay", "3", "--delay-rate", "1", "--fault-ids", "0x110", *burst],
              "COUNTER|FT_STALE"),
        # the F/T sensor stops publishing (FT_SENSOR, 0x110) while JOINT_STATE goes on
        fault("fault_ft_stale", ["--drop", "1", "--fault-ids", "0x110", "--fault-from-step", str(SPIKE_STEP)],
              "FT_STALE"),
        fault("fault_spike", ["--spike-steps", str(SPIKE_STEP), "--spike-size", "200", "--spike-axis", "fz"],
              "FORCE_LIMIT"),
        fault("fault_sim_killed", [], "STATE_STALE|FT_STALE", kill=True),
    ]
    for sc, frame in zip(out[:3], ("JOINT_STATE", "FT_SENSOR", "FT_SENSOR")):
        sc.tags.update(fault_step=SPIKE_STEP, fault_frame=frame, fault_steps=BURST_STEPS)
    out[3].tags.update(fault_step=SPIKE_STEP, fault_frame="FT_SENSOR")
    out[4].tags.update(fault_step=SPIKE_STEP, fault_frame="FT_SENSOR")
    return out


#: Rogue attacks per window: the controller latches at reject_window_max (5)
#: rejects within reject_window_cycles (1000, config/vgroove.conf), so each
#: group of attacks stays below 5 frames and the next waits ROGUE_GAP cycles.
ROGUE_GAP = 1100


def rogue() -> Scenario:
    """The V-groove slide while a process without the keys (tools/demo/rogue.py)
    tries forged RESET/CLEAR_DIAG/STOP/ARM, forged TASK_MOTION/TASK_FORCE,
    JOINT_CMD injection to the drives and replays of authentic frames; the
    task must go on as if nothing happened, every attempt reported."""
    v = DEMO_SPEED_MPS / 2
    phases: list[dict[str, Any]] = [
        {"wait": "CONTACT", "label": "contact"}, {"hold": 400, "label": "settle"},
        {"motion": [0, 0, 0, v], "mask": 0b1111, "label": "slide"}, {"hold": 200},
        {"rogue": "commands", "label": "rogue_commands"}, {"hold": ROGUE_GAP},
        {"rogue": "task", "label": "rogue_task"}, {"rogue": "joint_cmd", "label": "rogue_joint_cmd"},
        {"hold": ROGUE_GAP},
        {"rogue": "replay", "label": "rogue_replay"}, {"hold": 300},
        {"motion": [0, 0, 0, 0], "mask": 0b1111, "label": "hold"}, {"hold": 50},
        {"command": "STOP", "label": "retract"}, {"wait": "IDLE", "label": "idle"},
    ]
    return Scenario(name="rogue", scene="sim/scenes/vgroove.scene", config="config/vgroove.conf",
                    task=task_for("sim/scenes/vgroove.scene", [DEMO_FORCE_N, DEMO_FORCE_N]), phases=phases,
                    sim_seconds=2.5 + 0.4 + 0.2 + 2 * ROGUE_GAP / 1000 + 0.3 + 2.5 + 6.0,  # + the attacks' listening
                    tags={"slide_speed_mps": v, "force_n": DEMO_FORCE_N})


def rogue_flood() -> Scenario:
    """A flood of forged TASK_MOTION frames while sliding: more rejects than
    the reject window tolerates, so the controller stops (FAULT CRC, the last
    reject's reason MAC in CTRL_STATUS)."""
    sc = fault("rogue_flood", [], "CRC")
    sc.phases = [{"wait": "CONTACT", "label": "contact"}, {"hold": 300, "label": "slide"},
                 {"rogue": "flood", "label": "rogue_flood"}, {"wait_fault": True, "label": "fault"}]
    return sc


def sensor_auth() -> Scenario:
    """The V-groove task on authenticated sensor streams: the controller with
    sensor_auth = yes (tests/integration/sensor_auth.conf: the defaults of
    config/vgroove.conf otherwise), the simulator with --sensor-auth
    (JOINT_STATE_SEC and FT_SENSOR_SEC signed with the run's sensor.key for
    the epoch CTRL_STATUS announces)."""
    sc = seam_task("sensor_auth", "sim/scenes/vgroove.scene", "tests/integration/sensor_auth.conf",
                   distance_m=0.04, settle_cycles=400)
    sc.sim_args = ["--sensor-auth"]
    # the sensors sign from the first CTRL_STATUS they hear (its epoch): they are up before
    # the task arms the controller, as on a real cell
    sc.sim_first = True
    return sc


USER_ANGLES = (60, 95, 150)
USER_TEMPLATE = ROOT / "tests/integration/scenes/user_groove.scene.in"


def user_scene_path(angle: int) -> Path:
    return ROOT / f"tests/integration/scenes/user_groove_{angle}.scene"


def user_scene_text(angle: int) -> str:
    """The user's scene for `angle` degrees: the template with ``@ANGLE@`` replaced."""
    return USER_TEMPLATE.read_text().replace("@ANGLE@", str(angle))


def user_scenes() -> list[Scenario]:
    """A new user's V-groove scene at 60, 95 and 150 degrees, the shipped
    configuration (config/vgroove.conf: same tool): the demo task, shorter."""
    out = []
    for a in USER_ANGLES:
        s = seam_task(f"user_groove_{a}", str(user_scene_path(a).relative_to(ROOT)), "config/vgroove.conf",
                      distance_m=0.04, settle_cycles=400)
        s.tags["angle_deg"] = a
        out.append(s)
    return out


def acceptance() -> list[Scenario]:
    """Every scenario of tests/integration, in run order."""
    return [seam_task("vgroove", "sim/scenes/vgroove.scene", "config/vgroove.conf"), pipe_plate(), pulley(),
            corner(), corner_sequence(), corner_wall(), plane(), plane_guess(), pipe_thin(),
            stiff(seam_task("vgroove", "sim/scenes/vgroove.scene", "config/vgroove.conf")), stiff(corner()),
            *faults(), rogue(), rogue_flood(), sensor_auth(), *user_scenes()]


def by_name() -> dict[str, Scenario]:
    return {s.name: s for s in [demo(), *acceptance()]}


def variants() -> dict[str, Scenario]:
    """Scenarios used to measure what the acceptance ones depend on (docs/demo.md)."""
    out = {}
    for v, w in ((0.002, 0.05), (0.005, 0.1), (0.01, 0.1)):
        s = corner(v, w, 800 if v < 0.01 else 600, f"corner_v{v * 1000:g}_w{w:g}")
        out[s.name] = s
    return out
