"""Identification side (Sections 3.1-3.2): noise, FDD, automatic detection, vehicle exclusion,
paper comparison and the ``identify`` command.  Synthetic records with known modes."""
import argparse
import json
import math

import numpy as np
import pytest
import scipy.signal
from scipy.stats import chi2

from vbi import identify as ident
from vbi import parameters
from vbi.errors import InputFileError, ParameterError, VbiError
from vbi.record import Record

FS = 50.0
X_SENSORS = [7.5, 15.0, 22.5]
# (frequency Hz, damping ratio, rms amplitude, shape): a closely spaced pair with orthogonal
# shapes at 6.0/6.6 Hz and a mode at 9 Hz far below the noise floor
MODES = [(2.0, 0.01, 1.0, [0.71, 1.0, 0.71]),
         (6.0, 0.01, 0.5, [1.0, 0.0, -1.0]),
         (6.6, 0.01, 0.5, [0.5, 1.0, 0.5]),
         (12.0, 0.01, 0.3, [0.71, -1.0, 0.71])]
WEAK = (9.0, 0.01, 0.002, [1.0, 1.0, 1.0])


def resonator(f0, zeta, fs, n, rng):
    """White noise through a 2nd-order digital resonator (poles of a damped oscillator)."""
    w = 2 * math.pi * f0
    r = math.exp(-zeta * w / fs)
    th = w * math.sqrt(1 - zeta * zeta) / fs
    q = scipy.signal.lfilter([1.0], [1.0, -2 * r * math.cos(th), r * r], rng.standard_normal(n))
    return q / q.std()


def modal_record(modes, fs=FS, duration_s=600.0, seed=1):
    rng = np.random.default_rng(seed)
    n = int(duration_s * fs)
    x = np.zeros((n, len(modes[0][3])))
    for f0, z, amp, shape in modes:
        x += amp * np.outer(resonator(f0, z, fs, n, rng), shape)
    return x


@pytest.fixture(scope="module")
def settings():
    return ident.load_settings().replace(resolution_hz=0.05)


@pytest.fixture(scope="module")
def paper_results():
    return ident.load_paper_results()


@pytest.fixture(scope="module")
def clean():
    return modal_record(MODES + [WEAK])


# --------------------------------------------------------------------------- settings / data files
def test_settings_file_is_the_documented_default():
    st = ident.load_settings()
    assert st.resolution_hz == 0.06 and st.window == "hann" and st.overlap == 0.5
    assert st.noise_levels == (0.0, 0.1, 0.2, 0.3) and st.noise_definition == "std"
    assert ident.segment_length(500.0, st.resolution_hz) == 8333   # Section 3.1 at dt = 0.002 s


def test_settings_reject_unknown_key_and_bad_values(tmp_path):
    text = ident.default_settings_path().read_text()
    bad = tmp_path / "s.yaml"
    bad.write_text(text.replace("overlap: 0.5", "overlap: 0.5\n  overlapp: 1"))
    with pytest.raises(ParameterError, match="fdd.overlapp: unknown key"):
        ident.load_settings(bad)
    bad.write_text(text.replace("false_alarm_probability: 0.01", "false_alarm_probability: 2"))
    with pytest.raises(ParameterError, match="detection.false_alarm_probability = 2"):
        ident.load_settings(bad)
    with pytest.raises(ParameterError, match="cannot read"):
        ident.load_settings(tmp_path / "missing.yaml")


def test_paper_results_transcribe_tables_2_6_7(paper_results):
    t2, t6, t7 = paper_results["table2"], paper_results["table6"], paper_results["table7"]
    assert t2["frequencies_hz"] == {"I": 3.90, "II": 14.95, "III": 31.61}
    assert t6["noise_levels"] == t7["noise_levels"] == [0.0, 0.1, 0.2, 0.3]
    assert t6["modes"]["III"]["identified_hz"][3] is None and t6["modes"]["III"]["detected"][3] is False
    assert t7["modes"]["III"]["identified"][3] is None
    for mode, d in t6["modes"].items():
        assert d["theoretical_hz"] == t2["frequencies_hz"][mode]
        assert [v is not None for v in d["identified_hz"]] == d["detected"] == t7["modes"][mode]["detected"]
        assert all(len(s) == 3 for s in t7["modes"][mode]["identified"] if s is not None)


