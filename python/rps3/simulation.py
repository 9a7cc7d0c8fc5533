"""Closed-loop simulation: :func:`simulate` and the :class:`Run` it returns."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _rps3
from ._rps3 import ArgumentError, Rps3Error
from ._io import output_path, write_text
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
    """The gains of the thesis's table for a thesis ``trajectory`` and
    ``controller`` (SI) — what :func:`simulate` runs with on that trajectory
    for ``gains=None``, or on any trajectory with ``preset=`` its name —, with
    the table they come from under ``"table"``. Position PID and contour-PI
    gains are in the drive's unit per metre (the thesis's per-mm gains ×
    1000); force-control gains are per second powers and carry over
    unchanged. A user trajectory has no table: :class:`rps3.ArgumentError`."""
    return dict(_rps3._preset(_as_trajectory(trajectory)._native, controller))


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as Python numbers and lists (what the
    settings' parser reads); dicts and sequences element by element."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "__index__") and not isinstance(value, (bool, int)):
        return int(value.__index__())
    return value


#: Every array of a run, by name, with what it holds (the core's one list).
ARRAYS: Dict[str, str] = dict(_rps3.RUN_ARRAYS)


class Run:
    """One simulated run: numpy arrays over the N control cycles, one
    attribute per entry of :data:`rps3.simulation.ARRAYS` (names and what
    each holds, SI units; (N, 3) unless noted): ``t``, ``pose_desired``,
    ``pose_actual``, ``pose_true`` and its ``pose_true_valid`` mask,
    ``lengths``, ``command``, ``tracking_error``, ``contour_error``,
    ``path_distance`` (the true contour error) … and, for force laws,
    ``forces``, ``contact_force``, ``contact_force_desired`` (None
    otherwise). ``fault`` is None or a dict (cause, message, time, index) — a
    run stops at its first fault. ``scenario`` is the :class:`Scenario` that
    produced the run.
    """

    t: np.ndarray
    pose_true: np.ndarray
    pose_true_valid: np.ndarray
    lengths: np.ndarray
    command: np.ndarray
    path_distance: np.ndarray
    forces: Optional[np.ndarray]

    def __init__(self, data: Dict[str, Any], trajectory: Trajectory, controller: str, dt: float,
                 gains: Dict[str, Any], options: Dict[str, Any], machine: Machine,
                 scenario: Optional["Scenario"] = None) -> None:
        #: The scenario that produced the run (settings, trajectory, machine).
        self.scenario = scenario
        self._metrics = dict(data.pop("metrics"))
        #: Cycles the metrics cover: those that ran before any fault.
        self.metric_cycles: int = int(data.pop("metric_cycles"))
        #: Of those, the cycles the true contour metrics (``path_distance_*``)
        #: cover: those whose true pose was solved (``pose_true_valid``);
        #: None for a run with ``path_metrics=False``.
        self.path_metric_cycles: Optional[int] = data.pop("path_metric_cycles", None)
        self.fault: Optional[Dict[str, Any]] = data.pop("fault")
        self.trajectory = trajectory
        self.controller = controller
        self.dt = dt
        self.gains = gains
        self.options = options
        self.machine = machine
        for name in ARRAYS:
            setattr(self, name, data.pop(name, None))
        self.truth: str = data.pop("truth")
        self.mcap_path: Optional[str] = None

    def __getattr__(self, name: str) -> Any:
        # Only reached for a missing attribute: name the arrays a run has.
        raise AttributeError(f"Run has no {name!r}; its arrays: {', '.join(ARRAYS)}")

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
        (3.13); absent for a run with ``path_metrics=False``). ``units="si"`` (m, rad) or ``"thesis"`` (mm for z and legs,
        rad). The metrics cover the :attr:`metric_cycles` cycles that ran
        before any fault (the true contour ones, of those, the
        :attr:`path_metric_cycles` whose true pose was solved); a run that
        faulted in its first cycle has none and raises
        :class:`rps3.Rps3Error`."""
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
        — where the true pose puts it —, and their difference ``error``; (N, 3) m.
        Raises :class:`rps3.Rps3Error` for a run without its true pose
        (``path_metrics=False``)."""
        from .machine import Machine

        if self.pose_true is None:
            raise Rps3Error("run.tool_points(): the run has no true pose (path_metrics=False)")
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
        path crossing itself is not matched to its other pass. Raises
        :class:`rps3.Rps3Error` for a run without cycles or without its true
        pose, :class:`rps3.ArgumentError` for a non-finite ``tool_length``."""
        self._require_cycles("tool_contour_error")
        tool_length = number(tool_length, "tool_length")
        pts = self.tool_points(tool_length)
        window = max(1, int(np.ceil(1.0 / self.dt)))
        return _distance_to_polyline(pts["actual"], pts["desired"], window)

    def arrays(self) -> Dict[str, np.ndarray]:
        """Every array of the run by name (:data:`ARRAYS`; those it has), each
        with the run's cycles along its first axis and the unit of the
        attribute of that name. Never raises."""
        return {n: getattr(self, n) for n in ARRAYS if getattr(self, n) is not None}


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
    preset: Optional[str] = None,
    true_machine: Optional[Machine] = None,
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
    On a thesis trajectory ``gains=None`` takes the thesis's table for it and
    the controller (see :func:`preset`), and a dict overrides single gains. A
    user or G-code trajectory has no table: give ``preset=`` the name of the
    thesis trajectory whose table to start from (e.g. ``"trajectory2"``), or
    ``gains=`` every gain (those not given are zero). ``dt`` is the control
    period in s (1e-4 … 0.1; thesis 0.01). The names of every setting are
    the core's (``rps3.Scenario.names()``): the same in a scenario file
    (:meth:`Scenario.to_file`) and on the command line (``--set``).

    Options: ``quantization`` (m, e.g. 1e-6 for the optical scale; 0 or
    None: an ideal sensor),
    ``noise_std`` (m), ``seed``, ``read_period`` (s, a multiple of ``dt``),
    ``plant`` (position laws: 'arx', the identified legs, default; 'rig', the
    machine's identified drive chain, commands in pulses; 'velocity', its
    velocity-mode drives fed the planned leg rate plus the law's
    correction, commands in m/s and gains per m of leg error in m/s),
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
    back). The controller uses ``machine.model``.

    ``true_machine`` (an :class:`rps3.Machine`, e.g. a calibrated
    machine's truth or a drawn one) is the machine as built, when it is not
    the ``machine`` the controller believes in: the plant, the drives'
    readings (its leg offsets) and ``run.pose_true`` are its (``truth``
    then defaults to its model), and it starts where the controller's start
    readings put it — so ``run.pose_true`` and the path metrics measure the
    contour the built machine cuts. Position laws only. An option that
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
    return Scenario(trajectory, controller, gains=gains, dt=dt, machine=machine, preset=preset,
                    true_machine=true_machine, **options).run()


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
    :func:`simulate`, parsed once into the core's typed run settings and
    checked when the scenario is built (names — an unknown one is refused
    with the closest known —, ranges, settings that do not apply to the
    controller or its plant), and run with :meth:`run`. Picklable — the unit
    of a sweep. :meth:`to_file` writes the settings as a scenario file
    (TOML, the same names), :meth:`from_file` reads one, :meth:`replace`
    makes a changed copy.

    >>> s = Scenario("trajectory2", "ccpm", quantization=1e-6)
    >>> s.run().fault is None
    True
    >>> s.replace(quantization=2e-6).settings()["quantization"]
    2e-06
    """

    def __init__(self, trajectory: Union[str, Trajectory], controller: str, gains: Optional[Dict[str, Any]] = None,
                 dt: float = 0.01, machine: Optional[Machine] = None, preset: Optional[str] = None,
                 true_machine: Optional[Machine] = None, **options: Any) -> None:
        traj, controller, gains, dt, m = _checked(trajectory, controller, gains, dt, machine)
        if true_machine is not None and not isinstance(true_machine, _rps3.Machine):
            raise TypeError(f"true_machine must be an rps3.Machine, got {type(true_machine).__name__}")
        self.trajectory = traj
        self.controller = controller
        self.gains = None if gains is None else dict(gains)
        self.dt = dt
        self.machine = m
        #: The machine as built, when it is not ``machine`` (see :func:`simulate`).
        self.true_machine = true_machine
        self.preset = preset
        self.options = dict(options)
        keywords = {k: v for k, v in options.items() if k not in ("mcap", "metadata")}
        keywords.update(controller=controller, dt=dt, gains=self.gains, preset=preset)
        #: The core's typed settings, parsed once.
        self._settings = _rps3.Settings(_plain(keywords))
        cycles, used = _rps3._check_scenario(m, traj._native, self._settings, true_machine)
        #: The most records the run produces (its size against rps3.limits).
        self.cycles: int = cycles
        #: The gains the run uses (SI), with the table they started from under
        #: ``"table"`` ("given": gains= whole, no table).
        self.gains_used: Dict[str, Any] = dict(used)
        _check_log_options(options)

    @staticmethod
    def names() -> Tuple[str, ...]:
        """Every setting's name, as the core defines it (scenario files and
        ``--set`` take the same; ``gains`` is a dict of :meth:`gain_names`).
        Never raises."""
        return tuple(_rps3.Settings.names())

    @staticmethod
    def gain_names() -> Tuple[str, ...]:
        """Every gain's name (each law's family takes some of them). Never
        raises."""
        return tuple(_rps3.Settings.gain_names())

    def settings(self) -> Dict[str, Any]:
        """The settings given (as the core parsed them), by name, in SI units.
        Never raises."""
        return dict(self._settings.to_dict())

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with ``changes`` (any argument of the constructor; an
        option set to None goes back to its default). Raises what the
        constructor raises for the changed arguments
        (:class:`rps3.UnknownOptionError` for a name that is no option)."""
        kw: Dict[str, Any] = dict(trajectory=self.trajectory, controller=self.controller, gains=self.gains,
                                  dt=self.dt, machine=self.machine, preset=self.preset,
                                  true_machine=self.true_machine, **self.options)
        kw.update(changes)
        kw = {k: v for k, v in kw.items() if v is not None or k in ("gains", "machine", "preset", "true_machine")}
        return Scenario(**kw)

    def to_file(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the settings as a scenario file (TOML, ``format = 1``). A
        thesis trajectory is written by name; a user trajectory and the
        machine are not part of the file (give them to :meth:`from_file`).
        Written atomically; raises :class:`rps3.ArgumentError` for a path that
        is a directory or in a missing directory."""
        target = output_path(path, "scenario file")
        settings = self._settings
        if _is_thesis(self.trajectory):
            settings = settings.merged(_rps3.Settings({"trajectory": self.trajectory.name}))
        write_text(target, settings.to_toml())

    @classmethod
    def from_file(cls, path: Union[str, "os.PathLike[str]"], trajectory: Union[str, Trajectory, None] = None,
                  machine: Optional[Machine] = None, **changes: Any) -> "Scenario":
        """The scenario a scenario file describes (``trajectory`` given here
        replaces the file's; ``changes`` as in :meth:`replace`). Raises
        FileNotFoundError for a missing file, TypeError or
        :class:`rps3.ArgumentError` naming the key at fault for a bad file,
        :class:`rps3.ArgumentError` when neither the file nor ``trajectory``
        names a trajectory."""
        with open(os.fspath(path), encoding="utf-8") as f:
            settings = _rps3.Settings.from_toml(f.read()).to_dict()
        return cls._from_settings(settings, trajectory, machine, changes)

    @classmethod
    def _from_settings(cls, settings: Dict[str, Any], trajectory: Union[str, Trajectory, None],
                       machine: Optional[Machine], changes: Dict[str, Any]) -> "Scenario":
        kw = dict(settings)
        named = kw.pop("trajectory", None)
        traj = trajectory if trajectory is not None else named
        if traj is None:
            raise ArgumentError("the scenario names no trajectory: give trajectory=")
        if "controller" not in kw and "controller" not in changes:
            raise ArgumentError("the scenario names no controller")
        kw.update(changes)
        return cls(traj, kw.pop("controller"), machine=machine, **kw)

    def __repr__(self) -> str:
        extra = "".join(f", {k}={v!r}" for k, v in self.options.items())
        p = "" if self.preset is None else f", preset={self.preset!r}"
        return f"Scenario({self.trajectory.name!r}, {self.controller!r}, dt={self.dt}{p}{extra})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (self.trajectory == other.trajectory and self._settings == other._settings
                and self.machine == other.machine and self.true_machine == other.true_machine
                and self.options.get("mcap") == other.options.get("mcap")
                and self.options.get("metadata") == other.options.get("metadata"))

    __hash__ = None  # type: ignore[assignment]

    def run(self) -> Run:
        """Simulate the scenario (GIL released; Ctrl-C raises KeyboardInterrupt)."""
        traj, m = self.trajectory, self.machine
        options = {k: v for k, v in self.options.items() if k not in ("mcap", "metadata")}
        mcap_path = self.options.get("mcap")
        metadata = self.options.get("metadata")
        used = dict(self.gains_used)
        max_cycles = limits.check("max_cycles", self.cycles, BYTES_PER_CYCLE, "simulation cycles")
        run_json = None
        if mcap_path is not None:
            run_json = json.dumps(
                {"gains": used, "options": options, "scenario": self._settings.to_dict(),
                 "machine": m.parameters(),
                 "true_machine": None if self.true_machine is None else self.true_machine.parameters(),
                 "user": metadata or {}},
                default=str, allow_nan=False)
        data = _rps3._simulate(m, traj._native, self._settings,
                               None if mcap_path is None else os.fspath(mcap_path), run_json, max_cycles,
                               self.true_machine)
        run = Run(dict(data), traj, self.controller, self.dt, used, options, m, scenario=self)
        run.mcap_path = None if mcap_path is None else os.fspath(mcap_path)
        return run


def _is_thesis(t: Trajectory) -> bool:
    """Whether ``t`` is the thesis trajectory of its name."""
    return t.name in _rps3.TRAJECTORIES and _named(t.name) == t
