"""vbi.cache: keys, hits, corrupt/stale entries, concurrency.  A fake simulate is injected,
so these tests do not depend on vbi.simulation."""
from __future__ import annotations

import importlib
import json
import multiprocessing
import os
import sys
import time
import types
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import vbi
from vbi import cache, parameters
from vbi.errors import InputFileError, ParameterError
from vbi.record import Record


@dataclass(frozen=True)
class FakeTraffic:
    vehicle_class: np.ndarray
    entry_time_s: np.ndarray


class FakeSimulate:
    """Deterministic stand-in for vbi.simulation.simulate that counts its calls."""

    def __init__(self, delay_s: float = 0.0, counter: Path | None = None):
        self.calls = []
        self.delay_s = delay_s
        self.counter = counter

    def __call__(self, params, traffic=None, profile=None, *, duration_s=None, progress=False):
        self.calls.append((params, traffic, profile, duration_s, progress))
        if self.counter is not None:
            with open(self.counter, "a") as f:
                f.write("x")
        time.sleep(self.delay_s)
        rng = np.random.default_rng(params.seed)
        n = 200
        x = np.asarray(params.instrumented.positions_m)
        return Record(fs=1.0 / params.integration.dt_s, vehicle_acc=rng.standard_normal((n, x.size)),
                      sensor_x=x, bridge_acc=rng.standard_normal((n, x.size)),
                      bridge_disp=rng.standard_normal((n, x.size)) * 1e-4, bridge_x=x,
                      seed=params.seed, params=parameters.to_json(params), version=vbi.__version__)


@pytest.fixture(scope="module")
def params():
    return parameters.paper()


def _same(a: Record, b: Record) -> None:
    assert a.fs == b.fs and a.seed == b.seed and a.params == b.params and a.version == b.version
    for k in ("vehicle_acc", "sensor_x", "bridge_acc", "bridge_disp", "bridge_x"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))


def test_miss_then_hit_writes_record_and_sidecar(tmp_path, params):
    sim = FakeSimulate()
    first = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim)
    second = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim)
    assert len(sim.calls) == 1
    _same(first, second)

    npz = cache.cache_path(params, cache_dir=tmp_path)
    key = npz.stem
    assert npz.is_file() and len(key) == 64
    meta = json.loads(npz.with_suffix(".json").read_text())
    assert meta["key"] == key
    assert meta["version"] == vbi.__version__
    assert meta["params"] == parameters.to_dict(params)
    assert meta["npz_sha256"] == cache._sha256_file(npz)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{key}.json", f"{key}.lock", f"{key}.npz"], \
        "temporary files left behind"


def test_key_depends_on_parameters_version_and_duration(monkeypatch, params):
    k = cache.cache_key(params)
    assert cache.cache_key(params) == k
    assert cache.cache_key(parameters.override(params, seed=params.seed + 1)) != k
    assert cache.cache_key(parameters.override(params, roughness__iso_class="A")) != k
    assert cache.cache_key(params, duration_s=10.0) != k
    monkeypatch.setattr(cache, "__version__", "999.0")
    assert cache.cache_key(params) != k


def test_key_uses_traffic_content_not_identity(params):
    t1 = FakeTraffic(np.array(["car", "truck"]), np.array([0.0, 1.5]))
    t2 = FakeTraffic(np.array(["car", "truck"]), np.array([0.0, 1.5]))
    t3 = FakeTraffic(np.array(["car", "truck"]), np.array([0.0, 1.6]))
    assert cache.cache_key(params, t1) == cache.cache_key(params, t2)
    assert cache.cache_key(params, t1) != cache.cache_key(params, t3)
    assert cache.cache_key(params, t1) != cache.cache_key(params)
    assert cache.cache_key(params, None, t1) != cache.cache_key(params, t1), "profile and traffic slots differ"