# --------------------------------------------------------------------------- noise
def test_noise_is_reproducible_and_seeded_per_level(clean):
    a = ident.add_noise(clean, 0.2, seed=7)
    b = ident.add_noise(clean, 0.2, seed=7)
    assert np.array_equal(a, b)                                   # same seed: identical bits
    assert not np.allclose(a, ident.add_noise(clean, 0.2, seed=8))
    # the stream depends on the level itself, so 0.1 is not a scaled copy of 0.2
    n1 = ident.add_noise(clean, 0.1, seed=7) - clean
    n2 = a - clean
    assert abs(np.corrcoef(n1[:, 0], n2[:, 0])[0, 1]) < 0.05
    assert np.array_equal(ident.add_noise(clean, 0.0, seed=7), clean)
    # independent of the traffic/roughness streams of the same seed
    # (vbi.simulation spawns SeedSequence(seed) into the traffic and roughness streams)
    g = ident.noise_generator(7, 0.2).standard_normal(5)
    for ss in np.random.SeedSequence(7).spawn(2) + [np.random.SeedSequence(7)]:
        assert not np.allclose(g, np.random.default_rng(ss).standard_normal(5))


@pytest.mark.parametrize("definition", ["std", "rms", "peak", "common"])
def test_noise_level_definition(definition):
    rng = np.random.default_rng(3)
    n = 200_000
    x = np.column_stack([rng.standard_normal(n) * 2.0 + 1.5, np.sin(np.arange(n) * 0.01) * 0.3,
                         rng.standard_normal(n) * 0.01])
    p = 0.3
    e = ident.add_noise(x, p, seed=11, definition=definition) - x
    ref = {"std": x.std(axis=0), "rms": np.sqrt((x ** 2).mean(axis=0)), "peak": np.abs(x).max(axis=0),
           "common": np.full(3, np.sqrt(np.mean(x.std(axis=0) ** 2)))}[definition]
    ratio = e.std(axis=0) / ref
    # sampling error of a standard deviation from n samples: 1/sqrt(2n)
    np.testing.assert_allclose(ratio, p, rtol=4 / math.sqrt(2 * n))
    assert abs(e.mean()) < 4 * e.std() / math.sqrt(n)
    # channels get independent noise
    assert abs(np.corrcoef(e[:, 0], e[:, 2])[0, 1]) < 4 / math.sqrt(n)
    if definition == "std":   # the book's definition differs from rms when the mean is nonzero
        assert ref[0] < np.sqrt((x[:, 0] ** 2).mean()) * 0.9


def test_common_noise_has_equal_sigma_and_the_total_power_of_std(tmp_path):
    rng = np.random.default_rng(4)
    n = 200_000
    # channels of very different level, one with a nonzero mean (which common ignores, as std does)
    x = np.column_stack([rng.standard_normal(n) * 3.0, rng.standard_normal(n) * 0.5 + 7.0,
                         np.sin(np.arange(n) * 0.003) * 0.2])
    p = 0.2
    sig = ident.noise_sigma(x, p, "common")
    assert sig.shape == (3,) and np.all(sig == sig[0])                  # one sigma for every channel
    # p times the RMS over channels of the channel standard deviations ...
    assert sig[0] == pytest.approx(p * math.sqrt(np.mean(x.std(axis=0) ** 2)), rel=1e-12)
    # ... so the total noise power equals that of the per-channel std definition
    assert np.sum(sig ** 2) == pytest.approx(np.sum(ident.noise_sigma(x, p, "std") ** 2), rel=1e-12)
    e = ident.add_noise(x, p, seed=5, definition="common") - x
    np.testing.assert_allclose(e.std(axis=0), sig, rtol=4 / math.sqrt(2 * n))   # level within sampling error
    assert abs(np.corrcoef(e[:, 0], e[:, 1])[0, 1]) < 4 / math.sqrt(n)          # independent channels
    # seeded: reproducible bit for bit, another seed differs; the stream is the level's, so
    # common and std scale the same standard-normal draws
    assert np.array_equal(ident.add_noise(x, p, seed=5, definition="common"), x + e)
    assert not np.allclose(ident.add_noise(x, p, seed=6, definition="common") - x, e)
    e_std = ident.add_noise(x, p, seed=5, definition="std") - x
    np.testing.assert_allclose(e / sig, e_std / ident.noise_sigma(x, p, "std"), rtol=1e-9, atol=1e-9)
    # selectable from the settings file
    text = ident.default_settings_path().read_text().replace("definition: std", "definition: common")
    (tmp_path / "s.yaml").write_text(text)
    assert ident.load_settings(tmp_path / "s.yaml").noise_definition == "common"
    with pytest.raises(ParameterError, match="must be one of std, rms, peak, common"):
        ident.noise_sigma(x, p, "equal")


