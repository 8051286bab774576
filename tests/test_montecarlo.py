"""Monte Carlo fan-out (vbi.montecarlo) and its statistics (vbi.oma.montecarlo_stats)."""
from __future__ import annotations

import os
import pickle

import numpy as np
import pytest

from vbi import montecarlo, montecarlo_study

CALLS_ENV = "VBI_TEST_MC_CALLS"


def draw(item):
    """A seeded task: the numbers depend on the item alone (and the calls are counted in a file)."""
    log = os.environ.get(CALLS_ENV)
    if log:
        with open(log, "a") as f:
            f.write(f"{item['seed']}\n")
    rng = np.random.default_rng(item["seed"])
    return {"seed": item["seed"], "x": rng.standard_normal(item["n"]), "pid": os.getpid()}


def _items(n=5):
    return [{"seed": s, "n": 4} for s in range(n)]


def test_map_seeds_order_and_determinism_across_jobs(tmp_path):
    a = montecarlo.map_seeds(draw, _items(), jobs=1, progress=False, cache_dir=tmp_path / "a")
    b = montecarlo.map_seeds(draw, _items(), jobs=2, progress=False, cache_dir=tmp_path / "b")
    assert [r["seed"] for r in a] == list(range(5)) == [r["seed"] for r in b]
    for ra, rb in zip(a, b):
        np.testing.assert_array_equal(ra["x"], rb["x"])
        np.testing.assert_array_equal(ra["x"], np.random.default_rng(ra["seed"]).standard_normal(4))
    assert len({r["pid"] for r in b}) >= 1 and all(r["pid"] != os.getpid() for r in b)  # ran in workers


def test_map_seeds_cache_hit_on_rerun(tmp_path, monkeypatch):
    log = tmp_path / "calls.txt"
    monkeypatch.setenv(CALLS_ENV, str(log))
    first = montecarlo.map_seeds(draw, _items(3), jobs=2, progress=False, cache_dir=tmp_path)
    assert sorted(log.read_text().split()) == ["0", "1", "2"]
    files = sorted((tmp_path / montecarlo.SUBDIR).glob("*.pkl"))
    assert len(files) == 3
    again = montecarlo.map_seeds(draw, _items(4), jobs=2, progress=False, cache_dir=tmp_path)
    assert sorted(log.read_text().split()) == ["0", "1", "2", "3"]       # only the new item ran
    for r1, r2 in zip(first, again):
        np.testing.assert_array_equal(r1["x"], r2["x"])
    assert again[0]["pid"] == first[0]["pid"]                           # the stored result itself
    # a damaged entry is recomputed, not trusted
    files[0].write_bytes(b"not a pickle")
    montecarlo.map_seeds(draw, _items(4), jobs=1, progress=False, cache_dir=tmp_path)
    assert len(log.read_text().split()) == 5
    # cache=False computes everything and stores nothing new
    montecarlo.map_seeds(draw, [{"seed": 9, "n": 4}], jobs=1, progress=False, cache=False, cache_dir=tmp_path)
    assert len(list((tmp_path / montecarlo.SUBDIR).glob("*.pkl"))) == 4


def test_keys_follow_content_task_and_code():
    k = montecarlo.result_key(draw, {"seed": 1, "n": 4}, code="c")
    assert k == montecarlo.result_key(draw, {"n": 4, "seed": 1}, code="c")        # dict order
    assert k != montecarlo.result_key(draw, {"seed": 2, "n": 4}, code="c")
    assert k != montecarlo.result_key(draw, {"seed": 1, "n": 4}, code="d")
    assert k != montecarlo.result_key(_items, {"seed": 1, "n": 4}, code="c")
    a = montecarlo.item_digest({"x": np.arange(3.0)})
    assert a == montecarlo.item_digest({"x": np.arange(3.0)}) != montecarlo.item_digest({"x": np.arange(3)})
    assert montecarlo.item_digest((1, 2)) == montecarlo.item_digest([1, 2])
    with pytest.raises(TypeError):
        montecarlo.item_digest({"f": object()})
    with pytest.raises(TypeError):
        montecarlo.task_name(lambda x: x)
    assert pickle.loads(pickle.dumps(draw)) is draw


# --------------------------------------------------------------------------- statistics
def test_wilson_interval_known_values():
    from vbi.oma.montecarlo_stats import wilson_interval
    # Brown, Cai & DasGupta (2001) / textbook values, 95 %
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=5e-5)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(3.8415 / 13.8415, abs=1e-4)       # z^2 / (n + z^2)
    lo, hi = wilson_interval(50, 50)
    assert hi == 1.0 and lo == pytest.approx(50 / (50 + 1.959964 ** 2), abs=1e-6)
    assert wilson_interval(81, 263) == pytest.approx((0.2553, 0.3662), abs=5e-4)  # by hand from the formula
    a, b = wilson_interval(5, 10, 0.99)
    assert a < 0.2366 and b > 0.7634
    from vbi.errors import ParameterError
    with pytest.raises(ParameterError, match="k = 11"):
        wilson_interval(11, 10)


