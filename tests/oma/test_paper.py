"""vbi.oma.paper: the transcribed Tables 2, 6, 7, the cell-by-cell comparison and its text, and
the book's known deviations from the paper on its own record."""
import pytest

from vbi import parameters
from vbi.errors import ParameterError
from vbi.oma.paper import compare_with_paper, format_comparison, format_methods, load_paper_results, paper_rows
from vbi.oma.settings import load_settings
from vbi.oma.study import identify_record


def test_paper_results_transcribe_tables_2_6_7(paper_results):
    t2, t6, t7 = paper_results["table2"], paper_results["table6"], paper_results["table7"]
    assert t2["frequencies_hz"] == {"I": 3.90, "II": 14.95, "III": 31.61}
    assert t6["noise_levels"] == t7["noise_levels"] == [0.0, 0.1, 0.2, 0.3]
    assert t6["modes"]["III"]["identified_hz"][3] is None and t6["modes"]["III"]["detected"][3] is False
    assert t7["modes"]["III"]["identified"][3] is None
    for mode, d in t6["modes"].items():
        assert d["theoretical_hz"] == t2["frequencies_hz"][mode]
        assert [v is not None for v in d["identified_hz"]] == d["detected"] == t7["modes"][mode]["detected"]
        assert all(len(s) == 3 for s in t7["modes"][mode]["identified"] if s is not None)


def test_load_paper_results_names_a_missing_table(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("table2: {}\ntable6: {}\n")
    with pytest.raises(ParameterError, match="p.yaml: missing section table7"):
        load_paper_results(path)


def test_compare_with_paper_own_numbers_and_one_perturbed_cell(paper_results):
    rows = paper_rows(paper_results)
    cells = compare_with_paper(rows, paper_results)
    assert len(cells) == 3 * 5 + 3 * 3 * 5                       # Table 6: 3 x (theory + 4); Table 7: 9 x 5
    assert all(c["within_tolerance"] for c in cells)
    assert all(c["difference"] in (0.0, None) for c in cells)
    assert all(c["status_agrees"] for c in cells)
    assert cells[0]["tolerance"] == pytest.approx(0.125)         # 2 x 0.06 Hz + paper's rounding 0.005
    # perturb one Table 7 cell beyond the tolerance
    bad = [dict(r) for r in rows]
    k = next(i for i, r in enumerate(bad) if r["mode"] == "II" and r["noise_level"] == 0.2)
    bad[k]["shape_x7.5"] = bad[k]["shape_x7.5"] + 0.05
    flagged = [c for c in compare_with_paper(bad, paper_results) if not c["within_tolerance"]]
    assert [(c["table"], c["mode"], c["noise_level"], c["position_m"]) for c in flagged] == [("7", "II", 0.2, 7.5)]
    assert flagged[0]["difference"] == pytest.approx(0.05)
    # our mode III detected at 30 % where the paper has it undetected: status disagreement
    bad = [dict(r) for r in rows]
    k = next(i for i, r in enumerate(bad) if r["mode"] == "III" and r["noise_level"] == 0.3)
    bad[k].update(status="detected", frequency_hz=31.14, s1=0.7, s2=-1.0, s3=0.7)
    flagged = [c for c in compare_with_paper(bad, paper_results) if not c["within_tolerance"]]
    assert {(c["table"], c["mode"], c["noise_level"]) for c in flagged} == {("6", "III", 0.3), ("7", "III", 0.3)}
    assert all(c["status_agrees"] is False and c["paper_detected"] is False for c in flagged)
    # a path is loaded like the mapping
    from vbi.oma.paper import default_paper_results_path
    assert compare_with_paper(rows, default_paper_results_path()) == cells
    with pytest.raises(ParameterError, match="shape_tol = -1"):
        compare_with_paper(rows, paper_results, shape_tol=-1)


# The cells of the book's configuration (paper parameters, class A, seed 2021, the settings
# file, std noise at 0-30 %) outside tolerance, and why: chapter 5 explains each one.
KNOWN_DEVIATIONS = {
    ("7", "III", 0.2, 7.5),      # mode III outer components at 20 % noise below the paper's
    ("7", "III", 0.2, 22.5),
    ("7", "II", 0.3, 15.0),      # mode II nodal component at 30 % noise of the opposite sign
}
# Mode III at 30 % noise agrees with the paper (undetected), but for a stated reason: the
# peak near 31.1 Hz passes prominence and coherence, its shape's MAC with the theory (~0.978)
# falls just below the a-priori 0.980 of three sensors (vbi.oma.thresholds.shape_mac_threshold).
MODE_III_30 = {"candidate_status": "detected", "mac_range": (0.95, 0.981)}


@pytest.fixture(scope="module")
def book_table():
    from vbi.cache import cached_simulate
    params = parameters.paper(roughness__iso_class="A", seed=2021)
    return identify_record(cached_simulate(params), settings=load_settings(), source="class A record")


@pytest.mark.slow
def test_the_book_record_deviates_from_the_paper_exactly_in_the_known_cells(book_table, paper_results):
    cells = compare_with_paper(book_table, paper_results)
    assert len(cells) == 60
    outside = {(c["table"], c["mode"], c["noise_level"], c["position_m"]) for c in cells if not c["within_tolerance"]}
    assert outside == KNOWN_DEVIATIONS
    row = next(r for r in book_table.rows if r.mode == "III" and r.noise_level == 0.3)
    assert row.status == "undetected" and row.candidate_status == MODE_III_30["candidate_status"]
    lo, hi = MODE_III_30["mac_range"]
    assert lo < row.candidate_mac < row.mac_threshold < hi
    # every Table 6 cell agrees in status with the paper (detected where it is, and not where it is not)
    t6 = [c for c in cells if c["table"] == "6"]
    assert all(c["ours_detected"] == c["paper_detected"] for c in t6)
    assert sum(c["ours_detected"] for c in t6) == 14             # 3 theory + 11 of the 12 identified cells


@pytest.mark.slow
def test_format_comparison_prints_both_tables(book_table, paper_results):
    text = format_comparison(book_table, paper_results)
    assert text.startswith("Identification of class A record: FDD, resolution 0.0600 Hz, noise = std ratio, seed 2021")
    assert "Table 6 - natural frequencies (Hz)" in text and "Table 7 - normalised mode shapes" in text
    line = next(l for l in text.splitlines() if l.startswith("I "))
    assert "3.90 |  3.90" in line                                  # theory: ours | paper
    assert "undet." in next(l for l in text.splitlines() if l.startswith("III "))   # the paper's 30 % column
    assert "Parked vehicle (simulated, ground_acceleration)" in text
    assert "by method" not in text and format_methods(book_table) == ""     # FDD only: no method table
