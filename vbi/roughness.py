"""ISO 8608 road roughness profiles (Section 2, Eqs. 33-35).

The displacement PSD of a road of a given ISO 8608 class is (Eq. 33)

    G_d(n) = G_d(n0) (n / n0)^-2,      n0 = 0.1 cycle/m,

one-sided, in m^3/cycle, with n the spatial frequency in cycles/m.  A profile is the
sum of Q cosines with random phases (Eq. 34) and amplitudes ``d_i = sqrt(2 G_d(n_i) dn)``
(Eq. 35), so each harmonic carries the power ``d_i^2 / 2 = G_d(n_i) dn`` of its band.

Eq. 34 as printed reads ``cos(n_i x + theta_i)``; with n in cycles/m the argument needs
the factor 2 pi, which this module uses: ``r(x) = sum_i d_i cos(2 pi n_i x + theta_i)``.

A :class:`Profile` is the profile sampled on a uniform grid over approach + bridge + exit
(x < 0 is the approach, the bridge spans [0, L]); the simulation interpolates it
linearly at the wheel positions.  Units: m, cycles/m, m^3/cycle.
"""
from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import scipy.signal
from numba import njit

from . import validate as v
from .csvio import number, read_table
from .errors import InputFileError, ParameterError
from .files import atomic_write
from .parameters import RoughnessSettings, as_generator

#: Header of ``profile.csv``.
CSV_COLUMNS = ("x_m", "r_m")
#: Relative tolerance on the grid spacing of a profile.
SPACING_RTOL = 1e-6
# cosine-sum block size (grid points x harmonics); 2**21 doubles = 16 MB per temporary
_BLOCK = 2 ** 21


# --------------------------------------------------------------------------- spectrum
def psd(n_cycles_m: Any, level_m3: float, n0_cycles_m: float = 0.1) -> np.ndarray | float:
    """ISO 8608 displacement PSD, Eq. 33: ``G_d(n) = G_d(n0) (n / n0)^-2``.

    Parameters
    ----------
    n_cycles_m : float or array
        Spatial frequency n, cycles/m (> 0).
    level_m3 : float
        G_d(n0) of the road class, m^3/cycle (>= 0; 0 is a perfectly smooth road).
    n0_cycles_m : float
        Reference spatial frequency n0, cycles/m (ISO 8608: 0.1).

    Returns
    -------
    One-sided PSD G_d(n), m^3/cycle, with the shape of ``n_cycles_m``.
    """
    level = v.number("level_m3", level_m3, lo=0.0)
    n0 = v.positive("n0_cycles_m", n0_cycles_m)
    n = v.array("n_cycles_m", n_cycles_m, ndim=None, lo=0.0, lo_open=True,
                item=lambda i: "n_cycles_m" if np.ndim(n_cycles_m) == 0 else f"n_cycles_m[{i}]")
    g = level * (n / n0) ** -2.0
    return float(g) if g.ndim == 0 else g


def class_level(settings: RoughnessSettings) -> float:
    """G_d(n0) of the chosen ISO class, m^3/cycle (Table 5 for A-C; 0 for ``none``)."""
    return settings.level_m3


