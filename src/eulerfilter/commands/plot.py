r"""``eulerfilter plot``: rotation curves before and after repair, as a picture.

``eulerfilter plot IN [--joint NAME]... [-o FILE] [--limits FILE] [--range LOW:HIGH] ...``

IN is a BVH or USD file (``.usd``, ``.usda``, ``.usdc``), recognised as ``fix`` recognises
it. The repair is computed on the fly with the same code and the same options as
``eulerfilter fix`` (``--threshold``, ``--lock-margin``, ``--limits``, ``--range``,
``--follow-references``); nothing is written but the picture. One row per joint (BVH) or
rotate op (USD): left panel the curves as in the file, with the frames fix will change;
right panel repaired; both on one y-range. Curves take their axis colour (X red, Y green,
Z blue), changed frames are marked in dark grey along the bottom, frames whose middle angle
is near gimbal lock are shaded; USD curves are drawn against their time codes.

``--joint`` (repeatable) takes a joint name, a USD prim name (``Arm``), prim path
(``/Rig/Arm``) or attribute path (``/Rig/Arm.xformOp:rotateZXY``), or an fnmatch glob of
any of them (``'*Arm*'``). Without ``--joint``, the picture shows the few curves the repair
changes most. The default picture is ``<IN stem>-<NAME>.png`` for one ``--joint``, else
``<IN stem>-rotations.png``, in the current folder; ``-o`` may name any format matplotlib
writes (``.png``, ``.svg``, ``.pdf``...) and missing folders are created. Needs matplotlib
(``pip install 'eulerfilter[plot]'``). ``fix`` applies ``--limits`` and ``--range`` to BVH
joints only; on a USD file they are ignored here too, with a warning.

A joint name with bytes that are not UTF-8 is shown with ``\xNN`` escapes; ``--joint``
takes that form or the raw bytes. Exit codes: 0 success; 1 matplotlib missing, or IN cannot
be read or has no such joint (the message suggests the nearest names) or nothing to draw;
2 usage error.
"""

from __future__ import annotations

import argparse
import difflib
import fnmatch
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from ..fileio import folders_for
from . import SUMMARIES
from ._common import (
    LOCK_MARGIN_DEG,
    REAL_JUMP_DEG,
    ExitCode,
    describe_error,
    fail,
    lock_margin,
    plain,
    positive_degrees,
    print_warning,
    printable,
    usage_error,
)
from .files import FileTask, failure, file_format, read_and_repair, same_file, usd_encoding
from .limits import LimitsFileError, add_limit_options, limits_from_args
from .orders import add_reorder_option, reorder_from_args

if TYPE_CHECKING:
    from ..bvh import Joint, Motion, RepairResult
    from ..plot import JointCurves
    from ..usd import RotationCurve
    from ._common import Subparsers
    from .limits import Limits

COMMAND = "plot"
#: Rows drawn when no ``--joint`` is named: the curves the repair changes most.
DEFAULT_ROWS = 4
#: At most this many rows in one picture (a glob may match a whole skeleton).
MAX_ROWS = 12


def add_parser(subparsers: Subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        COMMAND,
        help=SUMMARIES[COMMAND],
        description=plain(__doc__.split("\n\n", 2)[2]),
        epilog="examples: eulerfilter plot walk.bvh --joint LeftArm -o leftarm.png; "
        "eulerfilter plot shot.usda -o shot.png",
    )
    parser.add_argument("input", metavar="IN", help="a BVH or USD file")
    parser.add_argument(
        "--joint", action="append", metavar="NAME",
        help="a joint to draw: name, USD prim or attribute path, or glob (repeatable; "
        f"default: the {DEFAULT_ROWS} the repair changes most)",
    )
    parser.add_argument(
        "-o", "--output", metavar="FILE",
        help="the picture to write, any format matplotlib writes (default, in the current "
        "folder: <IN stem>-<NAME>.png for one --joint, else <IN stem>-rotations.png)",
    )
    parser.add_argument(
        "--threshold", type=positive_degrees, default=REAL_JUMP_DEG, metavar="DEG",
        help=f"as for fix: one-frame rotation change that is a real jump (default "
        f"{REAL_JUMP_DEG:g})",
    )
    parser.add_argument(
        "--lock-margin", type=lock_margin, default=LOCK_MARGIN_DEG, metavar="DEG",
        help=f"middle angle this close to +-90 is shaded as near lock (default "
        f"{LOCK_MARGIN_DEG:g})",
    )
    parser.add_argument(
        "--follow-references", action="store_true",
        help="USD files: also the curves of the sublayers, references and payloads they bring in",
    )
    add_limit_options(parser)  # --limits FILE, --range LOW:HIGH, as fix takes them
    add_reorder_option(parser)  # --reorder auto|JOINT=ORDER, as fix takes it
    parser.set_defaults(run=run, parser=parser)