# --------------------------------------------------------------------------- FDD
@pytest.mark.parametrize("detrend", ["constant", "none"])
def test_psd_matrix_equals_scipy_csd(detrend):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((5003, 3)) + [0.5, -1.0, 2.0]
    x[:, 1] += 0.5 * x[:, 0]
    f, G = ident.psd_matrix(x, 100.0, resolution_hz=0.7, detrend=detrend)
    nper = ident.segment_length(100.0, 0.7)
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
    r = ident.fdd(x, FS, resolution_hz=0.25)
    assert r.nperseg == 200 and r.n_segments == 1 + (60_000 - 200) // 100
    assert np.all(np.diff(r.singular_values, axis=1) <= 1e-15)          # descending at every line
    np.testing.assert_allclose(np.linalg.norm(r.first_vector, axis=1), 1.0)
    # Hann, 50 %: rho_1 = 1/6, so nu = 2K / (1 + 2 (1 - 1/K) / 36)
    K = r.n_segments
    assert r.dof == pytest.approx(2 * K / (1 + 2 * (1 - 1 / K) / 36), rel=1e-12)
    # ... which is the scatter of a single-channel Welch estimate of white noise
    ratios = []
    for seed in range(6):
        one = ident.fdd(np.random.default_rng(seed).standard_normal(100_000), FS, resolution_hz=0.05)
        p = one.s1[5:-5]
        ratios.append(p.var() / p.mean() ** 2 / (2 / one.dof))
    assert np.mean(ratios) == pytest.approx(1.0, abs=0.12)
    assert ident.coherence_lag(scipy.signal.get_window("hann", 200)) == 3


# --------------------------------------------------------------------------- shapes
def test_sign_and_normalisation_follow_table7(paper_results):
    t7 = paper_results["table7"]
    rng = np.random.default_rng(5)
    for mode, d in t7["modes"].items():
        for shape in [d["theoretical"]] + [s for s in d["identified"] if s is not None]:
            phi = np.array(shape, float)
            u = phi * (-2.7) * np.exp(1j * rng.uniform(0, 2 * np.pi))       # arbitrary complex scale
            out = ident.normalise_shape(u, t7["positions_m"])
            np.testing.assert_allclose(out, phi / np.abs(phi).max(), atol=1e-12)
            assert np.abs(out).max() == pytest.approx(1.0)
    # near-tie of mode II: the sign does not flip when |first| overtakes |last|
    out = ident.normalise_shape(np.array([1.0, -0.03, -0.96]), X_SENSORS)
    np.testing.assert_allclose(out, [-1.0, 0.03, 0.96])
    # a degraded mode III keeps the sign of its outer sensors
    np.testing.assert_allclose(ident.normalise_shape(np.array([-0.44, 1.0, -0.38]), X_SENSORS), [0.44, -1.0, 0.38])
    # the bare beam at the quarter points reproduces Table 7's theoretical column
    ref = ident.reference_modes(parameters.paper().bridge, X_SENSORS, 3)
    for k, mode in enumerate(("I", "II", "III")):
        np.testing.assert_allclose(np.round(ref.shapes[k], 2), t7["modes"][mode]["theoretical"], atol=1e-12)
    np.testing.assert_allclose(ref.frequencies_hz, [3.90, 14.95, 31.61], atol=0.005)


def test_mac():
    a = np.array([1.0, 2.0, 3.0])
    assert ident.mac(a, -5j * a) == pytest.approx(1.0)
    assert ident.mac([1.0, 0.0, -1.0], [0.5, 1.0, 0.5]) == pytest.approx(0.0)
    assert ident.mac(np.zeros(3), a) == 0.0


