"""Monte Carlo fan-out: one picklable task over many items (seeds), in processes, cached on disk.

:func:`map_seeds` is the study-wide way to run "the same analysis for every seed": it runs a
top-level function over a list of items in a process pool, keeps the order, and stores each
result under ``<cache>/montecarlo/<key>.pkl`` keyed by

* the task's qualified name (``module:qualname``),
* the item's content digest (:func:`item_digest`: dataclasses, dicts, lists, numbers, strings
  and arrays, by value),
* the code digest (:func:`package_digest`: every ``vbi`` source file, and the task's own module
  if it lives outside ``vbi``), so an edit anywhere in the package invalidates old results.

A result is used only if its file unpickles to ``{"key": <the same key>, "result": ...}``;
anything else is recomputed.  Files are written atomically (:func:`vbi.files.atomic_write`), so
parallel runs never see half a result.  Results depend on the item alone (each task draws its
random numbers from the item's seed), hence ``jobs=1`` and ``jobs=2`` give identical lists.

The per-seed study of chapter 6 (:func:`vbi.montecarlo_study.seed_study`) is such a task;
:mod:`vbi.oma.montecarlo_stats` gives the statistics of its rows.
"""
from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import multiprocessing
import os
import pickle
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import __version__, validate
from .cache import cache_dir as _cache_root
from .files import atomic_write

_PACKAGE_DIR = Path(__file__).resolve().parent
SUBDIR = "montecarlo"


# --------------------------------------------------------------------------- keys
def _plain(obj: Any) -> Any:
    """A JSON-able, order-independent image of ``obj`` (arrays by their bytes' SHA-256)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__type__": type(obj).__name__,
                **{f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, dict):
        return {"__dict__": sorted(([_plain(k), _plain(v)] for k, v in obj.items()), key=repr)}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        return {"__array__": f"{a.dtype.str}|{a.shape}|{hashlib.sha256(a.tobytes()).hexdigest()}"}
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise TypeError(f"map_seeds: cannot digest an item part of type {type(obj).__name__} "
                    "(use dataclasses, dicts, lists, numbers, strings or arrays)")


def item_digest(item: Any) -> str:
    """SHA-256 hex digest of an item's content (equal content, equal digest)."""
    return hashlib.sha256(json.dumps(_plain(item), sort_keys=True).encode()).hexdigest()


