"""``eulerfilter convert``: tables of rotations to continuous Euler curves or quaternions.

``eulerfilter convert IN OUT --from FORMAT --to FORMAT [--degrees] [--columns A,B,C[,D]]``

``FORMAT`` is ``quat`` (= ``quat:xyzw``, scalar last), ``quat:wxyz`` (scalar first) or
``euler:SEQ`` (``SEQ`` and the angle order as everywhere in eulerfilter; see Conventions).
IN and OUT are ``.csv`` (with a header row) or ``.npy`` (2-D, frames x columns) files, in
either combination. Columns that are not the rotation (a time column, say) are passed through
unchanged; how the rotation columns are found, and what a hostile table gets, is described in
:mod:`eulerfilter.commands.tables`.

Euler output is a continuous curve, ``unroll(quat_to_euler(q, seq), seq)``: no 360-degree
sawtooth, no 180-degree flip. Euler input in the same sequence is unrolled directly (so
frames that need no change keep their exact values); in another sequence it goes through
quaternions. Quaternion output is sign-continuous (``unflip_quat``).

Exit codes: 0 success, 1 the input cannot be read or converted (message with file and line),
2 usage error (unknown format or extension, wrong ``--columns`` count, OUT the same as IN or
a folder).
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

import numpy as np

from .. import euler_to_quat, quat_to_euler, unflip_quat, unroll
from ..checks import MAX_ANGLE
from . import SUMMARIES, tables
from ._common import ExitCode, describe_error, fail, plural, rotation_format, usage_error
from .tables import RotationFormat

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ._common import Subparsers

COMMAND = "convert"


def convert_rotations(values: ArrayLike, source: RotationFormat, target: RotationFormat, *,
                      degrees: bool = False) -> np.ndarray:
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
    >>> from eulerfilter.commands.tables import parse_format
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


def add_parser(subparsers: Subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        COMMAND,
        help=SUMMARIES[COMMAND],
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
        "--from", dest="source", required=True, type=rotation_format, metavar="FORMAT",
        help="input layout: quat (= quat:xyzw, scalar last), quat:wxyz, or euler:SEQ "
        "(e.g. euler:ZXY; lowercase = extrinsic, uppercase = intrinsic; angles in sequence order)",
    )
    parser.add_argument(
        "--to", dest="target", required=True, type=rotation_format, metavar="FORMAT",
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


def run(args: argparse.Namespace) -> int:
    """Convert one table; return the exit code (0, 1 processing failure, 2 usage error)."""
    source, target = args.source, args.target
    try:
        tables.table_format(args.input)
        tables.table_format(args.output)
    except ValueError as exc:
        return usage_error(COMMAND, str(exc))
    if args.degrees and "euler" not in (source.kind, target.kind):
        return usage_error(
            COMMAND, "--degrees applies to Euler angles, but neither --from nor --to is euler"
        )
    requested = None
    if args.columns is not None:
        requested = [name.strip() for name in args.columns.split(",")]
        if len(requested) != source.count:
            return usage_error(
                COMMAND,
                f"--columns: expected {source.count} columns for --from {source}, "
                f"got {len(requested)} ({args.columns})"
            )
    if _same_file(args.input, args.output):
        return usage_error(COMMAND, f"OUT is the same file as IN ({args.input}); name another")
    if os.path.isdir(args.output):
        return usage_error(COMMAND, f"OUT is a folder ({args.output}); name a .csv or .npy file")
    try:
        table = tables.read_table(args.input)
        indices = tables.select_columns(table, source.count, source.order.lower(), requested)
        values = _rotation_values(table, indices, defaulted=requested is None)
        if source.kind == "quat":
            _check_nonzero(table, values)
        else:
            _check_angle_range(table, indices, values)
        try:
            result = convert_rotations(values, source, target, degrees=args.degrees)
        except ValueError as exc:  # the library's message names the row as an index
            raise tables.TableError(f"{args.input}: {exc}") from None
        names = (
            [table.names[i] for i in indices] if source == target else target.column_names()
        )
        output = tables.replace_columns(table, indices, names, result)
        line_ending = table.newline if table.format == "csv" else "\n"
        tables.write_table(output, args.output, line_ending=line_ending)
    except (OSError, ValueError) as exc:
        return fail(COMMAND, describe_error(exc, args.input))
    except MemoryError:
        return fail(COMMAND, f"{args.input}: not enough memory to convert this table")
    unit = " (degrees)" if args.degrees else ""
    print(f"{args.input} -> {args.output}: {plural(table.n_frames, 'frame')}, "
          f"{source} -> {target}{unit}")
    return ExitCode.OK


def _check_angle_range(table: tables.Table, indices: list[int], angles: np.ndarray) -> None:
    """Raise TableError naming the line of the first angle beyond the library's bound."""
    bad = np.abs(angles) > MAX_ANGLE
    if bad.any():
        frame, k = (int(i) for i in np.argwhere(bad)[0])
        raise tables.TableError(
            f"{table.where(frame)}: column {table.names[indices[k]]!r}: expected an angle "
            f"within +-{MAX_ANGLE:g}, got {angles[frame, k]:g}"
        )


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
