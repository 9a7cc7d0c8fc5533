"""Gain tuning with Optuna (``rps3 tune``): minimize the true contour error
at the tool point under a tracking constraint, optionally over perturbed
plants, with trials evaluated in batches by :func:`rps3.sweep` (locally or on
a Dask cluster, whose ``optuna-integration`` ``DaskStorage`` then holds the
study).

Objective (m): ``path_distance_z + TOOL·path_distance_ab`` — the mean true
distance to the path (``Run.path_distance``: not the controller's own
estimate) with tilt taken at a tool point ``TOOL`` = 0.1 m below the
platform centre. Constraint: the same combination of the tracking IAE at
most ``max_tracking_ratio`` × the preset's. A run that faults is infeasible.
With ``robust=N`` both are taken over N plants perturbed around the thesis's
(leg time constants ±15 %, a period of delay, 1 µm noise; force laws: payload
and friction): the objective is their mean, the constraint their worst.
The tuned gains are then judged on plants held out of the tuning (another
seed) — the report quotes those numbers, not the tuning's own.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence

from . import _rps3
from ._io import atomic, output_path, write_text
from ._rps3 import ArgumentError
from .simulation import preset
from .sweep import SweepResult, cluster, sweep

__all__ = ["tune", "TuneResult", "TOOL", "plants", "objective"]

#: Tool point below the platform centre at which tilt errors are weighed, m.
TOOL = 0.1


def objective(iae: Dict[str, float]) -> float:
    """The true contour IAE at the tool point, m.
    Raises KeyError for a dict without the true-distance keys (a run with ``path_metrics=False``).
    """
    return iae["path_distance_z"] + TOOL * iae["path_distance_ab"]


def tracking(iae: Dict[str, float]) -> float:
    """The tracking IAE at the tool point, m."""
    return iae["tracking_z"] + TOOL * iae["tracking_ab"]


def plants(controller: str, n: int, seed: int) -> List[Dict[str, Any]]:
    """``n`` perturbed plants (simulate options) around the thesis's; the
    nominal plant (no options) when ``n`` is 0.
    Never raises (``n`` ≤ 0 gives the nominal plant).
    """
    if n <= 0:
        return [{}]
    rng = random.Random(seed)
    force = _rps3._law(controller)["family"] != "position"
    out = []
    for _ in range(n):
        if force:
            out.append(dict(payload_mass=rng.uniform(0.0, 0.3), leg_friction=rng.uniform(0.0, 5.0)))
        else:
            out.append(dict(leg_slowdown=[rng.uniform(0.85, 1.15) for _ in range(3)], delay=rng.randint(0, 1),
                            noise_std=rng.uniform(0.0, 1e-6), seed=rng.randrange(2**31)))
    return out


@dataclass
class TuneResult:
    """What :func:`tune` found: ``gains`` (every gain of the law, loadable by
    ``simulate(gains=...)``), ``preset`` (the thesis's), their objective and
    tracking on the tuning plants (``value``, ``preset_value``,
    ``tracking``, ``preset_tracking``; m), the constraint bound, and one row
    per trial in ``history``."""

    trajectory: str
    controller: str
    gains: Dict[str, float]
    preset: Dict[str, float]
    value: float
    preset_value: float
    tracking: float
    preset_tracking: float
    max_tracking: float
    history: List[Dict[str, Any]] = field(default_factory=list)


def _space(p: Dict[str, float]) -> Dict[str, float]:
    """The gains tuned: every positive preset gain, within ×0.1 … ×10 of it."""
    return {k: float(v) for k, v in p.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0}


def _evaluate(trajectory: str, controller: str, dt: float, gain_sets: Sequence[Optional[Dict[str, float]]],
              plant_set: Sequence[Dict[str, Any]], client: Any = None,
              workers: Optional[int] = None) -> List[Dict[str, Any]]:
    """(objective, worst tracking, fault) of each gain set over the plants."""
    items = [dict(trajectory=trajectory, controller=controller, dt=dt, gains=g, **pl) for g in gain_sets for pl in plant_set]
    rows: List[SweepResult] = sweep(items, workers=workers, client=client)
    out = []
    k = len(plant_set)
    for i in range(len(gain_sets)):
        mine = rows[i * k:(i + 1) * k]
        bad = [r for r in mine if r.error is not None or r.fault is not None or r.iae is None]
        if bad:
            r = bad[0]
            out.append({"value": math.inf, "tracking": math.inf,
                        "fault": r.error or (r.fault or {}).get("message", "no cycles")})
            continue
        out.append({"value": sum(objective(r.iae) for r in mine) / k,
                    "tracking": max(tracking(r.iae) for r in mine), "fault": None})
    return out


def tune(trajectory: str = "trajectory2", controller: str = "ccpm", trials: int = 200, *, dt: float = 0.01,
         robust: int = 0, max_tracking_ratio: float = 1.05, seed: int = 0, client: Any = None,
         workers: Optional[int] = None, batch: Optional[int] = None, out: Optional[str] = None,
         progress: Optional[Callable[[int, int, float], None]] = None) -> TuneResult:
    """Tune ``controller``'s gains on ``trajectory`` over ``trials`` Optuna
    (TPE) trials; see the module docs for the objective and constraint.
    ``client`` (a Dask client or scheduler address) runs the trials on the
    cluster and keeps the study in a ``DaskStorage``. ``out`` writes
    ``best_gains.json``, ``history.csv`` and ``tune.png`` there.
    Raises ImportError without Optuna, :class:`rps3.ArgumentError` for a ``trials`` that is not a
    positive int and for bad options.
    """
    try:
        import optuna
    except ImportError:  # pragma: no cover - the optional extra
        raise ImportError("tuning needs Optuna: pip install 'rps3[scale]'") from None
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ArgumentError(f"trials must be a positive int, got {trials!r}")
    if not (isinstance(max_tracking_ratio, (int, float)) and 0 < max_tracking_ratio < math.inf):
        raise ArgumentError(f"max_tracking_ratio must be positive, got {max_tracking_ratio!r}")
    if isinstance(robust, bool) or not isinstance(robust, int) or robust < 0:
        raise ArgumentError(f"robust must be a non-negative int, got {robust!r}")
    if out is not None:
        os.makedirs(out, exist_ok=True)
        output_path(os.path.join(out, "best_gains.json"), "out")
    with cluster(client) as c:
        return _tune(optuna, trajectory, controller, trials, dt, robust, max_tracking_ratio, seed, c, workers, batch,
                     out, progress)


def _tune(optuna: Any, trajectory: str, controller: str, trials: int, dt: float, robust: int,
          max_tracking_ratio: float, seed: int, client: Any, workers: Optional[int], batch: Optional[int],
          out: Optional[str], progress: Optional[Callable[[int, int, float], None]]) -> TuneResult:
    base = {k: v for k, v in preset(trajectory, controller).items() if k != "table"}
    space = _space(base)
    if not space:
        raise ArgumentError(f"controller {controller!r} has no positive gain to tune")
    plant_set = plants(controller, robust, seed)
    ref = _evaluate(trajectory, controller, dt, [base], plant_set, client, workers)[0]
    if ref["fault"] is not None:
        raise ArgumentError(f"the preset gains fault on this scenario ({ref['fault']}): nothing to tune against")
    bound = max_tracking_ratio * ref["tracking"]

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = None
    if client is not None:
        from optuna_integration import DaskStorage

        storage = DaskStorage(client=client)
    # Optuna ≥ 5 takes constraints per trial; older versions through the sampler.
    per_trial = hasattr(optuna.trial.Trial, "set_constraint")
    sampler = (optuna.samplers.TPESampler(seed=seed) if per_trial else
               optuna.samplers.TPESampler(seed=seed, constraints_func=lambda t: (t.user_attrs["constraint"],)))
    study = optuna.create_study(direction="minimize", sampler=sampler, storage=storage)
    study.enqueue_trial(space)  # the preset itself is trial 0
    size = batch or max(4, 2 * (workers or os.cpu_count() or 1))
    history: List[Dict[str, Any]] = []
    done = 0
    while done < trials:
        asked = [study.ask() for _ in range(min(size, trials - done))]
        sets = []
        for t in asked:
            g = dict(base)
            for k, v in space.items():
                g[k] = t.suggest_float(k, v * 0.1, v * 10.0, log=True)
            sets.append(g)
        for t, g, r in zip(asked, sets, _evaluate(trajectory, controller, dt, sets, plant_set, client, workers)):
            value = r["value"] if math.isfinite(r["value"]) else 1e3 * ref["value"]  # a finite penalty for faults
            constraint = (r["tracking"] - bound) if math.isfinite(r["tracking"]) else 1e3 * bound
            t.set_user_attr("constraint", constraint)
            if per_trial:
                t.set_constraint("tracking", constraint)
            t.set_user_attr("fault", r["fault"])
            study.tell(t, value)
            history.append({"trial": t.number, "value": value, "tracking": r["tracking"],
                            "feasible": constraint <= 0 and r["fault"] is None, "fault": r["fault"] or "", **g})
        done += len(asked)
        if progress is not None:
            feasible = [h["value"] for h in history if h["feasible"]]
            progress(done, trials, min(feasible) if feasible else math.inf)
    feasible = [h for h in history if h["feasible"]]
    best = min(feasible, key=lambda h: h["value"]) if feasible else history[0]
    gains = {k: float(best[k]) for k in base}
    result = TuneResult(trajectory, controller, gains, {k: float(v) for k, v in base.items()}, best["value"], ref["value"],
                        best["tracking"], ref["tracking"], bound, history)
    if out is not None:
        _write(result, out)
    return result


def _write(r: TuneResult, out: str) -> None:
    write_text(os.path.join(out, "best_gains.json"), json.dumps(r.gains, indent=1) + "\n")
    keys = ["trial", "value", "tracking", "feasible", "fault"] + list(r.gains)
    with atomic(os.path.join(out, "history.csv")) as temp:
        with open(temp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            for h in r.history:
                w.writerow({k: h[k] for k in keys})
    from .plots import plot_tuning

    plot_tuning(r, path=os.path.join(out, "tune.png"))


def progress_bar(done: int, total: int, best: float) -> None:
    """A one-line progress bar on stderr."""
    width = 30
    filled = int(width * done / max(total, 1))
    sys.stderr.write(f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} trials, best {best:.4g} m")
    if done >= total:
        sys.stderr.write("\n")
    sys.stderr.flush()
