"""Output-only modal identification of the records: noise, FDD, automatic peak detection.

The study's identification side (Sections 3.1-3.2 of the paper; Tables 6 and 7).  The core
functions take plain arrays ``x`` (samples x channels), a sampling rate ``fs_hz`` and the
sensor positions, so a field record is processed exactly like a simulated one;
:func:`identify_record` wraps them for a :class:`vbi.record.Record` (``RUN.npz``).

Measurement noise (:func:`add_noise`)
    Gaussian white noise is added to every channel independently.  The paper gives the
    level as a percentage without defining it; the book uses the **std ratio**
    (``definition="std"``): ``sigma_j = p * std(x_j)``, the standard deviation of the
    added noise over that of the clean channel ``j``.  Options: ``"rms"``
    (``p * sqrt(mean(x_j**2))``, differs from std only for a nonzero mean), ``"peak"``
    (``p * max|x_j|``) and ``"common"``: the same ``sigma = p * sqrt(mean_j std(x_j)**2)``
    in every channel, ``p`` times the RMS over the ``m`` channels of their standard
    deviations.  ``common`` adds the same total noise power as ``std``
    (``sum_j sigma_j**2 = p**2 sum_j std(x_j)**2``) but spreads it equally over the
    channels, as spatially white sensor noise of one instrument type would be; ``std``
    gives the most-moving channel the most noise.  The noise has its own stream,
    independent of the traffic and of the roughness:
    ``numpy.random.SeedSequence([seed, NOISE_TAG, round(p * 1e6)])``, so the noise at one
    level is the same whichever other levels are requested (and the same standard-normal
    draws, scaled differently, whichever definition is used).

FDD (:func:`psd_matrix`, :func:`fdd`)
    Output PSD matrix ``G(f) = E[X(f) X(f)^H]`` (one-sided density, units^2/Hz) by Welch
    averaging: periodic Hann window, 50 % overlap, segment mean removed, segment length
    ``nperseg = round(fs / resolution_hz)`` (0.06 Hz at 500 Hz: 8333 samples).  The signal is
    segmented once (stride tricks), windowed, ``rfft``-ed, and the cross products summed
    with one ``einsum``.  ``G[k, i, j]`` equals ``scipy.signal.csd(x[:, j], x[:, i])``.  An SVD
    at every line (``numpy.linalg.svd`` over the stack) gives the singular-value spectra
    (Figures 3 and 6) and the first singular vectors.

Mode shapes (:func:`normalise_shape`)
    The first singular vector at a peak is rotated to real by the angle that maximises
    the norm of its real part (``theta = angle(sum u_i^2) / 2``), scaled to unit maximum
    absolute value and signed so that the component at the largest sensor position among
    those with ``|phi| >= sign_min_fraction * max|phi|`` (0.25) is positive.  This is the rule
    consistent with all three modes of Table 7 (I ``[0.71, 1, 0.71]``, II ``[-1, 0, 1]``,
    III ``[0.71, -1, 0.71]``); "largest component positive" would contradict mode III.
    :func:`mac` is the modal assurance criterion.

Detection rule (:func:`detect`) -- no target frequencies are given
    Let ``s1`` be the first singular value, ``u1`` the first singular vector, ``K`` the
    number of Welch segments, ``N`` the number of lines searched and ``alpha`` the
    family-wise false-alarm probability (settings ``detection.false_alarm_probability``,
    0.01).  Every line is treated alike:

    (a) *candidate*: a local maximum, ``s1[k] > s1[k-1]`` and ``s1[k] >= s1[k+1]``;
    (b) *prominence*: ``R = s1[k] / floor``, ``floor`` = median of ``s1`` over
        ``+-max(rel * f, min_lines * df)`` around the line.  Where no mode is present a
        Welch estimate is ``B * chi2_nu / nu`` with the equivalent degrees of freedom
        (Welch 1967) ``nu = 2K / (1 + 2 sum_j (1 - j/K) rho_j^2)``,
        ``rho_j = sum w[n] w[n + jS] / sum w^2`` (Hann, 50 %: ``rho_1 = 1/6``,
        ``nu ~ 1.89 K``), computed from the actual window.  The median estimates
        ``B * median(chi2_nu / nu)``, so the threshold is
        ``r = chi2.isf(alpha / N, nu) / chi2.median(nu)`` (Bonferroni over the ``N`` lines).
        For the paper's record (730,000 samples: ``K = 174``, ``nu ~ 330``, ``N = 4161``)
        ``r ~ 1.40``: the peak must stand 40 % above the local floor, about 5.1 standard
        deviations ``sqrt(2 / nu)`` of one line (the chi-square tail is heavier than normal).
        ``s1`` of a multi-channel matrix at a noise line is the largest eigenvalue of a
        complex Wishart matrix, not exactly ``chi2``; the pure-noise tests measure the
        false-alarm rate that results.
    (c) *modal coherence* (modal domain, Brincker et al.): ``C = min(MAC(u1[k], u1[k-d]),
        MAC(u1[k], u1[k+d]))`` with ``d`` the smallest lag at which Welch estimates of the
        window are uncorrelated (squared spectral correlation < 0.01; Hann: ``d = 3``, since
        its correlations at 1, 2, 3 lines are 2/3, 1/6, 0).  Where spatially white noise of
        similar level in every channel dominates, ``u1`` at lines ``d`` apart are independent
        uniform unit vectors of ``C^m`` and ``P(MAC > t) = (1 - t)^(m-1)``; both sides:
        ``(1 - t)^(2(m-1)) = alpha / N``, so ``t = 1 - (alpha / N)^(1 / (2(m-1)))``
        (``m = 3``: ``t ~ 0.96``).  For a single channel ``C = 1`` trivially: only the
        prominence test applies.
    (d) *one mode, one peak*: candidates passing (b) and (c) are taken in decreasing ``s1``;
        one is a separate peak only if it is at least ``d`` lines from every accepted peak
        and the valley of ``s1`` between them falls below ``s1[k] / r`` (a shallower dip is
        within the estimation scatter of one peak); otherwise it is *merged*.
    (e) *vehicle*: accepted peaks inside an exclusion band are labelled ``vehicle`` and
        are not bridge modes.

    A reference mode with no detected peak near it is reported *undetected*, with the
    figures of the strongest candidate near it (why it failed).

Vehicle discrimination (:func:`characterise_vehicle`, :func:`vehicle_band`)
    The parked instrumented vehicle is a sprung mass (``params.instrumented``) with its
    wheel on rigid ground.  Its body acceleration under white-noise ground acceleration
    (the base-excitation path it has on the bridge) is computed exactly in discrete time
    (zero-order-hold discretisation of the 1-DOF state space, ``scipy.signal.cont2discrete``,
    run with ``lfilter``), seeded with ``SeedSequence([seed, VEHICLE_TAG])``, at the record's
    ``fs`` and duration.  :func:`vehicle_band` analyses that record (or a measured record
    of the parked vehicle) with the same FDD (single channel, same resolution and window).
    The rest test is a controlled experiment with one response peak and no competing
    modes, so its peak and band are read from the spectrum directly rather than with the
    detection rule, whose local floor window (``+-max(rel * f, min_lines * df)``) is sized
    for lightly damped bridge modes: the vehicle's peak (``zeta ~ 0.27``, about 0.34 Hz
    wide) fills that window at fine resolutions, and then nothing passes.

    (1) *averaging*: a resolution finer than the peak needs only adds scatter (fewer Welch
        segments), so ``2h + 1`` adjacent lines are averaged: ``h`` grows from 0 as long as
        ``(2h + 1) df <= REST_AVERAGING_FRACTION * W(h)``, the averaged lines spanning at
        most a quarter of the half-power width ``W(h)`` of the spectrum averaged so.  This
        makes the band nearly independent of the resolution; for the paper's vehicle
        (``W ~ 0.34 Hz``) nothing is averaged unless ``df < W / 12 ~ 0.03 Hz``.
    (2) *peak*: the maximum of the (averaged) ``s1`` over the lines above 0 Hz; it must lie
        at least ``d`` lines (the coherence lag, 3 for Hann) above 0 Hz, else the
        resolution does not resolve it from the segment mean / drift and ParameterError
        names the resolution needed.
    (3) *band*: the half-power band, from the lowest to the highest frequency at which
        ``s1`` is above half its peak value (outermost -3 dB crossings, linearly
        interpolated; 0 Hz if the band reaches the first line).  Every frequency at which
        the parked vehicle responds within 3 dB of its maximum is excluded, and a noisy
        dip inside the band does not cut it short.
    (4) *sanity check*: the half-power level must stand clearly above the record's
        high-frequency floor (the median of ``s1`` over the upper half of the lines):
        ``s1_peak / 2 > r * floor``, ``r`` the prominence threshold of the detection rule
        for the lines searched (the level a white-noise record's maximum exceeds with
        probability ``alpha``), so that the band's edges are not set by noise.  Otherwise
        ParameterError.

    At the paper's 0.06 Hz this gives the same peak and band as the former
    detection-rule procedure (0.540 Hz, [0.357, 0.700] Hz for the book's record);
    ``VehicleBand.prominence_ratio`` is now ``s1_peak / floor`` of check (4).

Results are plain dataclasses (:class:`Peak`, :class:`Identification`,
:class:`VehicleBand`, :class:`ModeRow`, :class:`IdentificationTable`) with ``to_dict``,
``to_json`` and ``to_csv``.  :func:`match_modes` names detected peaks "Mode I, II, III" by
the nearest bare-beam frequency (presentation only); :func:`compare_with_paper` compares a
table with ``parameters/paper_results.yaml`` cell by cell.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import vehicles
from .csvio import atomic_write
from .errors import InputFileError, ParameterError

NOISE_TAG = 0x4E4F4953    # "NOIS": noise streams never coincide with traffic/roughness streams
VEHICLE_TAG = 0x56454849  # "VEHI": the parked-vehicle characterisation record
NOISE_DEFINITIONS = ("std", "rms", "peak", "common")
REST_AVERAGING_FRACTION = 0.25  # rest test: averaged lines span <= 1/4 of the half-power width
EXCITATIONS = ("ground_acceleration", "body_force")
STATUSES = ("detected", "vehicle", "merged", "not_prominent", "not_coherent")

_ROOT = Path(__file__).resolve().parent.parent


def default_settings_path() -> Path:
    return _ROOT / "parameters" / "identification.yaml"


def default_paper_results_path() -> Path:
    return _ROOT / "parameters" / "paper_results.yaml"


# ============================================================================ settings
def _num(path: str, v: Any, *, lo: float | None = None, hi: float | None = None, lo_open=False,
         hi_open=False, integer=False, allow_none=False):
    if v is None and allow_none:
        return None
    ok = (isinstance(v, int) and not isinstance(v, bool)) if integer else (
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool))
    if ok and not integer:
        ok = math.isfinite(float(v))
    if ok:
        x = int(v) if integer else float(v)
        ok = not ((lo is not None and (x <= lo if lo_open else x < lo))
                  or (hi is not None and (x >= hi if hi_open else x > hi)))
    if not ok:
        rng = []
        if lo is not None:
            rng.append(f"{'>' if lo_open else '>='} {lo:g}")
        if hi is not None:
            rng.append(f"{'<' if hi_open else '<='} {hi:g}")
        what = "an integer" if integer else "a number"
        extra = " or null" if allow_none else ""
        raise ParameterError(f"{path} = {v!r}: must be {what}{(' ' + ' and '.join(rng)) if rng else ''}{extra}")
    return x


def _choice(path: str, v: Any, allowed: Sequence[str]) -> str:
    if not isinstance(v, str) or v not in allowed:
        raise ParameterError(f"{path} = {v!r}: must be one of {', '.join(allowed)}")
    return v


def _section(path: str, d: Any, keys: Sequence[str]) -> Mapping:
    if not isinstance(d, Mapping):
        raise ParameterError(f"{path} = {d!r}: must be a mapping with keys {', '.join(keys)}")
    for k in d:
        if k not in keys:
            raise ParameterError(f"{path}.{k}: unknown key; allowed keys are {', '.join(keys)}")
    for k in keys:
        if k not in d:
            raise ParameterError(f"{path}.{k}: missing key")
    return d


def check_noise_levels(levels: Any, path: str = "noise levels") -> tuple[float, ...]:
    """Validate noise levels p (>= 0, finite); returns a tuple of floats."""
    if isinstance(levels, (int, float)) and not isinstance(levels, bool):
        levels = [levels]
    if not isinstance(levels, (list, tuple, np.ndarray)) or len(levels) == 0:
        raise ParameterError(f"{path} = {levels!r}: must be a non-empty list of levels p >= 0 (0.1 = 10 %)")
    out = tuple(_num(f"{path}[{i}]", v, lo=0.0) for i, v in enumerate(levels))
    if len(set(out)) != len(out):
        raise ParameterError(f"{path} = {list(out)!r}: each level may appear only once")
    return out


@dataclass(frozen=True)
class Settings:
    """Identification settings (``parameters/identification.yaml``); see that file for the
    origin of every value."""
    noise_levels: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3)
    noise_definition: str = "std"
    resolution_hz: float = 0.06
    window: str = "hann"
    overlap: float = 0.5
    detrend: str = "constant"
    false_alarm_probability: float = 0.01
    floor_halfwidth_relative: float = 0.25
    floor_halfwidth_min_lines: int = 16
    coherence_lag_lines: int | None = None
    band_hz: tuple[float | None, float | None] = (None, None)
    sign_min_fraction: float = 0.25
    vehicle_excitation: str = "ground_acceleration"
    vehicle_duration_s: float | None = None
    n_reference_modes: int = 3
    match_relative_tolerance: float = 0.05
    source: str = field(default="", compare=False)

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "") -> "Settings":
        w = source or "identification settings"
        d = _section(w, d, ("noise", "fdd", "detection", "shape", "vehicle", "matching"))
        no = _section("noise", d["noise"], ("levels", "definition"))
        fd = _section("fdd", d["fdd"], ("resolution_hz", "window", "overlap", "detrend"))
        de = _section("detection", d["detection"], ("false_alarm_probability", "floor_halfwidth_relative",
                                                    "floor_halfwidth_min_lines", "coherence_lag_lines", "band_hz"))
        sh = _section("shape", d["shape"], ("sign_min_fraction",))
        ve = _section("vehicle", d["vehicle"], ("excitation", "duration_s"))
        ma = _section("matching", d["matching"], ("n_reference_modes", "relative_tolerance"))
        band = de["band_hz"]
        if not isinstance(band, (list, tuple)) or len(band) != 2:
            raise ParameterError(f"detection.band_hz = {band!r}: must be a pair [low, high] (Hz, null = no limit)")
        lo = _num("detection.band_hz[0]", band[0], lo=0.0, allow_none=True)
        hi = _num("detection.band_hz[1]", band[1], lo=0.0, lo_open=True, allow_none=True)
        if lo is not None and hi is not None and hi <= lo:
            raise ParameterError(f"detection.band_hz = {list(band)!r}: high must exceed low")
        window = fd["window"]
        if not isinstance(window, str):
            raise ParameterError(f"fdd.window = {window!r}: must be a scipy.signal window name such as hann")
        try:
            import scipy.signal
            scipy.signal.get_window(window, 16)
        except Exception:
            raise ParameterError(f"fdd.window = {window!r}: not a window scipy.signal.get_window knows") from None
        return cls(
            noise_levels=check_noise_levels(no["levels"], "noise.levels"),
            noise_definition=_choice("noise.definition", no["definition"], NOISE_DEFINITIONS),
            resolution_hz=_num("fdd.resolution_hz", fd["resolution_hz"], lo=0.0, lo_open=True),
            window=window,
            overlap=_num("fdd.overlap", fd["overlap"], lo=0.0, hi=1.0, hi_open=True),
            detrend=_choice("fdd.detrend", fd["detrend"], ("constant", "none")),
            false_alarm_probability=_num("detection.false_alarm_probability", de["false_alarm_probability"],
                                         lo=0.0, hi=1.0, lo_open=True, hi_open=True),
            floor_halfwidth_relative=_num("detection.floor_halfwidth_relative", de["floor_halfwidth_relative"],
                                          lo=0.0),
            floor_halfwidth_min_lines=_num("detection.floor_halfwidth_min_lines", de["floor_halfwidth_min_lines"],
                                           lo=1, integer=True),
            coherence_lag_lines=_num("detection.coherence_lag_lines", de["coherence_lag_lines"], lo=1,
                                     integer=True, allow_none=True),
            band_hz=(lo, hi),
            sign_min_fraction=_num("shape.sign_min_fraction", sh["sign_min_fraction"], lo=0.0, hi=1.0,
                                   lo_open=True),
            vehicle_excitation=_choice("vehicle.excitation", ve["excitation"], EXCITATIONS),
            vehicle_duration_s=_num("vehicle.duration_s", ve["duration_s"], lo=0.0, lo_open=True, allow_none=True),
            n_reference_modes=_num("matching.n_reference_modes", ma["n_reference_modes"], lo=1, hi=50, integer=True),
            match_relative_tolerance=_num("matching.relative_tolerance", ma["relative_tolerance"], lo=0.0,
                                          lo_open=True, hi=0.5),
            source=source,
        )

    def to_dict(self) -> dict:
        return {
            "noise": {"levels": list(self.noise_levels), "definition": self.noise_definition},
            "fdd": {"resolution_hz": self.resolution_hz, "window": self.window, "overlap": self.overlap,
                    "detrend": self.detrend},
            "detection": {"false_alarm_probability": self.false_alarm_probability,
                          "floor_halfwidth_relative": self.floor_halfwidth_relative,
                          "floor_halfwidth_min_lines": self.floor_halfwidth_min_lines,
                          "coherence_lag_lines": self.coherence_lag_lines,
                          "band_hz": list(self.band_hz)},
            "shape": {"sign_min_fraction": self.sign_min_fraction},
            "vehicle": {"excitation": self.vehicle_excitation, "duration_s": self.vehicle_duration_s},
            "matching": {"n_reference_modes": self.n_reference_modes,
                         "relative_tolerance": self.match_relative_tolerance},
        }

    def replace(self, **changes) -> "Settings":
        """A copy with some fields changed, revalidated."""
        d = dataclasses.replace(self, **changes)
        return Settings.from_dict(d.to_dict(), source=self.source)


def load_settings(path: str | os.PathLike | None = None) -> Settings:
    """Read ``parameters/identification.yaml`` (or ``path``) into validated :class:`Settings`."""
    from .parameters import read_yaml
    p = Path(path) if path is not None else default_settings_path()
    return Settings.from_dict(read_yaml(p, "identification settings"), source=str(p))


# ============================================================================ input checks
def _as_channels(x: Any, name: str = "x") -> np.ndarray:
    """(samples, channels) float array with finite samples, else ParameterError."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a numeric array (samples x channels)") from None
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ParameterError(f"{name}: shape {a.shape} is not (samples x channels)")
    if a.shape[1] == 0:
        raise ParameterError(f"{name}: has no channels")
    if a.shape[0] < 2:
        raise ParameterError(f"{name}: has {a.shape[0]} samples; a record needs many segments of samples")
    bad = ~np.isfinite(a)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        what = "NaN" if np.isnan(a[i, j]) else "inf"
        raise ParameterError(f"{name}: sample {i} of channel {j} is {what} "
                             f"({int(bad.sum())} non-finite samples); records must be finite")
    return a


