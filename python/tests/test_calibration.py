"""Kinematic calibration: planted machines recovered, noise within its
covariance, held-out poses, robust loss, refused data, pose planning, CLI."""

import numpy as np
import pytest

import rps3
from rps3 import calibration as cal
from rps3.cli import main


@pytest.fixture(scope="module")
def nominal():
    return rps3.Machine.thesis(model="exact")


def _geometry(m):
    return np.concatenate([np.ravel(m.base_joints), np.ravel(m.platform_joints), np.ravel(m.revolute_axes),
                           m.leg_offsets])


def _tracker(rng):
    return cal._rotation(rng.normal(0.0, 0.5, 3)), rng.normal(0.0, 0.5, 3)


def test_measurement_files_round_trip_and_bad_ones_name_line_and_column(tmp_path, nominal):
    rng = np.random.default_rng(3)
    poses = cal.random_poses(nominal, 5, rng)
    for kind in ("point", "pose"):
        m = cal.simulate_measurements(nominal, poses, kind, leg_noise=1e-6, point_noise=1e-6, rng=rng)
        path = tmp_path / f"{kind}.csv"
        cal.write_measurements(path, m)
        back = cal.read_measurements(path)
        assert back.kind == kind
        np.testing.assert_array_equal(back.legs, m.legs)
        np.testing.assert_array_equal(back.values, m.values)
    good = (tmp_path / "point.csv").read_text().splitlines()
    cases = [
        (["l1,l2,l3,x,y"] + good[1:], "line 1"),
        (good[:2] + ["0.28,0.28,zero,0,0,0"] + good[3:], "line 3, column 3 (l3)"),
        (good[:3] + ["0.28,0.28,0.28,0,0"] + good[4:], "line 4: 5 columns"),
        (good[:2] + ["-0.28,0.28,0.28,0,0,0"], "line 3, column 1 (l1)"),
        (good[:2] + ["0.28,0.28,0.28,nan,0,0"], "line 3, column 4 (x)"),
        (good[:1], "no measurements"),
    ]
    for lines, where in cases:
        path = tmp_path / "bad.csv"
        path.write_text("\n".join(lines) + "\n")
        with pytest.raises(rps3.ArgumentError, match=where.replace("(", r"\(").replace(")", r"\)")):
            cal.read_measurements(path)


def test_noise_free_probe_poses_recover_the_planted_machine(nominal):
    rng = np.random.default_rng(11)
    true = cal.perturbed(nominal, rng)
    data = cal.simulate_measurements(true, cal.random_poses(nominal, 25, rng), "pose")
    result = cal.calibrate(data, nominal)
    assert result.unobservable == []
    assert np.max(np.abs(_geometry(result.machine) - _geometry(true))) < 1e-9
    assert result.rms() < 1e-12 < 1e-5 < result.rms(nominal=True)


def test_noise_free_tracker_points_recover_the_machine_up_to_its_frames(nominal):
    rng = np.random.default_rng(12)
    true = cal.perturbed(nominal, rng)
    target = np.array([0.02, -0.01, 0.06])
    data = cal.simulate_measurements(true, cal.random_poses(nominal, 30, rng), "point", target=target,
                                     tracker=_tracker(rng))
    result = cal.calibrate(data, nominal)
    # The base and platform frames are conventions: 12 combinations.
    assert len(result.unobservable) == 12
    assert result.rms() < 1e-10
    held_out = cal.random_poses(nominal, 50, rng)
    errors = cal.tool_point_errors(true, result.machine, held_out, target, result.target)
    assert errors.max() < 1e-9
    before = cal.tool_point_errors(true, nominal, held_out, target, target)
    assert np.sqrt(np.mean(before**2)) > 2e-5


