"""Named data of the time-stepping kernel (:func:`vbi.integration.run_steps`) and its builders.

The kernel takes arrays only; these named tuples (numba compiles attribute access to
a plain load) gather them by concept: the scheme's constants, the bridge's band
matrices with the factored constant part of the step's system, the parked and the
moving vehicles with their states, the road profile, the bridge's state and the
record buffers.  The builders here (the coefficients, the vehicles' tables and blocks) are
plain Python, run once per model; the factorisations are in :mod:`vbi.banded`;
:mod:`vbi.simulation` calls them with values from a parameter set.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .integration import P, W, contact, road, vehicle_block


class Scheme(NamedTuple):
    """Constants of the generalized-alpha scheme for one time step (see :mod:`vbi.integration`).

    Attributes
    ----------
    alpha_m, alpha_f : float
        The scheme's weights of the old acceleration and of the old velocity/displacement.
    gamma, beta : float
        Newmark constants, ``1/2 - am + af`` and ``(1 - am + af)^2 / 4``.
    dt : float
        Time step, s.
    mass_coefficient, damping_coefficient, stiffness_coefficient : float
        Multipliers of M, C and K in the effective matrix: ``1 - am``,
        ``(1 - af) gamma dt`` (s) and ``(1 - af) beta dt^2`` (s^2).
    velocity_from_acceleration : float
        The velocity at ``t_a`` predicted from the old state is
        ``v0 + velocity_from_acceleration a0``; ``(1 - af)(1 - gamma) dt``, s.
    displacement_from_velocity, displacement_from_acceleration : float
        The displacement at ``t_a`` predicted from the old state is
        ``d0 + displacement_from_velocity v0 + displacement_from_acceleration a0``;
        ``(1 - af) dt`` (s) and ``(1 - af)(1/2 - beta) dt^2`` (s^2).
    """
    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float
    dt: float
    mass_coefficient: float
    damping_coefficient: float
    stiffness_coefficient: float
    velocity_from_acceleration: float
    displacement_from_velocity: float
    displacement_from_acceleration: float


class BridgeMatrices(NamedTuple):
    """The beam's band matrices and the constant part of the effective matrix.

    Band storage: row ``i`` of a band holds ``A[i, i - 3 .. i + 3]`` (``B[i, 3 + j - i]``).

    Attributes
    ----------
    mass_band_t, stiffness_band_t : ndarray, shape (7, n)
        Bands of [m_b] (kg) and [k_b] (N/m) transposed, so the kernel's band products
        run along contiguous rows.
    rayleigh_mass, rayleigh_stiffness : float
        Rayleigh coefficients of [c_b] = a0 [m_b] + a1 [k_b]: a0 (1/s), a1 (s).
    effective_blocks : ndarray, shape (n / 2, 3, 4)
        Twisted block LU factor (:func:`vbi.banded.block_factor`) of the constant part of the
        effective matrix: beam, parked vehicles' blocks, and the supported deflections
        as identity rows.
    effective_inverse : ndarray, shape (n, n)
        Row ``j``: column ``j`` of the constant part's inverse
        (:func:`vbi.banded.inverse_columns`).
    fixed_dofs : ndarray of int64
        The supported DOFs.
    length : float
        Span L, m.
    n_elements : int
        Number of beam elements.
    contact_phi : float
        phi of the contact shape functions (0: the cubic Hermitian functions of Eq. 7).
    """
    mass_band_t: np.ndarray
    stiffness_band_t: np.ndarray
    rayleigh_mass: float
    rayleigh_stiffness: float
    effective_blocks: np.ndarray
    effective_inverse: np.ndarray
    fixed_dofs: np.ndarray
    length: float
    n_elements: int
    contact_phi: float


class ParkedVehicles(NamedTuple):
    """The instrumented vehicles at rest on the bridge, one array element per vehicle.

    Attributes
    ----------
    position : ndarray
        Contact point x, m.
    body_mass, stiffness, damping, wheel_mass : ndarray
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg) of Eqs. (1)-(2).
    element : ndarray of int64
        Element under each contact point.
    shape, shape_slope, shape_curvature : ndarray, shape (n, 4)
        {N}, {N'} (1/m) and {N''} (1/m^2) on that element's DOFs, components on a
        supported deflection zeroed (:func:`vbi.integration.contact`).
    elevation : ndarray
        Road roughness r under each vehicle, m.
    state : ndarray, shape (n, 3)
        Rows [q_v, q_v', q_v''] of the bodies (m, m/s, m/s^2), updated in place.
    """
    position: np.ndarray
    body_mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    wheel_mass: np.ndarray
    element: np.ndarray
    shape: np.ndarray
    shape_slope: np.ndarray
    shape_curvature: np.ndarray
    elevation: np.ndarray
    state: np.ndarray


class MovingVehicles(NamedTuple):
    """The traffic, sorted by entry time, with its state (updated in place).

    Attributes
    ----------
    entry_time, speed : ndarray
        Time at the start of the approach road (s) and constant speed eta (m/s).
    body_mass, stiffness, damping, wheel_mass : ndarray
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg) of Eqs. (14)-(32).
    state : ndarray, shape (max(n, 1), 3)
        Rows [q_v, q_v', q_v''] of the bodies.
    active : ndarray of int64
        Indices of the vehicles on the road, the first ``counters[1]`` entries.
    counters : ndarray of int64, shape (2,)
        [next vehicle to enter, number of vehicles on the road].
    x_start, x_end : float
        Start of the approach road and end of the exit road, m.
    """
    entry_time: np.ndarray
    speed: np.ndarray
    body_mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    wheel_mass: np.ndarray
    state: np.ndarray
    active: np.ndarray
    counters: np.ndarray
    x_start: float
    x_end: float


class RoadProfile(NamedTuple):
    """Road roughness on a uniform grid ``x0 + i dx`` (linear interpolation).

    Attributes
    ----------
    x0, dx : float
        First grid point and grid step, m.
    elevation, slope : ndarray
        r(x) (m) and dr/dx (-) at the grid points.
    """
    x0: float
    dx: float
    elevation: np.ndarray
    slope: np.ndarray


class BridgeState(NamedTuple):
    """The bridge's DOFs, updated in place.

    Attributes
    ----------
    displacement, velocity, acceleration : ndarray, shape (n,)
        Deflections (m) and rotations (rad), and their first and second time derivatives.
    """
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


class RecordBuffers(NamedTuple):
    """Recorded bridge points and the record arrays, one row per sample (plus one).

    Attributes
    ----------
    point_element : ndarray of int64
        Element of each recorded bridge point.
    point_shape : ndarray, shape (n_points, 4)
        Its deflection shape functions {N}.
    vehicle_acc : ndarray, shape (n_samples + 1, n_parked)
        Parked bodies' accelerations, m/s^2.
    bridge_disp, bridge_acc : ndarray, shape (n_samples + 1, n_points)
        Deflection (m) and acceleration (m/s^2) at the points.
    moving_column : ndarray of int64, shape (n_moving,) or (0,)
        Column of ``moving_acc`` of each moving vehicle (-1: not recorded); empty when no
        moving vehicle is recorded.
    moving_acc : ndarray, shape (n_samples + 1, n_recorded)
        Bodies' accelerations of the recorded moving vehicles (drive-by), m/s^2 (zero
        before entry and after exit).
    """
    point_element: np.ndarray
    point_shape: np.ndarray
    vehicle_acc: np.ndarray
    bridge_disp: np.ndarray
    bridge_acc: np.ndarray
    moving_column: np.ndarray
    moving_acc: np.ndarray


def coefficients(alpha_m: float, alpha_f: float, dt: float) -> Scheme:
    """The scheme's constants for one time step.

    Parameters
    ----------
    alpha_m, alpha_f : float
        Generalized-alpha weights (the paper: 1/2, 1/2).
    dt : float
        Time step, s.

    Returns
    -------
    Scheme
    """
    g = 0.5 - alpha_m + alpha_f
    b = 0.25 * (1.0 - alpha_m + alpha_f) ** 2
    return Scheme(
        alpha_m=float(alpha_m), alpha_f=float(alpha_f), gamma=g, beta=b, dt=float(dt),
        mass_coefficient=1.0 - alpha_m,
        damping_coefficient=(1.0 - alpha_f) * g * dt,
        stiffness_coefficient=(1.0 - alpha_f) * b * dt * dt,
        velocity_from_acceleration=(1.0 - alpha_f) * (1.0 - g) * dt,
        displacement_from_velocity=(1.0 - alpha_f) * dt,
        displacement_from_acceleration=(1.0 - alpha_f) * (0.5 - b) * dt * dt,
    )


def add_parked_blocks(band: np.ndarray, parked: ParkedVehicles, scheme: Scheme) -> None:
    """Add the parked vehicles' constant matrix blocks to the effective band, in place.

    Parameters
    ----------
    band : ndarray, shape (n, 7)
        Effective matrix ``g0 [m_b] + g1 [c_b] + g2 [k_b]`` of the beam in band storage.
    parked : ParkedVehicles
        The parked vehicles.
    scheme : Scheme
        The scheme's constants.

    Notes
    -----
    At rest (eta = 0) a vehicle adds ``m_w {N}{N}^T``, ``c_v {N}{N}^T`` and
    ``k_v {N}{N}^T`` to [M_bb], [D_bb], [K_bb] (Eqs. 23-25) and couples to its body by
    Eqs. (27)-(29); with the body condensed out the block ``{N}{u}^T`` of
    :func:`vbi.integration.vehicle_block` (the kernel's own) is the same every step.
    """
    z, u = np.empty(4), np.empty(4)
    for ip in range(parked.position.shape[0]):
        N = parked.shape[ip]
        vehicle_block(N, parked.shape_slope[ip], parked.shape_curvature[ip], 0.0, parked.body_mass[ip],
                      parked.stiffness[ip], parked.damping[ip], parked.wheel_mass[ip], scheme, z, u)
        b0 = 2 * int(parked.element[ip])
        for j in range(4):
            for i in range(4):
                band[b0 + i, P + j - i] += N[i] * u[j]


def _f64(a) -> np.ndarray:
    # a writeable C-contiguous float64 copy: the kernel's compiled signature stays the same
    # whether the caller's arrays are read-only (vbi.traffic.Traffic's are) or not
    return np.array(a, dtype=np.float64, order="C")


def parked_vehicles(position, body_mass, stiffness, damping, wheel_mass, length: float, n_elements: int,
                    contact_phi: float, profile: RoadProfile) -> ParkedVehicles:
    """Kernel data of vehicles parked on the bridge: contact shape functions and road under them.

    Parameters
    ----------
    position : array_like
        Contact points, m (on the span).
    body_mass, stiffness, damping, wheel_mass : array_like
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg) of each vehicle.
    length : float
        Span, m.
    n_elements : int
        Number of elements.
    contact_phi : float
        phi of the contact shape functions (0: Eq. 7).
    profile : RoadProfile
        The road roughness.

    Returns
    -------
    ParkedVehicles
        With a zero state.
    """
    x = _f64(position)
    n = x.shape[0]
    element = np.empty(n, np.int64)
    shapes = np.empty((3, n, 4))
    elevation = np.empty(n)
    for i in range(n):
        element[i] = contact(x[i], float(length), int(n_elements), shapes[0, i], shapes[1, i], shapes[2, i],
                             float(contact_phi))
        elevation[i] = road(x[i], profile.x0, profile.dx, profile.elevation, profile.slope)[0]
    return ParkedVehicles(x, _f64(body_mass), _f64(stiffness), _f64(damping), _f64(wheel_mass), element,
                          shapes[0].copy(), shapes[1].copy(), shapes[2].copy(), elevation, np.zeros((n, 3)))


def moving_vehicles(entry_time, speed, body_mass, stiffness, damping, wheel_mass, x_start: float,
                    x_end: float) -> MovingVehicles:
    """Kernel data of the traffic, with a zero state and nobody on the road yet.

    Parameters
    ----------
    entry_time : array_like
        Time each vehicle is at ``x_start``, s (non-decreasing).
    speed : array_like
        Constant speeds eta, m/s.
    body_mass, stiffness, damping, wheel_mass : array_like
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg) of each vehicle.
    x_start, x_end : float
        Start of the approach road and end of the exit road, m.

    Returns
    -------
    MovingVehicles
    """
    n = len(entry_time)
    return MovingVehicles(_f64(entry_time), _f64(speed), _f64(body_mass), _f64(stiffness), _f64(damping),
                          _f64(wheel_mass), np.zeros((max(n, 1), 3)), np.zeros(max(n, 1), np.int64),
                          np.zeros(2, np.int64), float(x_start), float(x_end))


