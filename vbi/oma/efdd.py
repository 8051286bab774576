"""Enhanced Frequency Domain Decomposition (EFDD): damping from the SDOF bell of ``s1``.

Brincker, Ventura & Andersen (2001).  :func:`efdd_mode` takes the FDD arrays (frequency lines,
first singular value ``s1`` and vectors ``u1`` of the Welch PSD matrix) and a peak line;
:func:`efdd` runs its own FDD (:func:`vbi.oma.fdd.fdd`) and takes the peaks nearest given
frequencies.

1. *SDOF bell* (:func:`sdof_bell`): the contiguous lines around the peak ``k0`` with
   ``MAC(u1[k], u1[k0]) >= mac_threshold`` (0.8, Brincker et al.'s value) and
   ``s1[k] >= min_level s1[k0]`` (0.01); zero elsewhere.  ``s1`` itself is the SDOF auto-spectral
   density (its square root would not transform to a correlation).  The level bound is needed
   because the MAC bound cannot separate modes of similar shape: the parked vehicles' bounce
   peak (0.58 Hz, driven by the deck's quasi-static deflection) has MAC > 0.95 with mode I and
   is higher, so a MAC-only bell of mode I runs from 0.4 to 7 Hz.  Above 1 % of its peak a
   Lorentzian bell spans +-10 half-power half-widths, 94 % of its power.
2. *Correlation* (:func:`sdof_correlation`): inverse real FFT of the bell over the segment
   length ``N``, normalised to 1 at lag 0.  A Welch estimate is the PSD convolved with the
   window's kernel ``|W(f)|^2 / sum w^2``: in the lag domain the correlation is multiplied by
   the *lag window* ``r_w(k) = sum_n w[n] w[n + k] / sum_n w[n]^2`` (:func:`~vbi.oma.decrement.lag_window`; Hann:
   0.94, 0.66, 0.35 at 0.1, 0.25, 0.39 N) and wrapped around,
   ``c(k) = r_w(k) R(k) + r_w(N - k) R(N - k)``.  Uncorrected, the envelope decays as
   ``exp(-zeta w tau) r_w(tau)``: the damping is overestimated.  ``correct_window`` divides by
   ``r_w`` (exact in expectation if the bell holds the smeared peak; the noise grows by
   ``1 / r_w``).  The wrap-around cannot be undone from ``N / 2 + 1`` lines, so only lags with
   ``r_w(N - k) <= 0.01 r_w(k)`` are used (:func:`~vbi.oma.decrement.max_lag`; Hann: ``k <= 0.244 N``).
3. *Decay fit* (:func:`~vbi.oma.decrement.decay_fit`): zero crossings ``t_j`` interpolated linearly; one extremum
   per half cycle (largest ``|r|`` between crossings, refined by a parabola).  Extrema from the
   first with ``|r| <= 0.9`` to the last before ``|r| < 0.2`` (``amplitude_range``) give by least
   squares ``ln|r_j| = a - j delta / 2`` (``j`` half cycles), ``zeta = delta / sqrt(4 pi^2 + delta^2)``;
   the crossings in that span give ``t_j = t_0 + j T_d / 2``, ``f_d = 1 / T_d`` and
   ``f = f_d / sqrt(1 - zeta^2)``.  If the lag limit comes first: ``status = "lag_limit"``.
4. *Consistency*: the bell must reach ``min_bell_halfwidths`` (3) half-power half-widths
   ``zeta f`` of the estimate on both sides (+-3 hold 80 % of a Lorentzian's power).  If noise
   narrows the bell or lifts a pedestal under it, the correlation is that of the bell's edges:
   ``status = "narrow_bell"``, NaN figures.  On the study's records this removed every mode III
   estimate at >= 30 % noise (std definition; they were off by -0.9 to +0.4 pp), none at 0 %.

Resolution.  The fit must reach ``|r| = 0.2`` (``tau = ln 5 / (zeta w)``, mode I: 6.3 s) within
``0.244 N``: ``resolution <= 0.95 zeta f``.  The paper's 0.06 Hz fails this for mode I (0.037 Hz);
raw, it overestimates mode I by +0.55 pp (24 paper records, seeds 2021-2044, class A, no noise).
EFDD uses its own 0.02 Hz (N = 50 s; valid for mode I down to zeta = 0.54 %): 0.02 and 0.01 Hz
agree (mode I +0.09 +- 0.18 and +0.08 +- 0.19 pp from the reference), and 0.02 Hz, averaging
twice as many segments, keeps mode II at 60 % noise in 7 of 12 records against 1.

References
----------
Brincker, Ventura & Andersen (2001), Damping estimation by frequency domain decomposition,
Proc. IMAC XIX, 698-703.  Brincker, Zhang & Andersen (2001), Modal identification of
output-only systems using frequency domain decomposition, Smart Mater. Struct. 10 441-445.
Rainieri & Fabbrocino (2014), Operational Modal Analysis of Civil Engineering Structures,
Section 4.3.  Bendat & Piersol (2010), Random Data, Section 11.6 (lag windows).
"""
from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.fft

