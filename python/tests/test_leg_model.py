import numpy as np
import pytest
from scipy import signal

from rps3 import _rps3


@pytest.mark.parametrize("dt", [0.01, 0.001, 0.05])
def test_zoh_discretization_equals_scipy(dt):
    num = np.array([0.1479, 3.161, 297.8]) * 1e-3  # (3.26), output in m
    den = [1.0, 18.79, 1142.0, 651.2]
    a, b, c, d = signal.tf2ss(num, den)
    ad_ref, bd_ref, cd_ref, dd_ref, _ = signal.cont2discrete((a, b, c, d), dt, method="zoh")
    ad, bd, cd = _rps3._leg_model_zoh(dt)
    # Different state coordinates: compare the input-output behaviour.
    def impulse(A, B, C, n=200):
        x = np.zeros(A.shape[0])
        out = []
        for k in range(n):
            out.append(C @ x)
            x = A @ x + B * (1.0 if k == 0 else 0.0)
        return np.array(out)
    ours = impulse(ad, bd, cd)
    ref = impulse(ad_ref, bd_ref.ravel(), cd_ref.ravel())
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ad)), np.sort_complex(np.linalg.eigvals(ad_ref)), rtol=1e-10)
