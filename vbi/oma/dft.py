"""Real DFTs of windowed Welch segments, fast at every segment length.

Welch's estimate transforms every segment, so the transform's speed at the segment length
``N`` sets the speed of every spectrum.  The paper's 0.06 Hz at 500 Hz gives ``N = 8333 =
13 x 641``, where one real transform of pocketfft (scipy.fft) costs as much as 14 at
``N = 8192`` (measured; a large prime factor is slow in its real transform), while its
complex transform of the same length copes far better.  At such lengths
:func:`windowed_rfft` packs two consecutive segments ``a, b`` into one complex sequence
``a + i b`` and separates the spectra by the symmetry of real transforms,
``A_k = (P_k + conj(P_{-k})) / 2``, ``B_k = (P_k - conj(P_{-k})) / 2i``: 1.5x faster at
``N = 8333`` (separation included).  At lengths of small primes the real transform stays the
faster, and is used.  Either way the result equals ``scipy.fft.rfft(seg * w)`` to round-off.
"""
from __future__ import annotations

import numpy as np
import scipy.fft
from numba import njit

#: Segment lengths with a prime factor above this go through complex pairs.
LARGEST_FAST_PRIME = 100


def largest_prime_factor(n: int) -> int:
    """The largest prime factor of ``n >= 1`` (1 for ``n = 1``)."""
    n, d, p = int(n), 2, 1
    while d * d <= n:
        while n % d == 0:
            n, p = n // d, d
        d += 1
    return max(p, n) if n > 1 else p


def windowed_rfft(seg: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``scipy.fft.rfft(seg * w, axis=-1)`` (module docstring for how).

    Parameters
    ----------
    seg : ndarray, real, shape (..., segments, N)
        Segments (any strides, e.g. a sliding-window view).
    w : ndarray, shape (N,)
        Window.

    Returns
    -------
    ndarray, complex, shape (..., segments, N // 2 + 1)
    """
    n, K = seg.shape[-1], seg.shape[-2]
    if largest_prime_factor(n) <= LARGEST_FAST_PRIME or K < 2:
        return scipy.fft.rfft(seg * w, axis=-1, workers=-1)
    lead = seg.shape[:-2]
    s3 = seg.reshape((-1,) + seg.shape[-2:]) if seg.ndim != 3 else seg
    p = np.empty((s3.shape[0], K // 2, n), complex)
    _pack(s3, np.ascontiguousarray(w, dtype=float), p)
    P = scipy.fft.fft(p, axis=-1, workers=-1, overwrite_x=True)
    X = np.empty((s3.shape[0], K, n // 2 + 1), complex)
    _separate(P, X)
    if K % 2:
        X[:, -1, :] = scipy.fft.rfft(s3[:, -1, :] * w, axis=-1)
    return X.reshape(lead + X.shape[1:])


@njit(cache=True, nogil=True)
def _pack(seg, w, p):
    """``p[r, j] = (seg[r, 2j] + i seg[r, 2j + 1]) * w``: one pass over the (strided) segments."""
    for r in range(p.shape[0]):
        for j in range(p.shape[1]):
            a, b, q = seg[r, 2 * j], seg[r, 2 * j + 1], p[r, j]
            for t in range(w.shape[0]):
                q[t] = complex(a[t] * w[t], b[t] * w[t])


@njit(cache=True, nogil=True)
def _separate(P, X):
    """The two real rows' spectra from each complex row's: ``X[r, 2j] = (P_k + P*_{-k}) / 2``,
    ``X[r, 2j + 1] = (P_k - P*_{-k}) / 2i``, lines ``k = 0 .. M - 1``."""
    n, M = P.shape[2], X.shape[2]
    for r in range(P.shape[0]):
        for j in range(P.shape[1]):
            q, a, b = P[r, j], X[r, 2 * j], X[r, 2 * j + 1]
            for k in range(M):
                pk, pm = q[k], q[(n - k) % n].conjugate()
                a[k] = 0.5 * (pk + pm)
                s = pk - pm
                b[k] = complex(0.5 * s.imag, -0.5 * s.real)
