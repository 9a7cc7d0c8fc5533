"""What a planned trajectory asks of the machine, and how fast it could go.

:func:`sampled_limits` measures a trajectory from its samples alone: every
pose coordinate's and every leg's speed, acceleration and jerk as the first,
second and third differences over the sample period (the legs through the
exact model's inverse kinematics of each sampled pose), against the
machine's motion limits. :func:`toppra_time` is the time-optimal time along
the same geometric path under the same speed and acceleration limits (pose
coordinates and legs; TOPP-RA, ``pip install rps3[plan]``): a lower bound no
planner can beat (a jerk limit only adds to it). :func:`ruckig_time` is the
time-optimal time of one rest-to-rest move in pose space under speed,
acceleration and jerk limits (ruckig, phase-synchronized: the same straight
line). :func:`plan_report` writes both for a G-code program (``rps3 plan``).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Sequence

import numpy as np

from ._rps3 import ArgumentError
from .machine import Machine
from .trajectory import Trajectory

#: TOPP-RA's grid is refined (doubled) until its time moves less than this share.
TOPPRA_TOLERANCE = 1e-3
#: Quantities :func:`sampled_limits` measures, with their limit's key in
#: ``Machine.motion`` per coordinate (None: the machine file sets none).
QUANTITIES = ("speed", "acceleration", "jerk")


def _exact(machine: Optional[Machine]) -> Machine:
    from .calibration import _exact as exact

    return exact(machine or Machine.thesis())


def _pose_limits(machine: Machine) -> Dict[str, Optional[np.ndarray]]:
    mo = machine.motion
    return {
        "speed": np.array([mo["z_speed"], mo["tilt_speed"], mo["tilt_speed"]]),
        "acceleration": np.array([mo["z_acceleration"], mo["tilt_acceleration"], mo["tilt_acceleration"]]),
        "jerk": np.array([mo["z_jerk"], mo["tilt_jerk"], mo["tilt_jerk"]]),
    }


def _leg_limits(machine: Machine) -> Dict[str, Optional[np.ndarray]]:
    mo = machine.motion
    return {q: np.full(3, mo["leg_" + q]) for q in QUANTITIES}


def _differences(x: np.ndarray, dt: float) -> Dict[str, np.ndarray]:
    return {q: np.diff(x, n=k + 1, axis=0) / dt ** (k + 1) for k, q in enumerate(QUANTITIES)}


def sampled_limits(trajectory: Trajectory, machine: Optional[Machine] = None,
                   dt: float = 1e-3) -> Dict[str, Any]:
    """Speed, acceleration and jerk of the pose coordinates (z, α, β) and of
    the legs, from ``trajectory``'s samples every ``dt`` s alone (first,
    second and third differences; the legs' from the exact model's inverse
    kinematics of each sample), and each against ``machine``'s limit.

    Returns ``t`` and ``q`` (the samples), ``pose`` and ``legs`` (dicts of
    (N−k, 3) arrays per quantity), ``ratio`` (the worst |value| / limit per
    ``pose_…``/``legs_…`` quantity; NaN where the machine sets no limit) and
    ``limits`` (the limits used).
    Raises :class:`rps3.ArgumentError` for a ``dt`` that is not positive,
    :class:`rps3.ResourceLimitError` past ``rps3.limits.max_samples``.
    """
    m = _exact(machine)
    if not (isinstance(dt, (int, float)) and dt > 0):
        raise ArgumentError(f"dt must be positive, got {dt!r}")
    t = trajectory.times(dt)
    q = trajectory.sample(t).q
    legs = m.inverse_kinematics(q, check=False)
    pose_d, leg_d = _differences(q, dt), _differences(legs, dt)
    lim_p, lim_l = _pose_limits(m), _leg_limits(m)
    ratio: Dict[str, float] = {}
    for name, diffs, lims in (("pose", pose_d, lim_p), ("legs", leg_d, lim_l)):
        for qty in QUANTITIES:
            lim = lims[qty]
            d = diffs[qty]
            ratio[f"{name}_{qty}"] = float(np.max(np.abs(d) / lim)) if lim is not None and len(d) else float("nan")
    return {"t": t, "q": q, "pose": pose_d, "legs": leg_d, "ratio": ratio,
            "limits": {"pose": lim_p, "legs": lim_l}}


def _geometric_path(q: np.ndarray) -> np.ndarray:
    """The samples with standstills removed (a path visits each point once)."""
    keep = np.ones(len(q), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(q, axis=0), axis=1) > 1e-12
    return q[keep]


def toppra_time(trajectory: Trajectory, machine: Optional[Machine] = None, dt: float = 1e-3,
                tool_length: float = 0.1, tolerance: float = TOPPRA_TOLERANCE) -> float:
    """The time-optimal time (s) along ``trajectory``'s geometric path (its
    samples every ``dt`` s, standstills dropped, splined in the tool point's
    path length at ``tool_length``) under ``machine``'s speed and
    acceleration limits of the pose coordinates and of the legs (the path
    carried in leg space too, so the legs' limits are joint limits there), by
    TOPP-RA with its grid doubled until the time moves less than
    ``tolerance``. Dwells add nothing: a lower bound on any plan's motion.
    Raises :class:`rps3.ArgumentError` without TOPP-RA (``pip install rps3[plan]``) or for a bad
    ``dt``.
    """
    try:
        import toppra
        import toppra.algorithm as algorithm
        import toppra.constraint as constraint
    except ImportError:  # pragma: no cover - the extra is installed in CI
        raise ArgumentError("toppra_time needs TOPP-RA: pip install rps3[plan]") from None
    m = _exact(machine)
    q = _geometric_path(trajectory.sample(trajectory.times(dt)).q)
    if len(q) < 2:
        return 0.0
    step = np.diff(q, axis=0) * np.array([1.0, tool_length, tool_length])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(step, axis=1))])
    points = np.column_stack([q, m.inverse_kinematics(q, check=False)])
    path = toppra.SplineInterpolator(s, points)
    lp, ll = _pose_limits(m), _leg_limits(m)
    v = np.concatenate([lp["speed"], ll["speed"]])
    a = np.concatenate([lp["acceleration"], ll["acceleration"]])
    constraints = [constraint.JointVelocityConstraint(np.column_stack([-v, v])),
                   constraint.JointAccelerationConstraint(np.column_stack([-a, a]))]
    toppra.setup_logging("WARNING")
    last = None
    grid = max(100, len(q) // 20)
    while True:
        instance = algorithm.TOPPRA(constraints, path, gridpoints=np.linspace(0.0, s[-1], grid + 1),
                                    parametrizer="ParametrizeConstAccel")
        result = instance.compute_trajectory(0.0, 0.0)
        if result is None:
            raise ArgumentError(f"TOPP-RA found no parameterization on a grid of {grid} points")
        duration = float(result.duration)
        if last is not None and abs(duration - last) < tolerance * duration:
            return duration
        if grid >= 64 * max(100, len(q)):
            return duration
        last, grid = duration, 2 * grid


def ruckig_time(start: Sequence[float], end: Sequence[float], machine: Optional[Machine] = None,
                jerk: Optional[Sequence[float]] = None) -> float:
    """The time-optimal time (s) of one rest-to-rest move from pose
    ``start`` to ``end`` (z, α, β) under ``machine``'s pose speed and
    acceleration limits and ``jerk`` ((3,), m/s³ and rad/s³; default so
    large that the profile is a trapezoid), phase-synchronized so the path is
    the straight line (ruckig, ``pip install rps3[plan]``).
    Raises :class:`rps3.ArgumentError` without ruckig (``pip install rps3[plan]``) or when ruckig finds
    no profile for the move.
    """
    try:
        from ruckig import InputParameter, Result, Ruckig, Synchronization
        from ruckig import Trajectory as Profile
    except ImportError:  # pragma: no cover - the extra is installed in CI
        raise ArgumentError("ruckig_time needs ruckig: pip install rps3[plan]") from None
    m = _exact(machine)
    lp = _pose_limits(m)
    inp = InputParameter(3)
    inp.current_position = [float(x) for x in start]
    inp.target_position = [float(x) for x in end]
    inp.current_velocity = inp.current_acceleration = [0.0] * 3
    inp.target_velocity = inp.target_acceleration = [0.0] * 3
    inp.max_velocity = list(lp["speed"])
    inp.max_acceleration = list(lp["acceleration"])
    inp.max_jerk = list(jerk) if jerk is not None else list(lp["acceleration"] * 1e6)
    inp.synchronization = Synchronization.Phase
    profile = Profile(3)
    if Ruckig(3).calculate(inp, profile) not in (Result.Working, Result.Finished):
        raise ArgumentError("ruckig found no profile for this move")
    return float(profile.duration)


def plan_report(trajectory: Trajectory, directory: "os.PathLike[str] | str", machine: Optional[Machine] = None,
                dt: float = 1e-3) -> Dict[str, Any]:
    """Into ``directory``: ``limits.png`` (each pose coordinate's and leg's
    speed, acceleration and jerk from the samples, over its limit),
    ``summary.json`` and ``summary.md`` (the planned time, TOPP-RA's
    time-optimal time on the same path and their ratio, the worst share of
    each limit). Returns the summary.
    Raises as :func:`sampled_limits` and :func:`toppra_time` do, and OSError when ``directory``
    cannot be written.
    """
    from . import plots

    os.makedirs(os.fspath(directory), exist_ok=True)
    measured = sampled_limits(trajectory, machine, dt)
    optimal = toppra_time(trajectory, machine, dt)
    summary = {"trajectory": trajectory.name, "duration": trajectory.duration, "toppra_time": optimal,
               "ratio_to_toppra": trajectory.duration / optimal if optimal > 0 else float("nan"),
               "sample_period": dt, "worst_share_of_limit": measured["ratio"]}
    plots.plot_plan_limits(measured, os.path.join(os.fspath(directory), "limits.png"))
    with open(os.path.join(os.fspath(directory), "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    lines = [f"# Plan of {trajectory.name}\n",
             f"Planned time {trajectory.duration:.4f} s; TOPP-RA's time-optimal time on the same path under the "
             f"same speed and acceleration limits (pose and legs) {optimal:.4f} s: "
             f"{summary['ratio_to_toppra']:.3f}×.\n",
             f"Worst share of each limit over the samples (every {dt * 1e3:g} ms; differences of the samples, "
             "legs through the exact inverse kinematics):\n",
             "| quantity | pose (z, α, β) | legs |", "|---|---|---|"]
    for qty in QUANTITIES:
        p, legs = measured["ratio"][f"pose_{qty}"], measured["ratio"][f"legs_{qty}"]
        lines.append(f"| {qty} | {'—' if np.isnan(p) else f'{p:.3f}'} | {legs:.3f} |")
    with open(os.path.join(os.fspath(directory), "summary.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return summary
