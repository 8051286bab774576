"""Band algebra of the model's constant matrices: factorisations, solves, inverse columns.

Two factorisations of the same kind of matrix (half-bandwidth 3, no pivoting needed):
:func:`band_factor`, a twisted LU by rows for any n (the static equilibrium and the columns
of the inverse use it), and :func:`block_factor`, a twisted LU over the nodes' 2 x 2 blocks
whose solve (:func:`vbi.integration.block_solve`) the kernel calls every step.  Both are
the package's own, not LAPACK's: their bits do not depend on the number of BLAS threads.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .integration import P, W


def band_factor(B: np.ndarray) -> np.ndarray:
    """Twisted LU factorisation (no pivoting) of a band matrix, in place.

    Parameters
    ----------
    B : ndarray, shape (n, 7), n >= 3
        Band storage ``B[i, 3 + j - i] = A[i, j]`` of a matrix that needs no pivoting
        (e.g. diagonally dominant or symmetric positive definite).  Overwritten by the
        factors: rows ``< m`` and ``>= m + 3`` (``m = (n - 3) // 2``) hold the
        multipliers, the reciprocal pivot and the upper factor divided by the pivot.

    Returns
    -------
    ndarray, shape (3, 3)
        Inverse of the middle block ``m .. m+2`` after the elimination from both ends.

    Notes
    -----
    Pivots ``0 .. m-1`` are eliminated downwards and ``n-1 .. m+3`` upwards; the two
    sides do not couple (half-bandwidth 3) and meet in the middle 3 x 3 block.  Each
    sweep of :func:`band_solve_padded` is then two independent chains of about n / 2
    dependent operations.  Any n >= 3: the static equilibrium and the columns of the inverse
    use it; the kernel's step solves with :func:`block_factor` (two DOFs per node), whose
    chains are half as long.  Plain Python: it runs once per model.
    """
    n = B.shape[0]
    if B.ndim != 2 or B.shape[1] != W or n < P:
        raise ValueError(f"band of shape {B.shape}: must be (n, {W}) with n >= {P}")
    m = (n - P) // 2
    for k in range(m):                                   # downwards
        inv = 1.0 / B[k, P]
        for i in range(k + 1, k + P + 1):
            li = B[i, P + k - i] * inv
            B[i, P + k - i] = li
            B[i, P + k + 1 - i:P + k + P + 1 - i] -= li * B[k, P + 1:W]
        B[k, P + 1:] *= inv
        B[k, P] = inv
    for k in range(n - 1, m + P - 1, -1):                # upwards
        inv = 1.0 / B[k, P]
        for i in range(k - 1, k - P - 1, -1):
            li = B[i, P + k - i] * inv
            B[i, P + k - i] = li
            B[i, k - i:P + k - i] -= li * B[k, :P]
        B[k, :P] *= inv
        B[k, P] = inv
    middle = np.array([[B[m + r, P + c - r] for c in range(P)] for r in range(P)])
    adj = np.array([[middle[(c + 1) % P, (r + 1) % P] * middle[(c + 2) % P, (r + 2) % P]
                     - middle[(c + 1) % P, (r + 2) % P] * middle[(c + 2) % P, (r + 1) % P]
                     for c in range(P)] for r in range(P)])
    det = middle[0, 0] * adj[0, 0] + middle[0, 1] * adj[1, 0] + middle[0, 2] * adj[2, 0]  # no BLAS call
    return adj / det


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


@njit(cache=True, error_model="numpy")
def band_solve_padded(F, middle_inverse, xp):
    """Solve with the factors of :func:`band_factor`, in place, padded (compiled: the columns
    of the inverse, :func:`inverse_columns`, take n solves).

    Parameters
    ----------
    F, middle_inverse : ndarray, shapes (n, 7) and (3, 3)
        The factors and the middle block's inverse that ``band_factor`` returned.
    xp : ndarray, shape (n + 6,)
        The right-hand side at ``xp[3:3+n]``, 3 zeros on each side (no bounds tests); overwritten.
    """
    n, m = F.shape[0], (F.shape[0] - P) // 2
    nb = n - m - P            # m or m + 1 rows below the middle block
    # forward, from both ends; each chain's newest unknowns stay in registers, not reloaded
    # from xp (store-to-load latency on the chain): xp[t..t+2], xp[i+4..i+6], padding first
    t0 = t1 = t2 = b4 = b5 = b6 = 0.0
    for t in range(m):
        i = n - 1 - t
        t0, t1, t2 = t1, t2, xp[P + t] - F[t, 0] * t0 - F[t, 1] * t1 - F[t, 2] * t2
        b6, b5, b4 = b5, b4, xp[P + i] - F[i, 6] * b6 - F[i, 5] * b5 - F[i, 4] * b4
        xp[P + t], xp[P + i] = t2, b4
    if nb > m:
        i = n - 1 - m
        xp[P + i] = xp[P + i] - F[i, 6] * b6 - F[i, 5] * b5 - F[i, 4] * b4
    # the middle rows: the top side's multipliers left of the block, the bottom side's right
    y0 = xp[P + m] - F[m, 0] * xp[m] - F[m, 1] * xp[m + 1] - F[m, 2] * xp[m + 2] - F[m, 6] * xp[m + 6]
    y1 = (xp[P + m + 1] - F[m + 1, 0] * xp[m + 1] - F[m + 1, 1] * xp[m + 2] - F[m + 1, 5] * xp[m + 6]
          - F[m + 1, 6] * xp[m + 7])
    y2 = (xp[P + m + 2] - F[m + 2, 0] * xp[m + 2] - F[m + 2, 4] * xp[m + 6] - F[m + 2, 5] * xp[m + 7]
          - F[m + 2, 6] * xp[m + 8])
    for r in range(P):
        xp[P + m + r] = middle_inverse[r, 0] * y0 + middle_inverse[r, 1] * y1 + middle_inverse[r, 2] * y2
    # backward, from the middle outwards
    t4, t5, t6 = b0_, b1_, b2_ = xp[P + m], xp[P + m + 1], xp[P + m + 2]  # xp[i+4..i+6], xp[j..j+2]
    for t in range(m):
        i = m - 1 - t
        t6, t5, t4 = t5, t4, xp[P + i] * F[i, P] - F[i, 6] * t6 - F[i, 5] * t5 - F[i, 4] * t4
        j = m + P + t
        b0_, b1_, b2_ = b1_, b2_, xp[P + j] * F[j, P] - F[j, 0] * b0_ - F[j, 1] * b1_ - F[j, 2] * b2_
        xp[P + i], xp[P + j] = t4, b2_
    if nb > m:
        i = m + P + m
        xp[P + i] = xp[P + i] * F[i, P] - F[i, 0] * b0_ - F[i, 1] * b1_ - F[i, 2] * b2_


def band_solve(F: np.ndarray, middle_inverse: np.ndarray, x: np.ndarray) -> None:
    """Solve ``A x = b`` in place with the factors of :func:`band_factor`.

    Parameters
    ----------
    F, middle_inverse : ndarray
        The factors and what :func:`band_factor` returned.
    x : ndarray, shape (n,)
        The right-hand side b, overwritten by the solution.
    """
    xp = np.zeros(x.shape[0] + 2 * P)
    xp[P:P + x.shape[0]] = x
    band_solve_padded(F, middle_inverse, xp)
    x[:] = xp[P:P + x.shape[0]]


def inverse_columns(F: np.ndarray, middle_inverse: np.ndarray) -> np.ndarray:
    """The columns of ``A^{-1}`` from the factors of :func:`band_factor`.

    Parameters
    ----------
    F, middle_inverse : ndarray
        The factors and what :func:`band_factor` returned.

    Returns
    -------
    ndarray, shape (n, n)
        Row ``j`` is ``A^{-1} e_j`` (the rows for one element's DOFs are contiguous).
    """
    n = F.shape[0]
    out = np.zeros((n, n))
    for j in range(n):
        out[j, j] = 1.0
        band_solve(F, middle_inverse, out[j])
    return out
