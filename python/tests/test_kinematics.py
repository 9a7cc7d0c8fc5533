import numpy as np
import pytest

import rps3


def test_thesis_forward_kinematics_example(machine):
    q = [0.270, np.pi / 18, np.pi / 20]
    lengths = machine.inverse_kinematics(q)
    assert lengths.shape == (3,)
    np.testing.assert_allclose(lengths * 1e3, [256.28, 268.60, 297.07], atol=0.005)
    sol = machine.forward_kinematics(lengths, guess=[0.280, np.pi / 22, np.pi / 22])
    assert isinstance(sol, rps3.ForwardSolution)
    assert sol.iterations <= 4
    np.testing.assert_allclose(sol.pose, q, atol=1e-12)


def test_vectorized_ik_equals_loop_of_single_calls(machine, feasible_poses):
    many = machine.inverse_kinematics(feasible_poses)
    assert many.shape == feasible_poses.shape
    loop = np.array([machine.inverse_kinematics(q) for q in feasible_poses])
    np.testing.assert_array_equal(many, loop)
    jac = machine.jacobian(feasible_poses[:20])
    assert jac.shape == (20, 3, 3)
    np.testing.assert_array_equal(jac[3], machine.jacobian(feasible_poses[3]))


def test_fk_inverts_ik_over_the_workspace(machine, feasible_poses):
    lengths = machine.inverse_kinematics(feasible_poses)
    cold = [machine.forward_kinematics(l).pose for l in lengths]
    np.testing.assert_allclose(np.array(cold), feasible_poses, atol=1e-11)
    # A sampled path solved in order with warm starts.
    t = rps3.trajectory("trajectory2")
    q = t.sample(t.times(0.01)).q
    sol = machine.forward_kinematics(machine.inverse_kinematics(q), guess=q[0])
    np.testing.assert_allclose(sol.pose, q, atol=1e-12)
    assert sol.iterations.max() <= 3
    # One start per row: each row solved from its own, as single calls are.
    guesses = feasible_poses[:30] + 0.01
    rows = machine.forward_kinematics(lengths[:30], guess=guesses)
    single = [machine.forward_kinematics(l, guess=g) for l, g in zip(lengths[:30], guesses)]
    np.testing.assert_array_equal(rows.pose, [s.pose for s in single])
    np.testing.assert_array_equal(rows.iterations, [s.iterations for s in single])
    with pytest.raises(rps3.ArgumentError, match="guess"):
        machine.forward_kinematics(lengths[:30], guess=guesses[:29])


def test_jacobian_is_the_derivative_of_ik(machine, feasible_poses):
    h = 1e-6
    for q in feasible_poses[:50]:
        j = machine.jacobian(q)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = h
            fd = (machine.inverse_kinematics(q + dq, check=False) - machine.inverse_kinematics(q - dq, check=False)) / (2 * h)
            np.testing.assert_allclose(j[:, k], fd, atol=1e-8)


def test_workspace_shape_and_nan_outside(machine):
    alphas = np.linspace(-0.5, 0.5, 11)
    betas = np.linspace(-0.3, 0.3, 7)
    zmin, zmax = machine.workspace(alphas, betas)
    assert zmin.shape == zmax.shape == (11, 7)
    assert np.isnan(zmin[0]).all() and np.isnan(zmax[-1]).all()  # |alpha| = 0.5 is outside the TOW
    inside = np.isfinite(zmin)
    assert (zmin[inside] <= zmax[inside]).all()
    # The bounds are reachable: IK is inside the stroke there.
    i, j = np.argwhere(inside)[0]
    for z in (zmin[i, j], zmax[i, j]):
        l = machine.inverse_kinematics([z, alphas[i], betas[j]], check=False)
        assert (l >= 0.25 - 1e-9).all() and (l <= 0.315 + 1e-9).all()


def test_machine_parameters_and_overrides():
    m = rps3.Machine(platform_mass=2.0, stroke=(0.24, 0.32))
    assert m.platform_mass == 2.0 and m.stroke == (0.24, 0.32)
    t = rps3.Machine.thesis()
    assert t.base_radius == pytest.approx(0.150) and t.platform_radius == pytest.approx(0.105)
    assert t.joint_angles == pytest.approx((-90.0, 30.0, 150.0))
    assert t.upper_com == 0.045 and t.lower_com == 0.110 and t.gravity == 9.8
    with pytest.raises(AttributeError):
        t.platform_mass = 3.0
    with pytest.raises(ValueError, match="platform_mass"):
        rps3.Machine(platform_mass=-1.0)
    with pytest.raises(ValueError, match="stroke"):
        rps3.Machine(stroke=(0.3, 0.2))
