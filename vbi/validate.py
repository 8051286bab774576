"""One validator toolkit for every value a user can get wrong.

Each check returns the value in its checked type or raises one message in one style::

    <key path> = <value>: must be <what is allowed>

for instance ``bridge.length_m = -3: must be a number > 0``.  The key path names where the
value came from (``traffic.classes.car.speed_m_s[0]``, ``--n-modes``, ``RUN.npz: fs``); the
value is shown as Python's ``repr`` (numpy scalars as Python numbers, floats without a
trailing ``.0``, long texts shortened).  Two structural messages have no value to show:
``<key path>: unknown key; allowed keys are ...`` and ``<key path>: missing key``.

Common parameters of the checks:

``path`` : str
    The key path named in the message (``""`` names the whole parameter set, a path
    ending in ``:`` such as ``"grid.yaml:"`` the whole file; see :func:`join`).
``lo``, ``hi`` : float or None
    Bounds, closed (``lo <= x <= hi``) unless ``lo_open`` / ``hi_open``; None: no bound.
``none`` : bool
    Also accept ``None`` (YAML ``null``) and return it.
``error`` : type
    The exception class raised: :class:`vbi.errors.ParameterError` unless another is
    named, e.g. :class:`vbi.errors.InputFileError` for the contents of a file.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping, NoReturn, Sequence

import numpy as np

from .errors import ParameterError

__all__ = ["join", "show", "bounds_text", "fail", "number", "positive", "integer", "boolean",
           "choice", "pair", "sequence", "numbers", "mapping", "array", "check_elements", "channels"]

ErrorType = type[Exception]
_MAX_SHOWN = 120  # characters of a value's repr in a message


# --------------------------------------------------------------------------- text
def join(path: str, key: str | int) -> str:
    """The key path of ``key`` inside ``path``.

    Parameters
    ----------
    path : str
        Key path of the container (``""`` at the top level).
    key : str or int
        A mapping key, or an integer index of a sequence.

    Returns
    -------
    str
        ``join("bridge", "length_m") == "bridge.length_m"``, ``join("x", 0) == "x[0]"``,
        ``join("", "seed") == "seed"``; a path ending in ``:`` is a file prefix:
        ``join("grid.yaml:", "notebook") == "grid.yaml: notebook"``.
    """
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        return f"{path}[{int(key)}]"
    if path.endswith(":"):  # a file prefix: "grid.yaml:" + "notebook" -> "grid.yaml: notebook"
        return f"{path} {key}"
    return f"{path}.{key}" if path else str(key)


def show(value: Any) -> str:
    """A value as messages show it.

    ``repr`` of the value, with numpy scalars and arrays converted to Python numbers and
    lists, floats without a trailing ``.0`` (``-3.0`` shows ``-3``, also inside lists) and
    texts longer than 120 characters shortened with ``...``.
    """
    if isinstance(value, np.ndarray):
        value = value.tolist() if value.size <= 20 else f"<{value.dtype.name} array of shape {value.shape}>"
        if isinstance(value, str):
            return value
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith(".0") else text
    if type(value) in (list, tuple):
        inner = ", ".join(show(x) for x in value[:_MAX_SHOWN // 2])
        text = f"[{inner}]" if isinstance(value, list) else f"({inner}{',' if len(value) == 1 else ''})"
    else:
        text = repr(value)
    return text if len(text) <= _MAX_SHOWN else text[:_MAX_SHOWN - 3] + "..."


def _num_text(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def bounds_text(lo: float | None = None, hi: float | None = None, lo_open: bool = False,
                hi_open: bool = False) -> str:
    """``" > 0 and <= 1"``-style text of the bounds (``""`` when there are none)."""
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_num_text(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_num_text(hi)}")
    return (" " + " and ".join(parts)) if parts else ""


def _or_null(none: bool) -> str:
    return " or null" if none else ""


def _where(path: str) -> str:
    """The name of a whole value: ``""`` is the parameter set, ``"f.yaml:"`` the file."""
    return path[:-1] if path.endswith(":") else path or "parameters"


def fail(path: str, value: Any, allowed: str, *, error: ErrorType = ParameterError) -> NoReturn:
    """Raise ``error("<path> = <value>: must be <allowed>")``.

    Parameters
    ----------
    path : str
        Key path of the value (``""`` names the whole parameter set).
    value : object
        The offending value (shown with :func:`show`).
    allowed : str
        What is allowed, e.g. ``"a number > 0"``.
    error : type
        Exception class raised.

    Raises
    ------
    error
        Always.
    """
    raise error(f"{_where(path)} = {show(value)}: must be {allowed}")


# --------------------------------------------------------------------------- scalars
def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _outside(x: float, lo, hi, lo_open: bool, hi_open: bool) -> bool:
    return ((lo is not None and (x <= lo if lo_open else x < lo))
            or (hi is not None and (x >= hi if hi_open else x > hi)))


def number(path: str, value: Any, *, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, hi_open: bool = False, none: bool = False,
           error: ErrorType = ParameterError) -> float | None:
    """A finite real number within bounds, as ``float``.

    Parameters
    ----------
    value : object
        An ``int`` or ``float`` (numpy scalars too; not ``bool``).
    path, lo, hi, lo_open, hi_open, none, error
        The common parameters (module docstring).

    Returns
    -------
    float or None

    Raises
    ------
    error
        ``"<path> = <value>: must be a number > 0"`` (``"a finite number"`` when the value is
        NaN or infinite; ``" or null"`` appended when ``none``).
    """
    if value is None and none:
        return None
    ok = _is_real(value)
    finite = True
    if ok:
        try:
            x = float(value)
        except OverflowError:  # an int beyond float range
            x, finite = math.inf, False
        finite = finite and math.isfinite(x)
        ok = finite and not _outside(x, lo, hi, lo_open, hi_open)
    if not ok:
        kind = "a number" if finite else "a finite number"
        fail(path, value, f"{kind}{bounds_text(lo, hi, lo_open, hi_open)}{_or_null(none)}", error=error)
    return x


def positive(path: str, value: Any, *, none: bool = False, error: ErrorType = ParameterError) -> float | None:
    """:func:`number` with the open bound ``> 0`` (a length, a mass, a time step)."""
    return number(path, value, lo=0.0, lo_open=True, none=none, error=error)


def integer(path: str, value: Any, *, lo: int | None = None, hi: int | None = None, none: bool = False,
            error: ErrorType = ParameterError) -> int | None:
    """An integer within closed bounds, as ``int``.

    Parameters
    ----------
    value : object
        An ``int`` or numpy integer; ``bool`` and ``float`` (even ``60.0``) are rejected.
    lo, hi : int or None
        Closed bounds.
    path, none, error
        The common parameters (module docstring).

    Returns
    -------
    int or None

    Raises
    ------
    error
        ``"<path> = <value>: must be an integer >= 1 and <= 2000"``.
    """
    if value is None and none:
        return None
    if not _is_int(value) or _outside(int(value), lo, hi, False, False):
        fail(path, value, f"an integer{bounds_text(lo, hi)}{_or_null(none)}", error=error)
    return int(value)


def boolean(path: str, value: Any, *, error: ErrorType = ParameterError) -> bool:
    """``True`` or ``False`` (not 0/1, not ``"yes"``), as ``bool``.

    Parameters
    ----------
    value : object
        The value (Python or numpy bool).
    path, error
        The common parameters (module docstring).

    Returns
    -------
    bool

    Raises
    ------
    error
        ``"<path> = <value>: must be true or false"``.
    """
    if not isinstance(value, (bool, np.bool_)):
        fail(path, value, "true or false", error=error)
    return bool(value)


def choice(path: str, value: Any, allowed: Sequence[str], *, none: bool = False,
           error: ErrorType = ParameterError) -> str | None:
    """One of the strings ``allowed`` (exact, case-sensitive match).

    Parameters
    ----------
    value : object
        The value.
    allowed : sequence of str
        The accepted strings, listed in the message in this order.
    path, none, error
        The common parameters (module docstring).

    Returns
    -------
    str or None

    Raises
    ------
    error
        ``"<path> = <value>: must be one of a, b, c"``.
    """
    if value is not None or not none:
        if not isinstance(value, str) or value not in allowed:
            fail(path, value, f"one of {', '.join(allowed)}{_or_null(none)}", error=error)
    return value


# --------------------------------------------------------------------------- containers
def sequence(path: str, value: Any, *, length: int | None = None, min_length: int = 0,
             what: str | None = None, error: ErrorType = ParameterError) -> list:
    """A list or tuple (not a string or mapping) with ``length`` items, or at least ``min_length``.

    ``what`` replaces the default description (``"a list"``, ``"a list of 2 items"``,
    ``"a non-empty list"``) in the message.

    Returns
    -------
    list
        The items.
    """
    ok = isinstance(value, (list, tuple))
    if ok and length is not None:
        ok = len(value) == length
    if ok:
        ok = len(value) >= min_length
    if not ok:
        if what is None:
            what = (f"a list of {length} items" if length is not None
                    else "a non-empty list" if min_length == 1
                    else f"a list of at least {min_length} items" if min_length else "a list")
        fail(path, value, what, error=error)
    return list(value)


def numbers(path: str, value: Any, *, min_length: int = 0, what: str | None = None,
            lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
            error: ErrorType = ParameterError) -> tuple[float, ...]:
    """A list of numbers, each checked by :func:`number` under the key path ``path[i]``."""
    items = sequence(path, value, min_length=min_length, what=what or "a list of numbers", error=error)
    return tuple(number(join(path, i), v, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, error=error)
                 for i, v in enumerate(items))


def pair(path: str, value: Any, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, hi_open: bool = False, integer_items: bool = False,
         none_items: bool = False, order: str = "<=", names: tuple[str, str] = ("lower", "upper"),
         what: str | None = None, error: ErrorType = ParameterError) -> tuple:
    """A two-item list ``[a, b]``: each item within the bounds, and ``a <= b``.

    Parameters
    ----------
    path, value, lo, hi, lo_open, hi_open, error
        As for :func:`number`; the items are named ``path[0]`` and ``path[1]``.
    integer_items : bool
        Items are integers (:func:`integer`; the bounds are then closed).
    none_items : bool
        Either item may be ``None`` (no limit on that side); the order is checked only
        when both are given.
    order : {"<=", "<", "any"}
        Required relation between the items.
    names : (str, str)
        Names of the items in messages.
    what : str or None
        Description of the pair in messages (default ``"a pair [lower, upper]"`` from ``names``).

    Returns
    -------
    tuple
        ``(a, b)`` as floats (ints with ``integer_items``) or None.

    Raises
    ------
    error
        ``"<path> = [3000, 1000]: must be a pair [lower, upper] with lower <= upper"``.
    """
    what = what or f"a pair [{names[0]}, {names[1]}]"
    items = sequence(path, value, length=2, what=what, error=error)
    if integer_items:
        a, b = (integer(join(path, i), v, lo=lo, hi=hi, none=none_items, error=error) for i, v in enumerate(items))
    else:
        a, b = (number(join(path, i), v, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, none=none_items,
                       error=error) for i, v in enumerate(items))
    if a is not None and b is not None and ((order == "<=" and b < a) or (order == "<" and b <= a)):
        fail(path, items, f"{what} with {names[0]} {order} {names[1]}", error=error)
    return (a, b)


def mapping(path: str, value: Any, required: Sequence[str] = (), optional: Sequence[str] = (), *,
            strict: bool = True, what: str | None = None, error: ErrorType = ParameterError) -> Mapping:
    """A mapping holding every key of ``required``; with ``strict``, no key outside
    ``required`` and ``optional``.

    Returns
    -------
    Mapping
        ``value`` itself.

    Raises
    ------
    error
        ``"<path> = <value>: must be a mapping with keys a, b"``,
        ``"<path>.<key>: unknown key; allowed keys are a, b"`` or
        ``"<path>.<key>: missing key"``.
    """
    if not isinstance(value, Mapping):
        if what is None:
            what = ("a mapping" + (f" with keys {', '.join(required)}" if required else
                                   f" with keys among {', '.join(optional)}" if optional else "")
                    + (f" (optional: {', '.join(optional)})" if required and optional else ""))
        fail(path, value, what, error=error)
    if strict:
        allowed = set(required) | set(optional)
        for k in value:
            if k not in allowed:
                raise error(f"{join(path, str(k))}: unknown key; allowed keys are {', '.join(sorted(allowed))}")
    for k in required:
        if k not in value:
            raise error(f"{join(path, k)}: missing key")
    return value


# --------------------------------------------------------------------------- arrays
def _float_array(path: str, value: Any, what: str, error: ErrorType) -> np.ndarray:
    """A float64 copy of an integer/float array (no bools, strings, complex or ragged lists)."""
    try:
        raw = np.array(value)
    except (TypeError, ValueError):  # ragged nested lists
        fail(path, value, what, error=error)
    if raw.dtype.kind == "O":
        try:
            raw = raw.astype(np.float64)
        except (TypeError, ValueError):
            fail(path, value, what, error=error)
    if raw.dtype.kind not in "iuf":
        fail(path, value, what, error=error)
    return raw if raw.dtype == np.float64 else raw.astype(np.float64)   # np.array copied already


def array(path: str, value: Any, *, lo: float | None = None, hi: float | None = None,
          lo_open: bool = False, hi_open: bool = False, ndim: int | None = 1,
          item: Callable[[int], str] | None = None, note: str = "",
          error: ErrorType = ParameterError) -> np.ndarray:
    """A float64 copy of an array of finite numbers within bounds.

    Parameters
    ----------
    path : str
        Key path of the array.
    value : array_like
        Integers or floats (not bools, strings or complex numbers).
    lo, hi, lo_open, hi_open
        Bounds every element must satisfy (as for :func:`number`).
    ndim : int or None
        Required number of dimensions (None: any).
    item : callable or None
        ``item(i)`` names element ``i`` of the flattened array in messages (default
        ``path[i]``, e.g. ``traffic: speed_m_s[3]``; a CSV reader names the line instead).
    note : str
        Appended in parentheses to the shape message, e.g. ``"one value per vehicle"``.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    error
        ``"<path> = <value>: must be an array of numbers"``, ``"<path> has shape (1, 4):
        must be 1-D"`` or, for the first bad element, ``"<path>[3] = -2: must be a number > 0"``.
    """
    a = _float_array(path, value, "an array of numbers", error)
    if ndim is not None and a.ndim != ndim:
        raise error(f"{path} has shape {a.shape}: must be {ndim}-D" + (f" ({note})" if note else ""))
    check_elements(a.ravel(), item or (lambda i: join(path, i)), lo=lo, hi=hi, lo_open=lo_open,
                   hi_open=hi_open, error=error)
    return a


def check_elements(a: np.ndarray, item: Callable[[int], str], *, lo: float | None = None,
                   hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
                   error: ErrorType = ParameterError) -> None:
    """Raise for the first element of the 1-D float array ``a`` that is not finite or out of
    bounds, named ``item(i)``: ``"<item(i)> = nan: must be a finite number >= 0"``."""
    bad = ~np.isfinite(a)
    with np.errstate(invalid="ignore"):
        if lo is not None:
            bad |= (a <= lo) if lo_open else (a < lo)
        if hi is not None:
            bad |= (a >= hi) if hi_open else (a > hi)
    hit = np.flatnonzero(bad)
    if hit.size:
        i = int(hit[0])
        kind = "a number" if math.isfinite(a[i]) else "a finite number"
        raise error(f"{item(i)} = {show(a[i])}: must be {kind}{bounds_text(lo, hi, lo_open, hi_open)}")


def channels(path: str, value: Any, *, min_samples: int = 2, error: ErrorType = ParameterError) -> np.ndarray:
    """A record as a float64 array of shape (samples, channels), every sample finite.

    A 1-D array is one channel.

    Raises
    ------
    error
        ``"<path> = <value>: must be a numeric array (samples x channels)"``, a shape or
        sample-count message, or ``"<path>[123, 2] = nan: must be finite (sample 123 of
        channel 2 is NaN; 4 non-finite samples)"``.
    """
    a = _float_array(path, value, "a numeric array (samples x channels)", error)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise error(f"{path} has shape {a.shape}: must be a 2-D array (samples x channels)")
    if a.shape[1] == 0:
        raise error(f"{path} has shape {a.shape}: must have at least one channel (samples x channels)")
    if a.shape[0] < min_samples:
        raise error(f"{path} has {a.shape[0]} samples: must have at least {min_samples}")
    if not np.isfinite(a).all():
        bad = ~np.isfinite(a)
        i, j = (int(k) for k in np.argwhere(bad)[0])
        what = "NaN" if np.isnan(a[i, j]) else "inf"
        raise error(f"{path}[{i}, {j}] = {show(a[i, j])}: must be finite (sample {i} of channel {j} is "
                    f"{what}; {int(bad.sum())} non-finite samples)")
    return a
