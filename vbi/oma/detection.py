"""Automatic peak picking on the FDD spectra: the detection rule and its result.

No target frequencies are given: every line of the first singular value is treated alike
(:func:`detect`), with thresholds derived from the statistics of the estimate
(:func:`detection_thresholds`).
"""
from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

import numpy as np

from .. import validate
from ..csvio import csv_text, json_text
from ..errors import ParameterError
from ..files import atomic_write
from .fdd import FddResult, fdd, mac, normalise_shape, sensor_positions, window_coherence_lag
from .floors import half_power_runs, local_floors
from .settings import Settings
from .thresholds import coherence_threshold, shape_mac_threshold, vector_mac_threshold

#: Status of a candidate line: accepted (``detected``, ``vehicle``) or why not.
STATUSES = ("detected", "vehicle", "merged", "not_prominent", "not_coherent")


def _position_names(sensor_x_m: Sequence[float]) -> list[str]:
    names: list[str] = []
    for x in sensor_x_m:
        name = f"x{float(x):g}"
        while name in names:                      # two channels at one position: x15, x15_2, ...
            name = f"{name}_{sum(n.startswith(name) for n in names) + 1}"
        names.append(name)
    return names


def shape_columns(sensor_x_m: Sequence[float]) -> list[str]:
    """Shape columns named after the sensor positions (m): ``[7.5, 15, 22.5]`` ->
    ``shape_x7.5, shape_x15, shape_x22.5`` (a repeated position gets ``_2``, ``_3``)."""
    return [f"shape_{n}" for n in _position_names(sensor_x_m)]


def reference_columns(sensor_x_m: Sequence[float]) -> list[str]:
    """Reference-shape columns, ``reference_x7.5, ...`` (as :func:`shape_columns`)."""
    return [f"reference_{n}" for n in _position_names(sensor_x_m)]


@dataclass(frozen=True)
class Peak:
    """One candidate line of ``s1`` and the figures behind its status.

    Attributes
    ----------
    frequency_hz : float
        Frequency of the line, Hz.
    line : int
        Index of the line.
    status : str
        One of :data:`STATUSES`.
    singular_value : float
        ``s1`` at the line, ``u^2/Hz``.
    floor : float
        Local median of ``s1``, ``u^2/Hz``.
    prominence_ratio : float
        ``R = s1 / floor``.
    coherence_mac : float
        ``C``, the smaller of the two MACs below (1 for one channel).
    mac_left, mac_right : float
        MAC of ``u1`` with ``u1`` ``d`` lines below and above.
    shape : tuple of float
        Normalised real shape at the sensors (:func:`vbi.oma.fdd.normalise_shape`).
    merged_into_hz : float or None
        For ``merged``: the stronger peak it belongs to, Hz.
    coherence_lag_lines : int
        ``d`` of the coherence test at this peak (from its half-power band), lines.
    coherence_threshold : float
        ``t_d`` the coherence MAC had to exceed.
    half_power_hz : tuple of float
        The mode's half-power band (first and last line of the contiguous run with
        ``s1 - floor >= (s1[peak] - floor) / 2``), Hz; the peak's line for candidates that are
        not prominent.
    """
    frequency_hz: float
    line: int
    status: str
    singular_value: float
    floor: float
    prominence_ratio: float
    coherence_mac: float
    mac_left: float
    mac_right: float
    shape: tuple[float, ...]
    merged_into_hz: float | None = None
    coherence_lag_lines: int = 0
    coherence_threshold: float = 0.0
    half_power_hz: tuple[float, float] = (0.0, 0.0)

    def to_dict(self) -> dict:
        """The fields as plain data."""
        d = dataclasses.asdict(self)
        d["shape"] = list(self.shape)
        d["half_power_hz"] = list(self.half_power_hz)
        return d


