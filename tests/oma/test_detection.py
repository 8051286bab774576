"""vbi.oma.detection: the detection rule on synthetic records with known modes."""
import json

import numpy as np
import pytest
from scipy.stats import chi2
from synthetic import FS, MODES, WEAK, X_SENSORS, modal_record

from vbi.errors import ParameterError
from vbi.oma import detection, fdd, thresholds
from vbi.oma.detection import detect, detection_thresholds, identify
from vbi.oma.noise import add_noise


@pytest.mark.parametrize("level", [0.0, 0.1, 0.3])
def test_known_modes_are_detected(clean, settings, level):
    x = add_noise(clean, level, seed=21)
    res = identify(x, FS, X_SENSORS, settings=settings)
    df = res.resolution_hz
    got = res.peaks
    assert len(got) == len(MODES), [(p.frequency_hz, p.prominence_ratio) for p in got]
    for (f0, _, _, shape), p in zip(MODES, got):
        assert abs(p.frequency_hz - f0) <= df + 1e-9                                 # within one line
        assert fdd.mac(np.array(p.shape), np.array(shape)) > 0.99
        assert p.prominence_ratio > res.prominence_threshold
    np.testing.assert_allclose(res.frequencies_hz, [p.frequency_hz for p in got])
    assert res.shapes.shape == (len(MODES), 3)
    # the closely spaced pair is resolved into two peaks with orthogonal shapes
    assert fdd.mac(np.array(got[1].shape), np.array(got[2].shape)) < 0.05
    # the weak mode is reported as not detected, with the figures that say why
    near = [c for c in res.candidates if abs(c.frequency_hz - WEAK[0]) < 0.5]
    assert near and all(c.status in ("not_prominent", "not_coherent") for c in near)
    # thresholds are those of the stated rule
    a = res.false_alarm_probability / res.n_lines_tested
    assert res.prominence_threshold == pytest.approx(chi2.isf(a, res.dof) / chi2.median(res.dof))
    # coherence: per candidate (prominence already bounds the family-wise rate); at the
    # window's lag (Hann: 3, uncorrelated lines) exact, at a narrow peak's smaller lag tabulated
    alpha = res.false_alarm_probability
    assert res.coherence_lag_lines == 3 and res.coherence_threshold == pytest.approx(1 - alpha ** (1 / 4))
    for p in got:
        assert 1 <= p.coherence_lag_lines <= 3
        assert p.coherence_threshold == thresholds.coherence_threshold(3, p.coherence_lag_lines, alpha)
        assert p.coherence_mac > p.coherence_threshold
    assert {c.status for c in res.candidates} <= set(detection.STATUSES)


def test_detect_is_identify_on_the_fdd(clean, settings):
    res = identify(clean, FS, X_SENSORS, settings=settings)
    spectra = fdd.fdd(clean, FS, **settings.fdd_options())
    again = detect(spectra, sensor_x_m=X_SENSORS, **settings.detection_options())
    assert again == res                                   # same candidates, thresholds and figures
    # the searched band restricts the lines tested, nothing else
    opts = dict(settings.detection_options(), band_hz=(4.0, 8.0))
    part = detect(spectra, sensor_x_m=X_SENSORS, **opts)
    assert 4.0 <= part.band_hz[0] and part.band_hz[1] <= 8.0
    assert [round(p.frequency_hz, 2) for p in part.peaks] == [6.0, 6.6]
    assert part.n_lines_tested < res.n_lines_tested and part.prominence_threshold < res.prominence_threshold
    with pytest.raises(ParameterError, match=r"detection.band_hz = \[4.0, 4.05\]: leaves 2 lines"):
        detect(spectra, **dict(opts, band_hz=(4.0, 4.05)))
    with pytest.raises(ParameterError, match=r"exclusion band \[2.0, 1.0\]"):
        detect(spectra, exclusion_bands_hz=[(2.0, 1.0)], **settings.detection_options())
    with pytest.raises(ParameterError, match="detection.false_alarm_probability = 0: must be a number > 0"):
        detect(spectra, **dict(settings.detection_options(), false_alarm_probability=0))