def _check_fs(fs_hz: Any) -> float:
    return _num("fs_hz", fs_hz, lo=0.0, lo_open=True)


def _positions(sensor_x_m: Any, m: int) -> np.ndarray:
    if sensor_x_m is None:
        return np.arange(m, dtype=float)
    x = np.atleast_1d(np.asarray(sensor_x_m, dtype=float))
    if x.ndim != 1 or x.size != m:
        raise ParameterError(f"sensor_x_m = {np.asarray(sensor_x_m).tolist()!r}: {x.size} positions for {m} "
                             f"channels; give one position per channel (column)")
    if not np.all(np.isfinite(x)):
        raise ParameterError(f"sensor_x_m = {x.tolist()!r}: positions must be finite")
    return x


# ============================================================================ noise
def noise_generator(seed: int, level: float) -> np.random.Generator:
    """The noise stream of one level: ``SeedSequence([seed, NOISE_TAG, round(level * 1e6)])``."""
    seed = _num("seed", seed, lo=0, integer=True)
    return np.random.default_rng(np.random.SeedSequence([seed, NOISE_TAG, int(round(level * 1e6))]))


def noise_sigma(x: np.ndarray, level: float, definition: str = "std") -> np.ndarray:
    """Per-channel standard deviation of the noise at level ``p`` (see module docstring).

    ``definition``: ``"std"`` ``p * std(x_j)``; ``"rms"`` ``p * sqrt(mean(x_j**2))``;
    ``"peak"`` ``p * max|x_j|``; ``"common"`` ``p * sqrt(mean_j std(x_j)**2)`` in every
    channel.  Returns an array of one sigma per channel (units of ``x``).
    """
    _choice("noise definition", definition, NOISE_DEFINITIONS)
    a = _as_channels(x)
    level = _num("noise level", level, lo=0.0)
    if definition == "std":
        ref = a.std(axis=0)
    elif definition == "rms":
        ref = np.sqrt(np.mean(a * a, axis=0))
    elif definition == "peak":
        ref = np.abs(a).max(axis=0)
    else:  # common: one sigma for all channels, same total noise power as "std"
        ref = np.full(a.shape[1], math.sqrt(float(np.mean(a.var(axis=0)))))
    return level * ref


