"""A-priori thresholds of the identification: MAC of random shapes, coherence of noise lines.

Both are null distributions: what a test statistic looks like where there is no mode, so that
a threshold exceeded with a stated probability ``beta`` only is derived before any record is
seen.

* :func:`shape_mac_threshold` -- the MAC between a fixed (reference) shape and the real shape
  of a vector of random direction, for ``m`` sensors (exact, Beta distribution);
* :func:`coherence_threshold` -- the smaller of the two MACs between the first singular
  vector of a Welch PSD matrix and those ``d`` lines either side, where spatially white noise
  dominates, for lines correlated through the window (Monte Carlo, tabulated in
  :data:`COHERENCE_TABLE` so that no process recomputes it; uncorrelated lines: exact).
"""
from __future__ import annotations

import functools

import numpy as np

from .. import validate


def shape_mac_threshold(n_sensors: int, probability: float) -> float:
    """MAC a random shape exceeds with probability ``probability`` (the reference-shape test).

    Parameters
    ----------
    n_sensors : int
        Sensors ``m`` (components of the shapes).
    probability : float
        ``beta``, in (0, 1).

    Returns
    -------
    float
        ``t`` with ``P(MAC(phi, psi) >= t) = beta`` for ``phi`` of uniformly random direction in
        ``R^m`` and any fixed ``psi``: ``t = I^{-1}_{1 - beta}(1/2, (m - 1)/2)``; for ``m = 3``,
        ``t = (1 - beta)^2`` (0.980 at ``beta = 0.01``).  0 for one sensor (no test possible).

    Notes
    -----
    The identified shapes are real (:func:`vbi.oma.fdd.normalise_shape`: the singular vector
    rotated by ``theta = angle(u^T u) / 2``, real part).  For ``u`` uniformly distributed on the
    unit sphere of ``C^m`` (the first singular vector where noise of equal level in every
    channel dominates), ``u^T u`` is invariant under real rotations ``Q``, so
    ``phi(Q u) = Q phi(u)``: the direction of ``phi`` is rotation invariant, i.e. uniform on
    the sphere of ``R^m``.  Then ``MAC = cos^2`` of its angle with ``psi`` is
    ``Beta(1/2, (m - 1)/2)`` (the squared first coordinate of a uniform unit vector).  The
    tests check this against :func:`~vbi.oma.fdd.normalise_shape` of random complex vectors.
    """
    m = validate.integer("n_sensors", n_sensors, lo=1)
    beta = validate.number("probability", probability, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    if m == 1:
        return 0.0
    if m == 3:
        return (1.0 - beta) ** 2
    from scipy.special import betaincinv
    return float(betaincinv(0.5, 0.5 * (m - 1), 1.0 - beta))


def shape_mac_tail(n_sensors: int, mac_value: float) -> float:
    """``P(MAC >= mac_value)`` for a random shape (the inverse of :func:`shape_mac_threshold`)."""
    m = validate.integer("n_sensors", n_sensors, lo=1)
    if m == 1:
        return 1.0
    from scipy.special import betainc
    return float(1.0 - betainc(0.5, 0.5 * (m - 1), float(mac_value)))


# --------------------------------------------------------------------------- coherence
def _gue(rng: np.random.Generator, n: int, m: int) -> np.ndarray:
    """``n`` Hermitian Gaussian matrices ``m x m`` (GUE: unit variance off the diagonal)."""
    a = (rng.standard_normal((n, m, m)) + 1j * rng.standard_normal((n, m, m))) / 2.0
    return a + np.conj(np.swapaxes(a, 1, 2))


def _top(e: np.ndarray) -> np.ndarray:
    return np.linalg.eigh(e)[1][..., -1]


def coherence_statistic(n_channels: int, c_side: float, c_far: float, *, n_trials: int = 200_000,
                        seed: int = 0) -> np.ndarray:
    """Monte Carlo draws of ``C = min(MAC(u0, u-), MAC(u0, u+))`` on noise lines.

    Parameters
    ----------
    n_channels : int
        Channels ``m``.
    c_side : float
        Correlation of the fluctuations of the PSD matrix at lines ``d`` apart (the window's
        squared spectral correlation at lag ``d``; Hann: 4/9, 1/36, 0 at d = 1, 2, 3).
    c_far : float
        The same at ``2 d`` (between the two outer lines).
    n_trials, seed : int
        Monte Carlo size and seed (fixed: the result is reproducible).

    Returns
    -------
    ndarray, shape (n_trials,)
        ``C`` of each trial.

    Notes
    -----
    Averaged over ``K`` segments (``K`` ~ 170 in the study), a Welch PSD matrix of spatially
    white noise is ``B (I + E / sqrt(K))`` with ``E`` Gaussian Hermitian, unitarily invariant
    (the Wishart fluctuation); the first singular vector is the top eigenvector of ``E``.  The
    entries of ``E`` at two lines correlate with the squared spectral correlation of the
    window (``E[x x^* y^* y] = |E[x y^*]|^2`` for Gaussian ``x, y``).  Three such matrices
    (lines ``k - d``, ``k``, ``k + d``) are drawn with that correlation matrix.
    """
    m = validate.integer("n_channels", n_channels, lo=2)
    cov = np.array([[1.0, c_side, c_far], [c_side, 1.0, c_side], [c_far, c_side, 1.0]])
    L = np.linalg.cholesky(cov + 1e-12 * np.eye(3))
    rng = np.random.default_rng(seed)
    n = int(n_trials)
    z = np.stack([_gue(rng, n, m) for _ in range(3)])                     # (3, n, m, m), independent
    e = np.einsum("ab,bnij->anij", L, z)
    um, u0, up = (_top(e[i]) for i in range(3))

    def _mac(a, b):
        return np.abs(np.sum(a.conj() * b, axis=-1)) ** 2

    return np.minimum(_mac(u0, um), _mac(u0, up))


def _solve_threshold(n_channels: int, c_side: float, c_far: float, probability: float) -> float:
    """The ``1 - probability`` quantile of :func:`coherence_statistic`, to 4 decimals."""
    c = coherence_statistic(n_channels, c_side, c_far)
    return round(float(np.quantile(c, 1.0 - probability)), 4)


#: ``(m, lag d, beta) -> t`` for the Hann window (fluctuation correlations 4/9, 1/36, 0 at
#: lags 1, 2, 3) from :func:`_solve_threshold` (200,000 trials, seed 0): ``tabulate()``
#: reproduces it (tests).  Other cases are computed once per process (:func:`coherence_threshold`).
COHERENCE_TABLE: dict[tuple[int, int, float], float] = {
    (2, 1, 0.01): 0.9654, (2, 1, 0.05): 0.9155, (2, 2, 0.01): 0.9067, (2, 2, 0.05): 0.7877,
    (3, 1, 0.01): 0.8758, (3, 1, 0.05): 0.7869, (3, 2, 0.01): 0.6998, (3, 2, 0.05): 0.545,
    (4, 1, 0.01): 0.7976, (4, 1, 0.05): 0.6925, (4, 2, 0.01): 0.5568, (4, 2, 0.05): 0.4133,
    (5, 1, 0.01): 0.7349, (5, 1, 0.05): 0.6228, (5, 2, 0.01): 0.4591, (5, 2, 0.05): 0.3306,
    (6, 1, 0.01): 0.6798, (6, 1, 0.05): 0.5661, (6, 2, 0.01): 0.389, (6, 2, 0.05): 0.275,
    (7, 1, 0.01): 0.636, (7, 1, 0.05): 0.5217, (7, 2, 0.01): 0.3362, (7, 2, 0.05): 0.2353,
    (8, 1, 0.01): 0.6013, (8, 1, 0.05): 0.4879, (8, 2, 0.01): 0.2986, (8, 2, 0.05): 0.2074,
}


def hann_correlation(lag: int) -> float:
    """Squared spectral correlation of Hann-windowed Welch lines ``lag`` apart: 4/9, 1/36, 0, ..."""
    return {0: 1.0, 1: 4.0 / 9.0, 2: 1.0 / 36.0}.get(int(lag), 0.0)


@functools.lru_cache(maxsize=None)
def coherence_threshold(n_channels: int, lag_lines: int, probability: float, window: str = "hann") -> float:
    """Coherence MAC that noise lines exceed on both sides with probability ``probability``.

    Parameters
    ----------
    n_channels : int
        Channels ``m``.
    lag_lines : int
        Lag ``d`` of the test, lines.
    probability : float
        ``beta``, in (0, 1).
    window : str
        Welch window (Hann is tabulated; any other window's lines are treated as uncorrelated
        from the lag :func:`vbi.oma.fdd.coherence_lag` returns on).

    Returns
    -------
    float
        ``t``; 0 for one channel.  For uncorrelated lines (Hann: ``d >= 3``) exact:
        the two MACs are independent ``Beta(1, m - 1)`` given the centre vector, so
        ``(1 - t)^(2 (m - 1)) = beta``.  For correlated lines :data:`COHERENCE_TABLE`, else
        Monte Carlo (:func:`coherence_statistic`, once per process).
    """
    m = validate.integer("n_channels", n_channels, lo=1)
    d = validate.integer("lag_lines", lag_lines, lo=1)
    beta = validate.number("probability", probability, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    if m == 1:
        return 0.0
    c1, c2 = (hann_correlation(d), hann_correlation(2 * d)) if window == "hann" else (0.0, 0.0)
    if c1 < 1e-6:
        return 1.0 - beta ** (1.0 / (2.0 * (m - 1)))
    key = (m, d, float(beta))
    if key in COHERENCE_TABLE:
        return COHERENCE_TABLE[key]
    return _solve_threshold(m, c1, c2, beta)


def tabulate(channels=range(2, 9), lags=(1, 2), probabilities=(0.01, 0.05)) -> dict:
    """Recompute :data:`COHERENCE_TABLE` (Hann) by Monte Carlo (~5 s per entry on one core)."""
    return {(m, d, p): _solve_threshold(m, hann_correlation(d), hann_correlation(2 * d), p)
            for m in channels for d in lags for p in probabilities}

