"""The paper's published results (Tables 2, 6, 7) and this study's comparison with them.

:func:`load_paper_results` reads ``parameters/paper_results.yaml``;
:func:`compare_with_paper` compares a result table with it cell by cell and
:func:`format_comparison` prints both side by side.
"""
from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Mapping, Sequence

from .. import validate
from ..csvio import optional_number
from ..errors import ParameterError
from ..files import read_yaml
from .table import IdentificationTable, reference_columns, shape_columns

_ROOT = Path(__file__).resolve().parents[2]


def default_paper_results_path() -> Path:
    """``parameters/paper_results.yaml`` of this checkout."""
    return _ROOT / "parameters" / "paper_results.yaml"


def load_paper_results(path: str | os.PathLike | None = None) -> dict:
    """The paper's Tables 2, 6 and 7 as plain data.

    Parameters
    ----------
    path : path-like, optional
        Default :func:`default_paper_results_path`.

    Returns
    -------
    dict
        Sections ``table2``, ``table6``, ``table7`` as transcribed in the file.
    """
    p = Path(path) if path is not None else default_paper_results_path()
    data = read_yaml(p, "paper results")
    for key in ("table2", "table6", "table7"):
        if not isinstance(data, Mapping) or key not in data:
            raise ParameterError(f"{p}: missing section {key}: not a file of published results (sections "
                                 f"table2, table6, table7, like {default_paper_results_path().name})")
    return data


def paper_rows(paper: Mapping) -> list[dict]:
    """The paper's Tables 6 and 7 as rows of the study's long format.

    Parameters
    ----------
    paper : Mapping
        :func:`load_paper_results`.

    Returns
    -------
    list of dict
        Keys ``noise_level, method (fdd), mode, status, reference_hz, frequency_hz``, the shape
        and reference columns at Table 7's positions (``shape_x7.5, ..., reference_x7.5, ...``) as in
        :meth:`vbi.oma.study.IdentificationTable.records`.
    """
    t6, t7 = paper["table6"], paper["table7"]
    sc, rc = shape_columns(t7["positions_m"]), reference_columns(t7["positions_m"])
    rows = []
    for mode, d6 in t6["modes"].items():
        d7 = t7["modes"][mode]
        for i, lvl in enumerate(t6["noise_levels"]):
            r = {"noise_level": float(lvl), "method": "fdd", "mode": str(mode),
                 "status": "detected" if d6["detected"][i] else "undetected",
                 "reference_hz": d6["theoretical_hz"], "frequency_hz": d6["identified_hz"][i]}
            shp = d7["identified"][i]
            for j, v in enumerate(d7["theoretical"]):
                r[sc[j]] = None if shp is None else shp[j]
                r[rc[j]] = v
            rows.append(r)
    return rows


