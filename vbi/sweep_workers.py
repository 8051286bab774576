"""Where a sweep's points run: one process, a local process pool, or a ``dask.distributed`` cluster.

:func:`execute_point` runs one point (papermill) and is what every backend calls, in a worker
process.  The notebook writes its table to a private temporary name (``.<id>.<random>.part``
in the points folder) that is renamed to ``<id>.csv`` only when the run succeeded, so a
worker killed in the middle of a point leaves no table that could pass for the point's, and
a retry elsewhere cannot mix with it.

Backends (:func:`run_tasks`):

``scheduler=None``
    ``jobs == 1``: in this process; else a ``spawn`` process pool of ``jobs`` workers.
``scheduler="local"``
    a ``distributed.LocalCluster`` on 127.0.0.1 (``jobs`` worker processes, one thread each).
``scheduler="tcp://HOST:PORT"``
    an existing cluster.  Its workers must import the same ``vbi`` (same code digest) and see
    the sweep's folders and the simulation cache under the same paths (a shared file system);
    ``VBI_CACHE_DIR`` is passed to them with each point.  The scheduler retries a point whose
    worker died (``distributed.scheduler.allowed-failures``, default 3) on another worker.
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import secrets
import time
from pathlib import Path
from typing import Callable, Sequence

from .errors import InputFileError, ParameterError
from .files import atomic_path

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def execute_point(task: dict) -> dict:
    """Run one point (in a worker process): papermill, then move the table into place.

    ``task`` holds ``notebook``, ``output`` (executed notebook), ``cwd``, ``parameters``
    (``results_csv`` the final table path), ``timeout_s``, ``thread_vars`` and ``env``
    (variables set for the kernel, e.g. ``VBI_CACHE_DIR``).  Returns ``{"error", "seconds",
    "worker"}``; ``error`` is "" on success.
    """
    import papermill
    from papermill.exceptions import PapermillExecutionError

    for var in task.get("thread_vars", ()):
        os.environ.setdefault(var, "1")
    os.environ.update(task.get("env", {}))
    t0 = time.perf_counter()
    final = Path(task["parameters"]["results_csv"])
    final.unlink(missing_ok=True)  # a stale table must not pass for this run's
    part = final.with_name(f".{final.stem}.{secrets.token_hex(4)}.part")
    parameters = dict(task["parameters"], results_csv=str(part))
    error = ""
    engine_kwargs = {} if task["timeout_s"] is None else {"execution_timeout": task["timeout_s"]}
    try:
        # the executed notebook appears when the run ends (failed runs too: it shows the error)
        with atomic_path(task["output"], missing_ok=True) as tmp:
            try:
                papermill.execute_notebook(task["notebook"], str(tmp), parameters=parameters,
                                           cwd=task["cwd"], progress_bar=False, log_output=False,
                                           **engine_kwargs)
                if not part.is_file():
                    error = "the notebook ran but did not write results_csv"
            except PapermillExecutionError as exc:
                error = f"{exc.ename}: {exc.evalue} (cell [{exc.exec_count}])"
            except Exception as exc:  # kernel death, timeouts, I/O: report, do not stop the sweep
                error = f"{type(exc).__name__}: {exc}".strip()
    except InputFileError as exc:  # the executed notebook could not be stored
        error = error or str(exc)
    if error:
        part.unlink(missing_ok=True)
    else:
        os.replace(part, final)
    return {"error": error, "seconds": time.perf_counter() - t0, "worker": os.getpid()}


def remove_parts(points_dir: Path, point_id: str) -> None:
    """Remove tables left by killed attempts of ``point_id``."""
    for p in points_dir.glob(f".{point_id}.*.part"):
        p.unlink(missing_ok=True)


def _died(exc: BaseException) -> dict:
    return {"error": f"{type(exc).__name__}: {exc}", "seconds": float("nan"), "worker": None}


def run_tasks(tasks: Sequence[dict], report: Callable[[int, dict], None], *, jobs: int, client=None) -> None:
    """Run ``tasks`` (module docstring) and call ``report(index, outcome)`` as each ends: on the
    dask ``client`` (:func:`dask_client`) if given, else in this process or a process pool."""
    if client is not None:
        return _run_dask(tasks, report, client)
    if jobs == 1:
        for i, task in enumerate(tasks):
            report(i, execute_point(task))
        return None
    ctx = multiprocessing.get_context("spawn")  # fresh interpreters, no inherited threads or zmq state
    with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        futures = {pool.submit(execute_point, t): i for i, t in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            try:
                done = fut.result()
            except Exception as exc:  # the worker process itself died
                done = _died(exc)
            report(futures[fut], done)
    return None


def check_scheduler(value: str | None) -> str | None:
    """``None``, ``"local"`` or a ``tcp://HOST:PORT`` (also ``tls://``) address."""
    import re
    if value is None or value == "local":
        return value
    if not re.fullmatch(r"(tcp|tls|ucx|inproc)://[^\s/:]+(:[0-9]{1,5})?/?", value):
        raise ParameterError(f"--scheduler = {value!r}: must be local or a dask scheduler address tcp://HOST:PORT")
    return value


@contextlib.contextmanager
def dask_client(scheduler: str | None, jobs: int, timeout_s: float = 5.0):
    """A ``distributed.Client`` for ``scheduler`` (None: yields None): ``"local"`` starts a
    LocalCluster of ``jobs`` single-thread worker processes on 127.0.0.1, closed afterwards."""
    if scheduler is None:
        yield None
        return
    from distributed import Client, LocalCluster
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=f"{timeout_s:g}s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError(f"--scheduler = {scheduler}: cannot connect ({exc}); must be the address of a "
                                 "running dask scheduler") from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def n_workers(client) -> int:
    """Number of workers the client's scheduler has now."""
    return len(client.scheduler_info().get("workers", {}))


def _run_dask(tasks, report, client) -> None:
    from distributed import as_completed
    futures = {}
    for i, t in enumerate(tasks):
        key = f"vbi-point-{Path(t['output']).stem}-{secrets.token_hex(4)}"
        futures[client.submit(execute_point, t, key=key, pure=False)] = i
    for fut in as_completed(list(futures)):
        try:
            done = fut.result()
        except Exception as exc:  # KilledWorker after the allowed retries, or lost futures
            done = _died(exc)
        report(futures[fut], done)
