"""Robustness margins of a controller: how much command delay and measurement
noise it takes before a run stops being bounded or its true contour error
(the distance to the path, ``path_distance_ab``) grows past a tolerance of the
clean run. The controller is not told the delay.

Reusable: :func:`margins` is one law on one trajectory; the report's margin
table and figure, and sweeps over gains or machines, are built on it.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Iterable, Optional, Sequence

from .simulation import Run, simulate

__all__ = ["margins", "judge", "DELAYS", "NOISES", "TOLERANCE"]

#: Command delays tried, whole control periods.
DELAYS: Sequence[int] = (0, 1, 2, 3, 4, 5)
#: Measurement noise levels tried (standard deviation, m).
NOISES: Sequence[float] = (0.0, 1e-6, 2e-6, 5e-6, 1e-5)
#: A perturbed run passes when its true contour error is at most this many
#: times the clean run's (the margins and the robustness draws alike).
TOLERANCE = 2.0


def judge(value: float, fault: Optional[str], clean: float, tolerance: float) -> Dict[str, Any]:
    """One run's verdict from its mean true contour error ``value`` (rad) and
    fault message (None if it ran clean), against the clean run's: bounded,
    ratio, and within ``tolerance``. Shared by the margins, the robustness
    maps and the sweeps built on them.
    Never raises.
    """
    bounded = fault is None and math.isfinite(value)
    ratio = value / clean if clean > 0 and math.isfinite(value) else math.inf
    return {"bounded": bounded, "path_distance_ab": value, "ratio": ratio,
            "ok": bounded and ratio <= tolerance, "fault": fault}


def _judge(run: Run, clean: float, tolerance: float) -> Dict[str, Any]:
    value = run.iae()["path_distance_ab"] if run.metric_cycles else math.inf
    return judge(value, None if run.fault is None else run.fault["message"], clean, tolerance)


def _largest(levels: Iterable[Any], results: Dict[Any, Dict[str, Any]]) -> Optional[Any]:
    """The largest level up to which every level passed (None if the first failed)."""
    best = None
    for level in levels:
        if not results[level]["ok"]:
            break
        best = level
    return best


def margins(controller: str, trajectory: str = "trajectory2", delays: Sequence[int] = DELAYS,
            noises: Sequence[float] = NOISES, tolerance: float = TOLERANCE, seed: int = 7,
            **options: Any) -> Dict[str, Any]:
    """Delay and noise margins of ``controller`` on ``trajectory``.

    Each delay (periods, the controller not told) and each noise level (m,
    Gaussian, seeded) is one run; a run passes when it ends without a fault
    and its mean true contour error is at most ``tolerance`` × the clean
    run's. Returns ``{"clean": …, "delay": {d: result}, "noise": {σ: result},
    "max_delay": d or None, "max_noise": σ or None}`` where ``max_*`` is the
    largest level up to which every level passed. ``options`` go to
    :func:`rps3.simulate` (e.g. ``dt``, ``drive``).
    Raises what :func:`rps3.simulate` raises for the options (:class:`rps3.ArgumentError`,
    :class:`rps3.UnknownOptionError`); a run that faults is a verdict, not an error.
    """
    clean_run = simulate(trajectory, controller, **options)
    clean = clean_run.iae()["path_distance_ab"]
    delay = {d: _judge(simulate(trajectory, controller, delay=d, **options), clean, tolerance) for d in delays}
    noise = {s: _judge(simulate(trajectory, controller, noise_std=s, seed=seed, **options), clean, tolerance)
             for s in noises}
    return {"controller": controller, "trajectory": trajectory, "clean": clean, "tolerance": tolerance,
            "delay": delay, "noise": noise, "max_delay": _largest(delays, delay),
            "max_noise": _largest(noises, noise)}
