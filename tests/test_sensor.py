"""The physical sensor model (vbi/sensor.py): known sines through noise, anti-alias filter,
clipping and quantisation; the presets; the "p % noise" equivalence; bad input."""
import math

import numpy as np
import pytest
import scipy.signal

from vbi.oma import noise as identify_noise
from vbi import sensor as S
from vbi.errors import ParameterError

FS = 500.0


def ideal(**changes):
    """A sensor with no noise, a wide range, 32 bits and no decimation, changed as asked."""
    base = dict(name="test", noise_density_ug_rthz=0.0, full_scale_g=10.0, adc_bits=32, output_rate_hz=FS)
    return S.Sensor(**{**base, **changes})


def sine(f_hz, amplitude, duration_s, fs=FS, phase=0.3):
    t = np.arange(int(duration_s * fs)) / fs
    return amplitude * np.sin(2 * np.pi * f_hz * t + phase)


def fit_sine(y, f_hz, fs):
    """Least-squares amplitude of a sine of known frequency, and the residual."""
    t = np.arange(y.size) / fs
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * t), np.cos(2 * np.pi * f_hz * t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return math.hypot(*coef), y - basis @ coef


# ---------------------------------------------------------------- quantisation and noise
def test_quantisation_alone_gives_q2_over_12_and_the_classical_snr():
    bits, fs_g = 10, 1.0
    s = ideal(adc_bits=bits, full_scale_g=fs_g)
    a = 0.9 * fs_g * S.G0
    q = s.quantum_m_s2
    # a busy signal: the sine plus a little Gaussian noise (sigma = q), so that the rounding
    # error is white and uniform (a bare sine leaves harmonic lines in it)
    x = sine(7.13, a, 200.0) + np.random.default_rng(0).standard_normal(100_000) * q
    y, fs_out = S.measure(x, FS, s, seed=0)
    assert fs_out == FS
    assert q == pytest.approx(2 * fs_g * S.G0 / 2 ** bits)
    err = y - x
    assert np.abs(err).max() <= q / 2 + 1e-12               # mid-tread rounding: |e| <= q/2
    assert err.var() == pytest.approx(q * q / 12, rel=0.03)
    snr = 10 * math.log10(a * a / 2 / err.var())
    assert snr == pytest.approx(6.02 * bits + 1.76 + 20 * math.log10(0.9), abs=0.15)
    # the error is white: flat PSD at q^2 / 12 over [0, fs/2]
    f, p = scipy.signal.welch(err, fs=FS, nperseg=1000)
    for lo, hi in ((5.0, 100.0), (150.0, 245.0)):
        assert p[(f > lo) & (f < hi)].mean() == pytest.approx(q * q / 12 / (FS / 2), rel=0.05)


def test_known_sine_through_noise_quantisation_and_decimation():
    s = ideal(noise_density_ug_rthz=50.0, full_scale_g=2.0, adc_bits=16, output_rate_hz=100.0)
    f0, a = 3.9, 0.1
    y, fs_out = S.measure(sine(f0, a, 600.0), FS, s, seed=11)
    assert fs_out == 100.0 and y.shape == (60000,)
    amp, resid = fit_sine(y, f0, fs_out)
    assert amp == pytest.approx(a, rel=2e-3)                 # passband gain 1 (ripple 1e-5)
    # noise floor: D^2 + q^2 / (6 f_out), flat in the passband
    f, p = scipy.signal.welch(resid, fs=fs_out, nperseg=2000)
    passband = (f > 1.0) & (f < 0.8 * fs_out / 2) & (np.abs(f - f0) > 0.5)
    d = 50.0 * S.UG
    expected = d * d + s.quantum_m_s2 ** 2 / (6 * fs_out)
    assert S.noise_floor_psd(s) == pytest.approx(expected)
    assert p[passband].mean() == pytest.approx(expected, rel=0.03)
    # SNR: the noise power after the anti-alias FIR is sigma_in^2 * sum(h^2) (+ q^2/12)
    up, down, taps = S.anti_alias_filter(FS, 100.0)
    assert (up, down) == (1, 5)
    noise_var = (d * math.sqrt(FS / 2)) ** 2 * np.sum(taps ** 2) + s.quantum_m_s2 ** 2 / 12
    snr = 10 * math.log10((a * a / 2) / resid.var())
    assert snr == pytest.approx(10 * math.log10((a * a / 2) / noise_var), abs=0.1)


@pytest.mark.parametrize("density", [22.5, 180.0])
def test_white_noise_density_recovered_from_welch(density):
    s = ideal(noise_density_ug_rthz=density, adc_bits=24, full_scale_g=2.0, output_rate_hz=250.0,
              passband_fraction=0.5)
    y, fs_out = S.measure(np.zeros(300_000), FS, s, seed=3)
    f, p = scipy.signal.welch(y, fs=fs_out, nperseg=4096)
    band = (f > 0.5) & (f < 0.5 * fs_out / 2)
    assert np.sqrt(p[band].mean()) / S.UG == pytest.approx(density, rel=0.02)


def test_clipping_at_full_scale():
    s = ideal(full_scale_g=1.0, adc_bits=12)
    fs_m = S.G0
    x = sine(2.0, 3 * fs_m, 5.0)
    y, _ = S.measure(x, FS, s, seed=0)
    q = s.quantum_m_s2
    assert y.max() == pytest.approx(fs_m - q) and y.min() == pytest.approx(-fs_m)
    inside = np.abs(x) < fs_m - q
    assert np.abs(y[inside] - x[inside]).max() <= q / 2 + 1e-12


def test_static_acceleration_uses_range_and_is_removed():
    # +-2 g with gravity along the axis: +1 g of dynamic acceleration reaches the end code
    s = ideal(full_scale_g=2.0, adc_bits=16, static_g=1.0)
    x = sine(2.0, 1.5 * S.G0, 5.0)
    y, _ = S.measure(x, FS, s, seed=0)
    q = s.quantum_m_s2
    assert y.max() == pytest.approx(S.G0 - q, abs=1e-9)        # clipped at FS - static - q
    assert y.min() == pytest.approx(x.min(), abs=q)            # the negative side has room
    small = np.abs(x) < 0.9 * S.G0
    assert np.abs(y[small] - x[small]).max() <= q / 2 + 1e-9


def test_anti_alias_attenuates_a_tone_above_the_new_nyquist():
    s = ideal(output_rate_hz=100.0, stopband_attenuation_db=100.0)
    n_edge = 200                                              # FIR start-up at the record's ends
    y_alias, _ = S.measure(sine(70.0, 1.0, 60.0), FS, s, seed=0)   # would alias to 30 Hz
    y_pass, _ = S.measure(sine(10.0, 1.0, 60.0), FS, s, seed=0)
    rms_alias = y_alias[n_edge:-n_edge].std()
    assert 20 * math.log10(rms_alias / (1 / math.sqrt(2))) < -100.0
    assert fit_sine(y_pass, 10.0, 100.0)[0] == pytest.approx(1.0, abs=1e-4)
    # the designed filter meets its stopband on an independent dense evaluation
    up, down, taps = S.anti_alias_filter(FS, 100.0, stopband_attenuation_db=100.0)
    f, h = scipy.signal.freqz(taps, worN=np.linspace(50.0, 250.0, 20001), fs=FS * up)
    assert 20 * np.log10(np.abs(h).max()) <= -100.0


def test_rational_resampling_500_to_200_hz():
    s = ideal(output_rate_hz=200.0)
    up, down, taps = S.anti_alias_filter(FS, 200.0)
    assert (up, down) == (2, 5) and taps.size % 2 == 1 and np.allclose(taps, taps[::-1])
    y, fs_out = S.measure(sine(12.0, 1.0, 20.0), FS, s, seed=0)
    assert fs_out == 200.0 and y.size == 4000
    assert fit_sine(y, 12.0, 200.0)[0] == pytest.approx(1.0, abs=1e-4)


def test_analogue_band_shapes_the_noise_as_butterworth_corners():
    s = ideal(noise_density_ug_rthz=100.0, bandwidth_hz=40.0, highpass_hz=1.0, adc_bits=24, full_scale_g=2.0)
    y, _ = S.measure(np.zeros(400_000), FS, s, seed=5)
    f, p = scipy.signal.welch(y, fs=FS, nperseg=8000)
    # analogue prototypes: 2-pole Butterworth low-pass, 1-pole high-pass (-3 dB at the corners)
    h2 = 1 / (1 + (f / 40.0) ** 4) * (f / 1.0) ** 2 / (1 + (f / 1.0) ** 2)
    d2 = (100.0 * S.UG) ** 2
    for lo, hi in ((0.5, 2.0), (8.0, 12.0), (35.0, 45.0)):
        band = (f >= lo) & (f <= hi)
        assert p[band].mean() / d2 == pytest.approx(h2[band].mean(), rel=0.1)  # 2 sigma ~ 6 % at 0.5-2 Hz


def test_same_seed_same_output_and_multichannel():
    s = S.preset("smartphone_mems")
    x = np.column_stack([sine(3.9, 0.05, 30.0), sine(14.9, 0.01, 30.0)])
    y1, _ = S.measure(x, FS, s, seed=42)
    y2, _ = S.measure(x, FS, s, seed=42)
    y3, _ = S.measure(x, FS, s, seed=43)
    assert y1.shape == (3000, 2)
    assert np.array_equal(y1, y2) and not np.array_equal(y1, y3)
    # the stream is the sensor's own: not the "p % noise" stream of the same seed
    assert not np.allclose(S.sensor_noise_generator(42).standard_normal(5),
                           identify_noise.noise_generator(42, 0.1).standard_normal(5))


# ---------------------------------------------------------------- budgets and presets
def test_dynamic_range_of_an_ideal_converter_is_6_02_b_plus_1_76():
    for bits in (12, 16, 20):
        s = ideal(adc_bits=bits, output_rate_hz=100.0)
        assert S.dynamic_range_db(s) == pytest.approx(6.0206 * bits + 1.7609, abs=1e-3)
    s = ideal(noise_density_ug_rthz=22.5, full_scale_g=2.0, adc_bits=32, output_rate_hz=100.0)
    expected = 20 * math.log10(2.0 / math.sqrt(2) / (22.5e-6 * math.sqrt(50.0)))
    assert S.dynamic_range_db(s) == pytest.approx(expected, abs=1e-6)
    assert S.noise_rms(s, 10.0) == pytest.approx(22.5 * S.UG * math.sqrt(10.0), rel=1e-6)


def test_required_dynamic_range_and_band_rms():
    x = np.column_stack([sine(2.0, 1.0, 100.0) + sine(31.0, 1e-3, 100.0), sine(5.0, 0.5, 100.0)])
    r = S.band_rms(x, FS, (30.0, 32.0))
    assert r[0] == pytest.approx(1e-3 / math.sqrt(2), rel=0.02)
    need = S.required_dynamic_range_db(x, r[0])
    assert need[0] == pytest.approx(20 * math.log10(np.abs(x[:, 0]).max() / 1e-3), abs=0.2)
    # the criterion of the docstring is the noise RMS in the band against the weakest component
    peak = np.abs(x[:, 0]).max()
    for density in (10.0, 100.0, 1000.0):
        s = ideal(noise_density_ug_rthz=density, full_scale_g=2.0, adc_bits=24, output_rate_hz=100.0, static_g=1.0)
        margin = S.dynamic_range_db(s, 2.0) - 20 * math.log10((2.0 - 1.0) * S.G0 / peak) - need[0]
        assert margin == pytest.approx(20 * math.log10(r[0] / S.noise_rms(s, 2.0)), abs=1e-9)


def test_equivalent_noise_density_of_p_percent_noise():
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.standard_normal(400_000) * 0.02, rng.standard_normal(400_000) * 0.05])
    level = 0.2
    d = S.equivalent_noise_density(level, x, FS)
    assert d == pytest.approx(level * x.std(axis=0) / math.sqrt(FS / 2) / S.UG)
    # independent check: the density of the noise identify_noise.add_noise actually adds
    noise = identify_noise.add_noise(x, level, seed=1) - x
    f, p = scipy.signal.welch(noise, fs=FS, nperseg=2048, axis=0)
    assert np.sqrt(p[5:-5].mean(axis=0)) / S.UG == pytest.approx(d, rel=0.02)


