"""Shared parts of the OMA result objects: mode arrays, CSV and JSON text (written atomically)."""
from __future__ import annotations

import numpy as np

from ..csvio import csv_text
from ..csvio import json_text as _json_text
from ..files import atomic_write


def csv_table(columns: list[str], rows: list[list], path=None) -> str:
    """CSV text (header + rows, floats as ``repr``, ``None`` as empty); written to ``path`` if given."""
    text = csv_text(columns, rows)
    if path is not None:
        atomic_write(path, text)
    return text


def positions(sensor_x_m) -> tuple[float, ...] | None:
    """Sensor positions (m) as the plain tuple a result keeps, or None."""
    return None if sensor_x_m is None else tuple(float(v) for v in np.ravel(sensor_x_m))


def shape_csv_columns(sensor_x_m, n_channels: int) -> list[str]:
    """Shape columns of a result's CSV: named after the sensor positions (``shape_x7.5``, ...,
    :func:`vbi.oma.detection.shape_columns`) when they are known, else ``shape_ch1``, ...
    (never ``s1``, ``s2``: those are the singular values)."""
    from .detection import shape_columns
    if sensor_x_m is not None and len(sensor_x_m) == n_channels:
        return shape_columns(sensor_x_m)
    return [f"shape_ch{j + 1}" for j in range(n_channels)]


def json_text(data: dict, path=None) -> str:
    """Indented JSON of plain data (NaN as null); written to ``path`` if given."""
    text = _json_text(data)
    if path is not None:
        atomic_write(path, text + "\n")
    return text


class ModeArrays:
    """``frequencies_hz`` and ``damping_ratios`` arrays of a result's ``modes``."""

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequency of each mode, Hz."""
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratio of each mode (fraction of critical)."""
        return np.array([m.damping_ratio for m in self.modes])
