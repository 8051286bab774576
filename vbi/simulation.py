"""One simulation of the study: bridge + parked instrumented vehicles + random traffic.

:func:`simulate` is the plain Python API under ``python -m vbi simulate``.  It builds the
kernel data of :mod:`vbi.integration` from a :class:`~vbi.parameters.Parameters` set, a
traffic list and a road profile (:func:`build_model`), starts from the static equilibrium
of the bridge under the parked vehicles (:func:`static_equilibrium`), and runs the
compiled generalized-alpha kernel.

Conventions: x along the road, the bridge on [0, L], the approach road on
[-approach, 0), the exit road on (L, L + exit]; vertical displacement positive upward;
vehicle body displacements are measured from their static equilibrium (Eq. 1 carries
no gravity; the vehicles' weight acts on the bridge through Eq. 32).

Layers: :mod:`vbi.integration` (the compiled kernel; imports nothing from vbi) <-
:mod:`vbi.kernel_data` (its named data) and :mod:`vbi.beam` (the finite element model)
<- this module.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from . import __version__
from . import banded, beam, integration, kernel_data
from . import traffic as traffic_mod
from .errors import InputFileError, ParameterError
from .parameters import Parameters, to_json
from .record import Record

CHUNK_STEPS = 20_000  # progress-bar granularity; results do not depend on it


def road_extent(params: Parameters) -> tuple[float, float]:
    """Start of the approach road and end of the exit road.

    Parameters
    ----------
    params : Parameters
        Its road (approach, exit) and bridge lengths are used.

    Returns
    -------
    x_start, x_end : float
        ``-approach_length`` and ``L + exit_length``, m.
    """
    return -params.road.approach_length_m, params.bridge.length_m + params.road.exit_length_m


def streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Independent random generators for the traffic and the roughness of one seed.

    Parameters
    ----------
    seed : int
        The study's seed (``params.seed``).

    Returns
    -------
    traffic, roughness : numpy.random.Generator
        Spawned from ``numpy.random.SeedSequence(seed)``.
    """
    t, r = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(t), np.random.default_rng(r)


def default_traffic(params: Parameters):
    """The traffic of ``params.seed`` (Table 4 classes, :func:`vbi.traffic.generate`).

    Parameters
    ----------
    params : Parameters
        Its ``traffic`` settings and ``seed`` are used.

    Returns
    -------
    vbi.traffic.Traffic
    """
    return traffic_mod.generate(params.traffic, streams(params.seed)[0])


def default_profile(params: Parameters):
    """The road profile of ``params.seed`` over approach + bridge + exit (Eqs. 33-35).

    Parameters
    ----------
    params : Parameters
        The parameter set (class ``params.roughness.iso_class``).

    Returns
    -------
    vbi.roughness.Profile
    """
    from . import roughness  # here, not at the top: it imports scipy.signal (~0.5 s)
    x0, x1 = road_extent(params)
    return roughness.generate(params.roughness, x0, x1, streams(params.seed)[1])


def n_samples(params: Parameters, traffic, duration_s: float | None = None) -> int:
    """Number of samples in the record (sample 0 at t = 0).

    Parameters
    ----------
    params : Parameters
        The parameter set.
    traffic : vbi.traffic.Traffic
        The moving vehicles.
    duration_s : float, optional
        Record length, s; default ``params.integration.duration_s``, else until the last
        vehicle has left the exit road.

    Returns
    -------
    int
    """
    dur = duration_s if duration_s is not None else params.integration.duration_s
    if dur is None:
        entry, speed = _entries(params, traffic)
        if len(entry) == 0:
            raise ParameterError("integration.duration_s = null: with no traffic the duration must be given")
        x0, x1 = road_extent(params)
        dur = float(np.max(entry + (x1 - x0) / speed))
    if not (dur > 0 and math.isfinite(dur)):
        raise ParameterError(f"duration_s = {dur!r}: must be a number > 0")
    return int(math.ceil(dur / params.integration.dt_s - 1e-9)) + 1


def _entries(params: Parameters, traffic) -> tuple[np.ndarray, np.ndarray]:
    """Entry times (s) and speeds (m/s) of the traffic, then of the drive-by crossings."""
    entry, speed = np.asarray(traffic.entry_time_s, float), np.asarray(traffic.speed_m_s, float)
    db = params.drive_by
    if db is None:
        return entry, speed
    return (np.concatenate([entry, db.entry_times_s]),
            np.concatenate([speed, np.full(len(db.entry_times_s), db.speed_m_s)]))


