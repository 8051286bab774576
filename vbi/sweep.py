"""Run a chapter notebook once per point of a parameter grid (``python -m vbi sweep``).

Usage::

    python -m vbi sweep GRID.yaml [--jobs N] [--out DIR] [--dry-run]
                        [--scheduler tcp://HOST:PORT | local] [--force]

The grid file's format and the protocol with the notebook: :mod:`vbi.sweep_grid`
(``pydoc vbi.sweep_grid``).

Output (DIR)
------------
``DIR/notebooks/<point-id>.ipynb``
    the executed notebook of each point (also on failure), in place when its run ends
``DIR/points/<point-id>.csv``
    the table each notebook wrote (moved into place only when the point succeeded)
``DIR/points/<point-id>.json``
    the point's outcome and the digest of its inputs (:func:`vbi.provenance.point_digest`:
    notebook, injected values, base file, vbi code): a rerun skips a point whose stored
    outcome is ok with the same digest and whose table is there (``--force``: rerun all);
    failed points are rerun
``DIR/results.csv``
    all successful points' rows: ``point_id``, one column per grid parameter (lists as
    JSON), then the notebook's columns (a notebook column named like a grid parameter is
    dropped; the grid value is what was injected)
``DIR/sweep.json``
    the grid, the environment (:func:`vbi.provenance.environment`), and per point its
    values, status, skipped, time, error

Every file is written atomically (:mod:`vbi.files`).

A point id is its 3-digit index plus the values of the parameters that vary, e.g.
``004-roughness_class=B_seed=2022``.  Points run in parallel (``--jobs``, default: the
usable cores), each in its own process and kernel, or on a dask cluster (``--scheduler``;
:mod:`vbi.sweep_workers`); with more than one job, BLAS/numba threads are limited to one per
kernel unless the environment already sets them.  Progress
goes to stderr.  A failing point is reported by id; the others still run and are
collected, and the exit status is 1.  A bad grid raises :class:`vbi.errors.InputFileError`
(exit status 2 from the CLI) and nothing is written.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import validate as v
from .files import atomic_write
from .montecarlo import usable_cores  # the default of --jobs
from .provenance import environment, point_digest
# the grid and its points (GRID.yaml), which a sweep runs
from .sweep_grid import Grid, Point, load_grid
from .sweep_workers import THREAD_VARS, check_scheduler, dask_client, n_workers, remove_parts, run_tasks


@dataclass
class PointResult:
    """How one point ran.

    Attributes
    ----------
    point : Point
    ok : bool
        The notebook ran to the end and wrote its results CSV.
    seconds : float
        Wall time of the point, s (NaN if its worker process died).
    error : str
        Why the point failed ("" if ok).
    notebook, csv : str
        Paths of the executed notebook and of the point's results table.
    skipped : bool
        Up to date from an earlier run (same inputs and code digest): not rerun.
    """
    point: Point
    ok: bool
    seconds: float
    error: str = ""
    notebook: str = ""
    csv: str = ""
    skipped: bool = False


@dataclass
class SweepResult:
    """All points of a sweep, in grid order, and where their output went."""
    grid: Grid
    out: Path
    results: list[PointResult] = field(default_factory=list)

    @property
    def failed(self) -> list[PointResult]:
        """The points that did not succeed."""
        return [r for r in self.results if not r.ok]


# --------------------------------------------------------------------------- running
def _tasks(grid: Grid, out: Path, points: list[Point], jobs: int, distributed: bool) -> list[dict]:
    from .cache import cache_dir
    env = {"VBI_CACHE_DIR": str(cache_dir().resolve())}  # every worker uses the same (shared) cache
    tasks = []
    for p in points:
        params = dict(grid.fixed)
        params.update(p.values)
        if grid.base is not None:
            params["params_file"] = str(grid.base)
        params["results_csv"] = str((out / "points" / f"{p.id}.csv").resolve())
        tasks.append({
            "notebook": str(grid.notebook),
            "output": str((out / "notebooks" / f"{p.id}.ipynb").resolve()),
            "cwd": str(grid.notebook.parent),
            "parameters": params,
            "timeout_s": grid.timeout_s,
            "thread_vars": THREAD_VARS if jobs > 1 or distributed else (),
            "env": env,
            "digest": point_digest(grid.notebook, params, base=grid.base),
        })
    return tasks


def _state_path(out: Path, point: Point) -> Path:
    return out / "points" / f"{point.id}.json"


def up_to_date(out: Path, point: Point, digest: str) -> dict | None:
    """The stored outcome of ``point`` if it succeeded with these inputs (``digest``) and its
    table is there, else None (never ran, failed, or its inputs or the code changed)."""
    try:
        state = json.loads(_state_path(out, point).read_text())
    except (OSError, ValueError):
        return None
    ok = isinstance(state, dict) and state.get("ok") is True and state.get("digest") == digest
    return state if ok and (out / "points" / f"{point.id}.csv").is_file() else None


def run(grid: Grid, out: str | os.PathLike | None = None, *, jobs: int | None = None,
        log=None, scheduler: str | None = None, force: bool = False) -> SweepResult:
    """Execute every point of ``grid`` (skipping up-to-date ones) and collect the results table.

    Parameters
    ----------
    grid : Grid
        From :func:`load_grid`.
    out : str or os.PathLike, optional
        Output folder (default ``grid.out``); layout in the module docstring.
    jobs : int, optional
        Points run in parallel, each in a fresh process (default: :func:`vbi.montecarlo.usable_cores`,
        at most the number of points); with ``scheduler="local"`` the number of workers.
    log : file, optional
        Where progress lines go (default ``sys.stderr``).
    scheduler : str, optional
        None: local process pool; ``"local"``: a dask LocalCluster; ``"tcp://HOST:PORT"``: an
        existing dask cluster (:mod:`vbi.sweep_workers`).
    force : bool
        Rerun points that are up to date (:func:`up_to_date`).

    Returns
    -------
    SweepResult
        Every point's outcome; a failing point does not stop the others.
    """
    log = sys.stderr if log is None else log
    out = Path(out) if out is not None else grid.out
    points = grid.points()
    jobs = min(len(points), jobs or usable_cores())
    with dask_client(scheduler, jobs) as client:  # connect before anything is written
        return _run(grid, out, points, jobs, log, client, scheduler, force)


def _run(grid: Grid, out: Path, points: list[Point], jobs: int, log, client, scheduler, force) -> SweepResult:
    (out / "notebooks").mkdir(parents=True, exist_ok=True)
    (out / "points").mkdir(parents=True, exist_ok=True)
    tasks = _tasks(grid, out, points, jobs, scheduler is not None)
    result = SweepResult(grid=grid, out=out)
    n = len(points)
    todo = []
    for i, (p, t) in enumerate(zip(points, tasks)):
        state = None if force else up_to_date(out, p, t["digest"])
        if state is None:
            todo.append(i)
        else:
            result.results.append(PointResult(point=p, ok=True, seconds=float(state.get("seconds") or 0.0),
                                              notebook=t["output"], csv=t["parameters"]["results_csv"],
                                              skipped=True))
    where = f"dask {scheduler} ({n_workers(client)} workers)" if client else f"{jobs} job(s)"
    print(f"vbi sweep: {n} point(s) of {grid.notebook.name}, {n - len(todo)} up to date, {len(todo)} to run "
          f"with {where} -> {out}", file=log, flush=True)

    def report(k: int, done: dict) -> None:
        i = todo[k]
        r = PointResult(point=points[i], ok=not done["error"], seconds=done["seconds"], error=done["error"],
                        notebook=tasks[i]["output"], csv=tasks[i]["parameters"]["results_csv"])
        remove_parts(out / "points", r.point.id)
        atomic_write(_state_path(out, r.point), json.dumps(
            {"id": r.point.id, "ok": r.ok, "digest": tasks[i]["digest"], "error": r.error,
             "seconds": None if r.seconds != r.seconds else round(r.seconds, 3)}, indent=1) + "\n")
        result.results.append(r)
        status = "ok" if r.ok else f"FAILED: {r.error} (see {r.notebook})"
        print(f"vbi sweep: [{len(result.results)}/{n}] {r.point.id} {status} ({r.seconds:.1f} s)",
              file=log, flush=True)

    if todo:
        run_tasks([tasks[i] for i in todo], report, jobs=min(jobs, len(todo)), client=client)
    result.results.sort(key=lambda r: r.point.index)
    _collect(result)
    return result


def _cell(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, (list, tuple, dict)) else value


def _collect(result: SweepResult) -> None:
    """Write results.csv (successful points) and sweep.json (all points)."""
    grid = result.grid
    names = list(grid.grid)
    rows, extra_cols = [], []
    for r in result.results:
        if not r.ok:
            continue
        try:
            with open(r.csv, newline="") as f:
                table = list(csv.DictReader(f))
        except (OSError, csv.Error, UnicodeDecodeError) as exc:
            r.ok, r.error = False, f"cannot read its results_csv ({exc})"
            print(f"vbi sweep: {r.point.id} FAILED: {r.error}", file=sys.stderr)
            continue
        for row in table:
            for c in row:
                if c is not None and c not in names and c != "point_id" and c not in extra_cols:
                    extra_cols.append(c)
            rows.append((r.point, row))
    header = ["point_id", *names, *extra_cols]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for point, row in rows:
        w.writerow([point.id, *(_cell(point.values[n]) for n in names), *(row.get(c, "") for c in extra_cols)])
    atomic_write(result.out / grid.results, buf.getvalue())
    summary = {
        "grid_file": str(grid.path),
        "notebook": str(grid.notebook),
        "base": None if grid.base is None else str(grid.base),
        "fixed": grid.fixed,
        "grid": grid.grid,
        "environment": environment(),
        "points": [{"id": r.point.id, "values": r.point.values, "ok": r.ok, "skipped": r.skipped,
                    "seconds": None if r.seconds != r.seconds else round(r.seconds, 3),
                    "error": r.error, "notebook": r.notebook} for r in result.results],
    }
    atomic_write(result.out / "sweep.json", json.dumps(summary, indent=1, default=str) + "\n")


# --------------------------------------------------------------------------- CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbi sweep``."""
    parser.add_argument("grid", metavar="GRID.yaml", help="grid file (format: see `pydoc vbi.sweep_grid`)")
    parser.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                        help="points run in parallel (default: the usable cores)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder (default: the grid's `out`, else <root>/sweeps/<grid stem>)")
    parser.add_argument("--dry-run", action="store_true", help="validate the grid, list its points, run nothing")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT|local",
                        help="run the points on a dask.distributed cluster (local: a LocalCluster of --jobs "
                             "workers on this machine); default: a local process pool")
    parser.add_argument("--force", action="store_true",
                        help="rerun every point (default: skip points whose stored results match their "
                             "parameters and the code digest)")


