"""Stabilisation diagram and automatic selection of stable poles (for SSI-cov, :mod:`vbi.oma.ssi`).

Input: the poles ``(f_hz, zeta, shapes)`` of a parametric identification at model orders
``n_min .. n_max`` (e.g. :func:`vbi.oma.ssi.modal_parameters` for each order).

1. *Stabilisation diagram* (:func:`stabilisation_diagram`): a pole of order ``n`` is compared
   with the pole of the previous order nearest in frequency; it is stable in frequency if
   ``|df| / f < frequency_tol`` (1 %), in damping if ``|dzeta| / zeta < damping_tol`` (5 %) and
   in shape if ``MAC > mac_min`` (0.98); *physical* if ``0 < zeta < max_damping`` (20 %).
   Damping estimates scatter about 10x more than frequencies (Reynders 2012), hence 5 % vs 1 %;
   MAC 0.98 is Peeters & De Roeck's ``1 - MAC < 2 %``.
2. *Automatic selection* (:func:`select_modes`; Magalhaes, Cunha & Caetano 2009): stable,
   physical poles inside ``band_hz`` are grouped by agglomerative hierarchical clustering
   (average linkage) with the distance ``d_ij = |f_i - f_j| / max(f_i, f_j) + 1 - MAC_ij``,
   cut at ``cluster_distance`` (0.02: 1 % in frequency plus MAC 0.99).  In each cluster at most
   one pole per order is kept (the one nearest the cluster's median frequency).  A cluster is
   a mode if it holds poles of at least ``min_cluster_fraction`` (40 %) of the orders at which
   a pole can be stable (all but the lowest): a physical mode is found again and again as the
   order grows, a spurious pole is not.  The bound is set from the spurious clusters: on the
   study's records (12 seeds, 0-60 % noise, std and peak definitions, orders 2..80) the largest
   cluster that is not a mode of the coupled system (bridge modes I-III, the parked vehicles'
   bounce) held 8 of the 39 orders (21 %), on white noise at most 4 (10 %); 40 % keeps a factor
   2 above that, while 50 % loses weak modes that appear only at higher orders (mode III at
   30 % noise in 3 of 12 seeds).  Mode: median frequency and damping, shape = mean of the
   members' unit shapes after aligning their phase to the first; scatter: standard deviations
   of ``f`` and ``zeta`` over the members.

References
----------
Peeters & De Roeck (1999), Mech. Syst. Signal Process. 13(6) 855-878 (stability criteria).
Reynders (2012), Arch. Comput. Methods Eng. 19 51-124 (uncertainty; automation).
Magalhaes, Cunha & Caetano (2009), Online automatic identification of the modal parameters of a
long span arch bridge, Mech. Syst. Signal Process. 23(2) 316-329 (clustering).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Sequence

import numpy as np

from .fdd import mac, normalise_shape
from ._results import csv_table


# ============================================================================ 1. diagram
@dataclass(frozen=True)
class StabilisationDiagram:
    """Every oscillating pole at every order, with its stability flags (one entry per pole)."""
    orders: tuple[int, ...]
    order: np.ndarray              # model order of the pole
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shape: np.ndarray              # (poles, channels) complex, unit norm
    physical: np.ndarray           # 0 < zeta < max_damping
    stable_frequency: np.ndarray   # vs the nearest pole of the previous order
    stable_damping: np.ndarray
    stable_shape: np.ndarray
    cluster: np.ndarray            # index of the selected mode the pole belongs to, -1 if none

    @property
    def stable(self) -> np.ndarray:
        """Physical and stable in frequency, damping and shape."""
        return self.physical & self.stable_frequency & self.stable_damping & self.stable_shape

    _COLUMNS = ("order", "frequency_hz", "damping_ratio", "physical", "stable_frequency", "stable_damping",
                "stable_shape", "stable", "mode")

    def _rows(self) -> list[list]:
        flags = (self.physical, self.stable_frequency, self.stable_damping, self.stable_shape, self.stable)
        return [[int(self.order[k]), float(self.frequency_hz[k]), float(self.damping_ratio[k])]
                + [bool(f[k]) for f in flags] + [int(self.cluster[k])] for k in range(len(self.order))]

    def to_dict(self) -> dict:
        """``orders`` and one dict per pole (order, f, zeta, flags, mode; shapes left out)."""
        return {"orders": list(self.orders), "poles": [dict(zip(self._COLUMNS, r)) for r in self._rows()]}

    def to_csv(self, path=None) -> str:
        """One row per pole: order, f, zeta, the flags (0/1), the selected mode (-1: none)."""
        rows = [[int(v) if isinstance(v, bool) else v for v in r] for r in self._rows()]
        return csv_table(list(self._COLUMNS), rows, path)


def stabilisation_diagram(poles: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], orders: Sequence[int], *,
                          frequency_tol: float = 0.01, damping_tol: float = 0.05, mac_min: float = 0.98,
                          max_damping: float = 0.2) -> StabilisationDiagram:
    """Stability flags of the poles ``(f, zeta, shapes)`` of each order (module docstring, 1).

    Parameters
    ----------
    poles : sequence of (f_hz, zeta, shapes)
        One per order, as :func:`vbi.oma.ssi.modal_parameters` returns them (Hz, -, complex
        unit shapes of shape (poles, channels)).
    orders : sequence of int
        The model orders, increasing.
    frequency_tol, damping_tol : float
        Bounds on ``|df| / f`` and ``|dzeta| / zeta`` with respect to the previous order's
        pole nearest in frequency.
    mac_min : float
        Lower bound on the MAC with that pole.
    max_damping : float
        Physical poles have ``0 < zeta < max_damping``.

    Returns
    -------
    StabilisationDiagram
        All poles, in order of model order; the poles of the lowest order are never stable.
    """
    cols = {k: [] for k in ("order", "f", "z", "phi", "sf", "sd", "ss")}
    prev = None
    for n, (f, z, phi) in zip(orders, poles):
        sf = np.zeros(len(f), bool)
        sd, ss = sf.copy(), sf.copy()
        if prev is not None and len(prev[0]) and len(f):
            pf, pz, pphi = prev
            j = np.argmin(np.abs(f[:, None] - pf[None, :]), axis=1)
            sf = np.abs(f - pf[j]) < frequency_tol * f
            sd = np.abs(z - pz[j]) < damping_tol * np.abs(z)
            ss = mac(phi, pphi[j]) > mac_min
        for key, v in zip(cols, (np.full(len(f), n), f, z, phi, sf, sd, ss)):
            cols[key].append(v)
        prev = (f, z, phi)
    cat = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    m = poles[0][2].shape[1] if len(poles) else 0
    z = cat["z"]
    return StabilisationDiagram(
        orders=tuple(int(n) for n in orders), order=cat["order"].astype(int), frequency_hz=cat["f"],
        damping_ratio=z, shape=cat["phi"].reshape(-1, m).astype(complex), physical=(z > 0) & (z < max_damping),
        stable_frequency=cat["sf"].astype(bool), stable_damping=cat["sd"].astype(bool),
        stable_shape=cat["ss"].astype(bool), cluster=np.full(len(z), -1))


# ============================================================================ 2. selection
@dataclass(frozen=True)
class SelectedMode:
    """One selected mode: the representative of a cluster of stable poles."""
    frequency_hz: float            # median over the cluster
    damping_ratio: float           # median over the cluster
    shape: tuple[float, ...]       # real, normalised like the FDD shapes (vbi.oma.fdd.normalise_shape)
    shape_complex: tuple[complex, ...]  # mean of the aligned unit shapes
    n_poles: int                   # cluster size (one pole per order at most)
    frequency_std_hz: float
    damping_std: float
    min_order: int
    max_order: int

    def to_dict(self) -> dict:
        """Plain data (JSON-ready); the complex shape as [real, imaginary] pairs."""
        d = asdict(self)
        d["shape"] = list(self.shape)
        d["shape_complex"] = [[c.real, c.imag] for c in self.shape_complex]
        return d


def _aligned_mean(phi: np.ndarray) -> np.ndarray:
    """Mean of unit shapes after rotating each onto the phase of the first."""
    c = phi @ phi[0].conj()
    rot = np.where(np.abs(c) > 0, c.conj() / np.where(np.abs(c) > 0, np.abs(c), 1.0), 1.0)
    mean = (phi * rot[:, None]).mean(axis=0)
    return mean / np.linalg.norm(mean)


def select_modes(diagram: StabilisationDiagram, *, band_hz: tuple[float, float] = (0.0, math.inf),
                 cluster_distance: float = 0.02, min_cluster_fraction: float = 0.4,
                 sensor_x_m: Any = None) -> tuple[tuple[SelectedMode, ...], np.ndarray]:
    """Automatic selection of the stable poles (module docstring, 2; Magalhaes et al. 2009).

    Parameters
    ----------
    diagram : StabilisationDiagram
    band_hz : (float, float)
        Only stable poles with ``band_hz[0] <= f <= band_hz[1]`` (Hz) are clustered.
    cluster_distance : float
        Cut height of the average-linkage tree in ``d = |df| / max(f) + 1 - MAC``.
    min_cluster_fraction : float
        A cluster is a mode if it has poles at ``>= min_cluster_fraction`` of the orders at
        which a pole can be stable (all but the lowest).
    sensor_x_m : array_like, optional
        Sensor positions for the sign convention of the real shapes (default: channel order).

    Returns
    -------
    modes : tuple of SelectedMode, by frequency
    cluster : ndarray of int
        For each pole of the diagram, the index of its mode in ``modes`` or -1.
    """
    from scipy.cluster.hierarchy import fcluster, linkage
    lo, hi = band_hz
    cand = np.flatnonzero(diagram.stable & (diagram.frequency_hz >= lo) & (diagram.frequency_hz <= hi))
    label = np.zeros(len(cand), int)
    if len(cand) > 1:
        f = diagram.frequency_hz[cand]
        phi = diagram.shape[cand]
        d = np.abs(f[:, None] - f[None, :]) / np.maximum(f[:, None], f[None, :])
        d += 1.0 - np.abs(phi.conj() @ phi.T) ** 2
        iu = np.triu_indices(len(cand), 1)
        label = fcluster(linkage(np.maximum(d[iu], 0.0), method="average"), cluster_distance, "distance")
    need = min_cluster_fraction * max(1, len(diagram.orders) - 1)
    found = []
    for c in np.unique(label):
        members = cand[label == c]
        fm = np.median(diagram.frequency_hz[members])
        # one pole per order: the one nearest the median frequency
        best = {}
        for k in members[np.argsort(np.abs(diagram.frequency_hz[members] - fm))]:
            best.setdefault(int(diagram.order[k]), k)
        members = np.array(sorted(best.values()))
        if len(members) < need or len(members) == 0:
            continue
        f, z = diagram.frequency_hz[members], diagram.damping_ratio[members]
        mean = _aligned_mean(diagram.shape[members])
        order = diagram.order[members]
        found.append((float(np.median(f)), members, SelectedMode(
            frequency_hz=float(np.median(f)), damping_ratio=float(np.median(z)),
            shape=tuple(float(v) for v in normalise_shape(mean, sensor_x_m)),
            shape_complex=tuple(complex(v) for v in mean), n_poles=len(members),
            frequency_std_hz=float(np.std(f)), damping_std=float(np.std(z)),
            min_order=int(order.min()), max_order=int(order.max()))))
    found.sort(key=lambda t: t[0])
    cluster = np.full(len(diagram.order), -1)
    for idx, (_, members, _) in enumerate(found):
        cluster[members] = idx
    return tuple(t[2] for t in found), cluster