@dataclass(frozen=True)
class Identification:
    """Result of :func:`detect` for one record: every candidate and the thresholds applied.

    ``candidates`` holds every local maximum searched (by frequency, :class:`Peak`); the
    Welch plan (``fs_hz`` in Hz, ``nperseg`` samples, ``n_segments`` ``K``, ``resolution_hz``,
    ``dof`` ``nu``), the lines searched (``n_lines_tested`` ``N``, ``band_hz`` first and
    last, Hz), the rule's ``false_alarm_probability`` ``alpha``, ``prominence_threshold``
    ``r``, ``coherence_threshold`` ``t`` at the window's lag ``coherence_lag_lines`` ``d_w``
    (each peak carries its own lag and threshold), ``shape_mac_threshold`` ``t_s``, the
    ``sensor_x_m`` (m) and ``exclusion_bands_hz`` (Hz) say how they were judged.  ``fdd`` is
    the spectra (not compared, not serialised).
    """
    fs_hz: float
    nperseg: int
    n_segments: int
    resolution_hz: float
    dof: float
    n_lines_tested: int
    band_hz: tuple[float, float]
    false_alarm_probability: float
    prominence_threshold: float
    coherence_threshold: float
    coherence_lag_lines: int
    sensor_x_m: tuple[float, ...]
    exclusion_bands_hz: tuple[tuple[float, float], ...]
    candidates: tuple[Peak, ...]
    fdd: FddResult | None = field(default=None, repr=False, compare=False)
    shape_mac_threshold: float = 0.0

    @property
    def peaks(self) -> tuple[Peak, ...]:
        """Detected bridge peaks (status ``detected``), by frequency."""
        return tuple(p for p in self.candidates if p.status == "detected")

    @property
    def vehicle_peaks(self) -> tuple[Peak, ...]:
        """Accepted peaks inside an exclusion band (status ``vehicle``)."""
        return tuple(p for p in self.candidates if p.status == "vehicle")

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Frequencies of the detected bridge peaks, Hz."""
        return np.array([p.frequency_hz for p in self.peaks])

    @property
    def shapes(self) -> np.ndarray:
        """Shapes of the detected bridge peaks, shape (n_peaks, channels)."""
        return np.array([p.shape for p in self.peaks]).reshape(-1, len(self.sensor_x_m))

    def thresholds(self) -> dict:
        """The rule's figures: ``alpha``, ``N``, ``nu``, ``r``, ``t`` and ``d_w``, ``t_s``."""
        return {"false_alarm_probability": self.false_alarm_probability, "n_lines_tested": self.n_lines_tested,
                "dof": self.dof, "prominence_ratio": self.prominence_threshold,
                "coherence_mac": self.coherence_threshold, "coherence_lag_lines": self.coherence_lag_lines,
                "shape_mac": self.shape_mac_threshold}

    def _listed(self, include_candidates: bool) -> tuple[Peak, ...]:
        keep = ("detected", "vehicle", "merged")
        return self.candidates if include_candidates else tuple(p for p in self.candidates if p.status in keep)

    def to_dict(self, include_candidates: bool = False) -> dict:
        """Plain data; peaks ``detected``, ``vehicle`` and ``merged`` (all candidates if asked)."""
        return {"fs_hz": self.fs_hz, "nperseg": self.nperseg, "n_segments": self.n_segments,
                "resolution_hz": self.resolution_hz, "band_hz": list(self.band_hz), "thresholds": self.thresholds(),
                "sensor_x_m": list(self.sensor_x_m),
                "exclusion_bands_hz": [list(b) for b in self.exclusion_bands_hz],
                "peaks": [p.to_dict() for p in self._listed(include_candidates)]}

    def to_json(self, path: str | os.PathLike | None = None, include_candidates: bool = False) -> str:
        """:meth:`to_dict` as JSON text, written atomically to ``path`` if given."""
        text = json_text(self.to_dict(include_candidates))
        if path is not None:
            atomic_write(path, text + "\n")
        return text

    def to_csv(self, path: str | os.PathLike | None = None, include_candidates: bool = False) -> str:
        """One row per listed peak as CSV text, written atomically to ``path`` if given."""
        cols = (["frequency_hz", "line", "status", "singular_value", "floor", "prominence_ratio",
                 "prominence_threshold", "coherence_mac", "coherence_threshold", "coherence_lag_lines",
                 "merged_into_hz"] + shape_columns(self.sensor_x_m))
        rows = [[p.frequency_hz, p.line, p.status, p.singular_value, p.floor, p.prominence_ratio,
                 self.prominence_threshold, p.coherence_mac, p.coherence_threshold, p.coherence_lag_lines,
                 p.merged_into_hz]
                + list(p.shape) for p in self._listed(include_candidates)]
        text = csv_text(cols, rows)
        if path is not None:
            atomic_write(path, text)
        return text


