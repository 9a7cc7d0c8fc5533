"""The reproduced simulation study of the thesis: ``rps3 report --out DIR``.

Writes ``DIR/report.md`` (every table with the thesis's numbers beside ours
and the CCPM/CCS ratios), ``DIR/tables.json``, PNG figures and one MCAP log
per run. Units in the tables are the thesis's: mm for z and legs, rad for
alpha and beta.
"""

from __future__ import annotations

import inspect
import json
import os
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _rps3
from ._io import write_text
from .machine import Machine
from .simulation import Run, preset, simulate
from .trajectory import trajectory

__all__ = ["run_report", "THESIS"]

COLUMNS = ["tracking_z", "tracking_ab", "contour_z", "contour_ab", "leg_position", "leg_contour"]
HEADERS = ["track z (mm)", "track α+β (rad)", "contour z (mm)", "contour α+β (rad)", "legs (mm)", "leg contour (mm)"]
#: The study's control period T, s: ``rps3.simulate``'s default.
_DT: float = inspect.signature(simulate).parameters["dt"].default
#: The true contour error beside the thesis's estimate: distance of the true
#: pose from the reference path (not a thesis column).
PATH_COLUMNS = ["path_distance_z", "path_distance_ab"]
PATH_HEADERS = ["**path z (mm)**", "**path α+β (rad)**"]

#: The study's tables as the core defines them (runs, options, printed values).
_TABLES: Dict[str, Dict[str, Any]] = {t["key"]: t for t in _rps3._thesis_tables()}

#: The thesis's printed numbers (IAE in mm and rad; Table 2.2 in MATLAB seconds),
#: from ``rps3_sim::study``.
THESIS: Dict[str, Dict[str, Any]] = {k: dict(t["thesis"]) for k, t in _TABLES.items()}


def _options(key: str) -> Dict[str, Any]:
    """The options of a table's runs, as ``simulate`` keyword arguments."""
    return dict(_TABLES[key].get("options", {}))


def _fmt(x: Optional[float]) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "—"
    if x == 0:
        return "0"
    return f"{x:.4g}"


def _ratio(a: float, b: float) -> Optional[float]:
    return a / b if b not in (0, 0.0) else None