def test_traffic_and_profile_are_passed_through(tmp_path, params):
    sim = FakeSimulate()
    t = FakeTraffic(np.array(["car"]), np.array([0.0]))
    cache.cached_simulate(params, t, None, cache_dir=tmp_path, simulate=sim, duration_s=12.0, progress=True)
    (_, traffic, profile, duration, progress), = sim.calls
    assert traffic is t and profile is None and duration == 12.0 and progress is True


@pytest.mark.parametrize("damage", ["truncate_npz", "garbage_npz", "garbage_sidecar", "no_sidecar",
                                    "hash_mismatch", "stale_version", "stale_code"])
def test_bad_entry_is_removed_and_recomputed(tmp_path, params, damage):
    sim = FakeSimulate()
    cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim)
    npz = cache.cache_path(params, cache_dir=tmp_path)
    side = npz.with_suffix(".json")
    meta = json.loads(side.read_text())
    if damage == "truncate_npz":
        npz.write_bytes(npz.read_bytes()[:100])
    elif damage == "garbage_npz":
        npz.write_bytes(b"not a zip file at all")
    elif damage == "garbage_sidecar":
        side.write_text("{not json")
    elif damage == "no_sidecar":
        side.unlink()
    elif damage == "hash_mismatch":
        side.write_text(json.dumps(dict(meta, npz_sha256="0" * 64)))
    elif damage == "stale_version":
        side.write_text(json.dumps(dict(meta, version="0.0.0")))
    elif damage == "stale_code":
        side.write_text(json.dumps(dict(meta, code="f" * 64)))
    reason = cache.check_entry(npz, npz.stem)
    assert reason is not None and reason.split(":")[0] in ("corrupt", "stale")

    rec = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim)
    assert len(sim.calls) == 2
    assert cache.check_entry(npz, npz.stem) is None
    _same(rec, Record.load(npz))


def test_vehicle_channels_entry_is_its_own_key_and_keeps_only_the_vehicle_channels(tmp_path, params):
    sim = FakeSimulate()
    whole = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim)
    slim = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim, channels="vehicle")
    again = cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim, channels="vehicle")
    assert len(sim.calls) == 2                       # one per kind of entry, then a hit
    np.testing.assert_array_equal(slim.vehicle_acc, whole.vehicle_acc)
    np.testing.assert_array_equal(again.vehicle_acc, whole.vehicle_acc)
    assert slim.bridge_acc.shape == (whole.n_samples, 0) and again.bridge_x.shape == (0,)
    assert cache.cache_key(params, channels="vehicle") != cache.cache_key(params)
    assert len(list(tmp_path.glob("*.npz"))) == 2
    with pytest.raises(ParameterError, match="channels = 'bridge': must be one of all, vehicle"):
        cache.cached_simulate(params, cache_dir=tmp_path, simulate=sim, channels="bridge")


