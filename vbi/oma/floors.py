"""The local noise floor of a singular-value spectrum: running medians around chosen lines.

The detection rule (:mod:`vbi.oma.detection`) compares each candidate peak of ``s1`` with the
median of ``s1`` in a window around it, ``+-max(rel * line, min_lines)`` lines wide (a window
that widens with frequency, like a mode's half-power band).  A record has ~1000 candidate lines;
numpy's per-call overhead of ``np.median`` (~40 us) made this a tenth of a Monte Carlo run, so
the loop is compiled with numba.  The candidates come in increasing order and both ends of
their windows never move back, so the compiled loop slides one window along: a Fenwick tree
over the ranks of ``s1``'s values counts the lines inside, each line entering or leaving is one
O(log n) update and the middle values are found by descending the tree, instead of selecting
each median afresh from up to 2000 lines (18 ms -> below 1 ms per spectrum).  The median is
numpy's (the middle value, or the mean of the two middle values of an even window), so the
floors are bit-identical to the plain loop (:func:`window_medians_py`, kept as the reference
the tests compare with); lines out of order fall back to numba's ``np.median`` per window.
:func:`half_power_runs` finds, above such floors, each peak's half-power band.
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
    return window_medians(s1, lines, half)


def window_medians_py(s1: np.ndarray, lines: np.ndarray, half: np.ndarray) -> np.ndarray:
    """``np.median(s1[max(1, k - h) : min(n, k + h + 1)])`` for each line ``k``, half-width ``h``."""
    nf = s1.shape[0]
    out = np.empty(lines.shape[0])
    for i in range(lines.shape[0]):
        out[i] = np.median(s1[max(1, lines[i] - half[i]):min(nf, lines[i] + half[i] + 1)])
    return out


_median_per_window = njit(cache=True, nogil=True)(window_medians_py)


@njit(cache=True, nogil=True)
def _kth(tree, top, k):
    """Smallest rank ``r`` whose prefix count in the Fenwick tree exceeds ``k`` (0-based)."""
    pos, step = 0, top
    while step > 0:
        nxt = pos + step
        if nxt < tree.shape[0] and tree[nxt] <= k:
            pos = nxt
            k -= tree[nxt]
        step >>= 1
    return pos                      # tree index pos + 1 = rank pos


@njit(cache=True, nogil=True)
def _add(tree, rank, d):
    i = rank + 1
    while i < tree.shape[0]:
        tree[i] += d
        i += i & -i


def window_medians(s1, lines, half):
    """:func:`window_medians_py`, compiled, over one sliding window (module docstring).

    The order check, the ranks and the fallback's dispatch are plain numpy here: compiled,
    ``argsort``, fancy assignment and the ``np.median`` fallback cost ~10 s of numba compiling
    per cold cache, whereas the sliding loop alone compiles in ~2 s.
    """
    s1 = np.ascontiguousarray(s1, dtype=np.float64)
    lines, half = np.asarray(lines, np.int64), np.asarray(half, np.int64)
    nf = s1.shape[0]
    los, his = np.maximum(1, lines - half), np.minimum(nf, lines + half + 1)
    if lines.shape[0] > 1 and (np.any(los[1:] < los[:-1]) or np.any(his[1:] < his[:-1])):
        return _median_per_window(s1, lines, half)
    order = np.argsort(s1, kind="quicksort")
    rank = np.empty(nf, np.int64)
    rank[order] = np.arange(nf)
    return _sliding_medians(s1, order, rank, los, his)


@njit(cache=True, nogil=True)
def _sliding_medians(s1, order, rank, los, his):
    # the window as a Fenwick tree over the ranks of s1's values: insert, remove and the
    # k-th smallest in O(log n) each
    nf, nl = s1.shape[0], los.shape[0]
    out = np.empty(nl)
    tree = np.zeros(nf + 1, np.int64)
    top = 1
    while top * 2 <= nf:
        top *= 2
    n = a = b = 0                   # the window holds lines a .. b-1
    for i in range(nl):
        lo, hi = los[i], his[i]
        for k in range(a, min(lo, b)):      # lines leaving (all of them if no overlap)
            _add(tree, rank[k], -1)
        for k in range(max(lo, b), hi):
            _add(tree, rank[k], 1)
        n = hi - lo
        a, b = lo, hi
        h = n >> 1
        if n & 1 == 0:
            out[i] = (s1[order[_kth(tree, top, h - 1)]] + s1[order[_kth(tree, top, h)]]) / 2
        else:
            out[i] = s1[order[_kth(tree, top, h)]]
    return out


@njit(cache=True, nogil=True)
def half_power_runs(s1: np.ndarray, lines: np.ndarray, floors: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Per line ``k`` (where ``ok``; ``(k, k)`` elsewhere): first and last line of the contiguous
    run around ``k`` where the excess over the local floor is at least half the peak's,
    ``s1 - floor >= (s1[k] - floor) / 2`` (lines >= 1); shape (len(lines), 2)."""
    out = np.empty((lines.shape[0], 2), np.int64)
    for i in range(lines.shape[0]):
        lo = hi = lines[i]
        if ok[i]:
            h = floors[i] + 0.5 * (s1[lo] - floors[i])
            while lo > 1 and s1[lo - 1] >= h:
                lo -= 1
            while hi < s1.shape[0] - 1 and s1[hi + 1] >= h:
                hi += 1
        out[i, 0], out[i, 1] = lo, hi
    return out
