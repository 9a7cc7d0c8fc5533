"""rps3 inside LinuxCNC: the sim configuration and a headless run.

``make linuxcnc`` builds and installs three LinuxCNC modules linked with
rps3-core's C ABI (crates/rps3-ffi): ``rps3kins`` (kinematics, coordinates
Z A B), ``rps3ccpm`` (the contour controller in the servo thread) and
``rps3leg`` (the leg drives, simulated). Three wirings of the drive chain
(:data:`DRIVES`): the identified legs in control units; velocity-mode
drives; and position-mode drives fed steps by LinuxCNC's own ``stepgen``. This module writes the
configuration (:func:`write_config`, ``rps3 linuxcnc config``) and runs a
G-code program in it headless (:func:`run`, ``rps3 linuxcnc run``): LinuxCNC
is started as an ordinary user (created when run as root), its DISPLAY is
``examples/linuxcnc/driver.py`` under Debian's /usr/bin/python3, and the
servo thread's samples come back as one row per servo period.

Units at this edge are LinuxCNC's: mm and degrees. The machine's numbers
(geometry, stroke, workspace, speed limits) come from a machine description
file (:meth:`rps3.Machine.from_file`); nothing is duplicated by hand.
"""

from __future__ import annotations

import json
import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ._rps3 import ArgumentError
from .machine import THESIS_MACHINE_FILE, Machine

MODULES = ("rps3kins", "rps3ccpm", "rps3leg")
MODULE_DIR = Path("/usr/lib/linuxcnc/modules")
CONTROLLERS = ("pid", "ccs", "ccpm")
MODELS = ("thesis", "exact")
#: What rps3ccpm follows: the joint commands (after motion's interpolator) or the world command.
REFERENCES = ("joint", "world")
#: The simulated drives in the loop: the identified legs in control units
#: (rps3ccpm output=control, rps3leg drive=control); velocity-mode drives
#: (output=velocity, the machine file's [velocity_drive]); or position-mode
#: drives fed step/dir (output=position → LinuxCNC's stepgen in position
#: mode → rps3leg drive=position, the machine file's [rig] drives).
DRIVES = ("control", "velocity", "stepgen")
#: The stepgen wiring's base thread, ns: stepgen emits at most one step per
#: two base periods (steplen and stepspace of one period each).
BASE_PERIOD_NS = 10_000
#: stepgen's step-rate limit (its maxvel), steps/s: under the 50 000 steps/s
#: a 10 µs base thread can emit; trajectory 2 needs up to ~19 000 (1 µm steps).
STEP_RATE = 48_000.0
#: The share of STEP_RATE the planner's speed limits leave the legs (the
#: rest is the controller's correction).
STEP_RATE_MARGIN = 0.9
#: The gains of the stepgen wiring (rps3ccpm's HAL parameters: mm of
#: correction per mm of leg error, per mm·s; the same numbers as SI gains
#: in m per m), per law: the position-mode drives follow the planned leg
#: with a lag of their own, the integral removes it.
POSITION_GAINS = {
    "pid": {"kp": 1.0, "ki": 20.0, "kd": 0.0},
    "ccs": {"kp": 1.0, "ki": 20.0, "kd": 0.0, "contour_kp": 1.0, "contour_ki": 20.0},
    "ccpm": {"kp": 1.0, "ki": 20.0, "kd": 0.0, "contour_kp": 1.0, "contour_ki": 20.0,
             "precomp_kp": 10.0, "precomp_ki": 0.0},
}
#: The gains of the velocity wiring (rps3ccpm's HAL parameters, (mm/s) per
#: mm of leg error = 1/s, the same numbers as rps3.simulate's SI gains),
#: per law; the planned leg rate is fed forward (ff1 = 1).
VELOCITY_GAINS = {
    "pid": {"kp": 40.0, "ki": 0.0, "kd": 0.0},
    "ccs": {"kp": 40.0, "ki": 0.0, "kd": 0.0, "contour_kp": 20.0, "contour_ki": 0.0},
    "ccpm": {"kp": 40.0, "ki": 0.0, "kd": 0.0, "contour_kp": 20.0, "contour_ki": 0.0,
             "precomp_kp": 10.0, "precomp_ki": 0.0},
}
#: rps3ccpm's HAL parameter of each simulate gain.
_HAL_GAIN = {"kp": "kp", "ki": "ki", "kd": "kd", "contour_kp": "contour-kp", "contour_ki": "contour-ki",
             "precomp_kp": "precomp-kv", "precomp_ki": "precomp-ki"}
#: The user LinuxCNC runs as when rps3 is run as root (it refuses root).
USER = "rps3cnc"
#: LinuxCNC's servo period here, ns (1 ms, as in its sample configs).
SERVO_PERIOD_NS = 1_000_000
#: halsampler prints 6 decimals: the HAL file scales every sampled value by
#: this first, a power of two (an exact product) large enough that each
#: value's last bit lies above the printed decimals, so the text reads back
#: bit for bit (mm and degrees up to 10⁶).
SAMPLE_SCALE = 2.0**30
#: Following-error limit of each leg, mm: the simulated legs (3.26) lag a few mm at full speed.
FERROR_MM = 20.0
CSV_HEADER = "t,z,a,b,j0_cmd,j1_cmd,j2_cmd,j0_fb,j1_fb,j2_fb"

_HERE = Path(__file__).resolve().parent


class LinuxCNCError(RuntimeError):
    """LinuxCNC is missing, did not start, or a run did not finish."""


def config_source() -> Path:
    """The directory with the static parts of the configuration (HAL file,
    driver), shipped in the package; examples/linuxcnc links to them.
    Never raises.
    """
    return _HERE / "linuxcnc_config"


