"""The Monte Carlo identification study (book chapter 6): per seed, one simulation and every
noise level, noise definition and method; over seeds, :func:`vbi.montecarlo.map_seeds`.

``parameters/montecarlo.yaml`` (:func:`load_study`) gives the seeds, road classes, levels,
definitions and methods; :func:`cases` turns it into one :class:`SeedCase` per (class, seed);
:func:`seed_study` is the picklable task; :func:`run_study` fans it out.  Each seed is simulated
in memory and analysed in one pass (``cache_records``: the records are ~51 MB each, the
per-seed rows ~30 kB).  The speed comes from linearity in the noise (:func:`seed_study`, Notes).
"""
from __future__ import annotations

import dataclasses
import inspect
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from . import validate
from .montecarlo import map_seeds

_PACKAGE_DIR = Path(__file__).resolve().parent

#: Identification methods of the per-seed study.
METHODS = ("fdd", "efdd", "ssi")


@dataclasses.dataclass(frozen=True)
class SeedCase:
    """One seed of the Monte Carlo study: everything :func:`seed_study` needs, as plain data.

    ``params`` and ``settings`` are the nested mappings of the parameter set (seed and road class
    already set) and of the identification settings; ``noise_levels`` (p, 0.1 = 10 %),
    ``definitions`` (:data:`vbi.oma.noise.NOISE_DEFINITIONS`), ``methods`` (:data:`METHODS`),
    ``efdd_resolution_hz`` (Hz), ``duration_s`` (s, None: the parameter set's) and
    ``cache_record`` (keep the record in :mod:`vbi.cache`).
    """
    params: dict
    settings: dict
    noise_levels: tuple
    definitions: tuple
    methods: tuple
    efdd_resolution_hz: float
    duration_s: float | None = None
    cache_record: bool = False


def _record_of(case: SeedCase):
    from . import parameters, simulation
    from .cache import cached_simulate
    params = parameters.Parameters.from_dict(case.params)
    if case.cache_record:
        return cached_simulate(params, duration_s=case.duration_s)
    kw = {} if case.duration_s is None else {"duration_s": case.duration_s}
    return simulation.simulate(params, progress=False, **kw)


def _unit_noise(seed: int, shape) -> np.ndarray:
    """The seed's unit noise ``z`` (standard normal, independent per channel): stream
    :func:`vbi.oma.noise.noise_generator` ``(seed, 0)``, which no noisy level otherwise uses."""
    from .oma.noise import noise_generator
    return noise_generator(seed, 0.0).standard_normal(shape)


class _Spectra:
    """FDD of ``x + sigma z`` for any per-channel ``sigma`` at one resolution, by linearity: the
    segment spectra ``X`` of ``x`` and ``Z`` of ``z`` are computed once, and so are the cross
    densities ``G_xx, G_xz, G_zz``; ``G_y = G_xx + G_xz S + S G_zx + S G_zz S`` (``S = diag(sigma)``)."""

    def __init__(self, a: np.ndarray, z: np.ndarray, fs: float, resolution_hz: float, s) -> None:
        from .oma import fdd
        opts = (fs, resolution_hz, s.window, s.overlap, s.detrend)
        X, self.w, self.nperseg, self.noverlap, self.K = fdd._spectra(a, *opts)
        both = np.concatenate([X, fdd._spectra(z, *opts)[0]])
        self.G = fdd._cross(both, self.w, fs, self.nperseg, self.K)      # (lines, 2m, 2m)
        self.m, self.fs, self.window = a.shape[1], fs, s.window
        self.dof = fdd.welch_dof(self.w, self.nperseg - self.noverlap, self.K)

    def fdd(self, sigma: np.ndarray, max_hz: float | None = None):
        """:func:`vbi.oma.fdd.fdd` of ``x + sigma z`` (equal up to round-off and the phase of
        the singular vectors); lines above ``max_hz`` (if given) are left at zero."""
        from .oma import fdd
        f = np.fft.rfftfreq(self.nperseg, 1.0 / self.fs)
        n = len(f) if max_hz is None else min(len(f), int(np.searchsorted(f, max_hz)) + 1)
        # G is Hermitian: its eigen-decomposition is its SVD, at half the cost
        lam, vec = np.linalg.eigh(_combine(self.G[:n], self.m, sigma))
        sv = np.zeros((len(f), self.m))
        u1 = np.zeros((len(f), self.m), complex)
        sv[:n], u1[:n] = np.maximum(lam[:, ::-1], 0.0), vec[:, :, -1]
        return fdd.FddResult(frequency_hz=f, singular_values=sv, first_vector=u1, fs_hz=self.fs,
                             nperseg=self.nperseg, noverlap=self.noverlap, n_segments=self.K, dof=self.dof,
                             window=self.window)


