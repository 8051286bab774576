"""vbi.oma.study: reference modes, matching, the long-format table and identify_record."""
import json

import numpy as np
import pytest
from synthetic import FS, MODES, X_SENSORS, modal_record, paper_like_record

from vbi import csvio, parameters, vehicles
from vbi.errors import InputFileError, ParameterError
from vbi.oma import study
from vbi.oma.detection import identify
from vbi.oma.fdd import mac
from vbi.oma.noise import add_noise
from vbi.oma.paper import compare_with_paper
from vbi.record import Record

REF = study.ReferenceModes(("I", "II", "III"), (2.0, 6.0, 12.0),
                           tuple(tuple(m[3]) for m in (MODES[0], MODES[1], MODES[3])), tuple(X_SENSORS))


def test_roman_labels():
    assert [study.roman(n) for n in (1, 2, 3, 4, 9, 14, 40)] == ["I", "II", "III", "IV", "IX", "XIV", "XL"]


def test_match_modes_nearest_within_tolerance():
    assert study.match_modes([3.9, 14.88, 20.0], [3.896, 14.95, 31.61]) == [0, 1, None]
    assert study.match_modes([3.80, 3.95], [3.9]) == [1]
    assert study.match_modes([4.5], [3.9], relative_tolerance=0.05) == [None]


def test_match_modes_by_shape_keeps_to_the_mode_family():
    ref_shapes = np.array([[0.71, 1.0, 0.71], [0.71, -1.0, 0.71]]).T        # columns: modes
    peaks_hz = [30.9, 31.2, 60.0]
    shapes = [[1.0, 0.0, -1.0], [0.7, -1.0, 0.72], [0.7, 1.0, 0.7]]         # II-like, III-like, I-like
    # by frequency alone 30.9 Hz (the II-like shape) would be "mode III" at 31.0 Hz
    assert study.match_modes(peaks_hz, [31.0]) == [0]
    got = study.match_modes_by_shape(peaks_hz, shapes, [61.0, 31.0], ref_shapes, relative_tolerance=0.02,
                                     min_mac=0.9)
    assert got == [2, 1]
    # no family member within the tolerance: None, even if another shape is nearer
    assert study.match_modes_by_shape(peaks_hz, shapes, [30.0], ref_shapes[:, 1:], relative_tolerance=0.02,
                                      min_mac=0.9) == [None]
    # each reference on its own: one peak can serve two references of the same shape
    twice = study.match_modes_by_shape(peaks_hz, shapes, [31.0, 31.3], np.column_stack([ref_shapes[:, 1]] * 2),
                                       relative_tolerance=0.02, min_mac=0.9)
    assert twice == [1, 1]
    assert study.match_modes_by_shape([], [], [31.0], ref_shapes, relative_tolerance=0.02, min_mac=0.9) == [None]


def test_mode_rows_name_peaks_and_explain_undetected_modes(settings):
    x = modal_record([MODES[0], (12.0, 0.01, 0.01, [0.71, -1.0, 0.71])], seed=4)
    res = identify(add_noise(x, 0.3, seed=4), FS, X_SENSORS, settings=settings)
    ref = study.ReferenceModes(("I", "III"), (2.0, 12.0), ((0.71, 1.0, 0.71), (0.71, -1.0, 0.71)),
                               tuple(X_SENSORS))
    rows = study.mode_rows(res, ref, noise_level=0.3)
    assert [(r.noise_level, r.mode, r.status) for r in rows] == [(0.3, "I", "detected"), (0.3, "III", "undetected")]
    assert rows[1].frequency_hz is None and rows[1].shape is None and rows[1].mac_theory is None
    assert rows[1].candidate_hz is not None
    assert (rows[1].prominence_ratio <= rows[1].prominence_threshold
            or rows[1].coherence_mac <= rows[1].coherence_threshold)
    assert rows[0].mac_theory == pytest.approx(float(mac(np.array(rows[0].shape), np.array(ref.shapes[0]))))
    # without a reference the detected peaks are numbered
    assert [(r.mode, r.status) for r in study.mode_rows(res, None, noise_level=0.3)] == [("P1", "detected")]


