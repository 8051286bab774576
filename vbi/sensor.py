"""A physical accelerometer in place of "p % noise": noise density, range, ADC and output rate.

The paper adds Gaussian white noise of "p %" to the simulated records (Section 3.2;
:func:`vbi.oma.noise.add_noise`).  A real instrument is described by its noise density, range,
converter resolution and output rate.  :func:`measure` models one channel in the order a device
processes the signal:

1. **Analogue signal**: the acceleration (m/s^2) plus the sensor noise, Gaussian and white with
   one-sided density ``D = noise_density_ug_rthz`` (1 ug = 1e-6 g0, g0 = 9.80665 m/s^2) up to
   the input's Nyquist frequency: standard deviation ``D sqrt(fs / 2)`` per input sample.
2. **Analogue band** (optional): a 2-pole Butterworth low-pass with its -3 dB corner at
   ``bandwidth_hz``, a 1-pole high-pass at ``highpass_hz`` (AC coupling of piezoelectric/IEPE
   sensors); causal, as the circuit, discretised by the bilinear transform with the corner
   pre-warped (``scipy.signal.butter(..., fs=fs)``).  A low-pass corner at or above ``fs / 2``
   does nothing at that rate and is skipped.
3. **Anti-alias filter and sampling** at ``f_out = output_rate_hz``: a linear-phase Kaiser-window
   FIR (``scipy.signal.kaiserord`` / ``firwin``), flat to ``f_p = passband_fraction f_out / 2``
   and attenuating by at least ``A = stopband_attenuation_db`` from ``f_s = f_out / 2`` on, so
   nothing aliases below ``f_s``; ripple ``~10^(-A/20)`` in both bands.  Kaiser's order formula
   is empirical: the stopband is checked on a fine grid and the design target raised in 0.5 dB
   steps until it holds.  Applied by polyphase resampling (``scipy.signal.resample_poly``, which
   removes the delay: zero phase) with ``f_out / fs = up / down`` (``down <= 1000``; integer
   decimation is ``up = 1``).  This is the flat filter of a delta-sigma converter; MEMS parts
   have softer digital filters (corners in the presets' comments), so the model is kinder to
   them above ``f_p``.
4. **Static acceleration** ``static_g`` (gravity along the axis: +1 g for a vertical DC-coupled
   sensor at rest, 0 for an AC-coupled one) takes part of the range.  It passes the filters at
   their DC gain 1 and is added after them (avoiding the step they would see at t = 0).
5. **Clipping and quantisation**: step ``q = 2 FS / 2^b`` (``FS = full_scale_g``,
   ``b = adc_bits``), mid-tread rounding to the codes ``-2^(b-1) ... 2^(b-1) - 1``: the reading
   lies in ``[-FS, FS - q]`` (two's complement) and sticks at the end code beyond full scale.

The result is the reading minus the nominal static acceleration.  For a busy signal the
quantisation error is white, of variance ``q^2 / 12`` over ``[0, f_out / 2]``, so the noise floor
in the passband is ``D^2 + q^2 / (6 f_out)`` ((m/s^2)^2/Hz, :func:`noise_floor_psd`).

The noise has its own stream, ``numpy.random.SeedSequence([seed, SENSOR_TAG])``, independent of
the traffic, roughness and "p %" streams and of the sensor: two sensors measuring with one seed
see the same standard-normal draws, scaled differently, so comparisons between sensor classes
are not blurred by different realisations.  Presets with their sources:
``parameters/sensors.yaml`` (:func:`load_sensors`).

References
----------
Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39: Section 3.2 (noise), Section 4.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import scipy.signal

from .errors import ParameterError
from .polyphase import fir_decimate

G0 = 9.80665            # m/s^2: the standard gravity of "g" and "ug" in data sheets
UG = 1e-6 * G0          # 1 ug in m/s^2
SENSOR_TAG = 0x53454E53  # "SENS": the sensor-noise stream differs from every other stream
MAX_DENOMINATOR = 1000  # rational resampling f_out / fs = up / down with down <= 1000
_HZ = (lambda v: v > 0, "a number > 0 (Hz)")
_HZ_OR_NULL = (lambda v: v > 0, "a number > 0 (Hz) or null")
_CHECKS = {  # key: (test of the float value, what is allowed)
    "noise_density_ug_rthz": (lambda v: v >= 0, "a number >= 0 (ug/sqrt(Hz))"),
    "full_scale_g": (lambda v: v > 0, "a number > 0 (g)"),
    "output_rate_hz": _HZ,
    "passband_fraction": (lambda v: 0 < v < 1, "a number > 0 and < 1"),
    "stopband_attenuation_db": (lambda v: 20 <= v <= 150, "a number from 20 to 150 (dB)"),
    "bandwidth_hz": _HZ_OR_NULL,
    "highpass_hz": _HZ_OR_NULL,
    "static_g": (math.isfinite, "a finite number (g)"),
}


def _real(where: str, value: Any, test: Callable[[float], bool], allowed: str) -> float:
    """``float(value)`` if it is a finite real number passing ``test``; else ParameterError."""
    numeric = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (numeric and math.isfinite(value) and test(float(value))):
        raise ParameterError(f"{where} = {value!r}: must be {allowed}")
    return float(value)


@dataclass(frozen=True)
class Sensor:
    """One accelerometer channel: noise, range, converter, output rate (module docstring).

    Parameters
    ----------
    name, model, source : str
        Preset name; the device modelled and where its figures come from.
    noise_density_ug_rthz : float
        White noise density ``D`` of the analogue output, ug/sqrt(Hz) (>= 0).
    full_scale_g : float
        Full-scale range ``FS``: the reading is clipped to ``[-FS, FS - q]``, g (> 0).
    adc_bits : int
        Converter resolution ``b`` (1 ... 32); step ``q = 2 FS / 2^b``.
    output_rate_hz : float
        Output data rate ``f_out``, Hz (> 0, at most the input rate).
    passband_fraction : float
        Anti-alias passband edge over the output Nyquist frequency, in (0, 1).
    stopband_attenuation_db : float
        Anti-alias attenuation from ``f_out / 2`` on, dB (20 ... 150).
    bandwidth_hz, highpass_hz : float or None
        Analogue band: 2-pole low-pass and 1-pole high-pass corners (-3 dB), Hz.
    static_g : float
        Static acceleration along the axis (gravity), g; ``|static_g| < FS``; 0 when
        ``highpass_hz`` is set (an AC-coupled sensor does not see it).
    """
    name: str
    noise_density_ug_rthz: float
    full_scale_g: float
    adc_bits: int
    output_rate_hz: float
    passband_fraction: float = 0.8
    stopband_attenuation_db: float = 100.0
    bandwidth_hz: float | None = None
    highpass_hz: float | None = None
    static_g: float = 0.0
    model: str = ""
    source: str = ""

    def __post_init__(self):
        w = f"sensors.{self.name}"
        for key, (test, allowed) in _CHECKS.items():  # frozen: store the checked values as floats
            if getattr(self, key) is not None or key not in ("bandwidth_hz", "highpass_hz"):
                object.__setattr__(self, key, _real(f"{w}.{key}", getattr(self, key), test, allowed))
        bits = self.adc_bits
        if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 1 <= bits <= 32:
            raise ParameterError(f"{w}.adc_bits = {bits!r}: must be an integer from 1 to 32")
        object.__setattr__(self, "adc_bits", int(bits))
        if None not in (self.highpass_hz, self.bandwidth_hz) and self.highpass_hz >= self.bandwidth_hz:
            raise ParameterError(f"{w}.highpass_hz = {self.highpass_hz!r}: must be below bandwidth_hz = "
                                 f"{self.bandwidth_hz!r}")
        _real(f"{w}.static_g", self.static_g, lambda v: abs(v) < self.full_scale_g,
              f"a number with |static_g| < full_scale_g = {self.full_scale_g!r}")
        if self.highpass_hz is not None and self.static_g != 0:
            raise ParameterError(f"{w}.static_g = {self.static_g!r}: must be 0 with highpass_hz set "
                                 "(an AC-coupled sensor does not see a static acceleration)")
        for key in [k for k in ("name", "model", "source") if not isinstance(getattr(self, k), str)][:1]:
            raise ParameterError(f"{w}.{key} = {getattr(self, key)!r}: must be a string")

    @property
    def quantum_m_s2(self) -> float:
        """Converter step ``q = 2 FS / 2^b``, m/s^2."""
        return 2.0 * self.full_scale_g * G0 / 2.0 ** self.adc_bits

    @classmethod
    def from_dict(cls, name: str, d: Any) -> "Sensor":
        """A sensor from the mapping of one preset (keys as the dataclass fields but ``name``)."""
        keys = [f.name for f in dataclasses.fields(cls)][1:]
        required = [f.name for f in dataclasses.fields(cls)[1:] if f.default is dataclasses.MISSING]
        if not isinstance(d, Mapping):
            raise ParameterError(f"sensors.{name} = {d!r}: must be a mapping with keys {', '.join(required)}")
        bad = [k for k in d if k not in keys] or [k for k in required if k not in d]
        if bad:
            what = "unknown key; allowed keys are " + ", ".join(keys) if bad[0] not in keys else "missing key"
            raise ParameterError(f"sensors.{name}.{bad[0]}: {what}")
        return cls(name=name, **d)

    def to_dict(self) -> dict:
        """The preset as plain data (the YAML mapping plus ``name``)."""
        return dataclasses.asdict(self)

    def replace(self, **changes: Any) -> "Sensor":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def default_sensors_path() -> Path:
    """``parameters/sensors.yaml`` of this checkout."""
    return Path(__file__).resolve().parent.parent / "parameters" / "sensors.yaml"


def load_sensors(path: str | Path | None = None) -> dict[str, Sensor]:
    """All presets of a sensor file (default :func:`default_sensors_path`), by name."""
    from .parameters import read_yaml
    p = Path(path) if path is not None else default_sensors_path()
    data = read_yaml(p, "sensor file")
    if not isinstance(data, Mapping) or not isinstance(data.get("sensors"), Mapping) or len(data) != 1:
        raise ParameterError(f"{p}: must hold one mapping 'sensors' of named sensor presets")
    return {str(k): Sensor.from_dict(str(k), v) for k, v in data["sensors"].items()}


def preset(name: str, path: str | Path | None = None) -> Sensor:
    """The preset ``name`` of :func:`load_sensors`; an unknown name lists the known ones."""
    sensors = load_sensors(path)
    if name not in sensors:
        raise ParameterError(f"sensor = {name!r}: unknown preset; known presets are {', '.join(sensors)}")
    return sensors[name]


def sensor_noise_generator(seed: int) -> np.random.Generator:
    """The sensor-noise stream ``SeedSequence([seed, SENSOR_TAG])`` (seed: integer >= 0)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed = {seed!r}: must be an integer >= 0")
    return np.random.default_rng(np.random.SeedSequence([int(seed), SENSOR_TAG]))


