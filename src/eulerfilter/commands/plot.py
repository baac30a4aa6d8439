"""``eulerfilter plot``: one joint's rotation curves before and after repair, as a PNG.

``eulerfilter plot IN --joint NAME [-o PNG]``

The repair is computed on the fly with the same code as ``eulerfilter fix`` (nothing is
written but the picture). Left panel: the curves as in the file; right panel: repaired. The
frames whose values change are marked in red along the bottom, frames whose middle angle is
near gimbal lock are shaded grey. The default PNG is ``<IN stem>-<NAME>.png`` in the current
folder. Needs matplotlib (``pip install 'eulerfilter[plot]'``).

Exit codes: 0 success; 1 matplotlib missing, or IN cannot be read or has no such joint (the
message lists the joints); 2 usage error (a missing argument, an output name not ending in
``.png``).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from ..tables import describe_error
from .fix import usage_error

PROG = "eulerfilter plot"


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        "plot",
        help="draw a joint's rotation curves before and after repair (PNG)",
        description=(
            "Draw one joint's rotation curves before and after the repair that 'eulerfilter "
            "fix' would make, with the changed frames marked and the frames near gimbal lock "
            "shaded. Needs matplotlib: pip install 'eulerfilter[plot]'."
        ),
        epilog="example: eulerfilter plot walk.bvh --joint LeftArm -o leftarm.png",
    )
    parser.add_argument("input", metavar="IN", help="a BVH file")
    parser.add_argument("--joint", required=True, metavar="NAME", help="the joint to draw")
    parser.add_argument(
        "-o", "--output", metavar="PNG",
        help="the picture to write (default: <IN stem>-<NAME>.png in the current folder)",
    )
    parser.set_defaults(run=run)


def default_output(input_path: str, joint: str) -> str:
    """``<IN stem>-<joint>.png`` in the current folder, the joint name made file-safe.

    Examples
    --------
    >>> default_output("data/walk.bvh", "Left Arm")
    'walk-Left_Arm.png'
    """
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", joint).strip("._") or "joint"
    return f"{Path(input_path).stem}-{safe}.png"


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 1


def run(args) -> int:
    """Draw the picture; return the exit code (0, 1 processing failure, 2 usage error)."""
    output = args.output or default_output(args.input, args.joint)
    if Path(output).suffix.lower() != ".png":
        return usage_error("plot", f"-o: expected a file name ending in .png, got {output!r}")
    from .. import plot  # matplotlib itself is imported by load_matplotlib, on demand

    try:
        plot.load_matplotlib()
    except plot.MissingMatplotlibError as exc:
        return _error(str(exc))
    from ..bvh import BvhError, read_bvh, repair

    try:
        motion = read_bvh(args.input)
        joint = motion.joint(args.joint)
    except (OSError, BvhError) as exc:
        return _error(describe_error(exc))
    except KeyError as exc:
        return _error(f"{args.input}: {exc.args[0]}")
    if not joint.rotation_columns:
        return _error(f"{args.input}: joint {joint.name!r} has no rotation channels")
    result = repair(motion)
    curves = joint_curves(result, joint.index)
    title = f"{os.path.basename(args.input)}: joint {joint.name}, before and after eulerfilter"
    try:
        plot.plot_joints([curves], output, title=title, before_title="as in the file")
    except OSError as exc:
        return _error(describe_error(exc))
    changed = int(curves.changed.sum())
    locked = int(curves.near_lock.sum())
    print(
        f"wrote {output}: {joint.name} ({curves.order}), {changed} of {motion.frame_count} "
        f"frames changed, {locked} near gimbal lock"
    )
    return 0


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
        name=joint.name,
        order=joint.seq or rotation_axes(joint.channels),
        before=result.original.values[:, columns],
        after=result.motion.values[:, columns],
        labels=tuple(joint.channels[joint.columns.index(c)] for c in columns),
        near_lock=near_lock,
    )

