"""Field records in and out: a vbi RUN.npz, Universal File Format dataset 58, CSV.

:func:`read_record` turns a measured multi-channel acceleration record into a
:class:`FieldRecord` (samples x channels in m/s^2, sampling rate, sensor positions, channel names),
so a field record runs through the study's identification like a simulated one.

RUN.npz (:class:`vbi.record.Record`)
    ``vehicle_acc`` at ``sensor_x`` (``deck=True``: ``bridge_acc`` at ``bridge_x``), ``fs``.
UFF (``.uff``/``.unv``; the format: :mod:`vbi.uff`)
    One dataset 58 (time response, real) per channel, ASCII or binary 58b.  The rate comes from
    the abscissa increment of record 7, written with 6 significant digits (``E13.5``), so a
    rate within 10 ppm of a whole number of hertz is taken as that number, and an ID line
    ``fs_hz=<value>`` (as :func:`write_uff` writes) gives it exactly; uneven abscissae are
    checked for uniformity as CSV times are.  Units from the ordinate's unit label (m/s^2, g,
    mm/s^2 ...; none: m/s^2).  Positions: the x coordinates of the response nodes in a dataset
    15 or 2411 when the file has one.  Channels of response entity ``DECK`` are the deck's.
CSV
    A header ``time_s`` then one column per channel named by its position in metres
    (``time_s,7.5,15,22.5``) or any names (then the positions are unknown unless given), matched
    case-insensitively; columns ``deck_<x>`` are deck channels.  Sampling must be uniform: every
    time within 1 % of a sample interval of ``t0 + k / fs``, ``fs = (n - 1) / (t_last - t0)``
    (snapped as for UFF).  Parsed by ``numpy.loadtxt``.

Writers (:func:`write_uff`, :func:`write_csv`, :func:`export_run`) write what the readers read:
UFF by pyuff (dataset 15 nodes at ``(x, 0, 0)`` + one dataset 58 per channel, +Z, m/s^2), binary
58b by default (exact float64, and faster) or ASCII (``%20.11e``: 12 significant digits, a
relative error <= 5e-12); CSV with ``repr`` numbers (an exact round trip).  Files are written
atomically.  A problem in a file raises one :class:`~vbi.errors.InputFileError` naming the file
(and line and column where there is one); a bad argument raises ParameterError.
"""
from __future__ import annotations

import csv
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import uff
from .files import atomic_write
from .errors import InputFileError, ParameterError
from .record import Record

UNIFORM_TOLERANCE = 0.01  # allowed deviation of a time stamp from the uniform grid, in sample intervals
SNAP_PPM = 10.0           # a rate within 10 ppm of a whole number of Hz is that number


@dataclass(frozen=True, eq=False)
class FieldRecord:
    """A measured acceleration record as plain data.

    Parameters
    ----------
    acc : ndarray (samples, channels)
        Accelerations, m/s^2 (converted from the file's units); sample ``k`` at ``k / fs_hz``.
    fs_hz : float
        Sampling rate, Hz.
    sensor_x_m : ndarray (channels,) or None
        Sensor positions along the bridge, m, if known.
    names, units : tuple of str
        Channel names, and the units the file gave (``acc`` is in m/s^2 whatever they were).
    source : str
        Where the record came from.
    deck : bool
        The channels are the deck's (``bridge_acc``), not the instrumented vehicles'.
    """
    acc: np.ndarray
    fs_hz: float
    sensor_x_m: np.ndarray | None
    names: tuple[str, ...]
    units: tuple[str, ...]
    source: str = ""
    deck: bool = False

    def __post_init__(self):
        a = np.asarray(self.acc)
        if a.ndim != 2 or a.shape[0] < 2 or a.shape[1] < 1 or not np.issubdtype(a.dtype, np.floating):
            raise ParameterError(f"acc: shape {a.shape}, dtype {a.dtype}: must be floats (samples >= 2, channels >= 1)")
        if not np.isfinite(a).all():
            raise ParameterError("acc: holds non-finite samples; must be finite")
        if not (isinstance(self.fs_hz, (int, float, np.floating)) and math.isfinite(self.fs_hz) and self.fs_hz > 0):
            raise ParameterError(f"fs_hz = {self.fs_hz!r}: must be a number > 0 (Hz)")
        m = a.shape[1]
        if len(self.names) != m or len(set(self.names)) != m or len(self.units) != m:
            raise ParameterError(f"names = {self.names!r}, units = {self.units!r}: must be {m} (unique names)")
        object.__setattr__(self, "acc", np.ascontiguousarray(a, dtype=float))  # C order: FDD segments rows
        object.__setattr__(self, "fs_hz", float(self.fs_hz))
        object.__setattr__(self, "sensor_x_m", None if self.sensor_x_m is None else _positions(self.sensor_x_m, m))

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return self.acc.shape[0]

    @property
    def time_s(self) -> np.ndarray:
        """Sample times ``k / fs_hz``, s."""
        return np.arange(self.n_samples) / self.fs_hz

    def with_positions(self, sensor_x_m: Any) -> "FieldRecord":
        """The same record with the sensor positions given (one per channel, m)."""
        return FieldRecord(self.acc, self.fs_hz, sensor_x_m, self.names, self.units, self.source, self.deck)