def test_presets_load_with_sources_and_order_by_noise():
    sensors = S.load_sensors()
    assert set(sensors) == {"smartphone_mems", "industrial_mems", "seismic_piezo"}
    for s in sensors.values():
        assert s.source and s.model
        assert S.Sensor.from_dict(s.name, {k: v for k, v in s.to_dict().items() if k != "name"}) == s
        S.anti_alias_filter(FS, s.output_rate_hz, passband_fraction=s.passband_fraction)
        assert s.passband_fraction * s.output_rate_hz / 2 > 31.2   # the paper's mode III is in band
    phone, ind, seis = (sensors[k] for k in ("smartphone_mems", "industrial_mems", "seismic_piezo"))
    assert S.dynamic_range_db(phone) < S.dynamic_range_db(ind) < S.dynamic_range_db(seis)
    assert 100 <= phone.noise_density_ug_rthz <= 200 and ind.noise_density_ug_rthz == 22.5
    assert seis.noise_density_ug_rthz < 1.0


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("changes, match", [
    ({"noise_density_ug_rthz": -1.0}, r"noise_density_ug_rthz = -1.0: must be a number >= 0"),
    ({"adc_bits": 0}, r"adc_bits = 0: must be an integer from 1 to 32"),
    ({"adc_bits": 16.0}, r"adc_bits = 16.0: must be an integer"),
    ({"full_scale_g": 0}, r"full_scale_g = 0: must be a number > 0"),
    ({"output_rate_hz": float("nan")}, r"output_rate_hz = nan: must be a number > 0"),
    ({"passband_fraction": 1.0}, r"passband_fraction = 1.0: must be a number > 0 and < 1"),
    ({"static_g": 10.0}, r"static_g = 10.0: must be a number with \|static_g\| < full_scale_g"),
    ({"highpass_hz": 0.1, "static_g": 1.0}, r"static_g = 1.0: must be 0 with highpass_hz set"),
    ({"highpass_hz": 50.0, "bandwidth_hz": 40.0}, r"highpass_hz = 50.0: must be below bandwidth_hz"),
])
def test_bad_sensor_parameters(changes, match):
    with pytest.raises(ParameterError, match=match):
        ideal(**changes)


