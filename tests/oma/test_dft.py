"""Segment transforms (vbi.oma.dft): equal to scipy's real FFT at every length and shape."""
import numpy as np
import pytest
import scipy.fft
import scipy.signal

from vbi.oma.dft import LARGEST_FAST_PRIME, largest_prime_factor, windowed_rfft


@pytest.mark.parametrize("n, expected", [(1, 1), (2, 2), (8, 2), (12, 3), (97, 97), (8192, 2), (8333, 641),
                                         (25000, 5), (2 * 101 * 101, 101)])
def test_largest_prime_factor(n, expected):
    assert largest_prime_factor(n) == expected


@pytest.mark.parametrize("n", [64, 8333 // 13 * 2, 2 * 641, 641, 8333])
@pytest.mark.parametrize("segments", [1, 2, 7, 8])
def test_equals_scipys_real_transform(n, segments):
    rng = np.random.default_rng(n + segments)
    x = rng.standard_normal((3, n * (segments + 1) // 2 + 1))
    step = n // 2
    seg = np.lib.stride_tricks.sliding_window_view(x, n, axis=1)[:, ::step][:, :segments]
    w = scipy.signal.get_window("hann", n)
    ref = scipy.fft.rfft(seg * w, axis=-1)
    X = windowed_rfft(seg, w)
    assert X.shape == ref.shape
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    if largest_prime_factor(n) <= LARGEST_FAST_PRIME:      # small primes: scipy's own transform
        assert np.array_equal(X, ref)


def test_leading_axes_and_one_segment():
    rng = np.random.default_rng(1)
    seg = rng.standard_normal((2, 3, 5, 1282))             # 1282 = 2 x 641
    w = np.hanning(1282)
    np.testing.assert_allclose(windowed_rfft(seg, w), scipy.fft.rfft(seg * w, axis=-1), atol=1e-12)
    one = seg[0, 0, :1]
    np.testing.assert_array_equal(windowed_rfft(one, w), scipy.fft.rfft(one * w, axis=-1))
