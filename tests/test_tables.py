"""Reading, selecting and writing rotation tables (``eulerfilter.commands.tables``)."""

from __future__ import annotations

import numpy as np
import pytest

from eulerfilter.commands import tables
from eulerfilter.commands.tables import Table, TableError


def write(path, text: str, newline: str = "\n"):
    path.write_bytes(text.replace("\n", newline).encode())
    return path


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_read_csv_keeps_text_and_line_numbers(tmp_path, newline):
    path = write(tmp_path / "a.csv", "time, qx,qy,qz,qw\n0.000,0,0,0,1\n\n.5,0,0,1,0\n", newline)
    table = tables.read_table(path)
    assert table.names == ["time", "qx", "qy", "qz", "qw"]
    assert table.columns[0] == ["0.000", ".5"]
    assert table.lines == [2, 4]  # the blank line 3 holds no frame
    assert table.newline == newline and table.format == "csv"


def test_read_csv_utf8_bom(tmp_path):
    path = tmp_path / "a.csv"
    path.write_bytes(b"\xef\xbb\xbfa,b,c\n1,2,3\n")
    assert tables.read_table(path).names == ["a", "b", "c"]


def test_ragged_row_names_its_line(tmp_path):
    path = write(tmp_path / "a.csv", "a,b,c\n1,2,3\n1,2\n")
    with pytest.raises(TableError, match=r"a\.csv: line 3: expected 3 values .* got 2"):
        tables.read_table(path)


def test_empty_csv(tmp_path):
    with pytest.raises(TableError, match="expected a header row"):
        tables.read_table(write(tmp_path / "a.csv", "\n"))


def test_semicolon_csv_is_refused(tmp_path):
    with pytest.raises(TableError, match="expected comma-separated values"):
        tables.read_table(write(tmp_path / "a.csv", "a;b;c\n1;2;3\n"))


@pytest.mark.parametrize("cell", ["abc", "nan", "inf", ""])
def test_parse_numbers_rejects_non_numbers_with_line(tmp_path, cell):
    table = tables.read_table(write(tmp_path / "a.csv", f"t,x\n0,1\n1,{cell}\n"))
    message = r"a\.csv: line 3: column 'x': expected a (finite )?number"
    with pytest.raises(TableError, match=message):
        tables.parse_numbers(table, 1)


def test_read_npy(tmp_path):
    np.save(tmp_path / "a.npy", np.arange(8).reshape(2, 4))
    table = tables.read_table(tmp_path / "a.npy")
    assert table.names == ["0", "1", "2", "3"]
    assert table.columns[3].dtype == np.float64
    assert table.where(1).endswith("a.npy: row 1")


@pytest.mark.parametrize("array", [np.zeros(4), np.zeros((2, 2, 4)), np.array([["a", "b"]])])
def test_read_npy_rejects_bad_arrays(tmp_path, array):
    np.save(tmp_path / "a.npy", array)
    with pytest.raises(TableError, match="a.npy: expected"):
        tables.read_table(tmp_path / "a.npy")


def test_read_npy_rejects_non_npy(tmp_path):
    with pytest.raises(TableError, match="cannot read as an NPY array"):
        tables.read_table(write(tmp_path / "a.npy", "not numpy"))


def test_unknown_extension():
    with pytest.raises(ValueError, match=r"unknown table format '\.txt'"):
        tables.table_format("a.txt")


@pytest.mark.parametrize(
    ("name", "letter"),
    [("x", "x"), ("QW", "w"), ("rz", "z"), ("rot_y", "y"), ("quat.w", "w"), ("Zrotation", "z"),
     ("time", None), ("wx", None), ("index", None)],
)
def test_component_letter(name, letter):
    assert tables.component_letter(name) == letter


def make_table(names):
    return Table("csv", list(names), [[] for _ in names], "t.csv", lines=[])


def test_select_defaults_to_last_columns():
    assert tables.select_columns(make_table("tabcd"), 3, "zxy", None) == [2, 3, 4]


def test_select_by_name_in_component_order():
    table = make_table(["t", "qw", "qx", "qy", "qz"])
    assert tables.select_columns(table, 4, "xyzw", ["qx", "qy", "qz", "qw"]) == [2, 3, 4, 1]


def test_select_refuses_names_in_another_order():
    # Blender-style columns (by axis name) read as a ZXY triplet would be silently wrong.
    message = "named in the order xyz, but the format reads them as zxy"
    with pytest.raises(TableError, match=message):
        tables.select_columns(make_table(["t", "rx", "ry", "rz"]), 3, "zxy", None)


def test_select_unknown_and_duplicate_names():
    table = make_table("tabc")
    with pytest.raises(TableError, match=r"no column 'q' in the header \(columns: t,a,b,c\)"):
        tables.select_columns(table, 3, "xyz", ["a", "b", "q"])
    with pytest.raises(TableError, match="names a column twice"):
        tables.select_columns(table, 3, "xyz", ["a", "b", "a"])


def test_select_too_few_columns():
    with pytest.raises(TableError, match="expected at least 4 columns for the rotation, got 3"):
        tables.select_columns(make_table("abc"), 4, "xyzw", None)


def test_select_npy_by_index():
    table = Table("npy", ["0", "1", "2", "3"], [np.zeros(1)] * 4, "a.npy")
    assert tables.select_columns(table, 3, "xyz", ["3", "1", "2"]) == [3, 1, 2]
    with pytest.raises(TableError, match="expected column indices 0..3"):
        tables.select_columns(table, 3, "xyz", ["qx", "1", "2"])


def test_replace_columns_in_place_of_the_first():
    table = Table("csv", ["a", "b", "c", "d"], [["1"], ["2"], ["3"], ["4"]], "t.csv", lines=[2])
    new = tables.replace_columns(table, [1, 3], ["x", "y", "z"], np.array([[7.0, 8.0, 9.0]]))
    assert new.names == ["a", "x", "y", "z", "c"]
    assert new.columns[0] == ["1"] and new.columns[4] == ["3"]


def test_write_csv_round_trips_floats_exactly(tmp_path):
    values = np.array([0.1, 1 / 3, -170.00000000000003, 1e-300])
    path = tmp_path / "o.csv"
    tables.write_table(Table("csv", ["t", "v"], [["a", "b", "c", "d"], values], "in"), path)
    back = tables.read_table(path)
    assert back.columns[0] == ["a", "b", "c", "d"]
    np.testing.assert_array_equal(tables.parse_numbers(back, 1), values)


def test_write_npy_from_csv_text(tmp_path):
    table = Table("csv", ["t", "v"], [["0.5"], np.array([2.0])], "in.csv", lines=[2])
    tables.write_table(table, tmp_path / "o.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "o.npy"), [[0.5, 2.0]])
    table.columns[0] = ["noon"]
    with pytest.raises(TableError, match="in.csv: line 2: column 't': expected a number"):
        tables.write_table(table, tmp_path / "o.npy")
