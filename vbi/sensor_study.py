"""Which sensor: identification of records measured by physical accelerometers (book, chapter 9).

The paper's "p % noise" (Section 3.2) scales with the record; a real accelerometer adds a fixed
noise density, quantises within a fixed range and filters before it decimates
(:mod:`vbi.sensor`).  This module puts a simulated record through a list of sensors and
identifies what each delivers with the study's FDD and detection rule
(:func:`vbi.oma.study.identify_levels`, no further noise), and states the dynamic range the
record needs:

* :func:`identify_sensors` -- one :class:`SensorRow` per (sensor, mode);
* :func:`density_sensors` -- a family of sensors equal to a base preset but for the noise
  density, to find the density at which each mode is lost;
* :func:`required_dynamic_range` -- for each mode, ``20 log10(max|x| / (sqrt(2) rms_n))`` with
  ``rms_n`` the record's RMS in the mode's band ``f_n (1 +- k zeta_n)``
  (:func:`vbi.sensor.required_dynamic_range_db`, :func:`vbi.sensor.band_rms`): the ratio between
  the largest traffic peak, which must not clip, and the weakest mode, which must stay above the
  noise -- the paper's fourth conclusion ("sensors with a high dynamic range") in decibels;
* :func:`band_snr_db` -- a sensor's noise in that band against the mode's RMS.

References
----------
Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39: Section 3.2, Section 4.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import validate
from .oma.settings import Settings
from .oma.study import ReferenceModes, identify_levels
from .sensor import Sensor, band_rms_many, equivalent_noise_density, measure_many, noise_rms, \
    required_dynamic_range_db


@dataclass(frozen=True)
class SensorRow:
    """One mode identified from the record one sensor delivers.

    ``sensor`` is the preset's name, ``noise_density_ug_rthz`` its density (ug/sqrt(Hz)),
    ``output_rate_hz`` its rate (Hz); ``detected`` whether the study's rule finds the mode;
    ``frequency_hz``, ``frequency_error`` (``f / f_ref - 1``) and ``mac`` (with the reference
    shape) are None when not; ``clipped`` the fraction of output samples at an end code.
    """
    sensor: str
    noise_density_ug_rthz: float
    output_rate_hz: float
    mode: str
    reference_hz: float
    clipped: float
    detected: bool
    frequency_hz: float | None
    frequency_error: float | None
    mac: float | None
    seed: int | None = None
    roughness_class: str | None = None

    def to_dict(self) -> dict:
        """The row as plain data."""
        return dataclasses.asdict(self)


def density_sensors(base: Sensor, densities_ug_rthz: Sequence[float]) -> list[Sensor]:
    """Copies of ``base`` with the noise densities ``densities_ug_rthz`` (ug/sqrt(Hz)), named
    ``"<base>@<density>"``."""
    ds = validate.numbers("densities_ug_rthz", list(densities_ug_rthz), min_length=1, lo=0.0)
    return [base.replace(name=f"{base.name}@{d:g}", noise_density_ug_rthz=d) for d in ds]


def _clipped_fraction(y: np.ndarray, sensor: Sensor) -> float:
    static = sensor.static_g * 9.80665
    q, half = sensor.quantum_m_s2, 2.0 ** (sensor.adc_bits - 1)
    codes = np.rint((y + static) / q)
    return float(np.mean((codes <= -half) | (codes >= half - 1)))


def identify_sensors(x: Any, fs_hz: float, sensor_x_m: Any, sensors: Iterable[Sensor], *, settings: Settings,
                     reference: ReferenceModes, seed: int, vehicle=None,
                     labels: Mapping[str, Any] | None = None) -> list[SensorRow]:
    """Measure a record with each sensor and identify the modes (module docstring).

    Parameters
    ----------
    x : array (samples, channels)
        The clean record (the parked vehicles' body accelerations), m/s^2.
    fs_hz : float
        Its sampling rate, Hz.
    sensor_x_m : array_like
        Sensor positions, m.
    sensors : iterable of Sensor
        The instruments (:func:`vbi.sensor.preset`, :func:`density_sensors`); each channel gets
        an identical, independent one.
    settings : Settings
        FDD and detection settings (its noise settings are not used).
    reference : ReferenceModes
        Modes to name the peaks after.
    seed : int
        Sensor-noise seed (:func:`vbi.sensor.sensor_noise_generator`: every sensor sees the
        same standard-normal draws, scaled by its density).
    vehicle : vbi.oma.rest_test.VehicleBand, optional
        The parked vehicle's band, excluded from the detection.
    labels : mapping, optional
        ``seed`` and ``roughness_class`` written into the rows.

    Returns
    -------
    list of SensorRow
        Per sensor (in order), per reference mode.
    """
    a = validate.channels("x", x)
    lab = dict(labels or {})
    rows = []
    sensors = list(sensors)
    for s, (y, fs_out) in zip(sensors, measure_many(a, fs_hz, sensors, seed=seed)):
        table = identify_levels(y, fs_out, sensor_x_m, settings=settings, noise_levels=(0.0,), reference=reference,
                                vehicle=vehicle)
        clipped = _clipped_fraction(y, s)
        for n, (name, f_ref) in enumerate(zip(reference.labels, reference.frequencies_hz)):
            r = table.row(name, 0.0)
            hit = r is not None and r.status == "detected"
            rows.append(SensorRow(sensor=s.name, noise_density_ug_rthz=s.noise_density_ug_rthz,
                                  output_rate_hz=fs_out, mode=name, detected=hit,
                                  frequency_hz=r.frequency_hz if hit else None, reference_hz=f_ref,
                                  frequency_error=r.frequency_hz / f_ref - 1.0 if hit else None,
                                  mac=r.mac_theory if hit else None, clipped=clipped,
                                  seed=lab.get("seed"), roughness_class=lab.get("roughness_class")))
    return rows


def mode_bands(frequencies_hz: Sequence[float], damping_ratios: Sequence[float], halfwidths: float
               ) -> list[tuple[float, float]]:
    """Bands ``f_n (1 +- k zeta_n)`` around each mode, Hz (``k = halfwidths`` half-power half-widths)."""
    k = validate.positive("halfwidths", halfwidths)
    return [(f * (1 - k * z), f * (1 + k * z)) for f, z in zip(frequencies_hz, damping_ratios)]


def required_dynamic_range(x: Any, fs_hz: float, bands_hz: Sequence[tuple[float, float]], *,
                           resolution_hz: float = 0.06) -> dict:
    """What a record asks of a sensor, per mode (module docstring).

    Parameters
    ----------
    x : array (samples, channels)
        The clean record, m/s^2.
    fs_hz : float
        Sampling rate, Hz.
    bands_hz : sequence of (f1, f2)
        The modes' bands, Hz (:func:`mode_bands`).
    resolution_hz : float
        Welch line spacing of :func:`vbi.sensor.band_rms`, Hz.

    Returns
    -------
    dict
        ``peak_m_s2`` (``max |x|`` per channel), ``band_rms_m_s2`` (per mode, per channel) and
        ``required_db`` (per mode, per channel): the dynamic range that keeps the largest peak
        unclipped and the mode's band RMS at the noise RMS in the same band.
    """
    a = validate.channels("x", x)
    rms = band_rms_many(a, fs_hz, bands_hz, resolution_hz=resolution_hz)
    return {"peak_m_s2": np.abs(a).max(axis=0).tolist(),
            "band_rms_m_s2": [r.tolist() for r in rms],
            "required_db": [required_dynamic_range_db(a, r).tolist() for r in rms]}


def band_snr_db(sensor: Sensor, band_rms_m_s2: Any, band_hz: tuple[float, float]) -> np.ndarray:
    """``20 log10(rms_n / noise_rms(sensor, f2 - f1))``: a mode's band RMS over the sensor's noise
    in the same band, dB (quantisation included, :func:`vbi.sensor.noise_rms`)."""
    width = float(band_hz[1]) - float(band_hz[0])
    return 20.0 * np.log10(np.asarray(band_rms_m_s2, dtype=float) / noise_rms(sensor, width))


def equivalent_densities(x: Any, fs_hz: float, levels: Sequence[float], definition: str = "std") -> list[list[float]]:
    """The paper's "p % noise" at each level as a noise density, ug/sqrt(Hz), per channel
    (:func:`vbi.sensor.equivalent_noise_density`)."""
    return [equivalent_noise_density(p, x, fs_hz, definition).tolist() for p in levels]


def detection_threshold_density(densities: Sequence[float], probabilities: Sequence[float],
                                probability: float = 0.95) -> float | None:
    """The largest density up to which the detection probability stays ``>= probability``.

    ``densities`` ascending with their probabilities; None if even the smallest fails.  (The
    answer is a grid value: the true threshold lies between it and the next density.)
    """
    best = None
    for d, p in zip(densities, probabilities):
        if p < probability:
            break
        best = float(d)
    return best if best is None or math.isfinite(best) else None
