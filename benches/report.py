#!/usr/bin/env python3
"""Collect criterion's estimates into benches/REPORT.md.

Run after `cargo bench -p rps3-benches` (or use `make bench`, which runs
both). Reads target/criterion/**/new/{benchmark,estimates}.json and writes a
table per benchmark group (median, its 95% interval, MAD), the Table 2.2
reproduction (both formulations measured in the same run) beside the
thesis's MATLAB seconds and VW/NE ratio, the headroom against a 1 ms servo
period, and the targets of the benchmark issue.
"""

from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
from typing import Dict, List, Tuple

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRITERION = os.path.join(ROOT, "target", "criterion")
OUT = os.path.join(ROOT, "benches", "REPORT.md")

def _thesis_2_2() -> Dict[str, Tuple[float, float]]:
    """Table 2.2's MATLAB seconds, from the core's study module (via rps3)."""
    try:
        from rps3 import _rps3
    except ImportError:  # rps3 not installed: the table is left out
        return {}
    table = next(t for t in _rps3._thesis_tables() if t["key"] == "2.2")
    return {k: tuple(v) for k, v in table["thesis"].items()}


THESIS_2_2 = _thesis_2_2()

TABLE_2_2_WHY = """Why the ratio is what it is (operation counts: `benches/instructions.sh`, rows
`virtual_work`, `newton_euler`, one call at trajectory 2, t = 0.5 s). Both start from the same leg
geometry (one rotation, three leg vectors, lengths and unit vectors) and end with the same 3×3 solve
against the length Jacobian (its adjugate: `kinematics::jacobian::solve_transposed`). Between them,
Newton-Euler (2.27)–(2.43) works per leg in 3-vectors: the leg's angular velocity and acceleration
from the platform motion, one moment balance of the two links about the universal joint for the
normal force (2.30)/(2.34), the upper link's axial force, then the platform's force and moment balance
— about 20 cross and dot products per leg. Virtual work (2.44)–(2.74) sums virtual powers over the
seven bodies through their Jacobians onto q̇; built as printed — the leg frame, the ball-joint
Jacobian and two 6×3 link Jacobians per leg (2.58)–(2.62), each link's wrench projected through its
6×3 transpose — that took 1.5× Newton-Euler's instructions (3845 against 2488 as first built). But
every row of (2.60)–(2.62) is a multiple of a row of the ball-joint Jacobian `ⁱJᵢ`, so a leg's two
projections are `ⁱJᵢᵀ c` with three scalars (9 products instead of 36), and the links' gyroscopic
terms `w × (I w)` vanish (transverse-isotropic links, no axial spin): the same sum, now {instructions} NE's
instructions and {time} its time. That is the thesis's side of 1 (its MATLAB VW/NE = 0.58), for a
reason of the same kind: virtual work is a few fixed projections, Newton-Euler a chain of balances
that each need the previous one. The two stay separate implementations (their agreement to 1e-12 is
a test; the compact projection is tested against the full 6×3 sums), so neither borrows the other's
shortcut."""

TARGETS = [  # (benchmark id, target in ns, label): issue 14's "at the limit" targets
    ("cycle/ccpm", 500.0, "full CCPM cycle ≤ 0.5 µs — second cycle after a reset, 10 ms step"),
    ("cycle_steady_1khz/ccpm", 500.0, "full CCPM cycle ≤ 0.5 µs — steady state of a 1 kHz servo"),
    ("dynamics/virtual_work", 250.0, "virtual-work inverse dynamics ≤ 0.25 µs"),
    ("dynamics/newton_euler", 250.0, "Newton-Euler inverse dynamics ≤ 0.25 µs"),
    ("dynamics/forward_dynamics", 600.0, "forward dynamics ≤ 0.6 µs"),
    ("kinematics/forward_kinematics_warm", 300.0, "warm forward kinematics ≤ 0.3 µs"),
    ("run_7s_1khz/ccpm_arx", 5e6, "7 s, 1 kHz simulation with (ARX) plant ≤ 5 ms"),
    ("run_7s_1khz/fc_ccpm_rigid", 15e6, "FC+CCPM 7 s at 1 kHz with the rigid plant ≤ 15 ms"),
]

