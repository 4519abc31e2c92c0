"""Host-side checks of the firmware replay (make target-test).

The image (float, Cortex-M4F on QEMU mps2-an386) and the host (double,
x86-64) replay the same traces through the same src/target/replay.c; these
tests compare what they computed. Tolerances and their justification are in
docs/firmware.md ("Tolerances"); in short, with u = 2^-24 the float unit
roundoff:

* core workload, per cycle: |error| <= K u kappa scale (+ the least-squares
  kappa^2 residual term), kappa the condition number of the matrix each
  result comes from (J, C or G in the metric), computed here in double from
  the trace, K = 200;
* controller: |error| <= TAU_CTRL x the signal's scale over the trace, and
  wire signals within one resolution step (LSB), everything discrete equal.

Every test also fails on any non-finite number in the target's output.
"""
from __future__ import annotations

import math
import os
import struct
import subprocess
import sys
from typing import Dict, List, Tuple

import numpy as np
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "src", "target"))
import report  # noqa: E402  (src/target/report.py: the output parser)

TDIR = os.environ.get("SC_TARGET_DIR", os.path.join(ROOT, "build", "target"))
ICOUNT = int(os.environ.get("SC_TARGET_ICOUNT", "7"))
U = 2.0 ** -24          # float unit roundoff
K = 200.0               # constant of the first-order error bounds (docs/firmware.md)
TAU_CTRL = 1e-4         # relative tolerance of the controller's continuous outputs
METRIC_L = 0.1          # metric length of the core trace (gen_core_trace.py)
FORCE_GAIN = 0.001      # SC_REPLAY_FORCE_GAIN
CTRL_STATE_NAMES = ["IDLE", "ARMED", "APPROACH", "CONTACT", "RETRACT", "FAULT"]


def path(name: str) -> str:
    return os.path.join(TDIR, name)


@pytest.fixture(scope="module")
def core() -> Tuple[dict, dict, List[dict]]:
    return report.read_output(path("out_core.bin")), report.read_output(path("host_core.bin")), \
        read_core_trace(path("trace_core.bin"))


@pytest.fixture(scope="module")
def ctrl() -> Tuple[dict, dict]:
    return report.read_output(path("out_ctrl.bin")), report.read_output(path("host_ctrl.bin"))


def read_core_trace(p: str) -> List[dict]:
    with open(p, "rb") as fh:
        data = fh.read()
    assert data[:4] == b"SCTR" and struct.unpack_from("<II", data, 4) == (1, 1)
    pos, out = 12, []
    while data[pos:pos + 1] in (b"T", b"H"):
        n, base = data[pos + 1], data[pos + 2]
        nv = 6 * n + 6 + 6 + n + 1
        v = struct.unpack_from("<%dd" % nv, data, pos + 5)   # tag, u8 n, u8 base_i, u16 reserved
        pos += 5 + 8 * nv
        pts = [np.array(v[6 * k:6 * k + 3]) for k in range(n)]
        # the core works with the normals normalised (they are float-rounded unit vectors here)
        nrm = [np.array(v[6 * k + 3:6 * k + 6]) / np.linalg.norm(v[6 * k + 3:6 * k + 6]) for k in range(n)]
        o = 6 * n
        unit_dev = max(abs(np.linalg.norm(v[6 * k + 3:6 * k + 6]) - 1.0) for k in range(n))
        out.append({"n": n, "base": base, "points": pts, "normals": nrm, "unit_dev": unit_dev,
                    "desired": np.array(v[o:o + 6]),
                    "wrench": np.array(v[o + 6:o + 12]), "force_sp": np.array(v[o + 12:o + 12 + n]),
                    "length": v[o + 12 + n]})
    assert data[pos:pos + 1] == b"E"
    return out


# ---- the outputs are complete and well formed ---------------------------------

def test_little_endian_ieee_host():
    # replay.c copies numbers byte for byte: both ends must be little-endian IEEE 754
    assert sys.byteorder == "little"
    assert struct.pack("<d", 1.0) == struct.pack("=d", 1.0)