def _combine(R: np.ndarray, m: int, sigma: np.ndarray) -> np.ndarray:
    """Second moments of ``x + sigma z`` from those of the stacked ``[x, z]``, shape (..., 2m, 2m)."""
    sr, sc = sigma[None, :, None], sigma[None, None, :]
    return R[:, :m, :m] + R[:, :m, m:] * sc + sr * R[:, m:, :m] + sr * R[:, m:, m:] * sc


class _Correlations:
    """SSI-cov from the correlations of the decimated clean record and unit noise, combined for
    any ``sigma``: ``R_y = R_xx + R_xz S + S R_zx + S R_zz S`` (``S = diag(sigma)``)."""

    def __init__(self, a: np.ndarray, z: np.ndarray, fs: float) -> None:
        from .oma import ssi
        self.opts = {k: v.default for k, v in inspect.signature(ssi.ssi_cov).parameters.items()
                     if v.default is not inspect.Parameter.empty}
        q, i = self.opts["decimation"], self.opts["block_rows"]
        both = np.hstack([ssi.decimate(a, q), ssi.decimate(z, q)])
        self.R = ssi.correlations(both, 2 * i - 1)
        self.m, self.dt = a.shape[1], q / fs

    def modes(self, sigma: np.ndarray, sensor_x_m):
        """The SSI-cov modes (:func:`vbi.oma.ssi.ssi_cov` with its defaults) of ``x + sigma z``."""
        from .oma import ssi, stabilisation as st
        o, m, R = self.opts, self.m, self.R
        Ry = _combine(R, m, sigma)
        orders = list(range(o["min_order"], o["max_order"] + 1, o["order_step"]))
        models = ssi.state_space_models(ssi.block_toeplitz(Ry, o["block_rows"]), m, orders)
        diagram = st.stabilisation_diagram([ssi.modal_parameters(A, C, self.dt) for A, C in models], orders,
                                           **{k: o[k] for k in ("frequency_tol", "damping_tol", "mac_min",
                                                                "max_damping")})
        band = (0.0, 0.8 * 0.5 / self.dt if o["decimation"] > 1 else 0.5 / self.dt)
        return st.select_modes(diagram, band_hz=band, cluster_distance=o["cluster_distance"],
                               min_cluster_fraction=o["min_cluster_fraction"], sensor_x_m=sensor_x_m)[0]


def _efdd_at(sp: _Spectra, F, f0: float, s, xs):
    """EFDD (:func:`vbi.oma.efdd.efdd_mode`) at the ``s1`` maximum within 2 % of ``f0``."""
    from .oma.efdd import efdd_mode
    df = F.resolution_hz
    half = max(1, int(round(0.02 * f0 / df)))
    c = int(round(f0 / df))
    lo = max(1, c - half)
    k0 = lo + int(np.argmax(F.s1[lo:min(len(F.s1) - 1, c + half) + 1]))
    return efdd_mode(F.frequency_hz, F.s1, F.first_vector, k0, nperseg=sp.nperseg, window=s.window, sensor_x_m=xs)


