"""Benchmark: the paper's full scenario and the FDD of its record (``python -m vbi bench``).

Reports wall time excluding JIT compilation (the kernel is compiled by a short warm-up
run first), the simulated steps per second, the process's peak resident memory, the
FDD time for all noise levels, and the Monte Carlo throughput: paper runs with their whole
identification (:func:`vbi.montecarlo_study.seed_study`: 7 levels x 2 definitions x FDD, EFDD,
SSI) per minute over the usable cores, in a fresh process (cold: imports and the kernel's
load from numba's cache included) and in this one (warm).  Figures are measured, never
asserted in tests.
"""
from __future__ import annotations

import json
import os
import platform
import resource
import sys
import tempfile
import time

import numpy as np


def add_arguments(p) -> None:
    """Arguments of ``python -m vbi bench``."""
    p.add_argument("params", nargs="?", default=None, metavar="PARAMS.yaml",
                   help="parameter file (default: parameters/paper.yaml)")
    p.add_argument("--repeat", type=int, default=3, help="timed repetitions of the simulation (best is reported)")
    p.add_argument("--roughness", default="A", help="ISO class for the benchmark run (default A)")
    p.add_argument("--mc-seeds", type=int, default=4, metavar="N",
                   help="paper runs of the Monte Carlo throughput figures, cold and warm (default 4; 0: skip)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run(params_path=None, repeat: int = 3, roughness_class: str = "A", mc_seeds: int = 4) -> dict:
    """Figures of the benchmark (see the module docstring) as a flat dict."""
    from . import parameters, simulation
    from .oma.settings import load_settings
    path = params_path or parameters.default_path()
    params = parameters.load(path, {"roughness.iso_class": roughness_class})
    settings = load_settings()  # read before the long part: a bad file fails at once
    out = {"python": platform.python_version(), "machine": platform.machine(),
           "cpus": os.cpu_count(), "rss_after_import_mb": round(_peak_rss_mb(), 1)}
    t = time.perf_counter()
    short = parameters.override(params, integration__duration_s=1.0)
    simulation.simulate(short)
    out["warmup_incl_jit_s"] = round(time.perf_counter() - t, 3)
    traffic = simulation.default_traffic(params)
    profile = simulation.default_profile(params)
    best = float("inf")
    rec = None
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        rec = simulation.simulate(params, traffic, profile)
        best = min(best, time.perf_counter() - t)
    steps = rec.n_samples - 1
    out.update({"vehicles": len(traffic), "duration_s": round(rec.duration_s, 2), "steps": steps,
                "n_elements": params.bridge.n_elements, "simulate_s": round(best, 3),
                "us_per_step": round(best / steps * 1e6, 3),
                "peak_rss_mb_after_simulate": round(_peak_rss_mb(), 1)})
    out.update(identification_timings(rec, settings, repeat))
    if mc_seeds > 0:
        out.update(montecarlo_throughput(path, mc_seeds, roughness_class))
    out["peak_rss_mb"] = round(_peak_rss_mb(), 1)
    return out


_MC_SCRIPT = """
import sys, time
t = time.perf_counter()
from vbi import montecarlo_study as ms, parameters
from vbi.oma.settings import load_settings
n, path, cls = int(sys.argv[1]), sys.argv[2], sys.argv[3]
cs = ms.cases(ms.load_study(), parameters.load(path), load_settings(), seeds=range(90001, 90001 + n), classes=(cls,))
ms.map_seeds(ms.seed_study, cs, progress=False, cache=False)
print(time.perf_counter() - t)
"""


def montecarlo_throughput(params_path, n: int = 4, roughness_class: str = "A") -> dict:
    """Paper runs with their identification per minute (:func:`vbi.montecarlo_study.seed_study`
    through :func:`vbi.montecarlo.map_seeds` on the usable cores, results not cached).

    Parameters
    ----------
    params_path : path
        The parameter file.
    n : int
        Runs per measurement (seeds 90001.., not the study's).
    roughness_class : str
        ISO class.

    Returns
    -------
    dict
        ``mc_jobs``; ``mc_cold_runs_per_min``: a fresh ``python`` process, its imports
        included; ``mc_warm_runs_per_min``: in this process (package imported, kernel compiled);
        ``mc_study_runs_per_min``: ``n / 2`` seeds of every class of the study
        (``mc_study_classes``) as chapter 6 runs them (:func:`vbi.montecarlo_study.run_groups`:
        a seed's classes share two simulations and their transforms), in this process.
    """
    import subprocess
    from . import montecarlo_study as ms, parameters
    from .montecarlo import usable_cores
    from .oma.settings import load_settings
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", _MC_SCRIPT, str(n), str(params_path), roughness_class], check=True,
                   stdout=subprocess.DEVNULL)
    cold = time.perf_counter() - t
    cs = ms.cases(ms.load_study(), parameters.load(params_path), load_settings(), seeds=range(90101, 90101 + n),
                  classes=(roughness_class,))
    t = time.perf_counter()
    ms.map_seeds(ms.seed_study, cs, progress=False, cache=False)
    warm = time.perf_counter() - t
    # as chapter 6 runs: every class of each seed, two simulations per seed (vbi.superposition)
    spec = ms.load_study()
    cs = ms.cases(spec, parameters.load(params_path), load_settings(), seeds=range(90201, 90201 + max(1, n // 2)))
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        ms.run_groups([cs], progress=False, cache_dir=d)
        study = time.perf_counter() - t
    return {"mc_jobs": usable_cores(), "mc_runs": n, "mc_cold_runs_per_min": round(60.0 * n / cold, 1),
            "mc_warm_runs_per_min": round(60.0 * n / warm, 1), "mc_study_runs": len(cs),
            "mc_study_classes": "".join(spec.classes), "mc_study_runs_per_min": round(60.0 * len(cs) / study, 1)}


def identification_timings(record, settings, repeat: int = 3) -> dict:
    """Timings of the identification of a record at the settings' noise levels, s (best of ``repeat``).

    Parameters
    ----------
    record : vbi.record.Record
        The record identified (its ``vehicle_acc`` channels).
    settings : vbi.oma.settings.Settings
        Identification settings.
    repeat : int
        Timed repetitions.

    Returns
    -------
    dict
        ``fdd_all_levels_s``: FDD alone (PSD matrix and SVD) of every noisy copy;
        ``identify_all_levels_s``: the whole :func:`vbi.oma.study.identify_record` (noise,
        FDD, detection, rest test); and the record's size.
    """
    from .oma.fdd import fdd
    from .oma.noise import add_noise
    from .oma.study import identify_record
    acc = np.asarray(record.vehicle_acc, dtype=float)
    fs = float(record.fs)
    noisy = [add_noise(acc, p, seed=int(record.seed), definition=settings.noise_definition) if p > 0 else acc
             for p in settings.noise_levels]
    best_fdd = best_all = float("inf")
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        for y in noisy:
            fdd(y, fs, **settings.fdd_options())
        best_fdd = min(best_fdd, time.perf_counter() - t)
        t = time.perf_counter()
        identify_record(record, settings=settings)
        best_all = min(best_all, time.perf_counter() - t)
    return {"fdd_samples": int(acc.shape[0]), "fdd_channels": int(acc.shape[1]),
            "fdd_noise_levels": len(settings.noise_levels), "fdd_all_levels_s": round(best_fdd, 3),
            "identify_all_levels_s": round(best_all, 3)}


def main(args) -> int:
    """``python -m vbi bench``: print the figures (as JSON with ``--json``)."""
    res = run(args.params, args.repeat, args.roughness, args.mc_seeds)
    if args.json:
        json.dump(res, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for k, v in res.items():
            print(f"{k:28s} {v}")
    return 0
