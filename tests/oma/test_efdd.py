"""EFDD (vbi.oma.efdd): the lag window, an exact SDOF spectrum, synthetic records with known
modes (with and without the window correction), the paper's record, and bad input."""
import math

import numpy as np
import pytest
import scipy.signal
from known_modes import MODES, SENSOR_X

from vbi.errors import ParameterError
from vbi.oma.fdd import fdd, mac
from vbi.oma import decrement, efdd


# --------------------------------------------------------------------------- the pieces
def test_lag_window_is_the_window_autocorrelation():
    w = scipy.signal.get_window("hann", 101)
    direct = np.correlate(w, w, "full")[100:] / np.sum(w * w)
    assert np.allclose(decrement.lag_window("hann", 101), direct, atol=1e-12)
    assert np.allclose(decrement.lag_window(np.ones(8)), 1 - np.arange(8) / 8)   # boxcar: triangle


def test_wrap_around_limit_of_the_hann_window():
    rw = decrement.lag_window("hann", 10_000)
    k = decrement.max_lag(rw)
    assert 0.243 < k / 10_000 < 0.245
    assert rw[10_000 - k] <= 0.01 * rw[k] and rw[10_000 - k - 1] > 0.01 * rw[k + 1]


def test_decay_fit_of_an_exact_damped_cosine():
    fs, f0, z0 = 100.0, 3.9, 0.01
    t = np.arange(2000) / fs
    wd = 2 * math.pi * f0 * math.sqrt(1 - z0 * z0)
    r = np.exp(-z0 * 2 * math.pi * f0 * t) * np.cos(wd * t)
    fit = decrement.decay_fit(r, fs)
    assert fit["status"] == "ok" and fit["n_extrema"] == 48     # |r| from 0.9 to 0.2: 48 half cycles
    assert abs(fit["damping_ratio"] - z0) < 1e-5 and abs(fit["frequency_hz"] - f0) < 1e-4
    assert decrement.decay_fit(r[:300], fs)["status"] == "lag_limit"
    short = decrement.decay_fit(r[:60], fs)
    assert short["status"] == "too_few_extrema" and math.isnan(short["damping_ratio"])


def test_exact_sdof_spectrum_gives_its_damping():
    # The exact auto-spectrum of a white-noise-driven SDOF (displacement), sampled at 0.01 Hz:
    # no estimation noise, no window (correct_window=False); only the bell truncation at 1 %.
    fs, n = 100.0, 10_000
    f = np.fft.rfftfreq(n, 1 / fs)
    u1 = np.tile([0.71, 1.0, 0.71], (len(f), 1)).astype(complex)
    for f0, z0, _, _ in MODES:
        w0, w = 2 * math.pi * f0, 2 * math.pi * f
        s1 = 1.0 / ((w0 ** 2 - w ** 2) ** 2 + (2 * z0 * w0 * w) ** 2)
        m = efdd.efdd_mode(f, s1, u1, int(np.argmax(s1)), nperseg=n, correct_window=False)
        assert m.status == "ok" and m.n_extrema >= 40
        assert abs(m.damping_ratio - z0) < 0.0002, (f0, m.damping_ratio)
        assert abs(m.frequency_hz - f0) < 0.001 * f0, (f0, m.frequency_hz)


def test_bell_stops_at_the_mac_bound_and_at_the_level_bound():
    s1 = np.array([9.0, 1.0, 2.0, 5.0, 10.0, 5.0, 2.0, 0.05, 3.0])
    u1 = np.tile([1.0, 0.0], (9, 1)).astype(complex)
    u1[2] = [0.0, 1.0]                                # line 2: orthogonal shape
    assert efdd.sdof_bell(s1, u1, 4, mac_threshold=0.8, min_level=0.001) == (3, 8)
    assert efdd.sdof_bell(s1, u1, 4, mac_threshold=0.8, min_level=0.01) == (3, 6)   # 0.05 < 0.1
    assert efdd.sdof_bell(s1, u1, 4, mac_threshold=0.8, min_level=0.3) == (3, 5)
    assert efdd.sdof_bell(s1, u1, 4, mac_threshold=0.0, min_level=0.001) == (1, 8)  # never line 0