def test_bad_measure_arguments():
    x = np.zeros(1000)
    with pytest.raises(ParameterError, match=r"output_rate_hz = 1000.0: must not exceed the input rate fs_hz = 500.0"):
        S.measure(x, FS, ideal(output_rate_hz=1000.0), seed=0)
    with pytest.raises(ParameterError, match=r"output_rate_hz = 159.15.*fraction up/down with down <= 1000"):
        S.measure(x, FS, ideal(output_rate_hz=500 / math.pi), seed=0)
    with pytest.raises(ParameterError, match=r"seed = -1: must be an integer >= 0"):
        S.measure(x, FS, ideal(), seed=-1)
    with pytest.raises(ParameterError, match=r"fs_hz = 0: must be a number > 0"):
        S.measure(x, 0, ideal(), seed=0)
    with pytest.raises(ParameterError, match=r"acc_m_s2: holds 1 non-finite samples"):
        S.measure(np.r_[x, np.nan], FS, ideal(), seed=0)
    with pytest.raises(ParameterError, match=r"sensor = 'phone': must be a vbi.sensor.Sensor"):
        S.measure(x, FS, "phone", seed=0)
    with pytest.raises(ParameterError, match=r"sensor = 'phone': unknown preset; known presets are smartphone_mems"):
        S.preset("phone")


