"""vbi.oma.thresholds: the a-priori thresholds are the stated quantiles of their null distributions."""
import numpy as np
import pytest

from vbi.errors import ParameterError
from vbi.oma import fdd, thresholds


def _random_complex(rng, n, m):
    return rng.standard_normal((n, m)) + 1j * rng.standard_normal((n, m))


@pytest.mark.parametrize("m", [3, 5])
@pytest.mark.parametrize("beta", [0.01, 0.05])
def test_shape_threshold_is_passed_by_random_shapes_with_probability_beta(m, beta):
    # the identified shape of a noise-dominated peak: a random complex vector made real by
    # normalise_shape; its MAC with a fixed reference shape exceeds t with probability beta
    rng = np.random.default_rng(m)
    phi = fdd.normalise_shape(_random_complex(rng, 200_000, m), np.arange(m, dtype=float))
    ref = np.linspace(0.3, 1.0, m) * (-1) ** np.arange(m)
    t = thresholds.shape_mac_threshold(m, beta)
    assert np.mean(fdd.mac(phi, ref) >= t) == pytest.approx(beta, rel=0.12)
    assert thresholds.shape_mac_tail(m, t) == pytest.approx(beta)


def test_shape_threshold_for_three_sensors():
    assert thresholds.shape_mac_threshold(3, 0.01) == pytest.approx(0.99 ** 2)        # 0.9801
    assert thresholds.shape_mac_threshold(1, 0.01) == 0.0                              # no test possible
    # the counter-example: MAC 0.72 is passed by 15 % of random shapes, far above 1 %
    assert thresholds.shape_mac_tail(3, 0.72) == pytest.approx(1 - 0.72 ** 0.5)
    assert thresholds.shape_mac_tail(3, 0.72) > 0.1
    with pytest.raises(ParameterError, match="probability = 1"):
        thresholds.shape_mac_threshold(3, 1.0)


@pytest.mark.parametrize("m", [2, 3, 6])
def test_vector_threshold_is_passed_by_random_vectors_with_probability_beta(m):
    rng = np.random.default_rng(10 + m)
    v = fdd.mac(_random_complex(rng, 200_000, m), _random_complex(rng, 200_000, m))
    t = thresholds.vector_mac_threshold(m, 0.05)
    assert np.mean(v >= t) == pytest.approx(0.05, rel=0.08)
    assert thresholds.vector_mac_threshold(3, 0.01) == pytest.approx(0.9)


def test_coherence_threshold_of_uncorrelated_lines_is_exact():
    for m in (2, 3, 5):
        for beta in (0.01, 0.05):
            assert thresholds.coherence_threshold(m, 3, beta) == pytest.approx(1 - beta ** (1 / (2 * (m - 1))))
            assert thresholds.coherence_threshold(m, 7, beta, "boxcar") == pytest.approx(1 - beta ** (1 / (2 * (m - 1))))
    assert thresholds.coherence_threshold(1, 1, 0.01) == 0.0
    # closer lines are correlated through the window: a noise line agrees more with its
    # neighbour, so the threshold rises as the lag shrinks
    t = [thresholds.coherence_threshold(3, d, 0.01) for d in (1, 2, 3)]
    assert t[0] > t[1] > t[2]


@pytest.mark.slow
def test_coherence_table_is_reproduced_by_its_monte_carlo():
    got = thresholds.tabulate(channels=[3], lags=[1, 2], probabilities=[0.01])
    for key, v in got.items():
        assert v == pytest.approx(thresholds.COHERENCE_TABLE[key], abs=2e-3)


def test_coherence_threshold_on_real_welch_lines_of_white_noise():
    # the tabulated model (Wishart fluctuations correlated by the Hann window) against the
    # coherence statistic of actual Welch estimates of spatially white noise, at lags 1, 2, 3
    x = np.random.default_rng(3).standard_normal((1_000_000, 3))        # equal level in each channel
    res = fdd.fdd(x, 100.0, resolution_hz=0.02)                         # K = 399 segments, 2501 lines
    u = res.first_vector
    k = np.arange(10, len(u) - 10)
    for d in (1, 2, 3):
        c = np.minimum(fdd.mac(u[k], u[k - d]), fdd.mac(u[k], u[k + d]))
        t = thresholds.coherence_threshold(3, d, 0.05)
        assert np.mean(c > t) == pytest.approx(0.05, abs=0.015)


def test_coherence_threshold_checks_its_arguments():
    with pytest.raises(ParameterError, match="lag_lines = 0"):
        thresholds.coherence_threshold(3, 0, 0.01)
    with pytest.raises(ParameterError, match="probability = 0"):
        thresholds.coherence_threshold(3, 1, 0.0)
