"""Independent solutions the coupled simulator is verified against (tests and the book).

Three references, none of which shares code with the finite-element model:

- :func:`fryba_deflection`: Frýba's series for a constant force crossing a simply
  supported beam (Euler-Bernoulli, or with shear flexibility and no rotary inertia);
- :func:`modal_vbi`: a modal-superposition model of sprung masses with wheels crossing the
  beam (plus parked vehicles and a road profile), written from the paper's Eqs. (1)-(5),
  (10) and (12) in sine modes and integrated by ``scipy.integrate.solve_ivp`` (DOP853);
- :func:`observed_orders`: the observed order of convergence of the time integration
  from records computed with successively halved steps.

:func:`single_span` and :func:`constant_force` build the test cases (the paper's bridge,
flat road, the moving vehicle entering the span at t = 0); :func:`correlation` and
:func:`rms` are the comparison measures.  ``tests/test_verification.py`` asserts the
bounds; the model chapter of the book plots the same comparisons.

Conventions of vbi: deflection positive upward, sample k of a record at t = k dt, SI units.
"""
from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Sequence

import numpy as np

__all__ = ["single_span", "constant_force", "beam_constants", "sine_mode_frequencies",
           "fryba_deflection", "ModalSolution", "modal_vbi", "observed_orders",
           "correlation", "rms"]


def single_span(**overrides: Any):
    """The paper's parameters with no parked vehicle, a flat road and no approach road.

    Parameters
    ----------
    **overrides
        Further ``section__field=value`` overrides for :func:`vbi.parameters.paper`.

    Returns
    -------
    vbi.parameters.Parameters
        Sensors at 7.5, 15 and 22.5 m unless overridden; a moving vehicle is at x = 0 at
        its entry time.
    """
    from .parameters import paper

    base = dict(instrumented__positions_m=[], record__bridge_x_m=[7.5, 15.0, 22.5],
                roughness__iso_class="none", road__approach_length_m=0.0)
    base.update(overrides)
    return paper(**base)


def constant_force(params, *, force_n: float, speed_m_s: float):
    """A "vehicle" that is a constant downward force: weight ``force_n``, no wheel mass.

    Parameters
    ----------
    params : vbi.parameters.Parameters
        Supplies the gravity.
    force_n : float
        The force, N.
    speed_m_s : float
        Its speed, m/s.

    Returns
    -------
    vbi.traffic.Traffic
        One vehicle on a 1e-6 N/m undamped spring (it transmits ~1e-10 N of dynamics).
    """
    from .traffic import Traffic

    return Traffic.single(speed_m_s=speed_m_s, body_mass_kg=force_n / params.integration.gravity_m_s2,
                          stiffness_n_m=1e-6, damping_n_s_m=0.0, wheel_mass_kg=0.0)


def beam_constants(bridge) -> tuple[float, float, float]:
    """Bending stiffness EI (N m^2), shear stiffness G A_s (N) and mass per length (kg/m).

    Parameters
    ----------
    bridge : vbi.parameters.BridgeSettings
        With ``poisson_ratio`` giving G = E / (2 (1 + nu)).

    Returns
    -------
    (float, float, float)
    """
    g_mod = bridge.youngs_modulus_pa / (2.0 * (1.0 + bridge.poisson_ratio))
    return (bridge.youngs_modulus_pa * bridge.second_moment_m4, g_mod * bridge.shear_area_m2,
            bridge.density_kg_m3 * bridge.area_m2)


def sine_mode_frequencies(bridge, n) -> np.ndarray:
    """Circular frequencies (rad/s) of the sine modes sin(n pi x / L) of the shear beam.

    Parameters
    ----------
    bridge : vbi.parameters.BridgeSettings
        The simply supported span.
    n : int or array of int
        Mode numbers.

    Returns
    -------
    numpy.ndarray
        omega_n = 1 / sqrt(m / (EI k^4) + m / (G A_s k^2)), k = n pi / L: bending and shear
        flexibility in series, no rotary inertia (Euler-Bernoulli for G A_s -> inf).
    """
    ei, gas, m = beam_constants(bridge)
    k = np.asarray(n, float) * math.pi / bridge.length_m
    return 1.0 / np.sqrt(m / (ei * k**4) + m / (gas * k**2))


