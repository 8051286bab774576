"""The inspector's Monte Carlo: one simulation per seed, every field question answered on it.

Chapters 7 (how long to park) and 9 (which sensor) ask different questions of the same records,
and chapter 11 collects their answers.  :func:`analyse_seed` simulates one (road class, seed)
once and runs both analyses on the record in one pass -- the duration study of
:mod:`vbi.duration` and the sensor study of :mod:`vbi.sensor_study` -- returning plain data of a
few kB.  :func:`run` fans the seeds out with :func:`vbi.montecarlo.map_seeds`, which caches each
seed's result on disk keyed by the fully resolved item (parameter set, identification
settings, sensors, durations, levels, methods) and the package's source, so any chapter asking
again reads it back.  The records come through the simulation cache
(:func:`vbi.cache.cached_simulate`) with ``keep_records: vehicle`` (the vehicle channels,
~17 MB a record; ``all``: ~52 MB with the bridge channels; ``none``: simulated in memory):
chapter 6 keeps the same draws, so these chapters read them instead of simulating again
(:func:`vbi.montecarlo_study.seed_record`: classes B and C from the kept records of the smooth
road and class A, :mod:`vbi.superposition`).

The settings live in ``parameters/inspection.yaml`` (:func:`load_inspection`).  Traffic,
roughness, the "p %" noise and the sensor noise are drawn from the seed on independent streams
(:func:`vbi.simulation.streams`, :func:`vbi.oma.noise.noise_generator`,
:func:`vbi.sensor.sensor_noise_generator`).
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from . import validate
from .cache import cache_dir
from .errors import ParameterError
from .files import atomic_write, read_yaml
from .montecarlo_study import KEEP_RECORDS, seed_record

_PACKAGE = Path(__file__).resolve().parent
_KEYS = ("params_file", "settings_file", "sensors_file", "seeds", "roughness_classes", "duration", "sensor",
         "keep_records")
_DURATION = ("durations_s", "noise_levels", "methods", "modes", "detection_probability")
_SENSOR = ("presets", "density_base", "densities_ug_rthz", "equivalent_levels", "mode_band_halfwidths")


def default_inspection_path() -> Path:
    """``parameters/inspection.yaml`` of this checkout."""
    return _PACKAGE.parent / "parameters" / "inspection.yaml"


@dataclass(frozen=True)
class Inspection:
    """``parameters/inspection.yaml``, checked: the files it names resolved to paths, ``seeds``
    the list of seeds, the ``duration`` and ``sensor`` sections as plain dicts."""
    params_file: Path
    settings_file: Path
    sensors_file: Path
    seeds: tuple[int, ...]
    roughness_classes: tuple[str, ...]
    duration: dict
    sensor: dict
    keep_records: str
    source: str = ""


def load_inspection(path: str | os.PathLike | None = None) -> Inspection:
    """Read and check an inspection file (default :func:`default_inspection_path`)."""
    p = Path(path) if path is not None else default_inspection_path()
    d = read_yaml(p)
    w = str(p)
    validate.mapping(w, d, _KEYS)
    for k in _KEYS[:3]:
        if not isinstance(d[k], str):
            validate.fail(k, d[k], "a file name (string)")
    files = {k: p.parent / d[k] for k in _KEYS[:3]}
    for k, f in files.items():
        if not f.is_file():
            raise ParameterError(f"{k} = {d[k]!r}: must name an existing file next to {p.name} ({f} not found)")
    s = validate.mapping("seeds", d["seeds"], ("first", "count"))
    first, count = validate.integer("seeds.first", s["first"], lo=0), validate.integer("seeds.count", s["count"], lo=1)
    classes = validate.sequence("roughness_classes", d["roughness_classes"], min_length=1)
    for i, c in enumerate(classes):
        validate.choice(f"roughness_classes[{i}]", c, ["none", "A", "B", "C", "D", "E", "F", "G", "H"])
    dur = dict(validate.mapping("duration", d["duration"], _DURATION))
    validate.numbers("duration.durations_s", dur["durations_s"], min_length=1, lo=0.0, lo_open=True)
    validate.numbers("duration.noise_levels", dur["noise_levels"], min_length=1, lo=0.0, hi=1.0)
    validate.number("duration.detection_probability", dur["detection_probability"], lo=0.0, hi=1.0, lo_open=True)
    sen = dict(validate.mapping("sensor", d["sensor"], _SENSOR))
    validate.numbers("sensor.densities_ug_rthz", sen["densities_ug_rthz"], min_length=1, lo=0.0)
    validate.positive("sensor.mode_band_halfwidths", sen["mode_band_halfwidths"])
    return Inspection(params_file=files["params_file"], settings_file=files["settings_file"],
                      sensors_file=files["sensors_file"], seeds=tuple(range(first, first + count)),
                      roughness_classes=tuple(classes), duration=dur, sensor=sen,
                      keep_records=validate.choice("keep_records", d["keep_records"], KEEP_RECORDS),
                      source=w)


def items(config: Inspection, *, classes: Sequence[str] | None = None, seeds: Sequence[int] | None = None,
          durations_s: Sequence[float] | None = None, noise_levels: Sequence[float] | None = None,
          methods: Sequence[str] | None = None) -> list[dict]:
    """The fully resolved work items, one per (class, seed), as plain data (picklable, hashable
    as JSON); ``None`` arguments take the configuration's values."""
    from .oma.settings import load_settings
    from .parameters import load, to_dict
    from .sensor import load_sensors
    sensors = load_sensors(config.sensors_file)
    names = list(config.sensor["presets"]) + [config.sensor["density_base"]]
    for n in names:
        if n not in sensors:
            raise ParameterError(f"sensor = {n!r}: unknown preset; known presets are {', '.join(sensors)}")
    settings = load_settings(config.settings_file).to_dict()
    dur = dict(config.duration, **{k: list(v) for k, v in (("durations_s", durations_s), ("noise_levels", noise_levels),
                                                             ("methods", methods)) if v is not None})
    out = []
    for c in (config.roughness_classes if classes is None else classes):
        for s in (config.seeds if seeds is None else seeds):
            params = to_dict(load(config.params_file, {"roughness.iso_class": c, "seed": int(s)}))
            out.append({"roughness_class": c, "seed": int(s), "params": params, "settings": settings,
                        "sensors": {n: sensors[n].to_dict() for n in names}, "duration": dur,
                        "sensor": dict(config.sensor), "keep_records": config.keep_records})
    return out