def package_digest(extra_files: Sequence[str | os.PathLike] = ()) -> str:
    """SHA-256 of every ``vbi/**/*.py`` (path and bytes) and of ``extra_files``."""
    h = hashlib.sha256(__version__.encode())
    files = [(str(p.relative_to(_PACKAGE_DIR)), p) for p in sorted(_PACKAGE_DIR.rglob("*.py"))]
    for label, p in files + [(Path(p).name, Path(p)) for p in extra_files]:
        h.update(f"|{label}|".encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def task_name(task: Callable) -> str:
    """``module:qualname`` of a top-level function (what enters the key)."""
    name = getattr(task, "__qualname__", "")
    if not callable(task) or not name or "<" in name:
        raise TypeError(f"map_seeds: task must be a picklable top-level function, got {task!r}")
    return f"{task.__module__}:{name}"


def _code_digest(task: Callable) -> str:
    mod = inspect.getmodule(task)
    path = getattr(mod, "__file__", None)
    extra = [] if path is None or Path(path).resolve().is_relative_to(_PACKAGE_DIR) else [Path(path).resolve()]
    return package_digest(extra)


def result_key(task: Callable, item: Any, code: str | None = None) -> str:
    """Cache key of ``task(item)``: task name, item digest, code digest."""
    code = _code_digest(task) if code is None else code
    return hashlib.sha256(f"{task_name(task)}|{item_digest(item)}|{code}".encode()).hexdigest()


# --------------------------------------------------------------------------- store
def _load(path: Path, key: str) -> tuple[bool, Any]:
    try:
        with open(path, "rb") as f:
            d = pickle.load(f)
    except FileNotFoundError:
        return False, None
    except Exception:  # truncated or foreign file: recompute
        return False, None
    if isinstance(d, dict) and d.get("key") == key and "result" in d:
        return True, d["result"]
    return False, None


def _store(path: Path, key: str, result: Any) -> None:
    atomic_write(path, pickle.dumps({"key": key, "result": result}, protocol=pickle.HIGHEST_PROTOCOL))


def _lookup(task: Callable, items: list, cache: bool, folder: Path) -> tuple[list, list, list[int]]:
    """Keys, the cached results (None where missing) and the indices still to compute."""
    code = _code_digest(task) if cache else ""
    keys = [result_key(task, it, code) for it in items] if cache else [None] * len(items)
    results: list = [None] * len(items)
    todo = []
    for i, k in enumerate(keys):
        hit, value = _load(folder / f"{k}.pkl", k) if cache else (False, None)
        if hit:
            results[i] = value
        else:
            todo.append(i)
    return keys, results, todo


def pending(task: Callable, items: Sequence[Any], *, cache_dir: str | os.PathLike | None = None) -> list[int]:
    """Indices of the ``items`` whose ``task`` result is not in the cache (what
    :func:`map_seeds` would compute)."""
    return _lookup(task, list(items), True, _cache_root(cache_dir) / SUBDIR)[2]


def usable_cores() -> int:
    """Cores this process may run on (``os.sched_getaffinity``; else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover
        return max(1, os.cpu_count() or 1)


def single_blas_thread():
    """A context in which every BLAS library of the process runs one thread.

    numpy and scipy each bring their own OpenBLAS; ``threadpoolctl`` limits only the libraries
    already loaded, so ``scipy.linalg`` is imported first.  The study's matrices are small
    (SSI's Toeplitz is 120 x 120): a multithreaded SVD of it costs ~25 times the CPU of a
    single-threaded one, and workers running side by side would oversubscribe the cores.
    """
    import contextlib
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS before the limit)
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover
        return contextlib.nullcontext()
    return threadpool_limits(1)


def retain_freed_memory() -> bool:
    """Let this process's heap keep the memory it frees (glibc's ``mallopt``); True if done.

    glibc serves a block above its mmap threshold (128 kB, adapting up to 32 MB) from a fresh
    mapping and unmaps it on free, so every 17 MB copy of a record or 33 MB of segment spectra
    that a seed's analysis allocates faults its pages in again, each zeroed by the kernel:
    ~20,000 faults and 0.3-0.5 s of system time per seed of chapter 6, and memory traffic the
    other worker contends for.  With the mmap and trim thresholds raised the heap keeps its
    peak (~60 MB more per worker) and reuses it.  For pool workers, which live for one map.
    """
    if not sys.platform.startswith("linux"):
        return False
    import ctypes
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover  (not glibc)
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(mallopt(m_mmap_threshold, 1 << 30) and mallopt(m_trim_threshold, (1 << 31) - 1))


def _init_worker() -> None:
    """One BLAS thread per worker (:func:`single_blas_thread`): the pool itself uses the cores;
    freed memory kept for the next task (:func:`retain_freed_memory`)."""
    single_blas_thread().__enter__()
    retain_freed_memory()


def progress_bar_class():
    """``tqdm.auto.tqdm`` imported with its warnings silenced.

    In a notebook kernel without ipywidgets the import of ``tqdm.auto`` warns on stderr
    (``TqdmWarning: IProgress not found``), and the book build fails on any stderr output;
    the warning says nothing about the run, so it is dropped here, where every study imports
    the bar.
    """
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tqdm.auto import tqdm
    return tqdm


def map_seeds(task: Callable[[Any], Any], items: Sequence[Any], *, jobs: int | None = None, progress: bool = True,
              cache: bool = True, cache_dir: str | os.PathLike | None = None) -> list:
    """``[task(item) for item in items]`` in a process pool, each result cached on disk.

    Parameters
    ----------
    task : callable
        A picklable top-level function of one item; its result must be picklable.  It must
        draw every random number from the item (e.g. its seed), so results are reproducible.
    items : sequence
        The items (dataclasses, dicts, lists, numbers, strings, arrays: see :func:`item_digest`).
    jobs : int, optional
        Worker processes; default :func:`usable_cores`.  ``1`` runs in this process.
    progress : bool
        A tqdm bar (stderr) over the items; cached items count as done at once.
    cache : bool
        Read and write the result cache; False: compute everything, store nothing.
    cache_dir : path, optional
        Root of the cache (default :func:`vbi.cache.cache_dir`); results go to ``<root>/montecarlo``.

    Returns
    -------
    list
        The results, in the order of ``items``.

    Notes
    -----
    The pool forks (Linux) so the workers inherit the imported package; each worker, and this
    process while it runs the tasks itself, is limited to one BLAS thread
    (:func:`single_blas_thread`).  Keys: module docstring.
    """
    items = list(items)
    jobs = usable_cores() if jobs is None else validate.integer("jobs", jobs, lo=1)
    folder = _cache_root(cache_dir) / SUBDIR
    keys, results, todo = _lookup(task, items, cache, folder)
    tqdm = progress_bar_class()
    bar = tqdm(total=len(items), initial=len(items) - len(todo), disable=not progress, desc=task.__name__)

    def done(i: int, value: Any) -> None:
        results[i] = value
        if cache:
            _store(folder / f"{keys[i]}.pkl", keys[i], value)
        bar.update(1)

    try:
        if jobs == 1 or len(todo) <= 1:
            with single_blas_thread():
                for i in todo:
                    done(i, task(items[i]))
        else:
            ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else None)
            with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx,
                                     initializer=_init_worker) as pool:
                futures = {pool.submit(task, items[i]): i for i in todo}
                for fut in as_completed(futures):  # each result is stored as soon as it exists
                    done(futures[fut], fut.result())
    finally:
        bar.close()
    return results
