"""The thesis's reading of its force-control tables: without reference-rate
feed-forward each leg is the linear loop K_p/(s² + K_v s + K_p) driven by its
reference (computed torque cancels the rigid-body dynamics exactly when the
controller's model is the plant's)."""

import numpy as np
import pytest
from scipy import signal

import rps3


def _predicted_leg_error(run: rps3.Run, kp: float, kv: float) -> np.ndarray:
    h = signal.TransferFunction([kp], [1.0, kv, kp])
    out = np.empty_like(run.lengths_reference)
    for i in range(3):
        ref = run.lengths_reference[:, i]
        _, y, _ = signal.lsim(h, ref - ref[0], run.t)
        out[:, i] = ref - (y + ref[0])
    return out


def test_without_feedforward_each_leg_is_the_second_order_loop():
    gains = {"contour_kp": 0.0, "contour_ki": 0.0}
    run = rps3.simulate("trajectory2", "fc_ccs_thesis", drive="ideal", gains=gains)
    assert run.fault is None
    kp, kv = run.gains["kp"], run.gains["kv"]
    late = run.t > 3.0  # the slow pole (≈ 2.3 rad/s) has settled
    measured = (run.lengths_reference - run.lengths_true)[late]
    predicted = _predicted_leg_error(run, kp, kv)[late]
    # ZOH at T = 10 ms and the one-period rate estimate are all that differ.
    assert np.max(np.abs(measured - predicted)) < 0.02 * np.max(np.abs(predicted))
    # The same law with feed-forward follows far closer: the reading matters.
    with_ff = rps3.simulate("trajectory2", "fc_ccs", drive="ideal", gains=gains)
    assert np.max(np.abs((with_ff.lengths_reference - with_ff.lengths_true)[late])) < 0.05 * np.max(np.abs(measured))


@pytest.mark.parametrize("controller, options", [("fc_ccs_thesis", {}), ("fc_ccs", {"feedforward": False})])
def test_without_feedforward_a_ramp_lags_as_a_type_1_loop(controller, options):
    # Trajectory 4 rises at 3 mm/s: the thesis's law (or feedforward=False)
    # lags it by ż·K_v/K_p, as a type-1 loop does; fed forward, it does not.
    gains = {"contour_kp": 0.0, "contour_ki": 0.0}
    run = rps3.simulate("trajectory4", controller, drive="ideal", gains=gains, **options)
    kp, kv = run.gains["kp"], run.gains["kv"]
    late = run.t > 4.0
    lag = float(np.mean(run.tracking_error[late, 0]))
    assert lag == pytest.approx(0.003 * kv / kp, rel=0.05)
    fed = rps3.simulate("trajectory4", "fc_ccs", drive="ideal", gains=gains)
    assert abs(float(np.mean(fed.tracking_error[late, 0]))) < 0.1 * lag


@pytest.mark.parametrize("controller", ["pid", "ccpm", "hybrid"])
def test_feedforward_refused_outside_force_laws(controller):
    with pytest.raises(rps3.Rps3Error, match="feedforward"):
        rps3.simulate("trajectory2", controller, feedforward=False)


def test_projection_refused_where_it_does_not_apply():
    with pytest.raises(rps3.Rps3Error, match="projection"):
        rps3.simulate("trajectory2", "fc_ccs", projection=False)