def anti_alias_filter(fs_hz: float, output_rate_hz: float, *, passband_fraction: float = 0.8,
                      stopband_attenuation_db: float = 100.0) -> tuple[int, int, np.ndarray]:
    """Resampling ratio and anti-alias FIR of step 3 (module docstring).

    Parameters
    ----------
    fs_hz, output_rate_hz : float
        Input rate and output rate ``f_out <= fs_hz``, Hz; ``f_out / fs_hz = up / down`` with
        ``down <= 1000``.
    passband_fraction, stopband_attenuation_db : float
        Passband edge ``passband_fraction f_out / 2``; attenuation >= ``A`` dB from ``f_out / 2`` on.

    Returns
    -------
    up, down : int
        The ratio ``f_out / fs_hz`` in lowest terms.
    taps : ndarray
        Odd-length symmetric FIR at the rate ``up fs_hz``, DC gain 1, for
        ``scipy.signal.resample_poly(x, up, down, window=taps)`` (which scales it by ``up``);
        empty when ``f_out == fs_hz`` (nothing to do).
    """
    fs = _real("fs_hz", fs_hz, *_HZ)
    f_out = _real("output_rate_hz", output_rate_hz, *_HZ)
    if f_out > fs:
        raise ParameterError(f"output_rate_hz = {output_rate_hz!r}: must not exceed the input rate fs_hz = "
                             f"{fs_hz!r} (the sensor cannot sample faster than the signal is given)")
    ratio = Fraction(f_out / fs).limit_denominator(MAX_DENOMINATOR)
    if abs(ratio.numerator / ratio.denominator * fs - f_out) > 1e-9 * f_out:
        raise ParameterError(f"output_rate_hz = {output_rate_hz!r}: its ratio to fs_hz = {fs_hz!r} must be a "
                             f"fraction up/down with down <= {MAX_DENOMINATOR} (e.g. {fs / 5:g} or {fs / 2:g} Hz)")
    frac = _real("passband_fraction", passband_fraction, *_CHECKS["passband_fraction"])
    atten = _real("stopband_attenuation_db", stopband_attenuation_db, *_CHECKS["stopband_attenuation_db"])
    up, down = ratio.numerator, ratio.denominator
    if up == down:  # f_out == fs: nothing to do
        return 1, 1, np.zeros(0)
    f_pass, f_stop, fs_up = frac * f_out / 2, f_out / 2, fs * up
    # Kaiser's empirical order/beta formulas can miss A by up to a few dB: design for A, then
    # check the stopband on a fine grid and raise the design target until it is met
    for margin_db in np.arange(0.0, 20.0, 0.5):
        numtaps, beta = scipy.signal.kaiserord(atten + margin_db, (f_stop - f_pass) / (fs_up / 2))
        taps = scipy.signal.firwin(numtaps | 1, (f_pass + f_stop) / 2, window=("kaiser", beta), fs=fs_up)
        if _stopband_peak(taps, f_stop, fs_up) <= 10.0 ** (-(atten + 0.1) / 20):
            return up, down, taps
    raise AssertionError(f"anti-alias design failed for A = {atten} dB")  # not reached for A <= 150