def _positions(x: Any, m: int) -> np.ndarray:
    try:
        a = np.atleast_1d(np.asarray(x, dtype=float))
    except (TypeError, ValueError):
        a = np.full(0, np.nan)
    if a.shape != (m,) or not np.isfinite(a).all():
        raise ParameterError(f"sensor_x_m = {x!r}: must be {m} finite positions in metres, one per channel")
    return a


def position_name(x: float) -> str:
    """A position as a column name: the shortest exact decimal (``15``, ``7.5``)."""
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _snap(fs: float) -> float:
    return float(round(fs)) if round(fs) > 0 and abs(fs - round(fs)) <= SNAP_PPM * 1e-6 * fs else fs


def _uniform_rate(t: np.ndarray, where: str) -> tuple[float, int | None]:
    """``(fs, None)`` for uniform times, else ``(fs, index of the worst time)``."""
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise InputFileError(f"{where}: time runs from {float(t[0])!r} to {float(t[-1])!r}; it must increase")
    dev = np.abs(t - (t[0] + np.arange(t.size) * dt))
    k = int(np.argmax(dev))
    return _snap(1.0 / dt), (k if dev[k] > UNIFORM_TOLERANCE * dt else None)


def _not_uniform(where: str, t: float, fs: float) -> InputFileError:
    return InputFileError(f"{where}: time {t!r} s is off the uniform grid t0 + k/fs (fs = {fs:.9g} Hz from the "
                          f"first and last times) by more than {UNIFORM_TOLERANCE:g} of a sample interval; "
                          "sampling must be uniform")


# ============================================================================ readers
def read_record(path: str | os.PathLike, *, sensor_x_m: Any = None, deck: bool = False) -> FieldRecord:
    """Read a RUN.npz, UFF (``.uff``/``.unv``) or CSV record (module docstring).

    Parameters
    ----------
    path : path
        The file; its suffix selects the format.
    sensor_x_m : sequence of float, optional
        Sensor positions along the bridge, m, one per channel: replace those of the file.
    deck : bool
        Read the deck channels instead of the instrumented vehicles' (files written with them).
    """
    suffix = Path(path).suffix.lower()
    readers = {".npz": lambda p, deck: from_run(Record.load(p), deck=deck, source=str(p)),
               ".uff": read_uff, ".unv": read_uff, ".csv": read_csv}
    if suffix not in readers:
        raise InputFileError(f"{path}: unknown record format {suffix or '(no suffix)'!r}; expected .npz (a vbi "
                             "RUN.npz), .uff or .unv (UFF dataset 58) or .csv")
    rec = readers[suffix](path, deck=deck)
    return rec if sensor_x_m is None else rec.with_positions(sensor_x_m)


