"""Rows of the result table by method, and the mode-aware rule that names them.

:func:`assign_modes` decides which peak is which reference mode (band **and** shape, with the
a-priori MAC threshold of :func:`vbi.oma.thresholds.shape_mac_threshold`); :func:`mode_rows`
builds the FDD rows of one detection, :func:`efdd_rows` the EFDD rows from them and
:func:`ssi_rows` those of an SSI-cov result.  Composed by :func:`vbi.oma.study.identify_levels`.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np

from .. import validate
from .detection import Identification, Peak
from .efdd import efdd_mode
from .fdd import FddResult, mac
from .settings import Settings
from .ssi import SsiResult
from .table import METHODS, ModeRow, ReferenceModes
from .thresholds import shape_mac_threshold


def check_methods(methods: Any) -> tuple[str, ...]:
    """The identification methods asked for: one or more of :data:`~vbi.oma.table.METHODS`, each once.

    Parameters
    ----------
    methods : str or sequence of str
        ``"fdd"``, ``"efdd"``, ``"ssi"`` or several of them.

    Returns
    -------
    tuple of str
        In the order given.
    """
    items = (methods,) if isinstance(methods, str) else methods
    if not isinstance(items, (list, tuple)) or not items:
        validate.fail("method", methods, f"one or more of {', '.join(METHODS)}")
    out = tuple(validate.choice("method" if len(items) == 1 else f"method[{i}]", m, METHODS)
                for i, m in enumerate(items))
    if len(set(out)) != len(out):
        validate.fail("method", list(out), f"each of {', '.join(METHODS)} at most once")
    return out


def assign_modes(frequencies_hz: Sequence[float], shapes: Any, reference: ReferenceModes, *,
                 relative_tolerance: float, min_mac: float, strength: Sequence[float] | None = None
                 ) -> list[int | None]:
    """Which peak is which reference mode: the mode-aware rule.

    Parameters
    ----------
    frequencies_hz : sequence of float
        Frequencies of the accepted peaks (or SSI modes), Hz.
    shapes : array_like, shape (peaks, channels)
        Their real shapes at the sensors.
    reference : ReferenceModes
        The modes to name them after.
    relative_tolerance : float
        Mode ``n``'s band: ``abs(f - f_n) <= relative_tolerance * f_n``.
    min_mac : float
        ``t``: the peak's MAC with mode ``n``'s reference shape must be ``>= t``
        (:func:`vbi.oma.thresholds.shape_mac_threshold`).
    strength : sequence of float, optional
        If given (FDD: ``s1`` at the peak), the strongest qualifying peak is mode ``n``;
        otherwise the nearest in frequency (SSI).

    Returns
    -------
    list of int or None
        For each reference mode, the index of its peak; a peak is at most one mode.

    Notes
    -----
    A peak is mode ``n`` only if it lies in mode ``n``'s band **and** its shape agrees with
    mode ``n``'s: a peak of another shape in that band (a degraded estimate, another mode, a
    vehicle) is not named after mode ``n`` however near its frequency.  The frequency alone
    decided before (:func:`match_modes`).
    """
    f = np.asarray(frequencies_hz, dtype=float)
    shp = np.asarray(shapes, dtype=float).reshape(len(f), -1)
    used: set[int] = set()
    out: list[int | None] = []
    for fn, sn in zip(reference.frequencies_hz, reference.shapes):
        ok = [i for i in range(len(f)) if i not in used and abs(f[i] - fn) <= relative_tolerance * fn
              and mac(shp[i], np.asarray(sn)) >= min_mac]
        if not ok:
            out.append(None)
            continue
        i = max(ok, key=lambda i: strength[i]) if strength is not None else min(ok, key=lambda i: abs(f[i] - fn))
        used.add(i)
        out.append(i)
    return out


def _ref(reference: ReferenceModes | None, j: int) -> dict:
    if reference is None:
        return {}
    z = reference.damping_ratios
    return {"reference_hz": reference.frequencies_hz[j], "reference_shape": tuple(reference.shapes[j]),
            "reference_damping_ratio": None if z is None else z[j]}


def _peak_fields(p: Peak | None, ident: Identification, detected: bool) -> dict:
    """The FDD figures of a row (and its estimate if ``detected``)."""
    d = {"prominence_threshold": ident.prominence_threshold, "coherence_threshold": ident.coherence_threshold}
    if p is None:
        return d
    d.update(candidate_hz=p.frequency_hz, candidate_status=p.status, line=p.line, singular_value=p.singular_value,
             floor=p.floor, prominence_ratio=p.prominence_ratio, coherence_mac=p.coherence_mac,
             coherence_threshold=getattr(p, "coherence_threshold", ident.coherence_threshold),
             coherence_lag_lines=getattr(p, "coherence_lag_lines", ident.coherence_lag_lines))
    if detected:
        d.update(frequency_hz=p.frequency_hz, shape=p.shape)
    return d


def _with_mac(d: dict, shape, ref_shape, key: str = "mac") -> dict:
    if shape is not None and ref_shape is not None:
        d[key] = float(mac(np.asarray(shape), np.asarray(ref_shape)))
    return d


def mode_rows(ident: Identification, reference: ReferenceModes | None, *, noise_level: float,
              relative_tolerance: float = 0.05, min_mac: float | None = None) -> list[ModeRow]:
    """The FDD rows of one identification (method ``fdd``).

    Parameters
    ----------
    ident : Identification
        Detection result of one record at one noise level.
    reference : ReferenceModes or None
        Modes to name the peaks after; None: the detected peaks are numbered P1, P2, ...
    noise_level : float
        The level ``p`` the rows are labelled with.
    relative_tolerance : float
        Mode ``n``'s band (:func:`assign_modes`).
    min_mac : float, optional
        Reference-shape MAC threshold; default :func:`vbi.oma.thresholds.shape_mac_threshold`
        for the sensors at ``ident.false_alarm_probability``.

    Returns
    -------
    list of ModeRow
        Each reference mode (``detected``, or ``undetected`` with the candidate nearest to
        being it: in the band, the strongest by prominence), the vehicle peaks, then the
        other peaks (``unmatched``).
    """
    m = len(ident.sensor_x_m)
    t = shape_mac_threshold(m, ident.false_alarm_probability) if min_mac is None else float(min_mac)
    peaks = ident.peaks
    base = {"noise_level": noise_level, "method": "fdd"}
    rows: list[ModeRow] = []
    used: set[int] = set()
    if reference is not None:
        idx = assign_modes([p.frequency_hz for p in peaks], [p.shape for p in peaks], reference,
                           relative_tolerance=relative_tolerance, min_mac=t,
                           strength=[p.singular_value for p in peaks])
        for j, (lab, fr) in enumerate(zip(reference.labels, reference.frequencies_hz)):
            r = dict(base, mode=lab, mac_threshold=t, **_ref(reference, j))
            if idx[j] is not None:
                used.add(idx[j])
                p = peaks[idx[j]]
                r.update(status="detected", **_peak_fields(p, ident, True))
                rows.append(ModeRow(**_with_mac(_with_mac(r, p.shape, r["reference_shape"]), p.shape,
                                                r["reference_shape"], "candidate_mac")))
                continue
            near = [p for p in ident.candidates if abs(p.frequency_hz - fr) <= relative_tolerance * fr
                    and p.status != "merged"]
            best = max(near, key=lambda p: (p.status == "detected", p.prominence_ratio)) if near else None
            r.update(status="undetected", **_peak_fields(best, ident, False))
            rows.append(ModeRow(**_with_mac(r, None if best is None else best.shape, r["reference_shape"],
                                            "candidate_mac")))
    rows += [ModeRow(**base, mode="vehicle", status="vehicle", **_peak_fields(p, ident, True))
             for p in ident.vehicle_peaks]
    rest = [p for i, p in enumerate(peaks) if i not in used]
    rows += [ModeRow(**base, mode="unmatched" if reference is not None else f"P{k + 1}",
                     status="unmatched" if reference is not None else "detected", **_peak_fields(p, ident, True))
             for k, p in enumerate(rest)]
    return rows


def efdd_rows(fdd_rows: list[ModeRow], spectra: FddResult, detection_resolution_hz: float, settings: Settings,
               sensor_x_m: np.ndarray) -> list[ModeRow]:
    """EFDD of every FDD row with a frequency: the bell at the ``s1`` maximum of ``spectra``
    within one detection line of the FDD peak (:func:`vbi.oma.efdd.efdd_mode`)."""
    f, s1 = spectra.frequency_hz, spectra.s1
    df = spectra.resolution_hz
    out = []
    for r in fdd_rows:
        if r.frequency_hz is None:
            out.append(dataclasses.replace(r, method="efdd"))
            continue
        a = max(1, int(round((r.frequency_hz - detection_resolution_hz) / df)))
        b = min(len(f) - 2, int(round((r.frequency_hz + detection_resolution_hz) / df)))
        k0 = a + int(np.argmax(s1[a:b + 1]))
        e = efdd_mode(f, s1, spectra.first_vector, k0, nperseg=spectra.nperseg, window=spectra.window,
                      sensor_x_m=sensor_x_m, **settings.efdd_options())
        ok = e.status in ("ok", "lag_limit") and math.isfinite(e.damping_ratio)
        status = r.status if ok or r.status != "detected" else "undetected"
        out.append(dataclasses.replace(
            r, method="efdd", status=status, frequency_hz=e.frequency_hz if ok else None,
            damping_ratio=e.damping_ratio if ok else None, candidate_status=f"efdd_{e.status}",
            shape=r.shape if ok else None, mac=r.mac if ok else None))
    return out


def ssi_rows(res: SsiResult, reference: ReferenceModes | None, bands, *, noise_level: float,
              relative_tolerance: float, min_mac: float) -> list[ModeRow]:
    """Rows of the SSI-cov modes: named after the reference modes by :func:`assign_modes`
    (nearest qualifying mode), inside an exclusion band ``vehicle``, else unmatched / P1, P2, ..."""
    base = {"noise_level": noise_level, "method": "ssi"}
    modes = [md for md in res.modes if not any(lo <= md.frequency_hz <= hi for lo, hi in bands)]
    veh = [md for md in res.modes if md not in modes]

    def est(md):
        return {"frequency_hz": md.frequency_hz, "damping_ratio": md.damping_ratio, "shape": md.shape,
                "candidate_hz": md.frequency_hz, "candidate_status": "ssi_selected"}

    rows: list[ModeRow] = []
    used: set[int] = set()
    if reference is not None:
        idx = assign_modes([md.frequency_hz for md in modes], [md.shape for md in modes], reference,
                           relative_tolerance=relative_tolerance, min_mac=min_mac)
        for j, (lab, fr) in enumerate(zip(reference.labels, reference.frequencies_hz)):
            r = dict(base, mode=lab, mac_threshold=min_mac, **_ref(reference, j))
            if idx[j] is not None:
                used.add(idx[j])
                md = modes[idx[j]]
                r.update(status="detected", **est(md))
                rows.append(ModeRow(**_with_mac(_with_mac(r, md.shape, r["reference_shape"]), md.shape,
                                                r["reference_shape"], "candidate_mac")))
                continue
            near = [md for md in modes if abs(md.frequency_hz - fr) <= relative_tolerance * fr]
            best = min(near, key=lambda md: abs(md.frequency_hz - fr)) if near else None
            r["status"] = "undetected"
            if best is not None:
                r.update(candidate_hz=best.frequency_hz, candidate_status="ssi_selected")
            rows.append(ModeRow(**_with_mac(r, None if best is None else best.shape, r["reference_shape"],
                                            "candidate_mac")))
    rows += [ModeRow(**base, mode="vehicle", status="vehicle", **est(md)) for md in veh]
    rest = [md for i, md in enumerate(modes) if i not in used]
    rows += [ModeRow(**base, mode="unmatched" if reference is not None else f"P{k + 1}",
                     status="unmatched" if reference is not None else "detected", **est(md))
             for k, md in enumerate(rest)]
    return rows
