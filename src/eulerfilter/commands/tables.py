"""Read and write tables of rotations (CSV with a header row, or NPY) for ``eulerfilter convert``.

A :class:`Table` is a list of named columns, one value per frame. CSV cells that are not rotation
components are kept as their original text, so a time column comes out exactly as it went in.

Which columns hold the rotation (see :func:`select_columns`):

- ``--columns A,B,C[,D]`` names them (header names in a CSV, 0-based indices in an NPY), in the
  component order of the format: sequence order for Euler angles (``euler:ZXY``: the Z, X, Y
  angles), ``x,y,z,w`` for ``quat`` / ``quat:xyzw`` and ``w,x,y,z`` for ``quat:wxyz``;
- otherwise they are the last 3 (Euler) or 4 (quaternion) columns, in file order.

Either way, when every selected header names an axis or a component (``x``, ``qw``, ``rot_z``,
``Yrotation``...), those names must agree with the declared order: ``qw,qx,qy,qz`` read as
``quat:xyzw`` is an error, not a silent misreading.

Hostile files get a :class:`TableError` naming the file (and the line where there is one),
never another exception: text that is not UTF-8, a header row of numbers (it would be lost as
a header: refused), cells over the CSV field limit, unterminated quotes, an NPY file that is
empty, not an NPY array, or whose header claims more data than the file holds (checked
before anything is allocated). Numbers are ASCII only.

Files are written atomically: to a temporary file in the target folder, then ``os.replace``.
"""

from __future__ import annotations

import csv
import io
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, cast

import numpy as np

from ..checks import parse_seq
from ..fileio import MAX_MOTION_BYTES, atomic_output, open_regular, read_regular

#: File extensions understood as tables, and their format names.
FORMATS = {".csv": "csv", ".npy": "npy"}

#: Largest NPY header read (bytes); numpy's own default limit.
_MAX_NPY_HEADER = 10000

# An ASCII number as a CSV cell may hold it (no "_" separators, no other scripts' digits);
# nan and inf are read so that the finiteness check can name them.
_NUMBER = re.compile(
    r"\s*[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|nan|inf|infinity)\s*\Z",
    re.IGNORECASE | re.ASCII,
)


class TableError(ValueError):
    """A table that cannot be read or used; the message names the file and the line or row."""


@dataclass(frozen=True)
class RotationFormat:
    """How rotations are laid out in a table's columns.

    Attributes
    ----------
    kind : str
        ``"quat"`` or ``"euler"``.
    order : str
        ``"xyzw"`` or ``"wxyz"`` for quaternions; the sequence (e.g. ``"ZXY"``) for Euler angles.
    """

    kind: str
    order: str

    @property
    def count(self) -> int:
        """Number of columns: 4 for quaternions, 3 for Euler angles."""
        return 4 if self.kind == "quat" else 3

    def column_names(self) -> list[str]:
        """Header names for newly written columns.

        Quaternions: ``qx, qy, qz, qw`` in the format's order. Euler angles: the axis letter and
        the position in the sequence, so proper sequences stay unique (``Z1, X2, Z3``).

        Examples
        --------
        >>> parse_format("quat:wxyz").column_names()
        ['qw', 'qx', 'qy', 'qz']
        >>> parse_format("euler:ZXZ").column_names()
        ['Z1', 'X2', 'Z3']
        """
        if self.kind == "quat":
            return [f"q{letter}" for letter in self.order]
        return [f"{letter}{i}" for i, letter in enumerate(self.order, start=1)]

    def __str__(self) -> str:
        return f"{self.kind}:{self.order}"


