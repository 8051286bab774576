"""Generalized-alpha time stepping of the coupled vehicle-bridge system (Eqs. 14-32).

The kernel takes arrays only (the Python layer in :mod:`vbi.simulation` builds them).

Scheme (Chung & Hulbert 1993) for ``M a + C v + K d = F`` with time-varying matrices::

    M(t_a) [(1-am) a1 + am a0] + C(t_a) [(1-af) v1 + af v0] + K(t_a) [(1-af) d1 + af d0] = F(t_a)
    v1 = v0 + dt [(1-g) a0 + g a1],   d1 = d0 + dt v0 + dt^2 [(1/2-b) a0 + b a1]

with ``t_a = t_n + (1-af) dt``, ``g = 1/2 - am + af`` and ``b = (1 - am + af)^2 / 4``
(second order, unconditionally stable for ``am <= af <= 1/2``).  The paper's choice
``am = af = 1/2`` gives ``g = 1/2``, ``b = 1/4``.  Contact positions, the convective
terms and the roughness are all evaluated at ``t_a``.

Why it is fast: the beam matrices are banded (half-bandwidth 3: an element couples the
4 consecutive DOFs of its two nodes).  Each vehicle on the bridge adds, through its
contact vector {N} (Eq. 7), only a rank-one block ``{N} {w}^T`` on one element's 4 DOFs
once its own body DOF is condensed out, so every step is: copy the constant band,
add those blocks, factor the band (LU without pivoting; the effective matrix is
dominated by the SPD beam part) and solve.  The factorisation restarts at the first
element touched by a moving vehicle: rows above it are those of the cached factor of
the constant part (beam + parked vehicles).  Vehicles on the rigid approach and exit
roads are single-DOF systems integrated with the same scheme.

What is recorded.  With ``am = af = 1/2`` the scheme is non-dissipative (spectral
radius 1 at high frequency) and its acceleration variable carries an undamped
alternating component, ``a_n ~ (-1)^n``, which cancels exactly in the velocity and
displacement updates but which every change of the moving-load pattern excites again.
So the record never uses the raw acceleration variable of the beam:

* instrumented vehicle acceleration: the body's own equation of motion (Eq. 1) at
  ``t_{n+1}`` from the computed displacements and velocities (exact for them);
* bridge acceleration at ``t_n``: ``(v_{n+1} - v_{n-1}) / (2 dt)``, the mean of the two
  steps' mean accelerations ``(v_{n+1} - v_n) / dt = (1-g) a_n + g a_{n+1}`` (second
  order; the alternating component cancels).  The kernel therefore runs one step
  beyond the last recorded sample.
"""
from __future__ import annotations

import numpy as np
from numba import njit

P = 3          # half-bandwidth
W = 2 * P + 1  # band width


def coefficients(alpha_m: float, alpha_f: float, dt: float) -> np.ndarray:
    """Scheme constants ``[am, af, gamma, beta, dt, g0, g1, g2, cv, cd0, cd1]``.

    ``g0, g1, g2`` multiply M, C, K in the effective matrix; ``cv``/``cd*`` build the
    velocity and displacement predictors at ``t_a``.
    """
    g = 0.5 - alpha_m + alpha_f
    b = 0.25 * (1.0 - alpha_m + alpha_f) ** 2
    return np.array([
        alpha_m, alpha_f, g, b, dt,
        1.0 - alpha_m,                         # g0: M
        (1.0 - alpha_f) * g * dt,              # g1: C
        (1.0 - alpha_f) * b * dt * dt,         # g2: K
        (1.0 - alpha_f) * (1.0 - g) * dt,      # ve = v0 + cv a0
        (1.0 - alpha_f) * dt,                  # de = d0 + cd0 v0 + cd1 a0
        (1.0 - alpha_f) * (0.5 - b) * dt * dt,
    ])


