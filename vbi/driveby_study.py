"""Why not drive-by? The computations of book chapter 8 (issue 9, item 2).

The instrumented vehicle of the paper (``instrumented``) drives across the bridge
(``drive_by``) instead of parking on it.  One crossing lasts ``T = L / v`` on the span, so
its spectrum resolves no better than ``1 / T`` (3 s and 0.33 Hz at 10 m/s on 30 m), and a
moving sensor sees each bridge line ``f`` as the pair ``f -+ v / (2 L)``
(:func:`vbi.driveby.shifted_lines_hz`): the two lines are ``v / L = 1 / T`` apart, exactly
the resolution of the crossing that carries them.  Averaging the spectra of many crossings
lowers their scatter but not this limit; one parked record of the same total time ``K T``
resolves ``1 / (K T)``.

Parameters: ``parameters/driveby.yaml`` (:func:`load_spec`).  Records go through
:func:`vbi.cache.cached_simulate`.
"""
from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from . import validate as v

_PACKAGE_DIR = Path(__file__).resolve().parent


@dataclasses.dataclass(frozen=True)
class DriveBySpec:
    """The study of ``parameters/driveby.yaml`` (each key's meaning is in the file):
    ``speeds_m_s`` and ``alone_roughness`` of the single crossings; the traffic runs'
    ``traffic_speed_m_s``, ``n_crossings``, ``interval_s`` (s), ``traffic_roughness`` and
    ``n_seeds``; the spectra's ``window`` and ``nfft``; ``mode_band_hz`` (Hz) of mode I."""
    speeds_m_s: tuple[float, ...]
    alone_roughness: tuple[str, ...]
    traffic_speed_m_s: float
    n_crossings: int
    interval_s: float
    traffic_roughness: str
    n_seeds: int
    window: str
    nfft: int
    mode_band_hz: tuple[float, float]


def default_spec_path() -> Path:
    """``parameters/driveby.yaml`` of this checkout."""
    return _PACKAGE_DIR.parent / "parameters" / "driveby.yaml"


def load_spec(path: str | os.PathLike | None = None) -> DriveBySpec:
    """Read and validate the drive-by study file (default :func:`default_spec_path`)."""
    from .files import read_yaml
    classes = ("none",) + tuple("ABCDEFGH")
    d = v.mapping("driveby", read_yaml(path or default_spec_path(), "drive-by study file"),
                  ("speeds_m_s", "alone_roughness", "traffic", "window", "nfft", "mode_band_hz"))
    t = v.mapping("traffic", d["traffic"], ("speed_m_s", "n_crossings", "interval_s", "roughness_class", "n_seeds"))
    return DriveBySpec(
        speeds_m_s=v.numbers("speeds_m_s", d["speeds_m_s"], min_length=1, lo=0.0, hi=60.0, lo_open=True),
        alone_roughness=tuple(v.choice(f"alone_roughness[{i}]", str(c), classes) for i, c in
                              enumerate(v.sequence("alone_roughness", d["alone_roughness"], min_length=1))),
        traffic_speed_m_s=v.number("traffic.speed_m_s", t["speed_m_s"], lo=0.0, hi=60.0, lo_open=True),
        n_crossings=v.integer("traffic.n_crossings", t["n_crossings"], lo=1, hi=1000),
        interval_s=v.positive("traffic.interval_s", t["interval_s"]),
        traffic_roughness=v.choice("traffic.roughness_class", str(t["roughness_class"]), classes),
        n_seeds=v.integer("traffic.n_seeds", t["n_seeds"], lo=1),
        window=v.choice("window", d["window"], ("hann", "boxcar", "hamming", "blackman")),
        nfft=v.integer("nfft", d["nfft"], lo=256, hi=2 ** 22),
        mode_band_hz=v.pair("mode_band_hz", d["mode_band_hz"], lo=0.0, lo_open=True))


def alone(params, speed_m_s: float, iso_class: str = "none"):
    """One crossing of the bridge with no traffic and no parked car, entering the approach at t = 0.

    The bridge deflection is recorded at midspan; the record lasts until the vehicle has left
    the exit road.  Returns the parameter set (:func:`vbi.parameters.override`)."""
    from .parameters import override
    return override(params, traffic__n_vehicles=0, instrumented__positions_m=[], record__bridge_x_m=[
        params.bridge.length_m / 2], roughness__iso_class=iso_class, integration__duration_s=None,
        drive_by={"speed_m_s": float(speed_m_s), "entry_times_s": [0.0]})


