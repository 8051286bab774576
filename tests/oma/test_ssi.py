"""SSI-cov (vbi.oma.ssi): exact correlations of a known system, synthetic records with known
modes, the paper's record against the reference damping, and bad input."""
import dataclasses
import math

import numpy as np
import pytest
from known_modes import MODES, SENSOR_X

from vbi.errors import ParameterError
from vbi.oma.fdd import mac
from vbi.oma import ssi


def check_modes(result, tol_zeta, tol_f=0.005, mac_min=0.99, modes=MODES):
    for f, z, _, shape in modes:
        m = result.nearest(f)
        assert m is not None, (f, result.frequencies_hz)
        assert abs(m.frequency_hz - f) < tol_f * f, (f, m.frequency_hz)
        assert abs(m.damping_ratio - z) < tol_zeta, (f, z, m.damping_ratio)
        assert mac(np.array(m.shape), np.array(shape)) > mac_min, (f, m.shape)


# --------------------------------------------------------------------------- algebra
def test_correlations_are_the_unbiased_estimator():
    rng = np.random.default_rng(0)
    y = rng.standard_normal((500, 2)) + [3.0, -1.0]
    R = ssi.correlations(y, 7)
    c = y - y.mean(axis=0)
    for k in (0, 1, 7):
        direct = c[k:].T @ c[:len(c) - k] / (len(c) - k)
        assert np.allclose(R[k], direct, rtol=1e-12, atol=1e-12)


def test_exact_correlations_give_the_exact_poles():
    # R_k = C A^(k-1) G of a known 3-mode discrete system: SSI must return its poles exactly
    dt = 0.01
    s = [complex(-z * 2 * math.pi * f, 2 * math.pi * f * math.sqrt(1 - z * z)) for f, z, _, _ in MODES]
    mu = np.exp(np.array(s) * dt)
    A = np.zeros((6, 6))
    for j, p in enumerate(mu):
        A[2 * j:2 * j + 2, 2 * j:2 * j + 2] = [[p.real, -p.imag], [p.imag, p.real]]
    rng = np.random.default_rng(1)
    C, G = rng.standard_normal((3, 6)), rng.standard_normal((6, 3))
    i = 8
    R = np.array([C @ np.linalg.matrix_power(A, k - 1) @ G if k else np.eye(3) for k in range(2 * i)])
    (Ai, Ci), = ssi.state_space_models(ssi.block_toeplitz(R, i), 3, [6])
    f, z, phi = ssi.modal_parameters(Ai, Ci, dt)
    order = np.argsort(f)
    assert np.allclose(f[order], [m[0] for m in MODES], rtol=1e-9)
    assert np.allclose(z[order], [m[1] for m in MODES], rtol=1e-7)
    # shapes: C times the eigenvectors of A (any basis of the state gives the same C psi)
    lam, psi = np.linalg.eig(A)
    ref = (C @ psi[:, lam.imag > 0]).T
    for p in phi:
        assert max(mac(p, r) for r in ref) > 1 - 1e-9


def test_decimation_is_scipys_polyphase_resampling_bit_for_bit():
    import scipy.signal
    rng = np.random.default_rng(7)
    for q in (2, 3, 5, 7):
        h = scipy.signal.firwin(2 * ssi.FIR_HALF_TAPS_PER_Q * q + 1, 0.8 / q, window="hamming")
        for n in (2, q, q + 1, 2 * ssi.FIR_HALF_TAPS_PER_Q * q + 3, 4096 * q + 17, 3 * 4096 * q):
            y = rng.standard_normal((n, 3)) * 10.0 ** rng.uniform(-3, 3, 3)
            ref = scipy.signal.resample_poly(y, 1, q, axis=0, window=h)
            assert np.array_equal(ssi.decimate(y, q), ref), (q, n)


def test_prefixes_decimated_from_one_pass_equal_their_own_decimation_bit_for_bit():
    y = np.random.default_rng(4).standard_normal((30001, 3))
    counts = [2, 150, 201, 5003, 12345, 29999, 30001]
    for q in (1, 2, 5):
        for n, yd in zip(counts, ssi.decimate_prefixes(y, q, counts)):
            assert np.array_equal(yd, ssi.decimate(y[:n], q)), (q, n)
    with pytest.raises(ParameterError, match="prefix length"):
        ssi.decimate_prefixes(y, 5, [1])


def test_a_given_decimation_gives_the_same_result_and_must_fit(brief_record):
    y, fs = brief_record, 500.0
    a = ssi.ssi_cov(y, fs, decimation=5, block_rows=20, max_order=40)
    b = ssi.ssi_cov(y, fs, decimation=5, block_rows=20, max_order=40, decimated=ssi.decimate(y, 5))
    assert a.to_dict(include_diagram=True) == b.to_dict(include_diagram=True)
    with pytest.raises(ParameterError, match="decimated: shape"):
        ssi.ssi_cov(y, fs, decimation=5, block_rows=20, max_order=40, decimated=ssi.decimate(y, 4))


def test_block_toeplitz_layout():
    R = np.arange(7 * 2 * 2, dtype=float).reshape(7, 2, 2)
    T = ssi.block_toeplitz(R, 3)                     # blocks R_{3 + r - c}
    assert T.shape == (6, 6)
    assert np.array_equal(T[0:2, 0:2], R[3]) and np.array_equal(T[0:2, 4:6], R[1])
    assert np.array_equal(T[4:6, 0:2], R[5]) and np.array_equal(T[2:4, 2:4], R[3])


# --------------------------------------------------------------------------- synthetic records
def test_known_modes_on_long_records(long_records):
    # 5600 s at 100 Hz: damping std 0.029 pp (mode I), so 0.1 pp is > 3 sigma on every record
    for x in long_records:
        r = ssi.ssi_cov(x, 100.0, decimation=1, sensor_x_m=SENSOR_X)
        check_modes(r, tol_zeta=0.001)