#: A run with the true contour metric at most this many times one without
#: (run_7s_1khz: ccpm_arx_metrics against ccpm_arx).
METRIC_RATIO = 1.5


def load(run: str = "new") -> Dict[str, Tuple[float, float, float, float]]:
    """full_id -> (median, lower, upper, MAD) in ns, of criterion's latest run
    ("new") or of a saved baseline (`--save-baseline NAME`)."""
    out = {}
    for dirpath, _dirs, files in os.walk(CRITERION):
        if os.path.basename(dirpath) != run or "estimates.json" not in files:
            continue
        with open(os.path.join(dirpath, "benchmark.json")) as f:
            bench = json.load(f)
        with open(os.path.join(dirpath, "estimates.json")) as f:
            est = json.load(f)
        med = est["median"]
        out[bench["full_id"]] = (med["point_estimate"], med["confidence_interval"]["lower_bound"],
                                 med["confidence_interval"]["upper_bound"], est["median_abs_dev"]["point_estimate"])
    return out


def fmt(ns: float) -> str:
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.3f} µs"
    return f"{ns / 1e6:.3f} ms"


# The MCU budgets: (core, case, limit, what) — instructions unless stack.
FIRMWARE_TARGETS = [
    ("cortex-m4f", "f32/ccpm_second_cycle", 9000, "f32 CCPM cycle, second after a reset, Cortex-M4F"),
    ("cortex-m4f", "f32/ccpm_steady_1khz", 6000, "f32 CCPM cycle, steady state of a 1 kHz servo, Cortex-M4F"),
    ("cortex-m4f", "f32/forward_kinematics_warm", 3500, "f32 warm forward kinematics, Cortex-M4F"),
    ("cortex-m7", "f64/ccpm_second_cycle", 8132, "f64 CCPM cycle, Cortex-M7 (no regression)"),
]
# Stack budget of one f32 control cycle on the Cortex-M4F, bytes.
FIRMWARE_STACK = 4096
# x86 callgrind instructions of the CCPM cycle before the scalar became generic, and the allowed regression.
X86_CCPM_BEFORE, X86_REGRESSION = 4972, 1.05


def instruction_counts() -> Dict[str, int]:
    """benches/instructions.sh's table (target/instructions.md), by row."""
    path = os.path.join(ROOT, "target", "instructions.md")
    out: Dict[str, int] = {}
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                cells = [c.strip() for c in line.strip().strip("|").split("|")]
                if len(cells) >= 2 and cells[-1].isdigit():
                    out[cells[0]] = int(cells[-1])
    return out


