"""The study's identification applied to any record: a RUN.npz, a UFF58 or a CSV field record.

:func:`identify_field` runs Section 3.2 of the paper (noise levels, FDD, the detection rule) on a
:class:`vbi.fieldio.FieldRecord`.  What the record's file cannot say comes from an optional
parameter set (``vbi identify FILE --params P.yaml``):

with ``params``
    its bridge gives the reference modes the peaks are named after (I, II, III ...;
    :func:`vbi.oma.study.reference_modes`) and its instrumented vehicle the simulated rest test
    whose half-power band is set aside (:func:`vbi.oma.rest_test.characterise_vehicle`); the
    default noise levels and seed are the study's (``settings.noise_levels``, ``params.seed``),
    so a RUN.npz exported to UFF or CSV and identified with the parameters it was simulated
    with gives the RUN.npz's table.
without
    the detected peaks are numbered (``P1``, ``P2`` ... in frequency order, the study
    layer's labels) and reported with their shapes; no band is set aside unless
    ``vehicle_band_hz`` is given; the default noise level is 0 (a measured record carries its
    own noise).

:func:`format_field` prints the result as plain text (the CLI's output for field records).
"""
from __future__ import annotations

import dataclasses
import inspect
import io
from typing import Any, Sequence

import numpy as np

from . import validate
from .errors import ParameterError
from .fieldio import FieldRecord
from .oma.rest_test import VehicleBand, characterise_vehicle
from .oma.settings import Settings
from .oma.study import IdentificationTable, identify_levels, reference_modes

#: Methods ``vbi identify --method`` names (the study layer says which it implements).
METHODS = ("fdd", "efdd", "ssi")


def check_methods(methods: Sequence[str] | None) -> dict:
    """``{"methods": (...)}`` to pass to the study layer, ``{}`` for its default (FDD).

    Raises ParameterError for an unknown method or one the installed study layer lacks.
    """
    if not methods:
        return {}
    out = tuple(dict.fromkeys(validate.choice("--method", m, METHODS) for m in methods))
    if "methods" not in inspect.signature(identify_levels).parameters:
        if out == ("fdd",):
            return {}
        raise ParameterError(f"--method {' '.join(out)}: this version of vbi.oma.study identifies by fdd only")
    return {"methods": out}


def field_positions(record: FieldRecord, params=None) -> np.ndarray | None:
    """The record's sensor positions (m); failing that, those of ``params.instrumented``."""
    if record.sensor_x_m is not None:
        return record.sensor_x_m
    if params is None:
        return None
    x = np.asarray(params.instrumented.positions_m, dtype=float)
    if x.size != record.acc.shape[1]:
        raise ParameterError(f"sensor positions of {record.source or 'the record'}: unknown (channels "
                             f"{', '.join(record.names)}); the parameter file places {x.size} instrumented "
                             f"vehicles for {record.acc.shape[1]} channels: give --sensor-x X ... (m)")
    return x


def identify_field(record: FieldRecord, *, settings: Settings, params=None,
                   noise_levels: Sequence[float] | None = None, seed: int | None = None,
                   vehicle_band_hz: Sequence[float] | None = None,
                   methods: Sequence[str] | None = None) -> IdentificationTable:
    """Identify a field (or exported) record at the noise levels (module docstring).

    Parameters
    ----------
    record : FieldRecord
        Accelerations (m/s^2), rate (Hz), positions (m; if None: from ``params``, else channel
        numbers 0, 1, 2 ... and no reference modes).
    settings : Settings
        Identification settings (:func:`vbi.oma.settings.load_settings`).
    params : vbi.parameters.Parameters, optional
        Bridge (reference modes) and instrumented vehicle (rest test).
    noise_levels : sequence of float, optional
        Levels ``p`` of added noise; default ``settings.noise_levels`` with ``params``, else (0,).
    seed : int, optional
        Noise and rest-test seed; default ``params.seed`` (without params: needed for levels > 0).
    vehicle_band_hz : (low, high), optional
        Band (Hz) whose peaks are the vehicle's; replaces the rest test.
    methods : sequence of str, optional
        Identification methods (:data:`METHODS`), passed to the study layer.

    Returns
    -------
    IdentificationTable
        As :func:`vbi.oma.study.identify_levels`; without reference, detected peaks are
        labelled ``P1``, ``P2`` ... per noise level.
    """
    kw = check_methods(methods)
    if seed is not None:
        seed = validate.integer("--seed", seed, lo=0)
    elif params is not None:
        seed = int(params.seed)
    if noise_levels is None:
        noise_levels = settings.noise_levels if params is not None else (0.0,)
    if seed is None and any(level > 0 for level in noise_levels):
        validate.fail("--noise", list(noise_levels), "levels of 0 only, or give --seed N (or --params, whose seed "
                      "is used): added noise needs a seed to be reproducible")
    band = None if vehicle_band_hz is None else validate.pair("--vehicle-band", list(vehicle_band_hz), lo=0.0, order="<",
                                                                names=("F1", "F2"))
    if band is not None and not band[0] < band[1] < record.fs_hz / 2:
        validate.fail("--vehicle-band", list(band), f"F1 < F2 < the Nyquist frequency {record.fs_hz / 2:g} Hz")
    x = field_positions(record, params)
    source = record.source or "record"
    ref = vb = None
    try:
        if params is not None:
            ref = reference_modes(params.bridge, x, settings.n_reference_modes,
                                  sign_min_fraction=settings.sign_min_fraction)
            if band is None:
                dur = settings.vehicle_duration_s or record.n_samples / record.fs_hz
                vb = characterise_vehicle(params.instrumented, record.fs_hz, dur, seed=seed, settings=settings)
        table = identify_levels(record.acc, record.fs_hz, x, settings=settings, noise_levels=noise_levels,
                                seed=seed, exclusion_bands_hz=[band] if band is not None else (),
                                reference=ref, vehicle=vb, source=source, **kw)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    return table if ref is not None else number_peaks(table)