def main(args: argparse.Namespace) -> int:
    """``vbi sweep``: run a grid from parsed command-line arguments.

    Returns
    -------
    int
        0 if every point succeeded, 1 if any failed.

    Raises
    ------
    VbiError
        A bad ``--jobs`` or grid (the CLI prints it and exits with status 2).
    """
    if args.jobs is not None:
        v.integer("--jobs", args.jobs, lo=1)
    scheduler = check_scheduler(args.scheduler)
    grid = load_grid(args.grid)
    if args.dry_run:
        for p in grid.points():
            print(p.id, json.dumps(p.values))
        return 0
    res = run(grid, args.out, jobs=args.jobs, scheduler=scheduler, force=args.force)
    ok = len(res.results) - len(res.failed)
    print(f"vbi sweep: {ok}/{len(res.results)} point(s) ok; results in {res.out / grid.results}",
          file=sys.stderr)
    for r in res.failed:
        print(f"vbi sweep: failed point {r.point.id} {json.dumps(r.point.values)}: {r.error}", file=sys.stderr)
    return 1 if res.failed else 0


if __name__ == "__main__":  # python -m vbi.sweep GRID.yaml (the CLI is `python -m vbi sweep`)
    from .errors import VbiError

    _parser = argparse.ArgumentParser(prog="vbi sweep", description=__doc__.splitlines()[0])
    add_arguments(_parser)
    try:
        sys.exit(main(_parser.parse_args()))
    except VbiError as _exc:
        print(f"vbi: error: {_exc}", file=sys.stderr)
        sys.exit(2)