def harmonics(settings: RoughnessSettings, rng: np.random.Generator | int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Q harmonics of Eqs. 34-35: ``(n_i, d_i, theta_i)``.

    ``n_i`` (cycles/m) are the midpoints of Q = ``settings.n_harmonics`` equal bins of
    width ``dn = (n_max - n_min) / Q`` over [n_min, n_max]; ``d_i = sqrt(2 G_d(n_i) dn)``
    (m, Eq. 35) with G_d from Eq. 33 at the class level (all zero for ``none``);
    ``theta_i`` (rad) uniform in [0, 2 pi), drawn as ``rng.uniform(0, 2 pi, Q)`` -- the
    only random numbers used, drawn whatever the class.
    """
    rng = as_generator(rng)
    q = settings.n_harmonics
    dn = (settings.n_max_cycles_m - settings.n_min_cycles_m) / q
    n = settings.n_min_cycles_m + (np.arange(q) + 0.5) * dn
    d = np.sqrt(2.0 * psd(n, class_level(settings), settings.n0_cycles_m) * dn)
    theta = rng.uniform(0.0, 2.0 * np.pi, q)
    return n, d, theta


def cosine_sum(x_m: np.ndarray, n_cycles_m: np.ndarray, d_m: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Eq. 34 with the 2 pi: ``r(x) = sum_i d_i cos(2 pi n_i x + theta_i)``, m.

    On a uniform grid (every point within 1e-12 m of ``x_0 + k h``, as :func:`grid` makes)
    the cosines come from a compiled recurrence (:func:`_uniform_cosine_sum`): each harmonic's
    phasor is evaluated exactly at every 64th point and rotated by ``2 pi n_i h`` in between,
    which keeps the error below ~1e-13 of ``sum |d_i|`` and costs a tenth of evaluating 10^7
    cosines.  Other grids: numpy, in blocks of about 2**21 terms so memory stays small.  The
    harmonics are summed in a fixed order either way, so the bits do not depend on threading.
    """
    x = np.asarray(x_m, dtype=np.float64)
    w = 2.0 * np.pi * np.asarray(n_cycles_m, dtype=np.float64)
    d = np.asarray(d_m, dtype=np.float64)
    th = np.asarray(theta, dtype=np.float64)
    r = np.zeros(x.shape)
    if w.size == 0 or x.size == 0:
        return r
    if x.ndim == 1 and x.size > 2:
        h = (x[-1] - x[0]) / (x.size - 1)
        if np.isfinite(h) and np.max(np.abs(x - (x[0] + h * np.arange(x.size)))) <= 1e-12:
            return _uniform_cosine_sum(np.ascontiguousarray(x), float(h), np.ascontiguousarray(w),
                                       np.ascontiguousarray(d), np.ascontiguousarray(th))
    step = max(1, _BLOCK // w.size)
    for a in range(0, x.size, step):
        xb = x[a:a + step, None]
        r[a:a + step] = (np.cos(xb * w + th) * d).sum(axis=1)
    return r


@njit(cache=True, nogil=True)
def _uniform_cosine_sum(x, h, w, d, th):  # pragma: no cover  (compiled; tested through cosine_sum)
    """``sum_i d_i cos(w_i x_k + th_i)`` on a uniform grid (spacing ``h``): the phasors
    ``(c_i, s_i)`` exact at every 64th point, rotated by ``w_i h`` in between."""
    n, q = x.shape[0], w.shape[0]
    out = np.empty(n)
    cr, sr = np.cos(w * h), np.sin(w * h)
    c, s = np.empty(q), np.empty(q)
    for k in range(n):
        if k % 64 == 0:
            for i in range(q):
                ph = x[k] * w[i] + th[i]
                c[i], s[i] = np.cos(ph), np.sin(ph)
        else:
            for i in range(q):
                ci = c[i]
                c[i] = ci * cr[i] - s[i] * sr[i]
                s[i] = s[i] * cr[i] + ci * sr[i]
        acc = 0.0
        for i in range(q):
            acc += d[i] * c[i]
        out[k] = acc
    return out


# --------------------------------------------------------------------------- profile
def grid(x_start_m: float, x_end_m: float, step_m: float) -> np.ndarray:
    """Uniform grid from ``x_start_m`` to ``x_end_m`` (both included), spacing <= ``step_m``.

    The number of intervals is ``ceil((x_end - x_start) / step)``, so the spacing is
    ``step_m`` exactly when it divides the span (as for the paper's 90 m and 5 mm) and
    slightly smaller otherwise.
    """
    a = v.number("x_start_m", x_start_m)
    b = v.number("x_end_m", x_end_m)
    h = v.positive("step_m", step_m)
    if not b > a:
        v.fail("x_end_m", b, f"a number > x_start_m = {v.show(a)}")
    intervals = max(1, math.ceil((b - a) / h * (1.0 - 1e-12)))
    if intervals > 100_000_000:
        v.fail("step_m", h, f"a step giving at most 1e8 grid intervals over [{v.show(a)}, {v.show(b)}] m "
                            f"(this one gives {intervals})")
    return np.linspace(a, b, intervals + 1)


def _check_grid(x: np.ndarray, r: np.ndarray, prefix: str, item: Callable[[str, int], str]) -> None:
    """Checks shared by :class:`Profile` and :func:`read_csv`."""
    if len(x) < 2:
        raise InputFileError(f"{prefix}: has {len(x)} point(s); a profile needs at least 2")
    for name, a in (("x_m", x), ("r_m", r)):
        v.check_elements(a, lambda i, name=name: item(name, i), error=InputFileError)
    dx = np.diff(x)
    bad = np.flatnonzero(dx <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputFileError(f"{item('x_m', i)} = {v.show(x[i])}: must exceed the previous x_m = {v.show(x[i - 1])} "
                             "(x must be strictly increasing)")
    h = (x[-1] - x[0]) / (len(x) - 1)
    bad = np.flatnonzero(np.abs(dx - h) > SPACING_RTOL * h)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputFileError(f"{item('x_m', i)} = {v.show(x[i])}: spacing {v.show(dx[i - 1])} m from the previous point "
                             f"differs from the uniform step {v.show(h)} m (allowed relative difference "
                             f"{SPACING_RTOL:g})")


@dataclass(frozen=True, eq=False)
class Profile:
    """Road profile ``r(x)`` on a uniform grid.

    Attributes
    ----------
    x_m : numpy.ndarray
        Positions along the road, m (1-D, >= 2 points, strictly increasing, uniform
        spacing within :data:`SPACING_RTOL` relative); x < 0 is the approach segment, the
        bridge is [0, L].
    r_m : numpy.ndarray
        Profile height at ``x_m``, m (upward +).

    Notes
    -----
    Arrays are copied and made read-only.  Bad input raises
    :class:`~vbi.errors.InputFileError`.  Equal when both arrays are bit-identical.
    """
    x_m: np.ndarray
    r_m: np.ndarray

    def __post_init__(self) -> None:
        arrs = {name: v.array(f"profile: {name}", getattr(self, name), error=InputFileError)
                for name in ("x_m", "r_m")}
        x, r = arrs["x_m"], arrs["r_m"]
        if len(x) != len(r):
            raise InputFileError(f"profile: x_m has {len(x)} values but r_m has {len(r)}: must be equal")
        _check_grid(x, r, "profile", lambda f, i: f"profile: {f}[{i}]")
        for name, a in arrs.items():
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @classmethod
    def flat(cls, x_start_m: float, x_end_m: float, dx_m: float) -> "Profile":
        """A perfectly smooth road (r = 0) on :func:`grid` ``(x_start_m, x_end_m, dx_m)``."""
        x = grid(x_start_m, x_end_m, dx_m)
        return cls(x, np.zeros_like(x))

    def __len__(self) -> int:
        return len(self.x_m)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Profile):
            return NotImplemented
        return np.array_equal(self.x_m, other.x_m) and np.array_equal(self.r_m, other.r_m)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"Profile({len(self)} points, x {v.show(self.x_m[0])} .. {v.show(self.x_m[-1])} m, "
                f"dx {self.dx_m:.6g} m, rms {float(np.sqrt(np.mean(self.r_m ** 2))):.3g} m)")

    @property
    def dx_m(self) -> float:
        """Grid spacing, m."""
        return float((self.x_m[-1] - self.x_m[0]) / (len(self.x_m) - 1))

    @property
    def x_start_m(self) -> float:
        """First grid point, m."""
        return float(self.x_m[0])

    @property
    def x_end_m(self) -> float:
        """Last grid point, m."""
        return float(self.x_m[-1])

    def slope(self) -> np.ndarray:
        """dr/dx on the grid (dimensionless), ``numpy.gradient`` with the uniform spacing
        (central differences inside, one-sided at the ends).  The roughness rate of
        Eq. 10 is ``speed * slope``; compute this once, then interpolate it."""
        return np.gradient(self.r_m, self.dx_m)

    def evaluate(self, x: Any) -> np.ndarray | float:
        """Profile height at ``x`` (m) by linear interpolation; outside the grid the end
        values are held (``numpy.interp``)."""
        out = np.interp(x, self.x_m, self.r_m)
        return float(out) if np.ndim(out) == 0 else out

    __call__ = evaluate


def generate(settings: RoughnessSettings, x_start_m: float, x_end_m: float,
             rng: np.random.Generator | int) -> Profile:
    """A random ISO 8608 profile over [x_start_m, x_end_m] (Eqs. 33-35).

    The grid is :func:`grid` ``(x_start_m, x_end_m, settings.grid_step_m)``; ``r`` is
    :func:`cosine_sum` of the :func:`harmonics` drawn from ``rng``.

    With ``settings.iso_class == "none"`` the profile is flat (r = 0) on the same grid
    and **no** random numbers are drawn, so ``rng`` is left untouched.
    """
    x = grid(x_start_m, x_end_m, settings.grid_step_m)
    if settings.iso_class == "none":
        as_generator(rng)
        return Profile(x, np.zeros_like(x))
    n, d, theta = harmonics(settings, rng)
    return Profile(x, cosine_sum(x, n, d, theta))


def estimate_psd(profile: Profile, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD of a profile by Welch's method: ``(n cycles/m, G m^3/cycle)``.

    ``scipy.signal.welch`` with ``fs = 1 / dx``, Hann window, 50 % overlap, mean removed.
    ``nperseg`` defaults to the largest power of two not above ``len(profile) / 8`` (at
    least 16 and at most the profile length), i.e. about 15 averaged segments.
    """
    m = len(profile)
    if nperseg is None:
        nperseg = min(m, max(16, 1 << max(0, int(math.floor(math.log2(max(m / 8, 1)))))))
    else:
        try:
            nperseg = v.integer("nperseg", nperseg, lo=2, hi=m)
        except ParameterError as exc:
            raise ParameterError(f"{exc} (the profile length)") from None
    n, g = scipy.signal.welch(profile.r_m, fs=1.0 / profile.dx_m, window="hann", nperseg=int(nperseg),
                              detrend="constant", scaling="density")
    return n, g


# --------------------------------------------------------------------------- CSV
def write_csv(profile: Profile, path: str | os.PathLike) -> Path:
    """Write ``profile`` to a CSV file with the columns ``x_m,r_m`` (m); returns its path.

    Numbers are written with ``repr`` so :func:`read_csv` gives back the same bits; the
    file appears atomically or not at all (:func:`vbi.files.atomic_write`, which raises
    :class:`~vbi.errors.InputFileError` for a folder or an unwritable place).

    Parameters
    ----------
    profile : Profile
        The road heights, one row per grid point.
    path : str or os.PathLike
        Where the table goes (missing folders are made).
    """
    path = Path(path)
    buf = io.StringIO()
    buf.write(",".join(CSV_COLUMNS) + "\n")
    buf.writelines(f"{float(x)!r},{float(r)!r}\n" for x, r in zip(profile.x_m, profile.r_m))
    atomic_write(path, buf.getvalue())
    return path


def read_csv(path: str | os.PathLike) -> Profile:
    """Read a profile written by :func:`write_csv` (or any ``x_m,r_m`` table on a uniform grid).

    Columns in any order, blank lines skipped; a bad file, field or grid raises
    :class:`~vbi.errors.InputFileError` naming the file, line, column and value.

    Parameters
    ----------
    path : str or os.PathLike
        A UTF-8 CSV file with the columns ``x_m`` and ``r_m`` (m).

    Returns
    -------
    Profile
    """
    header, rows = read_table(path, CSV_COLUMNS, "profile")
    cx, cr = header.index("x_m"), header.index("r_m")
    lines = [ln for ln, _ in rows]
    x = np.empty(len(rows))
    r = np.empty(len(rows))
    for k, (ln, row) in enumerate(rows):
        x[k] = number(path, ln, "x_m", row[cx])
        r[k] = number(path, ln, "r_m", row[cr])
    _check_grid(x, r, str(path), lambda f, i: f"{path}, line {lines[i]}, {f}")
    profile = Profile(x, r)
    from .plausibility import check_profile
    check_profile(profile, str(path), lines)  # |r| <= 1 m: larger heights swamp the model's round-off
    return profile