def numerical_frequency(f_hz, dt_s: float, alpha_m: float = 0.5, alpha_f: float = 0.5) -> np.ndarray:
    """Frequency (Hz) at which the scheme integrates an undamped mode of frequency ``f_hz``.

    From the eigenvalues ``exp(+-i w_num dt)`` of the scheme's amplification matrix for
    ``a + w^2 d = 0``.  For ``alpha_m = alpha_f`` (gamma = 1/2, beta = 1/4) this is the
    trapezoidal rule's ``arctan(pi f dt) / (pi dt)``: periods lengthen by ~(2 pi f dt)^2 / 12.
    """
    co = coefficients(alpha_m, alpha_f, dt_s)
    am, af, g, b = co[0], co[1], co[2], co[3]
    out = []
    for f in np.atleast_1d(np.asarray(f_hz, float)):
        w2 = (2 * np.pi * f) ** 2
        # rows: d1, v1, a1 in terms of (d0, v0, a0); a1 from the balance at the alpha-level
        s = (1 - am) + (1 - af) * b * dt_s ** 2 * w2
        a_row = -np.array([(w2), (1 - af) * dt_s * w2, am + (1 - af) * (0.5 - b) * dt_s ** 2 * w2]) / s
        A = np.array([[1.0, dt_s, (0.5 - b) * dt_s ** 2], [0.0, 1.0, (1 - g) * dt_s], [0.0, 0.0, 0.0]])
        A[0] += b * dt_s ** 2 * a_row
        A[1] += g * dt_s * a_row
        A[2] = a_row
        lam = np.linalg.eigvals(A)
        pair = lam[np.abs(lam.imag) > 1e-14]  # the physical pair; the third root is spurious
        out.append(np.abs(np.angle(pair)).max() / (2 * np.pi * dt_s) if pair.size else 0.0)
    return np.array(out)


# ----------------------------------------------------------------------------- band algebra
@njit(cache=True)
def band_lu(B, k_start):
    """In-place LU (no pivoting) of band ``B`` (n x 7), eliminating pivots ``k_start..n-1``.

    The diagonal of the result holds the reciprocals of the pivots."""
    n = B.shape[0]
    for k in range(k_start, n):
        inv = 1.0 / B[k, P]
        B[k, P] = inv  # the solves multiply by the stored reciprocal pivot
        for i in range(k + 1, min(k + P + 1, n)):
            li = B[i, P + k - i] * inv
            B[i, P + k - i] = li
            if li != 0.0:
                for j in range(k + 1, min(k + P + 1, n)):
                    B[i, P + j - i] -= li * B[k, P + j - k]


@njit(cache=True)
def band_solve_padded(B, xp):
    """Solve in place; ``xp`` holds the right-hand side at ``xp[P:P+n]`` with ``P`` zeros
    on each side, so the inner loops have a fixed length (the compiler unrolls them)."""
    n = B.shape[0]
    for i in range(n):
        s = xp[P + i]
        for c in range(P):
            s -= B[i, c] * xp[i + c]
        xp[P + i] = s
    for i in range(n - 1, -1, -1):
        s = xp[P + i]
        for c in range(1, P + 1):
            s -= B[i, P + c] * xp[P + i + c]
        xp[P + i] = s * B[i, P]


def band_solve(B, x):
    """Solve in place with the LU factors in ``B`` (unpadded convenience wrapper)."""
    xp = np.zeros(x.shape[0] + 2 * P)
    xp[P:P + x.shape[0]] = x
    band_solve_padded(B, xp)
    x[:] = xp[P:P + x.shape[0]]


# ----------------------------------------------------------------------------- contact
# (shape_into lives here, not in vbi.beam: numba's on-disk cache is checked per source file,
# so a function inlined into the kernel must sit in the kernel's file)
@njit(cache=True)
def shape_into(xi, l, phi, N, dN, d2N):
    """Deflection shape functions of an element, N, dN/dx, d2N/dx2 at ``xi = (x - x_e)/l``,
    written into ``N, dN, d2N``.  ``phi = 0``: the cubic Hermitian functions of Eq. (7);
    ``phi > 0``: those of the interdependent Timoshenko element (Friedman & Kosmatka 1993),
    which reduce to Eq. (7) as phi -> 0."""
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


@njit(cache=True)
def contact(x, L, ne, Nv, dNv, d2Nv, phi):
    """Element of the contact point ``x`` and its shape functions N, N', N'', written into
    ``Nv, dNv, d2Nv``; components on the fixed support deflections are zeroed.

    ``phi = 0`` gives the cubic Hermitian functions of Eq. (7) (the paper's choice);
    ``phi = 12 E I / (G A_s l^2)`` the deflection functions of the interdependent
    Timoshenko element itself, which reduce to Eq. (7) as phi -> 0.
    """
    l = L / ne
    e = int(x / l)
    if e > ne - 1:
        e = ne - 1
    if e < 0:
        e = 0
    xi = (x - e * l) / l
    shape_into(xi, l, phi, Nv, dNv, d2Nv)
    if e == 0:
        Nv[0] = 0.0
        dNv[0] = 0.0
        d2Nv[0] = 0.0
    if e == ne - 1:
        Nv[2] = 0.0
        dNv[2] = 0.0
        d2Nv[2] = 0.0
    return e