@pytest.mark.parametrize("kind", ["core", "ctrl", "cmac"])
def test_target_output_complete(kind: str):
    t = report.read_output(path("out_%s.bin" % kind))
    h = report.read_output(path("host_%s.bin" % kind))
    assert len(t["records"]) == len(h["records"]) > 0
    assert t["trailer"].get("calibration") and t["trailer"].get("stack")


def nonfinite(out: dict) -> List[Tuple[int, int]]:
    """(record, index) of every non-finite number in a parsed replay output."""
    return [(i, j) for i, r in enumerate(out["records"]) for j, v in enumerate(r["values"]) if not math.isfinite(v)]


@pytest.mark.parametrize("kind", ["core", "ctrl"])
def test_target_output_finite(kind: str):
    bad = nonfinite(report.read_output(path("out_%s.bin" % kind)))
    assert not bad, "non-finite values in the target's output (record, index): %s" % bad[:10]


def test_finite_check_catches_nan(tmp_path):
    """The check above does catch a NaN planted in a copy of the target's output."""
    with open(path("out_core.bin"), "rb") as fh:
        data = bytearray(fh.read())
    pos = 12 + 5 * report.CORE_REC + 28 + 8 * 3    # record 5, value 3
    data[pos:pos + 8] = struct.pack("<d", float("nan"))
    doctored = tmp_path / "out_core_nan.bin"
    doctored.write_bytes(bytes(data))
    assert nonfinite(report.read_output(str(doctored))) == [(5, 3)]


def test_counter_calibration():
    """The loop of 4 instructions per iteration: 2^shift / 40 ticks per instruction, exactly."""
    cal = report.read_output(path("out_core.bin"))["trailer"]["calibration"]
    tpi = report.ticks_per_instruction(cal)
    assert tpi == pytest.approx(2 ** ICOUNT / 40.0, rel=1e-3)
    # the fixed overhead of a measurement is a handful of instructions
    assert 0 <= cal["empty_ticks"] / tpi < 20


# ---- core workload -------------------------------------------------------------

