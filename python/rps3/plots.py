"""Figures in the thesis's style: desired vs actual path, tracking and contour
errors over time, leg lengths and forces, and the workspace surfaces.

Every function returns a matplotlib Figure; pass ``path`` to save it as PNG.
Matplotlib is imported lazily with the non-interactive Agg backend when no
backend has been chosen.
"""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence

import numpy as np

from ._io import atomic, figure_path
from ._rps3 import ArgumentError

__all__ = ["plot_path", "plot_errors", "plot_legs", "plot_workspace", "plot_force", "plot_parasitic", "plot_tuning",
           "plot_robustness", "plot_calibration", "plot_calibration_study"]


def _plt() -> Any:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - backend already fixed by the user
            pass
    import matplotlib.pyplot as plt

    return plt


def _finish(fig: Any, path: Optional[str]) -> Any:
    fig.tight_layout()
    if path is not None:
        try:
            p = figure_path(path)
            fmt = os.path.splitext(p)[1].lower().lstrip(".")
            with atomic(p) as temp:
                fig.savefig(temp, dpi=110, format=fmt)
        finally:
            _plt().close(fig)
    return fig


def plot_path(run: Any, path: Optional[str] = None, title: Optional[str] = None) -> Any:
    """Desired and actual path: (alpha, beta) plane and z over time.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
    a.plot(run.pose_desired[:, 1], run.pose_desired[:, 2], "k--", lw=1.2, label="desired")
    a.plot(run.pose_actual[:, 1], run.pose_actual[:, 2], "r-", lw=0.9, label="actual")
    a.set_xlabel("α (rad)")
    a.set_ylabel("β (rad)")
    a.set_aspect("equal", adjustable="datalim")
    a.legend()
    a.grid(alpha=0.3)
    b.plot(run.t, run.pose_desired[:, 0] * 1e3, "k--", lw=1.2, label="desired")
    b.plot(run.t, run.pose_actual[:, 0] * 1e3, "r-", lw=0.9, label="actual")
    b.set_xlabel("t (s)")
    b.set_ylabel("z (mm)")
    b.legend()
    b.grid(alpha=0.3)
    fig.suptitle(title or f"{run.trajectory.name} — {run.controller}: desired vs actual")
    return _finish(fig, path)


def plot_errors(run: Any, path: Optional[str] = None, title: Optional[str] = None) -> Any:
    """Workspace tracking and contour errors over time (z in mm, α, β in rad).
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for row, (arr, name) in enumerate([(run.tracking_error, "tracking"), (run.contour_error, "contour")]):
        axes[row, 0].plot(run.t, arr[:, 0] * 1e3, "b-", lw=0.9)
        axes[row, 0].set_ylabel(f"{name} z (mm)")
        axes[row, 1].plot(run.t, arr[:, 1], "r-", lw=0.9, label="α")
        axes[row, 1].plot(run.t, arr[:, 2], "g-", lw=0.9, label="β")
        axes[row, 1].set_ylabel(f"{name} α, β (rad)")
        axes[row, 1].legend()
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title or f"{run.trajectory.name} — {run.controller}: workspace errors")
    return _finish(fig, path)


