"""Reference trajectories in pose space (z [m], alpha [rad], beta [rad])."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Optional

import numpy as np

from . import _rps3
from ._rps3 import ArgumentError
from ._validate import as_1d, as_rows, as_vector, number, positive
from ._limits import BYTES_PER_SAMPLE, limits
from .machine import Machine

__all__ = ["Trajectory", "TrajectorySample", "Violation", "trajectory", "TRAJECTORIES"]

TRAJECTORIES = tuple(_rps3.TRAJECTORIES)


# The functional form: its field types are objects, not strings a reader
# (pdoc, typing.get_type_hints) would have to resolve in namedtuple's namespace.
TrajectorySample = NamedTuple("TrajectorySample", [("q", np.ndarray), ("qd", np.ndarray), ("qdd", np.ndarray)])
TrajectorySample.__doc__ = """Desired pose, rate and acceleration: each (3,) or (N, 3) (m, rad; per s; per s²)."""
TrajectorySample.__module__ = __name__


@dataclass(frozen=True)
class Violation:
    """The first limit violation along a trajectory.

    ``kind`` is "stroke" (then ``leg`` is 1..3) or "workspace" (then
    ``coordinate`` is "z", "alpha" or "beta"); ``bound`` "minimum"/"maximum";
    ``value`` and ``limit`` in m or rad; ``time`` in s.
    """

    time: float
    kind: str
    message: str
    leg: Optional[int] = None
    coordinate: Optional[str] = None
    value: Optional[float] = None
    bound: Optional[str] = None
    limit: Optional[float] = None


class Trajectory:
    """A reference trajectory. Build one with :func:`trajectory` (the thesis's
    ten), :meth:`from_samples` or :meth:`from_waypoints`. Times outside
    ``[0, duration]`` are clamped."""

    __slots__ = ("_native",)

    def __init__(self, native: "_rps3.Trajectory") -> None:
        if not isinstance(native, _rps3.Trajectory):
            raise TypeError("use rps3.trajectory(name), Trajectory.from_samples or Trajectory.from_waypoints")
        self._native = native

    @property
    def name(self) -> str:
        """Name of the trajectory."""
        return self._native.name

    @property
    def duration(self) -> float:
        """Duration, s."""
        return self._native.duration

    def __repr__(self) -> str:
        return repr(self._native)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        a, b = self._native._state(), other._native._state()
        return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))

    def __hash__(self) -> int:
        return hash(self.name)

    def __reduce__(self) -> Any:
        # Picklable (a Scenario ships to Dask workers): rebuilt from its data.
        return (_from_state, (self._native._state(),))

    @classmethod
    def thesis(cls, name: str) -> "Trajectory":
        """One of the thesis's trajectories by name (see ``rps3.TRAJECTORIES``).
        Raises TypeError for a name that is not a str,
        :class:`rps3.ArgumentError` for an unknown one (listing the known)."""
        if not isinstance(name, str):
            raise TypeError(f"trajectory name must be a str, got {type(name).__name__}")
        return cls(_rps3.Trajectory._thesis(name))

    @classmethod
    def from_samples(
        cls,
        t: Any,
        q: Any,
        qd: Optional[Any] = None,
        qdd: Optional[Any] = None,
        name: str = "samples",
    ) -> "Trajectory":
        """Interpolate samples: times ``t`` (N,) strictly increasing (s), poses
        ``q`` (N, 3). ``qd``/``qdd`` (N, 3) default to numerical derivatives
        (``numpy.gradient``). Pose is cubic Hermite in (q, qd), acceleration
        linear. Raises :class:`rps3.Rps3Error` for fewer than two samples,
        non-finite values or non-monotonic times."""
        tt, _ = as_1d(t, "t")
        qq, _ = as_rows(q, "q")
        if qq.shape[0] != tt.shape[0]:
            raise ArgumentError(f"q must have {tt.shape[0]} rows (one per time), got {qq.shape[0]}")
        if (qd is None or qdd is None) and (tt.shape[0] < 2 or np.any(np.diff(tt) <= 0)):
            # Numerical derivatives need valid times; the core checks them
            # (and names the fault) — the one place samples are validated.
            z = np.zeros_like(qq)
            _rps3.Trajectory._from_samples(tt, qq, z, z, str(name))
        if qd is None:
            qd_arr = np.gradient(qq, tt, axis=0)
        else:
            qd_arr, _ = as_rows(qd, "qd")
        if qdd is None:
            qdd_arr = np.gradient(qd_arr, tt, axis=0)
        else:
            qdd_arr, _ = as_rows(qdd, "qdd")
        if not (qd_arr.shape == qdd_arr.shape == qq.shape):
            raise ArgumentError("q, qd and qdd must have the same shape")
        return cls(_rps3.Trajectory._from_samples(tt, qq, np.ascontiguousarray(qd_arr), np.ascontiguousarray(qdd_arr), str(name)))

    @classmethod
    def from_waypoints(cls, points: Any, feed: Any, name: str = "waypoints") -> "Trajectory":
        """Straight lines through ``points`` (N, 3) at a feed rate: ``feed`` is
        the largest speed per coordinate (m/s, rad/s, rad/s), a scalar or (3,);
        each segment takes the time its slowest coordinate needs and runs at
        constant velocity. A feed so small that the duration would exceed
        1e6 s raises :class:`rps3.ArgumentError`."""
        pts, _ = as_rows(points, "points")
        if isinstance(feed, (int, float, np.integer, np.floating)) and not isinstance(feed, bool):
            f = np.full(3, positive(feed, "feed"))
        else:
            f = as_vector(feed, "feed", 3)
        return cls(_rps3.Trajectory._from_waypoints(pts, f, str(name)))

    @classmethod
    def from_gcode(
        cls,
        text: str,
        machine: Optional[Machine] = None,
        start: Any = (0.270, 0.0, 0.0),
        tool_length: float = 0.1,
        sample_period: float = 1e-3,
        exact_stop: bool = False,
        name: str = "gcode",
        jerk_limit: bool = True,
    ) -> "Trajectory":
        """Plan a G-code program (text) into a trajectory for ``machine``.

        Words ``Z`` (length units), ``A``, ``B`` (degrees: alpha, beta), ``F``,
        ``P``, ``Q``, ``N``; codes G0 G1 G4 G20 G21 G61 G64 G90 G91 G93 G94 M2
        M30; comments and ``%``; LinuxCNC's meaning (see ``rps3_sim::gcode``:
        under G93 every G1 needs its own F, a P or Q no code of its line uses
        is refused, ``G64 Q`` merges collinear Z moves as LinuxCNC's naive CAM
        does). Moves run with look-ahead under the machine's motion limits in
        pose space and in leg space (exact Jacobian); ``G64 P`` blends corners
        within P at the tool point ``tool_length`` m below the platform
        centre. With ``jerk_limit`` (default) the plan is smoothed so that
        every pose coordinate's and every leg's jerk, too, stays within the
        machine's limits on every sample; ``jerk_limit=False`` plans
        trapezoids (unbounded jerk). ``start`` is the pose the program starts
        from (m, rad); ``exact_stop`` starts in G61 rather than LinuxCNC's
        default G64. Samples every ``sample_period`` s.

        Raises :class:`rps3.GcodeError` (``.line``, ``.column``) for a bad
        program, a move outside the stroke or TOW, or limits it cannot meet.
        """
        if not isinstance(text, str):
            raise TypeError(f"text must be a str (the program), got {type(text).__name__}")
        m = machine if machine is not None else Machine.thesis()
        q0 = as_vector(start, "start", 3)
        # The plan's size is known only once planned: the core refuses more
        # samples than rps3.limits.max_samples before storing any.
        return cls(_rps3.Trajectory._from_gcode(text, m, (float(q0[0]), float(q0[1]), float(q0[2])),
                                                number(tool_length, "tool_length"),
                                                positive(sample_period, "sample_period"), bool(exact_stop), str(name),
                                                limits.max_samples, bool(jerk_limit)))

    @classmethod
    def from_gcode_file(cls, path: Any, **kwargs: Any) -> "Trajectory":
        """:meth:`from_gcode` on the text of the file at ``path`` (UTF-8).
        Raises FileNotFoundError for a missing file, and what
        :meth:`from_gcode` raises (:class:`rps3.GcodeError` with ``.line`` and
        ``.column``)."""
        import os

        with open(os.fspath(path), encoding="utf-8") as f:
            text = f.read()
        kwargs.setdefault("name", os.path.basename(os.fspath(path)))
        return cls.from_gcode(text, **kwargs)

    def to_gcode(self, step: float = 0.05, machine: Optional[Machine] = None, tolerance: float = 0.01) -> str:
        """This trajectory as a G-code program of G93 inverse-time blocks, one
        per ``step`` s (Z in mm, A/B in degrees), with ``G64 P<tolerance>``
        (mm) — for a real CNC. Raises :class:`rps3.LimitError` if the
        trajectory leaves the stroke or TOW (e.g. trajectory 3)."""
        m = machine if machine is not None else Machine.thesis()
        return self._native._to_gcode(m, positive(step, "step"), float(tolerance))

    def sample(self, t: Any) -> TrajectorySample:
        """Pose, rate and acceleration at time(s) ``t`` (s): (3,) each for a
        scalar, (N, 3) for an array (m, rad; per s; per s²). Raises
        :class:`rps3.ArgumentError` for a non-finite time,
        :class:`rps3.ResourceLimitError` past ``rps3.limits.max_samples``."""
        tt, single = as_1d(t, "t")
        limits.check("max_samples", len(tt), 3 * 24, "trajectory samples")
        q, qd, qdd = self._native._sample(tt)
        if single:
            return TrajectorySample(q[0], qd[0], qdd[0])
        return TrajectorySample(q, qd, qdd)

    def times(self, dt: float = 0.01) -> np.ndarray:
        """Sample times 0, dt, … up to the duration, s (at most
        ``rps3.limits.max_samples`` of them), shape (N,). Raises
        :class:`rps3.ArgumentError` for a ``dt`` that is not positive and
        finite, :class:`rps3.ResourceLimitError` past the limit."""
        dt = positive(dt, "dt")
        n = limits.check("max_samples", np.floor(self.duration / dt + 1e-9) + 1, 8, "sample times")
        return np.arange(n) * dt

    def check(self, machine: Optional[Machine] = None, dt: float = 1e-3) -> Optional[Violation]:
        """The first stroke or TOW violation (sampled every ``dt`` s), or None.
        At most ``rps3.limits.max_samples`` samples; Ctrl-C stops a long check
        (KeyboardInterrupt). Raises :class:`rps3.ArgumentError` for a ``dt``
        that is not positive and finite, :class:`rps3.ResourceLimitError`
        past the limit."""
        m = machine if machine is not None else Machine.thesis()
        dt = positive(dt, "dt")
        limits.check("max_samples", np.ceil(self.duration / dt) + 1, 0, "check samples")
        d = self._native._check(m, dt)
        if d is None:
            return None
        return Violation(**d)


def _from_state(state: tuple) -> Trajectory:
    kind = state[0]
    if kind == "thesis":
        return Trajectory(_rps3.Trajectory._thesis(state[1]))
    if kind == "samples":
        _, t, q, qd, qdd, name = state
        return Trajectory(_rps3.Trajectory._from_samples(t, q, qd, qdd, name))
    _, points, feed, name = state
    return Trajectory(_rps3.Trajectory._from_waypoints(points, feed, name))


def trajectory(name: str) -> Trajectory:
    """The thesis trajectory ``name``: one of ``rps3.TRAJECTORIES``
    (workspace_sample, trajectory1 … trajectory4, fast_circle, line, spiral,
    corner, validation). Raises as :meth:`Trajectory.thesis` does."""
    return Trajectory.thesis(name)
