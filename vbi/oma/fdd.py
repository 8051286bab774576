"""Frequency Domain Decomposition: Welch PSD matrix, its SVD, mode shapes and MAC.

Plain functions over arrays ``x`` (samples x channels) sampled at ``fs_hz``, in the style of
:mod:`scipy.signal`: no file reads, no printing, no hidden state.  Section 3.1 of the paper.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .. import validate
from ..errors import ParameterError
from .dft import windowed_rfft
from .hermitian import cross_sums, eigh_stack

#: Segment detrending of the Welch estimate: mean removed, or nothing.
DETRENDS = ("constant", "none")


def sensor_positions(sensor_x_m: Any, n_channels: int) -> np.ndarray:
    """One finite position per channel, m (default ``0, 1, 2, ...``).

    Parameters
    ----------
    sensor_x_m : array_like or None
        Position of each channel along the bridge, m.
    n_channels : int
        Number of channels of the record.
    """
    if sensor_x_m is None:
        return np.arange(n_channels, dtype=float)
    x = validate.array("sensor_x_m", np.atleast_1d(sensor_x_m), note="one position per channel")
    if x.size != n_channels:
        validate.fail("sensor_x_m", x, f"{n_channels} positions, one per channel (column), not {x.size}")
    return x


def segment_length(fs_hz: float, resolution_hz: float) -> int:
    """Welch segment length ``nperseg = round(fs_hz / resolution_hz)`` (at least 1), samples,
    for a sampling rate and a target line spacing in Hz (Section 3.1: 0.06 Hz, i.e. 8333
    samples at 500 Hz)."""
    fs_hz = validate.positive("fs_hz", fs_hz)
    resolution_hz = validate.positive("resolution_hz", resolution_hz)
    return max(1, int(round(fs_hz / resolution_hz)))


def window_samples(window: str, nperseg: int) -> np.ndarray:
    """The window ``scipy.signal.get_window(window, nperseg)`` (periodic, ``nperseg`` samples)
    as floats; ParameterError naming ``window`` if scipy.signal does not know it."""
    import scipy.signal
    try:
        return np.asarray(scipy.signal.get_window(window, nperseg), dtype=float)
    except Exception:
        raise ParameterError(f"window = {window!r}: not a window scipy.signal.get_window knows") from None


def welch_dof(w: np.ndarray, step: int, n_segments: int) -> float:
    """Equivalent chi-square degrees of freedom of one line of a Welch estimate.

    Parameters
    ----------
    w : numpy.ndarray
        The window, shape (nperseg,).
    step : int
        Shift between segments, samples (``nperseg - noverlap``).
    n_segments : int
        Number of averaged segments ``K``.

    Returns
    -------
    float
        ``nu = 2K / (1 + 2 sum_{j=1}^{K-1} (1 - j/K) rho_j^2)``.

    Notes
    -----
    ``rho_j = sum_n w[n] w[n + j step] / sum_n w[n]^2`` is the correlation of the window with
    itself shifted by ``j`` segments, so overlapping segments count less than independent ones
    (Welch 1967).  For a Hann window at 50 % overlap ``rho_1 = 1/6`` and the higher ``rho_j``
    vanish, so ``nu = 2K / (1 + 2 (1 - 1/K) / 36) ~ 1.89 K``.  Where no mode is present a
    Welch estimate of a spectral density ``B`` is distributed as ``B chi2_nu / nu``; the
    detection rule's prominence threshold is built on that
    (:func:`vbi.oma.detection.detection_thresholds`).

    References
    ----------
    Welch, P. D. (1967). The use of fast Fourier transform for the estimation of power spectra:
    a method based on time averaging over short, modified periodograms. IEEE Transactions on
    Audio and Electroacoustics 15(2), 70-73.
    """
    n = len(w)
    K = int(n_segments)
    e = float(np.sum(w * w))
    acc = 0.0
    for j in range(1, K):
        lag = j * step
        if lag >= n:
            break
        rho = float(np.sum(w[:n - lag] * w[lag:])) / e
        acc += (1.0 - j / K) * rho * rho
    return 2.0 * K / (1.0 + 2.0 * acc)


def coherence_lag(w: np.ndarray, tol: float = 0.01) -> int:
    """Smallest line lag ``d`` at which Welch estimates with window ``w`` are uncorrelated.

    Parameters
    ----------
    w : numpy.ndarray
        The window, shape (nperseg,).
    tol : float
        Bound on the squared spectral correlation (dimensionless).

    Returns
    -------
    int
        Lag in lines (Hann: 3).

    Notes
    -----
    The estimates at lines ``k`` and ``k + d`` correlate through
    ``abs(sum_n w[n]^2 exp(-2 pi i d n / N)) / sum_n w[n]^2``: for Hann 2/3, 1/6 and 0 at
    ``d`` = 1, 2, 3.  The first ``d`` whose square is below ``tol`` is returned; the modal
    coherence test of :func:`vbi.oma.detection.detect` compares singular vectors that far
    apart.
    """
    n = len(w)
    w2 = w * w
    spec = np.abs(np.fft.fft(w2)) / float(w2.sum())
    for d in range(1, n // 2):
        if spec[d] ** 2 < tol:
            return d
    return max(1, n // 2)


def window_coherence_lag(window, nperseg: int) -> int:
    """:func:`coherence_lag` of the Welch window ``window`` (:func:`window_samples`) of
    ``nperseg`` samples; a named window's lag (an FFT of it) is computed once per length."""
    if isinstance(window, (str, tuple)):
        return _named_window_lag(window, int(nperseg))
    return coherence_lag(window_samples(window, nperseg))


