"""How long to park: identification of the prefixes of one record at rest (book, chapter 7).

The paper identifies the modes from one record of ~1460 s, the time 900 vehicles take to cross
(Section 3.1).  An inspector wants the shortest stop that still finds modes I-III.  Here one
simulated record is cut into prefixes ``[0, T)`` for a list of durations ``T`` and each prefix is
identified on its own, as if the test had stopped at ``T``:

* the measurement noise is added once to the **whole** record (:func:`vbi.oma.noise.add_noise`,
  ``sigma_j = p std(x_j)`` of the whole channel) and the noisy record is cut, so a shorter test
  is exactly the beginning of the longer one and its noise is that of the same instrument;
* frequencies and shapes come from the study's FDD and detection rule
  (:func:`vbi.oma.detection.detect`, peaks named by :func:`vbi.oma.method_rows.mode_rows`:
  the number of Welch segments, hence the detection thresholds, follows the prefix's length;
  all prefixes' spectra from one pass, :func:`vbi.oma.fdd.prefix_fdd`); damping from EFDD
  (at the detected FDD peaks, on the prefix's own FDD at the EFDD resolution) and
  from SSI-cov (stable poles nearest to each reference frequency within the matching tolerance),
  :mod:`vbi.oma.efdd`, :mod:`vbi.oma.ssi`;
* each prefix is labelled with the number of vehicles that have *left* the bridge by ``T``
  (:func:`vehicles_passed`, from :func:`vbi.traffic.span_times`).

:func:`identify_prefixes` gives one :class:`DurationRow` per (duration, noise level, method,
mode); :func:`summarise` turns the rows of many seeds into detection probabilities with 95 %
Wilson intervals (:func:`vbi.oma.montecarlo_stats.wilson_interval`) and error percentiles; :func:`shortest_duration` answers the chapter's question.

References
----------
Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39: Section 3.1 (the record's
length, 0.06 Hz resolution), Section 4 (record duration and frequency resolution).
"""
from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import validate
from .errors import ParameterError
from .oma.efdd import efdd
from .oma.detection import detect
from .oma.fdd import mac, prefix_fdd, segment_length, sensor_positions
from .oma.method_rows import mode_rows
from .oma.montecarlo_stats import wilson_interval
from .oma.noise import add_noise, check_noise_levels
from .oma.settings import Settings
from .oma.ssi import decimate_prefixes, ssi_cov
from .oma.study import ReferenceModes, match_modes
from .oma.thresholds import shape_mac_threshold

METHODS = ("fdd", "efdd", "ssi")


def prefix_samples(n_samples: int, fs_hz: float, durations_s: Any) -> np.ndarray:
    """Sample counts of the prefixes ``[0, T)`` of a record, one per duration.

    Parameters
    ----------
    n_samples : int
        Samples in the record.
    fs_hz : float
        Sampling rate, Hz.
    durations_s : sequence of float
        Durations ``T``, s (> 0); one longer than the record gives the whole record.

    Returns
    -------
    ndarray of int
        ``min(round(T fs), n_samples)`` per duration.
    """
    fs = validate.positive("fs_hz", fs_hz)
    d = np.array(validate.numbers("durations_s", list(np.atleast_1d(durations_s)) if isinstance(durations_s, np.ndarray)
                                  else durations_s, min_length=1, lo=0.0, lo_open=True))
    return np.minimum(np.rint(d * fs).astype(int), int(n_samples))


def vehicles_passed(t_off_s: Any, durations_s: Any) -> np.ndarray:
    """Number of vehicles that have left the bridge by each duration ``T`` (``t_off <= T``).

    Parameters
    ----------
    t_off_s : array_like
        Time each vehicle leaves the span, s (:func:`vbi.traffic.span_times`, second output).
    durations_s : array_like
        Durations, s.
    """
    return np.searchsorted(np.sort(np.asarray(t_off_s, dtype=float)), np.asarray(durations_s, dtype=float),
                           side="right")


@dataclass(frozen=True)
class DurationRow:
    """One mode identified by one method from one prefix at one noise level.

    ``duration_s`` is the prefix's length (s), ``n_vehicles`` the vehicles passed by then;
    ``detected`` whether the method reports the mode; ``frequency_hz``, ``mac`` (with the
    reference shape) and ``damping_ratio`` (-, None for ``fdd``) its estimates (None when not
    detected); ``frequency_error`` = ``f / f_ref - 1`` against ``reference_hz`` (the bare
    beam's mode) and ``damping_error`` = ``zeta - zeta_ref`` (absolute, -) against the coupled
    system's ``reference_damping``.  ``seed`` and ``roughness_class`` label the record.
    """
    duration_s: float
    n_vehicles: int | None
    noise_level: float
    method: str
    mode: str
    detected: bool
    frequency_hz: float | None
    reference_hz: float
    frequency_error: float | None
    mac: float | None
    damping_ratio: float | None
    reference_damping: float | None
    damping_error: float | None
    seed: int | None = None
    roughness_class: str | None = None

    def to_dict(self) -> dict:
        """The row as plain data."""
        return dataclasses.asdict(self)