def default_output(input_path: str, joints: Sequence[str] | None = None) -> str:
    """``<IN stem>-<joint>.png`` for one ``--joint``, else ``<IN stem>-rotations.png``.

    The joint name (or pattern, or attribute path) is made file-safe.

    Examples
    --------
    >>> default_output("data/walk.bvh", ["Left Arm"])
    'walk-Left_Arm.png'
    >>> default_output("shot.usda", ["/Rig/Arm.xformOp:rotateZXY"])
    'shot-Rig_Arm.xformOp_rotateZXY.png'
    >>> default_output("shot.usda")
    'shot-rotations.png'
    """
    if joints and len(joints) == 1:
        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", printable(joints[0])).strip("._") or "joint"
    else:
        safe = "rotations"
    return f"{Path(input_path).stem}-{safe}.png"


def _nearest_hint(name: str, shown: list[str], kind: str) -> str:
    close = difflib.get_close_matches(name, shown, n=3, cutoff=0.5)
    close += [n for n in shown if n.lower() == name.lower() and n not in close]
    if close:
        return "did you mean " + " or ".join(repr(n) for n in close[:3]) + "?"
    return f"{kind}: " + ", ".join(shown[:40]) + (" ..." if len(shown) > 40 else "")


def find_joint(motion: Motion, name: str) -> Joint:
    r"""Return the joint called ``name`` (raw or as :func:`printable` shows it).

    Raises
    ------
    KeyError
        With the nearest names, or every name of a small skeleton.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh
    >>> motion = parse_bvh(b"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n"
    ...                    b" JOINT \xc9paule\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n"
    ...                    b"  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
    ...                    b"MOTION\nFrames: 1\nFrame Time: 1\n0 0\n")
    >>> find_joint(motion, "\\xc9paule").index
    1
    >>> find_joint(motion, "hips")
    Traceback (most recent call last):
    ...
    KeyError: "no joint named 'hips'; did you mean 'Hips'?"
    """
    for joint in motion.joints:
        if name in (joint.name, printable(joint.name)):
            return joint
    shown = [printable(joint.name) for joint in motion.joints]
    raise KeyError(f"no joint named {printable(name)!r}; {_nearest_hint(name, shown, 'joints')}")


def select_joints(motion: Motion, patterns: Iterable[str]) -> list[Joint]:
    r"""Return the joints ``patterns`` name (each a name or an fnmatch glob), in file order.

    A pattern that is a joint's name (raw or as :func:`printable` shows it) names that joint;
    otherwise it is a case-sensitive glob.

    Raises
    ------
    KeyError
        For a pattern that names no joint, with the nearest names.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n"
    ...                    " JOINT LeftArm\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n"
    ...                    " }\n JOINT RightArm\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Zrotation\n"
    ...                    " }\n}\nMOTION\nFrames: 1\nFrame Time: 1\n0 0 0\n")
    >>> [joint.name for joint in select_joints(motion, ["*Arm"])]
    ['LeftArm', 'RightArm']
    >>> select_joints(motion, ["Leftarm"])
    Traceback (most recent call last):
    ...
    KeyError: "no joint named 'Leftarm'; did you mean 'LeftArm'?"
    """
    chosen: dict[int, Joint] = {}
    for pattern in patterns:
        exact = [j for j in motion.joints if pattern in (j.name, printable(j.name))]
        found = exact or [j for j in motion.joints
                          if fnmatch.fnmatchcase(printable(j.name), pattern)]
        if not found:
            find_joint(motion, pattern)  # raises, with the nearest names
        chosen.update((joint.index, joint) for joint in found)
    return [chosen[index] for index in sorted(chosen)]


def _usd_names(curve: RotationCurve) -> tuple[str, ...]:
    """Return what ``--joint`` may call a USD curve: attribute path, prim path, prim name."""
    prim = curve.attribute.rsplit(".", 1)[0]
    return curve.attribute, prim, prim.rsplit("/", 1)[-1]


