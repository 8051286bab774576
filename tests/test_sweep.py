"""vbi.sweep's grid files on a tiny throwaway notebook; running sweeps (`vbi sweep`) is tested
in tests/test_cli.py."""
from __future__ import annotations

from pathlib import Path

import pytest
from sweep_notebook import PARAMS_CELL, make_grid as _grid, make_notebook as _notebook

from vbi import sweep
from vbi.errors import InputFileError


def test_points_cartesian_product_and_ids(tmp_path):
    g = sweep.load_grid(_grid(tmp_path, "notebook: nb/tiny.ipynb\ngrid:\n  a: [1, 2, 3]\n"
                                        "  label: [p, q]\n  values: [[0.1, 0.2]]\n"))
    pts = g.points()
    assert [p.values["a"] for p in pts] == [1, 1, 2, 2, 3, 3]  # first key slowest
    assert [p.values["label"] for p in pts] == ["p", "q"] * 3
    assert all(p.values["values"] == [0.1, 0.2] for p in pts)
    assert pts[3].id == "003-a=2_label=q"  # only varying parameters name the point
    assert len({p.id for p in pts}) == 6
    assert g.notebook == (tmp_path / "nb" / "tiny.ipynb").resolve()
    assert g.out == tmp_path / "sweeps" / "g"


def test_parameter_hidden_by_an_equals_sign_in_its_comment(tmp_path):
    # papermill skips parameters-cell lines with more than one "=": `speed` is then "not declared"
    grid = _grid(tmp_path, "notebook: nb3/tiny.ipynb\ngrid:\n  speed: [10, 20]\n  a: [1]\n")
    _notebook(tmp_path / "nb3", params_cell=PARAMS_CELL + "speed = 20.0  # m/s (paper: v = 20)\n")
    with pytest.raises(InputFileError) as exc:
        sweep.load_grid(grid)
    msg = str(exc.value)
    assert "speed not in the parameters cell of tiny.ipynb" in msg and str(grid) in msg
    assert "Likely cause: papermill ignores parameters-cell lines with more than one '='" in msg
    assert "line 7: 'speed = 20.0  # m/s (paper: v = 20)'" in msg and "trailing comment" in msg
    # with the comment fixed the same grid validates
    _notebook(tmp_path / "nb3", params_cell=PARAMS_CELL + "speed = 20.0  # m/s (paper: 20)\n")
    assert [p.values["speed"] for p in sweep.load_grid(grid).points()] == [10, 20]
    # a name that is simply absent gets no such hint
    grid = _grid(tmp_path, "notebook: nb/tiny.ipynb\ngrid:\n  speed: [1]\n")
    with pytest.raises(InputFileError) as exc:
        sweep.load_grid(grid)
    assert "papermill ignores" not in str(exc.value)


def test_notebook_without_parameters_cell(tmp_path):
    grid = _grid(tmp_path, "notebook: nb2/tiny.ipynb\ngrid:\n  a: [1]\n")
    _notebook(tmp_path / "nb2", with_parameters=False)
    with pytest.raises(InputFileError, match="no cell tagged 'parameters'"):
        sweep.load_grid(grid)


def test_missing_grid_file(tmp_path):
    with pytest.raises(InputFileError, match="cannot read grid file"):
        sweep.load_grid(tmp_path / "nope.yaml")


def test_repository_noise_grid_is_well_formed():
    """parameters/grids/noise.yaml: classes A-C x seeds, all noise levels in one run."""
    path = Path(__file__).resolve().parent.parent / "parameters" / "grids" / "noise.yaml"
    from vbi.files import yaml_load
    data = yaml_load(path.read_text())
    assert data["grid"]["roughness_class"] == ["A", "B", "C"]
    assert data["grid"]["noise_levels"] == [[0.0, 0.1, 0.2, 0.3]]
    assert len(data["grid"]["seed"]) >= 1
    nb = Path(__file__).resolve().parent.parent / data["notebook"]
    if nb.is_file():  # the chapter exists: the grid must validate against it
        assert len(sweep.load_grid(path).points()) == 3 * len(data["grid"]["seed"])


# --------------------------------------------------------------------------- resume, dask
import contextlib
import json
import os
import signal
import threading
import time

import nbformat

from vbi import cli

DASK_PARAMS = """\
a = 1
slow_a = -1
sleep_s = 0.0
marker_dir = "."
results_csv = "results.csv"
"""

DASK_WORK = """\
import csv, os, pathlib, time
d = pathlib.Path(marker_dir)
(d / f"start-{a}-{os.getppid()}-{os.getpid()}-{time.time_ns()}").write_text("")
if (d / f"fail-{a}").exists():
    raise RuntimeError(f"fail flag for a={a}")
if a == slow_a:
    time.sleep(sleep_s)
with open(results_csv, "w", newline="") as f:
    csv.writer(f).writerows([["metric", "value"], ["twice_a", 2 * a]])
"""


