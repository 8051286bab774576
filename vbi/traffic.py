"""Random two-class traffic (Section 3.1, Table 4): who enters the road, when, how fast.

A :class:`Traffic` is a table with one row per moving vehicle, ordered by entry time.
Each vehicle is one sprung mass on one wheel (Eqs. 1-2 and 14-32): body mass ``m_v``,
suspension stiffness ``k_v`` and damping ``c_v``, wheel mass ``m_w``, and a constant
speed ``eta``.  ``entry_time_s`` is the time the vehicle is at the start of the approach
segment (x = -approach_length); the simulation moves it at constant speed from there.

:func:`generate` draws the paper's traffic: the class of every vehicle and all its
properties from uniform distributions bounded as in Table 4, and the entry times from
the random mutual distances.  :func:`write_csv` / :func:`read_csv` save and load the
table (``traffic.csv``) so a run can be repeated or fed with measured traffic.

Units are SI throughout: s, m/s, kg, N/m, N s/m.
"""
from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import validate as v
from .csvio import number, read_table
from .errors import InputFileError
from .files import atomic_write
from .parameters import TrafficSettings, as_generator

#: Traffic fields in order; the CSV calls ``vehicle_class`` simply ``class``.
FIELDS = ("vehicle_class", "entry_time_s", "speed_m_s", "body_mass_kg", "stiffness_n_m",
          "damping_n_s_m", "wheel_mass_kg")
#: Header of ``traffic.csv``.
CSV_COLUMNS = ("class",) + FIELDS[1:]
_FLOAT_FIELDS = FIELDS[1:]

# the lower bound of each number field (vbi.validate keywords); all must also be finite
_BOUNDS: dict[str, dict[str, Any]] = {
    "entry_time_s": {"lo": 0.0},
    "speed_m_s": {"lo": 0.0, "lo_open": True},
    "body_mass_kg": {"lo": 0.0, "lo_open": True},
    "stiffness_n_m": {"lo": 0.0, "lo_open": True},
    "damping_n_s_m": {"lo": 0.0},
    "wheel_mass_kg": {"lo": 0.0},
}


def _check_values(cols: dict[str, np.ndarray], item: Callable[[str, int], str],
                  prefix: str, row: Callable[[int], str]) -> None:
    """Value checks shared by :class:`Traffic` and :func:`read_csv`.

    ``item(field, i)`` names one cell (``traffic: speed_m_s[3]``); ``row(i)`` names a row
    inside the sortedness message, which starts with ``prefix``.
    """
    names = cols["vehicle_class"]
    for i, name in enumerate(names):
        if not name or name != name.strip():
            v.fail(item("vehicle_class", i), str(name), "a non-empty class name without leading or trailing spaces",
                   error=InputFileError)
    for f in _FLOAT_FIELDS:
        v.check_elements(cols[f], lambda i, f=f: item(f, i), error=InputFileError, **_BOUNDS[f])
    t = cols["entry_time_s"]
    down = np.flatnonzero(np.diff(t) < 0.0)
    if down.size:
        i = int(down[0]) + 1
        raise InputFileError(f"{prefix}: entry_time_s must be non-decreasing; {row(i)} has {v.show(t[i])} "
                             f"after {v.show(t[i - 1])}")


