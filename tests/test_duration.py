"""vbi.duration (how long to park) and vbi.inspection (its per-seed Monte Carlo)."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from vbi import duration as D
from vbi import inspection as I
from vbi.errors import ParameterError
from vbi.oma.fdd import normalise_shape
from vbi.oma.settings import load_settings
from vbi.oma.study import ReferenceModes, identify_levels

sys.path.insert(0, str(Path(__file__).parent / "oma"))
from known_modes import MODES, SENSOR_X, synthetic_record  # noqa: E402

FS = 500.0  # the simulation rate: SSI-cov decimates by 5 to 100 Hz


def known_reference():
    shapes = normalise_shape(np.array([m[3] for m in MODES]), SENSOR_X)
    return ReferenceModes(labels=("I", "II", "III"), frequencies_hz=tuple(m[0] for m in MODES),
                          shapes=tuple(tuple(s) for s in shapes), sensor_x_m=tuple(SENSOR_X))


@pytest.fixture(scope="module")
def record():
    return synthetic_record(FS, 400.0, seed=3)


@pytest.fixture(scope="module")
def settings():
    return load_settings()


def test_prefix_samples_clip_to_the_record_and_reject_bad_durations():
    assert D.prefix_samples(1000, 10.0, [1.0, 50.0, 200.0]).tolist() == [10, 500, 1000]
    for bad in ([], [0.0], [-1.0], "60"):
        with pytest.raises(ParameterError, match="durations_s"):
            D.prefix_samples(1000, 10.0, bad)


def test_vehicles_passed_counts_exits_up_to_and_including_t():
    t_off = [5.0, 1.0, 3.0, 3.0, 10.0]
    assert D.vehicles_passed(t_off, [0.5, 1.0, 3.0, 9.9, 10.0, 99.0]).tolist() == [0, 1, 3, 4, 5, 5]


def test_longest_prefix_is_the_record_identified_with_the_same_noise(record, settings):
    ref = known_reference()
    rows = D.identify_prefixes(record, FS, SENSOR_X, durations_s=[100.0, 1e4], settings=settings, reference=ref,
                               noise_levels=[0.3], seed=5, methods=["fdd", "ssi"],
                               reference_damping=[m[1] for m in MODES], labels={"seed": 5, "roughness_class": "A"})
    assert len(rows) == 2 * 1 * 2 * 3
    full = identify_levels(record, FS, SENSOR_X, settings=settings, noise_levels=[0.3], seed=5, reference=ref)
    for r in rows:
        assert r.seed == 5 and r.roughness_class == "A" and r.noise_level == 0.3
    longest = [r for r in rows if r.duration_s == 400.0 and r.method == "fdd"]
    for r in longest:  # noise on the whole record, then cut: the whole prefix is identify_levels' record
        assert r.frequency_hz == full.frequency(r.mode, 0.3)
    ssi = [r for r in rows if r.duration_s == 400.0 and r.method == "ssi"]
    for r, (f, z, _, _) in zip(ssi, MODES):  # known modes: SSI finds them with their damping
        assert r.detected and r.frequency_error == pytest.approx(r.frequency_hz / f - 1)
        assert abs(r.frequency_hz / f - 1) < 0.01 and abs(r.damping_error) < 0.003 and r.mac > 0.99
    assert all(r.damping_ratio is None for r in rows if r.method == "fdd")


def test_bad_methods(record, settings):
    with pytest.raises(ParameterError, match="methods = 'mac': must be one of fdd, efdd, ssi"):
        D.identify_prefixes(record, FS, SENSOR_X, durations_s=[100.0], settings=settings,
                            reference=known_reference(), methods=["mac"])


def _row(seed, t, mode, hit, cls="A", p=0.1):
    return D.DurationRow(duration_s=t, n_vehicles=int(t), noise_level=p, method="fdd", mode=mode, detected=hit,
                         frequency_hz=3.9 if hit else None, reference_hz=3.9, frequency_error=0.01 * seed if hit else None,
                         mac=1.0 if hit else None, damping_ratio=None, reference_damping=None, damping_error=None,
                         seed=seed, roughness_class=cls)


def test_summarise_and_shortest_duration():
    rows = []
    for seed in range(20):
        for t, n_hit in ((60.0, 10), (120.0, 19), (240.0, 20), (1431.0, 20)):
            rows += [_row(seed, t, m, seed < n_hit if m == "III" else True) for m in ("I", "II", "III")]
    s = D.summarise(rows, nominal_durations_s=[60, 120, 240, 1440])
    iii = {d["duration_s"]: d for d in s if d["mode"] == "III"}
    assert sorted(iii) == [60.0, 120.0, 240.0, 1440.0]
    assert iii[60.0]["probability"] == 0.5 and iii[120.0]["probability"] == 0.95 and iii[120.0]["n"] == 20
    assert (iii[60.0]["ci_low"], iii[60.0]["ci_high"]) == pytest.approx((0.2993, 0.7007), abs=1e-4)  # Wilson 10/20
    assert iii[1440.0]["mean_duration_s"] == 1431.0
    assert iii[60.0]["frequency_error_median"] == pytest.approx(0.045)  # seeds 0..9 hit: 0.00 ... 0.09
    assert D.shortest_duration(s, roughness_class="A", noise_level=0.1) == 120.0
    assert D.shortest_duration(s, roughness_class="A", noise_level=0.1, probability=0.99) == 240.0
    assert D.shortest_duration(s, roughness_class="B", noise_level=0.1) is None


def test_inspection_file_loads_and_bad_entries_are_named(tmp_path):
    c = I.load_inspection()
    assert len(c.seeds) >= 20 and c.seeds[0] == 1 and set(c.roughness_classes) == {"A", "B", "C"}
    assert c.duration["durations_s"][0] == 60 and c.params_file.is_file()
    text = I.default_inspection_path().read_text()
    for old, new, match in (("count: 20", "count: 0", "seeds.count = 0"),
                            ("[A, B, C]", "[A, X]", r"roughness_classes\[1\] = 'X'"),
                            ("params_file: paper.yaml", "params_file: nope.yaml", "params_file = 'nope.yaml'"),
                            ("keep_records: vehicle", "keep_records: vehicle\nextra: 1", "extra: unknown key"),
                            ("keep_records: vehicle", "keep_records: bridge", "keep_records = 'bridge': must be one of none, vehicle, all")):
        for name in ("paper.yaml", "identification.yaml", "sensors.yaml"):
            (tmp_path / name).write_text((I.default_inspection_path().parent / name).read_text())
        p = tmp_path / "inspection.yaml"
        p.write_text(text.replace(old, new))
        with pytest.raises(ParameterError, match=match):
            I.load_inspection(p)


def test_summaries_round_trip(tmp_path):
    assert I.read_summary("07_x", tmp_path) is None
    I.write_summary("07_x", {"a": np.float64(1.5), "b": [1, None]}, tmp_path)
    assert I.read_summary("07_x", tmp_path) == {"a": 1.5, "b": [1, None]}
    assert json.loads(I.summary_path("07_x", tmp_path).read_text())["a"] == 1.5
    small, full = [{"seed": 1}], [{"seed": 1}, {"seed": 2}]
    ks, kf = I.work_digest(small), I.work_digest(full)
    assert ks != kf and I.work_digest([{"seed": 1}]) == ks
    I.write_summary("07_x", {"n": 1}, tmp_path, key=ks)
    I.write_summary("07_x", {"n": 2}, tmp_path, key=kf)  # a smoke run does not replace the full one
    assert I.read_summary("07_x", tmp_path, key=ks) == {"n": 1} and I.read_summary("07_x", tmp_path, key=kf) == {"n": 2}
    assert I.read_summary("07_x", tmp_path) == {"a": 1.5, "b": [1, None]}


def test_each_modes_duration_and_the_mode_that_sets_it():
    from vbi import field_answers as F
    results = []
    for seed in range(20):
        rows = []
        for t in (60.0, 120.0, 240.0, 1431.0):
            need = {"I": 60.0, "II": 120.0, "III": 240.0}  # mode III is found from 240 s on only
            rows += [_row(seed, t, m, t >= need[m] or seed < 10).to_dict() for m in ("I", "II", "III")]
            rows += [_row(seed, t, m, m == "I", p=0.3).to_dict() for m in ("I", "II", "III")]
        results.append({"roughness_class": "A", "seed": seed, "duration_rows": rows})
    kw = dict(nominal_durations_s=[60, 120, 240, 1440], modes=["I", "II", "III"], probability=0.95)
    per = F.mode_durations(results, **kw)
    assert per[("A", 0.1)] == {"I": 60.0, "II": 120.0, "III": 240.0}
    assert per[("A", 0.3)] == {"I": 60.0, "II": None, "III": None}
    assert F.limiting_modes(per) == {("A", 0.1): ["III"], ("A", 0.3): ["II", "III"]}
    both = F.shortest_durations(results, **kw)
    assert both[("A", 0.1)]["duration_s"] == 240.0 and both[("A", 0.3)] is None


@pytest.mark.slow
def test_one_short_seed_end_to_end(tmp_path):
    c = I.load_inspection()
    work = I.items(c, classes=["A"], seeds=[7], durations_s=[60.0, 120.0], noise_levels=[0.1], methods=["fdd", "ssi"])
    for it in work:  # a short record: 80 vehicles
        it["params"]["traffic"]["n_vehicles"] = 80
    (res,) = I.run(work, jobs=1, cache_dir=tmp_path)
    assert res["seed"] == 7 and res["n_vehicles"] == 80 and res["record_duration_s"] > 120
    d = res["duration_rows"]
    assert len(d) == 2 * 1 * 2 * 3 and {r["method"] for r in d} == {"fdd", "ssi"}
    assert [r["n_vehicles"] for r in d if r["method"] == "fdd" and r["mode"] == "I"][0] < 80
    first = {r["mode"]: r for r in d if r["duration_s"] == 120.0 and r["method"] == "fdd"}
    assert first["I"]["detected"] and abs(first["I"]["frequency_error"]) < 0.02
    s = {r["sensor"] for r in res["sensor_rows"]}
    assert s == set(c.sensor["presets"])
    assert len(res["density_rows"]) == 3 * len(c.sensor["densities_ug_rthz"])
    assert len(res["dynamic_range"]["required_db"]) == 3
    assert len(list((tmp_path / "montecarlo").glob("*.pkl"))) == 1
    assert I.run(work, jobs=1, cache_dir=tmp_path)[0] == res  # read back from the cache
