"""ISO 8608 road profiles (Eqs. 33-35) and their CSV file."""
import math

import numpy as np
import pytest

from vbi import parameters, roughness
from vbi.errors import InputFileError, ParameterError
from vbi.roughness import Profile

LONG_M = 2000.0      # long enough for a Welch estimate with fine resolution
STEP_M = 0.02        # coarser than paper.yaml's 5 mm (still <= 0.1 / n_max) to keep the test fast


def _settings(iso_class, **kw):
    return parameters.paper(roughness__iso_class=iso_class, **kw).roughness


@pytest.fixture(scope="module")
def class_a():
    s = _settings("A", roughness__grid_step_m=STEP_M)
    return s, roughness.generate(s, 0.0, LONG_M, np.random.default_rng(8608))


@pytest.fixture(scope="module")
def class_c():
    s = _settings("C", roughness__grid_step_m=STEP_M)
    return s, roughness.generate(s, 0.0, LONG_M / 2, np.random.default_rng(8609))


# --------------------------------------------------------------------------- Eq. 33
def test_psd_eq33():
    g0 = 16e-6
    assert roughness.psd(0.1, g0) == pytest.approx(g0)
    n = np.array([0.05, 0.1, 0.2, 1.0])
    assert np.allclose(roughness.psd(n, g0), g0 * (n / 0.1) ** -2)
    # -2 slope: doubling n divides G by 4
    assert roughness.psd(0.4, g0) == pytest.approx(roughness.psd(0.2, g0) / 4)
    assert roughness.psd(1.0, g0, n0_cycles_m=1.0) == pytest.approx(g0)
    assert roughness.psd(0.3, 0.0) == 0.0
    with pytest.raises(ParameterError, match=r"n_cycles_m\[1\] = 0: must be a number > 0"):
        roughness.psd([0.1, 0.0], g0)
    with pytest.raises(ParameterError, match="level_m3"):
        roughness.psd(0.1, -1.0)


def test_class_levels_table5():
    assert roughness.class_level(_settings("A")) == pytest.approx(16e-6)
    assert roughness.class_level(_settings("B")) == pytest.approx(64e-6)
    assert roughness.class_level(_settings("C")) == pytest.approx(256e-6)
    assert roughness.class_level(_settings("none")) == 0.0


# --------------------------------------------------------------------------- Eqs. 34-35
def test_harmonics_eq35():
    s = _settings("A")
    n, d, theta = roughness.harmonics(s, np.random.default_rng(0))
    q = s.n_harmonics
    dn = (s.n_max_cycles_m - s.n_min_cycles_m) / q
    assert n.shape == d.shape == theta.shape == (q,)
    assert np.allclose(np.diff(n), dn)
    assert n[0] == pytest.approx(s.n_min_cycles_m + dn / 2) and n[-1] == pytest.approx(s.n_max_cycles_m - dn / 2)
    assert np.allclose(d, np.sqrt(2 * s.level_m3 * (n / s.n0_cycles_m) ** -2 * dn), rtol=1e-13)
    # each harmonic carries the power of its band: d^2/2 = G(n) dn
    assert np.allclose(d ** 2 / 2, roughness.psd(n, s.level_m3) * dn)
    assert theta.min() >= 0 and theta.max() < 2 * np.pi
    assert abs(theta.mean() - np.pi) < 4 * (2 * np.pi / math.sqrt(12 * q))


def test_class_ratio_c_is_16_times_a():
    a = _settings("A")
    c = _settings("C")
    assert c.level_m3 == pytest.approx(16 * a.level_m3)
    na, da, ta = roughness.harmonics(a, np.random.default_rng(5))
    nc, dc, tc = roughness.harmonics(c, np.random.default_rng(5))
    assert np.array_equal(na, nc) and np.array_equal(ta, tc)
    assert np.allclose(dc, 4 * da, rtol=1e-12)
    pa = roughness.generate(a, -30.0, 0.0, np.random.default_rng(5))
    pc = roughness.generate(c, -30.0, 0.0, np.random.default_rng(5))
    assert np.allclose(pc.r_m, 4 * pa.r_m, rtol=1e-10, atol=1e-15)


def test_cosine_sum_uses_2pi_and_matches_direct_sum():
    x = np.linspace(0.0, 3.0, 301)
    # one harmonic of 1 cycle/m: period 1 m
    r = roughness.cosine_sum(x, np.array([1.0]), np.array([2.0]), np.array([0.0]))
    assert np.allclose(r, 2.0 * np.cos(2 * np.pi * x))
    rng = np.random.default_rng(3)
    n, d, th = rng.random(2500), rng.random(2500), rng.random(2500)  # several blocks
    x = np.linspace(-5, 5, 1001)
    direct = (d * np.cos(2 * np.pi * np.outer(x, n) + th)).sum(axis=1)
    assert np.allclose(roughness.cosine_sum(x, n, d, th), direct, rtol=1e-12, atol=1e-12)