def analyse_seed(item: dict) -> dict:
    """Simulate one item's record and run the duration and sensor studies on it (module docstring).

    Returns
    -------
    dict
        ``roughness_class``, ``seed``, ``record_duration_s``, ``n_vehicles``, ``duration_rows``
        (:class:`vbi.duration.DurationRow` dicts), ``sensor_rows`` and ``density_rows``
        (:class:`vbi.sensor_study.SensorRow` dicts), ``dynamic_range``
        (:func:`vbi.sensor_study.required_dynamic_range`), ``equivalent_density_ug_rthz``
        (per level, per channel), ``reference`` (frequencies and damping ratios).
    """
    from . import duration, modal, sensor_study, simulation, traffic
    from .montecarlo import single_blas_thread
    from .oma.rest_test import characterise_vehicle
    from .oma.settings import Settings
    from .oma.study import reference_modes
    from .parameters import Parameters
    from .sensor import Sensor

    with single_blas_thread():  # one BLAS thread per process (SSI's SVDs)
        params = Parameters.from_dict(item["params"])
        settings = Settings.from_dict(item["settings"])
        sensors = {n: Sensor.from_dict(n, {k: v for k, v in d.items() if k != "name"})
                   for n, d in item["sensors"].items()}
        rec = seed_record(params, item["keep_records"])
        x, fs, xs = rec.vehicle_acc, float(rec.fs), rec.sensor_x
        labels = {"seed": item["seed"], "roughness_class": item["roughness_class"]}
        ref = reference_modes(params.bridge, xs, settings.n_reference_modes, sign_min_fraction=settings.sign_min_fraction)
        coupled = modal.reference_damping(params, len(ref.labels))
        zeta = [coupled[k + 1][1] for k in range(len(ref.labels))]
        vb = characterise_vehicle(params.instrumented, fs, rec.duration_s, seed=item["seed"], settings=settings)
        _, t_off = traffic.span_times(simulation.default_traffic(params), simulation.road_extent(params)[0],
                                      (0.0, params.bridge.length_m))
        dur = item["duration"]
        drows = duration.identify_prefixes(x, fs, xs, durations_s=dur["durations_s"], settings=settings, reference=ref,
                                           noise_levels=dur["noise_levels"], seed=item["seed"], methods=dur["methods"],
                                           reference_damping=zeta, vehicle=vb, t_off_s=t_off, labels=labels)
        sen = item["sensor"]
        common = dict(settings=settings, reference=ref, seed=item["seed"], vehicle=vb, labels=labels)
        srows = sensor_study.identify_sensors(x, fs, xs, [sensors[n] for n in sen["presets"]], **common)
        family = sensor_study.density_sensors(sensors[sen["density_base"]], sen["densities_ug_rthz"])
        dens = sensor_study.identify_sensors(x, fs, xs, family, **common)
        bands = sensor_study.mode_bands([coupled[k + 1][0] for k in range(len(ref.labels))], zeta,
                                        sen["mode_band_halfwidths"])
        dr = sensor_study.required_dynamic_range(x, fs, bands, resolution_hz=settings.resolution_hz)
        return {"roughness_class": item["roughness_class"], "seed": item["seed"], "record_duration_s": rec.duration_s,
                "n_vehicles": int(len(t_off)), "duration_rows": [r.to_dict() for r in drows],
                "sensor_rows": [r.to_dict() for r in srows], "density_rows": [r.to_dict() for r in dens],
                "dynamic_range": dict(dr, bands_hz=[list(b) for b in bands]),
                "equivalent_density_ug_rthz": sensor_study.equivalent_densities(
                    x, fs, sen["equivalent_levels"], settings.noise_definition),
                "reference": {"labels": list(ref.labels), "frequencies_hz": list(ref.frequencies_hz),
                              "coupled_hz": [coupled[k + 1][0] for k in range(len(ref.labels))],
                              "damping_ratio": zeta}}