from .. import validate
from ..errors import ParameterError
from .fdd import FddResult, fdd, mac, normalise_shape, segment_length
from ._results import ModeArrays, csv_table, json_text, positions, shape_csv_columns
from .decrement import amplitude_range_of, decay_fit, lag_window, max_lag


def _fraction(name: str, v: Any) -> float:
    return validate.number(name, v, lo=0.0, hi=1.0, hi_open=True)


def sdof_bell(s1: np.ndarray, u1: np.ndarray, peak_line: int, *, mac_threshold: float = 0.8,
              min_level: float = 0.01) -> tuple[int, int]:
    """The SDOF bell around a peak (step 1).

    Parameters
    ----------
    s1 : array_like, shape (lines,)
        First singular value, units^2/Hz.
    u1 : array_like, shape (lines, channels)
        First singular vectors.
    peak_line : int
        Line of the peak.
    mac_threshold : float
        Lines with ``MAC(u1[k], u1[peak]) >= mac_threshold`` belong to the bell ...
    min_level : float
        ... if also ``s1[k] >= min_level * s1[peak]``.

    Returns
    -------
    (lo, hi) : (int, int)
        First and last line of the contiguous run of such lines around the peak (line 0,
        the segment means, never belongs to it).
    """
    s1 = np.asarray(s1, float)
    k0 = int(peak_line)
    ok = (mac(u1, u1[k0]) >= mac_threshold) & (s1 >= min_level * s1[k0])
    ok[0] = False  # the 0 Hz line carries the segment mean, never a mode
    lo = hi = k0
    while lo - 1 >= 0 and ok[lo - 1]:
        lo -= 1
    while hi + 1 < len(s1) and ok[hi + 1]:
        hi += 1
    return lo, hi