@functools.lru_cache(maxsize=16)
def _named_window_lag(window, nperseg: int) -> int:
    return coherence_lag(window_samples(window, nperseg))


def segment_plan(n_samples: int, fs_hz: float, resolution_hz: float, overlap: float) -> tuple[int, int, int]:
    """``(nperseg, noverlap, n_segments)`` of the Welch average of a record.

    Parameters
    ----------
    n_samples : int
        Record length, samples.
    fs_hz : float
        Sampling rate, Hz.
    resolution_hz : float
        Target line spacing, Hz.
    overlap : float
        Overlap fraction of consecutive segments, in [0, 1).

    Returns
    -------
    tuple of int
        Samples per segment, overlapping samples, number of segments.

    Raises
    ------
    ParameterError
        If a segment is longer than the record (the message gives the finest resolution the
        record allows) or shorter than 16 samples.
    """
    n = int(n_samples)
    nperseg = segment_length(fs_hz, resolution_hz)
    if nperseg > n:
        raise ParameterError(
            f"resolution_hz = {resolution_hz:g}: needs segments of round(fs/resolution) = {nperseg} samples, "
            f"but the record has only {n} samples ({n / fs_hz:.4g} s); the finest resolution this record "
            f"allows is {fs_hz / n:.4g} Hz")
    if nperseg < 16:
        raise ParameterError(f"resolution_hz = {resolution_hz:g}: too coarse for fs = {fs_hz:g} Hz "
                             f"({nperseg} samples per segment, fewer than 16)")
    overlap = validate.number("overlap", overlap, lo=0.0, hi=1.0, hi_open=True)
    noverlap = min(int(nperseg * overlap), nperseg - 1)
    step = nperseg - noverlap
    return nperseg, noverlap, 1 + (n - nperseg) // step


def _spectra(x: np.ndarray, fs_hz: float, resolution_hz: float, window: str, overlap: float, detrend: str):
    """Windowed segment spectra X (channels, segments, lines), the window and the plan."""
    validate.choice("detrend", detrend, DETRENDS)
    nperseg, noverlap, K = segment_plan(x.shape[0], fs_hz, resolution_hz, overlap)
    step = nperseg - noverlap
    w = window_samples(window, nperseg)
    xt = np.ascontiguousarray(x.T)                       # contiguous along time: fast segments
    seg = np.lib.stride_tricks.sliding_window_view(xt, nperseg, axis=1)[:, :(K - 1) * step + 1:step]
    X = windowed_rfft(seg, w)
    if detrend == "constant":
        # rfft((s - mean) w) = rfft(s w) - mean rfft(w): one pass over the data instead of two
        X -= seg.mean(axis=-1)[..., None] * np.fft.rfft(w)[None, None, :]
    return X, w, nperseg, noverlap, K


def _cross(X: np.ndarray, w: np.ndarray, fs_hz: float, nperseg: int, K: int) -> np.ndarray:
    """One-sided density ``G[f, i, j] = mean_k X_i X_j^*`` scaled like scipy.signal.csd."""
    return _scaled(cross_sums(X), w, fs_hz, nperseg, K)