def compare_with_paper(result_table, paper_results: Mapping | str | os.PathLike, *,
                       freq_tol_hz: float | None = None, shape_tol: float = 0.03, rounding: float = 0.005,
                       sensor_x_m: Sequence[float] | None = None) -> list[dict]:
    """Cell-by-cell comparison of a result table with the paper's Tables 6 and 7.

    Parameters
    ----------
    result_table : IdentificationTable or iterable of dict
        The study's table, or its rows as dicts (the CSV columns, e.g. read back with
        :func:`vbi.csvio.read_table_csv`).
    paper_results : Mapping or path-like
        :func:`load_paper_results`, or the file to load.
    freq_tol_hz : float, optional
        Frequency tolerance, Hz; default twice the table's resolution (else twice the paper's
        0.06 Hz).
    shape_tol : float
        Tolerance of a mode-shape component (-).
    rounding : float
        Half a unit of the paper's last printed digit (0.005: values printed to 0.01), added
        to both tolerances, so a value the paper rounded is not flagged for it.
    sensor_x_m : sequence of float, optional
        Sensor positions of rows given as dicts, m (to find Table 7's positions).

    Returns
    -------
    list of dict
        One per cell: ``table`` ("6" or "7"), ``mode``, ``noise_level`` (None for the
        theoretical column), ``position_m`` (Table 7), ``ours``, ``paper``, ``difference``,
        ``tolerance``, ``within_tolerance``, ``ours_detected``, ``paper_detected``,
        ``status_agrees``.

    Notes
    -----
    A cell is within tolerance if both values exist, differ by at most the tolerance and
    agree on detection; cells where both are undetected agree.  Noise levels or positions
    the table lacks give ``ours = None`` and ``ours_detected = None`` and are never within
    tolerance (missing is not agreement).
    """
    paper = paper_results if isinstance(paper_results, Mapping) else load_paper_results(paper_results)
    if isinstance(result_table, IdentificationTable):
        rows = result_table.records()
        xs = list(result_table.sensor_x_m)
        res = result_table.resolution_hz
    else:
        rows = [dict(r) for r in result_table]
        xs = None
        res = None
    if sensor_x_m is not None:
        xs = [float(v) for v in sensor_x_m]
    t6, t7 = paper["table6"], paper["table7"]
    if freq_tol_hz is None:
        freq_tol_hz = 2.0 * (res if res is not None else float(t6.get("fdd_resolution_hz", 0.06)))
    rounding = validate.number("rounding", rounding, lo=0.0)
    freq_tol_hz = validate.number("freq_tol_hz", freq_tol_hz, lo=0.0) + rounding
    shape_tol = validate.number("shape_tol", shape_tol, lo=0.0) + rounding
    pos = [float(v) for v in t7["positions_m"]]
    if xs is None:          # rows read back from CSV: the positions are in the shape columns' names
        xs = [float(k[len("shape_x"):].split("_")[0]) for k in (rows[0] if rows else {}) if k.startswith("shape_x")]
    names = list(zip(shape_columns(xs), reference_columns(xs)))
    col = {}
    for x in pos:
        hit = [i for i, v in enumerate(xs) if abs(v - x) < 1e-6]
        col[x] = names[hit[0]] if hit else None
    def find(mode, level):
        for r in rows:
            lv = optional_number(r.get("noise_level"))
            if (str(r.get("mode")) == mode and r.get("method") in (None, "fdd") and lv is not None
                    and abs(lv - level) < 1e-9):
                return r
        return None

    def cell(table, mode, level, position, ours, pap, tol, ours_det, pap_det):
        diff = None if (ours is None or pap is None) else ours - pap
        agree = None if ours_det is None else (ours_det == pap_det)
        if ours_det is None:
            within = False
        elif ours is None and pap is None:
            within = bool(agree)
        else:
            within = bool(diff is not None and abs(diff) <= tol + 1e-12 and agree)
        return {"table": table, "mode": mode, "noise_level": level, "position_m": position, "ours": ours,
                "paper": pap, "difference": diff, "tolerance": tol, "within_tolerance": within,
                "ours_detected": ours_det, "paper_detected": pap_det, "status_agrees": agree}

    out = []
    for mode, d6 in t6["modes"].items():
        mode = str(mode)
        ref_rows = [r for r in rows if str(r.get("mode")) == mode and optional_number(r.get("reference_hz")) is not None]
        ours_ref = optional_number(ref_rows[0]["reference_hz"]) if ref_rows else None
        out.append(cell("6", mode, None, None, ours_ref, optional_number(d6["theoretical_hz"]), freq_tol_hz,
                        None if ours_ref is None else True, True))
        for i, lvl in enumerate(t6["noise_levels"]):
            r = find(mode, float(lvl))
            det = None if r is None else (r.get("status") == "detected")
            ours = None if r is None or not det else optional_number(r.get("frequency_hz"))
            out.append(cell("6", mode, float(lvl), None, ours, optional_number(d6["identified_hz"][i]), freq_tol_hz,
                            det, bool(d6["detected"][i])))
    for mode, d7 in t7["modes"].items():
        mode = str(mode)
        ref_rows = [r for r in rows if str(r.get("mode")) == mode]
        for j, x in enumerate(pos):
            c = col[x]
            ours_ref = None
            if c is not None:
                for r in ref_rows:
                    if optional_number(r.get(c[1])) is not None:
                        ours_ref = optional_number(r.get(c[1]))
                        break
            out.append(cell("7", mode, None, x, ours_ref, optional_number(d7["theoretical"][j]), shape_tol,
                            None if ours_ref is None else True, True))
        for i, lvl in enumerate(t7["noise_levels"]):
            r = find(mode, float(lvl))
            shp = d7["identified"][i]
            pap_det = bool(d7["detected"][i])
            for j, x in enumerate(pos):
                c = col[x]
                det = None if (r is None or c is None) else (r.get("status") == "detected")
                ours = None if not det else optional_number(r.get(c[0]))
                out.append(cell("7", mode, float(lvl), x, ours, None if shp is None else optional_number(shp[j]), shape_tol,
                                det, pap_det))
    return out


