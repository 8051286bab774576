"""One simulation of the study: bridge + parked instrumented vehicles + random traffic.

:func:`simulate` is the plain Python API under ``python -m vbi simulate``.  It builds the
arrays of the model from a :class:`~vbi.parameters.Parameters` set, a traffic list and a
road profile, starts from the static equilibrium of the bridge under the parked
vehicles, and runs the compiled generalized-alpha kernel of :mod:`vbi.integration`.

Conventions: x along the road, the bridge on [0, L], the approach road on
[-approach, 0), the exit road on (L, L + exit]; vertical displacement positive upward;
vehicle body displacements are measured from their static equilibrium (Eq. 1 carries
no gravity; the vehicles' weight acts on the bridge through Eq. 32).
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from . import __version__
from . import beam, integration
from .errors import ParameterError
from .parameters import Parameters, to_json
from .record import Record

CHUNK_STEPS = 20_000  # progress-bar granularity; results do not depend on it


def road_extent(params: Parameters) -> tuple[float, float]:
    """(x_start, x_end): start of the approach and end of the exit road, m."""
    return -params.road.approach_length_m, params.bridge.length_m + params.road.exit_length_m


def streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """Independent generators for the traffic and the roughness of one seed."""
    t, r = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(t), np.random.default_rng(r)


def default_traffic(params: Parameters):
    from . import traffic as traffic_mod
    return traffic_mod.generate(params.traffic, streams(params.seed)[0])


def default_profile(params: Parameters):
    from . import roughness
    x0, x1 = road_extent(params)
    return roughness.generate(params.roughness, x0, x1, streams(params.seed)[1])


def n_samples(params: Parameters, traffic, duration_s: float | None = None) -> int:
    """Samples in the record: ``duration_s``, else ``integration.duration_s``, else until the
    last vehicle has left the exit road."""
    dur = duration_s if duration_s is not None else params.integration.duration_s
    if dur is None:
        if len(traffic) == 0:
            raise ParameterError("integration.duration_s = null: with no traffic the duration must be given")
        x0, x1 = road_extent(params)
        dur = float(np.max(np.asarray(traffic.entry_time_s) + (x1 - x0) / np.asarray(traffic.speed_m_s)))
    if not (dur > 0 and math.isfinite(dur)):
        raise ParameterError(f"duration_s = {dur!r}: must be a number > 0")
    return int(math.ceil(dur / params.integration.dt_s - 1e-9)) + 1


@dataclass
class Model:
    """The arrays the kernel needs (built once per simulation)."""
    co: np.ndarray
    MbT: np.ndarray        # band of [m_b], transposed (7 x n)
    KbT: np.ndarray
    a0: float
    a1: float
    Sbase: np.ndarray
    LUbase: np.ndarray
    partial: np.ndarray
    fixed: np.ndarray
    d0: np.ndarray
    parked: np.ndarray     # rows x, mv, kv, cv, mw
    pstate0: np.ndarray
    phic: float            # phi of the contact shape functions (0: Eq. 7)
    road: tuple            # profile grid: x0, dx, r, r'


def _parked_arrays(params: Parameters) -> np.ndarray:
    ins = params.instrumented
    k = len(ins.positions_m)
    return np.array([list(ins.positions_m), [ins.body_mass_kg] * k, [ins.stiffness_n_m] * k,
                     [ins.damping_n_s_m] * k, [ins.wheel_mass_kg] * k], dtype=float).reshape(5, k)


def build_model(params: Parameters, profile) -> Model:
    """Band matrices, the cached factor of the constant part and the static equilibrium."""
    br = params.bridge
    ig = params.integration
    ne = br.n_elements
    L = br.length_m
    co = integration.coefficients(ig.alpha_m, ig.alpha_f, ig.dt_s)
    phic = beam.contact_phi(br)
    M, K = beam.assemble(br)
    a0, a1 = beam.rayleigh_coefficients(br)
    fixed = beam.fixed_dofs(ne)
    free = beam.free_dofs(ne)
    n = M.shape[0]
    MbT, KbT = beam.to_band(M).T.copy(), beam.to_band(K).T.copy()
    S = co[5] * M + co[6] * (a0 * M + a1 * K) + co[7] * K
    S[fixed, :] = 0.0
    S[:, fixed] = 0.0
    S[fixed, fixed] = 1.0
    Sbase = beam.to_band(S)
    parked = _parked_arrays(params)
    rx0, rdx, rr, rrp = _profile_arrays(profile)
    # the parked vehicles' matrix blocks are constant: put them in the base band
    Nv, dNv, d2Nv, zb = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    dummy = np.zeros(n)
    F = np.zeros(n)
    g = ig.gravity_m_s2
    for x, mv, kv, cv, mw in parked.T:
        e = integration.contact(x, L, ne, Nv, dNv, d2Nv, phic)
        integration._vehicle_on_bridge(Nv, dNv, d2Nv, 0.0, mv, kv, cv, mw, 0.0, 0.0, 0.0, e,
                                       dummy, dummy, dummy, 0.0, 0.0, 0.0, co, Sbase, np.zeros(n), True, zb)
        F[2 * e:2 * e + 4] -= (mv + mw) * g * Nv
    LU = Sbase.copy()
    integration.band_lu(LU, 0)
    partial = integration.partial_factors(Sbase, LU, ne)
    # static equilibrium: [k_b] u = -(m_w + m_v) g {N}; each body rests on its spring
    d0 = np.zeros(n)
    d0[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    pstate0 = np.zeros((parked.shape[1], 3))
    for i, x in enumerate(parked[0]):
        e = integration.contact(x, L, ne, Nv, dNv, d2Nv, phic)
        r, _ = integration.road(x, rx0, rdx, rr, rrp)
        pstate0[i, 0] = Nv @ d0[2 * e:2 * e + 4] + r
    return Model(co, MbT, KbT, a0, a1, Sbase, LU, partial, fixed.astype(np.int64), d0, parked, pstate0,
                 phic, (rx0, rdx, rr, rrp))


def _profile_arrays(profile):
    x = np.asarray(profile.x_m, float)
    r = np.ascontiguousarray(profile.r_m, dtype=float)
    rp = np.ascontiguousarray(np.gradient(r, x), dtype=float)
    return float(x[0]), float(x[1] - x[0]), r, rp


def _check_profile(params: Parameters, profile) -> None:
    from .errors import InputFileError
    x0, x1 = road_extent(params)
    x = np.asarray(profile.x_m)
    tol = 1e-6 * max(1.0, abs(x1 - x0))
    if x[0] > x0 + tol or x[-1] < x1 - tol:
        raise InputFileError(f"roughness profile covers x = {x[0]:g} .. {x[-1]:g} m; it must cover the road "
                             f"from {x0:g} to {x1:g} m (approach + bridge + exit)")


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
    """
    if traffic is None:
        traffic = default_traffic(params)
    if profile is None:
        profile = default_profile(params)
    _check_profile(params, profile)
    ns = n_samples(params, traffic, duration_s)
    model = build_model(params, profile)
    br = params.bridge
    L, ne = br.length_m, br.n_elements
    rx0, rdx, rr, rrp = model.road
    phic = model.phic
    x0, x1 = road_extent(params)

    pts = np.asarray(params.bridge_x_m, float)
    pt_e = np.empty(len(pts), np.int64)
    pt_N = np.empty((len(pts), 4))
    for i, x in enumerate(pts):
        pt_e[i], xi = beam.locate(x, L, ne)
        pt_N[i] = beam.shape_functions(xi, br.element_length_m, phic)[0]

    nv = len(traffic)
    f64 = lambda a: np.ascontiguousarray(a, dtype=float)
    entry, speed = f64(traffic.entry_time_s), f64(traffic.speed_m_s)
    vmv, vkv, vcv, vmw = (f64(traffic.body_mass_kg), f64(traffic.stiffness_n_m),
                          f64(traffic.damping_n_s_m), f64(traffic.wheel_mass_kg))
    vstate = np.zeros((max(nv, 1), 3))
    active = np.zeros(max(nv, 1), np.int64)
    counters = np.zeros(2, np.int64)

    d = model.d0.copy()
    v = np.zeros_like(d)
    a = np.zeros_like(d)
    pstate = model.pstate0.copy()
    npk = model.parked.shape[1]
    # one row beyond the record: the bridge acceleration at t_k is centred on it
    vacc = np.zeros((ns + 1, npk))
    bdisp = np.zeros((ns + 1, len(pts)))
    bacc = np.zeros((ns + 1, len(pts)))
    bdisp[0] = [pt_N[i] @ d[2 * pt_e[i]:2 * pt_e[i] + 4] for i in range(len(pts))]

    px, pmv, pkv, pcv, pmw = (np.ascontiguousarray(r) for r in model.parked)
    bar = _progress(ns, progress)
    k = 0
    while k < ns:
        k1 = min(k + CHUNK_STEPS, ns)
        integration.run_steps(
            k, k1, model.co, L, ne, phic, model.MbT, model.KbT, model.a0, model.a1, model.Sbase, model.LUbase,
            model.partial, model.fixed, px, pmv, pkv, pcv, pmw, pstate,
            entry, speed, vmv, vkv, vcv, vmw, vstate, x0, x1, active, counters,
            rx0, rdx, rr, rrp, params.integration.gravity_m_s2,
            d, v, a, pt_e, pt_N, vacc, bdisp, bacc)
        if bar is not None:
            bar.update(k1 - k)
        k = k1
    if bar is not None:
        bar.close()
    return Record(fs=1.0 / params.integration.dt_s, vehicle_acc=vacc[:ns],
                  sensor_x=np.asarray(params.instrumented.positions_m, float),
                  bridge_acc=bacc[:ns], bridge_disp=bdisp[:ns], bridge_x=pts, seed=params.seed,
                  params=to_json(params, __version__), version=__version__)


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="step", unit_scale=True, desc="simulate", file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)
