"""The reference modes of the study: complex modes of the bridge with the parked vehicles.

What an output-only identification of the records should find is not the bare beam's
modes but those of the *coupled* linear system that vibrates when no vehicle is moving:
the beam (Section 3.1, :mod:`vbi.beam`) with its Rayleigh damping
``[c_b] = a0 [m_b] + a1 [k_b]`` plus the instrumented vehicles parked on it (Table 3).
With ``eta = 0`` Eqs. (18)-(30) reduce, for parked vehicles ``i = 1..s`` at ``x_i``, to

    M = [[diag(m_vi), 0], [0, [m_b] + sum m_wi {N_i}{N_i}^T]]
    C = [[diag(c_vi), -c_vi {N_i}^T], [-c_vi {N_i}, [c_b] + sum c_vi {N_i}{N_i}^T]]
    K = [[diag(k_vi), -k_vi {N_i}^T], [-k_vi {N_i}, [k_b] + sum k_vi {N_i}{N_i}^T]]

(Eqs. 20-25, 27-29), with the contact shape functions ``{N_i}`` of Eq. (7)
(:func:`vbi.beam.interpolation_matrix`) and the support deflections removed.  The
suspension dampers make the damping non-proportional, so the modes are complex and their
damping ratios differ from the Rayleigh values: this module is the "truth" for the damping
estimates (:mod:`vbi.oma.ssi`, :mod:`vbi.oma.efdd`).

Eigenproblem (:func:`coupled_modes`).  The first-order form ``z = [q, q']``,
``A z = s B z`` with ``A = [[0, I], [-K, -C]]``, ``B = [[I, 0], [0, M]]``, is solved as the
standard problem ``A^-1 B z = (1/s) z``, ``A^-1 B = [[-K^-1 C, -K^-1 M], [I, 0]]``, by
``scipy.linalg.eig``: M is never inverted (without rotary inertia it is ill-conditioned, its
rotation entries shrink like l^3), and the low modes have the largest ``1/s``, so they carry
the smallest relative error (bare beam: Rayleigh's 1 % reproduced to 1e-14).  Each underdamped mode
gives a conjugate pair ``s = -zeta w + i w sqrt(1 - zeta^2)``; the pole with ``Im s > 0`` is
kept, ``f = |s| / 2 pi`` (undamped natural frequency), ``f_d = Im s / 2 pi``,
``zeta = -Re s / |s|``.  Real (overdamped) eigenvalues are those of the rotation DOFs'
stiffness-proportional damping far above the band and are only counted.

Classification: a mode is *vehicle-like* when the vehicle bodies hold more than half of its
kinetic-energy measure, ``sum m_vi |q_vi|^2 / (z_q^H M z_q)`` (``z_q`` the displacement part),
else *bridge-like*; bridge-like modes are numbered I, II, ... by frequency.

Poles of the records (``numerical_*``).  The records are computed by the generalized-alpha
scheme with ``alpha_m = alpha_f = 1/2`` (Section 3.1).  Then the scheme is the trapezoidal
rule: ``v1 - v0 = dt (a0 + a1) / 2``, ``d1 - d0 = dt (v0 + v1) / 2`` and the balance at the
mid-point is ``M (v1 - v0) / dt + C (v0 + v1) / 2 + K (d0 + d1) / 2 = 0``, i.e. the trapezoidal
rule for ``z' = A z``.  The ansatz ``z_n = mu^n psi`` shows that it keeps every eigenvector
and maps each pole exactly to ``mu = (1 + s dt / 2) / (1 - s dt / 2)``; the record carries
``s_num = ln(mu) / dt``, whose frequency is ``arctan(pi f dt) / (pi dt)`` for an undamped mode
(:func:`vbi.integration.numerical_frequency`) and whose damping ratio is slightly lower
(mode III at dt = 2 ms: 1.005 % -> 0.980 %).  For other alphas the scheme does not keep the
eigenvectors of a non-proportionally damped system and these fields are ``None``.

References
----------
Ercolessi, Fabbrocino & Rainieri (2021), Infrastructures 6(3) 39, Sections 2 and 3.1.
Tisseur & Meerbergen (2001), The quadratic eigenvalue problem, SIAM Review 43(2) 235-286.
Hughes (1987), The Finite Element Method, Section 9.3 (the trapezoidal rule's amplification).
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import beam
from .errors import ParameterError
from .parameters import Parameters

VEHICLE_ENERGY_FRACTION = 0.5  # a mode is vehicle-like above this share of body kinetic energy


def coupled_matrices(params: Parameters) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness of beam + parked vehicles at rest, supports removed.

    Parameters
    ----------
    params : Parameters
        ``params.bridge`` (Table 1, Rayleigh damping) and ``params.instrumented`` (Table 3).

    Returns
    -------
    M, C, K : ndarray, shape (n, n)
        kg, N s/m, N/m (and the rotation counterparts): the free beam DOFs first (in
        :func:`vbi.beam.free_dofs` order), then one body DOF per parked vehicle.
    free : ndarray of int
        The beam DOF index (of :func:`vbi.beam.assemble`) of each of the first rows.

    Notes
    -----
    Eqs. (20)-(25) and (27)-(29) with ``eta = 0`` (module docstring); ``[c_b]`` uses
    :func:`vbi.beam.rayleigh_coefficients` on the bare beam, as the simulator does.
    """
    br, ins = params.bridge, params.instrumented
    Mb, Kb = beam.assemble(br)
    a0, a1 = beam.rayleigh_coefficients(br)
    nb, nv = Mb.shape[0], len(ins.positions_m)
    H = beam.interpolation_matrix(br, ins.positions_m) if nv else np.zeros((0, nb))
    M, C, K = (np.zeros((nb + nv, nb + nv)) for _ in range(3))
    HH = H.T @ H
    M[:nb, :nb] = Mb + ins.wheel_mass_kg * HH
    C[:nb, :nb] = a0 * Mb + a1 * Kb + ins.damping_n_s_m * HH
    K[:nb, :nb] = Kb + ins.stiffness_n_m * HH
    body = np.arange(nb, nb + nv)
    M[body, body] = ins.body_mass_kg
    C[body, body] = ins.damping_n_s_m
    K[body, body] = ins.stiffness_n_m
    C[nb:, :nb] = -ins.damping_n_s_m * H
    K[nb:, :nb] = -ins.stiffness_n_m * H
    C[:nb, nb:] = C[nb:, :nb].T
    K[:nb, nb:] = K[nb:, :nb].T
    free = beam.free_dofs(br.n_elements)
    keep = np.r_[free, body]
    return M[np.ix_(keep, keep)], C[np.ix_(keep, keep)], K[np.ix_(keep, keep)], free