# --------------------------------------------------------------------------- detection
@pytest.mark.parametrize("level", [0.0, 0.1, 0.3])
def test_known_modes_are_detected(clean, settings, level):
    x = ident.add_noise(clean, level, seed=21)
    res = ident.identify(x, FS, X_SENSORS, settings=settings, noise_level=level)
    df = res.resolution_hz
    got = res.peaks
    assert len(got) == len(MODES), [(p.frequency_hz, p.prominence_ratio) for p in got]
    for (f0, _, _, shape), p in zip(MODES, got):
        assert abs(p.frequency_hz - f0) <= df + 1e-9                                 # within one line
        assert ident.mac(np.array(p.shape), np.array(shape)) > 0.99
        assert p.prominence_ratio > res.prominence_threshold and p.coherence_mac > res.coherence_threshold
    # the closely spaced pair is resolved into two peaks with orthogonal shapes
    assert ident.mac(np.array(got[1].shape), np.array(got[2].shape)) < 0.05
    # the weak mode is reported as not detected, with the figures that say why
    near = [c for c in res.candidates if abs(c.frequency_hz - WEAK[0]) < 0.5]
    assert near and all(c.status in ("not_prominent", "not_coherent") for c in near)
    # thresholds are those of the stated rule
    a = res.false_alarm_probability / res.n_lines_tested
    assert res.prominence_threshold == pytest.approx(chi2.isf(a, res.dof) / chi2.median(res.dof))
    assert res.coherence_threshold == pytest.approx(1 - a ** (1 / 4))


def test_mode_buried_in_noise_is_undetected(settings):
    x = modal_record([MODES[0], (12.0, 0.01, 0.01, [0.71, -1.0, 0.71])], seed=4)
    x = ident.add_noise(x, 0.3, seed=4)
    res = ident.identify(x, FS, X_SENSORS, settings=settings)
    assert [round(p.frequency_hz, 2) for p in res.peaks] == [2.0]
    ref = ident.ReferenceModes(("I", "III"), (2.0, 12.0), ((0.71, 1.0, 0.71), (0.71, -1.0, 0.71)),
                               tuple(X_SENSORS))
    rows = ident.mode_rows(res, ref)
    assert [(r.mode, r.status) for r in rows] == [("I", "detected"), ("III", "undetected")]
    assert rows[1].frequency_hz is None and rows[1].shape is None
    assert rows[1].candidate_hz is not None
    assert (rows[1].prominence_ratio <= rows[1].prominence_threshold
            or rows[1].coherence_mac <= rows[1].coherence_threshold)


def test_pure_noise_gives_false_alarms_at_most_at_the_stated_rate(settings):
    # alpha = 0.01 per record and per test; 40 records of each kind -> 0.4 expected at most
    st = settings.replace(resolution_hz=0.1)
    n_det = 0
    for s in range(40):
        x = np.random.default_rng(100 + s).standard_normal((20_000, 3)) * [1.0, 2.0, 0.5]
        n_det += len(ident.identify(x, FS, settings=st).peaks)
        y = np.random.default_rng(500 + s).standard_normal(20_000)
        n_det += len(ident.identify(y, FS, settings=st).peaks)       # one channel: prominence test only
    assert n_det <= 3                                                 # P(Poisson(0.8) > 3) < 1 %


def test_null_distribution_of_mac_between_random_vectors():
    # P(MAC > t) = (1 - t)^(m - 1) for independent uniform unit vectors in C^m (basis of test (c))
    rng = np.random.default_rng(9)
    m = 3
    a = rng.standard_normal((200_000, m)) + 1j * rng.standard_normal((200_000, m))
    b = rng.standard_normal((200_000, m)) + 1j * rng.standard_normal((200_000, m))
    v = ident.mac(a, b)
    for t in (0.3, 0.6, 0.9):
        assert np.mean(v > t) == pytest.approx((1 - t) ** (m - 1), abs=0.005)


def test_one_mode_gives_one_peak(settings):
    # a broad mode (damping 4 %): its noisy top has several local maxima, reported as one peak
    x = modal_record([(10.0, 0.04, 1.0, [0.71, 1.0, 0.71])], seed=12)
    res = ident.identify(ident.add_noise(x, 0.1, seed=3), FS, X_SENSORS, settings=settings)
    assert len(res.peaks) == 1 and abs(res.peaks[0].frequency_hz - 10.0) < 0.2
    merged = [c for c in res.candidates if c.status == "merged"]
    assert all(c.merged_into_hz == res.peaks[0].frequency_hz for c in merged)


# --------------------------------------------------------------------------- vehicle
def _vehicle():
    return parameters.paper().instrumented