def _row(case_info: dict, p: float, d: str, method: str, mode: str, ref_hz: float, f=None, zeta=None,
         mac=None) -> dict:
    return dict(case_info, definition=d, noise_level=float(p), method=method, mode=mode, reference_hz=ref_hz,
                detected=bool(f is not None and np.isfinite(f)), frequency_hz=np.nan if f is None else float(f),
                damping_ratio=np.nan if zeta is None else float(zeta), mac=np.nan if mac is None else float(mac))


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
    Noise: one unit noise ``z`` per seed (:func:`_unit_noise`), ``y = x + sigma z`` with
    ``sigma = p ref_d`` per channel (:func:`vbi.oma.noise.noise_sigma` of definition ``d``): the
    levels of one seed share their draws (common random numbers), seeds are independent.
    Everything below is linear in ``sigma``, so each record is transformed once:
    FDD: the segment spectra ``X`` of ``x`` and ``Z`` of ``z`` are computed once and
    ``X + sigma Z`` is decomposed (:func:`vbi.oma.fdd.fdd`, equal up to round-off), then the
    study's detection (:func:`vbi.oma.detection.detect`, :func:`vbi.oma.study.mode_rows`; rest
    test and vehicle band as :func:`vbi.oma.study.identify_record`).  EFDD
    (:func:`vbi.oma.efdd.efdd_mode` on an FDD at ``efdd_resolution_hz``) at every mode FDD
    detected; a status other than ``ok`` counts as not detected.  SSI-cov (defaults of
    :func:`vbi.oma.ssi.ssi_cov`) from the correlations of the decimated ``x`` and ``z``
    combined for ``sigma``; the selected mode nearest the reference within the matching
    tolerance.
    """
    from .oma.detection import detect
    from .oma.fdd import mac as mac_of
    from .oma.noise import noise_sigma
    from .oma.rest_test import characterise_vehicle
    from .oma.settings import Settings
    from .oma.study import mode_rows, reference_modes
    from .parameters import Parameters
    rec = _record_of(case)
    params = Parameters.from_dict(case.params)
    s = Settings.from_dict(case.settings)
    fs, xs = float(rec.fs), np.asarray(rec.sensor_x, float)
    a = np.ascontiguousarray(rec.vehicle_acc, dtype=float)
    ref = reference_modes(params.bridge, xs, s.n_reference_modes, sign_min_fraction=s.sign_min_fraction)
    vb = characterise_vehicle(params.instrumented, fs, s.vehicle_duration_s or a.shape[0] / fs, seed=params.seed,
                              settings=s)
    z = _unit_noise(params.seed, a.shape)
    sp = _Spectra(a, z, fs, s.resolution_hz, s)
    sp_e = _Spectra(a, z, fs, case.efdd_resolution_hz, s) if "efdd" in case.methods else None
    cor = _Correlations(a, z, fs) if "ssi" in case.methods else None
    info = {"seed": int(params.seed), "roughness_class": params.roughness.iso_class}
    refs = list(zip(ref.labels, ref.frequencies_hz, ref.shapes))
    rows: list[dict] = []
    unit = {d: noise_sigma(a, 1.0, d) for d in case.definitions}     # sigma at p = 1
    for p in case.noise_levels:
        for d in case.definitions:
            if p == 0 and d != case.definitions[0]:  # no noise: the same record for every definition
                rows += [dict(r, definition=d) for r in rows if r["noise_level"] == 0 and
                         r["definition"] == case.definitions[0]]
                continue
            sigma = p * unit[d]
            ident = detect(sp.fdd(sigma), sensor_x_m=xs, exclusion_bands_hz=[vb.band_hz], **s.detection_options())
            got = {r.mode: r for r in mode_rows(ident, ref, noise_level=p,
                                                relative_tolerance=s.match_relative_tolerance)
                   if r.status == "detected"}
            F_e = sp_e.fdd(sigma, 1.5 * max(r.frequency_hz for r in got.values())) if sp_e and got else None
            ssi_modes = cor.modes(sigma, xs) if cor is not None else ()
            for lab, f_ref, shape in refs:
                r = got.get(lab)
                if "fdd" in case.methods:
                    rows.append(_row(info, p, d, "fdd", lab, f_ref, *((r.frequency_hz, None, r.mac_theory) if r else ())))
                if "efdd" in case.methods:
                    m = _efdd_at(sp_e, F_e, r.frequency_hz, s, xs) if r else None
                    ok = m is not None and m.status == "ok"
                    rows.append(_row(info, p, d, "efdd", lab, f_ref, *((m.frequency_hz, m.damping_ratio,
                                                                         mac_of(np.array(m.shape), np.array(shape)))
                                                                        if ok else ())))
                if "ssi" in case.methods:
                    near = [m for m in ssi_modes if abs(m.frequency_hz - f_ref) <= s.match_relative_tolerance * f_ref]
                    m = min(near, key=lambda m: abs(m.frequency_hz - f_ref)) if near else None
                    rows.append(_row(info, p, d, "ssi", lab, f_ref, *((m.frequency_hz, m.damping_ratio,
                                                                       mac_of(np.array(m.shape), np.array(shape)))
                                                                      if m else ())))
    return rows


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """The Monte Carlo study of ``parameters/montecarlo.yaml``: ``seeds`` (the list),
    ``book_seed``, road ``classes``, ``noise_levels`` (p), ``definitions``, ``methods``,
    ``efdd_resolution_hz`` (Hz), ``confidence`` (Wilson intervals) and ``cache_records``."""
    seeds: tuple[int, ...]
    book_seed: int
    classes: tuple[str, ...]
    noise_levels: tuple[float, ...]
    definitions: tuple[str, ...]
    methods: tuple[str, ...]
    efdd_resolution_hz: float
    confidence: float
    cache_records: bool


def default_study_path() -> Path:
    """``parameters/montecarlo.yaml`` of this checkout."""
    return _PACKAGE_DIR.parent / "parameters" / "montecarlo.yaml"


def load_study(path: str | os.PathLike | None = None) -> StudySpec:
    """Read and validate the Monte Carlo study file (default :func:`default_study_path`)."""
    from .files import read_yaml
    from .oma.noise import NOISE_DEFINITIONS, check_noise_levels
    v = validate
    d = v.mapping("montecarlo", read_yaml(path or default_study_path(), "Monte Carlo study file"),
                  ("seeds", "book_seed", "classes", "noise_levels", "definitions", "methods", "efdd_resolution_hz",
                   "confidence", "cache_records"))
    sd = v.mapping("seeds", d["seeds"], ("first", "count"))
    first, count = v.integer("seeds.first", sd["first"], lo=0), v.integer("seeds.count", sd["count"], lo=1)
    if not isinstance(d["cache_records"], bool):
        v.fail("cache_records", d["cache_records"], "true or false")
    return StudySpec(
        seeds=tuple(range(first, first + count)), book_seed=v.integer("book_seed", d["book_seed"], lo=0),
        classes=tuple(v.choice(f"classes[{i}]", c, tuple("ABCDEFGH")) for i, c in
                      enumerate(v.sequence("classes", d["classes"], min_length=1))),
        noise_levels=check_noise_levels(d["noise_levels"], "noise_levels"),
        definitions=tuple(v.choice(f"definitions[{i}]", x, NOISE_DEFINITIONS) for i, x in
                          enumerate(v.sequence("definitions", d["definitions"], min_length=1))),
        methods=tuple(v.choice(f"methods[{i}]", x, METHODS) for i, x in
                      enumerate(v.sequence("methods", d["methods"], min_length=1))),
        efdd_resolution_hz=v.positive("efdd_resolution_hz", d["efdd_resolution_hz"]),
        confidence=v.number("confidence", d["confidence"], lo=0.0, hi=1.0, lo_open=True, hi_open=True),
        cache_records=d["cache_records"])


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
                                efdd_resolution_hz=spec.efdd_resolution_hz, duration_s=duration_s,
                                cache_record=spec.cache_records))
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
    return [r for rows in map_seeds(seed_study, cases_, jobs=jobs, progress=progress, cache_dir=cache_dir)
            for r in rows]


#: Columns of the study's CSV (:func:`write_rows`), in order.
COLUMNS = ("roughness_class", "seed", "definition", "noise_level", "method", "mode", "reference_hz", "detected",
           "frequency_hz", "damping_ratio", "mac")


def write_rows(path: str | os.PathLike, rows: Sequence[dict]) -> Path:
    """Write the study's rows as CSV (:data:`COLUMNS`), atomically; returns the path."""
    from .csvio import csv_text
    from .files import atomic_write
    return atomic_write(path, csv_text(list(COLUMNS), [[r[c] for c in COLUMNS] for r in rows]))