def _stopband_peak(taps: np.ndarray, f_stop: float, fs: float) -> float:
    """``max |H(f)|`` over ``[f_stop, fs / 2]``: at the edge, and on an FFT grid (>= 16 points per sidelobe)."""
    n_fft = 1 << max(14, int(np.ceil(np.log2(16 * taps.size))))
    h = np.abs(np.fft.rfft(taps, n_fft))
    edge = abs(np.dot(taps, np.exp(-2j * np.pi * f_stop / fs * np.arange(taps.size))))
    return max(edge, h[np.arange(h.size) * fs / n_fft >= f_stop].max())


def analogue_band(x: np.ndarray, fs_hz: float, sensor: Sensor) -> np.ndarray:
    """Step 2: the optional analogue low-pass (2-pole) and high-pass (1-pole), causal, along axis 0."""
    hp, lp = sensor.highpass_hz, sensor.bandwidth_hz
    if hp is not None and hp >= fs_hz / 2:
        raise ParameterError(f"sensors.{sensor.name}.highpass_hz = {hp!r}: must be below the Nyquist "
                             f"frequency of the input, {fs_hz / 2:g} Hz")
    for order, corner, kind in ((1, hp, "highpass"), (2, lp, "lowpass")):
        if corner is not None and corner < fs_hz / 2:
            x = scipy.signal.sosfilt(scipy.signal.butter(order, corner, kind, fs=fs_hz, output="sos"), x, axis=0)
    return x