def test_vehicle_band_comes_from_the_parked_vehicle_model(settings):
    v = _vehicle()
    vb = ident.characterise_vehicle(v, FS, 600.0, seed=3, settings=settings)
    fn = math.sqrt(v.stiffness_n_m / v.body_mass_kg) / (2 * math.pi)
    zeta = v.damping_n_s_m / (2 * math.sqrt(v.stiffness_n_m * v.body_mass_kg))
    assert vb.model_frequency_hz == pytest.approx(fn) and vb.model_damping_ratio == pytest.approx(zeta)
    # half-power band of the exact base-excitation transmissibility |T|^2
    f = np.linspace(0.01, 3.0, 30_000)
    w = 2 * np.pi * f
    k, m, c = v.stiffness_n_m, v.body_mass_kg, v.damping_n_s_m
    T2 = (k ** 2 + (c * w) ** 2) / ((k - m * w ** 2) ** 2 + (c * w) ** 2)
    above = f[T2 >= T2.max() / 2]
    df = vb.identification.resolution_hz
    assert abs(vb.frequency_hz - f[np.argmax(T2)]) <= 2 * df
    assert abs(vb.band_hz[0] - above[0]) <= 2 * df and abs(vb.band_hz[1] - above[-1]) <= 2 * df
    assert vb.band_hz[0] < fn < vb.band_hz[1]
    # a stiffer vehicle moves the band: nothing is hard-coded
    stiff = ident.characterise_vehicle(parameters.override(parameters.paper(), instrumented__stiffness_n_m=80e3)
                                       .instrumented, FS, 600.0, seed=3, settings=settings)
    assert stiff.frequency_hz == pytest.approx(2 * vb.frequency_hz, rel=0.15)
    # reproducible
    a = ident.parked_vehicle_response(v, FS, 10.0, seed=3)
    assert np.array_equal(a, ident.parked_vehicle_response(v, FS, 10.0, seed=3))
    assert not np.array_equal(a, ident.parked_vehicle_response(v, FS, 10.0, seed=4))


def _exact_half_power(v):
    """Peak and half-power band of the base-excitation transmissibility |T|^2 of the sprung mass."""
    f = np.linspace(0.001, 3.0, 300_000)
    w = 2 * np.pi * f
    k, m, c = v.stiffness_n_m, v.body_mass_kg, v.damping_n_s_m
    T2 = (k ** 2 + (c * w) ** 2) / ((k - m * w ** 2) ** 2 + (c * w) ** 2)
    above = f[T2 >= T2.max() / 2]
    return f[np.argmax(T2)], above[0], above[-1]


@pytest.mark.parametrize("seed", [2021, 3])
def test_vehicle_band_at_any_resolution(seed):
    # the book's rest test (500 Hz, as long as the 1413-s record).  The broad (zeta ~ 0.27)
    # vehicle peak used to fill the detection rule's floor window at fine resolutions: with
    # seed 3 at 0.02 Hz "no peak passes".  The rest test now reads the band off the spectrum.
    v = _vehicle()
    fs = 500.0
    fn = math.sqrt(v.stiffness_n_m / v.body_mass_kg) / (2 * math.pi)               # 0.581 Hz
    f_pk, lo_x, hi_x = _exact_half_power(v)
    base = ident.load_settings()
    bands = {}
    for res in (0.02, 0.06, 0.12):
        vb = ident.characterise_vehicle(v, fs, 1413.0, seed=seed, settings=base.replace(resolution_hz=res))
        lo, hi = vb.band_hz
        assert lo < fn < hi and lo < f_pk < hi, (res, vb.band_hz)
        assert lo <= vb.frequency_hz <= hi
        # a sensible width: the exact half-power width, narrowed by the scatter of few averages
        # at fine resolutions and widened by the window's leakage at coarse ones
        assert 0.6 < (hi - lo) / (hi_x - lo_x) < 1.7, (res, vb.band_hz)
        assert vb.prominence_ratio > 100                            # far above the high-frequency floor
        bands[res] = vb
    assert bands[0.02].averaged_lines > 1 and bands[0.06].averaged_lines == bands[0.12].averaged_lines == 1
    # at the paper's 0.06 Hz nothing is averaged and the band is the former one: the half-power
    # band of the raw spectrum around its maximum, walking out while s1 stays above half
    vb = bands[0.06]
    r = vb.identification.fdd
    f, s = r.frequency_hz, r.s1
    k = 1 + int(np.argmax(s[1:]))
    i, j = k, k
    while s[i - 1] > s[k] / 2:
        i -= 1
    while s[j + 1] > s[k] / 2:
        j += 1
    lo_old = f[i - 1] + (s[k] / 2 - s[i - 1]) / (s[i] - s[i - 1]) * (f[i] - f[i - 1])
    hi_old = f[j] + (s[j] - s[k] / 2) / (s[j] - s[j + 1]) * (f[j + 1] - f[j])
    assert vb.frequency_hz == f[k]
    np.testing.assert_allclose(vb.band_hz, (lo_old, hi_old), rtol=1e-12)


