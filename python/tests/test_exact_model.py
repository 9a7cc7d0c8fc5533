import numpy as np
import pytest

import rps3


@pytest.fixture(scope="module")
def exact():
    return rps3.Machine.thesis(model="exact")


def test_full_pose_constraints_and_closed_form(exact, feasible_poses):
    full = exact.full_pose(feasible_poses)
    assert full.shape == (len(feasible_poses), 6)
    np.testing.assert_array_equal(full[:, 2:5], feasible_poses)
    xy = np.hypot(full[:, 0], full[:, 1])
    expected = exact.platform_radius / 2 * (1 - np.cos(feasible_poses[:, 1]) * np.cos(feasible_poses[:, 2]))
    np.testing.assert_allclose(xy, expected, atol=1e-12)
    # Ball joints in their legs' planes.
    b = exact.base_joints
    u = np.cross([0, 0, 1], b)
    u /= np.linalg.norm(u, axis=1)[:, None]
    for i in range(3):
        s = rps3.Machine.platform_points(full, exact.platform_joints[i])
        np.testing.assert_allclose(np.einsum("nj,j->n", s - b[i], u[i]), 0.0, atol=1e-12)
    thesis = rps3.Machine.thesis().full_pose(feasible_poses)
    assert np.all(thesis[:, [0, 1, 5]] == 0)


def test_same_api_shapes_and_inverse(exact, feasible_poses):
    l = exact.inverse_kinematics(feasible_poses, check=False)
    assert l.shape == feasible_poses.shape
    assert exact.jacobian(feasible_poses[0]).shape == (3, 3)
    sol = exact.forward_kinematics(l[:100], check_stroke=False)
    np.testing.assert_allclose(sol.pose, feasible_poses[:100], atol=1e-11)
    # Zero tilt: both models agree exactly.
    flat = [[0.26, 0, 0], [0.29, 0, 0]]
    np.testing.assert_array_equal(exact.inverse_kinematics(flat), rps3.Machine.thesis().inverse_kinematics(flat))


def test_exact_jacobian_matches_finite_differences(exact, feasible_poses):
    h = 1e-6
    for q in feasible_poses[:30]:
        j = exact.jacobian(q)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = h
            fd = (exact.inverse_kinematics(q + dq, check=False) - exact.inverse_kinematics(q - dq, check=False)) / (2 * h)
            np.testing.assert_allclose(j[:, k], fd, atol=1e-8)


def test_closed_loop_with_either_model_and_the_true_tool_point(exact):
    for machine in (rps3.Machine.thesis(), exact):
        run = rps3.simulate("trajectory2", "ccpm", machine=machine, truth="exact")
        assert run.truth == "exact" and run.pose_true.shape == (len(run), 6)
        pts = run.tool_points(0.1)
        assert pts["error"].shape == (len(run), 3)
        ce = run.tool_contour_error(0.1)
        assert (ce >= 0).all() and (ce <= np.linalg.norm(pts["error"], axis=1) + 1e-12).all()
        # The parasitic motion dominates: far above the joint-space contour error.
        assert ce.mean() > 1e-4
    with pytest.raises(ValueError, match="thesis model"):
        rps3.simulate("trajectory2", "fc_ccs", machine=exact)
    with pytest.raises(ValueError, match="model"):
        rps3.Machine.thesis(model="hexapod")


def test_a_calibrated_geometry_is_the_exact_models_and_round_trips(exact, feasible_poses, tmp_path):
    # Axes and offsets are machine parameters: the constraint the exact model
    # solves uses the machine's axes, and the file carries them exactly.
    tilted = np.array(exact.revolute_axes)
    tilted[1] = tilted[1] + [0.0, 0.01, 0.02]
    tilted[1] /= np.linalg.norm(tilted[1])
    offsets = [2e-4, -1e-4, 3e-5]
    built = exact.with_geometry(revolute_axes=tilted, leg_offsets=offsets)
    np.testing.assert_array_equal(built.revolute_axes, tilted)
    np.testing.assert_array_equal(built.leg_offsets, offsets)
    full = built.full_pose(feasible_poses)
    s = rps3.Machine.platform_points(full, built.platform_joints[1])
    np.testing.assert_allclose((s - built.base_joints[1]) @ tilted[1], 0.0, atol=1e-12)
    assert np.max(np.abs(full - exact.full_pose(feasible_poses))) > 1e-6
    path = tmp_path / "built.toml"
    built.to_file(path)
    assert "[calibration]" in path.read_text()
    again = rps3.Machine.from_file(path, model="exact")
    assert again == built
    # The design's machine has no calibration group, and new base joints
    # keep tangent axes tangent.
    assert "[calibration]" not in exact._to_toml()
    moved = exact.with_geometry(base_joints=np.array(exact.base_joints) * 1.1)
    u = np.cross([0, 0, 1], moved.base_joints)
    np.testing.assert_allclose(moved.revolute_axes, u / np.linalg.norm(u, axis=1)[:, None], atol=1e-15)
    with pytest.raises(rps3.ArgumentError, match="revolute axes"):
        exact.with_geometry(revolute_axes=tilted * 2)
    with pytest.raises(rps3.ArgumentError, match="shape"):
        exact.with_geometry(leg_offsets=[0.0, 0.0])


def test_calibrated_machines_reach_the_linuxcnc_modules():
    from rps3 import linuxcnc
    m = rps3.Machine.thesis()
    assert "axes" not in linuxcnc.module_parameters(m)
    built = m.with_geometry(leg_offsets=[1e-4, 0.0, -2e-4])
    p = linuxcnc.module_parameters(built)
    assert [float(x) for x in p["offsets"].split(",")] == [1e-4, 0.0, -2e-4]
    np.testing.assert_array_equal(np.array([float(x) for x in p["axes"].split(",")]).reshape(3, 3),
                                  built.revolute_axes)
    # Joints home at the readings: the lengths less the offsets.
    np.testing.assert_allclose(linuxcnc.home_lengths_mm(built),
                               linuxcnc.home_lengths_mm(m) - np.array([1e-4, 0.0, -2e-4]) * 1e3, atol=1e-12)
