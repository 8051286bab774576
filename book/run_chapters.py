"""Execute the book's chapters into the jupyter cache before ``jupyter-book build`` reads them.

``make book`` runs ``python book/run_chapters.py`` first.  Jupyter Book (``execute_notebooks:
cache``) executes each notebook in turn while it reads the sources, so a chapter that runs on
one core leaves the other idle.  This script executes the chapters in the phases of
``book/schedule.yml`` (several single-core chapters side by side), exactly as myst-nb's cache
client does (same executor, working directory, timeout and error policy), and stores each
executed notebook in the jupyter cache under the hash of its code cells; the build then finds
every chapter there ("Using cached notebook") and only renders.  A chapter already in the
cache is not executed again.

Usage: ``python book/run_chapters.py [--book DIR] [--schedule FILE] [--cache DIR]``.
Exit status 0 when every scheduled chapter is in the cache afterwards, 1 when one failed (its
traceback on stderr; the build would fail on it too), 2 for a bad schedule.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


class ScheduleError(Exception):
    """A schedule file that cannot be used (the message names the file and the entry)."""


def load_schedule(path: Path, book: Path) -> list[tuple[int, list[Path]]]:
    """The phases of a schedule file as ``(jobs, notebook paths)``, checked."""
    import yaml
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ScheduleError(f"{path}: cannot read the schedule ({exc})") from None
    phases = data.get("phases") if isinstance(data, dict) else None
    if not isinstance(phases, list) or not phases:
        raise ScheduleError(f"{path}: 'phases' must be a non-empty list of {{jobs, notebooks}}")
    out, seen = [], set()
    for i, ph in enumerate(phases):
        where = f"{path}: phases[{i}]"
        if not isinstance(ph, dict) or set(ph) != {"jobs", "notebooks"}:
            raise ScheduleError(f"{where} must have exactly the keys 'jobs' and 'notebooks'")
        jobs, names = ph["jobs"], ph["notebooks"]
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise ScheduleError(f"{where}.jobs = {jobs!r}: must be an integer >= 1")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ScheduleError(f"{where}.notebooks must be a list of notebook names")
        paths = []
        for n in names:
            p = book / (n if n.endswith(".ipynb") else n + ".ipynb")
            if not p.is_file():
                raise ScheduleError(f"{where}.notebooks: {n!r} is not a notebook in {book}")
            if p in seen:
                raise ScheduleError(f"{where}.notebooks: {n!r} is listed twice")
            seen.add(p)
            paths.append(p)
        out.append((jobs, paths))
    return out


def _execute(path: str, timeout: int, allow_errors: bool) -> tuple[str, float, str | None]:
    """Execute one notebook as myst-nb does; return its JSON, the seconds and the traceback."""
    import nbformat
    from jupyter_cache.executors.utils import single_nb_execution
    nb = nbformat.read(path, as_version=4)
    res = single_nb_execution(nb, cwd=str(Path(path).parent), timeout=timeout, allow_errors=allow_errors,
                              meta_override=True)
    return nbformat.writes(res.nb), res.time, (res.exc_string or repr(res.err)) if res.err else None


def _book_execution_config(book: Path) -> tuple[Path, int, bool]:
    """Cache directory, timeout (s) and allow_errors of the book's ``_config.yml``."""
    import yaml
    cfg = yaml.safe_load((book / "_config.yml").read_text()) or {}
    ex = cfg.get("execute") or {}
    cache = ex.get("cache") or ""
    return (Path(cache) if cache else book / "_build" / ".jupyter_cache",
            int(ex.get("timeout", 30)), bool(ex.get("allow_errors", False)))


def run(book: Path = HERE, schedule: Path | None = None, cache_dir: Path | None = None) -> int:
    """Execute the scheduled chapters missing from the cache; return the exit status."""
    import nbformat
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn
    from jupyter_cache.cache.db import NbProjectRecord
    from vbi.montecarlo import usable_cores

    phases = load_schedule(schedule or book / "schedule.yml", book)
    default_cache, timeout, allow_errors = _book_execution_config(book)
    cache = get_cache(str(cache_dir or default_cache))
    cores = usable_cores()
    failed, t_all = [], time.perf_counter()
    for jobs, paths in phases:
        todo = []
        for p in paths:
            try:
                cache.match_cache_notebook(nbformat.read(p, as_version=4))
            except KeyError:
                todo.append(p)
        if not todo:
            continue
        jobs = max(1, min(jobs, cores, len(todo)))
        print(f"run_chapters: {len(todo)} chapter(s), {jobs} at a time: {', '.join(p.stem for p in todo)}",
              flush=True)
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=ctx) as pool:
            futures = {pool.submit(_execute, str(p), timeout, allow_errors): p for p in todo}
            for fut in concurrent.futures.as_completed(futures):
                p = futures[fut]
                try:
                    text, seconds, err = fut.result()
                except Exception as exc:  # the worker itself died (not a cell error)
                    text, seconds, err = "", 0.0, f"{type(exc).__name__}: {exc}"
                if err is not None:
                    failed.append(p.stem)
                    print(f"run_chapters: {p.stem} failed after {seconds:.0f} s:\n{err}", file=sys.stderr, flush=True)
                    continue
                # as myst_nb.core.execute.cache.NotebookClientCache.start_client
                record = cache.add_nb_to_project(str(p))
                NbProjectRecord.remove_tracebacks([record.pk], cache.db)
                cache.cache_notebook_bundle(CacheBundleIn(nbformat.reads(text, as_version=4), record.uri,
                                                          data={"execution_seconds": seconds}),
                                            check_validity=False, overwrite=True)
                print(f"run_chapters: {p.stem} executed in {seconds:.1f} s", flush=True)
    tail = f"; failed: {', '.join(failed)}" if failed else ""
    print(f"run_chapters: done in {time.perf_counter() - t_all:.0f} s{tail}", flush=True)
    return 1 if failed else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="run_chapters", description=__doc__.split("\n\n")[0])
    ap.add_argument("--book", type=Path, default=HERE, help="the book's directory (default: this file's)")
    ap.add_argument("--schedule", type=Path, default=None, help="schedule file (default: BOOK/schedule.yml)")
    ap.add_argument("--cache", type=Path, default=None,
                    help="jupyter cache directory (default: _config.yml's execute.cache or BOOK/_build/.jupyter_cache)")
    a = ap.parse_args(argv)
    try:
        return run(a.book.resolve(), a.schedule, a.cache)
    except ScheduleError as exc:
        print(f"run_chapters: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
