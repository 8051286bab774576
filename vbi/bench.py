"""Benchmark: the paper's full scenario and the FDD of its record (``python -m vbi bench``).

Reports wall time excluding JIT compilation (the kernel is compiled by a short warm-up
run first), the simulated steps per second, the process's peak resident memory and the
FDD time for all noise levels.  Figures are measured, never asserted in tests.
"""
from __future__ import annotations

import json
import os
import platform
import resource
import sys
import time


def add_arguments(p) -> None:
    p.add_argument("params", nargs="?", default=None, metavar="PARAMS.yaml",
                   help="parameter file (default: parameters/paper.yaml)")
    p.add_argument("--repeat", type=int, default=3, help="timed repetitions of the simulation (best is reported)")
    p.add_argument("--roughness", default="A", help="ISO class for the benchmark run (default A)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run(params_path=None, repeat: int = 3, roughness_class: str = "A") -> dict:
    from . import parameters, simulation
    path = params_path or parameters.default_path()
    params = parameters.load(path, {"roughness.iso_class": roughness_class})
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
    try:
        from . import identify
    except ImportError:
        return out
    fdd = getattr(identify, "benchmark", None)
    if fdd is not None:
        out.update(fdd(rec, params))
    out["peak_rss_mb"] = round(_peak_rss_mb(), 1)
    return out


def main(args) -> int:
    res = run(args.params, args.repeat, args.roughness)
    if args.json:
        json.dump(res, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for k, v in res.items():
            print(f"{k:28s} {v}")
    return 0