def metric_rows(c: dict) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constraint matrix C_z, wrench basis G_y (columns) in metric coordinates, and the metric origin."""
    o = sum(c["points"]) / c["n"]
    L = c["length"]
    rows = [np.concatenate([np.cross(p - o, e) / L, e]) for p, e in zip(c["points"], c["normals"])]
    cols = [np.concatenate([e, np.cross(p - o, e) / L]) for p, e in zip(c["points"], c["normals"])]
    return np.array(rows), np.array(cols).T, o


def to_z(t: np.ndarray, o: np.ndarray, L: float) -> np.ndarray:
    """Twist [w; v] -> metric coordinates [L w; v + w x o]."""
    return np.concatenate([L * t[:3], t[3:] + np.cross(t[:3], o)])


def from_z(z: np.ndarray, o: np.ndarray, L: float) -> np.ndarray:
    w = z[:3] / L
    return np.concatenate([w, z[3:] - np.cross(w, o)])


def wrench_y(f: np.ndarray, o: np.ndarray, L: float) -> np.ndarray:
    """Wrench [F; M about the origin] -> metric coordinates [F; M_o / L]."""
    return np.concatenate([f[:3], (f[3:] - np.cross(o, f[:3])) / L])


def unpack_core(r: dict, n: int) -> Dict[str, np.ndarray]:
    v = np.array(r["values"])
    nb = 6 - n  # basis columns: 4 (two-point), 3 (three-point)
    return {"twist": v[0:6], "qdot": v[6:6 + nb], "force": v[10:10 + n], "residual": v[13], "cmd": v[14:20],
            "basis": v[20:44].reshape(4, 6)[:nb].T}


def test_core_statuses(core):
    t, h, _ = core
    for a, b in zip(t["records"], h["records"]):
        assert a["status"] == b["status"] == [0] * 5


def test_core_host_from_first_principles(core):
    """The host's double results against an independent numpy computation:
    J spans the twists that keep every contact in its tangent plane, the
    motion twist is the metric-orthogonal projection of the desired twist on
    that space, J qdot is that twist, and the contact forces are the metric
    least-squares coordinates of the wrench in G."""
    _, h, trace = core
    for c, r in zip(trace, h["records"]):
        n = c["n"]
        x = unpack_core(r, n)
        C, G, o = metric_rows(c)
        L = c["length"]
        jz = np.array([to_z(x["basis"][:, k], o, L) for k in range(6 - n)]).T
        # the trace's normals are float-rounded, |e| = 1 within ~6e-8; the core takes them as
        # unit (SC_TOL_UNIT), so compatibility holds to that deviation, not to double roundoff
        tol = (4.0 * c["unit_dev"] + 1e-12) * np.abs(C).max() * np.abs(jz).max() * 6.0
        assert np.abs(C @ jz).max() <= tol
        assert np.linalg.matrix_rank(jz, tol=1e-9) == 6 - n
        _, _, vt = np.linalg.svd(C)
        null = vt[n:].T                                     # orthonormal basis of the twist space (z)
        z_proj = null @ (null.T @ to_z(c["desired"], o, L))
        scale_t = np.linalg.norm(to_z(c["desired"], o, L))
        tol_t = (20.0 * c["unit_dev"] + 1e-12) * scale_t
        assert np.abs(to_z(x["twist"], o, L) - z_proj).max() <= tol_t
        assert np.abs(jz @ x["qdot"] - z_proj).max() <= tol_t
        fy = wrench_y(c["wrench"], o, L)
        lam, *_ = np.linalg.lstsq(G, fy, rcond=None)
        tol_f = (20.0 * c["unit_dev"] + 1e-12) * np.linalg.norm(fy)
        assert np.abs(x["force"] - lam).max() <= tol_f
        res = np.linalg.norm(G @ lam - fy)
        assert abs(x["residual"] - res) <= tol_f


def core_bounds(c: dict, x: Dict[str, np.ndarray]) -> Dict[str, float]:
    """First-order float error bounds of one core cycle (docs/firmware.md, "Tolerances")."""
    n, L = c["n"], c["length"]
    C, G, o = metric_rows(c)
    jz = np.array([to_z(x["basis"][:, k], o, L) for k in range(6 - n)]).T
    s_j = np.linalg.svd(jz, compute_uv=False)
    s_g = np.linalg.svd(G, compute_uv=False)
    s_c = np.linalg.svd(C, compute_uv=False)
    k_j, k_g, k_c = s_j[0] / s_j[-1], s_g[0] / s_g[-1], s_c[0] / s_c[-1]
    dz = to_z(c["desired"], o, L)
    tz = to_z(x["twist"], o, L)
    r_t = np.linalg.norm(dz - tz)
    fy = wrench_y(c["wrench"], o, L)
    lam = x["force"]
    r_f = np.linalg.norm(G @ lam - fy)
    # normal twists of the general model: least-norm z with C z = unit vector
    nt = np.linalg.pinv(C)
    nt_norm = np.linalg.norm(nt, axis=0).max()
    # projection: the computed span of J is off by an angle <= kappa_J eps (Wedin), so the
    # projected twist moves by <= kappa_J eps |desired|; its coordinates are a least-squares
    # solution: |dx| <= eps kappa (|x| + kappa |r| / |A|)
    b_twist = K * U * k_j * np.linalg.norm(dz)
    b_q = K * U * k_j * (np.linalg.norm(x["qdot"]) + k_j * r_t / s_j[0])
    b_f = K * U * (k_g * np.linalg.norm(lam) + k_g ** 2 * r_f / s_g[0])
    b_res = K * U * k_g * np.linalg.norm(fy)
    b_cmd = b_twist + FORCE_GAIN * (b_f * nt_norm * math.sqrt(n) +
                                    np.abs(lam - c["force_sp"]).sum() * K * U * k_c * nt_norm)
    b_basis = K * U * np.abs(jz).max()
    return {"twist": b_twist, "qdot": b_q, "force": b_f, "residual": b_res, "cmd": b_cmd, "basis": b_basis,
            "kappa_j": k_j, "kappa_g": k_g, "kappa_c": k_c}


def test_core_float_matches_double(core):
    """Per cycle and per output: the target's float result is within the first-order error bound."""
    t, h, trace = core
    worst: Dict[str, float] = {}
    for i, (c, a, b) in enumerate(zip(trace, t["records"], h["records"])):
        n, L = c["n"], c["length"]
        xt, xh = unpack_core(a, n), unpack_core(b, n)
        _, _, o = metric_rows(c)
        bnd = core_bounds(c, xh)
        err = {
            "twist": np.linalg.norm(to_z(xt["twist"], o, L) - to_z(xh["twist"], o, L)),
            "qdot": np.linalg.norm(xt["qdot"] - xh["qdot"]),
            "force": np.linalg.norm(xt["force"] - xh["force"]),
            "residual": abs(xt["residual"] - xh["residual"]),
            "cmd": np.linalg.norm(to_z(xt["cmd"], o, L) - to_z(xh["cmd"], o, L)),
            "basis": max(np.linalg.norm(to_z(xt["basis"][:, k], o, L) - to_z(xh["basis"][:, k], o, L))
                         for k in range(6 - n)),
        }
        for k, e in err.items():
            assert e <= bnd[k], "cycle %d (%d contacts): %s error %.3g > bound %.3g (kappa J %.1f, G %.1f)" % (
                i, n, k, e, bnd[k], bnd["kappa_j"], bnd["kappa_g"])
            worst[k] = max(worst.get(k, 0.0), e / bnd[k])
    # the margin, for the record (docs/firmware.md quotes it)
    print("core float/double: largest error / bound per output: " +
          ", ".join("%s %.3f" % kv for kv in sorted(worst.items())))


