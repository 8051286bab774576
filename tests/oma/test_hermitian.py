"""vbi.oma.hermitian: the compiled Jacobi sweeps against LAPACK (numpy.linalg.eigh)."""
import numpy as np
import pytest

from vbi.oma.hermitian import cross_sums, eigh_stack


def _psd(rng, lines, m, scales):
    X = (rng.standard_normal((lines, m, m + 2)) + 1j * rng.standard_normal((lines, m, m + 2)))
    X *= np.asarray(scales)[None, :, None]
    return X @ X.conj().transpose(0, 2, 1)


@pytest.mark.parametrize("m, scales", [(3, [1.0, 1e-3, 1e-7]), (3, [1.0, 1.0, 1.0]), (1, [2.0]),
                                       (6, [1, 0.5, 1e-2, 1e-4, 1e-6, 1e-8])])
def test_eigenpairs_of_spectral_matrices_agree_with_lapack(m, scales):
    G = _psd(np.random.default_rng(m), 500, m, scales)
    lam, vec = eigh_stack(G)
    ref = np.linalg.eigh(G)[0]
    # small eigenvalues to high relative accuracy (the matrices are positive definite)
    np.testing.assert_allclose(np.sort(lam, axis=1), ref, rtol=1e-9, atol=0)
    top = np.abs(lam).max(axis=1)[:, None]
    assert np.abs(G @ vec - vec * lam[:, None, :]).max(axis=1).__truediv__(top).max() < 1e-14
    np.testing.assert_allclose(vec.conj().transpose(0, 2, 1) @ vec, np.broadcast_to(np.eye(m), G.shape), atol=1e-14)


def test_indefinite_diagonal_and_zero_matrices():
    rng = np.random.default_rng(1)
    H = rng.standard_normal((50, 4, 4)) + 1j * rng.standard_normal((50, 4, 4))
    H = H + H.conj().transpose(0, 2, 1)                       # indefinite Hermitian
    D = np.zeros((2, 4, 4), complex)
    D[0] = np.diag([3.0, -1.0, 0.0, 2.0])
    G = np.concatenate([H, D])
    lam, vec = eigh_stack(G)
    np.testing.assert_allclose(np.sort(lam, axis=1), np.linalg.eigh(G)[0], atol=1e-13)
    assert np.array_equal(vec[-1], np.eye(4)) and np.all(lam[-1] == 0.0)
    assert eigh_stack(np.zeros((0, 3, 3)))[0].shape == (0, 3)


def test_bad_input():
    with pytest.raises(ValueError, match=r"must be \(lines, m, m\)"):
        eigh_stack(np.zeros((4, 3, 2)))
    G = np.eye(3, dtype=complex)[None].repeat(2, axis=0)
    G[1, 0, 1] = G[1, 1, 0] = np.nan
    with pytest.raises(ArithmeticError, match="did not converge"):
        eigh_stack(G)


def test_cross_sums_are_the_segment_sums_exactly_hermitian():
    rng = np.random.default_rng(3)
    X = rng.standard_normal((4, 9, 37)) + 1j * rng.standard_normal((4, 9, 37))
    ref = np.einsum("ikf,jkf->fij", X, X.conj())
    G = cross_sums(X)
    np.testing.assert_allclose(G, ref, rtol=1e-13, atol=1e-13)
    assert np.array_equal(G, G.conj().transpose(0, 2, 1))                     # Hermitian to the bit
    assert np.all(np.diagonal(G, axis1=1, axis2=2).imag == 0.0)
    part = cross_sums(X, 2, 7, 20)                                            # segments 2..6, 20 lines
    np.testing.assert_allclose(part, np.einsum("ikf,jkf->fij", X[:, 2:7, :20], X[:, 2:7, :20].conj()),
                               rtol=1e-13, atol=1e-13)
    # blocks add up to the whole, and strided input (every other line) is accepted
    np.testing.assert_allclose(cross_sums(X, 0, 4) + cross_sums(X, 4, 9), G, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(cross_sums(X[:, :, ::2]), ref[::2], rtol=1e-13, atol=1e-13)
    assert cross_sums(X, 3, 3).shape == (37, 4, 4) and not cross_sums(X, 3, 3).any()
    with pytest.raises(ValueError, match=r"must be \(channels, segments, lines\)"):
        cross_sums(X[0])