def unavailable() -> Optional[str]:
    """Why a LinuxCNC run cannot happen here, or None when it can.
    Never raises: it reports.
    """
    for tool in ("linuxcnc", "halcmd", "halsampler"):
        if shutil.which(tool) is None:
            return f"{tool} not found (apt-get install --no-install-recommends linuxcnc-uspace-dev)"
    if not Path("/usr/bin/python3").exists():
        return "/usr/bin/python3 (with LinuxCNC's python3-linuxcnc module) not found"
    missing = [m for m in MODULES if not (MODULE_DIR / f"{m}.so").exists()]
    if missing:
        return f"modules {', '.join(missing)} not installed in {MODULE_DIR} (run: make linuxcnc)"
    return None


def _limits(machine: Machine) -> Dict[str, Any]:
    """The machine's limits and motion limits, SI, as its description file holds them."""
    return {"stroke": machine.stroke, "z": machine.z_range, "alpha": machine.alpha_range,
            "beta": machine.beta_range, "motion": machine.motion}


def _numbers(values: Sequence[float]) -> str:
    # repr is the shortest text that reads back as the same double (strtod).
    return ",".join(repr(float(v)) for v in values)


def module_parameters(machine: Optional[Machine] = None) -> Dict[str, str]:
    """The machine as the modules' parameters (model, base, platform,
    stroke, workspace, axes, offsets), values as loadrt takes them.
    Never raises (a Machine is checked when it is built).
    """
    machine = machine or Machine.thesis()
    lim = _limits(machine)
    params = {
        "model": machine.model,
        "base": _numbers(np.ravel(machine.base_joints)),
        "platform": _numbers(np.ravel(machine.platform_joints)),
        "stroke": _numbers(lim["stroke"]),
        "workspace": _numbers([*lim["z"], *lim["alpha"], *lim["beta"]]),
    }
    # A calibrated machine's axes and leg offsets; the modules' defaults are
    # the design's (axes tangent to the base circle, no offsets), which is
    # when the description file has no [calibration] group.
    if "\n[calibration]\n" in machine._to_toml():
        params["axes"] = _numbers(np.ravel(machine.revolute_axes))
        params["offsets"] = _numbers(machine.leg_offsets)
    return params


_INI = """\
# rps3 on LinuxCNC, simulated (headless). Written by `rps3 linuxcnc config`
# from the machine description file; edit that file, not this one.
# Units: mm, degrees. Joints 0, 1, 2 are legs 1, 2, 3.

[EMC]
VERSION = 1.1
MACHINE = rps3-sim

[DISPLAY]
DISPLAY = ./driver.py
POSITION_OFFSET = RELATIVE
POSITION_FEEDBACK = ACTUAL

[RPS3]
# The job the driver runs (JSON: mode, program or poses, output paths).
JOB = job.json
LAW = {law}

[TASK]
TASK = milltask
CYCLE_TIME = 0.001

[RS274NGC]
PARAMETER_FILE = rps3.var

[EMCMOT]
EMCMOT = motmod
COMM_TIMEOUT = 1.0
# 0: no base thread (the stepgen wiring's step generator runs in one).
BASE_PERIOD = {base_period}
SERVO_PERIOD = {period}

[EMCIO]
EMCIO = io
CYCLE_TIME = 0.100
TOOL_TABLE = rps3.tbl

[HAL]
# machine.hal loads rps3's modules with the machine's numbers (written with
# this file); rps3.hal loads the motion controller and wires the loop;
# drives.hal (written with this file) wires the drive chain.
HALFILE = machine.hal
HALFILE = rps3.hal
HALFILE = drives.hal

[TRAJ]
COORDINATES = Z A B
LINEAR_UNITS = mm
ANGULAR_UNITS = degree
DEFAULT_LINEAR_VELOCITY = {z_speed}
MAX_LINEAR_VELOCITY = {z_speed}
DEFAULT_LINEAR_ACCELERATION = {z_accel}
MAX_LINEAR_ACCELERATION = {z_accel}
DEFAULT_ANGULAR_VELOCITY = {tilt_speed}
MAX_ANGULAR_VELOCITY = {tilt_speed}
POSITION_FILE = position.txt

[KINS]
JOINTS = 3
# machine.hal loads rps3kins with the machine's parameters.
KINEMATICS = rps3kins
{axes}{joints}"""

_AXIS = """
[AXIS_{name}]
MIN_LIMIT = {lo!r}
MAX_LIMIT = {hi!r}
MAX_VELOCITY = {speed!r}
MAX_ACCELERATION = {accel!r}
"""

_JOINT = """
[JOINT_{i}]
TYPE = LINEAR
MIN_LIMIT = {l_min}
MAX_LIMIT = {l_max}
MAX_VELOCITY = {leg_speed}
MAX_ACCELERATION = {leg_accel}
FERROR = {ferror}
MIN_FERROR = {ferror}
# Homed where it stands: the simulated leg starts at the home pose's length.
HOME = {home}
HOME_OFFSET = {home}
HOME_SEARCH_VEL = 0
HOME_LATCH_VEL = 0
HOME_SEQUENCE = 0
"""


def _machine_for(drive: str, machine: Optional[Machine]) -> Machine:
    """The machine a wiring runs: ``machine``, by default the thesis's (for
    the velocity and position drives the package's thesis.toml, which has
    them)."""
    if machine is None:
        machine = Machine.from_file(THESIS_MACHINE_FILE) if drive != "control" else Machine.thesis()
    if drive == "velocity" and machine.velocity_drive is None:
        raise ArgumentError("drive='velocity' needs a machine with a [velocity_drive] group in its description "
                         "file (the package's thesis.toml has one)")
    if drive == "stepgen" and machine.rig is None:
        raise ArgumentError("drive='stepgen' needs a machine with a [rig] group (its position-mode drives) in its "
                         "description file (the package's thesis.toml has one)")
    return machine


