"""On-disk cache of simulation records, so the book's chapters simulate each case once.

An entry is keyed by a SHA-256 (:func:`cache_key`) of

* the full parameter set (:func:`vbi.parameters.digest`),
* the vbi version (``vbi.__version__``),
* the source code of :mod:`vbi.simulation` and of every ``vbi`` module it imports,
  directly or not (so editing the model invalidates old records even without a version
  bump; editing e.g. the identification code does not),
* the content of an explicit ``traffic`` / ``profile`` (their arrays, not their identity),
* ``duration_s`` when given,
* ``channels`` when only the parked vehicles' channels are kept (:func:`vehicle_channels`).

Folder layout (``<dir>`` from :func:`cache_dir`)::

    <dir>/<key>.npz    the Record (RUN.npz, see vbi.record)
    <dir>/<key>.json   sidecar: key, version, code digest, parameter set, SHA-256 of the .npz
    <dir>/<key>.lock   advisory lock (POSIX) serialising processes that want the same key

The cache is bounded: after every write, least recently used entries (a hit refreshes the
sidecar's modification time) are removed until the folder holds at most
:func:`max_size_bytes` (default :data:`DEFAULT_MAX_SIZE`, 2 GB; ``$VBI_CACHE_MAX_SIZE``, e.g.
``500M`` or ``0`` for no limit).  ``vbi cache info`` and ``vbi cache prune [--max-size SIZE]``
(:func:`info`, :func:`prune`) do the same by hand.  An entry another process holds the lock
of is never removed.

An entry is used only if the sidecar parses, names the same key/version/code digest, the
.npz bytes hash to the sidecar's SHA-256 and :meth:`vbi.record.Record.load` accepts the
file.  Anything else (corrupt, truncated, stale) is removed and recomputed.  Both files are
written to temporaries and renamed into place (:mod:`vbi.files`), the .npz first, under the
key's lock, so parallel papermill runs (``vbi sweep``, ``make -j``) neither corrupt an entry
nor simulate the same case twice.
"""
from __future__ import annotations

import ast
import contextlib
import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import __version__
from .errors import InputFileError, ParameterError
from .files import atomic_write
from .parameters import Parameters, digest, to_dict
from .record import Record

try:  # POSIX advisory locks; elsewhere entries are still written atomically
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None

ENV_VAR = "VBI_CACHE_DIR"
SIZE_ENV_VAR = "VBI_CACHE_MAX_SIZE"
#: Default cap of the cache folder, bytes (one full book build is ~0.5 GB).
DEFAULT_MAX_SIZE = 2 * 10**9
_UNITS = {"": 1, "B": 1, "K": 10**3, "KB": 10**3, "M": 10**6, "MB": 10**6, "G": 10**9, "GB": 10**9,
          "T": 10**12, "TB": 10**12, "KIB": 2**10, "MIB": 2**20, "GIB": 2**30, "TIB": 2**40}
_PACKAGE_DIR = Path(__file__).resolve().parent
_CHUNK = 1 << 20


# --------------------------------------------------------------------------- location
def cache_dir(cache_dir: str | os.PathLike | None = None) -> Path:
    """The cache folder: ``cache_dir``, else ``$VBI_CACHE_DIR``, else ``<repo>/.cache/vbi``
    for a source checkout (the folder holding ``pyproject.toml`` next to ``vbi/``), else
    ``$XDG_CACHE_HOME/vbi`` (default ``~/.cache/vbi``).  It is not created here."""
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    repo = _PACKAGE_DIR.parent
    if (repo / "pyproject.toml").is_file() and os.access(repo, os.W_OK):
        return repo / ".cache" / "vbi"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "vbi"


