"""Field records in and out (vbi/fieldio.py, vbi/uff.py): round trips RUN.npz -> UFF/CSV -> read,
files written by pyuff itself or by hand, and one clear error for each kind of bad file."""
import json
import os

import numpy as np
import pytest
import pyuff

from vbi import fieldio as F
from vbi import uff
from vbi.errors import InputFileError, ParameterError
from vbi.record import Record

N = 5000
X = np.array([7.5, 15.0, 22.5])


@pytest.fixture
def run_path(tmp_path):
    rng = np.random.default_rng(4)
    rec = Record(fs=500.0, vehicle_acc=rng.standard_normal((N, 3)) * 0.01, sensor_x=X,
                 bridge_acc=rng.standard_normal((N, 2)) * 1e-3, bridge_disp=np.zeros((N, 2)),
                 bridge_x=np.array([10.0, 20.0]), seed=1, params=json.dumps({"seed": 1}), version="test")
    return rec.save(tmp_path / "RUN.npz")


def pyuff_file(path, data, *, dx=0.002, nodes=True, binary=0, units="m/s^2", force_double=True,
               uneven_x=None, func_type=1):
    """A UFF file written by pyuff directly (not through vbi)."""
    sets = [pyuff.prepare_15(node_nums=[1, 2, 3][:data.shape[1]], x=list(X[:data.shape[1]]),
                             y=[0.0] * data.shape[1], z=[0.0] * data.shape[1])] if nodes else []
    for j in range(data.shape[1]):
        x = uneven_x if uneven_x is not None else np.arange(data.shape[0]) * dx
        sets.append(pyuff.prepare_58(binary=binary, func_type=func_type, rsp_node=j + 1, rsp_dir=3, ref_node=0,
                                     ref_dir=0, data=data[:, j], x=x, id1=f"acc {j + 1}",
                                     abscissa_spacing=0 if uneven_x is not None else 1,
                                     abscissa_spec_data_type=17, ordinate_spec_data_type=12,
                                     orddenom_spec_data_type=0, ordinate_axis_units_lab=units,
                                     ord_data_type=None if force_double else 2))
    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=force_double)
    return path


# ---------------------------------------------------------------- round trips
def test_run_npz_reads_as_field_record(run_path):
    rec = Record.load(run_path)
    r = F.read_record(run_path)
    assert np.array_equal(r.acc, rec.vehicle_acc) and r.fs_hz == 500.0 and np.array_equal(r.sensor_x_m, X)
    assert r.names == ("7.5", "15", "22.5") and r.units == ("m/s^2",) * 3 and not r.deck
    d = F.read_record(run_path, deck=True)
    assert np.array_equal(d.acc, rec.bridge_acc) and list(d.sensor_x_m) == [10.0, 20.0]
    assert d.names == ("deck_10", "deck_20") and d.deck


@pytest.mark.parametrize("binary", [True, False])
def test_run_to_uff_and_back(run_path, tmp_path, binary):
    rec = Record.load(run_path)
    out = F.export_run(run_path, tmp_path / "rec.uff", binary=binary)
    r = F.read_record(out)
    if binary:   # 58b, float64: exact
        assert np.array_equal(r.acc, rec.vehicle_acc)
    else:        # ASCII %20.11e: 12 significant digits
        np.testing.assert_allclose(r.acc, rec.vehicle_acc, rtol=5e-12, atol=0)
    assert r.fs_hz == 500.0 and np.array_equal(r.sensor_x_m, X) and r.names == ("7.5", "15", "22.5")
    # pyuff, the reader the OMA tools' users have, reads the same file
    sets = pyuff.UFF(str(out)).read_sets()
    assert [s["type"] for s in sets] == [15, 58, 58, 58]
    assert list(sets[0]["x"]) == list(X)
    for j, s in enumerate(sets[1:]):
        assert s["rsp_node"] == j + 1 and s["rsp_dir"] == 3 and s["abscissa_inc"] == 0.002
        assert s["ordinate_spec_data_type"] == 12 and s["ordinate_axis_units_lab"] == "m/s^2"
        np.testing.assert_allclose(s["data"], rec.vehicle_acc[:, j], rtol=5e-12 if not binary else 0)
    # the same record gives the same bytes (no time stamps in the file)
    again = F.export_run(run_path, tmp_path / "again.uff", binary=binary)
    assert again.read_bytes() == out.read_bytes()


