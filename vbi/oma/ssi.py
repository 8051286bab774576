"""Covariance-driven stochastic subspace identification (SSI-cov) with a stabilisation diagram.

Plain functions over arrays (``y``: samples x channels, ``fs_hz``), composed by
:func:`ssi_cov`; results are dataclasses with ``to_dict`` / ``to_csv``.

Steps (Peeters & De Roeck 1999; Rainieri & Fabbrocino 2014, Section 4.4.2)

1. *Decimation* (:func:`decimate`, optional): FIR low-pass (Hamming-windowed sinc,
   ``2 * 20 q + 1`` taps, -6 dB at ``0.8`` of the new Nyquist frequency), centred (zero phase),
   keeping every ``q``-th sample (what ``scipy.signal.resample_poly`` computes, bit for bit:
   :func:`vbi.polyphase.fir_decimate`).  An FIR filter has no poles
   of its own: beyond its length the correlations of the filtered signal are sums of the same
   damped exponentials as those of the raw signal, so the modes are not shifted, and the
   500 Hz records need a Toeplitz matrix 5x smaller for the same time span at ``q = 5``.
2. *Output correlations* (:func:`correlations`), all channels as references, channel means
   removed, the unbiased estimator ``R_k = 1/(N - k) sum_{t=0}^{N-1-k} y_{t+k} y_t^T``
   computed by FFT (zero-padded to ``>= N + k_max``: no circular wrap-around).
3. *Block Toeplitz* (:func:`block_toeplitz`) of ``R_1 .. R_{2i-1}`` (``i`` block rows):
   block ``(r, c) = R_{i + r - c}``, so that ``T = O_i G_i`` with the observability matrix
   ``O_i = [C; C A; ...; C A^{i-1}]`` and the reversed controllability matrix
   ``G_i = [A^{i-1} G, ..., G]`` (``G = E[x_{t+1} y_t^T]``).
4. *Models* (:func:`state_space_models`): ``T = U S V^T``; for order ``n``,
   ``O_n = U_n S_n^{1/2}``, ``C = `` first ``m`` rows, ``A = O_up^+ O_down`` (shift structure,
   least squares).  One QR of ``O_up`` at the largest order serves every lower order (the QR of
   the leading ``n`` columns is the leading part of it).
5. *Poles* (:func:`modal_parameters`): ``A psi = mu psi``, ``s = ln(mu) / dt``,
   ``f = |s| / 2 pi`` (undamped), ``zeta = -Re s / |s|``, shape ``phi = C psi``; one pole of each
   complex pair (``Im mu > 0``) is kept, real eigenvalues are not modes.
6. *Stabilisation diagram and automatic selection of the modes*: :mod:`vbi.oma.stabilisation`
   (stability in frequency, damping and MAC; hierarchical clustering of the stable poles).

References
----------
Peeters & De Roeck (1999), Reference-based stochastic subspace identification for output-only
modal analysis, Mech. Syst. Signal Process. 13(6) 855-878; (2001) J. Dyn. Syst. Meas. Control 123.
Rainieri & Fabbrocino (2014), Operational Modal Analysis of Civil Engineering Structures, ch. 4.
Reynders (2012), System identification methods for (operational) modal analysis: review and
comparison, Arch. Comput. Methods Eng. 19 51-124.
Magalhaes, Cunha & Caetano (2009), Online automatic identification of the modal parameters of a
long span arch bridge, Mech. Syst. Signal Process. 23(2) 316-329.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.signal

from .. import validate
from ..errors import ParameterError
from ..polyphase import fir_decimate
from ._results import ModeArrays, csv_table, json_text, positions, shape_csv_columns
from .stabilisation import SelectedMode, StabilisationDiagram, select_modes, stabilisation_diagram

MIN_SAMPLES_PER_LAG = 10  # the record (after decimation) must be >= 10 x the largest lag
FIR_HALF_TAPS_PER_Q = 20  # the decimation filter has 2 x 20 q + 1 taps (step 1)


# ============================================================================ checks
def _int(name: str, v: Any, lo: int, hi: int | None = None) -> int:
    return validate.integer(name, v, lo=lo, hi=hi)


def _real(name: str, v: Any, lo: float, hi: float) -> float:
    return validate.number(name, v, lo=lo, hi=hi, lo_open=True, hi_open=True)


def _record(y: Any) -> np.ndarray:
    return validate.channels("y", y)


# ============================================================================ steps 1-5
def decimate(y: Any, factor: int) -> np.ndarray:
    """Low-pass (FIR, zero phase) and keep every ``factor``-th sample (module docstring, 1).

    Parameters
    ----------
    y : array_like, shape (samples, channels)
    factor : int
        Decimation factor ``q >= 1``; the new rate is ``fs / q`` and the pass band ends at
        ``0.8 fs / (2 q)`` (-6 dB).  ``q = 1`` returns ``y`` unchanged.

    Returns
    -------
    ndarray, shape (ceil(samples / q), channels)
    """
    a = _record(y)
    q = _int("decimation", factor, 1)
    if q == 1:
        return a
    h = scipy.signal.firwin(2 * FIR_HALF_TAPS_PER_Q * q + 1, 0.8 / q, window="hamming")
    return fir_decimate(a, h, q)


def decimate_prefixes(y: Any, factor: int, counts: Sequence[int]) -> list[np.ndarray]:
    """:func:`decimate` of every prefix ``y[:n]``, ``n`` in ``counts``, bit for bit, from one pass.

    Away from its end a prefix's decimated samples are the whole record's (the same taps over
    the same samples); only the last ones, whose filter reaches past ``n`` into the zeros of
    the prefix's edge, are decimated again from the prefix's last ``2 x 20 q + q`` samples or
    so (a start aligned on ``q``, its own first outputs discarded).

    Parameters
    ----------
    y : array_like, shape (samples, channels)
    factor : int
        ``q`` (:func:`decimate`).
    counts : sequence of int
        Prefix lengths, samples (each ``2 .. samples``).

    Returns
    -------
    list of ndarray
        ``decimate(y[:n], q)`` for each ``n``.
    """
    a = _record(y)
    q = _int("decimation", factor, 1)
    ns = [_int("prefix length", n, 2, a.shape[0]) for n in counts]
    if q == 1:
        return [a[:n] for n in ns]
    full, half = decimate(a, q), FIR_HALF_TAPS_PER_Q * q   # the filter reaches half samples each way
    out = []
    for n in ns:
        s = max(0, q * ((n - 2 * half - q) // q))
        j0 = 0 if s == 0 else s // q + -(-half // q)   # the first output the segment gets right
        y_n = np.empty((-(-n // q), a.shape[1]))
        y_n[:j0] = full[:j0]
        y_n[j0:] = decimate(a[s:n], q)[j0 - s // q:]
        out.append(y_n)
    return out


def correlations(y: Any, max_lag: int) -> np.ndarray:
    """Unbiased output correlations ``R[k] = E[y_{t+k} y_t^T]``, ``k = 0..max_lag``.

    Parameters
    ----------
    y : array_like, shape (samples, channels)
        Channel means are removed first.
    max_lag : int
        Largest lag, samples (``< samples``).

    Returns
    -------
    ndarray, shape (max_lag + 1, channels, channels)
        ``R[k, a, b] = 1/(N - k) sum_t y[t + k, a] y[t, b]`` (units^2).
    """
    a = _record(y)
    n = a.shape[0]
    max_lag = _int("max_lag", max_lag, 0, n - 1)
    a = a - a.mean(axis=0)
    nfft = scipy.fft.next_fast_len(n + max_lag + 1, real=True)
    Y = scipy.fft.rfft(a, n=nfft, axis=0)
    R = scipy.fft.irfft(Y[:, :, None] * Y[:, None, :].conj(), n=nfft, axis=0)[:max_lag + 1]
    return R / (n - np.arange(max_lag + 1))[:, None, None]


def block_toeplitz(R: np.ndarray, block_rows: int) -> np.ndarray:
    """Block Toeplitz matrix ``T_{1|i}`` of ``R_1 .. R_{2i-1}`` (step 3).

    Parameters
    ----------
    R : ndarray, shape (>= 2 i, m, m)
        Output correlations, ``R[k] = E[y_{t+k} y_t^T]`` (:func:`correlations`).
    block_rows : int
        ``i``.

    Returns
    -------
    ndarray, shape (m i, m i)
        Block ``(r, c)`` is ``R_{i + r - c}`` (``R_i`` on the diagonal, ``R_{2i-1}`` bottom left).
    """
    i = _int("block_rows", block_rows, 1)
    if R.shape[0] < 2 * i:
        raise ParameterError(f"block_rows = {i}: needs correlations up to lag {2 * i - 1}, "
                             f"R has lags up to {R.shape[0] - 1}")
    m = R.shape[1]
    lag = i + np.arange(i)[:, None] - np.arange(i)[None, :]
    return R[lag].transpose(0, 2, 1, 3).reshape(m * i, m * i)


def state_space_models(T: np.ndarray, n_channels: int, orders: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """State-space models ``(A, C)`` of each order from one SVD of ``T`` (step 4).

    Parameters
    ----------
    T : ndarray, shape (m i, m i)
        Block Toeplitz matrix (:func:`block_toeplitz`).
    n_channels : int
        ``m``.
    orders : sequence of int
        Model orders ``n <= m (i - 1)``.

    Returns
    -------
    list of (A, C)
        ``A`` (n, n), discrete-time state matrix; ``C`` (m, n), output matrix; one per order.

    Notes
    -----
    ``O = U_n S_n^{1/2}``; ``A = O_up^+ O_down`` solved through the QR of ``O_up`` at the
    largest order, whose leading ``n x n`` triangle is the R factor of its first ``n`` columns.
    """
    m = int(n_channels)
    U, S, _ = np.linalg.svd(T)
    nmax = max(orders)
    O = U[:, :nmax] * np.sqrt(S[:nmax])
    Q, Rq = np.linalg.qr(O[:-m])
    P = Q.T @ O[m:]
    out = []
    for n in orders:
        A = scipy.linalg.solve_triangular(Rq[:n, :n], P[:n, :n])
        out.append((A, O[:m, :n]))
    return out


def modal_parameters(A: np.ndarray, C: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modal parameters of the oscillating poles of ``(A, C)`` (step 5).

    Parameters
    ----------
    A, C : ndarray
        Discrete-time state and output matrices.
    dt_s : float
        Sampling interval of the model, s.

    Returns
    -------
    f_hz : ndarray
        ``|s| / 2 pi`` with ``s = ln(mu) / dt`` for the eigenvalues ``mu`` of A with ``Im mu > 0``.
    zeta : ndarray
        ``-Re s / |s|``.
    shapes : ndarray, shape (poles, m), complex
        ``C psi`` (psi the eigenvectors), unit norm.
    """
    mu, psi = np.linalg.eig(A)
    keep = mu.imag > 0
    s = np.log(mu[keep]) / dt_s
    phi = C @ psi[:, keep]
    phi = phi / np.linalg.norm(phi, axis=0)
    return np.abs(s) / (2 * math.pi), -s.real / np.abs(s), phi.T