@dataclass(frozen=True, eq=False)
class Traffic:
    """The moving vehicles, one array element per vehicle, sorted by entry time.

    Fields (equal-length 1-D arrays, read-only):

    ``vehicle_class``  class name (str), e.g. ``car`` or ``truck`` (Table 4 groups)
    ``entry_time_s``   time at the start of the approach segment, s (>= 0, non-decreasing)
    ``speed_m_s``      constant speed eta_i, m/s (> 0)
    ``body_mass_kg``   sprung mass m_vi, kg (> 0)
    ``stiffness_n_m``  suspension stiffness k_vi, N/m (> 0)
    ``damping_n_s_m``  suspension damping c_vi, N s/m (>= 0)
    ``wheel_mass_kg``  wheel mass m_wi, kg (>= 0)

    A bad value raises :class:`~vbi.errors.InputFileError` naming field, index and value.
    Two tables are equal when every field is bit-identical.
    """
    vehicle_class: np.ndarray
    entry_time_s: np.ndarray
    speed_m_s: np.ndarray
    body_mass_kg: np.ndarray
    stiffness_n_m: np.ndarray
    damping_n_s_m: np.ndarray
    wheel_mass_kg: np.ndarray

    def __post_init__(self) -> None:
        note = "one value per vehicle"
        raw = self.vehicle_class
        try:
            names = np.array(raw, dtype=str)
        except (TypeError, ValueError):
            v.fail("traffic: vehicle_class", raw, "an array of class names", error=InputFileError)
        if names.ndim != 1:
            raise InputFileError(f"traffic: vehicle_class has shape {names.shape}: must be 1-D ({note})")
        cols = {"vehicle_class": names}
        for f in _FLOAT_FIELDS:
            cols[f] = v.array(f"traffic: {f}", getattr(self, f), ndim=1, note=note, error=InputFileError)
        n = len(cols["vehicle_class"])
        for f in FIELDS[1:]:
            if len(cols[f]) != n:
                raise InputFileError(f"traffic: {f} has {len(cols[f])} values but vehicle_class has {n}: "
                                     "all fields must have one value per vehicle")
        _check_values(cols, lambda f, i: f"traffic: {f}[{i}]", "traffic", lambda i: f"entry_time_s[{i}]")
        for f, a in cols.items():
            a.flags.writeable = False  # the table is frozen, its arrays too
            object.__setattr__(self, f, a)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def empty(cls) -> "Traffic":
        """No vehicles."""
        z = np.zeros(0)
        return cls(np.zeros(0, dtype=str), z, z, z, z, z, z)

    @classmethod
    def single(cls, *, speed_m_s: float, body_mass_kg: float, stiffness_n_m: float,
               damping_n_s_m: float = 0.0, wheel_mass_kg: float = 0.0, entry_time_s: float = 0.0,
               vehicle_class: str = "single") -> "Traffic":
        """One vehicle (for tests and single-passage studies); SI units as in the fields."""
        return cls([vehicle_class], [entry_time_s], [speed_m_s], [body_mass_kg], [stiffness_n_m],
                   [damping_n_s_m], [wheel_mass_kg])

    # ------------------------------------------------------------------ queries
    def __len__(self) -> int:
        return len(self.entry_time_s)

    def __getitem__(self, index: Any) -> "Traffic":
        """Sub-table by slice, index array or boolean mask (must stay sorted by entry time)."""
        if isinstance(index, (int, np.integer)):
            index = slice(int(index), int(index) + 1 if int(index) != -1 else None)
        return Traffic(*(getattr(self, f)[index] for f in FIELDS))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Traffic):
            return NotImplemented
        return all(np.array_equal(getattr(self, f), getattr(other, f)) for f in FIELDS)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        if len(self) == 0:
            return "Traffic(0 vehicles)"
        names, counts = np.unique(self.vehicle_class, return_counts=True)
        mix = ", ".join(f"{n} {c}" for n, c in zip(names, counts))
        return (f"Traffic({len(self)} vehicles: {mix}; entries {v.show(self.entry_time_s[0])} .. "
                f"{v.show(self.entry_time_s[-1])} s)")

    def columns(self) -> dict[str, np.ndarray]:
        """The fields as ``{name: array}`` in :data:`FIELDS` order."""
        return {f: getattr(self, f) for f in FIELDS}

    def exit_time_s(self, road_length_m: float) -> np.ndarray:
        """Time each vehicle has travelled ``road_length_m`` from its entry point, s.

        With ``road_length_m`` = approach + bridge + exit this is when it leaves the road:
        ``entry_time_s + road_length_m / speed_m_s``.
        """
        return self.entry_time_s + v.number("road_length_m", road_length_m, lo=0.0) / self.speed_m_s


# --------------------------------------------------------------------------- generation
def class_counts(settings: TrafficSettings) -> dict[str, int]:
    """Vehicles per class: ``share * n_vehicles`` by largest-remainder rounding.

    The counts sum to ``n_vehicles``; leftover vehicles go to the largest fractional
    parts, ties to the class listed first.  900 vehicles at 0.5/0.5 give 450/450.
    """
    n = settings.n_vehicles
    quota = [c.share * n for c in settings.classes]
    base = [int(math.floor(q)) for q in quota]
    left = n - sum(base)
    order = sorted(range(len(quota)), key=lambda k: (-(quota[k] - base[k]), k))
    for k in order[:max(left, 0)]:
        base[k] += 1
    return {c.name: b for c, b in zip(settings.classes, base)}


