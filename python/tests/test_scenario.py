"""The typed scenario seen from Python: options are checked by the core once,
options that do not apply are refused, the safe stop is recorded after a
fault, and the machine description file round-trips."""

import numpy as np
import pytest

import rps3
import rps3.rig


def test_options_that_do_not_apply_are_refused():
    with pytest.raises(rps3.Rps3Error, match="drive does not apply to controller ccs"):
        rps3.simulate("trajectory2", "ccs", drive="motor")
    with pytest.raises(rps3.Rps3Error, match="leg_slowdown"):
        rps3.simulate("trajectory2", "fc", leg_slowdown=[1, 2, 1])
    with pytest.raises(rps3.Rps3Error, match="precompensation"):
        rps3.simulate("trajectory2", "ccs", precompensation="leg_euler")
    with pytest.raises(TypeError, match="unknown setting 'bogus'"):
        rps3.simulate("trajectory2", "ccs", bogus=1)
    with pytest.raises(TypeError, match="unknown gain 'kq'"):
        rps3.simulate("trajectory2", "fc", gains={"kq": 1.0})
    with pytest.raises(rps3.Rps3Error, match="ff1 does not apply to controller fc"):
        rps3.simulate("trajectory2", "fc", gains={"ff1": 1.0})
    with pytest.raises(rps3.Rps3Error, match="read_period"):
        rps3.simulate("trajectory2", "ccs", read_period=0.015)


