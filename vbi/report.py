"""Tables and figures for the book: HTML/Markdown tables that fit the page, readable figures.

The chapters compute with the package and *show* with this module:

- :class:`Table` (built by :func:`html_table`) is a small result table.  In a notebook it
  renders as an HTML table (``_repr_html_``) with a small font, wrapping cells and no fixed
  width, so it fits the book's content column at 1280 px; :meth:`Table.to_markdown` gives
  the same table as a GitHub-flavoured Markdown table, and ``repr`` a plain-text table
  (what nbval compares in cells tagged ``nbval-check-output``).  Highlighted cells (e.g.
  a deviation from the paper) are bold on a tinted background in HTML, bold in Markdown
  and marked ``*`` in text.
- :func:`comparison_table` puts this study and the paper side by side with the deviation
  and highlights the deviations beyond a tolerance.
- :func:`figure_style` / :func:`use_book_style` set matplotlib up for the column width
  (6.5 in wide figures, 10-11 pt fonts) and SVG output; :func:`glue_figure` glues a figure
  for a numbered, captioned ``{glue:figure}`` and closes it.

The HTML carries inline styles, so a table looks right in Jupyter too; the book adds
``book/_static/vbi.css`` for the class names used here (``vbi-table``, ``vbi-highlight``).
"""
from __future__ import annotations

import contextlib
import html
import io
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping, Sequence

__all__ = ["Table", "html_table", "comparison_table", "format_value", "figure_style",
           "use_book_style", "glue_figure", "BOOK_RC", "MISSING"]

MISSING = "—"  # how a missing value (None, NaN) is shown

#: matplotlib rc for figures shown at the book's column width (~ 6.5 in at 1280 px).
BOOK_RC: dict[str, Any] = {
    "figure.figsize": (6.5, 3.6),
    "figure.dpi": 100,
    "figure.constrained_layout.use": True,
    "savefig.format": "svg",
    "savefig.dpi": 200,          # raster fallbacks (PNG) at 2x
    "svg.hashsalt": "vbi-oma",   # deterministic SVG ids: outputs do not change on re-runs
    "svg.fonttype": "path",
    "font.size": 10.0,
    "axes.titlesize": 11.0,
    "axes.labelsize": 10.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "legend.fontsize": 9.0,
    "legend.title_fontsize": 9.0,
    "figure.titlesize": 11.0,
    "lines.linewidth": 1.3,
    "axes.grid": True,
    "grid.alpha": 0.3,
}

Highlight = Callable[[int, str, Any], bool]

_TABLE_STYLE = ("font-size:0.85em;border-collapse:collapse;width:auto;max-width:100%;"
                "table-layout:auto;margin:0.5em 0")
_CELL_STYLE = "padding:0.2em 0.6em;border-bottom:1px solid #ccc;overflow-wrap:anywhere"
_HIGHLIGHT_STYLE = "background:#ffe3a3;font-weight:bold"