def test_vehicle_band_rejects_unusable_rest_tests():
    v = _vehicle()
    base = ident.load_settings()
    # a record without a response peak (white noise) does not stand above its own floor
    noise = np.random.default_rng(8).standard_normal(int(600 * FS))
    with pytest.raises(ParameterError, match="high-frequency floor.*cannot characterise the vehicle"):
        ident.vehicle_band(noise, FS, settings=base)
    # too coarse a resolution does not resolve the peak from 0 Hz: the message names the fix
    with pytest.raises(ParameterError, match=r"fdd.resolution_hz = 0.25: .*at most 0.1\d* Hz"):
        ident.characterise_vehicle(v, FS, 600.0, seed=1, settings=base.replace(resolution_hz=0.25))
    with pytest.raises(ParameterError, match="constant record"):
        ident.vehicle_band(np.full(30_000, 3.7), FS, settings=base)
    with pytest.raises(ParameterError, match="has 2 channels"):
        ident.vehicle_band(np.zeros((30_000, 2)), FS, settings=base)


def test_vehicle_mode_is_excluded(clean, settings):
    v = _vehicle()
    n = clean.shape[0]
    car = ident.parked_vehicle_response(v, FS, n / FS, seed=99)
    car = 3.0 * car / car.std()
    x = clean + np.outer(car, [0.9, 1.0, 1.1])                     # strong, broad, coherent 0.55 Hz
    vb = ident.characterise_vehicle(v, FS, n / FS, seed=1, settings=settings)
    res = ident.identify(x, FS, X_SENSORS, settings=settings, exclusion_bands_hz=[vb.band_hz])
    assert len(res.vehicle_peaks) == 1
    fv = res.vehicle_peaks[0].frequency_hz
    assert vb.band_hz[0] <= fv <= vb.band_hz[1]
    assert all(abs(p.frequency_hz - fv) > 0.5 for p in res.peaks)
    assert len(res.peaks) == len(MODES)
    # without the band the same peak would count as a bridge mode
    plain = ident.identify(x, FS, X_SENSORS, settings=settings)
    assert any(abs(p.frequency_hz - fv) < 1e-9 for p in plain.peaks)


# --------------------------------------------------------------------------- tables, matching, paper
def test_match_modes_nearest_within_tolerance():
    assert ident.match_modes([3.9, 14.88, 20.0], [3.896, 14.95, 31.61]) == [0, 1, None]
    assert ident.match_modes([3.80, 3.95], [3.9]) == [1]
    assert ident.match_modes([4.5], [3.9], relative_tolerance=0.05) == [None]


def test_compare_with_paper_own_numbers_and_one_perturbed_cell(paper_results):
    rows = ident.paper_rows(paper_results)
    cells = ident.compare_with_paper(rows, paper_results)
    assert len(cells) == 3 * 5 + 3 * 3 * 5                       # Table 6: 3 x (theory + 4); Table 7: 9 x 5
    assert all(c["within_tolerance"] for c in cells)
    assert all(c["difference"] in (0.0, None) for c in cells)
    assert all(c["status_agrees"] for c in cells)
    assert cells[0]["tolerance"] == pytest.approx(0.125)         # 2 x 0.06 Hz + paper's rounding 0.005
    # perturb one Table 7 cell beyond the tolerance
    bad = [dict(r) for r in rows]
    k = next(i for i, r in enumerate(bad) if r["mode"] == "II" and r["noise_level"] == 0.2)
    bad[k]["s1"] = bad[k]["s1"] + 0.05
    flagged = [c for c in ident.compare_with_paper(bad, paper_results) if not c["within_tolerance"]]
    assert [(c["table"], c["mode"], c["noise_level"], c["position_m"]) for c in flagged] == [("7", "II", 0.2, 7.5)]
    assert flagged[0]["difference"] == pytest.approx(0.05)
    # our mode III detected at 30 % where the paper has it undetected: status disagreement
    bad = [dict(r) for r in rows]
    k = next(i for i, r in enumerate(bad) if r["mode"] == "III" and r["noise_level"] == 0.3)
    bad[k].update(status="detected", frequency_hz=31.14, s1=0.7, s2=-1.0, s3=0.7)
    flagged = [c for c in ident.compare_with_paper(bad, paper_results) if not c["within_tolerance"]]
    assert {(c["table"], c["mode"], c["noise_level"]) for c in flagged} == {("6", "III", 0.3), ("7", "III", 0.3)}
    assert all(c["status_agrees"] is False and c["paper_detected"] is False for c in flagged)