def trapezoidal_poles(s, dt_s: float) -> np.ndarray:
    """Continuous poles ``s`` (rad/s) as the trapezoidal rule integrates them.

    ``s_num = ln(mu) / dt`` with ``mu = (1 + s dt / 2) / (1 - s dt / 2)`` (module docstring).
    """
    s = np.asarray(s, dtype=complex)
    return np.log((1.0 + 0.5 * s * dt_s) / (1.0 - 0.5 * s * dt_s)) / dt_s


@dataclass(frozen=True)
class CoupledModes:
    """Complex modes of the coupled system at rest, in increasing frequency.

    Arrays have one entry per mode; ``deck_shape`` rows are the deck deflection at
    ``sensor_x_m`` and ``body_shape`` rows the vehicle body displacements, both scaled by one
    complex factor per mode so that the largest of all these components is exactly 1.
    """
    eigenvalue: np.ndarray                  # s, rad/s, Im s > 0
    frequency_hz: np.ndarray                # |s| / 2 pi
    damped_frequency_hz: np.ndarray         # Im s / 2 pi
    damping_ratio: np.ndarray               # -Re s / |s|
    kind: tuple[str, ...]                   # "bridge" | "vehicle"
    bridge_mode: np.ndarray                 # 1, 2, ... for bridge-like modes, 0 for vehicle-like
    vehicle_energy_fraction: np.ndarray
    sensor_x_m: tuple[float, ...]
    deck_shape: np.ndarray                  # (modes, points) complex
    body_shape: np.ndarray                  # (modes, vehicles) complex
    n_overdamped: int                       # real eigenvalues (not listed)
    dt_s: float
    numerical_eigenvalue: np.ndarray | None  # trapezoidal-rule poles (alpha_m = alpha_f = 1/2)

    @property
    def numerical_frequency_hz(self) -> np.ndarray | None:
        """Frequencies of the trapezoidal-rule poles, Hz (None without a time step)."""
        s = self.numerical_eigenvalue
        return None if s is None else np.abs(s) / (2 * math.pi)

    @property
    def numerical_damping_ratio(self) -> np.ndarray | None:
        """Damping ratios of the trapezoidal-rule poles (fractions; None without a time step)."""
        s = self.numerical_eigenvalue
        return None if s is None else -s.real / np.abs(s)

    def bridge(self, n: int) -> int:
        """Index of bridge-like mode ``n`` (1 = mode I)."""
        hit = np.flatnonzero(self.bridge_mode == n)
        if hit.size == 0:
            raise ParameterError(f"n = {n!r}: must be a bridge mode number 1..{int(self.bridge_mode.max())}")
        return int(hit[0])

    def rows(self) -> list[dict]:
        """One plain dict per mode (shapes as real/imaginary parts)."""
        fn, zn = self.numerical_frequency_hz, self.numerical_damping_ratio
        out = []
        for k in range(len(self.kind)):
            r = {"kind": self.kind[k], "bridge_mode": int(self.bridge_mode[k]),
                 "frequency_hz": float(self.frequency_hz[k]),
                 "damped_frequency_hz": float(self.damped_frequency_hz[k]),
                 "damping_ratio": float(self.damping_ratio[k]),
                 "numerical_frequency_hz": None if fn is None else float(fn[k]),
                 "numerical_damping_ratio": None if zn is None else float(zn[k]),
                 "vehicle_energy_fraction": float(self.vehicle_energy_fraction[k])}
            for name, shp in (("deck", self.deck_shape[k]), ("body", self.body_shape[k])):
                for j, v in enumerate(shp):
                    r[f"{name}{j + 1}_re"], r[f"{name}{j + 1}_im"] = float(v.real), float(v.imag)
            out.append(r)
        return out

    def to_dict(self) -> dict:
        """Plain data: sensor positions (m), time step (s) and one dict per mode (:meth:`rows`)."""
        return {"sensor_x_m": list(self.sensor_x_m), "dt_s": self.dt_s, "n_overdamped": self.n_overdamped,
                "modes": self.rows()}

    def to_csv(self, path=None) -> str:
        """The table of :meth:`rows` as CSV text (written atomically to ``path`` if given)."""
        rows = self.rows()
        buf = io.StringIO()
        wr = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["kind"], lineterminator="\n")
        wr.writeheader()
        wr.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
        if path is not None:
            from .csvio import atomic_write
            atomic_write(path, buf.getvalue())
        return buf.getvalue()