# --------------------------------------------------------------------------- key
def content_digest(obj: Any) -> str | None:
    """SHA-256 of the arrays of a dataclass such as ``Traffic`` or ``Profile`` (None -> None).

    Field names, dtypes, shapes and bytes enter the hash, so equal content gives equal
    digests whatever object holds it.
    """
    if obj is None:
        return None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        items = [(f.name, getattr(obj, f.name)) for f in dataclasses.fields(obj)]
    elif isinstance(obj, dict):
        items = sorted(obj.items())
    else:
        raise TypeError(f"cannot hash {type(obj).__name__}: expected a dataclass of arrays")
    h = hashlib.sha256(type(obj).__name__.encode())
    for name, value in items:
        a = np.asarray(value)
        if a.dtype == object:
            a = a.astype(str)
        a = np.ascontiguousarray(a)
        h.update(f"|{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


_IMPORTS: dict[tuple, frozenset] = {}   # (path, mtime_ns, size) -> its vbi imports


def _imported_vbi_modules(path: Path) -> set[str]:
    """Names of the vbi modules ``path`` imports (static: ``from .x import``, ``import vbi.x``).

    Remembered per file version (path, modification time, size): parsing the package took
    0.3 s of every :func:`cached_simulate` call."""
    try:
        st = path.stat()
    except OSError:
        return set()
    version = (str(path), st.st_mtime_ns, st.st_size)
    if version not in _IMPORTS:
        _IMPORTS[version] = frozenset(_parse_imports(path))
    return set(_IMPORTS[version])


def _parse_imports(path: Path) -> set[str]:
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (OSError, SyntaxError):
        return set()
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                if node.module:
                    names.add(node.module.split(".")[0])
                else:
                    names.update(a.name for a in node.names)
            elif node.level == 0 and node.module and node.module.split(".")[0] == "vbi":
                parts = node.module.split(".")
                if len(parts) > 1:
                    names.add(parts[1])
                else:
                    names.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "vbi" and len(parts) > 1:
                    names.add(parts[1])
    return names


def code_digest(root_module: str = "simulation", package_dir: Path = _PACKAGE_DIR) -> str:
    """SHA-256 of ``vbi/<root_module>.py`` and of every vbi module it imports, transitively
    (plus ``__init__.py``).  Missing modules simply do not contribute."""
    seen: set[str] = set()
    todo = [root_module, "__init__"]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = package_dir / f"{name}.py"
        if not path.is_file():
            sub = package_dir / name / "__init__.py"
            if not sub.is_file():
                continue
            path = sub
        todo.extend(_imported_vbi_modules(path) - seen)
    h = hashlib.sha256()
    for name in sorted(seen):
        for path in (package_dir / f"{name}.py", package_dir / name / "__init__.py"):
            if path.is_file():
                h.update(f"|{name}|".encode())
                h.update(path.read_bytes())
    return h.hexdigest()


#: What an entry keeps (:func:`cached_simulate`): the whole record, or only the parked
#: vehicles' channels (a third of the size: what the identification chapters read).
CHANNELS = ("all", "vehicle")


def cache_key(params: Parameters, traffic=None, profile=None, *, duration_s: float | None = None,
              code: str | None = None, channels: str = "all") -> str:
    """The SHA-256 hex key of one simulation (see the module docstring for what enters it).

    ``code`` is :func:`code_digest` (computed when None); pass it to keep one value for a
    whole operation while the sources may be edited.  ``channels`` (:data:`CHANNELS`) enters
    the key unless it is ``"all"`` (so the keys of whole records are those of earlier versions).
    """
    extra = {
        "vbi_version": __version__,
        "code": code_digest() if code is None else code,
        "traffic": content_digest(traffic),
        "profile": content_digest(profile),
        "duration_s": duration_s,
    }
    if channels != "all":
        extra["channels"] = channels
    return digest(params, extra)


def vehicle_channels(record: Record) -> Record:
    """The record with only the parked vehicles' channels: the bridge channels become empty
    (``samples x 0``, no positions) and the drive-by channels are dropped."""
    ns = record.vehicle_acc.shape[0]
    return dataclasses.replace(record, bridge_acc=np.zeros((ns, 0)), bridge_disp=np.zeros((ns, 0)),
                               bridge_x=np.zeros(0), driveby_acc=None, driveby_x=None)


def cache_path(params: Parameters, traffic=None, profile=None, *, duration_s: float | None = None,
               cache_dir: str | os.PathLike | None = None) -> Path:
    """Path of the cached RUN.npz for this simulation (it may not exist yet)."""
    return _dir(cache_dir) / f"{cache_key(params, traffic, profile, duration_s=duration_s)}.npz"


def _dir(d) -> Path:
    return cache_dir(d)


# --------------------------------------------------------------------------- entries
def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(_CHUNK), b""):
            h.update(chunk)
    return h.hexdigest()


def _sidecar(npz: Path) -> Path:
    return npz.with_suffix(".json")


def _remove(npz: Path) -> None:
    for p in (npz, _sidecar(npz)):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


