"""Mode-aware detection on the paper's bridge: the counter-examples of issue 8 (item 1).

A peak is mode n only if it is in mode n's band *and* its shape passes the a-priori MAC
threshold; the coherence lag follows the peak's half-power band; one physical mode gives one
peak.  The records are the study's own (paper parameters, class A)."""
import numpy as np
import pytest

from vbi import modal, parameters
from vbi.oma import fdd, thresholds
from vbi.oma.method_rows import assign_modes
from vbi.oma.settings import load_settings
from vbi.oma.study import identify_record, reference_modes

X = (7.5, 15.0, 22.5)


@pytest.fixture(scope="module")
def ref():
    return reference_modes(parameters.paper().bridge, X, 3)


def test_a_peak_in_mode_threes_band_with_another_shape_is_not_mode_three(ref):
    t = thresholds.shape_mac_threshold(3, 0.01)
    # issue 8: 31.50 Hz with shape -0.18/1.00/-0.15, MAC ~0.72 with the theory
    bad = [-0.18, 1.0, -0.15]
    assert fdd.mac(np.array(bad), np.array(ref.shapes[2])) == pytest.approx(0.72, abs=0.02)
    f = [3.90, 14.88, 31.50]
    good = [list(ref.shapes[0]), list(ref.shapes[1])]
    assert assign_modes(f, good + [bad], ref, relative_tolerance=0.05, min_mac=t) == [0, 1, None]
    # the same frequency with mode III's shape is mode III; frequency alone never decides
    assert assign_modes(f, good + [[0.70, -1.0, 0.69]], ref, relative_tolerance=0.05, min_mac=t) == [0, 1, 2]
    # a shape of mode III outside its band is not mode III either
    assert assign_modes([3.9, 14.88, 36.0], good + [list(ref.shapes[2])], ref,
                        relative_tolerance=0.05, min_mac=t)[2] is None
    # of two qualifying peaks the strongest is the mode (FDD); the nearest without strengths (SSI)
    two = assign_modes([31.2, 31.6], [ref.shapes[2], ref.shapes[2]], ref, relative_tolerance=0.05, min_mac=t,
                       strength=[5.0, 1.0])
    assert two == [None, None, 0]
    assert assign_modes([31.2, 31.6], [ref.shapes[2], ref.shapes[2]], ref, relative_tolerance=0.05,
                        min_mac=t) == [None, None, 1]


@pytest.fixture(scope="module")
def book_record():
    from vbi.cache import cached_simulate
    return cached_simulate(parameters.paper(roughness__iso_class="A", seed=2021))


@pytest.mark.slow
def test_high_std_noise_never_names_a_peak_of_another_shape(book_record):
    levels = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    tab = identify_record(book_record, settings=load_settings(), noise_levels=levels, source="A")
    t = thresholds.shape_mac_threshold(3, 0.01)
    for mode in ("I", "II", "III"):
        rows = [r for r in tab.rows if r.mode == mode and r.method == "fdd"]
        assert [r.noise_level for r in rows] == levels
        for r in rows:
            assert r.mac_threshold == pytest.approx(t)
            if r.status == "detected":
                assert r.mac >= t and abs(r.frequency_hz - r.reference_hz) <= 0.05 * r.reference_hz
            elif r.candidate_mac is not None and r.candidate_status == "detected":
                assert r.candidate_mac < t           # a peak was there, but not of this mode's shape
        # the verdict is monotonic in the noise: once lost, a mode stays lost
        det = [r.status == "detected" for r in rows]
        assert det == sorted(det, reverse=True), (mode, det)
    # modes I and II, far above the noise, are found at every level
    assert all(r.status == "detected" for r in tab.rows if r.mode in ("I", "II"))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_mode_two_at_30_percent_peak_noise_is_not_rejected(seed):
    # issue 8: the fixed +-3-line coherence test rejected mode II in 10 of 10 seeds (coherence
    # 0.03-0.73) although the peak's shape has MAC 0.9955 with the theory.  Mode II's half-power
    # half-width is ~zeta f = 0.1 Hz, under two lines: the lag follows it.
    from vbi.cache import cached_simulate
    rec = cached_simulate(parameters.paper(roughness__iso_class="A", seed=seed))
    tab = identify_record(rec, settings=load_settings(), noise_levels=[0.3], noise_definition="peak",
                          source=f"seed {seed}", vehicle=False)
    row = next(r for r in tab.rows if r.mode == "II")
    assert row.status == "detected", (row.candidate_status, row.coherence_mac, row.coherence_threshold)
    assert row.coherence_lag_lines < 3 and row.coherence_mac > row.coherence_threshold
    assert row.mac > 0.99


@pytest.mark.slow
def test_full_band_without_noise_gives_one_peak_per_mode(book_record):
    # issue 8: seven peaks between 88 and 107 Hz.  The record carries bridge modes VI and VII
    # there (88.7 and 105.4 Hz after the integrator's period elongation: vbi.modal); each
    # gives one peak, the ripples of its bell are merged into it.
    ident = identify_record(book_record, settings=load_settings(), noise_levels=[0.0], source="A").identifications[0]
    truth = modal.reference_damping(parameters.paper(roughness__iso_class="A", seed=2021), 8)
    lo, hi = 88.0, 107.0
    modes = sorted(f for f, _ in truth.values() if lo <= f <= hi)
    assert len(modes) == 2
    peaks = [p for p in ident.peaks if lo <= p.frequency_hz <= hi]
    assert len(peaks) == len(modes), [p.frequency_hz for p in peaks]
    for p, f in zip(peaks, modes):
        assert abs(p.frequency_hz - f) <= 0.05 * f
    # the two peaks are two modes: their singular vectors disagree
    t_v = thresholds.vector_mac_threshold(3, 0.01)
    assert fdd.mac(np.array(peaks[0].shape), np.array(peaks[1].shape)) < t_v
    merged = [c for c in ident.candidates if c.status == "merged" and lo <= c.frequency_hz <= hi]
    assert len(merged) >= 10 and {c.merged_into_hz for c in merged} <= {p.frequency_hz for p in peaks}
    # each reference mode I-III gives exactly one accepted peak in its band
    for f0 in (3.9, 14.95, 31.61):
        assert len([p for p in ident.peaks if abs(p.frequency_hz - f0) <= 0.05 * f0]) == 1
