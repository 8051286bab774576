"""Properties of the generalized-alpha scheme and the band kernel."""
import numpy as np
import pytest

from vbi import integration


def test_numerical_frequency_is_the_trapezoidal_phase_error():
    f = np.array([3.9, 14.95, 31.61, 74.9])
    for am in (0.5, 0.2, 0.0):          # alpha_m = alpha_f: gamma = 1/2, beta = 1/4
        np.testing.assert_allclose(integration.numerical_frequency(f, 0.002, am, am),
                                   np.arctan(np.pi * f * 0.002) / (np.pi * 0.002), rtol=1e-12)
    # vanishes with dt, and dissipative choices shift differently but still converge
    assert integration.numerical_frequency(31.61, 1e-6)[0] == pytest.approx(31.61, rel=1e-7)
    assert integration.numerical_frequency(31.61, 1e-5, 0.3, 0.4)[0] == pytest.approx(31.61, rel=1e-6)


def test_band_lu_solve_matches_dense():
    rng = np.random.default_rng(3)
    n = 20
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - 3), min(n, i + 4)):
            A[i, j] = rng.normal()
        A[i, i] += 10.0                 # diagonally dominant: no pivoting needed
    B = np.zeros((n, 7))
    for i in range(n):
        for j in range(max(0, i - 3), min(n, i + 4)):
            B[i, 3 + j - i] = A[i, j]
    b = rng.normal(size=n)
    integration.band_lu(B, 0)
    x = b.copy()
    integration.band_solve(B, x)
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-12)
    xp = np.concatenate([np.zeros(3), b, np.zeros(3)])
    integration.band_solve_padded(B, xp)
    np.testing.assert_allclose(xp[3:-3], x, rtol=0, atol=1e-14)