# ---- controller ----------------------------------------------------------------

def test_ctrl_host_replay_reproduces_the_closed_loop_run():
    """Replaying the recorded calls reproduces the harness's run bit for bit (double, host):
    the trace holds everything the controller's output depends on."""
    with open(path("host_ctrl.bin"), "rb") as a, open(path("expected_ctrl.bin"), "rb") as b:
        assert a.read() == b.read()


def test_ctrl_trace_covers_both_tasks(ctrl):
    _, h = ctrl
    contact = [r for r in h["records"] if r["state"] == CTRL_STATE_NAMES.index("CONTACT")]
    assert sum(r["model"] == 2 for r in contact) >= 500
    assert sum(r["model"] == 3 for r in contact) >= 500
    assert all(r["fault"] == 0 for r in h["records"])


def test_ctrl_init_and_discrete_sequence_equal(ctrl):
    """State, fault, model, contacts, mode, basis size, frame set and alive counters: identical."""
    t, h = ctrl
    assert t["init"] == h["init"] and all(s == 0 for s in t["init"])
    for i, (a, b) in enumerate(zip(t["records"], h["records"])):
        for k in ("status", "n_frames", "state", "fault", "model", "contacts", "mode", "basis_n"):
            assert a[k] == b[k], "step %d: %s %r (target) != %r (host)" % (i, k, a[k], b[k])
        assert [f[:3] for f in a["frames"]] == [f[:3] for f in b["frames"]], "step %d: frame ids differ" % i


def test_ctrl_float_matches_double(ctrl):
    """qd_cmd, twist_cmd, contact forces and residual within TAU_CTRL of each group's scale.
    qd_cmd is the command as sent, on the wire's 1e-4 rad/s grid: a float error far below
    that step can still round to the neighbouring step, so one step more is allowed."""
    t, h = ctrl
    T = np.array([r["values"] for r in t["records"]])
    H = np.array([r["values"] for r in h["records"]])
    # name: (columns, quantisation step of the reported value)
    groups = {"qd_cmd": (slice(0, 6), 1e-4), "twist_cmd_w": (slice(6, 9), 0.0), "twist_cmd_v": (slice(9, 12), 0.0),
              "force_n": (slice(12, 15), 0.0), "residual_n": (slice(15, 16), 0.0)}
    for name, (sl, lsb) in groups.items():
        scale = np.abs(H[:, sl]).max()
        d = np.abs(T[:, sl] - H[:, sl])
        err = d.max()
        tol = TAU_CTRL * scale + lsb * (1.0 + 1e-6)
        assert err <= tol, "%s: max error %.3g > %.0e x scale %.3g + %g" % (name, err, TAU_CTRL, scale, lsb)
        if lsb > 0.0:
            off_grid = d[d > 0.5 * lsb]
            assert np.all(np.abs(off_grid - lsb) <= TAU_CTRL * scale), "%s: a difference other than one grid step" % name
            print("ctrl %s: %d of %d values one grid step (%g) apart, the rest equal" % (
                name, off_grid.size, d.size, lsb))
        else:
            print("ctrl %s: max error %.3g = %.2e x scale %.3g" % (name, err, err / scale if scale else 0.0, scale))


