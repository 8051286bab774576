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
    ``speeds_m_s`` of the crossings (alone and in traffic) and ``alone_roughness`` of the
    single crossings; the traffic runs' ``n_crossings``, ``interval_s`` (s),
    ``traffic_roughness`` and ``n_seeds``; the spectra's ``window`` and ``nfft``;
    ``mode_band_hz`` (Hz) of mode I; ``contact_max_hz`` (Hz), where the back-calculated
    contact-point response is cut off."""
    speeds_m_s: tuple[float, ...]
    alone_roughness: tuple[str, ...]
    n_crossings: int
    interval_s: float
    traffic_roughness: str
    n_seeds: int
    window: str
    nfft: int
    mode_band_hz: tuple[float, float]
    contact_max_hz: float


def default_spec_path() -> Path:
    """``parameters/driveby.yaml`` of this checkout."""
    return _PACKAGE_DIR.parent / "parameters" / "driveby.yaml"


def load_spec(path: str | os.PathLike | None = None) -> DriveBySpec:
    """Read and validate the drive-by study file (default :func:`default_spec_path`)."""
    from .files import read_yaml
    classes = ("none",) + tuple("ABCDEFGH")
    d = v.mapping("driveby", read_yaml(path or default_spec_path(), "drive-by study file"),
                  ("speeds_m_s", "alone_roughness", "traffic", "window", "nfft", "mode_band_hz", "contact_max_hz"))
    t = v.mapping("traffic", d["traffic"], ("n_crossings", "interval_s", "roughness_class", "n_seeds"))
    return DriveBySpec(
        speeds_m_s=v.numbers("speeds_m_s", d["speeds_m_s"], min_length=1, lo=0.0, hi=60.0, lo_open=True),
        alone_roughness=tuple(v.choice(f"alone_roughness[{i}]", str(c), classes) for i, c in
                              enumerate(v.sequence("alone_roughness", d["alone_roughness"], min_length=1))),
        n_crossings=v.integer("traffic.n_crossings", t["n_crossings"], lo=1, hi=1000),
        interval_s=v.positive("traffic.interval_s", t["interval_s"]),
        traffic_roughness=v.choice("traffic.roughness_class", str(t["roughness_class"]), classes),
        n_seeds=v.integer("traffic.n_seeds", t["n_seeds"], lo=1),
        window=v.choice("window", d["window"], ("hann", "boxcar", "hamming", "blackman")),
        nfft=v.integer("nfft", d["nfft"], lo=256, hi=2 ** 22),
        mode_band_hz=v.pair("mode_band_hz", d["mode_band_hz"], lo=0.0, lo_open=True),
        contact_max_hz=v.positive("contact_max_hz", d["contact_max_hz"]))


def alone(params, speed_m_s: float, iso_class: str = "none"):
    """One crossing of the bridge with no traffic and no parked car, entering the approach at t = 0.

    The bridge deflection is recorded at midspan; the record lasts until the vehicle has left
    the exit road.  Returns the parameter set (:func:`vbi.parameters.override`)."""
    from .parameters import override
    return override(params, traffic__n_vehicles=0, instrumented__positions_m=[], record__bridge_x_m=[
        params.bridge.length_m / 2], roughness__iso_class=iso_class, integration__duration_s=None,
        drive_by={"speed_m_s": float(speed_m_s), "entry_times_s": [0.0]})


def in_traffic(params, spec: DriveBySpec, seed: int, speed_m_s: float):
    """The paper's parked set-up and traffic (``seed``) with ``n_crossings`` drive-by crossings
    at ``speed_m_s`` (m/s), one every ``interval_s`` from t = 0, for ``n_crossings interval_s``
    seconds."""
    from .parameters import override
    entries = [i * spec.interval_s for i in range(spec.n_crossings)]
    return override(params, seed=int(seed), roughness__iso_class=spec.traffic_roughness,
                    integration__duration_s=spec.n_crossings * spec.interval_s,
                    drive_by={"speed_m_s": float(speed_m_s), "entry_times_s": entries})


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


def crossings_spectrum(record, spec: DriveBySpec, length_m: float, contact=None
                       ) -> tuple[np.ndarray, np.ndarray, float]:
    """Mean of the crossings' on-bridge spectra of the body acceleration.

    Parameters
    ----------
    record : vbi.record.Record
        With ``driveby_acc`` and ``driveby_x``.
    spec : DriveBySpec
        The spectra's window, FFT length and ``contact_max_hz``.
    length_m : float
        Span, m.
    contact : vbi.parameter_sections.Instrumented, optional
        If given, the spectra are of the contact-point acceleration back-calculated from
        each crossing's whole body-acceleration channel with this vehicle's mass, stiffness
        and damping (:func:`vbi.driveby.contact_acceleration`), instead of the body's.

    Returns
    -------
    f, psd : ndarray
        Hz and (m/s^2)^2 / Hz.
    T : float
        The shortest on-bridge time, s (the resolution is ~1 / T).
    """
    from .driveby import contact_acceleration
    acc = record.driveby_acc
    if contact is not None:
        acc = contact_acceleration(acc, record.fs, contact.body_mass_kg, contact.stiffness_n_m,
                                   contact.damping_n_s_m, spec.contact_max_hz)
    segs = [acc[on_bridge(record, k, length_m), k] for k in range(acc.shape[1])]
    segs = [s for s in segs if s.size > 8]
    n = min(s.size for s in segs)
    spectra = [spectrum(s[:n], record.fs, spec.nfft, spec.window) for s in segs]
    return spectra[0][0], np.mean([p for _, p in spectra], axis=0), (n - 1) / record.fs


def parked_spectrum(record, spec: DriveBySpec, total_s: float, channel: int) -> tuple[np.ndarray, np.ndarray]:
    """Spectrum of one parked car's record (``channel``) over its first ``total_s`` seconds, after
    the first crossing has entered: the same taper and FFT as one crossing."""
    n = int(round(total_s * record.fs)) + 1
    return spectrum(record.vehicle_acc[:n, channel], record.fs, spec.nfft, spec.window)


#: The estimates of mode I a traffic record gives (:func:`traffic_record`).
METHODS = ("drive-by", "contact point", "parked")


def traffic_record(item: dict) -> dict:
    """One traffic record of the study, simulated in memory and reduced to mode I's estimates.

    The picklable task of :func:`traffic_runs` (:func:`vbi.montecarlo.map_seeds` caches its
    result; a record with 20 drive-by channels is ~100 MB, too big for the simulation cache).

    Parameters
    ----------
    item : dict
        ``params`` (the nested mapping of :func:`in_traffic`'s parameter set), ``spec`` (the
        fields of :class:`DriveBySpec`), ``channel`` (the parked car compared), ``f_max_hz``
        (the returned spectra stop there, Hz).

    Returns
    -------
    dict
        ``rows``: per method of :data:`METHODS` (``drive-by``: the mean of the K crossings'
        body spectra; ``contact point``: the same of the back-calculated contact-point
        acceleration; ``parked``: one record of ``K T`` seconds from the parked car), the
        ``seed``, ``speed_m_s``, ``method``, ``n_crossings`` K, ``total_s`` (K T, s) and
        ``frequency_hz`` of mode I's peak; ``spectra``: ``f_hz`` and each method's PSD
        below ``f_max_hz``.
    """
    from .parameters import Parameters
    from .simulation import simulate
    params = Parameters.from_dict(item["params"])
    spec = DriveBySpec(**{k: tuple(x) if isinstance(x, list) else x for k, x in item["spec"].items()})
    rec = simulate(params, progress=False)
    L = params.bridge.length_m
    f, p, T = crossings_spectrum(rec, spec, L)
    _, pc, _ = crossings_spectrum(rec, spec, L, contact=params.instrumented)
    K = rec.driveby_acc.shape[1]
    fp, pp = parked_spectrum(rec, spec, K * T, item["channel"])
    rows, spectra = [], {}
    for method, ff, pw in zip(METHODS, (f, f, fp), (p, pc, pp)):
        rows.append({"seed": int(params.seed), "speed_m_s": params.drive_by.speed_m_s, "method": method,
                     "n_crossings": K, "total_s": K * T, "frequency_hz": peak_hz(ff, pw, spec.mode_band_hz)})
        keep = ff <= item["f_max_hz"]
        spectra["f_hz"], spectra[method] = ff[keep], pw[keep]     # the same grid: same nfft
    return {"rows": rows, "spectra": spectra}


def traffic_runs(params, spec: DriveBySpec, seeds: Sequence[int], *, channel: int = 1, f_max_hz: float = 8.0,
                 jobs: int | None = None) -> dict[tuple[float, int], dict]:
    """:func:`traffic_record` for every speed of ``spec.speeds_m_s`` and seed, through
    :func:`vbi.montecarlo.map_seeds`: ``{(speed_m_s, seed): result}``."""
    from .montecarlo import map_seeds
    from .parameters import to_dict
    keys = [(float(s), int(seed)) for s in spec.speeds_m_s for seed in seeds]
    items = [{"params": to_dict(in_traffic(params, spec, seed, s)), "spec": dataclasses.asdict(spec),
              "channel": int(channel), "f_max_hz": float(f_max_hz)} for s, seed in keys]
    return dict(zip(keys, map_seeds(traffic_record, items, jobs=jobs, progress=False)))


def comparison(results: dict, reference_hz: float) -> list[dict]:
    """Per speed and method: records, mean and standard deviation of mode I's frequency (Hz)
    and the largest ``|f / reference_hz - 1|`` (%) over the records of :func:`traffic_runs`."""
    out = []
    speeds = sorted({k[0] for k in results})
    for s in speeds:
        rows = [r for k, res in results.items() if k[0] == s for r in res["rows"]]
        for m in METHODS:
            fr = np.array([r["frequency_hz"] for r in rows if r["method"] == m])
            out.append({"speed_m_s": s, "method": m, "records": int(fr.size), "total_s": rows[0]["total_s"],
                        "mean_hz": float(fr.mean()), "std_hz": float(fr.std(ddof=1)) if fr.size > 1 else math.nan,
                        "max_error_pct": float(100 * np.abs(fr / reference_hz - 1).max())})
    return out


def vehicle_frequency_hz(params) -> float:
    """The instrumented vehicle's own frequency on a rigid support, ``sqrt(k_v / m_v) / (2 pi)`` (Hz)."""
    ins = params.instrumented
    return math.sqrt(ins.stiffness_n_m / ins.body_mass_kg) / (2 * math.pi)