def select_usd_curves(curves: Sequence[RotationCurve],
                      patterns: Iterable[str]) -> list[RotationCurve]:
    r"""Return the USD curves ``patterns`` name, in file order.

    Each pattern is an attribute path (``/Rig/Arm.xformOp:rotateZXY``), a prim path
    (``/Rig/Arm``: all its rotate ops), a prim name (``Arm``) or an fnmatch glob of any of
    them (case-sensitive).

    Parameters
    ----------
    curves : sequence of eulerfilter.usd.RotationCurve
        From :func:`eulerfilter.usd.rotation_curves`.
    patterns : sequence of str

    Raises
    ------
    KeyError
        For a pattern that names no curve, with the nearest names.

    Examples
    --------
    >>> from types import SimpleNamespace as Curve
    >>> curves = [Curve(attribute="/Rig/Arm.xformOp:rotateZXY"),
    ...           Curve(attribute="/Rig/Arm.xformOp:rotateX"),
    ...           Curve(attribute="/Rig/Leg.xformOp:rotateXYZ")]
    >>> [c.attribute for c in select_usd_curves(curves, ["Leg", "*rotateX"])]
    ['/Rig/Arm.xformOp:rotateX', '/Rig/Leg.xformOp:rotateXYZ']
    >>> select_usd_curves(curves, ["Arn"])
    Traceback (most recent call last):
    ...
    KeyError: "no rotate op of a prim named 'Arn'; did you mean 'Arm'?"
    """
    chosen = set()
    for pattern in patterns:
        found = {i for i, curve in enumerate(curves) if pattern in _usd_names(curve)}
        found = found or {i for i, curve in enumerate(curves)
                          if any(fnmatch.fnmatchcase(n, pattern) for n in _usd_names(curve))}
        if not found:
            shown = list(dict.fromkeys(n for c in curves for n in reversed(_usd_names(c))))
            hint = _nearest_hint(pattern, shown, "prims and attributes")
            raise KeyError(f"no rotate op of a prim named {printable(pattern)!r}; {hint}")
        chosen |= found
    return [curves[i] for i in sorted(chosen)]


def most_changed(rows: Iterable[JointCurves], count: int = DEFAULT_ROWS) -> list[JointCurves]:
    """Return the ``count`` curves the repair changes most, in file order.

    Most changed frames first, then the largest change of a value; ties keep file order
    (so with nothing to repair, the first curves of the file).

    Parameters
    ----------
    rows : sequence of eulerfilter.plot.JointCurves

    Examples
    --------
    >>> from eulerfilter.plot import JointCurves
    >>> calm = JointCurves("Calm", "Z", np.zeros((3, 1)), np.zeros((3, 1)))
    >>> wrap = JointCurves("Wrap", "Z", np.array([[170.0], [-175.0], [-170.0]]),
    ...                    np.array([[170.0], [185.0], [190.0]]))
    >>> [c.name for c in most_changed([calm, wrap], 1)], len(most_changed([calm, wrap]))
    (['Wrap'], 2)
    """
    def weight(item: tuple[int, JointCurves]) -> tuple[int, float, int]:
        index, curves = item
        change = np.abs(np.asarray(curves.after) - np.asarray(curves.before))
        return (-int(curves.changed.sum()), -float(change.max(initial=0.0)), index)

    best = sorted(enumerate(rows), key=weight)[:count]
    return [curves for _, curves in sorted(best, key=lambda item: item[0])]


def usd_joint_curves(curve: RotationCurve, name: str | None = None) -> JointCurves:
    """Turn a USD rotate op's curve into the row that draws it, against its time codes.

    ``curve`` is a :class:`eulerfilter.usd.RotationCurve` (angles in sequence order); the row
    is a :class:`~eulerfilter.plot.JointCurves` named ``name`` (default: the attribute path).

    Examples
    --------
    >>> from eulerfilter.usd import RotationCurve
    >>> curve = RotationCurve("a.usda", "/Arm.xformOp:rotateZXY", "rotateZXY", "zxy",
    ...                       np.array([0.0, 2.0]), np.zeros((2, 3)), np.zeros((2, 3)),
    ...                       np.zeros(2, bool))
    >>> row = usd_joint_curves(curve)
    >>> row.name, row.order, row.curve_labels(), row.positions().tolist(), row.time_label
    ('/Arm.xformOp:rotateZXY', 'zxy', ('Z (1st)', 'X (2nd)', 'Y (3rd)'), [0.0, 2.0], 'time code')
    """
    from ..plot import JointCurves

    return JointCurves(name=name or curve.attribute, order=curve.seq, before=curve.before,
                       after=curve.after, near_lock=curve.near_lock, times=curve.times,
                       time_label="time code")


