"""Stacks of small Hermitian matrices (one per frequency line), compiled: built from segment
spectra (:func:`cross_sums`) and eigen-decomposed (:func:`eigh_stack`).

``cross_sums`` forms ``sum_k X_i X_j^*`` over Welch segments for ``i <= j`` only, line by line
in contiguous runs over the real and imaginary parts (5x faster than numpy's ``einsum``, which
builds a conjugated copy of all spectra and multiplies each line's ``m x K`` block by BLAS).

The FDD decomposes one ``m x m`` spectral density matrix per line (``m`` = 3 sensors here,
4000-25000 lines per spectrum).  ``numpy.linalg.eigh`` on such a stack calls LAPACK once per
matrix, and the call, not the arithmetic, dominates (~2.4 us per 3 x 3 matrix); this cyclic
Jacobi method runs the whole stack in one compiled loop.

Each rotation zeroes one off-diagonal entry ``a_pq = g e^{i phi}``: a phase factor on column
``q`` makes it real, then the real rotation of Rutishauser's formulas (Golub & Van Loan 2013,
Section 8.5) with ``tau = (a_qq - a_pp) / 2g``, ``t = sign(tau) / (|tau| + sqrt(1 + tau^2))``,
``c = 1 / sqrt(1 + t^2)``, ``s = t c``.  An entry is rotated only while
``|a_pq| > eps sqrt(|a_pp a_qq|)`` (Demmel & Veselic 1992): the sweeps stop when none is, which
gives a positive semi-definite matrix its small eigenvalues to high *relative* accuracy, as good
as LAPACK's for the ``s2, s3`` of a spectrum that a strong mode dominates.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_EPS = np.finfo(float).eps
_MAX_SWEEPS = 60


@njit(cache=True, nogil=True, error_model="numpy")
def _jacobi(A, V):
    """Diagonalise the Hermitian ``A`` (m x m, overwritten) into ``V^H A V``; ``V`` gets the
    eigenvectors (columns).  Returns the number of sweeps."""
    m = A.shape[0]
    for i in range(m):
        for j in range(m):
            V[i, j] = 1.0 if i == j else 0.0
    for sweep in range(_MAX_SWEEPS):
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                apq = A[p, q]
                g = abs(apq)
                app, aqq = A[p, p].real, A[q, q].real
                if g == 0.0 or g <= _EPS * np.sqrt(abs(app * aqq)):
                    continue
                rotated = True
                e = apq / g                           # e^{i phi}
                tau = (aqq - app) / (2.0 * g)
                t = 1.0 / (abs(tau) + np.sqrt(1.0 + tau * tau))
                if tau < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(1.0 + t * t)
                s = t * c
                ec = e.conjugate()
                for r in range(m):                    # columns p, q: A <- A D J
                    x, y = A[r, p], A[r, q] * ec
                    A[r, p], A[r, q] = c * x - s * y, s * x + c * y
                for r in range(m):                    # rows p, q: A <- J^T D^H A
                    x, y = A[p, r], A[q, r] * e
                    A[p, r], A[q, r] = c * x - s * y, s * x + c * y
                A[p, q] = A[q, p] = 0.0
                A[p, p], A[q, q] = A[p, p].real, A[q, q].real
                for r in range(m):
                    x, y = V[r, p], V[r, q] * ec
                    V[r, p], V[r, q] = c * x - s * y, s * x + c * y
        if not rotated:
            return sweep + 1
    return _MAX_SWEEPS


@njit(cache=True, nogil=True, error_model="numpy")
def _eigh_stack(G, lam, vec):
    A = np.empty(G.shape[1:], np.complex128)
    worst = 0
    m = A.shape[0]
    for k in range(G.shape[0]):
        for i in range(m):          # element loops, not A[:, :] = G[k]: a slice copy compiles
            for j in range(m):      # numba's shape-mismatch error path (~5 s per cold cache)
                A[i, j] = G[k, i, j]
        n = _jacobi(A, vec[k])
        worst = max(worst, n)
        for i in range(A.shape[0]):
            lam[k, i] = A[i, i].real
    return worst


def eigh_stack(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of every Hermitian matrix of a stack.

    Parameters
    ----------
    G : ndarray, shape (lines, m, m)
        Hermitian at every line (only these are supported: nothing checks it).

    Returns
    -------
    lam : ndarray, shape (lines, m)
        Real eigenvalues, in no particular order.
    vec : ndarray, shape (lines, m, m), complex
        Unit eigenvectors, ``vec[k][:, i]`` for ``lam[k, i]`` (any unit phase).
    """
    G = np.ascontiguousarray(G, dtype=np.complex128)
    if G.ndim != 3 or G.shape[1] != G.shape[2]:
        raise ValueError(f"G: shape {G.shape}, must be (lines, m, m)")
    lam = np.empty(G.shape[:2])
    vec = np.empty(G.shape, np.complex128)
    if G.shape[0]:
        if _eigh_stack(G, lam, vec) >= _MAX_SWEEPS:
            raise ArithmeticError("Jacobi eigen-decomposition did not converge (non-finite input?)")
    return lam, vec


@njit(cache=True, nogil=True, error_model="numpy")
def _cross_sums(Xv, k0, k1, top, out):
    m = Xv.shape[0]
    Gr, Gi = np.zeros((m, m, top)), np.zeros((m, m, top))
    R, I = np.empty((m, top)), np.empty((m, top))
    for k in range(k0, k1):
        for i in range(m):              # this segment's spectra as real and imaginary planes
            a = Xv[i, k]
            for f in range(top):
                R[i, f], I[i, f] = a[2 * f], a[2 * f + 1]
        for i in range(m):
            for j in range(i, m):
                gr, gi, ri, ii, rj, ij = Gr[i, j], Gi[i, j], R[i], I[i], R[j], I[j]
                for f in range(top):
                    gr[f] += ri[f] * rj[f] + ii[f] * ij[f]
                    gi[f] += ii[f] * rj[f] - ri[f] * ij[f]
    for i in range(m):
        for j in range(i, m):
            for f in range(top):
                out[f, i, j] = complex(Gr[i, j, f], Gi[i, j, f])
                out[f, j, i] = complex(Gr[i, j, f], -Gi[i, j, f])


def cross_sums(X: np.ndarray, k0: int = 0, k1: int | None = None, top: int | None = None) -> np.ndarray:
    """``G[f, i, j] = sum_{k0 <= k < k1} X[i, k, f] conj(X[j, k, f])`` for lines ``f < top``.

    Parameters
    ----------
    X : ndarray, complex, shape (m, segments, lines)
        Segment spectra (channels, segments, lines).
    k0, k1 : int
        Segments summed (default: all).
    top : int
        Lines kept (default: all).

    Returns
    -------
    ndarray, complex, shape (top, m, m)
        Hermitian at every line, exactly (``G[f, j, i]`` is the conjugate of ``G[f, i, j]``;
        the diagonal is real); the sums run over ``k`` in order.
    """
    X = np.asarray(X, dtype=np.complex128)
    if X.ndim != 3:
        raise ValueError(f"X: shape {X.shape}, must be (channels, segments, lines)")
    k1 = X.shape[1] if k1 is None else int(k1)
    top = X.shape[2] if top is None else int(top)
    if X.strides[2] != X.itemsize:
        X = np.ascontiguousarray(X)
    out = np.empty((top, X.shape[0], X.shape[0]), np.complex128)
    _cross_sums(X.view(np.float64), int(k0), k1, top, out)
    return out