def in_traffic(params, spec: DriveBySpec, seed: int):
    """The paper's parked set-up and traffic (``seed``) with ``n_crossings`` drive-by crossings,
    one every ``interval_s`` from t = 0, for ``n_crossings interval_s`` seconds."""
    from .parameters import override
    entries = [i * spec.interval_s for i in range(spec.n_crossings)]
    return override(params, seed=int(seed), roughness__iso_class=spec.traffic_roughness,
                    integration__duration_s=spec.n_crossings * spec.interval_s,
                    drive_by={"speed_m_s": spec.traffic_speed_m_s, "entry_times_s": entries})


def on_bridge(record, crossing: int, length_m: float) -> np.ndarray:
    """Sample indices of ``record`` while drive-by ``crossing`` is on the span [0, L] (m)."""
    x = record.driveby_x[:, crossing]
    return np.flatnonzero((x >= 0.0) & (x <= length_m))


def spectrum(x: np.ndarray, fs: float, nfft: int, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Power spectral density of one segment, linear trend removed, tapered and zero-padded.

    Parameters
    ----------
    x : ndarray
        The samples (e.g. m/s^2).
    fs : float
        Sampling rate, Hz.
    nfft : int
        FFT length (>= len(x)): a finer display grid, not a finer resolution.
    window : str
        Taper (:func:`scipy.signal.get_window`).

    Returns
    -------
    f, psd : ndarray
        Hz and (unit)^2 / Hz (one-sided; Welch's scaling).
    """
    import scipy.signal
    seg = scipy.signal.detrend(np.asarray(x, float))
    return scipy.signal.periodogram(seg, fs=fs, window=window, nfft=max(int(nfft), seg.size), detrend=False)


def peak_hz(f: np.ndarray, psd: np.ndarray, band_hz: Sequence[float]) -> float:
    """Frequency of the largest value of ``psd`` in ``band_hz`` (Hz), refined by a parabola
    through the three grid points around it (in log power)."""
    i0, i1 = np.searchsorted(f, band_hz)
    i = i0 + int(np.argmax(psd[i0:i1]))
    if 0 < i < len(f) - 1 and np.all(psd[i - 1:i + 2] > 0):
        a, b, c = np.log(psd[i - 1:i + 2])
        den = a - 2 * b + c
        if den < 0:
            return float(np.clip(f[i] + 0.5 * (a - c) / den * (f[1] - f[0]), band_hz[0], band_hz[1]))
    return float(f[i])


def crossings_spectrum(record, spec: DriveBySpec, length_m: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Mean of the crossings' on-bridge spectra of the body acceleration.

    Returns
    -------
    f, psd : ndarray
        Hz and (m/s^2)^2 / Hz.
    T : float
        The shortest on-bridge time, s (the resolution is ~1 / T).
    """
    segs = [record.driveby_acc[on_bridge(record, k, length_m), k] for k in range(record.driveby_acc.shape[1])]
    segs = [s for s in segs if s.size > 8]
    n = min(s.size for s in segs)
    spectra = [spectrum(s[:n], record.fs, spec.nfft, spec.window) for s in segs]
    return spectra[0][0], np.mean([p for _, p in spectra], axis=0), (n - 1) / record.fs


def parked_spectrum(record, spec: DriveBySpec, total_s: float, channel: int) -> tuple[np.ndarray, np.ndarray]:
    """Spectrum of one parked car's record (``channel``) over its first ``total_s`` seconds, after
    the first crossing has entered: the same taper and FFT as one crossing."""
    n = int(round(total_s * record.fs)) + 1
    return spectrum(record.vehicle_acc[:n, channel], record.fs, spec.nfft, spec.window)


def compare_rows(records: Sequence, spec: DriveBySpec, length_m: float, channel: int) -> list[dict]:
    """Mode I from K crossings against one parked record of the same total time ``K T``.

    Returns
    -------
    list of dict
        Per record (``seed``) and method (``drive-by``: the mean of the K crossing spectra;
        ``parked``: one record of ``K T`` seconds from the parked car ``channel``):
        ``frequency_hz`` of mode I's peak and ``total_s`` (K T, s).
    """
    rows = []
    for rec in records:
        f, p, T = crossings_spectrum(rec, spec, length_m)
        K = rec.driveby_acc.shape[1]
        fp, pp = parked_spectrum(rec, spec, K * T, channel)
        for method, ff, pw in (("drive-by", f, p), ("parked", fp, pp)):
            rows.append({"seed": int(rec.seed), "method": method, "n_crossings": K, "total_s": K * T,
                         "frequency_hz": peak_hz(ff, pw, spec.mode_band_hz)})
    return rows


def vehicle_frequency_hz(params) -> float:
    """The instrumented vehicle's own frequency on a rigid support, ``sqrt(k_v / m_v) / (2 pi)`` (Hz)."""
    ins = params.instrumented
    return math.sqrt(ins.stiffness_n_m / ins.body_mass_kg) / (2 * math.pi)
