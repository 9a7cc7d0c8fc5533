import numpy as np
import pytest

import rps3


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_raise_rps3error(machine, value):
    bad = [0.27, value, 0.0]
    with pytest.raises(rps3.Rps3Error, match="non-finite"):
        machine.inverse_kinematics(bad)
    with pytest.raises(rps3.Rps3Error, match="non-finite"):
        machine.jacobian(bad)
    with pytest.raises(rps3.Rps3Error, match="non-finite"):
        machine.forward_kinematics([0.28, value, 0.28])
    with pytest.raises(rps3.Rps3Error, match="non-finite"):
        machine.inverse_dynamics([0.27, 0, 0], bad, [0, 0, 0])
    with pytest.raises(rps3.Rps3Error, match="non-finite"):
        machine.workspace([0.0, value], [0.0])


@pytest.mark.parametrize("shape", [(2,), (4,), (3, 2), (2, 3, 3), ()])
def test_wrong_shapes_raise_valueerror(machine, shape):
    x = np.full(shape, 0.27)
    with pytest.raises(ValueError, match="shape"):
        machine.inverse_kinematics(x)
    with pytest.raises(ValueError, match="shape"):
        machine.forward_kinematics(x)


@pytest.mark.parametrize("bad", ["0.27", [["a", "b", "c"]], [0.27 + 1j, 0, 0], [True, False, True], [object(), 1, 2]])
def test_wrong_dtypes_raise_typeerror(machine, bad):
    with pytest.raises(TypeError):
        machine.inverse_kinematics(bad)


def test_limits_name_the_leg_or_coordinate(machine):
    with pytest.raises(rps3.LimitError, match="z") as e:
        machine.inverse_kinematics([[0.27, 0, 0], [0.32, 0, 0]])
    assert "pose 1" in str(e.value)
    with pytest.raises(rps3.LimitError, match="leg [123]"):
        machine.inverse_kinematics([0.25, 0.3, 0.0])
    with pytest.raises(rps3.LimitError, match="leg 2"):
        machine.forward_kinematics([0.28, 0.33, 0.28])
    assert issubclass(rps3.LimitError, rps3.Rps3Error) and issubclass(rps3.Rps3Error, ValueError)
    np.testing.assert_allclose(machine.inverse_kinematics([0.25, 0.3, 0.0], check=False).shape, (3,))


def test_convergence_and_singular_errors(machine):
    lengths = machine.inverse_kinematics([0.28, 0.15, -0.15])
    with pytest.raises(rps3.ConvergenceError):
        machine.forward_kinematics(lengths, max_iter=1)
    with pytest.raises((rps3.ConvergenceError, rps3.SingularError)):
        machine.forward_kinematics(lengths, guess=[0.02, 1.5, -1.5])
    # A point platform is singular everywhere: refused when built, with the field named.
    with pytest.raises(rps3.Rps3Error, match="platform joints"):
        rps3.Machine(platform_radius=1e-12)
    with pytest.raises(rps3.Rps3Error):
        machine.forward_kinematics(lengths, tol=-1.0)
    with pytest.raises(ValueError, match="method"):
        machine.inverse_dynamics([0.27, 0, 0], [0, 0, 0], [0, 0, 0], method="lagrange")
