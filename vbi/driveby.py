"""Closed-form drive-by: a sprung mass crossing a simply supported beam (Yang, Lin & Yau 2004).

The reference for the moving instrumented vehicle of :func:`vbi.simulation.simulate` with
``drive_by`` (issue 9, item 2).  As in Yang, Lin & Yau (2004) and Yang & Lin (2005), the
vehicle is light against the bridge, so the bridge feels it as a constant moving force
``P = -(m_v + m_w) g`` (Eq. 11 of Yang, Lin & Yau); the bridge is undamped and at rest when
the vehicle enters at x = 0.  The modes of the simply supported beam are ``sin(n pi x / L)``
(exact also for a Timoshenko beam without rotary inertia, with the frequencies of
:func:`vbi.beam.timoshenko_frequency`), and each modal coordinate solves
``q_n'' + w_n^2 q_n = (2 P / (m L)) sin(W_n t)``, ``W_n = n pi v / L``, from rest::

    q_n(t) = A_n [sin(W_n t) - (W_n / w_n) sin(w_n t)],   A_n = 2 P / (m L (w_n^2 - W_n^2))

The contact point sees ``u(t) = sum_n q_n(t) sin(W_n t)``, a sum of cosines at the
frequencies 0, ``2 W_n`` (the "driving frequency" 2 pi v / L of mode 1) and
``w_n -+ W_n`` (the bridge line split by ``+- n v / (2 L)`` in Hz).  The body
(``m_v q'' + c_v (q' - u') + k_v (q - u) = 0``, at rest at entry) then responds to each
cosine by its transfer function, plus the free vibration that meets the initial
conditions; its acceleration is returned in closed form.

References
----------
Yang, Y. B., Lin, C. W., Yau, J. D. (2004). Extracting bridge frequencies from the dynamic
response of a passing vehicle. J. Sound Vib. 272, 471-493.
Yang, Y. B., Lin, C. W. (2005). Vehicle-bridge interaction dynamics and potential
applications. J. Sound Vib. 284, 205-226.
"""
from __future__ import annotations

import math

import numpy as np


def contact_harmonics(length_m: float, mass_per_length_kg_m: float, frequencies_hz, speed_m_s: float,
                      force_n: float) -> tuple[np.ndarray, np.ndarray]:
    """The contact point's deflection under a moving force as a sum of cosines.

    Parameters
    ----------
    length_m, mass_per_length_kg_m : float
        Span L (m) and mass per length m (kg/m).
    frequencies_hz : array_like
        The bridge's frequencies of the modes ``sin(n pi x / L)``, n = 1, 2, ..., Hz.
    speed_m_s : float
        Speed v, m/s (> 0, below the critical speeds ``w_n L / (n pi)``).
    force_n : float
        The moving force P, N (upward +; a vehicle's weight is negative).

    Returns
    -------
    amplitude : ndarray
        c_j, m.
    omega : ndarray
        lambda_j, rad/s: ``u(t) = sum_j c_j cos(lambda_j t)`` while the force is on the span.
    """
    c, lam = [], []
    for n, f in enumerate(np.atleast_1d(np.asarray(frequencies_hz, float)), start=1):
        w, W = 2 * math.pi * f, n * math.pi * speed_m_s / length_m
        A = 2 * force_n / (mass_per_length_kg_m * length_m * (w * w - W * W))
        # sin(Wt) sin(Wt) = (1 - cos 2Wt)/2;  sin(wt) sin(Wt) = (cos (w-W)t - cos (w+W)t)/2
        c += [A / 2, -A / 2, -A * W / w / 2, A * W / w / 2]
        lam += [0.0, 2 * W, w - W, w + W]
    return np.array(c), np.array(lam)


def body_response(t_s, amplitude, omega, body_mass_kg: float, stiffness_n_m: float,
                  damping_n_s_m: float) -> dict[str, np.ndarray]:
    """Response of a sprung mass to a base motion ``u(t) = sum_j c_j cos(lambda_j t)``, from rest.

    Parameters
    ----------
    t_s : array_like
        Times, s (>= 0).
    amplitude, omega : array_like
        c_j (m) and lambda_j (rad/s) of :func:`contact_harmonics`.
    body_mass_kg, stiffness_n_m, damping_n_s_m : float
        m_v (kg), k_v (N/m), c_v (N s/m; underdamped: c_v < 2 sqrt(k_v m_v)).

    Returns
    -------
    dict
        ``displacement`` q (m), ``velocity`` (m/s), ``acceleration`` (m/s^2) of the body,
        ``contact`` u (m); q(0) = q'(0) = 0 relative to the body's static position.
    """
    t = np.asarray(t_s, float)[:, None]
    c, lam = np.asarray(amplitude, float), np.asarray(omega, float)
    m, k, cv = body_mass_kg, stiffness_n_m, damping_n_s_m
    H = (k + 1j * cv * lam) / (k - m * lam ** 2 + 1j * cv * lam)        # base -> body transfer
    e = np.exp(1j * lam * t)
    q_p = (c * H * e).real.sum(1)
    v_p = (1j * lam * c * H * e).real.sum(1)
    u = (c * e).real.sum(1)
    du = (1j * lam * c * e).real.sum(1)
    q0, v0 = (c * H).real.sum(), (1j * lam * c * H).real.sum()
    wv = math.sqrt(k / m)
    z = cv / (2 * math.sqrt(k * m))
    wd = wv * math.sqrt(1 - z * z)
    s = -z * wv
    C1, C2 = -q0, (-v0 - s * (-q0)) / wd                                  # free vibration from rest
    tt = t[:, 0]
    ex = np.exp(s * tt)
    q_h = ex * (C1 * np.cos(wd * tt) + C2 * np.sin(wd * tt))
    v_h = ex * ((s * C1 + wd * C2) * np.cos(wd * tt) + (s * C2 - wd * C1) * np.sin(wd * tt))
    q, v = q_p + q_h, v_p + v_h
    return {"displacement": q, "velocity": v, "acceleration": (cv * (du - v) + k * (u - q)) / m, "contact": u}


