"""rps3 — motion-control core of a 3RPS parallel machine tool.

Kinematics (exact Jacobian, Newton-Raphson forward kinematics), Newton-Euler
and virtual-work dynamics, cross-coupled (CCS) and cross-coupled
precompensation (CCPM) contour control, force and hybrid position/force
control, and the thesis's simulation study — a Rust core with numpy in and out.

SI units everywhere: m, rad, s, kg, N. Poses are ``q = (z, alpha, beta)``.

Bad input never crashes, hangs or lies: every call returns finite values or
raises an :class:`Rps3Error` subclass naming the argument (:class:`ArgumentError`
for bad values, :class:`ResourceLimitError` past :data:`limits`); long calls
release the GIL and stop on Ctrl-C; output files are written atomically.

>>> import rps3
>>> m = rps3.Machine.thesis()
>>> m.inverse_kinematics([0.270, 0.1745, 0.1571]).round(5)
array([0.25628, 0.2686 , 0.29707])
"""

from ._rps3 import (
    ArgumentError,
    ConvergenceError,
    GcodeError,
    LimitError,
    ResourceLimitError,
    Rps3Error,
    SingularError,
    UnknownOptionError,
)
from ._limits import Limits, limits
from .machine import THESIS_MACHINE_FILE, ForwardSolution, Machine
from .simulation import CONTROLLERS, Run, Scenario, preset, simulate
from .sweep import SweepResult, sweep
from .trajectory import TRAJECTORIES, Trajectory, TrajectorySample, Violation, trajectory
from . import calibration
from .calibration import Calibration, calibrate

from ._rps3 import __version__

__all__ = [
    "ArgumentError",
    "Calibration",
    "CONTROLLERS",
    "ConvergenceError",
    "ForwardSolution",
    "GcodeError",
    "LimitError",
    "Limits",
    "ResourceLimitError",
    "Machine",
    "Rps3Error",
    "Run",
    "Scenario",
    "SweepResult",
    "SingularError",
    "THESIS_MACHINE_FILE",
    "TRAJECTORIES",
    "Trajectory",
    "TrajectorySample",
    "UnknownOptionError",
    "Violation",
    "preset",
    "calibrate",
    "calibration",
    "simulate",
    "sweep",
    "limits",
    "trajectory",
]
