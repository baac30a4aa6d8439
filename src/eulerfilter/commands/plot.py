r"""``eulerfilter plot``: one joint's rotation curves before and after repair, as a picture.

``eulerfilter plot IN --joint NAME [-o FILE]``

The repair is computed on the fly with the same code as ``eulerfilter fix`` (nothing is
written but the picture). Left panel: the curves as in the file, with the frames fix will
change; right panel: repaired; both on one y-range. Curves take their axis colour (X red,
Y green, Z blue), changed frames are marked in dark grey along the bottom, frames whose middle
angle is near gimbal lock are shaded. The default picture is ``<IN stem>-<NAME>.png`` in the
current folder; ``-o`` may name any format matplotlib writes (``.png``, ``.svg``, ``.pdf``...)
and missing folders are created. Needs matplotlib (``pip install 'eulerfilter[plot]'``).

A joint name with bytes that are not UTF-8 is shown with ``\xNN`` escapes; ``--joint``
takes that form or the raw bytes. Exit codes: 0 success; 1 matplotlib missing, or IN cannot
be read or has no such joint (the message suggests the nearest name); 2 usage error.
"""

from __future__ import annotations

import difflib
import os
import re
from pathlib import Path

from .._atomic import folders_for
from ._common import ExitCode, describe_error, fail, plain, printable, usage_error

COMMAND = "plot"


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        "plot",
        help="draw a joint's rotation curves before and after repair (PNG, SVG, PDF...)",
        description=plain(__doc__.split("\n\n", 2)[2]),
        epilog="example: eulerfilter plot walk.bvh --joint LeftArm -o leftarm.png",
    )
    parser.add_argument("input", metavar="IN", help="a BVH file")
    parser.add_argument("--joint", required=True, metavar="NAME", help="the joint to draw")
    parser.add_argument(
        "-o", "--output", metavar="FILE",
        help="the picture to write, any format matplotlib writes (default: <IN stem>-<NAME>.png "
        "in the current folder)",
    )
    parser.set_defaults(run=run, parser=parser)


def default_output(input_path: str, joint: str) -> str:
    """``<IN stem>-<joint>.png`` in the current folder, the joint name made file-safe.

    Examples
    --------
    >>> default_output("data/walk.bvh", "Left Arm")
    'walk-Left_Arm.png'
    """
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", printable(joint)).strip("._") or "joint"
    return f"{Path(input_path).stem}-{safe}.png"


def find_joint(motion, name: str):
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
    shown = {printable(joint.name): joint for joint in motion.joints}
    close = difflib.get_close_matches(name, list(shown), n=3, cutoff=0.5)
    close += [n for n in shown if n.lower() == name.lower() and n not in close]
    if close:
        hint = "did you mean " + " or ".join(repr(n) for n in close[:3]) + "?"
    else:
        names = list(shown)
        hint = "joints: " + ", ".join(names[:40]) + (" ..." if len(names) > 40 else "")
    raise KeyError(f"no joint named {printable(name)!r}; {hint}")


def run(args) -> int:
    """Draw the picture; return the exit code (0, 1 processing failure, 2 usage error)."""
    from .. import plot  # matplotlib itself is imported by load_matplotlib, on demand
    from ..bvh import read_bvh, repair

    output = args.output or default_output(args.input, args.joint)
    try:
        formats = plot.supported_formats()
    except plot.MissingMatplotlibError as exc:
        return fail(COMMAND, str(exc))
    if output.endswith(("/", os.sep)) or os.path.isdir(output):
        return usage_error(COMMAND, f"-o: {output} is a folder; name the picture file")
    if Path(output).suffix.lower().lstrip(".") not in formats:
        return usage_error(
            COMMAND,
            f"-o: expected a file name ending in a picture format matplotlib writes "
            f"(.{', .'.join(formats)}), got {output!r}",
        )
    try:
        motion = read_bvh(args.input)
        joint = find_joint(motion, args.joint)
    except KeyError as exc:
        return fail(COMMAND, f"{args.input}: {exc.args[0]}")
    except (OSError, ValueError) as exc:
        return fail(COMMAND, describe_error(exc, args.input))
    name = printable(joint.name)
    if not joint.rotation_columns:
        return fail(COMMAND, f"{args.input}: joint {name!r} has no rotation channels")
    curves = joint_curves(repair(motion), joint.index)
    title = (f"{printable(os.path.basename(args.input))}: joint {name}, before and after "
             "eulerfilter")
    try:
        with folders_for(output):  # (removed again if the picture cannot be written)
            plot.plot_joints([curves], output, title=title, before_title="as in the file")
    except OSError as exc:
        return fail(COMMAND, describe_error(exc, output))
    changed = int(curves.changed.sum())
    locked = int(curves.near_lock.sum())
    print(
        f"wrote {printable(output)}: {name} ({curves.order}), {changed} of "
        f"{motion.frame_count} frames changed, {locked} near gimbal lock"
    )
    return ExitCode.OK


def joint_curves(result, index: int):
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
    import numpy as np

    from ..bvh.channels import rotation_axes
    from ..plot import JointCurves

    joint = result.original.joints[index]
    columns = list(joint.rotation_columns)
    near_lock = np.zeros(result.original.frame_count, dtype=bool)
    near_lock[list(result.joints[index].near_lock_frames)] = True
    return JointCurves(
        name=printable(joint.name),
        order=joint.seq or rotation_axes(joint.channels),
        before=result.original.values[:, columns],
        after=result.motion.values[:, columns],
        labels=tuple(joint.channels[joint.columns.index(c)] for c in columns),
        near_lock=near_lock,
    )