def plot_legs(run: Any, path: Optional[str] = None, title: Optional[str] = None) -> Any:
    """Leg position and contour errors (mm), and leg forces (N) where the run has them.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    rows = 3 if run.forces is not None else 2
    fig, axes = plt.subplots(rows, 1, figsize=(9, 2.6 * rows), sharex=True)
    colors = ["tab:blue", "tab:orange", "tab:green"]
    for i in range(3):
        axes[0].plot(run.t, run.leg_position_error[:, i] * 1e3, color=colors[i], lw=0.9, label=f"leg {i + 1}")
        axes[1].plot(run.t, run.leg_contour_error[:, i] * 1e3, color=colors[i], lw=0.9, label=f"leg {i + 1}")
        if run.forces is not None:
            axes[2].plot(run.t, run.forces[:, i], color=colors[i], lw=0.9, label=f"leg {i + 1}")
    axes[0].set_ylabel("leg position error (mm)")
    axes[1].set_ylabel("leg contour error (mm)")
    if run.forces is not None:
        axes[2].set_ylabel("leg force (N)")
    axes[-1].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(title or f"{run.trajectory.name} — {run.controller}: legs")
    return _finish(fig, path)


def plot_leg_speeds(t: Any, leg_rates: Any, limit: float, path: Optional[str] = None,
                    title: str = "planned leg speeds") -> Any:
    """Planned leg speeds (mm/s) over time against the drive's limit."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 3.4))
    for i in range(3):
        ax.plot(t, np.asarray(leg_rates)[:, i] * 1e3, lw=0.9, label=f"leg {i + 1}")
    for sign in (1, -1):
        ax.axhline(sign * limit * 1e3, color="k", ls="--", lw=0.8, label="limit" if sign > 0 else None)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("leg speed (mm/s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title)
    return _finish(fig, path)


def plot_force(run: Any, path: Optional[str] = None, title: Optional[str] = None) -> Any:
    """Contact force vs desired and the z penetration (hybrid runs).
    Raises :class:`rps3.ArgumentError` for a run without contact force, and as :func:`plot_path`
    does.
    """
    if run.contact_force is None:
        raise ArgumentError("this run has no contact force (use a hybrid controller)")
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    a.plot(run.t, run.contact_force_desired[:, 0], "k--", label="desired")
    a.plot(run.t, run.contact_force[:, 0], "r-", lw=0.9, label="measured")
    a.set_ylabel("normal force (N)")
    a.legend()
    b.plot(run.t, run.tracking_error[:, 0] * 1e3, "b-", lw=0.9)
    b.set_ylabel("z tracking error (mm)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(title or f"{run.trajectory.name} — {run.controller}: contact force")
    return _finish(fig, path)


def plot_margins(results: Sequence[Any], path: Optional[str] = None) -> Any:
    """True contour IAE over the clean run's against command delay and
    measurement noise, one line per law (results of :func:`rps3.margins.margins`)."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for r in results:
        d = sorted(r["delay"])
        a.semilogy(d, [min(r["delay"][k]["ratio"], 1e6) for k in d], "o-", label=r["controller"])
        n = sorted(r["noise"])
        b.semilogy([x * 1e6 for x in n], [min(r["noise"][k]["ratio"], 1e6) for k in n], "o-", label=r["controller"])
    for ax, xl in ((a, "command delay (periods)"), (b, "measurement noise σ (µm)")):
        ax.axhline(results[0]["tolerance"] if results else 2.0, color="k", ls="--", lw=0.8)
        ax.set_xlabel(xl)
        ax.set_ylabel("path α+β IAE / clean run")
        ax.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    fig.suptitle(f"Margins on {results[0]['trajectory'] if results else ''} (dashed: tolerance; 1e6: unbounded)")
    return _finish(fig, path)


def plot_workspace(
    machine: Any,
    alphas: Optional[Sequence[float]] = None,
    betas: Optional[Sequence[float]] = None,
    path: Optional[str] = None,
) -> Any:
    """Thesis Fig. 2.22: the z_min and z_max surfaces over the tilt grid.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …). The grid's arrays are :meth:`rps3.Machine.workspace`'s
    (rad, m).
    """
    plt = _plt()
    a = np.linspace(*machine.alpha_range, 61) if alphas is None else np.asarray(alphas, dtype=float)
    b = np.linspace(*machine.beta_range, 61) if betas is None else np.asarray(betas, dtype=float)
    zmin, zmax = machine.workspace(a, b)
    A, B = np.meshgrid(a, b, indexing="ij")
    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(A, B, np.where(np.isnan(zmin), np.nan, zmin * 1e3), cmap="viridis", alpha=0.85)
    ax.plot_surface(A, B, np.where(np.isnan(zmax), np.nan, zmax * 1e3), cmap="plasma", alpha=0.6)
    ax.set_xlabel("α (rad)")
    ax.set_ylabel("β (rad)")
    ax.set_zlabel("z (mm)")
    ax.set_title("reachable z: lower and upper surfaces")
    ax2 = fig.add_subplot(1, 2, 2)
    im = ax2.pcolormesh(A, B, (zmax - zmin) * 1e3, shading="auto", cmap="viridis")
    fig.colorbar(im, ax=ax2, label="z range (mm)")
    ax2.set_xlabel("α (rad)")
    ax2.set_ylabel("β (rad)")
    ax2.set_title("height of the workspace (blank: unreachable)")
    ax2.set_aspect("equal")
    return _finish(fig, path)


def plot_parasitic(t: Any, full_pose: Any, tool_error: Any, title: str = "", path: Optional[str] = None) -> Any:
    """Parasitic motion of the exact 3-RPS (x, y in mm, γ in rad) and the
    tool-point error of the thesis's model (mm) over time.
    ``t`` (N,) s, ``full_pose`` (N, 6) m and rad, ``tool_error`` (N,) m. Raises ImportError without
    matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a directory or in a missing
    directory.
    """
    plt = _plt()
    full = np.asarray(full_pose)
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    a.plot(t, full[:, 0] * 1e3, label="x (mm)")
    a.plot(t, full[:, 1] * 1e3, label="y (mm)")
    a2 = a.twinx()
    a2.plot(t, full[:, 5], "k--", lw=0.9, label="γ (rad)")
    a2.set_ylabel("γ (rad)")
    a.set_ylabel("parasitic x, y (mm)")
    a.legend(loc="upper left")
    a2.legend(loc="upper right")
    b.plot(t, np.asarray(tool_error) * 1e3, "r-")
    b.set_ylabel("tool-point error (mm)")
    b.set_xlabel("t (s)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(title or "exact 3-RPS: parasitic motion and tool-point error of the thesis model")
    return _finish(fig, path)


def plot_tuning(result: Any, path: Optional[str] = None) -> Any:
    """Objective of every tuning trial (feasible, infeasible), the best so
    far, and the preset's, in µm.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    h = result.history
    fig, ax = plt.subplots(figsize=(8, 4.2))
    n = [x["trial"] for x in h]
    v = np.array([x["value"] for x in h]) * 1e6
    ok = np.array([x["feasible"] for x in h])
    ax.semilogy(np.array(n)[ok], v[ok], "o", ms=3.5, label="feasible trial")
    if (~ok).any():
        ax.semilogy(np.array(n)[~ok], v[~ok], "x", ms=3.5, color="0.6", label="infeasible (tracking or fault)")
    best, run = [], np.inf
    for val, good in zip(v, ok):
        run = min(run, val) if good else run
        best.append(run)
    ax.semilogy(n, best, "k-", lw=1.2, label="best so far")
    ax.axhline(result.preset_value * 1e6, color="r", ls="--", lw=1, label="thesis preset")
    ax.set_xlabel("trial")
    ax.set_ylabel("true contour IAE at the tool (µm)")
    ax.set_title(f"tuning {result.controller} on {result.trajectory}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_robustness(draws: Sequence[Any], gain_map: Any, title: str = "", path: Optional[str] = None) -> Any:
    """Monte Carlo draws (true contour error over the clean run's against
    the noise, by delay or payload) and the stability/performance map over
    the two gains (log colour of the ratio; blank where the run faults).
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    noise = np.array([d["noise_std"] for d in draws]) * 1e6
    ratio = np.array([d["ratio"] for d in draws])
    colour_key = "delay" if "delay" in draws[0] else "payload_mass"
    c = np.array([d[colour_key] for d in draws], dtype=float)
    ok = np.array([bool(d["bounded"]) for d in draws])
    sc = a.scatter(noise[ok], ratio[ok], c=c[ok], s=14, cmap="viridis")
    if (~ok).any():
        top = np.max(ratio[ok]) * 2 if ok.any() else 1.0
        a.scatter(noise[~ok], np.full((~ok).sum(), top), marker="x", color="r", s=18, label="fault (drawn at the top)")
        a.legend(fontsize=8)
    fig.colorbar(sc, ax=a, label=colour_key)
    a.set_yscale("log")
    a.set_xlabel("measurement noise std (µm)")
    a.set_ylabel("true contour error / clean run")
    a.set_title("Monte Carlo")
    a.grid(alpha=0.3, which="both")
    ga, gb = gain_map["gains"]
    r = np.array(gain_map["ratio"], dtype=float)
    im = b.pcolormesh(gain_map[gb], gain_map[ga], np.log10(np.where(np.isfinite(r), r, np.nan)), shading="nearest",
                      cmap="magma_r")
    fig.colorbar(im, ax=b, label="log10(true contour error / preset's)")
    b.plot([gain_map["preset"][1]], [gain_map["preset"][0]], "c*", ms=12, label="thesis preset")
    b.set_xscale("log")
    b.set_yscale("log")
    b.set_xlabel(gb)
    b.set_ylabel(ga)
    b.set_title("stability / performance (blank: fault)")
    b.legend(fontsize=8)
    fig.suptitle(title)
    return _finish(fig, path)


def plot_rig_prediction(cells: Sequence[Any], path: Optional[str] = None, title: str = "") -> Any:
    """Predicted against measured for every held-out chapter-4 cell
    (``rps3.rig.Cell``): the rig model (by table) and the pure lag, on
    log axes each column scaled by the rig's value, with the 1.5× and 2×
    bands. Cells the pure lag predicts as zero are drawn at the bottom."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    labels = sorted({c.table for c in cells}, key=lambda k: float(k))
    cmap = plt.get_cmap("tab10")
    x = np.arange(len(cells))
    floor = 0.05
    for k, table in enumerate(labels):
        idx = [i for i, c in enumerate(cells) if c.table == table]
        ax.scatter(x[idx], [max(cells[i].ratio, floor) for i in idx], color=cmap(k), s=22, label=f"Table {table}",
                   zorder=3)
    ax.scatter(x, [max(c.lag_ratio, floor) for c in cells], marker="x", color="0.55", s=16,
               label="pure 0.1 s lag", zorder=2)
    for lo, hi, shade in ((1 / 1.5, 1.5, 0.18), (0.5, 2.0, 0.08)):
        ax.axhspan(lo, hi, color="tab:green", alpha=shade, lw=0)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_ylim(floor * 0.8, 30)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{c.row} {c.column}" for c in cells], rotation=90, fontsize=5)
    ax.set_ylabel("predicted / measured on the rig")
    ax.set_title(title or "chapter 4 held out: model / rig (bands 1.5× and 2×)")
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    ax.grid(alpha=0.3, which="both", axis="y")
    fig.tight_layout()
    return _finish(fig, path)


def plot_calibration(calibration: Any, path: Optional[str] = None) -> Any:
    """Each measurement's residual (norm, µm) with the drawing and with the
    calibrated machine: what :func:`rps3.calibration.calibrate` removed.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    before = np.linalg.norm(calibration.residuals_nominal, axis=1) * 1e6
    after = np.linalg.norm(calibration.residuals, axis=1) * 1e6
    k = np.arange(1, len(before) + 1)
    ax.semilogy(k, before, "o", label="drawing")
    ax.semilogy(k, np.maximum(after, 1e-6), "s", label="calibrated")
    ax.set_xlabel("measurement")
    ax.set_ylabel("residual, µm")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return _finish(fig, path)


def plot_calibration_study(study: Any, path: Optional[str] = None) -> Any:
    """Per drawn machine of :func:`rps3.calibration.validation_study`: the
    tool-point RMS error (µm, log scale) of each model driving it.
    Raises ImportError without matplotlib, :class:`rps3.ArgumentError` for a ``path`` that is a
    directory, in a missing directory or not a figure format's (.png, …).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    keys = [("nominal", "drawing"), ("thesis", "thesis's model, calibrated"), ("random", "random poses"),
            ("planned", "planned poses"), ("predicted", "noise-predicted")]
    n = len(study["nominal_rms"])
    width = 0.8 / len(keys)
    for i, (key, label) in enumerate(keys):
        ax.bar(np.arange(n) + (i - len(keys) / 2 + 0.5) * width, study[key + "_rms"] * 1e6, width, label=label)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(n))
    ax.set_xticklabels([str(k + 1) for k in range(n)])
    ax.set_xlabel("drawn machine")
    ax.set_ylabel("tool-point RMS error, µm")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _finish(fig, path)