def stepgen_speed_factor(machine: Machine, grid: int = 17) -> float:
    """The factor on the machine's pose-speed limits (z, tilt) that keeps
    every leg within :data:`STEP_RATE_MARGIN` of the step generator's rate
    (:data:`STEP_RATE` steps of the [rig] ``pulse``): LinuxCNC's planner in
    world mode limits the axes only, so the axes' limits must keep the legs
    within it. The worst leg speed with every axis at its limit,
    ``max Σⱼ |∂lᵢ/∂qⱼ| vⱼ``, over a grid of the reachable workspace; at most 1.
    Raises :class:`rps3.ArgumentError` (a ValueError) for a machine without a
    [rig] group (no step size).
    """
    m = machine
    if m.rig is None:
        raise ArgumentError("stepgen_speed_factor needs a machine with a [rig] group (its step size, pulse)")
    z, a, b = (np.linspace(*r, grid) for r in (m.z_range, m.alpha_range, m.beta_range))
    poses = np.array(np.meshgrid(z, a, b)).reshape(3, -1).T
    # The poses whose legs are within the stroke (the grid is within the TOW).
    # The stroke bounds the readings: the lengths less the leg offsets.
    legs = np.asarray(m.inverse_kinematics(poses, check=False)) - np.array(m.leg_offsets)
    reach = poses[np.all((legs >= m.stroke[0]) & (legs <= m.stroke[1]), axis=1)]
    mot = m.motion
    speeds = np.array([mot["z_speed"], mot["tilt_speed"], mot["tilt_speed"]])
    worst = float((np.abs(np.asarray(m.jacobian(reach))) * speeds).sum(axis=2).max())
    cap = STEP_RATE_MARGIN * STEP_RATE * m.rig["pulse"]
    return min(1.0, cap / worst)


#: stepgen's step timing (steplen, stepspace, dirsetup, dirhold), ns: each
#: rounded up by stepgen to one base period.
_STEP_TIMING = ("steplen", "stepspace", "dirsetup", "dirhold")


def stepgen_timing() -> List[List[str]]:
    """halcmd commands that set stepgen's step timing again once the threads
    run. stepgen rounds its timing up to a whole number of base periods when
    ``update-freq`` runs, and until ``make-pulses`` has run once it takes
    the base period to be 50 µs: when the servo thread comes first (a
    machine without realtime scheduling, under load), one step becomes 50 µs
    long and stays so, and the step rate falls to 10 000 steps/s. Set again
    after the start, the timing is rounded to the real base period.
    Never raises.
    """
    return [["setp", f"stepgen.{i}.{name}", "1"] for i in range(3) for name in _STEP_TIMING]


def _drives_hal(drive: str, home_mm: np.ndarray, step_mm: float) -> str:
    """drives.hal: rps3ccpm's drive pins to the legs, and rps3leg in the thread."""
    head = ("# The drive chain, written by `rps3 linuxcnc config` with rps3.ini (drive="
            f"{drive}).\n")
    if drive != "stepgen":
        return head + "".join(f"net j{i}-drive rps3ccpm.0.joint.{i}.drive => rps3leg.{i}.drive\n"
                              for i in range(3)) + "addf rps3leg.update servo-thread\n"
    lines = [
        "# rps3ccpm's position output (mm) -> LinuxCNC's stepgen in position mode",
        "# (1 step per pulse of the [rig] drives) -> the position-mode drives",
        "# (rps3leg drive=position, fed the step counts) -> the legs' feedback.",
        "# stepgen counts from zero at power-up, where the legs stand at their",
        "# start: sum2 takes that length off its command (homing's offset).",
        "# The step generators run once motion enables the amplifiers (machine",
        "# on), before rps3ccpm acts (on and homed, reset at the homed position);",
        "# until then rps3ccpm holds their command at the legs' feedback.",
        "loadrt stepgen step_type=0,0,0",
        "loadrt sum2 count=3",
        "addf stepgen.make-pulses base-thread",
        "# The steps emitted over the last period, then the drives moved by them,",
        "# before motion and rps3ccpm read the feedback.",
        "addf stepgen.capture-position servo-thread 1",
        "addf rps3leg.update servo-thread 2",
    ]
    lines += [f"addf sum2.{i} servo-thread" for i in range(3)]
    lines += ["addf stepgen.update-freq servo-thread"]
    for i in range(3):
        lines += [
            f"net j{i}-drive rps3ccpm.0.joint.{i}.drive => sum2.{i}.in0",
            f"setp sum2.{i}.offset {-float(home_mm[i])!r}",
            f"net j{i}-steps sum2.{i}.out => stepgen.{i}.position-cmd",
            f"net j{i}-counts stepgen.{i}.counts => rps3leg.{i}.counts",
            f"net j{i}-enable joint.{i}.amp-enable-out => stepgen.{i}.enable",
            f"setp stepgen.{i}.position-scale {1.0 / step_mm!r}",
            f"setp stepgen.{i}.maxvel {STEP_RATE * step_mm!r}",
            f"setp stepgen.{i}.maxaccel 0",
        ]
        # ns, rounded up to whole base periods by stepgen: one each (set
        # again once the threads run: stepgen_timing).
        lines += [f"setp stepgen.{i}.{name} 1" for name in _STEP_TIMING]
    return head + "\n".join(lines) + "\n"


def _check(controller: str, reference: str) -> None:
    if controller not in CONTROLLERS:
        raise ArgumentError(f"controller must be one of {', '.join(CONTROLLERS)}, not {controller!r}")
    if reference not in REFERENCES:
        raise ArgumentError(f"reference must be one of {', '.join(REFERENCES)}, not {reference!r}")


