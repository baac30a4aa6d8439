"""Fuzz target: hostile bytes into the CSV/NPY table reader of ``eulerfilter convert``.

Whatever the bytes, reading a table and then using it (parsing every column, choosing the
rotation columns) either works or raises the reader's own :class:`TableError`, never another
exception. Bounded for the suite; set ``EULERFILTER_FUZZ_EXAMPLES`` (e.g. 20000) for a long run.
"""

from __future__ import annotations

import io
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter.commands import tables
from eulerfilter.commands.tables import TableError

EXAMPLES = int(os.environ.get("EULERFILTER_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])

# Pieces a hostile CSV is made of: numbers in every spelling, words, quotes, separators,
# every line ending, bytes that are not UTF-8, NULs, byte-order marks, long cells.
CSV_PIECES = st.sampled_from([
    b"0", b"1.5", b"-2e3", b".5", b"1e999", b"nan", b"inf", b"1_0", "\u0661".encode(), b"qx",
    b"qw", b"rot_z", b"time", b",", b";", b"\t", b" ", b'"', b'""', b"\n", b"\r\n", b"\r",
    b"\x00", b"\xff", b"\xc9", b"\xef\xbb\xbf", b"\xff\xfe", b"x" * 140_000, b"1e308", b"-0",
])
CSV_BYTES = st.one_of(st.binary(max_size=600),
                      st.lists(CSV_PIECES, max_size=60).map(b"".join))


def npy_file(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    return buffer.getvalue()


ARRAYS = st.sampled_from([
    np.zeros((3, 4)), np.arange(12, dtype=np.int16).reshape(4, 3), np.zeros((0, 4)),
    np.zeros(5), np.zeros((2, 2, 2)), np.array([[np.nan, np.inf, 1.0, 2.0]]),
    np.zeros((2, 4), dtype=">f4"), np.asfortranarray(np.ones((3, 4))),
    np.zeros((2, 4), dtype=np.complex64), np.array([[True, False]]),
])


@st.composite
def mutated_npy(draw) -> bytes:
    """A real NPY file with bytes flipped, cut, or inserted (the header included)."""
    data = bytearray(npy_file(draw(ARRAYS)))
    for _ in range(draw(st.integers(0, 4))):
        action = draw(st.sampled_from(["flip", "cut", "insert"]))
        where = draw(st.integers(0, max(len(data) - 1, 0)))
        if action == "flip" and data:
            data[where] = draw(st.integers(0, 255))
        elif action == "cut":
            del data[where:where + draw(st.integers(1, 40))]
        else:
            data[where:where] = draw(st.binary(min_size=1, max_size=20))
    return bytes(data)


@st.composite
def forged_npy(draw) -> bytes:
    """An NPY header written by hand: any shape (huge ones too) and dtype, a short body."""
    shape = draw(st.lists(st.integers(0, 10**15), max_size=3))
    descr = draw(st.sampled_from(["<f8", "<i4", "|u1", "<c16", "|O", "|b1", "<U3", "V8", "??"]))
    header = f"{{'descr': '{descr}', 'fortran_order': {draw(st.booleans())}, " \
             f"'shape': {tuple(shape)}, }}".encode()
    header += b" " * (63 - (10 + len(header)) % 64) + b"\n"
    body = draw(st.binary(max_size=200))
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header + body


def use(table: tables.Table) -> None:
    """Everything convert does with a table once read: it may only raise TableError."""
    for column in range(len(table.names)):
        try:
            values = tables.parse_numbers(table, column)
        except TableError:
            continue
        assert values.dtype == np.float64 and np.isfinite(values).all()
        assert len(values) == table.n_frames
    for count, order in ((3, "xyz"), (4, "xyzw")):
        try:
            tables.select_columns(table, count, order, None)
        except TableError:
            pass


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def read_only_clean_errors(path, data: bytes) -> None:
    path.write_bytes(data)
    try:
        table = tables.read_table(path)
    except TableError as error:
        assert str(error).startswith(str(path)), error
        return
    assert table.format == path.suffix[1:]
    assert all(len(column) == table.n_frames for column in table.columns)
    use(table)


@FUZZ
@given(data=CSV_BYTES)
def test_hostile_csv_bytes(folder, data):
    read_only_clean_errors(folder / "fuzz.csv", data)


@FUZZ
@given(data=st.one_of(st.binary(max_size=300), mutated_npy(), forged_npy()))
def test_hostile_npy_bytes(folder, data):
    read_only_clean_errors(folder / "fuzz.npy", data)


@FUZZ
@given(rows=st.lists(st.lists(st.sampled_from(["0", "1.5", "x", ""]), min_size=4, max_size=4),
                     min_size=1, max_size=8),
       newline=st.sampled_from(["\n", "\r\n", "\r"]))
def test_every_data_row_is_kept(folder, rows, newline):
    """No row is ever lost: a table with a header has one frame per non-blank data row."""
    text = newline.join(["qx,qy,qz,qw"] + [",".join(row) for row in rows]) + newline
    table = tables.parse_csv(text.encode(), "fuzz.csv")
    assert table.n_frames == sum(any(cell for cell in row) for row in rows)
    assert table.newline == newline