def check_methods(methods: Any) -> tuple[str, ...]:
    """``methods`` as a tuple of known names (:data:`METHODS`); "fdd" is always first."""
    ms = validate.sequence("methods", methods, min_length=1)
    for m in ms:
        validate.choice("methods", m, METHODS)
    return ("fdd",) + tuple(m for m in METHODS[1:] if m in ms)


def _estimate(f, ref_f, shape, ref_shape, zeta, ref_zeta) -> dict:
    if f is None or not math.isfinite(f):
        return dict(detected=False, frequency_hz=None, frequency_error=None, mac=None, damping_ratio=None,
                    damping_error=None)
    ok = zeta is not None and math.isfinite(zeta)
    return dict(detected=True, frequency_hz=float(f), frequency_error=float(f / ref_f - 1.0),
                mac=float(mac(np.asarray(shape), np.asarray(ref_shape))),
                damping_ratio=float(zeta) if ok else None,
                damping_error=float(zeta - ref_zeta) if ok and ref_zeta is not None else None)


def _keyword_defaults(fn) -> dict:
    return {k: v.default for k, v in inspect.signature(fn).parameters.items()
            if v.default is not inspect.Parameter.empty}


#: :func:`vbi.oma.efdd.efdd`'s keyword defaults (the EFDD's own Welch settings among them).
_EFDD_DEFAULTS = _keyword_defaults(efdd)
#: :func:`vbi.oma.ssi.ssi_cov`'s default decimation factor.
_SSI_DECIMATION = _keyword_defaults(ssi_cov)["decimation"]


def _efdd_estimates(spectra, fs: float, xs: np.ndarray, fdd_hz: list, options: Mapping[str, Any]) -> list[tuple]:
    """``(f, shape, zeta)`` per reference mode by EFDD on a prefix's own FDD ``spectra`` at the
    EFDD resolution (None: the prefix is shorter than one EFDD segment: no estimates)."""
    none = (None, None, None)
    want = [k for k, f in enumerate(fdd_hz) if f is not None]
    out = [none] * len(fdd_hz)
    if not want or spectra is None:
        return out
    opts = {k: v for k, v in options.items() if k not in ("sensor_x_m", "spectra")}
    try:
        res = efdd(None, fs, [fdd_hz[k] for k in want], sensor_x_m=xs, spectra=spectra, **opts)
    except ParameterError:  # as _ssi_estimates: no estimates rather than a failed study
        return out
    for k, m in zip(want, res.modes):
        out[k] = (m.frequency_hz, m.shape, m.damping_ratio)
    return out


def _decimated_prefixes(y: np.ndarray, counts, options: Mapping[str, Any]) -> list:
    """Every prefix decimated for SSI-cov from one pass (:func:`vbi.oma.ssi.decimate_prefixes`);
    Nones if the decimation is invalid (each ssi_cov call then reports it as it would)."""
    try:
        return decimate_prefixes(y, options.get("decimation", _SSI_DECIMATION), counts)
    except ParameterError:
        return [None] * len(counts)


def _ssi_estimates(y: np.ndarray, fs: float, xs: np.ndarray, reference: ReferenceModes, tol: float,
                   options: Mapping[str, Any], decimated: np.ndarray | None = None) -> list[tuple]:
    """``(f, shape, zeta)`` per reference mode by SSI-cov (``(None, None, None)``: none)."""
    none = (None, None, None)
    try:
        res = ssi_cov(y, fs, sensor_x_m=xs, decimated=decimated, **options)
    except ParameterError:  # prefix too short for the correlations
        return [none] * len(reference.frequencies_hz)
    idx = match_modes([m.frequency_hz for m in res.modes], reference.frequencies_hz, relative_tolerance=tol)
    return [none if i is None else (res.modes[i].frequency_hz, res.modes[i].shape, res.modes[i].damping_ratio)
            for i in idx]


