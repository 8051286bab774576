"""Integer-factor FIR decimation, compiled: ``scipy.signal.resample_poly(x, 1, q, window=h)`` bit
for bit, ~3.5x faster.

Used by SSI-cov's decimation (:func:`vbi.oma.ssi.decimate`) and by the sensor model's
resampling to its output rate (:mod:`vbi.sensor`, step 4), which together filter every
record of chapters 6-10 several times.  scipy's polyphase loop is scalar; here ``x`` is split
into its ``q`` phases, where the samples one tap meets for consecutive outputs are contiguous,
and four taps at a time sweep a block of outputs (one load and store of each partial sum per
four products).  Each output's products are still added in upfirdn's order (ascending sample,
starting from zero), so the result is the same to the bit.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import validate


def fir_decimate(x, h, q: int) -> np.ndarray:
    """``scipy.signal.resample_poly(x, 1, q, axis=0, window=h)``: filter by ``h`` (centred on tap
    ``(len(h) - 1) // 2``, zeros outside the record) and keep every ``q``-th sample.

    Parameters
    ----------
    x : array_like, shape (samples, channels) or (samples,)
    h : array_like, shape (taps,)
        FIR taps (at the input rate).
    q : int
        Decimation factor, ``>= 2`` (at ``q = 1`` resample_poly returns ``x`` unfiltered).

    Returns
    -------
    ndarray, shape (ceil(samples / q), channels) or (ceil(samples / q),)
    """
    one = np.ndim(x) == 1
    a = validate.channels("x", np.asarray(x)[:, None] if one else x, min_samples=1)
    taps = np.ascontiguousarray(validate.array("h", h, ndim=1), dtype=float)
    q = validate.integer("q", q, lo=2)
    if taps.size == 0:
        validate.fail("h", h, "at least one tap")
    y = _fir_decimate(np.ascontiguousarray(a.T), taps, q).T
    return y[:, 0] if one else y


_BLOCK = 4096  # outputs accumulated at a time (32 kB: stays in L1/L2 while every tap passes)


@njit(cache=True, nogil=True, error_model="numpy")
def _fir_decimate(x, h, q):
    """``y[c, j] = sum_t h[t] x[c, q j + H - t]`` (``H = (len(h) - 1) // 2``, ``x`` zero outside the
    record), for ``j < ceil(n / q)``: ``resample_poly(x, 1, q, window=h)`` along each row.

    The products of each output are summed in the order of upfirdn's loop (ascending sample),
    so the result is the same to the bit; the speed comes from splitting ``x`` into its ``q``
    phases, where the samples one tap meets for consecutive outputs are contiguous, and from
    sweeping four taps over a block of outputs at once (one load and store of each partial sum
    per four products).
    """
    m, n = x.shape
    L = h.shape[0]
    G = L - 1 - (L - 1) // 2                      # tap L-1-u meets sample q j + u - G (u = 0 .. L-1)
    n_out = -(-n // q)
    P = np.empty((q, n_out + (L - 1) // q + 1))   # P[p, i] = x[q i + p - G], zero outside
    y = np.empty((m, n_out))
    acc = np.empty(_BLOCK)
    for c in range(m):
        for p in range(q):
            k0 = (p - G) % q
            i0 = (k0 + G) // q
            cnt = (n - k0 + q - 1) // q if k0 < n else 0
            P[p, :i0] = 0.0
            for i in range(cnt):                  # loops, not slice copies: those compile numba's
                P[p, i0 + i] = x[c, k0 + q * i]   # shape-mismatch error path (seconds, cold)
            P[p, i0 + cnt:] = 0.0
        for j0 in range(0, n_out, _BLOCK):
            nb = min(_BLOCK, n_out - j0)
            a = acc[:nb]
            a[:] = 0.0
            u = 0                                  # tap h[L - 1 - u] meets P[u % q, j + u // q]
            while u + 4 <= L:
                h0, h1, h2, h3 = h[L - 1 - u], h[L - 2 - u], h[L - 3 - u], h[L - 4 - u]
                s0 = P[u % q, j0 + u // q:j0 + u // q + nb]
                s1 = P[(u + 1) % q, j0 + (u + 1) // q:j0 + (u + 1) // q + nb]
                s2 = P[(u + 2) % q, j0 + (u + 2) // q:j0 + (u + 2) // q + nb]
                s3 = P[(u + 3) % q, j0 + (u + 3) // q:j0 + (u + 3) // q + nb]
                for j in range(nb):
                    a[j] = (((a[j] + h0 * s0[j]) + h1 * s1[j]) + h2 * s2[j]) + h3 * s3[j]
                u += 4
            while u < L:
                hv = h[L - 1 - u]
                s = P[u % q, j0 + u // q:j0 + u // q + nb]
                for j in range(nb):
                    a[j] += hv * s[j]
                u += 1
            for j in range(nb):
                y[c, j0 + j] = a[j]
    return y
