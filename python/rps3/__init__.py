"""rps3 — motion-control core of a 3RPS parallel machine tool.

Kinematics (exact Jacobian, Newton-Raphson forward kinematics), Newton-Euler
and virtual-work dynamics, cross-coupled (CCS) and cross-coupled
precompensation (CCPM) contour control, force and hybrid position/force
control, and the thesis's simulation study — a Rust core with numpy in and out.

SI units everywhere: m, rad, s, kg, N. Poses are ``q = (z, alpha, beta)``.

>>> import rps3
>>> m = rps3.Machine.thesis()
>>> m.inverse_kinematics([0.270, 0.1745, 0.1571]).round(5)
array([0.25628, 0.2686 , 0.29707])
"""

from ._rps3 import ConvergenceError, GcodeError, LimitError, Rps3Error, SingularError
from .machine import THESIS_MACHINE_FILE, ForwardSolution, Machine
from .simulation import CONTROLLERS, Run, Scenario, preset, simulate
from .trajectory import TRAJECTORIES, Trajectory, TrajectorySample, Violation, trajectory

__version__ = "0.1.0"

__all__ = [
    "CONTROLLERS",
    "ConvergenceError",
    "ForwardSolution",
    "GcodeError",
    "LimitError",
    "Machine",
    "Rps3Error",
    "Run",
    "Scenario",
    "SingularError",
    "THESIS_MACHINE_FILE",
    "TRAJECTORIES",
    "Trajectory",
    "TrajectorySample",
    "Violation",
    "preset",
    "simulate",
    "trajectory",
]
