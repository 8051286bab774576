"""What produced a result: digests of the code, the inputs and the environment.

A sweep point is *up to date* when its stored digest (:func:`point_digest`) equals the one
its inputs give now: the notebook's bytes, the injected parameter values, the base parameter
file's bytes and :func:`package_digest` (every ``vbi/**/*.py`` source).  Editing the package,
the chapter or a parameter reruns the point; a rerun of an unchanged sweep skips it.
:func:`environment` is written next to the results so a table says where it came from.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

_PACKAGE_DIR = Path(__file__).resolve().parent


def _update_file(h: "hashlib._Hash", path: Path) -> None:
    h.update(f"|{path.name}|".encode())
    try:
        h.update(path.read_bytes())
    except OSError:
        h.update(b"<missing>")


@lru_cache(maxsize=4)
def package_digest(package_dir: str = str(_PACKAGE_DIR)) -> str:
    """SHA-256 of every ``*.py`` file of the vbi package (relative paths and bytes), hex.

    Cached per process: a sweep computes it once.
    """
    root = Path(package_dir)
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        h.update(str(path.relative_to(root)).encode())
        _update_file(h, path)
    return h.hexdigest()


def file_digest(path: str | os.PathLike | None) -> str | None:
    """SHA-256 of a file's bytes, hex (None for None; a fixed marker for a missing file)."""
    if path is None:
        return None
    h = hashlib.sha256()
    _update_file(h, Path(path))
    return h.hexdigest()


def point_digest(notebook: str | os.PathLike, parameters: Mapping[str, Any], *,
                 base: str | os.PathLike | None = None, ignore: tuple[str, ...] = ("results_csv",)) -> str:
    """SHA-256 identifying one sweep point's inputs (module docstring).

    Parameters
    ----------
    notebook : path
        The notebook executed.
    parameters : mapping
        The values papermill injects (JSON-serialisable).
    base : path, optional
        The base parameter file (its bytes enter the digest).
    ignore : tuple of str
        Parameters that only say where output goes.
    """
    data = {"notebook": file_digest(notebook), "base": file_digest(base), "code": package_digest(),
            "parameters": {k: v for k, v in sorted(parameters.items()) if k not in ignore}}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def environment() -> dict:
    """vbi version and code digest, Python, numpy and platform: where a result was made."""
    from . import __version__
    import numpy as np
    return {"vbi_version": __version__, "code_digest": package_digest(), "python": sys.version.split()[0],
            "numpy": np.__version__, "platform": platform.platform(), "host": platform.node()}
