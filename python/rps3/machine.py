"""The machine: parameters, kinematics and dynamics, vectorized over poses."""

from __future__ import annotations

import os

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _rps3
from ._rps3 import ArgumentError
from ._validate import as_1d, as_rows, as_vector, integer, number
from ._limits import BYTES_PER_GRID_POINT, limits

__all__ = ["Machine", "ForwardSolution", "THESIS_MACHINE_FILE"]

#: Largest ``max_iter`` of :meth:`Machine.forward_kinematics`.
MAX_FK_ITERATIONS = 1_000_000
#: Largest ``tol`` of :meth:`Machine.forward_kinematics`, m: a looser
#: residual would return poses that do not have the given leg lengths.
MAX_FK_TOLERANCE = 1e-3

#: The thesis machine's description file, shipped with the package.
THESIS_MACHINE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "machines", "thesis.toml")


@dataclass(frozen=True)
class ForwardSolution:
    """Result of :meth:`Machine.forward_kinematics`.

    ``pose`` is (3,) or (N, 3) as (z [m], alpha [rad], beta [rad]);
    ``iterations`` the Newton-Raphson updates taken (int or (N,) array);
    ``residual`` the final leg-length residual norm in m.
    """

    pose: np.ndarray
    iterations: Any
    residual: Any


