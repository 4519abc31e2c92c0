#!/usr/bin/env python3
"""Merge the extended benchmarks into build/bench/results.json.

`make bench` first writes results.json with bench/summarize.py (the core's
routines: "models", "routines", "targets", ...). This script keeps every key
it finds there and adds:

* ``controller_step``: sc_ctrl_step replayed from recorded closed-loop runs
  (bench/controller_step.c) per task: time per step (median, p99, p99.9,
  max over all code layouts and rounds), callgrind instructions per step
  (min / median / max over the counted steps, spread) and fp_ops;
* ``peers``: the two-point pipeline in Eigen and the arm kinematics in KDL and Pinocchio
  (bench/peers): agreement with ours, time, instructions, and the ratios;
* ``limits``: the floating-point operations of one two-point step against
  this CPU's measured scalar peak, and the bus load from the DBC;
* ``simulation``: lockstep simulation speed per scene (build/bench/sim.json);
* ``targets``: five more entries (pass / fail / null), appended.

Inputs are read from the --build directory (build/bench) as the make
targets of bench/module.mk leave them; whatever is missing is recorded as
null with the reason, never an error: a benchmark does not fail the build.
Only the standard library is used (Python >= 3.11), plus bench/summarize.py
for the callgrind dump reader and the instruction classifier.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from array import array
from collections import defaultdict
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import summarize  # noqa: E402  (bench/summarize.py: Dump, read_disassembly, fp_weight)

#: The targets this script adds (key -> limit); "le": measured <= limit passes.
STEP_MEDIAN_LIMIT_NS = 2000.0
EIGEN_RATIO_LIMIT = 1.0
KDL_RATIO_LIMIT = 0.2
# issue 17: the fastest peer, and the host step
PINOCCHIO_RATIO_LIMIT = 1.0
STEP_TWO_POINT_FAST_NS = 700.0
STEP_THREE_POINT_FAST_NS = 1100.0
EIGEN_RATIO_FAST_LIMIT = 0.5
STEP_SPREAD_LIMIT = 0.05
SIM_REALTIME_LIMIT = 10.0

TASKS = ("one_point", "two_point", "three_point")
TASK_MEANS = {
    "one_point": "plane (sim/scenes/plane.scene, config/plane.conf): probe pressed with 6 N, sliding 5 mm/s",
    "two_point": "V-groove (sim/scenes/vgroove.scene, config/vgroove.conf): fork on both flanks, 8 N each, Slide 10 mm/s",
    "three_point": "corner (sim/scenes/corner.scene, config/corner.conf): tripod on floor and two walls, 5 N each",
}


def rnd(x: float | None, nd: int = 1) -> float | None:
    return None if x is None else round(float(x), nd)


def percentile(sorted_values: list[float] | array, q: float) -> float:
    """Nearest-rank percentile (q in (0, 100]) of an ascending sequence."""
    rank = max(1, math.ceil(q / 100.0 * len(sorted_values)))
    return float(sorted_values[rank - 1])


def read_kv(path: Path, sep: str = " ") -> dict[str, str]:
    out: dict[str, str] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            k, s, v = line.partition(sep)
            if s:
                out[k.strip()] = v.strip()
    return out


def read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


# ---- callgrind ----------------------------------------------------------------


def count_dumps(cg_dir: Path, disassembly: Path | None, binary: str) -> dict[str, list[dict[str, Any]]]:
    """Per label name, one record per counted (non-warm) dump: index, tag,
    instructions, floating-point operations of the binary's own code, and
    the calls leaving the binary. The same rules as summarize.read_counts."""
    summarize.BENCH_BINARY = binary
    insn: dict[int, tuple[str, str]] = {}
    symbols: dict[str, int] = {}
    if disassembly is not None and disassembly.exists():
        insn, symbols = summarize.read_disassembly(disassembly)
    out: dict[str, list[dict[str, Any]]] = defaultdict(list)
    offsets: set[int] = set()
    dumps = sorted(cg_dir.glob("cg.out.*"), key=lambda p: int(p.suffix[1:]) if p.suffix[1:].isdigit() else -1)
    for path in dumps:
        d = summarize.Dump(path)
        parts = d.label.split()
        if len(parts) < 3 or parts[0] != "SCB":
            continue
        tag = parts[3] if len(parts) > 3 else ""
        if tag == "warm":
            continue
        for callee, addr in d.call_targets:
            if callee in symbols:
                offsets.add(addr - symbols[callee])
        fp = {"addmul": 0, "div": 0, "sqrt": 0, "unclassified": 0}
        for addr, cost in d.instr.items():
            entry = insn.get(addr)
            if entry is None:
                for off in offsets:
                    entry = insn.get(addr - off)
                    if entry is not None:
                        break
            if entry is None:
                fp["unclassified"] += cost
                continue
            w = summarize.fp_weight(*entry)
            if w is not None:
                fp[w[0]] += w[1] * cost
        out[parts[1]].append({
            "index": int(parts[2]),
            "tag": tag,
            "instructions": d.instructions(),
            "fp": fp,
            "external": dict(d.external_calls),
            "consistent": d.consistent(),
        })
    return out


def count_stats(records: list[dict[str, Any]], with_fp: bool) -> dict[str, Any]:
    counts = [r["instructions"] for r in records]
    med = statistics.median(counts)
    res: dict[str, Any] = {
        "instructions": {"min": min(counts), "median": summarize.num(med), "max": max(counts)},
        "spread": round((max(counts) - min(counts)) / med, 4) if med > 0 else None,
        "counted": len(counts),
        "inconsistent_dumps": sum(0 if r["consistent"] else 1 for r in records),
    }
    if with_fp:
        flops = [r["fp"]["addmul"] + r["fp"]["div"] + r["fp"]["sqrt"] for r in records]
        res["fp_ops"] = {
            "total": {"min": min(flops), "median": summarize.num(statistics.median(flops)), "max": max(flops)},
            "add_sub_mul_median": summarize.num(statistics.median(r["fp"]["addmul"] for r in records)),
            "div_median": summarize.num(statistics.median(r["fp"]["div"] for r in records)),
            "sqrt_median": summarize.num(statistics.median(r["fp"]["sqrt"] for r in records)),
            "unclassified_instructions_max": max(r["fp"]["unclassified"] for r in records),
        }
    callees = sorted(set().union(*[r["external"].keys() for r in records]))
    res["calls_outside_binary_median"] = {
        k: summarize.num(statistics.median(r["external"].get(k, 0) for r in records)) for k in callees
    }
    return res


# ---- controller step --------------------------------------------------------------


def controller_step(build: Path) -> tuple[dict[str, Any] | None, str | None]:
    d = build / "controller_step"
    if not d.exists():
        return None, f"{d} is missing: run make bench-controller-step"
    counts: dict[str, list[dict[str, Any]]] = {}
    cg = d / "callgrind"
    if cg.exists():
        counts = count_dumps(cg, d / "controller_step.dis", "controller_step")
    out: dict[str, Any] = {
        "measures": (
            "sc_ctrl_step as the controller runs it (freshness, FK + Jacobian, wrench compensation, contact "
            "forces, normal tracking, contact model, motion twist, force loop, DLS with one refinement step, "
            "limits, the JOINT_CMD encode and the 10-cycle reports), fed with the recorded frames of closed-loop runs against the simulator"
        ),
        "method": {
            "inputs": (
                "bench/record_loop.c ran the controller (config/*.conf) against the simulator (sim/, ODE) in "
                "one process over the loopback port, lockstep, and recorded every received frame and every "
                "step's output; bench/controller_step.c initialises a controller from the same configuration, "
                "replays the recording up to a 2000-cycle window in steady contact, snapshots the sc_ctrl "
                "struct, and replays the window in passes, restoring the snapshot before each pass; every "
                "step's frames are compared bit for bit with the recorded ones"
            ),
            "timing": (
                "each sc_ctrl_step timed alone with clock_gettime(CLOCK_MONOTONIC) (the cycle's sc_ctrl_rx "
                "calls before the first clock read, timed apart as rx); one process per code layout (the "
                "libraries moved by BENCH_PAD bytes) and round; median, p99, p99.9 (nearest rank) and max over "
                "all steps of all processes; the clock read is not subtracted; nothing pinned"
            ),
            "instructions": (
                "valgrind --tool=callgrind: the window's first steps (contiguous, so the CTRL_STATUS / "
                "CTRL_MODEL cycles are in proportion), one dump per step between CALLGRIND_ZERO_STATS and "
                "CALLGRIND_DUMP_STATS_AT, after warm-up dumps; a dump's total less the harness (bench_*); "
                "libm's sincos/atan2/round and libc's memset/memcpy included; fp_ops as summarize.py "
                "(the binary's own code: add/sub/mul/div/sqrt, FMA 2, packed per lane; libm not included)"
            ),
        },
    }
    for task in TASKS:
        samples: array = array("I")
        layout_medians: dict[str, list[float]] = defaultdict(list)
        run_medians: list[float] = []
        metas = []
        for meta_path in sorted(d.glob(f"time_r*_pad*_{task}.meta")):
            meta = read_kv(meta_path)
            raw = meta_path.with_suffix(".u32")
            one = array("I")
            with raw.open("rb") as f:
                one.frombytes(f.read())
            if not one:
                continue
            med = statistics.median(one)
            layout_medians[meta.get("layout_pad_bytes", "?")].append(med)
            run_medians.append(med)
            samples.extend(one)
            metas.append(meta)
        if not samples:
            out[task] = None
            continue
        s = sorted(samples)
        m0 = metas[0]
        entry: dict[str, Any] = {
            "task": TASK_MEANS[task],
            "scene": m0.get("scene"),
            "config": m0.get("config"),
            "median_ns": rnd(percentile(s, 50.0)),
            "p99_ns": rnd(percentile(s, 99.0)),
            "p999_ns": rnd(percentile(s, 99.9)),
            "max_ns": rnd(s[-1]),
            "min_ns": rnd(s[0]),
            "steps_timed": len(s),
            "processes": len(metas),
            "window_steps": int(m0.get("window_steps", 0)),
            "passes_per_process": int(m0.get("passes", 0)),
            "layout_medians_ns": {k: rnd(statistics.median(v)) for k, v in sorted(layout_medians.items(), key=lambda kv: int(kv[0]) if kv[0].isdigit() else 0)},
            "run_median_range_ns": [rnd(min(run_medians)), rnd(max(run_medians))],
            "rx_median_ns": rnd(statistics.median(float(m.get("rx_median_ns", "nan")) for m in metas)),
            "verified_steps": sum(int(m.get("verified_steps", 0)) for m in metas),
            "mismatches": sum(int(m.get("mismatches", 0)) for m in metas),
            "clock_overhead_ns": rnd(statistics.median(float(m.get("clock_overhead_ns", "nan")) for m in metas)),
            "sizeof_ctrl_bytes": int(m0.get("sizeof_ctrl", 0)),
        }
        recs = counts.get(f"ctrl_{task}")
        if recs:
            entry.update(count_stats(recs, with_fp=True))
            plain = [r for r in recs if r["tag"] == "frames1"]
            if plain:
                pc = [r["instructions"] for r in plain]
                entry["instructions_joint_cmd_only_steps"] = {
                    "min": min(pc), "median": summarize.num(statistics.median(pc)), "max": max(pc),
                    "spread": round((max(pc) - min(pc)) / statistics.median(pc), 4), "counted": len(pc),
                }
            rep = [r["instructions"] for r in recs if r["tag"] != "frames1"]
            if rep:
                entry["instructions_report_steps_median"] = summarize.num(statistics.median(rep))
        else:
            entry["instructions"] = None
            entry["spread"] = None
        out[task] = entry
    return out, None


# ---- peers --------------------------------------------------------------------


def peers(build: Path, step: dict[str, Any] | None) -> tuple[dict[str, Any] | None, str | None]:
    d = build / "peers"
    err = read_json(d / "error.json")
    if err is not None:
        return None, err.get("error", "peers not run")
    check = read_json(d / "check.json")
    timing = read_json(d / "time.json")
    if timing is None:
        return None, f"{d}/time.json is missing: run make bench-peers"
    meta = read_kv(d / "meta.txt", "=")
    counts: dict[str, Any] = {}
    if (d / "callgrind").exists():
        for name, recs in count_dumps(d / "callgrind", d / "bench_peers.dis", "bench_peers").items():
            # shared-library code is not in the disassembly: no fp ops for KDL,
            # nor for Pinocchio when it is linked (pinocchio_libs not empty)
            linked = name == "kdl_kinematics" or (name.startswith("pinocchio_") and bool(meta.get("pinocchio_libs")))
            counts[name] = count_stats(recs, with_fp=not linked)
    v = timing["variants"]
    for name in v:
        if name in counts:
            v[name]["instructions"] = counts[name]["instructions"]
            v[name]["fp_ops_median"] = (counts[name].get("fp_ops") or {}).get("total", {}).get("median")
            v[name]["calls_outside_binary_median"] = counts[name]["calls_outside_binary_median"]

    def ratio(a: float | None, b: float | None) -> float | None:
        return round(a / b, 3) if a is not None and b else None

    step2 = (step or {}).get("two_point") or {}
    step_ns = step2.get("median_ns")
    step_ins = (step2.get("instructions") or {}).get("median")

    def ins(name: str) -> float | None:
        return ((v.get(name) or {}).get("instructions") or {}).get("median")

    ratios = {
        "step_vs_eigen": {
            "what": "controller_step.two_point median (the whole sc_ctrl_step) / eigen_pipeline median",
            "time": ratio(step_ns, v["eigen_pipeline"]["median_ns"]),
            "instructions": ratio(step_ins, ins("eigen_pipeline")),
        },
        "pipeline_vs_eigen": {
            "what": "ours_pipeline / eigen_pipeline: the same nine stages (pipeline.h), ours through the core's C API",
            "time": ratio(v["ours_pipeline"]["median_ns"], v["eigen_pipeline"]["median_ns"]),
            "instructions": ratio(ins("ours_pipeline"), ins("eigen_pipeline")),
        },
        "kinematics_vs_kdl": {
            "what": "ours_kinematics (sc_kin_prepared_fk_jacobian + sc_kin_dls_factor + sc_kin_dls_solve) / kdl_kinematics (FK + Jacobian + wdls)",
            "time": ratio(v["ours_kinematics"]["median_ns"], v["kdl_kinematics"]["median_ns"]),
            "instructions": ratio(ins("ours_kinematics"), ins("kdl_kinematics")),
        },
        "fk_jacobian_vs_pinocchio": {
            "what": ("ours_fk_jacobian (sc_kin_prepared_fk_jacobian + the tool point) / pinocchio_fk_jacobian "
                     "(computeFrameJacobian WORLD + updateFramePlacement at the tool point frame)"),
            "time": ratio(v["ours_fk_jacobian"]["median_ns"], v["pinocchio_fk_jacobian"]["median_ns"]),
            "instructions": ratio(ins("ours_fk_jacobian"), ins("pinocchio_fk_jacobian")),
        },
        "kinematics_vs_pinocchio": {
            "what": "ours_kinematics / pinocchio_kinematics (Pinocchio's FK + frame Jacobian, then the Eigen peer's DLS)",
            "time": ratio(v["ours_kinematics"]["median_ns"], v["pinocchio_kinematics"]["median_ns"]),
            "instructions": ratio(ins("ours_kinematics"), ins("pinocchio_kinematics")),
        },
        "kinematics_vs_eigen": {
            "what": "ours_kinematics / eigen_kinematics (one FK pass that also yields the Jacobian, LLT)",
            "time": ratio(v["ours_kinematics"]["median_ns"], v["eigen_kinematics"]["median_ns"]),
            "instructions": ratio(ins("ours_kinematics"), ins("eigen_kinematics")),
        },
    }
    out = {
        "pipeline": (
            "one two-point CONTACT cycle (bench/peers/pipeline.h): FK, Jacobian, J qd, sensor/tool poses, "
            "gravity and bias compensation, wrench to base, contact points, contact forces by least squares in "
            "the metric (ColPivHouseholderQR in Eigen), J2 = [Roll Pitch Yaw Slide] from the seam geometry, "
            "force-controlled twists (least-norm), motion J2*rates (in span(J2): not projected), force loop, "
            "damped least squares with Cartesian and joint speed limits and one refinement step on the same "
            "factorisation"
        ),
        "kinematics": "FK + Jacobian + DLS of the cycle's commanded twist (pipeline steps 1 and 9)",
        "inputs": "the 2000 cycles of the two-point recording's window (bench/controller_step export)",
        "build": {
            "cxx": meta.get("cxx"), "cxxflags": meta.get("cxxflags"), "eigen": meta.get("eigen"),
            "kdl": meta.get("kdl"), "pinocchio": meta.get("pinocchio"),
            "pinocchio_defs": meta.get("pinocchio_defs"), "pinocchio_libs": meta.get("pinocchio_libs"),
            "note": ("C++ at -O2 -DNDEBUG (a release build), no -march (baseline x86-64, like the core); KDL is "
                     "Debian's liborocos-kdl shared library; the Eigen pipeline's own code and Eigen are header-only, "
                     "compiled into bench_peers; Pinocchio is PyPI's libpinocchio, its algorithms taken from "
                     "libpinocchio_default (pinocchio_libs) or compiled from its headers (make bench-peers BX_PIN_INST=0)"),
        },
        "kdl_ik": ("ChainIkSolverVel_wdls, task weight diag(1,1,1,L,L,L) on [v; w] at the tool point (our metric), "
                   "lambda = dls_damping, eps = 1e6 so that every singular value is damped as sc_kin_dls_solve does "
                   "(KDL's default eps only damps near singularities); CartToJnt then returns "
                   "E_CONVERGE_PINV_SINGULAR (+100) by construction"),
        "method": {
            "timing": (f"{timing.get('rounds')} rounds x {timing.get('calls_per_round')} calls per variant, "
                       "variants interleaved by round, each call timed alone (CLOCK_MONOTONIC, clock not "
                       "subtracted: " + str(timing.get("clock_overhead_ns")) + " ns); median and p99 over all calls"),
            "instructions": "callgrind, one dump per call on 64 of the inputs, after two warm-up dumps per variant",
        },
        "check": check,
        "variants": v,
        "ratios": ratios,
    }
    return out, None


# ---- limits -------------------------------------------------------------------


def limits(build: Path, step: dict[str, Any] | None) -> dict[str, Any]:
    peak = read_json(build / "fp_peak.json")
    bus = read_json(build / "busload.json")
    out: dict[str, Any] = {}
    two = (step or {}).get("two_point") or {}
    fp = two.get("fp_ops")
    med_ns = two.get("median_ns")
    flops = (fp or {}).get("total", {}).get("median")
    step_entry: dict[str, Any] = {
        "fp_ops_median": flops,
        "fp_ops": fp,
        "instructions_median": (two.get("instructions") or {}).get("median"),
        "libm_and_libc_calls_median": two.get("calls_outside_binary_median"),
        "how": ("callgrind --dump-instr=yes per step and objdump -d of the benchmark binary: every executed "
                "add/sub/mul/div/sqrt of the controller's, the protocol's and the core's own code (packed per "
                "lane, FMA 2); the libm calls (libm_and_libc_calls_median: sincos, atan2, round) are not in it"),
    }
    if peak and peak.get("supported"):
        gflops = peak["gflops_sse2_addmul"]["best"]
        ghz = peak["clock_ghz"]["best"]
        step_entry["cpu"] = peak
        step_entry["peak_used"] = {
            "gflops": gflops,
            "which": "measured: the best trial of independent scalar SSE2 addsd/mulsd (bench/fp_peak.c)",
            "why": ("the core and the controller are built for baseline x86-64 (-O2, no -march): scalar SSE2 "
                    "add and multiply are the only floating-point arithmetic they can issue, so that mix's "
                    "throughput is their peak; the clock is measured the same way (a dependent integer-add "
                    "chain, 1 cycle per add), since the reported MHz of a VM is not the running clock. For "
                    "comparison: nominal 2 flops/cycle at that clock, and scalar FMA (what -march=native could use)"),
            "nominal_2_per_cycle_gflops": round(2.0 * ghz, 3),
            "scalar_fma_gflops": (peak.get("gflops_scalar_fma") or {}).get("best"),
        }
        if flops and med_ns:
            at_peak_ns = flops / gflops
            step_entry["step_at_peak_ns"] = round(at_peak_ns, 1)
            step_entry["fraction_of_peak"] = round(at_peak_ns / med_ns, 4)
            step_entry["achieved_gflops"] = round(flops / med_ns, 3)
            step_entry["times_slower_than_peak"] = round(med_ns / at_peak_ns, 1)
            ins_med = (two.get("instructions") or {}).get("median")
            if ins_med:
                step_entry["instructions_per_cycle"] = round(ins_med / (med_ns * ghz), 2)
    else:
        step_entry["cpu"] = peak
    out["two_point_step"] = step_entry
    if bus:
        cpu_hz = 1e9 / two["p99_ns"] if two.get("p99_ns") else None
        out["bus"] = {
            "dbc": bus.get("dbc"),
            "bitrates": {"arbitration": bus["assumptions"]["arbitration_bitrate"],
                         "data": bus["assumptions"]["data_bitrate"]},
            "load_percent_at_1khz": round(bus["total_load_percent"], 2),
            "cyclic_load_percent": round(bus["cyclic_load_percent"], 2),
            "event_load_percent": round(bus["event_load_percent"], 2),
            "event_rates_hz": bus["assumptions"].get("event_rates_hz"),
            "max_cycle_hz_at_100_percent": round(bus["max_fastest_cycle_hz"]["100"], 1),
            "max_cycle_hz_at_40_percent": round(bus["max_fastest_cycle_hz"]["40"], 1),
            "how": "scripts/busload.py --json: bit-accurate worst-case CAN FD frames (stuffing) from the DBC",
            "frames": {f["name"]: {"bits": f["bits_total"], "time_us": round(f["time_us"], 1),
                                   "load_percent": round(f["load_percent"], 3)} for f in bus.get("frames", [])},
        }
        out["cycle_rate"] = {
            "bus_hz_at_40_percent": round(bus["max_fastest_cycle_hz"]["40"], 1),
            "bus_hz_at_100_percent": round(bus["max_fastest_cycle_hz"]["100"], 1),
            "cpu_hz_at_step_p99": round(cpu_hz, 0) if cpu_hz else None,
            "note": "the bus, not the step, bounds the cycle rate: one step at its p99 fits hundreds of times in a bus-limited period",
        }
    else:
        out["bus"] = None
    return out


# ---- simulation -----------------------------------------------------------------


def simulation(build: Path) -> dict[str, Any] | None:
    sim = read_json(build / "sim.json")
    if not sim:
        return None
    scenes = {s["scene"]: {"realtime_factor": s["realtime_factor"], "us_per_step": s["us_per_step"],
                           "steps": s["steps"], "late": s.get("late"), "contacts": s.get("contacts")}
              for s in sim.get("scenes", [])}
    return {
        "measures": ("seamctl-sim-bench: lockstep simulated seconds per wall second per scene, through the "
                     "loopback port with its scripted approach-and-press controller (sim/bench.c)"),
        "source": "build/bench/sim.json (make bench-sim)",
        "scenes": scenes,
        "min_realtime_factor": min(s["realtime_factor"] for s in scenes.values()) if scenes else None,
    }


# ---- targets and report ------------------------------------------------------------


def target(desc: str, limit: float, measured: float | None, le: bool = True, **extra: Any) -> dict[str, Any]:
    ok = None if measured is None else (measured <= limit if le else measured >= limit)
    t = {"description": desc, "limit": limit, "measured": measured, "pass": ok}
    t.update(extra)
    return t


def new_targets(res: dict[str, Any]) -> dict[str, Any]:
    step = res.get("controller_step") or {}
    two = step.get("two_point") or {}
    pr = (res.get("peers") or {}).get("ratios") or {}
    spreads = {t: (step.get(t) or {}).get("spread") for t in TASKS}
    known = [s for s in spreads.values() if s is not None]
    sim = res.get("simulation") or {}
    return {
        "controller_step_two_point_median_ns": target(
            "whole controller step (sc_ctrl_step) on the recorded two-point inputs: median <= 2 us",
            STEP_MEDIAN_LIMIT_NS, two.get("median_ns")),
        "controller_step_vs_eigen_ratio": target(
            "two-point controller step median / Eigen pipeline median <= 1.0 (faster than Eigen)",
            EIGEN_RATIO_LIMIT, (pr.get("step_vs_eigen") or {}).get("time")),
        "kinematics_vs_kdl_ratio": target(
            "FK + Jacobian + DLS, ours / KDL <= 0.2 (at least 5x faster)",
            KDL_RATIO_LIMIT, (pr.get("kinematics_vs_kdl") or {}).get("time")),
        "fk_jacobian_vs_pinocchio_ratio": target(
            "FK + frame Jacobian at the tool point, ours / Pinocchio <= 1.0 (issue 17 item 1)",
            PINOCCHIO_RATIO_LIMIT, (pr.get("fk_jacobian_vs_pinocchio") or {}).get("time")),
        "controller_step_two_point_fast_ns": target(
            "whole controller step on the recorded two-point inputs: median <= 700 ns (issue 17 item 2)",
            STEP_TWO_POINT_FAST_NS, two.get("median_ns")),
        "controller_step_three_point_fast_ns": target(
            "whole controller step on the recorded three-point inputs: median <= 1100 ns (issue 17 item 2)",
            STEP_THREE_POINT_FAST_NS, (step.get("three_point") or {}).get("median_ns")),
        "controller_step_vs_eigen_ratio_fast": target(
            "two-point controller step median / Eigen pipeline median <= 0.5 (issue 17 item 2)",
            EIGEN_RATIO_FAST_LIMIT, (pr.get("step_vs_eigen") or {}).get("time")),
        "controller_step_instruction_spread": target(
            "controller step: (max - min) / median of callgrind instructions per step across the recorded "
            "inputs <= 5 %, worst of the three tasks", STEP_SPREAD_LIMIT, max(known) if known else None,
            per_task=spreads),
        "simulation_realtime_factor": target(
            "lockstep simulation >= 10x real time in every scene (slowest scene)",
            SIM_REALTIME_LIMIT, sim.get("min_realtime_factor"), le=False),
    }


def fmt(x: Any, nd: int = 1) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}f}"
    return str(x)


def report(res: dict[str, Any], markdown: bool) -> str:
    lines: list[str] = []
    step = res.get("controller_step") or {}
    if markdown:
        lines += ["| task | median ns | p99 ns | p99.9 ns | max ns | steps timed | instructions min / median / max | spread | fp ops |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    else:
        lines.append(f"{'controller step':<14} {'median ns':>9} {'p99 ns':>8} {'p99.9 ns':>9} {'max ns':>10} {'steps':>7} "
                     f"{'instr min/med/max':>20} {'spread':>7} {'fp ops':>7}")
    for t in TASKS:
        e = step.get(t)
        if not e:
            continue
        ins = e.get("instructions") or {}
        ins_s = f"{ins.get('min', '-')} / {ins.get('median', '-')} / {ins.get('max', '-')}" if ins else "-"
        fp = ((e.get("fp_ops") or {}).get("total") or {}).get("median")
        cells = [t.replace("_", "-"), fmt(e["median_ns"]), fmt(e["p99_ns"]), fmt(e["p999_ns"]), fmt(e["max_ns"], 0),
                 str(e["steps_timed"]), ins_s, fmt(e.get("spread"), 4), fmt(fp)]
        if markdown:
            lines.append("| " + " | ".join(cells) + " |")
        else:
            lines.append(f"{cells[0]:<14} {cells[1]:>9} {cells[2]:>8} {cells[3]:>9} {cells[4]:>10} {cells[5]:>7} "
                         f"{cells[6]:>20} {cells[7]:>7} {cells[8]:>7}")
    p = res.get("peers")
    lines.append("")
    if p:
        if markdown:
            lines += ["| variant | median ns | p99 ns | instructions (median) | fp ops |", "|---|---:|---:|---:|---:|"]
        for name, v in p["variants"].items():
            ins = (v.get("instructions") or {}).get("median")
            if markdown:
                lines.append(f"| `{name}` | {fmt(v['median_ns'])} | {fmt(v['p99_ns'])} | {fmt(ins)} | {fmt(v.get('fp_ops_median'))} |")
            else:
                lines.append(f"peer {name:<22} median {v['median_ns']:>8.1f} ns  p99 {v['p99_ns']:>8.1f} ns  instructions {fmt(ins)}")
        lines.append("")
        if markdown:
            lines += ["| ratio | time | instructions |", "|---|---:|---:|"]
        for name, r in p["ratios"].items():
            if markdown:
                lines.append(f"| {name} ({r['what']}) | {fmt(r['time'], 3)} | {fmt(r['instructions'], 3)} |")
            else:
                lines.append(f"ratio {name:<24} time {fmt(r['time'], 3):>6}  instructions {fmt(r['instructions'], 3):>6}")
        chk = p.get("check") or {}
        lines.append(f"peers agree with ours: {chk.get('pass')} "
                     f"(tolerance {chk.get('tolerance')}, {chk.get('inputs')} recorded inputs, "
                     f"{chk.get('random_poses')} random poses)")
    else:
        lines.append(f"peers: not run ({res.get('peers_error')})")
    lim = res.get("limits") or {}
    two = lim.get("two_point_step") or {}
    lines.append("")
    lines.append(f"two-point step: {fmt(two.get('fp_ops_median'))} flops, {fmt(two.get('instructions_median'))} instructions; "
                 f"at the measured scalar peak ({fmt((two.get('peak_used') or {}).get('gflops'), 2)} GFLOP/s) "
                 f"{fmt(two.get('step_at_peak_ns'))} ns = {fmt(100 * two['fraction_of_peak'] if two.get('fraction_of_peak') else None, 1)} % "
                 f"of the median; IPC {fmt(two.get('instructions_per_cycle'), 2)}")
    bus = lim.get("bus") or {}
    if bus:
        lines.append(f"bus: {bus['load_percent_at_1khz']} % at 1 kHz; highest cycle rate {bus['max_cycle_hz_at_100_percent']} Hz "
                     f"(100 %), {bus['max_cycle_hz_at_40_percent']} Hz (40 %)")
    sim = res.get("simulation") or {}
    if sim:
        lines.append("simulation (x real time): " + ", ".join(f"{k} {v['realtime_factor']}" for k, v in sim["scenes"].items()))
    lines.append("")
    if markdown:
        lines += ["| target | limit | measured | result |", "|---|---|---:|---|"]
    for key in new_targets_keys():
        t = res["targets"].get(key)
        if t is None:
            continue
        verdict = {True: "PASS", False: "FAIL", None: "n/a"}[t["pass"]]
        if markdown:
            lines.append(f"| {key} | {t['limit']} | {fmt(t['measured'], 4)} | {verdict} |")
        else:
            lines.append(f"target {key:<38} {verdict:<5} measured {fmt(t['measured'], 4)} (limit {t['limit']})")
    return "\n".join(lines)


def new_targets_keys() -> list[str]:
    return ["controller_step_two_point_median_ns", "controller_step_vs_eigen_ratio", "kinematics_vs_kdl_ratio",
            "fk_jacobian_vs_pinocchio_ratio", "controller_step_two_point_fast_ns", "controller_step_three_point_fast_ns",
            "controller_step_vs_eigen_ratio_fast", "controller_step_instruction_spread", "simulation_realtime_factor"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Merge the extended benchmarks into results.json.")
    ap.add_argument("--build", type=Path, default=Path("build/bench"), help="the benchmark output directory")
    ap.add_argument("--out", type=Path, default=None, help="results.json to extend (default: BUILD/results.json)")
    ap.add_argument("--markdown", action="store_true", help="print the tables as Markdown (docs/performance.md)")
    args = ap.parse_args(argv)
    out = args.out or args.build / "results.json"
    res = read_json(out)
    if not isinstance(res, dict):
        print(f"merge: {out} is missing or unreadable: run make bench (bench/run.sh) for the core's part",
              file=sys.stderr)
        res = {"schema": 1}
    res.setdefault("targets", {})
    step, step_err = controller_step(args.build)
    res["controller_step"] = step
    if step_err:
        res["controller_step_error"] = step_err
    else:
        res.pop("controller_step_error", None)
    pe, pe_err = peers(args.build, step)
    res["peers"] = pe
    if pe_err:
        res["peers_error"] = pe_err
    else:
        res.pop("peers_error", None)
    res["limits"] = limits(args.build, step)
    res["simulation"] = simulation(args.build)
    res["targets"].update(new_targets(res))
    res["extended"] = {
        "generated": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "by": "bench/merge.py (make bench-merge)",
        "loadavg": Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else None,
    }
    out.write_text(json.dumps(res, indent=2) + "\n")
    print(report(res, args.markdown))
    print(f"\nbench-merge: extended {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