# --------------------------------------------------------------------------- synthetic records
def test_known_modes_on_long_records(long_records):
    # 5600 s at 100 Hz, 0.02 Hz: one record's mode I damping std is ~0.06 pp, so each record is held
    # to 0.2 pp (3 sigma) and the mean of the four (std 0.032 pp) to 0.1 pp.
    zeta = []
    for x in long_records:
        r = efdd.efdd(x, 100.0, [m[0] for m in MODES], sensor_x_m=SENSOR_X)
        for (f0, z0, _, shape), m in zip(MODES, r.modes):
            assert m.status == "ok"
            assert abs(m.frequency_hz - f0) < 0.005 * f0, (f0, m.frequency_hz)
            assert abs(m.damping_ratio - z0) < 0.002, (f0, m.damping_ratio)
            assert mac(np.array(m.shape), np.array(shape)) > 0.99
        zeta.append(r.damping_ratios)
    assert np.all(np.abs(np.mean(zeta, axis=0) - [m[1] for m in MODES]) < 0.001), np.mean(zeta, axis=0)


def test_window_bias_at_the_paper_resolution(long_records):
    # At 0.06 Hz (the paper's FDD) the Hann lag window makes mode I decay faster: raw
    # estimates 1.45-1.51 % on these records.  Corrected, the fit stops at the wrap-around
    # limit (0.244 N = 4.07 s, before |r| = 0.2) and is flagged; its mean is 1.02 %.
    raw, fixed = ([efdd.efdd(x, 100.0, [3.9], resolution_hz=0.06, correct_window=c).modes[0] for x in long_records]
                  for c in (False, True))
    assert np.mean([m.damping_ratio for m in raw]) > 0.013
    assert abs(np.mean([m.damping_ratio for m in fixed]) - 0.01) < 0.001
    assert all(m.status == "lag_limit" and m.lag_range_s[1] < 0.244 / 0.06 for m in fixed)
    # at the EFDD's own 0.02 Hz the correction still matters (r_w = 0.9 at 6.5 s): measured
    # raw - corrected = 0.072 to 0.089 pp on these records
    for x in long_records:
        r02, c02 = (efdd.efdd(x, 100.0, [3.9], correct_window=c).modes[0].damping_ratio for c in (False, True))
        assert r02 - c02 > 0.0004


def test_brief_case_at_500_hz(brief_record):
    # 1400 s at 500 Hz: mode I damping std 0.13 pp (10 seeds), modes II-III 0.05 pp: 3 sigma
    r = efdd.efdd(brief_record, 500.0, [m[0] for m in MODES], sensor_x_m=SENSOR_X)
    for (f0, z0, _, shape), m, tol in zip(MODES, r.modes, (0.004, 0.0015, 0.0015)):
        assert abs(m.frequency_hz - f0) < 0.005 * f0
        assert abs(m.damping_ratio - z0) < tol, (f0, m.damping_ratio)
        assert mac(np.array(m.shape), np.array(shape)) > 0.99
    lines = r.to_csv().splitlines()
    assert lines[0].startswith("method,requested_hz,peak_hz,frequency_hz,damping_ratio") and len(lines) == 4
    assert lines[0].endswith(",status,shape_x7.5,shape_x15,shape_x22.5")           # not s1..s3 (singular values)
    assert r.to_dict()["modes"][0]["status"] == "ok"


# --------------------------------------------------------------------------- paper record
@pytest.mark.slow
def test_paper_record(paper_record, reference):
    # 24 paper records (seeds 2021-2044), EFDD at 0.02 Hz: error +0.09 +- 0.18, -0.005 +- 0.07,
    # -0.01 +- 0.08 pp (modes I-III); bounds ~3 sigma.  Seed 2021: -0.08, -0.02, +0.04 pp.
    # Raw at the paper's 0.06 Hz: mode I +0.55 +- 0.12 pp (seed 2021: +0.44).
    rec = paper_record
    f_ref = [reference[n][0] for n in (1, 2, 3)]
    r = efdd.efdd(rec.vehicle_acc, rec.fs, f_ref, sensor_x_m=rec.sensor_x)
    for n, m, tol in zip((1, 2, 3), r.modes, (0.0055, 0.0025, 0.0025)):
        f, z = reference[n]
        assert m.status == "ok"
        assert abs(m.damping_ratio - z) < tol, (n, m.damping_ratio, z)
        assert abs(m.frequency_hz - f) < 0.005 * f
    raw = efdd.efdd(rec.vehicle_acc, rec.fs, f_ref[:1], resolution_hz=0.06, correct_window=False).modes[0]
    assert raw.damping_ratio - reference[1][1] > 0.0015