def plot_closed_loop_study(study: Any, path: Optional[str] = None) -> Any:
    """Per drawn machine of :func:`rps3.calibration.closed_loop_study`: the
    tool tip's RMS distance from its path (µm, log scale) for each
    controller with the drawing, the calibrated and the built machine as
    its model."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    controllers = list(dict.fromkeys(k.split("_")[0] for k in study if k.endswith("_tool")))
    models = [("nominal", "drawing"), ("calibrated", "calibrated"), ("known", "built machine")]
    ticks, labels = [], []
    for c, controller in enumerate(controllers):
        for m, (key, label) in enumerate(models):
            x = c * (len(models) + 1) + m
            y = study[f"{controller}_{key}_tool"] * 1e6
            jitter = np.linspace(-0.2, 0.2, len(y)) if len(y) > 1 else np.zeros(1)
            ax.scatter(x + jitter, y, s=10, color=f"C{m}", label=label if c == 0 else None)
            ax.hlines(np.median(y), x - 0.3, x + 0.3, color="k", lw=1)
            ticks.append(x)
            labels.append(f"{controller}\n{label}")
    ax.set_yscale("log")
    ax.set_xticks(ticks)
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_ylabel("tool tip RMS contour error, µm")
    ax.legend(fontsize=7)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _finish(fig, path)


def plot_plan_limits(measured: Any, path: Optional[str] = None) -> Any:
    """:func:`rps3.planning.sampled_limits`: each pose coordinate's and
    leg's speed, acceleration and jerk over its limit, against time (a line
    at 1; jerk of the pose coordinates in its own units: no limit is set)."""
    plt = _plt()
    fig, axes = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
    t = measured["t"]
    names = {"pose": ("z", "α", "β"), "legs": ("leg 1", "leg 2", "leg 3")}
    for c, side in enumerate(("pose", "legs")):
        for r, qty in enumerate(("speed", "acceleration", "jerk")):
            ax = axes[r, c]
            d = measured[side][qty]
            lim = measured["limits"][side][qty]
            y = np.abs(d) / lim if lim is not None else np.abs(d)
            for i in range(3):
                ax.plot(t[: len(d)], y[:, i], lw=0.7, label=names[side][i])
            if lim is not None:
                ax.axhline(1.0, color="k", lw=0.8, ls="--")
                ax.set_ylabel(f"|{qty}| / limit", fontsize=8)
            else:
                ax.set_ylabel(f"|{qty}| (no limit)", fontsize=8)
            ax.set_title(f"{side}: {qty}", fontsize=9)
            ax.grid(True, alpha=0.3)
            if r == 0:
                ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t, s")
    return _finish(fig, path)