class _Study:
    def __init__(self, out: str, progress: Callable[[str], None], mcap: bool) -> None:
        self.out = out
        self.progress = progress
        self.mcap = mcap
        self.md: List[str] = []
        self.tables: Dict[str, Dict[str, Any]] = {}
        self.files: List[str] = []
        self.machine = Machine.thesis()
        os.makedirs(os.path.join(out, "figures"), exist_ok=True)
        if mcap:
            os.makedirs(os.path.join(out, "mcap"), exist_ok=True)

    def sim(self, table: str, traj: Any, controller: str, figures: bool = True, **options: Any) -> Run:
        tname = traj if isinstance(traj, str) else traj.name
        tag = f"{table}_{tname}_{controller}".replace(".", "_")
        if options.get("gains"):
            tag += "_" + "_".join(f"{k}{v:g}" for k, v in options["gains"].items())
        if self.mcap:
            path = os.path.join(self.out, "mcap", f"{tag}.mcap")
            options["mcap"] = path
            options["metadata"] = {"table": table}
            self.files.append(path)
        t0 = time.perf_counter()
        run = simulate(traj, controller, **options)
        self.progress(f"  table {table}: {tname} / {controller} ({len(run)} cycles, {time.perf_counter() - t0:.2f} s)"
                      + ("" if run.fault is None else f" — FAULT: {run.fault['message']}"))
        if figures:
            from . import plots

            for kind, fn in (("path", plots.plot_path), ("errors", plots.plot_errors), ("legs", plots.plot_legs)):
                p = os.path.join(self.out, "figures", f"{tag}_{kind}.png")
                fn(run, path=p)
                self.files.append(p)
        return run

    def contour_table(self, key: str, title: str, traj: str, controllers: Sequence[str], note: str,
                      figures: bool = True, **options: Any) -> Dict[str, Run]:
        self.progress(f"Table {key}: {title}")
        runs = {c: self.sim(key, traj, c, figures=figures, **options) for c in controllers}
        thesis = THESIS.get(key, {})
        ncol = len(next(iter(thesis.values()))) if thesis else len(COLUMNS)
        cols, heads = COLUMNS[:ncol] + PATH_COLUMNS, HEADERS[:ncol] + PATH_HEADERS
        self.md.append(f"\n## Table {key} — {title}\n\n{note}\n")
        self.md.append("| controller | source | " + " | ".join(heads) + " |")
        self.md.append("|---|---|" + "---|" * len(heads))
        entry: Dict[str, Any] = {}
        for c, run in runs.items():
            iae = run.iae("thesis")
            entry[c] = {k: iae[k] for k in iae}
            entry[c]["fault"] = None if run.fault is None else run.fault["message"]
            entry[c]["gains"] = {k: v for k, v in preset(traj, c).items()}
            self.md.append(f"| {c} | ours | " + " | ".join(_fmt(iae[k]) for k in cols) + " |")
            if c in thesis:
                self.md.append(f"| {c} | thesis | " + " | ".join(_fmt(v) for v in thesis[c]) + " | — | — |")
        pairs = [(a, b) for a, b in (("ccpm", "ccs"), ("ccpm_thesis", "ccs"), ("fc_ccpm", "fc_ccs"), ("fc_ccpm_thesis", "fc_ccs_thesis"))
                 if a in runs and b in runs]
        for a, b in pairs:
            ours = [_ratio(entry[a][k], entry[b][k]) for k in cols]
            self.md.append(f"| {a}/{b} | ours | " + " | ".join(_fmt(r) for r in ours) + " |")
            entry[f"{a}/{b}"] = dict(zip(cols, ours))
            if a in thesis and b in thesis:
                th = [_ratio(x, y) for x, y in zip(thesis[a], thesis[b])]
                self.md.append(f"| {a}/{b} | thesis | " + " | ".join(_fmt(r) for r in th) + " | — | — |")
                entry[f"{a}/{b} (thesis)"] = dict(zip(cols, th))
        faulted = {c: run.fault for c, run in runs.items() if run.fault is not None}
        if faulted:
            self.md.append("\nRuns that faulted (metrics over the cycles before): " + "; ".join(
                f"{c}: {f['message']} at {f['time']:.2f} s" for c, f in faulted.items()) + ".")
        self.tables[key] = entry
        return runs

    def force_readings(self) -> None:
        """Tables 3.8/3.10: which reading of §3.5–3.6 reproduces the thesis's
        FC+CCS numbers. Each candidate is one change to the law as (3.45) writes
        it, run on both trajectories; cells are ours / thesis."""
        self.progress("Force-control readings (Tables 3.8/3.10)")
        g38, g310 = preset("trajectory2", "fc_ccs"), preset("trajectory4", "fc_ccs")
        scale = lambda g, keys, f: {k: (v * f if k in keys else v) for k, v in g.items()}
        candidates = [
            ("(3.45) as written, motor drive (`fc_ccs`)", {}, {}),
            ("(3.45), ideal drive (force = command)", {"drive": "ideal"}, {}),
            ("(3.45), one integrator step per period", {"max_step": 0.01}, {}),
            (f"(3.45), K_p, K_v read per mm (×{1e-3:g} in SI)", {}, {"pd": 1e-3}),
            (f"(3.45), K_p, K_v ×{0.1:g}", {}, {"pd": 0.1}),
            (f"(3.45), contour PI read per mm (×{1e3:g} in SI)", {}, {"contour": 1e3}),
            ("no l̇_d, l̈_d feed-forward, motor drive (`fc_ccs_thesis`)", {"feedforward": False}, {}),
            ("no l̇_d, l̈_d feed-forward, ideal drive", {"feedforward": False, "drive": "ideal"}, {}),
        ]
        cols = ["tracking_z", "tracking_ab", "contour_ab"]
        self.md.append("\n## Tables 3.8/3.10 — which reading of the force-control chapter reproduces them\n")
        # The no-feed-forward loop K_p/(s² + K_v s + K_p): its phase lag on
        # trajectory 2's tilt circle, and its ramp lag ż·K_v/K_p on trajectory 4's z.
        t2, t4 = trajectory("trajectory2"), trajectory("trajectory4")
        circle, ramp = t2.sample(t2.times(1e-3)), t4.sample(t4.times(1e-3))
        omega = float(np.abs(circle.qd[:, 1]).max() / np.abs(circle.q[:, 1]).max())
        phase = float(np.arctan2(g38["kv"] * omega, g38["kp"] - omega ** 2))
        ramp_lag = float(np.abs(ramp.qd[:, 0]).max()) * g310["kv"] / g310["kp"]
        printed_z = {k: dict(zip(COLUMNS, THESIS[k]["fc_ccs"]))["tracking_z"] for k in ("3.8", "3.10")}
        self.md.append("FC+CCS, each candidate one change to the law as (3.45) writes it (Table 3.7/3.9 gains, "
                       "the tables' plant otherwise). Cells: ours / thesis, the IAE ratio — one is a reproduction. "
                       "The α, β columns come out when the PD acts on the measured leg rate alone (neither "
                       "l̇_d nor l̈_d fed forward: the loop is then K_p/(s² + K_v s + K_p), "
                       f"{phase:.2f} rad of phase lag on trajectory 2's tilt circle at ω = {omega:.3f} rad/s); "
                       "`fc_ccs_thesis`/`fc_ccpm_thesis` keep that reading. No candidate "
                       "gives the z columns: on trajectory 2 z stands still and every reading leaves a fraction of "
                       f"the thesis's {printed_z['3.8']:g} mm; on trajectory 4 the no-feed-forward reading's ramp lag "
                       f"is ż·K_v/K_p = {ramp_lag * 1e3:.2f} mm (thesis {printed_z['3.10']:g} mm). A faulted run (the "
                       "leg force limit, or an unstable loop) shows “fault”.\n")
        self.md.append("| reading | " + " | ".join(f"{t} {c}" for t in ("3.8", "3.10") for c in ("track z", "track α+β", "contour α+β")) + " |")
        self.md.append("|---|" + "---|" * 6)
        entry: Dict[str, Any] = {}
        for label, opts, gscale in candidates:
            cells: List[Optional[float]] = []
            for traj, key, g in (("trajectory2", "3.8", g38), ("trajectory4", "3.10", g310)):
                gains = dict(g)
                if "pd" in gscale:
                    gains = scale(gains, {"kp", "kv"}, gscale["pd"])
                if "contour" in gscale:
                    gains = scale(gains, {"contour_kp", "contour_ki"}, gscale["contour"])
                run = simulate(traj, "fc_ccs", gains=gains, **{**_options(key), **opts})
                iae = run.iae("thesis")
                printed = dict(zip(COLUMNS, THESIS[key]["fc_ccs"]))
                cells += [None if run.fault else _ratio(iae[c], printed[c]) for c in cols]
            entry[label] = dict(zip([f"{t}:{c}" for t in ("3.8", "3.10") for c in cols], cells))
            self.md.append(f"| {label} | " + " | ".join("fault" if x is None else _fmt(x) for x in cells) + " |")
        self.tables["force_readings"] = entry

    def ablation(self) -> None:
        """From the thesis's CCPM to this project's, one switch at a time, judged
        on the true distance to the path (CCPM/CCS ratio of path α+β IAE)."""
        self.progress("Ablation: ccpm_thesis → ccpm")
        variants = [
            ("ccpm_thesis: leg-space Euler, Jacobian (2.20), no projection", "ccpm_thesis", {}),
            ("+ exact Jacobian", "ccpm", dict(precompensation="leg_euler", jacobian="exact", projection=False)),
            ("+ pose-space integration", "ccpm", dict(precompensation="pose", projection=False)),
            ("+ normal projection (= ccpm)", "ccpm", {}),
            ("ccpm_thesis + normal projection only", "ccpm", dict(precompensation="leg_euler", jacobian="thesis",
                                                                  projection=True)),
            ("ccpm, V̄ from the reference rate alone (beyond the thesis)", "ccpm",
             dict(contour_direction="reference")),
            ("ccs, V̄ from the reference rate alone (vs ccs with the thesis's)", "ccs",
             dict(contour_direction="reference")),
            ("ccpm, geometric contour error (to the nearest path point; beyond the thesis)", "ccpm",
             dict(contour_direction="geometric")),
            ("ccs, geometric contour error (vs ccs with the thesis's estimate)", "ccs",
             dict(contour_direction="geometric")),
        ]
        trajs = [("trajectory2", "3.2"), ("trajectory4", "3.4"), ("corner", "3.6")]
        dts = (0.01, 0.001)
        ccs = {(t, dt): simulate(t, "ccs", dt=dt).iae()["path_distance_ab"] for t, _ in trajs for dt in dts}
        self.md.append("\n## Ablation — what each change to the thesis's CCPM buys\n")
        self.md.append("CCPM/CCS ratio of the true contour error (mean distance of the true (α, β) from the path), "
                       "same gains (Tables 3.1/3.3/3.5), ARX legs, ideal sensor. Each row changes one thing from the "
                       "row above; the last row switches on only the projection in the thesis's version.\n")
        head = " | ".join(f"{t} T={dt * 1e3:g} ms" for dt in dts for t, _ in trajs)
        self.md.append(f"| variant | {head} |")
        self.md.append("|---|" + "---|" * (len(trajs) * len(dts)))
        entry: Dict[str, Any] = {}
        for label, controller, options in variants:
            cells, row = [], {}
            for dt in dts:
                for t, _ in trajs:
                    r = simulate(t, controller, dt=dt, **options).iae()["path_distance_ab"] / ccs[(t, dt)]
                    row[f"{t}@{dt:g}"] = r
                    cells.append(_fmt(r))
            entry[label] = row
            self.md.append(f"| {label} | " + " | ".join(cells) + " |")
        th = [_ratio(THESIS[k]["ccpm"][3], THESIS[k]["ccs"][3]) for _, k in trajs]
        self.md.append(f"| thesis (its estimate (3.13), T = {dts[0] * 1e3:g} ms) | " + " | ".join(_fmt(x) for x in th)
                       + " | — | — | — |")
        # How far the first two switches move the ratios (relative, every cell).
        steps = [label for label, _, _ in variants[:3]]
        moved = max(abs(entry[b][k] / entry[a][k] - 1) for a, b in zip(steps, steps[1:]) for k in entry[a])
        self.md.append("\nThe projection is what buys CCPM its gain on curved paths; the exact Jacobian and the "
                       f"pose-space integration each change the ratios by at most {moved:.1%}. Taking V̄ from the reference rate "
                       "alone (no lag, no noise) makes things worse, not better: the actual point lags the "
                       "reference along the path, and the thesis's average (Ṗ_a + Ṗ_d) points along the chord "
                       "between them — the direction of that lag — while the reference tangent reads part of the "
                       "lag as contour error.\n")
        g = entry["ccpm, geometric contour error (to the nearest path point; beyond the thesis)"]
        b = entry["+ normal projection (= ccpm)"]
        self.md.append("The geometric contour error (the controller's estimated pose measured against the path, "
                       "`contour_direction='geometric'`) removes the half-period lag of the backward-difference "
                       f"estimate: at T = {dts[0] * 1e3:g} ms CCPM/CCS goes from "
                       + ", ".join(f"{_fmt(b[f'{t}@{dts[0]:g}'])} to {_fmt(g[f'{t}@{dts[0]:g}'])} ({t})" for t, _ in trajs)
                       + f"; at T = {dts[1] * 1e3:g} ms, where estimate and geometry agree, from "
                       + ", ".join(f"{_fmt(b[f'{t}@{dts[1]:g}'])} to {_fmt(g[f'{t}@{dts[1]:g}'])}" for t, _ in trajs)
                       + ". It costs a nearest-point search of the path each cycle.\n")
        self.tables["ablation"] = entry

    def planner(self, fast: float = 50.0) -> None:
        """The planner on short G93 blocks: the programmed time against the
        planned one (jerk-limited), with the feed beyond the limits the
        planned time against the time-optimal bound (jerk-limited and
        trapezoids), single moves against ruckig's jerk-limited optimum, and
        the limits measured from the samples."""
        import re

        import numpy as np

        from . import plots
        from .planning import TOPPRA_TOLERANCE, ruckig_time, sampled_limits, toppra_time
        from .trajectory import Trajectory

        self.progress("Planner: trajectories as short G93 blocks")
        ref = trajectory("trajectory2")
        machine = Machine.thesis()
        exact = Machine.thesis(model="exact")
        mo = machine.motion
        self.md.append("\n## The planner — trajectories as short G-code blocks\n")
        # The jerk-limited start from rest to the feed and the stop: 2·√(v/j)
        # per end at the fastest tilt rate of the programmed trajectory.
        sample, slack, block = 1e-3, 0.01, 0.05  # s; the allowance's share of the programmed time; s
        rate = float(np.abs(ref.sample(ref.times(sample)).qd[:, 1:]).max())
        allowance = 2 * 2 * np.sqrt(rate / mo["tilt_jerk"])
        self.md.append(
            f"`rps3 gcode trajectory2` writes trajectory 2 ({ref.duration:g} s) as G93 inverse-time blocks with "
            "`G64 P0.01`, planned back from its start with the thesis machine's limits (`[motion]`: speed, "
            "acceleration and jerk of the legs and the pose coordinates) and its jerk limit (the default), through "
            "the exact model (as everything in this section). "
            f"The shares are the worst |value| / limit over the {sample * 1e3:g} ms samples, from their differences "
            "alone (legs through the exact inverse kinematics; `rps3 plan` measures any program so). The allowance "
            f"is {slack:.0%} of the programmed time plus what a jerk-limited start and stop cost, `2·√(v/j)` per end at the "
            f"trajectory's fastest tilt rate v = {rate:.3f} rad/s and the tilt jerk limit j = "
            f"{mo['tilt_jerk']:g} rad/s³.\n")
        self.md.append("| block (s) | blocks | planned (s) | programmed (s) | allowed (s) | pose accel | pose jerk | "
                       "leg accel | leg jerk |")
        self.md.append("|---|---|---|---|---|---|---|---|---|")
        rows: Dict[str, Any] = {}
        start = tuple(ref.sample(0.0).q)
        for step in (0.1, 0.05, 0.01):
            text = ref.to_gcode(step=step)
            planned = Trajectory.from_gcode(text, machine=exact, start=start, name=f"trajectory2 {step} s")
            w = sampled_limits(planned, exact, dt=sample)["ratio"]
            allowed = (1 + slack) * ref.duration + allowance
            rows[f"{step:g}"] = {"blocks": text.count("G1 "), "planned": planned.duration,
                                 "programmed": ref.duration, "allowed": allowed, **w}
            self.md.append(f"| {step:g} | {text.count('G1 ')} | {planned.duration:.3f} | {ref.duration:.3f} | "
                           f"{allowed:.3f} | {w['pose_acceleration']:.2f} | {w['pose_jerk']:.2f} | "
                           f"{w['legs_acceleration']:.2f} | {w['legs_jerk']:.2f} |")
        over = [100 * (r["planned"] / r["programmed"] - 1) for r in rows.values()]
        self.md.append(f"\nAt the programmed feed the chain takes {min(over):.2f}–{max(over):.2f} % more than "
                       "programmed, starting from and stopping at rest, within the allowance whatever the blocks' "
                       "length: the look-ahead carries the feed across the junctions.\n")
        self.md.append(
            f"Limit-bound: the {block:g} s blocks of trajectories 2 and 4 and the corner, every block at {fast:g}× its "
            "feed, beyond what the limits allow, so the limits alone set the time. TOPP-RA is the time-optimal "
            "time along each plan's own path under the same speed and acceleration limits of the pose "
            "coordinates and the legs, without a jerk limit (`rps3.planning.toppra_time`, its grid doubled until "
            f"the time moves under {TOPPRA_TOLERANCE:.1%}): a bound no plan beats. Figure: `figures/planner_limits.png` "
            "(trajectory 2, jerk-limited).\n")
        self.md.append("| trajectory | plan | planned (s) | TOPP-RA (s) | ratio | pose jerk | leg jerk |")
        self.md.append("|---|---|---|---|---|---|---|")
        fast_rows: Dict[str, Any] = {}
        for name in ("trajectory2", "trajectory4", "corner"):
            base = trajectory(name)
            text = re.sub(r"F([0-9.]+)", lambda m: f"F{float(m.group(1)) * fast:.6f}", base.to_gcode(step=block))
            for jerk in (True, False):
                planned = Trajectory.from_gcode(text, machine=exact, start=tuple(base.sample(0.0).q),
                                                jerk_limit=jerk, name=f"{name} x{fast:g}")
                measured = sampled_limits(planned, exact, dt=sample)
                optimal = toppra_time(planned, exact, dt=sample)
                w = measured["ratio"]
                label = "jerk-limited" if jerk else "trapezoids"
                fast_rows[f"{name} {label}"] = {"planned": planned.duration, "toppra": optimal,
                                                "ratio": planned.duration / optimal, **w}
                self.md.append(f"| {name} | {label} | {planned.duration:.3f} | {optimal:.3f} | "
                               f"{planned.duration / optimal:.3f} | {w['pose_jerk']:.2f} | {w['legs_jerk']:.1f} |")
                if jerk and name == "trajectory2":
                    fig = os.path.join(self.out, "figures", "planner_limits.png")
                    plots.plot_plan_limits(measured, fig)
                    self.files.append(fig)
        trap = [r["ratio"] for k, r in fast_rows.items() if k.endswith("trapezoids")]
        jerky = [r["ratio"] for k, r in fast_rows.items() if k.endswith("jerk-limited")]
        self.md.append(f"\nWithout the jerk limit (`jerk_limit=False`: trapezoids) the look-ahead takes "
                       f"{min(trap):.3f}–{max(trap):.3f}× TOPP-RA's time, with jerk far beyond the limits (the "
                       f"last column). Jerk-limited it takes {min(jerky):.2f}–{max(jerky):.2f}× the jerk-free "
                       "bound: every reversal of acceleration is spread over the smoothing time instead of "
                       "taken at once, which the bound does not pay.\n")
        self.md.append("Single rest-to-rest moves where the pose limits bind, against ruckig's time-optimal "
                       "jerk-limited profile on the same straight line under the same speed, acceleration and jerk "
                       "limits (`rps3.planning.ruckig_time`, phase-synchronized):\n")
        self.md.append("| move | planned (s) | ruckig (s) | ratio |")
        self.md.append("|---|---|---|---|")
        single: Dict[str, Any] = {}
        for z_mm, b_deg in ((275, 0), (290, 0), (270, 2), (270, 5)):
            planned = Trajectory.from_gcode(f"G21 G90 G94 G61\nG1 Z{z_mm} B{b_deg} F100000\nM2\n", machine=exact)
            optimal = ruckig_time([0.27, 0.0, 0.0], [z_mm * 1e-3, 0.0, np.radians(b_deg)], exact,
                                  jerk=[mo["z_jerk"], mo["tilt_jerk"], mo["tilt_jerk"]])
            label = f"Z{z_mm} B{b_deg}"
            single[label] = {"planned": planned.duration, "ruckig": optimal, "ratio": planned.duration / optimal}
            self.md.append(f"| `G1 {label}` from Z270 | {planned.duration:.3f} | {optimal:.3f} | "
                           f"{planned.duration / optimal:.3f} |")
        ratios = [r["ratio"] for r in single.values()]
        self.md.append(f"\nThe planner's moves take {min(ratios):.3f}–{max(ratios):.3f}× ruckig's time (on its "
                       "sample grid; its S-curve is a trapezoid smoothed over the acceleration-over-jerk time, which is "
                       "the same profile).\n")
        self.tables["planner"] = {**rows, "limit_bound": fast_rows, "single_moves": single}

    def gcode(self) -> None:
        """A small engraving-like program in A/B with Z moves, planned under
        the machine's limits and run through CCPM."""
        from . import plots
        from .trajectory import Trajectory

        self.progress("G-code: an engraving-like program through CCPM")
        program = "\n".join([
            "%", "(rps3 report: a letter-like path in A/B with Z plunges)", "G21 G90 G94 G64 P0.02",
            "G0 Z270 A-6 B-6", "G1 Z266 F120 (plunge)", "G1 A-6 B6 F6000", "A0 B2", "A6 B6", "A6 B-6",
            "G61 A0 B-2 (exact stop corner)", "G64 P0.02 A-6 B-6", "G4 P0.2", "G1 Z270 F240 (lift)",
            "G0 A0 B0", "M2", "%",
        ])
        path = os.path.join(self.out, "engraving.ngc")
        write_text(path, program + "\n")
        self.files.append(path)
        traj = Trajectory.from_gcode(program, name="engraving")
        t = traj.times(0.002)
        s = traj.sample(t)
        rates = np.einsum("nij,nj->ni", self.machine.jacobian(s.q), s.qd)
        limit = self.machine.motion["leg_speed"]
        fig = os.path.join(self.out, "figures", "gcode_leg_speeds.png")
        plots.plot_leg_speeds(t, rates, limit, path=fig, title="engraving.ngc — planned leg speeds")
        self.files.append(fig)
        run = self.sim("gcode", traj, "ccpm", figures=False, preset="trajectory2")
        iae = run.iae("thesis")
        self.md.append("\n## G-code — an engraving-like program through CCPM\n")
        tool = inspect.signature(Trajectory.from_gcode).parameters["tool_length"].default
        self.md.append("`engraving.ngc` (in this folder): Z plunges, and A/B strokes at a feed faster than the tilt and "
                       "leg limits allow (the planner slows them), blended within the program's `G64 P` tolerance "
                       f"(mm at the tool point {tool:g} m below the platform), one `G61` "
                       "corner, a dwell. Planned by `rps3.Trajectory.from_gcode` under the machine's limits; "
                       "figure `figures/gcode_leg_speeds.png` shows the planned leg speeds against the drive "
                       "limit (speeds from the exact Jacobian on the planned samples, not from the planner). These "
                       "strokes are short: the acceleration limits (a share of the leg's "
                       f"{self.machine.motion['leg_acceleration']:g} m/s², kept so two "
                       "blended moves add up within it) bound them as triangles well below the speed limit. "
                       "A program has no thesis table of gains: CCPM runs with trajectory 2's "
                       "(`preset=\"trajectory2\"`).\n")
        self.md.append("| duration (s) | max leg speed (mm/s) | limit (mm/s) | CCPM path α+β IAE (rad) | CCPM tracking z (mm) |")
        self.md.append("|---|---|---|---|---|")
        self.md.append(f"| {traj.duration:.3f} | {np.max(np.abs(rates)) * 1e3:.2f} | {limit * 1e3:.2f} | "
                       f"{_fmt(iae['path_distance_ab'])} | {_fmt(iae['tracking_z'])} |")
        self.tables["gcode"] = {"duration": traj.duration, "max_leg_speed": float(np.max(np.abs(rates))),
                                "leg_speed_limit": limit, **iae}

    def margins(self) -> None:
        """Delay and noise margins of each law (true contour error within
        :data:`rps3.margins.TOLERANCE` of the clean run)."""
        from . import plots
        from .margins import DELAYS, NOISES, TOLERANCE, margins

        self.progress("Margins: command delay and measurement noise")
        laws = ["pid", "ccs", "ccpm_thesis", "ccpm", "fc_ccs", "fc_ccpm"]
        results = [margins(c, "trajectory2") for c in laws]
        told = margins("ccpm", "trajectory2", tell_delay=True)
        told["controller"] = "ccpm (told the delay)"
        results.insert(4, told)
        self.md.append("\n## Margins — command delay and measurement noise\n")
        self.md.append(f"Trajectory 2, T = {_DT * 1e3:g} ms, thesis gains; the controller is not told the delay. A run "
                       "passes when it ends without a fault and its true contour error (mean path α+β) is at most "
                       f"{TOLERANCE:g}× the clean run's. Cells: that ratio (∞: faulted or unbounded). "
                       "`rps3.margins.margins` is the reusable code. Figure: `figures/margins.png`. “told the delay”: "
                       "`tell_delay=True`, the precompensation keeps its bandwidth below `1/(10(d+1)T)` "
                       "(`rps3_core::control::PositionConfig::told_delay`).\n")
        head = " | ".join(f"delay {d}" for d in DELAYS[1:]) + " | " + " | ".join(f"σ {s * 1e6:g} µm" for s in NOISES[1:])
        self.md.append(f"| law | max delay | max noise (µm) | {head} |")
        self.md.append("|---|---|---|" + "---|" * (len(DELAYS) - 1 + len(NOISES) - 1))
        entry: Dict[str, Any] = {}
        for r in results:
            md = "—" if r["max_delay"] is None else str(r["max_delay"])
            mn = "—" if r["max_noise"] is None else f"{r['max_noise'] * 1e6:g}"
            cells = [_fmt(r["delay"][d]["ratio"]) if r["delay"][d]["bounded"] else "∞" for d in DELAYS[1:]]
            cells += [_fmt(r["noise"][s]["ratio"]) if r["noise"][s]["bounded"] else "∞" for s in NOISES[1:]]
            self.md.append(f"| {r['controller']} | {md} | {mn} | " + " | ".join(cells) + " |")
            entry[r["controller"]] = {"max_delay": r["max_delay"], "max_noise": r["max_noise"], "clean": r["clean"],
                                      "delay": {str(k): v["ratio"] for k, v in r["delay"].items()},
                                      "noise": {f"{k:g}": v["ratio"] for k, v in r["noise"].items()}}
        d2 = DELAYS[2]
        at2 = ", ".join(f"{r['controller']} {_fmt(r['delay'][d2]['path_distance_ab']) if r['delay'][d2]['bounded'] else '∞'}"
                        for r in results if d2 in r["delay"])
        self.md.append(f"\nTrue contour error (mean path α+β, rad) at {d2} periods of delay: {at2}. The ratios are to each "
                       "law's own clean run, so a law whose clean error is tiny (ccpm) shows large ratios where its "
                       "absolute error is still below another's.\n")
        p = os.path.join(self.out, "figures", "margins.png")
        plots.plot_margins(results, path=p)
        self.files.append(p)
        self.tables["margins"] = entry

    def tuning(self, trials: int = 200) -> None:
        """Optuna-tuned gains against the thesis's presets, judged on held-out plants and a held-out trajectory."""
        from . import plots
        from .tune import TOOL, _evaluate as evaluate, plants, tune

        self.md.append("\n## Gain tuning — where tuned gains land against the thesis's presets\n")
        try:
            import optuna  # noqa: F401  (the optional extra)
        except ImportError:
            self.progress("Tuning: SKIPPED — Optuna is not installed (pip install '.[scale]')")
            self.md.append("Skipped: Optuna is not installed here (`pip install '.[scale]'`).\n")
            return
        self.progress(f"Tuning: {trials} Optuna trials per law on trajectory 2")
        robust, seed, held_out, held_seed = 4, 0, 8, 1
        bound = inspect.signature(tune).parameters["max_tracking_ratio"].default
        self.md.append(f"`rps3 tune` ({trials} TPE trials, seed {seed}, T = {_DT * 1e3:g} ms, trajectory 2, over "
                       f"{robust} perturbed plants: `--robust {robust}`): objective the true contour IAE at the tool "
                       f"point (mean path distance z + {TOOL:g} m × α+β), constraint tracking IAE ≤ {bound:g} × the "
                       "preset's (worst plant). The tuned gains are then judged on data held out of the tuning: "
                       f"{held_out} other perturbed plants (seed {held_seed}) on trajectory 2, and the nominal plant on "
                       "trajectory 4 against trajectory 4's own preset. Cells in µm (true contour IAE at the tool).\n")
        self.md.append("| law | preset → tuned gains (× preset) | tuning plants | held-out plants | trajectory 4 |")
        self.md.append("|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for law in ("ccs", "ccpm"):
            r = tune("trajectory2", law, trials, robust=robust, seed=seed, dt=_DT)
            # The tuner's own judgement (mean objective, inf on a fault) on data it never saw;
            # gains None is each trajectory's preset.
            hp, ht = (x["value"] for x in evaluate("trajectory2", law, _DT, [None, r.gains],
                                                   plants(law, held_out, held_seed)))
            t4p, t4t = (x["value"] for x in evaluate("trajectory4", law, _DT, [None, r.gains], [{}]))
            changes = ", ".join(f"{k} ×{r.gains[k] / r.preset[k]:.2g}" for k in r.gains if r.preset[k])
            self.md.append(f"| {law} | {changes} | {r.preset_value * 1e6:.3g} → {r.value * 1e6:.3g} | "
                           f"{hp * 1e6:.3g} → {ht * 1e6:.3g} | {t4p * 1e6:.3g} → {t4t * 1e6:.3g} |")
            entry[law] = {"preset": r.preset, "tuned": r.gains, "tuning": [r.preset_value, r.value],
                          "held_out_plants": [hp, ht], "trajectory4": [t4p, t4t],
                          "tracking": [r.preset_tracking, r.tracking], "tracking_bound": r.max_tracking}
            p = os.path.join(self.out, "figures", f"tune_{law}.png")
            plots.plot_tuning(r, path=p)
            self.files.append(p)
        self.md.append("\nThe gain ratios are what the tuner chose on the tuning plants; the held-out columns say "
                       "whether the choice carries over to plants and a path it never saw. Figures "
                       "`figures/tune_*.png`. These legs are the identified ARX model (3.26): whether higher gains "
                       "survive the real drives is the rig model's question (`rps3.rig`).\n")
        self.tables["tuning"] = entry

    def robustness(self, samples: int = 100, grid: int = 9) -> None:
        """Monte Carlo robustness and the (K_v, K_i) stability/performance map."""
        from . import plots
        from .margins import TOLERANCE
        from .robustness import DRAWS, QUANTILE, gain_map, monte_carlo, summary

        self.progress("Robustness: Monte Carlo and gain maps")
        self.md.append("\n## Robustness — Monte Carlo and (K_v, K_i) maps\n")
        span = 100.0  # the map's gains from preset/√span to preset·√span
        shown = {"noise_std": 1e6}  # the noise in µm, the rest in their own units
        rng = {k: f"{lo * shown.get(k, 1):g}–{hi * shown.get(k, 1):g}" for k, (lo, hi) in DRAWS.items()}
        self.md.append(f"`rps3 robustness`: {samples} draws per law on trajectory 2 (T = {_DT * 1e3:g} ms) of command "
                       f"delay {rng['delay']} periods, measurement noise {rng['noise_std']} µm, each leg's time "
                       f"constant ×{rng['leg_slowdown']} (position laws), payload {rng['payload_mass']} kg and leg "
                       f"friction {rng['leg_friction']} N·s/m (force laws); a draw passes when it runs without a fault "
                       f"and its true contour error is within {TOLERANCE:g}× the clean run's (the margins' "
                       f"judgement). Maps: {grid}×{grid} log grid over ×{span ** -0.5:g}…×{span ** 0.5:g} of the pair "
                       "(CCPM: the precompensation K_v, K_i of (3.17); FC laws: K_v, K_p of (3.45)).\n")
        self.md.append(f"| law | bounded | within {TOLERANCE:g}× | median ratio | {QUANTILE:.0%} ratio | map: stable cells |")
        self.md.append("|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for law in ("ccs", "ccpm", "fc_ccpm"):
            draws = monte_carlo("trajectory2", law, samples, dt=_DT)
            gm = gain_map("trajectory2", law, grid, span=span, dt=_DT)
            sm = summary(draws)
            stable = float(np.mean(np.isfinite(gm["ratio"])))
            self.md.append(f"| {law} | {sm['bounded']:.0%} | {sm['within_tolerance']:.0%} | "
                           f"{_fmt(sm['ratio_median'])} | {_fmt(sm['ratio_p90'])} | {stable:.0%} |")
            entry[law] = {**sm, "map_gains": list(gm["gains"]), "map_stable_share": stable}
            p = os.path.join(self.out, "figures", f"robustness_{law}.png")
            plots.plot_robustness(draws, gm, title=f"{law} on trajectory 2", path=p)
            self.files.append(p)
        self.tables["robustness"] = entry

    def leg_table(self, key: str, title: str, traj: str, note: str, **options: Any) -> None:
        self.progress(f"Table {key}: {title}")
        self.md.append(f"\n## Table {key} — {title}\n\n{note}\n")
        self.md.append("| controller | source | leg 1 (mm) | leg 2 (mm) | leg 3 (mm) |")
        self.md.append("|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for c in ("open_loop", "pid"):
            run = self.sim(key, traj, c, figures=(c == "pid"), **options)
            legs = np.mean(np.abs(run.leg_position_error), axis=0) * 1e3
            entry[c] = {"leg1": legs[0], "leg2": legs[1], "leg3": legs[2], **run.iae("thesis")}
            self.md.append(f"| {c} | ours | " + " | ".join(_fmt(x) for x in legs) + " |")
            self.md.append(f"| {c} | thesis (rig) | " + " | ".join(_fmt(x) for x in THESIS[key][c]) + " |")
        self.tables[key] = entry

    def chapter4(self) -> None:
        """Chapter 4 predicted by the identified rig model (``rps3.rig``), then
        the identification and the per-cell ratios to the rig."""
        from . import rig

        m = rig.machine()
        opts = dict(dt=rig.DT, machine=m, **rig.OPTIONS)
        card, sensor = m.rig, rig.OPTIONS
        note = ("Chapter 4 **predicted** by the rig model identified from the thesis's own measurements "
                f"(section “The rig model” below: `plant='rig'`, the card's {card['command_period']:g} s targets in "
                f"{card['pulse'] * 1e6:g} µm pulses, position-mode drives, the {sensor['quantization'] * 1e6:g} µm "
                f"scale read every {sensor['read_period'] * 1e3:g} ms, T = {rig.DT * 1e3:g} ms; parameters from "
                "`machines/thesis.toml` `[rig]`, fitted to Table 4.1 and the open-loop row of Tables 4.2/4.3 "
                "only). The thesis's rows are measurements on the rig. The contour α+β column is the "
                "controller's estimate (3.13) from its measurements, as the rig's is; the bold columns are the "
                "true distance. The rig ran the thesis's CCPM: compare its CCPM row with our `ccpm_thesis` "
                "row (this project's `ccpm` beside it never ran there). The card gets the planned trajectory "
                "and the control signal (§4.4's steps). These are the Rust study's chapter-4 runs "
                "(`rps3_sim::study::Table::T4_*`, `RIG_PLANT`); a rig-like setting on the ARX legs "
                "(`rps3_sim::study::RIG`: scale noise, a period of delay, one leg slowed) is available too.")
        # The runs are the core's chapter-4 tables (rps3_sim::study::Table::T4_*): trajectory,
        # controllers and options from there.
        self.leg_table("4.6", "uncoupled PID vs open loop, trajectory 2 (Table 4.4 gains), rig model",
                       _TABLES["4.6"]["trajectory"], note, **opts)
        self.leg_table("4.7", "uncoupled PID vs open loop, straight line (Table 4.5 gains), rig model",
                       _TABLES["4.7"]["trajectory"], note, **opts)
        for key, title in (("4.8", "trajectory 2"), ("4.9", "trajectory 4"), ("4.10", "sharp corner"),
                           ("4.12", "spiral (Table 4.11 gains)"), ("4.13", "validation, two laps")):
            self.contour_table(key, f"{title}, CCS vs CCPM, rig model", _TABLES[key]["trajectory"],
                               _TABLES[key]["controllers"], note, figures=False, **opts)
        self.rig_model(m)

    def rig_model(self, m: Machine) -> None:
        from . import rig

        self.progress("The rig model: identification and prediction")
        p = m.rig
        self.md.append("\n## The rig model — identified from Table 4.1 and the open loop, chapter 4 predicted\n")
        card, pulse, sensor = p["command_period"], p["pulse"], rig.OPTIONS
        # Why a card period: the open-loop leg IAE (Tables 4.2 and 4.7, the rig's) over
        # each leg's mean speed along the planned path is one time on every leg and path.
        lags = {}
        for name, iae_mm in (("trajectory2", rig.TABLE_4_2["trajectory2"]), ("fast_circle", rig.TABLE_4_2["fast_circle"]),
                             (_TABLES["4.7"]["trajectory"], THESIS["4.7"]["open_loop"])):
            traj = trajectory(name)
            t = traj.times(rig.DT)
            legs = np.asarray(m.inverse_kinematics(traj.sample(t).q, check=False))
            speed = np.mean(np.abs(np.diff(legs, axis=0)), axis=0) / np.diff(t).mean()
            lags[name] = (np.array(iae_mm) * 1e-3 / speed, iae_mm[0], speed[0] * 1e3)
        all_lags = np.concatenate([x[0] for x in lags.values()])
        self.md.append(
            "What a command went through on the rig (§4.1, §4.4), as `rps3_sim::sim::RigPlant`: every "
            f"{card:g} s the card takes the latest command as each leg's target in whole {pulse * 1e6:g} µm pulses "
            f"and emits the difference as a pulse train over the next {card:g} s (at most "
            f"{p['max_pulse_rate'] / 1e6:g} Mpps, else the run's `saturated` flag); each position-mode drive follows "
            "its pulse count through a delay τ and a second-order loop (ω, ζ); the scale reads "
            f"{sensor['quantization'] * 1e6:g} µm every {sensor['read_period'] * 1e3:g} ms and the controller runs "
            f"on each reading (T = {rig.DT * 1e3:g} ms). Why this structure: the rig's open-loop leg IAE over the "
            f"leg's mean speed is {all_lags.min():.3f}–{all_lags.max():.3f} s on all three legs and all three "
            "trajectories (leg 1: " + "; ".join(f"{n} {x[1]:g} mm at {x[2]:.3g} mm/s" for n, x in lags.items())
            + "), the period at which the thesis sent points; a drive of its own adds little (the thesis: “the "
            "servo motors respond very fast”).\n")
        kv = preset("trajectory2", "ccpm")["precomp_kp"]
        self.md.append(
            "**What the card gets** follows the thesis's own list of experiment steps (§4.4): the planned "
            "trajectory through inverse kinematics, in pulses (step 2), plus the control signal the PID "
            "computes from the errors (steps 5, 7 and, for CCPM, step 10). The law's output is therefore an offset "
            "on the next commanded position; added as a pulse rate instead, the same gains would move a leg "
            f"{rig.DT / card:g}× as far per point (one control period's rate for each {card:g} s point) — too weak "
            "to halve the open-loop error as Table 4.6 shows. CCPM's precompensated leg reference `L_f` (3.22) "
            "enters through the position error `L_f − L` (3.23)–(3.24) only; step 2 sends the planned trajectory, "
            "not `L_f`. Feeding `L_f` to the card directly as well (scenario option `feed_precompensation=True`, "
            f"the first structure below) gives the precompensation the full K_v = {kv:g}/s through the card's "
            f"{card:g} s hold — an integrator loop with K_v·{card:g} s = {kv * card:g} against the π/2 = "
            f"{np.pi / 2:.2f} it stays stable below, so it oscillates (its score is the first row of the structures "
            "table below).\n")
        self.md.append(
            f"**The rig's CCPM row is predicted by the thesis's CCPM** (`{rig.RIG_CCPM}`: leg-space Euler sums, "
            "Jacobian (2.20), no normal projection): that is the algorithm that ran on the rig. This project's "
            "`ccpm` (pose-space integration, accumulators kept normal to the path) never ran there; its numbers "
            "on the rig model are shown beside and scored apart.\n")
        step = {f"leg{i}": dict(zip(("overshoot", "delay", "rise", "settling"), row))
                for i, row in zip((1, 2, 3), rig.TABLE_4_1)}
        w = dict(zip(("overshoot", "delay", "rise", "settling"), rig.STEP_WEIGHTS))
        slower = (step["leg3"]["delay"] + step["leg3"]["rise"]) / (step["leg1"]["delay"] + step["leg1"]["rise"])
        same = abs(rig.TABLE_4_2["trajectory2"][2] / rig.TABLE_4_2["trajectory2"][0] - 1)
        self.md.append(
            f"**Table 4.1 is weighted low** (×{w['delay']:g} on delay, ×{w['rise']:g} on rise, ×{w['settling']:g} on "
            f"settling; the overshoot kept at weight {w['overshoot']:g}): leg 3's step (delay {step['leg3']['delay']:g} s, "
            f"rise {step['leg3']['rise']:g} s) would make it lag about {slower:.1f} times as long as leg 1 on a "
            f"trajectory, yet its open-loop IAE on trajectory 2 equals leg 1's to {same:.1%}; leg 1's settling time "
            f"({step['leg1']['settling']:g} s) is shorter than its own rise time ({step['leg1']['rise']:g} s); the "
            "step's size and sampling are not given. The steps cannot describe the drives as they move on "
            "trajectories, so they may not pull the fit there.\n")
        self.md.append(f"Fitted (`rps3 rig fit --write`, scipy least squares, {len(rig.STARTS[0])} parameters, from "
                       f"{len(rig.STARTS)} starts — slow, medium and fast drives — the lowest cost kept):\n")
        self.md.append("| leg | delay τ (ms) | ω (rad/s) | ζ |")
        self.md.append("|---|---|---|---|")
        for i in range(3):
            self.md.append(f"| {i + 1} | {p['delay'][i] * 1e3:.3g} | {p['frequency'][i]:.4g} | {p['damping'][i]:.3g} |")
        params = np.array(list(p["delay"]) + list(p["frequency"]) + list(p["damping"]))
        table = rig.calibration_table(params)
        self.md.append("\nCalibration data and residuals (the only numbers the fit saw):\n")
        self.md.append("| measurement | rig | model | model/rig |")
        self.md.append("|---|---|---|---|")
        for what, measured, model in table:
            ratio = _fmt(model / measured) if measured else "—"
            self.md.append(f"| {what} | {_fmt(measured)} | {_fmt(model)} | {ratio} |")
        pred = rig.predict(m)
        cells, sc = pred["cells"], rig.score(pred["cells"])
        b1, b2 = rig.BANDS
        own = {(c.table, c.row, c.column): c for c in pred["other_ccpm"]}
        alt_cells = [own.get((c.table, c.row, c.column), c) for c in cells]
        alt = rig.score(alt_cells)
        self.md.append(f"\n**Prediction** — {sc['cells']} held-out cells: the fast circle (Tables 4.2/4.3, second "
                       "row), Table 4.6's PID row, Table 4.7's two rows, and Tables 4.8–4.10, 4.12, 4.13, rows CCS "
                       "and CCPM, columns tracking z, tracking α+β, contour α+β (the estimate, like the rig's) and "
                       "legs (contour z left out: it is zero whenever z moves, see the note at the top). Beside the "
                       f"model, a pure {rig.PURE_LAG:g} s lag of the reference (the controller ignored: the same "
                       "numbers for every law; its contour and z errors on a still z are zero). The criterion: "
                       f"{rig.TARGET_SHARE:.0%} of the cells within {b1:g}×, {rig.TARGET_DIRECTIONS} of the "
                       f"{sc['direction']['pairs']} directions.\n")
        self.md.append(f"| | within {b1:g}× | within {b2:g}× | median ratio | worst ratio | CCPM-vs-CCS direction right | "
                       f"of the pairs the rig tells apart (> {rig.CLEAR:.0%}) |")
        self.md.append("|---|---|---|---|---|---|---|")
        for label, s_, name in ((f"rig model, CCPM row by `{rig.RIG_CCPM}`", sc, "model"),
                                ("rig model, CCPM row by this project's `ccpm`", alt, "model"),
                                (f"pure {rig.PURE_LAG:g} s lag", sc, "pure_lag")):
            r, d = s_[name], s_["direction"]
            clear = rig.clear_directions(alt_cells if s_ is alt else cells)
            self.md.append(f"| {label} | {r['within_1_5']:.0%} | {r['within_2']:.0%} | {_fmt(r['median_ratio'])} | "
                           f"{_fmt(r['worst_ratio'])} | {d[name]} of {d['pairs']} | {clear[name]} of {clear['pairs']} |")
        self.md.append("\n**Every candidate structure** (`rps3.rig.STRUCTURES`, each scored again here). The rig "
                       "model was chosen on the grounds above — the thesis's steps and the algorithm the rig ran — "
                       f"before its score was known, but after seeing how `ccpm_thesis` ran under the {rig.DT * 1e3:g} ms reading "
                       "on three trajectories; the structure beside it (the same with `ccpm`) was scored with it. "
                       f"{len(rig.STRUCTURES)} structures were scored against the same {sc['cells']} cells: read the "
                       "chosen one's margin with that in mind.\n")
        # The fits below need scipy (a test dependency, `.[test]`): without it
        # the section says so and keeps the rest.
        try:
            import scipy.optimize  # noqa: F401

            history, fits_ok = rig.structures(), True
        except ImportError:
            history, fits_ok = rig.structures(fit_missing=False), False
            self.md.append("(scipy is not installed: the structures whose reading needs its own fit are left out, "
                           "and so is the fit-start table; `pip install .[test]` adds them.)\n")
        self.md.append(f"| structure | within {b1:g}× | within {b2:g}× | median | worst | directions | runs that faulted |")
        self.md.append("|---|---|---|---|---|---|---|")
        for h in history:
            r, d = h["score"]["model"], h["score"]["direction"]
            self.md.append(f"| {h['label']} | {r['within_1_5']:.0%} | {r['within_2']:.0%} | {_fmt(r['median_ratio'])} | "
                           f"{_fmt(r['worst_ratio'])} | {d['model']} of {d['pairs']} | {', '.join(h['faults']) or '—'} |")
        starts = []
        if fits_ok:
            self.md.append("\n**Robustness to the fit**: the cost has several nearly equal minima (the data pin the total "
                           "lag, not how the drive shares it). The chosen structure from each start:\n")
            self.md.append(f"| start (τ, ω, ζ) | cost | τ (ms) | ω (rad/s) | within {b1:g}× | within {b2:g}× | directions |")
            self.md.append("|---|---|---|---|---|---|---|")
            for x0 in rig.STARTS:
                f = rig.fit_from(x0)
                s_ = rig.score(rig.predict(rig.machine(f.params))["cells"])
                starts.append({"start": list(x0), "cost": f.cost, "params": list(f.params), "score": s_})
                self.md.append(f"| {x0[0] * 1e3:g} ms, {x0[3]:g}, {x0[6]:g} | {f.cost:.4f} | "
                               + ", ".join(f"{v * 1e3:.2g}" for v in f.delay) + " | "
                               + ", ".join(f"{v:.0f}" for v in f.frequency)
                               + f" | {s_['model']['within_1_5']:.0%} | {s_['model']['within_2']:.0%} | "
                               f"{s_['direction']['model']} of {s_['direction']['pairs']} |")
        firm = self.rig_robustness(sc, cells)
        from . import plots

        fig = os.path.join(self.out, "figures", "rig_prediction.png")
        plots.plot_rig_prediction(cells, path=fig)
        self.files.append(fig)
        self.md.append("\nEvery cell (figure `figures/rig_prediction.png`: model/rig per cell, pure lag beside, the "
                       f"{b1:g}× and {b2:g}× bands):\n")
        self.md.append("| table | row | column | rig | model | by | model/rig | true distance | this project's "
                       "ccpm | its ratio | pure lag | lag/rig |")
        self.md.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in cells:
            o = own.get((c.table, c.row, c.column))
            self.md.append(f"| {c.table} | {c.row} | {c.column} | {_fmt(c.measured)} | {_fmt(c.predicted)} | "
                           f"{c.controller} | {_fmt(c.ratio)} | {_fmt(c.true_distance)} | "
                           f"{_fmt(o.predicted) if o else '—'} | {_fmt(o.ratio) if o else '—'} | "
                           f"{_fmt(c.pure_lag)} | {_fmt(c.lag_ratio)} |")
        if pred["faults"]:
            self.md.append("\nRuns that faulted (metrics over the cycles before): " + "; ".join(
                f"{k}: {v['message']} at {v['time']:.2f} s" for k, v in pred["faults"].items()) + ".")
        offsets = ", ".join(
            f"{pred['offsets'][k] * 1e3:.3g} mm (Table {k}; legs within {pred['leg_max'][k] * 1e3:.2g} mm)"
            for k in rig.CONTOUR_TABLES)
        by_cell = {(c.table, c.row, c.column): c for c in cells}

        def fold(cs: Sequence[Any]) -> float:
            """The worst factor, either way, between model and rig over ``cs``."""
            return max(max(c.ratio, 1 / c.ratio) for c in cs)

        def pick(tables: Sequence[str], rows: Sequence[str], columns: Sequence[str]) -> List[Any]:
            return [c for c in cells if c.table in tables and c.row in rows and c.column in columns]

        lag_fit = fold([c for c in cells if c.controller == "open_loop" or c.table == "4.7"])
        ccs_fit = fold(pick(("4.8", "4.9", "4.12", "4.13"), ("ccs",), ("tracking_ab", "leg_position")))
        ccpm_fit = fold(pick(("4.8", "4.9"), ("ccpm",), ("tracking_ab", "contour_ab", "leg_position")))
        corner_fit = fold(pick(("4.10",), ("ccpm",), ("tracking_ab", "leg_position")))
        lap2_z, lap2_contour = by_cell[("4.13", "ccpm", "tracking_z")], by_cell[("4.13", "ccpm", "contour_ab")]
        lap2_max = pred["runs"]["4.13"][lap2_z.controller]["tracking_z_max"]  # mm, as the thesis's columns
        ccs_contour = {k: by_cell[(k, "ccs", "contour_ab")].ratio for k in ("4.8", "4.13", "4.12")}
        pid_traj = _TABLES["4.6"]["trajectory"]
        pid_legs = [by_cell[("4.6", "pid", f"leg{i}")].ratio for i in (2, 3)]
        pid_fault = pred["faults"].get("4.6/pid")
        spiral_z = by_cell[("4.12", "ccs", "tracking_z")].measured
        z_apart = {k: abs(by_cell[(k, "ccpm", "tracking_z")].measured / by_cell[(k, "ccs", "tracking_z")].measured - 1)
                   for k in ("4.9", "4.10")}
        self.md.append(
            "\n**Where it predicts the rig and where not.** The open loop and the straight line are the card's "
            f"{card:g} s lag and are predicted within {lag_fit:.2f}× (fast circle, Table 4.7); CCS on the smooth "
            f"paths lands its tracking α+β and leg columns within {ccs_fit:.2f}×; the thesis's CCPM on one lap of "
            f"trajectory 2 and on trajectory 4 lands its tracking α+β, contour estimate and leg columns within "
            f"{ccpm_fit:.2f}× (on the corner its tracking and legs within {corner_fit:.2f}×). It misses: (1) **the "
            "second lap of the validation circle**: the thesis's CCPM keeps no projection, so its leg-space offset "
            f"drifts along the path — by {pred['offsets']['4.13'] * 1e3:.3g} mm in `L_f` over the two laps in the "
            f"model, the platform's z error growing to {lap2_max:.2g} mm (z IAE {lap2_z.ratio:.3g}× the rig's; "
            f"contour {lap2_contour.ratio:.3g}×) — while the rig ran both laps with a bounded, periodic error (§4.4, "
            "remark 5). So the model does not reproduce how the rig's CCPM stayed bounded, and its agreement on "
            "one lap may owe part to that drift. Inside the model the thesis's precompensated reference `L_f` "
            "wanders far from the planned one even on one lap — up to " + offsets + ": where it strays far, the "
            "legs stay much closer to the reference, because the offset reaches them only through the PID's small "
            "gains. The thesis logs errors only, so whether the rig's `L_f` did the same cannot be checked; if its "
            "CCPM leg column is the feed error `L_f − L` (3.23) rather than `IK(q_d) − L`, it did not; (2) the CCS "
            f"contour estimate comes out {ccs_contour['4.8']:.2g}× and {ccs_contour['4.13']:.2g}× the rig's on the "
            f"circles (Tables 4.8, 4.13) and {ccs_contour['4.12']:.2g}× on the spiral, while the thesis's CCPM row "
            "lands nearer the rig's. Late reads, a longer card period and scale noise — the thesis names the first "
            "two without a size — raise both rows together (see “How firmly the prediction stands”), so no floor "
            "under the estimate explains it: most wrong directions are in the contour column because in the model "
            "the thesis's CCPM through this card does not beat CCS at the contour on most paths, where on the rig "
            f"it did on every one; (3) the uncoupled PID of Table 4.4 (k_d = {preset(pid_traj, 'pid')['kd'] * 1e-3:g}/mm "
            f"at T = {rig.DT * 1e3:g} ms) rings on legs 2 and 3 ({min(pid_legs):.2g}–{max(pid_legs):.2g}×"
            + (f"; the run faults at {pid_fault['time']:.2f} s: {pid_fault['message']}" if pid_fault else "")
            + f"); (4) the spiral's z tracking (rig {spiral_z:.3g} mm with z commanded still) is a per-leg hardware "
            "error the model has only through the three drives; (5) the z directions are coin flips where the rig's "
            f"two rows differ by {z_apart['4.9']:.1%} (Table 4.9) or {z_apart['4.10']:.1%} (Table 4.10).\n")
        self.tables["rig_model"] = {
            "parameters": p, "calibration": [{"what": w, "rig": a, "model": b} for w, a, b in table],
            "ccpm_row": rig.RIG_CCPM,
            "cells": [{"table": c.table, "row": c.row, "column": c.column, "rig": c.measured, "model": c.predicted,
                       "controller": c.controller, "ratio": c.ratio, "true_distance": c.true_distance,
                       "pure_lag": c.pure_lag, "pure_lag_ratio": c.lag_ratio} for c in cells],
            "other_ccpm": [{"table": c.table, "row": c.row, "column": c.column, "rig": c.measured,
                            "model": c.predicted, "controller": c.controller, "ratio": c.ratio}
                           for c in pred["other_ccpm"]],
            "score": sc, "score_project_ccpm": alt, "structures": history, "fit_starts": starts, "robustness": firm,
            "ccpm_row_offsets": pred["offsets"], "ccpm_row_leg_max": pred["leg_max"],
            "faults": {k: v["message"] for k, v in pred["faults"].items()}}

    def rig_robustness(self, identified: Dict[str, Any], cells: Sequence[Any]) -> Dict[str, Any]:
        """How firmly the calibration data fix the prediction, and what the
        effects the thesis names without a size would change
        (``rps3.rig.robustness``)."""
        from . import rig

        self.progress("The rig model: calibration-equivalent models and unsized effects")
        h = rig.robustness()
        models = h["models"]
        box = rig.EQUIVALENT_BOX
        self.md.append(
            f"\n**How firmly the prediction stands** (`rps3 rig robustness`). Of {h['drawn']} drive parameter sets "
            f"drawn at random (per leg τ {box['delay'][0] * 1e3:g}–{box['delay'][1] * 1e3:g} ms, ω "
            f"{box['frequency'][0]:g}–{box['frequency'][1]:g} rad/s log-uniform, ζ {box['damping'][0]:g}–"
            f"{box['damping'][1]:g}; seed {h['seed']}), {len(models)} are *calibration-equivalent*: every "
            f"trajectory-2 open-loop number within {rig.EQUIVALENT_TOLERANCE:g} in |log ratio| of the rig's and every "
            f"overshoot within {rig.EQUIVALENT_OVERSHOOT:g} %-point of Table 4.1's, as the identified model is — the "
            f"calibration data cannot tell them apart. Each predicts the same {identified['cells']} cells:\n")
        b1, b2 = rig.BANDS
        pairs = identified["direction"]["pairs"]
        self.md.append(f"| models | within {b1:g}× (min / median / max) | within {b2:g}× | directions (of {pairs}) |")
        self.md.append("|---|---|---|---|")
        if models:
            get = lambda k: np.array([x["score"]["model"][k] for x in models])  # noqa: E731
            dirs = np.array([x["score"]["direction"]["model"] for x in models])
            span = lambda a, f: f"{f(a.min())} / {f(float(np.median(a)))} / {f(a.max())}"  # noqa: E731
            pct = lambda v: f"{v:.0%}"  # noqa: E731
            self.md.append(f"| {len(models)} calibration-equivalent | {span(get('within_1_5'), pct)} | "
                           f"{span(get('within_2'), pct)} | {span(dirs, lambda v: f'{v:g}')} |")
            met = int(np.sum(get("within_1_5") >= rig.TARGET_SHARE - 1e-12))
        self.md.append(f"| identified | {identified['model']['within_1_5']:.0%} | {identified['model']['within_2']:.0%} | "
                       f"{identified['direction']['model']} |")
        if models:
            self.md.append(f"\n{met} of the {len(models)} calibration-equivalent models put {rig.TARGET_SHARE:.0%} or more "
                           f"of the cells within {b1:g}×: the identified model's {identified['model']['within_1_5']:.0%} is within "
                           "what the calibration data leave open, not a firm margin over the target.")
        self.md.append(
            "\nThe effects the thesis names but does not size (§4.4, closing remarks), each on the closed-loop runs "
            f"only — the open-loop runs pin the {rig.PURE_LAG:g} s lag — with the identified drives:\n")
        self.md.append(f"| effect | value | within {b1:g}× | within {b2:g}× | directions | pairs missed beyond the "
                       "identified model's | faulted |")
        self.md.append("|---|---|---|---|---|---|---|")
        shown = set()
        for x in h["effects"]:
            extra = [m for m in x["missed"] if m not in h["missed"]]
            s_ = x["score"]
            label = "″" if x["key"] in shown else x["effect"]
            shown.add(x["key"])
            self.md.append(f"| {label} | {x['value']:g} | {s_['model']['within_1_5']:.0%} | "
                           f"{s_['model']['within_2']:.0%} | {s_['direction']['model']} of {s_['direction']['pairs']} | "
                           f"{', '.join(extra) or '—'} | {', '.join(x['faults']) or '—'} |")
        counts = [x["score"]["direction"]["model"] for x in models + h["effects"]]
        by = {(c.table, c.row): c.measured for c in cells if c.column == "contour_ab"}
        rig_better = sum(by[(k, "ccpm")] < by[(k, "ccs")] for k in rig.CONTOUR_TABLES)
        contour = [m for m in h["missed_always"] if m.endswith("contour_ab")]
        self.md.append(
            f"\nThe identified model misses {', '.join(h['missed'])}; every variant above misses "
            f"{', '.join(h['missed_always']) or 'none of them'} too, and no variant gets more than "
            f"{max(counts + [identified['direction']['model']])} of the {pairs} directions right. So the direction "
            "shortfall is not a matter of the parameters the data leave free, nor of these effects: "
            f"{len(contour)} of the pairs every variant misses are contour estimates, where in the model the "
            f"thesis's CCPM through this card lands above CCS's estimate, while on the rig it was below on "
            f"{rig_better} of the {len(rig.CONTOUR_TABLES)} paths; none of the effects turns that order round.\n")
        return h

    def timing(self) -> None:
        self.progress("Table 2.2: Newton-Euler vs virtual work timing")
        dt, repeats = 1e-3, 7
        self.md.append("\n## Table 2.2 — inverse dynamics timing, Newton-Euler vs virtual work\n")
        self.md.append(f"Each trajectory sampled every {dt * 1e3:g} ms; median of {repeats} passes timed in the "
                       "report's process (the criterion benchmarks in `benches/REPORT.md` are the measurement of "
                       "record). The thesis timed MATLAB; compare ratios, not seconds.\n")
        self.md.append("| trajectory | samples | NE (ms) | VW (ms) | VW/NE | thesis NE (s) | thesis VW (s) | thesis VW/NE |")
        self.md.append("|---|---|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for name in ("trajectory1", "trajectory2", "trajectory3", "trajectory4"):
            ne, vw, n = _rps3._time_dynamics(self.machine, trajectory(name)._native, dt, repeats)
            tne, tvw = THESIS["2.2"][name]
            entry[name] = {"newton_euler_s": ne, "virtual_work_s": vw, "ratio": vw / ne, "samples": n,
                           "thesis_newton_euler_s": tne, "thesis_virtual_work_s": tvw, "thesis_ratio": tvw / tne}
            self.md.append(f"| {name} | {n} | {ne * 1e3:.3f} | {vw * 1e3:.3f} | {vw / ne:.2f} | {tne} | {tvw} | "
                           f"{tvw / tne:.2f} |")
        self.tables["2.2"] = entry

    def workspace(self) -> None:
        from . import plots

        self.progress("Fig. 2.22: workspace")
        n = 61  # odd: the grid holds zero tilt
        a = np.linspace(*self.machine.alpha_range, n)
        zmin, zmax = self.machine.workspace(a, a)
        p = os.path.join(self.out, "figures", "fig_2_22_workspace.png")
        plots.plot_workspace(self.machine, a, a, path=p)
        self.files.append(p)
        reach = np.isfinite(zmin)
        self.md.append("\n## Fig. 2.22 — workspace\n")
        c = n // 2
        self.md.append(f"Reachable z range over a {n}×{n} (α, β) grid in ±{self.machine.alpha_range[1]:g} rad under the stroke and TOW limits "
                       f"(closed form per tilt): {reach.mean() * 100:.1f}% of the tilts are reachable; at zero tilt "
                       f"z ∈ [{zmin[c, c] * 1e3:.1f}, {zmax[c, c] * 1e3:.1f}] mm; the largest z span is "
                       f"{np.nanmax(zmax - zmin) * 1e3:.1f} mm. Figure: `figures/fig_2_22_workspace.png`.\n")
        v = trajectory("trajectory3").check(self.machine)
        self.md.append(f"Feasibility: trajectory 3 is **infeasible** — {v.message} at t = {v.time:.3f} s; "
                       "the study uses trajectories 2, 4 and the corner.\n" if v else "Trajectory 3: feasible.\n")
        self.tables["2.22"] = {"reachable_fraction": float(reach.mean()),
                               "zero_tilt": [float(zmin[c, c]), float(zmax[c, c])],
                               "trajectory3_violation": None if v is None else v.message}

    def _over_draws(self, study: Dict[str, np.ndarray], plot: Callable[..., Any],
                    name: str) -> Tuple[Dict[str, float], Dict[str, float]]:
        """A study over drawn machines: its figure (``figures/name``), and
        the median and the worst draw of each of its arrays."""
        fig = os.path.join(self.out, "figures", name)
        plot(study, fig)
        self.files.append(fig)
        return ({k: float(np.median(v)) for k, v in study.items()},
                {k: float(np.max(v)) for k, v in study.items()})

    def calibration(self, draws: int = 10) -> None:
        """Kinematic calibration in simulation: before and after, planned
        against random poses, the exact model against the thesis's."""
        from . import calibration, plots

        self.progress(f"Calibration: {draws} drawn machines")
        r = calibration.validation_study(draws=draws, seed=0)
        med, worst = self._over_draws(r, plots.plot_calibration_study, "calibration.png")
        self.md.append("\n## Kinematic calibration — a built machine's geometry from measurements\n")
        d = {k: v.default for k, v in inspect.signature(calibration.validation_study).parameters.items()}
        self.md.append(
            f"{draws} built machines drawn from the drawing (joint coordinates within ±{d['joints'] * 1e3:g} mm, "
            f"revolute axes within ±{np.degrees(d['axes']):g}°, leg offsets within ±{d['offsets'] * 1e3:g} mm, the "
            f"tracker's target within ±{d['target'] * 1e3:g} mm of {calibration.TRACKER_TARGET[2] * 1e3:g} mm above "
            f"the platform centre, the tracker frame anywhere), measured with {d['leg_noise'] * 1e6:g} µm leg and "
            f"{d['point_noise'] * 1e6:g} µm tracker noise at {d['poses']} poses — planned (`rps3 calibrate --plan`, "
            "D-optimal) or random — and calibrated (`rps3.calibrate`, exact model, soft-L1 loss). Tool-point error "
            f"on {d['validation']} held-out random poses "
            "after the best rigid alignment of frames (the base frame is a convention), µm, median over the "
            "draws (worst draw); the noise-predicted row is what the measurement noise alone leaves, through the fit's "
            "covariance. Figure: `figures/calibration.png`; the study: "
            "`rps3.calibration.validation_study`.\n")
        self.md.append("| model driving the machine | RMS | max |")
        self.md.append("|---|---|---|")
        for key, label in (("nominal", "drawing"), ("planned", "calibrated, planned poses"),
                           ("random", "calibrated, random poses"), ("predicted", "noise-predicted (planned)"),
                           ("thesis", "thesis's model calibrated (planned)")):
            self.md.append(f"| {label} | {med[key + '_rms'] * 1e6:.2f} ({worst[key + '_rms'] * 1e6:.2f}) | "
                           f"{med[key + '_max'] * 1e6:.2f} ({worst[key + '_max'] * 1e6:.2f}) |")
        ratio = r["planned_rms"] / r["predicted_rms"]
        better = int(np.sum(r["planned_rms"] < r["random_rms"]))
        self.md.append(f"\nCalibrated over noise-predicted RMS: {ratio.min():.2f}–{ratio.max():.2f}; planned poses "
                       f"beat random ones in {better} of {draws} draws. The thesis's model has no parasitic "
                       "motion, so no choice of its parameters reproduces a 3-RPS: calibrated, it drives the "
                       f"machine {med['thesis_rms'] / med['nominal_rms']:.1f}× as far off as the drawing does "
                       f"(and commands legs no pose has at {100 * float(np.max(r['thesis_failed'])):.1f}% of the "
                       "held-out poses at worst).\n")
        self.tables["calibration"] = {k: [float(x) for x in v] for k, v in r.items()}

    def closed_loop_calibration(self, draws: int = 100) -> None:
        """The contour the built machine cuts with the drawing, the calibrated
        and the built machine in the controller (CCS and CCPM, trajectory 2)."""
        from . import calibration, plots

        self.progress(f"Calibration in the loop: {draws} drawn machines")
        r = calibration.closed_loop_study(draws=draws, seed=1)
        med, worst = self._over_draws(r, plots.plot_closed_loop_study, "calibration_closed_loop.png")
        self.md.append("\n### The contour the built machine cuts\n")
        d = {k: v.default for k, v in inspect.signature(calibration.closed_loop_study).parameters.items()}
        self.md.append(
            f"{draws} more built machines drawn as above, calibrated from a 6-D probe's poses ({d['poses']} planned "
            f"poses, {d['probe_noise'] * 1e6:g} µm and {d['probe_noise'] * 1e6:g} µrad probe noise, "
            f"{d['leg_noise'] * 1e6:g} µm leg noise: a probe measures in the machine's own frames, so the "
            f"reference and the true pose share them and no alignment enters), then {d['trajectory']} "
            f"(T = {d['dt'] * 1e3:g} ms, the thesis's gains) run on the built machine with the drawing, the calibrated "
            "machine or the built machine itself as the controller's model (`rps3.simulate(..., true_machine=)`). "
            "True path distance of the built machine's pose (z in µm, (α, β) in µrad) and of its tool tip "
            f"{d['tool_length']:g} m below "
            "the platform from the path the built machine's tip traces at the reference poses (µm), RMS over "
            "the run; median over the draws (worst draw). Figure: `figures/calibration_closed_loop.png`; the "
            "study: `rps3.calibration.closed_loop_study`.\n")
        self.md.append("| law | model in the controller | z | (α, β) | tool tip RMS | tool tip max |")
        self.md.append("|---|---|---|---|---|---|")
        controllers = list(dict.fromkeys(k.split("_")[0] for k in r if k.endswith("_tool")))
        for c in controllers:
            for key, label in (("nominal", "drawing"), ("calibrated", "calibrated"), ("known", "built machine")):
                cells = [f"{med[f'{c}_{key}{s}'] * 1e6:.2f} ({worst[f'{c}_{key}{s}'] * 1e6:.2f})"
                         for s in ("_z", "_ab", "_tool", "_tool_max")]
                self.md.append(f"| {c.upper()} | {label} | " + " | ".join(cells) + " |")
        gap = {c: r[f"{c}_calibrated_tool"] / r[f"{c}_known_tool"] for c in controllers}
        gain = {c: np.median(r[f"{c}_nominal_tool"] / r[f"{c}_calibrated_tool"]) for c in controllers}
        self.md.append("\n" + "; ".join(
            f"{c.upper()}: calibration cuts the tool tip's RMS contour error {gain[c]:.0f}× (median), to "
            f"{gap[c].min():.2f}–{gap[c].max():.2f}× what the built machine's own model gives" for c in controllers)
            + ". With the drawing in the controller the geometric error dominates both laws alike; once "
              "calibrated, what is left is each law's own contour error.\n")
        self.tables["calibration_closed_loop"] = {k: [float(x) for x in v] for k, v in r.items()}

    def model_error(self, tool_length: float = 0.1) -> None:
        """What the thesis's kinematic model costs at the tool point (exact 3-RPS)."""
        self.progress("Model error: exact 3-RPS vs the thesis's model")
        exact = Machine.thesis(model="exact")
        thesis = self.machine
        h = exact.platform_radius
        self.md.append("\n## Model error — the exact 3-RPS and what the thesis's model costs at the tool\n")
        self.md.append(f"The thesis's model moves the platform centre along z only. On the real 3-RPS the revolute "
                       f"base joints keep each ball joint in its leg's plane, which adds parasitic x, y and γ "
                       f"(`rps3.Machine.thesis(model='exact')`). Tool tip {tool_length * 1e3:g} mm below the platform "
                       "centre.\n")
        n, z = 39, 0.28
        a = np.linspace(*self.machine.alpha_range, n)
        A, B = np.meshgrid(a, a, indexing="ij")
        q = np.column_stack([np.full(A.size, z), A.ravel(), B.ravel()])
        full = exact.full_pose(q)
        xy = np.hypot(full[:, 0], full[:, 1])
        closed_form = h / 2 * (1 - np.cos(q[:, 1]) * np.cos(q[:, 2]))
        self.md.append(f"Over the TOW tilts ({n}×{n} grid, z = {z * 1e3:g} mm): parasitic |(x, y)| up to "
                       f"{xy.max() * 1e3:.3f} mm, |γ| up to {np.abs(full[:, 5]).max():.4f} rad; the closed form "
                       f"`(h/2)(1 − cos α cos β)` matches to {np.abs(xy - closed_form).max():.1e} m.\n")
        self.md.append("Along the thesis's trajectories, legs set by the thesis's inverse kinematics, pose from the "
                       "exact forward kinematics (what a thesis-model controller gets even with perfect legs):\n")
        self.md.append("| trajectory | max \\|(x, y)\\| (mm) | RMS \\|(x, y)\\| (mm) | max \\|γ\\| (rad) | max tool error (mm) | RMS tool error (mm) |")
        self.md.append("|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        offset = np.array([0.0, 0.0, -tool_length])
        for name in self.tables_trajectories():
            tr = trajectory(name)
            qd = tr.sample(tr.times(0.01)).q
            lengths = thesis.inverse_kinematics(qd, check=False)
            fk = exact.forward_kinematics(lengths, guess=qd[0], check_stroke=False).pose
            true_full = exact.full_pose(fk)
            par = exact.full_pose(qd)
            desired_full = np.column_stack([np.zeros(len(qd)), np.zeros(len(qd)), qd, np.zeros(len(qd))])
            err = np.linalg.norm(Machine.platform_points(true_full, offset) - Machine.platform_points(desired_full, offset), axis=1)
            pxy = np.hypot(par[:, 0], par[:, 1])
            if name in ("trajectory2", "trajectory4", "corner", "spiral"):
                from . import plots

                fig = os.path.join(self.out, "figures", f"model_error_{name}.png")
                plots.plot_parasitic(tr.times(0.01), par, err, title=f"{name}: parasitic motion and tool error", path=fig)
                self.files.append(fig)
            row = {"max_xy": float(pxy.max()), "rms_xy": float(np.sqrt(np.mean(pxy ** 2))),
                   "max_gamma": float(np.abs(par[:, 5]).max()), "max_tool": float(err.max()),
                   "rms_tool": float(np.sqrt(np.mean(err ** 2)))}
            entry[name] = row
            self.md.append(f"| {name} | {row['max_xy'] * 1e3:.3f} | {row['rms_xy'] * 1e3:.3f} | {row['max_gamma']:.4f} | "
                           f"{row['max_tool'] * 1e3:.3f} | {row['rms_tool'] * 1e3:.3f} |")
        worst = max(entry.items(), key=lambda kv: kv[1]["max_tool"])
        self.md.append(f"\nLargest on the thesis's trajectories: parasitic {max(r['max_xy'] for r in entry.values()) * 1e3:.3f} mm, "
                       f"tool-point error {worst[1]['max_tool'] * 1e3:.3f} mm ({worst[0]}).\n")
        self.md.append("Closed loop: ARX legs, true pose from the exact model; the controller believes the thesis's "
                       "model or the exact one. Tool contour error = distance of the true tool tip from the desired "
                       "tool path; the joint-space contour IAE is what the thesis reports.\n")
        self.md.append("| trajectory | controller | controller's model | joint contour α+β IAE (rad) | **path α+β (rad)** | mean tool error (mm) | max tool error (mm) | mean tool contour error (µm) | max tool contour error (µm) |")
        self.md.append("|---|---|---|---|---|---|---|---|---|")
        closed: Dict[str, Any] = {}
        for name in ("trajectory2", "trajectory4", "corner"):
            for c in ("ccs", "ccpm"):
                for model in ("thesis", "exact"):
                    run = simulate(name, c, machine=Machine.thesis(model=model), truth="exact")
                    e = np.linalg.norm(run.tool_points(tool_length)["error"], axis=1)
                    ce = run.tool_contour_error(tool_length)
                    key = f"{name}/{c}/{model}"
                    closed[key] = {"contour_ab": run.iae()["contour_ab"], "path_distance_ab": run.iae()["path_distance_ab"],
                                   "tool_mean": float(e.mean()),
                                   "tool_max": float(e.max()), "tool_contour_mean": float(ce.mean()),
                                   "tool_contour_max": float(ce.max())}
                    r = closed[key]
                    self.md.append(f"| {name} | {c} | {model} | {_fmt(r['contour_ab'])} | {_fmt(r['path_distance_ab'])} | {r['tool_mean'] * 1e3:.3f} | "
                                   f"{r['tool_max'] * 1e3:.3f} | {r['tool_contour_mean'] * 1e6:.1f} | {r['tool_contour_max'] * 1e6:.1f} |")
        ratios = {f"{n}/{mdl}": closed[f"{n}/ccpm/{mdl}"]["path_distance_ab"] / closed[f"{n}/ccs/{mdl}"]["path_distance_ab"]
                  for n in ("trajectory2", "trajectory4", "corner") for mdl in ("thesis", "exact")}
        self.md.append("\nTrue-distance CCPM/CCS ratio on the exact plant (path α+β, true pose from the exact model): "
                       + ", ".join(f"{k} {_fmt(v)}" for k, v in ratios.items()) + ".")
        if all(ratios[f"{n}/thesis"] > ratios[f"{n}/exact"] for n in ("trajectory2", "trajectory4", "corner")):
            self.md.append(" With the thesis's model in the controller CCPM's advantage shrinks or vanishes; with the "
                           "exact model it comes back: a real 3-RPS needs the exact model in the controller.\n")
        closed["ccpm/ccs"] = ratios
        self.md.append("\nThe joint-space contour errors are micro-radians; the tool sees the parasitic motion, "
                       "hundreds of micrometres, which no 3-DOF controller can remove (x, y, γ are not actuated): "
                       "the exact model removes only the part of the tool error due to mis-set legs. Compensation "
                       "belongs in path planning (plan the tool path through the exact model).\n")
        self.tables["model_error"] = {"tow": {"max_xy": float(xy.max()), "max_gamma": float(np.abs(full[:, 5]).max()),
                                              "closed_form_error": float(np.abs(xy - closed_form).max())},
                                      "trajectories": entry, "closed_loop": closed}

    @staticmethod
    def tables_trajectories() -> Sequence[str]:
        return tuple(_rps3.TRAJECTORIES)

    def hybrid(self) -> None:
        from . import plots

        self.progress("Hybrid position/force control (§3.7)")
        self.md.append("\n## Hybrid position/force control (§3.7, Fig. 3.32)\n")
        intro = len(self.md)  # the paragraph goes here once a run has told the force target
        band, after = 0.02, 1.0  # settling band (share of the force target); tilt errors counted after, s
        self.md.append(f"| controller | k_f (N/m) | final force error (N) | force settling, {band:.0%} (s) | "
                       f"max |α|,|β| error after {after:g} s (rad) | contour α+β IAE (rad) |")
        self.md.append("|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        target = ramp = 0.0
        for c in ("hybrid", "hybrid_ccs"):
            for kf in (2e4, 1e5):
                run = self.sim("hybrid", "trajectory2", c, figures=False, contact_stiffness=kf)
                if kf == 2e4:
                    p = os.path.join(self.out, "figures", f"hybrid_{c}_force.png")
                    plots.plot_force(run, path=p)
                    self.files.append(p)
                desired = run.contact_force_desired[:, 0]
                target = float(desired.max())
                ramp = float(run.t[np.argmax(desired >= target)])
                ef = desired - run.contact_force[:, 0]
                outside = np.nonzero(np.abs(ef) > band * target)[0]
                settle = float(run.t[outside[-1]]) if len(outside) else 0.0
                late = run.t >= after
                ab = float(np.max(np.abs(run.tracking_error[late, 1:])))
                iae = run.iae("thesis")
                entry[f"{c}@{kf:g}"] = {"final_force_error": float(ef[-1]), "settling_s": settle,
                                        "max_ab_error": ab, **iae}
                self.md.append(f"| {c} | {kf:g} | {ef[-1]:.2e} | {settle:.2f} | {ab:.2e} | {_fmt(iae['contour_ab'])} |")
        self.md.insert(intro, "Trajectory 2's tilt circle while pressing along +z on a surface at the start height "
                              f"(ramp to {target:g} N in {ramp:g} s); rigid-body plant, ideal drive. The thesis prints "
                              "no hybrid table; gains are this project's (`rps3.preset('trajectory2', 'hybrid')`).\n")
        self.tables["hybrid"] = entry


def run_report(out: str, progress: Callable[[str], None] = print, mcap: bool = True,
               calibration_draws: int = 10) -> Dict[str, Any]:
    """Run the whole study into folder ``out``; returns the tables dict.
    ``calibration_draws``: the built machines the calibration study draws
    (about 6 s each).
    Raises OSError when ``out`` cannot be written; a missing optional dependency leaves its section
    saying so instead.
    """
    t0 = time.perf_counter()
    s = _Study(out, progress, mcap)
    s.md.append("# rps3 — the thesis's simulation study, reproduced\n")
    s.md.append("IAE as the thesis defines it (mean absolute error; α and β summed; the leg columns sum the "
                "three legs), in its units: mm for z and legs, rad for α, β. Position laws run on the identified "
                f"ARX legs (3.26), ZOH at T = {_DT * 1e3:g} ms; force laws on the rigid-body model. “ours” is this library, "
                "“thesis” the printed value. Ratios compare CCPM with CCS in the same run set.\n")
    s.md.append("Note on the z contour column: the thesis model's path is the z axis itself, so whenever z moves "
                "the z contour error is exactly zero (all of the z error lies along the path); it is nonzero only "
                "in cycles where the rate sum vanishes (standstill fallback: contour error = whole error).\n")
    s.timing()
    s.workspace()
    note = ("Gains from Table {g}. `ccpm` is this project's CCPM: the precompensation integrated in pose space "
            "and its accumulators kept normal to the path (a departure from the thesis); `ccpm_thesis` is the "
            "thesis's CCPM as written — (3.21)–(3.22) summed in leg space with the Jacobian (2.20), no projection "
            "(see `rps3_core::control::position`). The bold columns are the true contour error, the distance of "
            "the true pose from the reference path; the thesis's contour columns are its estimate (3.13).")
    s.contour_table("3.2", "trajectory 2, CCS vs CCPM", "trajectory2", _TABLES["3.2"]["controllers"], note.format(g="3.1"))
    s.contour_table("3.4", "trajectory 4, CCS vs CCPM", "trajectory4", _TABLES["3.4"]["controllers"], note.format(g="3.3"))
    corner = trajectory("corner")
    ends = [corner.sample(t).q[1:] for t in (0.0, corner.duration / 2, corner.duration)]
    s.contour_table("3.6", "sharp corner, CCS vs CCPM", "corner", _TABLES["3.6"]["controllers"],
                    note.format(g="3.5") + " The corner's geometry is this project's definition ("
                    + " → ".join(f"({a:g}, {b:g})" for a, b in ends)
                    + f" rad, {corner.duration / 2:g} s per leg); the thesis's figure is not recoverable.")
    s.ablation()
    fc_note = ("Gains from Table {g}. Plant: rigid-body model driven through the motor and ball-screw model "
               "(3.27)–(3.43) (the thesis's screw lead K_R and efficiency η, `rps3_sim::actuator::motor`; rotor "
               "inertia unknown to the controller); the controller's computed torque uses the rigid-body model "
               "only. `fc_ccs_thesis` and `fc_ccpm_thesis` are the reading that comes closest to the thesis's "
               "numbers (no reference rate or acceleration feed-forward; `fc_ccpm_thesis` also without the "
               "projection — on trajectory 2 its precompensation drifts until a leg reaches its stroke and the "
               "fault latch ends the run, as listed under the table): see the readings table below.")
    s.contour_table("3.8", "trajectory 2, FC+CCS vs FC+CCPM", "trajectory2", _TABLES["3.8"]["controllers"],
                    fc_note.format(g="3.7"), **_options("3.8"))
    s.contour_table("3.10", "trajectory 4, FC+CCS vs FC+CCPM", "trajectory4", _TABLES["3.10"]["controllers"],
                    fc_note.format(g="3.9"), **_options("3.10"))
    s.force_readings()
    mismatch = _options("3.8-ideal")
    ideal_note = ("Same laws with an ideal drive and a plant heavier than the model "
                  f"(+{mismatch['payload_mass']:g} kg payload, {mismatch['leg_friction']:g} N·s/m leg friction): "
                  "what remains when the actuator dynamics are removed.")
    s.contour_table("3.8-ideal", "trajectory 2, force control, ideal drive with model mismatch", "trajectory2",
                    _TABLES["3.8-ideal"]["controllers"], ideal_note, figures=False, **_options("3.8-ideal"))
    s.chapter4()
    s.hybrid()
    s.gcode()
    s.planner()
    s.margins()
    s.tuning()
    s.robustness()
    s.model_error()
    s.calibration(calibration_draws)
    s.closed_loop_calibration()
    elapsed = time.perf_counter() - t0
    s.md.append(f"\n---\nGenerated by `rps3 report` in {elapsed:.1f} s. Figures in `figures/`"
                + (", MCAP logs (open in Foxglove) in `mcap/`." if mcap else "."))
    write_text(os.path.join(out, "report.md"), "\n".join(s.md) + "\n")
    write_text(os.path.join(out, "tables.json"), json.dumps(s.tables, indent=1, default=float) + "\n")
    progress(f"wrote {os.path.join(out, 'report.md')}, tables.json, {len(s.files)} figure/log files in {elapsed:.1f} s")
    return s.tables
