"""The planner's instruments: limits measured from the samples alone, and
the time-optimal anchors (TOPP-RA along a path, ruckig for one move)."""

import json

import numpy as np
import pytest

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
    for key in ("pose_speed", "pose_acceleration", "legs_speed", "legs_acceleration"):
        assert worst[key] <= 1.0 + 1e-6, key
    for name in ("limits.png", "summary.md"):
        assert (tmp_path / "plan" / name).stat().st_size > 0
    assert "TOPP-RA" in capsys.readouterr().out