def add_noise(x: Any, level: float, *, seed: int | None = None, rng: np.random.Generator | None = None,
              definition: str = "std") -> np.ndarray:
    """``x`` plus Gaussian white noise of level ``p = level`` in every channel.

    Parameters
    ----------
    x : array (samples, channels)
        Clean record (any units).
    level : float
        ``p >= 0``; with ``definition="std"`` (the book's) the noise standard deviation is
        ``p * std(x_j)`` for channel ``j`` (0.1 = "10 % noise").
    seed : int
        Noise seed; the stream is :func:`noise_generator` ``(seed, level)``.  Give either
        ``seed`` or ``rng``.
    definition : "std" | "rms" | "peak" | "common"
        Meaning of ``p`` (module docstring; :func:`noise_sigma`).  ``"common"``: equal
        ``sigma = p * sqrt(mean_j std(x_j)**2)`` in every channel.

    Returns a new array; ``level == 0`` returns a copy of ``x`` and draws nothing.
    """
    level = _num("noise level", level, lo=0.0)
    a = _as_channels(x)
    if level == 0.0:
        return a.copy()
    if (seed is None) == (rng is None):
        raise ParameterError("add_noise: give exactly one of seed (int) or rng (numpy Generator)")
    g = rng if rng is not None else noise_generator(seed, level)
    sig = noise_sigma(a, level, definition)
    return a + g.standard_normal(a.shape) * sig


# ============================================================================ FDD
def segment_length(fs_hz: float, resolution_hz: float) -> int:
    """``nperseg = round(fs / resolution)`` (Section 3.1: 0.06 Hz)."""
    fs_hz = _check_fs(fs_hz)
    resolution_hz = _num("resolution_hz", resolution_hz, lo=0.0, lo_open=True)
    return max(1, int(round(fs_hz / resolution_hz)))


def _window(window: str, nperseg: int) -> np.ndarray:
    import scipy.signal
    try:
        return np.asarray(scipy.signal.get_window(window, nperseg), dtype=float)
    except Exception:
        raise ParameterError(f"window = {window!r}: not a window scipy.signal.get_window knows") from None


def welch_dof(w: np.ndarray, step: int, n_segments: int) -> float:
    """Equivalent chi-square degrees of freedom of a Welch estimate (Welch 1967).

    ``nu = 2K / (1 + 2 sum_{j=1}^{K-1} (1 - j/K) rho_j^2)``, ``rho_j = sum w[n] w[n + j step] / sum w^2``.
    """
    n = len(w)
    K = int(n_segments)
    e = float(np.sum(w * w))
    acc = 0.0
    for j in range(1, K):
        lag = j * step
        if lag >= n:
            break
        rho = float(np.sum(w[:n - lag] * w[lag:])) / e
        acc += (1.0 - j / K) * rho * rho
    return 2.0 * K / (1.0 + 2.0 * acc)