@njit(cache=True)
def road(x, x0, dx, r, rp):
    """Roughness r(x) and slope r'(x), linear interpolation on the profile grid."""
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


@njit(cache=True)
def _vehicle_on_bridge(N, dN, d2N, eta, mv, kv, cv, mw, g, rr, rdot, e,
                       a, ve, de, qdd, veq, deq, co, S, res, update_matrix, zbuf):
    """Add one bridge-coupled vehicle (Eqs. 20-32) to the effective system.

    Adds its rank-one block to ``S`` (if ``update_matrix``) and its residual to ``res``;
    returns (S_qq, r_q) and leaves z (= -S_qb on the element DOFs) in ``zbuf``.
    """
    am = co[0]
    g0 = co[5]
    g1 = co[6]
    g2 = co[7]
    b0 = 2 * e
    Na = 0.0
    Nve = 0.0
    dNve = 0.0
    Nde = 0.0
    dNde = 0.0
    d2Nde = 0.0
    for i in range(4):
        Na += N[i] * a[b0 + i]
        Nve += N[i] * ve[b0 + i]
        dNve += dN[i] * ve[b0 + i]
        Nde += N[i] * de[b0 + i]
        dNde += dN[i] * de[b0 + i]
        d2Nde += d2N[i] * de[b0 + i]
    Sqq = g0 * mv + g1 * cv + g2 * kv
    # vehicle row (Eq. 8 with Eqs. 27, 29, 31)
    rq = (cv * rdot + kv * rr - am * mv * qdd - cv * (veq - Nve) - kv * (deq - Nde) + cv * eta * dNde)
    # bridge rows, all along {N} (Eqs. 23-25, 28, 32)
    fb = (-am * mw * Na - (2.0 * mw * eta * dNve + cv * Nve)
          - (mw * eta * eta * d2Nde + cv * eta * dNde + kv * Nde)
          + cv * veq + kv * deq - (mw + mv) * g - cv * rdot - kv * rr)
    h = (g1 * cv + g2 * kv) / Sqq
    fb += h * rq  # condensation of the vehicle DOF
    for i in range(4):
        res[b0 + i] += fb * N[i]
        zbuf[i] = g1 * cv * N[i] + g2 * (kv * N[i] + cv * eta * dN[i])
    if update_matrix:
        for j in range(4):
            wj = (g0 * mw * N[j] + g1 * (2.0 * mw * eta * dN[j] + cv * N[j])
                  + g2 * (mw * eta * eta * d2N[j] + cv * eta * dN[j] + kv * N[j]))
            uj = wj - h * zbuf[j]
            for i in range(4):
                S[b0 + i, P + j - i] += N[i] * uj
    return Sqq, rq


@njit(cache=True)
def _advance(state, j, qa, dt, gam, bet):
    """Newmark update of row ``j`` = [q, q', q''] of a vehicle state with the new q''."""
    q = state[j, 0]
    qd = state[j, 1]
    qdd = state[j, 2]
    state[j, 0] = q + dt * qd + dt * dt * ((0.5 - bet) * qdd + bet * qa)
    state[j, 1] = qd + dt * ((1.0 - gam) * qdd + gam * qa)
    state[j, 2] = qa


