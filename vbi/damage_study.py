"""Would the parked cars see damage? The periodic-inspection study of book chapter 10.

Scenario (issue 9, item 4): a baseline test of the intact bridge and, later, a test of the
bridge with a damaged zone (``bridge.damage``), each a full parked record with its own
traffic, roughness and noise, identified as in the Monte Carlo study
(:func:`vbi.montecarlo_study.seed_study`, fanned out by :func:`vbi.montecarlo.map_seeds`).

Detection rule.  An identified frequency scatters from test to test with a standard
deviation ``s`` (the Monte Carlo scatter over the baseline seeds).  The difference of two
independent tests of the intact bridge is ~ N(0, 2 s^2): it exceeds the threshold
``t = z_{1 - a/2} sqrt(2) s`` with probability ``a`` (false alarm).  A frequency drop
``D`` is then flagged with probability ``Phi((D - t) / (sqrt(2) s))``, at least ``P_D`` for

    ``D >= D_min = (z_{1 - a/2} + z_{P_D}) sqrt(2) s``

(about 5.1 s for a = 0.05, P_D = 0.95).  The smallest detectable stiffness loss of a zone is
the loss whose finite-element frequency drop (:func:`model_curve`) reaches D_min; the
simulated later test checks that the identified drop follows the model.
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
MODES = ("I", "II", "III")


@dataclasses.dataclass(frozen=True)
class DamageSpec:
    """The study of ``parameters/damage.yaml`` (see the file for each key's meaning).

    ``zones`` maps a name to ``(from_m, to_m)``; ``later_factor`` is the stiffness factor of
    the simulated later test; the model curves run from ``model_lowest`` to 1 by
    ``model_step``; ``n_seeds`` baseline and ``n_seeds`` later tests per zone and class,
    each identified at ``noise_levels`` by ``methods`` with noise ``definition``.
    """
    zones: dict
    later_factor: float
    model_lowest: float
    model_step: float
    n_seeds: int
    classes: tuple[str, ...]
    noise_levels: tuple[float, ...]
    definition: str
    methods: tuple[str, ...]
    report_noise_levels: tuple[float, ...]
    false_alarm: float
    detection_probability: float

    @property
    def threshold_multiplier(self) -> float:
        """``(z_{1 - a/2} + z_{P_D}) sqrt(2)``: D_min in units of the scatter s."""
        return (_z(1 - self.false_alarm / 2) + _z(self.detection_probability)) * math.sqrt(2)


def default_spec_path() -> Path:
    """``parameters/damage.yaml`` of this checkout."""
    return _PACKAGE_DIR.parent / "parameters" / "damage.yaml"


def load_spec(path: str | os.PathLike | None = None) -> DamageSpec:
    """Read and validate the damage study file (default :func:`default_spec_path`)."""
    from .files import read_yaml
    from .montecarlo_study import METHODS
    from .oma.noise import NOISE_DEFINITIONS, check_noise_levels
    keys = ("zones", "later_factor", "model_factors", "n_seeds", "classes", "noise_levels", "definition", "methods",
            "report_noise_levels", "false_alarm", "detection_probability")
    d = v.mapping("damage", read_yaml(path or default_spec_path(), "damage study file"), keys)
    zd = v.mapping("zones", d["zones"], strict=False, what="a non-empty mapping name -> {from_m, to_m}")
    if not zd:
        v.fail("zones", zd, "a non-empty mapping name -> {from_m, to_m}")
    zones = {}
    for name, z in zd.items():
        p = v.join("zones", str(name))
        z = v.mapping(p, z, ("from_m", "to_m"))
        a = v.number(v.join(p, "from_m"), z["from_m"], lo=0.0)
        zones[str(name)] = (a, v.number(v.join(p, "to_m"), z["to_m"], lo=a, lo_open=True))
    mf = v.mapping("model_factors", d["model_factors"], ("lowest", "step"))
    unit = dict(lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    levels = check_noise_levels(d["noise_levels"], "noise_levels")
    report = check_noise_levels(d["report_noise_levels"], "report_noise_levels")
    for i, p in enumerate(report):
        if p not in levels:
            v.fail(f"report_noise_levels[{i}]", p, f"one of noise_levels {list(levels)}")
    return DamageSpec(
        zones=zones, later_factor=v.number("later_factor", d["later_factor"], **unit),
        model_lowest=v.number("model_factors.lowest", mf["lowest"], **unit),
        model_step=v.number("model_factors.step", mf["step"], lo=0.0, hi=0.5, lo_open=True),
        n_seeds=v.integer("n_seeds", d["n_seeds"], lo=2),
        classes=tuple(v.choice(f"classes[{i}]", c, tuple("ABCDEFGH"))
                      for i, c in enumerate(v.sequence("classes", d["classes"], min_length=1))),
        noise_levels=levels,
        definition=v.choice("definition", d["definition"], NOISE_DEFINITIONS),
        methods=tuple(v.choice(f"methods[{i}]", x, METHODS)
                      for i, x in enumerate(v.sequence("methods", d["methods"], min_length=1))),
        report_noise_levels=report,
        false_alarm=v.number("false_alarm", d["false_alarm"], **unit),
        detection_probability=v.number("detection_probability", d["detection_probability"], **unit))


def damaged(params, zone: tuple[float, float], factor: float):
    """``params`` with one damaged zone ``(from_m, to_m)`` (m) of stiffness ``factor`` (1: intact)."""
    from .parameters import override
    return params if factor == 1.0 else override(
        params, bridge__damage=[{"from_m": zone[0], "to_m": zone[1], "stiffness_factor": float(factor)}])


def model_curve(params, zone: tuple[float, float], factors: Sequence[float], n_modes: int = 3) -> np.ndarray:
    """Relative frequency drop ``1 - f_j(damaged) / f_j(intact)`` of the bare beam's modes.

    Parameters
    ----------
    params : vbi.parameters.Parameters
        The intact bridge.
    zone : (float, float)
        The damaged zone, m.
    factors : sequence of float
        Stiffness factors (0 < f <= 1).
    n_modes : int
        Modes I, II, ...

    Returns
    -------
    ndarray, shape (len(factors), n_modes)
        The drops (-), from :func:`vbi.beam.natural_frequencies`.
    """
    from .beam import natural_frequencies
    f0 = natural_frequencies(params.bridge, n_modes)
    return np.array([1.0 - natural_frequencies(damaged(params, zone, f).bridge, n_modes) / f0 for f in factors])


def shape_change(params, zone: tuple[float, float], factor: float, n_modes: int = 3) -> np.ndarray:
    """``1 - MAC`` of the bare beam's mode shapes at the parked cars, damaged against intact.

    Returns
    -------
    ndarray, shape (n_modes,)
        For each mode (-): what the three-point shapes could show of the damage.
    """
    from .beam import interpolation_matrix, modes
    from .oma.fdd import mac
    H = interpolation_matrix(params.bridge, params.instrumented.positions_m)
    a = H @ modes(params.bridge, n_modes)[1]
    b = H @ modes(damaged(params, zone, factor).bridge, n_modes)[1]
    return np.array([1.0 - mac(a[:, j], b[:, j]) for j in range(n_modes)])


def scenario_cases(spec: DamageSpec, params, settings, *, n_seeds: int | None = None,
                   classes: Sequence[str] | None = None) -> dict[str, list]:
    """The :class:`vbi.montecarlo_study.SeedCase` lists of the study.

    ``"baseline"``: the intact bridge on the first ``n_seeds`` seeds of the Monte Carlo list
    (the same draws as chapter 6, whose vehicle channels chapter 6 keeps in the simulation
    cache: ``keep_records`` of ``parameters/montecarlo.yaml``); each zone: the damaged bridge
    (``later_factor``) on the next ``n_seeds`` seeds, simulated in memory (no other chapter
    reads them).  The seeds and the EFDD resolution are
    those of ``parameters/montecarlo.yaml``; the noise levels, the definition and the methods
    are the study's own (a subset of the Monte Carlo chapter's, to fit the chapter's budget).
    """
    from .montecarlo_study import cases, load_study
    mc = dataclasses.replace(load_study(), noise_levels=spec.noise_levels, definitions=(spec.definition,),
                             methods=spec.methods)
    n = spec.n_seeds if n_seeds is None else v.integer("n_seeds", n_seeds, lo=2)
    if 2 * n > len(mc.seeds):
        v.fail("n_seeds", n, f"at most {len(mc.seeds) // 2} (half the Monte Carlo seed list)")
    cls = spec.classes if classes is None else tuple(classes)
    out = {"baseline": cases(mc, params, settings, seeds=mc.seeds[:n], classes=cls)}
    for name, zone in spec.zones.items():
        out[name] = [dataclasses.replace(c, keep_record="none") for c in
                     cases(mc, damaged(params, zone, spec.later_factor), settings, seeds=mc.seeds[n:2 * n],
                           classes=cls)]
    return out


def run(cases_by_scenario: dict[str, list], *, jobs: int | None = None, progress: bool = False) -> list[dict]:
    """Identify every case (:func:`vbi.montecarlo_study.run_study`); rows carry ``scenario``."""
    from .montecarlo import map_seeds
    from .montecarlo_study import seed_study
    tagged = [(nm, c) for nm, cs in cases_by_scenario.items() for c in cs]
    results = map_seeds(seed_study, [c for _, c in tagged], jobs=jobs, progress=progress)
    return [dict(r, scenario=nm) for (nm, _), rows in zip(tagged, results) for r in rows]


def scatter(rows: Sequence[dict], spec: DamageSpec) -> list[dict]:
    """Per (scenario, class, noise level, method, mode): detections and the frequency scatter.

    Returns
    -------
    list of dict
        ``scenario``, ``roughness_class``, ``noise_level``, ``method``, ``mode``, ``n``,
        ``detected``, ``mean_hz``, ``std_hz``, ``relative_std`` (std / mean) and
        ``frequencies_hz`` (the detected seeds', in seed order), for ``spec.definition``.
    """
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if r["definition"] == spec.definition and r["method"] in spec.methods:
            groups.setdefault((r["scenario"], r["roughness_class"], r["noise_level"], r["method"], r["mode"]),
                              []).append(r)
    out = []
    for (sc, c, p, m, mode), g in groups.items():
        f = np.array([r["frequency_hz"] for r in sorted(g, key=lambda r: r["seed"]) if r["detected"]], float)
        mean = float(f.mean()) if f.size else math.nan
        std = float(f.std(ddof=1)) if f.size > 1 else math.nan
        out.append({"scenario": sc, "roughness_class": c, "noise_level": p, "method": m, "mode": mode,
                    "n": len(g), "detected": int(f.size), "mean_hz": mean, "std_hz": std,
                    "relative_std": std / mean if f.size > 1 else math.nan, "frequencies_hz": f.tolist()})
    return out


def smallest_loss(factors: np.ndarray, drop: np.ndarray, needed: float) -> float:
    """Smallest stiffness loss ``1 - f`` whose drop reaches ``needed`` (linear between grid
    points of ``factors``, descending from 1); NaN if even the lowest factor falls short."""
    loss, d = 1.0 - np.asarray(factors, float), np.asarray(drop, float)
    order = np.argsort(loss)
    loss, d = loss[order], d[order]
    hit = np.flatnonzero(d >= needed)
    if not hit.size or not math.isfinite(needed):
        return math.nan
    i = hit[0]
    if i == 0:
        return float(loss[0])
    return float(loss[i - 1] + (needed - d[i - 1]) * (loss[i] - loss[i - 1]) / (d[i] - d[i - 1]))


def detectability(spec: DamageSpec, params, stats: Sequence[dict]) -> list[dict]:
    """The smallest detectable loss per zone, class, noise level, method and mode.

    Returns
    -------
    list of dict
        ``zone``, ``roughness_class``, ``noise_level``, ``method``, ``mode``,
        ``relative_std`` (baseline), ``needed_drop`` (D_min / f, -), ``smallest_loss``
        (-, NaN: not reached), ``model_drop_later`` (the drop at ``later_factor``),
        ``identified_drop_later`` (1 - mean later / mean baseline), ``detection_rate_later``
        (the fraction of baseline-later pairs beyond the threshold) and
        ``false_alarm_rate`` (the fraction of baseline-baseline pairs beyond it).
    """
    factors = np.arange(1.0, spec.model_lowest - 1e-12, -spec.model_step)
    curves = {nm: model_curve(params, z, factors) for nm, z in spec.zones.items()}
    at_later = {nm: model_curve(params, z, [spec.later_factor])[0] for nm, z in spec.zones.items()}
    by = {(s["scenario"], s["roughness_class"], s["noise_level"], s["method"], s["mode"]): s for s in stats}
    k = spec.threshold_multiplier
    out = []
    for (sc, c, p, m, mode), base in sorted(by.items()):
        if sc != "baseline":
            continue
        j = MODES.index(mode)
        fb = np.array(base["frequencies_hz"])
        t = _z(1.0 - spec.false_alarm / 2) * math.sqrt(2) * base["std_hz"]   # the threshold, Hz
        pairs = np.abs(fb[:, None] - fb[None, :])[np.triu_indices(fb.size, 1)]
        false_rate = float(np.mean(pairs > t)) if pairs.size else math.nan
        for nm in spec.zones:
            later = by.get((nm, c, p, m, mode))
            fl = np.array(later["frequencies_hz"]) if later else np.zeros(0)
            out.append({"zone": nm, "roughness_class": c, "noise_level": p, "method": m, "mode": mode,
                        "relative_std": base["relative_std"], "needed_drop": k * base["relative_std"],
                        "smallest_loss": smallest_loss(factors, curves[nm][:, j], k * base["relative_std"]),
                        "model_drop_later": float(at_later[nm][j]),
                        "identified_drop_later": (1.0 - later["mean_hz"] / base["mean_hz"]) if later else math.nan,
                        "detection_rate_later": (float(np.mean(np.abs(fb[:, None] - fl[None, :]) > t))
                                                 if fl.size and fb.size else math.nan),
                        "false_alarm_rate": false_rate})
    return out


def shape_detectability(spec: DamageSpec, params, rows: Sequence[dict], noise_level: float, method: str,
                        roughness_class: str, step: int = 4) -> list[dict]:
    """What the three-point mode shapes show of a damaged zone, against the frequencies.

    The indicator is ``1 - MAC`` of an identified shape against the intact bridge's
    (the ``mac`` of :func:`vbi.montecarlo_study.seed_study`'s rows); a later test is
    flagged when it exceeds the 95th percentile of the baseline tests' (5 % false alarm).
    The smallest detectable loss is where the finite-element shape change at the cars
    (:func:`shape_change`, on every ``step``-th factor of the model grid) reaches that
    percentile, on the assumption that the damage adds to the test's own scatter.

    Returns
    -------
    list of dict
        Per zone and mode: ``baseline_p95`` (-), ``model_change_later`` (1 - MAC at
        ``later_factor``), ``later_flagged`` (fraction of the later tests beyond the
        percentile), ``smallest_loss`` (-, NaN: not within the modelled losses).
    """
    factors = np.arange(1.0, spec.model_lowest - 1e-12, -spec.model_step)[::step]

    def one_minus_mac(scenario, mode):
        return np.array([1.0 - r["mac"] for r in rows if r["scenario"] == scenario and r["mode"] == mode
                         and r["detected"] and r["method"] == method and r["definition"] == spec.definition
                         and r["noise_level"] == noise_level and r["roughness_class"] == roughness_class], float)

    out = []
    for name, zone in spec.zones.items():
        curve = np.array([shape_change(params, zone, f) for f in factors])
        later = shape_change(params, zone, spec.later_factor)
        for j, mode in enumerate(MODES):
            base, lat = one_minus_mac("baseline", mode), one_minus_mac(name, mode)
            p95 = float(np.percentile(base, 95)) if base.size else math.nan
            out.append({"zone": name, "mode": mode, "baseline_p95": p95, "model_change_later": float(later[j]),
                        "later_flagged": float(np.mean(lat > p95)) if lat.size and base.size else math.nan,
                        "smallest_loss": smallest_loss(factors, curve[:, j], p95)})
    return out


def _z(q: float) -> float:
    from scipy.stats import norm
    return float(norm.ppf(q))


def study(spec: DamageSpec, params, settings, *, n_seeds: int | None = None, classes: Sequence[str] | None = None,
          jobs: int | None = None) -> tuple[list[dict], list[dict], list[dict]]:
    """The whole study: ``(rows, stats, table)`` of :func:`run`, :func:`scatter` and
    :func:`detectability` (per-seed results cached by :func:`vbi.montecarlo.map_seeds`, so a
    second call after the chapter has run only reads them)."""
    rows = run(scenario_cases(spec, params, settings, n_seeds=n_seeds, classes=classes), jobs=jobs)
    stats = scatter(rows, spec)
    return rows, stats, detectability(spec, params, stats)


def best_indicator(table: Sequence[dict], zone: str, noise_level: float, roughness_class: str) -> dict | None:
    """The row of ``table`` (:func:`detectability`) with the smallest detectable loss for
    ``zone`` at ``noise_level`` and ``roughness_class`` over modes and methods; None if no
    mode and method reaches the required drop within the modelled losses."""
    cand = [r for r in table if r["zone"] == zone and r["noise_level"] == noise_level
            and r["roughness_class"] == roughness_class and math.isfinite(r["smallest_loss"])]
    return min(cand, key=lambda r: r["smallest_loss"]) if cand else None


def headline(spec: DamageSpec | None = None, params=None, settings=None, *, table: Sequence[dict] | None = None,
             n_seeds: int | None = None, classes: Sequence[str] | None = None, jobs: int | None = None) -> dict:
    """The chapter's answers, for the conclusions page (book chapter 11).

    Parameters
    ----------
    spec, params, settings
        Default: ``parameters/damage.yaml``, ``parameters/paper.yaml``,
        ``parameters/identification.yaml``.
    table : sequence of dict, optional
        :func:`detectability` rows; default: computed by :func:`study` (cached results).
    n_seeds, classes, jobs
        As for :func:`study`.

    Returns
    -------
    dict
        Keys ``"dm_best_<zone>_<p %>"`` (the smallest loss detectable by any mode and method,
        %, NaN: none), ``"dm_best_<zone>_<p %>_mode"`` (``"mode II (SSI)"``, ``"no mode"``),
        for the first road class, each zone and each of ``report_noise_levels``; plus
        ``"dm_pd"`` and ``"dm_alpha"`` (detection probability and false alarm, %) and
        ``"dm_n_seeds"``.  The chapter glues the same names.
    """
    from .oma.settings import load_settings
    from .parameters import paper
    spec = spec or load_spec()
    params = params or paper()
    if table is None:
        settings = settings or load_settings(_PACKAGE_DIR.parent / "parameters" / "identification.yaml")
        table = study(spec, params, settings, n_seeds=n_seeds, classes=classes, jobs=jobs)[2]
    c0 = (tuple(classes) if classes else spec.classes)[0]
    out = {"dm_pd": round(100 * spec.detection_probability), "dm_alpha": round(100 * spec.false_alarm),
           "dm_n_seeds": spec.n_seeds if n_seeds is None else int(n_seeds)}
    for zone in spec.zones:
        for p in spec.report_noise_levels:
            b = best_indicator(table, zone, p, c0)
            key = f"dm_best_{zone}_{round(100 * p)}"
            out[key] = 100 * b["smallest_loss"] if b else math.nan
            out[key + "_mode"] = f"mode {b['mode']} ({b['method'].upper()})" if b else "no mode"
    return out