def from_run(run: Record, *, deck: bool = False, source: str = "") -> FieldRecord:
    """The vehicle channels (``deck=True``: the deck channels) of a simulation record."""
    key, xkey = ("bridge_acc", "bridge_x") if deck else ("vehicle_acc", "sensor_x")
    a, x = np.asarray(getattr(run, key)), np.asarray(getattr(run, xkey))
    if a.ndim == 2 and a.shape[1] == 0:
        raise InputFileError(f"{source or 'record'}: {key} has no channels")
    if a.ndim != 2 or not np.issubdtype(a.dtype, np.floating) or x.shape != (a.shape[1],) \
            or not np.issubdtype(x.dtype, np.number):
        raise InputFileError(f"{source or 'record'}: {key} {a.dtype} {a.shape} and {xkey} {x.dtype} {x.shape} are "
                             "not (samples x channels) floats with one position per channel")
    if not np.isfinite(a).all():
        raise InputFileError(f"{source or 'record'}: {key} holds non-finite samples")
    names = tuple(("deck_" if deck else "") + position_name(v) for v in x)
    return FieldRecord(a, float(run.fs), x, names, ("m/s^2",) * len(names), source, deck)


def read_uff(path: str | os.PathLike, *, deck: bool = False) -> FieldRecord:
    """A UFF file with one dataset 58 per channel as a :class:`FieldRecord` (module docstring)."""
    functions, coords = uff.read(path)
    if not functions:
        raise InputFileError(f"{path}: no dataset 58 (function at nodal DOF): not a UFF record of time histories")
    chosen = [f for f in functions if (f.entity.upper() == "DECK") == deck]
    if not chosen:
        raise InputFileError(f"{path}: no {'deck' if deck else 'vehicle'} channels (response entity DECK marks "
                             "the deck's)")
    rates, starts = [], []
    for f in chosen:
        if f.x is None:
            fs = f.fs_hint if f.fs_hint and abs(f.fs_hint * f.dx - 1) <= 1e-5 else _snap(1.0 / f.dx)
        else:
            where = f"{path}, dataset 58 no. {f.index}"
            fs, bad = _uniform_rate(f.x, where)
            if bad is not None:
                raise _not_uniform(where, float(f.x[bad]), fs)
        rates.append(fs)
        starts.append(f.x_min if f.x is None else float(f.x[0]))
    c0 = chosen[0]
    for f, fs, t in zip(chosen, rates, starts):
        if f.values.size != c0.values.size or fs != rates[0] or abs(t - starts[0]) > UNIFORM_TOLERANCE / fs:
            raise InputFileError(f"{path}: channel {f.name!r} has {f.values.size} samples at {fs:.9g} Hz from "
                                 f"t = {t:g} s, channel {c0.name!r} {c0.values.size} at {rates[0]:.9g} Hz from "
                                 f"t = {starts[0]:g} s; channels must be simultaneous")
    names = [f.name for f in chosen]
    names = names if len(set(names)) == len(names) else [f"{n} ({i + 1})" for i, n in enumerate(names)]
    x = None
    if coords:
        missing = [f.node for f in chosen if f.node not in coords]
        if missing:
            raise InputFileError(f"{path}: response node {missing[0]} has no coordinates in the file's "
                                 "dataset 15/2411; give the sensor positions explicitly")
        x = [coords[f.node][0] for f in chosen]
        if not np.isfinite(x).all():
            raise InputFileError(f"{path}: node coordinates {x!r}: must be finite")
    return FieldRecord(np.column_stack([f.values for f in chosen]), rates[0], x, tuple(names),
                       tuple(f.unit for f in chosen), str(path), deck)