def _scaled(G: np.ndarray, w: np.ndarray, fs_hz: float, nperseg: int, K: int) -> np.ndarray:
    """``sum_k X_i X_j^*`` of ``K`` segments (overwritten) as a one-sided density."""
    scale = np.full(G.shape[0], 2.0 / (fs_hz * float(np.sum(w * w)) * K))
    scale[0] /= 2.0
    if nperseg % 2 == 0 and G.shape[0] == nperseg // 2 + 1:   # the Nyquist line (if G holds it)
        scale[-1] /= 2.0
    G *= scale[:, None, None]
    return G


def psd_matrix(x: Any, fs_hz: float, *, resolution_hz: float = 0.06, window: str = "hann",
               overlap: float = 0.5, detrend: str = "constant") -> tuple[np.ndarray, np.ndarray]:
    """One-sided output power spectral density matrix by Welch averaging.

    Parameters
    ----------
    x : array_like
        Record, samples x channels (any units ``u``).
    fs_hz : float
        Sampling rate, Hz.
    resolution_hz : float
        Target line spacing, Hz; ``nperseg = round(fs / resolution_hz)`` (paper: 0.06 Hz).
    window : str
        Window name for :func:`scipy.signal.get_window` (paper: Hanning, i.e. periodic Hann).
    overlap : float
        Overlap fraction of consecutive segments (paper: 0.5).
    detrend : {"constant", "none"}
        Remove each segment's mean, or not.

    Returns
    -------
    f_hz : numpy.ndarray
        Line frequencies, Hz, shape (lines,).
    G : numpy.ndarray
        Complex, shape (lines, channels, channels), ``u^2/Hz``; Hermitian at every line.

    Notes
    -----
    ``G(f) = E[X(f) X(f)^H]``: the signal is cut once into overlapping segments (stride
    tricks), each is windowed and ``rfft``-ed, and the cross products of all segments are
    summed by :func:`vbi.oma.hermitian.cross_sums` (compiled).  ``G[k, i, j]`` equals
    ``scipy.signal.csd(x[:, j], x[:, i], ...)[1][k]`` with the same settings.
    """
    fs_hz = validate.positive("fs_hz", fs_hz)
    X, w, nperseg, _, K = _spectra(validate.channels("x", x), fs_hz, resolution_hz, window, overlap, detrend)
    return np.fft.rfftfreq(nperseg, 1.0 / fs_hz), _cross(X, w, fs_hz, nperseg, K)


@dataclass(frozen=True)
class FddResult:
    """Singular-value spectra of the output PSD matrix (the plots and the detection use them).

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        Line frequencies, Hz, shape (lines,).
    singular_values : numpy.ndarray
        Singular values of ``G`` at every line, descending, ``u^2/Hz``, shape (lines, channels).
    first_vector : numpy.ndarray
        First left singular vector at every line, complex, unit norm, shape (lines, channels).
    fs_hz : float
        Sampling rate, Hz.
    nperseg, noverlap, n_segments : int
        Welch plan: samples per segment, overlapping samples, segments averaged.
    dof : float
        Equivalent chi-square degrees of freedom of one line (:func:`welch_dof`).
    window : str
        Window name.
    """
    frequency_hz: np.ndarray
    singular_values: np.ndarray
    first_vector: np.ndarray
    fs_hz: float
    nperseg: int
    noverlap: int
    n_segments: int
    dof: float
    window: str

    @property
    def resolution_hz(self) -> float:
        """Line spacing ``fs / nperseg``, Hz."""
        return self.fs_hz / self.nperseg

    @property
    def s1(self) -> np.ndarray:
        """First singular value at every line, ``u^2/Hz``."""
        return self.singular_values[:, 0]

    @property
    def n_channels(self) -> int:
        """Number of channels of the record."""
        return self.singular_values.shape[1]