def test_ctrl_frames_within_one_lsb(ctrl):
    """Decoded raw signals: scaled ones within one resolution step, the rest (state, counters,
    step numbers, ...) equal; the CRC equal whenever the rest of the payload is."""
    cantools = pytest.importorskip("cantools")
    db = cantools.database.load_file(os.path.join(ROOT, "src", "protocol", "seamctl.dbc"))
    t, h = ctrl
    differing = 0
    for i, (a, b) in enumerate(zip(t["records"], h["records"])):
        for fa, fb in zip(a["frames"], b["frames"]):
            if fa == fb:
                continue
            differing += 1
            msg = db.get_message_by_frame_id(fa[0])
            ra = msg.decode(fa[3], scaling=False, decode_choices=False)
            rb = msg.decode(fb[3], scaling=False, decode_choices=False)
            for s in msg.signals:
                if s.name in ("crc", "mac"):
                    continue
                lim = 1 if s.scale != 1 else 0
                assert abs(int(ra[s.name]) - int(rb[s.name])) <= lim, \
                    "step %d %s.%s: raw %s (target) vs %s (host)" % (i, msg.name, s.name, ra[s.name], rb[s.name])
            # the SecOC tag (over the payload) and the CRC (over the tag too) follow the payload
            pa = {k: v for k, v in ra.items() if k not in ("crc", "mac")}
            pb = {k: v for k, v in rb.items() if k not in ("crc", "mac")}
            if pa == pb:
                assert ra.get("mac") == rb.get("mac"), "step %d %s: same payload, different MAC" % (i, msg.name)
                assert ra["crc"] == rb["crc"], "step %d %s: same payload, different CRC" % (i, msg.name)
    print("ctrl frames: %d of %d differ, each by at most one LSB per signal" % (
        differing, sum(len(r["frames"]) for r in h["records"])))


# ---- stack ----------------------------------------------------------------------

def test_stack_measured_within_static_bound():
    import json
    with open(path("stack.json"), encoding="utf-8") as fh:
        st = json.load(fh)["stack"]
    assert not st["recursion"], "recursion: the static bound does not hold"
    assert not st["unresolved"], "functions without a frame bound: %s" % st["unresolved"]
    roots = {k: v["bytes"] for k, v in st["roots"].items()}
    core_out = report.read_output(path("out_core.bin"))["trailer"]["stack"]
    ctrl_out = report.read_output(path("out_ctrl.bin"))["trailer"]["stack"]
    # the per-step measurement starts at the hook's stack pointer, below the caller's by its frame
    hook = report.hook_frame(os.path.join(TDIR, "obj"))
    assert 0 < core_out["step_max"] + hook <= roots["core_cycle"]
    assert 0 < ctrl_out["step_max"] + hook <= roots["sc_ctrl_step"]
    # whole run: the high-water mark since reset
    assert 0 < ctrl_out["used"] <= roots["sc_reset_handler"]
    print("stack: step measured %d B (static bound %d B), whole run %d B (static bound %d B), reserved %d B" % (
        ctrl_out["step_max"] + hook, roots["sc_ctrl_step"], ctrl_out["used"], roots["sc_reset_handler"],
        ctrl_out["size"]))
    # the reservation covers the static worst case of the whole image plus an
    # exception taken at its deepest point (report.py: stack_required)
    assert roots["sc_reset_handler"] + st["exception_frame_bytes"] + roots["hardfault_handler"] \
        <= st["required_bytes"] <= ctrl_out["size"]