def coupled_modes(params: Parameters, n_modes: int = 3) -> CoupledModes:
    """Complex eigenvalues and modes of the bridge with the parked vehicles, no traffic.

    Parameters
    ----------
    params : Parameters
        Bridge (Table 1, Rayleigh damping on ``damping_modes``), parked vehicles (Table 3),
        ``integration`` (dt, alphas) for the poles the records carry.
    n_modes : int
        Number of bridge-like modes to return (1 = mode I only); every vehicle-like mode
        below the last of them is returned too.

    Returns
    -------
    CoupledModes
        Undamped and damped frequencies (Hz), damping ratios (-), complex shapes at the
        recorded bridge points (``params.bridge_x_m``) and at the vehicle bodies, and the
        poles as the integrator sees them.

    Notes
    -----
    Module docstring: the matrices (Eqs. 20-29 at rest), the first-order generalised
    eigenproblem, the classification and the trapezoidal mapping of the poles.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ParameterError(f"n_modes = {n_modes!r}: must be an integer >= 1")
    M, C, K, free = coupled_matrices(params)
    d = M.shape[0]
    nv = d - len(free)
    # A z = s B z as (A^-1 B) z = (1/s) z: K is well conditioned (M is not), and the low
    # modes, those of interest, have the largest 1/s, so they are the accurate ones.
    T = np.block([[-np.linalg.solve(K, C), -np.linalg.solve(K, M)], [np.eye(d), np.zeros((d, d))]])
    mu, V = scipy.linalg.eig(T)
    keep = np.abs(mu) > 1e-12 * np.abs(mu).max()
    s = 1.0 / mu[keep]
    V = V[:, keep]
    complex_pole = s.imag > 1e-9 * np.abs(s)
    n_over = int(np.sum(~complex_pole & (s.imag >= -1e-9 * np.abs(s))))
    s, q = s[complex_pole], V[:d, complex_pole]
    order = np.argsort(np.abs(s))
    s, q = s[order], q[:, order]
    mv = params.instrumented.body_mass_kg
    energy = np.real(np.einsum("ik,ij,jk->k", q.conj(), M, q))
    frac = mv * np.sum(np.abs(q[d - nv:]) ** 2, axis=0) / energy
    bridge_like = frac <= VEHICLE_ENERGY_FRACTION
    count = np.cumsum(bridge_like)
    if count[-1] < n_modes:
        raise ParameterError(f"n_modes = {n_modes!r}: must be <= {int(count[-1])}, the number of underdamped "
                             "bridge-like modes of this mesh (raise bridge.n_elements for more)")
    n = int(np.searchsorted(count, n_modes)) + 1
    s, q, frac, bridge_like = s[:n], q[:, :n], frac[:n], bridge_like[:n]
    Mb, _ = beam.assemble(params.bridge)
    full = np.zeros((Mb.shape[0], n), complex)
    full[free] = q[:len(free)]
    deck = beam.interpolation_matrix(params.bridge, params.bridge_x_m) @ full
    body = q[len(free):]
    both = np.vstack([deck, body])
    scale = both[np.argmax(np.abs(both), axis=0), np.arange(n)]
    ig = params.integration
    numerical = trapezoidal_poles(s, ig.dt_s) if ig.alpha_m == ig.alpha_f == 0.5 else None
    return CoupledModes(
        eigenvalue=s, frequency_hz=np.abs(s) / (2 * math.pi), damped_frequency_hz=s.imag / (2 * math.pi),
        damping_ratio=-s.real / np.abs(s), kind=tuple("bridge" if b else "vehicle" for b in bridge_like),
        bridge_mode=np.where(bridge_like, np.cumsum(bridge_like), 0), vehicle_energy_fraction=frac,
        sensor_x_m=tuple(float(x) for x in params.bridge_x_m), deck_shape=(deck / scale).T,
        body_shape=(body / scale).T, n_overdamped=n_over, dt_s=ig.dt_s, numerical_eigenvalue=numerical)


def reference_damping(params: Parameters, n_modes: int = 3, *, numerical: bool = True
                      ) -> dict[int, tuple[float, float]]:
    """Frequencies and damping ratios of the bridge-like modes: the identification's truth.

    Parameters
    ----------
    params : Parameters
    n_modes : int
        Bridge modes 1 .. n_modes.
    numerical : bool
        True: the poles as the records carry them (trapezoidal rule, module docstring), if
        the scheme has ``alpha_m = alpha_f = 1/2``; False: those of the continuous system.

    Returns
    -------
    dict
        ``{n: (f_hz, zeta)}``, ``f`` the undamped natural frequency ``|s| / 2 pi`` (Hz).
    """
    cm = coupled_modes(params, n_modes)
    use_num = numerical and cm.numerical_eigenvalue is not None
    f = cm.numerical_frequency_hz if use_num else cm.frequency_hz
    z = cm.numerical_damping_ratio if use_num else cm.damping_ratio
    return {int(m): (float(f[k]), float(z[k])) for k, m in enumerate(cm.bridge_mode) if m > 0}