def number_peaks(table: IdentificationTable) -> IdentificationTable:
    """The table with its ``unmatched`` rows labelled ``P1``, ``P2`` ... per noise level
    (and method), in frequency order."""
    count: dict[tuple, int] = {}
    rows = []
    for r in table.rows:
        if r.mode == "unmatched":
            key = (r.noise_level, getattr(r, "method", None))
            count[key] = count.get(key, 0) + 1
            r = dataclasses.replace(r, mode=f"P{count[key]}")
        rows.append(r)
    return dataclasses.replace(table, rows=tuple(rows))


def _vehicle_line(v: VehicleBand | None, table: IdentificationTable) -> str:
    if v is not None:
        return (f"parked vehicle (rest test, {v.source}): {v.frequency_hz:.3f} Hz, band "
                f"[{v.band_hz[0]:.3f}, {v.band_hz[1]:.3f}] Hz set aside\n")
    bands = getattr(table.identifications[0], "exclusion_bands_hz", None)
    if bands:
        return "vehicle band set aside: " + ", ".join(f"[{a:g}, {b:g}] Hz" for a, b in bands) + "\n"
    return "no vehicle band set aside (give --params or --vehicle-band F1 F2)\n"


def format_field(table: IdentificationTable, names: Sequence[str] = ()) -> str:
    """Plain-text result of :func:`identify_field`: one block per noise level, one line per mode
    or peak and method (label, status, method, frequency in Hz, damping ratio in % for EFDD and
    SSI-cov, reference in Hz, MAC with it, shape at the sensors)."""
    out = io.StringIO()
    w = out.write
    xs = table.sensor_x_m
    w(f"Identification of {table.source or 'record'}: {len(xs)} channel(s)"
      + (f" ({', '.join(names)})" if names else "") + f", FDD resolution {table.resolution_hz:.4f} Hz, "
      f"noise = {table.noise_definition} ratio, seed {table.seed}\n")
    w(_vehicle_line(table.vehicle, table))
    head = (f"{'mode':<10}{'status':<11}{'method':<7}{'f (Hz)':>9}{'zeta (%)':>9}{'ref (Hz)':>10}{'MAC':>7}  "
            + "  ".join(f"{f'x={v:g}':>8}" for v in xs))
    for level in table.noise_levels:
        w(f"\n{level * 100:g} % added noise\n{head}\n")
        for r in table.rows:
            if abs(r.noise_level - level) > 1e-12:
                continue
            f = r.frequency_hz if r.frequency_hz is not None else r.candidate_hz
            shape = "  ".join(f"{v:+8.3f}" for v in r.shape) if r.shape is not None else ""
            z = None if r.damping_ratio is None else 100 * r.damping_ratio
            w(f"{r.mode:<10}{r.status:<11}{r.method:<7}{_num(f, 3, 9)}{_num(z, 2, 9)}{_num(r.reference_hz, 3, 10)}"
              f"{_num(r.mac_theory, 3, 7)}  {shape}".rstrip() + "\n")
    return out.getvalue()


def _num(v: Any, nd: int, width: int) -> str:
    return f"{'-':>{width}}" if v is None else f"{v:{width}.{nd}f}"
