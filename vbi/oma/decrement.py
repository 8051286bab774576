"""Damping and frequency from a decaying correlation function (used by :mod:`vbi.oma.efdd`).

* :func:`lag_window`: the window's normalised autocorrelation ``r_w(k)``, which multiplies the
  correlation function obtained from a Welch spectrum (Bendat & Piersol 2010, Section 11.6).
* :func:`max_lag`: the lags at which the circular wrap-around ``r_w(N - k) R(N - k)`` of such
  a correlation is negligible.
* :func:`decay_fit`: logarithmic decrement of the extrema and frequency from the zero
  crossings, by least squares (Brincker, Ventura & Andersen 2001; Rainieri & Fabbrocino 2014,
  Section 4.3); equations in :mod:`vbi.oma.efdd`, step 3.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.fft
import scipy.signal
from numba import njit

from .. import validate

WRAP_TOLERANCE = 0.01  # lags used: wrap-around weight r_w(N - k) <= 1 % of r_w(k) (Hann: k <= 0.244 N)


def amplitude_range_of(v: Any) -> tuple[float, float]:
    """``(high, low)`` from a pair of amplitude fractions, checked: ``0 < low < high <= 1``."""
    hi, lo = validate.pair("amplitude_range", v, lo=0.0, hi=1.0, lo_open=True, order="any",
                           names=("high", "low"), what="[high, low] fractions of the correlation's maximum")
    if not lo < hi:
        validate.fail("amplitude_range", v, "[high, low] with 0 < low < high <= 1 (fractions of the correlation's maximum)")
    return hi, lo


def lag_window(window: str | np.ndarray, nperseg: int | None = None) -> np.ndarray:
    """The lag window of a Welch estimate: ``r_w(k) = sum_n w[n] w[n+k] / sum_n w[n]^2``.

    Parameters
    ----------
    window : str or array_like
        A name for ``scipy.signal.get_window`` (then ``nperseg`` is its length) or the window.
    nperseg : int, optional
        Segment length ``N``, samples.

    Returns
    -------
    ndarray, shape (N,)
        ``r_w(k)`` for lags ``k = 0 .. N - 1`` samples (1 at 0), computed as the inverse FFT of
        ``|W|^2`` zero-padded to ``2 N`` (linear, not circular, autocorrelation).
    """
    w = np.asarray(scipy.signal.get_window(window, nperseg) if isinstance(window, str) else window, float)
    n = len(w)
    W = scipy.fft.rfft(w, n=2 * n)
    a = scipy.fft.irfft(np.abs(W) ** 2, n=2 * n)[:n]
    return a / a[0]


def max_lag(rw: np.ndarray, tolerance: float = WRAP_TOLERANCE) -> int:
    """Largest lag at which the circular wrap-around of the bell's inverse FFT is negligible.

    Parameters
    ----------
    rw : ndarray, shape (N,)
        Lag window (:func:`lag_window`).
    tolerance : float
        Bound on the wrap-around weight ``r_w(N - k) / r_w(k)``.

    Returns
    -------
    int
        The largest ``k <= N / 2`` (samples) with ``r_w(N - j) <= tolerance r_w(j)`` for all
        ``j <= k`` (Hann, 1 %: ``0.244 N``).
    """
    n = len(rw)
    k = np.arange(1, n // 2 + 1)
    bad = np.flatnonzero(rw[n - k] > tolerance * rw[k])
    return int(k[bad[0]] - 1) if bad.size else n // 2


def decay_fit(r: np.ndarray, fs_hz: float, amplitude_range: tuple[float, float] = (0.9, 0.2)) -> dict:
    """Logarithmic decrement and zero-crossing frequency of a decaying correlation.

    Parameters
    ----------
    r : array_like
        Correlation at lags ``k / fs_hz``, ``r[0] = 1``.
    fs_hz : float
        Sampling rate of the lags, Hz.
    amplitude_range : (float, float)
        ``(high, low)``: extrema from the first with ``|r| <= high`` to the last before ``|r|``
        first falls below ``low`` are fitted.

    Returns
    -------
    dict
        ``frequency_hz`` (undamped), ``damped_frequency_hz``, ``damping_ratio``, ``n_extrema``,
        ``lag_range_s`` and ``status``: ``"ok"``; ``"lag_limit"`` if ``r`` ends before ``|r| < low``
        (a shorter fit, biased up: early lags carry the bell's truncation); ``"too_few_extrema"``
        (fewer than 4: NaN figures).
    """
    hi, lo = amplitude_range_of(amplitude_range)
    r = np.asarray(r, float)
    out = {"frequency_hz": math.nan, "damped_frequency_hz": math.nan, "damping_ratio": math.nan,
           "n_extrema": 0, "lag_range_s": (math.nan, math.nan), "status": "ok"}
    sgn = np.signbit(r)
    z = np.flatnonzero(sgn[1:] != sgn[:-1])             # r[z] and r[z + 1] differ in sign
    tz = (z + r[z] / (r[z] - r[z + 1])) / fs_hz
    ext_t, ext_a = _extrema(r, z, float(fs_hz))
    start = np.flatnonzero(ext_a <= hi)
    j0 = j1 = 0
    if start.size:
        j0 = int(start[0])
        below = np.flatnonzero(ext_a[j0:] < lo)
        j1 = j0 + (int(below[0]) if below.size else len(ext_a) - j0)
        if not below.size:
            out["status"] = "lag_limit"   # r ended before |r| fell below lo: a shorter fit
    if j1 - j0 < 4:
        out["status"] = "too_few_extrema"
        return out
    j = np.arange(j0, j1)
    slope = np.polyfit(j, np.log(ext_a[j0:j1]), 1)[0]
    delta = -2.0 * slope
    zeta = delta / math.sqrt(4 * math.pi ** 2 + delta ** 2)
    t0, t1 = ext_t[j0], ext_t[j1 - 1]
    use = (tz >= t0) & (tz <= t1)
    half = np.polyfit(np.arange(int(use.sum())), tz[use], 1)[0]
    fd = 1.0 / (2.0 * half)
    out.update(frequency_hz=fd / math.sqrt(1.0 - zeta * zeta) if zeta < 1 else math.nan,
               damped_frequency_hz=fd, damping_ratio=zeta, n_extrema=int(j1 - j0), lag_range_s=(t0, t1))
    return out


@njit(cache=True, nogil=True)
def _extrema(r, z, fs_hz):
    """Time (s) and magnitude of the extremum between each two consecutive zero crossings
    ``z`` (a parabola through the largest ``|r|`` and its neighbours): one compiled pass."""
    n = max(z.shape[0] - 1, 0)
    ext_t, ext_a = np.empty(n), np.empty(n)
    for i in range(n):
        a, b = z[i] + 1, z[i + 1] + 1               # samples strictly between two crossings
        k, best = a, abs(r[a])
        for j in range(a + 1, b):                   # the first largest |r|, as np.argmax
            if abs(r[j]) > best:
                k, best = j, abs(r[j])
        if 0 < k < r.shape[0] - 1:
            y0, y1, y2 = r[k - 1], r[k], r[k + 1]
        else:
            y0 = y1 = y2 = r[k]
        den = y0 - 2 * y1 + y2
        p = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        ext_t[i] = (k + p) / fs_hz
        ext_a[i] = abs(y1 - 0.25 * (y0 - y2) * p)
    return ext_t, ext_a