@njit(cache=True)
def run_steps(k0, k1, co, L, ne, phic,
              MbT, KbT, a0r, a1r, Sbase, LUbase, partial, fixed,
              # parked (instrumented) vehicles
              px, pmv, pkv, pcv, pmw, pstate,
              # moving vehicles, sorted by entry time
              entry, speed, vmv, vkv, vcv, vmw, vstate, x_start, x_end,
              active, counters,
              # roughness grid
              rx0, rdx, rr, rrp, grav,
              # bridge state and record
              d, v, a, pt_e, pt_N, out_vacc, out_bdisp, out_bacc):
    """Advance steps ``k0 .. k1-1`` (t_k = k dt), writing samples ``k+1`` of the record.

    State arrays (``d, v, a``, ``pstate``/``vstate`` rows [q, q', q'']), ``active`` and
    ``counters`` = [next vehicle to enter, number active] are updated in place, so a run
    can be split into chunks (for a progress bar) with identical results.
    """
    am = co[0]
    gam = co[2]
    bet = co[3]
    dt = co[4]
    g0 = co[5]
    g1 = co[6]
    g2 = co[7]
    cv_ = co[8]
    cd0 = co[9]
    cd1 = co[10]
    af = co[1]
    n = d.shape[0]
    npk = px.shape[0]
    nveh = entry.shape[0]
    npt = pt_e.shape[0]
    S = np.empty_like(Sbase)
    resp = np.zeros(n + 2 * P)   # right-hand side, padded for band_solve_padded
    res = resp[P:P + n]
    ve = np.empty(n)
    de = np.empty(n)
    wa = np.zeros(n + 2 * P)     # padded operands of the band products
    wk = np.zeros(n + 2 * P)
    N = np.empty(4)
    dN = np.empty(4)
    d2N = np.empty(4)
    zb = np.empty(4)
    pz = np.empty((npk, 4))
    pS = np.empty(npk)
    pr = np.empty(npk)
    pe = np.empty(npk, np.int64)
    mz = np.empty((nveh if nveh > 0 else 1, 4))
    mS = np.empty(nveh if nveh > 0 else 1)
    mr = np.empty(nveh if nveh > 0 else 1)
    me = np.empty(nveh if nveh > 0 else 1, np.int64)
    # the parked vehicles do not move: their contact and road data are fixed
    pN = np.empty((npk, 4))
    pdN = np.empty((npk, 4))
    pd2N = np.empty((npk, 4))
    prr = np.empty(npk)
    for ip in range(npk):
        pe[ip] = contact(px[ip], L, ne, N, dN, d2N, phic)
        for i in range(4):
            pN[ip, i] = N[i]
            pdN[ip, i] = dN[i]
            pd2N[ip, i] = d2N[i]
        prr[ip] = road(px[ip], rx0, rdx, rr, rrp)[0]
    for k in range(k0, k1):
        tn = k * dt
        ta = tn + (1.0 - af) * dt
        # vehicles entering the approach road start in equilibrium on the profile
        while counters[0] < nveh and entry[counters[0]] <= tn:
            j = counters[0]
            xj = x_start + speed[j] * (tn - entry[j])
            rj, rpj = road(xj, rx0, rdx, rr, rrp)
            vstate[j, 0] = rj
            vstate[j, 1] = speed[j] * rpj
            vstate[j, 2] = 0.0
            active[counters[1]] = j
            counters[1] += 1
            counters[0] += 1
        # bridge predictors and the residual of the constant part
        for i in range(n):
            ve[i] = v[i] + cv_ * a[i]
            de[i] = d[i] + cd0 * v[i] + cd1 * a[i]
            wa[P + i] = am * a[i] + a0r * ve[i]   # M (am a0) + (a0r M) ve   (Rayleigh C)
            wk[P + i] = a1r * ve[i] + de[i]       # (a1r K) ve + K de
        # column-wise over the transposed band: independent rows vectorise
        for i in range(n):
            res[i] = 0.0
        for c in range(W):
            for i in range(n):
                res[i] -= MbT[c, i] * wa[i + c] + KbT[c, i] * wk[i + c]
        # moving vehicles: first element touched sets where the factorisation restarts
        e_min = ne
        for ii in range(counters[1]):
            j = active[ii]
            xa = x_start + speed[j] * (ta - entry[j])
            if 0.0 <= xa <= L:
                e = contact(xa, L, ne, N, dN, d2N, phic)
                if e < e_min:
                    e_min = e
        if e_min < ne:
            r0 = 2 * e_min
            for i in range(r0):
                for c in range(W):
                    S[i, c] = LUbase[i, c]
            for i in range(P):
                if r0 + i < n:
                    for c in range(W):
                        S[r0 + i, c] = partial[e_min, i, c]
            for i in range(r0 + P, n):
                for c in range(W):
                    S[i, c] = Sbase[i, c]
        # parked vehicles: constant matrix part is in Sbase, residual every step
        for ip in range(npk):
            q = pstate[ip, 0]
            qd = pstate[ip, 1]
            qdd = pstate[ip, 2]
            Sqq, rq = _vehicle_on_bridge(pN[ip], pdN[ip], pd2N[ip], 0.0, pmv[ip], pkv[ip], pcv[ip], pmw[ip], grav,
                                         prr[ip], 0.0, pe[ip], a, ve, de, qdd, qd + cv_ * qdd,
                                         q + cd0 * qd + cd1 * qdd, co, S, res, False, zb)
            pS[ip] = Sqq
            pr[ip] = rq
            for i in range(4):
                pz[ip, i] = zb[i]
        # moving vehicles
        for ii in range(counters[1]):
            j = active[ii]
            xa = x_start + speed[j] * (ta - entry[j])
            q = vstate[j, 0]
            qd = vstate[j, 1]
            qdd = vstate[j, 2]
            veq = qd + cv_ * qdd
            deq = q + cd0 * qd + cd1 * qdd
            rj, rpj = road(xa, rx0, rdx, rr, rrp)
            eta = speed[j]
            if 0.0 <= xa <= L:
                e = contact(xa, L, ne, N, dN, d2N, phic)
                Sqq, rq = _vehicle_on_bridge(N, dN, d2N, eta, vmv[j], vkv[j], vcv[j], vmw[j], grav,
                                             rj, eta * rpj, e, a, ve, de, qdd, veq, deq, co, S, res,
                                             True, zb)
                me[ii] = e
                for i in range(4):
                    mz[ii, i] = zb[i]
            else:
                # rigid road: the wheel follows the profile only (q_w = 0)
                Sqq = g0 * vmv[j] + g1 * vcv[j] + g2 * vkv[j]
                rq = (vcv[j] * eta * rpj + vkv[j] * rj - am * vmv[j] * qdd - vcv[j] * veq - vkv[j] * deq)
                me[ii] = -1
            mS[ii] = Sqq
            mr[ii] = rq
        for i in range(fixed.shape[0]):
            res[fixed[i]] = 0.0
        # solve for the new bridge accelerations
        if e_min < ne:
            band_lu(S, 2 * e_min)
            band_solve_padded(S, resp)
        else:
            band_solve_padded(LUbase, resp)
        # the step's mean bridge acceleration (v1 - v0) / dt, before a is overwritten (see
        # the module notes on the alternating acceleration component)
        for ip in range(npt):
            b0 = 2 * pt_e[ip]
            sa = 0.0
            for i in range(4):
                sa += pt_N[ip, i] * ((1.0 - gam) * a[b0 + i] + gam * res[b0 + i])
            # centred at t_k: (v_{k+1} - v_{k-1}) / 2 dt; the row k+1 is completed next step
            out_bacc[k, ip] = 0.5 * (out_bacc[k, ip] + sa)
            out_bacc[k + 1, ip] = sa
        # update bridge
        for i in range(n):
            a1 = res[i]
            d[i] = d[i] + dt * v[i] + dt * dt * ((0.5 - bet) * a[i] + bet * a1)
            v[i] = v[i] + dt * ((1.0 - gam) * a[i] + gam * a1)
            a[i] = a1
        # vehicle accelerations from the condensed rows, then their update
        for ip in range(npk):
            b0 = 2 * pe[ip]
            s = pr[ip]
            for i in range(4):
                s += pz[ip, i] * a[b0 + i]
            _advance(pstate, ip, s / pS[ip], dt, gam, bet)
            # measured acceleration: the body's own equation of motion (Eq. 1) at t_{n+1}
            qw = 0.0
            qwd = 0.0
            for i in range(4):
                qw += pN[ip, i] * d[b0 + i]
                qwd += pN[ip, i] * v[b0 + i]
            out_vacc[k + 1, ip] = (pcv[ip] * (qwd - pstate[ip, 1])
                                   + pkv[ip] * (qw + prr[ip] - pstate[ip, 0])) / pmv[ip]
        kept = 0
        for ii in range(counters[1]):
            j = active[ii]
            s = mr[ii]
            if me[ii] >= 0:
                b0 = 2 * me[ii]
                for i in range(4):
                    s += mz[ii, i] * a[b0 + i]
            _advance(vstate, j, s / mS[ii], dt, gam, bet)
            if x_start + speed[j] * (tn + dt - entry[j]) <= x_end:
                active[kept] = j
                kept += 1
        counters[1] = kept
        for ip in range(npt):
            b0 = 2 * pt_e[ip]
            sd = 0.0
            for i in range(4):
                sd += pt_N[ip, i] * d[b0 + i]
            out_bdisp[k + 1, ip] = sd


def partial_factors(Sbase: np.ndarray, LU: np.ndarray, ne: int) -> np.ndarray:
    """For each element ``e``: rows ``2e .. 2e+2`` of ``Sbase`` after elimination of the
    pivots above ``2e`` (which come from the cached factor ``LU``), so that a step can
    restart the factorisation at the first element a moving vehicle touches."""
    n = Sbase.shape[0]
    out = np.zeros((ne, P, W))
    for e in range(ne):
        r0 = 2 * e
        rows = Sbase[r0:r0 + P].copy()
        for i in range(P):
            ri = r0 + i
            if ri >= n:
                continue
            for k in range(max(0, ri - P), r0):
                # row ri's multiplier for pivot k (cached) and the update it applies
                li = LU[ri, P + k - ri]
                rows[i, P + k - ri] = li
                for jj in range(k + 1, min(k + P + 1, n)):
                    rows[i, P + jj - ri] -= li * LU[k, P + jj - k]
        out[e] = rows
    return out
