"""Generalized-alpha time stepping of the coupled vehicle-bridge system (Eqs. 14-32).

The compiled kernel: arrays only (the named tuples of :mod:`vbi.kernel_data`), no other vbi
import; every compiled function here (numba's disk cache is invalidated per file), with
``error_model="numpy"`` (no zero test per division; none is zero): 7 % faster, same bits.

Scheme (Chung & Hulbert 1993) for ``M a + C v + K d = F`` with time-varying matrices::

    M(t_a) [(1-am) a1 + am a0] + C(t_a) [(1-af) v1 + af v0] + K(t_a) [(1-af) d1 + af d0] = F(t_a)
    v1 = v0 + dt [(1-g) a0 + g a1],   d1 = d0 + dt v0 + dt^2 [(1/2-b) a0 + b a1]

with ``t_a = t_n + (1-af) dt``, ``g = 1/2 - am + af``, ``b = (1 - am + af)^2 / 4``
(second order, unconditionally stable for ``am <= af <= 1/2``; the paper's
``am = af = 1/2`` gives g = 1/2, b = 1/4).  Contact positions, convective terms and
roughness are evaluated at ``t_a``.

Each step solves for the new bridge accelerations with the constant part of the effective
matrix (banded beam + parked vehicles), factored once by a twisted block LU over the
nodes' 2 x 2 blocks (:func:`vbi.banded.block_factor`: each sweep is two independent
chains of n / 4 nodes).  A vehicle on the bridge adds a rank-one block ``{N} {u}^T`` on one element's
4 DOFs once its body DOF is condensed out; the Woodbury identity accounts for these with the
element's precomputed inverse columns and an m x m system (m vehicles on the bridge).
Vehicles on the rigid roads are single-DOF systems, same scheme."""
from __future__ import annotations

import numpy as np
from numba import njit

P = 3          # half-bandwidth
W = 2 * P + 1  # band width


def numerical_frequency(f_hz, dt_s: float, alpha_m: float = 0.5, alpha_f: float = 0.5) -> np.ndarray:
    """Frequency (Hz) at which the scheme integrates undamped modes of ``f_hz`` (Hz) with the
    step ``dt_s`` (s) and the weights ``alpha_m``, ``alpha_f``, as an array.

    From the eigenvalues ``exp(+-i w_num dt)`` of the scheme's amplification matrix for
    ``a + w^2 d = 0``.  For ``alpha_m = alpha_f`` (gamma = 1/2, beta = 1/4) this is the
    trapezoidal rule's ``arctan(pi f dt) / (pi dt)``: periods lengthen by ~(2 pi f dt)^2 / 12.
    """
    am, af, out = alpha_m, alpha_f, []
    g, b = 0.5 - am + af, 0.25 * (1.0 - am + af) ** 2
    for f in np.atleast_1d(np.asarray(f_hz, float)):
        w2 = (2 * np.pi * f) ** 2
        # rows: d1, v1, a1 in terms of (d0, v0, a0); a1 from the balance at the alpha-level
        s = (1 - am) + (1 - af) * b * dt_s ** 2 * w2
        a_row = -np.array([(w2), (1 - af) * dt_s * w2, am + (1 - af) * (0.5 - b) * dt_s ** 2 * w2]) / s
        A = np.array([[1.0, dt_s, (0.5 - b) * dt_s ** 2], [0.0, 1.0, (1 - g) * dt_s], [0.0, 0.0, 0.0]])
        A += np.outer([b * dt_s ** 2, g * dt_s, 1.0], a_row)   # row 2 was zero: becomes a_row
        lam = np.linalg.eigvals(A)
        pair = lam[np.abs(lam.imag) > 1e-14]  # the physical pair; the third root is spurious
        out.append(np.abs(np.angle(pair)).max() / (2 * np.pi * dt_s) if pair.size else 0.0)
    return np.array(out)