def test_table_csv_json_and_comparison(clean, settings, tmp_path, paper_results):
    table = study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0, 0.2], seed=5, settings=settings,
                                  reference=REF)
    assert [(r.noise_level, r.mode, r.status) for r in table.rows if r.mode != "unmatched"] == [
        (0.0, "I", "detected"), (0.0, "II", "detected"), (0.0, "III", "detected"),
        (0.2, "I", "detected"), (0.2, "II", "detected"), (0.2, "III", "detected")]
    assert [r.frequency_hz for r in table.rows if r.mode == "unmatched"] == pytest.approx([6.6, 6.6])
    assert all(r.mac_theory > 0.99 for r in table.rows if r.status == "detected" and r.mode != "unmatched")
    assert table.frequency("II", 0.2) == table.row("II", 0.2).frequency_hz and table.shape("IV", 0.0) is None
    path = table.to_csv(tmp_path / "t.csv")
    back = csvio.read_table_csv(path)
    assert len(back) == len(table.rows)
    assert back[0]["frequency_hz"] == table.rows[0].frequency_hz and back[0]["mode"] == "I"
    assert set(back[0]) >= {"noise_level", "method", "mode", "frequency_hz", "damping_ratio", "status", "mac",
                            "shape_x7.5", "shape_x15", "shape_x22.5", "reference_x7.5"}
    assert list(back[0]) == table.columns()
    d = json.loads(table.to_json())
    assert d["identifications"][1]["thresholds"]["prominence_ratio"] == table.identifications[1].prominence_threshold
    # the noise label is attached where the table is built
    assert [i["noise_level"] for i in d["identifications"]] == [0.0, 0.2]
    assert d["settings"] == settings.to_dict() and d["reference"]["labels"] == ["I", "II", "III"]
    # the comparison runs on a table read back from CSV as on the object
    a = compare_with_paper(table, paper_results)
    b = compare_with_paper(back, paper_results, sensor_x_m=X_SENSORS, freq_tol_hz=2 * table.resolution_hz)
    assert a == b
    # levels the paper has and the table lacks are reported as missing, not as agreement
    miss = [c for c in a if c["noise_level"] == 0.1]
    assert miss and all(c["ours"] is None and c["ours_detected"] is None and not c["within_tolerance"] for c in miss)


def test_csv_and_json_helpers(tmp_path):
    assert csvio.optional_number("1.5") == 1.5 and csvio.optional_number("") is None
    assert csvio.optional_number("nan") is None and csvio.optional_number("I") is None
    assert json.loads(csvio.json_text({1: np.float64(np.inf), "a": np.arange(2), "b": (np.int64(3),)})) == {
        "1": None, "a": [0, 1], "b": [3]}
    text = csvio.csv_text(["x", "mode"], [[0.1 + 0.2, "I"], [None, "II"]])
    assert text == "x,mode\n0.30000000000000004,I\n,II\n"                 # every digit, None empty
    (tmp_path / "t.csv").write_text(text)
    assert csvio.read_table_csv(tmp_path / "t.csv") == [{"x": 0.1 + 0.2, "mode": "I"}, {"x": None, "mode": "II"}]
    with pytest.raises(InputFileError, match="cannot read result table"):
        csvio.read_table_csv(tmp_path / "missing.csv")


def test_identify_levels_checks_its_inputs(clean, settings):
    with pytest.raises(ParameterError, match=r"noise levels\[1\] = -0.2"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0, -0.2], seed=1, settings=settings)
    with pytest.raises(ParameterError, match="seed"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.1], settings=settings)
    ref2 = study.ReferenceModes(("I",), (2.0,), ((1.0, 1.0),), (7.5, 15.0))
    with pytest.raises(ParameterError, match="reference modes: given at 2 positions for 3 channels"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=settings, reference=ref2)


def test_identify_record_names_the_paper_modes(tmp_path, settings):
    rec = Record.load(paper_like_record(tmp_path / "run.npz", duration_s=200.0))
    st = settings.replace(resolution_hz=0.1)
    table = study.identify_record(rec, noise_levels=[0.0], settings=st, source="synthetic")
    assert table.source == "synthetic" and table.seed == rec.seed and table.vehicle is not None
    assert [r.status for r in table.rows if r.mode in ("I", "II", "III")] == ["detected"] * 3
    assert [r.mode for r in table.rows if r.status == "vehicle"] == ["vehicle"]
    np.testing.assert_allclose(table.reference.frequencies_hz, [3.896, 14.95, 31.61], atol=0.01)
    without = study.identify_record(rec, noise_levels=[0.0], settings=st, vehicle=False)
    assert without.vehicle is None and not any(r.status == "vehicle" for r in without.rows)


def test_identify_record_rejects_unusable_records(tmp_path, settings):
    rec = Record.load(paper_like_record(tmp_path / "run.npz", duration_s=60.0))
    bad = Record(**{**rec.__dict__, "params": "{not json"})
    with pytest.raises(InputFileError, match="run: its params field is not valid JSON"):
        study.identify_record(bad, settings=settings, source="run")
    bad = Record(**{**rec.__dict__, "sensor_x": rec.sensor_x[:2]})
    with pytest.raises(InputFileError, match="sensor_x has 2 positions but vehicle_acc has 3 channels"):
        study.identify_record(bad, settings=settings)
    bad = Record(**{**rec.__dict__, "vehicle_acc": np.array([["a", "b", "c"]] * 5)})
    with pytest.raises(InputFileError, match="vehicle_acc = .*must be a numeric array"):
        study.identify_record(bad, settings=settings)
    bad = Record(**{**rec.__dict__, "fs": -1.0})
    with pytest.raises(InputFileError, match="record: fs = -1: must be a number > 0"):
        study.identify_record(bad, settings=settings)
    # a record too short for the resolution: the message names the record
    with pytest.raises(ParameterError, match="short: .*finest resolution"):
        study.identify_record(rec, settings=settings.replace(resolution_hz=0.001), source="short")


