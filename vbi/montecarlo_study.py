"""The Monte Carlo identification study (book chapter 6): per seed, two simulations and every
road class, noise level, noise definition and method; over seeds, :func:`vbi.montecarlo.map_seeds`.

``parameters/montecarlo.yaml`` (:func:`load_study`) gives the seeds, road classes, levels,
definitions and methods; :func:`cases` turns it into one :class:`SeedCase` per (class, seed);
:func:`seed_study` analyses one, :func:`seed_group_study` the classes of one seed (the picklable
task); :func:`run_study` fans the seeds out.  Each seed is simulated once on the smooth road and
once on class A, the other classes derived by linearity in the roughness
(:mod:`vbi.superposition`); only the records of the first seeds, which chapters 7 and 9 analyse
too, are kept in the simulation cache, and only their vehicle channels (``keep_records``: a
whole record is ~52 MB, its vehicle channels ~17 MB, the per-seed rows ~30 kB).  The rest of the
speed comes from linearity in the noise (:func:`seed_study`, Notes).
"""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from . import validate
from .montecarlo import map_seeds

_PACKAGE_DIR = Path(__file__).resolve().parent

#: Identification methods of the per-seed study.
METHODS = ("fdd", "efdd", "ssi")
#: What the simulation cache keeps of a seed's record: nothing, the vehicle channels, all.
KEEP_RECORDS = ("none", "vehicle", "all")


@dataclasses.dataclass(frozen=True)
class SeedCase:
    """One seed of the Monte Carlo study: everything :func:`seed_study` needs, as plain data.

    ``params`` and ``settings`` are the nested mappings of the parameter set (seed and road class
    already set) and of the identification settings; ``noise_levels`` (p, 0.1 = 10 %),
    ``definitions`` (:data:`vbi.oma.noise.NOISE_DEFINITIONS`), ``methods`` (:data:`METHODS`),
    ``duration_s`` (s, None: the parameter set's) and
    ``keep_record`` (``"none"``: simulate in memory; ``"vehicle"`` or ``"all"``: through
    :func:`vbi.cache.cached_simulate` with those ``channels``).
    """
    params: dict
    settings: dict
    noise_levels: tuple
    definitions: tuple
    methods: tuple
    duration_s: float | None = None
    keep_record: str = "none"


def seed_record(params, keep: str = "none", duration_s: float | None = None):
    """The record of a parameter set as the ensemble chapters get it: simulated in memory
    (``keep="none"``) or through :func:`vbi.cache.cached_simulate` keeping ``keep``
    (:data:`KEEP_RECORDS`: ``"vehicle"`` channels or ``"all"``), so chapters asking for the
    same draw share one simulation.  A road class other than A is derived from the records of
    the smooth road and of class A of the same seed (:mod:`vbi.superposition`), which are the
    ones simulated (and kept), so every chapter gets the same bits for it."""
    return _SeedRecords(keep, duration_s).get(params)


class _SeedRecords:
    """The records of one seed's parameter sets (:func:`seed_record`), each simulation run at
    most once: the classes of a seed share the smooth road's and class A's."""

    def __init__(self, keep: str, duration_s: float | None) -> None:
        self.keep, self.duration_s, self._done = keep, duration_s, {}

    def get(self, params):
        from . import superposition
        from .parameters import to_json
        if superposition.derivable(params):
            return superposition.combine(*(self.get(p) for p in superposition.basis(params)), params)
        key = to_json(params)
        if key not in self._done:
            self._done[key] = self._simulate(params)
        return self._done[key]

    def _simulate(self, params):
        from . import simulation
        from .cache import cached_simulate
        if self.keep != "none":
            return cached_simulate(params, duration_s=self.duration_s, channels=self.keep)
        kw = {} if self.duration_s is None else {"duration_s": self.duration_s}
        return simulation.simulate(params, progress=False, **kw)


def _unit_noise(seed: int, shape) -> np.ndarray:
    """The seed's unit noise ``z`` (standard normal, independent per channel): stream
    :func:`vbi.oma.noise.noise_generator` ``(seed, 0)``, which no noisy level otherwise uses."""
    from .oma.noise import noise_generator
    return noise_generator(seed, 0.0).standard_normal(shape)


