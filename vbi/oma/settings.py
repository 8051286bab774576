"""The identification settings (``parameters/identification.yaml``) as one validated object.

:func:`load_settings` is the only place of :mod:`vbi.oma` that reads this file; the numeric
functions take a :class:`Settings` (or the few values they need) as an argument.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .. import validate
from ..errors import ParameterError
from ..files import read_yaml
from .fdd import DETRENDS, window_samples
from .noise import NOISE_DEFINITIONS, check_noise_levels

#: How the parked vehicle is excited in its rest test (:func:`vbi.oma.rest_test.parked_vehicle_response`).
EXCITATIONS = ("ground_acceleration", "body_force")

_ROOT = Path(__file__).resolve().parents[2]


def default_settings_path() -> Path:
    """``parameters/identification.yaml`` of this checkout."""
    return _ROOT / "parameters" / "identification.yaml"


@dataclass(frozen=True)
class Settings:
    """Identification settings; ``parameters/identification.yaml`` gives the origin of every value.

    Attributes
    ----------
    noise_levels : tuple of float
        Noise levels ``p`` (0.1 = 10 %), ``noise.levels``.
    noise_definition : str
        Meaning of ``p``, one of :data:`vbi.oma.noise.NOISE_DEFINITIONS`.
    resolution_hz : float
        FDD line spacing, Hz (``fdd.resolution_hz``; paper 0.06 Hz).
    window : str
        Welch window (``fdd.window``; paper Hanning).
    overlap : float
        Welch overlap fraction (``fdd.overlap``; paper 0.5).
    detrend : str
        Segment detrending, ``"constant"`` or ``"none"``.
    false_alarm_probability : float
        Family-wise false-alarm probability ``alpha`` of each detection test.
    floor_halfwidth_relative : float
        Half-width of the local-floor window relative to the frequency (-).
    floor_halfwidth_min_lines : int
        Minimum half-width of the local-floor window, lines.
    coherence_lag_lines : int or None
        Lag of the modal-coherence test, lines (None: from the window).
    band_hz : tuple
        Searched band ``(low, high)``, Hz; None for no limit.
    sign_min_fraction : float
        Components taking part in the sign rule of the shapes (-).
    vehicle_excitation : str
        Input of the rest test, one of :data:`EXCITATIONS`.
    vehicle_duration_s : float or None
        Rest-test duration, s (None: the record's).
    n_reference_modes : int
        Bare-beam modes the peaks are named after.
    match_relative_tolerance : float
        Mode ``n``'s band: a peak is a candidate for "mode n" if within this fraction of ``f_n``.
    efdd : dict
        Keyword arguments of :func:`vbi.oma.efdd.efdd_mode` (``efdd.*`` of the file; its own
        ``resolution_hz``, Hz, is not one of them): :meth:`efdd_options`.
    ssi : dict
        Keyword arguments of :func:`vbi.oma.ssi.ssi_cov` (``ssi.*``): :meth:`ssi_options`.
    source : str
        The file read (not compared).
    """
    noise_levels: tuple[float, ...]
    noise_definition: str
    resolution_hz: float
    window: str
    overlap: float
    detrend: str
    false_alarm_probability: float
    floor_halfwidth_relative: float
    floor_halfwidth_min_lines: int
    coherence_lag_lines: int | None
    band_hz: tuple[float | None, float | None]
    sign_min_fraction: float
    vehicle_excitation: str
    vehicle_duration_s: float | None
    n_reference_modes: int
    match_relative_tolerance: float
    efdd: dict = field(default_factory=dict, hash=False)
    ssi: dict = field(default_factory=dict, hash=False)
    source: str = field(default="", compare=False)

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "") -> "Settings":
        """Validate the nested mapping of ``identification.yaml``.

        Parameters
        ----------
        d : Mapping
            Sections ``noise``, ``fdd``, ``detection``, ``shape``, ``vehicle``, ``matching``,
            ``efdd``, ``ssi``, every key present and none unknown.
        source : str
            Where ``d`` came from (for messages and :attr:`source`).

        Returns
        -------
        Settings

        Raises
        ------
        ParameterError
            Naming the key, the value and what is allowed.
        """
        v = validate
        d = v.mapping(source or "identification settings", d,
                      ("noise", "fdd", "detection", "shape", "vehicle", "matching", "efdd", "ssi"))
        no = v.mapping("noise", d["noise"], ("levels", "definition"))
        fd = v.mapping("fdd", d["fdd"], ("resolution_hz", "window", "overlap", "detrend"))
        de = v.mapping("detection", d["detection"], ("false_alarm_probability", "floor_halfwidth_relative",
                                                     "floor_halfwidth_min_lines", "coherence_lag_lines", "band_hz"))
        sh = v.mapping("shape", d["shape"], ("sign_min_fraction",))
        ve = v.mapping("vehicle", d["vehicle"], ("excitation", "duration_s"))
        ma = v.mapping("matching", d["matching"], ("n_reference_modes", "relative_tolerance"))
        band = v.pair("detection.band_hz", de["band_hz"], lo=0.0, none_items=True, order="<",
                      names=("low", "high"), what="a pair [low, high] (Hz, null = no limit)")
        if band[1] is not None and band[1] <= 0:
            v.fail("detection.band_hz[1]", band[1], "a number > 0 or null")
        window = fd["window"]
        if not isinstance(window, str):
            v.fail("fdd.window", window, "a scipy.signal window name such as hann")
        try:
            window_samples(window, 16)
        except ParameterError:
            v.fail("fdd.window", window, "a window scipy.signal.get_window knows, such as hann")
        return cls(
            noise_levels=check_noise_levels(no["levels"], "noise.levels"),
            noise_definition=v.choice("noise.definition", no["definition"], NOISE_DEFINITIONS),
            resolution_hz=v.positive("fdd.resolution_hz", fd["resolution_hz"]),
            window=window,
            overlap=v.number("fdd.overlap", fd["overlap"], lo=0.0, hi=1.0, hi_open=True),
            detrend=v.choice("fdd.detrend", fd["detrend"], DETRENDS),
            false_alarm_probability=v.number("detection.false_alarm_probability", de["false_alarm_probability"],
                                             lo=0.0, hi=1.0, lo_open=True, hi_open=True),
            floor_halfwidth_relative=v.number("detection.floor_halfwidth_relative",
                                              de["floor_halfwidth_relative"], lo=0.0),
            floor_halfwidth_min_lines=v.integer("detection.floor_halfwidth_min_lines",
                                                de["floor_halfwidth_min_lines"], lo=1),
            coherence_lag_lines=v.integer("detection.coherence_lag_lines", de["coherence_lag_lines"], lo=1,
                                          none=True),
            band_hz=band,
            sign_min_fraction=v.number("shape.sign_min_fraction", sh["sign_min_fraction"], lo=0.0, hi=1.0,
                                       lo_open=True),
            vehicle_excitation=v.choice("vehicle.excitation", ve["excitation"], EXCITATIONS),
            vehicle_duration_s=v.positive("vehicle.duration_s", ve["duration_s"], none=True),
            n_reference_modes=v.integer("matching.n_reference_modes", ma["n_reference_modes"], lo=1, hi=50),
            match_relative_tolerance=v.number("matching.relative_tolerance", ma["relative_tolerance"], lo=0.0,
                                              lo_open=True, hi=0.5),
            efdd=_efdd_section(d["efdd"]),
            ssi=_ssi_section(d["ssi"]),
            source=source,
        )

    def to_dict(self) -> dict:
        """The nested mapping of ``identification.yaml`` (the inverse of :meth:`from_dict`)."""
        return {
            "noise": {"levels": list(self.noise_levels), "definition": self.noise_definition},
            "fdd": {"resolution_hz": self.resolution_hz, "window": self.window, "overlap": self.overlap,
                    "detrend": self.detrend},
            "detection": {"false_alarm_probability": self.false_alarm_probability,
                          "floor_halfwidth_relative": self.floor_halfwidth_relative,
                          "floor_halfwidth_min_lines": self.floor_halfwidth_min_lines,
                          "coherence_lag_lines": self.coherence_lag_lines,
                          "band_hz": list(self.band_hz)},
            "shape": {"sign_min_fraction": self.sign_min_fraction},
            "vehicle": {"excitation": self.vehicle_excitation, "duration_s": self.vehicle_duration_s},
            "matching": {"n_reference_modes": self.n_reference_modes,
                         "relative_tolerance": self.match_relative_tolerance},
            "efdd": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.efdd.items()},
            "ssi": dict(self.ssi),
        }

    def replace(self, **changes: Any) -> "Settings":
        """A copy with some fields changed, validated like a file (ParameterError if invalid)."""
        d = dataclasses.replace(self, **changes)
        return Settings.from_dict(d.to_dict(), source=self.source)

    def fdd_options(self) -> dict:
        """Keyword arguments of :func:`vbi.oma.fdd.fdd`: resolution, window, overlap, detrend."""
        return {"resolution_hz": self.resolution_hz, "window": self.window, "overlap": self.overlap,
                "detrend": self.detrend}

    def detection_options(self) -> dict:
        """Keyword arguments of the detection rule :func:`vbi.oma.detection.detect`."""
        return {"false_alarm_probability": self.false_alarm_probability,
                "floor_halfwidth_relative": self.floor_halfwidth_relative,
                "floor_halfwidth_min_lines": self.floor_halfwidth_min_lines,
                "coherence_lag_lines": self.coherence_lag_lines, "band_hz": self.band_hz,
                "sign_min_fraction": self.sign_min_fraction}


    def efdd_options(self) -> dict:
        """Keyword arguments of :func:`vbi.oma.efdd.efdd_mode` (bell, fit and window correction)."""
        return {k: v for k, v in self.efdd.items() if k != "resolution_hz"}

    @property
    def efdd_resolution_hz(self) -> float:
        """Line spacing of the EFDD's FDD, Hz (``efdd.resolution_hz``)."""
        return self.efdd["resolution_hz"]

    def ssi_options(self) -> dict:
        """Keyword arguments of :func:`vbi.oma.ssi.ssi_cov` (decimation, orders, stability, clustering)."""
        return dict(self.ssi)


_EFDD_KEYS = ("resolution_hz", "mac_threshold", "min_level", "amplitude_range", "correct_window",
              "min_bell_halfwidths")
_SSI_KEYS = ("decimation", "block_rows", "min_order", "max_order", "order_step", "frequency_tol", "damping_tol",
             "mac_min", "max_damping", "cluster_distance", "min_cluster_fraction")


def _efdd_section(e: Any) -> dict:
    """``efdd.*`` checked (types and ranges; the fit's own checks run in :mod:`vbi.oma.efdd`)."""
    v = validate
    e = v.mapping("efdd", e, _EFDD_KEYS)
    frac = {"lo": 0.0, "hi": 1.0, "lo_open": True, "hi_open": True}
    what = "[high, low] fractions of the correlation's maximum with 0 < low < high <= 1"
    hi, lo = v.pair("efdd.amplitude_range", e["amplitude_range"], lo=0.0, hi=1.0, lo_open=True, order="any",
                    names=("high", "low"), what=what)
    if not lo < hi:
        v.fail("efdd.amplitude_range", e["amplitude_range"], what)
    return {"resolution_hz": v.positive("efdd.resolution_hz", e["resolution_hz"]),
            "mac_threshold": v.number("efdd.mac_threshold", e["mac_threshold"], **frac),
            "min_level": v.number("efdd.min_level", e["min_level"], **frac),
            "amplitude_range": (hi, lo),
            "correct_window": v.boolean("efdd.correct_window", e["correct_window"]),
            "min_bell_halfwidths": v.number("efdd.min_bell_halfwidths", e["min_bell_halfwidths"], lo=0.0)}


def _ssi_section(s: Any) -> dict:
    """``ssi.*`` checked; whether the orders fit the Toeplitz matrix is checked by
    :func:`vbi.oma.ssi.ssi_cov`, which knows the channels and the record length."""
    v = validate
    s = v.mapping("ssi", s, _SSI_KEYS)
    out = {k: v.integer(f"ssi.{k}", s[k], lo=1) for k in ("decimation", "block_rows", "min_order", "order_step")}
    out["max_order"] = v.integer("ssi.max_order", s["max_order"], lo=out["min_order"])
    for k, hi in (("frequency_tol", 1.0), ("damping_tol", None), ("mac_min", 1.0), ("max_damping", 1.0),
                  ("cluster_distance", 2.0), ("min_cluster_fraction", 1.0)):
        out[k] = v.number(f"ssi.{k}", s[k], lo=0.0, lo_open=True, hi=hi, hi_open=k in ("frequency_tol", "mac_min"))
    return {k: out[k] for k in _SSI_KEYS}


def load_settings(path: str | os.PathLike | None = None) -> Settings:
    """Read and validate the identification settings.

    Parameters
    ----------
    path : path-like, optional
        A settings file; default :func:`default_settings_path`.

    Returns
    -------
    Settings
    """
    p = Path(path) if path is not None else default_settings_path()
    return Settings.from_dict(read_yaml(p, "identification settings"), source=str(p))
