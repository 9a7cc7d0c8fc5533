"""rps3 inside LinuxCNC (headless): rps3kins against rps3's kinematics, a
G-code program through the kinematics, the closed loop rps3ccpm + rps3leg
against rps3.simulate fed the reference LinuxCNC's planner produced, and
faults stopping the machine with LinuxCNC's own errors.

Needs LinuxCNC (Debian's linuxcnc-uspace-dev) and the modules (make
linuxcnc). Without them these tests skip with the reason; with
RPS3_REQUIRE_LINUXCNC=1 (set by .ci/run once the packages installed) a
missing piece fails instead."""

import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest

import rps3
from rps3 import linuxcnc

REASON = linuxcnc.unavailable()
if REASON and os.environ.get("RPS3_REQUIRE_LINUXCNC") == "1":
    raise RuntimeError(f"RPS3_REQUIRE_LINUXCNC=1 but LinuxCNC cannot run: {REASON}")
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"LINUXCNC TESTS SKIPPED: {REASON}")

NM = 1e-9  # mm: the agreement the kinematics module must reach (absolute)


def grid(machine):
    """Poses (z mm, a, b deg) over the workspace whose legs are inside the stroke."""
    out = []
    for z in np.linspace(256.0, 300.0, 4):
        for a in (-8.0, 0.0, 8.0):
            for b in (-8.0, 0.0, 8.0):
                q = np.array([z * 1e-3, np.radians(a), np.radians(b)])
                try:
                    machine.inverse_kinematics(q)
                except rps3.Rps3Error:
                    continue
                out.append((float(z), a, b))
    return out


@pytest.mark.parametrize("model", ["thesis", "exact"])
def test_rps3kins_matches_rps3_over_a_grid(model):
    m = rps3.Machine.thesis(model=model)
    poses = grid(m)
    assert len(poses) >= 20
    r = linuxcnc.visit_poses(poses, machine=m)
    assert r.failure is None and r.errors == [] and r.machine_on, (r.failure, r.errors)
    world = np.array([p["world_cmd"] for p in r.poses])
    joints = np.array([p["joint_cmd"] for p in r.poses])
    fb = np.array([p["joint_fb"] for p in r.poses])
    world_fb = np.array([p["world_fb"] for p in r.poses])
    assert np.max(np.abs(world - np.array(poses))) < 1e-9
    # Inverse: rps3kins' joint commands are rps3's IK of LinuxCNC's world command.
    q = np.column_stack([world[:, 0] * 1e-3, np.radians(world[:, 1]), np.radians(world[:, 2])])
    assert np.max(np.abs(m.inverse_kinematics(q, check=False) * 1e3 - joints)) < NM
    # Forward: LinuxCNC's world position of the joint feedback is rps3's FK of it.
    fk = np.array([m.forward_kinematics(f * 1e-3, check_stroke=False).pose for f in fb])
    assert np.max(np.abs(fk[:, 0] * 1e3 - world_fb[:, 0])) < NM
    assert np.max(np.abs(np.degrees(fk[:, 1:]) - world_fb[:, 1:])) < 1e-9


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    path = tmp_path_factory.mktemp("gcode") / "trajectory2.ngc"
    out = subprocess.run([sys.executable, "-m", "rps3", "gcode", "trajectory2"], check=True,
                         capture_output=True, text=True).stdout
    path.write_text(out)
    return path


