"""Properties of the generalized-alpha scheme and the band kernel."""
import numpy as np
import pytest

from vbi import banded, beam, integration, kernel_data
from vbi.parameters import paper


def test_numerical_frequency_is_the_trapezoidal_phase_error():
    f = np.array([3.9, 14.95, 31.61, 74.9])
    for am in (0.5, 0.2, 0.0):          # alpha_m = alpha_f: gamma = 1/2, beta = 1/4
        np.testing.assert_allclose(integration.numerical_frequency(f, 0.002, am, am),
                                   np.arctan(np.pi * f * 0.002) / (np.pi * 0.002), rtol=1e-12)
    # vanishes with dt, and dissipative choices shift differently but still converge
    assert integration.numerical_frequency(31.61, 1e-6)[0] == pytest.approx(31.61, rel=1e-7)
    assert integration.numerical_frequency(31.61, 1e-5, 0.3, 0.4)[0] == pytest.approx(31.61, rel=1e-6)


def _random_block_tridiagonal(rng, nodes, dominant=10.0):
    A = np.zeros((2 * nodes, 2 * nodes))
    for k in range(nodes):
        for j in range(max(0, k - 1), min(nodes, k + 2)):
            A[2 * k:2 * k + 2, 2 * j:2 * j + 2] = rng.normal(size=(2, 2))
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] += dominant * np.eye(2)
    return A


@pytest.mark.parametrize("nodes", [2, 3, 4, 5, 6, 7, 8, 30, 61])
def test_twisted_block_factor_solves_like_dense(nodes):
    # odd and even node counts: the bottom side has one node more than the top, or the same
    rng = np.random.default_rng(100 + nodes)
    A = _random_block_tridiagonal(rng, nodes)
    B = beam.to_band(A)
    B0 = B.copy()
    f = banded.block_factor(B)
    assert np.array_equal(B, B0)                       # the band is not modified
    assert not f[0, 0].any() and not f[-1, 0].any()    # no multiplier at the ends
    b = rng.normal(size=2 * nodes)
    x = b.copy()
    integration.block_solve(f, x)
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
    G = banded.inverse_columns(f)                      # the columns of the inverse
    np.testing.assert_allclose(A @ G.T, np.eye(2 * nodes), rtol=0, atol=1e-12)


def test_block_factor_refuses_what_it_cannot_factor():
    with pytest.raises(ValueError, match="n even"):
        banded.block_factor(np.ones((5, 7)))
    A = _random_block_tridiagonal(np.random.default_rng(0), 4)
    A[0, 3] = 1.0                                      # w_0 coupled to theta_1: fine
    banded.block_factor(beam.to_band(A))
    A[2, 7] = 0.0
    A[3, 6] = 1.0                                      # theta_1 coupled to w_3: not block-tridiagonal
    with pytest.raises(ValueError, match="block-tridiagonal"):
        banded.block_factor(beam.to_band(A))


def _dense(B):
    n = B.shape[0]
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - 3), min(n, i + 4)):
            A[i, j] = B[i, 3 + j - i]
    return A


def _supports_as_identity(A, fixed):
    """The supported DOFs' rows and columns of a dense matrix replaced by identity ones, in place."""
    A[fixed, :] = 0.0
    A[:, fixed] = 0.0
    A[fixed, fixed] = 1.0


def _beam_step_matrix(bridge, scheme, fixed):
    """The beam's part of the step matrix, assembled densely: g0 M + g1 (a0 M + a1 K) + g2 K,
    the supports as identity rows."""
    M, K = beam.assemble(bridge)
    a0, a1 = beam.rayleigh_coefficients(bridge)
    S = (scheme.mass_coefficient * M + scheme.damping_coefficient * (a0 * M + a1 * K)
         + scheme.stiffness_coefficient * K)
    _supports_as_identity(S, fixed)
    return S