def test_run_to_csv_and_back_is_exact(run_path, tmp_path):
    rec = Record.load(run_path)
    out = F.export_run(run_path, tmp_path / "rec.csv")
    assert out.read_text().splitlines()[0] == "time_s,7.5,15,22.5"
    r = F.read_record(out)
    assert np.array_equal(r.acc, rec.vehicle_acc) and r.fs_hz == 500.0 and np.array_equal(r.sensor_x_m, X)


@pytest.mark.parametrize("suffix", [".uff", ".csv"])
def test_deck_channels_on_request(run_path, tmp_path, suffix):
    rec = Record.load(run_path)
    out = F.export_run(run_path, tmp_path / f"both{suffix}", bridge=True)
    v, d = F.read_record(out), F.read_record(out, deck=True)
    assert np.array_equal(v.acc, rec.vehicle_acc) and np.array_equal(v.sensor_x_m, X)
    assert np.array_equal(d.acc, rec.bridge_acc) and list(d.sensor_x_m) == [10.0, 20.0] and d.deck
    with pytest.raises(InputFileError, match="no deck"):
        F.read_record(F.export_run(run_path, tmp_path / f"vehicles{suffix}"), deck=True)


def test_pyuff_written_files_are_read(tmp_path):
    data = np.random.default_rng(0).standard_normal((1000, 3))
    r = F.read_record(pyuff_file(tmp_path / "a.uff", data))
    np.testing.assert_allclose(r.acc, data, rtol=5e-12)
    assert r.fs_hz == 500.0 and np.array_equal(r.sensor_x_m, X) and r.names == ("acc 1", "acc 2", "acc 3")
    # binary 58b by pyuff: exact
    r = F.read_record(pyuff_file(tmp_path / "b.uff", data, binary=1))
    assert np.array_equal(r.acc, data)
    # single precision ASCII (6E13.5): 6 significant digits
    r = F.read_record(pyuff_file(tmp_path / "c.unv", data, force_double=False))
    np.testing.assert_allclose(r.acc, data, rtol=5e-6, atol=0)
    # no nodes: positions unknown unless given; units in g are converted
    r = F.read_record(pyuff_file(tmp_path / "d.uff", data, nodes=False, units="g"), sensor_x_m=[1, 2, 3])
    np.testing.assert_allclose(r.acc, data * 9.80665, rtol=5e-12)
    assert r.units == ("g",) * 3 and list(r.sensor_x_m) == [1.0, 2.0, 3.0]
    assert F.read_record(tmp_path / "d.uff").sensor_x_m is None


def test_uff_rates(tmp_path):
    data = np.random.default_rng(1).standard_normal((512, 2))
    # a foreign file at 2048 Hz: dx = 4.88281e-04 in E13.5 -> snapped to 2048 Hz (within 10 ppm)
    assert F.read_record(pyuff_file(tmp_path / "a.uff", data, dx=1 / 2048)).fs_hz == 2048.0
    # an uneven abscissa that is uniform gives the rate from the times (stored as E13.5: 6 digits)
    t = np.arange(512) / 200.0
    r = F.read_record(pyuff_file(tmp_path / "b.uff", data, uneven_x=t))
    assert r.fs_hz == 200.0
    np.testing.assert_allclose(r.acc, data, rtol=5e-12)
    # vbi writes the exact rate as ID line 5: a rate E13.5 cannot hold survives the round trip
    rec = F.FieldRecord(data, 1000 / 3, None, ("a", "b"), ("m/s^2",) * 2)
    assert F.read_record(F.write_uff(tmp_path / "c.uff", rec)).fs_hz == 1000 / 3
    assert F.read_record(F.write_csv(tmp_path / "c.csv", rec)).fs_hz == pytest.approx(1000 / 3, rel=1e-12)


def test_hand_written_binary_single_precision(tmp_path):
    """A 58b with float32 data built byte by byte from the format description."""
    data = np.random.default_rng(2).standard_normal(300).astype("<f4")
    head = ["    -1", f"    58b     1     2          11{data.nbytes:12d}     0     0           0           0",
            "chan", "NONE", "NONE", "NONE", "NONE",
            "    1         0    0         0       NONE         1   3       NONE         0   0",
            f"{2:10d}{data.size:10d}{1:10d}{0.0:13.5e}{0.01:13.5e}{0.0:13.5e}",
            "        17    0    0    0 NONE                 s                   ",
            "        12    0    0    0 NONE                 mm/s^2              ",
            "         0    0    0    0 NONE                 NONE                ",
            "         0    0    0    0 NONE                 NONE                "]
    p = tmp_path / "f32.uff"
    p.write_bytes(("\n".join(head) + "\n").encode() + data.tobytes() + b"    -1\n")
    r = F.read_record(p)
    assert r.fs_hz == 100.0 and r.units == ("mm/s^2",) and r.sensor_x_m is None
    assert np.array_equal(r.acc[:, 0], data.astype(float) * 1e-3)     # float32 values, exactly widened