def test_noisy_probe_poses_land_within_their_covariance(nominal):
    # Planted errors against the covariance the fit predicts: each within
    # 3 sigma, and the normalized errors of unit scale overall.
    rng = np.random.default_rng(13)
    true = cal.perturbed(nominal, rng)
    data = cal.simulate_measurements(true, cal.random_poses(nominal, 40, rng), "pose", leg_noise=1e-6,
                                     point_noise=2e-6, rng=rng)
    result = cal.calibrate(data, nominal, loss="linear")
    planted = cal.calibrate(cal.simulate_measurements(true, data_poses(data), "pose"), nominal).values
    z = (result.values - planted) / result.sigma
    assert np.all(np.abs(z) < 3.0), z
    assert 0.3 < np.sqrt(np.mean(z**2)) < 2.0


def data_poses(data):
    """The (z, alpha, beta) of probe measurements."""
    return data.values[:, 2:5]


def test_tracker_calibration_beats_the_drawing_on_held_out_poses_and_holds_an_outlier(nominal):
    rng = np.random.default_rng(14)
    true = cal.perturbed(nominal, rng)
    target = np.array([0.0, 0.0, 0.05]) + rng.uniform(-1e-3, 1e-3, 3)
    poses = cal.random_poses(nominal, 30, rng)
    data = cal.simulate_measurements(true, poses, "point", target=target, tracker=_tracker(rng), leg_noise=1e-6,
                                     point_noise=5e-6, rng=rng)
    held_out = cal.random_poses(nominal, 200, rng)
    before = cal.tool_point_errors(true, nominal, held_out, target, [0.0, 0.0, 0.05])
    result = cal.calibrate(data, nominal)
    after = cal.tool_point_errors(true, result.machine, held_out, target, result.target)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    assert rms(before) > 5e-5 and rms(after) < 2e-5 and rms(after) < rms(before) / 5
    assert 3e-6 < result.noise < 8e-6  # the tracker's 5 µm, estimated
    # One measurement 2 mm off: the robust loss finds it and is moved far
    # less than plain least squares.
    values = data.values.copy()
    values[7] += [2e-3, 0.0, 0.0]
    bad = cal.Measurements(data.legs, "point", values)
    robust = cal.calibrate(bad, nominal)
    plain = cal.calibrate(bad, nominal, loss="linear")
    e_robust = rms(cal.tool_point_errors(true, robust.machine, held_out, target, robust.target))
    e_plain = rms(cal.tool_point_errors(true, plain.machine, held_out, target, plain.target))
    assert e_plain > 2.5 * e_robust and e_plain > 5e-5
    assert np.argmax(np.linalg.norm(robust.residuals, axis=1)) == 7


def test_data_that_cannot_identify_the_machine_are_refused(nominal):
    rng = np.random.default_rng(15)
    few = cal.simulate_measurements(nominal, cal.random_poses(nominal, 4, rng), "point")
    with pytest.raises(cal.CalibrationError, match="rank"):
        cal.calibrate(few, nominal)
    z = np.linspace(0.26, 0.30, 20)
    line = np.column_stack([z, np.zeros_like(z), np.zeros_like(z)])
    for kind in ("point", "pose"):
        with pytest.raises(cal.CalibrationError, match="rank .* unobservable"):
            cal.calibrate(cal.simulate_measurements(nominal, line, kind), nominal)
    # Leg 1 held at one length while the others move (z solved per tilt).
    poses = []
    for p in cal.random_poses(nominal, 200, rng):
        z = np.linspace(*nominal.z_range, 2001)
        l1 = nominal.inverse_kinematics(np.column_stack([z, np.full_like(z, p[1]), np.full_like(z, p[2])]),
                                        check=False)[:, 0]
        if l1.min() < 0.29 < l1.max():
            zk = np.interp(0.29, l1, z)
            zk -= (nominal.inverse_kinematics([zk, p[1], p[2]], check=False)[0] - 0.29) / np.gradient(l1, z).mean()
            poses.append([zk, p[1], p[2]])
    held = cal.simulate_measurements(nominal, np.array(poses[:40]), "pose")
    assert np.ptp(held.legs[:, 0]) < 1e-4 < np.ptp(held.legs[:, 1])
    with pytest.raises(cal.CalibrationError, match="leg 1.*rank deficiency"):
        cal.calibrate(held, nominal)