def check_entry(npz: str | os.PathLike, key: str, code: str | None = None) -> str | None:
    """Why the entry at ``npz`` cannot be used, or None if it is valid for ``key``.

    Reasons: ``"missing"``, ``"corrupt: ..."`` (unreadable sidecar or record, hash
    mismatch) and ``"stale: ..."`` (another key, version or code digest).
    """
    npz = Path(npz)
    if not npz.is_file() and not _sidecar(npz).is_file():
        return "missing"
    try:
        meta = json.loads(_sidecar(npz).read_text())
        if not isinstance(meta, dict):
            raise ValueError("sidecar is not a JSON object")
    except (OSError, ValueError) as exc:
        return f"corrupt: sidecar unreadable ({exc})"
    code = code_digest() if code is None else code
    for field, want in (("key", key), ("version", __version__), ("code", code)):
        if meta.get(field) != want:
            return f"stale: {field} {meta.get(field)!r} != {want!r}"
    try:
        actual = _sha256_file(npz)
    except OSError as exc:
        return f"corrupt: record unreadable ({exc})"
    if actual != meta.get("npz_sha256"):
        return "corrupt: record bytes do not match the sidecar's SHA-256"
    try:
        rec = Record.load(npz)
    except Exception as exc:  # InputFileError or anything numpy raises on a damaged zip
        return f"corrupt: {exc}"
    if rec.version != __version__:
        return f"stale: record written by vbi {rec.version}"
    return None


@contextlib.contextmanager
def _locked(path: Path):
    """Exclusive advisory lock on ``path`` (created if needed) for the ``with`` block."""
    if fcntl is None:  # pragma: no cover
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def _write_entry(npz: Path, record: Record, meta: dict) -> None:
    """Record then sidecar, each written atomically (the sidecar names the record's hash,
    so a record without its sidecar is simply recomputed)."""
    record.save(npz)
    meta = dict(meta, npz_sha256=_sha256_file(npz))
    atomic_write(_sidecar(npz), json.dumps(meta, indent=1, sort_keys=True) + "\n")


# --------------------------------------------------------------------------- API
def cached_simulate(params: Parameters, traffic=None, profile=None, *,
                    cache_dir: str | os.PathLike | None = None, progress: bool = False,
                    duration_s: float | None = None,
                    simulate: Callable[..., Record] | None = None, channels: str = "all") -> Record:
    """:func:`vbi.simulation.simulate` through the on-disk cache.

    Parameters
    ----------
    params, traffic, profile, duration_s, progress
        As for :func:`vbi.simulation.simulate` (``traffic``/``profile`` None: generated there
        from ``params.seed``).  ``progress`` does not enter the key.
    channels : {"all", "vehicle"}
        Keep (and return) the whole record, or only the parked vehicles' channels
        (:func:`vehicle_channels`: ~17 MB instead of ~52 MB for the paper's record), so
        that the records the ensemble chapters share fit the cache.
    cache_dir
        Cache folder; default :func:`cache_dir` (``$VBI_CACHE_DIR``, ``<repo>/.cache/vbi``,
        ``~/.cache/vbi``).
    simulate
        The function run on a miss; default ``vbi.simulation.simulate`` (looked up at call
        time).  Tests inject a fake here.

    Returns
    -------
    Record
        The cached record on a hit, else the freshly simulated one (also written to the cache).
    """
    if simulate is None:
        from . import simulation
        simulate = simulation.simulate
    directory = _dir(cache_dir)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputFileError(f"{directory}: cannot use as the simulation cache folder "
                             f"({exc.strerror or exc})") from None
    if channels not in CHANNELS:
        raise ParameterError(f"channels = {channels!r}: must be one of {', '.join(CHANNELS)}")
    code = code_digest()
    key = cache_key(params, traffic, profile, duration_s=duration_s, code=code, channels=channels)
    npz = directory / f"{key}.npz"
    with _locked(directory / f"{key}.lock"):
        if check_entry(npz, key, code) is None:
            with contextlib.suppress(OSError):
                os.utime(_sidecar(npz))  # last used: what prune keeps
            return Record.load(npz)
        _remove(npz)  # corrupt or stale (or absent): start clean
        kwargs: dict[str, Any] = {"progress": progress}
        if duration_s is not None:
            kwargs["duration_s"] = duration_s
        record = simulate(params, traffic, profile, **kwargs)
        if channels == "vehicle":
            record = vehicle_channels(record)
        meta = {
            "key": key,
            "version": __version__,
            "code": code,
            "traffic_sha256": content_digest(traffic),
            "profile_sha256": content_digest(profile),
            "duration_s": duration_s,
            "channels": channels,
            "params": to_dict(params),
        }
        _write_entry(npz, record, meta)
    prune(max_size_bytes(), cache_dir=directory, keep=(key,))
    return record