def test_reference_modes_and_the_parked_wheels():
    p = parameters.paper()
    ref = study.reference_modes(p.bridge, X_SENSORS, 4)
    assert ref.labels == ("I", "II", "III", "IV") and ref.sensor_x_m == tuple(X_SENSORS)
    # the parked wheels' mass lowers modes I-III a little; mode IV has its nodes at the cars
    from vbi import beam
    wheels = vehicles.parked_wheel_mass_matrix(p.bridge, X_SENSORS, p.instrumented.wheel_mass_kg)
    f_w = beam.modes(p.bridge, 4, extra_mass=wheels)[0]
    f_0 = np.array(ref.frequencies_hz)
    assert np.all(f_w[:3] < f_0[:3]) and np.all(f_w > 0.999 * f_0)
    assert f_w[3] == pytest.approx(f_0[3], rel=1e-9)


# --------------------------------------------------------------------------- methods
def test_identify_levels_by_three_methods_on_known_modes(brief_record):
    # the brief's synthetic record (1400 s at 500 Hz, modes of the paper with known damping)
    from known_modes import MODES as KNOWN, SENSOR_X
    from vbi.oma.settings import load_settings
    ref = study.ReferenceModes(("I", "II", "III"), tuple(m[0] for m in KNOWN), tuple(tuple(m[3]) for m in KNOWN),
                               tuple(SENSOR_X), damping_ratios=tuple(m[1] for m in KNOWN))
    table = study.identify_levels(brief_record, 500.0, SENSOR_X, settings=load_settings(), noise_levels=[0.0],
                                  reference=ref, methods=("fdd", "efdd", "ssi"))
    assert table.methods == ("fdd", "efdd", "ssi")
    got = {(r.method, r.mode): r for r in table.rows if r.mode in ref.labels}
    assert len(got) == 9 and all(r.status == "detected" for r in got.values())
    for (f, z, _, _), lab in zip(KNOWN, ref.labels):
        assert got["fdd", lab].damping_ratio is None and got["fdd", lab].reference_damping_ratio == z
        for method in ("efdd", "ssi"):
            r = got[method, lab]
            assert abs(r.frequency_hz - f) < 0.005 * f, (method, lab, r.frequency_hz)
            assert abs(r.damping_ratio - z) < 0.002, (method, lab, r.damping_ratio)     # one 1400-s record
            assert r.mac > r.mac_threshold and table.damping(lab, 0.0, method) == r.damping_ratio
    cols = table.columns()
    assert cols[:4] == ["noise_level", "method", "mode", "status"] and "damping_ratio" in cols
    assert [c for c in cols if c.startswith("shape_")] == ["shape_x7.5", "shape_x15", "shape_x22.5"]
    assert {r["method"] for r in table.records()} == {"fdd", "efdd", "ssi"}


def test_methods_and_their_settings_are_checked(clean, settings):
    with pytest.raises(ParameterError, match=r"method = 'pca': must be one of fdd, efdd, ssi"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=settings, methods="pca")
    with pytest.raises(ParameterError, match=r"method\[1\] = 'x': must be one of fdd, efdd, ssi"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=settings, methods=["fdd", "x"])
    with pytest.raises(ParameterError, match=r"method = \['fdd', 'fdd'\]: must be each of"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=settings, methods=["fdd", "fdd"])
    with pytest.raises(ParameterError, match=r"method = \[\]: must be one or more of"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=settings, methods=[])
    # SSI orders that the Toeplitz matrix cannot hold
    bad = settings.replace(ssi=dict(settings.ssi, max_order=130, decimation=1))
    with pytest.raises(ParameterError, match=r"ssi.max_order = 130: must be <= channels x \(block_rows - 1\)"):
        study.identify_levels(clean, FS, X_SENSORS, noise_levels=[0.0], settings=bad, methods="ssi")
    # a record too short for the EFDD resolution
    with pytest.raises(ParameterError, match=r"efdd.resolution_hz = 0.02: .*finest resolution this record allows"):
        study.identify_levels(clean[:2000], FS, X_SENSORS, noise_levels=[0.0], settings=settings.replace(
            resolution_hz=0.5), methods=("fdd", "efdd"))
    # and the settings file's sections name the key
    with pytest.raises(ParameterError, match=r"ssi.decimation = 0: must be an integer >= 1"):
        settings.replace(ssi=dict(settings.ssi, decimation=0))
    with pytest.raises(ParameterError, match=r"efdd.amplitude_range = \[0.2, 0.9\]: must be \[high, low\]"):
        settings.replace(efdd=dict(settings.efdd, amplitude_range=[0.2, 0.9]))