def parse_format(text: str) -> RotationFormat:
    """Parse ``quat``, ``quat:xyzw``, ``quat:wxyz`` or ``euler:SEQ``.

    Raises
    ------
    ValueError
        For anything else, with the accepted forms in the message.

    Examples
    --------
    >>> parse_format("quat")
    RotationFormat(kind='quat', order='xyzw')
    >>> parse_format("euler:ZXY")
    RotationFormat(kind='euler', order='ZXY')
    >>> parse_format("euler")
    Traceback (most recent call last):
    ...
    ValueError: expected quat, quat:xyzw, quat:wxyz or euler:SEQ (e.g. euler:ZXY), got 'euler'
    """
    kind, _, order = text.partition(":")
    if kind == "quat" and order in ("", "xyzw", "wxyz"):
        return RotationFormat("quat", order or "xyzw")
    if kind == "euler" and order:
        try:
            parse_seq(order)
        except ValueError as exc:
            raise ValueError(f"in {text!r}: {exc}") from None
        return RotationFormat("euler", order)
    raise ValueError(
        f"expected quat, quat:xyzw, quat:wxyz or euler:SEQ (e.g. euler:ZXY), got {text!r}"
    )


@dataclass
class Table:
    r"""A table of frames: named columns of equal length.

    Attributes
    ----------
    format : str
        ``"csv"`` or ``"npy"``: how the table was read (and how its columns are addressed).
    names : list of str
        One name per column: the CSV header, or ``"0"``, ``"1"``... for an NPY array.
    columns : list
        One entry per column: a float64 array for NPY columns, a list of the original cell
        texts for CSV columns.
    source : str
        The file name used in error messages.
    lines : list of int, optional
        For a CSV, the file line of each frame (for error messages); empty for an NPY.
    newline : str, optional
        For a CSV, the line ending of its first line (``"\n"``, ``"\r\n"`` or ``"\r"``).
    """

    format: str
    names: list[str]
    columns: list
    source: str
    lines: list[int] | None = None
    newline: str = "\n"

    @property
    def n_frames(self) -> int:
        """Number of frames (rows without the header)."""
        return len(self.columns[0]) if self.columns else 0

    def where(self, frame: int) -> str:
        """Describe where ``frame`` is in the file, e.g. ``"data.csv: line 7"``.

        Examples
        --------
        >>> Table("csv", ["t"], [["0"]], "data.csv", lines=[2]).where(0)
        'data.csv: line 2'
        >>> Table("npy", ["0"], [np.zeros(3)], "data.npy").where(2)
        'data.npy: row 2'
        """
        if self.format == "csv":
            return f"{self.source}: line {cast('list[int]', self.lines)[frame]}"  # csv: set
        return f"{self.source}: row {frame}"


def table_format(path: str | os.PathLike) -> str:
    """Return ``"csv"`` or ``"npy"`` from the file extension; raise ValueError otherwise.

    Examples
    --------
    >>> table_format("motion.CSV")
    'csv'
    >>> table_format("motion.txt")
    Traceback (most recent call last):
    ...
    ValueError: motion.txt: unknown table format '.txt' (expected .csv or .npy)
    """
    suffix = Path(path).suffix
    try:
        return FORMATS[suffix.lower()]
    except KeyError:
        shown = f"'{suffix}'" if suffix else "(no extension)"
        raise ValueError(
            f"{path}: unknown table format {shown} (expected .csv or .npy)"
        ) from None


def read_table(path: str | os.PathLike) -> Table:
    r"""Read a CSV (with a header row) or NPY (2-D, frames x columns) table.

    Parameters
    ----------
    path : str or path-like
        A ``.csv`` or ``.npy`` file.

    Returns
    -------
    Table
        CSV columns hold the cell texts; NPY columns hold float64 values.

    Raises
    ------
    ValueError
        For an unknown extension.
    TableError
        For anything wrong inside the file (see the module docstring), naming the file and
        the line.
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "q.csv")
    >>> with open(path, "w") as f:
    ...     _ = f.write("time,qx,qy,qz,qw\n0.0,0,0,0,1\n")
    >>> table = read_table(path)
    >>> table.format, table.names, table.columns[0], table.lines
    ('csv', ['time', 'qx', 'qy', 'qz', 'qw'], ['0.0'], [2])
    """
    if table_format(path) == "npy":
        return _read_npy(path)
    data = read_regular(path, MAX_MOTION_BYTES)  # a FIFO or device is refused, never read
    return parse_csv(data, str(path))