# ----------------------------------------------------------------------------- block algebra
@njit(cache=True, error_model="numpy")
def block_solve(f, x):
    """Solve in place with the twisted block LU factor ``f`` of :func:`vbi.banded.block_factor`.

    Parameters
    ----------
    f : ndarray, shape (n / 2, 3, 4)
        Per node: multiplier, neighbour block and inverse pivot, row-major 2 x 2.
    x : ndarray, shape (n,)
        The right-hand side, overwritten by the solution.
    """
    nn = f.shape[0]
    m = (nn - 1) // 2
    # forward from both ends (the end nodes' multipliers are zero); each chain carries its
    # node's two unknowns in registers; the inverse pivot's product is off the chain
    y0 = y1 = q0 = q1 = 0.0
    for t in range(nn - 1 - m):
        i = nn - 1 - t
        q0, q1 = x[2 * i] - (f[i, 0, 0] * q0 + f[i, 0, 1] * q1), x[2 * i + 1] - (f[i, 0, 2] * q0 + f[i, 0, 3] * q1)
        x[2 * i], x[2 * i + 1] = f[i, 2, 0] * q0 + f[i, 2, 1] * q1, f[i, 2, 2] * q0 + f[i, 2, 3] * q1
        if t < m:
            y0, y1 = x[2 * t] - (f[t, 0, 0] * y0 + f[t, 0, 1] * y1), x[2 * t + 1] - (f[t, 0, 2] * y0 + f[t, 0, 3] * y1)
            x[2 * t], x[2 * t + 1] = f[t, 2, 0] * y0 + f[t, 2, 1] * y1, f[t, 2, 2] * y0 + f[t, 2, 3] * y1
    # the middle node, from both sides
    r0 = x[2 * m] - (f[m, 0, 0] * y0 + f[m, 0, 1] * y1) - (f[m, 1, 0] * q0 + f[m, 1, 1] * q1)
    r1 = x[2 * m + 1] - (f[m, 0, 2] * y0 + f[m, 0, 3] * y1) - (f[m, 1, 2] * q0 + f[m, 1, 3] * q1)
    y0, y1 = f[m, 2, 0] * r0 + f[m, 2, 1] * r1, f[m, 2, 2] * r0 + f[m, 2, 3] * r1
    x[2 * m], x[2 * m + 1] = y0, y1
    q0, q1 = y0, y1
    # backward, from the middle outwards
    for t in range(nn - 1 - m):
        i = m + 1 + t
        q0, q1 = x[2 * i] - (f[i, 1, 0] * q0 + f[i, 1, 1] * q1), x[2 * i + 1] - (f[i, 1, 2] * q0 + f[i, 1, 3] * q1)
        x[2 * i], x[2 * i + 1] = q0, q1
        if t < m:
            j = m - 1 - t
            y0, y1 = x[2 * j] - (f[j, 1, 0] * y0 + f[j, 1, 1] * y1), x[2 * j + 1] - (f[j, 1, 2] * y0 + f[j, 1, 3] * y1)
            x[2 * j], x[2 * j + 1] = y0, y1


# ----------------------------------------------------------------------------- contact
@njit(cache=True, error_model="numpy")
def shape_into(xi, l, phi, N, dN, d2N):
    """Deflection shape functions of an element and their derivatives, in place.

    Parameters
    ----------
    xi, l : float
        Local coordinate ``(x - x_e) / l`` in [0, 1]; element length l, m.
    phi : float
        ``0``: the cubic Hermitian functions of Eq. (7); ``12 E I / (G A_s l^2) > 0``:
        those of the interdependent Timoshenko element (Friedman & Kosmatka 1993).
    N, dN, d2N : ndarray, shape (4,)
        Receive N, dN/dx (1/m) and d2N/dx2 (1/m^2) on the DOFs (w1, theta1, w2, theta2).
    """
    x2 = xi * xi
    x3 = x2 * xi
    c = 1.0 / (1.0 + phi)
    N[0] = c * (1.0 - 3.0 * x2 + 2.0 * x3 + phi * (1.0 - xi))
    N[1] = c * l * (xi - 2.0 * x2 + x3 + 0.5 * phi * (xi - x2))
    N[2] = c * (3.0 * x2 - 2.0 * x3 + phi * xi)
    N[3] = c * l * (x3 - x2 + 0.5 * phi * (x2 - xi))
    dN[0] = c * (-6.0 * xi + 6.0 * x2 - phi) / l
    dN[1] = c * (1.0 - 4.0 * xi + 3.0 * x2 + 0.5 * phi * (1.0 - 2.0 * xi))
    dN[2] = c * (6.0 * xi - 6.0 * x2 + phi) / l
    dN[3] = c * (3.0 * x2 - 2.0 * xi + 0.5 * phi * (2.0 * xi - 1.0))
    d2N[0] = c * (-6.0 + 12.0 * xi) / (l * l)
    d2N[1] = c * (-4.0 + 6.0 * xi - phi) / l
    d2N[2] = c * (6.0 - 12.0 * xi) / (l * l)
    d2N[3] = c * (6.0 * xi - 2.0 + phi) / l