def test_percentile_and_tables():
    from vbi.oma import montecarlo_stats as ms
    assert ms.percentile_of(3.0, [1, 2, 3, 4, 5]) == 50.0
    assert ms.percentile_of(0.0, [1, 2]) == 0.0 and ms.percentile_of(9.0, [1, 2, np.nan]) == 100.0
    assert np.isnan(ms.percentile_of(np.nan, [1, 2]))
    rows = [{"definition": "std", "roughness_class": "A", "method": "fdd", "mode": "I", "noise_level": 0.0,
             "detected": i < 7, "frequency_hz": 4.0, "damping_ratio": 0.02, "seed": i} for i in range(10)]
    (t,) = ms.detection_table(rows)
    assert (t["n"], t["detected"], t["rate"]) == (10, 7, 0.7)
    assert (t["low"], t["high"]) == ms.wilson_interval(7, 10)
    e = ms.errors(rows, {"I": (3.9, 0.01)})
    assert len(e) == 7 and e[0]["frequency_error_pct"] == pytest.approx(100 * 0.1 / 3.9)
    assert e[0]["damping_error_pp"] == pytest.approx(1.0)


# --------------------------------------------------------------------------- the study, tiny
@pytest.mark.slow
def test_tiny_monte_carlo_end_to_end(tmp_path):
    from vbi import parameters
    from vbi.oma import montecarlo_stats as ms
    from vbi.oma.settings import load_settings
    spec = montecarlo_study.load_study()
    spec = montecarlo_study.StudySpec(**{**spec.__dict__, "seeds": (1, 2), "classes": ("A",), "noise_levels": (0.0, 0.3)})
    params = parameters.load(parameters.default_path())
    cs = montecarlo_study.cases(spec, params, load_settings(), duration_s=120.0)
    rows = montecarlo_study.run_study(cs, jobs=2, progress=False, cache_dir=tmp_path)
    assert len(rows) == 2 * 2 * 2 * 3 * 3              # seeds x levels x definitions x methods x modes
    again = montecarlo_study.run_study(cs, jobs=1, progress=False, cache_dir=tmp_path)
    np.testing.assert_array_equal([r["frequency_hz"] for r in again], [r["frequency_hz"] for r in rows])
    # several lists in one pool: each list's rows, as run_study gives them (here from the cache)
    first, second = montecarlo_study.run_groups([cs[1:], cs[:1]], jobs=2, progress=False, cache_dir=tmp_path)
    assert [r["seed"] for r in first] == [2] * (len(rows) // 2) and [r["seed"] for r in second] == [1] * (len(rows) // 2)
    np.testing.assert_array_equal([r["frequency_hz"] for r in second + first], [r["frequency_hz"] for r in rows])
    # no noise: the same identification for both definitions
    z_std = [r for r in rows if r["noise_level"] == 0 and r["definition"] == "std"]
    z_pk = [r for r in rows if r["noise_level"] == 0 and r["definition"] == "peak"]
    np.testing.assert_array_equal([r["frequency_hz"] for r in z_std], [r["frequency_hz"] for r in z_pk])
    truth = montecarlo_study.truth(params)
    assert truth["I"][0] == pytest.approx(3.8946, abs=5e-4) and truth["II"][1] == pytest.approx(0.00661, abs=2e-4)
    # mode I at no noise: found by every method, close to the coupled system's mode
    for m in ("fdd", "efdd", "ssi"):
        hits = ms.select(rows, method=m, mode="I", noise_level=0.0, definition="std")
        assert all(r["detected"] for r in hits), m
        for e in ms.errors(hits, truth):
            assert abs(e["frequency_error_pct"]) < 1.0 and e["mac"] > 0.99
            if m == "ssi":
                assert abs(e["damping_error_pp"]) < 0.5


def test_study_file_and_its_mistakes(tmp_path):
    from vbi.errors import VbiError
    spec = montecarlo_study.load_study()
    assert len(spec.seeds) >= 50 and spec.seeds[:3] == (1, 2, 3) and set("ABC") <= set(spec.classes)
    assert spec.noise_levels == (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6) and set(spec.methods) == {"fdd", "efdd", "ssi"}
    assert montecarlo_study.study_seeds(3) == (1, 2, 3)
    text = montecarlo_study.default_study_path().read_text()
    bad = tmp_path / "mc.yaml"
    bad.write_text(text.replace("methods: [fdd, efdd, ssi]", "methods: [fdd, music]"))
    with pytest.raises(VbiError, match=r"methods\[1\] = 'music'"):
        montecarlo_study.load_study(bad)
    bad.write_text(text.replace("count: 50", "count: 0"))
    with pytest.raises(VbiError, match="seeds.count = 0"):
        montecarlo_study.load_study(bad)
    bad.write_text(text.replace("channels: vehicle", "channels: bridge"))
    with pytest.raises(VbiError, match="keep_records.channels = 'bridge'"):
        montecarlo_study.load_study(bad)
    # the first keep_records.seeds seeds of each class keep their vehicle channels, the rest none
    from vbi import parameters
    from vbi.oma.settings import load_settings
    cs = montecarlo_study.cases(spec, parameters.paper(), load_settings(), seeds=(spec.keep_record_seeds,
                                                                                spec.keep_record_seeds + 1))
    assert [c.keep_record for c in cs] == ["vehicle", "none"] * len(spec.classes)


def test_workers_keep_the_memory_they_free():
    """In a fresh process (the setting lasts for the process): a freed 41 MB block is reused,
    so allocating it again faults no pages in (above 32 MB glibc would map it afresh each time)."""
    import subprocess
    import sys
    code = """
import resource, sys
import numpy as np
from vbi import montecarlo
ok = montecarlo.retain_freed_memory()
a = np.ones((1_700_000, 3)); del a
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(5):
    b = np.ones((1_700_000, 3)); del b
print(ok, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    if not sys.platform.startswith("linux"):
        assert out[0] == "False"
        return
    assert out[0] == "True"
    assert int(out[1]) < 50         # without it, each allocation maps fresh zeroed pages: ~1,300 faults here