def moving_vehicles(params: Parameters, traffic) -> tuple[kernel_data.MovingVehicles, np.ndarray]:
    """Kernel data of the moving vehicles: the traffic and the drive-by crossings.

    Parameters
    ----------
    params : Parameters
        Its ``drive_by`` crossings (None: none) are vehicles with the ``instrumented``
        section's body mass, suspension and wheel mass.
    traffic : vbi.traffic.Traffic
        The random traffic.

    Returns
    -------
    moving : vbi.kernel_data.MovingVehicles
        All of them, by entry time (a crossing after the traffic vehicles entering with it).
    column : ndarray of int64
        Each moving vehicle's crossing number (-1: traffic); empty without ``drive_by``.
    """
    x0, x1 = road_extent(params)
    cols = [traffic.entry_time_s, traffic.speed_m_s, traffic.body_mass_kg, traffic.stiffness_n_m,
            traffic.damping_n_s_m, traffic.wheel_mass_kg]
    if params.drive_by is None:
        return kernel_data.moving_vehicles(*cols, x0, x1), np.zeros(0, np.int64)
    ins, n, k = params.instrumented, len(traffic), len(params.drive_by.entry_times_s)
    entry, speed = _entries(params, traffic)
    order = np.argsort(entry, kind="stable")
    props = [np.concatenate([np.asarray(c, float), np.full(k, float(x))])[order] for c, x in
             zip(cols[2:], (ins.body_mass_kg, ins.stiffness_n_m, ins.damping_n_s_m, ins.wheel_mass_kg))]
    column = np.where(order >= n, order - n, -1).astype(np.int64)
    return kernel_data.moving_vehicles(entry[order], speed[order], *props, x0, x1), column


def driveby_positions(params: Parameters, ns: int) -> np.ndarray:
    """Where each drive-by crossing is at each sample, m (NaN off the road), shape (ns, k)."""
    db = params.drive_by
    x0, x1 = road_extent(params)
    t = np.arange(ns)[:, None] * params.integration.dt_s
    x = x0 + db.speed_m_s * (t - np.asarray(db.entry_times_s)[None, :])
    return np.where((x >= x0) & (x <= x1), x, np.nan)


def check_time_step(params: Parameters) -> None:
    """Check that the time step resolves the modes the study asks for.

    Parameters
    ----------
    params : Parameters
        The parameter set: ``integration.dt_s`` must be at most
        ``1 / (min_steps_per_period f_n)`` for the highest mode of interest
        ``n = integration.modes_of_interest`` of the bare beam.

    Raises
    ------
    ParameterError
        Naming ``integration.dt_s`` (or ``integration.modes_of_interest`` when the mesh
        has fewer bending modes), its value and the bound.
    """
    ig = params.integration
    n = ig.modes_of_interest
    f = beam.natural_frequencies(params.bridge, n_modes=n)
    if len(f) < n:
        raise ParameterError(f"integration.modes_of_interest = {n}: the mesh has only {len(f)} bending modes; "
                             "raise bridge.n_elements")
    dt_max = 1.0 / (ig.min_steps_per_period * f[-1])
    if ig.dt_s > dt_max:
        raise ParameterError(
            f"integration.dt_s = {ig.dt_s!r}: too coarse for mode {n} at {f[-1]:.2f} Hz; "
            f"must be <= {dt_max:.3g} s ({ig.min_steps_per_period} steps per period)")


def _road_profile(profile) -> kernel_data.RoadProfile:
    """Kernel road data; ``None``: a smooth road."""
    if profile is None:
        return kernel_data.RoadProfile(0.0, 1.0, np.zeros(2), np.zeros(2))
    x = np.asarray(profile.x_m, float)
    r = np.array(profile.r_m, dtype=float, order="C")  # writeable: one compiled signature
    rp = np.ascontiguousarray(np.gradient(r, x), dtype=float)
    return kernel_data.RoadProfile(float(x[0]), float(x[1] - x[0]), r, rp)


def _parked_vehicles(params: Parameters, road: kernel_data.RoadProfile) -> kernel_data.ParkedVehicles:
    ins = params.instrumented
    k = len(ins.positions_m)
    br = params.bridge
    return kernel_data.parked_vehicles(
        ins.positions_m, [ins.body_mass_kg] * k, [ins.stiffness_n_m] * k, [ins.damping_n_s_m] * k,
        [ins.wheel_mass_kg] * k, br.length_m, br.n_elements, beam.contact_phi(br), road)