def _check_output(output: str) -> str | None:
    """Return a usage-error message for ``-o``, or None (MissingMatplotlibError: no matplotlib)."""
    from .. import plot

    formats = plot.supported_formats()
    if output.endswith(("/", os.sep)) or os.path.isdir(output):
        return f"-o: {output} is a folder; name the picture file"
    if Path(output).suffix.lower().lstrip(".") not in formats:
        return (f"-o: expected a file name ending in a picture format matplotlib writes "
                f"(.{', .'.join(formats)}), got {output!r}")
    return None


def run(args: argparse.Namespace) -> int:
    """Draw the picture; return the exit code (0, 1 processing failure, 2 usage error)."""
    from .. import plot  # matplotlib itself is imported by load_matplotlib, on demand

    output = args.output or default_output(args.input, args.joint)
    try:
        problem = _check_output(output)
    except plot.MissingMatplotlibError as exc:
        return fail(COMMAND, str(exc))
    if problem:
        return usage_error(COMMAND, problem)
    try:
        limits = limits_from_args(args)
    except LimitsFileError as error:
        return usage_error(COMMAND, str(error))
    try:
        kind = file_format(args.input)
    except OSError as exc:
        return fail(COMMAND, describe_error(exc, args.input))
    if kind == "bvh":
        found = _bvh_rows(args, limits)
        unit = "frames"
    else:
        if limits is not None:
            print_warning(COMMAND, f"{args.input}: --limits and --range apply to BVH joints; "
                          "fix does not apply them to USD files, so neither does this picture")
        found = _usd_rows(args, kind)
        unit = "samples"
    if isinstance(found, int):
        return found
    rows, total = found
    if len(rows) > MAX_ROWS:
        print_warning(COMMAND, f"{args.input}: {len(rows)} curves match; drawing the "
                      f"{MAX_ROWS} the repair changes most")
        rows = most_changed(rows, MAX_ROWS)
    title = f"{printable(os.path.basename(args.input))}: before and after eulerfilter"
    if len(rows) == 1:
        title = (f"{printable(os.path.basename(args.input))}: "
                 f"{'joint ' if kind == 'bvh' else ''}{rows[0].name}, before and after "
                 "eulerfilter")
    try:
        with folders_for(output):  # (removed again if the picture cannot be written)
            plot.plot_joints(rows, output, title=title, before_title="as in the file")
    except OSError as exc:
        return fail(COMMAND, describe_error(exc, output))
    lines = [f"{row.name} ({row.order}), {int(row.changed.sum())} of {len(row.after)} {unit} "
             f"changed, {int(np.count_nonzero(cast(np.ndarray, row.near_lock)))} near gimbal lock"
             for row in rows]  # (the rows here have their near-lock frames)
    if len(rows) == 1:
        print(f"wrote {printable(output)}: {lines[0]}")
    else:
        shown = f"{len(rows)} of {total}" if total > len(rows) else str(len(rows))
        print(f"wrote {printable(output)}: {shown} curves")
        for line in lines:
            print(f"  {line}")
    return ExitCode.OK


def _bvh_rows(args: argparse.Namespace,
              limits: Limits | None) -> tuple[list[JointCurves], int] | int:
    """``(rows, curves in the file)`` of a BVH file, or an exit code (the error printed)."""
    task = FileTask(args.input, threshold=args.threshold, lock_margin=args.lock_margin,
                    limits=limits, reorder=reorder_from_args(args))
    try:
        motion, result, notes = read_and_repair(task)
        for kind, pattern in notes:
            what = "limits entry" if kind == "limits" else "--reorder"
            print_warning(COMMAND, f"{args.input}: {what} {printable(pattern)!r} matches no "
                          "joint")
        joints = None if not args.joint else select_joints(motion, args.joint)
    except KeyError as exc:
        return fail(COMMAND, f"{args.input}: {exc.args[0]}")
    except (OSError, ValueError) as exc:
        return fail(COMMAND, describe_error(exc, args.input))
    if joints is None:
        candidates = [joint for joint in motion.joints if joint.rotation_columns]
    else:
        candidates = [joint for joint in joints if joint.rotation_columns]
        if not candidates:
            names = " ".join(repr(printable(joint.name)) for joint in joints)
            has = "has" if len(joints) == 1 else "have"
            return fail(COMMAND, f"{args.input}: joint {names} {has} no rotation channels")
    if not candidates:
        return fail(COMMAND, f"{args.input}: no joint has rotation channels: nothing to plot")
    rows = [joint_curves(result, joint.index) for joint in candidates]
    return (rows if args.joint else most_changed(rows)), len(rows)


