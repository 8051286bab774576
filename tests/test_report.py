"""vbi.report: tables that render as HTML/Markdown/text, the comparison helper, figures."""
import math
import re
from html.parser import HTMLParser

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from vbi import report  # noqa: E402


class _Cells(HTMLParser):
    """Collect the text of every th/td and which td carry the highlight class."""

    def __init__(self):
        super().__init__()
        self.rows, self.highlight, self._in = [], [], False
        self.caption = None
        self._cap = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "tr":
            self.rows.append([])
        elif tag in ("td", "th"):
            self._in = True
            self.rows[-1].append("")
            if "vbi-highlight" in (attrs.get("class") or ""):
                self.highlight.append((len(self.rows) - 2, len(self.rows[-1]) - 1))
        elif tag == "caption":
            self._cap, self.caption = True, ""

    def handle_endtag(self, tag):
        self._in = self._in and tag not in ("td", "th")
        self._cap = self._cap and tag != "caption"

    def handle_data(self, data):
        if self._in:
            self.rows[-1][-1] += data
        elif self._cap:
            self.caption += data


def parse(table):
    p = _Cells()
    p.feed(table._repr_html_())
    return p


def test_html_table_cells_formats_and_escaping():
    t = report.html_table([[1, 3.89612, "a<b"], {"n": 2, "f": None, "text": "x|y"}],
                          ["n", "f", "text"], caption="Table 2 & more",
                          formats={"f": ".3f"})
    p = parse(t)
    assert p.rows == [["n", "f", "text"], ["1", "3.896", "a<b"], ["2", report.MISSING, "x|y"]]
    assert p.caption == "Table 2 & more"
    html = t._repr_html_()
    assert "a&lt;b" in html and "&amp;" in html
    # fits the column: no fixed width, wrapping allowed
    assert "width:auto" in html and "max-width:100%" in html and "overflow-wrap" in html
    assert not re.search(r"width:\s*\d+px", html)
    # numbers right-aligned, text left
    assert t.align == ("right", "right", "left")


def test_highlight_by_function_and_by_pairs_in_every_format():
    rows = [["f1", 3.9, 0.0], ["f3", 31.26, 0.12]]
    by_fn = report.html_table(rows, ["mode", "f", "dev"],
                              highlight=lambda i, c, v: c == "dev" and abs(v) > 0.05)
    by_pairs = report.html_table(rows, ["mode", "f", "dev"], highlight=[(1, "dev")])
    assert by_fn.highlighted == by_pairs.highlighted == frozenset({(1, 2)})
    assert parse(by_fn).highlight == [(1, 2)]
    md = by_fn.to_markdown().splitlines()
    assert md[0] == "| mode | f | dev |" and md[1] == "| --- | ---: | ---: |"
    assert md[3] == "| f3 | 31.26 | **0.12** |" and "**" not in md[2]
    text = repr(by_fn).splitlines()
    assert text[-1].endswith("0.12 *") and "*" not in text[-2]
    assert by_fn.to_dict()["highlighted"] == [[1, 2]]


def test_markdown_escapes_pipes_and_keeps_caption():
    t = report.html_table([["a|b", 1]], ["k", "v"], caption="cap")
    assert t.to_markdown().splitlines() == ["**cap**", "", "| k | v |", "| --- | ---: |",
                                            r"| a\|b | 1 |"]


def test_bad_rows_and_formats_are_refused():
    with pytest.raises(ValueError, match=r"rows\[0\] has 1 values for 2 columns"):
        report.html_table([[1]], ["a", "b"])
    with pytest.raises(ValueError, match="unknown columns"):
        report.html_table([[1, 2]], ["a", "b"], formats={"c": ".2f"})


def test_format_value():
    assert report.format_value(None) == report.format_value(math.nan) == report.MISSING
    assert report.format_value(3) == "3" and report.format_value(True) == "True"
    assert report.format_value(14.9501234) == "14.95"
    assert report.format_value(0.7071, "{:+.2f}") == "+0.71"
    assert report.format_value(2.0, lambda v: f"{v:g} s") == "2 s"


def test_comparison_table_deviation_and_highlight():
    t = report.comparison_table(["f1 (Hz)", "f2 (Hz)", "f3 (Hz)", "f3 at 30 %"],
                                [3.90, 14.88, 31.26, 31.14], [3.90, 14.88, 31.14, None],
                                tolerance=0.05)
    assert t.columns == ("quantity", "this study", "paper", "deviation")
    assert [r[3] for r in t.cells] == ["+0.00", "+0.00", "+0.12", "only this study"]
    assert t.highlighted == frozenset({(2, 3), (3, 3)})
    assert t.cells[3][2] == report.MISSING
    rel = report.comparison_table(["f"], [3.0], [2.0], tolerance=[60.0], relative=True,
                                  fmt=".1f")
    assert rel.cells[0][3] == "+50.0 %" and not rel.highlighted
    # exactly at the tolerance is not a deviation
    edge = report.comparison_table(["f"], [1.1], [1.0], tolerance=0.1)
    assert not edge.highlighted
    with pytest.raises(ValueError, match="lengths"):
        report.comparison_table(["a"], [1, 2], [1], tolerance=0.1)


def test_figure_style_sets_and_restores_rc():
    before = matplotlib.rcParams["font.size"]
    with report.figure_style({"figure.figsize": (6.5, 5.0)}):
        assert matplotlib.rcParams["savefig.format"] == "svg"
        assert tuple(matplotlib.rcParams["figure.figsize"]) == (6.5, 5.0)
        assert matplotlib.rcParams["xtick.labelsize"] >= 9
    assert matplotlib.rcParams["font.size"] == before


def test_glue_figure_is_deterministic_svg_with_alt(monkeypatch):
    glued = []
    import myst_nb

    monkeypatch.setattr(myst_nb, "glue", lambda name, obj, display=True: glued.append(
        (name, obj, display)))

    def make():
        with report.figure_style():
            fig, ax = plt.subplots()
            ax.plot([0, 1], [0, 1])
            ax.set_xlabel("x (m)")
        return fig

    report.glue_figure("fig-a", make(), alt="A straight line")
    report.glue_figure("fig-b", make(), alt="A straight line")
    (na, a, da), (nb, b, db) = glued
    assert (na, nb, da, db) == ("fig-a", "fig-b", False, False)
    assert a.data == b.data                      # bit-identical on re-runs
    assert "<title>A straight line</title>" in a.data
    assert plt.get_fignums() == []               # closed
    with pytest.raises(ValueError, match="alt"):
        report.glue_figure("x", make(), alt=" ")