def test_cache_dir_argument_env_and_default(tmp_path, monkeypatch, params):
    monkeypatch.setenv(cache.ENV_VAR, str(tmp_path / "env"))
    assert cache.cache_dir() == tmp_path / "env"
    assert cache.cache_path(params).parent == tmp_path / "env"
    assert cache.cache_dir(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv(cache.ENV_VAR)
    d = cache.cache_dir()
    assert d.name == "vbi" and d.parent.name in (".cache",)

    sim = FakeSimulate()
    monkeypatch.setenv(cache.ENV_VAR, str(tmp_path / "env"))
    cache.cached_simulate(params, simulate=sim)
    assert list((tmp_path / "env").glob("*.npz"))


def test_default_simulate_is_vbi_simulation(tmp_path, monkeypatch, params):
    sim = FakeSimulate()
    if "vbi.simulation" in sys.modules or (Path(vbi.__file__).parent / "simulation.py").is_file():
        simulation = importlib.import_module("vbi.simulation")
        monkeypatch.setattr(simulation, "simulate", sim)
    else:  # the module is not written yet: stand in for it
        fake = types.ModuleType("vbi.simulation")
        fake.simulate = sim
        monkeypatch.setitem(sys.modules, "vbi.simulation", fake)
        monkeypatch.setattr(vbi, "simulation", fake, raising=False)
    cache.cached_simulate(params, cache_dir=tmp_path)
    assert len(sim.calls) == 1


def _worker(cache_dir, counter, out):
    rec = cache.cached_simulate(parameters.paper(), cache_dir=cache_dir,
                                simulate=FakeSimulate(delay_s=0.5, counter=Path(counter)))
    np.save(out, rec.vehicle_acc)


def test_concurrent_processes_simulate_once(tmp_path):
    ctx = multiprocessing.get_context("fork")
    counter = tmp_path / "calls"
    procs = [ctx.Process(target=_worker, args=(tmp_path / "c", str(counter), str(tmp_path / f"r{i}.npy")))
             for i in range(3)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(30)
        assert p.exitcode == 0
    assert counter.read_text() == "x", "the key's lock must let only one process simulate"
    r = [np.load(tmp_path / f"r{i}.npy") for i in range(3)]
    np.testing.assert_array_equal(r[0], r[1])
    np.testing.assert_array_equal(r[0], r[2])


def test_code_digest_follows_imports(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "simulation.py").write_text("from .beam import f\nfrom . import traffic\nimport numpy\n")
    (pkg / "beam.py").write_text("from .parameters import P\ndef f(): return 1\n")
    (pkg / "traffic.py").write_text("x = 1\n")
    (pkg / "parameters.py").write_text("P = 1\n")
    (pkg / "identify.py").write_text("y = 1\n")
    d0 = cache.code_digest(package_dir=pkg)
    (pkg / "identify.py").write_text("y = 2\n")  # not imported by simulation
    assert cache.code_digest(package_dir=pkg) == d0
    (pkg / "parameters.py").write_text("P = 2\n")  # imported through beam
    d1 = cache.code_digest(package_dir=pkg)
    assert d1 != d0
    (pkg / "traffic.py").write_text("x = 2\n")
    assert cache.code_digest(package_dir=pkg) != d1


def test_content_digest():
    assert cache.content_digest(None) is None
    a = cache.content_digest(FakeTraffic(np.array(["car"]), np.array([1.0])))
    b = cache.content_digest(FakeTraffic(np.array(["car"]), np.array([1.0], dtype=np.float32)))
    assert a != b, "dtype enters the digest"
    with pytest.raises(TypeError):
        cache.content_digest(3.0)


def test_cache_folder_that_is_a_file_is_one_error(tmp_path, params):
    (tmp_path / "plain").write_text("")
    with pytest.raises(InputFileError, match=r"plain: cannot use as the simulation cache folder"):
        cache.cached_simulate(params, cache_dir=tmp_path / "plain", simulate=FakeSimulate())


# --------------------------------------------------------------------------- size cap, LRU prune
def _fill(tmp_path, params, seeds):
    """Entries for ``seeds``, last used in that order (use times set, not slept for)."""
    sim = FakeSimulate()
    for i, s in enumerate(seeds):
        p = parameters.override(params, seed=s)
        cache.cached_simulate(p, cache_dir=tmp_path, simulate=sim)
        t = 1e9 + 10 * i
        os.utime(cache.cache_path(p, cache_dir=tmp_path), (t, t))
        os.utime(cache.cache_path(p, cache_dir=tmp_path).with_suffix(".json"), (t, t))
    return sim


def test_parse_size():
    assert cache.parse_size("2G") == 2 * 10**9 and cache.parse_size("500mb") == 5 * 10**8
    assert cache.parse_size("1.5GiB") == int(1.5 * 2**30) and cache.parse_size("0") == 0
    assert cache.parse_size(" 123 ") == 123
    for bad in ("-1", "1x", "", "G", "1e3", "nan"):
        with pytest.raises(ParameterError, match=r"--max-size = .*: must be a size in bytes >= 0"):
            cache.parse_size(bad)


def test_prune_removes_least_recently_used_first(tmp_path, params, monkeypatch):
    monkeypatch.setenv(cache.SIZE_ENV_VAR, "0")                     # no cap while filling
    _fill(tmp_path, params, [1, 2, 3])
    es = cache.entries(tmp_path)
    assert [e.key for e in es] == [cache.cache_path(parameters.override(params, seed=s), cache_dir=tmp_path).stem
                                   for s in (1, 2, 3)]
    one = es[0].size_bytes
    assert cache.info(tmp_path)["size_bytes"] == sum(e.size_bytes for e in es) and cache.info(tmp_path)["entries"] == 3
    # a hit makes seed 1 the most recently used: seed 2 goes first
    sim = FakeSimulate()
    cache.cached_simulate(parameters.override(params, seed=1), cache_dir=tmp_path, simulate=sim)
    assert sim.calls == []
    removed = cache.prune(2 * one + one // 2, cache_dir=tmp_path)
    assert [e.key for e in removed] == [es[1].key]
    assert {e.key for e in cache.entries(tmp_path)} == {es[0].key, es[2].key}
    assert cache.prune(None, cache_dir=tmp_path) == []
    assert len(cache.prune(0, cache_dir=tmp_path)) == 2 and cache.entries(tmp_path) == []


def test_default_cap_applied_after_writes(tmp_path, params, monkeypatch):
    monkeypatch.delenv(cache.SIZE_ENV_VAR, raising=False)
    assert cache.max_size_bytes() == cache.DEFAULT_MAX_SIZE == 2 * 10**9
    sim = FakeSimulate()
    cache.cached_simulate(parameters.override(params, seed=1), cache_dir=tmp_path, simulate=sim)
    one = cache.entries(tmp_path)[0].size_bytes
    monkeypatch.setenv(cache.SIZE_ENV_VAR, str(2 * one))
    for s in (2, 3, 4):
        cache.cached_simulate(parameters.override(params, seed=s), cache_dir=tmp_path, simulate=sim)
        assert cache.info(tmp_path)["size_bytes"] <= 2 * one
    # the entry just written is kept even when it alone exceeds the cap
    monkeypatch.setenv(cache.SIZE_ENV_VAR, "1")
    rec = cache.cached_simulate(parameters.override(params, seed=5), cache_dir=tmp_path, simulate=sim)
    assert [e.key for e in cache.entries(tmp_path)] == [cache.cache_path(
        parameters.override(params, seed=5), cache_dir=tmp_path).stem] and rec.seed == 5
    monkeypatch.setenv(cache.SIZE_ENV_VAR, "lots")
    with pytest.raises(ParameterError, match=r"\$VBI_CACHE_MAX_SIZE = 'lots'"):
        cache.max_size_bytes()


def test_locked_entry_is_not_pruned(tmp_path, params, monkeypatch):
    import fcntl
    monkeypatch.setenv(cache.SIZE_ENV_VAR, "0")
    _fill(tmp_path, params, [1, 2])
    first = cache.entries(tmp_path)[0]
    with open(first.npz.with_suffix(".lock"), "a") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        # the lock is per open file description: a second open in this process is refused like another process
        removed = cache.prune(0, cache_dir=tmp_path)
    assert [e.key for e in removed] != [] and first.key not in {e.key for e in removed}
    assert first.npz.is_file()


def test_cache_cli_info_and_prune(tmp_path, params, monkeypatch, capsys):
    from vbi import cli
    monkeypatch.setenv(cache.SIZE_ENV_VAR, "0")
    _fill(tmp_path, params, [1, 2, 3])
    assert cli.main(["cache", "info", "--dir", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["entries"] == 3 and d["max_size_bytes"] is None and d["dir"] == str(tmp_path)
    one = cache.entries(tmp_path)[0].size_bytes
    assert cli.main(["cache", "prune", "--dir", str(tmp_path), "--max-size", str(one)]) == 0
    out, err = capsys.readouterr()
    assert "removed 2 entries" in err and "entries     1" in out
    assert cli.main(["cache", "prune", "--dir", str(tmp_path), "--max-size", "-5"]) == 2
    assert capsys.readouterr().err.startswith("vbi: error: --max-size = '-5'")
    assert len(cache.entries(tmp_path)) == 1