def _fmt(v, nd=2, width=6) -> str:
    """``v`` rounded to ``nd`` decimals in ``width`` columns (``-`` for None, never ``-0.00``)."""
    if v is None:
        return "-".rjust(width)
    return f"{round(float(v), nd) + 0.0:{width}.{nd}f}"      # + 0.0: no "-0.00"


def format_comparison(table: IdentificationTable, paper: Mapping) -> str:
    """Plain-text Tables 6 and 7, each cell as *this study | the paper*.

    Parameters
    ----------
    table : IdentificationTable
        The study's identification of one record.
    paper : Mapping
        :func:`load_paper_results`.

    Returns
    -------
    str
        The header (record, FDD, noise definition, parked vehicle, detection thresholds),
        Table 6 (frequencies), Table 7 (shapes), the other peaks at each level and, for each
        undetected mode, the strongest candidate and the thresholds it missed; then
        :func:`format_methods` (EFDD, SSI-cov).  Tables 6 and 7 are FDD's: without FDD among
        the table's methods only the methods' table is given.
    """
    t6, t7 = paper["table6"], paper["table7"]
    plev = [float(v) for v in t6["noise_levels"]]
    levels = list(table.noise_levels)

    def pidx(lv):
        for i, p in enumerate(plev):
            if abs(p - lv) < 1e-9:
                return i
        return None

    def pair(ours, pap, det_ours=True, det_pap=True, nd=2):
        a = "undet." if not det_ours else _fmt(ours, nd, 6)
        b = "undet." if not det_pap else _fmt(pap, nd, 6)
        return f"{a:>6} |{b:>6}"

    out = io.StringIO()
    w = out.write
    cond = t6.get("conditions", {})
    w(f"Identification of {table.source or 'record'}: FDD, resolution {table.resolution_hz:.4f} Hz, "
      f"noise = {table.noise_definition} ratio, seed {table.seed}\n")
    if table.vehicle is not None:
        v = table.vehicle
        w(f"Parked vehicle ({v.source}, {v.excitation}): {v.frequency_hz:.3f} Hz, half-power band "
          f"[{v.band_hz[0]:.3f}, {v.band_hz[1]:.3f}] Hz excluded (zeta ~ {v.damping_ratio:.2f}; model "
          f"{_fmt(v.model_frequency_hz, 3, 5)} Hz, zeta {_fmt(v.model_damping_ratio, 2, 4)})\n")
    idt = table.identifications[0]
    w(f"Detection: alpha = {idt.false_alarm_probability:g} over {idt.n_lines_tested} lines, nu = {idt.dof:.1f}; "
      f"prominence > {idt.prominence_threshold:.3f} x floor; coherence MAC at +-d lines, d from the peak's "
      f"half-power band (1..{idt.coherence_lag_lines}), > {idt.coherence_threshold:.3f} at d = "
      f"{idt.coherence_lag_lines}; mode n: in its band and shape MAC >= {idt.shape_mac_threshold:.4f}\n")
    w(f"Each cell: this study | paper (paper: {', '.join(f'{k} {v}' for k, v in cond.items()) or 'see Table 6'})\n\n")

    labels = list(t6["modes"].keys())
    if "fdd" not in table.methods:     # the paper's tables are FDD's
        w("Tables 6 and 7 (FDD): not compared, FDD is not among the methods run (add fdd to --method)\n")
        w(format_methods(table, labels))
        return out.getvalue()
    head = "Table 6 - natural frequencies (Hz)\nmode   theoretical   " + "".join(
        f"{f'{lv * 100:g} % noise':>16}" for lv in levels) + "\n"
    w(head)
    for mode in labels:
        d6 = t6["modes"][mode]
        ref = table.reference.frequencies_hz[table.reference.labels.index(mode)] if (
            table.reference is not None and mode in table.reference.labels) else None
        line = f"{mode:<5}{pair(ref, d6['theoretical_hz']):>14}  "
        for lv in levels:
            r = table.row(mode, lv)
            i = pidx(lv)
            det_o = r is not None and r.status == "detected"
            if i is None:
                cellv = f"{('undet.' if not det_o else _fmt(r.frequency_hz)):>6} |{'n/a':>6}"
            else:
                cellv = pair(r.frequency_hz if det_o else None, d6["identified_hz"][i], det_o, bool(d6["detected"][i]))
            line += f"{cellv:>16}"
        w(line + "\n")
    w("\nTable 7 - normalised mode shapes\nmode  x (m)  theoretical   " + "".join(
        f"{f'{lv * 100:g} % noise':>16}" for lv in levels) + "\n")
    pos = [float(v) for v in t7["positions_m"]]
    xs = list(table.sensor_x_m)
    for mode in labels:
        d7 = t7["modes"][mode]
        for j, x in enumerate(pos):
            c = next((i for i, v in enumerate(xs) if abs(v - x) < 1e-6), None)
            ref = None
            if table.reference is not None and mode in table.reference.labels and c is not None:
                ref = table.reference.shapes[table.reference.labels.index(mode)][c]
            line = f"{mode if j == 0 else '':<5}{x:6.2f}{pair(ref, d7['theoretical'][j]):>14}  "
            for lv in levels:
                r = table.row(mode, lv)
                i = pidx(lv)
                det_o = r is not None and r.status == "detected" and c is not None
                ours = r.shape[c] if det_o else None
                if i is None:
                    cellv = f"{('undet.' if not det_o else _fmt(ours)):>6} |{'n/a':>6}"
                else:
                    shp = d7["identified"][i]
                    cellv = pair(ours, None if shp is None else shp[j], det_o, bool(d7["detected"][i]))
                line += f"{cellv:>16}"
            w(line + "\n")
    w("\nOther peaks (Hz; vehicle: inside the parked vehicle's band; unmatched: not a reference mode by band and shape):\n")
    fdd_rows = [r for r in table.rows if r.method == "fdd"]      # the notes below are FDD's too
    for lv in levels:
        parts = []
        for kind in ("vehicle", "unmatched"):
            fr = [r.frequency_hz for r in fdd_rows if r.mode == kind and abs(r.noise_level - lv) < 1e-9]
            if fr:
                parts.append(f"{kind} " + ", ".join(f"{v:.2f}" for v in fr))
        w(f"  {lv * 100:g} % noise: {'; '.join(parts) if parts else 'none'}\n")
    und = [r for r in fdd_rows if r.status == "undetected"]
    if und:
        w("Undetected modes (strongest candidate within the matching tolerance):\n")
        for r in und:
            if r.candidate_hz is None:
                w(f"  {r.noise_level * 100:g} % noise, mode {r.mode}: no candidate\n")
            else:
                w(f"  {r.noise_level * 100:g} % noise, mode {r.mode}: {r.candidate_hz:.3f} Hz {r.candidate_status}, "
                  f"prominence {r.prominence_ratio:.2f} (> {r.prominence_threshold:.2f} needed), coherence "
                  f"{r.coherence_mac:.3f} at +-{r.coherence_lag_lines} lines (> {r.coherence_threshold:.3f} needed), "
                  f"shape MAC {_fmt(r.candidate_mac, 3, 5)} (>= {r.mac_threshold:.4f} needed)\n")
    w(format_methods(table, labels))
    return out.getvalue()


