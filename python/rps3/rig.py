"""The rig as it was: a drive model identified from the thesis's own
measurements, and chapter 4 predicted with it.

The model (``rps3_sim::sim::RigPlant``, ``plant="rig"``): every command
period (0.1 s: the thesis sent a point every 0.1 s) the PC hands the card one
target per leg in whole pulses (1 µm); the card spreads the difference as a
pulse train over the next period (at most 2.4 Mpps, else saturated); each
leg's position-mode drive follows its pulse count through a pure delay τ and
a second-order loop (ω, ζ); the scale reads 1 µm. The controller runs
on every 10 ms reading of the scale (T = 10 ms, the thesis's (4.2) and
§3.4 gains), the card taking the latest command as its next target every
0.1 s. What the card gets follows the thesis's experiment steps (§4.4): the
planned trajectory through inverse kinematics in pulses (step 2) plus the
control signal (steps 5, 7, 10) — ``reference_feedforward``, the law's output
an offset on the next commanded position (the gains are per mm of error:
250/mm corrects a 1 mm error by 0.25 mm; read as a pulse rate the same gain
would move 0.025 mm per point, far too weak to halve the open-loop error as
Table 4.6 shows). CCPM's precompensated leg reference ``L_f`` (3.22) enters
through the position error ``L_f − L`` (3.23)–(3.24) only, not the card's
feed (``feed_precompensation=False``; the first structure of
:data:`STRUCTURES` feeds it to the card as well).

The rig's CCPM row is predicted by the thesis's CCPM as written
(``ccpm_thesis``, :data:`RIG_CCPM`): that is the algorithm that ran on the
rig. This project's ``ccpm`` (normal projection, pose-space integration)
never ran there; its numbers on the rig model are shown beside, scored
apart.

Identification (:func:`fit`, scipy's least squares — a test/optional
dependency): the nine drive parameters (τ, ω, ζ per leg) against the
trajectory-2 row of Tables 4.2/4.3 (open loop: three leg IAEs, z and α+β)
and Table 4.1 (step metrics), nothing else, from three starts (slow, medium
and fast drives, :data:`STARTS`), the lowest cost kept. Table 4.1 is weighted
low (×0.1 on delay and rise, 0 on settling): it cannot describe the drives as
they move on trajectories — leg 3's step (delay 0.25 s, rise 0.5 s) would
lag about three times leg 1's, yet its open-loop IAE equals leg 1's to
0.1 %, and leg 1's settling time (0.1 s) is shorter than its own rise time
(0.2 s); the step's size and sampling are not given. Its overshoots (all
below 0.03 %) say the drives do not overshoot; that part is kept (weight 1
on the overshoot in %).

Prediction (:func:`predict`): with those parameters fixed, every other
chapter-4 experiment, beside the rig's numbers and beside a pure 0.1 s lag
of the reference (a model that ignores the controller altogether).
:data:`STRUCTURES` lists every structure scored against the held-out
cells, and :func:`structures` scores each again.

How firmly it stands (:func:`robustness`): the same prediction by every
calibration-equivalent drive parameter set (:func:`equivalent_models`: drawn
at random, kept if the calibration data cannot reject them), and by the
identified model under each effect the thesis names without a size
(:data:`EFFECTS`, on the closed-loop runs only), with the direction pairs
every variant misses (:func:`missed_pairs`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _rps3
from ._rps3 import ArgumentError
from ._validate import as_vector
from .machine import THESIS_MACHINE_FILE, Machine
from .simulation import preset, simulate
from .trajectory import Trajectory, trajectory

#: The rig's control period: the scale is read every 10 ms (get_position can
#: go no faster), the controller runs on each reading (4.2) with T = 10 ms;
#: the card takes the latest command as its next target every 0.1 s.
DT = 0.01
_TABLES = {t["key"]: t for t in _rps3._thesis_tables()}
#: Options of every rig run — chapter 4's tables' (``rps3_sim::study::RIG_PLANT``):
#: the rig plant, the 1 µm scale read every 10 ms.
OPTIONS: Dict[str, Any] = dict(_TABLES["4.8"]["options"])
#: The scale: 1 µm, read every 10 ms.
SENSOR: Dict[str, Any] = {k: v for k, v in OPTIONS.items() if k != "plant"}
#: Two readings of how commands reached the card (1 µm pulses, 2.4 Mpps):
#: ``card`` — every command, reference and correction, through a 0.1 s
#: target period (the model the report uses); ``points`` — the PC's planned
#: points every 0.1 s, each reached one period later, the controller's
#: corrections to the card every 10 ms (tried second, after ``card``'s
#: held-out results were known; reported beside it, not chosen).
READINGS: Dict[str, Dict[str, float]] = {
    "points": dict(command_period=0.01, point_period=0.1, pulse=1e-6, max_pulse_rate=2.4e6),
    "card": dict(command_period=0.1, point_period=0.0, pulse=1e-6, max_pulse_rate=2.4e6),
}
READING = "card"
#: The model controller that predicts the rig's CCPM row: the thesis's CCPM
#: as written, the algorithm the rig ran.
RIG_CCPM = "ccpm_thesis"
#: The fit's starts (τ s, ω rad/s, ζ per leg): slow, medium and fast drives.
STARTS = ([0.01] * 3 + [60.0] * 3 + [1.0] * 3, [1e-3] * 3 + [150.0] * 3 + [0.8] * 3,
          [2e-3] * 3 + [300.0] * 3 + [0.7] * 3)
SUBSTEP = 1e-3
#: The pure-lag model's lag, s.
PURE_LAG = 0.1

#: Table 4.1 per leg: overshoot %, delay s, rise s, settling s.
TABLE_4_1 = np.array([_TABLES["4.1"]["thesis"][f"leg{i}"] for i in (1, 2, 3)])
TABLE_4_2: Dict[str, List[float]] = dict(_TABLES["4.2"]["thesis"])
TABLE_4_3: Dict[str, List[float]] = dict(_TABLES["4.3"]["thesis"])
#: Weights of Table 4.1's columns in the fit (see the module docs).
STEP_WEIGHTS = np.array([1.0, 0.1, 0.1, 0.0])
#: Parameter bounds: τ (s), ω (rad/s), ζ.
BOUNDS = (np.array([0.0] * 3 + [2.0] * 3 + [0.3] * 3), np.array([0.3] * 3 + [1000.0] * 3 + [3.0] * 3))


def rig_parameters(delay: Sequence[float], frequency: Sequence[float], damping: Sequence[float],
                   reading: str = READING, card: Optional[Dict[str, float]] = None) -> Dict[str, Any]:
    """A machine's identified drive chain (``Machine.with_rig``): the three
    legs' delay, frequency and damping on the card of ``reading`` (see
    :data:`READINGS`), or on ``card`` if given. Raises
    :class:`rps3.ArgumentError` for an unknown ``reading``."""
    if card is None:
        if reading not in READINGS:
            raise ArgumentError(f"reading must be one of {', '.join(sorted(READINGS))}, got {reading!r}")
        card = READINGS[reading]
    return dict(card, delay=[float(x) for x in delay], frequency=[float(x) for x in frequency],
                damping=[float(x) for x in damping], substep=SUBSTEP)


def machine(params: Optional[np.ndarray] = None, reading: str = READING) -> Machine:
    """The thesis machine with rig parameters ``params`` (τ₁₋₃, ω₁₋₃, ζ₁₋₃)
    under ``reading``; None: the identified ones, from the shipped machine
    description file. Raises :class:`rps3.ArgumentError` for ``params``
    that are not nine finite numbers, a parameter the machine file refuses
    (a negative delay, say) or an unknown ``reading``."""
    shipped = Machine.from_file(THESIS_MACHINE_FILE)
    if params is None:
        return shipped
    p = as_vector(params, "params", 9)
    return shipped.with_rig(rig_parameters(p[0:3], p[3:6], p[6:9], reading))


def with_card(m: Machine, **card: float) -> Machine:
    """``m`` with some of its card's settings (``command_period``,
    ``point_period``, ``pulse``, ``max_pulse_rate``) changed, its drives and
    everything else kept. Raises :class:`rps3.ArgumentError` for a machine
    without a rig, a setting the card does not have, or a value the machine
    file refuses."""
    if m.rig is None:
        raise ArgumentError("with_card: the machine has no [rig] group")
    unknown = set(card) - set(READINGS[READING])
    if unknown:
        raise ArgumentError(f"with_card: no card setting {sorted(unknown)[0]!r}")
    return m.with_rig({k: float(v) for k, v in card.items()})


# -- measures ------------------------------------------------------------------


def step_metrics(t: np.ndarray, y: np.ndarray, final: float) -> Tuple[float, float, float, float]:
    """Overshoot (%), delay time (to 50 %), rise time (10 → 90 %) and settling
    time (last exit from ±2 %) of a step response ``y`` (from 0 to ``final``)
    sampled at ``t`` from the command.
    ``t``, ``y`` (N,) of one length, s and the response's unit. Never raises: a response that never
    reaches a level gives that level's time as the last sample's.
    """
    r = y / final
    over = max(0.0, float(r.max()) - 1.0) * 100.0
    cross = lambda level: float(np.interp(level, np.maximum.accumulate(r), t))  # noqa: E731
    delay = cross(0.5)
    rise = cross(0.9) - cross(0.1)
    outside = np.flatnonzero(np.abs(r - 1.0) > 0.02)
    settle = float(t[outside[-1] + 1]) if len(outside) and outside[-1] + 1 < len(t) else float(t[-1])
    return over, delay, rise, settle


def step_response(m: Machine, amplitude: float = 2e-3, dt: float = 0.01) -> np.ndarray:
    """Table 4.1's measures of the model, per leg: an open-loop step of the
    platform height by ``amplitude`` (every leg about as much), commanded at a
    card period boundary and read by the 1 µm scale every ``dt``.
    Raises :class:`rps3.ArgumentError` for a machine without a rig or a bad ``amplitude`` or ``dt``
    (as :func:`rps3.simulate` checks them).
    """
    q0 = m.home_pose()
    q1 = q0 + np.array([amplitude, 0.0, 0.0])
    t_step, t_end = 0.1, 6.0
    t = np.array([0.0, t_step - 1e-6, t_step, t_end])
    traj = Trajectory.from_samples(t, np.array([q0, q0, q1, q1]), np.zeros((4, 3)), np.zeros((4, 3)), name="step")
    run = simulate(traj, "open_loop", dt=dt, machine=m, plant="rig", quantization=1e-6)
    after = run.t >= t_step - 1e-9
    l0 = m.inverse_kinematics(q0)
    final = m.inverse_kinematics(q1) - l0
    out = []
    for i in range(3):
        y = run.lengths[after, i] - l0[i]
        out.append(step_metrics(run.t[after] - t_step, y, final[i]))
    return np.array(out)


@dataclass
class Cell:
    """One number of chapter 4: where it is (table, row, column), what the rig
    measured, what the model and the pure lag predict."""

    table: str
    row: str
    column: str
    measured: float
    predicted: float
    pure_lag: float
    #: The true contour distance beside a contour estimate (None elsewhere).
    true_distance: Optional[float] = None
    #: The model controller whose run gave ``predicted`` (the row's own law
    #: but for the rig's CCPM row: :data:`RIG_CCPM`).
    controller: str = ""

    @property
    def ratio(self) -> float:
        return self.predicted / self.measured

    @property
    def lag_ratio(self) -> float:
        return self.pure_lag / self.measured


def _legs_mm(run: Any) -> np.ndarray:
    return np.mean(np.abs(run.leg_position_error), axis=0) * 1e3


def _lagged(traj: Trajectory, m: Machine, dt: float = DT, lag: float = PURE_LAG) -> Dict[str, Any]:
    """The pure-lag model: the platform a fixed ``lag`` behind the reference,
    measured the way the runs are (IAE over the control samples; contour as
    the lagged pose's distance from the path)."""
    from .simulation import _distance_to_polyline

    t = np.arange(0.0, traj.duration + 1e-9, dt)
    qd = traj.sample(t).q
    qa = traj.sample(np.maximum(t - lag, 0.0)).q
    ld = m.inverse_kinematics(qd, check=False)
    la = m.inverse_kinematics(qa, check=False)
    legs = np.mean(np.abs(ld - la), axis=0) * 1e3
    fine = traj.sample(np.arange(0.0, traj.duration + 1e-9, 0.001)).q
    ab = lambda q: np.column_stack([q[:, 1], q[:, 2], np.zeros(len(q))])  # noqa: E731
    contour_ab = float(np.mean(_distance_to_polyline(ab(qa), ab(fine), None)))
    return {"legs": legs, "leg_position": float(legs.sum()), "tracking_z": float(np.mean(np.abs(qd[:, 0] - qa[:, 0])) * 1e3),
            "tracking_ab": float(np.mean(np.abs(qd[:, 1] - qa[:, 1])) + np.mean(np.abs(qd[:, 2] - qa[:, 2]))),
            "contour_ab": contour_ab}


def open_loop(m: Machine, name: str) -> Dict[str, Any]:
    """An open-loop rig run of trajectory ``name``: leg IAE (mm), tracking z (mm), α+β (rad).
    Raises :class:`rps3.ArgumentError` for an unknown trajectory or a machine without a rig.
    """
    run = simulate(name, "open_loop", dt=DT, machine=m, **OPTIONS)
    iae = run.iae("thesis")
    return {"legs": _legs_mm(run), "tracking_z": iae["tracking_z"], "tracking_ab": iae["tracking_ab"],
            "fault": run.fault}


# -- identification ------------------------------------------------------------


def residuals(params: np.ndarray, reading: str = READING) -> np.ndarray:
    """The fit's weighted residuals: log ratios model/rig of the trajectory-2
    open-loop leg IAEs and workspace IAEs (weight 1), Table 4.1's delay and
    rise (0.1) and its overshoot difference in % (1).
    Raises :class:`rps3.ArgumentError` for an unknown ``reading`` or ``params`` that are not nine
    finite numbers the machine file accepts.
    """
    m = machine(params, reading)
    ol = open_loop(m, "trajectory2")
    legs = np.log(ol["legs"] / np.array(TABLE_4_2["trajectory2"]))
    ws = np.log(np.array([ol["tracking_z"], ol["tracking_ab"]]) / np.array(TABLE_4_3["trajectory2"]))
    step = step_response(m)
    r_over = (step[:, 0] - TABLE_4_1[:, 0]) * STEP_WEIGHTS[0]
    r_delay = np.log(np.maximum(step[:, 1], 1e-3) / TABLE_4_1[:, 1]) * STEP_WEIGHTS[1]
    r_rise = np.log(np.maximum(step[:, 2], 1e-3) / TABLE_4_1[:, 2]) * STEP_WEIGHTS[2]
    return np.concatenate([legs, ws, r_over, r_delay, r_rise])


@dataclass
class Fit:
    """The identified parameters and how well they meet their data."""

    params: np.ndarray
    cost: float
    reading: str = READING
    #: (what, rig, model) for every calibration number.
    table: List[Tuple[str, float, float]] = field(default_factory=list)

    @property
    def delay(self) -> np.ndarray:
        return self.params[0:3]

    @property
    def frequency(self) -> np.ndarray:
        return self.params[3:6]

    @property
    def damping(self) -> np.ndarray:
        return self.params[6:9]


def calibration_table(params: np.ndarray, reading: str = READING) -> List[Tuple[str, float, float]]:
    """Every number the fit used: (what, rig, model).
    Raises :class:`rps3.ArgumentError` for an unknown ``reading`` or ``params`` that are not nine
    finite numbers the machine file accepts.
    """
    m = machine(params, reading)
    ol = open_loop(m, "trajectory2")
    step = step_response(m)
    rows = [(f"Table 4.2 trajectory 2, leg {i + 1} (mm)", TABLE_4_2["trajectory2"][i], float(ol["legs"][i]))
            for i in range(3)]
    rows += [("Table 4.3 trajectory 2, z (mm)", TABLE_4_3["trajectory2"][0], ol["tracking_z"]),
             ("Table 4.3 trajectory 2, α+β (rad)", TABLE_4_3["trajectory2"][1], ol["tracking_ab"])]
    names = ["overshoot (%)", "delay (s)", "rise (s)", "settling (s)"]
    for i in range(3):
        for k, n in enumerate(names):
            rows.append((f"Table 4.1 leg {i + 1} {n} (weight {STEP_WEIGHTS[k]:g})", float(TABLE_4_1[i, k]),
                         float(step[i, k])))
    return rows


def fit(start: Optional[Sequence[float]] = None, reading: str = READING) -> Fit:
    """Identify τ, ω, ζ per leg by least squares (scipy) from the calibration
    data only (Table 4.1, the trajectory-2 rows of Tables 4.2/4.3), under
    ``reading`` (see :data:`READINGS`): from ``start``, or from each of
    :data:`STARTS`, keeping the lowest cost (the cost surface has several
    nearly equal minima: the data pin the total lag, not how the drives
    share it).
    Raises ImportError without scipy (``pip install rps3[test]``), and as :func:`residuals` does.
    """
    fits = [fit_from(x0, reading) for x0 in ([start] if start is not None else STARTS)]
    return min(fits, key=lambda f: f.cost)


def fit_from(start: Sequence[float], reading: str = READING) -> Fit:
    """One least-squares fit from ``start`` (see :func:`fit`).
    Raises as :func:`fit` does.
    """
    from scipy.optimize import least_squares

    x0 = np.array(start, dtype=float)
    r = least_squares(residuals, x0, args=(reading,), bounds=BOUNDS, diff_step=1e-2, x_scale=np.array([0.01] * 3 + [20.0] * 3 + [0.2] * 3),
                      max_nfev=400)
    return Fit(params=r.x, cost=float(r.cost), reading=reading, table=calibration_table(r.x, reading))


def write(params: np.ndarray, paths: Sequence[str], reading: str = READING) -> None:
    """Write the thesis machine with these rig parameters to ``paths``
    (the repository's machines/thesis.toml and the package's copy).
    Raises as :func:`machine` does, and OSError when a path cannot be written.
    """
    m = machine(params, reading)
    for p in paths:
        m.to_file(p)


# -- prediction ----------------------------------------------------------------

#: The held-out contour tables: key → trajectory (the core's tables).
CONTOUR_TABLES = {k: _TABLES[k]["trajectory"] for k in ("4.8", "4.9", "4.10", "4.12", "4.13")}
#: Their columns (the thesis's; contour z left out: ~1e-9 mm, no ratio means anything there).
CONTOUR_COLUMNS = ("tracking_z", "tracking_ab", "contour_ab", "leg_position")
_THESIS_COLUMN = {c: i for i, c in enumerate(_TABLES["4.8"]["columns"])}


def predict(m: Optional[Machine] = None, ccpm_row: str = RIG_CCPM, feed_precompensation: bool = False,
            closed_loop: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """Every held-out chapter-4 cell, predicted with the rig model ``m``
    (default: the identified one), beside the rig and the pure 0.1 s lag.
    The rig's CCPM row is predicted by ``ccpm_row`` ("ccpm_thesis": what ran
    on the rig; "ccpm": this project's); ``feed_precompensation``: CCPM's
    precompensated target fed to the card too (the first structure);
    ``closed_loop``: effects on the closed-loop runs only (PID, CCS, CCPM;
    the open-loop cells keep the identified model) — run options such as
    ``delay`` or ``noise_std``, and ``command_period`` (s, the card's; see
    :data:`EFFECTS`).
    Returns ``cells`` (list of :class:`Cell`), ``other_ccpm`` (the CCPM row's
    cells by the other CCPM, not scored with ``cells``), ``runs`` (per table
    and controller, the IAE dict of the run plus ``legs``), ``faults``,
    ``offsets`` and ``leg_max`` (per table, the largest |L_f − IK(q_d)| and
    |IK(q_d) − L| of the CCPM row's run, m).
    Raises :class:`rps3.ArgumentError` for a machine without a rig or a ``ccpm_row`` other than
    "ccpm" and "ccpm_thesis".
    """
    if ccpm_row not in ("ccpm", "ccpm_thesis"):
        raise ArgumentError(f"ccpm_row must be 'ccpm' or 'ccpm_thesis', got {ccpm_row!r}")
    m = m or machine()
    effects = dict(closed_loop or {})
    period = effects.pop("command_period", None)
    m_closed = with_card(m, command_period=period) if period is not None else m
    options_closed = {**OPTIONS, **effects}
    cells: List[Cell] = []
    other: List[Cell] = []
    runs: Dict[str, Dict[str, Any]] = {}
    faults: Dict[str, Any] = {}
    offsets: Dict[str, float] = {}
    leg_max: Dict[str, float] = {}
    # Fast circle, open loop (Tables 4.2/4.3, second row).
    lag = _lagged(trajectory("fast_circle"), m)
    ol = open_loop(m, "fast_circle")
    for i in range(3):
        cells.append(Cell("4.2", "fast circle", f"leg{i + 1}", TABLE_4_2["fast_circle"][i], float(ol["legs"][i]),
                          float(lag["legs"][i]), controller="open_loop"))
    for k, col in enumerate(("tracking_z", "tracking_ab")):
        cells.append(Cell("4.3", "fast circle", col, TABLE_4_3["fast_circle"][k], float(ol[col]), float(lag[col]),
                          controller="open_loop"))
    runs["4.2"] = {"open_loop": {"legs": list(ol["legs"]), "tracking_z": ol["tracking_z"], "tracking_ab": ol["tracking_ab"]}}
    # Tables 4.6 (PID row) and 4.7 (both rows): legs.
    for key, rows in (("4.6", ("pid",)), ("4.7", ("open_loop", "pid"))):
        name = _TABLES[key]["trajectory"]
        lag = _lagged(trajectory(name), m)
        runs[key] = {}
        for c in rows:
            run = (simulate(name, c, dt=DT, machine=m, **OPTIONS) if c == "open_loop" else
                   simulate(name, c, dt=DT, machine=m_closed, **options_closed))
            legs = _legs_mm(run)
            runs[key][c] = {"legs": list(legs), **run.iae("thesis")}
            if run.fault:
                faults[f"{key}/{c}"] = run.fault
            measured = _TABLES[key]["thesis"][c]
            for i in range(3):
                cells.append(Cell(key, c, f"leg{i + 1}", measured[i], float(legs[i]), float(lag["legs"][i]),
                                  controller=c))
    # Tables 4.8–4.13: the rig's CCS and CCPM rows; CCPM by both algorithms.
    for key, name in CONTOUR_TABLES.items():
        lag = _lagged(trajectory(name), m)
        runs[key] = {}
        for c in _TABLES[key]["controllers"]:
            extra = dict(feed_precompensation=True) if feed_precompensation and c != "ccs" else {}
            run = simulate(name, c, dt=DT, machine=m_closed, gains=preset(name, "ccs" if c == "ccs" else "ccpm"),
                           **options_closed, **extra)
            iae = run.iae("thesis")
            runs[key][c] = dict(iae, legs=list(_legs_mm(run)))
            if c == ccpm_row:
                # How far the precompensated reference strays from the planned one, m.
                offsets[key] = float(np.max(np.abs(run.lengths_target - run.lengths_reference)))
                leg_max[key] = float(np.max(np.abs(run.leg_position_error)))
            if run.fault:
                faults[f"{key}/{c}"] = run.fault
            row = "ccs" if c == "ccs" else "ccpm"
            measured = _TABLES[key]["thesis"][row]
            for col in CONTOUR_COLUMNS:
                cell = Cell(key, row, col, measured[_THESIS_COLUMN[col]], float(iae[col]), float(lag[col]),
                            true_distance=float(iae["path_distance_ab"]) if col == "contour_ab" else None,
                            controller=c)
                (cells if c in ("ccs", ccpm_row) else other).append(cell)
    return {"cells": cells, "other_ccpm": other, "runs": runs, "faults": faults, "offsets": offsets,
            "leg_max": leg_max}


#: Every structure scored against the held-out cells:
#: (label, reading, the CCPM row's controller, CCPM's target fed to the card).
#: The third is the rig model, chosen on the grounds in the module docs.
_POINTS = READINGS["points"]
STRUCTURES: Tuple[Tuple[str, str, str, bool], ...] = (
    ("card, CCPM row by ccpm, its target fed to the card", "card", "ccpm", True),
    (f"{_POINTS['command_period'] * 1e3:g} ms corrections to the card, points every {_POINTS['point_period']:g} s "
     "(one point period late at the legs), CCPM row by ccpm, its target fed to the card", "points", "ccpm", True),
    ("the rig model: card, thesis's steps (target not fed), CCPM row by ccpm_thesis", "card", "ccpm_thesis",
     False),
    ("card, thesis's steps, CCPM row by ccpm", "card", "ccpm", False),
    (f"{_POINTS['command_period'] * 1e3:g} ms corrections, thesis's steps, CCPM row by ccpm_thesis", "points",
     "ccpm_thesis", False),
)


def structures(fit_missing: bool = True) -> List[Dict[str, Any]]:
    """Score every entry of :data:`STRUCTURES` (each other reading fitted
    once; the card reading's fit is the shipped one; with ``fit_missing``
    false the other readings are left out — fitting needs scipy). Returns,
    per structure, its label, score and the faulted runs.
    Raises ImportError without scipy when ``fit_missing`` asks for a fit.
    """
    fits: Dict[str, Fit] = {}
    out = []
    for label, reading, ccpm_row, fed in STRUCTURES:
        if reading == READING:
            m = machine()
        else:
            if not fit_missing:
                continue
            if reading not in fits:
                fits[reading] = fit(reading=reading)
            m = machine(fits[reading].params, reading)
        p = predict(m, ccpm_row=ccpm_row, feed_precompensation=fed)
        out.append({"label": label, "reading": reading, "ccpm_row": ccpm_row, "feed_precompensation": fed,
                    "score": score(p["cells"]), "faults": sorted(p["faults"])})
    return out


#: The score's bands: a cell is within a band when model/rig lies in
#: ×1/b … ×b (``within_1_5``, ``within_2``).
BANDS = (1.5, 2.0)
#: What the rig model is judged against: this share of the cells within the
#: first band, and this many CCPM-vs-CCS directions right.
TARGET_SHARE, TARGET_DIRECTIONS = 0.7, 14
#: A direction pair the rig tells apart: its two measured values differ by
#: more than this, relative to CCS (:func:`clear_directions`' default).
CLEAR = 0.1


def score(cells: Sequence[Cell]) -> Dict[str, Any]:
    """Shares within :data:`BANDS` (1.5× and 2×), median and worst ratio (by |log|), and the
    CCPM-vs-CCS direction count over Tables 4.8–4.13, for the model and the
    pure lag.
    Raises :class:`rps3.ArgumentError` for no cells.
    """
    if not cells:
        raise ArgumentError("score: no cells")
    out: Dict[str, Any] = {"cells": len(cells)}
    for name, get in (("model", lambda c: c.ratio), ("pure_lag", lambda c: c.lag_ratio)):
        r = np.array([get(c) for c in cells])
        with np.errstate(divide="ignore"):
            fold = np.where(r > 0, np.maximum(r, 1.0 / np.where(r > 0, r, 1.0)), np.inf)
        worst = r[int(np.argmax(fold))]
        out[name] = {"within_1_5": float(np.mean(fold <= BANDS[0])), "within_2": float(np.mean(fold <= BANDS[1])),
                     "median_ratio": float(np.median(r)), "worst_ratio": float(worst)}
    out["direction"] = clear_directions(cells, 0.0)
    return out


def _direction_pairs(cells: Sequence[Cell]) -> List[Tuple[str, Cell, Cell]]:
    """Tables 4.8–4.13's (table/column, CCS cell, CCPM cell) pairs."""
    by = {(c.table, c.row, c.column): c for c in cells}
    return [(f"{key}/{col}", by[(key, "ccs", col)], by[(key, "ccpm", col)])
            for key in CONTOUR_TABLES for col in CONTOUR_COLUMNS]


def _right(ccs: Cell, ccpm: Cell, attr: str) -> bool:
    """Whether ``attr`` (``predicted`` or ``pure_lag``) orders CCPM against
    CCS as the rig does (the same nonzero sign: a tie is never right)."""
    rig = np.sign(ccpm.measured - ccs.measured)
    return bool(rig != 0 and np.sign(getattr(ccpm, attr) - getattr(ccs, attr)) == rig)


def clear_directions(cells: Sequence[Cell], threshold: float = CLEAR) -> Dict[str, int]:
    """The CCPM-vs-CCS direction count over the pairs the rig tells apart:
    those whose two measured values differ by more than ``threshold``
    (relative to CCS); 0: every pair (:func:`score`'s count).
    ``cells``: :func:`predict`'s, every held-out cell. Raises KeyError naming a
    cell the direction pairs need that ``cells`` lacks.
    """
    pairs = right = right_lag = 0
    for _, ccs, ccpm in _direction_pairs(cells):
        if threshold > 0 and abs(ccpm.measured - ccs.measured) <= threshold * abs(ccs.measured):
            continue
        pairs += 1
        right += int(_right(ccs, ccpm, "predicted"))
        right_lag += int(_right(ccs, ccpm, "pure_lag"))
    return {"pairs": pairs, "model": right, "pure_lag": right_lag}


def missed_pairs(cells: Sequence[Cell]) -> List[str]:
    """The pairs ("table/column") whose CCPM-vs-CCS direction the model gets
    wrong.
    ``cells``: :func:`predict`'s, every held-out cell. Raises KeyError naming a
    cell the direction pairs need that ``cells`` lacks.
    """
    return [name for name, ccs, ccpm in _direction_pairs(cells) if not _right(ccs, ccpm, "predicted")]


# -- how firmly the prediction stands ------------------------------------------

#: A parameter set the calibration data cannot reject: each trajectory-2
#: open-loop number (three leg IAEs, z, α+β) within this |log ratio| of the
#: rig's (the identified model's worst is 0.113, leg 3) ...
EQUIVALENT_TOLERANCE = 0.15
#: ... and each leg's step overshoot within this many %-points of Table 4.1's
#: (Table 4.1's delay and rise times are not held to: see the module docs).
EQUIVALENT_OVERSHOOT = 1.0
#: Where candidates are drawn, per leg independently: τ uniform in this range
#: (s), ω log-uniform (rad/s), ζ uniform — wide around every fit's optimum.
EQUIVALENT_BOX = {"delay": (0.0, 0.005), "frequency": (50.0, 1000.0), "damping": (0.5, 1.5)}

#: Effects the thesis names but gives no size for, each tried on the
#: closed-loop runs only (the open-loop runs pin the 0.1 s lag):
#: (label, :func:`predict` ``closed_loop`` key, values tried).
EFFECTS: Tuple[Tuple[str, str, Tuple[float, ...]], ...] = (
    ("card period of the closed-loop runs, s (§4.4: computing, reading the scales and calling subroutines made "
     f"the next point go out after more than {PURE_LAG:g} s)", "command_period", (0.11, 0.12, 0.13)),
    (f"late reads, whole {DT * 1e3:g} ms periods (§4.4: the timer's sampling time is not the actual read time, "
     "later by a trajectory-dependent amount)", "delay", (1, 2)),
    ("scale noise, m (std; not in the thesis: a floor under the contour estimate)", "noise_std", (1e-6, 2e-6, 4e-6)),
)


def calibration_equivalent(params: np.ndarray, reading: str = READING) -> bool:
    """Whether the calibration data cannot reject ``params`` (see
    :data:`EQUIVALENT_TOLERANCE`, :data:`EQUIVALENT_OVERSHOOT`).
    Raises :class:`rps3.ArgumentError` for an unknown ``reading`` or ``params`` that are not nine
    finite numbers the machine file accepts.
    """
    r = residuals(np.asarray(params, dtype=float), reading)
    # residuals(): five trajectory-2 log ratios, then three overshoot differences (weight 1).
    return bool(np.max(np.abs(r[:5])) <= EQUIVALENT_TOLERANCE and np.max(np.abs(r[5:8])) <= EQUIVALENT_OVERSHOOT)


def equivalent_models(n: int = 1000, seed: int = 1, reading: str = READING) -> List[np.ndarray]:
    """The calibration-equivalent parameter sets among ``n`` drawn at random
    (``seed``) from :data:`EQUIVALENT_BOX`.
    Raises :class:`rps3.ArgumentError` for an unknown ``reading``.
    """
    rng = np.random.default_rng(seed)
    (t0, t1), (w0, w1), (z0, z1) = (EQUIVALENT_BOX[k] for k in ("delay", "frequency", "damping"))
    out = []
    for _ in range(n):
        p = np.concatenate([rng.uniform(t0, t1, 3), np.exp(rng.uniform(np.log(w0), np.log(w1), 3)),
                            rng.uniform(z0, z1, 3)])
        if calibration_equivalent(p, reading):
            out.append(p)
    return out


def robustness(n: int = 1000, seed: int = 1) -> Dict[str, Any]:
    """How firmly the calibration data fix the prediction, and what the
    effects the thesis names but does not size would change: the score and
    missed direction pairs of every calibration-equivalent model
    (:func:`equivalent_models`) and of the identified model under each of
    :data:`EFFECTS`. ``missed_always``: the pairs missed by the identified
    model and by every variant.
    Raises as :func:`equivalent_models` and :func:`predict` do.
    """
    missed = missed_pairs(predict()["cells"])
    models = []
    for p in equivalent_models(n, seed):
        cells = predict(machine(p))["cells"]
        models.append({"params": [float(x) for x in p], "score": score(cells), "missed": missed_pairs(cells)})
    effects = []
    for label, key, values in EFFECTS:
        for v in values:
            pr = predict(closed_loop={key: v})
            effects.append({"effect": label, "key": key, "value": v, "score": score(pr["cells"]),
                            "missed": missed_pairs(pr["cells"]), "faults": sorted(pr["faults"])})
    always = set(missed)
    for h in models + effects:
        always &= set(h["missed"])
    return {"drawn": n, "seed": seed, "missed": missed, "models": models, "effects": effects,
            "missed_always": [x for x in missed if x in always]}


def add_arguments(parser: Any) -> None:
    """``rps3 rig fit [--write [FILE ...]]``, ``predict``, ``structures``, ``robustness``.
    Never raises.
    """
    sub = parser.add_subparsers(dest="rig_command", required=True)
    f = sub.add_parser("fit", help="identify the drive parameters (scipy) from Table 4.1 and the trajectory-2 open loop")
    f.add_argument("--write", nargs="*", metavar="FILE",
                   help="write the thesis machine with them to these files (none given: the package's thesis.toml)")
    f.add_argument("--reading", choices=sorted(READINGS), default=READING, help="how commands reached the card")
    sub.add_parser("predict", help="every held-out chapter-4 cell with the identified model, and the score")
    sub.add_parser("structures", help="the score of every candidate model structure (rps3.rig.STRUCTURES)")
    r = sub.add_parser("robustness", help="the score of every calibration-equivalent model, and of the identified "
                                          "one under the effects the thesis names but does not size (rps3.rig.EFFECTS)")
    r.add_argument("--draws", type=int, default=1000, help="parameter sets drawn (default %(default)s)")
    r.add_argument("--seed", type=int, default=1)


def command(args: Any) -> int:
    """Run an ``rps3 rig`` subcommand from parsed arguments.
    Raises what the subcommand's function raises; returns the exit status.
    """
    import json

    if args.rig_command == "fit":
        r = fit(reading=args.reading)
        print(json.dumps({"reading": r.reading, "delay": list(r.delay), "frequency": list(r.frequency),
                          "damping": list(r.damping), "cost": r.cost}, indent=1))
        for what, measured, model in r.table:
            print(f"{what}: rig {measured:.4g}, model {model:.4g}")
        if args.write is not None:
            paths = args.write or [THESIS_MACHINE_FILE]
            write(r.params, paths, r.reading)
            print("wrote " + ", ".join(paths))
        return 0
    if args.rig_command == "structures":
        for h in structures():
            r, d = h["score"]["model"], h["score"]["direction"]
            print(f"{h['label']}: within {BANDS[0]:g}x {r['within_1_5']:.1%}, within {BANDS[1]:g}x {r['within_2']:.1%}, "
                  f"median {r['median_ratio']:.3g}, worst {r['worst_ratio']:.3g}, directions {d['model']} of "
                  f"{d['pairs']}, faulted {', '.join(h['faults']) or '-'}")
        return 0
    if args.rig_command == "robustness":
        h = robustness(args.draws, args.seed)
        line = lambda s: (f"within {BANDS[0]:g}x {s['model']['within_1_5']:.1%}, "  # noqa: E731
                          f"within {BANDS[1]:g}x {s['model']['within_2']:.1%}, "
                          f"directions {s['direction']['model']} of {s['direction']['pairs']}")
        print(f"{len(h['models'])} of {h['drawn']} drawn parameter sets are calibration-equivalent")
        for x in h["models"]:
            print("  " + line(x["score"]) + "; missed " + ", ".join(x["missed"]))
        for x in h["effects"]:
            print(f"{x['key']} = {x['value']:g}: " + line(x["score"]) + "; missed " + ", ".join(x["missed"]))
        print("missed by the identified model: " + ", ".join(h["missed"]))
        print("missed by every variant: " + ", ".join(h["missed_always"]))
        return 0
    p = predict()
    print(json.dumps(dict(score(p["cells"]), clear_directions=clear_directions(p["cells"])), indent=1))
    for c in p["cells"]:
        print(f"{c.table} {c.row} {c.column}: rig {c.measured:.4g} model ({c.controller}) {c.predicted:.4g} "
              f"({c.ratio:.2f}×) pure lag {c.pure_lag:.4g} ({c.lag_ratio:.2f}×)")
    return 0