def test_csv_variants(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("TIME_S,North,South\n0.0,1,2\n0.01,3,4\n0.02,5,6\n\n")    # names, not positions
    r = F.read_record(p)
    assert r.names == ("North", "South") and r.sensor_x_m is None and r.fs_hz == 100.0
    assert list(F.read_record(p, sensor_x_m=[5, 25]).sensor_x_m) == [5.0, 25.0]
    assert np.array_equal(r.acc, [[1, 2], [3, 4], [5, 6]])
    # times rounded to 6 decimals (well within 1 % of an interval) at 300 Hz
    t = np.round(np.arange(30) / 300.0, 6)
    p.write_text("time_s,1.5\n" + "".join(f"{v},{k}\n" for k, v in enumerate(t)))
    assert F.read_record(p).fs_hz == 300.0


def test_position_names():
    assert [F.position_name(v) for v in (15.0, 7.5, 0.1, 1e-7)] == ["15", "7.5", "0.1", "1e-07"]


# ---------------------------------------------------------------- bad files
BAD_CSV = [
    ("time_s,7.5,15\n0,1,2\n0.002,1\n", r"line 3: 2 fields, expected 3"),
    ("time_s,7.5,15\n0,1,2\n0.002,1,abc\n", r"line 3, column '15' = 'abc': not a number"),
    ("time_s,7.5,15\n0,1,2\n0.002,1,nan\n", r"line 3, column '15' = 'nan': samples must be finite"),
    ("time_s,7.5,15\n0,1,2\n0.002,1,2\n\n# gap\n0.005,1,2\n0.006,1,2\n",
     r"line 6: time 0.005 s is off the uniform grid t0 \+ k/fs \(fs = 500 Hz .* sampling must be uniform"),
    ("time_s,7.5,15\n0,1,2\n0,1,2\n", r"time runs from 0.0 to 0.0; it must increase"),
    ("time_s,7.5,7.5\n0,1,2\n0.002,1,2\n", r"column '7.5' appears twice"),
    ("time_s,7.5,Time_S\n0,1,2\n0.002,1,2\n", r"column 'Time_S' appears twice"),
    ("time_s,7.5,north\n0,1,2\n0.002,1,2\n", r"column 'north' is not a position in metres while column '7.5' is"),
    ("t,7.5\n0,1\n0.002,1\n", r"line 1: first column 't'; expected a header time_s"),
    ("time_s;7.5;15\n0;1;2\n", r"fields must be separated by commas"),
    ("time_s,7.5,\n0,1,2\n", r"column 3 has no name"),
    ("time_s,7.5\n", r"no samples after the header"),
    ("time_s,7.5\n0,1\n", r"1 sample rows; a record needs at least 2"),
    ("", r"line 1: '': expected a header time_s"),
]


@pytest.mark.parametrize("text, match", BAD_CSV)
def test_bad_csv(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputFileError, match=match) as e:
        F.read_record(p)
    assert str(e.value).startswith(str(p)) and "\n" not in str(e.value)


def test_unreadable_files(tmp_path, run_path):
    (tmp_path / "latin.csv").write_bytes(b"time_s,7.5\n0,\xe9\n")
    (tmp_path / "dir.csv").mkdir()
    cases = [(tmp_path / "latin.csv", "not a UTF-8 text file"), (tmp_path / "nope.csv", "no such CSV file"),
             (tmp_path / "dir.csv", "is a directory"), (tmp_path / "nope.uff", "no such UFF file"),
             (tmp_path / "rec.txt", r"unknown record format '.txt'; expected .npz")]
    for path, match in cases:
        with pytest.raises(InputFileError, match=match):
            F.read_record(path)
    with pytest.raises(ParameterError, match=r"sensor_x_m = \[1, 2\]: must be 3 finite positions"):
        F.read_record(run_path, sensor_x_m=[1, 2])


def test_run_npz_with_strings_in_vehicle_acc(tmp_path):
    p = tmp_path / "strings.npz"
    np.savez(p, fs=np.float64(500), vehicle_acc=np.array([["a", "b"], ["c", "d"]]), sensor_x=np.array([1.0, 2.0]),
             bridge_acc=np.zeros((2, 1)), bridge_disp=np.zeros((2, 1)), bridge_x=np.zeros(1), seed=np.int64(1),
             params=np.str_("{}"), version=np.str_("x"))
    with pytest.raises(InputFileError, match=r"strings.npz: vehicle_acc = \[\['a', 'b'\], \['c', 'd'\]\]: must be a 2-D array of numbers"):
        F.read_record(p)


def _uff_text(tmp_path, data, **kw):
    return pyuff_file(tmp_path / "t.uff", data, **kw).read_bytes()


def test_bad_uff_files(tmp_path):
    data = np.random.default_rng(3).standard_normal((40, 2))
    good = _uff_text(tmp_path, data)
    binary = pyuff_file(tmp_path / "b.uff", data, binary=1).read_bytes()
    frf = pyuff_file(tmp_path / "frf.uff", data, func_type=4).read_bytes()
    lines = good.decode().splitlines(keepends=True)
    bad_value = "".join(lines[:20] + [lines[20].replace("e", "x", 1)] + lines[21:])
    first_58 = good.index(b"    -1\n    58")
    # two channels of 40 samples, then a third of 30 (from a second file, without its nodes)
    short = good + _uff_text(tmp_path, data[:30, :1], nodes=False).replace(b"acc 1", b"acc 3")
    cases = [
        (b"\x00\x01garbage\n", r"not a UFF file \(no dataset between"),
        (b"    -1\nhello\n    -1\n", r"not a UFF file \(a '-1' line is not followed by a dataset number\)"),
        (good[:first_58], r"no dataset 58 \(function at nodal DOF\)"),
        (binary[:-200], r"dataset 58b: 320 bytes of data then a '-1' line expected"),
        (good[:-60], r"dataset 58: no closing '-1' line"),
        (bad_value.encode(), r"dataset 58 no. 1, data line \d+, value \d+ = '.*x.*': not a number"),
        (frf, r"dataset 58 no. 1: function type 4; expected 1 \(time response\)"),
        (good.replace(b" m/s^2", b" furlong", 1), r"unit 'furlong'; known units are m/s\^2"),
        (good.replace(lines[20].split()[1].encode(), b"nan", 1), r"dataset 58 no. 1: value \d+ is nan; samples must"),
        (short, r"channel 'acc 3' has 30 samples at 500 Hz from t = 0 s, channel 'acc 1' 40 .* must be simultaneous"),
    ]
    for k, (content, match) in enumerate(cases):
        p = tmp_path / f"bad{k}.uff"
        p.write_bytes(content)
        with pytest.raises(InputFileError, match=match) as e:
            F.read_record(p)
        assert str(e.value).startswith(str(p)) and "\n" not in str(e.value)


def test_uneven_non_uniform_uff(tmp_path):
    data = np.zeros((50, 1))
    t = np.arange(50) * 0.01
    t[20] += 0.003
    with pytest.raises(InputFileError, match=r"dataset 58 no. 1: time 0.203 s is off the uniform grid"):
        F.read_record(pyuff_file(tmp_path / "u.uff", data, uneven_x=t))


def test_failed_write_leaves_nothing(tmp_path, run_path):
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file" / "rec.uff", tmp_path / "file" / "rec.csv"):
        with pytest.raises(InputFileError, match="cannot write"):
            F.export_run(run_path, out)
    for name in ("d.csv", "d.uff"):   # a directory in the way: refused, nothing written
        (tmp_path / name).mkdir()
        with pytest.raises(InputFileError, match=r"is a directory|cannot write"):
            F.export_run(run_path, tmp_path / name)
    with pytest.raises(ParameterError, match=r"format = None: must be uff or csv"):
        F.export_run(run_path, tmp_path / "rec.txt")
    assert sorted(os.listdir(tmp_path)) == ["RUN.npz", "d.csv", "d.uff", "file"]
    assert os.listdir(tmp_path / "d.csv") == os.listdir(tmp_path / "d.uff") == []


def test_uff_module_reads_nodes_of_2411(tmp_path):
    p = tmp_path / "n.unv"
    p.write_text("    -1\n  2411\n         5         1         1        11\n"
                 "   1.2500000000000000D+01   0.0000000000000000D+00   1.0000000000000000D+00\n    -1\n")
    functions, coords = uff.read(p)
    assert functions == [] and coords == {5: (12.5, 0.0, 1.0)}
