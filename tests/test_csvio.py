"""vbi.csvio.read_table / number: every malformed table is one InputFileError line naming the
file, the line and the column; the writers of the tables are atomic."""
import numpy as np
import pytest

from vbi import csvio, files, traffic
from vbi.errors import InputFileError

COLUMNS = ("x_m", "r_m", "label")


def _table(tmp_path, content, name="t.csv"):
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


def test_reads_header_and_rows_with_line_numbers(tmp_path):
    p = _table(tmp_path, "r_m, x_m ,label\n0.1,0, a \n\n  ,  , \n0.2,1,b\n")
    header, rows = csvio.read_table(p, COLUMNS, "profile")
    assert header == ["r_m", "x_m", "label"]           # file order, stripped
    assert rows == [(2, ["0.1", "0", "a"]), (5, ["0.2", "1", "b"])]   # blank lines skipped, counted


def test_byte_order_mark_and_crlf(tmp_path):
    p = _table(tmp_path, b"\xef\xbb\xbfx_m,r_m,label\r\n0,1,a\r\n")
    header, rows = csvio.read_table(p, COLUMNS, "profile")
    assert header == ["x_m", "r_m", "label"] and rows == [(2, ["0", "1", "a"])]


def test_quoted_fields(tmp_path):
    p = _table(tmp_path, 'x_m,r_m,label\n0,1,"a, b"\n')
    assert csvio.read_table(p, COLUMNS, "profile")[1] == [(2, ["0", "1", "a, b"])]


def test_header_only_gives_no_rows(tmp_path):
    assert csvio.read_table(_table(tmp_path, "x_m,r_m,label\n"), COLUMNS, "profile")[1] == []


@pytest.mark.parametrize("content,pattern", [
    ("", r"t.csv: empty file; expected a header line with columns x_m, r_m, label"),
    ("\n\n \n", r"t.csv: empty file"),
    ("x_m,label\n0,a\n", r"t.csv, line 1: missing column 'r_m'; expected columns x_m, r_m, label"),
    ("x_m,r_m,label,colour\n0,1,a,red\n", r"t.csv, line 1: unknown column 'colour'"),
    ("X_M,r_m,label,Colour\n0,1,a,b\n", r"t.csv, line 1: unknown column 'Colour'"),  # names match in any case
    ("x_m,r_m,x_m\n0,1,2\n", r"t.csv, line 1: column 'x_m' appears twice"),
    ("\nx_m,r_m,label,label\n", r"t.csv, line 2: column 'label' appears twice"),
    ("x_m,r_m,label\n0,1,a\n1,2\n", r"t.csv, line 3: 2 fields, expected 3 \(x_m, r_m, label\)"),
    ("x_m,r_m,label\n0,1,a,extra\n", r"t.csv, line 2: 4 fields, expected 3"),
    ("x_m,r_m,label\n\n\n0,1\n", r"t.csv, line 4: 2 fields"),
])
def test_malformed_tables(tmp_path, content, pattern):
    p = _table(tmp_path, content)
    with pytest.raises(InputFileError, match=pattern) as exc:
        csvio.read_table(p, COLUMNS, "profile")
    assert "\n" not in str(exc.value)


def test_unreadable_files(tmp_path):
    with pytest.raises(InputFileError, match=r"nope.csv: cannot read profile file \(No such file or directory\)"):
        csvio.read_table(tmp_path / "nope.csv", COLUMNS, "profile")
    with pytest.raises(InputFileError, match=r"cannot read profile file \(Is a directory\)"):
        csvio.read_table(tmp_path, COLUMNS, "profile")
    latin = _table(tmp_path, "x_m,r_m,label\n0,1,caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputFileError, match=r"t.csv: not a UTF-8 text file \(byte 0xe9 at offset 21\); "
                                             r"save the profile file as UTF-8$"):
        csvio.read_table(latin, COLUMNS, "profile")
    huge = _table(tmp_path, "x_m,r_m,label\n0,1,a\n0,1," + "x" * 200_000 + "\n", name="huge.csv")
    with pytest.raises(InputFileError, match=r"huge.csv, line 3: not a readable profile CSV file "
                                             r"\(field larger than field limit"):
        csvio.read_table(huge, COLUMNS, "profile")


def test_number():
    assert csvio.number("t.csv", 3, "x_m", "1e-3") == 1e-3
    assert csvio.number("t.csv", 3, "x_m", " 2 ") == 2.0
    for text in ("", "fast", "1,5", "0x10"):
        with pytest.raises(InputFileError, match=rf"t.csv, line 3, x_m = {text!r}: not a number"):
            csvio.number("t.csv", 3, "x_m", text)


def test_table_writer_is_atomic(tmp_path, monkeypatch):
    """A traffic table that fails half-way leaves the previous table, and no temporary."""
    path = traffic.write_csv(traffic.Traffic.single(speed_m_s=20.0, body_mass_kg=1e3, stiffness_n_m=2e4),
                             tmp_path / "traffic.csv")
    before = path.read_bytes()

    def full_disk(fd, mode="r", *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "fdopen", full_disk)
    t2 = traffic.Traffic(["a", "b"], [0.0, 1.0], [20.0, 25.0], [1e3, 2e3], [2e4, 3e4], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InputFileError, match=r"traffic.csv: cannot write \(No space left on device\)"):
        traffic.write_csv(t2, path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["traffic.csv"]
    assert len(traffic.read_csv(path)) == 1
    assert np.array_equal(traffic.read_csv(traffic.write_csv(t2, path)).speed_m_s, [20.0, 25.0])