def _usd_rows(args: argparse.Namespace, kind: str) -> tuple[list[JointCurves], int] | int:
    """``(rows, curves in the file)`` of a USD file, or an exit code (the error printed)."""
    try:
        from .. import usd
    except ImportError as error:  # usd-core missing: the message has the pip command
        return fail(COMMAND, f"{args.input}: {error}")
    try:
        curves = usd.rotation_curves(args.input, follow_references=args.follow_references,
                                     threshold=args.threshold, lock_margin=args.lock_margin,
                                     encoding=usd_encoding(kind))
    except usd.UsdRepairError as error:  # it names the layer, attribute and time code
        message = str(error)
        return fail(COMMAND, message if message.startswith(args.input)
                    else f"{args.input}: {message}")
    except Exception as error:  # noqa: BLE001 - one line, as fix and check say it
        return fail(COMMAND, failure(FileTask(args.input), error).message)
    if not curves:
        report = usd.check_file(args.input, follow_references=args.follow_references,
                                encoding=usd_encoding(kind))  # read once already: no error
        if any(op.op_type == "rotations" for op in report.ops):
            hint = ("; its rotations are UsdSkel quaternions, which plot does not draw (check "
                    "and fix repair them)")
        elif not args.follow_references:
            hint = "; pass --follow-references to look in the layers it brings in"
        else:
            hint = ""
        return fail(COMMAND, f"{args.input}: no time-sampled rotate op (xformOp:rotate*) to "
                    f"plot{hint}")
    try:
        chosen = select_usd_curves(curves, args.joint) if args.joint else list(curves)
    except KeyError as exc:
        return fail(COMMAND, f"{args.input}: {exc.args[0]}")
    # A curve of a layer the file brings in is named with that layer's file name.
    rows = [usd_joint_curves(curve, None if same_file(curve.layer, args.input) else
                             f"{os.path.basename(curve.layer)} {curve.attribute}")
            for curve in chosen]
    return (rows if args.joint else most_changed(rows)), len(curves)


def joint_curves(result: RepairResult, index: int) -> JointCurves:
    r"""Collect the :class:`~eulerfilter.plot.JointCurves` of one joint of a repair result.

    Parameters
    ----------
    result : eulerfilter.bvh.RepairResult
        From :func:`eulerfilter.bvh.repair`.
    index : int
        The joint's index in ``result.original.joints``.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 0 0\n-170 0 0\n")
    >>> curves = joint_curves(repair(motion), 0)
    >>> curves.order, curves.labels, curves.after[:, 0]
    ('ZXY', ('Zrotation', 'Xrotation', 'Yrotation'), array([170., 190.]))
    """
    from ..bvh.channels import rotation_axes
    from ..plot import JointCurves

    joint = result.original.joints[index]
    columns = list(joint.rotation_columns)
    near_lock = np.zeros(result.original.frame_count, dtype=bool)
    near_lock[list(result.joints[index].near_lock_frames)] = True
    before = result.original.values[:, columns]
    name = printable(joint.name)
    old = result.joints[index].reordered_from
    if old is not None and result.source is not None:
        # --reorder: each axis's channel as in the file, against the same axis after.
        source = list(result.source.joints[index].rotation_columns)
        seq = cast(str, joint.seq)  # a reordered joint has three rotation channels
        before = result.source.values[:, [source[old.index(axis)] for axis in seq]]
        name = f"{name} (was {old})"
    return JointCurves(
        name=name,
        order=joint.seq or rotation_axes(joint.channels),
        before=before,
        after=result.motion.values[:, columns],
        labels=tuple(joint.channels[joint.columns.index(c)] for c in columns),
        near_lock=near_lock,
    )