def format_value(value: Any, fmt: str | Callable[[Any], str] | None = None) -> str:
    """One table cell as text.

    Parameters
    ----------
    value : object
        The cell's value; ``None`` and NaN are shown as :data:`MISSING`.
    fmt : str, callable or None
        A format spec (``".3f"``), a ``str.format`` template (``"{:.2f} Hz"``) or a
        function of the value.  None: integers and texts as they are, other numbers with
        four significant digits.

    Returns
    -------
    str
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return MISSING
    if callable(fmt):
        return str(fmt(value))
    if fmt is not None:
        return fmt.format(value) if "{" in fmt else format(value, fmt)
    if isinstance(value, bool) or isinstance(value, numbers.Integral):
        return str(value)
    if isinstance(value, numbers.Real):
        return f"{float(value):.4g}"
    return str(value)


@dataclass(frozen=True)
class Table:
    """A small result table: rows of cells under named columns.

    Attributes
    ----------
    columns : tuple of str
        Column headers.
    cells : tuple of tuple of str
        The formatted cells, one tuple per row.
    highlighted : frozenset of (int, int)
        (row, column) indices of highlighted cells.
    caption : str or None
        Caption shown above the table.
    align : tuple of str
        ``"left"`` or ``"right"`` per column (numbers right).
    """

    columns: tuple[str, ...]
    cells: tuple[tuple[str, ...], ...]
    highlighted: frozenset = field(default_factory=frozenset)
    caption: str | None = None
    align: tuple[str, ...] = ()

    def _align(self, j: int) -> str:
        return self.align[j] if j < len(self.align) else "left"

    def _repr_html_(self) -> str:
        esc = html.escape
        out = [f'<table class="vbi-table" style="{_TABLE_STYLE}">']
        if self.caption:
            out.append(f'<caption style="caption-side:top;text-align:left;font-weight:bold">'
                       f"{esc(self.caption)}</caption>")
        out.append("<thead><tr>" + "".join(
            f'<th style="{_CELL_STYLE};text-align:{self._align(j)}">{esc(c)}</th>'
            for j, c in enumerate(self.columns)) + "</tr></thead><tbody>")
        for i, row in enumerate(self.cells):
            tds = []
            for j, cell in enumerate(row):
                hit = (i, j) in self.highlighted
                cls = ' class="vbi-highlight"' if hit else ""
                style = f"{_CELL_STYLE};text-align:{self._align(j)}" + (
                    f";{_HIGHLIGHT_STYLE}" if hit else "")
                tds.append(f'<td{cls} style="{style}">{esc(cell)}</td>')
            out.append("<tr>" + "".join(tds) + "</tr>")
        out.append("</tbody></table>")
        return "".join(out)

    def to_markdown(self) -> str:
        """The table as a GitHub-flavoured Markdown table (highlighted cells bold).

        Returns
        -------
        str
            Caption (if any) in bold, a blank line, then the table.
        """
        def md(text: str) -> str:
            return text.replace("|", r"\|").replace("\n", " ")

        rule = ["---:" if self._align(j) == "right" else "---" for j in range(len(self.columns))]
        lines = ["| " + " | ".join(md(c) for c in self.columns) + " |",
                 "| " + " | ".join(rule) + " |"]
        for i, row in enumerate(self.cells):
            lines.append("| " + " | ".join(
                f"**{md(c)}**" if (i, j) in self.highlighted and c else md(c)
                for j, c in enumerate(row)) + " |")
        head = [f"**{md(self.caption)}**", ""] if self.caption else []
        return "\n".join(head + lines)

    def _repr_markdown_(self) -> str:
        return self.to_markdown()

    def to_text(self) -> str:
        """The table as aligned plain text (highlighted cells end in ``*``).

        Returns
        -------
        str
        """
        rows = [list(self.columns)] + [
            [c + (" *" if (i, j) in self.highlighted else "") for j, c in enumerate(row)]
            for i, row in enumerate(self.cells)]
        widths = [max(len(r[j]) for r in rows) for j in range(len(self.columns))]

        def line(r: list[str]) -> str:
            return "  ".join(c.rjust(w) if self._align(j) == "right" else c.ljust(w)
                             for j, (c, w) in enumerate(zip(r, widths))).rstrip()

        body = [line(rows[0]), "  ".join("-" * w for w in widths)] + [line(r) for r in rows[1:]]
        return "\n".join(([self.caption] if self.caption else []) + body)

    def __repr__(self) -> str:
        return self.to_text()

    def to_dict(self) -> dict[str, Any]:
        """Plain data: columns, cells, highlighted [row, column] pairs and caption."""
        return {"columns": list(self.columns), "cells": [list(r) for r in self.cells],
                "highlighted": sorted([list(p) for p in self.highlighted]),
                "caption": self.caption}


def html_table(rows: Sequence[Sequence[Any]] | Sequence[Mapping[str, Any]],
               columns: Sequence[str], *, caption: str | None = None,
               highlight: Highlight | Sequence[tuple[int, str]] | None = None,
               formats: Mapping[str, str | Callable[[Any], str]] | None = None) -> Table:
    """Build a :class:`Table` from rows of values.

    Parameters
    ----------
    rows : sequence of sequences or of mappings
        One entry per row: the values in column order, or a mapping column -> value
        (missing keys are shown as :data:`MISSING`).
    columns : sequence of str
        Column headers.
    caption : str, optional
        Caption shown above the table.
    highlight : callable, sequence of (row, column) or None
        Which cells to highlight: a function ``(row index, column name, value) -> bool``,
        or (row index, column name) pairs.
    formats : mapping, optional
        Column name -> format for :func:`format_value` (default: numbers to 4 digits).

    Returns
    -------
    Table
        Columns whose values are all numbers (or missing) are right-aligned.
    """
    columns = tuple(str(c) for c in columns)
    formats = dict(formats or {})
    unknown = set(formats) - set(columns)
    if unknown:
        raise ValueError(f"formats: unknown columns {sorted(unknown)}; columns are {list(columns)}")
    values = []
    for i, row in enumerate(rows):
        if isinstance(row, Mapping):
            row = [row.get(c) for c in columns]
        row = list(row)
        if len(row) != len(columns):
            raise ValueError(f"rows[{i}] has {len(row)} values for {len(columns)} columns")
        values.append(row)
    if callable(highlight):
        marked = {(i, j) for i, row in enumerate(values) for j, c in enumerate(columns)
                  if highlight(i, c, row[j])}
    else:
        index = {c: j for j, c in enumerate(columns)}
        marked = {(int(i), index[c]) for i, c in (highlight or ())}
    cells = tuple(tuple(format_value(v, formats.get(c)) for v, c in zip(row, columns))
                  for row in values)
    align = tuple("right" if values and all(
        v is None or (isinstance(v, numbers.Real) and not isinstance(v, bool)) for v in col)
        else "left" for col in zip(*values)) if values else ()
    return Table(columns=columns, cells=cells, highlighted=frozenset(marked),
                 caption=caption, align=align)


def comparison_table(quantities: Sequence[str], ours: Sequence[float | None],
                     paper: Sequence[float | None], *, tolerance: float | Sequence[float],
                     quantity: str = "quantity", relative: bool = False,
                     fmt: str = ".2f", caption: str | None = None,
                     labels: tuple[str, str, str] = ("this study", "paper", "deviation")
                     ) -> Table:
    """This study and the paper side by side, deviations beyond a tolerance highlighted.

    Parameters
    ----------
    quantities : sequence of str
        Row labels (e.g. ``"f1 (Hz)"``).
    ours, paper : sequences of float or None
        This study's and the paper's values, same length as `quantities`; None means
        "not found" (undetected) and is shown as :data:`MISSING`.
    tolerance : float or sequence of float
        Largest deviation that is not highlighted, in the values' unit (or in percent
        when `relative`); one value for all rows or one per row.
    quantity : str
        Header of the label column.
    relative : bool
        Deviation as ``100 (ours - paper) / |paper|`` in percent instead of ``ours - paper``.
    fmt : str
        Format spec of the values and of the deviation.
    caption : str, optional
        Caption shown above the table.
    labels : (str, str, str)
        Headers of the value columns and of the deviation column.

    Returns
    -------
    Table
        The deviation cell is highlighted when it exceeds the tolerance, or when only one
        of the two values exists (it then reads "only this study" / "only the paper").
    """
    n = len(quantities)
    if len(ours) != n or len(paper) != n:
        raise ValueError(f"quantities, ours, paper have lengths {n}, {len(ours)}, {len(paper)}")
    tol = [float(tolerance)] * n if isinstance(tolerance, numbers.Real) else list(tolerance)
    if len(tol) != n:
        raise ValueError(f"tolerance has {len(tol)} values for {n} rows")
    rows, marked = [], []

    def missing(v: float | None) -> bool:
        return v is None or (isinstance(v, float) and math.isnan(v))

    for i, (q, a, b) in enumerate(zip(quantities, ours, paper)):
        if missing(a) and missing(b):
            dev = "both missing"
        elif missing(a) or missing(b):
            dev = "only the paper" if missing(a) else "only this study"
            marked.append((i, labels[2]))
        else:
            d = float(a) - float(b)
            if relative:
                d = 100.0 * d / abs(float(b)) if b else math.inf
            dev = f"{d:+{fmt}}" + (" %" if relative else "")
            if abs(d) > tol[i] + 1e-12 * max(1.0, abs(tol[i])):
                marked.append((i, labels[2]))
        rows.append([q, a, b, dev])
    table = html_table(rows, (quantity, *labels), caption=caption, highlight=marked,
                       formats={labels[0]: fmt, labels[1]: fmt})
    return Table(columns=table.columns, cells=table.cells, highlighted=table.highlighted,
                 caption=caption, align=(table._align(0), "right", "right", "right"))


@contextlib.contextmanager
def figure_style(rc: Mapping[str, Any] | None = None) -> Iterator[None]:
    """Context in which matplotlib uses the book's figure style (:data:`BOOK_RC`).

    Parameters
    ----------
    rc : mapping, optional
        matplotlib rc settings to change on top of :data:`BOOK_RC`, e.g.
        ``{"figure.figsize": (6.5, 5.0)}`` (sizes in inches, fonts in points).

    Yields
    ------
    None
    """
    import matplotlib as mpl

    with mpl.rc_context({**BOOK_RC, **dict(rc or {})}):
        yield


def use_book_style() -> None:
    """Set the book's figure style for the whole session and SVG inline output.

    Updates ``matplotlib.rcParams`` with :data:`BOOK_RC` and, inside IPython, makes the
    inline backend (and so ``glue``) emit SVG.
    """
    import matplotlib as mpl

    mpl.rcParams.update(BOOK_RC)
    try:
        from IPython import get_ipython
        if get_ipython() is not None:
            from matplotlib_inline.backend_inline import set_matplotlib_formats
            set_matplotlib_formats("svg")
    except ImportError:  # pragma: no cover - IPython is in the lock
        pass


def glue_figure(name: str, fig: Any, *, alt: str) -> None:
    """Glue a matplotlib figure for a ``{glue:figure}`` directive and close it.

    Parameters
    ----------
    name : str
        The glue key, used as ``{glue:figure} name`` with ``:name:`` and a caption.
    fig : matplotlib.figure.Figure
        The figure.
    alt : str
        What the figure shows, in words; stored as the SVG's title and description.  The
        book also needs it as the directive's ``:alt:`` option (myst-nb takes an image's
        alt text from there).

    Notes
    -----
    The figure is displayed as SVG when :func:`use_book_style` was called.
    """
    import matplotlib as mpl
    import matplotlib.pyplot as plt
    from IPython.display import SVG
    from myst_nb import glue

    if not alt or not alt.strip():
        raise ValueError("glue_figure: alt text must not be empty")
    buf = io.StringIO()
    with mpl.rc_context({"svg.hashsalt": BOOK_RC["svg.hashsalt"]}):
        fig.savefig(buf, format="svg", metadata={"Title": alt, "Description": alt, "Date": None})
    plt.close(fig)
    glue(name, SVG(buf.getvalue()), display=False)
