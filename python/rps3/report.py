"""The reproduced simulation study of the thesis: ``rps3 report --out DIR``.

Writes ``DIR/report.md`` (every table with the thesis's numbers beside ours
and the CCPM/CCS ratios), ``DIR/tables.json``, PNG figures and one MCAP log
per run. Units in the tables are the thesis's: mm for z and legs, rad for
alpha and beta.
"""

from __future__ import annotations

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
            ("(3.45), K_p, K_v read per mm (×10⁻³ in SI)", {}, {"pd": 1e-3}),
            ("(3.45), K_p, K_v ×0.1", {}, {"pd": 0.1}),
            ("(3.45), contour PI read per mm (×10³ in SI)", {}, {"contour": 1e3}),
            ("no l̇_d, l̈_d feed-forward, motor drive (`fc_ccs_thesis`)", {"feedforward": False}, {}),
            ("no l̇_d, l̈_d feed-forward, ideal drive", {"feedforward": False, "drive": "ideal"}, {}),
        ]
        cols = ["tracking_z", "tracking_ab", "contour_ab"]
        self.md.append("\n## Tables 3.8/3.10 — which reading of the force-control chapter reproduces them\n")
        self.md.append("FC+CCS, each candidate one change to the law as (3.45) writes it (Table 3.7/3.9 gains, "
                       "the tables' plant otherwise). Cells: ours / thesis, the IAE ratio — 1 is a reproduction. "
                       "The α, β columns come out when the PD acts on the measured leg rate alone (neither "
                       "l̇_d nor l̈_d fed forward: the loop is then K_p/(s² + K_v s + K_p), about 0.38 rad of "
                       "lag on trajectory 2); `fc_ccs_thesis`/`fc_ccpm_thesis` keep that reading. No candidate "
                       "gives the z columns: on trajectory 2 z stands still and every reading leaves a fraction of "
                       "the thesis's 0.53 mm; on trajectory 4 the no-feed-forward reading's ramp lag is "
                       "ż·K_v/K_p ≈ 1 mm (thesis 0.48 mm). A faulted run (the leg force limit, or an unstable "
                       "loop) shows “fault”. Also tried and not kept: a "
                       "voltage-mode drive with 0–95 % back-EMF feed-forward and RK4 steps — none came within 2× "
                       "on all columns.\n")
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
            ("ccpm, V̄ from the reference rate alone (tried beyond the thesis)", "ccpm",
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
        self.md.append("| thesis (its estimate (3.13), T = 10 ms) | " + " | ".join(_fmt(x) for x in th)
                       + " | — | — | — |")
        self.md.append("\nThe projection is what buys CCPM its gain on curved paths; the exact Jacobian and the "
                       "pose-space integration change the ratios by under 1%. Taking V̄ from the reference rate "
                       "alone (no lag, no noise) makes things worse, not better: the actual point lags the "
                       "reference along the path, and the thesis's average (Ṗ_a + Ṗ_d) points along the chord "
                       "between them — the direction of that lag — while the reference tangent reads part of the "
                       "lag as contour error.\n")
        g = entry["ccpm, geometric contour error (to the nearest path point; beyond the thesis)"]
        b = entry["+ normal projection (= ccpm)"]
        self.md.append("The geometric contour error (the controller's estimated pose measured against the path, "
                       "`contour_direction='geometric'`) removes the half-period lag of the backward-difference "
                       "estimate: at T = 10 ms CCPM/CCS goes from "
                       + ", ".join(f"{_fmt(b[f'{t}@0.01'])} to {_fmt(g[f'{t}@0.01'])} ({t})" for t, _ in trajs)
                       + "; at T = 1 ms, where estimate and geometry agree, from "
                       + ", ".join(f"{_fmt(b[f'{t}@0.001'])} to {_fmt(g[f'{t}@0.001'])}" for t, _ in trajs)
                       + ". It costs a path search per cycle (~20 µs).\n")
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
        from .planning import ruckig_time, sampled_limits, toppra_time
        from .trajectory import Trajectory

        self.progress("Planner: trajectories as short G93 blocks")
        ref = trajectory("trajectory2")
        machine = Machine.thesis()
        exact = Machine.thesis(model="exact")
        mo = machine.motion
        self.md.append("\n## The planner — trajectories as short G-code blocks\n")
        # The jerk-limited start from rest to the feed and the stop: 2·√(v/j)
        # per end at the fastest tilt rate of the programmed trajectory.
        rate = float(np.abs(ref.sample(ref.times(1e-3)).qd[:, 1:]).max())
        allowance = 2 * 2 * np.sqrt(rate / mo["tilt_jerk"])
        self.md.append(
            f"`rps3 gcode trajectory2` writes trajectory 2 ({ref.duration:g} s) as G93 inverse-time blocks with "
            "`G64 P0.01`, planned back from its start with the thesis machine's limits (`[motion]`: speed, "
            "acceleration and jerk of the legs and the pose coordinates) and its jerk limit (the default), through "
            "the exact model (as everything in this section). "
            "The shares are the worst |value| / limit over the 1 ms samples, from their differences alone (legs "
            "through the exact inverse kinematics; `rps3 plan` measures any program so). The allowance is "
            f"1 % of the programmed time plus what a jerk-limited start and stop cost, 2·√(v/j) per end at the "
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
            w = sampled_limits(planned, exact)["ratio"]
            allowed = 1.01 * ref.duration + allowance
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
            f"Limit-bound: the 0.05 s blocks of trajectories 2 and 4 and the corner, every block at {fast:g}× its "
            "feed, beyond what the limits allow, so the limits alone set the time. TOPP-RA is the time-optimal "
            "time along each plan's own path under the same speed and acceleration limits of the pose "
            "coordinates and the legs, without a jerk limit (`rps3.planning.toppra_time`, its grid doubled until "
            "the time moves under 0.1 %): a bound no plan beats. Figure: `figures/planner_limits.png` "
            "(trajectory 2, jerk-limited).\n")
        self.md.append("| trajectory | plan | planned (s) | TOPP-RA (s) | ratio | pose jerk | leg jerk |")
        self.md.append("|---|---|---|---|---|---|---|")
        fast_rows: Dict[str, Any] = {}
        for name in ("trajectory2", "trajectory4", "corner"):
            base = trajectory(name)
            text = re.sub(r"F([0-9.]+)", lambda m: f"F{float(m.group(1)) * fast:.6f}", base.to_gcode(step=0.05))
            for jerk in (True, False):
                planned = Trajectory.from_gcode(text, machine=exact, start=tuple(base.sample(0.0).q),
                                                jerk_limit=jerk, name=f"{name} x{fast:g}")
                measured = sampled_limits(planned, exact)
                optimal = toppra_time(planned, exact)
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
        self.md.append(f"\nThe planner's moves take {min(ratios):.3f}–{max(ratios):.3f}× ruckig's time (on the 1 ms "
                       "grid; its S-curve is a trapezoid smoothed over the acceleration-over-jerk time, which is "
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
        self.md.append("`engraving.ngc` (in this folder): Z plunges at 120 mm/min, A/B strokes at 6000 °/min (faster than the tilt and leg limits allow: the planner slows them) "
                       "blended within `G64 P0.02` (mm at the tool point 0.1 m below the platform), one `G61` "
                       "corner, a dwell. Planned by `rps3.Trajectory.from_gcode` under the machine's limits; "
                       "figure `figures/gcode_leg_speeds.png` shows the planned leg speeds against the drive "
                       "limit (speeds from the exact Jacobian on the planned samples, not from the planner). These "
                       "strokes are short: the acceleration limits (a share of the leg's 0.5 m/s², kept so two "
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
        """Delay and noise margins of each law (true contour error within 2× the clean run)."""
        from . import plots
        from .margins import DELAYS, NOISES, margins

        self.progress("Margins: command delay and measurement noise")
        laws = ["pid", "ccs", "ccpm_thesis", "ccpm", "fc_ccs", "fc_ccpm"]
        results = [margins(c, "trajectory2") for c in laws]
        told = margins("ccpm", "trajectory2", tell_delay=True)
        told["controller"] = "ccpm (told the delay)"
        results.insert(4, told)
        self.md.append("\n## Margins — command delay and measurement noise\n")
        self.md.append("Trajectory 2, T = 10 ms, thesis gains; the controller is not told the delay. A run passes "
                       "when it ends without a fault and its true contour error (mean path α+β) is at most 2× the "
                       "clean run's. Cells: that ratio (∞: faulted or unbounded). `rps3.margins.margins` is the "
                       "reusable code. Figure: `figures/margins.png`. “told the delay”: `tell_delay=True`, the "
                       "precompensation keeps its bandwidth below 1/(10(d+1)T) "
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
        at2 = ", ".join(f"{r['controller']} {_fmt(r['delay'][2]['path_distance_ab']) if r['delay'][2]['bounded'] else '∞'}"
                        for r in results if 2 in r["delay"])
        self.md.append(f"\nTrue contour error (mean path α+β, rad) at 2 periods of delay: {at2}. The ratios are to each "
                       "law's own clean run, so a law whose clean error is tiny (ccpm) shows large ratios where its "
                       "absolute error is still below another's.\n")
        p = os.path.join(self.out, "figures", "margins.png")
        plots.plot_margins(results, path=p)
        self.files.append(p)
        self.tables["margins"] = entry

    def tuning(self, trials: int = 200) -> None:
        """Optuna-tuned gains against the thesis's presets, judged on held-out plants and a held-out trajectory."""
        from . import plots
        from .tune import _evaluate as evaluate, plants, tune

        self.md.append("\n## Gain tuning — where tuned gains land against the thesis's presets\n")
        try:
            import optuna  # noqa: F401  (the optional extra)
        except ImportError:
            self.progress("Tuning: SKIPPED — Optuna is not installed (pip install '.[scale]')")
            self.md.append("Skipped: Optuna is not installed here (`pip install '.[scale]'`).\n")
            return
        self.progress(f"Tuning: {trials} Optuna trials per law on trajectory 2")
        self.md.append(f"`rps3 tune` ({trials} TPE trials, seed 0, T = 10 ms, trajectory 2, over 4 perturbed plants: "
                       "`--robust 4`): objective the true contour IAE at the tool point "
                       "(mean path distance z + 0.1 m × α+β), constraint tracking IAE ≤ 1.05 × the preset's "
                       "(worst plant). The tuned gains are then judged on data held out of the tuning: 8 other "
                       "perturbed plants (seed 1) on trajectory 2, and the nominal plant on trajectory 4 against "
                       "trajectory 4's own preset. Cells in µm (true contour IAE at the tool).\n")
        self.md.append("| law | preset → tuned gains (× preset) | tuning plants | held-out plants | trajectory 4 |")
        self.md.append("|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for law in ("ccs", "ccpm"):
            r = tune("trajectory2", law, trials, robust=4, seed=0)
            # The tuner's own judgement (mean objective, inf on a fault) on data it never saw;
            # gains None is each trajectory's preset.
            hp, ht = (x["value"] for x in evaluate("trajectory2", law, 0.01, [None, r.gains], plants(law, 8, 1)))
            t4p, t4t = (x["value"] for x in evaluate("trajectory4", law, 0.01, [None, r.gains], [{}]))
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
        from .robustness import gain_map, monte_carlo, summary

        self.progress("Robustness: Monte Carlo and gain maps")
        self.md.append("\n## Robustness — Monte Carlo and (K_v, K_i) maps\n")
        self.md.append(f"`rps3 robustness`: {samples} draws per law on trajectory 2 (T = 10 ms) of command delay 0–3 "
                       "periods, measurement noise 0–5 µm, each leg's time constant ×0.7–1.3 (position laws), "
                       "payload 0–0.5 kg and leg friction 0–10 N·s/m (force laws); a draw passes when it runs "
                       "without a fault and its true contour error is within 2× the clean run's (the margins' "
                       f"judgement). Maps: {grid}×{grid} log grid over ×0.1…×10 of the pair (CCPM: the "
                       "precompensation K_v, K_i of (3.17); FC laws: K_v, K_p of (3.45)).\n")
        self.md.append("| law | bounded | within 2× | median ratio | 90 % ratio | map: stable cells |")
        self.md.append("|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for law in ("ccs", "ccpm", "fc_ccpm"):
            draws = monte_carlo("trajectory2", law, samples)
            gm = gain_map("trajectory2", law, grid)
            sm = summary(draws)
            stable = float(np.mean(np.isfinite(gm["ratio"])))
            self.md.append(f"| {law} | {sm['bounded']:.0%} | {sm['within_tolerance']:.0%} | "
                           f"{_fmt(sm['ratio_median'])} | {_fmt(sm['ratio_p90'])} | {stable:.0%} |")
            entry[law] = {**sm, "map_gains": list(gm["gains"]), "map_stable_share": stable}
            p = os.path.join(self.out, "figures", f"robustness_{law}.png")
            plots.plot_robustness(draws, gm, title=f"{law} on trajectory 2", path=p)
            self.files.append(p)
        self.tables["robustness"] = entry

    def leg_table(self, key: str, title: str, traj: str, note: str, kd_variant: bool = True, **options: Any) -> None:
        self.progress(f"Table {key}: {title}")
        self.md.append(f"\n## Table {key} — {title}\n\n{note}\n")
        self.md.append("| controller | source | leg 1 (mm) | leg 2 (mm) | leg 3 (mm) |")
        self.md.append("|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        variants = [("open_loop", "open_loop", None), ("pid", "pid", None)]
        kd = preset(traj, "pid")["kd"] if kd_variant else 0.0
        if kd > 1e3:
            variants.append(("pid (k_d = 0.5/mm)", "pid", {"kd": 0.5e3}))
        for label, c, gains in variants:
            run = self.sim(key, traj, c, figures=(label == "pid"), gains=gains, **options)
            legs = np.mean(np.abs(run.leg_position_error), axis=0) * 1e3
            entry[label] = {"leg1": legs[0], "leg2": legs[1], "leg3": legs[2], **run.iae("thesis")}
            self.md.append(f"| {label} | ours | " + " | ".join(_fmt(x) for x in legs) + " |")
            if gains is None:
                self.md.append(f"| {c} | thesis (rig) | " + " | ".join(_fmt(x) for x in THESIS[key][c]) + " |")
        if kd > 1e3:
            self.md.append(f"\nTable {key}'s k_d = {kd / 1e3:g}/mm was tuned on the rig, whose drives take pulse-train "
                           "commands; on the identified model (3.26) at T = 10 ms that derivative gain makes the loop "
                           "sluggish. The extra row keeps its P and I gains with chapter 3's k_d = 0.5/mm.\n")
        self.tables[key] = entry

    def chapter4(self) -> None:
        """Chapter 4 predicted by the identified rig model (``rps3.rig``), then
        the identification and the per-cell ratios to the rig."""
        from . import rig

        m = rig.machine()
        opts = dict(dt=rig.DT, machine=m, **rig.OPTIONS)
        note = ("Chapter 4 **predicted** by the rig model identified from the thesis's own measurements "
                "(section “The rig model” below: `plant='rig'`, the card's 0.1 s targets in 1 µm pulses, "
                "position-mode drives, the 1 µm scale read every 10 ms, T = 10 ms; parameters from "
                "`machines/thesis.toml` `[rig]`, fitted to Table 4.1 and the open-loop row of Tables 4.2/4.3 "
                "only). The thesis's rows are measurements on the rig. The contour α+β column is the "
                "controller's estimate (3.13) from its measurements, as the rig's is; the bold columns are the "
                "true distance. The rig ran the thesis's CCPM: compare its CCPM row with our `ccpm_thesis` "
                "row (this project's `ccpm` beside it never ran there). The card gets the planned trajectory "
                "and the control signal (§4.4's steps). These are the Rust study's chapter-4 runs "
                "(`rps3_sim::study::Table::T4_*`, `RIG_PLANT`); the old rig-like stand-in on the ARX legs "
                "(`rps3_sim::study::RIG`: 1 µm noise, a period of delay, leg 2 slowed) stays available as settings.")
        # The runs are the core's chapter-4 tables (rps3_sim::study::Table::T4_*): trajectory,
        # controllers and options from there.
        self.leg_table("4.6", "uncoupled PID vs open loop, trajectory 2 (Table 4.4 gains), rig model",
                       _TABLES["4.6"]["trajectory"], note, kd_variant=False, **opts)
        self.leg_table("4.7", "uncoupled PID vs open loop, straight line (Table 4.5 gains), rig model",
                       _TABLES["4.7"]["trajectory"], note, kd_variant=False, **opts)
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
        self.md.append(
            "What a command went through on the rig (§4.1, §4.4), as `rps3_sim::sim::RigPlant`: every 0.1 s the "
            "card takes the latest command as each leg's target in whole 1 µm pulses and emits the difference as "
            "a pulse train over the next 0.1 s (at most 2.4 Mpps, else the run's `saturated` flag); each "
            "position-mode drive follows its pulse count through a delay τ and a second-order loop (ω, ζ); the "
            "scale reads 1 µm every 10 ms and the controller runs on each reading (T = 10 ms). Why this structure: "
            "the open-loop leg IAE over the mean leg speed is 0.100 s on all three legs and all three trajectories "
            "(trajectory 2: 1.1717 mm at 11.74 mm/s; fast circle 2.6845 at 27.4; line 0.343 at 3.45), the period "
            "at which the thesis sent points; a drive of its own adds little (the thesis: “the servo motors "
            "respond very fast”).\n")
        self.md.append(
            "**What the card gets** follows the thesis's own list of experiment steps (§4.4): the planned "
            "trajectory through inverse kinematics, in pulses (step 2), plus the control signal the PID "
            "computes from the errors (steps 5, 7 and, for CCPM, 10). The law's output is therefore an offset on "
            "the next commanded position: the gains are per mm, so 250/mm corrects a 1 mm error by 0.25 mm, "
            "while as an added pulse rate the same gain would move 0.025 mm per point — too weak to halve the "
            "open-loop error as Table 4.6 shows. CCPM's precompensated leg reference `L_f` (3.22) enters through "
            "the position error `L_f − L` (3.23)–(3.24) only; step 2 sends the planned trajectory, not `L_f`. "
            "Feeding `L_f` to the card directly as well (scenario option `feed_precompensation=True`, the first "
            "structure below) gives the precompensation the full K_v = 25/s through the card's 0.1 s hold — an "
            "integrator loop with K_v·0.1 s = 2.5 > π/2, which oscillates (its CCPM contour estimates are 4–5× "
            "the rig's).\n")
        self.md.append(
            f"**The rig's CCPM row is predicted by the thesis's CCPM** (`{rig.RIG_CCPM}`: leg-space Euler sums, "
            "Jacobian (2.20), no normal projection): that is the algorithm that ran on the rig. This project's "
            "`ccpm` (pose-space integration, accumulators kept normal to the path) never ran there; its numbers "
            "on the rig model are shown beside and scored apart.\n")
        self.md.append(
            "**Table 4.1 is weighted low** (×0.1 on delay and rise, 0 on settling; the overshoot kept at weight "
            "1): leg 3's step (delay 0.25 s, rise 0.5 s) would make it lag about three times leg 1 on a "
            "trajectory, yet its open-loop IAE equals leg 1's to 0.1 %; leg 1's settling time (0.1 s) is "
            "shorter than its own rise time (0.2 s); the step's size and sampling are not given. The steps "
            "cannot describe the drives as they move on trajectories, so they may not pull the fit there.\n")
        self.md.append("Fitted (`rps3 rig fit --write`, scipy least squares, 9 parameters, from three starts — slow, "
                       "medium and fast drives — the lowest cost kept):\n")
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
        own = {(c.table, c.row, c.column): c for c in pred["other_ccpm"]}
        alt_cells = [own.get((c.table, c.row, c.column), c) for c in cells]
        alt = rig.score(alt_cells)
        self.md.append(f"\n**Prediction** — {sc['cells']} held-out cells: the fast circle (Tables 4.2/4.3, second "
                       "row), Table 4.6's PID row, Table 4.7's two rows, and Tables 4.8–4.10, 4.12, 4.13, rows CCS "
                       "and CCPM, columns tracking z, tracking α+β, contour α+β (the estimate, like the rig's) and "
                       "legs (contour z left out: ~1e-9 mm). Beside the model, a pure 0.1 s lag of the reference "
                       "(the controller ignored: the same numbers for every law; its contour and z errors on a "
                       "still z are zero). Targets: 70 % within 1.5×, 14 of 20 directions.\n")
        self.md.append("| | within 1.5× | within 2× | median ratio | worst ratio | CCPM-vs-CCS direction right | "
                       "of the pairs the rig tells apart (> 10 %) |")
        self.md.append("|---|---|---|---|---|---|---|")
        for label, s_, name in ((f"rig model, CCPM row by `{rig.RIG_CCPM}`", sc, "model"),
                                ("rig model, CCPM row by this project's `ccpm`", alt, "model"),
                                ("pure 0.1 s lag", sc, "pure_lag")):
            r, d = s_[name], s_["direction"]
            clear = rig.clear_directions(alt_cells if s_ is alt else cells)
            self.md.append(f"| {label} | {r['within_1_5']:.0%} | {r['within_2']:.0%} | {_fmt(r['median_ratio'])} | "
                           f"{_fmt(r['worst_ratio'])} | {d[name]} of {d['pairs']} | {clear[name]} of {clear['pairs']} |")
        self.md.append("\n**Every candidate structure** (`rps3.rig.STRUCTURES`, each scored again here). The rig "
                       "model was chosen on the grounds above — the thesis's steps and the algorithm the rig ran — "
                       "before its score was known, but after seeing how `ccpm_thesis` ran under the 10 ms reading "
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
        self.md.append("| structure | within 1.5× | within 2× | median | worst | directions | runs that faulted |")
        self.md.append("|---|---|---|---|---|---|---|")
        for h in history:
            r, d = h["score"]["model"], h["score"]["direction"]
            self.md.append(f"| {h['label']} | {r['within_1_5']:.0%} | {r['within_2']:.0%} | {_fmt(r['median_ratio'])} | "
                           f"{_fmt(r['worst_ratio'])} | {d['model']} of {d['pairs']} | {', '.join(h['faults']) or '—'} |")
        starts = []
        if fits_ok:
            self.md.append("\n**Robustness to the fit**: the cost has several nearly equal minima (the data pin the total "
                           "lag, not how the drive shares it). The chosen structure from each start:\n")
            self.md.append("| start (τ, ω, ζ) | cost | τ (ms) | ω (rad/s) | within 1.5× | within 2× | directions |")
            self.md.append("|---|---|---|---|---|---|---|")
            for x0 in rig.STARTS:
                f = rig.fit_from(x0)
                s_ = rig.score(rig.predict(rig.machine(f.params))["cells"])
                starts.append({"start": list(x0), "cost": f.cost, "params": list(f.params), "score": s_})
                self.md.append(f"| {x0[0] * 1e3:g} ms, {x0[3]:g}, {x0[6]:g} | {f.cost:.4f} | "
                               + ", ".join(f"{v * 1e3:.2g}" for v in f.delay) + " | "
                               + ", ".join(f"{v:.0f}" for v in f.frequency)
                               + f" | {s_['model']['within_1_5']:.0%} | {s_['model']['within_2']:.0%} | "
                               f"{s_['direction']['model']} of 20 |")
        firm = self.rig_robustness(sc, cells)
        from . import plots

        fig = os.path.join(self.out, "figures", "rig_prediction.png")
        plots.plot_rig_prediction(cells, path=fig)
        self.files.append(fig)
        self.md.append("\nEvery cell (figure `figures/rig_prediction.png`: model/rig per cell, pure lag beside, the "
                       "1.5× and 2× bands):\n")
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
        self.md.append(
            "\n**Where it predicts the rig and where not.** The open loop and the straight line are the card's "
            "0.1 s lag and are predicted to within ~10 % (fast circle, Table 4.7); CCS on the smooth paths "
            "lands its tracking and leg columns within ~1.3×; the thesis's CCPM on one lap of trajectory 2, on "
            "trajectory 4 and on the corner lands its tracking α+β, contour estimate and leg columns within "
            "~1.25× (corner legs and tracking ~1.9×). It misses: (1) **the second lap of the validation circle**: "
            "the thesis's CCPM keeps no projection, so its leg-space offset drifts along the path — by tens of mm "
            "in `L_f` by the second lap in the model, the platform's z error growing to ~2 mm (z 14× the rig's, "
            "contour 10×) — while the rig ran both laps with a bounded, periodic error (§4.4 (5)). So the model "
            "does not reproduce how the rig's CCPM stayed bounded, and its agreement on one lap may owe part "
            "to that drift. Inside the model the thesis's precompensated reference `L_f` wanders far from the "
            "planned one even on one lap — up to " + offsets + ": where it strays far, the legs stay much "
            "closer to the reference, because the offset reaches them only through the PID's small gains. The thesis logs "
            "errors only, so whether the rig's `L_f` did the same cannot be checked; if its CCPM leg column is "
            "the feed error `L_f − L` (3.23) rather than `IK(q_d) − L`, it did not; (2) the CCS contour estimate comes out about half the rig's on the circles (0.09× "
            "on the spiral), while the thesis's CCPM row lands near the rig's. Late reads, a longer card period "
            "and scale noise — the thesis names the first two without a size — raise both rows together (see "
            "“How firmly the prediction stands”), so no floor under the estimate explains it: most wrong "
            "directions are in the contour column because in the model the thesis's CCPM through this card "
            "does not beat CCS at the contour on most paths, where on the rig it did on every one; (3) the uncoupled PID of Table 4.4 (k_d = 45/mm at T = 10 ms) rings on "
            "legs 2 and 3 (1.3–1.9×; the run leaves the stroke at 2.4 s); (4) the spiral's z tracking (rig "
            "0.18 mm with z commanded still) is a per-leg hardware error the model has only through the three "
            "drives; (5) the z directions are coin flips where the rig's two rows differ by 0.5 % (4.9) or 9 % "
            "(4.10).\n")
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
            "calibration data cannot tell them apart. Each predicts the same 54 cells:\n")
        self.md.append("| models | within 1.5× (min / median / max) | within 2× | directions (of 20) |")
        self.md.append("|---|---|---|---|")
        if models:
            get = lambda k: np.array([x["score"]["model"][k] for x in models])  # noqa: E731
            dirs = np.array([x["score"]["direction"]["model"] for x in models])
            span = lambda a, f: f"{f(a.min())} / {f(float(np.median(a)))} / {f(a.max())}"  # noqa: E731
            pct = lambda v: f"{v:.0%}"  # noqa: E731
            self.md.append(f"| {len(models)} calibration-equivalent | {span(get('within_1_5'), pct)} | "
                           f"{span(get('within_2'), pct)} | {span(dirs, lambda v: f'{v:g}')} |")
            met = int(np.sum(get("within_1_5") >= 0.7 - 1e-12))
        self.md.append(f"| identified | {identified['model']['within_1_5']:.0%} | {identified['model']['within_2']:.0%} | "
                       f"{identified['direction']['model']} |")
        if models:
            self.md.append(f"\n{met} of the {len(models)} calibration-equivalent models put 70 % or more of the cells "
                           f"within 1.5×: the identified model's {identified['model']['within_1_5']:.0%} is within "
                           "what the calibration data leave open, not a firm margin over the target.")
        self.md.append(
            "\nThe effects the thesis names but does not size (§4.4, closing remarks), each on the closed-loop runs "
            "only — the open-loop runs pin the 0.1 s lag — with the identified drives:\n")
        self.md.append("| effect | value | within 1.5× | within 2× | directions | pairs missed beyond the identified "
                       "model's | faulted |")
        self.md.append("|---|---|---|---|---|---|---|")
        shown = set()
        for x in h["effects"]:
            extra = [m for m in x["missed"] if m not in h["missed"]]
            s_ = x["score"]
            label = "″" if x["key"] in shown else x["effect"]
            shown.add(x["key"])
            self.md.append(f"| {label} | {x['value']:g} | {s_['model']['within_1_5']:.0%} | "
                           f"{s_['model']['within_2']:.0%} | {s_['direction']['model']} of 20 | "
                           f"{', '.join(extra) or '—'} | {', '.join(x['faults']) or '—'} |")
        counts = [x["score"]["direction"]["model"] for x in models + h["effects"]]
        by = {(c.table, c.row): c.measured for c in cells if c.column == "contour_ab"}
        rig_better = sum(by[(k, "ccpm")] < by[(k, "ccs")] for k in rig.CONTOUR_TABLES)
        contour = [m for m in h["missed_always"] if m.endswith("contour_ab")]
        self.md.append(
            f"\nThe identified model misses {', '.join(h['missed'])}; every variant above misses "
            f"{', '.join(h['missed_always']) or 'none of them'} too, and no variant gets more than "
            f"{max(counts + [identified['direction']['model']])} of the 20 directions right. So the direction "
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
        a = np.linspace(*self.machine.alpha_range, 61)
        zmin, zmax = self.machine.workspace(a, a)
        p = os.path.join(self.out, "figures", "fig_2_22_workspace.png")
        plots.plot_workspace(self.machine, a, a, path=p)
        self.files.append(p)
        reach = np.isfinite(zmin)
        self.md.append("\n## Fig. 2.22 — workspace\n")
        self.md.append(f"Reachable z range over a 61×61 (α, β) grid in ±{self.machine.alpha_range[1]:g} rad under the stroke and TOW limits "
                       f"(closed form per tilt): {reach.mean() * 100:.1f}% of the tilts are reachable; at zero tilt "
                       f"z ∈ [{zmin[30, 30] * 1e3:.1f}, {zmax[30, 30] * 1e3:.1f}] mm; the largest z span is "
                       f"{np.nanmax(zmax - zmin) * 1e3:.1f} mm. Figure: `figures/fig_2_22_workspace.png`.\n")
        v = trajectory("trajectory3").check(self.machine)
        self.md.append(f"Feasibility: trajectory 3 is **infeasible** — {v.message} at t = {v.time:.3f} s; "
                       "the study uses trajectories 2, 4 and the corner.\n" if v else "Trajectory 3: feasible.\n")
        self.tables["2.22"] = {"reachable_fraction": float(reach.mean()),
                               "zero_tilt": [float(zmin[30, 30]), float(zmax[30, 30])],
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
        self.md.append(
            f"{draws} built machines drawn from the drawing (joint coordinates within ±0.5 mm, revolute axes "
            "within ±0.5°, leg offsets within ±0.2 mm, the tracker's target within ±1 mm of 50 mm above the "
            "platform centre, the tracker frame anywhere), measured with 1 µm leg and 5 µm tracker noise at 30 "
            "poses — planned (`rps3 calibrate --plan`, D-optimal) or random — and calibrated "
            "(`rps3.calibrate`, exact model, soft-L1 loss). Tool-point error on 200 held-out random poses "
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
        self.md.append(
            f"{draws} more built machines drawn as above, calibrated from a 6-D probe's poses (30 planned poses, "
            "5 µm and 5 µrad probe noise, 1 µm leg noise: a probe measures in the machine's own frames, so the "
            "reference and the true pose share them and no alignment enters), then trajectory 2 (T = 10 ms, "
            "the thesis's gains) run on the built machine with the drawing, the calibrated machine or the built "
            "machine itself as the controller's model (`rps3.simulate(..., true_machine=)`). True path "
            "distance of the built machine's pose (z in µm, (α, β) in µrad) and of its tool tip 0.1 m below "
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
        a = np.linspace(*self.machine.alpha_range, 39)
        A, B = np.meshgrid(a, a, indexing="ij")
        q = np.column_stack([np.full(A.size, 0.28), A.ravel(), B.ravel()])
        full = exact.full_pose(q)
        xy = np.hypot(full[:, 0], full[:, 1])
        closed_form = h / 2 * (1 - np.cos(q[:, 1]) * np.cos(q[:, 2]))
        self.md.append(f"Over the TOW tilts (39×39 grid, z = 280 mm): parasitic |(x, y)| up to "
                       f"{xy.max() * 1e3:.3f} mm, |γ| up to {np.abs(full[:, 5]).max():.4f} rad; the closed form "
                       f"(h/2)(1 − cos α cos β) matches to {np.abs(xy - closed_form).max():.1e} m.\n")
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
        self.md.append("Trajectory 2's tilt circle while pressing along +z on a surface at the start height "
                       "(ramp to 20 N in 0.5 s); rigid-body plant, ideal drive. The thesis prints no hybrid table; "
                       "gains are this project's (`rps3.preset('trajectory2', 'hybrid')`).\n")
        self.md.append("| controller | k_f (N/m) | final force error (N) | force settling, 2% (s) | max |α|,|β| error after 1 s (rad) | contour α+β IAE (rad) |")
        self.md.append("|---|---|---|---|---|---|")
        entry: Dict[str, Any] = {}
        for c in ("hybrid", "hybrid_ccs"):
            for kf in (2e4, 1e5):
                run = self.sim("hybrid", "trajectory2", c, figures=False, contact_stiffness=kf)
                if kf == 2e4:
                    p = os.path.join(self.out, "figures", f"hybrid_{c}_force.png")
                    plots.plot_force(run, path=p)
                    self.files.append(p)
                ef = run.contact_force_desired[:, 0] - run.contact_force[:, 0]
                outside = np.nonzero(np.abs(ef) > 0.02 * 20.0)[0]
                settle = float(run.t[outside[-1]]) if len(outside) else 0.0
                late = run.t >= 1.0
                ab = float(np.max(np.abs(run.tracking_error[late, 1:])))
                iae = run.iae("thesis")
                entry[f"{c}@{kf:g}"] = {"final_force_error": float(ef[-1]), "settling_s": settle,
                                        "max_ab_error": ab, **iae}
                self.md.append(f"| {c} | {kf:g} | {ef[-1]:.2e} | {settle:.2f} | {ab:.2e} | {_fmt(iae['contour_ab'])} |")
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
                "ARX legs (3.26), ZOH at T = 10 ms; force laws on the rigid-body model. “ours” is this library, "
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
    s.contour_table("3.6", "sharp corner, CCS vs CCPM", "corner", _TABLES["3.6"]["controllers"],
                    note.format(g="3.5") + " The corner's geometry is this project's definition "
                    "((−0.2, 0) → (0, 0.2) → (0.2, 0) rad, 3.5 s per leg); the thesis's figure is not recoverable.")
    s.ablation()
    fc_note = ("Gains from Table {g}. Plant: rigid-body model driven through the motor and ball-screw model "
               "(3.27)–(3.43) (K_R = 0.637 mm/rad, η = 0.9, rotor inertia unknown to the controller); the "
               "controller's computed torque uses the rigid-body model only. `fc_ccs_thesis` and "
               "`fc_ccpm_thesis` are the reading that comes closest to the thesis's numbers (no reference "
               "rate or acceleration feed-forward; `fc_ccpm_thesis` also without the projection — on "
               "trajectory 2 its precompensation drifts until leg 3 reaches the stroke minimum at ≈ 6.1 s "
               "and the fault latch ends the run): see the readings table below.")
    s.contour_table("3.8", "trajectory 2, FC+CCS vs FC+CCPM", "trajectory2", _TABLES["3.8"]["controllers"],
                    fc_note.format(g="3.7"), **_options("3.8"))
    s.contour_table("3.10", "trajectory 4, FC+CCS vs FC+CCPM", "trajectory4", _TABLES["3.10"]["controllers"],
                    fc_note.format(g="3.9"), **_options("3.10"))
    s.force_readings()
    ideal_note = ("Same laws with an ideal drive and a plant heavier than the model (+0.1 kg payload, 5 N·s/m "
                  "leg friction): what remains when the actuator dynamics are removed.")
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