def read_csv(path: str | os.PathLike, *, deck: bool = False) -> FieldRecord:
    """A CSV record (``time_s`` then one column per channel) as a :class:`FieldRecord`."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            header_line = fh.readline()
            header = [h.strip() for h in next(csv.reader([header_line]), [])]
            cols = _csv_columns(path, header, header_line, deck)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "input contained no data": reported below
                try:
                    table = np.loadtxt(fh, delimiter=",", ndmin=2, dtype=float)
                    bad = table.shape[1] != len(header) or not np.isfinite(table).all()
                except UnicodeDecodeError:
                    raise
                except ValueError:  # a cell that is not a number, a short row: _csv_scan says where
                    bad = True
    except UnicodeDecodeError:
        raise InputFileError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise uff.unreadable(path, "CSV", exc) from None
    if bad:
        raise _csv_scan(path, header)
    if table.shape[0] < 2:
        raise InputFileError(f"{path}: {table.shape[0]} sample rows; a record needs at least 2 "
                             "(and, to be identified, minutes of them)")
    fs, k = _uniform_rate(table[:, 0], str(path))
    if k is not None:
        line = next(ln for i, (ln, _) in enumerate(_csv_rows(path)) if i == k)
        raise _not_uniform(f"{path}, line {line}", float(table[k, 0]), fs)
    names = [header[j] for j in cols]
    xs = [_as_float(n[5:] if deck else n) for n in names]
    x = None if all(v is None for v in xs) else xs
    return FieldRecord(table[:, cols], fs, x, tuple(names), ("m/s^2",) * len(cols), str(path), deck)


def _as_float(text: str) -> float | None:
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def _csv_columns(path: Any, header: list[str], header_line: str, deck: bool) -> list[int]:
    """Indices of the channel columns to read; checks the header."""
    want = "a header time_s,<channel>,... (channels named by position in m, e.g. time_s,7.5,15,22.5)"
    if len(header) < 2:
        hint = "; fields must be separated by commas" if ";" in header_line or "\t" in header_line else ""
        raise InputFileError(f"{path}, line 1: {header_line.strip()[:60]!r}: expected {want}{hint}")
    if header[0].casefold() != "time_s":
        raise InputFileError(f"{path}, line 1: first column {header[0]!r}; expected {want}")
    seen = {}
    for j, name in enumerate(header):
        if not name:
            raise InputFileError(f"{path}, line 1: column {j + 1} has no name")
        if name.casefold() in seen:
            raise InputFileError(f"{path}, line 1: column {name!r} appears twice (columns {seen[name.casefold()] + 1} "
                                 f"and {j + 1})")
        seen[name.casefold()] = j
    cols = [j for j in range(1, len(header)) if header[j].casefold().startswith("deck_") == deck]
    if not cols:
        raise InputFileError(f"{path}, line 1: no {'deck (deck_<x>)' if deck else 'vehicle'} channel columns")
    named = [header[j] for j in cols if _as_float(header[j][5:] if deck else header[j]) is not None]
    if named and len(named) != len(cols):
        other = next(header[j] for j in cols if header[j] not in named)
        raise InputFileError(f"{path}, line 1: column {other!r} is not a position in metres while column "
                             f"{named[0]!r} is; name every channel by its position, or none (and give positions)")
    return cols


def _csv_rows(path: Any):
    """``(line number, cells)`` of each data line (not blank, not a ``#`` comment), read slowly."""
    with open(path, encoding="utf-8-sig", newline="") as fh:
        for ln, line in enumerate(fh, start=1):
            text = line.split("#")[0].strip()
            if ln > 1 and text:
                yield ln, text.split(",")


def _csv_scan(path: Any, header: list[str]) -> InputFileError:
    """The first bad line of a CSV record, as one error (run only when the fast parse failed)."""
    for ln, cells in _csv_rows(path):
        if len(cells) != len(header):
            return InputFileError(f"{path}, line {ln}: {len(cells)} fields, expected {len(header)} "
                                  f"({','.join(header)})")
        for name, cell in zip(header, cells):
            try:
                ok = math.isfinite(float(cell))
            except ValueError:
                return InputFileError(f"{path}, line {ln}, column {name!r} = {cell.strip()!r}: not a number")
            if not ok:
                return InputFileError(f"{path}, line {ln}, column {name!r} = {cell.strip()!r}: samples must be finite")
    return InputFileError(f"{path}: no samples after the header")


# ============================================================================ writers
def _group(records: FieldRecord | Sequence[FieldRecord]) -> list[FieldRecord]:
    recs = [records] if isinstance(records, FieldRecord) else list(records)
    if not recs or not all(isinstance(r, FieldRecord) for r in recs):
        raise ParameterError("records: must be one or more vbi.fieldio.FieldRecord")
    if len({(r.fs_hz, r.n_samples) for r in recs}) > 1 or len({r.sensor_x_m is None for r in recs}) > 1:
        raise ParameterError("records: must share the sampling rate and the number of samples, and all or none "
                             "have sensor positions")
    return recs


def _column_names(recs: list[FieldRecord]) -> list[str]:
    """Position names where positions are known (the only way CSV carries them), else the names."""
    out = []
    for r in recs:
        names = r.names if r.sensor_x_m is None else [position_name(v) for v in r.sensor_x_m]
        out += [("deck_" + n if r.deck and not n.casefold().startswith("deck_") else n) for n in names]
    if len({n.casefold() for n in out}) != len(out):
        raise ParameterError(f"records: channel names/positions {out!r} repeat; CSV columns must be unique")
    return out


def write_csv(path: str | os.PathLike, records: FieldRecord | Sequence[FieldRecord]) -> Path:
    """Write ``time_s`` and the channels of one or more records (vehicle, deck) as CSV, exactly."""
    recs = _group(records)
    cols = [recs[0].time_s] + [r.acc[:, j] for r in recs for j in range(r.acc.shape[1])]
    rows = map(",".join, zip(*(map(repr, c.tolist()) for c in cols)))
    return atomic_write(path, "time_s," + ",".join(_column_names(recs)) + "\n" + "\n".join(rows) + "\n")


def write_uff(path: str | os.PathLike, records: FieldRecord | Sequence[FieldRecord], *,
              binary: bool = True) -> Path:
    """Write one or more records (vehicle, deck) as UFF: dataset 15 nodes + one dataset 58 per channel.

    Parameters
    ----------
    path : path
        The file (written atomically).
    records : FieldRecord or sequence of them
        Same rate and length; nodes are numbered 1, 2, ... over all channels; deck channels get
        the response entity name ``DECK``, the others ``VEHICLE``.
    binary : bool
        Binary 58b (exact float64, the default) rather than ASCII (12 significant digits).
    """
    recs = _group(records)
    channels, coords = [], {}
    for r in recs:
        for j, name in enumerate(r.names):
            node = len(channels) + 1
            if r.sensor_x_m is not None:
                coords[node] = float(r.sensor_x_m[j])
            channels.append(dict(name=name, entity="DECK" if r.deck else "VEHICLE", node=node,
                                 values=r.acc[:, j], source=r.source))
    return uff.write(path, channels, coords, recs[0].fs_hz, binary=binary)


def export_run(run: Record | str | os.PathLike, out: str | os.PathLike, *, fmt: str | None = None,
               bridge: bool = False, binary: bool = True) -> Path:
    """Export a simulation record's vehicle channels, and with ``bridge`` the deck's.

    Parameters
    ----------
    run : Record or path
        The simulation record (RUN.npz).
    out : path
        The file to write (atomically).
    fmt : "uff", "csv" or None
        The format; None: from the suffix of ``out`` (``.uff``/``.unv``: UFF, ``.csv``).
    bridge, binary : bool
        Add the deck channels (``bridge_acc`` at ``bridge_x``); UFF as binary 58b (else ASCII).
    """
    fmt = fmt or {".uff": "uff", ".unv": "uff", ".csv": "csv"}.get(Path(out).suffix.lower())
    if fmt not in ("uff", "csv"):
        raise ParameterError(f"format = {fmt!r}: must be uff or csv (or give --out a .uff/.unv/.csv suffix)")
    source = "" if isinstance(run, Record) else str(run)
    rec = run if isinstance(run, Record) else Record.load(run)
    recs = [from_run(rec, source=source)] + ([from_run(rec, deck=True, source=source)] if bridge else [])
    return write_uff(out, recs, binary=binary) if fmt == "uff" else write_csv(out, recs)
