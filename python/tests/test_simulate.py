import os
import re
import signal
import threading
from pathlib import Path

import numpy as np
import pytest

import rps3

KEYS = {"tracking_z", "tracking_ab", "contour_z", "contour_ab", "leg_position", "leg_contour"}


@pytest.mark.parametrize("controller", rps3.CONTROLLERS)
def test_every_controller_runs(controller):
    # fc_ccpm_thesis leaves the stroke late on trajectory 2 (tests/scenario.rs).
    run = rps3.simulate("trajectory4" if controller == "fc_ccpm_thesis" else "trajectory2", controller)
    assert run.fault is None, run.fault
    n = len(run)
    assert n == 701
    for name, arr in run.arrays().items():
        assert arr.shape[0] == n, name
        assert np.isfinite(arr.astype(float)).all(), name
    assert run.pose_desired.shape == (n, 3)
    iae = run.iae()
    assert KEYS <= set(iae) and {k + "_max" for k in KEYS} <= set(iae) and {k + "_rms" for k in KEYS} <= set(iae)
    thesis = run.iae("thesis")
    assert thesis["tracking_z"] == pytest.approx(iae["tracking_z"] * 1e3)
    assert thesis["tracking_ab"] == iae["tracking_ab"]
    # IAE is the mean absolute error, alpha and beta summed.
    assert iae["tracking_ab"] == pytest.approx(np.abs(run.tracking_error[:, 1:]).mean(axis=0).sum())
    assert iae["leg_contour"] == pytest.approx(np.abs(run.leg_contour_error).mean(axis=0).sum())
    if controller.startswith(("fc", "hybrid")):
        assert run.forces is not None and run.forces.shape == (n, 3)
    else:
        assert run.forces is None


def test_the_readmes_true_distance_ratios_are_what_the_runs_give():
    # The headline claim (README, "Contour error"): CCPM/CCS ratios of the
    # true orientation contour IAE (the true pose's distance from the path,
    # not the controller's estimate) at T = 10 ms, for this project's CCPM
    # and the thesis's as written. Each stated value is what the runs give,
    # to its last digit: the test fails when the code or the README moves.
    text = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    found = re.search(r"trajectory 2 — ccpm ([0-9.]+), ccpm_thesis ([0-9.]+) \(thesis [0-9.]+\);\s+"
                      r"trajectory 4 — ([0-9.]+) and ([0-9.]+) \(thesis [0-9.]+\); corner — ([0-9.]+) and ([0-9.]+)",
                      text)
    assert found, "the README's ratio sentence"
    stated = found.groups()
    for k, traj in enumerate(("trajectory2", "trajectory4", "corner")):
        ccs = rps3.simulate(traj, "ccs").iae()
        for j, controller in enumerate(("ccpm", "ccpm_thesis")):
            run = rps3.simulate(traj, controller).iae()
            ratio = run["path_distance_ab"] / ccs["path_distance_ab"]
            value = stated[2 * k + j]
            half_digit = 0.5 * 10.0 ** -len(value.split(".")[1])
            assert abs(ratio - float(value)) <= half_digit + 1e-12, (traj, controller, ratio, value)
            if controller == "ccpm":
                assert run["tracking_ab"] <= 1.05 * ccs["tracking_ab"], traj


def test_gains_presets_and_overrides():
    p = rps3.preset("trajectory2", "ccpm")
    assert p["table"] == "3.1" and p["kp"] == pytest.approx(80e3) and p["precomp_kp"] == 25
    assert rps3.preset("trajectory4", "fc_ccpm")["table"] == "3.9"
    slow = rps3.simulate("trajectory2", "ccs", gains={"kp": 20e3})
    base = rps3.simulate("trajectory2", "ccs")
    assert slow.gains["kp"] == 20e3
    assert slow.iae()["leg_position"] > base.iae()["leg_position"]
    with pytest.raises(TypeError, match="unknown gain"):
        rps3.simulate("trajectory2", "ccs", gains={"kq": 1.0})


def test_options_and_bad_arguments():
    run = rps3.simulate("trajectory2", "ccs", dt=0.001, quantization=1e-6, noise_std=1e-6, seed=3, delay=2)
    assert len(run) == 7001
    again = rps3.simulate("trajectory2", "ccs", dt=0.001, quantization=1e-6, noise_std=1e-6, seed=3, delay=2)
    np.testing.assert_array_equal(run.lengths, again.lengths)
    with pytest.raises(rps3.Rps3Error, match="dt"):
        rps3.simulate("trajectory2", "ccs", dt=0.0)
    with pytest.raises(rps3.Rps3Error, match="dt"):
        rps3.simulate("trajectory2", "ccs", dt=-0.01)
    with pytest.raises(TypeError):
        rps3.simulate("trajectory2", "ccs", dt="fast")
    with pytest.raises(ValueError, match="unknown controller"):
        rps3.simulate("trajectory2", "pidd")
    with pytest.raises(TypeError, match="unknown setting"):
        rps3.simulate("trajectory2", "ccs", quantisation=1e-6)
    with pytest.raises(rps3.LimitError, match="leg"):
        rps3.simulate("trajectory3", "ccs")
    with pytest.raises(ValueError):
        rps3.simulate("trajectory2", "fc", drive="hydraulic")