def test_table_csv_json_and_comparison(clean, settings, tmp_path, paper_results):
    ref = ident.ReferenceModes(("I", "II", "III"), (2.0, 6.0, 12.0),
                               tuple(tuple(m[3]) for m in (MODES[0], MODES[1], MODES[3])), tuple(X_SENSORS))
    table = ident.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0, 0.2], seed=5, settings=settings,
                                  reference=ref)
    assert [(r.noise_level, r.mode, r.status) for r in table.rows if r.mode != "unmatched"] == [
        (0.0, "I", "detected"), (0.0, "II", "detected"), (0.0, "III", "detected"),
        (0.2, "I", "detected"), (0.2, "II", "detected"), (0.2, "III", "detected")]
    assert [r.frequency_hz for r in table.rows if r.mode == "unmatched"] == pytest.approx([6.6, 6.6])
    assert all(r.mac_theory > 0.99 for r in table.rows if r.status == "detected" and r.mode != "unmatched")
    path = table.to_csv(tmp_path / "t.csv")
    back = ident.read_table_csv(path)
    assert len(back) == len(table.rows)
    assert back[0]["frequency_hz"] == table.rows[0].frequency_hz and back[0]["mode"] == "I"
    assert set(back[0]) >= {"noise_level", "mode", "frequency_hz", "status", "s1", "s2", "s3", "mac_theory"}
    d = json.loads(table.to_json())
    assert d["identifications"][1]["thresholds"]["prominence_ratio"] == table.identifications[1].prominence_threshold
    # the comparison runs on a table read back from CSV as on the object
    a = ident.compare_with_paper(table, paper_results)
    b = ident.compare_with_paper(back, paper_results, sensor_x_m=X_SENSORS, freq_tol_hz=2 * table.resolution_hz)
    assert a == b
    # levels the paper has and the table lacks are reported as missing, not as agreement
    miss = [c for c in a if c["noise_level"] == 0.1]
    assert miss and all(c["ours"] is None and c["ours_detected"] is None and not c["within_tolerance"] for c in miss)


# --------------------------------------------------------------------------- bad input
def test_bad_inputs_raise_clear_errors(clean, settings):
    x = clean[:5000].copy()
    x[123, 2] = np.nan
    with pytest.raises(ParameterError, match="sample 123 of channel 2 is NaN"):
        ident.identify(x, FS, X_SENSORS, settings=settings)
    x[123, 2] = np.inf
    with pytest.raises(ParameterError, match="is inf"):
        ident.fdd(x, FS)
    with pytest.raises(ParameterError, match=r"only 500 samples .* finest resolution this record allows is 0.1 Hz"):
        ident.identify(clean[:500], FS, X_SENSORS, settings=settings)
    with pytest.raises(ParameterError, match="resolution_hz = 0.001"):
        ident.fdd(clean, FS, resolution_hz=0.001)
    with pytest.raises(ParameterError, match="2 positions for 3 channels"):
        ident.identify(clean, FS, [7.5, 15.0], settings=settings)
    with pytest.raises(ParameterError, match=r"noise level = -0.1: must be a number >= 0"):
        ident.add_noise(clean, -0.1, seed=1)
    with pytest.raises(ParameterError, match=r"noise levels\[1\] = -0.2"):
        ident.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0, -0.2], seed=1, settings=settings)
    with pytest.raises(ParameterError, match="noise definition = 'snr'"):
        ident.add_noise(clean, 0.1, seed=1, definition="snr")
    with pytest.raises(ParameterError, match="fs_hz = 0"):
        ident.fdd(clean, 0)
    with pytest.raises(ParameterError, match="seed"):
        ident.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.1], settings=settings)


