"""Kinematic calibration: identify a built machine's geometry from measurements.

A built 3-RPS is not its drawing: its joints, its revolute axes and its legs'
encoder zeros are off by tenths of a millimetre and of a degree. This module
identifies them by nonlinear least squares over every geometric parameter of
the exact model (:class:`rps3.Machine` with ``model="exact"``):

* base joint positions ``b_i`` (9, m), platform joint positions ``a_i``
  (9, m), leg offsets ``o_i`` (3, m; a leg's length is its reading plus its
  offset), and each base revolute axis ``u_i`` (2 tilts each, 6: the axis
  is ``normalize(u0_i + t1 e1_i + t2 e2_i)`` with ``e1``, ``e2`` unit and
  perpendicular to the nominal ``u0_i``);
* with tracker data, also the measured target's offset ``p`` on the platform
  (3, m, platform coordinates; started at the platform centre) and the
  tracker's frame in the base frame (6: a rotation vector and a translation;
  started from the rigid fit of the nominal model's points to the measured
  ones).

The data (:func:`read_measurements`) are leg readings ``l1,l2,l3`` with either

* ``x,y,z``: a target point measured by a laser tracker, m, in the tracker's
  frame. The residual is the measured point less the model's: forward
  kinematics of the legs (readings plus offsets) gives the pose, the pose and
  ``p`` the point, the tracker frame maps it. Forward kinematics rather than
  the poses as extra unknowns: the legs are read to a micrometre, so the
  pose they fix is known far better than a tracker could add to it, and the
  unknowns stay the machine's (39) however many poses are measured.
* ``x,y,z,rx,ry,rz``: a full platform pose from a 6-D probe, m and rad, in
  base coordinates, ``R = R_z(rz) R_y(ry) R_x(rx)`` (the exact model's γ,
  β, α). The residuals are leg-length residuals — inverse kinematics of the
  measured ``(z, α, β)`` less the readings plus offsets — and the parasitic
  coordinates' residuals, the model's ``(x, y, γ)`` at that ``(z, α, β)``
  less the measured ones (γ times the platform joint radius, in m). The
  model's ``(x, y, γ)`` are what the constraints ``u_i·(t + R a_i − b_i) = 0``
  give, so the revolute axes are seen through them alone.

**What cannot be observed.** Some combinations of parameters change no
prediction: with tracker data the choice of the base frame (6: moving it
moves the joints, the axes and the tracker frame together) and of the
platform frame (6: the platform joints and the target offset together). They
are found from the SVD of the column-scaled identification Jacobian at the
start (singular values below :data:`RANK_TOLERANCE` of the largest) and
fixed by a convention: the identified parameters differ from the nominal
ones only along the observable directions (the least change that fits, in
the scaled parameters). :attr:`Calibration.unobservable` lists them. More
unobservable directions than the data's frames explain (too few poses, poses
on one line, a leg never moved) raise :class:`CalibrationError` naming the
rank deficiency.

**Observability.** :attr:`Calibration.condition` is the condition number of
the scaled Jacobian on the observable directions; :func:`observability`
gives it with the O1 (product of singular values, root of their number) and
O4 (noise amplification, ``σ_min² / σ_max``) indices of Nahvi and Hollerbach
for any pose set.

The fit uses scipy's ``least_squares`` with a robust loss (``soft_l1``
unless told otherwise), so that one bad measurement does not move the result
(``pip install rps3[calibrate]``).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ._rps3 import ArgumentError, Rps3Error
from ._validate import as_rows, as_vector, integer, non_negative, number, positive
from .machine import Machine, _from_description

__all__ = [
    "CalibrationError",
    "Measurements",
    "Calibration",
    "read_measurements",
    "write_measurements",
    "calibrate",
    "observability",
    "parameter_names",
    "plan_poses",
    "plan_gcode",
    "perturbed",
    "simulate_measurements",
    "random_poses",
    "tool_point_errors",
    "predicted_tool_point_errors",
    "validation_study",
    "rigid_fit",
    "write_report",
    "RANK_TOLERANCE",
]

#: A direction of the scaled identification Jacobian whose singular value is
#: below this fraction of the largest is not observable.
RANK_TOLERANCE = 1e-7
#: Scale of the parameters (m for lengths, the axes' tilts are unitless):
#: the Jacobian's columns are taken per this unit, so that a millimetre and
#: a milliradian weigh alike.
LENGTH_SCALE = 1e-3
TILT_SCALE = 1e-3
#: Unobservable directions each kind of data explains by its frames.
EXPECTED_GAUGE = {"point": 12, "pose": 0}
#: Least span of each leg's readings over the measured poses, m. A leg that
#: barely moves is seen only through the platform turning about its ball
#: joint on a fixed circle: the Jacobian keeps its rank, but noise-free data
#: then fit to nanometres with the leg's joint and axis far off (its smallest
#: singular values fall to ~1e-6 of the largest), so such data are refused.
MIN_LEG_SPAN = 1e-3
#: Where :func:`validation_study` puts the tracker's target on the platform
#: as drawn (platform frame, m): above the centre.
TRACKER_TARGET = (0.0, 0.0, 0.05)

_LEGS = ("l1", "l2", "l3")
_HEADERS = {
    ("l1", "l2", "l3", "x", "y", "z"): "point",
    ("l1", "l2", "l3", "x", "y", "z", "rx", "ry", "rz"): "pose",
}


class CalibrationError(ArgumentError):
    """Measurements that cannot identify the machine (rank deficiency), or
    a calibration that cannot run (scipy missing)."""


@dataclass(frozen=True)
class Measurements:
    """Leg readings and what was measured at each pose.

    ``legs`` (N, 3), m: the leg readings. ``kind`` is ``"point"`` (``values``
    (N, 3): a tracker's target point, m, tracker frame) or ``"pose"``
    (``values`` (N, 6): x, y, z, rx, ry, rz in m and rad, base frame).
    """

    legs: np.ndarray
    kind: str
    values: np.ndarray

    def __post_init__(self) -> None:
        legs = np.asarray(self.legs, dtype=float)
        values = np.asarray(self.values, dtype=float)
        width = {"point": 3, "pose": 6}[_kind(self.kind)]
        if legs.ndim != 2 or legs.shape[1] != 3 or values.shape != (len(legs), width):
            raise ArgumentError(f"legs must be (N, 3) and values (N, {width}), got {legs.shape} and {values.shape}")
        if not (np.all(np.isfinite(legs)) and np.all(np.isfinite(values))):
            raise ArgumentError("measurements must be finite")
        object.__setattr__(self, "legs", legs)
        object.__setattr__(self, "values", values)

    def __len__(self) -> int:
        return len(self.legs)

    def subset(self, index: Any) -> "Measurements":
        """The measurements at ``index`` (an index array or a boolean mask).
        Raises IndexError for an index outside the rows (numpy's).
        """
        return Measurements(self.legs[index], self.kind, self.values[index])


def read_measurements(path: "os.PathLike[str] | str") -> Measurements:
    """Read a measurement CSV: a header ``l1,l2,l3,x,y,z`` (tracker points)
    or ``l1,l2,l3,x,y,z,rx,ry,rz`` (6-D probe poses), then one row per
    pose, SI units (m, rad). Blank lines and lines starting with ``#`` are
    skipped. Errors (:class:`rps3.ArgumentError`) name the line and column."""
    path = os.fspath(path)
    rows: List[List[float]] = []
    kind = None
    with open(path, newline="") as f:
        for number, line in enumerate(csv.reader(f), start=1):
            if not line or not "".join(line).strip() or line[0].lstrip().startswith("#"):
                continue
            cells = [c.strip() for c in line]
            if kind is None:
                kind = _HEADERS.get(tuple(c.lower() for c in cells))
                if kind is None:
                    raise ArgumentError(
                        f"{path}: line {number}: the header must be l1,l2,l3,x,y,z (tracker points) or "
                        f"l1,l2,l3,x,y,z,rx,ry,rz (probe poses), got {','.join(cells)}")
                width = len(cells)
                names = cells
                continue
            if len(cells) != width:
                raise ArgumentError(f"{path}: line {number}: {len(cells)} columns, the header has {width}")
            row = []
            for column, (name, text) in enumerate(zip(names, cells), start=1):
                try:
                    x = float(text)
                except ValueError:
                    raise ArgumentError(
                        f"{path}: line {number}, column {column} ({name}): {text!r} is not a number") from None
                if not np.isfinite(x):
                    raise ArgumentError(f"{path}: line {number}, column {column} ({name}): {text} is not finite")
                if column <= 3 and x <= 0:
                    raise ArgumentError(
                        f"{path}: line {number}, column {column} ({name}): a leg reading must be positive, got {x}")
                row.append(x)
            rows.append(row)
    if kind is None:
        raise ArgumentError(f"{path}: no header (l1,l2,l3,x,y,z or l1,l2,l3,x,y,z,rx,ry,rz)")
    if not rows:
        raise ArgumentError(f"{path}: no measurements after the header")
    a = np.array(rows)
    return Measurements(a[:, :3], kind, a[:, 3:])


def write_measurements(path: "os.PathLike[str] | str", measurements: Measurements) -> None:
    """Write measurements as :func:`read_measurements` reads them (exactly:
    shortest round-trip floats).
    Raises OSError when ``path`` cannot be written.
    """
    header = list(_LEGS) + (["x", "y", "z"] if measurements.kind == "point" else ["x", "y", "z", "rx", "ry", "rz"])
    with open(os.fspath(path), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for legs, values in zip(measurements.legs, measurements.values):
            w.writerow([repr(float(x)) for x in (*legs, *values)])


def _kind(kind: Any) -> str:
    """``kind`` checked: "point" (a tracker's target) or "pose" (a probe's)."""
    if kind not in ("point", "pose"):
        raise ArgumentError(f"kind must be 'point' or 'pose', got {kind!r}")
    return kind


def parameter_names(kind: str) -> List[str]:
    """The identified parameters' names, in the order of
    :attr:`Calibration.values`. Raises :class:`rps3.ArgumentError` for a
    ``kind`` other than "point" or "pose"."""
    kind = _kind(kind)
    names = [f"b{i}.{c}" for i in (1, 2, 3) for c in "xyz"]
    names += [f"u{i}.t{k}" for i in (1, 2, 3) for k in (1, 2)]
    names += [f"a{i}.{c}" for i in (1, 2, 3) for c in "xyz"]
    names += [f"o{i}" for i in (1, 2, 3)]
    if kind == "point":
        names += [f"p.{c}" for c in "xyz"]
        names += [f"tracker.w{c}" for c in "xyz"] + [f"tracker.{c}" for c in "xyz"]
    return names


def _scales(kind: str) -> np.ndarray:
    s = [LENGTH_SCALE] * 9 + [TILT_SCALE] * 6 + [LENGTH_SCALE] * 12
    if kind == "point":
        s += [LENGTH_SCALE] * 3 + [TILT_SCALE] * 3 + [LENGTH_SCALE] * 3
    return np.array(s)


def _perpendiculars(u: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``u`` and to each other: the tilt
    directions of an axis (for an axis in the base plane, e_z first)."""
    u = u / np.linalg.norm(u)
    seed = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = seed - u * (seed @ u)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


def _rotation(w: np.ndarray) -> np.ndarray:
    """The rotation matrix of rotation vector ``w``."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(w).as_matrix()


def _rotation_vector(r: np.ndarray) -> np.ndarray:
    """The rotation vector of rotation matrix ``r``."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r).as_rotvec()


def rigid_fit(source: np.ndarray, target: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The rotation ``r`` and translation ``d`` minimizing
    ``Σ |r source_k + d − target_k|²`` (Kabsch): the best rigid alignment,
    for ``source`` and ``target`` of one shape (N, 3), N ≥ 3. Raises
    :class:`rps3.ArgumentError` for other shapes or a non-finite value."""
    source, _ = as_rows(source, "source")
    target, _ = as_rows(target, "target")
    if source.shape != target.shape or len(source) < 3:
        raise ArgumentError(f"source and target must have one shape (N, 3), N >= 3, got {source.shape}, "
                            f"{target.shape}")
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    h = (source - cs).T @ (target - ct)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, ct - r @ cs


class _Model:
    """The exact model at parameter values: predictions for the data."""

    def __init__(self, nominal: Machine, data: Measurements):
        self.nominal = nominal
        self.data = data
        self.b0 = np.array(nominal.base_joints)
        self.a0 = np.array(nominal.platform_joints)
        self.u0 = np.array(nominal.revolute_axes)
        self.o0 = np.array(nominal.leg_offsets)
        self.tilts = [_perpendiculars(u) for u in self.u0]
        self.radius = float(np.mean(np.linalg.norm(self.a0[:, :2], axis=1)))
        # Forward kinematics warm starts per data set: the last poses found.
        self.guesses: Dict[int, np.ndarray] = {}

    def machine(self, x: np.ndarray) -> Machine:
        b = self.b0 + x[0:9].reshape(3, 3)
        t = x[9:15].reshape(3, 2)
        u = np.array([self.u0[i] + t[i, 0] * self.tilts[i][0] + t[i, 1] * self.tilts[i][1] for i in range(3)])
        u /= np.linalg.norm(u, axis=1)[:, None]
        a = self.a0 + x[15:24].reshape(3, 3)
        o = self.o0 + x[24:27]
        return self.nominal.with_geometry(base_joints=b, platform_joints=a, revolute_axes=u, leg_offsets=o)

    def points(self, m: Machine, x: np.ndarray, legs: np.ndarray) -> np.ndarray:
        """Base-frame target points at leg readings ``legs``."""
        lengths = legs + np.array(m.leg_offsets)
        guess = self.guesses.get(id(legs))
        if guess is not None:
            poses = m.forward_kinematics(lengths, guess=guess, check_stroke=False).pose
        else:
            poses = np.empty((len(legs), 3))
            for k, l in enumerate(lengths):
                poses[k] = m.forward_kinematics(l, check_stroke=False).pose
        if guess is None:
            self.guesses[id(legs)] = poses
        full = m.full_pose(poses)
        return Machine.platform_points(full, x[27:30])

    def residuals(self, x: np.ndarray, data: Optional[Measurements] = None) -> np.ndarray:
        data = data or self.data
        try:
            return self._residuals(x, data)
        except (Rps3Error, ValueError):
            # Parameters no machine has (a trial step too far): a residual
            # of a metre per entry, which the trust region refuses.
            width = 3 if data.kind == "point" else 6
            return np.full(width * len(data), 1.0)

    def _residuals(self, x: np.ndarray, data: Measurements) -> np.ndarray:
        m = self.machine(x)
        if data.kind == "point":
            p = self.points(m, x, data.legs)
            r, d = _rotation(x[30:33]), x[33:36]
            # Measured points in base coordinates, less the model's.
            return ((data.values @ r.T + d) - p).ravel()
        q = data.values[:, [2, 3, 4]]
        lengths = m.inverse_kinematics(q, check=False)
        full = m.full_pose(q)
        leg = lengths - np.array(m.leg_offsets) - data.legs
        parasitic = full[:, [0, 1, 5]] - data.values[:, [0, 1, 5]]
        parasitic[:, 2] *= self.radius
        return np.hstack([leg, parasitic]).ravel()


def _start(model: _Model, data: Measurements) -> np.ndarray:
    """The drawing, and for tracker data the tracker frame and target offset
    that fit it best: with the drawing's poses (centres ``c_k``, rotations
    ``R_k``) the base-frame point ``R m_k + d = c_k + R_k p`` is linear in
    ``(R, d, p)``; ``R`` solved as any matrix, then made the nearest
    rotation, then ``d`` and ``p`` again for it. (A rigid fit of the centres
    alone cannot start it: at the drawing's poses they lie almost on a line,
    which leaves the rotation about it free.)"""
    n = len(parameter_names(data.kind))
    x = np.zeros(n)
    if data.kind == "point":
        m = model.machine(x)
        centres = model.points(m, x, data.legs)
        full = m.full_pose(model.guesses[id(data.legs)])
        columns = [Machine.platform_points(full, e) - centres for e in np.eye(3)]
        rot = np.stack(columns, axis=2)  # (N, 3, 3): R_k
        k = len(data)
        a = np.zeros((3 * k, 15))
        for i in range(3):
            a[i::3, 3 * i:3 * i + 3] = data.values
            a[i::3, 9 + i] = 1.0
            a[i::3, 12:15] = -rot[:, i, :]
        sol = np.linalg.lstsq(a, centres.ravel(), rcond=None)[0]
        u, _, vt = np.linalg.svd(sol[:9].reshape(3, 3))
        r = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
        b = np.hstack([np.tile(np.eye(3), (k, 1)), -rot.reshape(3 * k, 3)])
        dp = np.linalg.lstsq(b, (centres - data.values @ r.T).ravel(), rcond=None)[0]
        x[27:30] = dp[3:]
        x[30:33] = _rotation_vector(r)
        x[33:36] = dp[:3]
    return x


def _gauss_newton(model: _Model, x: np.ndarray, scale: np.ndarray, gauge: int,
                  iterations: int, free: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Least squares from ``x`` by Levenberg-Marquardt on the truncated SVD
    of the scaled Jacobian (the ``gauge`` weakest directions, and any below
    the rank tolerance, never stepped along; the damping ``λ`` divided by
    ten on a step that lowers the cost, multiplied by ten otherwise): the
    solution and its residuals. ``free`` (a mask) limits the parameters
    that move."""
    free = np.ones(len(x), dtype=bool) if free is None else free
    r = model.residuals(x)
    cost = float(r @ r)
    j = _jacobian(model, x, scale, free, r)
    u, sv, vt = np.linalg.svd(j, full_matrices=False)
    damping = (1e-3 * sv[0]) ** 2
    for _ in range(iterations):
        keep = sv > RANK_TOLERANCE * sv[0]
        keep[max(len(sv) - gauge, 1):] = False
        s = sv[keep]
        step = np.zeros(len(x))
        step[free] = vt[keep].T @ ((u[:, keep].T @ r) * s / (s * s + damping))
        trial = x - scale * step
        rt = model.residuals(trial)
        ct = float(rt @ rt)
        if ct < cost:
            # Converged when a step gains under 1e-10 of the cost (the
            # noise's share: the parameters move by far less than their
            # standard deviations then).
            converged = cost - ct <= 1e-10 * cost + 1e-32
            x, r, cost = trial, rt, ct
            damping /= 10.0
            if converged:
                break
            j = _jacobian(model, x, scale, free, r)
            u, sv, vt = np.linalg.svd(j, full_matrices=False)
        else:
            damping *= 10.0
            if damping > 1e12 * sv[0] ** 2:
                break
    return x, r


def _jacobian(model: _Model, x: np.ndarray, scale: np.ndarray, free: Optional[np.ndarray] = None,
              r0: Optional[np.ndarray] = None) -> np.ndarray:
    """Forward differences of the residuals per scaled parameter (the
    ``free`` ones only, if given; ``r0``: the residuals at ``x``, if known).
    The step, 1e-4 of each scale (0.1 µm,
    1e-7 of a tilt), leaves a truncation error of its order relative to the
    residuals' curvature — far below the noise of any measurement — and
    stays above the forward solve's rounding (~1e-13 m)."""
    step = 1e-4
    r0 = model.residuals(x) if r0 is None else r0
    cols = []
    for k in range(len(x)) if free is None else np.flatnonzero(free):
        h = np.zeros_like(x)
        h[k] = step * scale[k]
        cols.append((model.residuals(x + h) - r0) / step)
    return np.array(cols).T


@dataclass(frozen=True)
class Observability:
    """Observability of a pose set: ``condition`` (σ_max/σ_min of the scaled
    identification Jacobian on its observable directions), ``o1`` (the
    product of the singular values to the power 1/n, per pose),
    ``o4`` (noise amplification index σ_min²/σ_max), ``singular_values``,
    ``rank`` and ``unobservable`` (the directions below the rank
    tolerance, in the scaled parameters)."""

    condition: float
    o1: float
    o4: float
    singular_values: np.ndarray
    rank: int
    unobservable: np.ndarray


def _observability(j: np.ndarray, poses: int) -> Observability:
    _, s, vt = np.linalg.svd(j, full_matrices=True)
    s_full = np.zeros(vt.shape[0])
    s_full[: len(s)] = s
    keep = s_full > RANK_TOLERANCE * s_full[0]
    kept = s_full[keep]
    n = len(kept)
    return Observability(
        condition=float(kept[0] / kept[-1]),
        o1=float(np.exp(np.mean(np.log(kept))) / np.sqrt(poses)),
        o4=float(kept[-1] ** 2 / kept[0]),
        singular_values=s_full,
        rank=n,
        unobservable=vt[~keep],
    )


def observability(poses: Any, machine: Optional[Machine] = None, kind: str = "point") -> Observability:
    """How well measurements at ``poses`` ((N, 3) of (z, α, β)) would
    identify ``machine``'s geometry (the nominal machine: the Jacobian at
    the drawing), for tracker points or probe poses: the quantity a pose plan
    maximizes.
    Raises :class:`rps3.ArgumentError` for another ``kind`` or poses that are not (N, 3) and finite.
    """
    exact = _exact(machine or Machine.thesis())
    poses = np.asarray(poses, dtype=float)
    legs = exact.inverse_kinematics(poses, check=False) - np.array(exact.leg_offsets)
    full = exact.full_pose(poses)
    values = full[:, :3] if kind == "point" else full[:, [0, 1, 2, 3, 4, 5]]
    data = Measurements(legs, kind, values)
    model = _Model(exact, data)
    x = _start(model, data)
    scale = _scales(kind)
    return _observability(_jacobian(model, x, scale), len(poses))


@dataclass(frozen=True)
class Calibration:
    """An identified machine.

    ``machine``: the calibrated machine (exact model); ``names``, ``values``
    (the change from the nominal machine, m and the axes' tilts), ``sigma``
    (their standard deviations from the covariance of the fit, on the
    observable directions; ``covariance`` in full); ``parameters`` the same
    as a dict ``name -> (value, sigma)``; ``residuals`` per measurement
    ((N, 3) points, m, or (N, 6) leg and parasitic residuals, m) before
    (``residuals_nominal``, the nominal machine with its best tracker frame)
    and after; ``condition`` and ``unobservable`` (list of dicts
    ``name -> weight``, the directions fixed by convention); ``target``
    and ``tracker`` (rotation, translation) for tracker data.
    """

    machine: Machine
    kind: str
    names: List[str]
    values: np.ndarray
    sigma: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    residuals_nominal: np.ndarray
    condition: float
    unobservable: List[Dict[str, float]]
    noise: float
    target: Optional[np.ndarray] = None
    tracker: Optional[Tuple[np.ndarray, np.ndarray]] = None
    cost: float = 0.0
    nfev: int = 0
    parameters: Dict[str, Tuple[float, float]] = field(default_factory=dict)

    def rms(self, nominal: bool = False) -> float:
        """RMS of the residuals, m (``nominal=True``: before calibration); a
        float. Never raises."""
        r = self.residuals_nominal if nominal else self.residuals
        return float(np.sqrt(np.mean(r**2)))


def calibrate(measurements: Measurements, machine: Optional[Machine] = None, loss: str = "soft_l1",
              f_scale: Optional[float] = None, max_nfev: int = 200, model: str = "exact") -> Calibration:
    """Identify ``machine``'s geometry (default: the thesis machine's
    drawing) from ``measurements`` (:func:`read_measurements`). ``loss`` and
    ``f_scale`` (m; default three robust standard deviations of the
    residuals, from the plain fit and then once more from the robust one)
    are scipy's robust loss; ``"linear"`` is plain
    least squares. Raises :class:`CalibrationError` where the data cannot
    identify the parameters (naming how many combinations and the largest
    of them), or where scipy is missing. ``model="thesis"`` identifies the
    thesis's model instead (no parasitic motion, no revolute axes: their
    six tilts join the unobservable set), to show what the exact model buys."""
    try:
        from scipy.optimize import least_squares
    except ImportError:  # pragma: no cover - the extra is installed in CI
        raise CalibrationError("rps3.calibrate needs scipy: pip install rps3[calibrate]") from None
    if not isinstance(measurements, Measurements):
        raise TypeError(f"measurements must be rps3.calibration.Measurements, got {type(measurements).__name__}")
    if model not in ("exact", "thesis"):
        raise ArgumentError(f"model must be 'exact' or 'thesis', got {model!r}")
    span = np.ptp(measurements.legs, axis=0)
    if np.any(span < MIN_LEG_SPAN):
        i = int(np.argmin(span))
        raise CalibrationError(
            f"the measurements cannot identify the machine: leg {i + 1}'s readings span {span[i] * 1e6:.1f} µm "
            f"(at least {MIN_LEG_SPAN * 1e3:g} mm needed): a leg that does not move leaves its joint, axis and "
            "offset to a near rank deficiency of the identification Jacobian — measure poses that move every leg")
    exact = _from_description((machine or Machine.thesis())._to_toml(), model)
    kind = measurements.kind
    names = parameter_names(kind)
    scale = _scales(kind)
    fit_model = _Model(exact, measurements)
    x0 = _start(fit_model, measurements)
    rows = len(fit_model.residuals(x0))
    # A plain fit over every parameter first: Gauss-Newton on the
    # truncated SVD of the scaled Jacobian (least-norm steps: the frames'
    # directions, and the `gauge` weakest at least, are never stepped along),
    # halving a step that does not lower the cost. The frames' directions
    # are null only where the model fits the data, so the rank is read at
    # this fit, not at the drawing.
    if kind == "point":
        # First the tracker frame and the target offset alone on the drawing
        # (the target may sit centimetres off the platform centre: the
        # largest and most nonlinear error), then everything.
        first = np.zeros(len(names), dtype=bool)
        first[27:] = True
        x0, _ = _gauss_newton(fit_model, x0, scale, 0, max_nfev, free=first)
    x1, plain_fun = _gauss_newton(fit_model, x0, scale, EXPECTED_GAUGE[kind] + (6 if model == "thesis" else 0),
                                  max_nfev)
    j1 = _jacobian(fit_model, x1, scale)
    obs = _observability(j1, len(measurements))
    gauge = EXPECTED_GAUGE[kind] + (6 if model == "thesis" else 0)
    deficient = len(names) - obs.rank - gauge
    if deficient > 0 or rows < obs.rank:
        worst = _named(obs.unobservable[0] if len(obs.unobservable) else np.zeros(len(names)), names)
        raise CalibrationError(
            f"the measurements cannot identify the machine: the identification Jacobian has rank {obs.rank} "
            f"of {len(names) - gauge} identifiable parameters ({len(measurements)} poses, {rows} residuals); "
            f"{max(deficient, len(names) - gauge - rows)} more combination(s) are unobservable beyond the "
            f"{gauge} of the frames, e.g. {_describe(worst)} — measure more poses, spread over the workspace, "
            f"moving every leg")
    # The convention: no change from the drawing along the unobservable
    # directions. The robust fit runs on the observable coordinates, from
    # the plain fit (which it only reweighs: a few iterations).
    _, _, vt = np.linalg.svd(j1, full_matrices=True)
    basis = vt[: obs.rank].T  # scaled parameters per observable coordinate

    def unpack(y: np.ndarray) -> np.ndarray:
        return x0 + scale * (basis @ y)

    def fun(y: np.ndarray) -> np.ndarray:
        return fit_model.residuals(unpack(y))

    y0 = basis.T @ ((x1 - x0) / scale)
    rounds = 1 if f_scale is not None or loss == "linear" else 2
    fit = None
    residual = plain_fun
    for _ in range(rounds):
        # The loss's scale: three robust standard deviations of the last
        # residuals (1.4826 × the median absolute residual), so that an
        # outlier weighs as its size says and the noise as least squares.
        scale_now = f_scale if f_scale is not None else max(3.0 * 1.4826 * float(np.median(np.abs(residual))), 1e-9)
        fit = least_squares(fun, y0, jac=lambda y: _jacobian(fit_model, unpack(y), scale) @ basis, loss=loss,
                            f_scale=scale_now, method="trf", x_scale=1.0, max_nfev=max_nfev // 4,
                            xtol=1e-10, ftol=1e-10, gtol=1e-10)
        y0, residual = fit.x, fit.fun
    x = unpack(fit.x)
    residuals = fit_model.residuals(x)
    # Covariance on the observable coordinates, mapped back to parameters.
    jy = _jacobian(fit_model, x, scale) @ basis
    dof = max(len(residuals) - obs.rank, 1)
    noise = float(np.sqrt(residuals @ residuals / dof))
    cov_y = noise**2 * np.linalg.pinv(jy.T @ jy)
    cov = (scale[:, None] * basis) @ cov_y @ (scale[:, None] * basis).T
    sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    width = 3 if kind == "point" else 6
    nominal_residuals = fit_model.residuals(x0).reshape(-1, width)
    values = x.copy()
    calibrated = fit_model.machine(x)
    return Calibration(
        machine=calibrated,
        kind=kind,
        names=names,
        values=values,
        sigma=sigma,
        covariance=cov,
        residuals=residuals.reshape(-1, width),
        residuals_nominal=nominal_residuals,
        condition=obs.condition,
        unobservable=[_named(v, names) for v in obs.unobservable],
        noise=noise,
        target=x[27:30].copy() if kind == "point" else None,
        tracker=(_rotation(x[30:33]), x[33:36].copy()) if kind == "point" else None,
        cost=float(fit.cost),
        nfev=int(fit.nfev),
        parameters={n: (float(v), float(s)) for n, v, s in zip(names, values, sigma)},
    )


def _named(v: np.ndarray, names: Sequence[str]) -> Dict[str, float]:
    return {n: float(w) for n, w in zip(names, v) if abs(w) > 1e-3}


def _describe(direction: Dict[str, float]) -> str:
    top = sorted(direction.items(), key=lambda kv: -abs(kv[1]))[:4]
    return " ".join(f"{w:+.2f}·{n}" for n, w in top) or "(none)"


def _exact(machine: Machine) -> Machine:
    """The same machine under the exact model (the one whose axes exist)."""
    return machine if machine.model == "exact" else _from_description(machine._to_toml(), "exact")


def perturbed(machine: Machine, rng: np.random.Generator, joints: float = 5e-4, axes: float = np.radians(0.5),
              offsets: float = 2e-4) -> Machine:
    """A built machine drawn from ``machine``'s drawing: every joint
    coordinate off by up to ``joints`` (m, uniform), each revolute axis
    tilted by up to ``axes`` (rad) about its two perpendiculars, each leg
    offset up to ``offsets`` (m): what :func:`calibrate` identifies. Raises
    :class:`rps3.ArgumentError` for a negative or non-finite amplitude, or a
    drawn geometry the machine file would refuse."""
    joints, axes, offsets = (non_negative(joints, "joints"), non_negative(axes, "axes"),
                             non_negative(offsets, "offsets"))
    exact = _exact(machine)
    u = np.array(exact.revolute_axes)
    tilted = []
    for ui in u:
        e1, e2 = _perpendiculars(ui)
        v = ui + rng.uniform(-axes, axes) * e1 + rng.uniform(-axes, axes) * e2
        tilted.append(v / np.linalg.norm(v))
    return exact.with_geometry(
        base_joints=np.array(exact.base_joints) + rng.uniform(-joints, joints, (3, 3)),
        platform_joints=np.array(exact.platform_joints) + rng.uniform(-joints, joints, (3, 3)),
        revolute_axes=np.array(tilted),
        leg_offsets=np.array(exact.leg_offsets) + rng.uniform(-offsets, offsets, 3))


def simulate_measurements(machine: Machine, poses: Any, kind: str = "point", target: Any = (0.0, 0.0, 0.0),
                          tracker: Optional[Tuple[Any, Any]] = None, leg_noise: float = 0.0,
                          point_noise: float = 0.0, rng: Optional[np.random.Generator] = None) -> Measurements:
    """What the instruments would read on ``machine`` (the true one) at
    ``poses`` ((N, 3) of (z, α, β)): the legs' readings (lengths less the
    offsets) with Gaussian ``leg_noise`` (m), and either the target point at
    ``target`` (platform coordinates) in the tracker's frame (``tracker`` =
    (rotation, translation) of the tracker frame in the base frame: base =
    rotation · tracker + translation; default the base frame) or the full
    pose, with Gaussian ``point_noise`` (m; rad times nothing for the
    probe's angles: the same number). Returns readings (N, 3) m and values
    (N, 3) m or (N, 6) m and rad. Raises :class:`rps3.ArgumentError` for
    another ``kind``, poses that are not (3,) or (N, 3) and finite, or a
    negative noise; :class:`rps3.ConvergenceError` where the exact model's
    constraint solve fails."""
    kind = _kind(kind)
    leg_noise, point_noise = non_negative(leg_noise, "leg_noise"), non_negative(point_noise, "point_noise")
    exact = _exact(machine)
    rng = rng if rng is not None else np.random.default_rng(0)
    poses, _ = as_rows(poses, "poses")
    full = exact.full_pose(poses)
    legs = exact.inverse_kinematics(poses, check=False) - np.array(exact.leg_offsets)
    legs = legs + rng.normal(0.0, leg_noise, legs.shape) if leg_noise > 0 else legs
    if kind == "pose":
        values = full + (rng.normal(0.0, point_noise, full.shape) if point_noise > 0 else 0.0)
        return Measurements(legs, "pose", values)
    points = Machine.platform_points(full, np.asarray(target, dtype=float))
    r, d = (np.eye(3), np.zeros(3)) if tracker is None else (np.asarray(tracker[0]), np.asarray(tracker[1]))
    values = (points - d) @ r  # r.T @ (p - d), row-wise
    if point_noise > 0:
        values = values + rng.normal(0.0, point_noise, values.shape)
    return Measurements(legs, "point", values)


def random_poses(machine: Machine, n: int, rng: np.random.Generator, margin: float = 0.1) -> np.ndarray:
    """``n`` poses (n, 3) drawn uniformly from the workspace, shrunk by
    ``margin`` of each range, whose legs lie inside the stroke. Raises
    TypeError for an ``n`` that is not an int, :class:`rps3.ArgumentError`
    for a negative one or a ``margin`` outside [0, 0.5), and when 1000
    rounds of draws find too few such poses (a stroke the shrunk workspace
    hardly reaches)."""
    n = integer(n, "n", 0, 10_000_000)
    margin = number(margin, "margin")
    if not 0.0 <= margin < 0.5:
        raise ArgumentError(f"margin must lie in [0, 0.5), got {margin}")
    lo = np.array([machine.z_range[0], machine.alpha_range[0], machine.beta_range[0]])
    hi = np.array([machine.z_range[1], machine.alpha_range[1], machine.beta_range[1]])
    pad = margin * (hi - lo)
    out: List[np.ndarray] = []
    stroke = machine.stroke
    for _ in range(1000):
        if len(out) >= n:
            break
        q = rng.uniform(lo + pad, hi - pad, (4 * n, 3))
        l = machine.inverse_kinematics(q, check=False) - np.array(machine.leg_offsets)  # readings
        ok = np.all((l > stroke[0] + 1e-3) & (l < stroke[1] - 1e-3), axis=1)
        out.extend(q[ok])
    if len(out) < n:
        raise ArgumentError(f"only {len(out)} of {n} random poses keep the legs inside the stroke")
    return np.array(out[:n]).reshape(n, 3)


def tool_point_errors(true: Machine, model: Machine, poses: Any, target_true: Any = (0.0, 0.0, 0.0),
                      target_model: Any = (0.0, 0.0, 0.0), align: bool = True) -> np.ndarray:
    """Where the tool point goes wrong when ``model`` drives the ``true``
    machine: at each pose ((N, 3) of (z, α, β)) the model commands the legs
    (its inverse kinematics less its offsets); the true machine's legs take
    those readings (plus its offsets) and its target point ``target_true``
    lands somewhere; the error is its distance from where the model puts its
    ``target_model`` (m, (N,); infinite where the machine cannot take the
    commanded legs). With ``align``, after the best rigid
    alignment of the two point sets (the base frame is a convention: what is
    left once a part is probed).
    Raises :class:`rps3.ArgumentError` for poses that are not (3,) or (N, 3) and finite,
    :class:`rps3.ConvergenceError` where a forward solve fails.
    """
    true = _exact(true)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    readings = model.inverse_kinematics(poses, check=False) - np.array(model.leg_offsets)
    intended = Machine.platform_points(model.full_pose(poses), np.asarray(target_model, dtype=float))
    lengths = readings + np.array(true.leg_offsets)
    try:
        reached = true.forward_kinematics(lengths, guess=poses, check_stroke=False).pose
    except (Rps3Error, ValueError):
        # Some legs the machine cannot take: pose by pose, those without a
        # point get an infinite error.
        reached = np.full((len(poses), 3), np.nan)
        for k, (l, q) in enumerate(zip(lengths, poses)):
            try:
                reached[k] = true.forward_kinematics(l, guess=q, check_stroke=False).pose
            except (Rps3Error, ValueError):
                pass
    ok = np.all(np.isfinite(reached), axis=1)
    errors = np.full(len(poses), np.inf)
    if not np.any(ok):
        return errors
    actual = Machine.platform_points(true.full_pose(reached[ok]), np.asarray(target_true, dtype=float))
    if align:
        r, d = rigid_fit(actual, intended[ok])
        actual = actual @ r.T + d
    errors[ok] = np.linalg.norm(actual - intended[ok], axis=1)
    return errors


def _pose_rows(model: _Model, x: np.ndarray, scale: np.ndarray, poses: np.ndarray, kind: str) -> np.ndarray:
    """The scaled identification Jacobian's rows of each candidate pose,
    (N, rows per pose, parameters), at the drawing."""
    m = model.machine(x)
    legs = m.inverse_kinematics(poses, check=False) - np.array(m.leg_offsets)
    full = m.full_pose(poses)
    values = full[:, :3] if kind == "point" else full
    data = Measurements(legs, kind, values)
    j = _jacobian(_Model(model.nominal, data), x, scale)
    width = 3 if kind == "point" else 6
    return j.reshape(len(poses), width, -1)


def plan_poses(n: int, machine: Optional[Machine] = None, kind: str = "point", candidates: int = 400,
               rng: Optional[np.random.Generator] = None) -> Tuple[np.ndarray, Observability, Observability]:
    """``n`` measurement poses ((n, 3) of (z, α, β)) chosen from
    ``candidates`` random poses of the workspace (legs inside the stroke) to
    make the identification well conditioned: a greedy D-optimal design on
    the observable directions (each step adds the candidate that most raises
    ``log det JᵀJ``, i.e. the O1 index; it starts from the candidate pose
    set's own observable directions, so the frames' directions never count),
    then exchange passes (swap a chosen pose for a candidate while that
    raises it). Returns the poses, their :class:`Observability` and that of
    ``n`` random candidates for comparison."""
    machine = _exact(machine or Machine.thesis())
    rng = rng if rng is not None else np.random.default_rng(0)
    pool = random_poses(machine, candidates, rng)
    names = parameter_names(kind)
    scale = _scales(kind)
    x = np.zeros(len(names))  # the drawing, the target at the platform centre
    model = _Model(machine, Measurements(np.ones((1, 3)), kind, np.zeros((1, 3 if kind == "point" else 6))))
    rows = _pose_rows(model, x, scale, pool, kind)
    flat = rows.reshape(-1, len(names))
    _, sv, vt = np.linalg.svd(flat, full_matrices=False)
    basis = vt[sv > RANK_TOLERANCE * sv[0]].T
    blocks = rows @ basis  # (N, width, r)
    r = basis.shape[1]
    if n * blocks.shape[1] < r:
        raise CalibrationError(f"{n} poses give {n * blocks.shape[1]} residuals for {r} identifiable parameters: "
                               f"plan at least {-(-r // blocks.shape[1])} poses")
    ridge = 1e-9 * float(np.sum(flat**2)) / len(pool) * np.eye(r)
    # Each candidate's share of JᵀJ, once; a set's information is their sum.
    shares = np.einsum("kwi,kwj->kij", blocks, blocks)

    def logdet(m: np.ndarray) -> float:
        return float(np.linalg.slogdet(m)[1])

    chosen: List[int] = []
    info = ridge.copy()
    for _ in range(n):
        best = max((k for k in range(len(pool)) if k not in chosen), key=lambda k: logdet(info + shares[k]))
        chosen.append(best)
        info = info + shares[best]
    improved = True
    passes = 0
    while improved and passes < 3:
        improved, passes = False, passes + 1
        for i in range(n):
            current = logdet(info)
            for k in range(len(pool)):
                if k in chosen:
                    continue
                trial = info - shares[chosen[i]] + shares[k]
                value = logdet(trial)
                if value > current + 1e-9:
                    chosen[i], info, current, improved = k, trial, value, True
    planned = pool[chosen]
    random = pool[rng.choice(len(pool), n, replace=False)]

    def obs(p: np.ndarray) -> Observability:
        return _observability(_pose_rows(model, x, scale, p, kind).reshape(-1, len(names)), len(p))

    return planned, obs(planned), obs(random)


def plan_gcode(poses: np.ndarray, dwell: float = 2.0, feed: float = 600.0) -> str:
    """A G-code program that visits each pose (``Z`` mm, ``A``, ``B``
    degrees) at ``feed`` mm/min and dwells ``dwell`` s there for the
    measurement. ``poses`` (N, 3) m and rad. Raises :class:`rps3.ArgumentError`
    for poses that are not (3,) or (N, 3) and finite, a negative ``dwell``
    or a ``feed`` that is not positive."""
    poses, _ = as_rows(poses, "poses")
    dwell, feed = non_negative(dwell, "dwell"), positive(feed, "feed")
    lines = ["%", "(rps3 calibration poses: visit, dwell, measure the legs and the target)",
             "G21 G90 G94 G61"]
    for k, (z, a, b) in enumerate(poses, start=1):
        lines.append(f"(pose {k})")
        lines.append(f"G1 Z{z * 1e3:.6f} A{np.degrees(a):.7f} B{np.degrees(b):.7f} F{feed:g}")
        lines.append(f"G4 P{dwell:g}")
    lines += ["M2", "%"]
    return "\n".join(lines) + "\n"


def write_report(calibration: Calibration, directory: "os.PathLike[str] | str") -> None:
    """Write ``parameters.csv`` (each parameter's change from the drawing
    and its standard deviation, SI), ``summary.md`` (residuals before and
    after, condition, the combinations fixed by convention) and
    ``residuals.png`` into ``directory``.
    Raises OSError when ``directory`` cannot be written.
    """
    from .plots import plot_calibration

    out = os.fspath(directory)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "parameters.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["parameter", "change", "sigma", "unit"])
        for name, value, sigma in zip(calibration.names, calibration.values, calibration.sigma):
            unit = "1" if name.startswith("u") or ".w" in name else "m"
            w.writerow([name, repr(float(value)), repr(float(sigma)), unit])
    lines = [
        "# Calibration",
        "",
        f"{len(calibration.residuals)} {'tracker points' if calibration.kind == 'point' else 'probe poses'}.",
        "",
        "| | residual RMS (µm) | largest (µm) |",
        "|---|---|---|",
    ]
    for label, r in (("drawing", calibration.residuals_nominal), ("calibrated", calibration.residuals)):
        norms = np.linalg.norm(r, axis=1)
        lines.append(f"| {label} | {calibration.rms(label == 'drawing') * 1e6:.3f} | {norms.max() * 1e6:.3f} |")
    lines += ["", f"Condition number of the scaled identification Jacobian: {calibration.condition:.4g}.",
              f"Estimated measurement noise: {calibration.noise * 1e6:.3f} µm.", "",
              f"{len(calibration.unobservable)} combinations cannot be observed from these data and are "
              "left at the drawing's values (the largest weights of each):", ""]
    lines += [f"* {_describe(d)}" for d in calibration.unobservable]
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    plot_calibration(calibration, os.path.join(out, "residuals.png"))


def predicted_tool_point_errors(calibration: Calibration, nominal: Machine, poses: Any) -> np.ndarray:
    """The tool-point error the measurement noise alone predicts at
    ``poses`` ((N, 3)) when the calibrated model drives the machine: with
    ``e(θ)`` the distance from where a model with parameters ``θ`` puts the
    target to where the machine (the calibrated one standing in for the
    true) takes it on that model's leg commands, ``sqrt(g Σ gᵀ)`` per
    coordinate summed, ``g = ∂e/∂θ`` and ``Σ`` the parameters' covariance
    (m, (N,)). What a calibration at its best leaves; :func:`tool_point_errors`
    measures what it left.
    Raises as :func:`tool_point_errors` does.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    names = calibration.names
    scale = _scales(calibration.kind)
    width = 3 if calibration.kind == "point" else 6
    nominal = _from_description(nominal._to_toml(), calibration.machine.model)
    model = _Model(nominal, Measurements(np.ones((1, 3)), calibration.kind, np.zeros((1, width))))
    x = calibration.values
    machine = calibration.machine
    target = calibration.target if calibration.target is not None else np.zeros(3)

    def error(v: np.ndarray) -> np.ndarray:
        m = model.machine(v)
        p = v[27:30] if calibration.kind == "point" else target
        readings = m.inverse_kinematics(poses, check=False) - np.array(m.leg_offsets)
        intended = Machine.platform_points(m.full_pose(poses), p)
        lengths = readings + np.array(machine.leg_offsets)
        reached = machine.forward_kinematics(lengths, guess=poses, check_stroke=False).pose
        return Machine.platform_points(machine.full_pose(reached), target) - intended

    e0 = error(x)
    # The errors are compared after the best rigid alignment: each
    # parameter's displacement field loses its best small rigid motion
    # (t + ω × p over the points) first.
    p0 = Machine.platform_points(machine.full_pose(poses), target)
    centred = p0 - p0.mean(axis=0)
    rigid = np.zeros((3 * len(poses), 6))
    for i in range(3):
        rigid[i::3, i] = 1.0
    cross = np.zeros((len(poses), 3, 3))  # ω × p = -[p]× ω
    cross[:, 0, 1], cross[:, 0, 2] = centred[:, 2], -centred[:, 1]
    cross[:, 1, 0], cross[:, 1, 2] = -centred[:, 2], centred[:, 0]
    cross[:, 2, 0], cross[:, 2, 1] = centred[:, 1], -centred[:, 0]
    rigid[:, 3:] = cross.reshape(3 * len(poses), 3)
    projector = np.eye(3 * len(poses)) - rigid @ np.linalg.pinv(rigid)
    g = np.empty((len(poses), 3, len(names)))
    for k in range(len(names)):
        h = np.zeros_like(x)
        h[k] = 1e-4 * scale[k]
        g[:, :, k] = (projector @ ((error(x + h) - e0) / h[k]).ravel()).reshape(len(poses), 3)
    return np.sqrt(np.einsum("nik,kl,nil->n", g, calibration.covariance, g))


def validation_study(draws: int = 100, poses: int = 30, validation: int = 200, seed: int = 0,
                     machine: Optional[Machine] = None, joints: float = 5e-4, axes: float = np.radians(0.5),
                     offsets: float = 2e-4, target: float = 1e-3, leg_noise: float = 1e-6,
                     point_noise: float = 5e-6) -> Dict[str, np.ndarray]:
    """Calibration in simulation, ``draws`` times: a built machine drawn
    from the drawing (:func:`perturbed`; the target ``target`` m off its
    nominal place 50 mm above the platform centre, the tracker anywhere),
    measured with noise at ``poses`` planned poses (:func:`plan_poses`, one
    plan for all draws) and at as many random ones, calibrated with the exact
    model (both pose sets) and with the thesis's model (planned poses), and
    judged on ``validation`` held-out random poses by the tool-point error
    after the best rigid alignment (:func:`tool_point_errors`) beside the
    error the noise alone predicts (:func:`predicted_tool_point_errors`).
    Returns per-draw RMS and max errors, m, and the share of held-out poses
    the machine could not take: keys ``nominal``, ``planned``, ``random``,
    ``thesis``, ``predicted`` (each ``_rms``, ``_max``, ``_failed``).
    Raises what :func:`calibrate` raises on a drawn machine (a rank deficiency, named).
    """
    nominal = _exact(machine or Machine.thesis())
    rng = np.random.default_rng(seed)
    plan, _, _ = plan_poses(poses, nominal, rng=np.random.default_rng(seed + 1))
    nominal_target = np.array(TRACKER_TARGET)
    out: Dict[str, List[float]] = {}

    def keep(name: str, e: np.ndarray) -> None:
        # RMS and max over the poses the machine could take; `_failed` the
        # share it could not (a model far off commands legs no pose has).
        finite = e[np.isfinite(e)]
        out.setdefault(name + "_rms", []).append(float(np.sqrt(np.mean(finite**2))) if len(finite) else np.inf)
        out.setdefault(name + "_max", []).append(float(np.max(finite)) if len(finite) else np.inf)
        out.setdefault(name + "_failed", []).append(1.0 - len(finite) / len(e))

    for _ in range(draws):
        true = perturbed(nominal, rng, joints, axes, offsets)
        tip = nominal_target + rng.uniform(-target, target, 3)
        tracker = (_rotation(rng.normal(0.0, 0.5, 3)), rng.normal(0.0, 0.5, 3))
        held_out = random_poses(nominal, validation, rng)
        keep("nominal", tool_point_errors(true, nominal, held_out, tip, nominal_target))
        for name, at in (("planned", plan), ("random", random_poses(nominal, poses, rng))):
            data = simulate_measurements(true, at, "point", target=tip, tracker=tracker, leg_noise=leg_noise,
                                         point_noise=point_noise, rng=rng)
            result = calibrate(data, nominal)
            keep(name, tool_point_errors(true, result.machine, held_out, tip, result.target))
            if name == "planned":
                keep("predicted", predicted_tool_point_errors(result, nominal, held_out))
                thesis = calibrate(data, nominal, model="thesis")
                keep("thesis", tool_point_errors(true, thesis.machine, held_out, tip, thesis.target))
    return {k: np.array(v) for k, v in out.items()}


def tool_path_errors(run: Any, machine: Machine, tool_length: float = 0.1) -> np.ndarray:
    """Distance (N,) in m from the tool tip ``tool_length`` below the
    platform centre, where ``run.pose_true`` puts it, to the path the tip of
    ``machine`` (the built one) traces at the reference poses: the contour
    the part gets, parasitic motion included on both sides. Each sample is
    matched within ±1 s of its own time, as the path metrics are."""
    from .simulation import _distance_to_polyline

    exact = _exact(machine)
    tip = np.array([0.0, 0.0, -float(tool_length)])
    desired = Machine.platform_points(exact.full_pose(run.pose_desired), tip)
    actual = Machine.platform_points(run.pose_true, tip)
    return _distance_to_polyline(actual, desired, max(1, int(np.ceil(1.0 / run.dt))))


def closed_loop_study(draws: int = 10, poses: int = 30, seed: int = 0, machine: Optional[Machine] = None,
                      controllers: Sequence[str] = ("ccs", "ccpm"), trajectory: str = "trajectory2",
                      dt: float = 0.01, tool_length: float = 0.1, joints: float = 5e-4,
                      axes: float = np.radians(0.5), offsets: float = 2e-4, leg_noise: float = 1e-6,
                      probe_noise: float = 5e-6) -> Dict[str, np.ndarray]:
    """The contour the built machine cuts, ``draws`` times: a built machine
    drawn from the drawing (:func:`perturbed`), calibrated from a 6-D
    probe's poses at ``poses`` planned poses (noise ``probe_noise`` in m and
    rad, legs ``leg_noise``), and each of ``controllers`` run on
    ``trajectory`` with the drawing (``nominal``), the calibrated machine
    (``calibrated``) and the built machine itself (``known``: the floor
    calibration can reach) as the controller's model, the plant always the
    built machine (``true_machine=``). A probe's frames are the machine's
    own, so the reference and the true pose share them and no alignment
    enters (a tracker's calibration leaves the frames to the drawing).

    Returns, per ``{controller}_{model}``, per-draw arrays: ``_z`` and
    ``_ab`` the RMS true path distances in z (m) and (α, β) (rad), and
    ``_tool`` and ``_tool_max`` the RMS and max distance of the tool tip
    ``tool_length`` below the platform from its path (:func:`tool_path_errors`), m."""
    from .simulation import simulate

    nominal = _exact(machine or Machine.thesis())
    rng = np.random.default_rng(seed)
    plan, _, _ = plan_poses(poses, nominal, kind="pose", rng=np.random.default_rng(seed + 1))
    out: Dict[str, List[float]] = {}
    for _ in range(draws):
        true = perturbed(nominal, rng, joints, axes, offsets)
        data = simulate_measurements(true, plan, "pose", leg_noise=leg_noise, point_noise=probe_noise, rng=rng)
        models = {"nominal": nominal, "calibrated": calibrate(data, nominal).machine, "known": true}
        for controller in controllers:
            for name, believed in models.items():
                run = simulate(trajectory, controller, dt=dt, machine=believed, true_machine=true)
                if run.fault is not None:
                    raise CalibrationError(f"{controller} with the {name} model faulted: {run.fault}")
                key = f"{controller}_{name}"
                d = run.path_distance
                tool = tool_path_errors(run, true, tool_length)
                for suffix, value in (("_z", np.sqrt(np.mean(d[:, 0] ** 2))), ("_ab", np.sqrt(np.mean(d[:, 1] ** 2))),
                                      ("_tool", np.sqrt(np.mean(tool**2))), ("_tool_max", np.max(tool))):
                    out.setdefault(key + suffix, []).append(float(value))
    return {k: np.array(v) for k, v in out.items()}
