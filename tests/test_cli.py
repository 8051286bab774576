"""The command line (every subcommand: modes, simulate, identify, sweep, bench) behaves like a
Unix tool: stdout for data, one error line on stderr, exit 2, nothing written."""
import json
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest
from oma.synthetic import paper_like_record
from sweep_notebook import make_grid, read_rows

from vbi import cli, roughness, sweep, traffic as traffic_mod
from vbi.errors import InputFileError, ParameterError
from vbi.parameters import default_path
from vbi.record import Record

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(default_path())


def run(argv, capsys):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def exported_csv(run_npz, csv_path, capsys):
    """``vbi export RUN.npz --out CSV`` (the vehicle channels), its message consumed; the path."""
    assert cli.main(["export", str(run_npz), "--out", str(csv_path)]) == 0
    capsys.readouterr()
    return csv_path


def test_modes_json(capsys):
    code, out, err = run(["modes", PAPER, "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert np.allclose(data["frequencies_hz"], [3.90, 14.95, 31.61], atol=0.01)   # Table 2
    assert data["sensor_x_m"] == [7.5, 15.0, 22.5]
    s1, s2, s3 = (np.array(s) for s in data["shapes"])
    assert np.allclose(s1, [np.sqrt(0.5), 1, np.sqrt(0.5)], atol=2e-3)
    assert np.allclose(s2, [-1, 0, 1], atol=2e-3)                          # Table 7 signs
    assert np.allclose(s3, [np.sqrt(0.5), -1, np.sqrt(0.5)], atol=2e-3)


def test_modes_table(capsys):
    code, out, _ = run(["modes", PAPER, "--n-modes", "4"], capsys)
    assert code == 0
    rows = [l for l in out.splitlines() if l.strip() and l.split()[0].isdigit()]
    assert len(rows) == 4 and rows[0].split()[1] == "3.896"


def test_simulate_writes_documented_record(tmp_path, capsys):
    out = tmp_path / "run.npz"
    tr = tmp_path / "traffic.csv"
    pr = tmp_path / "profile.csv"
    code, stdout, err = run(["simulate", PAPER, "--out", str(out), "--duration", "4", "--seed", "7",
                             "--set", "roughness.iso_class=B", "--write-traffic", str(tr),
                             "--write-profile", str(pr)], capsys)
    assert code == 0 and stdout == ""
    rec = Record.load(out)
    assert rec.fs == 500.0 and rec.vehicle_acc.shape == (2001, 3)
    assert rec.bridge_acc.shape == rec.bridge_disp.shape == (2001, 3)
    assert list(rec.sensor_x) == [7.5, 15.0, 22.5] and list(rec.bridge_x) == [7.5, 15.0, 22.5]
    assert rec.seed == 7 and rec.parameters["roughness"]["iso_class"] == "B"
    import vbi
    from vbi.parameters import Parameters, load
    assert rec.version == vbi.__version__ == rec.parameters["vbi_version"]
    assert Parameters.from_dict(rec.parameters) == load(PAPER, {"seed": 7, "roughness.iso_class": "B"})
    # replaying the written traffic and profile gives the same bits
    out2 = tmp_path / "replay.npz"
    code, _, _ = run(["simulate", PAPER, "--out", str(out2), "--duration", "4", "--seed", "7",
                      "--set", "roughness.iso_class=B", "--traffic", str(tr), "--roughness", str(pr)], capsys)
    assert code == 0
    assert np.array_equal(Record.load(out2).vehicle_acc, rec.vehicle_acc)


def test_default_duration_is_until_last_vehicle_left(tmp_path, capsys):
    t = traffic_mod.Traffic.single(speed_m_s=30.0, body_mass_kg=1000.0, stiffness_n_m=2e4,
                                   damping_n_s_m=2e3, wheel_mass_kg=50.0, entry_time_s=0.5)
    tr = tmp_path / "one.csv"
    traffic_mod.write_csv(t, tr)
    out = tmp_path / "one.npz"
    code, _, _ = run(["simulate", PAPER, "--out", str(out), "--traffic", str(tr)], capsys)
    assert code == 0
    rec = Record.load(out)
    assert rec.duration_s == pytest.approx(0.5 + 90.0 / 30.0, abs=0.003)


@pytest.mark.parametrize("argv,words", [
    (["simulate", PAPER, "--out", "{out}", "--set", "instrumented.body_mass_kg=-5"],
     ["instrumented.body_mass_kg", "-5", "> 0"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "integration.dt_s=0"], ["integration.dt_s", "> 0"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "integration.dt_s=0.01"],
     ["integration.dt_s", "too coarse", "31.61"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "roughness.iso_class=Q"], ["roughness.iso_class", "'Q'"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "instrumented.positions_m=[5, 45]"],
     ["instrumented.positions_m[1]", "45"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "nonsense"], ["key=value"]),
    (["simulate", PAPER, "--out", "{out}", "--set", "bridge.colour=red"], ["unknown key"]),
    (["simulate", PAPER, "--out", "{out}", "--traffic", "{tmp}/missing.csv"], ["missing.csv"]),
    (["simulate", "{tmp}/nope.yaml", "--out", "{out}"], ["nope.yaml", "cannot read"]),
])
def test_bad_input_one_message_exit_2_nothing_written(tmp_path, capsys, argv, words):
    out = tmp_path / "run.npz"
    argv = [a.format(out=out, tmp=tmp_path) for a in argv]
    code, stdout, err = run(argv, capsys)
    assert code == 2
    assert err.startswith("vbi: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()
    assert not list(tmp_path.glob(".tmp-*"))


def test_unsorted_traffic_csv_rejected(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("class,entry_time_s,speed_m_s,body_mass_kg,stiffness_n_m,damping_n_s_m,wheel_mass_kg\n"
                   "car,2.0,25,1500,2e4,3e3,50\ncar,1.0,25,1500,2e4,3e3,50\n")
    out = tmp_path / "run.npz"
    code, _, err = run(["simulate", PAPER, "--out", str(out), "--traffic", str(bad)], capsys)
    assert code == 2 and "entry_time_s" in err and "non-decreasing" in err and not out.exists()


def test_short_profile_rejected(tmp_path, capsys):
    p = roughness.Profile.flat(0.0, 30.0, 0.01)
    f = tmp_path / "short.csv"
    roughness.write_csv(p, f)
    out = tmp_path / "run.npz"
    code, _, err = run(["simulate", PAPER, "--out", str(out), "--roughness", str(f), "--duration", "1"], capsys)
    assert code == 2 and "must cover the road" in err and not out.exists()


def test_subprocess_exit_code_and_usage():
    r = subprocess.run([sys.executable, "-m", "vbi", "simulate", PAPER, "--out", "/nonexistent-dir/x.npz",
                        "--set", "seed=-3"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.strip() == "vbi: error: seed = -3: must be an integer >= 0 and <= 4294967295"
    r = subprocess.run([sys.executable, "-m", "vbi"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and r.stderr.startswith("vbi: error: vbi: ") and "COMMAND" in r.stderr
    assert r.stderr.count("\n") == 1 and "`vbi --help`" in r.stderr


# ----------------------------------------------------------------------------- identify
def _identify_args(argv):
    return cli.build_parser().parse_args(["identify", *argv])


def test_identify_prints_tables_and_writes_csv(tmp_path, capsys):
    from vbi.csvio import read_table_csv
    run_npz = paper_like_record(tmp_path / "run.npz")
    out = tmp_path / "table.csv"
    code, text, err = run(["identify", str(run_npz), "--noise", "0", "0.3", "--out", str(out)], capsys)
    assert code == 0 and err == f"vbi: wrote {out}\n"  # data on stdout, the message on stderr
    assert "Table 6" in text and "Table 7" in text and "Parked vehicle" in text and "wrote" not in text
    rows = read_table_csv(out)
    modes = {(r["noise_level"], r["mode"]): r for r in rows}
    for lvl in (0.0, 0.3):
        for mode in ("I", "II", "III"):
            r = modes[(lvl, mode)]
            # within two lines or the half-power half-width zeta f of the (1 %-damped) mode
            tol = max(2 * 0.06, 0.01 * r["reference_hz"]) + 1e-9
            assert r["status"] == "detected" and abs(r["frequency_hz"] - r["reference_hz"]) <= tol
        assert not any(r["mode"] == "unmatched" for r in rows)           # vehicle peak excluded
        assert modes[(lvl, "vehicle")]["status"] == "vehicle"
    # the Table 6 line of mode I shows ours | paper
    line = next(l for l in text.splitlines() if l.startswith("I "))
    assert "3.90 |  3.90" in line


def test_identify_several_methods_prints_damping_next_to_the_truth(tmp_path, capsys):
    from vbi.csvio import read_table_csv
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=300.0)
    out = tmp_path / "table.csv"
    code, text, err = run(["identify", str(run_npz), "--noise", "0", "--method", "fdd", "efdd", "ssi",
                           "--out", str(out)], capsys)
    assert code == 0 and err == f"vbi: wrote {out}\n"
    rows = read_table_csv(out)
    assert {r["method"] for r in rows} == {"fdd", "efdd", "ssi"}
    # Tables 6/7 and their notes are FDD's; the other methods get their own table, damping in %
    section = text[text.index("damping ratio (%) by method"):].splitlines()
    for method in ("efdd", "ssi"):
        line = next(l for l in section if l.split()[:2] == ["I", method])
        r = next(r for r in rows if r["method"] == method and r["mode"] == "I")
        zeta_true = r["reference_damping_ratio"]
        assert 0.005 < zeta_true < 0.02                                  # the coupled system's, ~1 %
        assert f"/{100 * zeta_true:5.2f}" in line                         # the reference column
        assert r["status"] == "detected" and f"/{100 * r['damping_ratio']:5.2f}" in line
    assert text.count("Undetected modes") <= 1 and "by method" not in text[:text.index("Table 6")]
    # without FDD the paper's (FDD) tables are not filled with "undet.": they are left out
    code, text, _ = run(["identify", str(run_npz), "--noise", "0", "--method", "ssi"], capsys)
    assert code == 0 and "Table 6 -" not in text and "Tables 6 and 7 (FDD): not compared" in text
    assert next(l for l in text.splitlines() if l.split()[:2] == ["I", "ssi"])


def test_identify_bad_input_exit_2_and_nothing_written(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    out = tmp_path / "t.csv"
    args = _identify_args([str(bad)])
    with pytest.raises(InputFileError, match="bad.npz"):
        args.func(args)
    code, _, err = run(["identify", str(bad), "--out", str(out)], capsys)
    assert code == 2 and err.startswith("vbi: error: ") and "bad.npz" in err and not out.exists()
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=60.0)
    args = _identify_args([str(run_npz), "--noise", "-0.1"])
    with pytest.raises(ParameterError, match=r"--noise\[0\] = -0.1: must be a number >= 0"):
        args.func(args)
    for argv, words in ((["--seed", "-1"], "--seed = -1: must be an integer >= 0"),
                        (["--out", str(tmp_path)], "is a directory"),
                        (["--settings", str(tmp_path / "nope.yaml")], "cannot read identification settings"),
                        (["--paper", str(tmp_path / "nope.yaml")], "cannot read paper results")):
        code, _, err = run(["identify", str(run_npz), *argv], capsys)
        assert code == 2 and words in err and err.count("\n") == 1, (argv, err)
    # a record too short for the 0.06 Hz resolution
    short = Record.load(run_npz)
    short = Record(fs=short.fs, vehicle_acc=short.vehicle_acc[:1000], sensor_x=short.sensor_x,
                   bridge_acc=short.bridge_acc[:1000], bridge_disp=short.bridge_disp[:1000],
                   bridge_x=short.bridge_x, seed=1, params=short.params, version="t").save(tmp_path / "short.npz")
    code, _, err = run(["identify", str(short), "--out", str(out)], capsys)
    assert code == 2 and "short.npz" in err and "finest resolution" in err and not out.exists()
    # NaN in the file
    r = Record.load(run_npz)
    r.vehicle_acc[10, 1] = np.nan
    nan = r.save(tmp_path / "nan.npz")
    args = _identify_args([str(nan)])
    with pytest.raises(InputFileError, match=r"nan.npz: vehicle_acc\[10, 1\] = nan: must be finite "
                                             r"\(sample 10 of channel 1 is NaN"):
        args.func(args)
    assert not list(tmp_path.glob(".*tmp*"))


# ----------------------------------------------------------------------------- sweep
def _sweep(grid, *extra):
    """``vbi sweep GRID ...`` through the command line; its exit status."""
    return cli.main(["sweep", str(grid), *extra])


def test_sweep_collects_results_in_parallel(tmp_path, capsys):
    grid = make_grid(tmp_path, "notebook: nb/tiny.ipynb\nbase: base.yaml\n"
                           "fixed:\n  values: [1.5, 2.5]\ngrid:\n  a: [1, 2]\n  label: [p, q]\n")
    out = tmp_path / "out"
    assert _sweep(grid, "--jobs", "2", "--out", str(out)) == 0
    rows = read_rows(out / "results.csv")
    assert list(rows[0]) == ["point_id", "a", "label", "metric", "value", "cwd_is_notebook_dir", "params_file"]
    assert len(rows) == 8  # 4 points x 2 rows
    twice = {(r["a"], r["label"]): r["value"] for r in rows if r["metric"] == "twice_a"}
    assert twice == {("1", "p"): "2", ("1", "q"): "2", ("2", "p"): "4", ("2", "q"): "4"}
    assert {r["value"] for r in rows if r["metric"] == "sum_values"} == {"4.0"}  # the fixed value
    assert {r["cwd_is_notebook_dir"] for r in rows} == {"True"}
    assert {r["params_file"] for r in rows} == {"base.yaml"}
    ids = [p.id for p in sweep.load_grid(grid).points()]
    for pid in ids:
        nb = nbformat.read(str(out / "notebooks" / f"{pid}.ipynb"), as_version=4)
        injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
        assert len(injected) == 1 and "results_csv" in injected[0].source
        assert (out / "points" / f"{pid}.csv").is_file()
    summary = json.loads((out / "sweep.json").read_text())
    assert [p["id"] for p in summary["points"]] == ids and all(p["ok"] for p in summary["points"])
    err = capsys.readouterr().err
    assert "[4/4]" in err and "4/4 point(s) ok" in err


def test_sweep_failing_point_is_reported_and_others_kept(tmp_path, capsys):
    grid = make_grid(tmp_path, "notebook: nb/tiny.ipynb\nfixed:\n  fail_on: 2\ngrid:\n  a: [1, 2, 3]\n")
    out = tmp_path / "out"
    assert _sweep(grid, "--jobs", "1", "--out", str(out)) == 1
    rows = read_rows(out / "results.csv")
    assert sorted({r["a"] for r in rows}) == ["1", "3"]
    err = capsys.readouterr().err
    assert "failed point 001-a=2" in err and "boom at a=2" in err
    assert (out / "notebooks" / "001-a=2.ipynb").is_file(), "the failed notebook is kept for inspection"
    for folder in (out, out / "notebooks", out / "points"):
        assert not [p.name for p in folder.iterdir() if p.name.startswith(".")], "temporary files left behind"
    summary = json.loads((out / "sweep.json").read_text())
    assert [p["ok"] for p in summary["points"]] == [True, False, True]


def test_sweep_dry_run_lists_points_and_writes_nothing(tmp_path, capsys):
    grid = make_grid(tmp_path, "notebook: nb/tiny.ipynb\ngrid:\n  a: [1, 2]\n")
    assert _sweep(grid, "--dry-run") == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == ['000-a=1 {"a": 1}', '001-a=2 {"a": 2}']
    assert not (tmp_path / "sweeps").exists()


@pytest.mark.parametrize("text, message", [
    ("grid:\n  a: [1]\n", "notebook: missing key (the .ipynb to execute)"),
    ("notebook: nb/missing.ipynb\ngrid:\n  a: [1]\n", "no such file"),
    ("notebook: base.yaml\ngrid:\n  a: [1]\n", "must be a .ipynb file"),
    ("notebook: nb/tiny.ipynb\n", "grid: missing key"),
    ("notebook: nb/tiny.ipynb\ngrid: {}\n", "non-empty mapping"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: 1\n", "grid.a = 1: must be a list"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: []\n", "at least one value"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  speed: [1]\n", "speed not in the parameters cell"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: [1]\nfixed:\n  a: 2\n", "both in grid and fixed"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  results_csv: [x.csv]\n", "set by vbi sweep itself"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: [1]\nbase: nope.yaml\n", "base = 'nope.yaml': no such file"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: [1]\nresults: out/r.csv\n", "must be a file name"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: [1]\ntimeout_s: -1\n", "timeout_s = -1: must be a number > 0"),
    ("notebook: nb/tiny.ipynb\ngrid:\n  a: [1]\njobs: 3\n", "jobs: unknown key; allowed keys are base, fixed, grid"),
    ("notebook: [oops\n", "not valid YAML"),
    ("- just a list\n", "must be a mapping"),
])
def test_sweep_bad_grid_one_clear_error(tmp_path, capsys, text, message):
    grid = make_grid(tmp_path, text)
    args = cli.build_parser().parse_args(["sweep", str(grid), "--out", str(tmp_path / "out")])
    with pytest.raises(InputFileError) as exc:
        args.func(args)
    assert message in str(exc.value) and str(grid) in str(exc.value)
    code, _, err = run(["sweep", str(grid), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and err == f"vbi: error: {exc.value}\n"
    assert not (tmp_path / "out").exists(), "nothing is written for a bad grid"


def test_sweep_bad_jobs(tmp_path, capsys):
    args = cli.build_parser().parse_args(["sweep", str(tmp_path / "nope.yaml"), "--jobs", "0"])
    with pytest.raises(ParameterError, match="--jobs = 0"):
        args.func(args)
    code, _, err = run(["sweep", str(tmp_path / "nope.yaml"), "--jobs", "0"], capsys)
    assert code == 2 and "--jobs = 0" in err


# ----------------------------------------------------------------------------- bench
def test_bench_bad_input_exit_2(tmp_path, capsys):
    code, out, err = run(["bench", str(tmp_path / "nope.yaml")], capsys)
    assert code == 2 and out == "" and err.startswith("vbi: error: ") and "nope.yaml" in err


def test_identification_timings_of_a_record(tmp_path):
    from vbi.bench import identification_timings
    from vbi.oma.settings import load_settings
    rec = Record.load(paper_like_record(tmp_path / "run.npz", duration_s=120.0))
    st = load_settings().replace(resolution_hz=0.1, noise_levels=(0.0, 0.1))
    t = identification_timings(rec, st, repeat=1)
    assert t["fdd_samples"] == rec.n_samples and t["fdd_channels"] == 3 and t["fdd_noise_levels"] == 2
    assert 0 < t["fdd_all_levels_s"] <= t["identify_all_levels_s"]


# ----------------------------------------------------------------------------- field records, export
@pytest.mark.parametrize("fmt", ["uff", "csv"])
def test_export_then_identify_gives_the_run_npz_table(tmp_path, capsys, fmt):
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=200.0)
    exported = tmp_path / f"run.{fmt}"
    code, out, err = run(["export", str(run_npz), "--format", fmt, "--out", str(exported)], capsys)
    assert code == 0 and out == "" and str(exported) in err and exported.is_file()
    levels = ["--noise", "0", "0.2", "--seed", "3"]
    code, _, _ = run(["identify", str(run_npz), *levels, "--out", str(tmp_path / "a.csv")], capsys)
    assert code == 0
    code, text, err = run(["identify", str(exported), "--params", PAPER, *levels,
                           "--out", str(tmp_path / "b.csv")], capsys)
    assert code == 0 and err.startswith("vbi: wrote ") and "parked vehicle (rest test" in text
    a, b = (tmp_path / "a.csv").read_text(), (tmp_path / "b.csv").read_text()
    assert a == b and a.count("\n") > 6


def test_identify_field_record_without_parameters_numbers_peaks(tmp_path, capsys):
    from vbi.csvio import read_table_csv
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=200.0)
    rec = Record.load(run_npz)
    # any channel names, upper-case TIME_S header; positions from --sensor-x
    lines = ["TIME_S,left,mid,right"] + [",".join(repr(v) for v in (k / rec.fs, *row))
                                          for k, row in enumerate(rec.vehicle_acc.tolist())]
    csv_path = tmp_path / "field.csv"
    csv_path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "t.csv"
    code, text, err = run(["identify", str(csv_path), "--sensor-x", "7.5", "15", "22.5", "--out", str(out)], capsys)
    assert code == 0 and err == f"vbi: wrote {out}\n"
    assert "no vehicle band set aside" in text and "(left, mid, right)" in text
    rows = read_table_csv(out)
    assert {r["noise_level"] for r in rows} == {0.0}
    labels = [r["mode"] for r in rows]
    assert labels[:4] == ["P1", "P2", "P3", "P4"]
    f = [r["frequency_hz"] for r in rows]
    assert f == sorted(f) and abs(f[0] - 0.6) < 0.15          # the car's own mode is reported, not excluded
    for f_ref in (3.896, 14.95, 31.61):                         # the three bridge modes are among the peaks
        assert min(abs(v - f_ref) for v in f) < 0.02 * f_ref
    # --vehicle-band sets the car's band aside: its peak becomes a "vehicle" row
    code, text, _ = run(["identify", str(csv_path), "--sensor-x", "7.5", "15", "22.5",
                         "--vehicle-band", "0.3", "0.9"], capsys)
    assert code == 0 and "vehicle band set aside: [0.3, 0.9] Hz" in text
    assert sum(l.split()[:2] == ["vehicle", "vehicle"] for l in text.splitlines()) == 1
    # without positions: channel numbers; with --params, positions must come from somewhere
    code, _, err = run(["identify", str(csv_path), "--params", PAPER, "--sensor-x", "1", "2"], capsys)
    assert code == 2 and "--sensor-x = [1, 2]" in err and "3 finite positions" in err


def test_identify_run_with_field_options_uses_the_records_seed(tmp_path, capsys):
    # --vehicle-band (or --sensor-x) reads a RUN.npz as a field record; its noise seed is still the run's
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=200.0)
    code, text, err = run(["identify", str(run_npz), "--vehicle-band", "0.3", "0.9", "--noise", "0.1"], capsys)
    assert code == 0, err
    assert text.splitlines()[0].endswith(f"seed {Record.load(run_npz).seed}") and "10 % added noise" in text


def test_identify_deck_channels_of_a_run_and_of_an_export(tmp_path, capsys):
    from vbi.csvio import read_table_csv
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=200.0)
    out = tmp_path / "deck.csv"
    code, text, err = run(["identify", str(run_npz), "--deck", "--noise", "0", "--out", str(out)], capsys)
    assert code == 0, err
    assert "(deck_7.5, deck_15, deck_22.5)" in text.splitlines()[0]
    rows = {r["mode"]: r for r in read_table_csv(out)}
    for mode, f_ref in (("I", 3.896), ("II", 14.95)):           # named after the run's own bridge
        assert rows[mode]["status"] == "detected" and abs(rows[mode]["frequency_hz"] - f_ref) < 0.02 * f_ref
    # a file exported without the deck has none: one error line, nothing written
    csv_path, out2 = exported_csv(run_npz, tmp_path / "veh.csv", capsys), tmp_path / "t.csv"
    code, _, err = run(["identify", str(csv_path), "--deck", "--out", str(out2)], capsys)
    assert code == 2 and "no deck (deck_<x>) channel columns" in err and not out2.exists()


def test_identify_field_record_prints_method_and_damping(tmp_path, capsys):
    csv_path = exported_csv(paper_like_record(tmp_path / "run.npz", duration_s=200.0), tmp_path / "r.csv", capsys)
    code, text, _ = run(["identify", str(csv_path), "--method", "fdd", "ssi"], capsys)
    assert code == 0 and "method" in text and "zeta (%)" in text
    cols = {m: [l.split() for l in text.splitlines() if l.split()[1:3] == ["detected", m]] for m in ("fdd", "ssi")}
    assert cols["fdd"] and all(c[4] == "-" for c in cols["fdd"])            # FDD: no damping
    zeta = sorted(float(c[4]) for c in cols["ssi"])
    assert zeta and all(0.1 < z < 5.0 for z in zeta)                         # SSI: damping in %


@pytest.mark.parametrize("argv, methods", [
    ([], None),
    (["--method", "ssi"], ["ssi"]),
    (["--method", "fdd", "efdd", "ssi"], ["fdd", "efdd", "ssi"]),
    (["--method", "fdd", "--method", "ssi"], ["fdd", "ssi"]),
    (["--method", "efdd", "ssi", "--method", "fdd"], ["efdd", "ssi", "fdd"]),
])
def test_identify_methods_several_names_or_repeated(argv, methods):
    args = cli.build_parser().parse_args(["identify", "run.npz", *argv])
    assert args.methods == methods


def test_identify_noise_levels_several_or_repeated():
    args = cli.build_parser().parse_args(["identify", "run.npz", "--noise", "0", "0.1", "--noise", "0.3"])
    assert args.noise == [0.0, 0.1, 0.3]


@pytest.mark.parametrize("argv, words", [
    (["--vehicle-band", "0.9", "0.3"], "--vehicle-band = [0.9, 0.3]: must be"),
    (["--vehicle-band", "1", "400"], "Nyquist"),
    (["--method", "foo"], "invalid choice: 'foo'"),
    (["--noise", "0.1"], "seed"),
])
def test_identify_field_bad_options(tmp_path, capsys, argv, words):
    csv_path = exported_csv(paper_like_record(tmp_path / "run.npz", duration_s=60.0), tmp_path / "r.csv", capsys)
    out = tmp_path / "t.csv"
    code, _, err = run(["identify", str(csv_path), "--out", str(out), *argv], capsys)
    assert code == 2 and words in err and err.count("\n") == 1 and not out.exists(), err


def test_export_bad_input(tmp_path, capsys):
    run_npz = paper_like_record(tmp_path / "run.npz", duration_s=30.0)
    for argv, words in ((["--out", str(tmp_path / "x.txt")], "--format uff|csv"),
                        (["--out", str(tmp_path), "--format", "csv"], "is a directory"),
                        (["--out", str(tmp_path / "no" / "x.csv")], "does not exist")):
        code, _, err = run(["export", str(run_npz), *argv], capsys)
        assert code == 2 and words in err and err.startswith("vbi: error: "), (argv, err)
    code, _, err = run(["export", str(tmp_path / "nope.npz"), "--out", str(tmp_path / "x.csv")], capsys)
    assert code == 2 and "nope.npz" in err and not (tmp_path / "x.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]