def test_block_factor_of_the_paper_effective_matrix_solves_like_dense():
    # the kernel's step matrix (beam, parked cars, supports), and the columns of its inverse
    from vbi import simulation
    params = paper()
    model = simulation.build_model(params, None)
    br, scheme = model.bridge, model.scheme
    band = beam.to_band(_beam_step_matrix(params.bridge, scheme, br.fixed_dofs))
    kernel_data.add_parked_blocks(band, model.parked, scheme)
    A = _dense(band)
    n = A.shape[0]
    b = np.random.default_rng(3).normal(size=n)
    b[br.fixed_dofs] = 0.0
    x = b.copy()
    integration.block_solve(br.effective_blocks, x)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-11, atol=1e-14 * np.abs(x).max())
    assert np.all(x[br.fixed_dofs] == 0.0)
    np.testing.assert_allclose(br.effective_inverse, np.linalg.inv(A).T, rtol=1e-10,
                               atol=1e-12 * np.abs(br.effective_inverse).max())


def test_twisted_block_factor_of_the_paper_stiffness():
    # the beam's stiffness with the supports as identity rows: SPD, entries ~1e11 N/m
    bridge = paper().bridge
    _, K = beam.assemble(bridge)
    _supports_as_identity(K, beam.fixed_dofs(bridge.n_elements))
    f = banded.block_factor(beam.to_band(K))
    b = np.random.default_rng(0).normal(size=K.shape[0])
    x = b.copy()
    integration.block_solve(f, x)
    np.testing.assert_allclose(x, np.linalg.solve(K, b), rtol=1e-9, atol=0)


def test_step_solve_with_vehicles_on_the_bridge_matches_the_assembled_matrix():
    # the kernel solves (S0 + sum_a {N_a}{u_a}^T) x = r from the factor of S0 and the
    # columns of its inverse (Woodbury); assemble that matrix densely and compare
    from vbi import simulation
    params = paper(roughness__iso_class="none")
    model = simulation.build_model(params, None)
    br, scheme = model.bridge, model.scheme
    # the constant part assembled again, densely: beam, supports, parked vehicles' blocks
    S0 = _beam_step_matrix(params.bridge, scheme, br.fixed_dofs)
    n = S0.shape[0]
    for ip, e in enumerate(model.parked.element):
        N, dN, d2N = model.parked.shape[ip], model.parked.shape_slope[ip], model.parked.shape_curvature[ip]
        z, u = np.empty(4), np.empty(4)
        integration.vehicle_block(N, dN, d2N, 0.0, 1500.0, 20e3, 3e3, 50.0, scheme, z, u)   # Table 3
        S0[2 * e:2 * e + 4, 2 * e:2 * e + 4] += np.outer(N, u)
    vehicles = [(0.1, 25.0, 1500.0, 3e4, 4e3, 50.0), (13.3, 18.0, 15000.0, 4e5, 8e3, 100.0),
                (13.9, 30.0, 2500.0, 2e4, 2e3, 50.0), (29.95, 20.0, 8000.0, 2.5e5, 6e3, 100.0)]
    m = len(vehicles)
    me, on = np.empty(m, np.int64), np.arange(m)
    mN, mu = np.empty((m, 4)), np.empty((m, 4))
    S = S0.copy()
    for a, (x, eta, mv, kv, cv, mw) in enumerate(vehicles):
        dN, d2N, z = np.empty(4), np.empty(4), np.empty(4)
        me[a] = integration.contact(x, br.length, br.n_elements, mN[a], dN, d2N, br.contact_phi)
        integration.vehicle_block(mN[a], dN, d2N, eta, mv, kv, cv, mw, scheme, z, mu[a])
        b0 = 2 * me[a]
        S[b0:b0 + 4, b0:b0 + 4] += np.outer(mN[a], mu[a])
    r = np.random.default_rng(1).normal(size=n)
    r[br.fixed_dofs] = 0.0
    x = r.copy()
    integration.block_solve(br.effective_blocks, x)
    integration._woodbury(m, on, me, mN, mu, br.effective_inverse, x, np.empty((m, m + 1)))
    np.testing.assert_allclose(x, np.linalg.solve(S, r), rtol=1e-10, atol=1e-12 * np.abs(x).max())
    assert np.all(x[br.fixed_dofs] == 0.0)