def test_planned_poses_observe_better_than_random_ones_and_run_as_gcode(nominal, tmp_path):
    poses, planned, random = cal.plan_poses(24, nominal, rng=np.random.default_rng(5), candidates=150)
    assert planned.condition < random.condition and planned.o1 > random.o1 and planned.o4 > random.o4
    assert planned.rank == random.rank == len(cal.parameter_names("point")) - 12
    path = tmp_path / "poses.ngc"
    path.write_text(cal.plan_gcode(poses))
    traj = rps3.Trajectory.from_gcode_file(str(path))
    # The program visits every pose (to its printed digits: 1 nm, 1e-7 deg).
    q = traj.sample(np.linspace(0.0, traj.duration, 20000)).q
    for p in poses:
        assert np.min(np.linalg.norm(q - p, axis=1)) < 1e-8


def test_the_cli_plans_calibrates_and_simulates_with_the_machine_file(nominal, tmp_path, capsys):
    rng = np.random.default_rng(6)
    true = cal.perturbed(nominal, rng)
    assert main(["calibrate", "--plan", "30", "--out", str(tmp_path / "poses.ngc"), "--seed", "2"]) == 0
    poses, _, _ = cal.plan_poses(30, nominal, rng=np.random.default_rng(2))
    data = cal.simulate_measurements(true, poses, "point", target=[0.0, 0.0, 0.04], tracker=_tracker(rng),
                                     leg_noise=1e-6, point_noise=5e-6, rng=rng)
    cal.write_measurements(tmp_path / "meas.csv", data)
    out = tmp_path / "machine.toml"
    assert main(["calibrate", str(tmp_path / "meas.csv"), "--out", str(out), "--report", str(tmp_path / "rep")]) == 0
    assert "[calibration]" in out.read_text()
    built = rps3.Machine.from_file(out, model="exact")
    # The file's machine drives the true one better than the drawing does
    # (its target offset: the report's parameters).
    rows = {r.split(",")[0]: float(r.split(",")[1]) for r in (tmp_path / "rep" / "parameters.csv").read_text().splitlines()[1:]}
    target = [rows["p.x"], rows["p.y"], rows["p.z"]]
    held_out = cal.random_poses(nominal, 100, rng)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    after = rms(cal.tool_point_errors(true, built, held_out, [0.0, 0.0, 0.04], target))
    before = rms(cal.tool_point_errors(true, nominal, held_out, [0.0, 0.0, 0.04], [0.0, 0.0, 0.04]))
    assert after < before / 5
    for name in ("parameters.csv", "summary.md", "residuals.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 0
    assert main(["simulate", "--trajectory", "trajectory2", "--controller", "ccpm", "--machine", str(out)]) == 0
    text = capsys.readouterr().out
    assert "calibrated machine written" in text
    assert main(["calibrate", "--out", str(out)]) == 2


def test_the_validation_study_calibrates_to_the_noise_and_the_exact_model_matters():
    # One draw of the study: planned poses calibrate the tool point to
    # within twice what the noise predicts, far below the drawing's error;
    # the thesis's model (no parasitic motion) cannot be calibrated to it.
    r = cal.validation_study(draws=1, validation=100, seed=3)
    assert r["nominal_rms"][0] > 5e-5
    assert r["planned_rms"][0] < 2.0 * r["predicted_rms"][0] < r["nominal_rms"][0] / 10
    assert r["thesis_rms"][0] > 10 * r["planned_rms"][0]
    assert r["planned_failed"][0] == r["random_failed"][0] == 0.0


def test_a_built_machine_apart_from_the_controllers(nominal, tmp_path, capsys):
    import pickle

    built = nominal.with_geometry(leg_offsets=[1e-4, -6e-5, 1.5e-4])
    same = rps3.simulate("trajectory2", "ccpm", machine=nominal)
    again = rps3.simulate("trajectory2", "ccpm", machine=nominal, true_machine=nominal)
    for name in ("pose_true", "lengths_true", "path_distance", "command"):
        np.testing.assert_array_equal(getattr(same, name), getattr(again, name))
    run = rps3.simulate("trajectory2", "ccpm", machine=nominal, true_machine=built)
    # The drives read the built legs less the built offsets; the controller
    # never learns of them, so the true pose is off by about their mean.
    np.testing.assert_allclose(run.lengths_true - run.lengths, np.tile(built.leg_offsets, (len(run.t), 1)),
                               atol=1e-14)
    assert np.sqrt(np.mean(run.path_distance[:, 0] ** 2)) > 0.5 * np.mean(built.leg_offsets)
    # The true full pose is the built machine's: its own forward kinematics of the true lengths.
    fk = built.forward_kinematics(run.lengths_true[::700], guess=run.pose_true[0, 2:5], check_stroke=False).pose
    np.testing.assert_allclose(run.pose_true[::700, 2:5], fk, atol=1e-12)
    s = rps3.Scenario("trajectory2", "ccpm", machine=nominal, true_machine=built)
    assert pickle.loads(pickle.dumps(s)) == s and s != s.replace(true_machine=None)
    [row] = rps3.sweep([s])
    assert row.iae == pytest.approx(run.iae(), rel=1e-12)
    with pytest.raises(rps3.Rps3Error, match="true_machine"):
        rps3.simulate("trajectory2", "fc", true_machine=rps3.Machine.thesis())
    with pytest.raises(TypeError, match="true_machine"):
        rps3.Scenario("trajectory2", "ccpm", true_machine="built.toml")
    built.to_file(tmp_path / "built.toml")
    assert main(["simulate", "--trajectory", "trajectory2", "--controller", "ccpm",
                 "--true-machine", str(tmp_path / "built.toml")]) == 0


def test_calibration_in_the_loop_brings_the_contour_to_the_built_machines_own():
    r = cal.closed_loop_study(draws=2, seed=4)
    for law in ("ccs", "ccpm"):
        nominal, calibrated, known = (r[f"{law}_{m}_tool"] for m in ("nominal", "calibrated", "known"))
        assert np.all(calibrated < nominal / 10)
        assert np.all(calibrated < 1.5 * known)
    # CCPM's contour law shows once the geometry is right.
    assert np.all(r["ccpm_calibrated_tool"] < r["ccs_calibrated_tool"] / 5)


@pytest.mark.parametrize("call,match", [
    (lambda c, m, rng: c.parameter_names("probe"), "kind"),
    (lambda c, m, rng: c.plan_gcode(np.array([[0.27, 0.0, 0.0]]), dwell=-1.0), "dwell"),
    (lambda c, m, rng: c.plan_gcode(np.array([0.27, 0.0])), "poses"),
    (lambda c, m, rng: c.plan_gcode(np.array([[0.27, 0.0, 0.0]]), feed=0.0), "feed"),
    (lambda c, m, rng: c.perturbed(m, rng, joints=-1e-3), "joints"),
    (lambda c, m, rng: c.perturbed(m, rng, axes=float("nan")), "axes"),
    (lambda c, m, rng: c.simulate_measurements(m, [[0.27, 0.0, 0.0]], kind="probe"), "kind"),
    (lambda c, m, rng: c.simulate_measurements(m, [[0.27, 0.0, 0.0]], leg_noise=-1.0), "leg_noise"),
    (lambda c, m, rng: c.random_poses(m, -1, rng), "n"),
    (lambda c, m, rng: c.random_poses(m, 3, rng, margin=0.5), "margin"),
    (lambda c, m, rng: c.random_poses(rps3.Machine(stroke=(0.10, 0.1001)), 3, rng), "random poses"),
    (lambda c, m, rng: c.rigid_fit(np.zeros((2, 3)), np.zeros((2, 3))), "source and target"),
])
def test_the_calibration_helpers_refuse_bad_input_by_name(call, match):
    import rps3.calibration as c

    with pytest.raises(rps3.ArgumentError, match=match):
        call(c, rps3.Machine.thesis(), np.random.default_rng(0))