def format_methods(table: IdentificationTable, modes: Sequence[str] | None = None) -> str:
    """Plain-text frequencies and damping of the methods other than FDD (EFDD, SSI-cov), one line
    per mode and method, a cell per noise level: ``f (Hz) / zeta (%)``, ``undet.`` where the
    method did not find the mode; the first cell is the reference (the bare beam's frequency,
    the coupled system's damping where known).  Empty if the table has FDD rows only."""
    methods = [m for m in table.methods if m != "fdd"]
    if not methods:
        return ""
    if modes is None:   # the reference modes, else the labels of what was detected (P1, P2, ...)
        modes = (list(table.reference.labels) if table.reference is not None else
                 list(dict.fromkeys(r.mode for r in table.rows if r.status == "detected")))
    levels = list(table.noise_levels)

    def cell(f, z):
        return f"{_fmt(f, 2, 6)} /{_fmt(None if z is None else 100 * z, 2, 5)}"

    out = io.StringIO()
    w = out.write
    w("\nFrequency (Hz) / damping ratio (%) by method; reference: bare-beam frequency, coupled-system damping\n")
    w(f"{'mode':<6}{'method':<8}{'reference':>15}" + "".join(f"{f'{lv * 100:g} % noise':>16}" for lv in levels) + "\n")
    for mode in modes:
        for m in methods:
            rows = [table.row(mode, lv, m) for lv in levels]
            known = [r for r in rows if r is not None]
            if not known:
                continue
            line = f"{mode:<6}{m:<8}{cell(known[0].reference_hz, known[0].reference_damping_ratio):>15}"
            for r in rows:
                det = r is not None and r.status == "detected"
                line += f"{cell(r.frequency_hz, r.damping_ratio) if det else 'undet.':>16}"
            w(line + "\n")
    return out.getvalue()