def test_a_fault_stops_the_run_and_is_reported():
    # A trajectory that leaves the workspace mid-way: the controller faults on the reference.
    t = np.linspace(0, 2, 201)
    q = np.column_stack([0.27 + 0.03 * t, 0 * t, 0 * t])
    run = rps3.simulate(rps3.Trajectory.from_samples(t, q), "ccs", preset="trajectory2")
    assert run.fault is not None and run.fault["cause"] == "reference"
    assert "z" in run.fault["message"]
    assert len(run) < 201 and np.isfinite(run.command).all()


def test_simulation_can_be_interrupted():
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            rps3.simulate("validation", "fc_ccs", dt=1e-4, drive="motor")
    finally:
        timer.cancel()


@pytest.mark.parametrize("controller", ["ccpm", "fc_ccs", "hybrid"])
def test_preset_and_run_gains_round_trip(controller):
    base = rps3.simulate("trajectory2", controller)
    again = rps3.simulate("trajectory2", controller, gains=rps3.preset("trajectory2", controller))
    assert again.iae() == base.iae()
    assert rps3.simulate("trajectory2", controller, gains=base.gains).iae() == base.iae()
    with pytest.raises(rps3.Rps3Error, match="table"):
        rps3.simulate("trajectory2", controller, gains={"table": 3.7})


@pytest.mark.parametrize("controller", ["ccpm", "fc_ccpm"])
def test_an_f32_controller_runs_inside_the_f64_plant(controller):
    # The f32 controller reads f32-rounded lengths: its pose estimate differs
    # from the f64 one by rounding only, and the plant it drives follows
    # the same path (within 2 % of the leg position IAE, or four f32 ulps).
    f64 = rps3.simulate("trajectory2", controller, dt=1e-3)
    f32 = rps3.simulate("trajectory2", controller, dt=1e-3, precision="f32")
    assert f32.fault is None and len(f32) == len(f64)
    ulp = float(np.spacing(np.float32(0.3)))
    assert 0 < np.abs(f32.pose_actual - f64.pose_actual).max() < 1e-5
    a, b = f64.iae()["leg_position"], f32.iae()["leg_position"]
    assert abs(b - a) <= max(0.02 * a, 4 * ulp)
    with pytest.raises(rps3.Rps3Error, match="precision"):
        rps3.simulate("trajectory2", "ccpm", precision="f16")


def test_velocity_drives_fed_the_planned_rate_lag_it_by_their_time_constant():
    # plant='velocity': the law's command goes to first-order velocity loops
    # (the machine file's [velocity_drive]) with the planned leg rate fed
    # forward. With no feedback gain each leg follows that rate through its
    # loop, so on a smooth path it lags the plan by (tau + T) times the leg
    # speed: tau, a first-order loop's lag on a ramp; T, the feed-forward is
    # the last period's mean rate (a backward difference), held over the next.
    m = rps3.Machine.from_file(rps3.machine.THESIS_MACHINE_FILE)
    tau = np.array(m.velocity_drive["time_constant"])
    assert rps3.Machine.thesis().velocity_drive is None
    r = rps3.simulate("trajectory2", "pid", gains={"kp": 0.0, "ki": 0.0, "kd": 0.0}, dt=1e-3,
                      plant="velocity", machine=m)
    lag = r.lengths_reference - r.lengths_true
    rate = np.gradient(r.lengths_reference, 1e-3, axis=0)
    mid = slice(2000, 5000)  # on the circle, away from the start's transient
    predicted = (tau + 1e-3) * rate[mid]
    assert np.median(np.abs(predicted)) > 1e-5  # the legs move: the lag is there to see
    # An open-loop drift accumulates (no feedback): compare the lag's changes.
    d_lag, d_pred = np.diff(lag[mid], axis=0), np.diff(predicted, axis=0)
    assert np.max(np.abs(d_lag - d_pred)) < 0.02 * np.max(np.abs(d_pred))
    # tau alone would leave a sixth of the lag unexplained.
    assert np.max(np.abs(d_lag - np.diff(tau * rate[mid], axis=0))) > 0.1 * np.max(np.abs(d_pred))
    # Without the drives' parameters the plant is refused, by name.
    with pytest.raises(rps3.Rps3Error, match="velocity_drive"):
        rps3.simulate("trajectory2", "pid", dt=1e-3, plant="velocity")