def home_lengths_mm(machine: Machine) -> np.ndarray:
    """Joint positions (leg readings: the lengths less the machine's leg
    offsets) at the machine's home pose, mm (the simulated legs start there).
    Shape (3,). Never raises (the home pose is inside every checked machine's workspace).
    """
    lengths = np.asarray(machine.inverse_kinematics(machine.home_pose(), check=False))
    return (lengths - machine.leg_offsets) * 1000.0


def write_config(directory: "os.PathLike[str] | str", machine: Optional[Machine] = None,
                 controller: str = "ccpm", reference: str = "joint", ferror: float = FERROR_MM,
                 drive: str = "control") -> Path:
    """Write the sim configuration for ``machine`` and ``controller`` into
    ``directory``: ``rps3.ini`` and ``machine.hal`` (from the machine
    description), ``rps3.hal``, ``driver.py``, an empty tool table. Returns
    the INI's path. ``reference``: what rps3ccpm follows, ``"joint"`` (the
    joint commands after motion's interpolator) or ``"world"`` (the
    planner's ``axis.L.pos-cmd``, two periods earlier). ``ferror``: each
    joint's following-error limit, mm (``FERROR`` and ``MIN_FERROR``).
    ``drive``: :data:`DRIVES` — ``"velocity"`` needs a machine with a
    ``[velocity_drive]`` group (default: the package's thesis.toml) and
    runs :data:`VELOCITY_GAINS`; ``"stepgen"`` one with a ``[rig]`` group
    (the same default), a base thread of :data:`BASE_PERIOD_NS` and
    :data:`POSITION_GAINS`. Raises :class:`rps3.ArgumentError` (a ValueError)
    for an unknown controller, reference or drive, a drive the machine has no
    drives for, or an ``ferror`` that is not a positive number; OSError when
    ``directory`` cannot be written."""
    _check(controller, reference)
    if drive not in DRIVES:
        raise ArgumentError(f"drive must be one of {', '.join(DRIVES)}, not {drive!r}")
    machine = _machine_for(drive, machine)
    if not (np.isfinite(ferror) and ferror > 0):
        raise ArgumentError(f"ferror must be a positive number of mm, not {ferror!r}")
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    lim = _limits(machine)
    mot = dict(lim["motion"])
    if drive == "stepgen":
        # The planner's limits within what the step generator can emit.
        f = stepgen_speed_factor(machine)
        mot.update(z_speed=mot["z_speed"] * f, tilt_speed=mot["tilt_speed"] * f,
                   leg_speed=min(mot["leg_speed"], STEP_RATE_MARGIN * STEP_RATE * machine.rig["pulse"]))
    deg = np.degrees
    home = home_lengths_mm(machine)
    params = module_parameters(machine)
    joints = "".join(
        _JOINT.format(i=i, l_min=repr(lim["stroke"][0] * 1e3), l_max=repr(lim["stroke"][1] * 1e3),
                      leg_speed=repr(mot["leg_speed"] * 1e3), leg_accel=repr(mot["leg_acceleration"] * 1e3),
                      home=repr(float(home[i])), ferror=repr(float(ferror)))
        for i in range(3))
    # Z in mm, A and B in degrees, from the machine's TOW and pose-rate limits.
    tilt = (float(deg(mot["tilt_speed"])), float(deg(mot["tilt_acceleration"])))
    axes = "".join(_AXIS.format(name=name, lo=lo, hi=hi, speed=v, accel=a) for name, lo, hi, v, a in (
        ("Z", lim["z"][0] * 1e3, lim["z"][1] * 1e3, mot["z_speed"] * 1e3, mot["z_acceleration"] * 1e3),
        ("A", float(deg(lim["alpha"][0])), float(deg(lim["alpha"][1])), *tilt),
        ("B", float(deg(lim["beta"][0])), float(deg(lim["beta"][1])), *tilt)))
    ini = _INI.format(
        law=controller, period=SERVO_PERIOD_NS, base_period=BASE_PERIOD_NS if drive == "stepgen" else 0, axes=axes,
        z_speed=repr(mot["z_speed"] * 1e3), z_accel=repr(mot["z_acceleration"] * 1e3),
        tilt_speed=repr(tilt[0]), joints=joints)
    (out / "rps3.ini").write_text(ini)
    # Literal loadrt lines: halcmd cuts a line with long INI substitutions.
    machine_args = " ".join(f"{k}={v}" for k, v in params.items())
    legs = f"loadrt rps3leg start={_numbers(home / 1000.0)} period={SERVO_PERIOD_NS}"
    if drive == "velocity":
        v = machine.velocity_drive
        legs += f" drive=velocity time_constant={_numbers(v['time_constant'])} max_velocity={v['max_velocity']!r}"
    step_mm = 0.0
    if drive == "stepgen":
        rig = machine.rig
        step_mm = rig["pulse"] * 1e3
        legs += (f" drive=position delay={_numbers(rig['delay'])} frequency={_numbers(rig['frequency'])}"
                 f" damping={_numbers(rig['damping'])} step={rig['pulse']!r}")
    # The wiring's gains as HAL parameters (the identified legs' are rps3ccpm's defaults).
    table = {"velocity": VELOCITY_GAINS, "stepgen": POSITION_GAINS}.get(drive, {})
    gains = "".join(f"setp rps3ccpm.0.{_HAL_GAIN[k]} {x!r}\n" for k, x in table.get(controller, {}).items())
    output = "position" if drive == "stepgen" else drive
    (out / "machine.hal").write_text(
        "# rps3's modules with the machine's numbers (m, rad), written by `rps3 linuxcnc config`\n"
        "# from the machine description file; numbers are repr()s, read back exactly.\n"
        f"loadrt rps3kins {machine_args}\n"
        f"loadrt rps3ccpm law={controller} reference={reference} output={output} period={SERVO_PERIOD_NS} "
        f"{machine_args}\n"
        f"{legs}\n" + gains)
    (out / "drives.hal").write_text(_drives_hal(drive, home, step_mm))
    source = config_source()
    for name in ("rps3.hal", "driver.py"):
        if (out / name).resolve() != (source / name).resolve():
            shutil.copy(source / name, out / name)
    os.chmod(out / "driver.py", 0o755)
    (out / "rps3.tbl").write_text("")
    return out / "rps3.ini"