@functools.lru_cache(maxsize=256)   # chi2.isf costs ~1 ms; a study asks the same few values again
def detection_thresholds(dof: float, n_lines: int, n_channels: int, false_alarm_probability: float
                         ) -> tuple[float, float]:
    """Prominence ratio ``r`` and coherence MAC ``t`` of the detection rule.

    Parameters
    ----------
    dof : float
        Equivalent chi-square degrees of freedom ``nu`` of one line
        (:func:`vbi.oma.fdd.welch_dof`).
    n_lines : int
        Lines searched ``N`` (Bonferroni: ``alpha / N`` per line).
    n_channels : int
        Channels ``m``.
    false_alarm_probability : float
        Family-wise false-alarm probability ``alpha`` of each test.

    Returns
    -------
    r : float
        ``chi2.isf(alpha / N, nu) / chi2.median(nu)``.
    t : float
        ``1 - alpha^(1 / (2 (m - 1)))`` (per candidate); 0 for one channel.

    Notes
    -----
    *Prominence.*  Where no mode is present a Welch estimate is ``B chi2_nu / nu``; the local
    median estimates ``B median(chi2_nu / nu)``, so a noise line exceeds ``r`` times its floor
    with probability ``alpha / N``.  For the paper's record (730,000 samples: ``K = 174``,
    ``nu ~ 330``, ``N = 4161``) ``r ~ 1.40``: the peak must stand 40 % above the local floor,
    about 5.1 standard deviations ``sqrt(2 / nu)`` of one line (the chi-square tail is
    heavier than normal).  ``s1`` of a multi-channel matrix at a noise line is the largest
    eigenvalue of a complex Wishart matrix, not exactly ``chi2``; the pure-noise tests
    measure the false-alarm rate that results.

    *Coherence.*  Where spatially white noise of similar level in every channel dominates,
    the first singular vectors at lines ``d`` apart are independent uniform unit vectors of
    ``C^m`` and ``P(MAC > t) = (1 - t)^(m - 1)``; requiring both sides,
    ``(1 - t)^(2(m - 1)) = alpha`` (``m = 3``: ``t ~ 0.68``).  The coherence test is applied
    only to candidates that already passed the prominence test, whose family-wise rate over
    the ``N`` lines is ``alpha``; so it needs ``alpha`` per candidate, not ``alpha / N``
    (which asked ``t ~ 0.96`` and rejected clear modes at 30 % noise).  This ``t`` holds for
    uncorrelated lines (Hann: ``d >= 3``); :func:`vbi.oma.thresholds.coherence_threshold`
    gives it at the smaller lags a narrow mode needs.
    """
    from scipy.stats import chi2
    a = false_alarm_probability / max(1, n_lines)
    r = float(chi2.isf(a, dof) / chi2.median(dof))
    t = 0.0 if n_channels < 2 else float(1.0 - false_alarm_probability ** (1.0 / (2.0 * (n_channels - 1))))
    return r, t


def _search_band(band_hz, df: float, nf: int, lag: int) -> tuple[int, int]:
    lo_hz, hi_hz = band_hz
    klo = max(lag, 0 if lo_hz is None else int(math.ceil(lo_hz / df - 1e-9)))
    khi = min(nf - 1 - lag, nf - 1 if hi_hz is None else int(math.floor(hi_hz / df + 1e-9)))
    if khi - klo < 2:
        raise ParameterError(
            f"detection.band_hz = {list(band_hz)!r}: leaves {max(0, khi - klo + 1)} lines to search at a "
            f"resolution of {df:.4g} Hz ({nf} lines); widen the band or refine the resolution")
    return klo, khi


def _bands(exclusion_bands_hz) -> list[tuple[float, float]]:
    bands = []
    for b in exclusion_bands_hz:
        if len(b) != 2 or not all(math.isfinite(float(v)) for v in b) or float(b[1]) < float(b[0]):
            raise ParameterError(f"exclusion band {list(b)!r}: must be a pair (low_hz, high_hz) with low <= high")
        bands.append((float(b[0]), float(b[1])))
    return bands