def crossing(bridge_frequencies_hz, length_m: float, mass_per_length_kg_m: float, speed_m_s: float,
             body_mass_kg: float, stiffness_n_m: float, damping_n_s_m: float, wheel_mass_kg: float = 0.0,
             gravity_m_s2: float = 9.81, fs_hz: float = 1000.0) -> dict[str, np.ndarray]:
    """Closed-form body acceleration of one crossing, entry at x = 0 to exit at x = L.

    Parameters
    ----------
    bridge_frequencies_hz : array_like
        The beam's frequencies of modes 1, 2, ... (Hz); more modes, a finer contact deflection.
    length_m, mass_per_length_kg_m : float
        Span (m), mass per length (kg/m).
    speed_m_s : float
        Vehicle speed, m/s.
    body_mass_kg, stiffness_n_m, damping_n_s_m, wheel_mass_kg : float
        m_v (kg), k_v (N/m), c_v (N s/m), m_w (kg; only in the moving force).
    gravity_m_s2 : float
        g, m/s^2.
    fs_hz : float
        Sampling rate of the result, Hz.

    Returns
    -------
    dict
        ``time_s``, ``position_m`` and :func:`body_response`'s arrays.
    """
    t = np.arange(int(math.floor(length_m / speed_m_s * fs_hz)) + 1) / fs_hz
    c, lam = contact_harmonics(length_m, mass_per_length_kg_m, bridge_frequencies_hz, speed_m_s,
                               -(body_mass_kg + wheel_mass_kg) * gravity_m_s2)
    out = body_response(t, c, lam, body_mass_kg, stiffness_n_m, damping_n_s_m)
    return {"time_s": t, "position_m": speed_m_s * t, **out}


def shifted_lines_hz(frequency_hz: float, speed_m_s: float, length_m: float, mode: int = 1) -> tuple[float, float]:
    """The two lines a moving sensor sees for bridge mode ``mode`` at ``frequency_hz`` (Hz):
    ``f -+ mode v / (2 L)`` (Hz) for a speed ``v`` (m/s) on a span ``L`` (m)."""
    d = mode * speed_m_s / (2 * length_m)
    return frequency_hz - d, frequency_hz + d


def contact_transfer(f_hz, body_mass_kg: float, stiffness_n_m: float, damping_n_s_m: float) -> np.ndarray:
    """Body-to-contact transfer ``U / Q = (k - m w^2 + i c w) / (k + i c w)`` of a sprung mass.

    The body's equation ``m q'' = c (u' - q') + k (u - q)`` in the frequency domain gives the
    contact-point motion ``u`` from the body's ``q``; the ratio is the same for displacements
    and accelerations, and the inverse of :func:`body_response`'s base-to-body transfer.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz.
    body_mass_kg, stiffness_n_m, damping_n_s_m : float
        m_v (kg), k_v (N/m), c_v (N s/m; > 0).

    Returns
    -------
    ndarray of complex
        The transfer (-) at ``f_hz``.
    """
    w = 2 * math.pi * np.asarray(f_hz, float)
    k, cw = stiffness_n_m, 1j * damping_n_s_m * w
    return (k - body_mass_kg * w * w + cw) / (k + cw)


def contact_acceleration(body_acc, fs_hz: float, body_mass_kg: float, stiffness_n_m: float,
                         damping_n_s_m: float, f_max_hz: float) -> np.ndarray:
    """The contact-point acceleration back-calculated from a body-acceleration record.

    The drive-by literature's contact-point response (Yang, Zhang, Qian & Wu 2018, Int. J.
    Struct. Stab. Dyn. 18, 1850073, for the same single-degree-of-freedom car): the body
    acceleration is multiplied in the frequency domain by :func:`contact_transfer`, which
    removes the car's own resonance.  The transfer grows as ``i m w / c`` at high frequencies, so everything
    above ``f_max_hz`` is discarded.  The record should start with the car at rest (zeros
    before a crossing's entry); it is zero-padded to at least twice its length against
    wrap-around (to the next length of small primes: at others the FFT is several times slower).

    Parameters
    ----------
    body_acc : array_like, shape (samples,) or (samples, crossings)
        Body acceleration, m/s^2, sampled at ``fs_hz`` (Hz); each column on its own.
    fs_hz : float
        Sampling rate, Hz.
    body_mass_kg, stiffness_n_m, damping_n_s_m : float
        The car's m_v (kg), k_v (N/m) and c_v (N s/m), e.g. from a rest test.
    f_max_hz : float
        Cut-off, Hz.

    Returns
    -------
    ndarray
        Contact-point acceleration, m/s^2, the shape of ``body_acc``.
    """
    import scipy.fft
    a = np.asarray(body_acc, float)
    n = scipy.fft.next_fast_len(2 * a.shape[0], real=True)
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    H = np.where(f <= f_max_hz, contact_transfer(f, body_mass_kg, stiffness_n_m, damping_n_s_m), 0.0)
    A = scipy.fft.rfft(a, n, axis=0)
    A *= H if a.ndim == 1 else H[:, None]
    return scipy.fft.irfft(A, n, axis=0)[:a.shape[0]]