def _decode(data: bytes, source: str) -> str:
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise TableError(f"{source}: expected UTF-8 text, got UTF-16 (byte-order mark); "
                         "save the table as UTF-8")
    if b"\x00" in data:
        line = data.count(b"\n", 0, data.index(b"\x00")) + 1
        raise TableError(f"{source}: line {line}: expected UTF-8 text, got a NUL byte (is the "
                         "file UTF-16 or binary?); save the table as UTF-8")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        hint = "UTF-16" if b"\x00" in data[:200] else "Latin-1 or another 8-bit encoding"
        raise TableError(
            f"{source}: line {line}: expected UTF-8 text, got byte 0x{data[exc.start]:02x} "
            f"(is the file {hint}?); save the table as UTF-8"
        ) from None


def _line_ending(text: str) -> str:
    match = re.search(r"\r\n|\n|\r", text)
    return match.group(0) if match else "\n"


def parse_csv(data: bytes, source: str = "<bytes>") -> Table:
    r"""Read CSV bytes (a header row, then one row per frame) into a :class:`Table`.

    Line endings may be LF, CRLF or CR; blank lines carry no frame. A first row made only of
    numbers is refused (taken as a header it would lose a frame).

    Raises
    ------
    TableError
        Naming ``source`` and the line.

    Examples
    --------
    >>> parse_csv(b"t,x\r1,2\r", "a.csv").columns
    [['1'], ['2']]
    >>> parse_csv(b"0.5,1\n", "a.csv")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    eulerfilter.commands.tables.TableError: a.csv: line 1: expected a header row of column ...
    """
    text = _decode(data, source)
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    header = None
    rows: list[list[str]] = []
    lines: list[int] = []
    last = 0  # the line the previous row ended on: a failing row starts on the next one
    try:
        for row in reader:
            if not any(cell.strip() for cell in row):
                last = reader.line_num
                continue  # blank lines carry no frame
            if header is None:
                header = _header(row, reader.line_num, source)
                last = reader.line_num
                continue
            if len(row) != len(header):
                raise TableError(
                    f"{source}: line {reader.line_num}: expected {len(header)} values "
                    f"(one per header column), got {len(row)}"
                )
            rows.append(row)
            lines.append(reader.line_num)
            last = reader.line_num
    except csv.Error as exc:
        raise TableError(f"{source}: line {last + 1}: {exc}") from None
    if header is None:
        raise TableError(f"{source}: expected a header row and data rows, got an empty file")
    columns = [[row[i] for row in rows] for i in range(len(header))]
    return Table("csv", header, columns, source, lines, _line_ending(text))


def _header(row: list[str], line: int, source: str) -> list[str]:
    header = [cell.strip() for cell in row]
    if len(header) == 1 and any(sep in header[0] for sep in ";\t"):
        raise TableError(
            f"{source}: line {line}: expected comma-separated values, "
            f"got a header without commas: {header[0]!r}"
        )
    if all(_NUMBER.match(cell) for cell in header if cell):  # (a blank row never gets here)
        shown = ",".join(header)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise TableError(
            f"{source}: line {line}: expected a header row of column names, got numbers only "
            f"({shown}); add a header line"
        )
    return header


def _read_npy(path: str | os.PathLike) -> Table:
    source = str(path)
    with open_regular(path, MAX_MOTION_BYTES) as file:
        size = os.fstat(file.fileno()).st_size
        shape, fortran, dtype = _npy_header(file, source, size)
        body = size - file.tell()
        count = 1
        for length in shape:
            count *= int(length)
        needed = count * dtype.itemsize
        if needed != body:  # compared before anything is allocated
            raise TableError(
                f"{source}: the NPY header claims shape {shape} of {dtype} ({needed} bytes), "
                f"but the file holds {body} bytes of data"
            )
        array: np.ndarray = np.frombuffer(file.read(needed), dtype=dtype)
    array = cast(np.ndarray, array.reshape(shape, order="F" if fortran else "C").astype(np.float64))
    names = [str(i) for i in range(array.shape[1])]
    return Table("npy", names, [array[:, i] for i in range(array.shape[1])], source)


