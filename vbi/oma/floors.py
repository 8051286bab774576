"""The local noise floor of a singular-value spectrum: running medians around chosen lines.

The detection rule (:mod:`vbi.oma.detection`) compares each candidate peak of ``s1`` with the
median of ``s1`` in a window around it, ``+-max(rel * line, min_lines)`` lines wide (a window
that widens with frequency, like a mode's half-power band).  A record has ~1000 candidate lines;
numpy's per-call overhead of ``np.median`` (~40 us) made this a tenth of a Monte Carlo run, so
the loop is compiled with numba.  numba's ``np.median`` is numpy's (the mean of the two middle
values of an even window), so the floors are bit-identical to the plain loop
(:func:`window_medians_py`, kept as the reference the tests compare with).
"""
from __future__ import annotations

import numpy as np
from numba import njit


def local_floors(s1: np.ndarray, lines: np.ndarray, *, relative_halfwidth: float, min_lines: int) -> np.ndarray:
    """Median of ``s1`` over ``+-max(relative_halfwidth * line, min_lines)`` lines around each line.

    Parameters
    ----------
    s1 : ndarray, shape (n_lines,)
        First singular value per frequency line, (m/s^2)^2/Hz.
    lines : ndarray of int
        The lines (indices into ``s1``) whose floor is wanted.
    relative_halfwidth : float
        ``rel``: half-width of the window as a fraction of the line's frequency (``rel * f / df
        = rel * line`` lines), rounded up.
    min_lines : int
        The smallest half-width, lines.

    Returns
    -------
    ndarray, shape (len(lines),)
        The floors, in the units of ``s1``; line 0 (DC) never enters a window.
    """
    lines = np.asarray(lines, dtype=np.int64)
    half = np.maximum(np.ceil(relative_halfwidth * lines), min_lines).astype(np.int64)
    return window_medians(np.ascontiguousarray(s1, dtype=np.float64), lines, half)


def window_medians_py(s1: np.ndarray, lines: np.ndarray, half: np.ndarray) -> np.ndarray:
    """``np.median(s1[max(1, k - h) : min(n, k + h + 1)])`` for each line ``k``, half-width ``h``."""
    nf = s1.shape[0]
    out = np.empty(lines.shape[0])
    for i in range(lines.shape[0]):
        out[i] = np.median(s1[max(1, lines[i] - half[i]):min(nf, lines[i] + half[i] + 1)])
    return out


#: :func:`window_medians_py` compiled (the same arithmetic, bit-identical results).
window_medians = njit(cache=True, nogil=True)(window_medians_py)