# ============================================================================ driver
@dataclass(frozen=True)
class SsiResult(ModeArrays):
    """SSI-cov of one record: the selected modes, the diagram and the settings used."""
    modes: tuple[SelectedMode, ...]
    diagram: StabilisationDiagram
    fs_hz: float                   # of the input record
    n_samples: int                 # after decimation
    settings: dict
    sensor_x_m: tuple[float, ...] | None = None   # m, if given (names the CSV's shape columns)

    def nearest(self, f_hz: float, relative_tolerance: float = 0.05) -> SelectedMode | None:
        """The selected mode nearest ``f_hz`` if within ``relative_tolerance * f_hz``."""
        if not self.modes:
            return None
        k = int(np.argmin(np.abs(self.frequencies_hz - f_hz)))
        return self.modes[k] if abs(self.modes[k].frequency_hz - f_hz) <= relative_tolerance * f_hz else None

    def to_dict(self, include_diagram: bool = False) -> dict:
        """Plain data: settings and modes (and every pole of the diagram if asked)."""
        d = {"method": "ssi", "fs_hz": self.fs_hz, "n_samples": self.n_samples, "settings": dict(self.settings),
             "sensor_x_m": None if self.sensor_x_m is None else list(self.sensor_x_m),
             "modes": [m.to_dict() for m in self.modes]}
        if include_diagram:
            d["diagram"] = self.diagram.to_dict()
        return d

    def to_json(self, path=None, include_diagram: bool = False) -> str:
        """:meth:`to_dict` as JSON text, also written (atomically) to ``path`` if given."""
        return json_text(self.to_dict(include_diagram), path)

    def to_csv(self, path=None) -> str:
        """One row per selected mode (``method``, ``frequency_hz``, ``damping_ratio``, ..., shape)."""
        m = self.diagram.shape.shape[1]
        cols = (["method", "frequency_hz", "damping_ratio", "n_poles", "frequency_std_hz", "damping_std",
                 "min_order", "max_order"] + shape_csv_columns(self.sensor_x_m, m))
        rows = [["ssi", md.frequency_hz, md.damping_ratio, md.n_poles, md.frequency_std_hz, md.damping_std,
                 md.min_order, md.max_order] + list(md.shape) for md in self.modes]
        return csv_table(cols, rows, path)