def digitise(x_m_s2: np.ndarray, sensor: Sensor) -> np.ndarray:
    """Step 5: clip and quantise (mid-tread) a sampled reading, m/s^2 in and out."""
    q, half = sensor.quantum_m_s2, 2.0 ** (sensor.adc_bits - 1)
    return np.clip(np.rint(np.asarray(x_m_s2, dtype=float) / q), -half, half - 1) * q


def _samples(acc: Any) -> np.ndarray:
    try:
        a = np.asarray(acc, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("acc_m_s2: must be a numeric array (samples, or samples x channels)") from None
    if a.ndim not in (1, 2) or a.shape[0] < 2:
        raise ParameterError(f"acc_m_s2: shape {a.shape} is not (samples,) or (samples, channels) with >= 2 samples")
    if not np.isfinite(a).all():
        raise ParameterError(f"acc_m_s2: holds {int((~np.isfinite(a)).sum())} non-finite samples; must be finite")
    return a


def measure(acc_m_s2: Any, fs_hz: float, sensor: Sensor, *, seed: int) -> tuple[np.ndarray, float]:
    """The record a sensor would deliver for a simulated acceleration (steps 1-5, module docstring).

    Parameters
    ----------
    acc_m_s2 : array (samples,) or (samples, channels)
        Acceleration at the sensor, m/s^2, sample ``k`` at ``t = k / fs_hz``; every channel is
        an identical, independent sensor.
    fs_hz : float
        Its sampling rate (the simulation's: 500 Hz in the paper's case), Hz.
    sensor : Sensor
        The sensor (:func:`preset`).
    seed : int
        Sensor-noise seed (:func:`sensor_noise_generator`): the same seed, the same output.

    Returns
    -------
    samples, fs_out : ndarray, float
        The reading minus the static acceleration, m/s^2, at the output rate ``fs_out`` (Hz),
        with the input's number of dimensions; sample ``k`` at ``t = k / fs_out``.
    """
    _check_sensor(sensor)
    a = _samples(acc_m_s2)
    filt = _filter(fs_hz, sensor)                     # checks fs_hz and the output rate first
    rng, fs = sensor_noise_generator(seed), float(fs_hz)
    if sensor.noise_density_ug_rthz > 0:
        a = a + rng.standard_normal(a.shape) * (sensor.noise_density_ug_rthz * UG * math.sqrt(fs / 2))
    a, fs_out = _linear_steps(a, fs, sensor, filt)
    static = sensor.static_g * G0
    return digitise(a + static, sensor) - static, fs_out


def _check_sensor(sensor: Any) -> None:
    if not isinstance(sensor, Sensor):
        raise ParameterError(f"sensor = {sensor!r}: must be a vbi.sensor.Sensor (see vbi.sensor.preset)")


def _filter(fs_hz: float, sensor: Sensor) -> tuple[int, int, np.ndarray]:
    return anti_alias_filter(fs_hz, sensor.output_rate_hz, passband_fraction=sensor.passband_fraction,
                             stopband_attenuation_db=sensor.stopband_attenuation_db)


def _linear_steps(a: np.ndarray, fs: float, sensor: Sensor, filt) -> tuple[np.ndarray, float]:
    """Steps 2-4 (analogue band, anti-alias filter ``filt`` of :func:`_filter`, resampling):
    linear in ``a``."""
    up, down, taps = filt
    a = analogue_band(a, fs, sensor)
    if taps.size and up == 1:
        a = fir_decimate(a, taps, down)           # resample_poly(a, 1, down, window=taps), compiled
    elif taps.size:
        a = scipy.signal.resample_poly(a, up, down, axis=0, window=taps)
    return a, fs * up / down


def measure_many(acc_m_s2: Any, fs_hz: float, sensors: Sequence[Sensor], *, seed: int):
    """:func:`measure` of one acceleration by several sensors, one at a time (a generator).

    Sensors that differ only in their name and noise density (a density sweep,
    :func:`vbi.sensor_study.density_sensors`) share the filtering: steps 2-4 are linear and
    every sensor of one seed draws the same standard-normal noise ``n``, so the filtered
    ``x + D n`` is the filtered ``x`` plus ``D`` times the filtered ``n`` (equal to
    :func:`measure` up to round-off); clipping and quantisation follow per sensor.

    Yields
    ------
    samples, fs_out : ndarray, float
        As :func:`measure`, in the order of ``sensors``.
    """
    sensors = list(sensors)
    for s in sensors:
        _check_sensor(s)
    a = _samples(acc_m_s2)
    fs = float(fs_hz)
    keys = [s.replace(name="", noise_density_ug_rthz=0.0) for s in sensors]   # the sensor but its noise
    shared: list[tuple[Sensor, tuple]] = []        # (key, (clean, unit noise, fs_out))
    for s, key in zip(sensors, keys):
        if keys.count(key) < 2:
            yield measure(a, fs, s, seed=seed)
            continue
        got = next((v for k, v in shared if k == key), None)
        if got is None:
            filt = _filter(fs_hz, s)
            clean, fs_out = _linear_steps(a, fs, s, filt)
            unit = sensor_noise_generator(seed).standard_normal(a.shape) * (UG * math.sqrt(fs / 2))
            got = (clean, _linear_steps(unit, fs, s, filt)[0], fs_out)
            shared.append((key, got))
        clean, noise, fs_out = got
        y = clean + s.noise_density_ug_rthz * noise if s.noise_density_ug_rthz > 0 else clean
        static = s.static_g * G0
        yield digitise(y + static, s) - static, fs_out


def noise_floor_psd(sensor: Sensor) -> float:
    """One-sided PSD of the output noise in the passband, ``D^2 + q^2 / (6 f_out)``, (m/s^2)^2/Hz.

    The quantisation term assumes a busy signal (white error of variance ``q^2 / 12``).
    """
    return (sensor.noise_density_ug_rthz * UG) ** 2 + sensor.quantum_m_s2 ** 2 / (6.0 * sensor.output_rate_hz)


def noise_rms(sensor: Sensor, bandwidth_hz: float | None = None) -> float:
    """RMS of the output noise in a band of width ``bandwidth_hz`` (default ``f_out / 2``), m/s^2."""
    b = sensor.output_rate_hz / 2 if bandwidth_hz is None else _real("bandwidth_hz", bandwidth_hz, *_HZ)
    return math.sqrt(noise_floor_psd(sensor) * b)


def dynamic_range_db(sensor: Sensor, bandwidth_hz: float | None = None) -> float:
    """Largest unclipped sine over the noise, ``20 log10((FS - |static|) / sqrt(2) / noise_rms)``, dB.

    ``FS - |static|`` is the largest amplitude the sensor passes unclipped in its orientation;
    the noise is taken in a band of width ``bandwidth_hz`` (default ``f_out / 2``).  For a
    noiseless sensor with no static acceleration this is the classical ``6.02 b + 1.76`` dB.
    """
    amplitude = (sensor.full_scale_g - abs(sensor.static_g)) * G0
    return 20.0 * math.log10(amplitude / math.sqrt(2.0) / noise_rms(sensor, bandwidth_hz))


def required_dynamic_range_db(x: Any, smallest_rms: Any) -> np.ndarray:
    """What a record needs: ``20 log10(max|x_j| / sqrt(2) / smallest_rms)`` per channel, dB.

    ``smallest_rms``: the weakest component to resolve (e.g. :func:`band_rms` of a mode's band of
    width ``B``), units of ``x``.  A sensor's noise RMS in ``B`` is below it when
    ``dynamic_range_db(sensor, B) - 20 log10((FS - |static|) / max|x|)`` is at least this: the
    range the record leaves unused (a fixed +-2 g MEMS range is far larger than a bridge's
    milli-g) is dynamic range lost.
    """
    a, s = np.abs(_samples(x)).max(axis=0), np.asarray(smallest_rms, dtype=float)
    if not (np.all(np.isfinite(s)) and np.all(s > 0)):
        raise ParameterError(f"smallest_rms = {smallest_rms!r}: must be > 0 (units of x)")
    return 20.0 * np.log10(a / math.sqrt(2.0) / s)


def band_rms(x: Any, fs_hz: float, band_hz: tuple[float, float], *, resolution_hz: float = 0.06) -> np.ndarray:
    """RMS of each channel of ``x`` within ``band_hz = (f1, f2)``, units of ``x``.

    The one-sided Welch PSD (periodic Hann window, 50 % overlap, ``nperseg = round(fs /
    resolution_hz)``, as the study's FDD) integrated over the lines in ``[f1, f2]``.
    """
    return band_rms_many(x, fs_hz, [band_hz], resolution_hz=resolution_hz)[0]


def band_rms_many(x: Any, fs_hz: float, bands_hz: Sequence[tuple[float, float]], *,
                  resolution_hz: float = 0.06) -> list[np.ndarray]:
    """:func:`band_rms` of one record in several bands, from one Welch PSD."""
    a, fs = _samples(x), _real("fs_hz", fs_hz, *_HZ)
    checked = []
    for band in bands_hz:
        try:
            f1, f2 = map(float, band)
        except (TypeError, ValueError):
            f1 = f2 = math.nan
        if not 0 <= f1 < f2 <= fs / 2:
            raise ParameterError(f"band_hz = {band!r}: must be a pair (f1, f2) with 0 <= f1 < f2 <= fs_hz / 2 = "
                                 f"{fs / 2:g} Hz")
        checked.append((f1, f2))
    from .oma.fdd import psd_matrix, segment_length  # the FDD's segments and fast transforms
    res = _real("resolution_hz", resolution_hz, *_HZ)
    full = segment_length(fs, res)
    nperseg = min(a.shape[0], max(8, full))
    if nperseg == full and a.ndim == 2:           # scipy.signal.welch's estimate, by the FDD's code
        f, G = psd_matrix(a, fs, resolution_hz=res)
        p = np.diagonal(G, axis1=1, axis2=2).real
    else:
        f, p = scipy.signal.welch(a, fs=fs, nperseg=nperseg, axis=0)
    return [np.sqrt(p[(f >= f1) & (f <= f2)].sum(axis=0) * (f[1] - f[0])) for f1, f2 in checked]


def equivalent_noise_density(level: float, x: Any, fs_hz: float, definition: str = "std") -> np.ndarray:
    """The paper's "p % noise" on a record, as a sensor noise density, ug/sqrt(Hz) per channel.

    "p % noise" (:func:`vbi.oma.noise.add_noise`) is white Gaussian noise of standard deviation
    ``sigma_j = p std(x_j)`` (for ``definition="std"``; see :func:`vbi.oma.noise.noise_sigma`)
    spread evenly over ``[0, fs / 2]``, i.e. a one-sided density ``sigma_j / sqrt(fs / 2)``.

    Parameters
    ----------
    level, definition : float, str
        ``p`` (0.1 = 10 %) and its meaning (``"std"``, ``"rms"``, ``"peak"``, ``"common"``).
    x, fs_hz : array (samples, channels), float
        The clean record, m/s^2, and its sampling rate, Hz.
    """
    from .oma.noise import noise_sigma  # the paper's noise model has one definition: vbi.oma.noise's
    fs = _real("fs_hz", fs_hz, *_HZ)
    return noise_sigma(_samples(x), level, definition) / math.sqrt(fs / 2.0) / UG