@pytest.fixture(scope="module")
def ccpm_run(program, tmp_path_factory):
    csv_path = tmp_path_factory.mktemp("run") / "run.csv"
    proc = subprocess.run([sys.executable, "-m", "rps3", "linuxcnc", "run", str(program), "--out", str(csv_path),
                           "--controller", "ccpm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return csv_path, linuxcnc.run(program, controller="ccpm")


def test_program_joints_are_rps3_ik_of_linuxcnc_world(ccpm_run):
    csv_path, _ = ccpm_run
    with open(csv_path) as f:
        rows = list(csv.reader(f))
    assert ",".join(rows[0]) == linuxcnc.CSV_HEADER
    data = np.array(rows[1:], dtype=float)
    assert len(data) > 7000  # trajectory 2 takes 7 s at 1 ms
    assert np.allclose(np.diff(data[:, 0]), 1e-3)
    q = np.column_stack([data[:, 1] * 1e-3, np.radians(data[:, 2]), np.radians(data[:, 3])])
    ik = rps3.Machine.thesis().inverse_kinematics(q, check=False) * 1e3
    assert np.max(np.abs(ik - data[:, 4:7])) < NM
    # The platform really followed the circle of trajectory 2 (alpha to 11.5 deg).
    assert np.ptp(data[:, 2]) > 20.0 and np.ptp(data[:, 7:10]) > 5.0


def test_closed_loop_in_linuxcnc_matches_rps3_simulate(ccpm_run):
    _, r = ccpm_run
    assert r.errors == [] and r.machine_on
    # Fed the pose rps3ccpm follows (after motion's interpolator): the same computation.
    same = linuxcnc.compare_with_simulate(r, "ccpm")
    # Fed LinuxCNC's world commands themselves (2 servo periods earlier).
    world = linuxcnc.compare_with_simulate(r, "ccpm", interpolated=False)
    for cmp, tol in ((same, 1e-6), (world, 0.05)):
        lc, ours = cmp["linuxcnc"], cmp["rps3"]
        np.testing.assert_allclose(lc["leg_iae_mm"], ours["leg_iae_mm"], rtol=tol)
        for key in ("contour_z_mm", "contour_ab_rad", "tool_contour_mm"):
            assert lc[key] == pytest.approx(ours[key], rel=tol), key
    # The loop did work: legs lag by a fraction of a mm, the contour far less.
    assert 0.05 < min(same["linuxcnc"]["leg_iae_mm"]) < 2.0
    assert same["linuxcnc"]["tool_contour_mm"] < 0.5 * min(same["linuxcnc"]["leg_iae_mm"])
    # rps3ccpm ran every period, timed by HAL.
    assert np.all(r.controller_clocks[1:] > 0)


def test_fed_the_world_command_the_loop_is_rps3_simulate_fed_it_and_lags_the_planner_less(program, ccpm_run):
    _, joint = ccpm_run
    world = linuxcnc.run(program, controller="ccpm", reference="world")
    assert world.errors == [] and world.machine_on
    # The same computation as rps3.simulate fed LinuxCNC's world commands.
    cmp = linuxcnc.compare_with_simulate(world, "ccpm", interpolated=False)
    lc, ours = cmp["linuxcnc"], cmp["rps3"]
    np.testing.assert_allclose(lc["leg_iae_mm"], ours["leg_iae_mm"], rtol=1e-6)
    for key in ("contour_z_mm", "contour_ab_rad", "tool_contour_mm"):
        assert lc[key] == pytest.approx(ours[key], rel=1e-6), key
    # Against the planner's own reference at the same instant, the world-fed
    # legs are the closer ones: the joint-fed loop follows a pose two periods
    # behind it. Off the path (the contour error) they are alike: a lag
    # along a smooth path is not a distance from it.
    m = rps3.Machine.thesis()

    def following_mm(r):
        return float(np.mean(np.abs(r.samples[:, 4:7] - r.samples[:, 7:10])))

    def to_world_path(r):
        s = r.samples
        q = np.column_stack([s[:, 1] * 1e-3, np.radians(s[:, 2]), np.radians(s[:, 3])])
        true = m.forward_kinematics(s[:, 7:10] * 1e-3, check_stroke=False).pose
        return linuxcnc.contour_metrics(s[:, 0], q, true, s[:, 7:10] * 1e-3, s[:, 7:10] * 1e-3)["tool_contour_mm"]

    assert following_mm(world) < following_mm(joint)
    assert to_world_path(world) == pytest.approx(to_world_path(joint), rel=0.05)


def test_pid_in_linuxcnc_matches_and_contours_worse_than_ccpm(program, ccpm_run):
    _, ccpm = ccpm_run
    pid = linuxcnc.run(program, controller="pid")
    assert pid.errors == [] and pid.machine_on
    cmp = linuxcnc.compare_with_simulate(pid, "pid")
    np.testing.assert_allclose(cmp["linuxcnc"]["leg_iae_mm"], cmp["rps3"]["leg_iae_mm"], rtol=1e-6)
    ccpm_cmp = linuxcnc.compare_with_simulate(ccpm, "ccpm")
    assert ccpm_cmp["linuxcnc"]["tool_contour_mm"] < cmp["linuxcnc"]["tool_contour_mm"]


def _program(tmp_path, body):
    p = tmp_path / "fault.ngc"
    p.write_text("%\nG21 G90 G94 G64\n" + body + "\nM2\n%\n")
    return p


def test_unreachable_move_is_refused_with_linuxcncs_error(tmp_path):
    r = linuxcnc.run(_program(tmp_path, "G1 F600 Z278\nG1 F600 Z330"))
    assert r.failure is None and r.machine_on  # refused, LinuxCNC still running
    assert any("Z" in e and "limit" in e for e in r.errors), r.errors


def test_a_following_error_past_ferror_stops_the_machine_with_linuxcncs_error(tmp_path):
    # The closed loop lags its joint commands by tenths of a mm at 10 mm/s
    # (the legs' IAE above); with FERROR = MIN_FERROR = 0.05 mm LinuxCNC's
    # own following-error check trips, names the joint and stops the machine.
    r = linuxcnc.run(_program(tmp_path, "G1 F600 Z290"), ferror=0.05)
    assert r.failure is None
    assert any("following error" in e.lower() for e in r.errors), r.errors
    assert r.machine_on is False
    with pytest.raises(rps3.ArgumentError, match="ferror must be a positive"):
        linuxcnc.write_config(tmp_path / "cfg", ferror=0.0)


def test_leg_past_its_stroke_is_refused_with_linuxcncs_error(tmp_path):
    # Inside every axis range, but leg 1 would need more than 315 mm.
    m = rps3.Machine.thesis()
    q = np.array([0.305, np.radians(-20.0), 0.0])
    assert m.inverse_kinematics(q, check=False)[0] > m.stroke[1]
    r = linuxcnc.run(_program(tmp_path, "G1 F600 Z305 A-20 B0"))
    assert r.failure is None and r.machine_on
    assert any("joint 0" in e and "limit" in e for e in r.errors), r.errors


@pytest.mark.parametrize("drive", linuxcnc.DRIVES)
def test_controller_fault_stops_the_machine(program, drive):
    # The feedback wire of leg 1 breaks 1 s into the program, in each
    # wiring: the measured length (0) is outside the stroke, rps3ccpm
    # latches a measurement fault, its fault pin is the joints' amplifier
    # fault, and motion stops.
    r = linuxcnc.run(program, drive=drive,
                     inject={"after": 1.0, "halcmd": [["unlinkp", "rps3ccpm.0.joint.0.pos-fb"],
                                                      ["setp", "rps3ccpm.0.joint.0.pos-fb", "0"]]})
    assert r.failure is None
    assert r.machine_on is False
    assert any("amplifier fault" in e.lower() for e in r.errors), r.errors


def _pins(text, prefix):
    """`show pin` rows of instance `prefix` as {pin: value text}."""
    head = prefix + "."
    return {name[len(head):]: value for name, value in _show(text).items() if name.startswith(head)}


def _hold_script(period_ns, instances, thread_ns=None):
    """A HAL script: rps3ccpm with `instances` [(name, law, {param: value},
    cmd mm, fb mm)] in one thread, enabled on fixed inputs for 0.3 s."""
    names = ",".join(name for name, *_ in instances)
    laws = ",".join(law for _, law, *_ in instances)
    lines = [f"loadrt threads name1=servo period1={thread_ns or period_ns}",
             f"loadrt rps3ccpm names={names} law={laws} period={period_ns}"]
    for name, _, params, cmd, fb in instances:
        lines.append(f"addf {name}.update servo")
        lines += [f"setp {name}.{k} {v!r}" for k, v in params.items()]
        for i in range(3):
            lines += [f"setp {name}.joint.{i}.pos-cmd {cmd[i]!r}", f"setp {name}.joint.{i}.pos-fb {fb[i]!r}"]
        lines.append(f"setp {name}.enable 1")
    lines += ["start", "loadusr -w sleep 0.3", "stop"] + [f"show pin {name}" for name, *_ in instances]
    return "\n".join(lines) + "\n"


NO_INTEGRAL = {"ki": 0.0, "kd": 0.0, "contour-ki": 0.0, "precomp-ki": 0.0}


def test_two_instances_each_compute_their_own_law_and_gains(c_host):
    # Two instances, different laws and gains, the same inputs: with no
    # integral, derivative or precompensation action (which would grow with
    # the periods run) the commands settle in a few periods to what the
    # library's own cycle gives for that law and those gains.
    cmd, fb = (270.1, 270.0, 269.95), (270.0, 270.0, 270.0)
    left = {"kp": 50.0, "contour-kp": 30.0, "precomp-kv": 0.0, **NO_INTEGRAL}
    right = {"kp": 60.0, "contour-kp": 0.0, "precomp-kv": 0.0, **NO_INTEGRAL}
    out = linuxcnc.halrun(_hold_script(1_000_000, [("left", "ccs", left, cmd, fb),
                                                   ("right", "pid", right, cmd, fb)]))
    codes = {"pid": 0, "ccs": 1, "ccpm": 2}
    drives = {}
    for name, law, params in (("left", "ccs", left), ("right", "pid", right)):
        pins = _pins(out, name)
        assert pins["fault"] == "FALSE" and pins["fault-cause"] == "0", pins
        drives[name] = np.array([float(pins[f"joint.{i}.drive"]) for i in range(3)])
        # The core's SI gains are the HAL's per-mm gains × 1000; lengths in m.
        si = [params["kp"] * 1e3, 0.0, 0.0, params["contour-kp"] * 1e3, 0.0, params["precomp-kv"], 0.0]
        line = " ".join(repr(float(x)) for x in [*si, *(c * 1e-3 for c in cmd), *(f * 1e-3 for f in fb)])
        row = c_host([f"hold {codes[law]} {line} 300"])[0].split()
        assert row[:2] == ["0", "0"], row
        want = np.array([float(x) for x in row[2:]])
        # `show pin` prints 7 significant digits.
        assert np.allclose(drives[name], want, rtol=2e-6, atol=1e-9), (name, drives[name], want)
    assert np.max(np.abs(drives["left"] - drives["right"])) > 1.0


def test_an_instance_in_a_thread_of_another_period_faults_and_holds(c_host):
    legs = (270.0, 270.0, 270.0)
    out = linuxcnc.halrun(_hold_script(1_000_000, [("a", "ccpm", {}, legs, legs)], thread_ns=2_000_000))
    pins = _pins(out, "a")
    assert pins["fault"] == "TRUE" and pins["fault-cause"] == "6", pins
    assert all(float(pins[f"joint.{i}.drive"]) == 0.0 for i in range(3))


@pytest.mark.parametrize("args, message", [
    ("names=a,b law=ccpm,pid,ccs", "law= gives 3 laws, reference= 0 references, output= 0 outputs for 2"),
    ("count=3 reference=world,joint", "law= gives 0 laws, reference= 2 references, output= 0 outputs for 3"),
    ("output=torque", "output must be control, position or velocity, not 'torque'"),
    ("reference=planner", "reference must be joint or world, not 'planner'"),
    ("names=a,b count=2", "count= or names=, not both"),
    ("count=9", "count must be 1..8"),
    ("law=lqr", "law must be pid, ccs or ccpm, not 'lqr'"),
    ("period=0", "period must be"),
])
def test_instance_settings_are_refused_at_load_with_the_reason(args, message):
    with pytest.raises(linuxcnc.LinuxCNCError, match=message):
        linuxcnc.halrun(f"loadrt rps3ccpm {args}\n")


def test_simulated_legs_open_at_load_and_hold_in_a_thread_of_another_period():
    # rps3leg opens its models at load for period= (never in the realtime
    # function): in a 2 ms thread the 1 ms legs hold at their start and fault.
    out = linuxcnc.halrun("loadrt threads name1=servo period1=2000000\n"
                          "loadrt rps3leg start=0.27,0.28,0.29 period=1000000\naddf rps3leg.update servo\n"
                          "setp rps3leg.0.drive 50\nstart\nloadusr -w sleep 0.2\nstop\nshow pin rps3leg\n")
    pins = _show(out)
    assert pins["rps3leg.fault"] == "TRUE", pins
    assert [float(pins[f"rps3leg.{i}.pos-fb"]) for i in range(3)] == [270.0, 280.0, 290.0]


@pytest.mark.parametrize("args, message", [
    ("period=5", "period must be"),
    ("drive=position delay=0,0,0 frequency=0,100,100 damping=1,1,1", "refused their settings"),
    ("drive=position", "needs delay=, frequency= and damping="),
    ("drive=torque", "drive must be control, velocity or position, not 'torque'"),
])
def test_simulated_leg_settings_are_refused_at_load_with_the_reason(args, message):
    with pytest.raises(linuxcnc.LinuxCNCError, match=message):
        linuxcnc.halrun(f"loadrt rps3leg {args}\n")


ROOT = Path(__file__).resolve().parents[2]


def test_a_module_built_for_another_c_abi_refuses_to_load_naming_both():
    # rps3hal.h's check at load: rps3leg's source compiled against an rps3.h whose
    # RPS3_ABI_VERSION is one past the library's, linked with the library
    # the installed modules link, is refused by loadrt with both versions;
    # the same source against the true header loads.
    lib = ROOT / "target" / "c-host" / "release" / "librps3_ffi.a"
    if os.geteuid() != 0:
        pytest.skip("LINUXCNC ABI TEST SKIPPED: installing a module needs root")
    if not lib.exists():
        if os.environ.get("RPS3_REQUIRE_LINUXCNC") == "1":
            pytest.fail(f"{lib} is missing (make linuxcnc builds it)")
        pytest.skip(f"LINUXCNC ABI TEST SKIPPED: {lib} is missing (make linuxcnc builds it)")
    src = ROOT / "crates" / "rps3-ffi"
    header = (src / "include" / "rps3.h").read_text()
    version = int(re.search(r"#define RPS3_ABI_VERSION (\d+)", header).group(1))
    probes = {"rps3abinext": version + 1, "rps3abisame": version}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, v in probes.items():
            build = tmp / name
            (build / "include").mkdir(parents=True)
            (build / "include" / "rps3.h").write_text(
                header.replace(f"#define RPS3_ABI_VERSION {version}", f"#define RPS3_ABI_VERSION {v}"))
            shutil.copy(src / "linuxcnc" / "rps3hal.h", build)
            # Renamed so that halcmd waits for the component it loads.
            (build / f"{name}.c").write_text((src / "linuxcnc" / "rps3leg.c").read_text().replace('"rps3leg', f'"{name}'))
            shutil.copy(lib, build)
            (build / "Makefile").write_text(
                f"obj-m += {name}.o\n{name}-objs := {name}.o librps3_ffi.a\n"
                f"include /usr/share/linuxcnc/Makefile.modinc\nEXTRA_CFLAGS += -I{build / 'include'} -Wall -Werror\n")
            subprocess.run(["make", "-C", str(build)], check=True, capture_output=True)
        installed = [linuxcnc.MODULE_DIR / f"{name}.so" for name in probes]
        try:
            for name, path in zip(probes, installed):
                shutil.copy(tmp / name / f"{name}.so", path)
            with pytest.raises(linuxcnc.LinuxCNCError,
                               match=f"rps3abinext: librps3_ffi implements C ABI {version}, "
                                     f"this module was built for {version + 1}"):
                linuxcnc.halrun("loadrt rps3abinext\n")
            assert "rps3abisame.0.pos-fb" in linuxcnc.halrun("loadrt rps3abisame\nshow pin rps3abisame\n")
        finally:
            for path in installed:
                path.unlink(missing_ok=True)


def _show(text):
    """Every `show pin`/`show param` row as {name: value text} (a pin on a
    signal has the signal after its name)."""
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 5 and parts[1] in ("float", "bit", "s32", "u32"):
            out[parts[4]] = parts[3]
    return out


def _sine_legs(base=(270.0, 272.0, 268.5), amplitude=2.0, hz=0.5):
    """siggen sines as the three joint commands, mm."""
    lines = ["loadrt siggen names=c0,c1,c2"]
    for i, b in enumerate(base):
        lines += [f"addf c{i}.update servo", f"setp c{i}.offset {b!r}", f"setp c{i}.amplitude {amplitude!r}",
                  f"setp c{i}.frequency {hz!r}"]
    return lines


def test_velocity_output_is_linuxcnc_pids_output_for_the_same_gains():
    # rps3ccpm's velocity output with the uncoupled law, P only, against
    # LinuxCNC's own pid on the same moving commands and the same feedback:
    # bias-free P with pid's deadband plus FF0, FF1, FF2 of the command, scaled.
    gains = {"kp": 40.0, "ki": 0.0, "kd": 0.0, "ff0": 0.2, "ff1": 1.0, "ff2": 0.002, "deadband": 0.01}
    lines = ["loadrt threads name1=servo period1=1000000"] + _sine_legs()
    lines += ["loadrt rps3ccpm names=v law=pid output=velocity period=1000000", "loadrt pid names=p0,p1,p2",
              "addf v.update servo"]
    lines += [f"setp v.{k} {x!r}" for k, x in gains.items()] + ["setp v.output-scale 0.5", "setp v.enable 1"]
    for i, fb in enumerate((270.4, 271.3, 268.5)):
        lines += [f"addf p{i}.do-pid-calcs servo", f"net cmd{i} c{i}.sine => v.joint.{i}.pos-cmd p{i}.command",
                  f"net fb{i} => v.joint.{i}.pos-fb p{i}.feedback", f"sets fb{i} {fb!r}",
                  f"setp p{i}.Pgain {gains['kp']!r}", f"setp p{i}.FF0 {gains['ff0']!r}",
                  f"setp p{i}.FF1 {gains['ff1']!r}", f"setp p{i}.FF2 {gains['ff2']!r}",
                  f"setp p{i}.deadband {gains['deadband']!r}", f"setp p{i}.enable 1"]
    lines += ["start", "loadusr -w sleep 1.5", "stop", "show pin v.joint", "show pin p"]
    pins = _show(linuxcnc.halrun("\n".join(lines) + "\n"))
    ours = np.array([float(pins[f"v.joint.{i}.drive"]) for i in range(3)])
    theirs = np.array([float(pins[f"p{i}.output"]) for i in range(3)]) * 0.5
    # pid differences its command in single precision (float prev_cmd): its
    # FF1 and FF2 terms carry that rounding over the period, and over it squared.
    ulp = float(np.spacing(np.float32(275.0)))
    tol = 0.5 * (gains["ff1"] * 2 * ulp / 1e-3 + gains["ff2"] * 4 * ulp / 1e-6) + 1e-5 * np.abs(theirs)
    assert np.all(np.abs(ours - theirs) <= tol), (ours, theirs, tol)
    # The P term acted: pid's error (command − feedback) is past the deadband.
    errors = np.array([float(pins[f"p{i}.error"]) for i in range(3)])
    assert np.all(np.abs(errors) > 10 * gains["deadband"]), errors


def test_position_output_closes_the_loop_through_linuxcncs_stepgen():
    # rps3ccpm's position output (the planned leg plus the law's correction,
    # mm) into LinuxCNC's stepgen in position mode at 1 µm a step, its
    # position feedback back: a position-mode drive chain as a step/dir
    # servo has it (the step generator in a 20 µs base thread). stepgen
    # counts from zero at power-up: offset makes its position the leg's
    # (what homing does on a machine).
    kp, deadband = 0.5, 0.002
    base = (270.0, 272.0, 268.5)
    lines = ["loadrt threads name1=base period1=20000 fp1=0 name2=servo period2=1000000",
             "loadrt stepgen step_type=0,0,0", "loadrt offset count=3"] + _sine_legs(base)
    lines += ["loadrt rps3ccpm names=p law=pid output=position period=1000000",
              "addf stepgen.make-pulses base", "addf stepgen.capture-position servo"]
    lines += [f"addf offset.{i}.update-feedback servo" for i in range(3)] + ["addf p.update servo"]
    lines += [f"addf offset.{i}.update-output servo" for i in range(3)] + ["addf stepgen.update-freq servo"]
    lines += [f"setp p.kp {kp!r}", "setp p.ki 0", "setp p.kd 0", f"setp p.deadband {deadband!r}"]
    for i in range(3):
        lines += [f"net cmd{i} c{i}.sine => p.joint.{i}.pos-cmd",
                  f"net drive{i} p.joint.{i}.drive => offset.{i}.in",
                  f"net steps{i} offset.{i}.out => stepgen.{i}.position-cmd",
                  f"net counted{i} stepgen.{i}.position-fb => offset.{i}.fb-in",
                  f"net fb{i} offset.{i}.fb-out => p.joint.{i}.pos-fb",
                  f"setp offset.{i}.offset {-base[i]!r}",
                  f"setp stepgen.{i}.position-scale 1000", f"setp stepgen.{i}.maxvel 50",
                  f"setp stepgen.{i}.maxaccel 2000", f"setp stepgen.{i}.steplen 1",
                  f"setp stepgen.{i}.stepspace 1", f"setp stepgen.{i}.enable 1"]
    lines += ["setp p.enable 1", "start", "loadusr -w sleep 1.5", "stop", "show pin p.", "show pin offset",
              "show pin c"]
    pins = _show(linuxcnc.halrun("\n".join(lines) + "\n"))
    assert pins["p.fault"] == "FALSE", pins
    cmd = np.array([float(pins[f"c{i}.sine"]) for i in range(3)])
    fb = np.array([float(pins[f"offset.{i}.fb-out"]) for i in range(3)])
    drive = np.array([float(pins[f"p.joint.{i}.drive"]) for i in range(3)])
    # The legs moved (the sines are 2 mm) and follow the moving commands (up
    # to 6.3 mm/s) within a few periods' travel.
    assert np.any(np.abs(cmd - np.array(base)) > 0.1)
    assert np.all(np.abs(fb - cmd) < 0.05), (fb, cmd)
    # What the drive was sent: the planned leg plus kp × the error beyond
    # the deadband, to the 7 digits `show pin` prints.
    e = cmd - fb
    e = np.where(e > deadband, e - deadband, np.where(e < -deadband, e + deadband, 0.0))
    assert np.all(np.abs(drive - (cmd + kp * e)) < 2e-4), (drive, cmd + kp * e)


@pytest.mark.parametrize("name", ["mesa-7i76e-stepgen.hal", "mesa-7i77-analog.hal"])
def test_hardware_examples_name_only_what_rps3ccpm_has(name):
    # The hardware wiring examples are not run (no board here), but every
    # rps3ccpm pin, parameter and function they name must exist for the
    # module settings they load it with.
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "examples" / "linuxcnc" / "hardware" / name).read_text()
    load = next(line for line in text.splitlines() if line.startswith("loadrt rps3ccpm "))
    named = set(re.findall(r"\brps3ccpm\.0\.[a-z0-9.-]*[a-z0-9]", text))
    out = linuxcnc.halrun(f"{load}\nshow pin rps3ccpm\nshow param rps3ccpm\nshow funct rps3ccpm\n")
    have = set(_show(out)) | {line.split()[-1] for line in out.splitlines() if line.strip().endswith(".update")}
    assert named and named <= have, sorted(named - have)


def test_the_velocity_wiring_is_rps3_simulate_on_the_same_velocity_drives(program):
    # rps3ccpm's velocity output into rps3leg's velocity-mode drives (the
    # machine file's [velocity_drive]) beside rps3.simulate with
    # plant='velocity' and the same gains: the same computation.
    runs = {}
    for law in ("pid", "ccpm"):
        r = linuxcnc.run(program, controller=law, drive="velocity")
        assert r.errors == [] and r.machine_on and r.drive == "velocity"
        cmp = linuxcnc.compare_with_simulate(r, law)
        lc, ours = cmp["linuxcnc"], cmp["rps3"]
        np.testing.assert_allclose(lc["leg_iae_mm"], ours["leg_iae_mm"], rtol=1e-6)
        for key in ("contour_z_mm", "contour_ab_rad", "tool_contour_mm"):
            assert lc[key] == pytest.approx(ours[key], rel=1e-6), key
        runs[law] = lc
    # Fed the planned leg rate, the velocity loop follows within µm; the
    # coupling still shows on the contour.
    assert max(runs["ccpm"]["leg_iae_mm"]) < 0.05
    assert runs["ccpm"]["tool_contour_mm"] < runs["pid"]["tool_contour_mm"]


#: How closely the stepgen wiring's loop is rps3.simulate's. The
#: simulation's step train reaches each command within its period; LinuxCNC's
#: stepgen matches the command's rate and aims 1.5 periods behind it, and its
#: 10 µs base thread runs on a machine without realtime scheduling, where a
#: stall of a few ms now and then delays its steps (the following error then
#: jumps by tenths of a mm and decays). So the two are compared period by
#: period, robustly: each leg's error (command − feedback) differs by at most
#: half a step (0.5 µm) in the median period. The IAEs, means of errors below
#: a step that one stall can double, are listed in benches/REPORT.md, not held
#: to a bound here.
STEPGEN_MEDIAN_MM = 5e-4


def _assert_stepgen_agrees(cmp):
    d = np.abs(cmp["linuxcnc"]["leg_error_mm"] - cmp["rps3"]["leg_error_mm"])
    assert np.all(np.median(d, axis=0) <= STEPGEN_MEDIAN_MM), np.median(d, axis=0)


@pytest.fixture(scope="module")
def stepgen_runs(program):
    """Trajectory 2 in the stepgen wiring, per law: (the run, its comparison)."""
    out = {}
    for law in ("pid", "ccpm"):
        r = linuxcnc.run(program, controller=law, drive="stepgen")
        out[law] = (r, linuxcnc.compare_with_simulate(r, law))
    return out


@pytest.mark.parametrize("law", ["pid", "ccpm"])
def test_the_stepgen_wiring_is_rps3_simulate_on_the_same_position_drives(stepgen_runs, law):
    # rps3ccpm's position output through LinuxCNC's own stepgen (position
    # mode, 1 µm steps, a 10 µs base thread) to the [rig]'s position-mode
    # drives fed the step counts, beside rps3.simulate with plant='rig' and
    # the card taking a target every servo period at the same step-rate limit.
    r, cmp = stepgen_runs[law]
    assert r.errors == [] and r.machine_on and r.drive == "stepgen"
    _assert_stepgen_agrees(cmp)
    lc = cmp["linuxcnc"]
    # The integral removes the drives' lag: the legs follow within µm, and
    # the largest following error (the start of the first move) stays a
    # fraction of a mm; no leg outran what the step generator can emit.
    assert max(lc["leg_iae_mm"]) < 0.02
    assert np.abs(r.followed_legs - r.joint_fb).max() < 0.5
    speed = np.abs(np.diff(r.joint_fb, axis=0)).max() / (linuxcnc.SERVO_PERIOD_NS * 1e-9)
    assert speed < linuxcnc.STEP_RATE * 1e-3  # mm/s


def test_the_stepgen_wiring_contours_better_with_ccpm_and_keeps_the_legs_within_its_step_rate(stepgen_runs):
    ccpm, pid = stepgen_runs["ccpm"][1], stepgen_runs["pid"][1]
    assert ccpm["linuxcnc"]["tool_contour_mm"] < 0.5 * pid["linuxcnc"]["tool_contour_mm"]
    # The planner's pose-speed limits of this wiring keep every leg within
    # the step generator's rate at every reachable pose (rps3's Jacobian).
    m = rps3.Machine.from_file(rps3.machine.THESIS_MACHINE_FILE)
    f = linuxcnc.stepgen_speed_factor(m)
    assert 0 < f < 1
    rng = np.random.default_rng(3)
    q = np.column_stack([rng.uniform(*m.z_range, 3000), rng.uniform(*m.alpha_range, 3000),
                         rng.uniform(*m.beta_range, 3000)])
    ok = np.array([np.all((l > m.stroke[0]) & (l < m.stroke[1]))
                   for l in np.asarray(m.inverse_kinematics(q, check=False))])
    v = f * np.array([m.motion["z_speed"], m.motion["tilt_speed"], m.motion["tilt_speed"]])
    legs = (np.abs(np.asarray(m.jacobian(q[ok]))) * v).sum(axis=2)
    assert legs.max() <= linuxcnc.STEP_RATE * m.rig["pulse"] * 1.0001


def test_the_step_generator_at_its_rate_limit_trips_linuxcncs_following_error(program):
    # stepgen 0's step rate cut to 2 mm/s a second into the program: leg 1
    # falls behind its command (the controller cannot make a step generator
    # at its limit go faster), the following error passes FERROR (1 mm) and
    # motion stops the machine with its own error naming the joint.
    r = linuxcnc.run(program, drive="stepgen", ferror=1.0,
                     inject={"after": 1.0, "halcmd": [["setp", "stepgen.0.maxvel", "2"]]})
    assert r.failure is None
    assert any("joint 0 following error" in e.lower() for e in r.errors), r.errors
    assert r.machine_on is False


def test_a_disabled_position_output_holds_the_drive_at_the_feedback():
    # Disabled (machine off, not homed), a position-mode drive is commanded
    # where its leg is, in the drive's unit, so that enabling it makes no
    # jump; a velocity drive is commanded 0.
    fb = (270.5, 272.25, 268.125)
    lines = ["loadrt threads name1=servo period1=1000000",
             "loadrt rps3ccpm names=p,v output=position,velocity period=1000000",
             "addf p.update servo", "addf v.update servo",
             "setp p.output-scale 1000", "setp p.output-offset -5"]
    for name in ("p", "v"):
        lines += [f"setp {name}.joint.{i}.pos-fb {fb[i]!r}" for i in range(3)]
    lines += ["start", "loadusr -w sleep 0.2", "stop", "show pin p.", "show pin v."]
    pins = _show(linuxcnc.halrun("\n".join(lines) + "\n"))
    for i in range(3):
        assert float(pins[f"p.joint.{i}.drive"]) == pytest.approx(1000 * fb[i] - 5, abs=1e-3)
        assert float(pins[f"v.joint.{i}.drive"]) == 0.0


@pytest.mark.parametrize("drive", linuxcnc.DRIVES)
def test_a_short_block_program_runs_each_wiring_as_rps3_simulate_does(tmp_path, drive):
    # Trajectory 2 as 1 400 blocks of 5 ms (CAM-like short segments): each
    # wiring runs it headless and equals rps3.simulate fed what LinuxCNC's
    # planner made of it (the stepgen wiring as _assert_stepgen_agrees says).
    path = tmp_path / "short.ngc"
    path.write_text(subprocess.run([sys.executable, "-m", "rps3", "gcode", "trajectory2", "--step", "0.005"],
                                   check=True, capture_output=True, text=True).stdout)
    assert path.read_text().count("G1") > 1000
    r = linuxcnc.run(path, controller="ccpm", drive=drive)
    assert r.errors == [] and r.machine_on
    cmp = linuxcnc.compare_with_simulate(r, "ccpm")
    if drive == "stepgen":
        _assert_stepgen_agrees(cmp)
        return
    # The same computation, period by period, once the record is exact
    # (SAMPLE_SCALE): rounded to 1e-12 mm, the record set the loops apart in
    # 105 of 26 465 periods here (by up to 5e-8 mm), and on two CI machines
    # the leg IAEs by 1.8e-5 and 1.6e-4. Should periods differ again, the run
    # says where in the warnings summary.
    d = np.abs(cmp["linuxcnc"]["leg_error_mm"] - cmp["rps3"]["leg_error_mm"]).max(axis=1)
    off = np.flatnonzero(d > 1e-9)
    if len(off):
        k = int(np.argmax(d))
        warnings.warn(f"short-block program, {drive} wiring: the leg errors of LinuxCNC and rps3.simulate differ "
                      f"in {len(off)} of {len(d)} periods, first at t = {r.t[off[0]]:.3f} s, most ({d[k]:.3g} mm) "
                      f"at t = {r.t[k]:.3f} s; program {r.t[-1]:.3f} s; servo thread tmax "
                      f"{r.servo_time.get('period_tmax')} clocks")
    np.testing.assert_allclose(cmp["linuxcnc"]["leg_iae_mm"], cmp["rps3"]["leg_iae_mm"], rtol=1e-6)
    np.testing.assert_allclose(cmp["linuxcnc"]["tool_contour_mm"], cmp["rps3"]["tool_contour_mm"], rtol=1e-6)


@pytest.mark.parametrize("module", ["rps3kins", "rps3ccpm"])
def test_a_calibrated_machine_loads_and_bad_calibrations_are_refused(module):
    # A calibrated machine's axes= and offsets= reach the modules (from the
    # machine file, exactly as rps3 linuxcnc config writes them) ...
    m = rps3.Machine.thesis(model="exact")
    u = np.array(m.revolute_axes)
    u[0] = [0.999, 0.02, 0.0399]
    u[0] /= np.linalg.norm(u[0])
    built = m.with_geometry(revolute_axes=u, leg_offsets=[1e-4, 0.0, -2e-4])
    params = linuxcnc.module_parameters(built)
    linuxcnc.halrun(f"loadrt {module} " + " ".join(f"{k}={v}" for k, v in params.items()) + "\n")
    # ... and what the core refuses is refused at load, with the reason.
    for args, message in [("offsets=0.1,0.2", "offsets needs 3 numbers, got 2"),
                          ("axes=2,0,0,0,1,0,-1,0,0", "machine refused: invalid argument")]:
        with pytest.raises(linuxcnc.LinuxCNCError, match=message):
            linuxcnc.halrun(f"loadrt {module} {args}\n")
