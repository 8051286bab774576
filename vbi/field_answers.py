"""The field questions' answers in numbers, from the per-seed results of :mod:`vbi.inspection`.

Chapters 7 (how long to park), 9 (which sensor) and 11 (conclusions) quote the same headline
figures; they are computed here once from the list of per-seed results that
:func:`vbi.inspection.run` returns (plain dicts), so every chapter glues the same number:

* :func:`shortest_durations` -- per (road class, noise level), the shortest record that finds
  every mode with the required probability (:func:`vbi.duration.shortest_duration`);
* :func:`mode_durations` -- the same per mode, and so which mode sets the duration;
* :func:`equivalent_density` -- the paper's "p %" as ug/sqrt(Hz), mean over seeds;
* :func:`preset_detection` -- detection counts per (sensor preset, class, mode);
* :func:`threshold_densities` -- per (class, mode), the largest density of the grid up to
  which the mode is found with the required probability;
* :func:`dynamic_range_needed` -- per (class, mode), the record's range down to the mode and
  the dynamic range a sensor needs to detect it (``20 log10(max|x| / sqrt(2) / (D* sqrt(B)))``,
  ``D*`` the threshold density, ``B`` the mode's band width; book, chapter 9).

Keys of the returned dicts are tuples; :func:`flat` turns them into ``"A_10"``-style strings
for JSON.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from .duration import shortest_duration, summarise
from .sensor import UG
from .sensor_study import detection_threshold_density


def _classes(results: Sequence[Mapping]) -> list[str]:
    return list(dict.fromkeys(r["roughness_class"] for r in results))


def shortest_durations(results: Sequence[Mapping], *, nominal_durations_s: Sequence[float], modes: Sequence[str],
                       probability: float, method: str = "fdd") -> dict:
    """``{(class, level): {"duration_s", "vehicles", "probabilities"}}`` (None where no duration
    of the grid qualifies); see :func:`vbi.duration.shortest_duration`."""
    summary = summarise([d for r in results for d in r["duration_rows"]], nominal_durations_s=nominal_durations_s)
    out = {}
    for c in _classes(results):
        for p in sorted({d["noise_level"] for d in summary}):
            t = shortest_duration(summary, roughness_class=c, noise_level=p, modes=modes, method=method,
                                  probability=probability)
            at = {d["mode"]: d for d in summary if d["roughness_class"] == c and d["method"] == method
                  and abs(d["noise_level"] - p) < 1e-9 and d["duration_s"] == t}
            out[(c, p)] = None if t is None else {
                "duration_s": t, "vehicles": at[modes[0]]["mean_vehicles"],
                "probabilities": {m: at[m]["probability"] for m in modes}}
    return out


def mode_durations(results: Sequence[Mapping], *, nominal_durations_s: Sequence[float], modes: Sequence[str],
                   probability: float, method: str = "fdd") -> dict:
    """``{(class, level): {mode: T or None}}``: each mode's own shortest duration (the mode alone
    in :func:`vbi.duration.shortest_duration`; None: no duration of the grid qualifies)."""
    summary = summarise([d for r in results for d in r["duration_rows"]], nominal_durations_s=nominal_durations_s)
    return {(c, p): {m: shortest_duration(summary, roughness_class=c, noise_level=p, modes=[m], method=method,
                                          probability=probability) for m in modes}
            for c in _classes(results) for p in sorted({d["noise_level"] for d in summary})}


def limiting_modes(per_mode: Mapping) -> dict:
    """``{(class, level): [modes]}``: the modes of :func:`mode_durations` that need the longest
    record (a mode never found counts as infinitely long); the duration answer is theirs."""
    out = {}
    for key, d in per_mode.items():
        t = {m: math.inf if v is None else v for m, v in d.items()}
        out[key] = [m for m in d if t[m] == max(t.values())]
    return out


def equivalent_density(results: Sequence[Mapping]) -> dict:
    """``{class: array (levels, channels)}``: the "p %" levels' densities, ug/sqrt(Hz), mean over seeds."""
    return {c: np.mean([r["equivalent_density_ug_rthz"] for r in results if r["roughness_class"] == c], axis=0)
            for c in _classes(results)}


def preset_detection(results: Sequence[Mapping], kind: str = "sensor_rows") -> dict:
    """``{(sensor, class, mode): (detected, n)}`` over the seeds (``kind``: ``"sensor_rows"`` or
    ``"density_rows"``)."""
    out: dict = {}
    for r in results:
        for d in r[kind]:
            k, n = out.get((d["sensor"], d["roughness_class"], d["mode"]), (0, 0))
            out[(d["sensor"], d["roughness_class"], d["mode"])] = (k + bool(d["detected"]), n + 1)
    return out


def density_curves(results: Sequence[Mapping]) -> dict:
    """``{(class, mode): (densities, probabilities)}`` of the density family, densities ascending."""
    counts: dict = {}
    for r in results:
        for d in r["density_rows"]:
            k, n = counts.get((d["roughness_class"], d["mode"], d["noise_density_ug_rthz"]), (0, 0))
            counts[(d["roughness_class"], d["mode"], d["noise_density_ug_rthz"])] = (k + bool(d["detected"]), n + 1)
    out: dict = {}
    for (c, m, dens) in sorted(counts, key=lambda key: (key[0], key[1], key[2])):
        k, n = counts[(c, m, dens)]
        ds, ps = out.setdefault((c, m), ([], []))
        ds.append(dens)
        ps.append(k / n)
    return out


def threshold_densities(results: Sequence[Mapping], probability: float) -> dict:
    """``{(class, mode): D*}``, ug/sqrt(Hz) (None: even the smallest density fails)."""
    return {key: detection_threshold_density(ds, ps, probability) for key, (ds, ps) in density_curves(results).items()}


def dynamic_range_needed(results: Sequence[Mapping], thresholds: Mapping) -> dict:
    """Per (class, mode), medians over the seeds of: ``peak_m_s2`` (``max |x|`` over the channels),
    ``band_rms_m_s2`` (the mode's band RMS in its strongest channel), ``range_db`` (the record's
    range from its peak down to the mode, in that channel) and ``needed_db`` (the dynamic range
    over the band that detects the mode: the peak over the noise at the threshold density,
    None without a threshold)."""
    out = {}
    for c in _classes(results):
        res = [r for r in results if r["roughness_class"] == c]
        peak = np.array([max(r["dynamic_range"]["peak_m_s2"]) for r in res])
        for n, m in enumerate(res[0]["reference"]["labels"]):
            f1, f2 = res[0]["dynamic_range"]["bands_hz"][n]
            d_star = thresholds.get((c, m))
            needed = None if d_star is None else float(np.median(
                20 * np.log10(peak / math.sqrt(2) / (d_star * UG * math.sqrt(f2 - f1)))))
            out[(c, m)] = {"peak_m_s2": float(np.median(peak)), "band_hz": (f1, f2),
                           "band_rms_m_s2": float(np.median([max(r["dynamic_range"]["band_rms_m_s2"][n]) for r in res])),
                           "range_db": float(np.median([min(r["dynamic_range"]["required_db"][n]) for r in res])),
                           "needed_db": needed}
    return out


def flat(d: Mapping) -> dict:
    """A dict with tuple keys as one with ``"_"``-joined string keys (levels as per cent)."""
    def part(v: Any) -> str:
        return f"{round(100 * v)}" if isinstance(v, float) and v <= 1 else str(v)
    return {"_".join(part(v) for v in (k if isinstance(k, tuple) else (k,))): val for k, val in d.items()}