class Machine(_rps3.Machine):
    """The 3RPS machine (immutable), in SI units.

    ``Machine()`` and :meth:`Machine.thesis` give the thesis's machine; keyword
    arguments override any parameter: ``base_radius``, ``platform_radius`` (m),
    ``joint_angles`` (deg), ``stroke``, ``z_range`` (m), ``alpha_range``,
    ``beta_range`` (rad) as (min, max), ``platform_mass`` (kg),
    ``platform_inertia`` (kg·m², diagonal), ``upper_mass``, ``lower_mass`` (kg),
    ``upper_inertia``, ``lower_inertia`` (kg·m², transverse), ``lower_com``
    (universal joint to lower-link centre of mass, m), ``upper_com`` (ball
    joint to upper-link centre of mass, m), ``gravity`` (m/s², along −z).

    Poses are ``q = (z, alpha, beta)``: platform centre at (0, 0, z),
    orientation ``R_y(beta) @ R_x(alpha)``.

    Parameters beyond the physical scale (lengths over 1 km, masses over
    1000 t, tilt ranges beyond ±π/2; ``rps3_core::bounds``) raise
    :class:`rps3.ArgumentError` naming the parameter, as do non-finite ones.
    Inputs of every method are held to the same bounds (poses within 1 km and
    1000 rad, rates 1000 per s, accelerations 1e6 per s², forces 1e9 N);
    every method returns finite values or raises.
    """

    _SCALARS = ("base_radius", "platform_radius", "platform_mass", "upper_mass", "upper_inertia",
                "lower_mass", "lower_inertia", "lower_com", "upper_com", "gravity")
    _TRIPLES = ("joint_angles", "platform_inertia")
    _PAIRS = ("stroke", "z_range", "alpha_range", "beta_range")

    def __new__(cls, **kwargs: Any) -> "Machine":
        # Numbers are read here so that a value beyond the float range
        # (10**400) is an ArgumentError naming its keyword, not OverflowError.
        for k, v in kwargs.items():
            if v is None:
                continue
            if k in cls._SCALARS:
                kwargs[k] = number(v, k)
            elif k in cls._TRIPLES or k in cls._PAIRS:
                n = 3 if k in cls._TRIPLES else 2
                if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) != n:
                    raise TypeError(f"{k} must be {n} numbers")
                kwargs[k] = tuple(number(x, f"{k}[{i}]") for i, x in enumerate(v))
        return super().__new__(cls, **kwargs)

    @classmethod
    def thesis(cls, model: str = "thesis") -> "Machine":
        """The thesis's machine (Table 2.1, §2.1, §2.6).

        ``model="thesis"`` (default) is the thesis's kinematics: the platform
        centre moves along z only. ``model="exact"`` is the exact 3-RPS: the
        revolute base joints keep each ball joint in its leg's plane, which
        adds parasitic x, y and gamma (see :meth:`full_pose`). Kinematics and
        controllers follow the model; the dynamics are the thesis model's.
        Raises :class:`rps3.ArgumentError` for another ``model``.
        """
        return cls(model=model)

    @classmethod
    def from_file(cls, path: "os.PathLike[str] | str", model: str = "thesis") -> "Machine":
        """The machine a description file holds (TOML: geometry, limits,
        inertia and motion limits with units; the package ships
        ``rps3.THESIS_MACHINE_FILE``). Raises :class:`rps3.Rps3Error` naming
        the key at fault for a bad file, FileNotFoundError for a missing one."""
        with open(os.fspath(path), encoding="utf-8") as f:
            text = f.read()
        return cls(model=model, description=text)

    def to_file(self, path: "os.PathLike[str] | str") -> None:
        """Write this machine's description file (read back exactly by
        :meth:`from_file`). Raises OSError when ``path`` cannot be written (a
        directory, a missing directory)."""
        self._to_file(os.fspath(path))

    def __reduce__(self) -> Any:
        # Picklable (a Scenario ships to Dask workers): rebuilt from its
        # description file text, which round-trips exactly.
        return (_from_description, (self._to_toml(), self.model))

    def with_rig(self, rig: Optional[Dict[str, Any]] = None) -> "Machine":
        """This machine with the identified drive chain ``rig`` (a dict with
        the keys of ``parameters()["rig"]``; keys left out keep this
        machine's values, and a machine without one needs them all) — or
        without one (``rig=None``). Checked as a description file's ``[rig]``
        group is: raises TypeError for a ``rig`` that is neither a dict nor
        None, :class:`rps3.ArgumentError` naming the key for a missing or bad
        value."""
        if rig is not None and not isinstance(rig, dict):
            raise TypeError(f"rig must be a dict or None, got {type(rig).__name__}")
        return _from_description(self._with_rig(rig)._to_toml(), self.model)

    def with_geometry(self, base_joints: Any = None, platform_joints: Any = None,
                      revolute_axes: Any = None, leg_offsets: Any = None) -> "Machine":
        """This machine with other geometry: ``base_joints`` (3, 3) in base
        coordinates and ``platform_joints`` (3, 3) in platform coordinates
        (m, rows are legs), ``revolute_axes`` (3, 3) the base joints' unit
        axis directions, ``leg_offsets`` (3,) m (a leg's length is its
        reading plus its offset). ``None`` keeps a value; axes that were
        tangent to the base circle stay tangent to new base joints. What a
        calibration identifies (:func:`rps3.calibrate`); checked as a
        description file is: raises :class:`rps3.ArgumentError` for a wrong
        shape, a non-finite value or geometry a description file would refuse
        (axes that are not unit vectors, say), naming it."""
        def rows(x: Any, name: str) -> Any:
            if x is None:
                return None
            arr = np.ascontiguousarray(np.asarray(x, dtype=float))
            if arr.shape != (3, 3):
                raise ArgumentError(f"{name} must have shape (3, 3), got {arr.shape}")
            return arr
        offsets = None if leg_offsets is None else as_vector(leg_offsets, "leg_offsets", 3)
        m = self._with_geometry(rows(base_joints, "base_joints"), rows(platform_joints, "platform_joints"),
                                rows(revolute_axes, "revolute_axes"), offsets)
        return _from_description(m._to_toml(), self.model)

    @property
    def model(self) -> str:
        """Kinematic model: "thesis" or "exact"."""
        return self._p("model")

    def full_pose(self, q: Any) -> np.ndarray:
        """(x, y, z, alpha, beta, gamma) for poses q (3,) or (N, 3): (6,) or (N, 6).

        The exact model solves the parasitic x, y (m) and gamma (rad), with
        ``R = R_z(gamma) R_y(beta) R_x(alpha)``; the thesis model's are zero.
        Raises :class:`rps3.ArgumentError` for a wrong shape or a non-finite
        pose, :class:`rps3.ConvergenceError` where the exact model's constraint
        solve fails.
        """
        arr, single = as_rows(q, "q")
        out = self._full_pose(arr)
        return out[0] if single else out

    @staticmethod
    def platform_points(full_pose: Any, offset: Any) -> np.ndarray:
        """Base-frame positions (N, 3) of a point fixed to the platform at
        ``offset`` (platform axes, m) — e.g. a tool tip ``(0, 0, -L)`` — for
        full poses (6,) or (N, 6) (m, rad: :meth:`full_pose`'s). Raises
        :class:`rps3.ArgumentError` for a wrong shape or a non-finite value."""
        arr, single = as_rows(full_pose, "full_pose", width=6)
        out = _rps3.Machine._platform_points(arr, as_vector(offset, "offset", 3))
        return out[0] if single else out

    # -- read-only parameters ------------------------------------------------
    def _p(self, key: str) -> Any:
        return self.parameters()[key]

    base_radius = property(lambda self: self._p("base_radius"), doc="Base joint circle radius, m.")
    platform_radius = property(lambda self: self._p("platform_radius"), doc="Platform joint circle radius, m.")
    joint_angles = property(lambda self: self._p("joint_angles"), doc="Leg angles about z, degrees.")
    stroke = property(lambda self: self._p("stroke"), doc="Leg length range (min, max), m.")
    z_range = property(lambda self: self._p("z_range"), doc="TOW platform height range, m.")
    alpha_range = property(lambda self: self._p("alpha_range"), doc="TOW alpha range, rad.")
    beta_range = property(lambda self: self._p("beta_range"), doc="TOW beta range, rad.")
    platform_mass = property(lambda self: self._p("platform_mass"), doc="Platform mass, kg.")
    platform_inertia = property(lambda self: self._p("platform_inertia"), doc="Platform inertia diagonal, kg·m².")
    upper_mass = property(lambda self: self._p("upper_mass"), doc="Upper link mass, kg.")
    upper_inertia = property(lambda self: self._p("upper_inertia"), doc="Upper link transverse inertia, kg·m².")
    lower_mass = property(lambda self: self._p("lower_mass"), doc="Lower link mass, kg.")
    lower_inertia = property(lambda self: self._p("lower_inertia"), doc="Lower link transverse inertia, kg·m².")
    lower_com = property(lambda self: self._p("lower_com"), doc="Universal joint to lower-link centre of mass, m.")
    upper_com = property(lambda self: self._p("upper_com"), doc="Ball joint to upper-link centre of mass, m.")
    gravity = property(lambda self: self._p("gravity"), doc="Gravity magnitude along −z, m/s².")
    rig = property(lambda self: None if self._p("rig") is None else dict(self._p("rig")),
                   doc="The rig's drive chain (dict: command_period, point_period (s), pulse (m), "
                       "max_pulse_rate (1/s), per leg delay (s), frequency (rad/s), damping; substep (s)) "
                       "from the description file's [rig] group, or None; what plant='rig' runs.")
    velocity_drive = property(
        lambda self: None if self._p("velocity_drive") is None else dict(self._p("velocity_drive")),
        doc="Velocity-mode drives (dict: time_constant, per leg (s); max_velocity (m/s)) from the description "
            "file's [velocity_drive] group, or None; what plant='velocity' and LinuxCNC's velocity wiring run.")
    motion = property(lambda self: dict(self._p("motion")),
                      doc="Motion limits (dict): leg_speed (m/s), leg_acceleration (m/s²), leg_jerk (m/s³), "
                          "z_speed, z_acceleration, z_jerk (m/s, m/s², m/s³), tilt_speed, tilt_acceleration, tilt_jerk "
                          "(rad/s, rad/s², rad/s³).")

    # -- kinematics ------------------------------------------------------------
    def inverse_kinematics(self, q: Any, check: bool = True) -> np.ndarray:
        """Leg lengths (m) of poses ``q`` of shape (3,) or (N, 3), same shape.

        With ``check=True`` a pose outside the TOW or needing a leg outside its
        stroke raises :class:`rps3.LimitError` naming the pose index and the leg
        or coordinate; ``check=False`` is pure geometry.
        """
        arr, single = as_rows(q, "q")
        out = self._ik(arr, bool(check))
        return out[0] if single else out

    def jacobian(self, q: Any) -> np.ndarray:
        """Exact ``dl/dq`` (rows legs, columns z, alpha, beta): (3, 3) or (N, 3, 3).

        Includes the Euler-rate map; the thesis's (2.20) is its beta = 0 case.
        Units: m per m in the z column, m per rad in the angle columns. Raises
        :class:`rps3.ArgumentError` for a wrong shape or a non-finite pose.
        """
        arr, single = as_rows(q, "q")
        out = self._jacobian(arr)
        return out[0] if single else out

    def forward_kinematics(
        self,
        lengths: Any,
        guess: Optional[Any] = None,
        tol: float = 1e-14,
        max_iter: int = 120,
        check_stroke: bool = True,
    ) -> ForwardSolution:
        """Pose(s) with leg lengths ``lengths`` (m), by Newton-Raphson (2.26).

        ``lengths`` of shape (3,) or (N, 3); (N, 3) rows are solved in order,
        each warm-started from the previous solution — or each from its own
        row of ``guess`` when that is (N, 3). ``guess`` defaults to the
        middle of the workspace. ``tol`` is the leg-length residual (m, at most 1e-3);
        ``max_iter`` at most 1 000 000. Angles come back in (−π/2, π/2).
        Raises :class:`rps3.ConvergenceError` (diverged or cap reached),
        :class:`rps3.SingularError`, :class:`rps3.LimitError` (out-of-stroke
        lengths with ``check_stroke``), :class:`rps3.Rps3Error` (bad input).
        """
        arr, single = as_rows(lengths, "lengths")
        if guess is None:
            zr = self.z_range
            g = np.array([[0.5 * (zr[0] + zr[1]), 0.0, 0.0]])
        elif np.ndim(guess) == 2:
            g, _ = as_rows(guess, "guess")
        else:
            g = as_vector(guess, "guess", 3)[None, :]
        tol = number(tol, "tol")
        if not 0 <= tol <= MAX_FK_TOLERANCE:
            raise ArgumentError(f"tol must lie in [0, {MAX_FK_TOLERANCE}] m, got {tol}")
        max_iter = integer(max_iter, "max_iter", 0, MAX_FK_ITERATIONS)
        poses, iters, res = self._fk(arr, g, tol, max_iter, bool(check_stroke))
        if single:
            return ForwardSolution(poses[0], int(iters[0]), float(res[0]))
        return ForwardSolution(poses, iters, res)

    def workspace(self, alphas: Any, betas: Any) -> Tuple[np.ndarray, np.ndarray]:
        """Reachable z range over a tilt grid (thesis Fig. 2.22).

        Returns ``(z_min, z_max)`` of shape (len(alphas), len(betas)) in m, under
        the stroke and TOW limits; NaN where no z is reachable (tilt outside
        the TOW or legs too short/long for every z). ``alphas`` and ``betas``
        are 1-D, rad. Raises :class:`rps3.ArgumentError` for a non-finite
        tilt, :class:`rps3.ResourceLimitError` past
        ``rps3.limits.max_grid_points``.
        """
        a, _ = as_1d(alphas, "alphas")
        b, _ = as_1d(betas, "betas")
        limits.check("max_grid_points", float(len(a)) * float(len(b)), BYTES_PER_GRID_POINT, "workspace grid points")
        return self._workspace(a, b)

    # -- dynamics ----------------------------------------------------------------
    def inverse_dynamics(
        self,
        q: Any,
        qd: Any,
        qdd: Any,
        method: str = "virtual_work",
        wrench: Optional[Any] = None,
    ) -> np.ndarray:
        """Actuator forces along the legs (N, positive extending) for motion
        (q, qd, qdd) of shape (3,) or (N, 3) (m, rad; per s; per s²).

        ``method`` is ``"virtual_work"`` (2.44–2.74) or ``"newton_euler"``
        (2.27–2.43), two independent formulations. ``wrench`` is an external
        load on the platform (force N, moment N·m about the platform centre, base
        axes) of shape (6,) or (N, 6). Returns (3,) or (N, 3). Raises
        :class:`rps3.ArgumentError` for another ``method``, shapes that differ
        or a non-finite value, :class:`rps3.SingularError` at a singular pose.
        """
        if method not in ("virtual_work", "newton_euler"):
            raise ArgumentError(f"method must be 'virtual_work' or 'newton_euler', got {method!r}")
        q2, single = as_rows(q, "q")
        qd2, _ = as_rows(qd, "qd")
        qdd2, _ = as_rows(qdd, "qdd")
        if not (q2.shape == qd2.shape == qdd2.shape):
            raise ArgumentError(f"q, qd, qdd must have the same shape, got {q2.shape}, {qd2.shape}, {qdd2.shape}")
        w = None
        if wrench is not None:
            w, _ = as_rows(wrench, "wrench", width=6)
            if w.shape[0] == 1 and q2.shape[0] > 1:
                w = np.repeat(w, q2.shape[0], axis=0)
            if w.shape[0] != q2.shape[0]:
                raise ArgumentError(f"wrench must have shape (6,) or ({q2.shape[0]}, 6), got {w.shape}")
        legs, _workspace = self._inverse_dynamics(q2, qd2, qdd2, method, w)
        return legs[0] if single else legs

    def forward_dynamics(self, q: Any, qd: Any, forces: Any) -> np.ndarray:
        """Pose accelerations (3,) or (N, 3) (m/s², rad/s²) that leg forces
        ``forces`` (N, positive extending) produce at poses ``q`` moving at
        ``qd``, all of one shape (3,) or (N, 3). Raises
        :class:`rps3.ArgumentError` for shapes that differ or a non-finite
        value, :class:`rps3.SingularError` at a singular pose."""
        q2, single = as_rows(q, "q")
        qd2, _ = as_rows(qd, "qd")
        f2, _ = as_rows(forces, "forces")
        if not (q2.shape == qd2.shape == f2.shape):
            raise ArgumentError("q, qd, forces must have the same shape")
        out = self._forward_dynamics(q2, qd2, f2)
        return out[0] if single else out

    def dynamic_model(self, q: Any, qd: Any) -> Dict[str, np.ndarray]:
        """Joint-space ``f = A l̈ + B + G`` (3.44) and task-space
        ``F = C q̈ + D + E`` (3.46) at one state ``q``, ``qd`` (3,) each: dict
        with A (3, 3), B, G (3,) in leg space (kg, N), C (3, 3), D, E (3,) in
        pose space (N and N·m per coordinate) and the Jacobian (3, 3). Raises
        :class:`rps3.ArgumentError` for a wrong shape or a non-finite value,
        :class:`rps3.SingularError` at a singular pose."""
        return self._dynamic_model(as_vector(q, "q", 3), as_vector(qd, "qd", 3))

    def energy(self, q: Any, qd: Any) -> np.ndarray:
        """(kinetic, potential) energy in J, shape (2,) or (N, 2), at poses
        ``q`` moving at ``qd`` (both (3,) or (N, 3)). Raises
        :class:`rps3.ArgumentError` for shapes that differ or a non-finite
        value."""
        q2, single = as_rows(q, "q")
        qd2, _ = as_rows(qd, "qd")
        if q2.shape != qd2.shape:
            raise ArgumentError("q and qd must have the same shape")
        out = self._energy(q2, qd2)
        return out[0] if single else out



def _from_description(text: str, model: str) -> Machine:
    return Machine(model=model, description=text)