def _npy_header(file: BinaryIO, source: str, size: int) -> tuple[tuple[int, ...], bool, np.dtype]:
    """Read and check an NPY header: 2-D, real numbers; return ``(shape, fortran, dtype)``."""
    if size == 0:
        raise TableError(f"{source}: expected an NPY array, got an empty file")
    try:
        version = np.lib.format.read_magic(file)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(
                file, max_header_size=_MAX_NPY_HEADER)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(
                file, max_header_size=_MAX_NPY_HEADER)
        else:
            raise ValueError(f"NPY format version {version[0]}.{version[1]} is not supported")
    except Exception as exc:  # noqa: BLE001 - numpy's header parser raises many kinds
        # (ValueError, EOFError, SyntaxError, tokenize.TokenError...) for hostile headers.
        reason = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        raise TableError(f"{source}: cannot read as an NPY array ({reason})") from None
    if len(shape) != 2:
        raise TableError(f"{source}: expected a 2-D array (frames x columns), got shape {shape}")
    if dtype.kind not in "iuf" or dtype.fields is not None or dtype.subdtype is not None:
        raise TableError(f"{source}: expected an array of real numbers, got dtype {dtype}")
    return shape, fortran, dtype


def parse_numbers(table: Table, column: int) -> np.ndarray:
    """Return one column as finite float64 values, naming the line of the first bad cell.

    Examples
    --------
    >>> table = Table("csv", ["t", "x"], [["0", "1"], ["0.5", "oops"]], "a.csv", lines=[2, 3])
    >>> parse_numbers(table, 1)
    Traceback (most recent call last):
    ...
    eulerfilter.commands.tables.TableError: a.csv: line 3: column 'x': expected a number, got 'oops'
    """
    cells = table.columns[column]
    name = table.names[column]
    if isinstance(cells, np.ndarray):
        values = cells
    else:
        values = np.empty(len(cells))
        for frame, cell in enumerate(cells):
            if not _NUMBER.match(cell):
                shown = cell if len(cell) <= 40 else cell[:37] + "..."
                raise TableError(
                    f"{table.where(frame)}: column {name!r}: expected a number, got {shown!r}"
                )
            values[frame] = float(cell)
    bad = ~np.isfinite(values)
    if bad.any():
        frame = int(np.argmax(bad))
        raise TableError(
            f"{table.where(frame)}: column {name!r}: expected a finite number, got {values[frame]}"
        )
    return values


# A header names an axis or component when it is the letter itself, or the letter after a
# prefix that ends in a separator or in "q"/"r"/"rot" (qw, rx, rot_z, quat.w), or BVH style.
_COMPONENT_NAME = re.compile(r"^(?:.*[_.\s-]|q|r|rot)?([wxyz])$|^([xyz])rotation$")


def component_letter(name: str) -> str | None:
    """Return the axis/component letter a column name stands for, or None.

    Examples
    --------
    >>> [component_letter(n) for n in ["qw", "X", "rot_z", "Yrotation", "time", "wx"]]
    ['w', 'x', 'z', 'y', None, None]
    """
    match = _COMPONENT_NAME.match(name.strip().lower())
    if match is None:
        return None
    return match.group(1) or match.group(2)