class _Spectra:
    """FDD of ``y = sum_b c_b x_b`` for any per-channel coefficients ``c_b``, at one resolution,
    by linearity: the segment spectra of the signals ``x_b`` (the records a seed's classes are
    combined from, then the unit noise ``z``) are computed once, and so are their cross
    densities ``G_ab``; ``G_y = sum_ab C_a G_ab C_b`` (``C_b = diag(c_b)``)."""

    def __init__(self, signals: Sequence[np.ndarray], fs: float, resolution_hz: float, s) -> None:
        from .oma import fdd
        opts = (fs, resolution_hz, s.window, s.overlap, s.detrend)
        X, self.w, self.nperseg, self.noverlap, self.K = fdd._spectra(signals[0], *opts)
        stacked = np.concatenate([X] + [fdd._spectra(x, *opts)[0] for x in signals[1:]])
        self.G = fdd._cross(stacked, self.w, fs, self.nperseg, self.K)      # (lines, b m, b m)
        self.m, self.fs, self.window = signals[0].shape[1], fs, s.window
        self.dof = fdd.welch_dof(self.w, self.nperseg - self.noverlap, self.K)

    def fdd(self, coef: np.ndarray, max_hz: float | None = None):
        """:func:`vbi.oma.fdd.fdd` of ``y`` (``coef``: shape (signals, m); equal up to round-off
        and the phase of the singular vectors); lines above ``max_hz`` (if given) left at zero."""
        from .oma import fdd
        f = np.fft.rfftfreq(self.nperseg, 1.0 / self.fs)
        n = len(f) if max_hz is None else min(len(f), int(np.searchsorted(f, max_hz)) + 1)
        sv = np.zeros((len(f), self.m))
        u1 = np.zeros((len(f), self.m), complex)
        sv[:n], u1[:n] = fdd.decompose(_combine(self.G[:n], self.m, coef))
        return fdd.FddResult(frequency_hz=f, singular_values=sv, first_vector=u1, fs_hz=self.fs,
                             nperseg=self.nperseg, noverlap=self.noverlap, n_segments=self.K, dof=self.dof,
                             window=self.window)


def _combine(R: np.ndarray, m: int, coef: np.ndarray) -> np.ndarray:
    """Second moments of ``y = sum_b c_b x_b`` from those of the stacked ``[x_1, x_2, ...]``,
    shape (..., b m, b m); ``coef`` (b, m).  Signals with zero coefficients are left out, so a
    record on its own gives the same bits whatever else was stacked with it."""
    use = [b for b in range(coef.shape[0]) if coef[b].any()]
    out = None
    for a in use:
        for b in use:
            t = coef[a][None, :, None] * R[:, a * m:(a + 1) * m, b * m:(b + 1) * m] * coef[b][None, None, :]
            out = t if out is None else out + t
    return np.zeros(R.shape[:1] + (m, m), R.dtype) if out is None else out


class _Correlations:
    """SSI-cov from the correlations of the decimated signals (as :class:`_Spectra`), combined
    for any coefficients: ``R_y = sum_ab C_a R_ab C_b``."""

    def __init__(self, signals: Sequence[np.ndarray], fs: float, options: dict) -> None:
        from .oma import ssi
        self.opts = dict(options)
        q, i = self.opts["decimation"], self.opts["block_rows"]
        stacked = np.hstack([ssi.decimate(x, q) for x in signals])
        self.R = ssi.correlations(stacked, 2 * i - 1)
        self.m, self.fs, self.dt, self.n = signals[0].shape[1], fs, q / fs, stacked.shape[0]

    def result(self, coef: np.ndarray, sensor_x_m):
        """:func:`vbi.oma.ssi.ssi_cov` (the settings' options, its default band) of ``y``."""
        import dataclasses as dc
        from .oma import ssi, stabilisation as st
        from .oma._results import positions
        o, m = self.opts, self.m
        orders = list(range(o["min_order"], o["max_order"] + 1, o["order_step"]))
        models = ssi.state_space_models(ssi.block_toeplitz(_combine(self.R, m, coef), o["block_rows"]), m, orders)
        diagram = st.stabilisation_diagram([ssi.modal_parameters(A, C, self.dt) for A, C in models], orders,
                                           **{k: o[k] for k in ("frequency_tol", "damping_tol", "mac_min",
                                                                "max_damping")})
        band = (0.0, 0.8 * 0.5 / self.dt if o["decimation"] > 1 else 0.5 / self.dt)
        modes, cluster = st.select_modes(diagram, band_hz=band, cluster_distance=o["cluster_distance"],
                                         min_cluster_fraction=o["min_cluster_fraction"], sensor_x_m=sensor_x_m)
        return ssi.SsiResult(modes=modes, diagram=dc.replace(diagram, cluster=cluster), fs_hz=self.fs,
                             n_samples=self.n, settings=dict(o, band_hz=list(band)),
                             sensor_x_m=positions(sensor_x_m))