def static_equilibrium(params: Parameters, profile=None) -> tuple[np.ndarray, np.ndarray]:
    """Static equilibrium of the bridge under the parked vehicles' weight.

    Parameters
    ----------
    params : Parameters
        The parameter set (bridge, instrumented vehicles, gravity).
    profile : vbi.roughness.Profile, optional
        Road profile under the parked vehicles; ``None``: a smooth road.  Only the
        bodies' displacements depend on it.

    Returns
    -------
    bridge_displacement : ndarray, shape (2 (n_elements + 1),)
        All DOFs (deflections m, rotations rad; zero at the supports).
    body_displacement : ndarray, shape (n_parked,)
        Each body resting on its spring: ``{N}^T {u} + r``, m.

    Notes
    -----
    Solves ``[k_b]_ff {u}_f = {F}_f`` with ``{F} = -sum_i (m_v + m_w) g {N_i}`` (Eqs. 10
    and 32 at rest), the loads spread with the contact shape functions (Eq. 7), by
    :func:`vbi.banded.block_factor` (no pivoting: [k_b]_ff is SPD), so the result
    does not depend on the number of BLAS threads.
    """
    br = params.bridge
    n = 2 * (br.n_elements + 1)
    _, K = beam.assemble(br)
    fixed = beam.fixed_dofs(br.n_elements)
    K[fixed, :] = 0.0
    K[:, fixed] = 0.0
    K[fixed, fixed] = 1.0          # supported deflections: identity rows, zero load
    road = _road_profile(profile)
    parked = _parked_vehicles(params, road)
    g = params.integration.gravity_m_s2
    d0 = np.zeros(n)               # the load {F}, then the solution
    for i, e in enumerate(parked.element):
        d0[2 * e:2 * e + 4] -= (parked.body_mass[i] + parked.wheel_mass[i]) * g * parked.shape[i]
    # the kernel's own factorisation, not LAPACK: the bits do not depend on BLAS threads
    integration.block_solve(banded.block_factor(beam.to_band(K)), d0)
    q0 = np.array([parked.shape[i] @ d0[2 * e:2 * e + 4] + parked.elevation[i]
                   for i, e in enumerate(parked.element)], dtype=float)
    return d0, q0


@dataclass
class Model:
    """The kernel data of one simulation, except the traffic and the record.

    Attributes
    ----------
    scheme : vbi.kernel_data.Scheme
        The scheme's constants.
    bridge : vbi.kernel_data.BridgeMatrices
        Beam bands, Rayleigh coefficients, the constant effective band and its factors.
    parked : vbi.kernel_data.ParkedVehicles
        The instrumented vehicles, their state at the static equilibrium.
    road : vbi.kernel_data.RoadProfile
        The road roughness.
    gravity : float
        g, m/s^2.
    static_displacement : ndarray
        Bridge DOFs at the static equilibrium (:func:`static_equilibrium`).
    """
    scheme: kernel_data.Scheme
    bridge: kernel_data.BridgeMatrices
    parked: kernel_data.ParkedVehicles
    road: kernel_data.RoadProfile
    gravity: float
    static_displacement: np.ndarray


def build_model(params: Parameters, profile) -> Model:
    """Band matrices, the factored constant part of the step's system, the static equilibrium.

    Parameters
    ----------
    params : Parameters
        The parameter set (checked with :func:`check_time_step`).
    profile : vbi.roughness.Profile
        The road profile.

    Returns
    -------
    Model

    Notes
    -----
    The constant part of the effective matrix is ``g0 [m_b] + g1 [c_b] + g2 [k_b]`` with
    the Rayleigh [c_b] and the parked vehicles' blocks (Eqs. 23-29 at eta = 0), the
    supported deflections as identity rows; it is factored once
    (:func:`vbi.banded.block_factor`) and its inverse's columns kept for the
    moving vehicles' Woodbury correction.
    """
    check_time_step(params)
    br = params.bridge
    ig = params.integration
    ne = br.n_elements
    scheme = kernel_data.coefficients(ig.alpha_m, ig.alpha_f, ig.dt_s)
    M, K = beam.assemble(br)
    a0, a1 = beam.rayleigh_coefficients(br)
    fixed = beam.fixed_dofs(ne)
    S = (scheme.mass_coefficient * M + scheme.damping_coefficient * (a0 * M + a1 * K)
         + scheme.stiffness_coefficient * K)
    S[fixed, :] = 0.0
    S[:, fixed] = 0.0
    S[fixed, fixed] = 1.0
    band = beam.to_band(S)
    road = _road_profile(profile)
    parked = _parked_vehicles(params, road)
    kernel_data.add_parked_blocks(band, parked, scheme)
    blocks = banded.block_factor(band)
    bridge = kernel_data.BridgeMatrices(
        mass_band_t=beam.to_band(M).T.copy(), stiffness_band_t=beam.to_band(K).T.copy(),
        rayleigh_mass=float(a0), rayleigh_stiffness=float(a1), effective_blocks=blocks,
        effective_inverse=banded.inverse_columns(blocks),
        fixed_dofs=fixed.astype(np.int64), length=float(br.length_m), n_elements=int(ne),
        contact_phi=float(beam.contact_phi(br)))
    d0, q0 = static_equilibrium(params, profile)
    parked.state[:, 0] = q0
    return Model(scheme, bridge, parked, road, float(ig.gravity_m_s2), d0)