def firmware_section() -> List[str]:
    """The emulated-MCU budgets from target/firmware/budgets.json (make firmware)."""
    path = os.path.join(ROOT, "target", "firmware", "budgets.json")
    if not os.path.exists(path):
        return []
    with open(path, encoding="utf-8") as f:
        runs = json.load(f)
    cores = list(runs)
    cases = list(dict.fromkeys(c for r in runs.values() for c in r["count"]))
    out = ["", "## On the servo MCU: instructions per call on QEMU's MPS2 boards (`make firmware`)", "",
           "Counted, not timed: QEMU models no cycles. Under `-icount shift=0` its virtual clock advances one "
           "nanosecond per executed instruction and SysTick counts that clock, calibrated on `asm::delay`'s "
           "loop of known length, so a count is instructions executed, whatever the host does; a real core "
           "takes more cycles than instructions (FPU latency, flash wait states). Cortex-M4F: `mps2-an386`, "
           "`-C target-cpu=cortex-m4` (single-precision FPU: f64 is software). Cortex-M7: `mps2-an500`, "
           "`-C target-cpu=cortex-m7` (FPv5 with double precision; the default `thumbv7em-none-eabihf` build "
           "runs f64 in software there too). Every result value matches the host's bit for bit. Stack: the "
           "deepest word a call wrote below its caller, on a painted stack. f32 computes its sines and "
           "cosines in f32 (`scalar::sin_cos_f32`): `libm`'s `sinf`/`cosf` work in f64 inside, software on "
           "a single-precision FPU.", "",
           "| call | " + " | ".join(f"{c} instructions | {c} stack (B)" for c in cores) + " |",
           "|---|" + "---|---|" * len(cores)]
    for case in cases:
        cells = []
        for c in cores:
            cells += [f"{runs[c]['count'].get(case, float('nan')):,.0f}".replace(",", " "),
                      f"{runs[c]['stack'].get(case, float('nan')):.0f}"]
        out.append(f"| {case} | " + " | ".join(cells) + " |")
    out += ["", "| binary | " + " | ".join(cores) + " |", "|---|" + "---|" * len(cores),
            "| `.text` of the measuring harness, B | " + " | ".join(str(runs[c]["text"]) for c in cores) + " |",
            "| `.text` of `panic_never` (every law and model, f32 and f64), B | "
            + " | ".join(str(runs[c]["text_calls"]) for c in cores) + " |",
            "", "| budget | measured | limit | met |", "|---|---|---|---|"]
    for core, case, limit, what in FIRMWARE_TARGETS:
        n = runs.get(core, {}).get("count", {}).get(case)
        if n is not None:
            num = lambda x: f"{x:,.0f}".replace(",", " ")
            out.append(f"| {what} | {num(n)} | {num(limit)} | {'yes' if n <= limit else 'no'} |")
    stack = max((v for k, v in runs.get("cortex-m4f", {}).get("stack", {}).items()
                 if k.startswith("f32/ccpm")), default=None)
    if stack is not None:
        out.append(f"| stack of one f32 control cycle (deepest of the CCPM cases), Cortex-M4F | {stack:.0f} B | "
                   f"{FIRMWARE_STACK} B | {'yes' if stack <= FIRMWARE_STACK else 'no'} |")
    n = instruction_counts().get("ccpm")
    if n is not None:
        limit = X86_CCPM_BEFORE * X86_REGRESSION
        out.append(f"| x86 CCPM cycle, callgrind (before: {X86_CCPM_BEFORE}) | {n} | {limit:.0f} | "
                   f"{'yes' if n <= limit else 'no'} |")
    out += ["", "The worst cases: forward kinematics at its cap (eight Newton steps, then the error), the "
            "cycle that latches a fault and the first safe-stop cycle are in the table above. No panic path "
            "survives in the per-cycle calls: `firmware/src/bin/panic_never.rs` runs every law and model in "
            "both precisions with opaque settings, and links on both cores only because its panic handler is "
            "never referenced (`panic-never`); `firmware/run.py --find-panics` lists the callers when it does "
            "not. No path survives, so there is none to argue unreachable. Beside the link proof, clippy's "
            "`indexing_slicing` is denied in `rps3-core` (per-leg loops iterate or destructure instead of "
            "indexing; the one `Index` impl, `Pose[i]`/`LegLengths[i]` for callers, panics past 2 by the "
            "trait's contract; the laws index it only inside their three-leg loops, where the link proof "
            "shows the check optimized away)."]
    return out