# --------------------------------------------------------------------------- size
def parse_size(text: Any, what: str = "--max-size") -> int:
    """A size such as ``2G``, ``500MB``, ``1.5GiB``, ``123456`` (bytes) as an int >= 0 (decimal
    K/M/G/T, binary KiB/MiB/GiB/TiB)."""
    import re
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?|\.[0-9]+)\s*([A-Za-z]*)\s*", str(text))
    unit = m and m.group(2).upper()
    if not m or unit not in _UNITS:
        from .errors import ParameterError
        raise ParameterError(f"{what} = {text!r}: must be a size in bytes >= 0, e.g. 2G, 500M, 1.5GiB or 0")
    return int(float(m.group(1)) * _UNITS[unit])


def max_size_bytes() -> int | None:
    """The cap applied after each write, bytes: ``$VBI_CACHE_MAX_SIZE`` (``0``: None, no limit),
    else :data:`DEFAULT_MAX_SIZE`."""
    env = os.environ.get(SIZE_ENV_VAR)
    size = DEFAULT_MAX_SIZE if env is None or not env.strip() else parse_size(env, f"${SIZE_ENV_VAR}")
    return size or None


@dataclasses.dataclass(frozen=True)
class Entry:
    """One cache entry: ``key``, its ``npz`` path, ``size_bytes`` (record + sidecar) and
    ``last_used`` (POSIX time of the last write or hit)."""
    key: str
    npz: Path
    size_bytes: int
    last_used: float


def entries(cache_dir: str | os.PathLike | None = None) -> list[Entry]:
    """The entries of the cache folder, least recently used first (orphan records count too)."""
    d = _dir(cache_dir)
    out = []
    for npz in d.glob("*.npz") if d.is_dir() else ():
        size, used = 0, 0.0
        for p in (npz, _sidecar(npz)):
            with contextlib.suppress(OSError):
                st = p.stat()
                size, used = size + st.st_size, max(used, st.st_mtime)
        out.append(Entry(npz.stem, npz, size, used))
    return sorted(out, key=lambda e: (e.last_used, e.key))


def info(cache_dir: str | os.PathLike | None = None) -> dict:
    """Folder, number of entries, total size (bytes), the cap, oldest and newest use (POSIX time)."""
    es = entries(cache_dir)
    return {"dir": str(_dir(cache_dir)), "entries": len(es), "size_bytes": sum(e.size_bytes for e in es),
            "max_size_bytes": max_size_bytes(), "max_size_variable": SIZE_ENV_VAR,
            "oldest_use": es[0].last_used if es else None, "newest_use": es[-1].last_used if es else None}


def _try_lock(path: Path):
    """An open file holding an exclusive lock on ``path``, or None if another process holds it."""
    if fcntl is None:  # pragma: no cover
        return open(os.devnull)
    f = open(path, "a")
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return None
    return f


def prune(max_size: int | None, *, cache_dir: str | os.PathLike | None = None, keep: tuple[str, ...] = ()) -> list[Entry]:
    """Remove least recently used entries until the folder holds at most ``max_size`` bytes.

    Parameters
    ----------
    max_size : int or None
        Cap, bytes (0 empties the cache; None: no limit, nothing removed).
    cache_dir : path, optional
        The cache folder (:func:`cache_dir`).
    keep : tuple of str
        Keys never removed (the entry just written).

    Returns
    -------
    list of Entry
        The removed entries.  Entries locked by another process are skipped.
    """
    es = entries(cache_dir)
    total = sum(e.size_bytes for e in es)
    removed = []
    for e in es:
        if max_size is None or total <= max_size:
            break
        if e.key in keep:
            continue
        lock = _try_lock(e.npz.with_suffix(".lock"))
        if lock is None:
            continue
        with lock:
            _remove(e.npz)
        total -= e.size_bytes
        removed.append(e)
    return removed