def ssi_cov(y: Any, fs_hz: float, *, decimation: int = 5, block_rows: int = 40, min_order: int = 2,
            max_order: int = 80, order_step: int = 2, frequency_tol: float = 0.01, damping_tol: float = 0.05,
            mac_min: float = 0.98, max_damping: float = 0.2, band_hz: tuple[float | None, float | None] = (None, None),
            cluster_distance: float = 0.02, min_cluster_fraction: float = 0.4, sensor_x_m: Any = None,
            decimated: np.ndarray | None = None) -> SsiResult:
    """SSI-cov of a multichannel record: correlations, Toeplitz, models, diagram, modes.

    Parameters
    ----------
    y : array_like, shape (samples, channels)
        The record (e.g. the instrumented vehicles' accelerations, m/s^2).
    fs_hz : float
        Sampling rate, Hz.
    decimation : int
        Decimation factor ``q`` (step 1); the analysis rate is ``fs / q``.
    block_rows : int
        Block rows ``i`` of the Toeplitz matrix (lags ``1 .. 2i - 1`` at ``fs / q``); the largest
        order is at most ``i x channels``.
    min_order, max_order, order_step : int
        Model orders ``n = min_order, min_order + order_step, ..., <= max_order``.
    frequency_tol, damping_tol, mac_min, max_damping : float
        Stability and physical criteria (:func:`stabilisation_diagram`).
    band_hz : (float or None, float or None)
        Band in which modes are selected, Hz; ``None``: 0, and the pass-band edge
        ``0.8 fs / (2 q)`` for ``q > 1`` (the Nyquist frequency for ``q = 1``).
    cluster_distance, min_cluster_fraction : float
        Clustering of the stable poles (:func:`select_modes`).
    sensor_x_m : array_like, optional
        Sensor positions, m (sign convention of the real shapes).
    decimated : ndarray, optional
        ``decimate(y, decimation)`` if already at hand (e.g. :func:`decimate_prefixes`).

    Returns
    -------
    SsiResult

    Notes
    -----
    Module docstring, steps 1-7.
    """
    a = _record(y)
    fs = _real("fs_hz", fs_hz, 0.0, math.inf)
    q = _int("decimation", decimation, 1)
    i = _int("block_rows", block_rows, 1)
    m = a.shape[1]
    n_lo = _int("min_order", min_order, 1)
    n_hi = _int("max_order", max_order, n_lo)
    step = _int("order_step", order_step, 1)
    if n_hi > m * (i - 1):
        # A = O_up^+ O_down needs as many rows in O_up = O_i without its last block as states
        raise ParameterError(f"max_order = {n_hi}: must be <= channels x (block_rows - 1) = {m} x {i - 1} = "
                             f"{m * (i - 1)} (raise block_rows or lower max_order)")
    settings = {"decimation": q, "block_rows": i, "min_order": n_lo, "max_order": n_hi, "order_step": step,
                "frequency_tol": _real("frequency_tol", frequency_tol, 0.0, 1.0),
                "damping_tol": _real("damping_tol", damping_tol, 0.0, math.inf),
                "mac_min": _real("mac_min", mac_min, 0.0, 1.0),
                "max_damping": _real("max_damping", max_damping, 0.0, 1.0),
                "cluster_distance": _real("cluster_distance", cluster_distance, 0.0, 2.0),
                "min_cluster_fraction": _real("min_cluster_fraction", min_cluster_fraction, 0.0, 1.0 + 1e-12)}
    n_dec = -(-a.shape[0] // q)
    lags = 2 * i - 1
    if n_dec < MIN_SAMPLES_PER_LAG * lags:
        i_max = (n_dec // MIN_SAMPLES_PER_LAG + 1) // 2
        allowed = f"must be <= {i_max} for this record" if i_max >= 1 else "the record is too short for SSI-cov"
        raise ParameterError(
            f"block_rows = {i}: needs correlations up to lag 2 x block_rows - 1 = {lags}, and the record "
            f"({n_dec} samples at {fs / q:g} Hz after decimation by {q}) must be at least "
            f"{MIN_SAMPLES_PER_LAG} times as long; {allowed}")
    if decimated is None:
        yd = decimate(a, q)
    elif np.shape(decimated) != (n_dec, m):
        raise ParameterError(f"decimated: shape {np.shape(decimated)}, must be {(n_dec, m)} (y decimated by {q})")
    else:
        yd = decimated
    dt = q / fs
    nyq = 0.5 / dt
    lo = 0.0 if band_hz[0] is None else float(band_hz[0])
    hi = (0.8 * nyq if q > 1 else nyq) if band_hz[1] is None else float(band_hz[1])
    if not 0.0 <= lo < hi:
        raise ParameterError(f"band_hz = {list(band_hz)!r}: must be [low, high] with 0 <= low < high (Hz)")
    settings["band_hz"] = [lo, hi]
    T = block_toeplitz(correlations(yd, lags), i)
    orders = list(range(n_lo, n_hi + 1, step))
    poles = [modal_parameters(A, C, dt) for A, C in state_space_models(T, m, orders)]
    diagram = stabilisation_diagram(poles, orders, frequency_tol=settings["frequency_tol"],
                                    damping_tol=settings["damping_tol"], mac_min=settings["mac_min"],
                                    max_damping=settings["max_damping"])
    modes, cluster = select_modes(diagram, band_hz=(lo, hi), cluster_distance=settings["cluster_distance"],
                                  min_cluster_fraction=settings["min_cluster_fraction"], sensor_x_m=sensor_x_m)
    diagram = dataclasses.replace(diagram, cluster=cluster)
    return SsiResult(modes=modes, diagram=diagram, fs_hz=fs, n_samples=yd.shape[0], settings=settings,
                     sensor_x_m=positions(sensor_x_m))