@njit(cache=True, error_model="numpy")
def contact(x, L, ne, Nv, dNv, d2Nv, phi):
    """Element of a contact point and its shape functions (Eqs. 3-7).

    Parameters
    ----------
    x, L : float
        Contact point (clipped to the span) and span, m.
    ne : int
        Number of elements.
    Nv, dNv, d2Nv : ndarray, shape (4,)
        Receive {N}, {N'}, {N''} (:func:`shape_into`), zero on the supported deflections.
    phi : float
        phi of the contact shape functions (0: Eq. 7).

    Returns
    -------
    int
        The element index.
    """
    l = L / ne
    e = min(max(int(x / l), 0), ne - 1)
    shape_into((x - e * l) / l, l, phi, Nv, dNv, d2Nv)
    if e == 0:
        Nv[0] = dNv[0] = d2Nv[0] = 0.0
    if e == ne - 1:
        Nv[2] = dNv[2] = d2Nv[2] = 0.0
    return e


@njit(cache=True, error_model="numpy")
def road(x, x0, dx, r, rp):
    """Roughness r(x) (m) and slope r'(x) (-), linear between the grid points ``x0 + i dx``
    (x0, dx in m; ``r``, ``rp`` the values there), clamped at the ends (Eqs. 12, 34)."""
    s = (x - x0) / dx
    i = int(np.floor(s))
    if i < 0:
        i = 0
        s = 0.0
    if i > r.shape[0] - 2:
        i = r.shape[0] - 2
        s = float(r.shape[0] - 1)
    f = s - i
    return r[i] + f * (r[i + 1] - r[i]), rp[i] + f * (rp[i + 1] - rp[i])


# ----------------------------------------------------------------------------- one vehicle
@njit(cache=True, error_model="numpy")
def vehicle_block(N, dN, d2N, eta, mv, kv, cv, mw, scheme, z, u):
    """One bridge-coupled vehicle's terms in the step's linear system, body DOF condensed out.

    Parameters
    ----------
    N, dN, d2N : ndarray, shape (4,)
        {N}, {N'} (1/m), {N''} (1/m^2) at the contact (:func:`contact`).
    eta : float
        Speed, m/s (0 for a parked vehicle).
    mv, kv, cv, mw : float
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg).
    scheme : vbi.kernel_data.Scheme
        The scheme's constants (multipliers g0, g1, g2 of M, C, K).
    z, u : ndarray, shape (4,)
        Receive ``z = -S_vb`` and the block's row {u}.

    Returns
    -------
    S_qq, h : float
        The body's own diagonal term and ``h = -S_qv / S_qq``.

    Notes
    -----
    The wheel adds ``m_w {N}{N}^T``, ``2 m_w eta {N}{N'}^T + c_v {N}{N}^T`` and
    ``m_w eta^2 {N}{N''}^T + c_v eta {N}{N'}^T + k_v {N}{N}^T`` to [M_bb], [D_bb], [K_bb]
    (Eqs. 23-25) and couples to the body through Eqs. (27)-(29); condensing the body
    leaves the rank-one block ``{N}{u}^T`` with ``u = w - h z`` on the element's DOFs.
    """
    g0, g1, g2 = scheme.mass_coefficient, scheme.damping_coefficient, scheme.stiffness_coefficient
    Sqq = g0 * mv + g1 * cv + g2 * kv
    h = (g1 * cv + g2 * kv) / Sqq
    for j in range(4):
        z[j] = g1 * cv * N[j] + g2 * (kv * N[j] + cv * eta * dN[j])
        wj = (g0 * mw * N[j] + g1 * (2.0 * mw * eta * dN[j] + cv * N[j])
              + g2 * (mw * eta * eta * d2N[j] + cv * eta * dN[j] + kv * N[j]))
        u[j] = wj - h * z[j]
    return Sqq, h


