"""The study's long-format result table: one row per mode (or peak), noise level and method.

:class:`ModeRow` is one line, :class:`IdentificationTable` the table of one record with what is
behind it (the detections, the parked vehicle, the reference modes, the settings).  The CSV
columns (:meth:`IdentificationTable.columns`) carry the sensor positions in the shape columns
(``shape_x7.5``, ``shape_x15``, ...; :func:`shape_columns`).  Built by :mod:`vbi.oma.study`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..csvio import csv_text, json_text
from ..files import atomic_write
from .detection import Identification, reference_columns, shape_columns
from .rest_test import VehicleBand
from .settings import Settings

#: Identification methods of the study layer (:func:`vbi.oma.study.identify_levels`).
METHODS = ("fdd", "efdd", "ssi")


@dataclass(frozen=True)
class ReferenceModes:
    """Theoretical modes at the sensors, to name the identified peaks: ``labels`` ("I", "II",
    ...), ``frequencies_hz`` (Hz), ``shapes`` at the sensors (normalised like the identified
    ones), the ``sensor_x_m`` (m) and optionally the true ``damping_ratios`` (-, e.g.
    :func:`vbi.modal.reference_damping`), reported next to the estimates."""
    labels: tuple[str, ...]
    frequencies_hz: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]
    sensor_x_m: tuple[float, ...]
    damping_ratios: tuple[float, ...] | None = None


@dataclass(frozen=True)
class ModeRow:
    """One line of the long-format result table: one mode or peak, one noise level, one method.

    ``method`` is one of :data:`METHODS`; ``mode`` "I", "II", ... (a reference mode),
    "vehicle" (inside the parked vehicle's band), "unmatched" (no reference mode of that band
    and shape) or, without reference modes, "P1", "P2", ... (peaks numbered by frequency);
    ``status`` detected, undetected, vehicle or unmatched.  ``frequency_hz`` (Hz),
    ``damping_ratio`` (-, EFDD and SSI only), ``shape`` and ``mac`` (with the reference shape)
    are None when undetected.  ``candidate_*``, ``line`` and the figures of the tests
    (:class:`vbi.oma.detection.Peak`) are those of the peak or, for an undetected mode, of the
    candidate that came nearest (why it failed: ``candidate_status`` and ``candidate_mac``
    against ``mac_threshold``); SSI rows leave the FDD figures empty.
    """
    noise_level: float
    method: str
    mode: str
    status: str
    reference_hz: float | None = None
    frequency_hz: float | None = None
    damping_ratio: float | None = None
    reference_damping_ratio: float | None = None
    candidate_hz: float | None = None
    candidate_status: str | None = None
    line: int | None = None
    shape: tuple[float, ...] | None = None
    reference_shape: tuple[float, ...] | None = None
    mac: float | None = None
    candidate_mac: float | None = None
    mac_threshold: float | None = None
    singular_value: float | None = None
    floor: float | None = None
    prominence_ratio: float | None = None
    prominence_threshold: float | None = None
    coherence_mac: float | None = None
    coherence_threshold: float | None = None
    coherence_lag_lines: int | None = None

    @property
    def mac_theory(self) -> float | None:
        """Former name of :attr:`mac`."""
        return self.mac


_HEAD = ("noise_level", "method", "mode", "status", "reference_hz", "frequency_hz", "damping_ratio",
         "reference_damping_ratio", "candidate_hz", "candidate_status", "line")
_FIGURES = ("mac", "candidate_mac", "mac_threshold", "singular_value", "floor", "prominence_ratio",
            "prominence_threshold", "coherence_mac", "coherence_threshold", "coherence_lag_lines")


@dataclass(frozen=True)
class IdentificationTable:
    """Identification of one record at several noise levels by one or more methods (long format).

    ``rows`` is the table; ``identifications`` holds one :class:`~vbi.oma.detection.Identification`
    (the FDD detection) per level of ``noise_levels`` (same order), ``methods`` the methods
    run, ``vehicle`` the rest test whose band was excluded, ``reference`` the modes the peaks
    are named after, ``settings`` those used (not compared); ``noise_definition``, ``seed``,
    ``resolution_hz`` (Hz), ``sensor_x_m`` (m) and ``source`` describe the run.
    """
    rows: tuple[ModeRow, ...]
    identifications: tuple[Identification, ...]
    sensor_x_m: tuple[float, ...]
    noise_levels: tuple[float, ...]
    noise_definition: str
    seed: int | None
    resolution_hz: float
    vehicle: VehicleBand | None = None
    reference: ReferenceModes | None = None
    settings: Settings | None = field(default=None, compare=False)
    source: str = ""
    methods: tuple[str, ...] = ("fdd",)

    def columns(self) -> list[str]:
        """CSV columns: the head, ``shape_x..`` and ``reference_x..`` (sensor positions), the figures."""
        return (list(_HEAD) + shape_columns(self.sensor_x_m) + reference_columns(self.sensor_x_m)
                + list(_FIGURES))

    def records(self) -> list[dict]:
        """Rows as flat dicts with :meth:`columns` as keys."""
        sc, rc = shape_columns(self.sensor_x_m), reference_columns(self.sensor_x_m)
        out = []
        for r in self.rows:
            d = {k: getattr(r, k) for k in _HEAD}
            d.update({c: None if r.shape is None else r.shape[i] for i, c in enumerate(sc)})
            d.update({c: None if r.reference_shape is None else r.reference_shape[i] for i, c in enumerate(rc)})
            d.update({k: getattr(r, k) for k in _FIGURES})
            out.append(d)
        return out

    def row(self, mode: str, noise_level: float, method: str = "fdd") -> ModeRow | None:
        """The first row of ``mode`` at ``noise_level`` by ``method`` (None if there is none)."""
        for r in self.rows:
            if (r.mode == mode and r.method == method and r.noise_level is not None
                    and abs(r.noise_level - noise_level) < 1e-9):
                return r
        return None

    def frequency(self, mode: str, noise_level: float, method: str = "fdd") -> float | None:
        """Identified frequency of ``mode`` at ``noise_level``, Hz (None if undetected)."""
        return getattr(self.row(mode, noise_level, method), "frequency_hz", None)

    def damping(self, mode: str, noise_level: float, method: str) -> float | None:
        """Identified damping ratio of ``mode`` at ``noise_level`` by ``method`` (EFDD, SSI), -."""
        return getattr(self.row(mode, noise_level, method), "damping_ratio", None)

    def shape(self, mode: str, noise_level: float, method: str = "fdd") -> tuple[float, ...] | None:
        """Identified shape of ``mode`` at ``noise_level`` (None if undetected)."""
        return getattr(self.row(mode, noise_level, method), "shape", None)

    def csv_text(self) -> str:
        """The long-format table as CSV text."""
        cols = self.columns()
        return csv_text(cols, [[d[c] for c in cols] for d in self.records()])

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write :meth:`csv_text` atomically; returns the path."""
        return atomic_write(path, self.csv_text())

    def to_dict(self) -> dict:
        """Everything as plain data; each identification is labelled with its noise level."""
        ref = self.reference
        return {"source": self.source, "sensor_x_m": list(self.sensor_x_m), "noise_levels": list(self.noise_levels),
                "noise_definition": self.noise_definition, "seed": self.seed, "resolution_hz": self.resolution_hz,
                "methods": list(self.methods),
                "vehicle": None if self.vehicle is None else self.vehicle.to_dict(),
                "reference": None if ref is None else {
                    "labels": list(ref.labels), "frequencies_hz": list(ref.frequencies_hz),
                    "shapes": [list(s) for s in ref.shapes],
                    "damping_ratios": None if ref.damping_ratios is None else list(ref.damping_ratios)},
                "settings": None if self.settings is None else self.settings.to_dict(),
                "identifications": [{"noise_level": p, **i.to_dict()}
                                    for p, i in zip(self.noise_levels, self.identifications)],
                "rows": self.records()}

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """:meth:`to_dict` as JSON text, written atomically to ``path`` if given."""
        text = json_text(self.to_dict())
        if path is not None:
            atomic_write(path, text + "\n")
        return text


def row_values(row: ModeRow) -> dict[str, Any]:
    """The fields of a row as a dict (for building a variant with :func:`dataclasses.replace`)."""
    return {k: getattr(row, k) for k in ModeRow.__dataclass_fields__}