def fryba_deflection(bridge, force_n: float, speed_m_s: float, x_m: float, t_s: np.ndarray,
                     n_terms: int = 400) -> np.ndarray:
    """Deflection of the undamped span under a constant force entering at t = 0 (Frýba).

    Parameters
    ----------
    bridge : vbi.parameters.BridgeSettings
        The simply supported span.
    force_n : float
        Downward force P, N.
    speed_m_s : float
        Its speed v, m/s.
    x_m : float
        Where the deflection is taken, m.
    t_s : numpy.ndarray
        Times, s.
    n_terms : int
        Terms of the series (400 leave < 1e-4 of the peak in the shear part's tail).

    Returns
    -------
    numpy.ndarray
        Upward deflection, m: while the force is on the span
        w = -sum 2P/(m L) / (w_n^2 - W_n^2) [sin W_n t - W_n/w_n sin w_n t] sin(n pi x/L),
        W_n = n pi v / L; free vibration afterwards.

    References
    ----------
    L. Frýba, *Vibration of Solids and Structures under Moving Loads*, 1972, Ch. 1.
    """
    t_s = np.asarray(t_s, float)
    _, _, m = beam_constants(bridge)
    length = bridge.length_m
    t_exit = length / speed_m_s
    w = np.zeros_like(t_s)
    tau = t_s - t_exit
    for n in range(1, n_terms + 1):
        wn = float(sine_mode_frequencies(bridge, n))
        on = n * math.pi * speed_m_s / length
        c = 2 * force_n / (m * length) / (wn**2 - on**2)
        q_on = c * (np.sin(on * t_s) - on / wn * np.sin(wn * t_s))
        q_exit = c * (math.sin(on * t_exit) - on / wn * math.sin(wn * t_exit))
        v_exit = c * on * (math.cos(on * t_exit) - math.cos(wn * t_exit))
        q_off = q_exit * np.cos(wn * tau) + v_exit / wn * np.sin(wn * tau)
        w -= np.where(t_s <= t_exit, q_on, q_off) * math.sin(n * math.pi * x_m / length)
    return w


class ModalSolution(NamedTuple):
    """What :func:`modal_vbi` returns (unpacks as ``disp, acc, parked_acc``).

    Attributes
    ----------
    disp : numpy.ndarray
        Bridge displacement at the output points, m, shape (n_t, n_x).
    acc : numpy.ndarray
        Bridge acceleration there, m/s^2.
    parked_acc : numpy.ndarray
        Parked bodies' accelerations, m/s^2, shape (n_t, n_parked).
    """

    disp: np.ndarray
    acc: np.ndarray
    parked_acc: np.ndarray


Road = tuple[Callable[[float], float], Callable[[float], float]]