def test_cosine_sum_recurrence_on_a_long_uniform_grid_matches_numpy_and_falls_back_elsewhere():
    # the road grid (5 mm over 210 m): the compiled recurrence against numpy's cosines
    rng = np.random.default_rng(5)
    n, d, th = 0.01 + 2.8 * rng.random(1000), rng.random(1000) * 1e-3, 2 * np.pi * rng.random(1000)
    x = roughness.grid(-60.0, 150.0, 0.005)
    fast = roughness.cosine_sum(x, n, d, th)
    ref = np.concatenate([(d * np.cos(2 * np.pi * np.outer(x[a:a + 3000], n) + th)).sum(axis=1)
                          for a in range(0, x.size, 3000)])
    assert np.max(np.abs(fast - ref)) < 1e-13 * d.sum()
    # a non-uniform grid takes numpy's path and is still the direct sum
    xn = np.sort(rng.uniform(-5.0, 5.0, 500))
    direct = (d * np.cos(2 * np.pi * np.outer(xn, n) + th)).sum(axis=1)
    assert np.allclose(roughness.cosine_sum(xn, n, d, th), direct, rtol=1e-12, atol=1e-15)


# --------------------------------------------------------------------------- generated profiles
@pytest.mark.parametrize("which", ["class_a", "class_c"])
def test_generated_psd_follows_eq33(request, which):
    s, prof = request.getfixturevalue(which)
    n, g = roughness.estimate_psd(prof)
    band = (n >= 0.05) & (n <= 2.0)
    assert band.sum() > 100
    ratio = g[band] / roughness.psd(n[band], s.level_m3, s.n0_cycles_m)
    assert 0.8 < np.median(ratio) < 1.25
    # the -2 slope: a log-log fit over the band
    slope = np.polyfit(np.log(n[band]), np.log(g[band]), 1)[0]
    assert -2.2 < slope < -1.8


def test_generated_variance_is_sum_of_harmonic_powers(class_a):
    s, prof = class_a
    _, d, _ = roughness.harmonics(s, np.random.default_rng(8608))
    assert np.var(prof.r_m) == pytest.approx(np.sum(d ** 2) / 2, rel=0.06)
    assert abs(prof.r_m.mean()) < 0.2 * prof.r_m.std()


def test_generate_grid_covers_both_ends():
    s = _settings("A")
    prof = roughness.generate(s, -30.0, 60.0, np.random.default_rng(1))
    assert prof.x_m[0] == -30.0 and prof.x_m[-1] == 60.0
    assert len(prof) == round(90.0 / s.grid_step_m) + 1
    assert prof.dx_m == pytest.approx(s.grid_step_m)
    assert np.all(np.isfinite(prof.r_m)) and prof.r_m.std() > 0


def test_grid_step_never_exceeds_request():
    x = roughness.grid(0.0, 1.0, 0.3)
    assert x[0] == 0.0 and x[-1] == 1.0 and len(x) == 5
    assert np.diff(x).max() <= 0.3
    with pytest.raises(ParameterError, match=r"x_end_m = 1: must be a number > x_start_m = 1"):
        roughness.grid(1.0, 1.0, 0.1)


def test_none_gives_flat_profile_and_draws_nothing():
    s = _settings("none")
    rng = np.random.default_rng(11)
    prof = roughness.generate(s, -30.0, 60.0, rng)
    assert np.array_equal(prof.x_m, roughness.grid(-30.0, 60.0, s.grid_step_m))
    assert np.all(prof.r_m == 0.0) and np.all(prof.slope() == 0.0)
    assert rng.random() == np.random.default_rng(11).random()
    assert prof == Profile.flat(-30.0, 60.0, s.grid_step_m)


def test_determinism():
    s = _settings("B")
    a = roughness.generate(s, -30.0, -10.0, np.random.default_rng(42))
    b = roughness.generate(s, -30.0, -10.0, np.random.default_rng(42))
    c = roughness.generate(s, -30.0, -10.0, np.random.default_rng(43))
    assert np.array_equal(a.r_m, b.r_m) and np.array_equal(a.x_m, b.x_m) and a == b
    assert not np.array_equal(a.r_m, c.r_m)
    assert roughness.generate(s, -30.0, -10.0, 42) == a


