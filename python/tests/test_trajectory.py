import numpy as np
import pytest

import rps3


def test_the_ten_thesis_trajectories():
    assert len(rps3.TRAJECTORIES) == 10
    for name in rps3.TRAJECTORIES:
        t = rps3.trajectory(name)
        assert t.name == name and t.duration > 0
        times = t.times(0.01)
        s = t.sample(times)
        assert s.q.shape == s.qd.shape == s.qdd.shape == (len(times), 3)
        # Velocities are derivatives of the poses (away from the corner's kink).
        mid = times[(times > 0.05) & (times < t.duration - 0.05) & (np.abs(times - 3.5) > 0.05)]
        h = 1e-6
        fd = (t.sample(mid + h).q - t.sample(mid - h).q) / (2 * h)
        np.testing.assert_allclose(fd, t.sample(mid).qd, atol=1e-7)
    assert rps3.trajectory("validation").duration == 14.0
    single = rps3.trajectory("trajectory2").sample(1.0)
    assert single.q.shape == (3,)


def test_trajectory3_is_reported_infeasible_near_the_start(machine):
    v = rps3.trajectory("trajectory3").check(machine)
    assert isinstance(v, rps3.Violation)
    assert v.kind == "stroke" and v.leg in (1, 2, 3) and v.bound == "minimum" and v.time < 0.5
    assert "leg" in v.message
    for name in ("trajectory2", "trajectory4", "corner", "spiral", "validation"):
        assert rps3.trajectory(name).check(machine) is None, name


def test_from_samples_and_waypoints():
    t = np.linspace(0, 2, 41)
    q = np.column_stack([0.27 + 0.002 * t, 0.1 * np.sin(t), 0.05 * t])
    tr = rps3.Trajectory.from_samples(t, q)
    assert tr.duration == pytest.approx(2.0)
    np.testing.assert_allclose(tr.sample(t).q, q, atol=1e-15)
    qd = np.column_stack([0.002 + 0 * t, 0.1 * np.cos(t), 0.05 + 0 * t])
    exact = rps3.Trajectory.from_samples(t, q, qd, np.zeros_like(q))
    np.testing.assert_allclose(exact.sample(0.73).q, [0.27 + 0.002 * 0.73, 0.1 * np.sin(0.73), 0.0365], atol=1e-6)
    pts = [[0.27, -0.2, 0.0], [0.27, 0.0, 0.2], [0.27, 0.2, 0.0]]
    w = rps3.Trajectory.from_waypoints(pts, feed=[0.01, 0.1, 0.1])
    assert w.duration == pytest.approx(4.0)
    np.testing.assert_allclose(w.sample(1.0).qd, [0, 0.1, 0.1], atol=1e-12)
    run = rps3.simulate(w, "ccs", preset="trajectory2")
    assert len(run) == 401 and run.fault is None


@pytest.mark.parametrize("bad, exc", [
    (dict(t=[0.0], q=[[0.27, 0, 0]]), rps3.Rps3Error),
    (dict(t=[0.0, 1.0, 1.0], q=[[0.27, 0, 0]] * 3), rps3.Rps3Error),
    (dict(t=[0.0, np.nan], q=[[0.27, 0, 0]] * 2), rps3.Rps3Error),
    (dict(t=[0.0, 1.0], q=[[0.27, 0]] * 2), ValueError),
    (dict(t=[0.0, 1.0], q=[["a", "b", "c"]] * 2), TypeError),
])
def test_bad_samples_are_rejected(bad, exc):
    with pytest.raises(exc):
        rps3.Trajectory.from_samples(**bad)


def test_bad_waypoints_and_names():
    with pytest.raises(rps3.Rps3Error):
        rps3.Trajectory.from_waypoints([[0.27, 0, 0]], feed=0.1)
    with pytest.raises(rps3.Rps3Error):
        rps3.Trajectory.from_waypoints([[0.27, 0, 0], [0.27, 0.1, 0]], feed=[0.1, 0.0, 0.1])
    with pytest.raises(ValueError, match="unknown trajectory"):
        rps3.trajectory("trajectory9")
    with pytest.raises(TypeError):
        rps3.trajectory(3)
