"""``eulerfilter demo``: make a motion full of flips, repair it, report and draw before/after.

``eulerfilter demo [--out DIR]``

Everything is made in code (:mod:`eulerfilter.demo_motion`: four joints in four rotation
orders, converted frame by frame the naive way), so it needs no data and no network and runs in
about a second. It writes ``DIR/naive.bvh``, repairs it the way ``eulerfilter fix`` does into
``DIR/repaired.bvh``, prints the ``check`` report of both and draws ``DIR/demo.png``. The
default DIR is ``./eulerfilter-demo``.

Exit codes: 0 success; 1 the files cannot be written, or matplotlib is missing (the BVH files
and reports are still made; the message gives the install command); 2 usage error.
"""

from __future__ import annotations

import os
import sys

from .. import demo_motion
from ..bvh import format_bvh, parse_bvh, read_bvh, repair, write_bvh
from ..bvh.repair import LOCK_MARGIN_DEG, REAL_JUMP_DEG
from ..bvh.report import check_text, fix_table
from ..tables import describe_error
from .check import check_file
from .fix import fix_file

PROG = "eulerfilter demo"
DEFAULT_OUT = "eulerfilter-demo"


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        "demo",
        help="make a synthetic motion full of flips, repair it and draw before/after",
        description=(
            "Make a short synthetic BVH motion (four joints in four rotation orders: a spin, "
            "a bend past 180 degrees, an arm raised through gimbal lock, a head looking back) "
            "converted to Euler angles the naive way, repair it as 'eulerfilter fix' does, "
            "print the 'check' report before and after, and draw the curves."
        ),
        epilog="example: eulerfilter demo --out /tmp/demo",
    )
    parser.add_argument(
        "--out", default=DEFAULT_OUT, metavar="DIR",
        help=f"folder for the files (created if needed; default: ./{DEFAULT_OUT})",
    )
    parser.set_defaults(run=run)


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 1


def run(args) -> int:
    """Make, repair, report and draw; return the exit code."""
    out = args.out
    naive_path = os.path.join(out, "naive.bvh")
    repaired_path = os.path.join(out, "repaired.bvh")
    png_path = os.path.join(out, "demo.png")
    text = format_bvh(demo_motion.SKELETON, demo_motion.demo_values(), demo_motion.FRAME_TIME)
    try:
        os.makedirs(out, exist_ok=True)
        write_bvh(parse_bvh(text, source=naive_path), naive_path)
    except OSError as exc:
        return _error(describe_error(exc))
    seconds = demo_motion.FRAMES * demo_motion.FRAME_TIME
    orders = ", ".join(f"{j.name} {j.seq}" for j in demo_motion.SKELETON)
    print(
        f"A {seconds:g}-second synthetic motion ({demo_motion.FRAMES} frames; {orders}),\n"
        "converted to Euler angles frame by frame the naive way (canonical quaternion-to-Euler,\n"
        "no memory of the previous frame).\n"
    )
    # The very functions behind `eulerfilter check` and `eulerfilter fix`, one file each.
    before = check_file((naive_path, REAL_JUMP_DEG, LOCK_MARGIN_DEG))
    fixed = fix_file((naive_path, repaired_path, REAL_JUMP_DEG))
    after = check_file((repaired_path, REAL_JUMP_DEG, LOCK_MARGIN_DEG))
    failed = [s["error"] for s in (before, fixed, after) if "error" in s]
    if failed:
        return _error(failed[0])
    print(f"$ eulerfilter check {naive_path}\n{check_text(before)}\n")
    print(f"$ eulerfilter fix {naive_path} -o {repaired_path}\n{fix_table([fixed])}\n")
    print(f"$ eulerfilter check {repaired_path}\n{check_text(after)}")
    code = _draw(repair(read_bvh(naive_path)), png_path)
    print(f"\nFiles in {out}{os.sep}:")
    print("  naive.bvh      the naive conversion, full of 360-degree wraps and 180-degree flips")
    print("  repaired.bvh   the same rotations after eulerfilter fix")
    if code == 0:
        print("  demo.png       every joint's curves, before and after")
    print(f"Next: eulerfilter plot {naive_path} --joint LeftArm")
    return code


def _draw(result, png_path: str) -> int:
    """Write the before/after picture of every joint; 1 (with the reason) if it cannot."""
    from .. import plot
    from .plot import joint_curves

    curves = [joint_curves(result, joint.index) for joint in result.original.joints]
    try:
        plot.plot_joints(
            curves, png_path, before_title="naive conversion",
            title="eulerfilter demo: Euler curves before and after repair (same rotations)",
        )
    except plot.MissingMatplotlibError as exc:
        return _error(f"{exc}; demo.png was not drawn")
    except OSError as exc:
        return _error(describe_error(exc))
    return 0