def modal_vbi(params, moving: Sequence[tuple[float, dict]], parked: Sequence[tuple],
              t_out: np.ndarray, x_out: np.ndarray, n_modes: int = 20,
              road: Road | None = None) -> ModalSolution:
    """Sprung masses crossing the span, by modal superposition (independent of the FE model).

    Parameters
    ----------
    params : vbi.parameters.Parameters
        Bridge (its Rayleigh coefficients give zeta_n = a0 / (2 w_n) + a1 w_n / 2) and gravity.
    moving : sequence of (float, dict)
        (t_in, vehicle): the vehicle (keys ``speed_m_s``, ``body_mass_kg``, ``stiffness_n_m``,
        ``damping_n_s_m``, ``wheel_mass_kg``) is at x = 0 at t_in s, then at v (t - t_in).
    parked : sequence of (x, m_v, k_v, c_v, m_w)
        Parked vehicles (m, kg, N/m, N s/m, kg), starting from the modal static equilibrium.
    t_out : numpy.ndarray
        Output times, s (from 0).
    x_out : numpy.ndarray
        Output positions on the span, m.
    n_modes : int
        Sine modes kept.
    road : (callable, callable), optional
        Road profile r(x) (m) and its slope dr/dx; default flat.

    Returns
    -------
    ModalSolution

    Notes
    -----
    w(x, t) = sum_n Y_n(t) sin(n pi x / L), modal mass m L / 2.  The wheel follows the beam,
    q_w = w(x, t), so q_w'' = w_tt + 2 v w_xt + v^2 w_xx; the suspension force on the wheel is
    s = c_v (q_v' - q_w' - v r') + k_v (q_v - q_w - r) (Eqs. 1, 12), m_v q_v'' = -s, and the
    beam carries (m_v + m_w) g + m_w q_w'' - s at the contact (Eqs. 2, 10).  A vehicle enters
    resting on the profile.  Integrated piecewise between entries and exits by DOP853
    (rtol 1e-10).
    """
    from scipy.integrate import solve_ivp

    from .beam import rayleigh_coefficients

    b, g = params.bridge, params.integration.gravity_m_s2
    length = b.length_m
    _, _, m = beam_constants(b)
    nm = n_modes
    k = np.arange(1, nm + 1) * math.pi / length
    om = sine_mode_frequencies(b, np.arange(1, nm + 1))
    a0, a1 = rayleigh_coefficients(b)
    zeta = a0 / (2 * om) + a1 * om / 2
    mn = m * length / 2
    r, dr = road if road is not None else (lambda x: 0.0, lambda x: 0.0)
    keys = ("speed_m_s", "body_mass_kg", "stiffness_n_m", "damping_n_s_m", "wheel_mass_kg")
    veh = [(t_in, *(d[key] for key in keys)) for t_in, d in moving]
    psi = [np.sin(k * xp) for xp, *_ in parked]
    i_park = 2 * nm + 2 * len(veh)

    damp, stiff = 2 * zeta * om, om**2

    def accelerations(t, y):
        Y, Yd = y[:nm], y[nm:2 * nm]
        rhs = -mn * (damp * Yd + stiff * Y)
        q_dd = np.zeros(len(veh))
        wheels, wheel_masses = [], []      # the modal mass matrix is mn I + sum_j m_j phi_j phi_j^T
        for i, (t_in, v, mv, kv, cv, mw) in enumerate(veh):
            x = v * (t - t_in)
            if not 0.0 <= x <= length:
                continue      # not yet on the span, or on the rigid exit road
            ph, dph = np.sin(k * x), k * np.cos(k * x)
            q, qd = y[2 * nm + 2 * i], y[2 * nm + 2 * i + 1]
            s = cv * (qd - (ph @ Yd + v * (dph @ Y)) - v * dr(x)) + kv * (q - ph @ Y - r(x))
            wheels.append(ph)
            wheel_masses.append(mw)
            rhs -= ph * ((mv + mw) * g + mw * (2 * v * (dph @ Yd) - v * v * ((k * k * ph) @ Y)) - s)
            q_dd[i] = -s / mv
        p_dd = []
        for i, (xp, mvp, kvp, cvp, mwp) in enumerate(parked):
            j = i_park + 2 * i
            s = cvp * (y[j + 1] - psi[i] @ Yd) + kvp * (y[j] - psi[i] @ Y - r(xp))
            wheels.append(psi[i])
            wheel_masses.append(mwp)
            rhs -= psi[i] * ((mvp + mwp) * g - s)
            p_dd.append(-s / mvp)
        if not wheels:
            return rhs / mn, q_dd, p_dd
        # Woodbury: (mn I + U W U^T)^-1 = (I - U (mn W^-1 + U^T U)^-1 U^T) / mn, a p x p solve
        # (p wheels) instead of an n_modes x n_modes one
        U = np.array(wheels).T
        S = U.T @ U + np.diag(mn / np.array(wheel_masses))
        return (rhs - U @ np.linalg.solve(S, U.T @ rhs)) / mn, q_dd, p_dd

    def f(t, y):
        Ydd, q_dd, p_dd = accelerations(t, y)
        dy = np.zeros_like(y)
        dy[:nm], dy[nm:2 * nm] = y[nm:2 * nm], Ydd
        for i, (t_in, v, *_rest) in enumerate(veh):
            if 0.0 <= v * (t - t_in) <= length:
                dy[2 * nm + 2 * i], dy[2 * nm + 2 * i + 1] = y[2 * nm + 2 * i + 1], q_dd[i]
        for i, a in enumerate(p_dd):
            dy[i_park + 2 * i], dy[i_park + 2 * i + 1] = y[i_park + 2 * i + 1], a
        return dy

    y0 = np.zeros(i_park + 2 * len(parked))
    for i, (xp, mvp, kvp, cvp, mwp) in enumerate(parked):
        y0[:nm] -= (mvp + mwp) * g * psi[i] / (mn * om**2)
    for i, (xp, *_rest) in enumerate(parked):
        y0[i_park + 2 * i] = psi[i] @ y0[:nm] + r(xp)
    for i, (t_in, v, *_rest) in enumerate(veh):
        y0[2 * nm + 2 * i], y0[2 * nm + 2 * i + 1] = r(0.0), v * dr(0.0)
    t_out = np.asarray(t_out, float)
    t_end = float(t_out[-1])
    cuts = sorted({0.0, t_end} | {c for t_in, v, *_ in veh for c in (t_in, t_in + length / v)
                                  if 0.0 < c < t_end})
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-14, max_step=1e-3, dense_output=True)
    ys = np.empty((len(y0), len(t_out)))
    y = y0
    for ta, tb in zip(cuts[:-1], cuts[1:]):
        sol = solve_ivp(f, (ta, tb), y, **opts)
        if not sol.success:
            raise RuntimeError(f"modal_vbi: solve_ivp failed on [{ta}, {tb}] s: {sol.message}")
        sel = (t_out >= ta) & (t_out <= tb)
        ys[:, sel] = sol.sol(t_out[sel])
        y = sol.y[:, -1]
    shapes = np.sin(np.outer(np.asarray(x_out, float), k))
    disp = (shapes @ ys[:nm]).T
    acc = np.empty_like(disp)
    pacc = np.empty((len(t_out), len(parked)))
    for i, t in enumerate(t_out):
        Ydd, _, p_dd = accelerations(t, ys[:, i])
        acc[i] = shapes @ Ydd
        pacc[i] = p_dd
    return ModalSolution(disp, acc, pacc)


