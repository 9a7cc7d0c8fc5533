import numpy as np
import pytest

import rps3


@pytest.fixture(scope="module")
def states(feasible_poses):
    rng = np.random.default_rng(1)
    n = len(feasible_poses)
    qd = rng.uniform(-1, 1, (n, 3)) * [0.05, 1.0, 1.0]
    qdd = rng.uniform(-1, 1, (n, 3)) * [1.0, 10.0, 10.0]
    return feasible_poses, qd, qdd


def test_both_formulations_agree(machine, states):
    q, qd, qdd = states
    vw = machine.inverse_dynamics(q, qd, qdd, method="virtual_work")
    ne = machine.inverse_dynamics(q, qd, qdd, method="newton_euler")
    assert vw.shape == q.shape
    np.testing.assert_allclose(ne, vw, rtol=1e-9, atol=1e-9)
    wrench = np.array([5.0, -3.0, 20.0, 0.4, -0.2, 0.1])
    np.testing.assert_allclose(
        machine.inverse_dynamics(q, qd, qdd, "newton_euler", wrench),
        machine.inverse_dynamics(q, qd, qdd, "virtual_work", wrench), rtol=1e-9, atol=1e-9)
    single = machine.inverse_dynamics(q[0], qd[0], qdd[0])
    np.testing.assert_array_equal(single, vw[0])


def test_forward_dynamics_inverts_inverse_dynamics(machine, states):
    q, qd, qdd = states
    f = machine.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(machine.forward_dynamics(q, qd, f), qdd, rtol=1e-8, atol=1e-8)


def test_power_equals_rate_of_change_of_energy(machine):
    t = np.linspace(0.1, 2.0, 40)
    h = 1e-5

    def motion(t):
        q = np.column_stack([0.275 + 0.01 * np.sin(2 * t), 0.2 * np.sin(3 * t), 0.15 * np.cos(5 * t)])
        qd = np.column_stack([0.02 * np.cos(2 * t), 0.6 * np.cos(3 * t), -0.75 * np.sin(5 * t)])
        qdd = np.column_stack([-0.04 * np.sin(2 * t), -1.8 * np.sin(3 * t), -3.75 * np.cos(5 * t)])
        return q, qd, qdd

    q, qd, qdd = motion(t)
    f = machine.inverse_dynamics(q, qd, qdd)
    power = np.sum(f * np.einsum("nij,nj->ni", machine.jacobian(q), qd), axis=1)
    e = lambda tt: machine.energy(*motion(tt)[:2]).sum(axis=1)
    de = (e(t + h) - e(t - h)) / (2 * h)
    np.testing.assert_allclose(power, de, rtol=1e-6, atol=1e-6)


def test_dynamic_model_matrices(machine):
    q, qd = np.array([0.27, 0.1, -0.05]), np.array([0.01, 0.3, 0.2])
    d = machine.dynamic_model(q, qd)
    assert set(d) >= {"A", "B", "G", "C", "D", "E", "jacobian"}
    c = d["C"]
    np.testing.assert_allclose(c, c.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(c) > 0)
    # Statics: legs hold gravity, (dl/dq)^T f = E.
    f = machine.inverse_dynamics(q, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(d["jacobian"].T @ f, d["E"], rtol=1e-10)