def main() -> int:
    data = load()
    if not data:
        print("no criterion results under target/criterion: run `cargo bench -p rps3-benches` first", file=sys.stderr)
        return 1
    try:
        cpu = subprocess.run(["sh", "-c", "grep -m1 'model name' /proc/cpuinfo | cut -d: -f2"],
                             capture_output=True, text=True).stdout.strip()
    except OSError:
        cpu = ""
    lines = ["# rps3 benchmark report", "",
             f"Criterion medians (95% interval of the median, median absolute deviation). Machine: "
             f"{cpu or platform.processor()} ({os.cpu_count()} cores, shared, noisy), {platform.system()}. "
             "Regenerate with `make bench`.", ""]
    groups: Dict[str, list] = {}
    for full_id in sorted(data):
        groups.setdefault(full_id.split("/")[0], []).append(full_id)
    for g, ids in groups.items():
        lines += [f"## {g}", "", "| benchmark | median | 95% interval | MAD | share of a 1 ms period |", "|---|---|---|---|---|"]
        for i in ids:
            med, lo, hi, mad = data[i]
            lines.append(f"| {i[len(g) + 1:]} | {fmt(med)} | {fmt(lo)} – {fmt(hi)} | {fmt(mad)} | {med / 1e6 * 100:.3g}% |")
        lines.append("")
    # Table 2.2
    lines += ["## Table 2.2 — Newton-Euler vs virtual work over trajectories 1–4", "",
              "Both formulations over each trajectory sampled every 10 ms (701 calls), in one benchmark group so "
              "the ratio is measured in the same run. The thesis timed MATLAB (seconds).", "",
              "| trajectory | NE (µs) | VW (µs) | VW/NE | thesis NE (s) | thesis VW (s) | thesis VW/NE |",
              "|---|---|---|---|---|---|---|"]
    ratios = []
    for t, (tne, tvw) in THESIS_2_2.items():
        ne = data.get(f"table_2_2/newton_euler/{t}")
        vw = data.get(f"table_2_2/virtual_work/{t}")
        if ne and vw:
            ratios.append(vw[0] / ne[0])
            lines.append(f"| {t} | {ne[0] / 1e3:.1f} | {vw[0] / 1e3:.1f} | {vw[0] / ne[0]:.2f} | {tne} | {tvw} | {tvw / tne:.2f} |")
    if ratios:
        lines += ["", f"Mean VW/NE here: {sum(ratios) / len(ratios):.2f}; thesis: 0.58 (MATLAB)."]
    counts = instruction_counts()
    vw_ne = (f"{counts['virtual_work'] / counts['newton_euler']:.2f}×"
             if "virtual_work" in counts and "newton_euler" in counts else "fewer than")
    time = f"{sum(ratios) / len(ratios):.2f}×" if ratios else "less than"
    lines += ["", TABLE_2_2_WHY.format(instructions=vw_ne, time=time)]
    rig, arx = data.get("rig_plant_step_10ms/rig"), data.get("rig_plant_step_10ms/arx")
    run_rig, run_arx = data.get("run_rig_7s_10ms/ccpm_thesis_rig"), data.get("run_rig_7s_10ms/ccpm_thesis_arx")
    metrics, bare = data.get("run_7s_1khz/ccpm_arx_metrics"), data.get("run_7s_1khz/ccpm_arx")
    if rig and arx and run_rig and run_arx:
        lines += ["", "## The rig plant (`rps3.rig`)", "",
                  f"One 10 ms period of `RigPlant::step` (the card's pulse train, ten 1 ms substeps of three "
                  f"delayed second-order drives) takes {fmt(rig[0])}, {rig[0] / arx[0]:.0f}× `ArxPlant::step` "
                  f"({fmt(arx[0])}). A whole rig run of `rps3.rig.predict` (trajectory 2, 7 s at 10 ms, the thesis's "
                  f"CCPM, into the IAE accumulator) takes {fmt(run_rig[0])}, {run_rig[0] / run_arx[0]:.2f}× the same "
                  f"run on the ARX legs: the plant's extra ~{(rig[0] - arx[0]) * 701 / 1e3:.0f} µs per run is small beside "
                  "the true contour metric (the true pose and its distance to the path), which every scenario run "
                  "computes each cycle"
                  + (f" (at 1 kHz a run with it takes {metrics[0] / bare[0]:.2f}× one without: run_7s_1khz "
                     "ccpm_arx_metrics against ccpm_arx)." if metrics and bare else ".")]
    plan = sorted((int(m.group(1)), m.group(2), v[0]) for k, v in data.items()
                  if (m := re.fullmatch(r"plan/blocks_(\d+)_(\w+)", k)))
    if plan:
        lines += ["", "## The planner's cost per block (`benches/planner.rs`)", "",
                  "`PlannedTrajectory::from_gcode` on trajectory 2 as G93 blocks of 0.01 s and on a program of "
                  "100 000 such blocks (1 000 s of motion, 1 ms samples: about a million, within the default "
                  "`max_samples` of 5 000 000): interpreting, look-ahead, sampling and every sample's checks; "
                  "jerk-limited, the search over the smoothing time (each rung a whole plan) too.", "",
                  "| program | plan | whole plan | per block |", "|---|---|---|---|"]
        for blocks, label, ns in plan:
            lines.append(f"| {blocks} blocks | {label.replace('_', '-')} | {fmt(ns)} | {fmt(ns / blocks)} |")
    profile = os.path.join(ROOT, "target", "profile.md")  # written by benches/profile.sh (make bench)
    if os.path.exists(profile):
        with open(profile, encoding="utf-8") as f:
            lines += [""] + f.read().rstrip("\n").split("\n")
    metric = os.path.join(ROOT, "target", "metric_profile.md")  # by benches/metric_profile.sh (make bench)
    if os.path.exists(metric):
        with open(metric, encoding="utf-8") as f:
            lines += [""] + f.read().rstrip("\n").split("\n")
    sweep = os.path.join(ROOT, "target", "sweep.md")  # written by benches/sweep.py (make bench)
    if os.path.exists(sweep):
        with open(sweep, encoding="utf-8") as f:
            lines += [""] + f.read().rstrip("\n").split("\n")
    lc = os.path.join(ROOT, "target", "linuxcnc.md")  # written by benches/linuxcnc.py (make bench)
    if os.path.exists(lc):
        with open(lc, encoding="utf-8") as f:
            lines += [""] + f.read().rstrip("\n").split("\n")
    lines += ["", "## Targets (medians on this machine; goals, not tests)", "", "| target | measured | met |", "|---|---|---|"]
    for bid, target, label in TARGETS:
        if bid in data:
            lines.append(f"| {label} | {fmt(data[bid][0])} | {'yes' if data[bid][0] <= target else 'no'} |")
    if metrics and bare:
        ratio = metrics[0] / bare[0]
        lines.append(f"| the true contour metric: run_7s_1khz ccpm_arx_metrics ≤ {METRIC_RATIO:g} × ccpm_arx "
                     f"| {ratio:.3f} × | {'yes' if ratio <= METRIC_RATIO else 'no'} |")
    cyc = [(k, v[0]) for k, v in data.items() if k.startswith("cycle/")]
    if cyc:
        worst = max(cyc, key=lambda kv: kv[1])
        lines += ["", f"Headroom against a 1 ms servo period: the slowest control cycle ({worst[0]}, {fmt(worst[1])}) "
                  f"uses {worst[1] / 1e6 * 100:.2g}% of it."]
    baseline = os.environ.get("RPS3_BASELINE")
    if baseline:
        old = load(baseline)
        ids = [k for k in sorted(data) if k in old and k.startswith(("cycle/", "run_7s_1khz/"))]
        if ids:
            lines += ["", f"## Against baseline `{baseline}` (measured in the same session, one run after the other)",
                      "", "| benchmark | baseline median | this median | ratio |", "|---|---|---|---|"]
            for k in ids:
                lines.append(f"| {k} | {fmt(old[k][0])} | {fmt(data[k][0])} | {data[k][0] / old[k][0]:.3f} |")
    pairs = [p.split(":") for p in os.environ.get("RPS3_PAIRS", "").split(",") if ":" in p]
    if pairs:
        runs = [(load(a), load(b)) for a, b in pairs]
        ids = sorted({k for old, new in runs for k in new if k in old and k.startswith("cycle/")})
        head = " | ".join(f"{b}/{a}" for a, b in pairs)
        lines += ["", "## Cycle benchmarks, baseline and this tree run alternately",
                  "", "Each pair: the baseline's `cycle/` group then this tree's, one after the other on the same "
                  "machine; the ratio is this median over the baseline median. On a shared machine single runs "
                  "differ by ±20%; the instruction counts below are the noise-free comparison.", "",
                  f"| benchmark | {head} | best this / best baseline |", "|---|" + "---|" * (len(pairs) + 1)]
        for k in ids:
            ratios = [new[k][0] / old[k][0] for old, new in runs if k in old and k in new]
            best = min(new[k][0] for _, new in runs if k in new) / min(old[k][0] for old, _ in runs if k in old)
            lines.append(f"| {k} | " + " | ".join(f"{r:.3f}" for r in ratios) + f" | {best:.3f} |")
    instructions = os.path.join(ROOT, "target", "instructions.md")
    if os.path.exists(instructions):
        with open(instructions, encoding="utf-8") as f:
            table = f.read().strip()
        lines += ["", "## Instructions per control cycle (callgrind, `benches/instructions.sh`)", "",
                  "Counted, not timed: the same binary and input give the same count whatever else the machine "
                  "runs. The cycle is the second one after a reset (the estimator has no rate yet, so the "
                  "constant-velocity warm start cannot act here; in a 1 kHz run it saves one Newton step in "
                  "98.7 % of cycles). With a baseline column: `benches/instructions.sh BIN BASELINE_BIN`, "
                  "the baseline built from another commit.", "", table]
    lines += firmware_section()
    with open(OUT, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
