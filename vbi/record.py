"""A simulation record: the channels one run produced, as plain arrays (RUN.npz).

Keys of RUN.npz (all SI):

- ``fs``: sampling rate (Hz) = 1 / integration.dt_s
- ``vehicle_acc``: (samples, n_sensors) body acceleration of the instrumented vehicles, m/s^2
- ``sensor_x``: (n_sensors,) their positions along the bridge, m
- ``bridge_acc``: (samples, n_points) bridge vertical acceleration at ``bridge_x``, m/s^2
- ``bridge_disp``: (samples, n_points) bridge vertical displacement (upward +), m
- ``bridge_x``: (n_points,) the recorded bridge points, m
- ``seed``: the traffic/roughness seed
- ``params``: the full parameter set as JSON, with the key ``vbi_version``
- ``version``: the vbi version that wrote the record
- ``driveby_acc``: only with ``drive_by``: (samples, n_crossings) body acceleration of each
  drive-by crossing, m/s^2 (zero before its entry and after its exit)
- ``driveby_x``: only with ``drive_by``: (samples, n_crossings) its position, m (NaN off the road)

Sample ``k`` is at time ``k / fs``; sample 0 is the static equilibrium under the parked vehicles.
"""
from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import validate as v
from .errors import InputFileError, ParameterError
from .files import atomic_path

_KEYS = ("fs", "vehicle_acc", "sensor_x", "bridge_acc", "bridge_disp", "bridge_x", "seed", "params", "version")
_OPTIONAL = ("driveby_acc", "driveby_x")   # written only when present (drive_by)


@dataclass
class Record:
    """The channels of one run and what produced them (the content of RUN.npz).

    Attributes
    ----------
    fs : float
        Sampling rate, Hz (``1 / integration.dt_s``).
    vehicle_acc : numpy.ndarray
        (samples, n_sensors) vertical acceleration of the instrumented vehicles' bodies, m/s^2.
    sensor_x : numpy.ndarray
        (n_sensors,) positions of the instrumented vehicles along the bridge, m.
    bridge_acc : numpy.ndarray
        (samples, n_points) vertical acceleration of the deck at ``bridge_x``, m/s^2.
    bridge_disp : numpy.ndarray
        (samples, n_points) vertical displacement of the deck at ``bridge_x`` (upward +), m.
    bridge_x : numpy.ndarray
        (n_points,) the recorded bridge points, m.
    seed : int
        The traffic and roughness seed of the run.
    params : str
        The full parameter set as JSON (:func:`vbi.parameters.to_json`, with ``vbi_version``).
    version : str
        The vbi version that wrote the record.
    driveby_acc, driveby_x : numpy.ndarray or None
        (samples, n_crossings) body acceleration (m/s^2) and position (m, NaN off the road)
        of the drive-by crossings; None without ``drive_by``.

    Notes
    -----
    Sample ``k`` is at time ``k / fs``; sample 0 is the static equilibrium under the
    parked vehicles.  :meth:`save` then :meth:`load` gives back bit-identical arrays.
    """
    fs: float
    vehicle_acc: np.ndarray
    sensor_x: np.ndarray
    bridge_acc: np.ndarray
    bridge_disp: np.ndarray
    bridge_x: np.ndarray
    seed: int
    params: str
    version: str
    driveby_acc: np.ndarray | None = None
    driveby_x: np.ndarray | None = None

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return self.vehicle_acc.shape[0]

    @property
    def duration_s(self) -> float:
        """Time of the last sample, s (sample 0 is at t = 0)."""
        return (self.n_samples - 1) / self.fs

    @property
    def time_s(self) -> np.ndarray:
        """Time of each sample, s: ``arange(n_samples) / fs``."""
        return np.arange(self.n_samples) / self.fs

    @property
    def parameters(self) -> dict:
        """The parameter set as plain data (``params`` parsed)."""
        return json.loads(self.params)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the record as an uncompressed ``.npz``, atomically.

        Parameters
        ----------
        path : str or os.PathLike
            Target file; ``.npz`` is appended if the name does not end with it.  Its folder
            is created if needed.

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        InputFileError
            The target is a folder or cannot be written; nothing is left behind then
            (:func:`vbi.files.atomic_path`).
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        with atomic_path(path) as tmp:
            np.savez(tmp, fs=np.float64(self.fs), vehicle_acc=self.vehicle_acc, sensor_x=self.sensor_x,
                     bridge_acc=self.bridge_acc, bridge_disp=self.bridge_disp, bridge_x=self.bridge_x,
                     seed=np.int64(self.seed), params=np.str_(self.params), version=np.str_(self.version),
                     **{k: getattr(self, k) for k in _OPTIONAL if getattr(self, k) is not None})
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Record":
        """Read a record written by :meth:`save`, checking its structure.

        Parameters
        ----------
        path : str or os.PathLike
            A RUN.npz.

        Returns
        -------
        Record

        Raises
        ------
        InputFileError
            One line naming the file: no such file, not an ``.npz`` archive, keys missing, or
            a key of the wrong kind (e.g. ``"RUN.npz: fs = 0: must be a number > 0"``,
            channels that are not 2-D arrays of numbers, a sample count or a number of
            positions that does not match the channels).  Finiteness of the samples is left
            to the methods that use them.
        """
        if not Path(path).exists():
            raise InputFileError(f"{path}: no such record file")
        if Path(path).is_dir():
            raise InputFileError(f"{path}: is a directory, not a record file")
        try:
            if not zipfile.is_zipfile(path):
                raise InputFileError(f"{path}: not a vbi record (not an .npz archive)")
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in _KEYS if k not in z.files]
                if missing:
                    raise InputFileError(f"{path}: not a vbi record (missing {', '.join(missing)})")
                data = {k: z[k] for k in _KEYS + _OPTIONAL if k in z.files}
        except InputFileError:
            raise
        except Exception as exc:  # zip/format errors, unreadable file
            raise InputFileError(f"{path}: cannot read record ({exc})") from None
        return cls(**_checked(str(path), data))


