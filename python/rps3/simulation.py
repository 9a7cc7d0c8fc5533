"""Closed-loop simulation: :func:`simulate` and the :class:`Run` it returns."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _rps3
from ._rps3 import ArgumentError, Rps3Error
from ._validate import number
from ._limits import BYTES_PER_CYCLE, limits
from .machine import Machine
from .trajectory import Trajectory, trajectory as _named

__all__ = ["simulate", "Scenario", "Run", "preset", "CONTROLLERS"]

CONTROLLERS = tuple(_rps3.CONTROLLERS)

_METRICS = ("tracking_z", "tracking_ab", "contour_z", "contour_ab", "leg_position", "leg_contour")


def _as_trajectory(t: Union[str, Trajectory]) -> Trajectory:
    if isinstance(t, str):
        return _named(t)
    if isinstance(t, Trajectory):
        return t
    raise TypeError(f"trajectory must be a name or a Trajectory, got {type(t).__name__}")


def preset(trajectory: Union[str, Trajectory], controller: str) -> Dict[str, Any]:
    """The gains :func:`simulate` uses for ``gains=None`` (SI), with the thesis
    table they come from under ``"table"``. Position PID and contour-PI gains
    are per metre (the thesis's per-mm gains × 1000); force-control gains are
    per second powers and carry over unchanged."""
    return dict(_rps3._preset(_as_trajectory(trajectory)._native, controller))


class Run:
    """One simulated run: numpy arrays over the N control cycles.

    Arrays (N, 3) unless noted, SI units: ``t`` (N,) s; ``pose_desired``,
    ``pose_actual`` (from forward kinematics of the measured lengths),
    ``velocity_desired``; ``lengths_reference`` (IK of the desired pose),
    ``lengths_target`` (what the loop follows; CCPM: precompensated),
    ``lengths`` (measured), ``lengths_true``; ``command`` (control units for
    position laws, N for force laws); ``tracking_error`` (q_d − q_a),
    ``contour_error`` (E_rz, E_or_alpha, E_or_beta), ``leg_position_error``,
    ``leg_contour_error``; for force laws ``forces`` (leg forces, N),
    ``contact_force`` and ``contact_force_desired`` (pose coordinates, N);
    ``saturated`` (N,) bool; ``fk_iterations`` (N,). ``fault`` is None or a
    dict (cause, message, time, index) — a run stops at its first fault.
    """

    def __init__(self, data: Dict[str, Any], trajectory: Trajectory, controller: str, dt: float,
                 gains: Dict[str, Any], options: Dict[str, Any], machine: Machine) -> None:
        self._metrics = dict(data.pop("metrics"))
        #: Cycles the metrics cover: those that ran before any fault.
        self.metric_cycles: int = int(data.pop("metric_cycles"))
        self.fault: Optional[Dict[str, Any]] = data.pop("fault")
        self.trajectory = trajectory
        self.controller = controller
        self.dt = dt
        self.gains = gains
        self.options = options
        self.machine = machine
        self.t: np.ndarray = data.pop("t")
        self.pose_desired: np.ndarray = data.pop("pose_desired")
        self.velocity_desired: np.ndarray = data.pop("velocity_desired")
        self.pose_actual: np.ndarray = data.pop("pose_actual")
        self.lengths_reference: np.ndarray = data.pop("lengths_reference")
        self.lengths_target: np.ndarray = data.pop("lengths_target")
        self.lengths: np.ndarray = data.pop("lengths")
        self.lengths_true: np.ndarray = data.pop("lengths_true")
        self.command: np.ndarray = data.pop("command")
        #: What the actuator applied each cycle (after the delay line and the
        #: update-period hold).
        self.command_applied: np.ndarray = data.pop("command_applied")
        self.tracking_error: np.ndarray = data.pop("tracking_error")
        self.contour_error: np.ndarray = data.pop("contour_error")
        self.leg_position_error: np.ndarray = data.pop("leg_position_error")
        self.leg_contour_error: np.ndarray = data.pop("leg_contour_error")
        #: True contour error (N, 2): distance of the true pose from the
        #: reference path — z in m, (alpha, beta) in rad — over the path within
        #: ±1 s of the reference time (``rps3_core::trajectory::path_distance``).
        self.path_distance: np.ndarray = data.pop("path_distance")
        #: Nearest path point minus the true pose (N, 3), (z, alpha, beta).
        self.path_error: np.ndarray = data.pop("path_error")
        self.saturated: np.ndarray = data.pop("saturated")
        self.fk_iterations: np.ndarray = data.pop("fk_iterations")
        self.forces: Optional[np.ndarray] = data.pop("forces", None)
        self.contact_force: Optional[np.ndarray] = data.pop("contact_force", None)
        self.contact_force_desired: Optional[np.ndarray] = data.pop("contact_force_desired", None)
        #: True full pose (x, y, z, alpha, beta, gamma) of the plant's leg lengths
        #: under the ``truth`` model (N, 6).
        self.pose_true: np.ndarray = data.pop("pose_true")
        self.truth: str = data.pop("truth")
        self.mcap_path: Optional[str] = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        f = "" if self.fault is None else f", fault={self.fault['cause']}"
        return f"Run({self.trajectory.name!r}, {self.controller!r}, {len(self)} cycles, dt={self.dt}{f})"

    def iae(self, units: str = "si") -> Dict[str, float]:
        """IAE as the thesis defines it (mean absolute error; alpha and beta
        summed; the leg columns sum the three legs), plus ``_max`` and ``_rms``
        variants. Keys: tracking_z, tracking_ab, contour_z, contour_ab,
        leg_position, leg_contour — and, beside them, the true contour error
        ``path_distance_z`` and ``path_distance_ab`` (means of
        :attr:`path_distance`; the thesis's contour columns are its estimate
        (3.13)). ``units="si"`` (m, rad) or ``"thesis"`` (mm for z and legs,
        rad). The metrics cover the :attr:`metric_cycles` cycles that ran
        before any fault; a run that faulted in its first cycle has none and
        raises :class:`rps3.Rps3Error`."""
        if units not in ("si", "thesis"):
            raise ArgumentError("units must be 'si' or 'thesis'")
        self._require_cycles("iae")
        out = dict(self._metrics)
        if units == "thesis":
            for k in list(out):
                if k.startswith(("tracking_z", "contour_z", "leg_", "path_distance_z")):
                    out[k] *= 1e3
        return out

    def _require_cycles(self, what: str) -> None:
        if self.metric_cycles == 0:
            cause = "" if self.fault is None else f" (fault in the first cycle: {self.fault['message']})"
            raise Rps3Error(f"run.{what}(): no control cycle ran{cause}, so there is nothing to measure")

    def tool_points(self, tool_length: float = 0.1) -> Dict[str, np.ndarray]:
        """Tool tip ``tool_length`` m below the platform centre (platform axes):
        ``desired`` — where the thesis's pose (z, alpha, beta) puts it —, ``actual``
        — where the true pose puts it —, and their difference ``error``; (N, 3) m."""
        from .machine import Machine

        offset = np.array([0.0, 0.0, -float(tool_length)])
        qd = self.pose_desired
        desired_full = np.column_stack([np.zeros(len(qd)), np.zeros(len(qd)), qd, np.zeros(len(qd))])
        desired = Machine.platform_points(desired_full, offset)
        actual = Machine.platform_points(self.pose_true, offset)
        return {"desired": desired, "actual": actual, "error": actual - desired}

    def tool_contour_error(self, tool_length: float = 0.1) -> np.ndarray:
        """Distance (N,) in m from the true tool tip to the desired tool path
        (the polyline of desired tool points): the contour error a workpiece
        sees. Each sample is matched to the path within ±1 s of its own time
        (the window of :attr:`path_distance`), so the cost is O(N / dt) and a
        path crossing itself is not matched to its other pass."""
        self._require_cycles("tool_contour_error")
        tool_length = number(tool_length, "tool_length")
        pts = self.tool_points(tool_length)
        window = max(1, int(np.ceil(1.0 / self.dt)))
        return _distance_to_polyline(pts["actual"], pts["desired"], window)

    def arrays(self) -> Dict[str, np.ndarray]:
        """Every array of the run by name."""
        names = ["t", "pose_desired", "velocity_desired", "pose_actual", "pose_true", "lengths_reference", "lengths_target",
                 "lengths", "lengths_true", "command", "command_applied", "tracking_error", "contour_error", "leg_position_error",
                 "leg_contour_error", "path_distance", "path_error", "saturated", "fk_iterations", "forces", "contact_force",
                 "contact_force_desired"]
        return {n: getattr(self, n) for n in names if getattr(self, n) is not None}


def _distance_to_polyline(points: np.ndarray, path: np.ndarray, window: Optional[int] = None) -> np.ndarray:
    """Shortest distance from each point (N, 3) to the polyline through
    ``path`` (M, 3): over the segments within ``window`` of the point's own
    index, or over all of them (``rps3_core::trajectory::polyline_distance``)."""
    return _rps3._polyline_distance(np.ascontiguousarray(points, dtype=float),
                                    np.ascontiguousarray(path, dtype=float), window)


def simulate(
    trajectory: Union[str, Trajectory],
    controller: str,
    gains: Optional[Dict[str, Any]] = None,
    dt: float = 0.01,
    machine: Optional[Machine] = None,
    **options: Any,
) -> Run:
    """Simulate ``controller`` following ``trajectory``.

    Controllers: ``open_loop``, ``pid`` (uncoupled, Fig. 4.16), ``ccs``
    (Fig. 3.3), ``ccpm`` (Fig. 3.4) on the identified ARX legs (3.26);
    ``ccpm_thesis`` (the thesis's CCPM as written); ``fc``, ``fc_ccs``,
    ``fc_ccpm`` (computed torque, Fig. 3.23/3.24), ``fc_ccs_thesis`` and
    ``fc_ccpm_thesis`` (the reading that reproduces the thesis's Tables
    3.8/3.10: no reference-rate feed-forward, no projection) and
    ``hybrid``, ``hybrid_ccs`` (3.50–3.58, Fig. 3.32) on the rigid-body plant.
    ``gains=None`` takes the thesis's preset for the trajectory and controller
    (see :func:`preset`); a dict overrides single gains. ``dt`` is the control
    period in s (1e-4 … 0.1; thesis 0.01).

    Options: ``quantization`` (m, e.g. 1e-6 for the optical scale),
    ``noise_std`` (m), ``seed``, ``read_period`` (s, a multiple of ``dt``),
    ``delay`` (whole periods), ``update_period`` (s, a multiple of ``dt``:
    the actuator holds each command that long), ``fk_tolerance``,
    ``fk_max_iterations`` (servo default 8; reaching it is a fault),
    ``after_fault`` (s of safe stop recorded after a fault; default 0: the
    run ends at the fault), ``anti_windup`` (back-calculation gain, 0…1);
    position laws: ``leg_slowdown`` (3 factors, ARX legs),
    ``precompensation`` (CCPM only: 'pose' or 'leg_euler'), ``jacobian``
    ('exact' or 'thesis'), ``tell_delay``, ``max_command``; CCPM and FC+CCPM:
    ``projection`` (bool); force laws: ``feedforward`` (bool: the reference
    leg rate and acceleration enter the computed torque, default True);
    force and hybrid laws: ``stop_ramp`` (s), ``stop_target`` ('gravity' or
    'zero'), hybrid: ``withdraw`` (m); rigid plant:
    ``drive`` ('ideal' or 'motor'), ``payload_mass`` (kg), ``payload_inertia``
    (kg·m²), ``leg_friction`` (N·s/m), ``max_force`` (N), ``max_step`` (s);
    hybrid: ``contact_stiffness`` (N/m), ``contact_force`` (N),
    ``force_ramp`` (s), ``contact_offset`` (m, surface above the start z);
    ``mcap`` (path: write the run as an MCAP log), ``metadata`` (dict stored
    in the MCAP metadata); ``truth`` ('thesis' or 'exact', default: the
    machine's model) — the model that turns the plant's true leg lengths into
    ``run.pose_true``; ``precision`` ('f64', default, or 'f32': the
    controller computes in single precision, as on a Cortex-M4F, inside the
    f64 plant — the sensor reading rounded into it, its command converted
    back). The controller uses ``machine.model``. An option that
    does not apply to the controller or its plant raises :class:`rps3.Rps3Error`;
    an unknown option or gain name raises TypeError.

    The GIL is released while it runs; Ctrl-C raises KeyboardInterrupt.
    Raises :class:`rps3.LimitError` if the trajectory starts outside the
    limits, :class:`rps3.ArgumentError` for bad arguments,
    :class:`rps3.ResourceLimitError` for a run of more than
    ``rps3.limits.max_cycles`` cycles (or more than memory holds). Every
    argument is checked before the log file is touched; the log is written
    under a temporary name and renamed onto ``mcap`` when the run ends
    (normally, on a fault, an error or an interrupt), so it is always a valid
    MCAP and a refused run leaves an existing file as it was.
    """
    return Scenario(trajectory, controller, gains=gains, dt=dt, machine=machine, **options).run()


def _checked(trajectory: Any, controller: Any, gains: Any, dt: Any, machine: Any) -> Tuple[Trajectory, str, Optional[Dict[str, Any]], float, Machine]:
    # Types are checked here; names, ranges and which options apply to which
    # controller are checked once, by the core's Scenario.
    traj = _as_trajectory(trajectory)
    if not isinstance(controller, str):
        raise TypeError(f"controller must be a str, got {type(controller).__name__}")
    dt = number(dt, "dt")
    m = machine if machine is not None else Machine.thesis()
    if not isinstance(m, _rps3.Machine):
        raise TypeError(f"machine must be an rps3.Machine, got {type(m).__name__}")
    if gains is not None and not isinstance(gains, dict):
        raise TypeError(f"gains must be a dict or None, got {type(gains).__name__}")
    if gains is not None and "table" in gains:
        # A preset's (or run.gains') provenance label: the gains round-trip.
        if not isinstance(gains["table"], str):
            raise Rps3Error(f"gains: 'table' is the preset's source label (a str), got {type(gains['table']).__name__}")
        gains = {k: v for k, v in gains.items() if k != "table"}
    return traj, controller, gains, dt, m


def _check_log_options(options: Dict[str, Any]) -> None:
    """``mcap`` a path, ``metadata`` a dict of finite JSON values — checked
    when the scenario is built, before any file is touched."""
    mcap_path, metadata = options.get("mcap"), options.get("metadata")
    if mcap_path is not None:
        if not isinstance(mcap_path, (str, os.PathLike)):
            raise TypeError(f"mcap must be a path, got {type(mcap_path).__name__}")
        p = os.fspath(mcap_path)
        if isinstance(p, bytes) or not p or os.path.isdir(p):
            raise ArgumentError(f"mcap: {p!r} is not a file path (a directory or empty)")
    if metadata is not None:
        if mcap_path is None:
            raise ArgumentError("metadata is stored in the MCAP log: give mcap= too")
        if not isinstance(metadata, dict):
            raise TypeError(f"metadata must be a dict, got {type(metadata).__name__}")
        try:
            json.dumps(metadata, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ArgumentError(f"metadata must be JSON with finite numbers: {exc}") from None


class Scenario:
    """One closed-loop run, described completely: the arguments of
    :func:`simulate`, checked by the core when the scenario is built (names,
    ranges, options that do not apply to the controller or its plant), and
    run with :meth:`run`. Picklable — the unit of a sweep.

    >>> s = Scenario("trajectory2", "ccpm", quantization=1e-6)
    >>> s.run().fault is None
    True
    """

    def __init__(self, trajectory: Union[str, Trajectory], controller: str, gains: Optional[Dict[str, Any]] = None,
                 dt: float = 0.01, machine: Optional[Machine] = None, **options: Any) -> None:
        traj, controller, gains, dt, m = _checked(trajectory, controller, gains, dt, machine)
        self.trajectory = traj
        self.controller = controller
        self.gains = None if gains is None else dict(gains)
        self.dt = dt
        self.machine = m
        self.options = dict(options)
        native = {k: v for k, v in options.items() if k not in ("mcap", "metadata")}
        #: The most records the run produces (its size against rps3.limits).
        self.cycles: int = _rps3._check_scenario(m, traj._native, controller, dt, self.gains, native)
        _check_log_options(options)

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.options.items())
        return f"Scenario({self.trajectory.name!r}, {self.controller!r}, dt={self.dt}{extra})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (self.trajectory == other.trajectory and self.controller == other.controller
                and self.gains == other.gains and self.dt == other.dt and self.machine == other.machine
                and self.options == other.options)

    __hash__ = None  # type: ignore[assignment]

    def run(self) -> Run:
        """Simulate the scenario (GIL released; Ctrl-C raises KeyboardInterrupt)."""
        traj, controller, gains, dt, m = self.trajectory, self.controller, self.gains, self.dt, self.machine
        options = dict(self.options)
        mcap_path = options.pop("mcap", None)
        metadata = options.pop("metadata", None)
        used = preset(traj, controller)
        used.update(gains or {})
        native_options = dict(options)
        max_cycles = limits.check("max_cycles", self.cycles, BYTES_PER_CYCLE, "simulation cycles")
        if mcap_path is not None:
            native_options["mcap"] = os.fspath(mcap_path)
            native_options["metadata"] = json.dumps(
                {"gains": used, "options": options, "machine": m.parameters(), "user": metadata or {}},
                default=str, allow_nan=False)
        data = _rps3._simulate(m, traj._native, controller, dt, gains, native_options, max_cycles)
        run = Run(dict(data), traj, controller, dt, used, dict(options), m)
        run.mcap_path = None if mcap_path is None else os.fspath(mcap_path)
        return run


