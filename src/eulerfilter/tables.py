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

Files are written atomically: to a temporary file in the target folder, then ``os.replace``.
"""

from __future__ import annotations

import csv
import io
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._atomic import atomic_output

#: File extensions understood as tables, and their format names.
FORMATS = {".csv": "csv", ".npy": "npy"}


class TableError(ValueError):
    """A table that cannot be read or used; the message names the file and the line or row."""


@dataclass
class Table:
    """A table of frames: named columns of equal length.

    Attributes
    ----------
    names : list of str
        One name per column: the CSV header, or ``"0"``, ``"1"``... for an NPY array.
    columns : list
        One entry per column: a float64 array for NPY columns, a list of the original cell
        texts for CSV columns.
    source : str
        The file name used in error messages.
    lines : list of int, optional
        For a CSV, the file line of each frame (for error messages); None for an NPY.
    """

    names: list[str]
    columns: list
    source: str
    lines: list[int] | None = None

    @property
    def n_frames(self) -> int:
        """Number of frames (rows without the header)."""
        return len(self.columns[0]) if self.columns else 0

    def where(self, frame: int) -> str:
        """Describe where ``frame`` is in the file, e.g. ``"data.csv: line 7"``.

        Examples
        --------
        >>> Table(["t"], [["0"]], "data.csv", lines=[2]).where(0)
        'data.csv: line 2'
        >>> Table(["0"], [np.zeros(3)], "data.npy").where(2)
        'data.npy: row 2'
        """
        if self.lines is not None:
            return f"{self.source}: line {self.lines[frame]}"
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
        For an empty CSV, a row with the wrong number of cells (with its line number), a
        delimiter other than comma, or an NPY array that is not 2-D numbers.
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "q.csv")
    >>> with open(path, "w") as f:
    ...     _ = f.write("time,qx,qy,qz,qw\n0.0,0,0,0,1\n")
    >>> table = read_table(path)
    >>> table.names, table.columns[0], table.lines
    (['time', 'qx', 'qy', 'qz', 'qw'], ['0.0'], [2])
    """
    if table_format(path) == "npy":
        return _read_npy(path)
    return _read_csv(path)


def _read_csv(path: str | os.PathLike) -> Table:
    source = str(path)
    with open(path, encoding="utf-8-sig", newline="") as file:
        text = file.read()
    reader = csv.reader(io.StringIO(text))
    header = None
    rows: list[list[str]] = []
    lines: list[int] = []
    for row in reader:
        if not any(cell.strip() for cell in row):
            continue  # blank lines carry no frame
        if header is None:
            header = [cell.strip() for cell in row]
            if len(header) == 1 and any(sep in header[0] for sep in ";\t"):
                raise TableError(
                    f"{source}: line {reader.line_num}: expected comma-separated values, "
                    f"got a header without commas: {header[0]!r}"
                )
            continue
        if len(row) != len(header):
            raise TableError(
                f"{source}: line {reader.line_num}: expected {len(header)} values "
                f"(one per header column), got {len(row)}"
            )
        rows.append(row)
        lines.append(reader.line_num)
    if header is None:
        raise TableError(f"{source}: expected a header row and data rows, got an empty file")
    columns = [[row[i] for row in rows] for i in range(len(header))]
    return Table(header, columns, source, lines)


def _read_npy(path: str | os.PathLike) -> Table:
    source = str(path)
    try:
        array = np.load(path, allow_pickle=False)
    except ValueError as exc:  # not an NPY file, or an object array
        raise TableError(f"{source}: cannot read as an NPY array ({exc})") from None
    if not isinstance(array, np.ndarray) or array.ndim != 2:
        shape = getattr(array, "shape", None)
        raise TableError(f"{source}: expected a 2-D array (frames x columns), got shape {shape}")
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise TableError(f"{source}: expected an array of real numbers, got dtype {array.dtype}")
    array = array.astype(np.float64)
    names = [str(i) for i in range(array.shape[1])]
    return Table(names, [array[:, i] for i in range(array.shape[1])], source)


def parse_numbers(table: Table, column: int) -> np.ndarray:
    """Return one column as finite float64 values, naming the line of the first bad cell.

    Examples
    --------
    >>> table = Table(["t", "x"], [["0", "1"], ["0.5", "oops"]], "a.csv", lines=[2, 3])
    >>> parse_numbers(table, 1)
    Traceback (most recent call last):
    ...
    eulerfilter.tables.TableError: a.csv: line 3: column 'x': expected a number, got 'oops'
    """
    cells = table.columns[column]
    name = table.names[column]
    if isinstance(cells, np.ndarray):
        values = cells
    else:
        values = np.empty(len(cells))
        for frame, cell in enumerate(cells):
            try:
                values[frame] = float(cell)
            except ValueError:
                raise TableError(
                    f"{table.where(frame)}: column {name!r}: expected a number, got {cell!r}"
                ) from None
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
    >>> table = Table(["time", "qx", "qy", "qz", "qw"], [[]] * 5, "a.csv", lines=[])
    >>> select_columns(table, 4, "xyzw", None)
    [1, 2, 3, 4]
    >>> select_columns(table, 4, "wxyz", ["qw", "qx", "qy", "qz"])
    [4, 1, 2, 3]
    >>> select_columns(table, 4, "wxyz", None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    eulerfilter.tables.TableError: a.csv: the rotation columns qx,qy,qz,qw are named in the ...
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
    if table.lines is not None and None not in letters and "".join(letters) != order:
        names = ",".join(table.names[i] for i in indices)
        raise TableError(
            f"{table.source}: the rotation columns {names} are named in the order "
            f"{''.join(letters)}, but the format reads them as {order}; fix --from/--to or "
            f"name them with --columns in {order} order"
        )
    return indices


def _find_column(table: Table, name: str) -> int:
    if table.lines is None:  # NPY columns are addressed by index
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
    >>> table = Table(["t", "a", "b"], [["0"], ["1"], ["2"]], "x.csv", lines=[2])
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
    return Table(names_out, columns_out, table.source, table.lines)


def write_table(table: Table, path: str | os.PathLike, *, line_ending: str = "\n") -> None:
    r"""Write a table atomically as CSV or NPY, chosen by the extension of ``path``.

    Float columns are written with the shortest text that reads back to the same float64
    (``repr``); text columns as they were read. An NPY output needs every column numeric.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "out.csv")
    >>> write_table(Table(["t", "x"], [["0.0"], np.array([0.1])], "in.csv"), path)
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


def csv_line_ending(path: str | os.PathLike) -> str:
    r"""Return the line ending of a text file's first line (``"\r\n"`` or ``"\n"``).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "a.csv")
    >>> with open(path, "wb") as f:
    ...     _ = f.write(b"t,x\r\n0,1\r\n")
    >>> csv_line_ending(path)
    '\r\n'
    """
    with open(path, "rb") as file:
        first = file.readline()
    return "\r\n" if first.endswith(b"\r\n") else "\n"


def describe_error(exc: Exception) -> str:
    """One line for an error message: an OSError as ``file: reason``, anything else as is.

    Examples
    --------
    >>> describe_error(FileNotFoundError(2, "No such file or directory", "a.csv"))
    'a.csv: No such file or directory'
    >>> describe_error(TableError("a.csv: line 3: bad"))
    'a.csv: line 3: bad'
    """
    if isinstance(exc, OSError) and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror or exc}"
    return str(exc)