def _checked(where: str, z: dict) -> dict:
    """The fields of a record from the arrays of its file, each checked."""
    def key(k: str) -> str:
        return f"{where}: {k}"

    def numeric(k: str, ndim: int, what: str) -> np.ndarray:
        a = z[k]
        if a.dtype.kind not in "iuf" or a.ndim != ndim:
            v.fail(key(k), a, f"a {ndim}-D array of numbers ({what})", error=InputFileError)
        return a

    def text(k: str) -> str:
        if z[k].dtype.kind != "U" or z[k].ndim != 0:
            v.fail(key(k), z[k], "a text", error=InputFileError)
        return str(z[k])

    out = {
        "fs": v.positive(key("fs"), z["fs"][()], error=InputFileError),
        "vehicle_acc": numeric("vehicle_acc", 2, "samples x sensors"),
        "sensor_x": numeric("sensor_x", 1, "one position per sensor"),
        "bridge_acc": numeric("bridge_acc", 2, "samples x bridge points"),
        "bridge_disp": numeric("bridge_disp", 2, "samples x bridge points"),
        "bridge_x": numeric("bridge_x", 1, "one position per bridge point"),
        "seed": v.integer(key("seed"), z["seed"][()], error=InputFileError),
        "params": text("params"),
        "version": text("version"),
    }
    n = out["vehicle_acc"].shape[0]
    shapes = {"vehicle_acc": (n, out["sensor_x"].size),
              "bridge_acc": (n, out["bridge_x"].size), "bridge_disp": (n, out["bridge_x"].size)}
    if any(k in z for k in _OPTIONAL):
        if not all(k in z for k in _OPTIONAL):
            raise InputFileError(f"{where}: not a vbi record (give both or none of {', '.join(_OPTIONAL)})")
        for k in _OPTIONAL:
            out[k] = numeric(k, 2, "samples x crossings")
        shapes.update({k: (n, out["driveby_acc"].shape[1]) for k in _OPTIONAL})
    for k, want in shapes.items():
        if out[k].shape != want:
            raise InputFileError(f"{key(k)} has shape {out[k].shape}: must be {want} "
                                 f"({n} samples, one column per position)")
    try:
        ok = isinstance(json.loads(out["params"]), dict)
    except ValueError:
        ok = False
    if not ok:
        v.fail(key("params"), out["params"], "the parameter set as a JSON object", error=InputFileError)
    return out


def record_parameters(record: Record, source: str = "record"):
    """The parameter set stored in a record.

    Parameters
    ----------
    record : Record
        A record (its ``params`` JSON).
    source : str
        Name of the record in messages.

    Returns
    -------
    vbi.parameters.Parameters

    Raises
    ------
    InputFileError
        If ``params`` is not JSON or not a valid parameter set.
    """
    from .parameters import Parameters  # the record module stays free of the parameter schema
    try:
        data = json.loads(record.params)
    except (TypeError, ValueError):
        raise InputFileError(f"{source}: its params field is not valid JSON") from None
    try:
        return Parameters.from_dict(data, source=source)
    except ParameterError as exc:
        raise InputFileError(f"{source}: its stored parameters are invalid ({exc})") from None


def check_record(record: Record, source: str = "record") -> None:
    """Check that a record's vehicle channels can be identified.

    Parameters
    ----------
    record : Record
        A record, e.g. from :meth:`Record.load`.
    source : str
        Name of the record in messages (``"<source>: vehicle_acc ..."``).

    Raises
    ------
    InputFileError
        If ``fs`` is not a sampling rate > 0, ``vehicle_acc`` is not a finite numeric
        (samples, sensors) array, or ``sensor_x`` does not give one position per channel.
    """
    v.positive(f"{source}: fs", record.fs, error=InputFileError)
    acc = v.channels(f"{source}: vehicle_acc", record.vehicle_acc, error=InputFileError)
    x = v.array(f"{source}: sensor_x", record.sensor_x, error=InputFileError)
    if x.size != acc.shape[1]:
        raise InputFileError(f"{source}: sensor_x has {x.size} positions but vehicle_acc has {acc.shape[1]} channels")