def test_application_uses_no_software_double():
    """The float build scales the wire signals without double (src/protocol/scale.h):
    only the test harness (the trace format carries doubles) calls libgcc's
    soft-double routines."""
    import json
    with open(path("stack.json"), encoding="utf-8") as fh:
        callers = json.load(fh)["stack"]["soft_double_callers"]
    app = {obj: funcs for obj, funcs in callers.items() if obj not in report.HARNESS_OBJECTS}
    assert not app, "application code calls software double precision: %s" % app


# ---- message authentication (AES-128, AES-CMAC) ----------------------------------

def read_cmac_trace(p: str) -> List[dict]:
    """The 'M' records of trace_cmac.bin (src/target/replay.h)."""
    with open(p, "rb") as fh:
        data = fh.read()
    assert data[:4] == b"SCTR" and struct.unpack_from("<I", data, 8)[0] == 3
    recs, pos = [], 12
    while data[pos:pos + 1] == b"M":
        n, tag_len = data[pos + 1], data[pos + 2]
        key = data[pos + 3:pos + 19]
        msg = data[pos + 19:pos + 99]
        tag = data[pos + 99:pos + 99 + tag_len]
        recs.append({"key": key, "msg": msg[:n], "block_in": msg[:16], "tag": tag})
        pos += 1 + 2 + 16 + 80 + 16
    assert data[pos:] == b"E"
    return recs


@pytest.fixture(scope="module")
def cmac_runs() -> Tuple[dict, dict, List[dict]]:
    return report.read_output(path("out_cmac.bin")), report.read_output(path("host_cmac.bin")), \
        read_cmac_trace(path("trace_cmac.bin"))


def test_cmac_target_matches_cryptography(cmac_runs):
    """MAC, block and verdict of every record, on the target and on the host, equal Python's
    cryptography (OpenSSL); the trace holds right and wrong tags of every length 0..80."""
    from cryptography.hazmat.primitives.ciphers import Cipher, algorithms, modes
    from cryptography.hazmat.primitives.cmac import CMAC
    tgt, host, trace = cmac_runs
    assert len(tgt["records"]) == len(host["records"]) == len(trace) > 0
    valid_seen = set()
    for i, (t, h, r) in enumerate(zip(tgt["records"], host["records"], trace)):
        c = CMAC(algorithms.AES(r["key"]))
        c.update(r["msg"])
        mac = c.finalize()
        enc = Cipher(algorithms.AES(r["key"]), modes.ECB()).encryptor()
        block = enc.update(r["block_in"]) + enc.finalize()
        valid = int(r["tag"] == mac[:len(r["tag"])])
        valid_seen.add(valid)
        for who, o in (("target", t), ("host", h)):
            assert (o["len"], o["tag_len"]) == (len(r["msg"]), len(r["tag"])), "record %d" % i
            assert o["mac"] == mac, "%s record %d: MAC %s, cryptography %s" % (who, i, o["mac"].hex(), mac.hex())
            assert o["block"] == block, "%s record %d: AES block" % (who, i)
            assert o["valid"] == valid, "%s record %d: verify said %d" % (who, i, o["valid"])
    assert valid_seen == {0, 1}
    assert {len(r["msg"]) for r in trace} == set(range(81))


