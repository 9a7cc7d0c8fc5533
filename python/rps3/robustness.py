"""Robustness maps (``rps3 robustness``): Monte Carlo over command delay,
measurement noise, leg-model error (and payload for the force laws), and a
stability/performance map over the law's two outer-loop gains — each run
judged as :mod:`rps3.margins` judges one (bounded, and its true contour
error ``path_distance_ab`` against the clean run), all runs through
:func:`rps3.sweep`.

The gain pair is the thesis's (K_v, K_i): the precompensation gains of
(3.17) for CCPM laws, the contour PI for CCS, (K_v, K_p) of the computed
torque (3.45) for the force laws.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _rps3
from ._io import atomic, write_text
from ._rps3 import ArgumentError
from .margins import TOLERANCE, judge
from .simulation import preset
from .sweep import cluster, sweep

__all__ = ["monte_carlo", "gain_map", "gain_pair", "run"]

#: The upper quantile of the ratios :func:`summary` reports (``ratio_p90``).
QUANTILE = 0.9
#: What each Monte Carlo draw spans (uniform): command delay (whole
#: periods), measurement noise (m, std), each leg's time constant (× the
#: model's; position laws), payload (kg) and leg friction (N·s/m; force laws).
DRAWS: Dict[str, Tuple[float, float]] = {"delay": (0, 3), "noise_std": (0.0, 5e-6), "leg_slowdown": (0.7, 1.3),
                                         "payload_mass": (0.0, 0.5), "leg_friction": (0.0, 10.0)}


def gain_pair(controller: str) -> Tuple[str, str]:
    """The two gains the map spans for ``controller``.
    Raises :class:`rps3.ArgumentError` for an unknown controller.
    """
    law = _rps3._law(controller)
    if law["family"] == "force":
        return ("kv", "kp")
    if law["family"] == "hybrid" or law["law"] == "ccs":
        return ("contour_kp", "contour_ki")
    if law["law"] == "ccpm":
        return ("precomp_kp", "precomp_ki")
    return ("kp", "ki")


def _judge(row: Any, clean: float) -> Dict[str, Any]:
    value = row.iae["path_distance_ab"] if row.iae is not None else math.inf
    fault = row.error or (None if row.fault is None else row.fault["message"])
    return judge(value, fault, clean, TOLERANCE)


def _clean(trajectory: str, controller: str, dt: float, client: Any) -> float:
    row = sweep([dict(trajectory=trajectory, controller=controller, dt=dt)], client=client)[0]
    if row.iae is None:
        raise ArgumentError(f"{controller} on {trajectory} faults without perturbation: {row.error or row.fault}")
    return row.iae["path_distance_ab"]


def monte_carlo(trajectory: str, controller: str, samples: int = 100, dt: float = 0.01, seed: int = 0,
                client: Any = None) -> List[Dict[str, Any]]:
    """``samples`` random draws: delay 0–3 periods, noise 0–5 µm (std), each
    leg's time constant ×0.7–1.3 (position laws), payload 0–0.5 kg and leg
    friction 0–10 N·s/m (force laws). One dict per draw: the draw and its
    judgement.
    Raises what :func:`rps3.simulate` raises for bad options; runs that fault are judged, not
    raised.
    """
    rng = random.Random(seed)
    force = _rps3._law(controller)["family"] != "position"
    draws = []
    for i in range(samples):
        d: Dict[str, Any] = {"noise_std": rng.uniform(*DRAWS["noise_std"]), "seed": i}
        if force:
            d.update(payload_mass=rng.uniform(*DRAWS["payload_mass"]), leg_friction=rng.uniform(*DRAWS["leg_friction"]))
        else:
            lo, hi = DRAWS["delay"]
            d.update(delay=rng.randint(int(lo), int(hi)),
                     leg_slowdown=[rng.uniform(*DRAWS["leg_slowdown"]) for _ in range(3)])
        draws.append(d)
    clean = _clean(trajectory, controller, dt, client)
    rows = sweep([dict(trajectory=trajectory, controller=controller, dt=dt, **d) for d in draws], client=client)
    return [{**d, **_judge(r, clean)} for d, r in zip(draws, rows)]


def gain_map(trajectory: str, controller: str, n: int = 9, span: float = 100.0, dt: float = 0.01,
             client: Any = None) -> Dict[str, Any]:
    """The two gains of :func:`gain_pair` on an ``n`` × ``n`` log grid over
    ``preset / sqrt(span)`` … ``preset · sqrt(span)``: ``ratio`` (n, n) of the
    true contour error to the preset's (inf where the run faults).
    Raises :class:`rps3.ArgumentError` where the preset's two gains are not positive (no log grid).
    """
    a, b = gain_pair(controller)
    p = preset(trajectory, controller)
    pa, pb = float(p[a]), float(p[b])
    if pa <= 0 or pb <= 0:
        raise ArgumentError(f"the preset's {a}, {b} of {controller} must be positive for a log map")
    f = np.geomspace(1 / math.sqrt(span), math.sqrt(span), n)
    grid = [(pa * x, pb * y) for x in f for y in f]
    clean = _clean(trajectory, controller, dt, client)
    rows = sweep([dict(trajectory=trajectory, controller=controller, dt=dt, gains={a: ga, b: gb}) for ga, gb in grid],
                 client=client)
    verdicts = [_judge(r, clean) for r in rows]
    ratio = np.array([v["ratio"] if v["bounded"] else math.inf for v in verdicts]).reshape(n, n)
    return {"gains": (a, b), "preset": (pa, pb), a: (pa * f).tolist(), b: (pb * f).tolist(), "ratio": ratio}


def summary(draws: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    """Share bounded, share within the tolerance, the median, :data:`QUANTILE`
    quantile (``ratio_p90``) and largest ratio of the bounded draws.
    Never raises (no bounded draw: infinite ratios)."""
    r = np.array([d["ratio"] for d in draws if d["bounded"]])
    q = np.quantile(r, [0.5, QUANTILE, 1.0]).tolist() if len(r) else [math.inf] * 3
    return {"samples": len(draws), "bounded": float(np.mean([d["bounded"] for d in draws])),
            "within_tolerance": float(np.mean([d["ok"] for d in draws])), "tolerance": TOLERANCE,
            "ratio_median": q[0], "ratio_p90": q[1], "ratio_max": q[2]}


def run(trajectory: str, controller: str, out: str, samples: int = 100, grid: int = 9, dt: float = 0.01,
        seed: int = 0, client: Any = None) -> Dict[str, Any]:
    """Both studies into ``out``: ``monte_carlo.csv``, ``gain_map.json``,
    ``summary.json`` and the figure ``robustness.png``. Returns the summary.
    Raises as :func:`monte_carlo` and :func:`gain_map` do, and OSError when ``out`` cannot be
    written.
    """
    os.makedirs(out, exist_ok=True)
    with cluster(client) as c:  # one client for every sweep below
        draws = monte_carlo(trajectory, controller, samples, dt, seed, c)
        gm = gain_map(trajectory, controller, grid, dt=dt, client=c)
    s = {"trajectory": trajectory, "controller": controller, **summary(draws),
         "map_gains": list(gm["gains"]), "map_stable_share": float(np.mean(np.isfinite(gm["ratio"])))}
    keys = sorted({k for d in draws for k in d})
    with atomic(os.path.join(out, "monte_carlo.csv")) as temp:
        with open(temp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            for d in draws:
                w.writerow({k: json.dumps(d.get(k)) if isinstance(d.get(k), list) else d.get(k) for k in keys})
    write_text(os.path.join(out, "gain_map.json"),
               json.dumps({**gm, "ratio": [[x if math.isfinite(x) else None for x in row] for row in gm["ratio"].tolist()]},
                          indent=1) + "\n")
    write_text(os.path.join(out, "summary.json"), json.dumps(s, indent=1) + "\n")
    from .plots import plot_robustness

    plot_robustness(draws, gm, title=f"{controller} on {trajectory}", path=os.path.join(out, "robustness.png"))
    return s
