"""Hardening (issue 11, item 5): a fuzz of bad inputs through ``vbi.cli.main`` in-process.

Every case must give exactly one ``vbi: error:`` line on stderr naming the parameter (and the
value), exit status 2, nothing on stdout, no traceback, and leave every folder as it was:
nothing written, nothing overwritten, no side file.  The issue's own examples come first.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oma.synthetic import paper_like_record

from vbi import cli, fieldio
from vbi.parameters import default_path
from vbi.record import Record

PAPER = str(default_path())
ROOT = Path(__file__).resolve().parent.parent
TRAFFIC_HEAD = "class,entry_time_s,speed_m_s,body_mass_kg,stiffness_n_m,damping_n_s_m,wheel_mass_kg\n"


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """Input files, good and bad, in one folder that no case may change."""
    d = tmp_path_factory.mktemp("inputs")
    run = paper_like_record(d / "run.npz", duration_s=60.0)
    fieldio.export_run(run, d / "run.csv")
    fieldio.export_run(run, d / "run.uff")
    rec = Record.load(run)
    np.savez(d / "strings.npz", fs=rec.fs, vehicle_acc=np.array([["a", "b", "c"]] * 10), sensor_x=rec.sensor_x,
             bridge_acc=rec.bridge_acc[:10], bridge_disp=rec.bridge_disp[:10], bridge_x=rec.bridge_x,
             seed=1, params=rec.params, version="t")
    (d / "random.npz").write_bytes(os.urandom(4096))
    (d / "empty.npz").write_bytes(b"")
    (d / "latin1.yaml").write_bytes(Path(PAPER).read_bytes().replace(b"# The paper's", "# Le cas \u00e9t\u00e9".encode("latin-1")))
    (d / "dup.yaml").write_text(Path(PAPER).read_text() + "seed: 7\n")
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "bad.yaml").write_text("bridge: [oops\n")
    (d / "empty.yaml").write_text("")
    (d / "nobridge.yaml").write_text("\n".join(l for l in Path(PAPER).read_text().splitlines()
                                               if not l.startswith("seed")) + "\n")
    (d / "slow.csv").write_text(TRAFFIC_HEAD + "car,0.0,1e-9,1500,2e4,3e3,50\n")
    (d / "heavy.csv").write_text(TRAFFIC_HEAD + "car,0.0,20,1e300,2e4,3e3,50\n")
    (d / "word.csv").write_text(TRAFFIC_HEAD + "car,0.0,fast,1500,2e4,3e3,50\n")
    (d / "unsorted.csv").write_text(TRAFFIC_HEAD + "car,2.0,20,1500,2e4,3e3,50\ncar,1.0,20,1500,2e4,3e3,50\n")
    (d / "nocol.csv").write_text("class,entry_time_s\ncar,0\n")
    (d / "latin1.csv").write_bytes(TRAFFIC_HEAD.encode() + "v\u00e9lo,0,20,1500,2e4,3e3,50\n".encode("latin-1"))
    x = np.arange(-40.0, 80.0, 0.5).tolist()
    (d / "high.csv").write_text("x_m,r_m\n" + "".join(f"{v!r},{1e300 if i == 3 else 0.0}\n" for i, v in enumerate(x)))
    (d / "uneven.csv").write_text("x_m,r_m\n-40,0\n0,0\n100,0\n")
    n = 2000
    t = np.arange(n) / 100.0
    (d / "semi.csv").write_text("time_s;7.5;15\n" + "".join(f"{a};0;0\n" for a in t))
    (d / "nonuni.csv").write_text("time_s,7.5,15\n" + "".join(f"{a + (0.004 if k == 500 else 0)!r},0.1,0.2\n"
                                                              for k, a in enumerate(t.tolist())))
    (d / "text.csv").write_text("time_s,7.5,15\n0,0.1,0.2\n0.01,x,0.3\n")
    (d / "nan.csv").write_text("time_s,7.5,15\n0,0.1,0.2\n0.01,nan,0.3\n")
    (d / "one.csv").write_text("time_s,7.5,15\n0,0.1,0.2\n")
    (d / "notime.csv").write_text("t,7.5,15\n0,0.1,0.2\n0.01,0.1,0.3\n")
    (d / "junk.uff").write_text("    -1\n    58\nnot a dataset\n    -1\n")
    (d / "rec.txt").write_text("1,2,3\n")
    (d / "grid.yaml").write_text("grid:\n  a: [1]\n")
    (d / "settings_dup.yaml").write_text("noise:\n  levels: [0]\nnoise:\n  levels: [0.1]\n")
    (d / "settings_latin1.yaml").write_bytes("# r\u00e9glages\nnoise: {}\n".encode("latin-1"))
    (d / "adir").mkdir()
    return d


# --------------------------------------------------------------------------- the cases
# (argv with {in} for the inputs folder and {out} for a fresh output folder, words the error must hold)
ISSUE_EXAMPLES = [
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "1e12"], ["--duration", "1000000000000", "<= 86400"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/slow.csv"], ["slow.csv, line 2, speed_m_s = 1e-09", ">= 0.5"]),
    (["modes", PAPER, "--n-modes", "-1"], ["--n-modes = -1", ">= 1"]),
    (["modes", PAPER, "--n-modes", "0"], ["--n-modes = 0", ">= 1"]),
    (["modes", PAPER, "--n-modes", "100000"], ["--n-modes = 100000", "<= 120"]),
    (["modes", "{in}/latin1.yaml"], ["latin1.yaml", "not a UTF-8"]),
    (["identify", "{in}/run.npz", "--settings", "{in}/settings_latin1.yaml"], ["settings_latin1.yaml", "UTF-8"]),
    (["identify", "{in}/strings.npz", "--out", "{out}/t.csv"], ["strings.npz", "vehicle_acc"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/slow.csv", "--write-traffic", "{out}/t.csv",
      "--write-profile", "{out}/p.csv"], ["speed_m_s"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--write-traffic", "{out}/no/t.csv", "--duration", "1"],
     ["--write-traffic", "does not exist"]),
    (["modes", PAPER, "--set", "instrumented.body_mass_kg=1e300"], ["instrumented.body_mass_kg", "1e+300", "<= 100000"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--roughness", "{in}/high.csv", "--duration", "1"],
     ["high.csv, line 5, r_m = 1e+300", "<= 1"]),
    (["modes", "{in}/dup.yaml"], ["dup.yaml", "seed"]),
    (["modes", PAPER, "--set", "seed=1", "--settings"], ["--settings"]),
    (["identify", "{in}/random.npz", "--out", "{out}/t.csv"], ["random.npz"]),
]

NUMERIC_KEYS = ["bridge.length_m", "bridge.second_moment_m4", "bridge.area_m2", "bridge.youngs_modulus_pa",
                "bridge.density_kg_m3", "bridge.poisson_ratio", "bridge.n_elements", "bridge.damping_ratio",
                "instrumented.body_mass_kg", "instrumented.stiffness_n_m", "instrumented.damping_n_s_m",
                "instrumented.wheel_mass_kg", "traffic.n_vehicles", "integration.dt_s", "integration.alpha_m",
                "integration.alpha_f", "integration.gravity_m_s2", "roughness.n0_cycles_m",
                "roughness.grid_step_m", "roughness.n_harmonics", "roughness.n_max_cycles_m", "seed"]
SET_CASES = [(["modes", PAPER, "--set", f"{k}={bad}"], [k.split(".")[-1], "must be"])
             for k in NUMERIC_KEYS for bad in ("abc", "1e300", ".nan")]

OTHER_CASES = [
    # parameter files
    (["modes", "{in}/list.yaml"], ["list.yaml", "mapping"]),
    (["modes", "{in}/bad.yaml"], ["bad.yaml", "YAML"]),
    (["modes", "{in}/empty.yaml"], ["empty.yaml"]),
    (["modes", "{in}/nobridge.yaml"], ["seed"]),
    (["modes", "{in}/nope.yaml"], ["nope.yaml", "cannot read"]),
    (["modes", "{in}/adir"], ["adir"]),
    (["modes", PAPER, "--set", "foo"], ["--set 'foo'", "key=value"]),
    (["modes", PAPER, "--set", "bridge.colour=red"], ["bridge.colour", "unknown key"]),
    (["modes", PAPER, "--set", "seed=-3"], ["seed = -3", ">= 0"]),
    (["modes", PAPER, "--set", "instrumented.positions_m=[40]"], ["instrumented.positions_m[0]", "on the bridge"]),
    (["modes", PAPER, "--set", "roughness.iso_class=Z"], ["roughness.iso_class", "Z"]),
    (["modes", PAPER, "--n-modes", "two"], ["--n-modes", "two"]),
    # simulate
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "-1"], ["--duration = -1", "> 0"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "0"], ["--duration = 0", "> 0"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "nan"], ["--duration", "nan"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "inf"], ["--duration", "inf"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "80000"], ["--duration = 80000", "GB"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--duration", "abc"], ["--duration", "abc"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--seed", "-1"], ["seed = -1"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/heavy.csv"], ["heavy.csv, line 2, body_mass_kg = 1e+300"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/word.csv"], ["word.csv", "line 2", "fast"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/unsorted.csv"], ["unsorted.csv", "entry_time_s"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/nocol.csv"], ["nocol.csv", "missing column"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/latin1.csv"], ["latin1.csv", "UTF-8"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--traffic", "{in}/nope.csv"], ["nope.csv"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--roughness", "{in}/uneven.csv"], ["uneven.csv", "spacing"]),
    (["simulate", PAPER, "--out", "{in}/adir"], ["--out", "is a directory"]),
    (["simulate", PAPER, "--out", "{out}/r.npz", "--write-profile", "{in}/adir", "--duration", "1"],
     ["--write-profile", "is a directory"]),
    (["simulate", "{in}/latin1.yaml", "--out", "{out}/r.npz"], ["latin1.yaml", "UTF-8"]),
    (["simulate", PAPER], ["--out"]),
    # identify
    (["identify", "{in}/empty.npz"], ["empty.npz"]),
    (["identify", "{in}/rec.txt"], ["rec.txt", "unknown record format"]),
    (["identify", "{in}/nope.csv"], ["nope.csv"]),
    (["identify", "{in}/semi.csv"], ["semi.csv", "commas"]),
    (["identify", "{in}/nonuni.csv", "--out", "{out}/t.csv"], ["nonuni.csv", "uniform"]),
    (["identify", "{in}/text.csv"], ["text.csv", "line 3", "'x'"]),
    (["identify", "{in}/nan.csv"], ["nan.csv", "line 3", "finite"]),
    (["identify", "{in}/one.csv"], ["one.csv", "at least 2"]),
    (["identify", "{in}/notime.csv"], ["notime.csv", "time_s"]),
    (["identify", "{in}/junk.uff"], ["junk.uff"]),
    (["identify", "{in}/run.npz", "--noise", "-0.1"], ["--noise[0] = -0.1"]),
    (["identify", "{in}/run.npz", "--noise", "x"], ["--noise", "'x'"]),
    (["identify", "{in}/run.npz", "--seed", "-1"], ["--seed = -1"]),
    (["identify", "{in}/run.npz", "--out", "{in}/adir"], ["--out", "is a directory"]),
    (["identify", "{in}/run.npz", "--out", "{out}/no/t.csv"], ["--out", "does not exist"]),
    (["identify", "{in}/run.npz", "--settings", "{in}/settings_dup.yaml"], ["settings_dup.yaml", "noise"]),
    (["identify", "{in}/run.npz", "--settings", "{in}/nope.yaml"], ["nope.yaml"]),
    (["identify", "{in}/run.npz", "--paper", "{in}/nope.yaml"], ["nope.yaml"]),
    (["identify", "{in}/run.csv", "--sensor-x", "1", "2"], ["--sensor-x = [1, 2]", "3 finite positions"]),
    (["identify", "{in}/run.csv", "--sensor-x", "1", "2", "nan"], ["--sensor-x", "nan", "finite"]),
    (["identify", "{in}/run.csv", "--vehicle-band", "2", "1"], ["--vehicle-band = [2, 1]"]),
    (["identify", "{in}/run.csv", "--vehicle-band", "-1", "1"], ["--vehicle-band[0] = -1"]),
    (["identify", "{in}/run.csv", "--method", "pca"], ["--method", "pca"]),
    (["identify", "{in}/run.uff", "--params", "{in}/dup.yaml"], ["dup.yaml"]),
    (["identify", "{in}/run.uff", "--noise", "0.2"], ["--noise = [0.2]", "--seed"]),
    # export
    (["export", "{in}/nope.npz", "--out", "{out}/x.csv"], ["nope.npz"]),
    (["export", "{in}/random.npz", "--out", "{out}/x.uff"], ["random.npz"]),
    (["export", "{in}/run.npz", "--out", "{out}/x.txt"], ["--out", "--format"]),
    (["export", "{in}/run.npz", "--format", "mat", "--out", "{out}/x.mat"], ["--format", "mat"]),
    (["export", "{in}/run.npz", "--format", "csv", "--out", "{in}/adir"], ["--out", "is a directory"]),
    (["export", "{in}/strings.npz", "--out", "{out}/x.csv"], ["strings.npz", "vehicle_acc"]),
    # cache, sweep, the parser
    (["cache", "prune", "--max-size", "lots", "--dir", "{out}/c"], ["--max-size = 'lots'"]),
    (["cache", "prune", "--max-size=-1G", "--dir", "{out}/c"], ["--max-size = '-1G'"]),
    (["cache", "wipe"], ["wipe"]),
    (["sweep", "{in}/grid.yaml", "--out", "{out}/s"], ["grid.yaml", "notebook"]),
    (["sweep", "{in}/nope.yaml", "--jobs", "0"], ["--jobs = 0"]),
    (["sweep", "{in}/grid.yaml", "--scheduler", "bogus", "--out", "{out}/s"], ["--scheduler = 'bogus'"]),
    (["frobnicate"], ["frobnicate"]),
    ([], ["COMMAND"]),
    (["modes", PAPER, "--colour", "red"], ["--colour"]),
]

CASES = ISSUE_EXAMPLES + SET_CASES + OTHER_CASES


def test_there_are_at_least_100_cases():
    assert len(CASES) >= 100


def _tree(*folders: Path) -> dict:
    """Every file and folder below ``folders`` with its size and modification time."""
    out = {}
    for f in folders:
        for p in sorted(f.rglob("*")):
            st = p.stat()
            out[str(p)] = (p.is_dir(), st.st_size, st.st_mtime_ns)
    return out


@pytest.mark.parametrize("argv, words", CASES, ids=[" ".join(a)[:80] for a, _ in CASES])
def test_bad_input_one_line_exit_2_nothing_written(inputs, tmp_path, capsys, argv, words):
    out = tmp_path / "out"
    out.mkdir()
    (out / "t.csv").write_text("keep me\n")  # an existing file no failing run may overwrite
    before = _tree(inputs, tmp_path)
    argv = [a.format(**{"in": inputs, "out": out}) for a in argv]
    code = cli.main(argv)
    stdout, err = capsys.readouterr()
    assert code == 2, (argv, stdout, err)
    assert err.startswith("vbi: error: ") and err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err and stdout == "", (stdout, err)
    for w in words:
        assert w.format(**{"in": inputs}) in err, (w, err)
    assert _tree(inputs, tmp_path) == before, "a file was written, changed or left behind"


def test_broken_pipe_exits_0_silently():
    """``vbi modes ... | head -1``: the reader going away is not an error."""
    p = subprocess.Popen([sys.executable, "-m", "vbi", "modes", PAPER, "--n-modes", "120"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # the reader has gone before the first write
    err = p.stderr.read()
    assert p.wait(timeout=120) == 0 and err == b"", err


def test_version(capsys):
    import vbi
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out == f"vbi {vbi.__version__}\n"


def test_traffic_csv_headers_match_in_any_case(tmp_path, capsys):
    f = tmp_path / "t.csv"
    f.write_text("Class,Entry_Time_s,SPEED_M_S,body_mass_KG,stiffness_N_m,damping_N_s_m,wheel_mass_kg\n"
                 "car,0.0,25,1500,2e4,3e3,50\n")
    out = tmp_path / "r.npz"
    assert cli.main(["simulate", PAPER, "--traffic", str(f), "--out", str(out), "--duration", "0.5", "-q"]) == 0
    assert json.loads(Record.load(out).params)["seed"] == 2021 and Record.load(out).n_samples == 251