# --------------------------------------------------------------------------- Profile
def test_profile_interpolation_and_slope():
    x = np.linspace(0.0, 10.0, 1001)
    prof = Profile(x, 0.01 * np.sin(x))
    assert prof.dx_m == pytest.approx(0.01)
    assert prof(5.0) == pytest.approx(0.01 * np.sin(5.0), abs=1e-7)
    xs = np.array([0.005, 2.345, 9.999])
    assert np.allclose(prof.evaluate(xs), np.interp(xs, x, prof.r_m))
    assert np.allclose(prof.slope()[1:-1], 0.01 * np.cos(x[1:-1]), atol=1e-6)
    assert prof(-1.0) == prof.r_m[0] and prof(11.0) == prof.r_m[-1]  # end values held
    with pytest.raises(ValueError):
        prof.r_m[0] = 1.0


@pytest.mark.parametrize("x,r,pattern", [
    ([0.0], [0.0], r"profile: has 1 point\(s\); a profile needs at least 2"),
    ([0.0, 1.0, 2.0], [0.0, 1.0], r"x_m has 3 values but r_m has 2"),
    ([[0.0, 1.0]], [[0.0, 1.0]], r"x_m has shape \(1, 2\): must be 1-D"),
    ([0.0, 1.0, np.nan], [0.0, 0.0, 0.0], r"profile: x_m\[2\] = nan: must be a finite"),
    ([0.0, 1.0, 2.0], [0.0, np.inf, 0.0], r"profile: r_m\[1\] = inf: must be a finite"),
    ([0.0, 1.0, 1.0, 2.0], [0.0] * 4, r"profile: x_m\[2\] = 1: must exceed the previous x_m = 1"),
    ([0.0, 2.0, 1.0], [0.0] * 3, r"profile: x_m\[2\] = 1: must exceed the previous x_m = 2"),
    ([0.0, 1.0, 2.5, 3.0], [0.0] * 4, r"profile: x_m\[2\] = 2.5: spacing 1.5 m .* uniform step 1 m"),
])
def test_bad_profile_raises(x, r, pattern):
    with pytest.raises(InputFileError, match=pattern):
        Profile(x, r)


# --------------------------------------------------------------------------- CSV
def test_csv_round_trip_is_bit_exact(tmp_path):
    prof = roughness.generate(_settings("C"), -30.0, 60.0, np.random.default_rng(7))
    path = roughness.write_csv(prof, tmp_path / "out" / "profile.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "x_m,r_m" and len(lines) == len(prof) + 1
    back = roughness.read_csv(path)
    assert np.array_equal(back.x_m, prof.x_m) and np.array_equal(back.r_m, prof.r_m)
    assert [p.name for p in path.parent.iterdir()] == ["profile.csv"]


@pytest.mark.parametrize("text,pattern", [
    ("", r"empty file; expected a header line with columns x_m, r_m"),
    ("x_m\n0\n1\n", r"line 1: missing column 'r_m'; expected columns x_m, r_m"),
    ("x,r_m\n0,0\n1,0\n", r"line 1: unknown column 'x'; expected columns x_m, r_m"),
    ("x_m,r_m\n0,0\n1\n", r"line 3: 1 fields, expected 2"),
    ("x_m,r_m\n0,0\n1,bump\n", r"line 3, r_m = 'bump': not a number"),
    ("x_m,r_m\n0,0\n", r"has 1 point\(s\)"),
    ("x_m,r_m\n0,0\n1,0\n1,0\n", r"line 4, x_m = 1: must exceed the previous x_m = 1"),
    ("x_m,r_m\n0,0\n1,0\n2,0\n3.5,0\n4,0\n", r"line 5, x_m = 3.5: spacing 1.5 m from the previous point"),
    ("x_m,r_m\n0,0\n1,nan\n", r"line 3, r_m = nan: must be a finite"),
])
def test_bad_csv_raises(tmp_path, text, pattern):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputFileError, match=pattern) as info:
        roughness.read_csv(p)
    assert str(p) in str(info.value)


def test_csv_columns_in_any_order(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("r_m,x_m\n0.1,0\n0.2,0.5\n\n0.3,1\n")
    prof = roughness.read_csv(p)
    assert prof.x_m.tolist() == [0.0, 0.5, 1.0] and prof.r_m.tolist() == [0.1, 0.2, 0.3]


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match=r"cannot read profile file \(No such file or directory\)"):
        roughness.read_csv(tmp_path / "nope.csv")


def test_estimate_psd_rejects_bad_nperseg():
    prof = Profile.flat(0.0, 1.0, 0.1)
    with pytest.raises(ParameterError, match=r"nperseg = 100: must be an integer >= 2 and <= 11 \(the profile length\)"):
        roughness.estimate_psd(prof, nperseg=100)