def test_known_modes_at_500_hz_with_decimation(brief_record):
    # the brief's case (1400 s, 500 Hz, decimated by 5); mode I damping std 0.060 pp here
    r = ssi.ssi_cov(brief_record, 500.0, sensor_x_m=SENSOR_X)
    assert r.settings["decimation"] == 5 and r.n_samples == 140_000
    check_modes(r, tol_zeta=0.0018)
    assert len(r.modes) == 3                         # nothing spurious in 0-40 Hz


def test_diagram_flags_and_clusters(brief_record, tmp_path):
    r = ssi.ssi_cov(brief_record, 500.0, sensor_x_m=SENSOR_X)
    d = r.diagram
    assert d.orders == tuple(range(2, 81, 2))
    assert not d.stable[d.order == 2].any()          # the lowest order has no previous order
    for k, m in enumerate(r.modes):
        members = d.cluster == k
        assert members.sum() == m.n_poles and d.stable[members].all()
        assert len(set(d.order[members])) == m.n_poles   # one pole per order
        assert m.n_poles >= 0.5 * (len(d.orders) - 1)
        assert np.median(d.frequency_hz[members]) == m.frequency_hz
    text = d.to_csv()
    assert text.splitlines()[0].startswith("order,frequency_hz,damping_ratio,physical")
    assert len(text.splitlines()) == len(d.order) + 1
    csv_modes = r.to_csv().splitlines()
    assert csv_modes[0].startswith("method,frequency_hz,damping_ratio") and csv_modes[1].startswith("ssi,")
    assert csv_modes[0].endswith(",max_order,shape_x7.5,shape_x15,shape_x22.5")   # not s1..s3 (singular values)
    assert r.to_dict()["sensor_x_m"] == SENSOR_X
    assert dataclasses.replace(r, sensor_x_m=None).to_csv().splitlines()[0].endswith(",shape_ch1,shape_ch2,shape_ch3")
    assert r.to_dict()["modes"][0]["n_poles"] == r.modes[0].n_poles
    poles = r.to_dict(include_diagram=True)["diagram"]["poles"]
    assert len(poles) == len(d.order) and sum(p["mode"] == 0 for p in poles) == r.modes[0].n_poles
    assert '"diagram"' in r.to_json(include_diagram=True) and '"diagram"' not in r.to_json()
    r.to_csv(tmp_path / "modes.csv")
    assert (tmp_path / "modes.csv").read_text() == r.to_csv()
    d.to_csv(tmp_path / "diagram.csv")
    assert (tmp_path / "diagram.csv").read_text() == text


def test_white_noise_gives_no_mode():
    y = np.random.default_rng(5).standard_normal((60_000, 3))
    r = ssi.ssi_cov(y, 100.0, decimation=1)
    assert r.modes == ()


# --------------------------------------------------------------------------- paper record
@pytest.mark.slow
def test_paper_record_against_the_reference_damping(paper_record, reference):
    # Measured on 24 paper records (seeds 2021-2044): error -0.05 +- 0.08, +0.02 +- 0.03 and
    # -0.01 +- 0.06 pp (modes I-III); seed 2021: +0.07, +0.01, +0.03 pp.
    rec = paper_record
    r = ssi.ssi_cov(rec.vehicle_acc, rec.fs, sensor_x_m=rec.sensor_x)
    theory = ([0.71, 1.0, 0.71], [-1.0, 0.0, 1.0], [0.71, -1.0, 0.71])
    for n, tol, shape in ((1, 0.002, theory[0]), (2, 0.002, theory[1]), (3, 0.003, theory[2])):
        f, z = reference[n]
        m = r.nearest(f, relative_tolerance=0.01)
        assert m is not None, (n, r.frequencies_hz)
        assert abs(m.damping_ratio - z) < tol, (n, m.damping_ratio, z)
        assert abs(m.frequency_hz - f) < 0.005 * f
        assert mac(np.array(m.shape), np.array(shape)) > 0.99


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw,words", [
    (dict(max_order=130), "max_order = 130: must be <= channels x (block_rows - 1) = 3 x 39 = 117"),
    (dict(block_rows=10, max_order=40), "max_order = 40: must be <= channels x (block_rows - 1)"),
    (dict(block_rows=0), "block_rows = 0: must be an integer >= 1"),
    (dict(decimation=2.5), "decimation = 2.5: must be an integer >= 1"),
    (dict(min_order=10, max_order=8), "max_order = 8: must be an integer >= 10"),
    (dict(mac_min=1.5), "mac_min = 1.5: must be a number > 0 and < 1"),
    (dict(band_hz=(30.0, 10.0)), "band_hz = [30.0, 10.0]: must be [low, high]"),
])
def test_bad_settings(kw, words):
    y = np.random.default_rng(0).standard_normal((5000, 3))
    with pytest.raises(ParameterError) as e:
        ssi.ssi_cov(y, 100.0, decimation=kw.pop("decimation", 1), **kw)
    assert words in str(e.value)


def test_record_too_short_for_the_lags():
    y = np.random.default_rng(0).standard_normal((3000, 3))       # 600 samples after decimation
    with pytest.raises(ParameterError, match=r"block_rows = 40: needs correlations up to lag 2 x block_rows - 1 = 79"
                                             r".*600 samples at 100 Hz after decimation by 5.*must be <= 30"):
        ssi.ssi_cov(y, 500.0)
    with pytest.raises(ParameterError, match=r"y\[0, 0\] = nan: must be finite"):
        ssi.ssi_cov(np.full((100, 2), np.nan), 100.0)