def headline(spec: DriveBySpec | None = None, params=None, *, results: dict | None = None,
             n_seeds: int | None = None, jobs: int | None = None) -> dict:
    """The chapter's answers, for the conclusions page (book chapter 11).

    Parameters
    ----------
    spec, params
        Default: ``parameters/driveby.yaml`` and ``parameters/paper.yaml``.
    results : dict, optional
        :func:`traffic_runs`' result; default: computed (cached after the chapter has run).
    n_seeds, jobs
        Traffic records per speed (default ``spec.n_seeds``) and worker processes.

    Returns
    -------
    dict
        ``db_f1`` (mode I of the bare beam, Hz), ``db_fv`` (the car's own frequency, Hz),
        ``db_res_10`` (1 / T of one crossing at 10 m/s, Hz), and over all speeds the largest
        error of mode I (%, against the coupled system's with the parked cars,
        :func:`vbi.montecarlo_study.truth`) of each method: ``db_driveby_maxerr``, ``db_contact_maxerr``,
        ``db_parked_maxerr``.  The chapter glues the same names.
    """
    from .beam import natural_frequencies
    from .montecarlo_study import study_seeds, truth
    from .parameters import paper
    spec = spec or load_spec()
    params = params or paper()
    f1 = float(natural_frequencies(params.bridge, 1)[0])
    if results is None:
        results = traffic_runs(params, spec, study_seeds(n_seeds or spec.n_seeds), jobs=jobs)
    cmp = comparison(results, truth(params)["I"][0])
    worst = {m: max(r["max_error_pct"] for r in cmp if r["method"] == m) for m in METHODS}
    return {"db_f1": f1, "db_fv": vehicle_frequency_hz(params), "db_res_10": 10.0 / params.bridge.length_m,
            "db_driveby_maxerr": worst["drive-by"], "db_contact_maxerr": worst["contact point"],
            "db_parked_maxerr": worst["parked"]}