@njit(cache=True, error_model="numpy")
def _vehicle_residual(N, dN, d2N, eta, mv, kv, cv, mw, g, rr, rdot, e, a, ve, de, qdd, veq, deq, h, scheme,
                      res):
    """Add one bridge-coupled vehicle's residual (Eqs. 8-13, 31-32) to ``res``; return r_q."""
    am, b0 = scheme.alpha_m, 2 * e
    Na = Nve = dNve = Nde = dNde = d2Nde = 0.0
    for i in range(4):
        Na += N[i] * a[b0 + i]
        Nve += N[i] * ve[b0 + i]
        dNve += dN[i] * ve[b0 + i]
        Nde += N[i] * de[b0 + i]
        dNde += dN[i] * de[b0 + i]
        d2Nde += d2N[i] * de[b0 + i]
    # vehicle row (Eq. 8 with Eqs. 27, 29, 31)
    rq = (cv * rdot + kv * rr - am * mv * qdd - cv * (veq - Nve) - kv * (deq - Nde) + cv * eta * dNde)
    # bridge rows, all along {N} (Eqs. 23-25, 28, 32)
    fb = (-am * mw * Na - (2.0 * mw * eta * dNve + cv * Nve)
          - (mw * eta * eta * d2Nde + cv * eta * dNde + kv * Nde)
          + cv * veq + kv * deq - (mw + mv) * g - cv * rdot - kv * rr)
    fb += h * rq  # condensation of the vehicle DOF
    for i in range(4):
        res[b0 + i] += fb * N[i]
    return rq


@njit(cache=True, error_model="numpy")
def _advance(state, j, qa, dt, gam, bet):
    """Newmark update of row ``j`` = [q, q', q''] of a vehicle state with the new q''."""
    q, qd, qdd = state[j, 0], state[j, 1], state[j, 2]
    state[j, 0] = q + dt * qd + dt * dt * ((0.5 - bet) * qdd + bet * qa)
    state[j, 1] = qd + dt * ((1.0 - gam) * qdd + gam * qa)
    state[j, 2] = qa


@njit(cache=True, error_model="numpy")
def _woodbury(n_on, on, me, mN, mu, inverse, x, C):
    """Turn ``x = S0^{-1} r`` into ``(S0 + sum_a {N_a}{u_a}^T)^{-1} r``, in place.

    Woodbury identity: ``x - Z (I + U^T Z)^{-1} U^T x`` with ``Z = S0^{-1} [N_a]``,
    combined from the rows of ``inverse`` (the columns of S0^{-1}) on each vehicle's
    element.  The m x m matrix differs from the identity by about the wheels' share of
    the element's effective mass (~1e-2 here), so it is solved without pivoting.
    """
    for a in range(n_on):          # [I + U^T Z | U^T x]
        ba = 2 * me[on[a]]
        u = mu[on[a]]
        for b in range(n_on):
            bb = 2 * me[on[b]]
            N = mN[on[b]]
            s = 1.0 if a == b else 0.0
            for k in range(4):
                s += N[k] * (u[0] * inverse[bb + k, ba] + u[1] * inverse[bb + k, ba + 1]
                             + u[2] * inverse[bb + k, ba + 2] + u[3] * inverse[bb + k, ba + 3])
            C[a, b] = s
        C[a, n_on] = u[0] * x[ba] + u[1] * x[ba + 1] + u[2] * x[ba + 2] + u[3] * x[ba + 3]
    for k in range(n_on):
        for i in range(k + 1, n_on):
            f = C[i, k] / C[k, k]
            for j in range(k + 1, n_on + 1):
                C[i, j] -= f * C[k, j]
    for k in range(n_on - 1, -1, -1):
        s = C[k, n_on]
        for j in range(k + 1, n_on):
            s -= C[k, j] * C[j, n_on]
        C[k, n_on] = s / C[k, k]
    # x -= Z c, one pass per vehicle over the four inverse columns of its element
    n = x.shape[0]
    for b in range(n_on):
        bb = 2 * me[on[b]]
        N = mN[on[b]]
        w0, w1, w2, w3 = C[b, n_on] * N[0], C[b, n_on] * N[1], C[b, n_on] * N[2], C[b, n_on] * N[3]
        g0, g1, g2, g3 = inverse[bb], inverse[bb + 1], inverse[bb + 2], inverse[bb + 3]
        for i in range(n):
            x[i] -= w0 * g0[i] + w1 * g1[i] + w2 * g2[i] + w3 * g3[i]