def _flat(info: dict, d: str, r) -> dict:
    """A study row (plain dict) from a :class:`vbi.oma.table.ModeRow` of a reference mode."""
    def num(v):
        return np.nan if v is None else float(v)
    return dict(info, definition=d, noise_level=float(r.noise_level), method=r.method, mode=r.mode,
                reference_hz=num(r.reference_hz), detected=r.status == "detected",
                frequency_hz=num(r.frequency_hz) if r.status == "detected" else np.nan,
                damping_ratio=num(r.damping_ratio) if r.status == "detected" else np.nan,
                mac=num(r.mac) if r.status == "detected" else np.nan)


def seed_study(case: SeedCase) -> list[dict]:
    """Simulate one seed once, then identify it at every noise level, definition and method.

    Parameters
    ----------
    case : SeedCase

    Returns
    -------
    list of dict
        One row per (definition, noise level, method, reference mode): ``seed``,
        ``roughness_class``, ``definition``, ``noise_level``, ``method``, ``mode`` ("I", ...),
        ``reference_hz`` (bare beam, Hz), ``detected`` (bool), ``frequency_hz`` (Hz),
        ``damping_ratio`` (-; NaN for FDD), ``mac`` (with the reference shape).

    Notes
    -----
    The identification is the study's (:func:`vbi.oma.study.identify_levels`): FDD and the
    detection rule, peaks named by the mode-aware rule (band **and** reference-shape MAC above
    :func:`vbi.oma.thresholds.shape_mac_threshold`, :func:`vbi.oma.method_rows.mode_rows`), EFDD
    at each named FDD peak (:func:`~vbi.oma.method_rows.efdd_rows`, ``efdd.*`` settings), SSI-cov
    with the ``ssi.*`` settings, its modes named by the same rule
    (:func:`~vbi.oma.method_rows.ssi_rows`); the parked vehicle's band excluded.  Only the noise
    differs (chapter 6): one unit noise ``z`` per seed (:func:`_unit_noise`), ``y = x + sigma z``
    with ``sigma = p ref_d`` per channel (:func:`vbi.oma.noise.noise_sigma` of definition
    ``d``): the levels of one seed share their draws (common random numbers), seeds are
    independent.  Everything before the decompositions is linear in ``sigma``, so each record
    is transformed once: the segment spectra of ``x`` and ``z`` give every level's PSD matrix
    (:class:`_Spectra`, equal to :func:`vbi.oma.fdd.fdd` up to round-off), the correlations of
    the decimated ``x`` and ``z`` every level's SSI input (:class:`_Correlations`).
    """
    return seed_group_study([case])[0]


