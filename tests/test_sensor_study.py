"""vbi.sensor_study (which sensor): identification through physical sensors, dynamic range."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from vbi import sensor as S
from vbi import sensor_study as SS
from vbi.errors import ParameterError
from vbi.oma.fdd import normalise_shape
from vbi.oma.settings import load_settings
from vbi.oma.study import ReferenceModes

sys.path.insert(0, str(Path(__file__).parent / "oma"))
from known_modes import MODES, SENSOR_X, synthetic_record  # noqa: E402

FS = 500.0


def known_reference():
    shapes = normalise_shape(np.array([m[3] for m in MODES]), SENSOR_X)
    return ReferenceModes(labels=("I", "II", "III"), frequencies_hz=tuple(m[0] for m in MODES),
                          shapes=tuple(tuple(s) for s in shapes), sensor_x_m=tuple(SENSOR_X))


def quiet(**kw):
    d = dict(name="quiet", noise_density_ug_rthz=0.0, full_scale_g=2.0, adc_bits=24, output_rate_hz=100.0)
    d.update(kw)
    return S.Sensor(**d)


@pytest.fixture(scope="module")
def record():
    # milli-g modes like the bridge's (RMS 10, 5, 3 mg): the known-mode record scaled to m/s^2
    return 0.01 * S.G0 * synthetic_record(FS, 300.0, seed=8)


def test_quiet_sensor_finds_every_mode_and_a_noisy_one_none(record):
    sensors = [quiet(), quiet(name="loud", noise_density_ug_rthz=1e5)]
    rows = SS.identify_sensors(record, FS, SENSOR_X, sensors, settings=load_settings(), reference=known_reference(),
                               seed=1, labels={"seed": 1, "roughness_class": "A"})
    assert [(r.sensor, r.mode) for r in rows] == [(s, m) for s in ("quiet", "loud") for m in ("I", "II", "III")]
    for r in rows[:3]:
        assert r.detected and abs(r.frequency_error) < 0.01 and r.mac > 0.99 and r.output_rate_hz == 100.0
        assert r.clipped == 0.0 and r.seed == 1
    assert not any(r.detected for r in rows[3:])


def test_clipped_fraction_counts_end_codes(record):
    s = quiet(full_scale_g=0.02, adc_bits=8)  # +-20 mg: the 10-mg RMS record clips
    rows = SS.identify_sensors(record, FS, SENSOR_X, [s], settings=load_settings(), reference=known_reference(), seed=1)
    y, _ = S.measure(record, FS, s, seed=1)
    fs_, q = s.full_scale_g * S.G0, s.quantum_m_s2  # end codes: -FS and FS - q (two's complement)
    expect = np.mean((y <= -fs_ + q / 2) | (y >= fs_ - 1.5 * q))
    assert rows[0].clipped == pytest.approx(expect) and rows[0].clipped > 0.01


def test_density_sensors_change_only_the_density():
    base = S.preset("industrial_mems")
    fam = SS.density_sensors(base, [1, 30.0])
    assert [s.name for s in fam] == ["industrial_mems@1", "industrial_mems@30"]
    assert fam[1].noise_density_ug_rthz == 30.0 and fam[1].replace(noise_density_ug_rthz=22.5, name=base.name) == base
    with pytest.raises(ParameterError, match=r"densities_ug_rthz\[0\] = -1"):
        SS.density_sensors(base, [-1])


def test_required_dynamic_range_of_two_sines():
    t = np.arange(200_000) / FS
    big, small = 0.2, 0.002  # a 2-Hz "traffic" swing and a 31-Hz mode, m/s^2
    x = (big * np.sin(2 * math.pi * 2.0 * t) + small * np.sin(2 * math.pi * 31.0 * t))[:, None]
    bands = SS.mode_bands([31.0], [0.01], 3.0)
    assert bands == [pytest.approx((31.0 * 0.97, 31.0 * 1.03))]
    dr = SS.required_dynamic_range(x, FS, bands)
    assert dr["band_rms_m_s2"][0][0] == pytest.approx(small / math.sqrt(2), rel=0.01)
    peak = np.abs(x).max()
    assert dr["required_db"][0][0] == pytest.approx(20 * math.log10(peak / small), abs=0.1)  # ~40 dB
    s = quiet(noise_density_ug_rthz=10.0)
    width = bands[0][1] - bands[0][0]
    snr = SS.band_snr_db(s, small / math.sqrt(2), bands[0])
    assert snr == pytest.approx(20 * math.log10(small / math.sqrt(2) / S.noise_rms(s, width)))


def test_equivalent_densities_scale_with_the_level(record):
    d = SS.equivalent_densities(record, FS, [0.1, 0.3])
    assert np.allclose(np.array(d[1]) / np.array(d[0]), 3.0)
    assert d[0] == pytest.approx((0.1 * record.std(axis=0) / math.sqrt(FS / 2) / S.UG).tolist())


def test_detection_threshold_density():
    assert SS.detection_threshold_density([1, 3, 10, 30], [1.0, 0.95, 0.9, 1.0]) == 3.0
    assert SS.detection_threshold_density([1, 3], [0.5, 1.0]) is None
    assert SS.detection_threshold_density([1, 3], [1.0, 1.0]) == 3.0
