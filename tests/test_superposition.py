"""Road classes by superposition (vbi.superposition) and the seed groups of the Monte Carlo study."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbi import cache, montecarlo_study, parameters, roughness, simulation, superposition
from vbi.errors import ParameterError


def _p(iso_class, seed=3):
    return parameters.override(parameters.paper(), roughness__iso_class=iso_class, seed=seed)


def test_which_classes_are_derived_and_their_factor():
    assert [superposition.derivable(_p(c)) for c in ("none", "A", "B", "C", "H")] == [False, False, True, True, True]
    # Table 5: each class quadruples G_d(n0), so the profile doubles
    assert [superposition.scale(_p(c)) for c in "ABC"] == pytest.approx([1.0, 2.0, 4.0])
    smooth, ref = superposition.basis(_p("C"))
    assert (smooth.roughness.iso_class, ref.roughness.iso_class) == ("none", "A")
    assert parameters.to_dict(parameters.override(ref, roughness__iso_class="C")) == parameters.to_dict(_p("C"))


def test_the_profiles_of_a_seed_differ_by_the_factor_only():
    x0, x1 = simulation.road_extent(_p("A"))
    a, c = (roughness.generate(_p(k).roughness, x0, x1, simulation.streams(3)[1]) for k in "AC")
    np.testing.assert_allclose(c.r_m, 4.0 * a.r_m, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("iso_class", ["B", "C"])
def test_derived_record_equals_the_direct_simulation(iso_class):
    p = _p(iso_class)
    smooth, ref = (simulation.simulate(q, duration_s=40.0, progress=False) for q in superposition.basis(p))
    derived = superposition.combine(smooth, ref, p)
    direct = simulation.simulate(p, duration_s=40.0, progress=False)
    for name in ("vehicle_acc", "bridge_acc", "bridge_disp"):
        d, x = getattr(derived, name), getattr(direct, name)
        assert np.abs(d - x).max() < 1e-8 * np.abs(x).max(), name
    assert derived.params == direct.params and derived.seed == direct.seed
    np.testing.assert_array_equal(derived.sensor_x, direct.sensor_x)
    # the difference from the smooth road is what the roughness adds, and it is not small
    assert np.abs(direct.vehicle_acc - smooth.vehicle_acc).max() > 0.1 * np.abs(direct.vehicle_acc).max()
    assert 0.0 < superposition.deviation(p, duration_s=20.0) < 1e-8
    assert superposition.deviation(_p("A"), duration_s=20.0) == 0.0


def test_combine_refuses_records_that_do_not_belong_together():
    p = _p("B")
    smooth, ref = (simulation.simulate(q, duration_s=2.0, progress=False) for q in superposition.basis(p))
    with pytest.raises(ParameterError, match="seeds 3 and 3 must both be the parameter set's seed 4"):
        superposition.combine(smooth, ref, _p("B", seed=4))
    short = dataclasses.replace(ref, vehicle_acc=ref.vehicle_acc[:-1])
    with pytest.raises(ParameterError, match=r"vehicle_acc has shape .* must be equal"):
        superposition.combine(smooth, short, p)


def test_seed_record_keeps_the_smooth_road_and_class_a_only(tmp_path, monkeypatch):
    monkeypatch.setenv("VBI_CACHE_DIR", str(tmp_path))
    p = _p("C")
    rec = montecarlo_study.seed_record(p, keep="vehicle", duration_s=5.0)
    kept = sorted(q.name for q in tmp_path.glob("*.npz"))
    expect = sorted(cache.cache_key(q, duration_s=5.0, code=cache.code_digest(), channels="vehicle") + ".npz"
                    for q in superposition.basis(p))
    assert kept == expect
    again = montecarlo_study.seed_record(p, keep="vehicle", duration_s=5.0)   # from the two cached records
    np.testing.assert_array_equal(again.vehicle_acc, rec.vehicle_acc)
    direct = montecarlo_study.seed_record(p, keep="none", duration_s=5.0)     # in memory: the same bits
    np.testing.assert_array_equal(direct.vehicle_acc, rec.vehicle_acc)


def test_seed_groups_and_their_simulations():
    from vbi.oma.settings import load_settings
    spec = montecarlo_study.load_study()
    cs = montecarlo_study.cases(spec, parameters.paper(), load_settings(), seeds=(1, 2), classes=("A", "B", "C"))
    groups = montecarlo_study.seed_groups(cs)
    assert [[c.params["seed"] for c in g] for g in groups] == [[1, 1, 1], [2, 2, 2]]
    assert [[c.params["roughness"]["iso_class"] for c in g] for g in groups] == [["A", "B", "C"]] * 2
    assert montecarlo_study.n_simulations(cs) == 4                    # smooth road and class A per seed
    assert montecarlo_study.n_simulations([c for c in cs if c.params["roughness"]["iso_class"] == "A"]) == 2
    assert montecarlo_study.n_simulations([cs[2]]) == 2               # class C alone: still two
    with pytest.raises(ValueError, match="differ in their road class only"):
        montecarlo_study.seed_group_study([cs[0], cs[3]])


def _same_rows(a, b):
    """Equal rows, NaN where nothing was identified."""
    assert len(a) == len(b)
    for r, q in zip(a, b):
        assert set(r) == set(q) and all(r[k] == q[k] or (r[k] != r[k] and q[k] != q[k]) for k in r), (r, q)


@pytest.mark.slow
def test_a_seed_group_gives_the_rows_of_its_cases(tmp_path):
    from vbi.oma.settings import load_settings
    spec = montecarlo_study.load_study()
    spec = montecarlo_study.StudySpec(**{**spec.__dict__, "noise_levels": (0.0, 0.3), "methods": ("fdd", "ssi")})
    cs = montecarlo_study.cases(spec, parameters.paper(), load_settings(), seeds=(30,), classes=("A", "C"),
                                duration_s=150.0)
    grouped = montecarlo_study.seed_group_study(cs)
    alone = [montecarlo_study.seed_study(c) for c in cs]
    assert len(grouped) == len(alone) == 2
    for g, a in zip(grouped + montecarlo_study.seed_group_study(cs[::-1])[::-1], alone + alone):
        _same_rows(g, a)                        # the same bits alone, in a group, in any order
    assert {r["roughness_class"] for r in grouped[1]} == {"C"}
    assert montecarlo_study.pending(cs, cache_dir=tmp_path) == cs
    rows_a, rows_c = montecarlo_study.run_groups([cs[:1], cs[1:]], jobs=1, progress=False, cache_dir=tmp_path)
    assert montecarlo_study.pending(cs, cache_dir=tmp_path) == []
    # (the pool's single BLAS thread rounds differently from the multithreaded calls above)
    np.testing.assert_allclose([r["frequency_hz"] for r in rows_a + rows_c],
                               [r["frequency_hz"] for g in alone for r in g], rtol=1e-12)