def coherence_lag(w: np.ndarray, tol: float = 0.01) -> int:
    """Smallest line lag ``d`` with squared spectral correlation of the window below ``tol``.

    The Welch estimates at lines ``k`` and ``k + d`` correlate through
    ``|sum w^2 exp(-2 pi i d n / N)| / sum w^2`` (Hann: 2/3, 1/6, 0 for d = 1, 2, 3).
    """
    n = len(w)
    w2 = w * w
    e = float(w2.sum())
    spec = np.abs(np.fft.fft(w2)) / e
    for d in range(1, n // 2):
        if spec[d] ** 2 < tol:
            return d
    return max(1, n // 2)


def _segment_plan(n: int, fs_hz: float, resolution_hz: float, overlap: float) -> tuple[int, int, int]:
    nperseg = segment_length(fs_hz, resolution_hz)
    if nperseg > n:
        raise ParameterError(
            f"resolution_hz = {resolution_hz:g}: needs segments of round(fs/resolution) = {nperseg} samples, "
            f"but the record has only {n} samples ({n / fs_hz:.4g} s); the finest resolution this record "
            f"allows is {fs_hz / n:.4g} Hz")
    if nperseg < 16:
        raise ParameterError(f"resolution_hz = {resolution_hz:g}: too coarse for fs = {fs_hz:g} Hz "
                             f"({nperseg} samples per segment, fewer than 16)")
    noverlap = int(nperseg * overlap)
    if noverlap >= nperseg:
        noverlap = nperseg - 1
    step = nperseg - noverlap
    K = 1 + (n - nperseg) // step
    return nperseg, noverlap, K


def _spectra(x: np.ndarray, fs_hz: float, resolution_hz: float, window: str, overlap: float, detrend: str):
    """Windowed segment spectra X (channels, segments, lines) and the plan."""
    import scipy.fft
    n, m = x.shape
    nperseg, noverlap, K = _segment_plan(n, fs_hz, resolution_hz, overlap)
    step = nperseg - noverlap
    w = _window(window, nperseg)
    xt = np.ascontiguousarray(x.T)                       # contiguous along time: fast segments
    seg = np.lib.stride_tricks.sliding_window_view(xt, nperseg, axis=1)[:, :(K - 1) * step + 1:step]
    X = scipy.fft.rfft(seg * w, axis=-1, workers=-1)
    if detrend == "constant":
        # rfft((s - mean) w) = rfft(s w) - mean rfft(w): one pass over the data instead of two
        X -= seg.mean(axis=-1)[..., None] * np.fft.rfft(w)[None, None, :]
    return X, w, nperseg, noverlap, K


def psd_matrix(x: Any, fs_hz: float, *, resolution_hz: float = 0.06, window: str = "hann",
               overlap: float = 0.5, detrend: str = "constant") -> tuple[np.ndarray, np.ndarray]:
    """One-sided output PSD matrix by Welch averaging.

    Returns ``(f_hz, G)`` with ``G`` of shape (lines, channels, channels), ``G[k] = E[X X^H]``
    (units^2/Hz); ``G[k, i, j] == scipy.signal.csd(x[:, j], x[:, i], ...)[1][k]``.
    """
    fs_hz = _check_fs(fs_hz)
    a = _as_channels(x)
    _choice("detrend", detrend, ("constant", "none"))
    X, w, nperseg, noverlap, K = _spectra(a, fs_hz, resolution_hz, window, overlap, detrend)
    G = _cross(X, w, fs_hz, nperseg, K)
    return np.fft.rfftfreq(nperseg, 1.0 / fs_hz), G


def _cross(X: np.ndarray, w: np.ndarray, fs_hz: float, nperseg: int, K: int) -> np.ndarray:
    G = np.einsum("ikf,jkf->fij", X, X.conj(), optimize=True)
    scale = np.full(G.shape[0], 2.0 / (fs_hz * float(np.sum(w * w)) * K))
    scale[0] /= 2.0
    if nperseg % 2 == 0:
        scale[-1] /= 2.0
    G *= scale[:, None, None]
    return G


@dataclass(frozen=True)
class FddResult:
    """Singular-value spectra of the output PSD matrix (for the plots and the detection)."""
    frequency_hz: np.ndarray      # (lines,)
    singular_values: np.ndarray   # (lines, channels), descending at each line
    first_vector: np.ndarray      # (lines, channels) complex, first left singular vector
    fs_hz: float
    nperseg: int
    noverlap: int
    n_segments: int
    dof: float                    # equivalent chi-square degrees of freedom of one line
    window: str

    @property
    def resolution_hz(self) -> float:
        return self.fs_hz / self.nperseg

    @property
    def s1(self) -> np.ndarray:
        return self.singular_values[:, 0]

    @property
    def n_channels(self) -> int:
        return self.singular_values.shape[1]


def fdd(x: Any, fs_hz: float, *, resolution_hz: float = 0.06, window: str = "hann", overlap: float = 0.5,
        detrend: str = "constant") -> FddResult:
    """Frequency Domain Decomposition of ``x`` (samples x channels) sampled at ``fs_hz``.

    ``resolution_hz``: target line spacing; ``nperseg = round(fs/resolution)``.  Returns the
    singular values and first singular vectors of the PSD matrix at every line.
    """
    fs_hz = _check_fs(fs_hz)
    a = _as_channels(x)
    _choice("detrend", detrend, ("constant", "none"))
    X, w, nperseg, noverlap, K = _spectra(a, fs_hz, resolution_hz, window, overlap, detrend)
    G = _cross(X, w, fs_hz, nperseg, K)
    u, s, _ = np.linalg.svd(G)
    return FddResult(frequency_hz=np.fft.rfftfreq(nperseg, 1.0 / fs_hz), singular_values=s,
                     first_vector=np.ascontiguousarray(u[:, :, 0]), fs_hz=fs_hz, nperseg=nperseg,
                     noverlap=noverlap, n_segments=K, dof=welch_dof(w, nperseg - noverlap, K), window=window)


# ============================================================================ shapes
def mac(a: Any, b: Any) -> np.ndarray | float:
    """Modal assurance criterion ``|a^H b|^2 / ((a^H a)(b^H b))`` over the last axis."""
    a = np.asarray(a)
    b = np.asarray(b)
    num = np.abs(np.sum(a.conj() * b, axis=-1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=-1) * np.sum(np.abs(b) ** 2, axis=-1)
    out = np.divide(num, den, out=np.zeros(np.broadcast(num, den).shape), where=den > 0)
    return float(out) if out.ndim == 0 else out


def normalise_shape(u: Any, sensor_x_m: Any = None, *, sign_min_fraction: float = 0.25) -> np.ndarray:
    """Real mode shape(s) with the paper's normalisation (module docstring).

    ``u``: complex vector(s), shape (..., channels).  Rotated to real, unit maximum
    absolute value, and the component at the largest position among those with
    ``|phi| >= sign_min_fraction * max|phi|`` made positive.
    """
    u = np.asarray(u)
    squeeze = u.ndim == 1
    u = np.atleast_2d(u).astype(complex)
    m = u.shape[-1]
    x = np.arange(m, dtype=float) if sensor_x_m is None else np.asarray(sensor_x_m, dtype=float)
    theta = 0.5 * np.angle(np.sum(u * u, axis=-1))
    phi = np.real(u * np.exp(-1j * theta)[..., None])
    amax = np.abs(phi).max(axis=-1)
    safe = np.where(amax > 0, amax, 1.0)
    phi = phi / safe[..., None]
    order = np.argsort(x, kind="stable")
    sig = np.abs(phi[..., order]) >= sign_min_fraction * (amax > 0)[..., None]
    last = m - 1 - np.argmax(sig[..., ::-1], axis=-1)          # last significant in position order
    pick = np.take_along_axis(phi[..., order], last[..., None], axis=-1)[..., 0]
    phi = np.where((pick < 0)[..., None], -phi, phi)
    return phi[0] if squeeze else phi


# ============================================================================ detection
@dataclass(frozen=True)
class Peak:
    """One candidate line of ``s1`` and the figures behind its status."""
    frequency_hz: float
    line: int
    status: str                  # detected | vehicle | merged | not_prominent | not_coherent
    singular_value: float        # s1 at the line
    floor: float                 # local median of s1
    prominence_ratio: float      # s1 / floor
    coherence_mac: float         # min of the two MACs below (1 for one channel)
    mac_left: float
    mac_right: float
    shape: tuple[float, ...]     # normalised real shape at the sensor positions
    merged_into_hz: float | None = None

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["shape"] = list(self.shape)
        return d


@dataclass(frozen=True)
class Identification:
    """Result of :func:`detect` for one record (one noise level)."""
    noise_level: float | None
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

    @property
    def peaks(self) -> tuple[Peak, ...]:
        """Detected bridge peaks (status ``detected``), by frequency."""
        return tuple(p for p in self.candidates if p.status == "detected")

    @property
    def vehicle_peaks(self) -> tuple[Peak, ...]:
        return tuple(p for p in self.candidates if p.status == "vehicle")

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.array([p.frequency_hz for p in self.peaks])

    @property
    def shapes(self) -> np.ndarray:
        """(n_peaks, channels) shapes of the detected bridge peaks."""
        return np.array([p.shape for p in self.peaks]).reshape(-1, len(self.sensor_x_m))

    def thresholds(self) -> dict:
        return {"false_alarm_probability": self.false_alarm_probability, "n_lines_tested": self.n_lines_tested,
                "dof": self.dof, "prominence_ratio": self.prominence_threshold,
                "coherence_mac": self.coherence_threshold, "coherence_lag_lines": self.coherence_lag_lines}

    def to_dict(self, include_candidates: bool = False) -> dict:
        keep = ("detected", "vehicle", "merged")
        cands = self.candidates if include_candidates else tuple(p for p in self.candidates if p.status in keep)
        return {"noise_level": self.noise_level, "fs_hz": self.fs_hz, "nperseg": self.nperseg,
                "n_segments": self.n_segments, "resolution_hz": self.resolution_hz,
                "band_hz": list(self.band_hz), "thresholds": self.thresholds(),
                "sensor_x_m": list(self.sensor_x_m),
                "exclusion_bands_hz": [list(b) for b in self.exclusion_bands_hz],
                "peaks": [p.to_dict() for p in cands]}

    def to_json(self, path: str | os.PathLike | None = None, include_candidates: bool = False) -> str:
        text = json.dumps(_plain(self.to_dict(include_candidates)), indent=2)
        if path is not None:
            atomic_write(path, text + "\n")
        return text

    def to_csv(self, path: str | os.PathLike | None = None, include_candidates: bool = False) -> str:
        """One row per peak (detected and vehicle; all candidates if asked)."""
        cands = self.candidates if include_candidates else tuple(
            p for p in self.candidates if p.status in ("detected", "vehicle", "merged"))
        m = len(self.sensor_x_m)
        cols = (["noise_level", "frequency_hz", "line", "status", "singular_value", "floor", "prominence_ratio",
                 "prominence_threshold", "coherence_mac", "coherence_threshold", "merged_into_hz"]
                + [f"s{i + 1}" for i in range(m)])
        rows = []
        for p in cands:
            rows.append([self.noise_level, p.frequency_hz, p.line, p.status, p.singular_value, p.floor,
                         p.prominence_ratio, self.prominence_threshold, p.coherence_mac, self.coherence_threshold,
                         p.merged_into_hz] + list(p.shape))
        text = _csv_text(cols, rows)
        if path is not None:
            atomic_write(path, text)
        return text


def detection_thresholds(dof: float, n_lines: int, n_channels: int, false_alarm_probability: float
                         ) -> tuple[float, float]:
    """(prominence ratio r, coherence MAC t) of the detection rule (module docstring)."""
    from scipy.stats import chi2
    a = false_alarm_probability / max(1, n_lines)
    r = float(chi2.isf(a, dof) / chi2.median(dof))
    t = 0.0 if n_channels < 2 else float(1.0 - a ** (1.0 / (2.0 * (n_channels - 1))))
    return r, t


def _floors(s1: np.ndarray, lines: np.ndarray, df: float, rel: float, min_lines: int) -> np.ndarray:
    nf = len(s1)
    out = np.empty(len(lines))
    half = np.maximum(np.ceil(rel * lines), min_lines).astype(np.int64)   # rel * f / df = rel * line
    for i, (k, h) in enumerate(zip(lines, half)):
        out[i] = np.median(s1[max(1, k - h):min(nf, k + h + 1)])         # line 0 (DC) carries no information
    return out


def detect(result: FddResult, *, sensor_x_m: Any = None, settings: Settings | None = None,
           exclusion_bands_hz: Iterable[Sequence[float]] = (), noise_level: float | None = None) -> Identification:
    """Find the modal peaks of an FDD result with the detection rule of the module docstring.

    ``exclusion_bands_hz``: bands ``(low, high)`` whose accepted peaks are labelled
    ``vehicle`` (e.g. ``[characterise_vehicle(...).band_hz]``).  No target frequencies are used.
    """
    st = settings or load_settings()
    s1 = result.s1
    u1 = result.first_vector
    nf, m = u1.shape
    x = _positions(sensor_x_m, m)
    df = result.resolution_hz
    lag = st.coherence_lag_lines or coherence_lag(_window(result.window, result.nperseg))
    lo_hz, hi_hz = st.band_hz
    klo = max(lag, 0 if lo_hz is None else int(math.ceil(lo_hz / df - 1e-9)))
    khi = min(nf - 1 - lag, nf - 1 if hi_hz is None else int(math.floor(hi_hz / df + 1e-9)))
    if khi - klo < 2:
        raise ParameterError(
            f"detection.band_hz = {list(st.band_hz)!r}: leaves {max(0, khi - klo + 1)} lines to search at a "
            f"resolution of {df:.4g} Hz ({nf} lines); widen the band or refine the resolution")
    bands = []
    for b in exclusion_bands_hz:
        if len(b) != 2 or not all(math.isfinite(float(v)) for v in b) or float(b[1]) < float(b[0]):
            raise ParameterError(f"exclusion band {list(b)!r}: must be a pair (low_hz, high_hz) with low <= high")
        bands.append((float(b[0]), float(b[1])))
    n_lines = khi - klo + 1
    r, t = detection_thresholds(result.dof, n_lines, m, st.false_alarm_probability)

    k = np.arange(klo, khi + 1)
    cand = k[(s1[k] > s1[k - 1]) & (s1[k] >= s1[k + 1])]
    f = result.frequency_hz
    floor = _floors(s1, cand, df, st.floor_halfwidth_relative, st.floor_halfwidth_min_lines)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(floor > 0, s1[cand] / np.where(floor > 0, floor, 1.0), np.inf)
    if m > 1:
        ml = mac(u1[cand], u1[cand - lag])
        mr = mac(u1[cand], u1[cand + lag])
    else:
        ml = mr = np.ones(len(cand))
    coh = np.minimum(ml, mr)
    shapes = normalise_shape(u1[cand], x, sign_min_fraction=st.sign_min_fraction) if len(cand) else np.zeros((0, m))

    status = np.where(ratio <= r, "not_prominent", np.where(coh <= t, "not_coherent", "pass")).astype(object)
    merged_into = [None] * len(cand)
    accepted: list[int] = []
    for i in sorted(np.flatnonzero(status == "pass"), key=lambda i: -s1[cand[i]]):
        ki = cand[i]
        for j in accepted:
            kj = cand[j]
            a, b = (ki, kj) if ki < kj else (kj, ki)
            valley = s1[a + 1:b].min() if b - a > 1 else s1[ki]
            if b - a < lag or valley * r >= s1[ki]:
                status[i] = "merged"
                merged_into[i] = float(f[kj])
                break
        else:
            accepted.append(i)
            fi = f[ki]
            status[i] = "vehicle" if any(lo <= fi <= hi for lo, hi in bands) else "detected"

    peaks = tuple(
        Peak(frequency_hz=float(f[c]), line=int(c), status=str(status[i]), singular_value=float(s1[c]),
             floor=float(floor[i]), prominence_ratio=float(ratio[i]), coherence_mac=float(coh[i]),
             mac_left=float(ml[i]), mac_right=float(mr[i]), shape=tuple(float(v) for v in shapes[i]),
             merged_into_hz=merged_into[i])
        for i, c in enumerate(cand))
    return Identification(
        noise_level=noise_level, fs_hz=result.fs_hz, nperseg=result.nperseg, n_segments=result.n_segments,
        resolution_hz=df, dof=result.dof, n_lines_tested=n_lines, band_hz=(float(f[klo]), float(f[khi])),
        false_alarm_probability=st.false_alarm_probability, prominence_threshold=r, coherence_threshold=t,
        coherence_lag_lines=int(lag), sensor_x_m=tuple(float(v) for v in x), exclusion_bands_hz=tuple(bands),
        candidates=peaks, fdd=result)


def identify(x: Any, fs_hz: float, sensor_x_m: Any = None, *, settings: Settings | None = None,
             exclusion_bands_hz: Iterable[Sequence[float]] = (), noise_level: float | None = None
             ) -> Identification:
    """FDD + automatic detection of a (samples x channels) record sampled at ``fs_hz``.

    ``sensor_x_m``: one position per channel (m; default 0, 1, 2, ...), used for the sign
    convention of the shapes.  ``noise_level`` is only recorded in the result.
    """
    st = settings or load_settings()
    a = _as_channels(x)
    _positions(sensor_x_m, a.shape[1])
    res = fdd(a, fs_hz, resolution_hz=st.resolution_hz, window=st.window, overlap=st.overlap, detrend=st.detrend)
    return detect(res, sensor_x_m=sensor_x_m, settings=st, exclusion_bands_hz=exclusion_bands_hz,
                  noise_level=noise_level)


# ============================================================================ vehicle
@dataclass(frozen=True)
class VehicleBand:
    """The parked vehicle's identified mode and the exclusion band derived from it."""
    frequency_hz: float                    # maximum of the rest test's (line-averaged) s1
    band_hz: tuple[float, float]           # half-power band: outermost crossings of s1_peak / 2
    damping_ratio: float                   # (f_hi - f_lo) / (2 f): half-power estimate
    prominence_ratio: float                # s1_peak / high-frequency floor (sanity check)
    source: str                            # "simulated" | "measured"
    excitation: str | None = None
    duration_s: float | None = None
    seed: int | None = None
    model_frequency_hz: float | None = None        # sqrt(k/m) / 2 pi of the sprung mass
    model_damping_ratio: float | None = None       # c / (2 sqrt(k m))
    identification: Identification | None = field(default=None, repr=False, compare=False)
    averaged_lines: int = 1                # lines averaged before reading the band (1: none)

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("frequency_hz", "damping_ratio", "prominence_ratio", "source",
                                             "excitation", "duration_s", "seed", "model_frequency_hz",
                                             "model_damping_ratio", "averaged_lines")}
        d["band_hz"] = list(self.band_hz)
        return d


def parked_vehicle_response(instrumented, fs_hz: float, duration_s: float, *, seed: int,
                            excitation: str = "ground_acceleration") -> np.ndarray:
    """Body acceleration (m/s^2 per unit input) of the parked sprung mass on rigid ground.

    ``instrumented``: :class:`vbi.parameters.Instrumented` (body mass m, stiffness k,
    damping c; the wheel rests on the ground, so its mass plays no part).  Input: unit-variance
    white noise held over each sample, as ground acceleration (``ground_acceleration``:
    ``m u'' + c u' + k u = -m a_g``, ``u`` relative displacement, body acceleration
    ``-(c u' + k u)/m``) or as a force on the body (``body_force``).  Exact zero-order-hold
    discretisation; a warm-up of ten decay times is discarded.  Stream:
    ``SeedSequence([seed, VEHICLE_TAG])``.
    """
    import scipy.signal
    fs_hz = _check_fs(fs_hz)
    duration_s = _num("vehicle duration_s", duration_s, lo=0.0, lo_open=True)
    _choice("vehicle excitation", excitation, EXCITATIONS)
    m, k, c = instrumented.body_mass_kg, instrumented.stiffness_n_m, instrumented.damping_n_s_m
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    C = np.array([[-k / m, -c / m]])
    if excitation == "ground_acceleration":
        B, D = np.array([[0.0], [-1.0]]), np.array([[0.0]])
    else:
        B, D = np.array([[0.0], [1.0 / m]]), np.array([[1.0 / m]])
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), 1.0 / fs_hz, method="zoh")
    b, a = scipy.signal.ss2tf(Ad, Bd, Cd, Dd)
    decay_s = 2.0 * m / c if c > 0 else 60.0                     # 1 / (zeta omega_n)
    n = int(round(duration_s * fs_hz))
    warm = int(math.ceil(10.0 * decay_s * fs_hz))
    g = np.random.default_rng(np.random.SeedSequence([_num("seed", seed, lo=0, integer=True), VEHICLE_TAG]))
    u = g.standard_normal(n + warm)
    return scipy.signal.lfilter(b[0], a, u)[warm:]