def test_read_and_update_periods_hold_readings_and_commands():
    run = rps3.simulate("trajectory2", "ccs", quantization=1e-6, read_period=0.02, update_period=0.04)
    assert run.fault is None
    n = len(run) // 2 * 2
    assert np.all(run.lengths[0:n:2] == run.lengths[1:n:2])
    blocks = run.command_applied[: len(run) // 4 * 4].reshape(-1, 4, 3)
    assert np.all(blocks == blocks[:, :1, :])


def test_the_safe_stop_is_recorded_after_a_fault():
    # A rise in z that leaves the workspace (z > 310 mm) at t = 1.33 s.
    t = np.linspace(0, 2, 201)
    q = np.column_stack([0.27 + 0.03 * t, np.zeros_like(t), np.zeros_like(t)])
    qd = np.column_stack([np.full_like(t, 0.03), np.zeros_like(t), np.zeros_like(t)])
    traj = rps3.Trajectory.from_samples(t, q, qd, np.zeros_like(q), name="rise")
    run = rps3.simulate(traj, "fc_ccs", preset="trajectory2", after_fault=0.5, stop_ramp=0.2)
    assert run.fault is not None and run.fault["cause"] == "reference"
    k = run.fault["index"]
    # 50 cycles of safe stop after the fault cycle.
    assert len(run) == k + 51
    g = run.machine.dynamic_model(run.pose_actual[k], np.zeros(3))["G"]
    np.testing.assert_allclose(run.command[-1], g, atol=1e-9)


def test_machine_file_round_trip(tmp_path):
    m = rps3.Machine.from_file(rps3.THESIS_MACHINE_FILE)
    # The shipped file is the thesis machine plus its identified rig drives
    # and velocity-mode drives.
    assert m.rig is not None and rps3.Machine.thesis().rig is None
    assert m.parameters() == {**rps3.Machine.thesis().parameters(), "rig": m.parameters()["rig"],
                              "velocity_drive": m.parameters()["velocity_drive"]}
    other = rps3.Machine(platform_mass=2.5, stroke=(0.24, 0.32))
    p = tmp_path / "other.toml"
    other.to_file(p)
    assert rps3.Machine.from_file(p) == other
    text = p.read_text().replace("upper_mass = 0.838", "upper_mass = -2.0")
    p.write_text(text)
    with pytest.raises(rps3.Rps3Error, match="inertia.upper_mass"):
        rps3.Machine.from_file(p)
    with pytest.raises(FileNotFoundError):
        rps3.Machine.from_file(tmp_path / "missing.toml")


def test_scenario_is_checked_when_built_and_runs_like_simulate():
    with pytest.raises(rps3.Rps3Error, match="does not apply"):
        rps3.Scenario("trajectory2", "ccpm", max_force=100.0)
    s = rps3.Scenario("trajectory4", "ccpm", quantization=1e-6)
    assert s.run().iae() == rps3.simulate("trajectory4", "ccpm", quantization=1e-6).iae()


def test_scenarios_machines_and_trajectories_pickle():
    import pickle

    t = np.linspace(0, 1, 11)
    q = np.column_stack([0.27 + 0.01 * t, 0.1 * t, -0.1 * t])
    samples = rps3.Trajectory.from_samples(t, q, name="mine")
    waypoints = rps3.Trajectory.from_waypoints([[0.27, 0, 0], [0.28, 0.1, 0.0]], [0.01, 0.1, 0.1])
    for traj in (rps3.trajectory("corner"), samples, waypoints):
        back = pickle.loads(pickle.dumps(traj))
        assert back == traj and back.name == traj.name
        np.testing.assert_array_equal(back.sample(0.37).q, traj.sample(0.37).q)
    m = rps3.Machine(platform_mass=2.0, model="exact")
    mb = pickle.loads(pickle.dumps(m))
    assert mb == m and mb.model == "exact"
    s = rps3.Scenario(samples, "ccs", gains={"kp": 9e4}, machine=rps3.Machine.thesis(), noise_std=1e-6, seed=3)
    sb = pickle.loads(pickle.dumps(s))
    assert sb == s
    assert sb.run().iae() == s.run().iae()


def test_true_path_distance_matches_the_circle_closed_form():
    # Trajectory 2's (alpha, beta) path is the circle of radius 0.2 about 0 and
    # z stands still: an independent check of the core's path distance on the
    # true pose, with a quantized sensor so that estimate and truth differ.
    run = rps3.simulate("trajectory2", "ccs", quantization=1e-6)
    ab = run.pose_true[:, 3:5]
    expected_ab = np.abs(np.hypot(ab[:, 0], ab[:, 1]) - 0.2)
    np.testing.assert_allclose(run.path_distance[:, 1], expected_ab, atol=1e-12)
    np.testing.assert_allclose(run.path_distance[:, 0], np.abs(run.pose_true[:, 2] - 0.27), atol=1e-15)
    iae = run.iae()
    assert iae["path_distance_ab"] == pytest.approx(expected_ab.mean(), rel=1e-9)
    assert iae["path_distance_ab"] > 0 and np.isfinite(iae["path_distance_ab_max"])


def test_ccpm_keeps_its_precompensation_normal_to_the_path_and_the_thesiss_lets_it_drift_along():
    # The precompensated reference's pose, FK(L_f), against the reference
    # pose on trajectory 2's circle, split along the reference's (α, β)
    # tangent and across it: measured from the records, not from the law.
    # This project's CCPM projects its accumulators normal to the path, so
    # its offset along the path stays a small fraction of the offset across;
    # the thesis's CCPM as written (no projection) drifts along the path and
    # keeps drifting — the effect its switches name.
    m = rps3.Machine.thesis()
    parts = {}
    for c in ("ccpm", "ccpm_thesis"):
        run = rps3.simulate("trajectory2", c)
        offset = (np.asarray(m.forward_kinematics(run.lengths_target).pose) - run.pose_desired)[:, 1:]
        tangent = run.velocity_desired[:, 1:] / np.linalg.norm(run.velocity_desired[:, 1:], axis=1, keepdims=True)
        along = np.abs(np.sum(offset * tangent, axis=1))
        across = np.linalg.norm(offset - np.sum(offset * tangent, axis=1)[:, None] * tangent, axis=1)
        parts[c] = along, across
    n = len(parts["ccpm"][0])
    along, across = parts["ccpm"]
    assert along[n // 2:].max() < 0.05 * across[n // 2:].mean()
    along, across = parts["ccpm_thesis"]
    assert along[n // 2:].mean() > 5 * across[n // 2:].mean()
    assert along[n // 2:].mean() > 4 * along[n // 4:n // 2].mean() > 4 * along[1:n // 4].mean()
    with pytest.raises(rps3.Rps3Error, match="projection does not apply"):
        rps3.simulate("trajectory4", "ccs", projection=False)


def test_margins_judge_every_level_and_find_the_largest_passing_one():
    from rps3.margins import margins

    r = margins("fc_ccpm", "trajectory2", delays=(0, 1), noises=(0.0, 1e-6))
    assert r["delay"][0]["ok"] and r["delay"][0]["ratio"] == pytest.approx(1.0)
    # One period of delay the computed torque is not told about: unbounded.
    assert not r["delay"][1]["bounded"] and r["max_delay"] == 0
    r = margins("ccs", "trajectory2", delays=(0, 1, 2), noises=(0.0,))
    assert r["max_delay"] == 2 and all(v["bounded"] for v in r["delay"].values())


def test_told_delay_keeps_ccpm_bounded_where_untold_it_diverges():
    untold = rps3.simulate("trajectory2", "ccpm", delay=2)
    told = rps3.simulate("trajectory2", "ccpm", delay=2, tell_delay=True)
    ccs = rps3.simulate("trajectory2", "ccs", delay=2)
    assert untold.fault is not None
    assert told.fault is None and ccs.fault is None
    assert told.iae()["path_distance_ab"] < ccs.iae()["path_distance_ab"]
    with pytest.raises(rps3.Rps3Error, match="tell_delay does not apply"):
        rps3.simulate("trajectory2", "ccs", tell_delay=True)


def test_an_exact_machine_refuses_the_thesis_dynamics():
    exact = rps3.Machine.thesis(model="exact")
    with pytest.raises(rps3.Rps3Error, match="model='exact'"):
        exact.inverse_dynamics([0.27, 0.1, 0.0], [0, 0, 0], [0, 0, 0])
    with pytest.raises(rps3.Rps3Error, match="thesis model"):
        rps3.simulate("trajectory2", "fc", machine=exact)
    # Trajectory checks use the machine's model: the exact legs differ.
    assert rps3.trajectory("trajectory2").check(exact) is None