def fdd(x: Any, fs_hz: float, *, resolution_hz: float = 0.06, window: str = "hann", overlap: float = 0.5,
        detrend: str = "constant") -> FddResult:
    """Frequency Domain Decomposition of a record.

    Parameters
    ----------
    x, fs_hz, resolution_hz, window, overlap, detrend
        The record (samples x channels, units ``u``), its sampling rate (Hz) and the Welch
        settings, as for :func:`psd_matrix`.

    Returns
    -------
    FddResult
        Singular values and first singular vectors of the PSD matrix at every line.

    Notes
    -----
    The PSD matrix :func:`psd_matrix` is decomposed at every line, ``G(f) = U S U^H``
    (:func:`decompose` over the stack of lines).  Near a lightly damped, well separated
    mode ``G`` is nearly of rank one: the first singular value ``s1(f)`` is the mode's
    auto-spectral density and the first singular vector ``u1`` its shape at the sensors
    (Brincker et al. 2001).  The curves ``s1, s2, ...`` are the singular value spectra of
    the paper's Figures 3 and 6.

    References
    ----------
    Brincker, R., Zhang, L. & Andersen, P. (2001). Modal identification of output-only systems
    using frequency domain decomposition. Smart Materials and Structures 10(3), 441-445.

    Rainieri, C. & Fabbrocino, G. (2014). Operational Modal Analysis of Civil Engineering
    Structures. Springer, New York.
    """
    fs_hz = validate.positive("fs_hz", fs_hz)
    X, w, nperseg, noverlap, K = _spectra(validate.channels("x", x), fs_hz, resolution_hz, window, overlap, detrend)
    s, u1 = decompose(_cross(X, w, fs_hz, nperseg, K))
    return FddResult(frequency_hz=np.fft.rfftfreq(nperseg, 1.0 / fs_hz), singular_values=s,
                     first_vector=u1, fs_hz=fs_hz, nperseg=nperseg,
                     noverlap=noverlap, n_segments=K, dof=welch_dof(w, nperseg - noverlap, K), window=window)


def prefix_fdd(x: Any, fs_hz: float, counts: Sequence[int], *, resolution_hz: float = 0.06, window: str = "hann",
               overlap: float = 0.5, detrend: str = "constant", max_hz: float | None = None) -> list[FddResult]:
    """:func:`fdd` of the prefixes ``x[:n]`` for each ``n`` in ``counts``, from one pass over ``x``.

    Welch's segments start at sample 0 with a fixed step, so the segments of a prefix are the
    first ``K(n)`` segments of the longest prefix: their spectra are computed once and their
    cross products summed cumulatively.  Each result equals ``fdd(x[:n], ...)`` up to the
    order of the sums (round-off).

    Parameters
    ----------
    x, fs_hz, resolution_hz, window, overlap, detrend
        As :func:`fdd`.
    counts : sequence of int
        Prefix lengths, samples (each at least one segment, at most ``len(x)``).
    max_hz : float, optional
        Decompose only the lines up to this frequency (the first above it included); the
        singular values and vectors of the lines above are left at zero.

    Returns
    -------
    list of FddResult
        In the order of ``counts``.

    Raises
    ------
    ParameterError
        If a prefix is shorter than one segment (message as :func:`segment_plan`).
    """
    fs_hz = validate.positive("fs_hz", fs_hz)
    a = validate.channels("x", x)
    ns = [validate.integer("counts", n, lo=1, hi=a.shape[0]) for n in counts]
    if not ns:
        return []
    plans = [segment_plan(n, fs_hz, resolution_hz, overlap) for n in ns]
    X, w, nperseg, noverlap, _ = _spectra(a[:max(ns)], fs_hz, resolution_hz, window, overlap, detrend)
    Ks = sorted({k for _, _, k in plans})
    f = np.fft.rfftfreq(nperseg, 1.0 / fs_hz)
    top = len(f) if max_hz is None else min(len(f), int(np.searchsorted(f, float(max_hz))) + 1)
    sums, acc, k0 = {}, None, 0
    for k in Ks:                                   # cumulative sums over segment blocks
        part = cross_sums(X, k0, k, top)
        acc = part if acc is None else acc + part
        sums[k], k0 = acc, k
    out = []
    for _, _, K in plans:
        s, u1 = np.zeros((len(f), a.shape[1])), np.zeros((len(f), a.shape[1]), complex)
        s[:top], u1[:top] = decompose(_scaled(sums[K].copy(), w, fs_hz, nperseg, K))
        out.append(FddResult(frequency_hz=f, singular_values=s, first_vector=u1, fs_hz=fs_hz, nperseg=nperseg,
                             noverlap=noverlap, n_segments=K, dof=welch_dof(w, nperseg - noverlap, K), window=window))
    return out