def _line_average(s: np.ndarray, h: int) -> np.ndarray:
    """``s`` averaged over ``2h + 1`` adjacent lines (fewer at the ends); line 0 (DC) is kept
    out of the average, since it carries no information about the peak."""
    out = np.array(s, dtype=float)
    if h <= 0 or len(s) < 3:
        return out
    x = out[1:]
    c = np.concatenate(([0.0], np.cumsum(x)))
    i = np.arange(len(x))
    a = np.maximum(0, i - h)
    b = np.minimum(len(x), i + h + 1)
    out[1:] = (c[b] - c[a]) / (b - a)
    return out


def _half_power_band(f: np.ndarray, s: np.ndarray, k: int) -> tuple[float, float]:
    """Outermost crossings of ``s[k] / 2``: from the lowest to the highest line above it
    (lines >= 1), linearly interpolated to the neighbouring line below it."""
    half = 0.5 * s[k]
    above = np.flatnonzero(s[1:] > half) + 1
    i, j = int(above.min()), int(above.max())
    lo = f[0] if i <= 1 else f[i - 1] + (half - s[i - 1]) / (s[i] - s[i - 1]) * (f[i] - f[i - 1])
    hi = f[-1] if j == len(s) - 1 else f[j] + (s[j] - half) / (s[j] - s[j + 1]) * (f[j + 1] - f[j])
    return float(lo), float(hi)