def generate(settings: TrafficSettings, rng: np.random.Generator | int) -> Traffic:
    """Draw random traffic as in Section 3.1 and Table 4.

    Parameters
    ----------
    settings : TrafficSettings
        ``n_vehicles`` and the classes, each with a ``share`` and uniform bounds
        ``[lower, upper]`` for speed (m/s), body mass (kg), stiffness (N/m), damping (N s/m)
        and mutual distance (m); the wheel mass (kg) is fixed per class.
    rng : numpy.random.Generator or int
        The random stream (an int is used as a seed).

    Returns
    -------
    Traffic
        ``n_vehicles`` rows.  Vehicle 0 enters at t = 0; vehicle ``i + 1`` enters when
        vehicle ``i`` has travelled its mutual distance ``d_i`` from the start of the
        approach segment: ``entry[i+1] = entry[i] + d_i / speed[i]``.  Faster vehicles may
        overtake slower ones (the paper allows it); ``d`` of the last vehicle is unused.

    Notes
    -----
    Draw order (fixed, so a seed gives the same bits everywhere):

    1. ``rng.permutation`` of the class labels, ``counts[k]`` copies of class ``k`` in the
       order of ``settings.classes`` (counts from :func:`class_counts`);
    2. ``u = rng.random((5, n))``; row 0 speed, 1 body mass, 2 stiffness, 3 damping,
       4 mutual distance; each value is ``lower + (upper - lower) * u`` with the bounds of
       the vehicle's class.

    With ``n_vehicles = 0`` nothing is drawn and the table is empty.
    """
    rng = as_generator(rng)
    n = settings.n_vehicles
    if n == 0:
        return Traffic.empty()
    classes = settings.classes
    counts = class_counts(settings)
    labels = rng.permutation(np.repeat(np.arange(len(classes)), [counts[c.name] for c in classes]))
    u = rng.random((5, n))

    def draw(row: int, attr: str) -> np.ndarray:
        lo = np.array([getattr(c, attr)[0] for c in classes])[labels]
        hi = np.array([getattr(c, attr)[1] for c in classes])[labels]
        return lo + (hi - lo) * u[row]

    speed = draw(0, "speed_m_s")
    distance = draw(4, "mutual_distance_m")
    entry = np.zeros(n)
    entry[1:] = np.cumsum(distance[:-1] / speed[:-1])
    return Traffic(
        vehicle_class=np.array([c.name for c in classes])[labels],
        entry_time_s=entry,
        speed_m_s=speed,
        body_mass_kg=draw(1, "body_mass_kg"),
        stiffness_n_m=draw(2, "stiffness_n_m"),
        damping_n_s_m=draw(3, "damping_n_s_m"),
        wheel_mass_kg=np.array([c.wheel_mass_kg for c in classes], dtype=np.float64)[labels],
    )


# --------------------------------------------------------------------------- CSV
def write_csv(traffic: Traffic, path: str | os.PathLike) -> Path:
    """Write ``traffic`` to a CSV file (header :data:`CSV_COLUMNS`); returns its path.

    Numbers are written with ``repr``, the shortest text that reads back to the same
    float, so :func:`read_csv` returns a bit-identical table.  The file is replaced
    atomically (:func:`vbi.files.atomic_write`): a failed write raises
    :class:`~vbi.errors.InputFileError` and leaves any old table as it was.

    Parameters
    ----------
    traffic : Traffic
        The vehicles, one row each.
    path : str or os.PathLike
        The file to create or replace (its folder is created if needed).
    """
    path = Path(path)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    floats = [getattr(traffic, f) for f in _FLOAT_FIELDS]
    for i, name in enumerate(traffic.vehicle_class):
        w.writerow([str(name)] + [repr(float(a[i])) for a in floats])
    atomic_write(path, buf.getvalue())
    return path


def read_csv(path: str | os.PathLike) -> Traffic:
    """Read a traffic table written by :func:`write_csv` (or by hand, or from measurements).

    The header must name exactly the columns :data:`CSV_COLUMNS`, in any order (SI units);
    blank lines are skipped; the rows must be sorted by ``entry_time_s``.  Any problem
    raises :class:`~vbi.errors.InputFileError` with the file, line number, column and value.

    Parameters
    ----------
    path : str or os.PathLike
        A UTF-8 CSV file.

    Returns
    -------
    Traffic
        One vehicle per row, in file order.
    """
    header, rows = read_table(path, CSV_COLUMNS, "traffic")
    pos = {name: header.index(name) for name in CSV_COLUMNS}
    lines = [ln for ln, _ in rows]
    cols: dict[str, np.ndarray] = {"vehicle_class": np.array([r[pos["class"]] for _, r in rows], dtype=str)}
    for f in _FLOAT_FIELDS:
        vals = np.empty(len(rows))
        for k, (ln, r) in enumerate(rows):
            vals[k] = number(path, ln, f, r[pos[f]])
        cols[f] = vals
    _check_values(cols, lambda f, i: f"{path}, line {lines[i]}, {'class' if f == 'vehicle_class' else f}",
                  str(path), lambda i: f"line {lines[i]}")
    traffic = Traffic(**cols)
    from .plausibility import check_traffic
    check_traffic(traffic, str(path), lines)  # stated physical bounds (a speed of 1e-9 m/s is no traffic)
    return traffic




