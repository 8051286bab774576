"""Statistics of a Monte Carlo identification study: detection rates with Wilson intervals,
error distributions and where one draw falls among many.

Rows are the plain dicts of :func:`vbi.montecarlo.seed_study` (keys ``definition``,
``roughness_class``, ``noise_level``, ``method``, ``mode``, ``detected``, ``frequency_hz``,
``damping_ratio``, ``mac``, ``seed``).
"""
from __future__ import annotations

import math
from statistics import NormalDist
from typing import Any, Iterable, Sequence

import numpy as np

from .. import validate


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n``.

    Parameters
    ----------
    k : int
        Successes, ``0 <= k <= n``.
    n : int
        Trials, ``n >= 1``.
    confidence : float
        Two-sided confidence level in (0, 1), e.g. 0.95.

    Returns
    -------
    (low, high) : tuple of float
        Bounds in [0, 1].

    Notes
    -----
    With ``z`` the ``(1 + confidence) / 2`` normal quantile and ``p = k / n``:
    ``(p + z^2 / 2n +- z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)``.  Unlike the
    Wald interval it stays inside [0, 1] and does not collapse to a point at ``k = 0`` or
    ``k = n``, which is where detection rates of strong or lost modes sit.

    References
    ----------
    Wilson, E. B. (1927). Probable inference, the law of succession, and statistical inference.
    J. Am. Stat. Assoc. 22(158), 209-212.  Brown, Cai & DasGupta (2001). Interval estimation for
    a binomial proportion. Statistical Science 16(2), 101-133.
    """
    n = validate.integer("n", n, lo=1)
    k = validate.integer("k", k, lo=0, hi=n)
    c = validate.number("confidence", confidence, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    z = NormalDist().inv_cdf(0.5 + c / 2.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    return (0.0 if k == 0 else max(0.0, mid - half)), (1.0 if k == n else min(1.0, mid + half))


def percentile_of(value: float, sample: Sequence[float]) -> float:
    """Mid-rank percentile of ``value`` in ``sample``, % (NaNs of the sample ignored).

    ``100 (#{x < value} + #{x == value} / 2) / n``: 50 for the median of a symmetric sample,
    0 below all, 100 above all.  NaN if ``value`` is NaN or the sample has no finite values.
    """
    s = np.asarray(sample, dtype=float)
    s = s[np.isfinite(s)]
    if not s.size or not np.isfinite(value):
        return math.nan
    return float(100.0 * (np.sum(s < value) + 0.5 * np.sum(s == value)) / s.size)


def select(rows: Iterable[dict], **where: Any) -> list[dict]:
    """The rows whose keys equal every ``where`` value (a list/tuple value: any of them)."""
    def ok(r):
        return all(r[k] in v if isinstance(v, (list, tuple, set)) else r[k] == v for k, v in where.items())
    return [r for r in rows if ok(r)]


def detection_table(rows: Sequence[dict], *, confidence: float = 0.95,
                    by: Sequence[str] = ("definition", "roughness_class", "method", "mode", "noise_level")
                    ) -> list[dict]:
    """Detection rate of each group with its Wilson interval.

    Parameters
    ----------
    rows : sequence of dict
        Study rows.
    confidence : float
        Confidence level of :func:`wilson_interval`.
    by : sequence of str
        Grouping keys (in this order in the output, groups sorted by them).

    Returns
    -------
    list of dict
        The ``by`` keys, ``n`` (seeds), ``detected`` (count), ``rate``, ``low``, ``high``.
    """
    groups: dict[tuple, list[int]] = {}
    for r in rows:
        g = groups.setdefault(tuple(r[k] for k in by), [0, 0])
        g[0] += 1
        g[1] += bool(r["detected"])
    out = []
    for key in sorted(groups):
        n, k = groups[key]
        lo, hi = wilson_interval(k, n, confidence)
        out.append(dict(zip(by, key), n=n, detected=k, rate=k / n, low=lo, high=hi))
    return out


def errors(rows: Sequence[dict], truth: dict[str, tuple[float, float]]) -> list[dict]:
    """The detected rows with their errors against the truth.

    Parameters
    ----------
    rows : sequence of dict
        Study rows.
    truth : dict
        ``{mode: (frequency_hz, damping_ratio)}``, e.g. the coupled system's
        (:func:`vbi.modal.reference_damping`).

    Returns
    -------
    list of dict
        Each detected row plus ``frequency_error_pct`` (``100 (f - f_true) / f_true``) and
        ``damping_error_pp`` (``100 (zeta - zeta_true)``, percentage points; NaN without damping).
    """
    out = []
    for r in rows:
        if r["detected"] and r["mode"] in truth:
            f0, z0 = truth[r["mode"]]
            out.append(dict(r, frequency_error_pct=100.0 * (r["frequency_hz"] - f0) / f0,
                            damping_error_pp=100.0 * (r["damping_ratio"] - z0)))
    return out


def summary(values: Sequence[float]) -> dict:
    """``n``, ``median``, ``p05``, ``p95`` (5th/95th percentiles) and ``iqr`` of the finite values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return {"n": 0, "median": math.nan, "p05": math.nan, "p95": math.nan, "iqr": math.nan}
    q = np.percentile(v, [5, 25, 50, 75, 95])
    return {"n": int(v.size), "median": float(q[2]), "p05": float(q[0]), "p95": float(q[4]),
            "iqr": float(q[3] - q[1])}
