"""CSV tables of the study (traffic lists, road profiles): atomic writes and checked reads.

Readers report problems as :class:`~vbi.errors.InputFileError` naming the file, the line
number (the header is line 1), the column and the value.
"""
from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Any

from .errors import InputFileError


def atomic_write(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file renamed into place, so a reader
    never sees half a file and a failed write leaves nothing behind."""
    path = Path(path)
    if path.is_dir():
        raise InputFileError(f"{path}: is a directory; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise InputFileError(f"{path}: cannot write ({exc.strerror})") from None
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise InputFileError(f"{path}: cannot write ({exc.strerror})") from None
        raise
    return path


def number(path: Any, line: int, column: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputFileError(f"{path}, line {line}, {column} = {text!r}: not a number") from None


def read_table(path: str | os.PathLike, expected: tuple[str, ...], what: str
                ) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Header and ``(line number, stripped fields)`` of each non-blank row of a CSV file."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            table = [(reader.line_num, row) for row in reader]
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such {what} file") from None
    except IsADirectoryError:
        raise InputFileError(f"{path}: is a directory, not a {what} CSV file") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read {what} file ({exc.strerror})") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputFileError(f"{path}: not a readable {what} CSV file ({exc})") from None
    table = [(ln, [c.strip() for c in row]) for ln, row in table if any(c.strip() for c in row)]
    want = ", ".join(expected)
    if not table:
        raise InputFileError(f"{path}: empty file; expected a header line with columns {want}")
    (hline, header), rows = table[0], table[1:]
    for name in header:
        if name not in expected:
            raise InputFileError(f"{path}, line {hline}: unknown column {name!r}; expected columns {want}")
        if header.count(name) > 1:
            raise InputFileError(f"{path}, line {hline}: column {name!r} appears twice; expected columns {want}")
    for name in expected:
        if name not in header:
            raise InputFileError(f"{path}, line {hline}: missing column {name!r}; expected columns {want}")
    for ln, r in rows:
        if len(r) != len(header):
            raise InputFileError(f"{path}, line {ln}: {len(r)} fields, expected {len(header)} ({want})")
    return header, rows
