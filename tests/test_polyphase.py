"""Integer-factor FIR decimation (vbi.polyphase): scipy's polyphase resampling to the bit."""
import numpy as np
import pytest
import scipy.signal

from vbi.errors import ParameterError
from vbi.polyphase import fir_decimate


@pytest.mark.parametrize("q", [2, 3, 5, 7])
@pytest.mark.parametrize("taps", [1, 2, 8, 61, 201, 334])
def test_equals_resample_poly_bit_for_bit(q, taps):
    rng = np.random.default_rng(100 * q + taps)
    h = rng.standard_normal(taps)
    for n in (1, 2, q, q + 1, taps + 3, 4096 * q + 17):
        x = rng.standard_normal((n, 2)) * [1e-3, 1e3]
        ref = scipy.signal.resample_poly(x, 1, q, axis=0, window=h)
        y = fir_decimate(x, h, q)
        assert y.shape == ref.shape and np.array_equal(y, ref), (q, taps, n)


def test_one_channel_and_bad_input():
    x = np.arange(10.0)[:, None]
    assert np.array_equal(fir_decimate(x, [1.0], 2), x[::2])          # one tap of 1: plain sampling
    with pytest.raises(ParameterError, match="q = 1"):
        fir_decimate(x, [1.0], 1)
    with pytest.raises(ParameterError, match="at least one tap"):
        fir_decimate(x, [], 2)
    with pytest.raises(ParameterError, match="x"):
        fir_decimate(np.full((4, 1), np.nan), [1.0], 2)


def test_one_dimensional_record():
    x = np.random.default_rng(2).standard_normal(1001)
    h = scipy.signal.firwin(41, 0.4)
    assert np.array_equal(fir_decimate(x, h, 3), scipy.signal.resample_poly(x, 1, 3, window=h))