@njit(cache=True, error_model="numpy")
def _body_acceleration(x, eta, q, qd, mv, kv, cv, L, ne, phi, d, v, rp, work):
    """A moving body's acceleration by Eq. 1 at its contact x (m): speed eta, body state q, q',
    m_v, k_v, c_v; the wheel on the bridge (DOFs d, v) or on the road."""
    qw = qwd = 0.0
    if 0.0 <= x <= L:
        N, dN, b0 = work[0], work[1], 2 * contact(x, L, ne, work[0], work[1], work[2], phi)
        for i in range(4):
            qw += N[i] * d[b0 + i]
            qwd += N[i] * v[b0 + i] + eta * dN[i] * d[b0 + i]   # convective: d/dt w(x(t), t)
    r, rs = road(x, rp.x0, rp.dx, rp.elevation, rp.slope)
    return (cv * (qwd + eta * rs - qd) + kv * (qw + r - q)) / mv


# ----------------------------------------------------------------------------- the kernel
@njit(cache=True, error_model="numpy")
def run_steps(k0, k1, scheme, bridge, parked, moving, road_profile, gravity, state, record):
    """Advance steps ``k0 .. k1-1`` (t_k = k dt), writing samples ``k+1`` of the record.

    Parameters
    ----------
    k0, k1 : int
        First and one-past-last step.
    scheme, bridge : vbi.kernel_data.Scheme, vbi.kernel_data.BridgeMatrices
        The scheme's constants; the beam and the factored constant part of the system.
    parked, moving : vbi.kernel_data.ParkedVehicles, vbi.kernel_data.MovingVehicles
        The instrumented vehicles and the traffic (states, active list, counters
        updated in place).
    road_profile : vbi.kernel_data.RoadProfile
        The road roughness.
    gravity : float
        g, m/s^2 (the vehicles' weight on the bridge, Eq. 32).
    state : vbi.kernel_data.BridgeState
        Bridge DOFs at step ``k0``, advanced in place to ``k1``.
    record : vbi.kernel_data.RecordBuffers
        Rows ``k0 + 1 .. k1`` are written (row ``k0`` of the bridge acceleration completed).

    Notes
    -----
    The coupled system (18)-(32), vehicles' body DOFs condensed out of each step's linear
    system.  Everything changing is updated in place: a run split into chunks gives the same.

    What is recorded.  With ``am = af = 1/2`` the scheme is non-dissipative and its
    acceleration variable carries an undamped alternating component, ``a_n ~ (-1)^n``,
    which cancels in the velocity and displacement updates but which every change of the
    moving-load pattern excites again.  So the record never uses the raw acceleration: the
    instrumented bodies' (parked, and the drive-by ones among the moving vehicles) is their
    own equation of motion (Eq. 1) at ``t_{n+1}`` from the computed displacements and
    velocities; the bridge acceleration at ``t_n`` is ``(v_{n+1} - v_{n-1}) / (2 dt)``,
    the mean of two steps' mean accelerations ``(1-g) a_n + g a_{n+1}`` (second order,
    the alternating component cancels), so the kernel runs one step beyond the record.
    """
    am, af, gam, bet, dt = scheme.alpha_m, scheme.alpha_f, scheme.gamma, scheme.beta, scheme.dt
    cv_, cd0 = scheme.velocity_from_acceleration, scheme.displacement_from_velocity
    cd1 = scheme.displacement_from_acceleration
    L, ne, phic = bridge.length, bridge.n_elements, bridge.contact_phi
    pstate, vstate, active, counters = parked.state, moving.state, moving.active, moving.counters
    x_start = moving.x_start
    rx0, rdx, rr, rrp = road_profile.x0, road_profile.dx, road_profile.elevation, road_profile.slope
    d, v, a = state.displacement, state.velocity, state.acceleration
    pt_e, pt_N = record.point_element, record.point_shape
    n = d.shape[0]
    n_track = record.moving_acc.shape[1]
    npk = pstate.shape[0]
    nveh = moving.entry_time.shape[0]
    nm = max(nveh, 1)
    res = np.zeros(n)            # right-hand side, then the new accelerations
    ve, de = np.empty(n), np.empty(n)
    wa, wk = np.zeros(n + 2 * P), np.zeros(n + 2 * P)  # padded operands of the band products
    # per vehicle: z (4), then S_qq, h, r_q (constant when parked but r_q); for the moving
    # ones also {N}, {N'}, {N''}, {u}, the element (-1 off the bridge) and the slots on it
    pz, pS, ph, pr = np.empty((npk, 4)), np.empty(npk), np.empty(npk), np.empty(npk)
    four = np.empty((5, nm, 4))
    mz, mN, mdN, md2N, mu = four[0], four[1], four[2], four[3], four[4]
    for ip in range(npk):
        pS[ip], ph[ip] = vehicle_block(parked.shape[ip], parked.shape_slope[ip], parked.shape_curvature[ip], 0.0,
                                       parked.body_mass[ip], parked.stiffness[ip], parked.damping[ip],
                                       parked.wheel_mass[ip], scheme, pz[ip], mu[0])
    mS, mr, scratch = np.empty(nm), np.empty(nm), np.empty((3, 4))
    me, on = np.empty(nm, np.int64), np.empty(nm, np.int64)
    C = np.empty((4, 5))         # Woodbury workspace, grown if more are on the bridge
    ra0, ra1 = bridge.rayleigh_mass, bridge.rayleigh_stiffness
    # the first step's bridge predictors (the later steps': in the bridge update)
    for i in range(n):
        ve[i] = v[i] + cv_ * a[i]
        de[i] = d[i] + cd0 * v[i] + cd1 * a[i]
        wa[P + i] = am * a[i] + ra0 * ve[i]       # M (am a0) + (a0 M) ve  (Rayleigh C)
        wk[P + i] = ra1 * ve[i] + de[i]           # (a1 K) ve + K de
    for k in range(k0, k1):
        tn = k * dt
        ta = tn + (1.0 - af) * dt
        # vehicles entering the approach road start in equilibrium on the profile
        while counters[0] < nveh and moving.entry_time[counters[0]] <= tn:
            j = counters[0]
            xj = x_start + moving.speed[j] * (tn - moving.entry_time[j])
            rj, rpj = road(xj, rx0, rdx, rr, rrp)
            vstate[j, 0] = rj
            vstate[j, 1] = moving.speed[j] * rpj
            vstate[j, 2] = 0.0
            active[counters[1]] = j
            counters[1] += 1
            counters[0] += 1
        # the residual of the constant part, over the transposed band: the rows are
        # independent and vectorise
        for i in range(n):
            s = 0.0
            for c in range(W):
                s -= bridge.mass_band_t[c, i] * wa[i + c] + bridge.stiffness_band_t[c, i] * wk[i + c]
            res[i] = s
        # parked vehicles: constant matrix part is in the factor, residual every step
        for ip in range(npk):
            q, qd, qdd = pstate[ip, 0], pstate[ip, 1], pstate[ip, 2]
            pr[ip] = _vehicle_residual(parked.shape[ip], parked.shape_slope[ip], parked.shape_curvature[ip], 0.0,
                                       parked.body_mass[ip], parked.stiffness[ip], parked.damping[ip],
                                       parked.wheel_mass[ip], gravity, parked.elevation[ip], 0.0, parked.element[ip],
                                       a, ve, de, qdd, qd + cv_ * qdd, q + cd0 * qd + cd1 * qdd, ph[ip], scheme, res)
        # moving vehicles: residual rows, and the block {N}{u}^T of those on the bridge
        n_on = 0
        for ii in range(counters[1]):
            j = active[ii]
            eta = moving.speed[j]
            xa = x_start + eta * (ta - moving.entry_time[j])
            q, qd, qdd = vstate[j, 0], vstate[j, 1], vstate[j, 2]
            veq = qd + cv_ * qdd
            deq = q + cd0 * qd + cd1 * qdd
            rj, rpj = road(xa, rx0, rdx, rr, rrp)
            mv, kv, cv, mw = moving.body_mass[j], moving.stiffness[j], moving.damping[j], moving.wheel_mass[j]
            me[ii] = -1
            if 0.0 <= xa <= L:
                e = contact(xa, L, ne, mN[ii], mdN[ii], md2N[ii], phic)
                me[ii] = e
                N, dN, d2N = mN[ii], mdN[ii], md2N[ii]
                Sqq, h = vehicle_block(N, dN, d2N, eta, mv, kv, cv, mw, scheme, mz[ii], mu[ii])
                rq = _vehicle_residual(N, dN, d2N, eta, mv, kv, cv, mw, gravity, rj, eta * rpj, e, a, ve, de,
                                       qdd, veq, deq, h, scheme, res)
                on[n_on] = ii
                n_on += 1
            else:
                # rigid road: the wheel follows the profile only (q_w = 0)
                Sqq = scheme.mass_coefficient * mv + scheme.damping_coefficient * cv + scheme.stiffness_coefficient * kv
                rq = (cv * eta * rpj + kv * rj - am * mv * qdd - cv * veq - kv * deq)
            mS[ii] = Sqq
            mr[ii] = rq
        for i in range(bridge.fixed_dofs.shape[0]):
            res[bridge.fixed_dofs[i]] = 0.0
        # the new bridge accelerations: the constant part's solution, then the Woodbury correction
        block_solve(bridge.effective_blocks, res)
        if n_on > 0:
            if n_on > C.shape[0]:
                C = np.empty((2 * n_on, 2 * n_on + 1))
            _woodbury(n_on, on, me, mN, mu, bridge.effective_inverse, res, C)
        # the step's mean bridge acceleration (v1 - v0) / dt, before a is overwritten
        for ip in range(pt_e.shape[0]):
            b0 = 2 * pt_e[ip]
            sa = 0.0
            for i in range(4):
                sa += pt_N[ip, i] * ((1.0 - gam) * a[b0 + i] + gam * res[b0 + i])
            # centred at t_k: (v_{k+1} - v_{k-1}) / 2 dt; the row k+1 is completed next step
            record.bridge_acc[k, ip] = 0.5 * (record.bridge_acc[k, ip] + sa)
            record.bridge_acc[k + 1, ip] = sa
        # update bridge, and the next step's predictors in the same pass
        for i in range(n):
            a1 = res[i]
            d1 = d[i] + dt * v[i] + dt * dt * ((0.5 - bet) * a[i] + bet * a1)
            v1 = v[i] + dt * ((1.0 - gam) * a[i] + gam * a1)
            d[i], v[i], a[i] = d1, v1, a1
            ve[i] = ve1 = v1 + cv_ * a1
            de[i] = de1 = d1 + cd0 * v1 + cd1 * a1
            wa[P + i] = am * a1 + ra0 * ve1
            wk[P + i] = ra1 * ve1 + de1
        # vehicle accelerations from the condensed rows, then their update
        for ip in range(npk):
            b0 = 2 * parked.element[ip]
            s = pr[ip]
            for i in range(4):
                s += pz[ip, i] * a[b0 + i]
            _advance(pstate, ip, s / pS[ip], dt, gam, bet)
            # measured acceleration: the body's own equation of motion (Eq. 1) at t_{n+1}
            qw, qwd = 0.0, 0.0
            for i in range(4):
                qw += parked.shape[ip, i] * d[b0 + i]
                qwd += parked.shape[ip, i] * v[b0 + i]
            record.vehicle_acc[k + 1, ip] = (parked.damping[ip] * (qwd - pstate[ip, 1]) + parked.stiffness[ip]
                                             * (qw + parked.elevation[ip] - pstate[ip, 0])) / parked.body_mass[ip]
        kept = 0
        for ii in range(counters[1]):
            j = active[ii]
            s = mr[ii]
            if me[ii] >= 0:
                b0 = 2 * me[ii]
                for i in range(4):
                    s += mz[ii, i] * a[b0 + i]
            _advance(vstate, j, s / mS[ii], dt, gam, bet)
            if n_track > 0 and record.moving_column[j] >= 0:   # a drive-by vehicle: as the parked
                x1 = x_start + moving.speed[j] * (tn + dt - moving.entry_time[j])
                record.moving_acc[k + 1, record.moving_column[j]] = _body_acceleration(
                    x1, moving.speed[j], vstate[j, 0], vstate[j, 1], moving.body_mass[j], moving.stiffness[j],
                    moving.damping[j], L, ne, phic, d, v, road_profile, scratch)
            if x_start + moving.speed[j] * (tn + dt - moving.entry_time[j]) <= moving.x_end:
                active[kept] = j
                kept += 1
        counters[1] = kept
        for ip in range(pt_e.shape[0]):
            b0 = 2 * pt_e[ip]
            sd = 0.0
            for i in range(4):
                sd += pt_N[ip, i] * d[b0 + i]
            record.bridge_disp[k + 1, ip] = sd