def test_mode_buried_in_noise_is_undetected(settings):
    x = modal_record([MODES[0], (12.0, 0.01, 0.01, [0.71, -1.0, 0.71])], seed=4)
    x = add_noise(x, 0.3, seed=4)
    res = identify(x, FS, X_SENSORS, settings=settings)
    assert [round(p.frequency_hz, 2) for p in res.peaks] == [2.0]
    near = [c for c in res.candidates if abs(c.frequency_hz - 12.0) <= 0.6]
    assert near and all(c.prominence_ratio <= res.prominence_threshold or c.coherence_mac <= c.coherence_threshold
                        for c in near)


def test_pure_noise_gives_false_alarms_at_most_at_the_stated_rate(settings):
    # alpha = 0.01 per record and per test; 40 records of each kind -> 0.4 expected at most
    st = settings.replace(resolution_hz=0.1)
    n_det = 0
    for s in range(40):
        x = np.random.default_rng(100 + s).standard_normal((20_000, 3)) * [1.0, 2.0, 0.5]
        n_det += len(identify(x, FS, settings=st).peaks)
        y = np.random.default_rng(500 + s).standard_normal(20_000)
        n_det += len(identify(y, FS, settings=st).peaks)       # one channel: prominence test only
    assert n_det <= 3                                           # P(Poisson(0.8) > 3) < 1 %


def test_thresholds_of_the_rule():
    # the paper's record: K = 174 segments of 8333 samples, nu ~ 330, 4161 lines
    r, t = detection_thresholds(329.8, 4161, 3, 0.01)
    assert r == pytest.approx(1.400, abs=5e-4) and t == pytest.approx(1 - 0.01 ** 0.25)     # 0.684
    assert detection_thresholds(329.8, 4161, 1, 0.01)[1] == 0.0    # one channel: no coherence test
    # stricter alpha, higher thresholds
    r2, t2 = detection_thresholds(329.8, 4161, 3, 0.001)
    assert r2 > r and t2 > t


def test_one_mode_gives_one_peak(settings):
    # a broad mode (damping 4 %): its noisy top has several local maxima, reported as one peak
    x = modal_record([(10.0, 0.04, 1.0, [0.71, 1.0, 0.71])], seed=12)
    res = identify(add_noise(x, 0.1, seed=3), FS, X_SENSORS, settings=settings)
    assert len(res.peaks) == 1 and abs(res.peaks[0].frequency_hz - 10.0) < 0.2
    merged = [c for c in res.candidates if c.status == "merged"]
    assert merged and all(c.merged_into_hz == res.peaks[0].frequency_hz for c in merged)


def test_result_serialises_without_a_noise_label(clean, settings, tmp_path):
    res = identify(clean, FS, X_SENSORS, settings=settings, exclusion_bands_hz=[(0.1, 0.2)])
    d = json.loads(res.to_json(tmp_path / "r.json"))
    assert "noise_level" not in d                            # labels belong to the tables (vbi.oma.study)
    assert d["thresholds"]["prominence_ratio"] == res.prominence_threshold
    assert d["exclusion_bands_hz"] == [[0.1, 0.2]] and d["sensor_x_m"] == X_SENSORS
    assert json.loads((tmp_path / "r.json").read_text()) == d
    listed = [p for p in res.candidates if p.status in ("detected", "vehicle", "merged")]
    assert [p["frequency_hz"] for p in d["peaks"]] == [p.frequency_hz for p in listed]
    text = res.to_csv(tmp_path / "r.csv", include_candidates=True)
    lines = text.splitlines()
    assert lines[0].split(",")[:3] == ["frequency_hz", "line", "status"] and lines[0].endswith("shape_x7.5,shape_x15,shape_x22.5")
    assert len(lines) == 1 + len(res.candidates) and (tmp_path / "r.csv").read_text() == text


def test_bad_inputs_raise_clear_errors(clean, settings):
    x = clean[:5000].copy()
    x[123, 2] = np.nan
    with pytest.raises(ParameterError, match="sample 123 of channel 2 is NaN"):
        identify(x, FS, X_SENSORS, settings=settings)
    with pytest.raises(ParameterError, match=r"only 500 samples .* finest resolution this record allows is 0.1 Hz"):
        identify(clean[:500], FS, X_SENSORS, settings=settings)
    with pytest.raises(ParameterError, match=r"sensor_x_m = \[7.5, 15\]: must be 3 positions"):
        identify(clean, FS, [7.5, 15.0], settings=settings)