def vehicle_band(y: Any, fs_hz: float, *, settings: Settings | None = None, source: str = "measured",
                 **info) -> VehicleBand:
    """Characterise the parked vehicle from its own record ``y`` (one channel, the rest test).

    Same FDD as the bridge records (``settings.fdd``); the peak and the half-power band are
    read from the spectrum directly (module docstring, "Vehicle discrimination": line
    averaging over a quarter of the band, maximum, outermost -3 dB crossings, check against
    the high-frequency floor), so any resolution that resolves the peak works.  The
    returned ``identification`` is what the bridge detection rule makes of the same
    spectrum (for plots and diagnostics; the band does not depend on it).

    ParameterError if the record has more than one channel, if the peak lies within the
    coherence lag of 0 Hz (resolution too coarse, or drift), or if its half-power level does
    not stand clearly above the high-frequency floor (record too short or too noisy).
    """
    st = settings or load_settings()
    a = _as_channels(y, "vehicle record")
    if a.shape[1] != 1:
        raise ParameterError(f"vehicle record: has {a.shape[1]} channels; give the one channel of the parked vehicle")
    if np.ptp(a) == 0:
        raise ParameterError(f"vehicle record: all {a.shape[0]} samples equal {a[0, 0]:g} (a constant record); "
                             f"the parked-vehicle test needs the vehicle's response")
    res = fdd(a, fs_hz, resolution_hz=st.resolution_hz, window=st.window, overlap=st.overlap, detrend=st.detrend)
    f, s1 = res.frequency_hz, res.s1
    df = res.resolution_hz
    nf = len(f)
    lag = st.coherence_lag_lines or coherence_lag(_window(res.window, res.nperseg))

    def averaged(h):
        s = _line_average(s1, h)
        k = 1 + int(np.argmax(s[1:]))
        if not s[k] > 0:
            raise ParameterError("vehicle record: its spectrum is zero above 0 Hz; "
                                 "the parked-vehicle test needs the vehicle's response")
        return (s, k) + _half_power_band(f, s, k)

    # the largest h reached from 0 for which the 2h + 1 averaged lines span at most
    # REST_AVERAGING_FRACTION of the half-power width of the spectrum averaged so
    h, (s, k, lo, hi) = 0, averaged(0)
    while 2 * h + 3 <= nf // 4:
        nxt = averaged(h + 1)
        if (2 * h + 3) * df > REST_AVERAGING_FRACTION * (nxt[3] - nxt[2]):
            break
        h, (s, k, lo, hi) = h + 1, nxt
    floor = float(np.median(s1[max(1, nf // 2):]))
    r, _ = detection_thresholds(res.dof, nf - 1, 1, st.false_alarm_probability)
    ratio = float(s[k] / floor) if floor > 0 else math.inf
    if not ratio > 2.0 * r:
        raise ParameterError(
            f"vehicle record: its spectrum's maximum ({f[k]:.3g} Hz) is only {ratio:.3g} times the high-frequency "
            f"floor (median of the upper half of the spectrum); its half-power level must exceed {r:.3g} x floor "
            f"(the level noise alone reaches with probability {st.false_alarm_probability:g}), i.e. a ratio "
            f"> {2.0 * r:.3g}: the parked-vehicle test cannot characterise the vehicle (record too short or too noisy)")
    if k < lag:
        raise ParameterError(
            f"fdd.resolution_hz = {st.resolution_hz:g}: the parked vehicle's spectrum peaks at line {k} "
            f"({f[k]:.3g} Hz), within {lag} lines of 0 Hz, where the segment mean and drift leak in; the "
            f"vehicle's mode is not resolved: use a resolution of at most {f[k] / lag:.3g} Hz "
            f"(or remove low-frequency drift from the vehicle record)")
    diag = detect(res, settings=dataclasses.replace(st, band_hz=(None, None)))
    return VehicleBand(frequency_hz=float(f[k]), band_hz=(lo, hi), damping_ratio=(hi - lo) / (2 * float(f[k])),
                       prominence_ratio=ratio, source=source, identification=diag, averaged_lines=2 * h + 1,
                       **info)


def characterise_vehicle(instrumented, fs_hz: float, duration_s: float, *, seed: int,
                         settings: Settings | None = None) -> VehicleBand:
    """Simulate the parked vehicle alone (:func:`parked_vehicle_response`) and identify it
    (:func:`vehicle_band`)."""
    st = settings or load_settings()
    y = parked_vehicle_response(instrumented, fs_hz, duration_s, seed=seed, excitation=st.vehicle_excitation)
    m, k, c = instrumented.body_mass_kg, instrumented.stiffness_n_m, instrumented.damping_n_s_m
    return vehicle_band(y, fs_hz, settings=st, source="simulated", excitation=st.vehicle_excitation,
                        duration_s=float(duration_s), seed=int(seed),
                        model_frequency_hz=vehicles.bounce_frequency_hz(m, k),
                        model_damping_ratio=vehicles.damping_ratio(m, k, c))


# ============================================================================ reference modes
def roman(n: int) -> str:
    vals = ((1000, "M"), (900, "CM"), (500, "D"), (400, "CD"), (100, "C"), (90, "XC"), (50, "L"), (40, "XL"),
            (10, "X"), (9, "IX"), (5, "V"), (4, "IV"), (1, "I"))
    out = ""
    for v, s in vals:
        while n >= v:
            out += s
            n -= v
    return out


@dataclass(frozen=True)
class ReferenceModes:
    """Theoretical modes at the sensors, for comparison only (bare beam, :mod:`vbi.beam`)."""
    labels: tuple[str, ...]
    frequencies_hz: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]
    sensor_x_m: tuple[float, ...]


def reference_modes(bridge, sensor_x_m: Any, n_modes: int = 3, *, sign_min_fraction: float = 0.25) -> ReferenceModes:
    """Bare-beam frequencies and shapes at ``sensor_x_m``, normalised like the identified shapes."""
    from . import beam
    x = np.asarray(sensor_x_m, dtype=float)
    f, phi = beam.modes(bridge, n_modes)
    sh = (beam.interpolation_matrix(bridge, x) @ phi).T
    sh = normalise_shape(sh, x, sign_min_fraction=sign_min_fraction)
    return ReferenceModes(labels=tuple(roman(i + 1) for i in range(len(f))),
                          frequencies_hz=tuple(float(v) for v in f),
                          shapes=tuple(tuple(float(v) for v in row) for row in sh),
                          sensor_x_m=tuple(float(v) for v in x))


def match_modes(frequencies_hz: Sequence[float], reference_hz: Sequence[float], *,
                relative_tolerance: float = 0.05) -> list[int | None]:
    """For each reference frequency, the index of the detected peak matched to it (or None).

    Nearest first: pairs (peak, reference) are taken in increasing ``|f - f_ref| / f_ref``; a
    pair counts if within ``relative_tolerance`` and neither is taken yet.  For comparison
    only; the detection never sees the reference.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    ref = np.asarray(reference_hz, dtype=float)
    pairs = sorted((abs(f[i] - ref[j]) / ref[j], i, j) for i in range(len(f)) for j in range(len(ref)))
    out: list[int | None] = [None] * len(ref)
    used: set[int] = set()
    for d, i, j in pairs:
        if d <= relative_tolerance and out[j] is None and i not in used:
            out[j] = i
            used.add(i)
    return out


# ============================================================================ table
@dataclass(frozen=True)
class ModeRow:
    """One line of the long-format result table."""
    noise_level: float
    mode: str                          # I, II, ... | vehicle | unmatched
    status: str                        # detected | undetected | vehicle | unmatched
    reference_hz: float | None
    frequency_hz: float | None
    candidate_hz: float | None         # candidate whose figures are given (= frequency_hz when detected)
    candidate_status: str | None
    line: int | None
    shape: tuple[float, ...] | None
    reference_shape: tuple[float, ...] | None
    mac_theory: float | None
    singular_value: float | None
    floor: float | None
    prominence_ratio: float | None
    prominence_threshold: float
    coherence_mac: float | None
    coherence_threshold: float


def _row_from_peak(level, mode, status, ident: Identification, p: Peak | None, ref_f=None, ref_shape=None,
                   report_frequency=True) -> ModeRow:
    macv = None
    if p is not None and ref_shape is not None:
        macv = float(mac(np.array(p.shape), np.array(ref_shape)))
    return ModeRow(
        noise_level=level, mode=mode, status=status, reference_hz=ref_f,
        frequency_hz=(p.frequency_hz if (p is not None and report_frequency) else None),
        candidate_hz=None if p is None else p.frequency_hz, candidate_status=None if p is None else p.status,
        line=None if p is None else p.line,
        shape=(p.shape if (p is not None and report_frequency) else None),
        reference_shape=None if ref_shape is None else tuple(ref_shape),
        mac_theory=macv if report_frequency else None,
        singular_value=None if p is None else p.singular_value, floor=None if p is None else p.floor,
        prominence_ratio=None if p is None else p.prominence_ratio, prominence_threshold=ident.prominence_threshold,
        coherence_mac=None if p is None else p.coherence_mac, coherence_threshold=ident.coherence_threshold)


def mode_rows(ident: Identification, reference: ReferenceModes | None, *, relative_tolerance: float = 0.05
              ) -> list[ModeRow]:
    """Rows for one noise level: each reference mode (detected/undetected), vehicle peaks,
    then detected peaks matched to no reference (``unmatched``)."""
    level = ident.noise_level
    peaks = ident.peaks
    rows: list[ModeRow] = []
    used: set[int] = set()
    if reference is not None:
        idx = match_modes([p.frequency_hz for p in peaks], reference.frequencies_hz,
                          relative_tolerance=relative_tolerance)
        for j, (lab, fr, sh) in enumerate(zip(reference.labels, reference.frequencies_hz, reference.shapes)):
            if idx[j] is not None:
                used.add(idx[j])
                rows.append(_row_from_peak(level, lab, "detected", ident, peaks[idx[j]], fr, sh))
            else:
                near = [p for p in ident.candidates
                        if abs(p.frequency_hz - fr) <= relative_tolerance * fr and p.status != "detected"]
                best = max(near, key=lambda p: (p.prominence_ratio, p.coherence_mac)) if near else None
                rows.append(_row_from_peak(level, lab, "undetected", ident, best, fr, sh, report_frequency=False))
    for p in ident.vehicle_peaks:
        rows.append(_row_from_peak(level, "vehicle", "vehicle", ident, p))
    for i, p in enumerate(peaks):
        if i not in used:
            rows.append(_row_from_peak(level, "unmatched", "unmatched", ident, p))
    return rows


@dataclass(frozen=True)
class IdentificationTable:
    """Identification at several noise levels (long format) and everything behind it."""
    rows: tuple[ModeRow, ...]
    identifications: tuple[Identification, ...]
    sensor_x_m: tuple[float, ...]
    noise_levels: tuple[float, ...]
    noise_definition: str
    seed: int | None
    resolution_hz: float
    vehicle: VehicleBand | None = None
    reference: ReferenceModes | None = None
    settings: Settings | None = field(default=None, compare=False)
    source: str = ""

    def columns(self) -> list[str]:
        m = len(self.sensor_x_m)
        return (["noise_level", "mode", "status", "reference_hz", "frequency_hz", "candidate_hz", "candidate_status",
                 "line"] + [f"s{i + 1}" for i in range(m)] + [f"r{i + 1}" for i in range(m)]
                + ["mac_theory", "singular_value", "floor", "prominence_ratio", "prominence_threshold",
                   "coherence_mac", "coherence_threshold"])

    def records(self) -> list[dict]:
        """Rows as flat dicts (CSV columns)."""
        m = len(self.sensor_x_m)
        out = []
        for r in self.rows:
            d = {"noise_level": r.noise_level, "mode": r.mode, "status": r.status, "reference_hz": r.reference_hz,
                 "frequency_hz": r.frequency_hz, "candidate_hz": r.candidate_hz,
                 "candidate_status": r.candidate_status, "line": r.line}
            for i in range(m):
                d[f"s{i + 1}"] = None if r.shape is None else r.shape[i]
            for i in range(m):
                d[f"r{i + 1}"] = None if r.reference_shape is None else r.reference_shape[i]
            for k in ("mac_theory", "singular_value", "floor", "prominence_ratio", "prominence_threshold",
                      "coherence_mac", "coherence_threshold"):
                d[k] = getattr(r, k)
            out.append(d)
        return out

    def row(self, mode: str, noise_level: float) -> ModeRow | None:
        for r in self.rows:
            if r.mode == mode and r.noise_level is not None and abs(r.noise_level - noise_level) < 1e-9:
                return r
        return None

    def frequency(self, mode: str, noise_level: float) -> float | None:
        r = self.row(mode, noise_level)
        return None if r is None else r.frequency_hz

    def shape(self, mode: str, noise_level: float) -> tuple[float, ...] | None:
        r = self.row(mode, noise_level)
        return None if r is None else r.shape

    def csv_text(self) -> str:
        cols = self.columns()
        return _csv_text(cols, [[d[c] for c in cols] for d in self.records()])

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the long-format table atomically."""
        return atomic_write(path, self.csv_text())

    def to_dict(self) -> dict:
        return {"source": self.source, "sensor_x_m": list(self.sensor_x_m), "noise_levels": list(self.noise_levels),
                "noise_definition": self.noise_definition, "seed": self.seed, "resolution_hz": self.resolution_hz,
                "vehicle": None if self.vehicle is None else self.vehicle.to_dict(),
                "reference": None if self.reference is None else {
                    "labels": list(self.reference.labels), "frequencies_hz": list(self.reference.frequencies_hz),
                    "shapes": [list(s) for s in self.reference.shapes]},
                "settings": None if self.settings is None else self.settings.to_dict(),
                "identifications": [i.to_dict() for i in self.identifications],
                "rows": self.records()}

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        text = json.dumps(_plain(self.to_dict()), indent=2)
        if path is not None:
            atomic_write(path, text + "\n")
        return text


def identify_levels(x: Any, fs_hz: float, sensor_x_m: Any = None, *, noise_levels: Sequence[float] | None = None,
                    seed: int | None = None, settings: Settings | None = None,
                    exclusion_bands_hz: Iterable[Sequence[float]] = (), reference: ReferenceModes | None = None,
                    vehicle: VehicleBand | None = None, source: str = "") -> IdentificationTable:
    """Add noise at each level (:func:`add_noise`, seeded) and identify; the long-format table.

    ``vehicle``: its ``band_hz`` is added to ``exclusion_bands_hz``.  ``reference``: modes to
    name the peaks after (:func:`reference_modes`); without it every detected peak is
    ``unmatched``.
    """
    st = settings or load_settings()
    a = _as_channels(x)
    fs_hz = _check_fs(fs_hz)
    xs = _positions(sensor_x_m, a.shape[1])
    levels = check_noise_levels(st.noise_levels if noise_levels is None else noise_levels)
    if any(p > 0 for p in levels) and seed is None:
        raise ParameterError("seed: a noise seed (int) is needed for noise levels > 0")
    bands = [tuple(b) for b in exclusion_bands_hz]
    if vehicle is not None:
        bands.append(vehicle.band_hz)
    if reference is not None and len(reference.sensor_x_m) != a.shape[1]:
        raise ParameterError(f"reference modes: given at {len(reference.sensor_x_m)} positions for {a.shape[1]} channels")
    idents, rows = [], []
    for p in levels:
        noisy = add_noise(a, p, seed=seed, definition=st.noise_definition) if p > 0 else a
        ident = identify(noisy, fs_hz, xs, settings=st, exclusion_bands_hz=bands, noise_level=p)
        idents.append(ident)
        rows.extend(mode_rows(ident, reference, relative_tolerance=st.match_relative_tolerance))
    return IdentificationTable(rows=tuple(rows), identifications=tuple(idents), sensor_x_m=tuple(float(v) for v in xs),
                               noise_levels=levels, noise_definition=st.noise_definition, seed=seed,
                               resolution_hz=idents[0].resolution_hz, vehicle=vehicle, reference=reference,
                               settings=st, source=source)


def record_parameters(record, source: str = "record"):
    """The :class:`vbi.parameters.Parameters` stored in a record (InputFileError if unusable)."""
    from .parameters import Parameters
    try:
        data = json.loads(record.params)
    except (TypeError, ValueError):
        raise InputFileError(f"{source}: its params field is not valid JSON") from None
    try:
        return Parameters.from_dict(data, source=source)
    except ParameterError as exc:
        raise InputFileError(f"{source}: its stored parameters are invalid ({exc})") from None


def check_record(record, source: str = "record") -> None:
    """InputFileError unless the record's vehicle channels can be identified."""
    try:
        fs = float(record.fs)
    except (TypeError, ValueError):
        raise InputFileError(f"{source}: fs = {record.fs!r} is not a number") from None
    if not (math.isfinite(fs) and fs > 0):
        raise InputFileError(f"{source}: fs = {record.fs!r}: must be a sampling rate > 0 Hz")
    acc = np.asarray(record.vehicle_acc)
    if acc.ndim != 2 or acc.shape[1] == 0:
        raise InputFileError(f"{source}: vehicle_acc has shape {acc.shape}; need (samples, sensors) with >= 1 sensor")
    x = np.asarray(record.sensor_x)
    if x.ndim != 1 or x.size != acc.shape[1]:
        raise InputFileError(f"{source}: sensor_x has {x.size} positions but vehicle_acc has {acc.shape[1]} channels")
    bad = ~np.isfinite(acc)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise InputFileError(f"{source}: vehicle_acc sample {i} of channel {j} is "
                             f"{'NaN' if np.isnan(acc[i, j]) else 'inf'} ({int(bad.sum())} non-finite samples)")


def identify_record(record, *, noise_levels: Sequence[float] | None = None, seed: int | None = None,
                    settings: Settings | None = None, source: str = "record", vehicle: bool = True
                    ) -> IdentificationTable:
    """The study's identification of a :class:`vbi.record.Record` (its ``vehicle_acc`` channels).

    Noise seed: ``seed`` or the record's own seed.  The parked vehicle is characterised from
    ``params.instrumented`` (:func:`characterise_vehicle`, same ``fs``, duration of the record
    unless ``vehicle.duration_s``) and its band excluded; the peaks are named after the bare
    beam's first ``matching.n_reference_modes`` modes.
    """
    st = settings or load_settings()
    check_record(record, source)
    params = record_parameters(record, source)
    seed = int(record.seed) if seed is None else _num("seed", seed, lo=0, integer=True)
    fs = float(record.fs)
    x = np.asarray(record.sensor_x, dtype=float)
    acc = np.asarray(record.vehicle_acc, dtype=float)
    try:
        ref = reference_modes(params.bridge, x, st.n_reference_modes, sign_min_fraction=st.sign_min_fraction)
        vb = None
        if vehicle:
            dur = st.vehicle_duration_s or acc.shape[0] / fs
            vb = characterise_vehicle(params.instrumented, fs, dur, seed=seed, settings=st)
        return identify_levels(acc, fs, x, noise_levels=noise_levels, seed=seed, settings=st, reference=ref,
                               vehicle=vb, source=source)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


# ============================================================================ paper comparison
def load_paper_results(path: str | os.PathLike | None = None) -> dict:
    """``parameters/paper_results.yaml`` (Tables 2, 6, 7 of the paper) as plain data."""
    from .parameters import read_yaml
    p = Path(path) if path is not None else default_paper_results_path()
    data = read_yaml(p, "paper results")
    for key in ("table2", "table6", "table7"):
        if not isinstance(data, Mapping) or key not in data:
            raise ParameterError(f"{p}: missing section {key}")
    return data


def paper_rows(paper: Mapping | None = None) -> list[dict]:
    """The paper's Tables 6 and 7 in this module's long row format (noise_level, mode, status,
    reference_hz, frequency_hz, s1.., r1..)."""
    paper = load_paper_results() if paper is None else paper
    t6, t7 = paper["table6"], paper["table7"]
    rows = []
    for mode, d6 in t6["modes"].items():
        d7 = t7["modes"][mode]
        for i, lvl in enumerate(t6["noise_levels"]):
            r = {"noise_level": float(lvl), "mode": str(mode),
                 "status": "detected" if d6["detected"][i] else "undetected",
                 "reference_hz": d6["theoretical_hz"], "frequency_hz": d6["identified_hz"][i]}
            shp = d7["identified"][i]
            for j, v in enumerate(d7["theoretical"]):
                r[f"s{j + 1}"] = None if shp is None else shp[j]
                r[f"r{j + 1}"] = v
            rows.append(r)
    return rows


def _fnum(v) -> float | None:
    if v is None or v == "":
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def compare_with_paper(result_table, paper_results: Mapping | str | os.PathLike | None = None, *,
                       freq_tol_hz: float | None = None, shape_tol: float = 0.03, rounding: float = 0.005,
                       sensor_x_m: Sequence[float] | None = None) -> list[dict]:
    """Cell-by-cell comparison of a result table with the paper's Tables 6 and 7.

    ``result_table``: an :class:`IdentificationTable` or rows as dicts (the CSV columns).
    ``freq_tol_hz``: default twice the table's resolution (else of the paper's 0.06 Hz).
    ``rounding``: half a unit of the paper's last printed digit (0.005: values printed to
    0.01), added to both tolerances, so a value the paper rounded is not flagged for it.
    Returns one dict per cell: ``table`` ("6" | "7"), ``mode``, ``noise_level`` (None for the
    theoretical column), ``position_m`` (Table 7), ``ours``, ``paper``, ``difference``,
    ``tolerance``, ``within_tolerance``, ``ours_detected``, ``paper_detected``,
    ``status_agrees``.  Cells where both are undetected agree and are within tolerance;
    noise levels or positions the table lacks give ``ours = None`` and ``ours_detected = None``.
    """
    paper = paper_results if isinstance(paper_results, Mapping) else load_paper_results(paper_results)
    if isinstance(result_table, IdentificationTable):
        rows = result_table.records()
        xs = list(result_table.sensor_x_m)
        res = result_table.resolution_hz
    else:
        rows = [dict(r) for r in result_table]
        xs = None
        res = None
    if sensor_x_m is not None:
        xs = [float(v) for v in sensor_x_m]
    t6, t7 = paper["table6"], paper["table7"]
    if freq_tol_hz is None:
        freq_tol_hz = 2.0 * (res if res is not None else float(t6.get("fdd_resolution_hz", 0.06)))
    freq_tol_hz = _num("freq_tol_hz", freq_tol_hz, lo=0.0) + _num("rounding", rounding, lo=0.0)
    shape_tol = _num("shape_tol", shape_tol, lo=0.0) + rounding
    pos = [float(v) for v in t7["positions_m"]]
    col = {}
    for j, x in enumerate(pos):
        if xs is None:
            col[x] = j + 1
        else:
            hit = [i for i, v in enumerate(xs) if abs(v - x) < 1e-6]
            col[x] = hit[0] + 1 if hit else None

    def find(mode, level):
        for r in rows:
            lv = _fnum(r.get("noise_level"))
            if str(r.get("mode")) == mode and lv is not None and abs(lv - level) < 1e-9:
                return r
        return None

    def cell(table, mode, level, position, ours, pap, tol, ours_det, pap_det):
        diff = None if (ours is None or pap is None) else ours - pap
        agree = None if ours_det is None else (ours_det == pap_det)
        if ours_det is None:
            within = False
        elif ours is None and pap is None:
            within = bool(agree)
        else:
            within = bool(diff is not None and abs(diff) <= tol + 1e-12 and agree)
        return {"table": table, "mode": mode, "noise_level": level, "position_m": position, "ours": ours,
                "paper": pap, "difference": diff, "tolerance": tol, "within_tolerance": within,
                "ours_detected": ours_det, "paper_detected": pap_det, "status_agrees": agree}

    out = []
    for mode, d6 in t6["modes"].items():
        mode = str(mode)
        ref_rows = [r for r in rows if str(r.get("mode")) == mode and _fnum(r.get("reference_hz")) is not None]
        ours_ref = _fnum(ref_rows[0]["reference_hz"]) if ref_rows else None
        out.append(cell("6", mode, None, None, ours_ref, _fnum(d6["theoretical_hz"]), freq_tol_hz,
                        None if ours_ref is None else True, True))
        for i, lvl in enumerate(t6["noise_levels"]):
            r = find(mode, float(lvl))
            det = None if r is None else (r.get("status") == "detected")
            ours = None if r is None or not det else _fnum(r.get("frequency_hz"))
            out.append(cell("6", mode, float(lvl), None, ours, _fnum(d6["identified_hz"][i]), freq_tol_hz,
                            det, bool(d6["detected"][i])))
    for mode, d7 in t7["modes"].items():
        mode = str(mode)
        ref_rows = [r for r in rows if str(r.get("mode")) == mode]
        for j, x in enumerate(pos):
            c = col[x]
            ours_ref = None
            if c is not None:
                for r in ref_rows:
                    if _fnum(r.get(f"r{c}")) is not None:
                        ours_ref = _fnum(r.get(f"r{c}"))
                        break
            out.append(cell("7", mode, None, x, ours_ref, _fnum(d7["theoretical"][j]), shape_tol,
                            None if ours_ref is None else True, True))
        for i, lvl in enumerate(t7["noise_levels"]):
            r = find(mode, float(lvl))
            shp = d7["identified"][i]
            pap_det = bool(d7["detected"][i])
            for j, x in enumerate(pos):
                c = col[x]
                det = None if (r is None or c is None) else (r.get("status") == "detected")
                ours = None if not det else _fnum(r.get(f"s{c}"))
                out.append(cell("7", mode, float(lvl), x, ours, None if shp is None else _fnum(shp[j]), shape_tol,
                                det, pap_det))
    return out


# ============================================================================ text output
def _fmt(v, nd=2, width=6) -> str:
    if v is None:
        return "-".rjust(width)
    return f"{round(float(v), nd) + 0.0:{width}.{nd}f}"      # + 0.0: no "-0.00"


def format_comparison(table: IdentificationTable, paper: Mapping | None = None) -> str:
    """Plain-text Tables 6 and 7: this study | the paper, side by side."""
    paper = load_paper_results() if paper is None else paper
    t6, t7 = paper["table6"], paper["table7"]
    plev = [float(v) for v in t6["noise_levels"]]
    levels = list(table.noise_levels)

    def pidx(lv):
        for i, p in enumerate(plev):
            if abs(p - lv) < 1e-9:
                return i
        return None

    def pair(ours, pap, det_ours=True, det_pap=True, nd=2):
        a = "undet." if not det_ours else _fmt(ours, nd, 6)
        b = "undet." if not det_pap else _fmt(pap, nd, 6)
        return f"{a:>6} |{b:>6}"

    out = io.StringIO()
    w = out.write
    cond = t6.get("conditions", {})
    w(f"Identification of {table.source or 'record'}: FDD, resolution {table.resolution_hz:.4f} Hz, "
      f"noise = {table.noise_definition} ratio, seed {table.seed}\n")
    if table.vehicle is not None:
        v = table.vehicle
        w(f"Parked vehicle ({v.source}, {v.excitation}): {v.frequency_hz:.3f} Hz, half-power band "
          f"[{v.band_hz[0]:.3f}, {v.band_hz[1]:.3f}] Hz excluded (zeta ~ {v.damping_ratio:.2f}; model "
          f"{_fmt(v.model_frequency_hz, 3, 5)} Hz, zeta {_fmt(v.model_damping_ratio, 2, 4)})\n")
    idt = table.identifications[0]
    w(f"Detection: alpha = {idt.false_alarm_probability:g} over {idt.n_lines_tested} lines, nu = {idt.dof:.1f}; "
      f"prominence > {idt.prominence_threshold:.3f} x floor, coherence MAC > {idt.coherence_threshold:.3f} "
      f"at +-{idt.coherence_lag_lines} lines\n")
    w(f"Each cell: this study | paper (paper: {', '.join(f'{k} {v}' for k, v in cond.items()) or 'see Table 6'})\n\n")

    labels = list(t6["modes"].keys())
    head = "Table 6 - natural frequencies (Hz)\nmode   theoretical   " + "".join(
        f"{f'{lv * 100:g} % noise':>16}" for lv in levels) + "\n"
    w(head)
    for mode in labels:
        d6 = t6["modes"][mode]
        ref = table.reference.frequencies_hz[table.reference.labels.index(mode)] if (
            table.reference is not None and mode in table.reference.labels) else None
        line = f"{mode:<5}{pair(ref, d6['theoretical_hz']):>14}  "
        for lv in levels:
            r = table.row(mode, lv)
            i = pidx(lv)
            det_o = r is not None and r.status == "detected"
            if i is None:
                cellv = f"{('undet.' if not det_o else _fmt(r.frequency_hz)):>6} |{'n/a':>6}"
            else:
                cellv = pair(r.frequency_hz if det_o else None, d6["identified_hz"][i], det_o, bool(d6["detected"][i]))
            line += f"{cellv:>16}"
        w(line + "\n")
    w("\nTable 7 - normalised mode shapes\nmode  x (m)  theoretical   " + "".join(
        f"{f'{lv * 100:g} % noise':>16}" for lv in levels) + "\n")
    pos = [float(v) for v in t7["positions_m"]]
    xs = list(table.sensor_x_m)
    for mode in labels:
        d7 = t7["modes"][mode]
        for j, x in enumerate(pos):
            c = next((i for i, v in enumerate(xs) if abs(v - x) < 1e-6), None)
            ref = None
            if table.reference is not None and mode in table.reference.labels and c is not None:
                ref = table.reference.shapes[table.reference.labels.index(mode)][c]
            line = f"{mode if j == 0 else '':<5}{x:6.2f}{pair(ref, d7['theoretical'][j]):>14}  "
            for lv in levels:
                r = table.row(mode, lv)
                i = pidx(lv)
                det_o = r is not None and r.status == "detected" and c is not None
                ours = r.shape[c] if det_o else None
                if i is None:
                    cellv = f"{('undet.' if not det_o else _fmt(ours)):>6} |{'n/a':>6}"
                else:
                    shp = d7["identified"][i]
                    cellv = pair(ours, None if shp is None else shp[j], det_o, bool(d7["detected"][i]))
                line += f"{cellv:>16}"
            w(line + "\n")
    w("\nOther peaks (Hz; vehicle: inside the parked vehicle's band; unmatched: no reference mode near):\n")
    for lv in levels:
        parts = []
        for kind in ("vehicle", "unmatched"):
            fr = [r.frequency_hz for r in table.rows if r.mode == kind and abs(r.noise_level - lv) < 1e-9]
            if fr:
                parts.append(f"{kind} " + ", ".join(f"{v:.2f}" for v in fr))
        w(f"  {lv * 100:g} % noise: {'; '.join(parts) if parts else 'none'}\n")
    und = [r for r in table.rows if r.status == "undetected"]
    if und:
        w("Undetected modes (strongest candidate within the matching tolerance):\n")
        for r in und:
            if r.candidate_hz is None:
                w(f"  {r.noise_level * 100:g} % noise, mode {r.mode}: no candidate\n")
            else:
                w(f"  {r.noise_level * 100:g} % noise, mode {r.mode}: {r.candidate_hz:.3f} Hz {r.candidate_status}, "
                  f"prominence {r.prominence_ratio:.2f} (> {r.prominence_threshold:.2f} needed), coherence "
                  f"{r.coherence_mac:.3f} (> {r.coherence_threshold:.3f} needed)\n")
    return out.getvalue()


# ============================================================================ I/O helpers
def _plain(o):
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, (np.floating, float)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def _csv_text(cols: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(cols)
    for r in rows:
        wr.writerow(["" if v is None else (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for v in r])
    return buf.getvalue()


def read_table_csv(path: str | os.PathLike) -> list[dict]:
    """Rows of a table written by :meth:`IdentificationTable.to_csv` (numbers as floats)."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read table ({exc.strerror})") from None
    text = {"mode", "status", "candidate_status"}
    return [{k: (v if k in text else _fnum(v)) if v != "" else None for k, v in r.items()} for r in rows]


# ============================================================================ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``python -m vbi identify RUN.npz ...``."""
    parser.add_argument("record", metavar="RUN.npz", help="record written by `vbi simulate`")
    parser.add_argument("--noise", type=float, nargs="+", default=None, metavar="P",
                        help="noise levels p (0.1 = 10 %%; default from the settings: 0 0.1 0.2 0.3)")
    parser.add_argument("--seed", type=int, default=None, help="noise seed (default: the record's seed)")
    parser.add_argument("--out", default=None, metavar="TABLE.csv", help="write the long-format result table")
    parser.add_argument("--settings", default=None, metavar="YAML",
                        help="identification settings (default parameters/identification.yaml)")
    parser.add_argument("--paper", default=None, metavar="YAML",
                        help="published results to compare with (default parameters/paper_results.yaml)")


def main(args: argparse.Namespace) -> int:
    """Identify RUN.npz at the noise levels, print Tables 6-7 next to the paper's, write --out.

    Raises :class:`VbiError` on bad input (the CLI turns it into exit status 2); nothing is
    written then.
    """
    from .record import Record
    settings = load_settings(args.settings)
    paper = load_paper_results(args.paper)
    levels = None if args.noise is None else check_noise_levels(args.noise, "--noise")
    if args.seed is not None and args.seed < 0:
        raise ParameterError(f"--seed = {args.seed}: must be an integer >= 0")
    if args.out is not None and Path(args.out).is_dir():
        raise ParameterError(f"--out {args.out}: is a directory; give a file name such as table.csv")
    path = str(args.record)
    rec = Record.load(path)
    table = identify_record(rec, noise_levels=levels, seed=args.seed, settings=settings, source=path)
    print(format_comparison(table, paper), end="")
    if args.out is not None:
        written = table.to_csv(args.out)
        print(f"wrote {written}")
    return 0


# ============================================================================ benchmark
def benchmark(record, params=None, repeat: int = 3) -> dict:
    """Timings (s) of the identification of ``record`` at the default noise levels (best of
    ``repeat``): FDD alone (PSD matrix + SVD) for all levels, and the whole
    :func:`identify_record` (noise, FDD, detection, vehicle characterisation)."""
    st = load_settings()
    acc = np.asarray(record.vehicle_acc, dtype=float)
    fs = float(record.fs)
    noisy = [add_noise(acc, p, seed=int(record.seed)) if p > 0 else acc for p in st.noise_levels]
    best_fdd = best_all = float("inf")
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        for y in noisy:
            fdd(y, fs, resolution_hz=st.resolution_hz, window=st.window, overlap=st.overlap, detrend=st.detrend)
        best_fdd = min(best_fdd, time.perf_counter() - t)
        t = time.perf_counter()
        identify_record(record, settings=st)
        best_all = min(best_all, time.perf_counter() - t)
    return {"fdd_samples": int(acc.shape[0]), "fdd_channels": int(acc.shape[1]),
            "fdd_noise_levels": len(st.noise_levels), "fdd_all_levels_s": round(best_fdd, 3),
            "identify_all_levels_s": round(best_all, 3)}