def seed_group_study(group: Sequence[SeedCase]) -> list[list[dict]]:
    """:func:`seed_study` of the cases of one seed that differ in their road class only; one
    list of rows per case, in order.

    The records are simulated once for all of them (:func:`seed_record`: the smooth road's and
    class A's, the other classes derived), and so is everything linear: a derived class's
    spectra and correlations are combined from those of the two simulated records, exactly as
    the noise is (:class:`_Spectra`), so a seed's classes share their transforms.  A case's
    rows are the same bits alone or in a group: the simulated records are stacked in one order
    (class A, the smooth road), and one that a case does not use enters none of its terms
    (:func:`_combine`).
    """
    from . import superposition
    from .oma.rest_test import characterise_vehicle
    from .oma.settings import Settings
    from .oma.study import reference_modes
    from .parameters import Parameters, to_json
    group = list(group)
    if not group:
        return []
    if len({_seed_key(c) for c in group}) > 1:
        raise ValueError("seed_group_study: the cases must differ in their road class only")
    records = _SeedRecords(group[0].keep_record, group[0].duration_s)
    params = [Parameters.from_dict(c.params) for c in group]
    terms = [[(to_json(q), q, k) for q, k in superposition.terms(p)] for p in params]
    weights = [{key: k for key, _, k in t} for t in terms]     # per case: {simulated set (JSON): coefficient}
    simulated = {key: q for t in terms for key, q, _ in t}
    # the simulated records in one order whatever the group: class A, the smooth road, the rest
    rank = {superposition.REFERENCE_CLASS: 0, "none": 1}
    keys = sorted(dict.fromkeys(k for w in weights for k in w),
                  key=lambda k: rank.get(simulated[k].roughness.iso_class, 2))
    signals = [np.ascontiguousarray(records.get(simulated[k]).vehicle_acc, dtype=float) for k in keys]
    first = records.get(simulated[keys[0]])
    s, methods = Settings.from_dict(group[0].settings), group[0].methods
    fs = float(first.fs)
    signals.append(_unit_noise(params[0].seed, signals[0].shape))
    sp = _Spectra(signals, fs, s.resolution_hz, s)
    same = abs(s.efdd_resolution_hz - s.resolution_hz) < 1e-12
    sp_e = _Spectra(signals, fs, s.efdd_resolution_hz, s) if "efdd" in methods and not same else sp
    cor = _Correlations(signals, fs, s.ssi_options()) if "ssi" in methods else None
    m = signals[0].shape[1]
    # the reference modes and the parked vehicle's band depend on the bridge, the cars, the
    # record's length and the seed: the same for every class
    xs = np.asarray(first.sensor_x, float)
    ref = reference_modes(params[0].bridge, xs, s.n_reference_modes, sign_min_fraction=s.sign_min_fraction)
    vb = characterise_vehicle(params[0].instrumented, fs, s.vehicle_duration_s or signals[0].shape[0] / fs,
                              seed=params[0].seed, settings=s)
    return [_analyse(c, records.get(p), (sp, sp_e, cor, ref, vb),
                     np.array([np.full(m, w.get(k, 0.0)) for k in keys]))
            for c, p, w in zip(group, params, weights)]


def _seed_key(case: SeedCase) -> str:
    """Digest of a case with its road class left out (the cases :func:`seed_group_study` groups)."""
    from .montecarlo import item_digest
    params = {**case.params, "roughness": {**case.params["roughness"], "iso_class": "none"}}
    return item_digest(dataclasses.replace(case, params=params))


def seed_groups(cases_: Sequence[SeedCase]) -> list[tuple[SeedCase, ...]]:
    """The cases grouped by seed (all but the road class equal: the items of
    :func:`run_groups`, one :func:`seed_group_study` each), groups in order of their first case."""
    groups: dict[str, list[SeedCase]] = {}
    for c in cases_:
        groups.setdefault(_seed_key(c), []).append(c)
    return [tuple(g) for g in groups.values()]


