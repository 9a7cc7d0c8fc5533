"""Random arrays and parameters thrown at every public function: an error is
fine if it is one of the documented ones; a crash, hang or non-finite success
is not."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import rps3

# rps3's own errors (ValueErrors) and TypeError for a wrong type: a bare
# ValueError or OverflowError from deeper down is a bug the test reports.
DOCUMENTED = (rps3.Rps3Error, TypeError)
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
arrays = hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=3, max_side=5), elements=floats)
near = hnp.arrays(np.float64, st.sampled_from([(3,), (4, 3)]),
                  elements=st.floats(-0.5, 0.5, allow_nan=False) | st.sampled_from([0.27, 0.28, np.nan]))
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
M = rps3.Machine.thesis()


def _finite_or_raises(fn, *args, **kw):
    try:
        out = fn(*args, **kw)
    except DOCUMENTED:
        return
    for v in (out if isinstance(out, tuple) else (out,)):
        if isinstance(v, rps3.ForwardSolution):
            v = v.pose
        assert np.isfinite(np.asarray(v, dtype=float)).all()


@SETTINGS
@given(q=arrays | near, check=st.booleans())
def test_kinematics(q, check):
    _finite_or_raises(M.inverse_kinematics, q, check=check)
    _finite_or_raises(M.jacobian, q)
    _finite_or_raises(M.forward_kinematics, q)


@SETTINGS
@given(q=near, qd=near, qdd=near, method=st.sampled_from(["virtual_work", "newton_euler", "x"]))
def test_dynamics(q, qd, qdd, method):
    _finite_or_raises(M.inverse_dynamics, q, qd, qdd, method=method)
    _finite_or_raises(M.forward_dynamics, q, qd, qdd)


@SETTINGS
@given(a=arrays, b=arrays)
def test_workspace(a, b):
    try:
        zmin, zmax = M.workspace(a, b)
    except DOCUMENTED:
        return
    assert (np.isnan(zmin) == np.isnan(zmax)).all()


@SETTINGS
@given(t=arrays, name=st.sampled_from(rps3.TRAJECTORIES))
def test_trajectory_sampling(t, name):
    _finite_or_raises(rps3.trajectory(name).sample, t)


@settings(max_examples=40, deadline=None)
@given(
    controller=st.sampled_from(rps3.CONTROLLERS),
    dt=st.floats(-0.1, 0.2) | st.sampled_from([np.nan, 0.0, 1e-5]),
    kp=st.floats(-1e6, 1e7) | st.sampled_from([np.nan, np.inf]),
    delay=st.integers(-1, 20),
)
def test_simulate(controller, dt, kp, delay):
    try:
        run = rps3.simulate("fast_circle", controller, dt=dt, gains={"kp": kp}, delay=delay)
    except DOCUMENTED:
        return
    for name, arr in run.arrays().items():
        assert np.isfinite(np.asarray(arr, dtype=float)).all(), name
