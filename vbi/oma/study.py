"""The study's identification of a record: reference modes, mode-aware naming, methods, table.

:func:`identify_record` runs the whole of Section 3.2 on a ``RUN.npz`` record: the parked
vehicle's rest test, noise at every level, FDD and detection, the peaks named after the bare
beam's modes (:func:`assign_modes`: band and shape), and on request the damping by EFDD and
SSI-cov.  :func:`identify_levels` does the same for any array of channels.  The table itself
is :mod:`vbi.oma.table`.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Sequence

import numpy as np

from .. import beam, validate
from ..errors import ParameterError
from ..record import check_record, record_parameters
from .detection import identify, reference_columns, shape_columns
from .fdd import fdd, mac, normalise_shape, segment_plan, sensor_positions
from .method_rows import assign_modes, check_methods, efdd_rows, mode_rows, ssi_rows
from .noise import NOISE_DEFINITIONS, add_noise, check_noise_levels
from .rest_test import VehicleBand, characterise_vehicle
from .settings import Settings
from .ssi import ssi_cov
from .table import METHODS, IdentificationTable, ModeRow, ReferenceModes
from .thresholds import shape_mac_threshold

__all__ = ["METHODS", "IdentificationTable", "ModeRow", "ReferenceModes", "assign_modes", "check_methods",
           "identify_levels", "identify_record", "match_modes", "match_modes_by_shape", "mode_rows",
           "reference_columns", "reference_modes", "roman", "shape_columns"]


def roman(n: int) -> str:
    """``n`` (>= 1) in Roman numerals: the paper's mode labels I, II, III, ..."""
    out = ""
    for v, s in ((1000, "M"), (900, "CM"), (500, "D"), (400, "CD"), (100, "C"), (90, "XC"), (50, "L"),
                 (40, "XL"), (10, "X"), (9, "IX"), (5, "V"), (4, "IV"), (1, "I")):
        out, n = out + s * (n // v), n % v
    return out


def reference_modes(bridge, sensor_x_m: Any, n_modes: int = 3, *, sign_min_fraction: float = 0.25) -> ReferenceModes:
    """The bare beam's first modes at the sensors (:func:`vbi.beam.modes`).

    Parameters
    ----------
    bridge : vbi.parameters.Bridge
        The bridge.
    sensor_x_m : array_like
        Sensor positions, m.
    n_modes : int
        Number of modes.
    sign_min_fraction : float
        Sign rule of :func:`vbi.oma.fdd.normalise_shape`.
    """
    x = np.asarray(sensor_x_m, dtype=float)
    f, phi = beam.modes(bridge, n_modes)
    sh = normalise_shape((beam.interpolation_matrix(bridge, x) @ phi).T, x, sign_min_fraction=sign_min_fraction)
    return ReferenceModes(labels=tuple(roman(i + 1) for i in range(len(f))),
                          frequencies_hz=tuple(float(v) for v in f),
                          shapes=tuple(tuple(float(v) for v in row) for row in sh),
                          sensor_x_m=tuple(float(v) for v in x))


def match_modes(frequencies_hz: Sequence[float], reference_hz: Sequence[float], *,
                relative_tolerance: float = 0.05) -> list[int | None]:
    """For each reference frequency, the index of the detected peak matched to it (or None).

    Parameters
    ----------
    frequencies_hz, reference_hz : sequence of float
        Detected peaks and reference frequencies, Hz.
    relative_tolerance : float
        A pair counts if ``abs(f - f_ref) / f_ref <= relative_tolerance``.

    Notes
    -----
    Nearest first: pairs (peak, reference) are taken in increasing ``abs(f - f_ref) / f_ref``
    and a pair counts if within the tolerance and neither is taken yet.  For presentation
    only; the detection never sees the reference.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    ref = np.asarray(reference_hz, dtype=float)
    pairs = sorted((abs(f[i] - ref[j]) / ref[j], i, j) for i in range(len(f)) for j in range(len(ref)))
    out: list[int | None] = [None] * len(ref)
    used: set[int] = set()
    for d, i, j in pairs:
        if d <= relative_tolerance and out[j] is None and i not in used:
            out[j] = i
            used.add(i)
    return out


def match_modes_by_shape(frequencies_hz: Sequence[float], shapes: Any, reference_hz: Sequence[float],
                         reference_shapes: Any, *, relative_tolerance: float, min_mac: float) -> list[int | None]:
    """Match peaks to reference modes by frequency among the peaks of the mode's shape family.

    Parameters
    ----------
    frequencies_hz, shapes
        Detected peaks (Hz) and their shapes at the sensors, shape (peaks, channels).
    reference_hz, reference_shapes
        Reference frequencies (Hz; e.g. finite-element modes or their numerical shift) and
        shapes at the sensors, shape (channels, references), any scale.
    relative_tolerance : float
        Frequency tolerance of :func:`match_modes`.
    min_mac : float
        A peak belongs to reference ``n``'s family if its MAC with shape ``n`` exceeds this.

    Returns
    -------
    list of int or None
        For each reference, the index of the nearest family peak within the tolerance.

    Notes
    -----
    Above the first few modes several lie within a few per cent of each other; a peak is
    named after reference ``n`` only if its shape resembles mode ``n``'s (MAC > ``min_mac``)
    and it is the nearest such peak within the tolerance.  Each reference is matched on its
    own, so one peak can serve two references whose shapes agree.
    """
    shapes = np.asarray(shapes, dtype=float)
    ref_shapes = np.asarray(reference_shapes)
    out: list[int | None] = []
    for n, target in enumerate(reference_hz):
        family = [i for i in range(len(frequencies_hz)) if mac(shapes[i], ref_shapes[:, n]) > min_mac]
        k = match_modes([frequencies_hz[i] for i in family], [target], relative_tolerance=relative_tolerance)[0]
        out.append(None if k is None else family[k])
    return out


def _prefixed(section: str, fn, *args, **kwargs):
    """``fn(...)``, its ParameterError's key prefixed with the settings section (``ssi.max_order = ...``)."""
    try:
        return fn(*args, **kwargs)
    except ParameterError as exc:
        raise ParameterError(f"{section}.{exc}") from None


def identify_levels(x: Any, fs_hz: float, sensor_x_m: Any = None, *, settings: Settings,
                    noise_levels: Sequence[float] | None = None, seed: int | None = None,
                    exclusion_bands_hz: Iterable[Sequence[float]] = (), reference: ReferenceModes | None = None,
                    vehicle: VehicleBand | None = None, source: str = "", methods: Any = ("fdd",),
                    noise_definition: str | None = None) -> IdentificationTable:
    """Add noise at each level and identify by each method: the long-format table of one record.

    Parameters
    ----------
    x, fs_hz, sensor_x_m
        Clean record (samples x channels), sampling rate (Hz), sensor positions (m).
    settings : Settings
        Noise definition, FDD, detection, matching, EFDD and SSI settings.
    noise_levels : sequence of float, optional
        Levels ``p``; default ``settings.noise_levels``.
    seed : int, optional
        Noise seed (:func:`vbi.oma.noise.add_noise`); needed for any level > 0.
    exclusion_bands_hz : iterable of (low, high)
        Bands, Hz, whose peaks are labelled ``vehicle``.
    reference, vehicle : optional
        :class:`ReferenceModes` to name the peaks after (without: peaks numbered P1, P2, ...);
        a :class:`~vbi.oma.rest_test.VehicleBand` whose band is excluded.
    source : str
        What is identified (for the table).
    methods : str or sequence of str
        Any of ``"fdd"``, ``"efdd"``, ``"ssi"`` (:func:`check_methods`).
    noise_definition : str, optional
        Meaning of ``p`` (:data:`vbi.oma.noise.NOISE_DEFINITIONS`); default the settings'.

    Returns
    -------
    IdentificationTable
        Rows by level, then by method in the order given.

    Notes
    -----
    At each level the noisy record is analysed once by FDD at ``settings.resolution_hz`` and
    the detection rule (:func:`vbi.oma.detection.detect`); the FDD rows name the peaks
    (:func:`~vbi.oma.method_rows.mode_rows`).  EFDD takes the damping of each FDD peak from one more FDD of the
    same noisy record at ``efdd.resolution_hz`` (shared by all peaks; the detection's own if
    the resolutions agree).  SSI-cov (:func:`vbi.oma.ssi.ssi_cov`) analyses the same noisy
    record; its selected modes are named by the same mode-aware rule (:func:`~vbi.oma.method_rows.assign_modes`).
    Noise is drawn once per level (same seed for all methods).
    """
    a = validate.channels("x", x)
    fs_hz = validate.positive("fs_hz", fs_hz)
    xs = sensor_positions(sensor_x_m, a.shape[1])
    meth = check_methods(methods)
    levels = check_noise_levels(settings.noise_levels if noise_levels is None else noise_levels)
    definition = settings.noise_definition if noise_definition is None else validate.choice(
        "noise_definition", noise_definition, NOISE_DEFINITIONS)
    if any(p > 0 for p in levels) and seed is None:
        raise ParameterError("seed: a noise seed (int) is needed for noise levels > 0")
    bands = [tuple(b) for b in exclusion_bands_hz] + ([vehicle.band_hz] if vehicle is not None else [])
    if reference is not None and len(reference.sensor_x_m) != a.shape[1]:
        raise ParameterError(f"reference modes: given at {len(reference.sensor_x_m)} positions for {a.shape[1]} channels")
    if "efdd" in meth:
        _prefixed("efdd", segment_plan, a.shape[0], fs_hz, settings.efdd_resolution_hz, settings.overlap)
    t_mac = shape_mac_threshold(a.shape[1], settings.false_alarm_probability)
    tol = settings.match_relative_tolerance
    idents, rows = [], []
    for p in levels:
        noisy = add_noise(a, p, seed=seed, definition=definition) if p > 0 else a
        ident = identify(noisy, fs_hz, xs, settings=settings, exclusion_bands_hz=bands)
        idents.append(ident)
        fdd_rows = mode_rows(ident, reference, noise_level=p, relative_tolerance=tol, min_mac=t_mac)
        for mth in meth:
            if mth == "fdd":
                rows.extend(fdd_rows)
            elif mth == "efdd":
                spectra = ident.fdd
                if abs(settings.efdd_resolution_hz - settings.resolution_hz) > 1e-12:
                    spectra = fdd(noisy, fs_hz, **dict(settings.fdd_options(), resolution_hz=settings.efdd_resolution_hz))
                rows.extend(efdd_rows(fdd_rows, spectra, ident.resolution_hz, settings, xs))
            else:
                res = _prefixed("ssi", ssi_cov, noisy, fs_hz, sensor_x_m=xs, **settings.ssi_options())
                rows.extend(ssi_rows(res, reference, bands, noise_level=p, relative_tolerance=tol, min_mac=t_mac))
    return IdentificationTable(rows=tuple(rows), identifications=tuple(idents), sensor_x_m=tuple(float(v) for v in xs),
                               noise_levels=levels, noise_definition=definition, seed=seed,
                               resolution_hz=idents[0].resolution_hz, vehicle=vehicle, reference=reference,
                               settings=settings, source=source, methods=meth)


def identify_record(record, *, settings: Settings, noise_levels: Sequence[float] | None = None,
                    seed: int | None = None, source: str = "record", vehicle: bool = True, methods: Any = ("fdd",),
                    noise_definition: str | None = None, reference_damping: bool = False) -> IdentificationTable:
    """The study's identification of a simulation record (its ``vehicle_acc`` channels).

    Parameters
    ----------
    record : vbi.record.Record
        A ``RUN.npz`` record (checked with :func:`vbi.record.check_record`).
    settings : Settings
        Identification settings.
    noise_levels, seed : optional
        Levels ``p`` (default ``settings.noise_levels``) and the noise and rest-test seed
        (default the record's own).
    source : str
        Name of the record in messages and in the table.
    vehicle : bool
        Characterise the parked vehicle and exclude its band.
    methods, noise_definition
        As :func:`identify_levels`.
    reference_damping : bool
        Also report the true damping of the reference modes (:func:`vbi.modal.reference_damping`
        of the record's parameters: the coupled bridge with its parked vehicles; ~1.5 s).

    Notes
    -----
    The parked vehicle is characterised from the record's ``params.instrumented``
    (:func:`vbi.oma.rest_test.characterise_vehicle`, same ``fs``, the record's duration unless
    ``vehicle.duration_s``) and its band excluded; the peaks are named after the bare beam's
    first ``matching.n_reference_modes`` modes (:func:`reference_modes`).
    """
    check_record(record, source)
    params = record_parameters(record, source)
    seed = int(record.seed) if seed is None else validate.integer("seed", seed, lo=0)
    fs = float(record.fs)
    x = np.asarray(record.sensor_x, dtype=float)
    acc = np.asarray(record.vehicle_acc, dtype=float)
    try:
        ref = reference_modes(params.bridge, x, settings.n_reference_modes, sign_min_fraction=settings.sign_min_fraction)
        if reference_damping:
            from ..modal import reference_damping as truth
            z = truth(params, settings.n_reference_modes)
            ref = dataclasses.replace(ref, damping_ratios=tuple(z[n + 1][1] if n + 1 in z else math.nan
                                                                for n in range(len(ref.labels))))
        vb = None
        if vehicle:
            dur = settings.vehicle_duration_s or acc.shape[0] / fs
            vb = characterise_vehicle(params.instrumented, fs, dur, seed=seed, settings=settings)
        return identify_levels(acc, fs, x, noise_levels=noise_levels, seed=seed, settings=settings, reference=ref,
                               vehicle=vb, source=source, methods=methods, noise_definition=noise_definition)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
