"""CSV tables of the study (traffic lists, road profiles): checked reads.

Readers report problems as :class:`~vbi.errors.InputFileError` naming the file, the line
number (the header is line 1), the column and the value.  Tables are written with
:func:`vbi.files.atomic_write`.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
from typing import Any

import numpy as np

from .errors import InputFileError
from .files import read_text


def number(path: Any, line: int, column: str, text: str) -> float:
    """One CSV field as a float.

    Parameters
    ----------
    path : str or os.PathLike
        The file, for the message.
    line : int
        Line number of the row (the header is line 1).
    column : str
        Column name.
    text : str
        The field.

    Returns
    -------
    float
        ``float(text)`` (``nan``/``inf`` pass here; the table's own checks reject them).

    Raises
    ------
    InputFileError
        ``"<path>, line 3, speed_m_s = 'fast': not a number"``.
    """
    try:
        return float(text)
    except ValueError:
        raise InputFileError(f"{path}, line {line}, {column} = {text!r}: not a number") from None


def read_table(path: str | os.PathLike, expected: tuple[str, ...], what: str
                ) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """Read a CSV table with a header line naming exactly the columns ``expected``.

    Parameters
    ----------
    path : str or os.PathLike
        The file (UTF-8, an optional byte-order mark allowed; read with
        :func:`vbi.files.read_text`).
    expected : tuple of str
        The column names; the header must hold each exactly once, in any order.
    what : str
        What the table is, for messages (``"traffic"``, ``"profile"``).

    Returns
    -------
    header : list of str
        The column names in file order.
    rows : list of (int, list of str)
        Each non-blank row after the header: its line number and its fields, stripped
        of surrounding white space.

    Raises
    ------
    InputFileError
        A missing, unreadable, non-UTF-8 or empty file; a missing, unknown or repeated
        column; a row with another number of fields than the header.
    """
    text = read_text(path, f"{what} file")
    try:
        reader = csv.reader(io.StringIO(text, newline=""))
        table = [(reader.line_num, row) for row in reader]
    except csv.Error as exc:
        raise InputFileError(f"{path}, line {reader.line_num}: not a readable {what} CSV file ({exc})") from None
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


# --------------------------------------------------------------------------- result tables
def optional_number(v: Any) -> float | None:
    """A table cell as a finite float, or None (empty, None, text or non-finite)."""
    if v is None or v == "":
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def plain_data(o: Any) -> Any:
    """``o`` with numpy arrays and scalars as Python lists and numbers, non-finite floats as
    None and mapping keys as strings: data :mod:`json` writes as standard JSON."""
    if isinstance(o, dict):
        return {str(k): plain_data(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [plain_data(v) for v in o]
    if isinstance(o, np.ndarray):
        return plain_data(o.tolist())
    if isinstance(o, (np.floating, float)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def json_text(data: Any) -> str:
    """``data`` (:func:`plain_data`) as indented JSON text."""
    return json.dumps(plain_data(data), indent=2)


def csv_text(columns: list[str], rows: list[list]) -> str:
    """A result table as CSV text: a header, then one line per row.

    None is written as an empty cell and floats with ``repr`` (all digits, so a table read
    back with :func:`read_table_csv` has the same numbers).
    """
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(columns)
    for r in rows:
        wr.writerow(["" if v is None else (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for v in r])
    return buf.getvalue()


#: Columns of a result table that hold text; every other non-empty cell is a number.
TEXT_COLUMNS = frozenset({"method", "mode", "status", "candidate_status"})


def read_table_csv(path: str | os.PathLike) -> list[dict]:
    """Rows of a result table written by :meth:`vbi.oma.study.IdentificationTable.to_csv`.

    Parameters
    ----------
    path : path-like
        The CSV file.

    Returns
    -------
    list of dict
        One dict per row, keyed by the header; empty cells are None, cells of
        :data:`TEXT_COLUMNS` text and the others numbers (:func:`optional_number`).
    """
    text = read_text(path, "result table")
    try:
        rows = list(csv.DictReader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise InputFileError(f"{path}: not a readable CSV table ({exc})") from None
    return [{k: (v if k in TEXT_COLUMNS else optional_number(v)) if v != "" else None for k, v in r.items()}
            for r in rows]
