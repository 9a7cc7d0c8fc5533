"""The C ABI (crates/rps3-ffi, include/rps3.h) from a C host: a program
compiled against the header and linked with the no_std static library
agrees with rps3's Python API, reports errors as codes, and its controller
cycle closes a loop on the leg model."""

import numpy as np
import pytest

import rps3


def poses(machine, n=200, seed=7):
    rng = np.random.default_rng(seed)
    lo = np.array([machine.z_range[0], -0.3, -0.3])
    hi = np.array([machine.z_range[1], 0.3, 0.3])
    q = rng.uniform(lo, hi, size=(4 * n, 3))
    inside = [p for p in q if _inside(machine, p)]
    return np.array(inside[:n])


def _inside(machine, q):
    try:
        machine.inverse_kinematics(q)
        return True
    except rps3.Rps3Error:
        return False


@pytest.mark.parametrize("model", ["thesis", "exact"])
def test_c_host_kinematics_agree_with_python(c_host, model):
    m = rps3.Machine.thesis(model=model)
    q = poses(m)
    code = {"thesis": 0, "exact": 1}[model]
    rows = c_host([f"pose {code} {float(z)!r} {float(a)!r} {float(b)!r}" for z, a, b in q])
    got = np.array([[float(x) for x in r.split()] for r in rows])
    assert np.all(got[:, 0] == 0) and np.all(got[:, 4] == 0) and np.all(got[:, 9] == 0)
    legs = m.inverse_kinematics(q)
    assert np.max(np.abs(got[:, 1:4] - legs)) * 1e3 < 1e-9  # mm
    # Forward kinematics of those lengths from the home pose returns the pose.
    assert np.max(np.abs(got[:, 6:9] - q)) < 1e-11
    assert np.all(got[:, 5] >= 1)
    j = m.jacobian(q)
    assert np.max(np.abs(got[:, 10:19].reshape(-1, 3, 3) - j)) < 1e-12


def test_c_host_errors_are_codes_not_poses(c_host):
    rows = c_host([
        "fk 0.25 0.25 0.60 0.278 0 0",     # no pose has these lengths
        "fk 0.27 0.27 0.27 1e-12 0 0",     # a guess in the base plane: singular
        "fk nan 0.27 0.27 0.278 0 0",      # not a number
    ])
    status = [int(r.split()[0]) for r in rows]
    assert status[0] in (-2, -3, -4)          # limit, singular or not converged
    assert status[1] == -3 and "singular" in rows[1]
    assert status[2] == -1
    for r in rows:
        assert r.split()[-3:] == ["0", "0", "0"]  # never a pose on error


def test_c_host_controller_cycle_closes_the_loop(c_host):
    m = rps3.Machine.thesis()
    home = m.home_pose()
    target = home + np.array([1e-3, 0.0, 0.0])
    row = c_host(["cycle"])[0].split()
    assert row[:3] == ["1", "1", "0"], row
    legs = np.array([float(x) for x in row[3:]])
    want = m.inverse_kinematics(target)
    start = m.inverse_kinematics(home)
    # The integral action brings each leg to the target within 1 % of the 1 mm step.
    assert np.all(np.abs(legs - want) < 0.01 * np.abs(want - start))