def run(work: Sequence[dict], *, jobs: int | None = None, cache: bool = True,
        cache_dir: str | os.PathLike | None = None) -> list[dict]:
    """:func:`analyse_seed` over ``work`` (:func:`items`) by :func:`vbi.montecarlo.map_seeds`
    (process pool, results in order, each cached on disk by item and code digest), silently.

    Parameters
    ----------
    work : sequence of dict
        Items of :func:`items`.
    jobs : int, optional
        Worker processes; default the usable cores; 1 runs in this process.
    cache : bool
        Read and write the result cache.
    cache_dir : path, optional
        Cache root (default :func:`vbi.cache.cache_dir`).
    """
    from .montecarlo import map_seeds
    return map_seeds(analyse_seed, list(work), jobs=jobs, progress=False, cache=cache, cache_dir=cache_dir)


def rows(results: Sequence[dict], kind: str) -> list[dict]:
    """All ``kind`` rows (``"duration_rows"``, ``"sensor_rows"``, ``"density_rows"``) of many seeds."""
    return [r for res in results for r in res[kind]]


def work_digest(work: Sequence[dict]) -> str:
    """A short digest (16 hex digits) of the work items (:func:`items`): which seeds, classes,
    durations, levels, methods and parameters a summary was computed from.  The package's
    code does not enter it: a summary stays readable after an unrelated edit."""
    return hashlib.sha256(json.dumps(list(work), sort_keys=True, default=str).encode()).hexdigest()[:16]


def summary_path(name: str, directory: str | os.PathLike | None = None, key: str = "") -> Path:
    """Where a chapter's summary ``name`` (e.g. ``"07_parking_duration"``) is kept:
    ``<cache_dir()>/summaries/<name>[-<key>].json`` (``key``: e.g. :func:`work_digest`, so a
    small smoke run never replaces the full-size summary)."""
    folder = Path(directory) if directory is not None else cache_dir() / "summaries"
    return folder / (f"{name}-{key}.json" if key else f"{name}.json")


def write_summary(name: str, data: dict, directory: str | os.PathLike | None = None, key: str = "") -> Path:
    """Write a chapter's headline numbers as JSON, atomically (read by the conclusions chapter)."""
    from .csvio import json_text
    return atomic_write(summary_path(name, directory, key), json_text(data) + "\n")


def read_summary(name: str, directory: str | os.PathLike | None = None, key: str = "") -> dict | None:
    """A chapter's summary (:func:`write_summary`), or None if it has not been written."""
    p = summary_path(name, directory, key)
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None
