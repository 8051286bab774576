"""vbi.oma.fdd: the PSD matrix against scipy.signal, the SVD, Welch statistics, shapes, MAC."""
import numpy as np
import pytest
import scipy.signal
from synthetic import FS, X_SENSORS

from vbi import parameters
from vbi.errors import ParameterError
from vbi.oma import fdd
from vbi.oma.study import reference_modes


@pytest.mark.parametrize("detrend", ["constant", "none"])
def test_psd_matrix_equals_scipy_csd(detrend):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((5003, 3)) + [0.5, -1.0, 2.0]
    x[:, 1] += 0.5 * x[:, 0]
    f, G = fdd.psd_matrix(x, 100.0, resolution_hz=0.7, detrend=detrend)
    nper = fdd.segment_length(100.0, 0.7)
    assert G.shape == (nper // 2 + 1, 3, 3)
    for i in range(3):
        for j in range(3):
            fs_, pij = scipy.signal.csd(x[:, j], x[:, i], fs=100.0, window="hann", nperseg=nper,
                                        noverlap=nper // 2, detrend=detrend if detrend != "none" else False)
            np.testing.assert_allclose(G[:, i, j], pij, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(f, fs_)
    np.testing.assert_allclose(G, np.conj(np.swapaxes(G, 1, 2)))   # Hermitian


def test_fdd_svd_and_welch_statistics():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((60_000, 3))
    r = fdd.fdd(x, FS, resolution_hz=0.25)
    assert r.nperseg == 200 and r.n_segments == 1 + (60_000 - 200) // 100
    assert np.all(np.diff(r.singular_values, axis=1) <= 1e-15)          # descending at every line
    np.testing.assert_allclose(np.linalg.norm(r.first_vector, axis=1), 1.0)
    # the singular values are those of the PSD matrix at every line
    _, G = fdd.psd_matrix(x, FS, resolution_hz=0.25)
    np.testing.assert_allclose(r.singular_values, np.linalg.svd(G, compute_uv=False), rtol=1e-12)
    assert r.resolution_hz == FS / 200 and r.n_channels == 3 and np.array_equal(r.s1, r.singular_values[:, 0])
    # Hann, 50 %: rho_1 = 1/6, so nu = 2K / (1 + 2 (1 - 1/K) / 36)
    K = r.n_segments
    assert r.dof == pytest.approx(2 * K / (1 + 2 * (1 - 1 / K) / 36), rel=1e-12)
    # ... which is the scatter of a single-channel Welch estimate of white noise
    ratios = []
    for seed in range(6):
        one = fdd.fdd(np.random.default_rng(seed).standard_normal(100_000), FS, resolution_hz=0.05)
        p = one.s1[5:-5]
        ratios.append(p.var() / p.mean() ** 2 / (2 / one.dof))
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.12)
    assert fdd.coherence_lag(scipy.signal.get_window("hann", 200)) == 3
    # a window with no overlap correlation: nu = 2K exactly
    assert fdd.welch_dof(np.ones(100), 100, 7) == pytest.approx(14.0)


def test_segment_plan_and_its_errors():
    assert fdd.segment_plan(10_000, 500.0, 0.06, 0.5) == (8333, 4166, 1)
    assert fdd.segment_plan(730_000, 500.0, 0.06, 0.5)[2] == 174       # the paper's record: K = 174
    with pytest.raises(ParameterError, match=r"only 500 samples .* finest resolution this record allows is 0.1 Hz"):
        fdd.segment_plan(500, FS, 0.05, 0.5)
    with pytest.raises(ParameterError, match="fewer than 16"):
        fdd.segment_plan(500, FS, 5.0, 0.5)
    with pytest.raises(ParameterError, match="overlap = 1: must be a number >= 0 and < 1"):
        fdd.segment_plan(5000, FS, 0.5, 1.0)


def test_sign_and_normalisation_follow_table7(paper_results):
    t7 = paper_results["table7"]
    rng = np.random.default_rng(5)
    for mode, d in t7["modes"].items():
        for shape in [d["theoretical"]] + [s for s in d["identified"] if s is not None]:
            phi = np.array(shape, float)
            u = phi * (-2.7) * np.exp(1j * rng.uniform(0, 2 * np.pi))       # arbitrary complex scale
            out = fdd.normalise_shape(u, t7["positions_m"])
            np.testing.assert_allclose(out, phi / np.abs(phi).max(), atol=1e-12)
            assert np.abs(out).max() == pytest.approx(1.0)
    # near-tie of mode II: the sign does not flip when |first| overtakes |last|
    out = fdd.normalise_shape(np.array([1.0, -0.03, -0.96]), X_SENSORS)
    np.testing.assert_allclose(out, [-1.0, 0.03, 0.96])
    # a degraded mode III keeps the sign of its outer sensors
    np.testing.assert_allclose(fdd.normalise_shape(np.array([-0.44, 1.0, -0.38]), X_SENSORS), [0.44, -1.0, 0.38])
    # ... unless the outer components are below sign_min_fraction of the maximum
    np.testing.assert_allclose(fdd.normalise_shape(np.array([-0.44, 1.0, -0.38]), X_SENSORS, sign_min_fraction=0.5),
                               [-0.44, 1.0, -0.38])
    # the bare beam at the quarter points reproduces Table 7's theoretical column
    ref = reference_modes(parameters.paper().bridge, X_SENSORS, 3)
    for k, mode in enumerate(("I", "II", "III")):
        np.testing.assert_allclose(np.round(ref.shapes[k], 2), t7["modes"][mode]["theoretical"], atol=1e-12)
    np.testing.assert_allclose(ref.frequencies_hz, [3.90, 14.95, 31.61], atol=0.005)


def test_mac():
    a = np.array([1.0, 2.0, 3.0])
    assert fdd.mac(a, -5j * a) == pytest.approx(1.0)
    assert fdd.mac([1.0, 0.0, -1.0], [0.5, 1.0, 0.5]) == pytest.approx(0.0)
    assert fdd.mac(np.zeros(3), a) == 0.0
    np.testing.assert_allclose(fdd.mac(np.stack([a, [1.0, 0.0, 0.0]]), a), [1.0, 1.0 / 14.0])


def test_null_distribution_of_mac_between_random_vectors():
    # P(MAC > t) = (1 - t)^(m - 1) for independent uniform unit vectors in C^m (basis of the coherence test)
    rng = np.random.default_rng(9)
    m = 3
    a = rng.standard_normal((200_000, m)) + 1j * rng.standard_normal((200_000, m))
    b = rng.standard_normal((200_000, m)) + 1j * rng.standard_normal((200_000, m))
    v = fdd.mac(a, b)
    for t in (0.3, 0.6, 0.9):
        assert np.mean(v > t) == pytest.approx((1 - t) ** (m - 1), abs=0.005)


def test_bad_inputs_raise_clear_errors(clean):
    x = clean[:5000].copy()
    x[123, 2] = np.inf
    with pytest.raises(ParameterError, match="sample 123 of channel 2 is inf"):
        fdd.fdd(x, FS)
    with pytest.raises(ParameterError, match="resolution_hz = 0.001"):
        fdd.fdd(clean, FS, resolution_hz=0.001)
    with pytest.raises(ParameterError, match="fs_hz = 0"):
        fdd.fdd(clean, 0)
    with pytest.raises(ParameterError, match="detrend = 'linear': must be one of constant, none"):
        fdd.psd_matrix(clean, FS, detrend="linear")
    with pytest.raises(ParameterError, match="window = 'nope'"):
        fdd.fdd(clean, FS, window="nope")
    with pytest.raises(ParameterError, match="x = 'abc': must be a numeric array"):
        fdd.fdd("abc", FS)
    with pytest.raises(ParameterError, match=r"sensor_x_m = \[7.5, 15\]: must be 3 positions"):
        fdd.sensor_positions([7.5, 15.0], 3)
    with pytest.raises(ParameterError, match=r"sensor_x_m\[1\] = nan: must be a finite number"):
        fdd.sensor_positions([7.5, np.nan, 1.0], 3)


def test_decompose_equals_the_svd_of_hermitian_stacks():
    rng = np.random.default_rng(7)
    A = rng.standard_normal((50, 3, 3)) + 1j * rng.standard_normal((50, 3, 3))
    G = A @ np.conj(np.swapaxes(A, 1, 2))
    s, u1 = fdd.decompose(G)
    u, sv, _ = np.linalg.svd(G)
    np.testing.assert_allclose(s, sv, rtol=1e-12, atol=1e-12 * sv.max())
    np.testing.assert_allclose(np.abs(np.einsum("fi,fi->f", u[:, :, 0].conj(), u1)), 1.0, atol=1e-10)


def test_prefix_fdd_equals_fdd_of_each_prefix():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((20_000, 3))
    x[:, 2] += 0.3 * x[:, 0]
    counts = [20_000, 1500, 7001, 1500]
    for F, n in zip(fdd.prefix_fdd(x, 100.0, counts, resolution_hz=0.2), counts):
        D = fdd.fdd(x[:n], 100.0, resolution_hz=0.2)
        assert (F.n_segments, F.nperseg, F.noverlap, F.dof) == (D.n_segments, D.nperseg, D.noverlap, D.dof)
        np.testing.assert_allclose(F.singular_values, D.singular_values, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(fdd.mac(F.first_vector, D.first_vector), 1.0, atol=1e-9)
    # max_hz: lines above are left at zero, those below are unchanged
    F = fdd.prefix_fdd(x, 100.0, [7001], resolution_hz=0.2, max_hz=10.0)[0]
    D = fdd.fdd(x[:7001], 100.0, resolution_hz=0.2)
    k = int(np.searchsorted(F.frequency_hz, 10.0)) + 1
    np.testing.assert_allclose(F.singular_values[:k], D.singular_values[:k], rtol=1e-10)
    assert not F.singular_values[k:].any()
    with pytest.raises(ParameterError, match="resolution_hz = 0.2: needs segments"):
        fdd.prefix_fdd(x, 100.0, [100], resolution_hz=0.2)