def identify_prefixes(x: Any, fs_hz: float, sensor_x_m: Any, *, durations_s: Any, settings: Settings,
                      reference: ReferenceModes, noise_levels: Sequence[float] = (0.0,), seed: int | None = None,
                      methods: Sequence[str] = ("fdd",), reference_damping: Sequence[float] | None = None,
                      vehicle=None, t_off_s: Any = None, method_options: Mapping[str, Mapping] | None = None,
                      labels: Mapping[str, Any] | None = None) -> list[DurationRow]:
    """Identify every prefix of a record at every noise level with every method (module docstring).

    Parameters
    ----------
    x : array (samples, channels)
        The clean record at rest (the parked vehicles' accelerations), m/s^2.
    fs_hz : float
        Sampling rate, Hz.
    sensor_x_m : array_like
        Sensor positions, m.
    durations_s : sequence of float
        Prefix durations ``T``, s (:func:`prefix_samples`).
    settings : Settings
        FDD, detection, noise-definition and matching settings.
    reference : ReferenceModes
        The modes to name the peaks after (:func:`vbi.oma.study.reference_modes`).
    noise_levels : sequence of float
        Levels ``p`` (0.1 = 10 %); the noise is added to the whole record, then cut.
    seed : int, optional
        Noise seed (needed for a level > 0).
    methods : sequence of str
        Any of ``"fdd"``, ``"efdd"``, ``"ssi"`` (``"fdd"`` always runs: EFDD starts from its peaks).
    reference_damping : sequence of float, optional
        True damping ratio of each reference mode (-), e.g. :func:`vbi.modal.reference_damping`.
    vehicle : vbi.oma.rest_test.VehicleBand, optional
        The parked vehicle's band, excluded from the detection.
    t_off_s : array_like, optional
        Times the vehicles leave the span, s (for :attr:`DurationRow.n_vehicles`).
    method_options : mapping, optional
        Keyword options of :func:`vbi.oma.efdd.efdd` and :func:`vbi.oma.ssi.ssi_cov` under
        ``"efdd"`` and ``"ssi"``.
    labels : mapping, optional
        ``seed`` and ``roughness_class`` written into the rows.

    Returns
    -------
    list of DurationRow
        Ordered by duration, noise level, method, mode.
    """
    a = validate.channels("x", x)
    xs = sensor_positions(sensor_x_m, a.shape[1])
    counts = prefix_samples(a.shape[0], fs_hz, durations_s)
    levels = check_noise_levels(noise_levels)
    ms = check_methods(methods)
    opts = dict(method_options or {})
    zref = list(reference_damping) if reference_damping is not None else [None] * len(reference.labels)
    passed = vehicles_passed(t_off_s, counts / fs_hz) if t_off_s is not None else [None] * len(counts)
    lab = dict(labels or {})
    tol = settings.match_relative_tolerance
    bands = [vehicle.band_hz] if vehicle is not None else []
    t_mac = shape_mac_threshold(a.shape[1], settings.false_alarm_probability)
    eo = dict(_EFDD_DEFAULTS, **opts.get("efdd", {}))
    welch_e = {k: eo[k] for k in ("resolution_hz", "window", "overlap", "detrend")}
    found: dict[tuple, tuple] = {}
    for p in levels:
        y_all = add_noise(a, p, seed=seed, definition=settings.noise_definition) if p > 0 else a
        # every prefix's FDD from one pass of segment spectra (the prefixes share their first segments)
        spectra = prefix_fdd(y_all, fs_hz, counts, **settings.fdd_options())
        e_ok = [n for n in counts if n >= segment_length(fs_hz, welch_e["resolution_hz"])]
        # EFDD reads the bells of peaks named within the matching tolerance of the reference modes
        top = 1.5 * (1.0 + tol) * max(reference.frequencies_hz)
        e_spectra = dict(zip(e_ok, prefix_fdd(y_all, fs_hz, e_ok, max_hz=top, **welch_e))) if "efdd" in ms else {}
        decimated = dict(zip(counts, _decimated_prefixes(y_all, counts, opts.get("ssi", {})))) if "ssi" in ms else {}
        for n, F in zip(counts, spectra):
            ident = detect(F, sensor_x_m=xs, exclusion_bands_hz=bands, **settings.detection_options())
            named = mode_rows(ident, reference, noise_level=0.0, relative_tolerance=tol, min_mac=t_mac)
            fdd_rows = [next((r for r in named if r.mode == lab_n and r.method == "fdd"), None)
                        for lab_n in reference.labels]
            fdd_hz = [r.frequency_hz if r is not None and r.status == "detected" else None for r in fdd_rows]
            for method in ms:
                if method == "fdd":
                    est = [(f, None if f is None else r.shape, None) for f, r in zip(fdd_hz, fdd_rows)]
                elif method == "efdd":
                    est = _efdd_estimates(e_spectra.get(n), fs_hz, xs, fdd_hz, eo)
                else:
                    est = _ssi_estimates(np.ascontiguousarray(y_all[:n]), fs_hz, xs, reference, tol,
                                         opts.get("ssi", {}), decimated.get(n))
                found[(n, p, method)] = est
    rows: list[DurationRow] = []
    for n, nv in zip(counts, passed):
        for p in levels:
            for method in ms:
                for k, (f, shape, zeta) in enumerate(found[(n, p, method)]):
                    rows.append(DurationRow(
                        duration_s=float(n / fs_hz), n_vehicles=None if nv is None else int(nv), noise_level=p,
                        method=method, mode=reference.labels[k], reference_hz=reference.frequencies_hz[k],
                        reference_damping=zref[k], seed=lab.get("seed"), roughness_class=lab.get("roughness_class"),
                        **_estimate(f, reference.frequencies_hz[k], shape, reference.shapes[k], zeta, zref[k])))
    return rows