def select_columns(table: Table, count: int, order: str, requested: list[str] | None) -> list[int]:
    """Find the ``count`` rotation columns of a table (see the module docstring for the rule).

    Parameters
    ----------
    table : Table
        The table read from the file.
    count : int
        3 for Euler angles, 4 for quaternions.
    order : str
        The component letters the format expects, e.g. ``"xyzw"``, ``"wxyz"`` or, for Euler
        angles, the sequence in lowercase (``"zxy"``).
    requested : list of str, optional
        Column names (CSV) or 0-based indices (NPY) from ``--columns``, in ``order``.

    Returns
    -------
    list of int
        Column indices, in component order.

    Raises
    ------
    TableError
        If a requested column does not exist, a column is named twice, the table has fewer
        than ``count`` columns, or the headers name components in another order than ``order``.

    Examples
    --------
    >>> table = Table("csv", ["time", "qx", "qy", "qz", "qw"], [[]] * 5, "a.csv", lines=[])
    >>> select_columns(table, 4, "xyzw", None)
    [1, 2, 3, 4]
    >>> select_columns(table, 4, "wxyz", ["qw", "qx", "qy", "qz"])
    [4, 1, 2, 3]
    >>> select_columns(table, 4, "wxyz", None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    eulerfilter.commands.tables.TableError: a.csv: the rotation columns qx,qy,qz,qw are ...
    """
    if requested is None:
        if len(table.names) < count:
            raise TableError(
                f"{table.source}: expected at least {count} columns for the rotation, "
                f"got {len(table.names)} ({','.join(table.names)})"
            )
        indices = list(range(len(table.names) - count, len(table.names)))
    else:
        indices = [_find_column(table, name) for name in requested]
        if len(set(indices)) != len(indices):
            raise TableError(
                f"{table.source}: --columns names a column twice: {','.join(requested)}"
            )
    letters = [component_letter(table.names[i]) for i in indices]
    named = cast("list[str]", letters)  # where None is not in letters
    if table.format == "csv" and None not in letters and "".join(named) != order:
        names = ",".join(table.names[i] for i in indices)
        raise TableError(
            f"{table.source}: the rotation columns {names} are named in the order "
            f"{''.join(named)}, but the format reads them as {order}; fix --from/--to or "
            f"name them with --columns in {order} order"
        )
    return indices


def _find_column(table: Table, name: str) -> int:
    if table.format == "npy":  # NPY columns are addressed by index
        try:
            index = int(name)
        except ValueError:
            index = -1
        if not 0 <= index < len(table.names):
            raise TableError(
                f"{table.source}: --columns: expected column indices 0..{len(table.names) - 1} "
                f"for an NPY array, got {name!r}"
            )
        return index
    if name not in table.names:
        raise TableError(
            f"{table.source}: --columns: no column {name!r} in the header "
            f"(columns: {','.join(table.names)})"
        )
    return table.names.index(name)


def replace_columns(
    table: Table, indices: list[int], names: list[str], values: np.ndarray
) -> Table:
    """Return a new table with the columns ``indices`` replaced by ``values`` (frames x k).

    The new columns take the place of the first replaced column; the other columns keep
    their order and content.

    Examples
    --------
    >>> table = Table("csv", ["t", "a", "b"], [["0"], ["1"], ["2"]], "x.csv", lines=[2])
    >>> new = replace_columns(table, [1, 2], ["c"], np.array([[5.0]]))
    >>> new.names, new.columns[0], new.columns[1]
    (['t', 'c'], ['0'], array([5.]))
    """
    first = min(indices)
    names_out: list[str] = []
    columns_out: list = []
    for i, (name, column) in enumerate(zip(table.names, table.columns, strict=True)):
        if i == first:
            names_out.extend(names)
            columns_out.extend(values[:, k] for k in range(values.shape[1]))
        if i not in indices:
            names_out.append(name)
            columns_out.append(column)
    return Table(table.format, names_out, columns_out, table.source, table.lines, table.newline)


def write_table(table: Table, path: str | os.PathLike, *, line_ending: str = "\n") -> None:
    r"""Write a table atomically as CSV or NPY, chosen by the extension of ``path``.

    Float columns are written with the shortest text that reads back to the same float64
    (``repr``); text columns as they were read. An NPY output needs every column numeric.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "out.csv")
    >>> write_table(Table("csv", ["t", "x"], [["0.0"], np.array([0.1])], "in.csv"), path)
    >>> Path(path).read_text()
    't,x\n0.0,0.1\n'
    """
    if table_format(path) == "npy":
        columns = [
            column if isinstance(column, np.ndarray) else parse_numbers(table, i)
            for i, column in enumerate(table.columns)
        ]
        array = np.column_stack(columns) if columns else np.zeros((0, 0))
        with atomic_output(path, "wb") as file:
            np.save(file, array.reshape(table.n_frames, len(columns)), allow_pickle=False)
        return
    text = [[repr(float(v)) for v in c] if isinstance(c, np.ndarray) else c for c in table.columns]
    with atomic_output(path, "w", newline="") as file:
        writer = csv.writer(file, lineterminator=line_ending)
        writer.writerow(table.names)
        writer.writerows(zip(*text, strict=True))
