"""Physical plausibility: stated bounds on inputs, beyond the mathematical ones.

:mod:`vbi.validate` accepts what the equations accept (a mass > 0); this module rejects what
no road bridge or vehicle has, because such values make the model meaningless or its floating
point wrong (a road height of 1e300 m cancels every other term; a speed of 1e-9 m/s asks for a
record of 10^10 s).  The bounds are generous: every case of the paper, of ISO 8608 and of real
road traffic lies well inside them.  A value outside raises ParameterError (InputFileError for
a file row) ``"<key> = <value>: must be <bounds> (plausibility bound: <reason>)"``.

==========================  ==========  ==========  ================================================
quantity (key)              lower       upper       why
==========================  ==========  ==========  ================================================
``length_m``                1 m         2000 m      a beam span (longest spans ~2 km)
``second_moment_m4``        1e-6 m^4    1e4 m^4     from a footbridge plank to a box girder
``area_m2``                 1e-4 m^2    1e3 m^2     idem
``shear_area_m2``           1e-4 m^2    none        idem; a huge A_s is the Euler-Bernoulli limit
``youngs_modulus_pa``       1e8 Pa      1e12 Pa     timber to steel (~2.1e11 Pa), with margin
``density_kg_m3``           100 kg/m^3  2e4 kg/m^3  foam-core decks to lead
``body_mass_kg``            10 kg       1e5 kg      a light vehicle to the heaviest road truck
``wheel_mass_kg``           0 kg        1e4 kg      unsprung mass of one axle group
``stiffness_n_m``           1e2 N/m     1e8 N/m     suspension stiffness (cars ~2e4, trucks ~5e5)
``damping_n_s_m``           0 N s/m     1e7 N s/m   suspension damping
``speed_m_s``               0.5 m/s     100 m/s     walking pace to 360 km/h
``mutual_distance_m``       0.1 m       1e4 m       gap between vehicles at entry
``approach/exit_length_m``  0 m         1e4 m       rigid road before/after the bridge
``dt_s``                    1e-6 s      0.1 s       time step
``duration_s``              > 0 s       86400 s     one day of record
``gravity_m_s2``            0 m/s^2     20 m/s^2    Earth's 9.81
``class_levels_m3``         1e-9 m^3    1 m^3       ISO 8608 G_d(n0): A = 16e-6 ... H = 0.262
``n0_cycles_m``             1e-3 1/m    10 1/m      reference spatial frequency (ISO: 0.1)
``n_min/n_max_cycles_m``    1e-4 1/m    100 1/m     wavelengths 10 km ... 1 cm (ISO: 0.011 ... 2.83)
``grid_step_m``             1e-4 m      1 m         road profile sampling
road height ``r_m``         -1 m        1 m         profile heights (ISO class H: a few cm rms)
==========================  ==========  ==========  ================================================

A record is also bounded in memory: :func:`check_record_size` (``MAX_RECORD_BYTES``, 2 GB, the
simulation cache's default cap: a larger record could not be cached).
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from . import validate as v
from .errors import InputFileError, ParameterError

#: key -> (lower, upper, reason); applied to every number (or list of numbers) of that key.
BOUNDS: dict[str, tuple[float, float, str]] = {
    "length_m": (1.0, 2000.0, "a beam span, m"),
    "second_moment_m4": (1e-6, 1e4, "a bridge cross-section, m^4"),
    "area_m2": (1e-4, 1e3, "a bridge cross-section, m^2"),
    "shear_area_m2": (1e-4, math.inf, "a bridge cross-section, m^2; no upper bound: the Euler-Bernoulli limit"),
    "youngs_modulus_pa": (1e8, 1e12, "structural materials, Pa"),
    "density_kg_m3": (100.0, 2e4, "structural materials, kg/m^3"),
    "body_mass_kg": (10.0, 1e5, "a road vehicle's sprung mass, kg"),
    "wheel_mass_kg": (0.0, 1e4, "a road vehicle's unsprung mass, kg"),
    "stiffness_n_m": (1e2, 1e8, "a vehicle suspension, N/m"),
    "damping_n_s_m": (0.0, 1e7, "a vehicle suspension, N s/m"),
    "speed_m_s": (0.5, 100.0, "road traffic, m/s"),
    "mutual_distance_m": (0.1, 1e4, "gaps in road traffic, m"),
    "approach_length_m": (0.0, 1e4, "rigid road segment, m"),
    "exit_length_m": (0.0, 1e4, "rigid road segment, m"),
    "dt_s": (1e-6, 0.1, "time step, s"),
    "duration_s": (0.0, 86400.0, "one day of record, s"),
    "gravity_m_s2": (0.0, 20.0, "gravity, m/s^2"),
    "class_levels_m3": (1e-9, 1.0, "ISO 8608 roughness levels, m^3"),
    "n0_cycles_m": (1e-3, 10.0, "ISO 8608 reference spatial frequency, cycles/m"),
    "n_min_cycles_m": (1e-4, 100.0, "road wavelengths from 10 km to 1 cm, cycles/m"),
    "n_max_cycles_m": (1e-4, 100.0, "road wavelengths from 10 km to 1 cm, cycles/m"),
    "grid_step_m": (1e-4, 1.0, "road profile sampling, m"),
}
#: Road profile heights, m: ``|r|`` at most this.
MAX_ROAD_HEIGHT_M = 1.0
#: Largest record :func:`check_record_size` accepts, bytes.
MAX_RECORD_BYTES = 2 * 10**9


def _check(path: str, value: Any, lo: float, hi: float, why: str, upper_only: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        return  # not a number: the section's own validation names it
    if (value > hi) if upper_only else not lo <= value <= hi:
        v.fail(path, value, f"a number{_bounds(lo, hi)} (plausibility bound: {why})")


def _bounds(lo: float, hi: float) -> str:
    return v.bounds_text(lo, hi if math.isfinite(hi) else None)


def check_data(data: Any, path: str = "", upper_only: bool = False) -> None:
    """Check every key of :data:`BOUNDS` in a nested mapping (a parameter set as plain data).

    Values that are not numbers (or NaN) are skipped: the mathematical validation of the
    parameter sections reports them.  :meth:`vbi.parameters.Parameters.from_dict` calls it
    twice: with ``upper_only`` before the sections are built (an absurdly large value is named
    itself, not through a cross-check it breaks: ``n_max_cycles_m = 1e300`` is not reported as
    a bad ``grid_step_m``; a negative one is left to the section, which says "> 0"), and in full
    (:func:`check_parameters`) once they are.

    Raises
    ------
    ParameterError
        ``"<key path> = <value>: must be a number >= lo and <= hi (plausibility bound: why)"``.
    """
    if isinstance(data, Mapping):
        for k, x in data.items():
            sub = v.join(path, str(k)) if path else str(k)
            if str(k) in BOUNDS:
                lo, hi, why = BOUNDS[str(k)]
                items = x.items() if isinstance(x, Mapping) else enumerate(x) if isinstance(x, (list, tuple)) else None
                if items is None:
                    _check(sub, x, lo, hi, why, upper_only)
                else:
                    for i, y in items:
                        _check(v.join(sub, i), y, lo, hi, why, upper_only)
            else:
                check_data(x, sub, upper_only)


def check_parameters(params) -> None:
    """:func:`check_data` on a :class:`vbi.parameters.Parameters` (called when one is built)."""
    import dataclasses
    check_data({f.name: _plain(getattr(params, f.name)) for f in dataclasses.fields(params)})


def _plain(o: Any) -> Any:
    import dataclasses
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return {f.name: _plain(getattr(o, f.name)) for f in dataclasses.fields(o)}
    if isinstance(o, (list, tuple)):
        return [_plain(x) for x in o]
    return o


def _array_bounds(where: str, name: str, a: np.ndarray, lo: float, hi: float, why: str,
                  lines: Sequence[int] | None) -> None:
    bad = np.flatnonzero(~((a >= lo) & (a <= hi)))
    if bad.size:
        i = int(bad[0])
        at = f"{where}, {name}[{i}]" if lines is None else f"{where}, line {lines[i]}, {name}"
        v.fail(at, float(a[i]), f"a number{_bounds(lo, hi)} (plausibility bound: {why})", error=InputFileError)


def check_traffic(traffic, where: str = "traffic", lines: Sequence[int] | None = None) -> None:
    """Every vehicle of a :class:`vbi.traffic.Traffic` within :data:`BOUNDS`.

    Parameters
    ----------
    traffic : vbi.traffic.Traffic
        The vehicles.
    where : str
        What they are, for the message (the file name).
    lines : sequence of int, optional
        The file line of each vehicle (messages then name lines instead of indices).

    Raises
    ------
    InputFileError
        ``"<where>, line <n>, speed_m_s = 1e-09: must be a number >= 0.5 ..."``.
    """
    for name in ("speed_m_s", "body_mass_kg", "stiffness_n_m", "damping_n_s_m", "wheel_mass_kg"):
        lo, hi, why = BOUNDS[name]
        _array_bounds(where, name, np.asarray(getattr(traffic, name), dtype=float), lo, hi, why, lines)


def check_profile(profile, where: str = "profile", lines: Sequence[int] | None = None) -> None:
    """Road heights of a :class:`vbi.roughness.Profile` within +-:data:`MAX_ROAD_HEIGHT_M`
    (``where`` and ``lines`` as for :func:`check_traffic`)."""
    _array_bounds(where, "r_m", np.asarray(profile.r_m, dtype=float), -MAX_ROAD_HEIGHT_M, MAX_ROAD_HEIGHT_M,
                  "road profile heights, m", lines)


def check_record_size(n_samples: int, n_channels: int, path: str = "duration_s", duration_s: float | None = None,
                      ) -> None:
    """A record of ``n_samples`` x ``n_channels`` float64 must fit in :data:`MAX_RECORD_BYTES`."""
    need = 8.0 * n_samples * max(n_channels, 1)
    if need > MAX_RECORD_BYTES:
        hi = "" if duration_s is None else \
            f" <= {duration_s * MAX_RECORD_BYTES / need:.6g} s, so that the record fits in memory"
        v.fail(path, duration_s if duration_s is not None else n_samples,
               f"a length{hi} ({n_samples} samples x {n_channels} channels would take {need / 1e9:.3g} GB; "
               f"at most {MAX_RECORD_BYTES / 1e9:g} GB)")