_GROUP = ("roughness_class", "noise_level", "method", "mode", "duration_s")


def summarise(rows: Iterable[DurationRow | Mapping], *, nominal_durations_s: Sequence[float] | None = None
              ) -> list[dict]:
    """Detection probability and error statistics per (class, noise, method, mode, duration).

    Parameters
    ----------
    rows : iterable of DurationRow or dict
        Rows of :func:`identify_prefixes` for many seeds.
    nominal_durations_s : sequence of float, optional
        Group each row under the nominal duration nearest to its own (records of different
        seeds differ in length, so "the whole record" is not one number); default: as is.

    Returns
    -------
    list of dict
        Keys: the group keys, ``n`` (seeds), ``detected``, ``probability``, ``ci_low``,
        ``ci_high`` (95 % Wilson), ``mean_duration_s``, ``mean_vehicles``, and over the
        detected seeds the median and 90th percentile of ``|frequency_error|``, the median and
        10th percentile of ``mac``, the median and 90th percentile of ``|damping_error|`` (None
        when nothing to take them over).
    """
    groups: dict[tuple, list[dict]] = {}
    nominal = None if nominal_durations_s is None else np.asarray(nominal_durations_s, dtype=float)
    for r in rows:
        d = r.to_dict() if isinstance(r, DurationRow) else dict(r)
        t = d["duration_s"] if nominal is None else float(nominal[np.argmin(np.abs(nominal - d["duration_s"]))])
        groups.setdefault(tuple(d[k] for k in _GROUP[:-1]) + (t,), []).append(d)
    out = []
    for key in sorted(groups, key=lambda k: tuple("" if v is None else v for v in k)):
        g = groups[key]
        hit = [d for d in g if d["detected"]]
        lo, hi = wilson_interval(len(hit), len(g))

        def pct(field: str, q: float, absolute: bool = True) -> float | None:
            v = [abs(d[field]) if absolute else d[field] for d in hit if d[field] is not None]
            return float(np.percentile(v, q)) if v else None
        veh = [d["n_vehicles"] for d in g if d["n_vehicles"] is not None]
        out.append(dict(zip(_GROUP, key), n=len(g), detected=len(hit), probability=len(hit) / len(g),
                        ci_low=lo, ci_high=hi, mean_duration_s=float(np.mean([d["duration_s"] for d in g])),
                        mean_vehicles=float(np.mean(veh)) if veh else None,
                        frequency_error_median=pct("frequency_error", 50), frequency_error_p90=pct("frequency_error", 90),
                        mac_median=pct("mac", 50, False), mac_p10=pct("mac", 10, False),
                        damping_error_median=pct("damping_error", 50), damping_error_p90=pct("damping_error", 90)))
    return out


def shortest_duration(summary: Iterable[Mapping], *, roughness_class: str, noise_level: float,
                      modes: Sequence[str] = ("I", "II", "III"), method: str = "fdd",
                      probability: float = 0.95) -> float | None:
    """The shortest duration from which every ``mode`` is detected with at least ``probability``.

    "From which": the duration ``T`` such that the estimated probability of each mode is
    ``>= probability`` at ``T`` and at every longer duration of the summary (a later dip
    would make a shorter answer meaningless).  None if no duration qualifies.

    Parameters
    ----------
    summary : iterable of dict
        Rows of :func:`summarise`.
    roughness_class, noise_level, method : str, float, str
        The case.
    modes : sequence of str
        Modes that must all be found.
    probability : float
        Required detection probability (0.95).
    """
    s = [d for d in summary if d["roughness_class"] == roughness_class and d["method"] == method
         and abs(d["noise_level"] - noise_level) < 1e-9 and d["mode"] in modes]
    durations = sorted({d["duration_s"] for d in s})
    ok = {t: len({d["mode"] for d in s if d["duration_s"] == t and d["probability"] >= probability}) == len(modes)
          for t in durations}
    best = None
    for t in reversed(durations):
        if not ok[t]:
            break
        best = t
    return best
