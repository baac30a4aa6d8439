"""``eulerfilter convert``: tables of rotations to continuous Euler curves or quaternions.

``eulerfilter convert IN OUT --from FORMAT --to FORMAT [--degrees] [--columns A,B,C[,D]]``

``FORMAT`` is ``quat`` (= ``quat:xyzw``, scalar last), ``quat:wxyz`` (scalar first) or
``euler:SEQ`` (``SEQ`` as everywhere in eulerfilter: lowercase = extrinsic, uppercase =
intrinsic, angles in sequence order). IN and OUT are ``.csv`` (with a header row) or ``.npy``
(2-D, frames x columns) files, in either combination. Columns that are not the rotation (a time
column, say) are passed through unchanged; how the rotation columns are found is described in
:mod:`eulerfilter.tables`.

Euler output is a continuous curve, ``unroll(quat_to_euler(q, seq), seq)``: no 360-degree
sawtooth, no 180-degree flip. Euler input in the same sequence is unrolled directly (so
frames that need no change keep their exact values); in another sequence it goes through
quaternions. Quaternion output is sign-continuous (``unflip_quat``).

Exit codes: 0 success, 1 the input cannot be read or converted (message with file and line),
2 usage error (unknown format or extension, wrong ``--columns`` count, OUT the same as IN).
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass

import numpy as np

from .. import euler_to_quat, quat_to_euler, tables, unflip_quat, unroll
from .._seq import parse_seq
from .fix import usage_error

PROG = "eulerfilter convert"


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


def convert_rotations(values, source: RotationFormat, target: RotationFormat, *, degrees=False):
    """Convert a curve of rotations (time on axis 0) between formats, continuously.

    Parameters
    ----------
    values : array_like, shape (frames, 3) or (frames, 4)
        Rotations in ``source`` layout: Euler angles in sequence order, or quaternion
        components in the format's order.
    source, target : RotationFormat
        Input and output layout (see :func:`parse_format`).
    degrees : bool, optional
        Euler angles (read and written) are in degrees.

    Returns
    -------
    ndarray, shape (frames, target.count)
        Euler output: ``unroll(quat_to_euler(q, seq), seq)``, each frame the triplet closest to
        the previous one (same-sequence Euler input is unrolled directly, so frame 0 and every
        frame that needs no change keep their values). Quaternion output: sign-continuous
        (``dot(q[t], q[t-1]) >= 0``), each quaternion otherwise as given or as converted.

    Examples
    --------
    >>> convert_rotations([[170, 0, 0], [-175, 0, 0]], parse_format("euler:xyz"),
    ...                   parse_format("euler:xyz"), degrees=True)
    array([[170.,   0.,   0.],
           [185.,   0.,   0.]])
    >>> convert_rotations([[0.1, 0.2, 0.4, 0.8], [-0.2, -0.1, -0.4, -0.8]], parse_format("quat"),
    ...                   parse_format("quat:wxyz"))
    array([[0.8, 0.1, 0.2, 0.4],
           [0.8, 0.2, 0.1, 0.4]])
    """
    values = np.asarray(values, dtype=np.float64)
    if source.kind == "euler" and target.kind == "euler" and source.order == target.order:
        return unroll(values, target.order, degrees=degrees)
    if source.kind == "euler":
        quat = euler_to_quat(values, source.order, degrees=degrees)
    else:
        quat = values if source.order == "xyzw" else np.roll(values, -1, axis=-1)
    if target.kind == "euler":
        return unroll(quat_to_euler(quat, target.order, degrees=degrees), target.order,
                      degrees=degrees)
    quat = unflip_quat(quat)
    return quat if target.order == "xyzw" else np.roll(quat, 1, axis=-1)


def _format_argument(text: str) -> RotationFormat:
    try:
        return parse_format(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        "convert",
        help="convert CSV/NPY tables of rotations to continuous Euler curves or quaternions",
        description=(
            "Convert a table of rotations (CSV with a header row, or NPY frames x columns) to "
            "continuous Euler curves in any sequence (no 360-degree sawtooth, no 180-degree "
            "flip) or to sign-continuous quaternions. Other columns are passed through. The "
            "rotation columns are the last 3 (Euler) or 4 (quaternion) columns unless --columns "
            "names them; headers that name axes or components (qw, rx, rot_z, Yrotation...) "
            "must agree with the declared order."
        ),
        epilog="example: eulerfilter convert poses.csv curves.csv --from quat --to euler:ZXY "
        "--degrees",
    )
    parser.add_argument("input", metavar="IN", help="input table (.csv or .npy)")
    parser.add_argument("output", metavar="OUT", help="output table (.csv or .npy)")
    parser.add_argument(
        "--from", dest="source", required=True, type=_format_argument, metavar="FORMAT",
        help="input layout: quat (= quat:xyzw, scalar last), quat:wxyz, or euler:SEQ "
        "(e.g. euler:ZXY; lowercase = extrinsic, uppercase = intrinsic; angles in sequence order)",
    )
    parser.add_argument(
        "--to", dest="target", required=True, type=_format_argument, metavar="FORMAT",
        help="output layout, as for --from",
    )
    parser.add_argument(
        "--degrees", action="store_true", help="Euler angles (read and written) are in degrees"
    )
    parser.add_argument(
        "--columns", metavar="A,B,C[,D]",
        help="the rotation columns in the --from component order: header names for a CSV, "
        "0-based indices for an NPY (default: the last 3 or 4 columns)",
    )
    parser.set_defaults(run=run)


def run(args) -> int:
    """Convert one table; return the exit code (0, 1 processing failure, 2 usage error)."""
    source, target = args.source, args.target
    try:
        tables.table_format(args.input)
        tables.table_format(args.output)
    except ValueError as exc:
        return usage_error("convert", str(exc))
    if args.degrees and "euler" not in (source.kind, target.kind):
        return usage_error(
            "convert", "--degrees applies to Euler angles, but neither --from nor --to is euler"
        )
    requested = None
    if args.columns is not None:
        requested = [name.strip() for name in args.columns.split(",")]
        if len(requested) != source.count:
            return usage_error(
                "convert",
                f"--columns: expected {source.count} columns for --from {source}, "
                f"got {len(requested)} ({args.columns})"
            )
    if _same_file(args.input, args.output):
        return usage_error("convert", f"OUT is the same file as IN ({args.input}); name another")
    try:
        table = tables.read_table(args.input)
        indices = tables.select_columns(table, source.count, source.order.lower(), requested)
        values = _rotation_values(table, indices, defaulted=requested is None)
        if source.kind == "quat":
            _check_nonzero(table, values)
        result = convert_rotations(values, source, target, degrees=args.degrees)
        names = (
            [table.names[i] for i in indices] if source == target else target.column_names()
        )
        output = tables.replace_columns(table, indices, names, result)
        line_ending = "\n" if table.lines is None else tables.csv_line_ending(args.input)
        tables.write_table(output, args.output, line_ending=line_ending)
    except (OSError, ValueError) as exc:
        print(f"{PROG}: error: {tables.describe_error(exc)}", file=sys.stderr)
        return 1
    unit = " (degrees)" if args.degrees else ""
    frames = f"{table.n_frames} frame" + ("" if table.n_frames == 1 else "s")
    print(f"{args.input} -> {args.output}: {frames}, {source} -> {target}{unit}")
    return 0


def _rotation_values(table: tables.Table, indices: list[int], *, defaulted: bool) -> np.ndarray:
    """Parse the rotation columns; when they were chosen by default, say how to choose."""
    try:
        return np.column_stack([tables.parse_numbers(table, i) for i in indices])
    except tables.TableError as exc:
        if not defaulted:
            raise
        raise tables.TableError(
            f"{exc} (the rotation columns default to the last {len(indices)}; "
            "name them with --columns)"
        ) from None


def _check_nonzero(table: tables.Table, quat: np.ndarray) -> None:
    """Raise TableError naming the line of the first all-zero quaternion."""
    zero = ~quat.any(axis=1)
    if zero.any():
        frame = int(np.argmax(zero))
        raise tables.TableError(
            f"{table.where(frame)}: expected a quaternion with norm > 0, got 0"
        )


def _same_file(first: str, second: str) -> bool:
    """Tell whether both names exist and are one file (links included)."""
    try:
        return os.path.samefile(first, second)
    except OSError:
        return False
