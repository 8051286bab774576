"""Study parameters: load ``parameters/*.yaml`` into validated, typed objects.

Every value has a checked type and range; a bad value raises :class:`ParameterError`
naming the key, the value and what is allowed.  Objects are frozen dataclasses, so a
parameter set is plain data: it can be hashed (:func:`digest`), written back to JSON
(:func:`to_dict`) and overridden key by key (:func:`override`).  The classes of the
file's sections (:class:`Bridge`, :class:`TrafficSettings`, ...) are defined in
:mod:`vbi.parameter_sections` and imported here.

All quantities are SI; the key names carry the unit.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from . import validate as v
from .errors import ParameterError
# read_yaml / yaml_load live in vbi.files; imported here for load() and parse_assignment()
from .files import read_yaml, yaml_load
# the sections' classes are used (and imported by other modules) from here
from .parameter_sections import (CONTACT_SHAPE_FUNCTIONS, ISO_CLASSES, Bridge, DamageZone,  # noqa: F401
                                 DriveBy, Instrumented, Integration, RecordSettings, Road, RoughnessSettings, TrafficSettings,
                                 VehicleClass)


@dataclass(frozen=True)
class Parameters:
    """The full parameter set of one simulation (one ``parameters/*.yaml`` file).

    Attributes
    ----------
    bridge : Bridge
    instrumented : Instrumented
    traffic : TrafficSettings
    road : Road
    roughness : RoughnessSettings
    integration : Integration
    record : RecordSettings
    seed : int
        Seed of the traffic and roughness draws (0 to 2^32 - 1).
    drive_by : DriveBy or None
        The instrumented vehicle crossing the bridge; None (the default): none.
    source : str
        The file the set was read from ("" if built in code); not compared.
    """
    bridge: Bridge
    instrumented: Instrumented
    traffic: TrafficSettings
    road: Road
    roughness: RoughnessSettings
    integration: Integration
    record: RecordSettings
    seed: int
    drive_by: DriveBy | None = None
    source: str = field(default="", compare=False)

    @property
    def bridge_x_m(self) -> tuple[float, ...]:
        """Bridge points recorded: ``record.bridge_x_m`` or the sensor positions."""
        return self.record.bridge_x_m if self.record.bridge_x_m is not None else self.instrumented.positions_m

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "") -> "Parameters":
        """Validate a whole parameter set (plain data, as :func:`to_dict` gives).

        Raises
        ------
        ParameterError
            For the first bad value, naming its key path, the value and what is allowed.
        """
        # "vbi_version" is written into records next to the parameters; it is not a parameter
        d = v.mapping("", d, ("bridge", "instrumented", "traffic", "road", "roughness", "integration", "record",
                              "seed"), optional=("vbi_version", "drive_by"))
        bridge = Bridge.from_dict(d["bridge"])
        params = cls(
            bridge=bridge,
            instrumented=Instrumented.from_dict(d["instrumented"]),
            traffic=TrafficSettings.from_dict(d["traffic"]),
            road=Road.from_dict(d["road"], bridge.length_m),
            roughness=RoughnessSettings.from_dict(d["roughness"]),
            integration=Integration.from_dict(d["integration"]),
            record=RecordSettings.from_dict(d["record"]),
            seed=v.integer("seed", d["seed"], lo=0, hi=2**32 - 1),
            drive_by=None if d.get("drive_by") is None else DriveBy.from_dict(d["drive_by"]),
            source=source,
        )
        params._check_consistency()
        return params

    def _check_consistency(self) -> None:
        L = self.bridge.length_m
        for i, x in enumerate(self.instrumented.positions_m):
            if not 0.0 < x < L:
                raise ParameterError(f"instrumented.positions_m[{i}] = {x!r}: must lie on the bridge, 0 < x < {L:g} m")
        if not self.bridge_x_m and not self.instrumented.positions_m:
            raise ParameterError("record.bridge_x_m = null: with no instrumented vehicles, give the bridge points to record")
        for i, x in enumerate(self.bridge_x_m):
            if not 0.0 <= x <= L:
                raise ParameterError(f"record.bridge_x_m[{i}] = {x!r}: must lie on the bridge, 0 <= x <= {L:g} m")
        k = max(self.bridge.damping_modes)
        if k > 2 * self.bridge.n_elements - 2:
            raise ParameterError(f"bridge.damping_modes = {list(self.bridge.damping_modes)!r}: "
                                 f"the mesh has only {2 * self.bridge.n_elements - 2} modes")


# --------------------------------------------------------------------------- I/O
def load(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Parameters:
    """Load and validate a parameter file.

    Parameters
    ----------
    path : str or pathlib.Path
        A YAML file such as ``parameters/paper.yaml`` (read with :func:`vbi.files.read_yaml`).
    overrides : mapping, optional
        ``{"section.key": value}`` replacements applied before validation
        (``{"roughness.iso_class": "A"}``); every key must exist in the file.

    Returns
    -------
    Parameters

    Raises
    ------
    ParameterError
        An unreadable or malformed file, an unknown override key or a bad value.
    """
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise ParameterError(f"{path}: must hold a mapping of parameter sections")
    if overrides:
        data = _apply(data, overrides)
    return Parameters.from_dict(data, source=str(path))


def default_path() -> Path:
    """``parameters/paper.yaml`` of this checkout (the paper's case)."""
    return Path(__file__).resolve().parent.parent / "parameters" / "paper.yaml"


def paper(**overrides: Any) -> Parameters:
    """The paper's parameter set (:func:`default_path`), optionally changed.

    Parameters
    ----------
    **overrides
        Replacements with ``__`` for the dots of the key path:
        ``paper(roughness__iso_class="A", bridge__n_elements=30)``.

    Returns
    -------
    Parameters
    """
    return load(default_path(), {k.replace("__", "."): v for k, v in overrides.items()})


# optional keys an override may add although the file leaves them out
_OPTIONAL_KEYS = ("bridge.damage", "bridge.contact_shape_functions", "drive_by")


def _apply(data: Mapping, overrides: Mapping[str, Any]) -> dict:
    out = json.loads(json.dumps(data))  # deep copy of plain data
    for key, value in overrides.items():
        parts = str(key).split(".")
        node = out
        for i, part in enumerate(parts[:-1]):
            if not isinstance(node, dict) or part not in node:
                raise ParameterError(f"--set {key}: unknown key {'.'.join(parts[:i + 1])!r}")
            node = node[part]
        if not isinstance(node, dict) or (parts[-1] not in node and key not in _OPTIONAL_KEYS):
            raise ParameterError(f"--set {key}: unknown key {key!r}")
        node[parts[-1]] = value
    return out


def as_generator(rng: Any):
    """A random stream from a Generator (passed through) or an integer seed.

    Parameters
    ----------
    rng : numpy.random.Generator or int
        The stream, or a seed >= 0 for ``numpy.random.default_rng``.

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    ParameterError
        ``rng = None: must be a numpy.random.Generator or an integer seed >= 0``.
    """
    import numpy as np
    allowed = "a numpy.random.Generator or an integer seed >= 0"
    if rng is None or isinstance(rng, bool):
        v.fail("rng", rng, allowed)
    try:
        return np.random.default_rng(rng)
    except (TypeError, ValueError):
        v.fail("rng", rng, allowed)


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse a ``--set key=value`` command-line override.

    Parameters
    ----------
    text : str
        ``section.key=value``; the value is read as YAML (``1e-3`` is a float, ``[1, 3]``
        a list, ``null`` None).

    Returns
    -------
    (str, object)
        The key path and the value.

    Raises
    ------
    ParameterError
        No ``=``, or a value that is not valid YAML.
    """
    if "=" not in text:
        raise ParameterError(f"--set {text!r}: must be key=value, e.g. roughness.iso_class=A")
    key, raw = text.split("=", 1)
    try:
        value = yaml_load(raw)
    except yaml.YAMLError:
        raise ParameterError(f"--set {text!r}: the value {raw!r} is not valid YAML") from None
    return key.strip(), value


def override(params: Parameters, **changes: Any) -> Parameters:
    """A copy of ``params`` with some values changed, revalidated.

    Parameters
    ----------
    params : Parameters
    **changes
        ``section__key=value`` (``__`` for the dots of the key path), e.g. ``seed=1``.

    Returns
    -------
    Parameters
    """
    data = to_dict(params)
    return Parameters.from_dict(_apply(data, {k.replace("__", "."): v for k, v in changes.items()}),
                                source=params.source)


def to_dict(params: Parameters) -> dict:
    """Plain-data form of a parameter set (lists, dicts, numbers), the inverse of
    :meth:`Parameters.from_dict`."""
    b = dataclasses.asdict(params.bridge)
    b["damping_modes"] = list(b["damping_modes"])
    # optional keys only when used: the plain data (and digests) of older sets stay the same
    b["damage"] = [dataclasses.asdict(z) for z in params.bridge.damage]
    if not b["damage"]:
        del b["damage"]
    inst = dataclasses.asdict(params.instrumented)
    inst["positions_m"] = list(inst["positions_m"])
    classes = {}
    for c in params.traffic.classes:
        cd = dataclasses.asdict(c)
        cd.pop("name")
        classes[c.name] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in cd.items()}
    rough = dataclasses.asdict(params.roughness)
    rough["class_levels_m3"] = dict(params.roughness.class_levels_m3)
    rec = params.record.bridge_x_m
    out = {
        "bridge": b,
        "instrumented": inst,
        "traffic": {"n_vehicles": params.traffic.n_vehicles, "classes": classes},
        "road": dataclasses.asdict(params.road),
        "roughness": rough,
        "integration": dataclasses.asdict(params.integration),
        "record": {"bridge_x_m": None if rec is None else list(rec)},
        "seed": params.seed,
    }
    if params.drive_by is not None:
        out["drive_by"] = {"speed_m_s": params.drive_by.speed_m_s,
                           "entry_times_s": list(params.drive_by.entry_times_s)}
    return out


def to_json(params: Parameters, version: str | None = None) -> str:
    """JSON of the parameter set; with ``version``, also the key ``vbi_version``."""
    d = to_dict(params)
    if version is not None:
        d["vbi_version"] = version
    return json.dumps(d, sort_keys=True)


def digest(params: Parameters, *extra: Any) -> str:
    """SHA-256 hex digest of the parameter set and of any extra plain data (JSON-able),
    for cache keys: equal parameter sets give equal digests."""
    h = hashlib.sha256(to_json(params).encode())
    for e in extra:
        h.update(json.dumps(e, sort_keys=True, default=str).encode())
    return h.hexdigest()