# --------------------------------------------------------------------------- bad input
def test_record_too_short_for_the_resolution():
    x = np.random.default_rng(0).standard_normal((2000, 3))            # 20 s at 100 Hz
    with pytest.raises(ParameterError, match=r"resolution_hz = 0.02: needs segments of .* 5000 samples.*"
                                             r"finest resolution this record allows is 0.05 Hz"):
        efdd.efdd(x, 100.0, [3.9])


@pytest.mark.parametrize("kw,words", [
    (dict(mac_threshold=1.2), "mac_threshold = 1.2: must be a number >= 0 and < 1"),
    (dict(amplitude_range=(0.2, 0.9)), "amplitude_range = (0.2, 0.9): must be [high, low] with 0 < low < high <= 1"),
    (dict(frequencies_hz=[3.9, 80.0]), "frequencies_hz = [3.9, 80.0]: each must lie inside (0, 50) Hz"),
])
def test_bad_settings(kw, words):
    x = np.random.default_rng(0).standard_normal((20_000, 3))
    args = {"frequencies_hz": [3.9], **kw}
    with pytest.raises(ParameterError) as e:
        efdd.efdd(x, 100.0, args.pop("frequencies_hz"), **args)
    assert words in str(e.value)


def test_bad_arrays():
    f = np.fft.rfftfreq(100, 0.01)
    s1, u1 = np.ones_like(f), np.ones((len(f), 3), complex)
    with pytest.raises(ParameterError, match="peak_line = 51: must be a line index in 1..50"):
        efdd.efdd_mode(f, s1, u1, 51, nperseg=100)
    with pytest.raises(ParameterError, match="nperseg = 120: frequency_hz, s1 and u1 must have"):
        efdd.efdd_mode(f, s1, u1, 10, nperseg=120)


def test_precomputed_spectra_give_the_same_modes(brief_record):
    # efdd(spectra=...) skips its own FDD: the same modes as from the record
    freqs = [m[0] for m in MODES]
    direct = efdd.efdd(brief_record, 500.0, freqs, sensor_x_m=SENSOR_X)
    F = fdd(brief_record, 500.0, resolution_hz=0.02)
    given = efdd.efdd(None, 500.0, freqs, sensor_x_m=SENSOR_X, spectra=F)
    assert [m.damping_ratio for m in given.modes] == [m.damping_ratio for m in direct.modes]
    with pytest.raises(ParameterError, match="spectra: computed with"):
        efdd.efdd(None, 500.0, freqs, spectra=fdd(brief_record, 500.0, resolution_hz=0.06))


def test_compiled_extrema_equal_the_plain_loop():
    from vbi.oma.decrement import _extrema
    rng = np.random.default_rng(5)
    t = np.arange(4000) / 500.0
    r = np.exp(-0.3 * t) * np.cos(2 * np.pi * 3.9 * t + 0.2) + 1e-3 * rng.standard_normal(t.size)
    r[0] = 1.0
    sgn = np.signbit(r)
    z = np.flatnonzero(sgn[1:] != sgn[:-1])
    ref_t, ref_a = [], []
    for a, b in zip(z[:-1] + 1, z[1:] + 1):       # the former Python loop
        k = a + int(np.argmax(np.abs(r[a:b])))
        y0, y1, y2 = (r[k - 1], r[k], r[k + 1]) if 0 < k < len(r) - 1 else (r[k], r[k], r[k])
        den = y0 - 2 * y1 + y2
        p = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        ref_t.append((k + p) / 500.0)
        ref_a.append(abs(y1 - 0.25 * (y0 - y2) * p))
    ext_t, ext_a = _extrema(r, z, 500.0)
    assert len(ref_t) > 20 and np.array_equal(ext_t, ref_t) and np.array_equal(ext_a, ref_a)
    assert _extrema(r, z[:1], 500.0)[0].shape == (0,)
