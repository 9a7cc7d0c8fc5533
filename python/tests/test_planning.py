"""The planner's instruments: limits measured from the samples alone, and
the time-optimal anchors (TOPP-RA along a path, ruckig for one move)."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rps3
from rps3 import planning
from rps3.cli import main


@pytest.fixture(scope="module")
def exact():
    return rps3.Machine.thesis(model="exact")


def test_the_samples_differences_are_the_trajectorys_own_rates(exact):
    t = rps3.trajectory("trajectory2")
    dt = 1e-3
    m = planning.sampled_limits(t, exact, dt)
    s = t.sample(m["t"])
    # A first difference is the rate at the interval's middle, a second the
    # acceleration at the sample between (to O(dt²) of the rate's scale).
    mid = t.sample(m["t"][:-1] + dt / 2)
    np.testing.assert_allclose(m["pose"]["speed"], mid.qd, atol=1e-5 * np.abs(s.qd).max())
    np.testing.assert_allclose(m["pose"]["acceleration"], s.qdd[1:-1], atol=1e-3 * np.abs(s.qdd).max())
    # The legs' rates are the exact Jacobian times the pose rates.
    j = exact.jacobian(m["q"][1:-1])
    legs = np.einsum("nij,nj->ni", j, s.qd[1:-1])
    central = (m["legs"]["speed"][1:] + m["legs"]["speed"][:-1]) / 2
    np.testing.assert_allclose(central, legs, atol=1e-5 * np.abs(legs).max())


def test_two_time_optimal_anchors_agree_and_bound_the_planner(exact):
    # A Z move at a feed beyond the limits: the pose limits bind, the legs
    # do not, so TOPP-RA along the line and ruckig's trapezoid are the same
    # optimum found two ways; the planner (jerk-free trapezoids too) is no faster.
    traj = rps3.Trajectory.from_gcode("G21 G90 G94 G61\nG1 Z290 F100000\nM2\n", machine=exact)
    topp = planning.toppra_time(traj, exact)
    ruck = planning.ruckig_time([0.27, 0.0, 0.0], [0.29, 0.0, 0.0], exact)
    assert topp == pytest.approx(ruck, rel=2e-3)
    assert traj.duration >= ruck
    # A jerk limit only lengthens the move: by 2·a/j at most for a trapezoid.
    a = exact.motion["z_acceleration"]
    jerky = planning.ruckig_time([0.27, 0.0, 0.0], [0.29, 0.0, 0.0], exact, jerk=[10 * a, 10 * a, 10 * a])
    assert ruck < jerky <= ruck + 2 * a / (10 * a) + 1e-9
    # Where the legs bind TOPP-RA (which carries them) takes longer than ruckig (which does not).
    tilt = rps3.Trajectory.from_gcode("G21 G90 G94 G61\nG1 Z280 A3 B-2 F100000\nM2\n", machine=exact)
    assert planning.toppra_time(tilt, exact) > 1.05 * planning.ruckig_time(
        [0.27, 0.0, 0.0], [0.28, np.radians(3), np.radians(-2)], exact)


@pytest.mark.parametrize("z_mm, b_deg", [(275, 0), (280, 0), (290, 0), (270, 2), (270, 5)])
def test_a_single_move_takes_ruckigs_jerk_limited_time(exact, z_mm, b_deg):
    # Rest-to-rest moves where the pose limits bind (Z alone, B alone: the
    # legs have room): the jerk-limited plan against ruckig's time-optimal
    # profile on the same straight line under the same speed, acceleration
    # and jerk limits. (The plan lies on the 1 ms grid and its jerk is
    # measured by third differences over it, so it may undercut ruckig's
    # continuous optimum by a sample.)
    mo = exact.motion
    traj = rps3.Trajectory.from_gcode(f"G21 G90 G94 G61\nG1 Z{z_mm} B{b_deg} F100000\nM2\n", machine=exact)
    optimal = planning.ruckig_time([0.27, 0.0, 0.0], [z_mm * 1e-3, 0.0, np.radians(b_deg)], exact,
                                   jerk=[mo["z_jerk"], mo["tilt_jerk"], mo["tilt_jerk"]])
    assert optimal - 1e-3 <= traj.duration <= 1.05 * optimal
    measured = planning.sampled_limits(traj, exact)["ratio"]
    assert max(measured.values()) <= 1.0 + 1e-6, measured
    # The pose limits are the ones that bind: the plan uses its jerk and acceleration.
    assert measured["pose_jerk"] > 0.9 and measured["pose_acceleration"] > 0.8, measured
    # Without its jerk limit the same plan is a trapezoid: no faster than
    # ruckig's jerk-free optimum (whose jerk, 10⁶ × the acceleration limit
    # per s, costs it a µs), and its jerk far beyond the limit.
    trapezoid = rps3.Trajectory.from_gcode(f"G21 G90 G94 G61\nG1 Z{z_mm} B{b_deg} F100000\nM2\n", machine=exact,
                                           jerk_limit=False)
    assert trapezoid.duration >= planning.ruckig_time([0.27, 0.0, 0.0], [z_mm * 1e-3, 0.0, np.radians(b_deg)],
                                                      exact) - 1e-5
    assert planning.sampled_limits(trapezoid, exact)["ratio"]["pose_jerk"] > 10


def test_rps3_plan_measures_a_program_against_its_limits_and_the_bound(tmp_path, capsys):
    main(["gcode", "trajectory2"])
    program = tmp_path / "t2.ngc"
    program.write_text(capsys.readouterr().out)
    assert main(["plan", str(program), "--out", str(tmp_path / "plan")]) == 0
    summary = json.loads((tmp_path / "plan" / "summary.json").read_text())
    # No plan beats the time-optimal time on its own path.
    assert summary["duration"] >= summary["toppra_time"] > 0
    # The planner promises speed and acceleration on every sample; measured independently, they hold.
    worst = summary["worst_share_of_limit"]
    for key in ("pose_speed", "pose_acceleration", "pose_jerk", "legs_speed", "legs_acceleration", "legs_jerk"):
        assert worst[key] <= 1.0 + 1e-6, key
    for name in ("limits.png", "summary.md"):
        assert (tmp_path / "plan" / name).stat().st_size > 0
    assert "TOPP-RA" in capsys.readouterr().out
    # --trapezoids: the plan without its jerk limit, faster and far beyond the jerk limits.
    assert main(["plan", str(program), "--out", str(tmp_path / "trap"), "--trapezoids"]) == 0
    trap = json.loads((tmp_path / "trap" / "summary.json").read_text())
    assert trap["duration"] < summary["duration"]
    assert trap["worst_share_of_limit"]["legs_jerk"] > 10


# Random programs: G1 moves in Z (mm), A and B (degrees) inside the
# workspace, random feeds, G61 or G64 with a random P.
_moves = st.lists(st.tuples(st.floats(262.0, 292.0), st.floats(-6.0, 6.0), st.floats(-6.0, 6.0),
                            st.floats(300.0, 3000.0)), min_size=2, max_size=6)
_mode = st.one_of(st.just(None), st.floats(0.002, 0.5))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(moves=_moves, tolerance=_mode)
def test_random_programs_keep_every_limit_the_tolerance_and_the_time_bound(moves, tolerance):
    exact = rps3.Machine.thesis(model="exact")
    mode = "G61" if tolerance is None else f"G64 P{tolerance:.4f}"
    moves = [tuple(round(x, 4) for x in mv) for mv in moves]  # as the program prints them
    lines = ["G21 G90 G94 " + mode] + [f"G1 Z{z:.4f} A{a:.4f} B{b:.4f} F{f:.4f}" for z, a, b, f in moves] + ["M2"]
    try:
        traj = rps3.Trajectory.from_gcode("\n".join(lines) + "\n", machine=exact)
    except rps3.GcodeError as exc:
        # Only a move outside the stroke (the legs' reach near the TOW's edge) may be refused.
        assert "stroke" in str(exc) or "outside" in str(exc), str(exc)
        return
    # Speed, acceleration and jerk within the limits on every 1 ms sample,
    # measured from the samples alone (pose and legs).
    measured = planning.sampled_limits(traj, exact)
    for key in ("pose_speed", "pose_acceleration", "pose_jerk", "legs_speed", "legs_acceleration", "legs_jerk"):
        assert measured["ratio"][key] <= 1.0 + 1e-6, (key, measured["ratio"][key])
    # The tool point 0.1 m below the platform stays within P of the
    # programmed polyline (the planner's small-tilt metric, (z, d·α, d·β)).
    w = np.array([1.0, 0.1, 0.1])
    corners = np.array([[0.270, 0.0, 0.0]] + [[z * 1e-3, np.radians(a), np.radians(b)] for z, a, b, _ in moves])
    from rps3.simulation import _distance_to_polyline

    deviation = _distance_to_polyline(measured["q"] * w, corners * w)
    allowed = 0.0 if tolerance is None else tolerance * 1e-3
    assert deviation.max() <= allowed + 1e-9, (deviation.max(), allowed)
    # No plan beats the time-optimal time along its own path.
    assert traj.duration >= planning.toppra_time(traj, exact) * (1.0 - 2e-3)