def sdof_correlation(s1: np.ndarray, bell: tuple[int, int], nperseg: int) -> np.ndarray:
    """SDOF correlation function of a bell (step 2).

    Parameters
    ----------
    s1 : array_like, shape (nperseg // 2 + 1,)
        First singular value (one-sided), units^2/Hz.
    bell : (int, int)
        First and last line (:func:`sdof_bell`).
    nperseg : int
        Segment length ``N`` of the Welch estimate, samples.

    Returns
    -------
    ndarray, shape (N,)
        Inverse real FFT of ``s1`` on the bell lines (zero elsewhere), lags ``k / fs``,
        normalised to 1 at lag 0; the lag window and the wrap-around are still in it.
    """
    lo, hi = bell
    spec = np.zeros(nperseg // 2 + 1)
    spec[lo:hi + 1] = np.asarray(s1, float)[lo:hi + 1]
    r = scipy.fft.irfft(spec, n=nperseg)
    return r / r[0]


@functools.lru_cache(maxsize=8)
def _lags(window: str, n: int) -> tuple[np.ndarray, int]:
    """The lag window of a named window and its usable lags (two FFTs of 2n samples: done once
    per window and length, not once per mode)."""
    rw = lag_window(window, n)
    rw.flags.writeable = False
    return rw, max_lag(rw)


@dataclass(frozen=True)
class EfddMode:
    """EFDD estimate for one peak (:func:`efdd_mode`).

    ``status``: ``"ok"``; ``"lag_limit"`` (an estimate from a shorter fit, see
    :func:`~vbi.oma.decrement.decay_fit`); ``"narrow_bell"`` or ``"too_few_extrema"`` (no
    estimate: NaN frequency and damping).
    """
    peak_hz: float                 # frequency of the peak line
    frequency_hz: float            # undamped, from the zero crossings and zeta
    damped_frequency_hz: float
    damping_ratio: float
    shape: tuple[float, ...]       # u1 at the peak, normalised (vbi.oma.fdd.normalise_shape)
    bell_hz: tuple[float, float]   # first and last line of the SDOF bell
    n_bell_lines: int
    n_extrema: int
    lag_range_s: tuple[float, float]
    resolution_hz: float
    window_corrected: bool
    status: str                    # ok | lag_limit | narrow_bell | too_few_extrema
    lag_s: np.ndarray = field(default=None, repr=False, compare=False)        # lags of `correlation`
    correlation: np.ndarray = field(default=None, repr=False, compare=False)  # normalised (corrected)

    def to_dict(self) -> dict:
        """Plain data (JSON-ready), without the correlation function arrays."""
        d = {k: v for k, v in asdict(self).items() if k not in ("lag_s", "correlation")}
        d["shape"], d["bell_hz"], d["lag_range_s"] = list(self.shape), list(self.bell_hz), list(self.lag_range_s)
        return d


def efdd_mode(frequency_hz: Any, s1: Any, u1: Any, peak_line: int, *, nperseg: int, window: str | np.ndarray = "hann",
              mac_threshold: float = 0.8, min_level: float = 0.01, amplitude_range: Sequence[float] = (0.9, 0.2),
              correct_window: bool = True, min_bell_halfwidths: float = 3.0, sensor_x_m: Any = None) -> EfddMode:
    """EFDD damping and frequency of the mode at ``peak_line`` of an FDD (steps 1-3).

    Parameters
    ----------
    frequency_hz : array_like, shape (lines,)
        Frequency lines, Hz: ``k fs / nperseg``, ``k = 0 .. nperseg // 2``.
    s1 : array_like, shape (lines,)
        First singular value of the PSD matrix (units^2/Hz).
    u1 : array_like, shape (lines, channels)
        First singular vectors (complex).
    peak_line : int
        Index of the peak line.
    nperseg : int
        Welch segment length ``N`` (samples); ``fs = nperseg * frequency_hz[1]``.
    window : str or array_like
        The Welch window (for the lag-window correction).
    mac_threshold, min_level : float
        SDOF bell bounds (:func:`sdof_bell`).
    amplitude_range : (float, float)
        ``(high, low)`` fractions of the maximum between which extrema are fitted.
    correct_window : bool
        Divide the correlation by the lag window ``r_w`` (module docstring, step 2).
    min_bell_halfwidths : float
        The bell must reach ``min_bell_halfwidths`` half-power half-widths ``zeta f`` of the
        estimate on both sides of the peak, else ``status = "narrow_bell"`` and no estimate
        (module docstring, step 4).
    sensor_x_m : array_like, optional
        Sensor positions (sign convention of the shape).

    Returns
    -------
    EfddMode
    """
    f = np.asarray(frequency_hz, float)
    s1 = np.asarray(s1, float)
    u1 = np.asarray(u1)
    n = int(nperseg)
    if f.ndim != 1 or len(f) != n // 2 + 1 or s1.shape != f.shape or u1.shape[0] != len(f):
        raise ParameterError(f"nperseg = {nperseg!r}: frequency_hz, s1 and u1 must have nperseg // 2 + 1 = "
                             f"{n // 2 + 1} lines (got {len(f)}, {len(s1)}, {u1.shape[0]})")
    k0 = int(peak_line)
    if not 0 < k0 < len(f):
        raise ParameterError(f"peak_line = {peak_line!r}: must be a line index in 1..{len(f) - 1}")
    mt, ml = _fraction("mac_threshold", mac_threshold), _fraction("min_level", min_level)
    hi, lo = amplitude_range_of(amplitude_range)
    df = f[1] - f[0]
    fs = n * df
    bell = sdof_bell(s1, u1, k0, mac_threshold=mt, min_level=ml)
    if isinstance(window, str):
        rw, usable = _lags(window, n)
    else:
        rw = lag_window(window, n)
        usable = max_lag(rw)
    r = sdof_correlation(s1, bell, n)[:usable + 1]
    if correct_window:
        r = r / rw[:len(r)]
    fit = decay_fit(r, fs, (hi, lo))
    reach = min(f[k0] - f[bell[0]], f[bell[1]] - f[k0])         # Hz, on the bell's shorter side
    halfwidth = fit["damping_ratio"] * fit["frequency_hz"]          # zeta f, Hz
    if fit["status"] != "too_few_extrema" and not reach >= min_bell_halfwidths * halfwidth:
        fit.update(status="narrow_bell", frequency_hz=math.nan, damped_frequency_hz=math.nan, damping_ratio=math.nan)
    return EfddMode(peak_hz=float(f[k0]), frequency_hz=fit["frequency_hz"],
                    damped_frequency_hz=fit["damped_frequency_hz"], damping_ratio=fit["damping_ratio"],
                    shape=tuple(float(v) for v in normalise_shape(u1[k0], sensor_x_m)),
                    bell_hz=(float(f[bell[0]]), float(f[bell[1]])), n_bell_lines=bell[1] - bell[0] + 1,
                    n_extrema=fit["n_extrema"], lag_range_s=tuple(fit["lag_range_s"]), resolution_hz=float(df),
                    window_corrected=bool(correct_window), status=fit["status"],
                    lag_s=np.arange(len(r)) / fs, correlation=r)


@dataclass(frozen=True)
class EfddResult(ModeArrays):
    """EFDD of one record at the requested frequencies (one :class:`EfddMode` each)."""
    requested_hz: tuple[float, ...]
    modes: tuple[EfddMode, ...]
    settings: dict
    sensor_x_m: tuple[float, ...] | None = None   # m, if given (names the CSV's shape columns)

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): method, settings, requested frequencies (Hz) and modes."""
        return {"method": "efdd", "settings": dict(self.settings), "requested_hz": list(self.requested_hz),
                "sensor_x_m": None if self.sensor_x_m is None else list(self.sensor_x_m),
                "modes": [m.to_dict() for m in self.modes]}

    def to_json(self, path=None) -> str:
        """:meth:`to_dict` as JSON text, also written (atomically) to ``path`` if given."""
        return json_text(self.to_dict(), path)

    def to_csv(self, path=None) -> str:
        """One row per requested frequency (``method``, ``frequency_hz``, ``damping_ratio``, ...)."""
        m = len(self.modes[0].shape) if self.modes else 0
        cols = (["method", "requested_hz", "peak_hz", "frequency_hz", "damping_ratio", "bell_low_hz",
                 "bell_high_hz", "n_extrema", "resolution_hz", "status"] + shape_csv_columns(self.sensor_x_m, m))
        rows = [["efdd", q, md.peak_hz, md.frequency_hz, md.damping_ratio, md.bell_hz[0], md.bell_hz[1],
                 md.n_extrema, md.resolution_hz, md.status] + list(md.shape)
                for q, md in zip(self.requested_hz, self.modes)]
        return csv_table(cols, rows, path)


def efdd(x: Any, fs_hz: float, frequencies_hz: Sequence[float], *, resolution_hz: float = 0.02,
         window: str = "hann", overlap: float = 0.5, detrend: str = "constant", peak_search: float = 0.02,
         mac_threshold: float = 0.8, min_level: float = 0.01, amplitude_range: Sequence[float] = (0.9, 0.2),
         correct_window: bool = True, min_bell_halfwidths: float = 3.0, sensor_x_m: Any = None,
         spectra: FddResult | None = None) -> EfddResult:
    """FDD of ``x`` at ``resolution_hz``, then EFDD at the ``s1`` maximum nearest each frequency.

    Parameters
    ----------
    x : array_like, shape (samples, channels)
    fs_hz : float
        Sampling rate, Hz.
    frequencies_hz : sequence of float
        Approximate mode frequencies (e.g. FDD peaks at the detection resolution), Hz.
    resolution_hz : float
        Line spacing of the EFDD's own FDD, Hz (``nperseg = round(fs / resolution_hz)``).
    window, overlap, detrend
        Welch settings, as :func:`vbi.oma.fdd.fdd`.
    peak_search : float
        The peak is the largest ``s1`` within ``+- peak_search * f`` (and at least one line) of
        each requested frequency.
    mac_threshold, min_level, amplitude_range, correct_window, min_bell_halfwidths, sensor_x_m
        As :func:`efdd_mode`.
    spectra : FddResult, optional
        That FDD already computed (e.g. by :func:`vbi.oma.fdd.prefix_fdd`); ``x`` is then not
        read.  Its line spacing must be ``fs / round(fs / resolution_hz)``.

    Returns
    -------
    EfddResult
    """
    if spectra is None:
        F = fdd(x, fs_hz, resolution_hz=resolution_hz, window=window, overlap=overlap, detrend=detrend)
    else:
        F = spectra
        if F.nperseg != segment_length(fs_hz, resolution_hz) or F.window != window:
            raise ParameterError(f"spectra: computed with {F.nperseg} samples per segment and window {F.window!r}; "
                                 f"efdd needs {segment_length(fs_hz, resolution_hz)} (resolution_hz = "
                                 f"{resolution_hz:g}) and {window!r}")
    ps = _fraction("peak_search", peak_search)
    f, s1 = F.frequency_hz, F.s1
    modes = []
    for f0 in frequencies_hz:
        f0 = float(f0)
        if not 0.0 < f0 < f[-1]:
            raise ParameterError(f"frequencies_hz = {list(frequencies_hz)!r}: each must lie inside (0, {f[-1]:g}) Hz")
        w = max(1, int(round(ps * f0 / F.resolution_hz)))
        c = int(round(f0 / F.resolution_hz))
        a, b = max(1, c - w), min(len(f) - 1, c + w)
        k0 = a + int(np.argmax(s1[a:b + 1]))
        modes.append(efdd_mode(f, s1, F.first_vector, k0, nperseg=F.nperseg, window=window,
                               mac_threshold=mac_threshold, min_level=min_level, amplitude_range=amplitude_range,
                               correct_window=correct_window, min_bell_halfwidths=min_bell_halfwidths,
                               sensor_x_m=sensor_x_m))
    settings = {"resolution_hz": F.resolution_hz, "nperseg": F.nperseg, "n_segments": F.n_segments, "window": window,
                "overlap": overlap, "mac_threshold": mac_threshold, "min_level": min_level,
                "amplitude_range": list(amplitude_range), "correct_window": bool(correct_window),
                "min_bell_halfwidths": min_bell_halfwidths}
    return EfddResult(requested_hz=tuple(float(v) for v in frequencies_hz), modes=tuple(modes), settings=settings,
                      sensor_x_m=positions(sensor_x_m))