def decompose(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values and first singular vectors of a stack of Hermitian matrices.

    Parameters
    ----------
    G : ndarray, shape (lines, m, m)
        Hermitian at every line (a PSD matrix, :func:`psd_matrix`).

    Returns
    -------
    s : ndarray, shape (lines, m)
        Singular values, descending (``|lambda|`` of the eigenvalues ``lambda``).
    u1 : ndarray, shape (lines, m), complex
        Unit vector of the largest, contiguous.

    Notes
    -----
    For a Hermitian matrix the SVD is the eigen-decomposition with the eigenvalues' moduli,
    here by the compiled Jacobi sweeps of :func:`vbi.oma.hermitian.eigh_stack` (a third of the
    time of ``numpy.linalg.eigh``, a ninth of ``numpy.linalg.svd``, on 3 x 3 stacks); the
    vectors equal the SVD's up to a unit phase factor, which no use of them depends on.
    """
    lam, vec = eigh_stack(G)
    a = np.abs(lam)
    order = np.argsort(-a, axis=1, kind="stable")
    s = np.take_along_axis(a, order, axis=1)
    u1 = np.take_along_axis(vec, order[:, None, :1], axis=2)[:, :, 0]
    return s, np.ascontiguousarray(u1)


def mac(a: Any, b: Any) -> np.ndarray | float:
    """Modal assurance criterion of two shapes (or stacks of shapes).

    Parameters
    ----------
    a, b : array_like
        Real or complex shapes over the last axis (broadcast against each other).

    Returns
    -------
    float or numpy.ndarray
        ``abs(a^H b)^2 / ((a^H a)(b^H b))`` in [0, 1]; 0 where either shape is zero.

    References
    ----------
    Rainieri, C. & Fabbrocino, G. (2014). Operational Modal Analysis of Civil Engineering
    Structures. Springer, New York (Section 4.5).
    """
    a = np.asarray(a)
    b = np.asarray(b)
    num = np.abs(np.sum(a.conj() * b, axis=-1)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=-1) * np.sum(np.abs(b) ** 2, axis=-1)
    out = np.divide(num, den, out=np.zeros(np.broadcast(num, den).shape), where=den > 0)
    return float(out) if out.ndim == 0 else out


def normalise_shape(u: Any, sensor_x_m: Any = None, *, sign_min_fraction: float = 0.25) -> np.ndarray:
    """Real mode shape(s) normalised and signed as in the paper's Table 7.

    Parameters
    ----------
    u : array_like
        Complex (or real) shape(s), shape (..., channels).
    sensor_x_m : array_like, optional
        Sensor positions, m (default ``0, 1, 2, ...``); only their order matters.
    sign_min_fraction : float
        Components with ``abs(phi) >= sign_min_fraction * max abs(phi)`` take part in the
        sign rule (default: the study's 0.25, ``shape.sign_min_fraction`` of the settings).

    Returns
    -------
    numpy.ndarray
        Real shape(s), same shape as ``u``, unit maximum absolute value.

    Notes
    -----
    The vector is rotated to real by the angle that maximises the norm of its real part,
    ``theta = angle(sum_i u_i^2) / 2``, scaled to unit maximum absolute value, and signed so
    that the component at the largest sensor position among those at least
    ``sign_min_fraction`` of the maximum is positive.  This rule agrees with all three modes of
    Table 7 (I ``[0.71, 1, 0.71]``, II ``[-1, 0, 1]``, III ``[0.71, -1, 0.71]``), where
    "largest component positive" would contradict mode III; a near-nodal component does not
    decide the sign, so a degraded mode III (``[-0.44, 1, -0.38]``) keeps the sign of its
    outer sensors.
    """
    u = np.asarray(u)
    squeeze = u.ndim == 1
    u = np.atleast_2d(u).astype(complex)
    m = u.shape[-1]
    x = np.arange(m, dtype=float) if sensor_x_m is None else np.asarray(sensor_x_m, dtype=float)
    theta = 0.5 * np.angle(np.sum(u * u, axis=-1))
    phi = np.real(u * np.exp(-1j * theta)[..., None])
    amax = np.abs(phi).max(axis=-1)
    phi = phi / np.where(amax > 0, amax, 1.0)[..., None]
    order = np.argsort(x, kind="stable")
    sig = np.abs(phi[..., order]) >= sign_min_fraction * (amax > 0)[..., None]
    last = m - 1 - np.argmax(sig[..., ::-1], axis=-1)          # last significant in position order
    pick = np.take_along_axis(phi[..., order], last[..., None], axis=-1)[..., 0]
    phi = np.where((pick < 0)[..., None], -phi, phi)
    return phi[0] if squeeze else phi