def detect(result: FddResult, *, false_alarm_probability: float, floor_halfwidth_relative: float,
           floor_halfwidth_min_lines: int, coherence_lag_lines: int | None,
           band_hz: tuple[float | None, float | None], sign_min_fraction: float, sensor_x_m: Any = None,
           exclusion_bands_hz: Iterable[Sequence[float]] = ()) -> Identification:
    """Find the modal peaks of an FDD result with the study's detection rule.

    Parameters
    ----------
    result : FddResult
        Spectra of the record (:func:`vbi.oma.fdd.fdd`).
    false_alarm_probability : float
        ``alpha`` of each test over the searched lines, in (0, 1).
    floor_halfwidth_relative : float
        ``rel``: the local floor is the median of ``s1`` over ``+-max(rel f, min_lines df)``.
    floor_halfwidth_min_lines : int
        ``min_lines`` of that window, lines.
    coherence_lag_lines : int or None
        ``d``; None: :func:`vbi.oma.fdd.coherence_lag` of the window (Hann: 3).
    band_hz : tuple
        Searched band ``(low, high)``, Hz, None for no limit (always within ``d`` lines of
        both ends).
    sign_min_fraction : float
        Sign rule of the shapes (:func:`vbi.oma.fdd.normalise_shape`).
    sensor_x_m : array_like, optional
        One position per channel, m (default 0, 1, 2, ...).
    exclusion_bands_hz : iterable of (low, high)
        Bands, Hz, whose accepted peaks are labelled ``vehicle``, e.g. the parked vehicle's
        :attr:`vbi.oma.rest_test.VehicleBand.band_hz`.

    Returns
    -------
    Identification
        Every candidate with its status and figures.

    Notes
    -----
    With ``s1`` the first singular value, ``u1`` the first singular vector, ``m`` channels and
    ``N`` the lines searched, every line is treated alike:

    (a) *candidate*: a local maximum, ``s1[k] > s1[k-1]`` and ``s1[k] >= s1[k+1]``;
    (b) *prominence*: ``R = s1[k] / floor > r`` (:func:`detection_thresholds`: family-wise
        ``alpha`` over the ``N`` lines);
    (c) *modal coherence* (modal domain, Brincker et al. 2001):
        ``C = min(MAC(u1[k], u1[k-d]), MAC(u1[k], u1[k+d])) > t_d``.  The lag is tied to the
        peak's own bandwidth: ``d = min(d_w, max(1, h))`` with ``h`` the lines from the peak to
        its nearer half-power point (contiguously ``s1 - floor >= (s1[k] - floor) / 2``: half
        the mode's own height above the background) and ``d_w`` the lag at
        which Welch lines are uncorrelated (Hann: 3, or ``coherence_lag_lines``).  Inside the
        half-power band the mode holds at least half its peak power, so a mode that dominates
        its peak dominates the lines compared with it; a fixed ``d_w`` compared a lightly
        damped mode (mode II: ``zeta f`` = 1.6 lines at 0.06 Hz) with lines where the noise
        dominates.  ``t_d`` is the MAC that noise lines exceed on both sides with
        probability ``alpha`` (:func:`vbi.oma.thresholds.coherence_threshold`: exact for
        uncorrelated lines, tabulated Monte Carlo for the window's correlated neighbours);
        ``alpha`` per candidate, since (b) already bounds the family-wise rate.  For one
        channel ``C = 1`` and only (b) applies;
    (d) *one mode, one peak*: candidates passing (b) and (c) are taken in decreasing ``s1``;
        a weaker one is ``merged`` into the peak of a stronger one already taken (accepted
        or itself merged: one bell with several ripples is one peak) if it is within ``d``
        lines of it, or if their singular vectors agree (MAC ``>= t_v``,
        :func:`vbi.oma.thresholds.vector_mac_threshold` at ``alpha``: 0.9 for three
        channels) and either the weaker lies
        inside the stronger's half-power band (outermost lines ``>= s1 / 2`` among the
        contiguous lines of agreeing vectors, within the floor window) or no dip below half the
        weaker's ``s1`` separates them (it is a shoulder of the stronger peak).  Two
        modes of one shape are resolved only by a dip below half power, Rayleigh's criterion;
    (e) *vehicle*: accepted peaks inside an exclusion band are labelled ``vehicle``, not
        bridge modes.

    The rule never sees reference frequencies; naming peaks after modes is
    :func:`vbi.oma.method_rows.assign_modes` (band and shape).

    References
    ----------
    Brincker, R., Zhang, L. & Andersen, P. (2001). Modal identification of output-only systems
    using frequency domain decomposition. Smart Materials and Structures 10(3), 441-445.
    """
    alpha = validate.number("detection.false_alarm_probability", false_alarm_probability, lo=0.0, hi=1.0,
                            lo_open=True, hi_open=True)
    rel = validate.number("detection.floor_halfwidth_relative", floor_halfwidth_relative, lo=0.0)
    min_lines = validate.integer("detection.floor_halfwidth_min_lines", floor_halfwidth_min_lines, lo=1)
    s1, u1, f = result.s1, result.first_vector, result.frequency_hz
    nf, m = u1.shape
    x = sensor_positions(sensor_x_m, m)
    df = result.resolution_hz
    lag_w = coherence_lag_lines or window_coherence_lag(result.window, result.nperseg)
    klo, khi = _search_band(band_hz, df, nf, lag_w)
    bands = _bands(exclusion_bands_hz)
    n_lines = khi - klo + 1
    r, _ = detection_thresholds(result.dof, n_lines, m, alpha)
    t_s = shape_mac_threshold(m, alpha)
    t_v = vector_mac_threshold(m, alpha)

    k = np.arange(klo, khi + 1)
    cand = k[(s1[k] > s1[k - 1]) & (s1[k] >= s1[k + 1])]
    floor = local_floors(s1, cand, relative_halfwidth=rel, min_lines=min_lines)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(floor > 0, s1[cand] / np.where(floor > 0, floor, 1.0), np.inf)
    prominent = ratio > r
    s1c = np.ascontiguousarray(s1, dtype=np.float64)
    mode_half = half_power_runs(s1c, cand, floor, prominent).tolist()
    half = half_power_runs(s1c, cand, np.zeros(len(cand)), prominent).tolist()
    lag = np.array([min(lag_w, max(1, min(c - lo, hi - c))) if ok else lag_w
                    for c, (lo, hi), ok in zip(cand, mode_half, prominent)], dtype=np.int64)
    if m > 1:
        ml = mac(u1[cand], u1[cand - lag])
        mr = mac(u1[cand], u1[cand + lag])
    else:
        ml = mr = np.ones(len(cand))
    coh = np.minimum(ml, mr)
    t_c = np.array([coherence_threshold(m, int(d), alpha, result.window) for d in lag])
    shapes = normalise_shape(u1[cand], x, sign_min_fraction=sign_min_fraction) if len(cand) else np.zeros((0, m))

    status = np.where(ratio <= r, "not_prominent", np.where(coh <= t_c, "not_coherent", "pass")).astype(object)
    merged_into = [None] * len(cand)
    root: dict[int, int] = {}                       # processed candidate -> the accepted peak it belongs to
    passing = np.flatnonzero(status == "pass")
    up = u1[cand[passing]]
    # singular vectors that agree (MAC of unit vectors >= t_v), as plain lists: this loop runs
    # over every pair of passing candidates
    agree = dict(zip(passing.tolist(), (np.abs(up.conj() @ up.T) ** 2 >= t_v).tolist()))
    col = {c: n for n, c in enumerate(passing.tolist())}
    cand_l, lag_l, taken = cand.tolist(), lag.tolist(), set()   # taken: the accepted peaks
    for i in sorted(passing.tolist(), key=lambda i: -s1[cand_l[i]]):
        ki = cand_l[i]
        j = next((j for j in root if _same_mode(i, j, j in taken, cand_l, lag_l, half, s1, u1, agree[i][col[j]],
                                                t_v, rel)), None)
        if j is not None:
            root[i] = root[j]
            status[i] = "merged"
            merged_into[i] = float(f[cand[root[j]]])
        else:
            root[i] = i
            taken.add(i)
            status[i] = "vehicle" if any(lo <= f[ki] <= hi for lo, hi in bands) else "detected"

    # ~1000 candidates per record: plain Python numbers first (tolist), not numpy scalars one by one
    hp = np.array(mode_half, dtype=np.int64).reshape(-1, 2)
    peaks = tuple(
        Peak(frequency_hz=fc, line=c, status=str(st), singular_value=sc, floor=fl, prominence_ratio=ra,
             coherence_mac=co, mac_left=a, mac_right=b, shape=tuple(sh), merged_into_hz=mi,
             coherence_lag_lines=lg, coherence_threshold=tc, half_power_hz=(h0, h1))
        for fc, c, st, sc, fl, ra, co, a, b, sh, mi, lg, tc, h0, h1 in zip(
            f[cand].tolist(), cand.tolist(), status, s1[cand].tolist(), floor.tolist(), ratio.tolist(),
            coh.tolist(), np.asarray(ml, float).tolist(), np.asarray(mr, float).tolist(),
            np.asarray(shapes, float).tolist(), merged_into, lag.tolist(), t_c.astype(float).tolist(),
            f[hp[:, 0]].tolist(), f[hp[:, 1]].tolist()))
    return Identification(
        fs_hz=result.fs_hz, nperseg=result.nperseg, n_segments=result.n_segments, resolution_hz=df,
        dof=result.dof, n_lines_tested=n_lines, band_hz=(float(f[klo]), float(f[khi])),
        false_alarm_probability=alpha, prominence_threshold=r,
        coherence_threshold=coherence_threshold(m, int(lag_w), alpha, result.window),
        coherence_lag_lines=int(lag_w), sensor_x_m=tuple(float(v) for v in x), exclusion_bands_hz=tuple(bands),
        candidates=peaks, fdd=result, shape_mac_threshold=t_s)