def test_cmac_cost_depends_on_length_only(cmac_runs):
    """On the target every AES block, every key set-up and every MAC and verification of one
    length (and tag length) executes the same number of instructions whatever the key, the
    data and the verdict: no data-dependent branch. The counter resolves 1/3.2 instruction;
    two readings of the same count differ by at most one tick."""
    tgt = cmac_runs[0]["records"]
    groups: Dict[Tuple, List[int]] = {}
    for r in tgt:
        groups.setdefault(("block",), []).append(r["ticks_block"])
        groups.setdefault(("init",), []).append(r["ticks_init"])
        groups.setdefault(("mac", r["len"]), []).append(r["ticks_mac"])
        groups.setdefault(("verify", r["len"], r["tag_len"]), []).append(r["ticks_verify"])
    spread = {k: max(v) - min(v) for k, v in groups.items() if len(v) > 1}
    assert spread[("mac", 32)] <= 1 and spread[("verify", 48, 8)] <= 1
    wide = {k: v for k, v in spread.items() if v > 1}
    assert not wide, "instruction count varies with the data (ticks max - min): %s" % wide
    # and the verify groups of 32 and 48 bytes hold both verdicts
    verdicts = {r["valid"] for r in tgt if r["len"] in (32, 48)}
    assert verdicts == {0, 1}


def test_cmac_cost_within_target(cmac_runs):
    """AES block <= report.BUDGET's aes_block_max_instructions on the target (docs/firmware.md)."""
    insns = report.instructions_of(report.read_output(path("out_core.bin"))["trailer"]["calibration"])
    c = report.cmac_budget(cmac_runs[0], insns, {})
    assert 0 < c["aes_block_instr"] <= report.BUDGET["aes_block_max_instructions"]
    # one more block costs one AES block and the chaining, nothing that grows
    steps = [c["cmac_by_blocks_instr"][str(k + 1)] - c["cmac_by_blocks_instr"][str(k)] for k in range(2, 5)]
    assert max(steps) - min(steps) < 2 and c["aes_block_instr"] - 50 < steps[0] < c["aes_block_instr"] + 50


# ---- the replay refuses a broken trace -------------------------------------------

def test_host_replay_rejects_truncated_trace(tmp_path):
    with open(path("trace_ctrl.bin"), "rb") as fh:
        data = fh.read()
    bad = tmp_path / "truncated.bin"
    bad.write_bytes(data[: len(data) // 2])
    exe = path(os.path.join("host", "host_replay"))
    r = subprocess.run([exe, str(bad), str(tmp_path / "out.bin")], capture_output=True, text=True)
    assert r.returncode == 1 and "FAILED" in r.stdout


# ---- start-up ---------------------------------------------------------------------

def disassemble(symbol: str) -> List[str]:
    out = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", path("seamctl.elf")],
                         check=True, capture_output=True, text=True).stdout
    lines, on = [], False
    for line in out.splitlines():
        if line.endswith("<%s>:" % symbol):
            on = True
            continue
        if on:
            if not line.strip():
                break
            if "\t" in line:
                lines.append(line.split("\t", 1)[1].strip())
    return lines


def test_reset_handler_enables_fpu_first_and_calls_only_main():
    """The reset handler writes CPACR (0xE000ED88) before anything else, uses no
    floating-point instruction and calls nothing but main() and sh_exit()."""
    ins = disassemble("sc_reset_handler")
    assert ins, "sc_reset_handler not found"
    assert not [i for i in ins if i.split()[0].startswith("v")], "FP instruction in the reset handler"
    calls = [i.split("<")[1].rstrip(">") for i in ins if i.split()[0] in ("bl", "blx")]
    assert calls == ["main", "sh_exit"], calls
    first_store = next(k for k, i in enumerate(ins) if i.split()[0].startswith("str"))
    assert "#3464" in ins[first_store] or "0xd88" in ins[first_store], ins[first_store]
    assert any(i.startswith("dsb") for i in ins[first_store:first_store + 3])


def test_vector_table_at_zero():
    """Word 0: initial SP = top of the stack reservation (RAM, 8-byte aligned); word 1: the
    reset handler with the Thumb bit."""
    out = subprocess.run(["arm-none-eabi-nm", path("seamctl.elf")], check=True, capture_output=True,
                         text=True).stdout
    syms = {p[2]: int(p[0], 16) for p in (l.split() for l in out.splitlines()) if len(p) == 3}
    with open(path("seamctl.bin"), "rb") as fh:
        sp, reset = struct.unpack("<II", fh.read(8))
    assert sp == syms["__stack_top"] and sp % 8 == 0 and 0x20000000 <= sp < 0x20400000
    assert reset == syms["sc_reset_handler"] | 1