# --------------------------------------------------------------------------- kinematics
def span_times(traffic: Traffic, road_start_m: float, span_m: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """When each vehicle enters and leaves a stretch of the road.

    Parameters
    ----------
    traffic : Traffic
        The vehicles; each is at ``road_start_m`` at its ``entry_time_s`` and moves at its
        constant speed.
    road_start_m : float
        Position of the entry point, m (``vbi.simulation.road_extent(params)[0]``, the start
        of the approach road).
    span_m : (float, float)
        The stretch ``[x0, x1]``, m, e.g. ``(0, L)`` for the bridge.

    Returns
    -------
    t_on, t_off : numpy.ndarray
        ``entry_time_s + (x0 - road_start_m) / speed_m_s`` and the same for ``x1``, s, one per
        vehicle in the order of ``traffic``.
    """
    x0, x1 = v.pair("span_m", list(span_m))
    road_start_m = v.number("road_start_m", road_start_m, hi=x0)
    return (traffic.entry_time_s + (x0 - road_start_m) / traffic.speed_m_s,
            traffic.entry_time_s + (x1 - road_start_m) / traffic.speed_m_s)


def vehicles_on_span(traffic: Traffic, time_s: Any, road_start_m: float, span_m: tuple[float, float]) -> np.ndarray:
    """Number of vehicles on a stretch of the road at given times.

    Parameters
    ----------
    traffic : Traffic
        The vehicles (a sub-table such as ``traffic[traffic.vehicle_class == "truck"]``
        counts one class).
    time_s : array_like
        Times, s.
    road_start_m, span_m
        As for :func:`span_times`.

    Returns
    -------
    numpy.ndarray
        Integer counts, one per time: vehicles with ``t_on <= t`` minus those with
        ``t_off <= t`` (a vehicle is on the span from the time it enters until it leaves).
    """
    t_on, t_off = span_times(traffic, road_start_m, span_m)
    t = np.asarray(time_s, dtype=float)
    return np.searchsorted(np.sort(t_on), t, side="right") - np.searchsorted(np.sort(t_off), t, side="right")


@dataclass(frozen=True)
class Overtakings:
    """Pairs of vehicles that swap order on the road, and where and when they meet.

    Attributes
    ----------
    overtaken : numpy.ndarray
        Index (in ``traffic``) of the vehicle that entered first and leaves later.
    overtaker : numpy.ndarray
        Index of the vehicle that passes it.
    time_s : numpy.ndarray
        Time of the passing, s.
    x_m : numpy.ndarray
        Position of the passing, m.
    """
    overtaken: np.ndarray
    overtaker: np.ndarray
    time_s: np.ndarray
    x_m: np.ndarray

    def __len__(self) -> int:
        return len(self.overtaken)


def overtakings(traffic: Traffic, road_start_m: float, road_end_m: float) -> Overtakings:
    """Every overtaking between the entry and the end of the road.

    Parameters
    ----------
    traffic : Traffic
        The vehicles, each at constant speed from ``road_start_m`` at its entry time (vehicles
        pass through each other: the model has one wheel track and no interaction).
    road_start_m, road_end_m : float
        The road, m (``vbi.simulation.road_extent(params)``).

    Returns
    -------
    Overtakings
        The pairs ``(a, b)``, ``a`` entered before ``b``, for which ``b`` reaches
        ``road_end_m`` first, with their meeting time
        ``t = (v_b t_b - v_a t_a) / (v_b - v_a)`` and position ``x = road_start_m + v_a (t - t_a)``.
    """
    road_start_m, road_end_m = v.pair("road", [road_start_m, road_end_m], order="<",
                                             names=("road_start_m", "road_end_m"))
    exit_s = traffic.exit_time_s(road_end_m - road_start_m)
    first, second = np.triu_indices(len(traffic), 1)            # every pair, 'first' entered earlier
    passed = exit_s[second] < exit_s[first]                     # the later one leaves first
    a, b = first[passed], second[passed]
    u, t0 = traffic.speed_m_s, traffic.entry_time_s
    t_meet = (u[b] * t0[b] - u[a] * t0[a]) / (u[b] - u[a])
    return Overtakings(overtaken=a, overtaker=b, time_s=t_meet, x_m=road_start_m + u[a] * (t_meet - t0[a]))
