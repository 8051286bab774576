"""Band algebra of the model's constant matrices: the twisted block LU and the inverse's columns.

The beam's matrices (half-bandwidth 3, two DOFs per node) are block-tridiagonal in the
nodes' 2 x 2 blocks.  :func:`block_factor` factors such a matrix once; its solve,
:func:`vbi.integration.block_solve`, is compiled and serves the kernel's every step, the
static equilibrium and the columns of the inverse (:func:`inverse_columns`, the Woodbury
correction's).  The factorisation is the package's own, not LAPACK's: its bits do not
depend on the number of BLAS threads.
"""
from __future__ import annotations

import numpy as np

from .integration import P, W, block_solve


def block_factor(B: np.ndarray) -> np.ndarray:
    """Twisted block LU factorisation (no pivoting) of a band matrix with two DOFs per node.

    Parameters
    ----------
    B : ndarray, shape (n, 7), n even and >= 4
        Band storage ``B[i, 3 + j - i] = A[i, j]`` of a matrix whose 2 x 2 blocks (the DOFs
        ``2 k, 2 k + 1`` of node k) form a block-tridiagonal matrix, as the beam's do (the
        band's corners ``A[2 k, 2 k - 3]`` and ``A[2 k + 1, 2 k + 4]`` are zero), and which needs
        no pivoting (e.g. symmetric positive definite).  Not modified.

    Returns
    -------
    ndarray, shape (n / 2, 3, 4)
        Per node ``k``, row-major 2 x 2 blocks: ``[0]`` the multiplier ``L_k`` of the
        elimination towards the middle node ``m = (n / 2 - 1) // 2`` (zero at both ends),
        ``[1]`` ``G_k = D_k^{-1} A_{k, k +- 1}`` (the neighbour away from the middle; at the
        middle node the multiplier from the bottom side), ``[2]`` the inverse pivot block.

    Notes
    -----
    Nodes ``0 .. m-1`` are eliminated downwards and ``n/2 - 1 .. m+1`` upwards; the two sides
    meet in node m.  Each sweep of :func:`vbi.integration.block_solve` is two independent
    chains of about n / 4 dependent 2 x 2 products: each node's two unknowns come out
    together, one product and two additions after the previous node's.  Plain Python: it
    runs once per model.
    """
    n = B.shape[0]
    if B.ndim != 2 or B.shape[1] != W or n < 4 or n % 2:
        raise ValueError(f"band of shape {B.shape}: must be (n, {W}) with n even and >= 4")
    if B[0::2, 0].any() or B[1::2, W - 1].any():
        raise ValueError("band: A[2k, 2k-3] and A[2k+1, 2k+4] must be zero (block-tridiagonal)")
    nn, m = n // 2, (n // 2 - 1) // 2

    def block(r, c):
        return np.array([[B[2 * r + i, P + 2 * (c - r) + j - i] for j in range(2)] for i in range(2)])

    def inverse(D):
        return np.array([[D[1, 1], -D[0, 1]], [-D[1, 0], D[0, 0]]]) / (D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0])

    f = np.zeros((nn, 3, 4))
    D = [block(k, k) for k in range(nn)]
    for k in list(range(1, m)) + list(range(nn - 2, m, -1)):
        o = -1 if k < m else 1               # the neighbour already eliminated
        L = block(k, k + o) @ inverse(D[k + o])
        D[k] = D[k] - L @ block(k + o, k)
        f[k, 0] = L.ravel()
    Lt = block(m, m - 1) @ inverse(D[m - 1]) if m > 0 else np.zeros((2, 2))
    Lb = block(m, m + 1) @ inverse(D[m + 1])
    Dm = D[m] - Lb @ block(m + 1, m) - (Lt @ block(m - 1, m) if m > 0 else 0.0)
    f[m, 0], f[m, 1], f[m, 2] = Lt.ravel(), Lb.ravel(), inverse(Dm).ravel()
    for k in range(nn):
        if k != m:
            Dinv = inverse(D[k])
            f[k, 1] = (Dinv @ block(k, k + (1 if k < m else -1))).ravel()
            f[k, 2] = Dinv.ravel()
    return f


def inverse_columns(f: np.ndarray) -> np.ndarray:
    """The columns of ``A^{-1}`` from the factor ``f`` of :func:`block_factor`.

    Returns
    -------
    ndarray, shape (n, n)
        Row ``j`` is ``A^{-1} e_j`` (the rows for one element's DOFs are contiguous).
    """
    n = 2 * f.shape[0]
    out = np.zeros((n, n))
    for j in range(n):
        out[j, j] = 1.0
        block_solve(f, out[j])
    return out