def _check_profile(params: Parameters, profile) -> None:
    x0, x1 = road_extent(params)
    x = np.asarray(profile.x_m)
    tol = 1e-6 * max(1.0, abs(x1 - x0))
    if x[0] > x0 + tol or x[-1] < x1 - tol:
        raise InputFileError(f"roughness profile covers x = {x[0]:g} .. {x[-1]:g} m; it must cover the road "
                             f"from {x0:g} to {x1:g} m (approach + bridge + exit)")


def _record_buffers(params: Parameters, ns: int, n_parked: int, d0: np.ndarray,
                    column: np.ndarray) -> kernel_data.RecordBuffers:
    br = params.bridge
    pts = np.asarray(params.bridge_x_m, float)
    pt_e = np.empty(len(pts), np.int64)
    pt_N = np.empty((len(pts), 4))
    for i, x in enumerate(pts):
        pt_e[i], xi = beam.locate(x, br.length_m, br.n_elements)
        pt_N[i] = beam.shape_functions(xi, br.element_length_m, beam.contact_phi(br))[0]
    # one row beyond the record: the bridge acceleration at t_k is centred on it
    n_db = 0 if params.drive_by is None else len(params.drive_by.entry_times_s)
    rec = kernel_data.RecordBuffers(pt_e, pt_N, np.zeros((ns + 1, n_parked)), np.zeros((ns + 1, len(pts))),
                                    np.zeros((ns + 1, len(pts))), column, np.zeros((ns + 1, n_db)))
    rec.bridge_disp[0] = [pt_N[i] @ d0[2 * pt_e[i]:2 * pt_e[i] + 4] for i in range(len(pts))]
    return rec


def simulate(params: Parameters, traffic=None, profile=None, *, duration_s: float | None = None,
             progress: bool = False) -> Record:
    """Simulate the coupled system and return the recorded channels.

    Parameters
    ----------
    params : Parameters
        The full parameter set (``vbi.parameters.paper()`` is the paper's case).
    traffic : vbi.traffic.Traffic, optional
        Vehicle list; generated from ``params.seed`` when omitted.
    profile : vbi.roughness.Profile, optional
        Road profile over approach + bridge + exit; generated from ``params.seed``
        (ISO 8608 class ``params.roughness.iso_class``) when omitted.
    duration_s : float, optional
        Record length, s; default ``params.integration.duration_s`` or until the last
        vehicle has left the exit road.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    vbi.record.Record

    Notes
    -----
    The coupled equations of motion (18)-(32), integrated by the generalized-alpha
    scheme of :mod:`vbi.integration` from the static equilibrium.
    """
    check_time_step(params)
    if traffic is None:
        traffic = default_traffic(params)
    if profile is None:
        profile = default_profile(params)
    _check_profile(params, profile)
    ns = n_samples(params, traffic, duration_s)
    model = build_model(params, profile)
    moving, column = moving_vehicles(params, traffic)
    # the run advances copies of the model's states: the model stays reusable
    parked = model.parked._replace(state=model.parked.state.copy())
    d0 = model.static_displacement
    state = kernel_data.BridgeState(d0.copy(), np.zeros_like(d0), np.zeros_like(d0))
    out = _record_buffers(params, ns, parked.position.shape[0], d0, column)
    bar = _progress(ns, progress)
    k = 0
    while k < ns:
        k1 = min(k + CHUNK_STEPS, ns)
        integration.run_steps(k, k1, model.scheme, model.bridge, parked, moving, model.road, model.gravity,
                              state, out)
        if bar is not None:
            bar.update(k1 - k)
        k = k1
    if bar is not None:
        bar.close()
    return Record(fs=1.0 / params.integration.dt_s, vehicle_acc=out.vehicle_acc[:ns],
                  sensor_x=np.asarray(params.instrumented.positions_m, float),
                  bridge_acc=out.bridge_acc[:ns], bridge_disp=out.bridge_disp[:ns],
                  bridge_x=np.asarray(params.bridge_x_m, float), seed=params.seed,
                  params=to_json(params, __version__), version=__version__,
                  **({} if params.drive_by is None else
                     {"driveby_acc": out.moving_acc[:ns], "driveby_x": driveby_positions(params, ns)}))


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="step", unit_scale=True, desc="simulate", file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)