@dataclass
class LinuxCNCRun:
    """What a headless LinuxCNC run gave back."""

    #: One row per servo period: t (s), z (mm), a, b (deg), rps3kins' joint
    #: commands, joint feedback, joint commands after motion's interpolator
    #: (mm), rps3ccpm's run time that period (CPU clocks).
    samples: np.ndarray
    #: LinuxCNC's error messages, in order.
    errors: List[str]
    #: Whether the machine was still on at the end (False after a fault stopped it).
    machine_on: Optional[bool]
    #: Readings of the "poses" job: world_cmd, world_fb, joint_cmd, joint_fb per pose.
    poses: List[Dict[str, List[float]]] = field(default_factory=list)
    #: rps3ccpm's HAL function time (time, tmax) and the servo thread's tmax, CPU clocks.
    servo_time: Dict[str, int] = field(default_factory=dict)
    #: The driver's own failure (a timeout), if any.
    failure: Optional[str] = None
    #: What rps3ccpm followed: "joint" or "world" (:data:`REFERENCES`).
    reference: str = "joint"
    #: The drives in the loop (:data:`DRIVES`).
    drive: str = "control"

    @property
    def followed_legs(self) -> np.ndarray:
        """The leg lengths rps3ccpm's reference asked for each period, mm:
        motion's interpolated joint commands (joint-fed) or the inverse
        kinematics of the world command (world-fed)."""
        return self.samples[:, 10:13] if self.reference == "joint" else self.samples[:, 4:7]

    @property
    def t(self) -> np.ndarray:
        return self.samples[:, 0]

    @property
    def world(self) -> np.ndarray:
        """Commanded world pose per period: z (mm), a, b (deg)."""
        return self.samples[:, 1:4]

    @property
    def joint_cmd(self) -> np.ndarray:
        return self.samples[:, 4:7]

    @property
    def joint_fb(self) -> np.ndarray:
        return self.samples[:, 7:10]

    @property
    def drive_cmd(self) -> np.ndarray:
        """The joint commands rps3ccpm follows: rps3kins' output after
        motion's cubic interpolator (``motor-pos-cmd``, ~2 periods behind), mm."""
        return self.samples[:, 10:13]

    @property
    def controller_clocks(self) -> np.ndarray:
        """rps3ccpm's run time in each servo period (HAL's ``rps3ccpm.0.update.time``), CPU clocks."""
        return self.samples[:, 13]

    def write_csv(self, path: "os.PathLike[str] | str") -> None:
        """The samples as CSV with the header ``t,z,a,b,j0_cmd,…,j2_fb``,
        written atomically. Raises TypeError for a ``path`` that is not a path,
        :class:`rps3.ArgumentError` for a directory or a missing parent
        directory, OSError when the file cannot be written.
        """
        from ._io import output_path, write_text

        lines = [CSV_HEADER] + [",".join(repr(float(x)) for x in row) for row in self.samples[:, :10]]
        write_text(output_path(path, "--out"), "\n".join(lines) + "\n")


def _stage(prefix: str) -> Path:
    """A temporary folder LinuxCNC's user can read, after checking LinuxCNC is here."""
    reason = unavailable()
    if reason:
        raise LinuxCNCError(f"LinuxCNC is not available: {reason}")
    stage = Path(tempfile.mkdtemp(prefix=prefix))
    os.chmod(stage, 0o755)
    return stage