# --------------------------------------------------------------------------- CLI
def _synthetic_record(path, duration_s=300.0, fs=100.0, seed=3):
    """A record shaped like RUN.npz: the paper's three bridge modes at the quarter points and the
    parked vehicles' response, at a low sampling rate to stay fast."""
    params = parameters.paper(roughness__iso_class="A")
    ref = ident.reference_modes(params.bridge, X_SENSORS, 3)
    modes = [(f, 0.01, a, s) for f, a, s in zip(ref.frequencies_hz, (1.0, 0.5, 0.3), ref.shapes)]
    x = modal_record(modes, fs=fs, duration_s=duration_s, seed=seed)
    car = ident.parked_vehicle_response(params.instrumented, fs, duration_s, seed=seed + 1)
    x += np.outer(2.0 * car / car.std(), [1.0, 1.0, 1.0])
    rec = Record(fs=fs, vehicle_acc=x, sensor_x=np.array(X_SENSORS), bridge_acc=x.copy(),
                 bridge_disp=np.zeros_like(x), bridge_x=np.array(X_SENSORS), seed=seed,
                 params=parameters.to_json(params), version="test")
    return rec.save(path)


def _args(argv):
    p = argparse.ArgumentParser()
    ident.add_arguments(p)
    return p.parse_args(argv)


def test_cli_prints_tables_and_writes_csv(tmp_path, capsys, paper_results):
    run = _synthetic_record(tmp_path / "run.npz")
    out = tmp_path / "table.csv"
    assert ident.main(_args([str(run), "--noise", "0", "0.3", "--out", str(out)])) == 0
    text = capsys.readouterr().out
    assert "Table 6" in text and "Table 7" in text and "Parked vehicle" in text
    rows = ident.read_table_csv(out)
    modes = {(r["noise_level"], r["mode"]): r for r in rows}
    for lvl in (0.0, 0.3):
        for mode in ("I", "II", "III"):
            r = modes[(lvl, mode)]
            # within two lines or the half-power half-width zeta f of the (1 %-damped) mode
            tol = max(2 * 0.06, 0.01 * r["reference_hz"]) + 1e-9
            assert r["status"] == "detected" and abs(r["frequency_hz"] - r["reference_hz"]) <= tol
        assert not any(r["mode"] == "unmatched" for r in rows)           # vehicle peak excluded
        assert modes[(lvl, "vehicle")]["status"] == "vehicle"
    # the Table 6 line of mode I shows ours | paper
    line = next(l for l in text.splitlines() if l.startswith("I "))
    assert "3.90 |  3.90" in line


def test_cli_bad_input_exit_2_and_nothing_written(tmp_path, capsys):
    from vbi import cli
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    out = tmp_path / "t.csv"
    with pytest.raises(InputFileError, match="bad.npz"):
        ident.main(_args([str(bad)]))
    assert cli.main(["identify", str(bad), "--out", str(out)]) == 2
    assert "vbi: error:" in capsys.readouterr().err and not out.exists()
    run = _synthetic_record(tmp_path / "run.npz", duration_s=60.0)
    with pytest.raises(ParameterError, match="--noise"):
        ident.main(_args([str(run), "--noise", "-0.1"]))
    # a record too short for the 0.06 Hz resolution
    short = Record.load(run)
    short = Record(fs=short.fs, vehicle_acc=short.vehicle_acc[:1000], sensor_x=short.sensor_x,
                   bridge_acc=short.bridge_acc[:1000], bridge_disp=short.bridge_disp[:1000],
                   bridge_x=short.bridge_x, seed=1, params=short.params, version="t").save(tmp_path / "short.npz")
    assert cli.main(["identify", str(short), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "short.npz" in err and "finest resolution" in err and not out.exists()
    # NaN in the file
    r = Record.load(run)
    r.vehicle_acc[10, 1] = np.nan
    nan = r.save(tmp_path / "nan.npz")
    with pytest.raises(InputFileError, match=r"nan.npz: vehicle_acc sample 10 of channel 1 is NaN"):
        ident.main(_args([str(nan)]))
    assert isinstance(InputFileError("x"), VbiError)
