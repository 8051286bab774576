"""vbi.oma.floors: the local floors' compiled running medians are numpy's, bit for bit."""
import numpy as np

from vbi.oma.floors import local_floors, window_medians, window_medians_py


def test_compiled_window_medians_equal_numpy_median_bit_for_bit():
    rng = np.random.default_rng(3)
    s1 = rng.standard_exponential(2049) ** 2
    lines = np.array([1, 2, 3, 50, 51, 700, 2000, 2047, 2048], dtype=np.int64)   # odd/even windows, edges
    half = np.array([3, 3, 4, 3, 4, 35, 100, 102, 5], dtype=np.int64)
    expected = np.array([np.median(s1[max(1, k - h):min(s1.size, k + h + 1)]) for k, h in zip(lines, half)])
    assert np.array_equal(window_medians(s1, lines, half), expected)
    assert np.array_equal(window_medians_py(s1, lines, half), expected)


def test_local_floors_window_grows_with_the_line():
    s1 = np.arange(1000, dtype=float)
    # rel = 0.1: line 500 has a half-width of 50 lines, the median of 450..550 is 500;
    # line 10 has the minimum of 3 lines: 7..13, median 10; line 1: 1..4 (DC excluded), median 2.5
    out = local_floors(s1, np.array([500, 10, 1]), relative_halfwidth=0.1, min_lines=3)
    assert out.tolist() == [500.0, 10.0, 2.5]


def test_sliding_medians_equal_numpy_for_growing_windows_and_out_of_order_lines():
    rng = np.random.default_rng(7)
    s1 = rng.standard_exponential(4097) ** 2
    s1[100:110] = s1[99]                                   # ties leave and enter the window
    lines = np.unique(rng.integers(1, 4097, 900)).astype(np.int64)
    half = np.maximum(np.ceil(0.25 * lines), 16).astype(np.int64)
    expected = np.array([np.median(s1[max(1, k - h):min(s1.size, k + h + 1)]) for k, h in zip(lines, half)])
    assert np.array_equal(window_medians(s1, lines, half), expected)
    shuffled = rng.permutation(lines.size)                 # out of order: one median per window
    assert np.array_equal(window_medians(s1, lines[shuffled], half[shuffled]), expected[shuffled])
    gaps = lines[::60]                                      # windows that do not overlap
    hg = np.full(gaps.size, 3, dtype=np.int64)
    assert np.array_equal(window_medians(s1, gaps, hg),
                          [np.median(s1[max(1, k - 3):min(s1.size, k + 4)]) for k in gaps])