def observed_orders(records: Sequence[np.ndarray], dts: Sequence[float],
                    window_s: tuple[float, float] | None = None) -> np.ndarray:
    """Observed order of convergence from records with successively halved time steps.

    Parameters
    ----------
    records : sequence of numpy.ndarray
        One channel (1-D, sample k at t = k dt) per step in `dts`.
    dts : sequence of float
        The steps, s, each half the previous one.
    window_s : (float, float), optional
        Only the common samples in this time window, s, are compared (keep clear of
        kinks such as a load entering or leaving at a support).

    Returns
    -------
    numpy.ndarray
        ``p_i = log2(e_i / e_{i+1})``, ``e_i`` the rms difference between the records of steps i
        and i + 1 on the samples common to all (multiples of the coarsest step):
        ``len(dts) - 2`` values; 2 for a second-order scheme in its asymptotic range.
    """
    common = []
    for rec, dt in zip(records, dts):
        stride = int(round(dts[0] / dt))
        common.append(np.asarray(rec)[::stride])
    n = min(len(c) for c in common)
    t = np.arange(n) * dts[0]
    mask = np.ones(n, bool) if window_s is None else (t >= window_s[0]) & (t <= window_s[1])
    diffs = np.array([rms(common[i][:n][mask] - common[i + 1][:n][mask])
                      for i in range(len(dts) - 1)])
    return np.log2(diffs[:-1] / diffs[1:])


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two records (1 = same shape up to scale and offset)."""
    return float(np.corrcoef(a, b)[0, 1])


def rms(a: np.ndarray) -> float:
    """Root mean square of a record (its unit)."""
    return float(np.sqrt(np.mean(np.asarray(a) ** 2)))