def _analyse(case: SeedCase, rec, shared, coef: np.ndarray) -> list[dict]:
    """The rows of :func:`seed_study` from the case's record ``rec``, what
    :func:`seed_group_study` shares (``(FDD spectra, EFDD spectra, correlations, reference
    modes, vehicle band)``) and the record's coefficients ``coef`` (signals but the noise, m)."""
    from .oma.detection import detect
    from .oma.method_rows import efdd_rows, mode_rows, ssi_rows
    from .oma.noise import noise_sigma
    from .oma.settings import Settings
    from .oma.thresholds import shape_mac_threshold
    from .parameters import Parameters
    params = Parameters.from_dict(case.params)
    s = Settings.from_dict(case.settings)
    fs, xs = float(rec.fs), np.asarray(rec.sensor_x, float)
    a = rec.vehicle_acc
    sp, sp_e, cor, ref, vb = shared
    bands = [vb.band_hz]
    t_mac = shape_mac_threshold(a.shape[1], s.false_alarm_probability)
    tol = s.match_relative_tolerance
    info = {"seed": int(params.seed), "roughness_class": params.roughness.iso_class}
    labels = set(ref.labels)
    rows: list[dict] = []
    unit = {d: noise_sigma(a, 1.0, d) for d in case.definitions}     # sigma at p = 1
    for p in case.noise_levels:
        for d in case.definitions:
            if p == 0 and d != case.definitions[0]:  # no noise: the same record for every definition
                rows += [dict(r, definition=d) for r in rows if r["noise_level"] == 0 and
                         r["definition"] == case.definitions[0]]
                continue
            sigma = p * unit[d]
            c = np.vstack([coef, sigma[None, :]])
            F = sp.fdd(c)
            ident = detect(F, sensor_x_m=xs, exclusion_bands_hz=bands, **s.detection_options())
            named = [r for r in mode_rows(ident, ref, noise_level=p, relative_tolerance=tol, min_mac=t_mac)
                     if r.mode in labels]
            out = {"fdd": named}
            if "efdd" in case.methods:
                top = max((r.frequency_hz for r in named if r.frequency_hz is not None), default=None)
                F_e = F if sp_e is sp else (sp_e.fdd(c, 1.5 * top) if top is not None else None)
                out["efdd"] = efdd_rows(named, F_e, ident.resolution_hz, s, xs) if F_e is not None else \
                    [dataclasses.replace(r, method="efdd") for r in named]
            if cor is not None:
                out["ssi"] = [r for r in ssi_rows(cor.result(c, xs), ref, bands, noise_level=p,
                                                  relative_tolerance=tol, min_mac=t_mac) if r.mode in labels]
            rows += [_flat(info, d, r) for mth in case.methods for r in out[mth]]
    return rows


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """The Monte Carlo study of ``parameters/montecarlo.yaml``: ``seeds`` (the list),
    ``book_seed``, road ``classes``, ``noise_levels`` (p), ``definitions``, ``methods``,
    ``confidence`` (Wilson intervals), ``keep_records`` (what the simulation cache keeps:
    ``"none"``, ``"vehicle"`` or ``"all"``) for the first ``keep_record_seeds`` seeds (the
    methods' own settings are those of ``parameters/identification.yaml``)."""
    seeds: tuple[int, ...]
    book_seed: int
    classes: tuple[str, ...]
    noise_levels: tuple[float, ...]
    definitions: tuple[str, ...]
    methods: tuple[str, ...]
    confidence: float
    keep_records: str
    keep_record_seeds: int


def default_study_path() -> Path:
    """``parameters/montecarlo.yaml`` of this checkout."""
    return _PACKAGE_DIR.parent / "parameters" / "montecarlo.yaml"


def load_study(path: str | os.PathLike | None = None) -> StudySpec:
    """Read and validate the Monte Carlo study file (default :func:`default_study_path`)."""
    from .files import read_yaml
    from .oma.noise import NOISE_DEFINITIONS, check_noise_levels
    v = validate
    d = v.mapping("montecarlo", read_yaml(path or default_study_path(), "Monte Carlo study file"),
                  ("seeds", "book_seed", "classes", "noise_levels", "definitions", "methods", "confidence",
                   "keep_records"))
    sd = v.mapping("seeds", d["seeds"], ("first", "count"))
    first, count = v.integer("seeds.first", sd["first"], lo=0), v.integer("seeds.count", sd["count"], lo=1)
    kr = v.mapping("keep_records", d["keep_records"], ("channels", "seeds"))
    return StudySpec(
        seeds=tuple(range(first, first + count)), book_seed=v.integer("book_seed", d["book_seed"], lo=0),
        classes=tuple(v.choice(f"classes[{i}]", c, tuple("ABCDEFGH")) for i, c in
                      enumerate(v.sequence("classes", d["classes"], min_length=1))),
        noise_levels=check_noise_levels(d["noise_levels"], "noise_levels"),
        definitions=tuple(v.choice(f"definitions[{i}]", x, NOISE_DEFINITIONS) for i, x in
                          enumerate(v.sequence("definitions", d["definitions"], min_length=1))),
        methods=tuple(v.choice(f"methods[{i}]", x, METHODS) for i, x in
                      enumerate(v.sequence("methods", d["methods"], min_length=1))),
        confidence=v.number("confidence", d["confidence"], lo=0.0, hi=1.0, lo_open=True, hi_open=True),
        keep_records=v.choice("keep_records.channels", kr["channels"], KEEP_RECORDS),
        keep_record_seeds=v.integer("keep_records.seeds", kr["seeds"], lo=0))


