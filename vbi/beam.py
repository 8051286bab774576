"""The bridge: a simply supported beam of 2-node Timoshenko elements (Section 3.1, Table 1).

Degrees of freedom: node ``k`` at ``x_k = k L / n_e`` carries the deflection ``w_k``
(positive upward, DOF ``2k``) and the rotation ``theta_k`` (DOF ``2k + 1``).  The two end
deflections are fixed (DOFs ``0`` and ``2 n_e``); all ``2 (n_e + 1)`` DOFs are kept in the
arrays, the fixed ones as identity rows, so that every element occupies the same band.

Element (interdependent interpolation, e.g. Friedman & Kosmatka 1993), with
``phi = 12 E I / (G A_s l^2)``:

* stiffness: exact for a Timoshenko beam without distributed load;
* mass: consistent *translational* mass ``rho A`` built from the same shape functions;
  rotary inertia ``rho I`` is added only when ``bridge.rotary_inertia`` is true.
  With G from nu = 0.2, A_s = 2.40 m^2 and no rotary inertia, the mesh reproduces the
  paper's Table 2 (3.90, 14.95, 31.61 Hz).

The contact between a wheel and the beam uses the cubic Hermitian shape functions
``{N}`` of Eq. (7) (:func:`hermite`), as in the paper, or optionally the element's own
interdependent functions (``bridge.contact_shape_functions``).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .integration import shape_into  # the kernel's own: one implementation for kernel and Python
from .parameters import Bridge

HALF_BANDWIDTH = 3  # DOFs of one element span 4 consecutive indices


def element_stiffness(EI: float, GAs: float, l: float) -> np.ndarray:
    """Timoshenko element stiffness, exact without distributed load.

    Parameters
    ----------
    EI, GAs, l : float
        Bending stiffness E I (N m^2), shear stiffness G A_s (N) and element length (m).

    Returns
    -------
    ndarray, shape (4, 4)
        On the DOFs (w1, theta1, w2, theta2); N/m, N, N m.
    """
    phi = 12.0 * EI / (GAs * l * l)
    c = EI / ((1.0 + phi) * l ** 3)
    return c * np.array([
        [12.0, 6 * l, -12.0, 6 * l],
        [6 * l, (4 + phi) * l * l, -6 * l, (2 - phi) * l * l],
        [-12.0, -6 * l, 12.0, -6 * l],
        [6 * l, (2 - phi) * l * l, -6 * l, (4 + phi) * l * l],
    ])


def element_mass(rhoA: float, rhoI: float, EI: float, GAs: float, l: float,
                 rotary_inertia: bool) -> np.ndarray:
    """Timoshenko consistent element mass from the interdependent shape functions.

    Parameters
    ----------
    rhoA, rhoI : float
        Mass per length rho A (kg/m) and rotary inertia per length rho I (kg m).
    EI, GAs, l : float
        E I (N m^2), G A_s (N), element length (m): they set phi = 12 EI / (GAs l^2).
    rotary_inertia : bool
        Add the ``rhoI`` part (False reproduces the paper's Table 2).

    Returns
    -------
    ndarray, shape (4, 4)
        On the DOFs (w1, theta1, w2, theta2); kg, kg m, kg m^2.
    """
    p = 12.0 * EI / (GAs * l * l)
    a = rhoA * l / (210.0 * (1.0 + p) ** 2)
    m11 = 70 * p * p + 147 * p + 78
    m12 = (35 * p * p + 77 * p + 44) * l / 4
    m13 = 35 * p * p + 63 * p + 27
    m14 = -(35 * p * p + 63 * p + 26) * l / 4
    m22 = (7 * p * p + 14 * p + 8) * l * l / 4
    m24 = -(7 * p * p + 14 * p + 6) * l * l / 4
    M = a * np.array([
        [m11, m12, m13, m14],
        [m12, m22, -m14, m24],
        [m13, -m14, m11, -m12],
        [m14, m24, -m12, m22],
    ])
    if rotary_inertia:
        b = rhoI / (30.0 * (1.0 + p) ** 2 * l)
        r = (15 * p - 3) * l
        q = (10 * p * p + 5 * p + 4) * l * l
        s = (5 * p * p - 5 * p - 1) * l * l
        M = M + b * np.array([
            [36.0, -r, -36.0, -r],
            [-r, q, r, s],
            [-36.0, r, 36.0, r],
            [-r, s, r, q],
        ])
    return M


def hermite(xi: float, l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cubic Hermitian shape functions of Eq. (7): :func:`shape_functions` with phi = 0.

    Parameters
    ----------
    xi, l : float
        Local coordinate ``(x - x_e) / l`` in [0, 1] and element length, m.

    Returns
    -------
    N, dN, d2N : ndarray, shape (4,)
        {N} (-, m), {N'} (1/m, -), {N''} (1/m^2, 1/m) on (w1, theta1, w2, theta2).
    """
    return shape_functions(xi, l, 0.0)


def element_phi(bridge: Bridge) -> float:
    """Shear parameter of one element.

    Parameters
    ----------
    bridge : Bridge
        E, G, I, A_s (Table 1) and the element length L / n_elements.

    Returns
    -------
    float
        ``phi = 12 E I / (G A_s l^2)`` (-).
    """
    EI, GAs, _, _ = _props(bridge)
    l = bridge.element_length_m
    return 12.0 * EI / (GAs * l * l)


def contact_phi(bridge: Bridge) -> float:
    """phi of the contact shape functions.

    Parameters
    ----------
    bridge : Bridge
        The beam; ``contact_shape_functions`` is ``hermite`` or ``interdependent``.

    Returns
    -------
    float
        0 (the cubic Hermitian functions of Eq. 7) or :func:`element_phi`.
    """
    return element_phi(bridge) if bridge.contact_shape_functions == "interdependent" else 0.0


def shape_functions(xi: float, l: float, phi: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Deflection shape functions of an element and their x-derivatives (Eqs. 3-7).

    Parameters
    ----------
    xi, l : float
        Local coordinate ``(x - x_e) / l`` in [0, 1] and element length, m.
    phi : float
        0: the cubic Hermitian functions of Eq. (7); ``12 E I / (G A_s l^2)``: those of
        the interdependent Timoshenko element.

    Returns
    -------
    N, dN, d2N : ndarray, shape (4,)
        {N}, {N'} (1/m), {N''} (1/m^2) on (w1, theta1, w2, theta2), computed by the
        kernel's own :func:`vbi.integration.shape_into`.
    """
    N, dN, d2N = np.empty(4), np.empty(4), np.empty(4)
    shape_into(float(xi), float(l), float(phi), N, dN, d2N)
    return N, dN, d2N


def locate(x: float, L: float, n_elements: int) -> tuple[int, float]:
    """Element and local coordinate of a point of the span.

    Parameters
    ----------
    x, L : float
        The point, 0 <= x <= L, and the span, m.
    n_elements : int
        Number of elements.

    Returns
    -------
    e : int
        Element index (x = L belongs to the last element).
    xi : float
        ``(x - x_e) / l`` in [0, 1].
    """
    l = L / n_elements
    e = min(int(x / l), n_elements - 1)
    return e, (x - e * l) / l


def interpolation_matrix(bridge: Bridge, x) -> np.ndarray:
    """Deflection at points of the span as a linear map of the DOFs (Eq. 3).

    Parameters
    ----------
    bridge : Bridge
        The beam (its contact shape functions: ``bridge.contact_shape_functions``).
    x : float or array_like
        Points, m, 0 <= x <= L.

    Returns
    -------
    ndarray, shape (len(x), 2 (n_elements + 1))
        Rows {N}^T: ``w(x_j) = (H @ u)[j]`` (m) for the DOF vector ``u``.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    n = 2 * (bridge.n_elements + 1)
    H = np.zeros((x.size, n))
    for j, xj in enumerate(x):
        e, xi = locate(xj, bridge.length_m, bridge.n_elements)
        H[j, 2 * e:2 * e + 4] = shape_functions(xi, bridge.element_length_m, contact_phi(bridge))[0]
    return H


def fixed_dofs(n_elements: int) -> np.ndarray:
    """The supported DOFs: the deflections at x = 0 and x = L.

    Parameters
    ----------
    n_elements : int
        Number of elements.

    Returns
    -------
    ndarray of int
        ``[0, 2 n_elements]``.
    """
    return np.array([0, 2 * n_elements])


def _props(bridge: Bridge):
    EI = bridge.youngs_modulus_pa * bridge.second_moment_m4
    GAs = bridge.shear_modulus_pa * bridge.shear_area_m2
    rhoA = bridge.mass_per_length_kg_m
    rhoI = bridge.density_kg_m3 * bridge.second_moment_m4
    return EI, GAs, rhoA, rhoI


def stiffness_factors(bridge: Bridge) -> np.ndarray:
    """Damage factor of each element: the product of the ``bridge.damage`` zones' factors
    over the zones that hold the element's centre (1 elsewhere), shape (n_elements,), -."""
    ne, l = bridge.n_elements, bridge.element_length_m
    f = np.ones(ne)
    for zone in bridge.damage:
        f[zone.holds((np.arange(ne) + 0.5) * l)] *= zone.stiffness_factor
    return f


def assemble(bridge: Bridge) -> tuple[np.ndarray, np.ndarray]:
    """Global mass and stiffness of the beam (Eq. 10's [m_b] and [k_b]).

    Parameters
    ----------
    bridge : Bridge
        The beam (Table 1) and its mesh; a damaged element (:func:`stiffness_factors`)
        has E I and G A_s times its factor f, so its stiffness is f times the intact one
        and its mass (phi unchanged) the intact one.

    Returns
    -------
    M, K : ndarray, shape (n, n), n = 2 (n_elements + 1)
        Dense, all DOFs, supports not yet applied; kg (kg m, kg m^2) and N/m (N, N m).
    """
    EI, GAs, rhoA, rhoI = _props(bridge)
    l = bridge.element_length_m
    ke = element_stiffness(EI, GAs, l)
    me = element_mass(rhoA, rhoI, EI, GAs, l, bridge.rotary_inertia)
    n = 2 * (bridge.n_elements + 1)
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    for e, f in enumerate(stiffness_factors(bridge)):
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += ke if f == 1.0 else element_stiffness(f * EI, f * GAs, l)
        M[s, s] += me
    return M, K


def free_dofs(n_elements: int) -> np.ndarray:
    """The DOFs that are not supported, ascending: the ``2 n_elements`` others than
    :func:`fixed_dofs` (same ``n_elements``, the number of elements), as an int array."""
    keep = np.ones(2 * (n_elements + 1), bool)
    keep[fixed_dofs(n_elements)] = False
    return np.flatnonzero(keep)


def modes(bridge: Bridge, n_modes: int | None = None, extra_mass: np.ndarray | None = None
          ) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies and mass-normalised mode shapes of the supported beam.

    Parameters
    ----------
    bridge : Bridge
        The beam (Table 1) and its mesh.
    n_modes : int, optional
        Number of lowest modes (at most the free DOFs); default all.
    extra_mass : ndarray, shape (n, n), optional
        Added to [m_b] (kg), e.g. the parked wheels' ``m_w H^T H``.

    Returns
    -------
    f : ndarray, shape (n_modes,)
        Frequencies, Hz, ascending.
    phi : ndarray, shape (n, n_modes)
        Shapes over all DOFs, ``phi^T M phi = I`` (1/sqrt(kg) units), signed so that the
        first nonzero deflection is positive.
    """
    M, K = assemble(bridge)
    if extra_mass is not None:
        M = M + extra_mass
    f = free_dofs(bridge.n_elements)
    n = len(f) if n_modes is None else min(n_modes, len(f))
    Mf, Kf = M[np.ix_(f, f)], K[np.ix_(f, f)]
    # Solve M v = (1/w^2) K v for the largest 1/w^2: K is well conditioned, while the mass
    # matrix without rotary inertia is not (its rotation entries shrink like l^3), and a
    # Cholesky factor of M would cost accuracy on fine meshes.
    lam, v = scipy.linalg.eigh(Mf, Kf, subset_by_index=[len(f) - n, len(f) - 1])
    lam, v = lam[::-1], v[:, ::-1]
    w2 = 1.0 / lam
    v = v / np.sqrt(np.einsum("ij,ik,kj->j", v, Mf, v))  # unit modal mass
    phi = np.zeros((M.shape[0], n))
    phi[f] = v
    for j in range(n):
        w = phi[0::2, j]
        k = np.flatnonzero(np.abs(w) > 1e-9 * np.abs(w).max())[0]
        if w[k] < 0:
            phi[:, j] *= -1
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * math.pi), phi


def natural_frequencies(bridge: Bridge, n_modes: int = 3) -> np.ndarray:
    """The lowest natural frequencies of the bare beam (Table 2).

    Parameters
    ----------
    bridge : Bridge
        The beam.
    n_modes : int
        How many.

    Returns
    -------
    ndarray
        Hz, ascending (:func:`modes`).
    """
    return modes(bridge, n_modes)[0]


def rayleigh_coefficients(bridge: Bridge) -> tuple[float, float]:
    """Rayleigh damping ``[c_b] = a0 [m_b] + a1 [k_b]`` of the beam (Section 3.1).

    Parameters
    ----------
    bridge : Bridge
        The beam: ``damping_ratio`` zeta on the two ``damping_modes`` i, j.

    Returns
    -------
    a0, a1 : float
        ``a0 = 2 zeta w_i w_j / (w_i + w_j)`` (1/s) and ``a1 = 2 zeta / (w_i + w_j)`` (s).
    """
    i, j = bridge.damping_modes
    f = natural_frequencies(bridge, n_modes=j)
    wi, wj = 2 * math.pi * f[i - 1], 2 * math.pi * f[j - 1]
    z = bridge.damping_ratio
    a0 = 2 * z * wi * wj / (wi + wj)
    a1 = 2 * z / (wi + wj)
    return a0, a1


def modal_damping_ratios(bridge: Bridge, n_modes: int) -> np.ndarray:
    """Damping ratio of each bare-beam mode under the Rayleigh damping matrix.

    Parameters
    ----------
    bridge : Bridge
        The beam (its ``damping_ratio`` and ``damping_modes`` set [c_b]).
    n_modes : int
        Number of modes, >= 1 (at most the mesh's free DOFs, as :func:`modes`).

    Returns
    -------
    ndarray, shape (n_modes,)
        ``zeta_j = phi_j^T [c_b] phi_j / (2 omega_j)`` (-), with the mass-normalised
        modes of :func:`modes`.

    Notes
    -----
    A projection of the assembled ``[c_b] = a0 [m_b] + a1 [k_b]`` (Section 3.1), not the
    closed form ``a0 / (2 omega) + a1 omega / 2``: the two agree when [c_b] is the
    Rayleigh matrix of the same mesh, which is what the projection checks.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ValueError(f"n_modes = {n_modes!r}: must be an integer >= 1")
    a0, a1 = rayleigh_coefficients(bridge)
    M, K = assemble(bridge)
    f, phi = modes(bridge, n_modes)
    return np.einsum("ij,ik,kj->j", phi, a0 * M + a1 * K, phi) / (2 * (2 * np.pi * f))


def timoshenko_frequency(bridge: Bridge, n: int) -> float:
    """Closed-form n-th frequency of a simply supported Timoshenko beam.

    Parameters
    ----------
    bridge : Bridge
        The beam (its mesh is not used).
    n : int
        Mode number, >= 1.

    Returns
    -------
    float
        Hz.  Without rotary inertia ``w^2 = EI k^4 / (m (1 + k^2 EI / (G A_s)))``,
        ``k = n pi / L``; with it, the lower root of the full frequency equation.
    """
    EI, GAs, rhoA, rhoI = _props(bridge)
    k = n * math.pi / bridge.length_m
    if not bridge.rotary_inertia:
        w2 = EI * k ** 4 / (rhoA * (1 + k * k * EI / GAs))
    else:
        # rhoI rhoA/GAs w^4 - (rhoA + k^2 rhoI + k^2 EI rhoA / GAs) w^2 + EI k^4 = 0
        a = rhoI * rhoA / GAs
        b = rhoA + k * k * rhoI + k * k * EI * rhoA / GAs
        c = EI * k ** 4
        w2 = (b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return math.sqrt(w2) / (2 * math.pi)


def static_deflection_point_loads(bridge: Bridge, x, loads_n, at) -> np.ndarray:
    """Closed-form static deflection of the simply supported Timoshenko beam.

    Parameters
    ----------
    bridge : Bridge
        The beam.
    x, loads_n : array_like
        Load positions (m) and downward loads (N).
    at : float or array_like
        Where to evaluate, m.

    Returns
    -------
    ndarray
        Deflection, m, positive upward: for each load the bending part plus the shear
        part ``P b s / (L G A_s)`` (s < a).
    """
    EI, GAs, _, _ = _props(bridge)
    L = bridge.length_m
    at = np.atleast_1d(np.asarray(at, float))
    w = np.zeros_like(at)
    for a, P in zip(np.atleast_1d(x), np.atleast_1d(loads_n)):
        b = L - a
        for j, s in enumerate(at):
            if s <= a:
                bend = P * b * s * (L * L - b * b - s * s) / (6 * EI * L)
                shear = P * b * s / (L * GAs)
            else:
                bend = P * a * (L - s) * (L * L - a * a - (L - s) ** 2) / (6 * EI * L)
                shear = P * a * (L - s) / (L * GAs)
            w[j] -= bend + shear
    return w


def to_band(A: np.ndarray, p: int = HALF_BANDWIDTH) -> np.ndarray:
    """Band storage of a dense matrix.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Zero outside ``|i - j| <= p``.
    p : int
        Half-bandwidth.

    Returns
    -------
    ndarray, shape (n, 2p + 1)
        ``B[i, p + j - i] = A[i, j]``.
    """
    n = A.shape[0]
    B = np.zeros((n, 2 * p + 1))
    for i in range(n):
        for j in range(max(0, i - p), min(n, i + p + 1)):
            B[i, p + j - i] = A[i, j]
    return B
