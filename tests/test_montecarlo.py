"""Monte Carlo fan-out (vbi.montecarlo) and its statistics (vbi.oma.montecarlo_stats)."""
from __future__ import annotations

import os
import pickle

import numpy as np
import pytest

from vbi import montecarlo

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
