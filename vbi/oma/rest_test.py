"""The parked instrumented vehicle's rest test: its own mode, and the band excluded from the bridge's.

Section 3.2 of the paper identifies the vehicle's mode from a record of the vehicle alone
and discards the bridge peaks inside its band.  :func:`characterise_vehicle` simulates that
record (:func:`parked_vehicle_response`) and reads it (:func:`vehicle_band`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validate, vehicles
from ..errors import ParameterError
from .detection import Identification, detect, detection_thresholds
from .fdd import fdd, window_coherence_lag
from .settings import EXCITATIONS, Settings

#: Tag of the rest test's random stream ("VEHI").
VEHICLE_TAG = 0x56454849
#: The lines averaged span at most this fraction of the half-power width.
REST_AVERAGING_FRACTION = 0.25


@dataclass(frozen=True)
class VehicleBand:
    """The parked vehicle's identified mode and the exclusion band derived from it.

    Attributes
    ----------
    frequency_hz : float
        Maximum of the rest test's (line-averaged) ``s1``, Hz.
    band_hz : tuple of float
        Half-power band: the outermost crossings of half the peak, Hz.
    damping_ratio : float
        Half-power estimate ``(f_hi - f_lo) / (2 f)`` (-).
    prominence_ratio : float
        Peak over the high-frequency floor (the sanity check of :func:`vehicle_band`).
    source : str
        ``"simulated"`` or ``"measured"``.
    excitation : str or None
        Input of a simulated rest test (:data:`vbi.oma.settings.EXCITATIONS`).
    duration_s : float or None
        Its duration, s.
    seed : int or None
        Its seed.
    model_frequency_hz : float or None
        ``sqrt(k/m) / 2 pi`` of the sprung mass, Hz.
    model_damping_ratio : float or None
        ``c / (2 sqrt(k m))`` (-).
    identification : Identification or None
        What the bridge detection rule makes of the same spectrum (plots, diagnostics).
    averaged_lines : int
        Lines averaged before reading the band (1: none).
    """
    frequency_hz: float
    band_hz: tuple[float, float]
    damping_ratio: float
    prominence_ratio: float
    source: str
    excitation: str | None = None
    duration_s: float | None = None
    seed: int | None = None
    model_frequency_hz: float | None = None
    model_damping_ratio: float | None = None
    identification: Identification | None = field(default=None, repr=False, compare=False)
    averaged_lines: int = 1

    def to_dict(self) -> dict:
        """The figures as plain data (without the diagnostic identification)."""
        d = {k: getattr(self, k) for k in ("frequency_hz", "damping_ratio", "prominence_ratio", "source",
                                             "excitation", "duration_s", "seed", "model_frequency_hz",
                                             "model_damping_ratio", "averaged_lines")}
        d["band_hz"] = list(self.band_hz)
        return d


def parked_vehicle_response(instrumented, fs_hz: float, duration_s: float, *, seed: int,
                            excitation: str = "ground_acceleration") -> np.ndarray:
    """Body acceleration of the parked sprung mass on rigid ground under white noise.

    Parameters
    ----------
    instrumented : vbi.parameters.Instrumented
        Body mass ``m`` (kg), suspension stiffness ``k`` (N/m) and damping ``c`` (N s/m); the
        wheel rests on the ground, so its mass plays no part.
    fs_hz : float
        Sampling rate, Hz.
    duration_s : float
        Record length, s.
    seed : int
        Seed of the stream ``SeedSequence([seed, VEHICLE_TAG])``.
    excitation : {"ground_acceleration", "body_force"}
        Unit-variance white noise held over each sample, as ground acceleration ``a_g``
        (``m u'' + c u' + k u = -m a_g``, ``u`` the relative displacement, body acceleration
        ``-(c u' + k u) / m``: the base-excitation path the vehicle has on the bridge) or as a
        force on the body.

    Returns
    -------
    numpy.ndarray
        Body acceleration, m/s^2 per unit input, ``round(duration_s * fs_hz)`` samples.

    Notes
    -----
    Exact zero-order-hold discretisation of the one-degree-of-freedom state space
    (``scipy.signal.cont2discrete``), run with ``lfilter``; a warm-up of ten decay times
    ``2m / c`` is discarded.
    """
    import scipy.signal
    fs_hz = validate.positive("fs_hz", fs_hz)
    duration_s = validate.positive("vehicle duration_s", duration_s)
    validate.choice("vehicle excitation", excitation, EXCITATIONS)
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
    g = np.random.default_rng(np.random.SeedSequence([validate.integer("seed", seed, lo=0), VEHICLE_TAG]))
    return scipy.signal.lfilter(b[0], a, g.standard_normal(n + warm))[warm:]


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


def vehicle_band(y: Any, fs_hz: float, *, settings: Settings, source: str = "measured", **info) -> VehicleBand:
    """Characterise the parked vehicle from its own record (one channel, the rest test).

    Parameters
    ----------
    y : array_like
        The vehicle's body acceleration alone, one channel (any units).
    fs_hz : float
        Sampling rate, Hz.
    settings : Settings
        The bridge records' FDD settings, the detection rule's ``alpha`` and coherence lag.
    source : str
        ``"measured"`` or ``"simulated"``.
    info
        Further :class:`VehicleBand` fields (excitation, duration, seed, model figures).

    Returns
    -------
    VehicleBand

    Raises
    ------
    ParameterError
        If the record has more than one channel or is constant, if the peak lies within the
        coherence lag of 0 Hz (resolution too coarse, or drift), or if its half-power level
        does not stand clearly above the high-frequency floor (record too short or too noisy).

    Notes
    -----
    The rest test is a controlled experiment with one response peak and no competing modes,
    so its peak and band are read from the spectrum directly rather than with the detection
    rule, whose local floor window is sized for lightly damped bridge modes: the vehicle's
    peak (``zeta ~ 0.27``, about 0.34 Hz wide) fills that window at fine resolutions, and then
    nothing passes.  With the same FDD as the bridge records (single channel):

    (1) *averaging*: a resolution finer than the peak needs only adds scatter (fewer Welch
        segments), so ``2h + 1`` adjacent lines are averaged, ``h`` growing from 0 while
        ``(2h + 1) df <= REST_AVERAGING_FRACTION W(h)``, ``W(h)`` the half-power width of the
        spectrum averaged so.  The band is then nearly independent of the resolution; for the
        paper's vehicle (``W ~ 0.34 Hz``) nothing is averaged unless ``df < W / 12 ~ 0.03 Hz``;
    (2) *peak*: the maximum of the (averaged) ``s1`` above 0 Hz; it must lie at least ``d``
        lines (the coherence lag) above 0 Hz, else the resolution does not resolve it from
        the segment mean and drift, and the message names the resolution needed;
    (3) *band*: from the lowest to the highest frequency at which ``s1`` is above half its
        peak (outermost -3 dB crossings, linearly interpolated; 0 Hz if the band reaches the
        first line): every frequency at which the parked vehicle responds within 3 dB of its
        maximum is excluded, and a noisy dip inside the band does not cut it short;
    (4) *sanity check*: the half-power level must stand above the high-frequency floor (the
        median of ``s1`` over the upper half of the lines), ``s1_peak / 2 > r floor``, ``r``
        the detection rule's prominence threshold for those lines (the level a white-noise
        record's maximum exceeds with probability ``alpha``).

    At the paper's 0.06 Hz this gives the same peak and band as reading the raw spectrum
    around its maximum (0.540 Hz, [0.357, 0.700] Hz for the book's record).
    """
    a = validate.channels("vehicle record", y)
    if a.shape[1] != 1:
        raise ParameterError(f"vehicle record: has {a.shape[1]} channels; give the one channel of the parked vehicle")
    if np.ptp(a) == 0:
        raise ParameterError(f"vehicle record: all {a.shape[0]} samples equal {a[0, 0]:g} (a constant record); "
                             f"the parked-vehicle test needs the vehicle's response")
    res = fdd(a, fs_hz, **settings.fdd_options())
    f, s1 = res.frequency_hz, res.s1
    df = res.resolution_hz
    nf = len(f)
    lag = settings.coherence_lag_lines or window_coherence_lag(res.window, res.nperseg)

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
    alpha = settings.false_alarm_probability
    r, _ = detection_thresholds(res.dof, nf - 1, 1, alpha)
    ratio = float(s[k] / floor) if floor > 0 else math.inf
    if not ratio > 2.0 * r:
        raise ParameterError(
            f"vehicle record: its spectrum's maximum ({f[k]:.3g} Hz) is only {ratio:.3g} times the high-frequency "
            f"floor (median of the upper half of the spectrum); its half-power level must exceed {r:.3g} x floor "
            f"(the level noise alone reaches with probability {alpha:g}), i.e. a ratio "
            f"> {2.0 * r:.3g}: the parked-vehicle test cannot characterise the vehicle (record too short or too noisy)")
    if k < lag:
        raise ParameterError(
            f"fdd.resolution_hz = {settings.resolution_hz:g}: the parked vehicle's spectrum peaks at line {k} "
            f"({f[k]:.3g} Hz), within {lag} lines of 0 Hz, where the segment mean and drift leak in; the "
            f"vehicle's mode is not resolved: use a resolution of at most {f[k] / lag:.3g} Hz "
            f"(or remove low-frequency drift from the vehicle record)")
    diag = detect(res, **dict(settings.detection_options(), band_hz=(None, None)))
    return VehicleBand(frequency_hz=float(f[k]), band_hz=(lo, hi), damping_ratio=(hi - lo) / (2 * float(f[k])),
                       prominence_ratio=ratio, source=source, identification=diag, averaged_lines=2 * h + 1,
                       **info)


def characterise_vehicle(instrumented, fs_hz: float, duration_s: float, *, seed: int,
                         settings: Settings) -> VehicleBand:
    """Simulate the parked vehicle's rest test and identify it.

    Parameters
    ----------
    instrumented : vbi.parameters.Instrumented
        The instrumented vehicle (Table 3).
    fs_hz : float
        Sampling rate, Hz (the bridge record's).
    duration_s : float
        Rest-test duration, s.
    seed : int
        Seed of the rest test's stream.
    settings : Settings
        Identification settings; ``vehicle_excitation`` is the rest test's input.

    Returns
    -------
    VehicleBand
        :func:`vehicle_band` of :func:`parked_vehicle_response`, with the sprung mass's
        model frequency and damping ratio (:mod:`vbi.vehicles`) for comparison.
    """
    y = parked_vehicle_response(instrumented, fs_hz, duration_s, seed=seed, excitation=settings.vehicle_excitation)
    m, k, c = instrumented.body_mass_kg, instrumented.stiffness_n_m, instrumented.damping_n_s_m
    return vehicle_band(y, fs_hz, settings=settings, source="simulated", excitation=settings.vehicle_excitation,
                        duration_s=float(duration_s), seed=int(seed),
                        model_frequency_hz=vehicles.bounce_frequency_hz(m, k),
                        model_damping_ratio=vehicles.damping_ratio(m, k, c))
