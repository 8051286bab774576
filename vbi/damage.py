"""Frequencies of a damaged simply supported beam by the transfer-matrix method.

An independent reference for the finite-element model of :mod:`vbi.beam` with
``bridge.damage``: the beam is cut into uniform segments (E I and G A_s times a factor in
each damaged zone) and each segment's exact field transfer matrix is the matrix exponential
of the first-order Timoshenko equations without rotary inertia.  Nothing is discretised
along a segment, so the only approximation is the root search.

State ``y = [w, psi, M, Q]`` (deflection, rotation of the section, bending moment, shear
force) at angular frequency omega::

    w' = psi + Q / (G A_s),   psi' = M / (E I),   M' = -Q,   Q' = -m omega^2 w

(``Q = G A_s (w' - psi)``, ``M = E I psi'``; with rotary inertia ``M' = -Q - rho I
omega^2 psi``, included when ``bridge.rotary_inertia`` is true).  Simply supported ends:
``w = M = 0`` at x = 0 and x = L, so the frequencies are the roots of
``det [[T_wpsi, T_wQ], [T_Mpsi, T_MQ]] (omega) = 0`` for the span's transfer matrix T.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

from .parameters import Bridge


def segments(bridge: Bridge, aligned: bool = True) -> list[tuple[float, float]]:
    """Uniform pieces of the span: ``(length_m, stiffness_factor)`` from left to right.

    Parameters
    ----------
    bridge : Bridge
        The beam and its ``damage`` zones (overlapping zones multiply).
    aligned : bool
        True: each zone is widened to the elements whose centre it holds (what the
        finite-element model damages); False: the zone's own ends.

    Returns
    -------
    list of (float, float)
        Segment length (m) and factor (-); the lengths sum to L.
    """
    L, le = bridge.length_m, bridge.element_length_m
    cuts = {0.0, L}
    zones = []
    for z in bridge.damage:
        a, b = z.from_m, z.to_m
        if aligned:
            a = math.ceil(a / le - 0.5 - 1e-9) * le
            b = (math.floor(b / le - 0.5 + 1e-9) + 1) * le
        zones.append((a, b, z.stiffness_factor))
        cuts |= {a, b}
    x = sorted(cuts)
    out = []
    for a, b in zip(x[:-1], x[1:]):
        mid = 0.5 * (a + b)
        f = 1.0
        for za, zb, zf in zones:
            if za <= mid <= zb:
                f *= zf
        out.append((b - a, f))
    return out


def _span_matrix(bridge: Bridge, omega: float, pieces) -> np.ndarray:
    """Transfer matrix of the span at omega (rad/s), in scaled variables
    ``[w/L, psi, M L/EI, Q L^2/EI]`` of the intact E I and x/L."""
    L = bridge.length_m
    EI = bridge.youngs_modulus_pa * bridge.second_moment_m4
    GAs = bridge.shear_modulus_pa * bridge.shear_area_m2
    m = bridge.mass_per_length_kg_m
    lam = m * omega ** 2 * L ** 4 / EI
    rot = bridge.density_kg_m3 * bridge.second_moment_m4 * omega ** 2 * L ** 2 / EI if bridge.rotary_inertia else 0.0
    T = np.eye(4)
    for length, f in pieces:
        A = np.array([[0.0, 1.0, 0.0, EI / (f * GAs * L * L)],
                      [0.0, 0.0, 1.0 / f, 0.0],
                      [0.0, -rot, 0.0, -1.0],
                      [-lam, 0.0, 0.0, 0.0]])
        T = scipy.linalg.expm(A * (length / L)) @ T
    return T


def _boundary(omega: float, bridge: Bridge, pieces) -> float:
    T = _span_matrix(bridge, omega, pieces)
    return T[0, 1] * T[2, 3] - T[0, 3] * T[2, 1]


def frequencies(bridge: Bridge, n_modes: int = 3, *, aligned: bool = True, f_max_hz: float | None = None,
                n_grid: int = 4000) -> np.ndarray:
    """The lowest natural frequencies of the (damaged) simply supported beam.

    Parameters
    ----------
    bridge : Bridge
        The beam (Table 1) with its ``damage`` zones; its mesh is used only to align the
        zones when ``aligned``.
    n_modes : int
        How many frequencies (>= 1).
    aligned : bool
        Zones widened to the damaged elements' edges (:func:`segments`).
    f_max_hz : float, optional
        Upper end of the search; default 1.5 times the intact Euler-Bernoulli frequency of
        mode ``n_modes``.
    n_grid : int
        Points of the sign-change scan of the boundary determinant over (0, f_max].

    Returns
    -------
    ndarray, shape (n_modes,)
        Hz, ascending (roots refined by Brent's method to 1e-12 relative).

    Raises
    ------
    ValueError
        Fewer than ``n_modes`` roots below ``f_max_hz``.
    """
    pieces = segments(bridge, aligned)
    EI = bridge.youngs_modulus_pa * bridge.second_moment_m4
    L, m = bridge.length_m, bridge.mass_per_length_kg_m
    if f_max_hz is None:
        f_max_hz = 1.5 * (n_modes * math.pi / L) ** 2 * math.sqrt(EI / m) / (2 * math.pi)
    w = 2 * math.pi * np.linspace(f_max_hz / n_grid, f_max_hz, n_grid)
    g = np.array([_boundary(wi, bridge, pieces) for wi in w])
    roots = []
    for i in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0):
        roots.append(scipy.optimize.brentq(_boundary, w[i], w[i + 1], args=(bridge, pieces), xtol=1e-14,
                                           rtol=1e-12))
        if len(roots) == n_modes:
            break
    if len(roots) < n_modes:
        raise ValueError(f"found {len(roots)} frequencies below {f_max_hz:g} Hz: raise f_max_hz")
    return np.array(roots) / (2 * math.pi)