def _same_mode(i: int, j: int, j_accepted: bool, cand, lag, half, s1, u1, agree: bool, t_v: float,
               rel: float) -> bool:
    """Rule (d) for the weaker candidate ``i`` and the stronger, already processed ``j`` whose
    singular vectors agree (``agree``) or not."""
    ki, kj = cand[i], cand[j]
    if abs(ki - kj) < lag[j]:
        return True
    if not agree:
        return False
    return bool(half[i][0] <= kj <= half[i][1] or (j_accepted and _in_band_of(ki, kj, s1, u1, t_v, rel)))


def _in_band_of(k: int, k_strong: int, s1, u1, t_v: float, rel: float) -> bool:
    """Whether line ``k`` lies inside the half-power band of the stronger peak ``k_strong``: the
    outermost lines with ``s1 >= s1[k_strong] / 2`` among the contiguous lines, within
    ``+-rel * k_strong``, whose singular vectors agree with the peak's (MAC >= ``t_v``)."""
    w = max(1, int(math.ceil(rel * k_strong)))
    a, b = max(1, k_strong - w), min(len(s1) - 1, k_strong + w)
    if not a <= k <= b:
        return False
    agree = mac(u1[a:b + 1], u1[k_strong]) >= t_v
    lo = hi = k_strong - a
    while lo > 0 and agree[lo - 1]:
        lo -= 1
    while hi < len(agree) - 1 and agree[hi + 1]:
        hi += 1
    above = np.flatnonzero(s1[a + lo:a + hi + 1] >= 0.5 * s1[k_strong]) + a + lo
    return bool(above.size) and above[0] <= k <= above[-1]


def identify(x: Any, fs_hz: float, sensor_x_m: Any = None, *, settings: Settings,
             exclusion_bands_hz: Iterable[Sequence[float]] = ()) -> Identification:
    """FDD and automatic detection of one record.

    Parameters
    ----------
    x : array_like
        Record, samples x channels.
    fs_hz : float
        Sampling rate, Hz.
    sensor_x_m : array_like, optional
        One position per channel, m (default 0, 1, 2, ...), for the sign rule of the shapes.
    settings : Settings
        FDD (:meth:`Settings.fdd_options`) and detection
        (:meth:`Settings.detection_options`) settings.
    exclusion_bands_hz : iterable of (low, high)
        Bands, Hz, whose accepted peaks are labelled ``vehicle``.

    Returns
    -------
    Identification
        As :func:`detect` on :func:`vbi.oma.fdd.fdd` of ``x``.
    """
    res = fdd(x, fs_hz, **settings.fdd_options())       # checks the record
    return detect(res, sensor_x_m=sensor_x_m, exclusion_bands_hz=exclusion_bands_hz, **settings.detection_options())