def study_seeds(n: int | None = None, path: str | os.PathLike | None = None) -> tuple[int, ...]:
    """The study's seed list (the first ``n`` of it), shared by the ensemble chapters."""
    seeds = load_study(path).seeds
    return seeds if n is None else seeds[:validate.integer("n_seeds", n, lo=1, hi=len(seeds))]


def cases(spec: StudySpec, params, settings, *, seeds: Sequence[int] | None = None,
          classes: Sequence[str] | None = None, duration_s: float | None = None) -> list[SeedCase]:
    """One :class:`SeedCase` per (class, seed), classes outer, from a parameter set and settings."""
    from .parameters import override, to_dict
    out = []
    for c in spec.classes if classes is None else classes:
        for seed in spec.seeds if seeds is None else seeds:
            p = override(params, seed=int(seed), roughness__iso_class=c)
            out.append(SeedCase(params=to_dict(p), settings=settings.to_dict(), noise_levels=spec.noise_levels,
                                definitions=spec.definitions, methods=spec.methods,
                                duration_s=duration_s,
                                keep_record=spec.keep_records if seed in spec.seeds[:spec.keep_record_seeds]
                                else "none"))
    return out


def truth(params, n_modes: int = 3) -> dict[str, tuple[float, float]]:
    """``{"I": (f_hz, zeta), ...}``: the coupled system's modes as the records carry them
    (:func:`vbi.modal.reference_damping`, numerical poles), the errors' reference."""
    from .modal import reference_damping
    from .oma.study import roman
    return {roman(n): fz for n, fz in sorted(reference_damping(params, n_modes).items())}


def run_study(cases_: Sequence[SeedCase], *, jobs: int | None = None, progress: bool = True,
              cache_dir: str | os.PathLike | None = None) -> list[dict]:
    """All rows of the study: :func:`seed_study` of every case through :func:`map_seeds`."""
    return run_groups([cases_], jobs=jobs, progress=progress, cache_dir=cache_dir)[0]


def run_groups(groups: Sequence[Sequence[SeedCase]], *, jobs: int | None = None, progress: bool = True,
               cache_dir: str | os.PathLike | None = None) -> list[list[dict]]:
    """:func:`run_study` of several lists of cases in one process pool (no idle workers between
    the lists); the rows of each list, in order.  The items are the seeds
    (:func:`seed_groups`): each worker simulates a seed once for all its road classes."""
    groups = [list(g) for g in groups]
    seeds = seed_groups([c for g in groups for c in g])
    results = map_seeds(seed_group_study, seeds, jobs=jobs, progress=progress, cache_dir=cache_dir)
    rows = {}
    for group, result in zip(seeds, results):
        for c, r in zip(group, result):
            rows[id(c)] = r
    return [[r for c in g for r in rows[id(c)]] for g in groups]


def n_simulations(cases_: Sequence[SeedCase]) -> int:
    """How many simulations the records of these cases take (:func:`seed_record`: a seed's
    classes other than A cost none beyond the smooth road's and class A's)."""
    from . import superposition
    from .parameters import Parameters, to_json
    return len({(_seed_key(c), to_json(q)) for c in cases_
                for q, _ in superposition.terms(Parameters.from_dict(c.params))})


def pending(cases_: Sequence[SeedCase], *, cache_dir: str | os.PathLike | None = None) -> list[SeedCase]:
    """The cases :func:`run_groups` would compute (their seed's results not in the cache)."""
    from .montecarlo import pending as pending_items
    seeds = seed_groups(cases_)
    return [c for i in pending_items(seed_group_study, seeds, cache_dir=cache_dir) for c in seeds[i]]


#: Columns of the study's CSV (:func:`write_rows`), in order.
COLUMNS = ("roughness_class", "seed", "definition", "noise_level", "method", "mode", "reference_hz", "detected",
           "frequency_hz", "damping_ratio", "mac")


def write_rows(path: str | os.PathLike, rows: Sequence[dict]) -> Path:
    """Write the study's rows as CSV (:data:`COLUMNS`), atomically; returns the path."""
    from .csvio import csv_text
    from .files import atomic_write
    return atomic_write(path, csv_text(list(COLUMNS), [[r[c] for c in COLUMNS] for r in rows]))