def test_bad_sensor_file(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("sensors:\n  a:\n    noise_density_ug_rthz: 1\n    full_scale_g: 2\n    adc_bits: 16\n"
                 "    output_rate_hz: 100\n    colour: red\n")
    with pytest.raises(ParameterError, match=r"sensors.a.colour: unknown key; allowed keys are noise_density"):
        S.load_sensors(p)
    p.write_text("sensors:\n  a:\n    noise_density_ug_rthz: 1\n")
    with pytest.raises(ParameterError, match=r"sensors.a.full_scale_g: missing key"):
        S.load_sensors(p)
    p.write_text("- 1\n")
    with pytest.raises(ParameterError, match=r"must hold one mapping 'sensors'"):
        S.load_sensors(p)


def test_measure_many_shares_the_filtering_of_a_density_sweep_and_equals_measure():
    # sensors differing only in density: one filtering of x and of the unit noise, same result
    from vbi.sensor_study import density_sensors
    rng = np.random.default_rng(2)
    x = 1e-3 * rng.standard_normal((20_000, 2))
    base = S.preset("industrial_mems")
    family = density_sensors(base, [0.0, 10.0, 300.0]) + [S.preset("smartphone_mems")]
    many = list(S.measure_many(x, FS, family, seed=4))
    assert len(many) == len(family)
    for s, (y, fs_out) in zip(family, many):
        y1, fs1 = S.measure(x, FS, s, seed=4)
        assert fs_out == fs1 and y.shape == y1.shape
        # equal up to round-off: at most a rare sample one quantum apart
        assert np.mean(y != y1) < 1e-3 and np.max(np.abs(y - y1)) <= 1.0001 * s.quantum_m_s2


def test_band_rms_many_equals_band_rms_per_band():
    x = sine(31.0, 2.0, 200.0) + sine(12.0, 1.0, 200.0)
    bands = [(30.0, 32.0), (11.0, 13.0)]
    for b, r in zip(bands, S.band_rms_many(x, FS, bands)):
        assert np.array_equal(r, S.band_rms(x, FS, b))
    with pytest.raises(ParameterError, match="band_hz"):
        S.band_rms_many(x, FS, [(30.0, 32.0), (5.0, 1.0)])