def _as_linuxcnc(cmd: List[str]) -> "tuple[List[str], Dict[str, str]]":
    """``cmd`` and its environment as LinuxCNC runs here: Debian's Python
    (its ``linuxcnc`` module), not ours, and as the ordinary user when rps3
    runs as root (LinuxCNC refuses root)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PATH"] = "/usr/bin:/bin:/usr/sbin:/sbin"
    user = _user()
    if user is not None:
        env.update(HOME=user.pw_dir, USER=USER, LOGNAME=USER)
        cmd = ["runuser", "-u", USER, "--"] + cmd
    return cmd, env


def halrun(script: str, timeout: float = 60.0) -> str:
    """Run a HAL script with ``halrun -f`` (no motion, no GUI; as the
    ordinary user LinuxCNC runs as when rps3 runs as root) and return what
    it printed: the way to exercise the HAL components alone (``loadrt
    threads``, ``setp``, ``start``, ``show pin``). Raises
    :class:`LinuxCNCError` if halrun fails or does not finish in ``timeout`` s."""
    stage = _stage("rps3-halrun-")
    try:
        path = stage / "script.hal"
        path.write_text(script)
        os.chmod(path, 0o644)
        cmd, env = _as_linuxcnc(["halrun", "-f", str(path)])
        try:
            proc = subprocess.run(cmd, cwd=stage, env=env, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            subprocess.run(cmd[:-2] + ["-U"], env=env, capture_output=True, check=False)
            raise LinuxCNCError(f"halrun did not finish within {timeout:.0f} s") from exc
        if proc.returncode != 0:
            tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-30:])
            raise LinuxCNCError(f"halrun exited ({proc.returncode}):\n{tail}")
        return proc.stdout
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _user() -> Optional[pwd.struct_passwd]:
    """The ordinary user LinuxCNC runs as (created if rps3 runs as root)."""
    if os.geteuid() != 0:
        return None
    try:
        return pwd.getpwnam(USER)
    except KeyError:
        # useradd lives in the administrator's /usr/sbin, which a user's (or
        # a virtual environment's) PATH need not hold.
        path = os.pathsep.join([os.environ.get("PATH", ""), "/usr/sbin", "/sbin"])
        subprocess.run(["useradd", "--create-home", "--shell", "/bin/sh", USER], check=True,
                       capture_output=True, env={**os.environ, "PATH": path})
        return pwd.getpwnam(USER)


def _read_samples(path: Path, period: float) -> np.ndarray:
    if not path.exists() or path.stat().st_size == 0:
        return np.zeros((0, 14))
    rows = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts or parts[0] == "overrun":
                raise LinuxCNCError("halsampler overran: samples were lost")
            rows.append([float(x) for x in parts])
    raw = np.asarray(rows, dtype=float)
    if raw.ndim != 2 or raw.shape[1] != 14:
        raise LinuxCNCError(f"unexpected halsampler output shape {raw.shape}")
    n = raw[:, 0]
    if np.any(np.diff(n) != 1):
        raise LinuxCNCError("halsampler sample numbers are not consecutive")
    # motion writes axis.L.pos-cmd once the planner runs: until the first
    # move the pins read 0 (z = 0 is no pose of the machine). Those leading
    # periods, at rest at the homed position, are left out.
    valid = np.flatnonzero(raw[:, 1] != 0.0)
    if len(valid) == 0:
        return np.zeros((0, 14))
    raw = raw[valid[0]:]
    n = n[valid[0]:]
    out = np.empty_like(raw)
    out[:, 0] = (n - n[0]) * period
    out[:, 1:13] = raw[:, 1:13] / SAMPLE_SCALE
    out[:, 13] = raw[:, 13]
    return out


def _linuxcnc(job: Dict[str, Any], machine: Optional[Machine], controller: str,
              program: Optional[Path], timeout: float, reference: str = "joint",
              ferror: float = FERROR_MM, drive: str = "control") -> LinuxCNCRun:
    stage = _stage("rps3-linuxcnc-")
    try:
        user = _user()
        write_config(stage, machine, controller, reference, ferror, drive)
        if drive == "stepgen":
            job["setup"] = stepgen_timing()
        if program is not None:
            shutil.copy(program, stage / "program.ngc")
            job["program"] = str(stage / "program.ngc")
        job.update(samples=str(stage / "samples.txt"), result=str(stage / "result.json"), timeout=timeout)
        (stage / "job.json").write_text(json.dumps(job))
        if user is not None:
            for p in [stage, *stage.iterdir()]:
                os.chown(p, user.pw_uid, user.pw_gid)
        cmd, env = _as_linuxcnc(["linuxcnc", str(stage / "rps3.ini")])
        try:
            proc = subprocess.run(cmd, cwd=stage, env=env, capture_output=True, text=True,
                                  timeout=timeout + 60)
        except subprocess.TimeoutExpired as exc:
            subprocess.run(["pkill", "-u", USER, "-f", "rtapi_app|milltask|driver.py"], check=False)
            raise LinuxCNCError(f"LinuxCNC did not finish within {timeout + 60:.0f} s") from exc
        result_path = stage / "result.json"
        if not result_path.exists():
            tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-30:])
            raise LinuxCNCError(f"LinuxCNC exited ({proc.returncode}) without a result:\n{tail}")
        result = json.loads(result_path.read_text())
        lost = result.get("sampler_overruns", 0)
        if lost:
            # The sampler drops what its FIFO has no room for without a gap
            # in its sample numbers: the record would splice the run.
            raise LinuxCNCError(f"the sampler's FIFO overran: {lost} servo periods were not recorded "
                                "(halsampler fell behind)")
        samples = _read_samples(stage / "samples.txt", SERVO_PERIOD_NS * 1e-9)
        return LinuxCNCRun(samples=samples, errors=result["errors"], machine_on=result["machine_on"],
                           poses=result["poses"], servo_time=result["servo_time"], failure=result["failure"],
                           reference=reference, drive=drive)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def run(program: "os.PathLike[str] | str", out: "os.PathLike[str] | str | None" = None,
        controller: str = "ccpm", machine: Optional[Machine] = None, timeout: float = 300.0,
        inject: Optional[Dict[str, Any]] = None, reference: str = "joint",
        ferror: float = FERROR_MM, drive: str = "control") -> LinuxCNCRun:
    """Run G-code ``program`` in the sim configuration headless; with ``out``
    write the servo-period samples there as CSV. Raises :class:`LinuxCNCError`
    when LinuxCNC is missing or the run does not finish; LinuxCNC's own
    errors (a fault, a limit) are in the result's ``errors``. ``inject``
    (tests): ``{"after": s, "halcmd": [[arg, ...], ...]}``, HAL commands run
    that long into the program. ``reference``, ``ferror``, ``drive``: as :func:`write_config`."""
    _check(controller, reference)
    path = Path(program)
    if not path.is_file():
        raise FileNotFoundError(f"no such program: {path}")
    job: Dict[str, Any] = {"mode": "program"}
    if inject is not None:
        job["inject"] = {"after": float(inject["after"]), "halcmd": [[str(a) for a in c] for c in inject["halcmd"]]}
    result = _linuxcnc(job, machine, controller, path, timeout, reference, ferror, drive)
    if out is not None:
        result.write_csv(out)
    return result


def visit_poses(poses: Any, machine: Optional[Machine] = None, controller: str = "ccpm",
                timeout: float = 300.0) -> LinuxCNCRun:
    """Move LinuxCNC through ``poses`` (N×3: z mm, a, b deg) by MDI and read
    back, at each, the world command, the joint commands (rps3kins' inverse),
    the joint feedback and LinuxCNC's world position of it (rps3kins' forward).
    Raises :class:`rps3.ArgumentError` for an unknown controller,
    :class:`rps3.linuxcnc.LinuxCNCError` when LinuxCNC is missing (:func:`unavailable` says why),
    does not start or does not finish.
    """
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    return _linuxcnc({"mode": "poses", "poses": p.tolist()}, machine, controller, None, timeout)


def reference(samples: np.ndarray, machine: Optional[Machine] = None, interpolated: bool = True) -> "Any":
    """The reference LinuxCNC's planner produced, as an rps3 trajectory (m,
    rad), rates and accelerations by backward differences over the servo
    period. ``interpolated=True``: the pose of the joint commands after
    motion's cubic interpolator (forward kinematics of ``drive_cmd``) — what
    rps3ccpm follows, sample for sample; ``False``: the world commands
    (``axis.L.pos-cmd``) themselves, ~2 periods earlier.
    ``samples``: the (N, 14) rows a run records. Raises :class:`rps3.ArgumentError` for fewer than
    two samples, :class:`rps3.ConvergenceError` where the joint commands' forward kinematics fails.
    """
    from .trajectory import Trajectory

    t = samples[:, 0]
    if interpolated:
        machine = machine or Machine.thesis()
        guess = np.array([samples[0, 1] * 1e-3, np.radians(samples[0, 2]), np.radians(samples[0, 3])])
        q = machine.forward_kinematics(samples[:, 10:13] * 1e-3, guess=guess, check_stroke=False).pose
    else:
        q = np.column_stack([samples[:, 1] * 1e-3, np.radians(samples[:, 2]), np.radians(samples[:, 3])])
    dt = SERVO_PERIOD_NS * 1e-9
    qd = np.vstack([np.zeros((1, 3)), np.diff(q, axis=0) / dt])
    qdd = np.vstack([np.zeros((1, 3)), np.diff(qd, axis=0) / dt])
    return Trajectory.from_samples(t, q, qd, qdd, name="linuxcnc")


def contour_metrics(t: np.ndarray, reference_q: np.ndarray, actual_q: np.ndarray, legs_cmd: np.ndarray,
                    legs: np.ndarray, tool_length: float = 0.1) -> Dict[str, Any]:
    """The same measures for any run, from its reference poses, true poses
    and leg lengths (SI): leg IAE per leg (mean |IK(q_d) − L|, mm), the true
    contour error in pose space (distance of z and of (α, β) to the
    reference's polylines, matched within ±1 s: mm and rad) and at the tool
    tip ``tool_length`` below the platform (mm).
    All arrays have the run's N rows. Raises :class:`rps3.ArgumentError` for pose arrays
    that are not (N, 3).
    """
    from .simulation import _distance_to_polyline

    dt = float(t[1] - t[0])
    window = max(1, int(np.ceil(1.0 / dt)))
    offset = np.array([0.0, 0.0, -tool_length])
    full = lambda q: np.column_stack([np.zeros(len(q)), np.zeros(len(q)), q, np.zeros(len(q))])  # noqa: E731
    tool = _distance_to_polyline(Machine.platform_points(full(actual_q), offset),
                                 Machine.platform_points(full(reference_q), offset), window)
    lift = lambda x: np.column_stack([x, np.zeros((len(x), 2))])  # noqa: E731
    dz = _distance_to_polyline(lift(actual_q[:, 0]), lift(reference_q[:, 0]), window)
    ab = lambda q: np.column_stack([q[:, 1], q[:, 2], np.zeros(len(q))])  # noqa: E731
    dab = _distance_to_polyline(ab(actual_q), ab(reference_q), window)
    return {
        "leg_iae_mm": (np.mean(np.abs(legs_cmd - legs), axis=0) * 1e3).tolist(),
        "contour_z_mm": float(np.mean(dz) * 1e3),
        "contour_ab_rad": float(np.mean(dab)),
        "tool_contour_mm": float(np.mean(tool) * 1e3),
    }


#: The gains that act on the law's output (scaled by the drive's unit); the
#: precompensation's act on the reference.
_OUTPUT_SIDE = ("kp", "ki", "kd", "contour_kp", "contour_ki")


def simulated_loop(drive: str, machine: Optional[Machine] = None) -> "tuple[Machine, Dict[str, Any]]":
    """The machine and :func:`rps3.simulate` options of the loop a wiring
    runs: the identified legs; the velocity drives (``plant='velocity'``);
    or, for the stepgen wiring, the [rig] drives behind a step train at the
    servo period (``plant='rig'`` with the card taking a target every
    period, in 1 pulse = 1 step, at most :data:`STEP_RATE` steps/s: the step
    generator as the card models it, the steps of a period spread evenly
    over it; LinuxCNC's stepgen aims one and a half periods behind its
    command instead, matching the command's rate).
    Raises :class:`rps3.ArgumentError` (a ValueError) for a ``drive`` the machine has no drives for
    (velocity without [velocity_drive], stepgen without [rig]).
    """
    m = _machine_for(drive, machine)
    if drive == "velocity":
        return m, {"plant": "velocity"}
    if drive == "stepgen":
        dt = SERVO_PERIOD_NS * 1e-9
        m = m.with_rig({"command_period": dt, "point_period": 0.0, "max_pulse_rate": STEP_RATE,
                        "substep": dt / 10})
        return m, {"plant": "rig"}
    return m, {}


def gains(controller: str, drive: str = "control", machine: Optional[Machine] = None) -> Dict[str, Any]:
    """The gains rps3ccpm runs: with the identified legs its defaults
    (``rps3_thesis_gains`` of the C ABI), Table 3.1 (trajectory 2) — for
    ``pid`` its leg PID alone, so that the three laws differ only in their
    coupling; with velocity drives :data:`VELOCITY_GAINS`; with the stepgen
    wiring :data:`POSITION_GAINS` in ``plant='rig'``'s unit (the output-side
    gains per step, not per m: ``machine``'s [rig] ``pulse``).
    Raises :class:`rps3.ArgumentError` (a ValueError) for a ``drive`` the machine has no drives for
    (velocity without [velocity_drive], stepgen without [rig]). :class:`rps3.ArgumentError` for an
    unknown controller.
    """
    from .simulation import preset

    if drive == "velocity":
        return dict(VELOCITY_GAINS[controller])
    if drive == "stepgen":
        pulse = _machine_for(drive, machine).rig["pulse"]
        return {k: (x / pulse if k in _OUTPUT_SIDE else x) for k, x in POSITION_GAINS[controller].items()}

    g = preset("trajectory2", "ccs" if controller == "pid" else controller)
    if controller == "pid":
        g.update(contour_kp=0.0, contour_ki=0.0)
    return g


def compare_with_simulate(result: LinuxCNCRun, controller: str, machine: Optional[Machine] = None,
                          interpolated: bool = True) -> Dict[str, Dict[str, Any]]:
    """The closed loop in LinuxCNC beside :func:`rps3.simulate` of the same
    controller on the same leg model, fed the reference LinuxCNC's planner
    produced (blending included) at the same servo period, with the gains
    rps3ccpm runs (:func:`gains`). Both runs are measured by
    :func:`contour_metrics`: LinuxCNC's true pose is rps3's forward
    kinematics of the legs' feedback; ``leg_error_mm`` holds each period's
    leg errors (N×3, command − feedback, mm).
    Raises as :func:`simulated_loop` and :func:`rps3.simulate` do.
    """
    from .simulation import simulate

    machine = _machine_for(result.drive, machine)
    sim_machine, plant = simulated_loop(result.drive, machine)
    s = result.samples
    traj = reference(s, machine, interpolated)
    run = simulate(traj, controller, gains=gains(controller, result.drive, machine), dt=SERVO_PERIOD_NS * 1e-9,
                   machine=sim_machine, **plant)
    q_ref = traj.sample(s[:, 0]).q
    legs_lc = s[:, 7:10] * 1e-3
    q_lc = machine.forward_kinematics(legs_lc, check_stroke=False).pose
    n = min(len(run), len(s))
    # pose_true is the full pose (x, y, z, α, β, γ).
    ours = contour_metrics(s[:n, 0], q_ref[:n], run.pose_true[:n, 2:5], run.lengths_reference[:n],
                           run.lengths_true[:n])
    theirs = contour_metrics(s[:n, 0], q_ref[:n], q_lc[:n], result.followed_legs[:n] * 1e-3, legs_lc[:n])
    # Each period's leg errors (command − feedback, mm) of both loops.
    ours["leg_error_mm"] = (run.lengths_reference[:n] - run.lengths_true[:n]) * 1e3
    theirs["leg_error_mm"] = result.followed_legs[:n] - s[:n, 7:10]
    return {"linuxcnc": theirs, "rps3": ours}


def add_arguments(parser: Any) -> None:
    """The ``rps3 linuxcnc {config,run}`` arguments, on an argparse parser.
    Never raises.
    """
    sub = parser.add_subparsers(dest="linuxcnc_command", required=True)
    c = sub.add_parser("config", help="write the sim configuration into a folder")
    r = sub.add_parser("run", help="run a G-code program headless, one CSV row per servo period")
    r.add_argument("program", help="G-code file (Z A B, mm and degrees)")
    for p in (c, r):
        p.add_argument("--out", required=True, help="folder (config) or CSV file (run)")
        p.add_argument("--controller", choices=CONTROLLERS, default="ccpm")
        p.add_argument("--machine", help="machine description file (default: the thesis machine)")
        p.add_argument("--model", choices=MODELS, default="thesis", help="kinematic model of rps3kins")
        p.add_argument("--drive", choices=DRIVES, default="control",
                       help="the simulated drives: control (the identified legs, control units), velocity "
                            "(velocity-mode drives of the machine file's [velocity_drive], mm/s) or stepgen "
                            "(position output, mm, through LinuxCNC's stepgen to the position-mode drives of "
                            "the machine file's [rig])")
        p.add_argument("--reference", choices=REFERENCES, default="joint",
                       help="what rps3ccpm follows: joint (motion's interpolated joint commands) or world "
                            "(the planner's axis.L.pos-cmd, two periods earlier)")
    r.add_argument("--timeout", type=float, default=300.0, help="seconds the program may take")


def command(args: Any) -> int:
    """Run ``rps3 linuxcnc config`` or ``rps3 linuxcnc run`` from parsed arguments.
    Raises what the subcommand raises (:class:`rps3.linuxcnc.LinuxCNCError` when LinuxCNC is missing
    (:func:`unavailable` says why), does not start or does not finish); returns the exit status.
    """
    # The velocity and position drives' parameters are in the package's thesis.toml.
    default = THESIS_MACHINE_FILE if args.drive != "control" else None
    path = args.machine or default
    machine = Machine.from_file(path, model=args.model) if path else Machine.thesis(model=args.model)
    if args.linuxcnc_command == "config":
        print(write_config(args.out, machine, args.controller, args.reference, drive=args.drive))
        return 0
    result = run(args.program, args.out, args.controller, machine, args.timeout, reference=args.reference,
                 drive=args.drive)
    for e in result.errors:
        print(f"LinuxCNC: {e}", file=sys.stderr)
    if result.failure:
        print(f"rps3 linuxcnc: {result.failure}", file=sys.stderr)
    print(f"wrote {args.out}: {len(result.samples)} servo periods")
    return 0 if not result.errors and not result.failure and result.machine_on else 1