def _marker_notebook(tmp_path):
    (tmp_path / "pyproject.toml").write_text("")
    nb = nbformat.v4.new_notebook()
    p = nbformat.v4.new_code_cell(DASK_PARAMS)
    p.metadata["tags"] = ["parameters"]
    nb.cells = [p, nbformat.v4.new_code_cell(DASK_WORK)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    (tmp_path / "nb").mkdir()
    nbformat.write(nb, str(tmp_path / "nb" / "m.ipynb"))
    marks = tmp_path / "marks"
    marks.mkdir()
    return marks


def _grid_file(tmp_path, marks, extra=""):
    g = tmp_path / "g.yaml"
    g.write_text(f"notebook: nb/m.ipynb\nfixed:\n  marker_dir: {json.dumps(str(marks))}\n{extra}"
                 "grid:\n  a: [1, 2, 3]\n")
    return g


def _starts(marks, a=None):
    """Start markers (of point ``a``) in the order the attempts started."""
    names = [p.name for p in marks.glob("start-*") if a is None or p.name.split("-")[1] == str(a)]
    return sorted(names, key=lambda n: int(n.split("-")[4]))


def _rows(out):
    from sweep_notebook import read_rows
    return sorted((r["point_id"], r["value"]) for r in read_rows(out / "results.csv"))


@pytest.mark.slow
def test_resume_skips_up_to_date_points_and_reruns_failed_ones(tmp_path, capsys):
    marks = _marker_notebook(tmp_path)
    grid, out = _grid_file(tmp_path, marks), tmp_path / "out"
    (marks / "fail-2").write_text("")
    # first run on a dask LocalCluster (--scheduler local): point a=2 fails
    assert cli.main(["sweep", str(grid), "--out", str(out), "--scheduler", "local", "--jobs", "2"]) == 1
    assert "dask local" in capsys.readouterr().err
    assert _rows(out) == [("000-a=1", "2"), ("002-a=3", "6")] and len(_starts(marks)) == 3
    # rerun (local pool): only the failed point runs
    (marks / "fail-2").unlink()
    assert cli.main(["sweep", str(grid), "--out", str(out), "--jobs", "1"]) == 0
    err = capsys.readouterr().err
    assert "2 up to date, 1 to run" in err and len(_starts(marks, 2)) == 2 and len(_starts(marks)) == 4
    assert _rows(out) == [("000-a=1", "2"), ("001-a=2", "4"), ("002-a=3", "6")]
    summary = json.loads((out / "sweep.json").read_text())
    assert [p["skipped"] for p in summary["points"]] == [True, False, True]
    assert summary["environment"]["code_digest"]
    # unchanged: nothing runs; --force: everything runs
    assert cli.main(["sweep", str(grid), "--out", str(out), "--jobs", "1"]) == 0
    assert "3 up to date, 0 to run" in capsys.readouterr().err and len(_starts(marks)) == 4
    assert cli.main(["sweep", str(grid), "--out", str(out), "--jobs", "1", "--force"]) == 0
    assert len(_starts(marks)) == 7
    # a changed input (the notebook) reruns its points; a point whose table vanished reruns
    nb = tmp_path / "nb" / "m.ipynb"
    nb.write_text(nb.read_text().replace("sleep_s = 0.0", "sleep_s = 0.0  # changed"))
    (out / "points" / "000-a=1.csv").unlink()
    assert cli.main(["sweep", str(grid), "--out", str(out), "--jobs", "1"]) == 0
    assert len(_starts(marks)) == 10 and _rows(out)[0] == ("000-a=1", "2")
    assert not [p.name for p in (out / "points").iterdir() if p.name.startswith(".")]


@pytest.mark.slow
def test_dask_cluster_worker_killed_mid_point_is_retried_elsewhere(tmp_path, capsys):
    from distributed import LocalCluster
    marks = _marker_notebook(tmp_path)
    grid, out = _grid_file(tmp_path, marks, "  slow_a: 2\n  sleep_s: 6.0\n"), tmp_path / "out"
    killed = []

    def killer():
        t_end = time.time() + 120
        while time.time() < t_end and not killed:
            started = _starts(marks, 2)
            if started:
                _, _, worker, kernel, _ = started[0].split("-")
                time.sleep(0.5)                       # in the middle of the point (it sleeps 6 s)
                for pid in (int(worker), int(kernel)):
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(pid, signal.SIGKILL)
                killed.append(int(worker))
            time.sleep(0.1)

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=50) as cluster:
        th = threading.Thread(target=killer, daemon=True)
        th.start()
        code = cli.main(["sweep", str(grid), "--out", str(out), "--scheduler", cluster.scheduler_address])
        th.join(5)
    err = capsys.readouterr().err
    assert killed, "the worker running point a=2 was not found"
    assert code == 0, err
    assert _rows(out) == [("000-a=1", "2"), ("001-a=2", "4"), ("002-a=3", "6")]   # every point exactly once
    attempts = _starts(marks, 2)
    assert len(attempts) == 2 and attempts[1].split("-")[2] != str(killed[0])     # retried on another worker
    assert not [p.name for p in (out / "points").iterdir() if p.name.startswith(".")]


def test_bad_scheduler_address(tmp_path, capsys):
    marks = _marker_notebook(tmp_path)
    grid = _grid_file(tmp_path, marks)
    for bad, words in (("localhost:8786", "must be local or a dask scheduler address"),
                       ("tcp://127.0.0.1:9", "cannot connect")):
        code = cli.main(["sweep", str(grid), "--out", str(tmp_path / "out"), "--scheduler", bad])
        err = capsys.readouterr().err
        assert code == 2 and words in err and err.count("\n") == 1, err
    assert not _starts(marks) and not (tmp_path / "out").exists()
