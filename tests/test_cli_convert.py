"""``eulerfilter convert`` through ``cli.main``: round trips, continuity, passthrough, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from eulerfilter.cli import main
from eulerfilter.commands import tables

SEQS = ["ZXY", "xyz", "ZXZ", "yzy"]


@pytest.fixture
def rng():
    return np.random.default_rng(5)


def random_quats(rng, n=200):
    """A smooth random motion: integrated angular velocity, returned scalar-last, random signs."""
    omega = np.cumsum(rng.normal(0, 0.15, (n, 3)), axis=0)  # big enough to wrap and flip
    rot = Rotation.identity()
    quats = []
    for w in omega:
        rot = Rotation.from_rotvec(w * 0.05) * rot
        quats.append(rot.as_quat())
    return np.array(quats) * rng.choice([-1.0, 1.0], (n, 1))


def write_csv(path, names, rows):
    lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def read_csv(path):
    table = tables.read_table(path)
    columns = [tables.parse_numbers(table, i) for i in range(len(table.names))]
    return table.names, np.column_stack(columns)


def same_rotations(q1, q2):
    return np.abs(np.einsum("ij,ij->i", q1, q2)) > 1 - 1e-12


def max_step(angles):
    return np.abs(np.diff(angles, axis=0)).max()


@pytest.mark.parametrize("seq", SEQS)
def test_quat_euler_quat_round_trip(tmp_path, rng, seq):
    quat = random_quats(rng)
    times = np.arange(len(quat)) / 30
    write_csv(tmp_path / "q.csv", ["time", "qx", "qy", "qz", "qw"], np.column_stack([times, quat]))
    assert main(["convert", str(tmp_path / "q.csv"), str(tmp_path / "e.csv"),
                 "--from", "quat", "--to", f"euler:{seq}", "--degrees"]) == 0
    names, euler = read_csv(tmp_path / "e.csv")
    assert names == ["time"] + [f"{c}{i}" for i, c in enumerate(seq, 1)]
    np.testing.assert_array_equal(euler[:, 0], times)
    # Same rotations, continuous: the naive canonical conversion is not.
    expected = Rotation.from_quat(quat).as_matrix()
    got = Rotation.from_euler(seq, euler[:, 1:], degrees=True).as_matrix()
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert max_step(Rotation.from_quat(quat).as_euler(seq, degrees=True)) > 180
    assert max_step(euler[:, 1:]) < 90

    assert main(["convert", str(tmp_path / "e.csv"), str(tmp_path / "q2.csv"),
                 "--from", f"euler:{seq}", "--to", "quat", "--degrees"]) == 0
    names, back = read_csv(tmp_path / "q2.csv")
    assert names == ["time", "qx", "qy", "qz", "qw"]
    assert same_rotations(back[:, 1:], quat / np.linalg.norm(quat, axis=1, keepdims=True)).all()
    assert (np.einsum("ij,ij->i", back[1:, 1:], back[:-1, 1:]) >= 0).all()


def test_flipped_euler_csv_comes_out_continuous(tmp_path, rng):
    seq = "ZYX"
    truth = np.column_stack([np.linspace(0, 720, 100), 30 * np.sin(np.linspace(0, 9, 100)),
                             np.linspace(-50, 250, 100)])
    quat = Rotation.from_euler(seq, truth, degrees=True).as_quat()
    naive = Rotation.from_quat(quat).as_euler(seq, degrees=True)  # wrapped at +-180
    naive[40:60] = [[a + 180, 180 - b, c + 180] for a, b, c in naive[40:60]]  # the other branch
    write_csv(tmp_path / "in.csv", ["frame", "rz", "ry", "rx"],
              np.column_stack([np.arange(100), naive]))
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.csv"),
                 "--from", "euler:ZYX", "--to", "euler:ZYX", "--degrees"]) == 0
    names, out = read_csv(tmp_path / "out.csv")
    assert names == ["frame", "rz", "ry", "rx"]  # same layout in and out: names kept
    # Frame 0 stays as given, so the repaired curve is the truth up to whole turns of frame 0.
    np.testing.assert_allclose(out[:, 1:], truth - truth[0] + naive[0], atol=1e-9)
    np.testing.assert_array_equal(out[0, 1:], naive[0])


def test_euler_to_other_sequence(tmp_path):
    angles = np.column_stack([np.linspace(0, 3, 50), np.linspace(0, 1, 50), np.zeros(50)])
    write_csv(tmp_path / "in.csv", ["a", "b", "c"], angles)
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.csv"),
                 "--from", "euler:xyz", "--to", "euler:ZXZ"]) == 0
    _, out = read_csv(tmp_path / "out.csv")
    np.testing.assert_allclose(Rotation.from_euler("ZXZ", out).as_matrix(),
                               Rotation.from_euler("xyz", angles).as_matrix(), atol=1e-12)


@pytest.mark.parametrize(("fmt", "order"), [("quat", [0, 1, 2, 3]), ("quat:wxyz", [3, 0, 1, 2])])
def test_npy_quat_to_quat_unflips(tmp_path, rng, fmt, order):
    quat = random_quats(rng, 50)
    array = np.column_stack([np.arange(50), quat[:, order]])
    np.save(tmp_path / "in.npy", array)
    assert main(["convert", str(tmp_path / "in.npy"), str(tmp_path / "out.npy"),
                 "--from", fmt, "--to", "quat"]) == 0
    out = np.load(tmp_path / "out.npy")
    assert out.shape == (50, 5)
    np.testing.assert_array_equal(out[:, 0], np.arange(50))
    np.testing.assert_array_equal(np.abs(out[:, 1:]), np.abs(quat))
    assert (np.einsum("ij,ij->i", out[1:, 1:], out[:-1, 1:]) >= 0).all()


def test_columns_option_and_passthrough_text(tmp_path):
    h = np.sqrt(0.5)
    (tmp_path / "in.csv").write_text(
        f"qw,qx,qy,qz,label\n1,0,0,0,start\n{h},0,0,{h},quarter\n0,0,0,1,half turn\n"
        f"{-h},0,0,{h},\"3/4, turn\"\n-1,0,0,0,end\n"
    )
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.csv"),
                 "--from", "quat", "--to", "euler:xyz", "--degrees",
                 "--columns", "qx,qy,qz,qw"]) == 0
    table = tables.read_table(tmp_path / "out.csv")
    assert table.names == ["x1", "y2", "z3", "label"]
    assert table.columns[3] == ["start", "quarter", "half turn", "3/4, turn", "end"]
    np.testing.assert_allclose(tables.parse_numbers(table, 2), [0, 90, 180, 270, 360], atol=1e-12)


def test_csv_to_npy_and_crlf_kept(tmp_path):
    (tmp_path / "in.csv").write_bytes(b"t,a,b,c\r\n0,10,0,0\r\n1,100,0,0\r\n2,-170,0,0\r\n")
    options = ["--from", "euler:XYZ", "--to", "euler:XYZ", "--degrees"]
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.npy"), *options]) == 0
    np.testing.assert_array_equal(np.load(tmp_path / "out.npy"),
                                  [[0, 10, 0, 0], [1, 100, 0, 0], [2, 190, 0, 0]])
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.csv"), *options]) == 0
    assert (tmp_path / "out.csv").read_bytes() == (
        b"t,a,b,c\r\n0,10.0,0.0,0.0\r\n1,100.0,0.0,0.0\r\n2,190.0,0.0,0.0\r\n"
    )


def test_prints_a_summary(tmp_path, capsys):
    write_csv(tmp_path / "q.csv", ["qx", "qy", "qz", "qw"], [[0, 0, 0, 1]] * 3)
    assert main(["convert", str(tmp_path / "q.csv"), str(tmp_path / "e.csv"),
                 "--from", "quat", "--to", "euler:ZXY"]) == 0
    assert "3 frames, quat:xyzw -> euler:ZXY" in capsys.readouterr().out


def test_header_only_csv(tmp_path):
    (tmp_path / "q.csv").write_text("qx,qy,qz,qw\n")
    assert main(["convert", str(tmp_path / "q.csv"), str(tmp_path / "e.csv"),
                 "--from", "quat", "--to", "euler:ZXY"]) == 0
    assert (tmp_path / "e.csv").read_text() == "Z1,X2,Y3\n"


# --- errors: message on stderr, exit 1 for the data, 2 for the arguments ---------------------

def run_convert(tmp_path, capsys, text, *options, name="in.csv"):
    path = tmp_path / name
    if isinstance(text, str):
        path.write_text(text)
    code = main(["convert", str(path), str(tmp_path / "out.csv"), *options])
    captured = capsys.readouterr()
    assert captured.out == ""
    return code, captured.err


QUAT = ("--from", "quat", "--to", "euler:xyz")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,x,1\n",
         "in.csv: line 3: column 'qz': expected a number, got 'x'"),
        ("t,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0\n",
         "in.csv: line 3: expected 5 values (one per header column), got 4"),
        ("t,qx,qy,qz,qw\n0,0,0,0,0\n",
         "in.csv: line 2: expected a quaternion with norm > 0, got 0"),
        ("t,qx,qy,qz,qw\n0,0,0,nan,1\n",
         "in.csv: line 2: column 'qz': expected a finite number, got nan"),
        ("a,b,c\n0,0,0\n", "in.csv: expected at least 4 columns for the rotation, got 3 (a,b,c)"),
        ("qw,qx,qy,qz\n1,0,0,0\n", "named in the order wxyz, but the format reads them as xyzw"),
        ("", "in.csv: expected a header row and data rows, got an empty file"),
    ],
)
def test_data_errors_exit_1(tmp_path, capsys, text, message):
    code, err = run_convert(tmp_path, capsys, text, *QUAT)
    assert code == 1
    assert message in err
    assert err.startswith("eulerfilter convert: error: ")
    assert not (tmp_path / "out.csv").exists()


def test_missing_input_exit_1(tmp_path, capsys):
    code, err = run_convert(tmp_path, capsys, None, *QUAT, name="nope.csv")
    assert code == 1
    assert "nope.csv: No such file or directory" in err


def test_text_in_default_columns_hints_at_columns(tmp_path, capsys):
    code, err = run_convert(tmp_path, capsys, "qx,qy,qz,qw,note\n0,0,0,1,a\n", *QUAT)
    assert code == 1
    assert "line 2: column 'note': expected a number, got 'a'" in err
    assert "(the rotation columns default to the last 4; name them with --columns)" in err


def test_unknown_column_exit_1(tmp_path, capsys):
    code, err = run_convert(tmp_path, capsys, "a,b,c,d\n0,0,0,1\n", *QUAT, "--columns", "a,b,c,w")
    assert code == 1
    assert "--columns: no column 'w' in the header (columns: a,b,c,d)" in err


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (("--from", "quaternion", "--to", "quat"),
         "argument --from: expected quat, quat:xyzw, quat:wxyz or euler:SEQ"),
        (("--from", "quat", "--to", "euler:XYx"),
         "argument --to: in 'euler:XYx': seq: expected all lowercase"),
        (("--from", "quat", "--to", "euler"), "argument --to: expected quat"),
        (("--to", "quat"), "the following arguments are required: --from"),
        (("--from", "quat", "--to", "quat", "--degrees"), "--degrees applies to Euler angles"),
        ((*QUAT, "--columns", "a,b,c"),
         "--columns: expected 4 columns for --from quat:xyzw, got 3 (a,b,c)"),
    ],
)
def test_usage_errors_exit_2(tmp_path, capsys, options, message):
    code, err = run_convert(tmp_path, capsys, "a,b,c,d\n0,0,0,1\n", *options)
    assert code == 2
    assert message in err


@pytest.mark.parametrize(("inp", "out"), [("in.txt", "out.csv"), ("in.csv", "out.json")])
def test_unknown_extension_exit_2(tmp_path, capsys, inp, out):
    (tmp_path / inp).write_text("a,b,c,d\n0,0,0,1\n")
    assert main(["convert", str(tmp_path / inp), str(tmp_path / out), *QUAT]) == 2
    assert "unknown table format" in capsys.readouterr().err


def test_missing_input_with_existing_output(tmp_path, capsys):
    (tmp_path / "out.csv").write_text("keep")
    code, err = run_convert(tmp_path, capsys, None, *QUAT, name="nope.csv")
    assert code == 1
    assert "nope.csv: No such file or directory" in err
    assert (tmp_path / "out.csv").read_text() == "keep"


def test_refuses_to_overwrite_input(tmp_path, capsys):
    path = tmp_path / "in.csv"
    path.write_text("qx,qy,qz,qw\n0,0,0,1\n")
    assert main(["convert", str(path), str(path), *QUAT]) == 2
    assert "OUT is the same file as IN" in capsys.readouterr().err
    assert path.read_text() == "qx,qy,qz,qw\n0,0,0,1\n"


# --- hostile tables: a clean error naming the input (or the real output), never a traceback --

def npy_bytes(header: str, body: bytes = b"") -> bytes:
    """An NPY 1.0 file with a hand-written header (padded as numpy pads it)."""
    text = header.encode("latin1")
    pad = 64 - (10 + len(text) + 1) % 64
    text += b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text + body


HOSTILE_TABLES = {
    "cell over 128 KB": ("in.csv", b"t,qx,qy,qz,qw\n" + b"1" * 200_000 + b",0,0,0,1\n",
                         "in.csv: line 2: field larger than field limit"),
    "UTF-16": ("in.csv", "t,qx,qy,qz,qw\n0,0,0,0,1\n".encode("utf-16"),
               "in.csv: expected UTF-8 text, got UTF-16"),
    "UTF-16 without mark": ("in.csv", "t,qx,qy,qz,qw\n0,0,0,0,1\n".encode("utf-16-le"),
                            "in.csv: line 1: expected UTF-8 text, got a NUL byte"),
    "Latin-1": ("in.csv", "t,qx,qy,qz,qw\n0,0,0,0,1\n1,0,0,0,1 \xe9\n".encode("latin-1"),
                "in.csv: line 3: expected UTF-8 text, got byte 0xe9"),
    "unterminated quote": ("in.csv", b't,qx,qy,qz,qw\n0,0,0,0,"1\n1,0,0,0,1\n',
                           "in.csv: line 2: unexpected end of data"),
    "numbers as header": ("in.csv", b"0,0,0,0,1\n1,0,0,0,1\n",
                          "in.csv: line 1: expected a header row of column names, got numbers"),
    "numbers and a gap as header": ("in.csv", b"\n0,,0,.5,1\n1,0,0,0,1\n",
                                    "in.csv: line 2: expected a header row of column names"),
    "Arabic-Indic digits": ("in.csv", "t,qx,qy,qz,qw\n0,0,0,0,\u0661\n".encode(),
                            "in.csv: line 2: column 'qw': expected a number, got '\u0661'"),
    "underscore digits": ("in.csv", b"t,qx,qy,qz,qw\n0,0,0,0,1_0\n",
                          "in.csv: line 2: column 'qw': expected a number, got '1_0'"),
    "0-byte npy": ("in.npy", b"", "in.npy: expected an NPY array, got an empty file"),
    "npy header only": ("in.npy", npy_bytes("{'descr': '<f8', 'fortran_order': False, "
                                            "'shape': (2, 4), }"),
                        "in.npy: the NPY header claims shape (2, 4) of float64 (64 bytes), "
                        "but the file holds 0 bytes"),
    "npy claims terabytes": ("in.npy", npy_bytes("{'descr': '<f8', 'fortran_order': False, "
                                                 "'shape': (100000000000, 4), }", bytes(64)),
                             "claims shape (100000000000, 4) of float64 (3200000000000 bytes)"),
    "npy bad header": ("in.npy", npy_bytes("{'descr': '<f8', 'shape': }"),
                       "in.npy: cannot read as an NPY array"),
    "npy object array": ("in.npy", npy_bytes("{'descr': '|O', 'fortran_order': False, "
                                             "'shape': (1, 4), }", bytes(32)),
                         "in.npy: expected an array of real numbers, got dtype object"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE_TABLES))
def test_hostile_tables_get_one_clean_error_naming_the_input(tmp_path, capsys, case):
    name, data, message = HOSTILE_TABLES[case]
    (tmp_path / name).write_bytes(data)
    code, err = run_convert(tmp_path, capsys, None, *QUAT, name=name)
    assert code == 1
    assert err.startswith(f"eulerfilter convert: error: {tmp_path / name}")
    assert message in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_cr_only_line_endings_are_read_and_kept(tmp_path):
    (tmp_path / "in.csv").write_bytes(b"t,a,b,c\r0,10,0,0\r1,100,0,0\r2,-170,0,0\r")
    assert main(["convert", str(tmp_path / "in.csv"), str(tmp_path / "out.csv"),
                 "--from", "euler:XYZ", "--to", "euler:XYZ", "--degrees"]) == 0
    assert (tmp_path / "out.csv").read_bytes() == (
        b"t,a,b,c\r0,10.0,0.0,0.0\r1,100.0,0.0,0.0\r2,190.0,0.0,0.0\r")


def test_euler_angles_beyond_the_bound_name_the_line(tmp_path, capsys):
    text = "t,a,b,c\n0,10,0,0\n1,2e8,0,0\n"
    code, err = run_convert(tmp_path, capsys, text, "--from", "euler:XYZ", "--to", "quat")
    assert code == 1
    assert err == (f"eulerfilter convert: error: {tmp_path / 'in.csv'}: line 3: column 'a': "
                   "expected an angle within +-1e+08, got 2e+08\n")


def test_no_row_is_ever_dropped(tmp_path):
    rows = [[0, 0, 0, 1], [0, 0, 1, 0], [0, 1, 0, 0]]
    write_csv(tmp_path / "q.csv", ["qx", "qy", "qz", "qw"], rows)
    assert main(["convert", str(tmp_path / "q.csv"), str(tmp_path / "e.npy"),
                 "--from", "quat", "--to", "euler:xyz"]) == 0
    assert np.load(tmp_path / "e.npy").shape == (3, 3)


@pytest.mark.parametrize("where", ["missing/out.csv", "folder"])
def test_output_errors_name_the_real_output(tmp_path, capsys, where):
    (tmp_path / "folder").mkdir()
    write_csv(tmp_path / "q.csv", ["qx", "qy", "qz", "qw"], [[0, 0, 0, 1]])
    out = tmp_path / where
    code = main(["convert", str(tmp_path / "q.csv"), str(out), *QUAT])
    err = capsys.readouterr().err
    assert code in (1, 2) and str(out) in err and ".eftmp" not in err and ".tmp" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder", "q.csv"]
    assert list((tmp_path / "folder").iterdir()) == []
