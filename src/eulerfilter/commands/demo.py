"""``eulerfilter demo``: make a motion full of flips, repair it, report and draw before/after.

``eulerfilter demo [--out DIR]``

Everything is made in code (:mod:`eulerfilter.commands.demo_motion`: four joints in four rotation
orders, converted frame by frame the naive way), so it needs no data and no network and runs in
about a second. It writes ``DIR/naive.bvh``, repairs it the way ``eulerfilter fix`` does into
``DIR/repaired.bvh``, prints the ``check`` report of both and draws ``DIR/demo.png``. The
default DIR is ``./eulerfilter-demo``.

Exit codes: 0 success; 1 the files cannot be written, or matplotlib is missing (the BVH files
and reports are still made; the message gives the install command); 2 usage error.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import sys
from typing import TYPE_CHECKING, cast

from ..bvh import format_bvh, parse_bvh, read_bvh, repair, write_bvh
from . import SUMMARIES, demo_motion
from ._common import ExitCode, describe_error, fail
from .files import FileTask, check_file, fix_file
from .plot import joint_curves
from .text import check_text, fix_table

if TYPE_CHECKING:
    from ..bvh import RepairResult
    from ._common import Subparsers
    from .report import FileFailure, FileSummary

COMMAND = "demo"
DEFAULT_OUT = "eulerfilter-demo"


def add_parser(subparsers: Subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser(
        COMMAND,
        help=SUMMARIES[COMMAND],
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
    parser.set_defaults(run=run, parser=parser)


def command_name() -> str:
    """How to type ``eulerfilter`` here: the bare name if the shell finds this very program.

    Otherwise the path of the program that runs now (``.venv/bin/eulerfilter`` after
    ``make demo``), or ``python -m eulerfilter`` with this interpreter.

    Examples
    --------
    >>> command_name().endswith("eulerfilter")
    True
    """
    found = shutil.which("eulerfilter")
    here = os.path.join(os.path.dirname(sys.executable), "eulerfilter")
    if found and os.path.realpath(found) == os.path.realpath(here):
        return "eulerfilter"
    if os.path.isfile(here):
        relative = os.path.relpath(here)
        return shlex.quote(relative if not relative.startswith("../..") else here)
    return f"{shlex.quote(sys.executable)} -m eulerfilter"


def run(args: argparse.Namespace) -> int:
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
        return fail(COMMAND, describe_error(exc, out))
    seconds = demo_motion.FRAMES * demo_motion.FRAME_TIME
    orders = ", ".join(f"{j.name} {seq}"
                       for j, seq in zip(demo_motion.SKELETON, demo_motion.ORDERS, strict=True))
    print(
        f"A {seconds:g}-second synthetic motion ({demo_motion.FRAMES} frames; {orders}),\n"
        "converted to Euler angles frame by frame the naive way (canonical quaternion-to-Euler,\n"
        "no memory of the previous frame).\n"
    )
    # The very functions behind `eulerfilter check` and `eulerfilter fix`, one file each.
    before = check_file(FileTask(naive_path))
    fixed = fix_file(FileTask(naive_path, repaired_path))
    after = check_file(FileTask(repaired_path))
    failed = [cast("FileFailure", s).message for s in (before, fixed, after) if s.failed]
    if failed:
        return fail(COMMAND, failed[0])
    before, after = cast("FileSummary", before), cast("FileSummary", after)  # none failed
    program = command_name()  # every command shown runs as printed
    naive, repaired = shlex.quote(naive_path), shlex.quote(repaired_path)
    print(f"$ {program} check {naive}\n{check_text(before)}\n")
    print(f"$ {program} fix {naive} -o {repaired}\n{fix_table([fixed])}\n")
    print(f"$ {program} check {repaired}\n{check_text(after)}")
    code = _draw(repair(read_bvh(naive_path)), png_path)
    print(f"\nFiles in {out}{os.sep}:")
    print("  naive.bvh      the naive conversion, full of 360-degree wraps and 180-degree flips")
    print("  repaired.bvh   the same rotations after eulerfilter fix")
    if code == 0:
        print("  demo.png       every joint's curves, before and after")
    print(f"Next: {program} plot {naive} --joint LeftArm")
    return code


def _draw(result: RepairResult, png_path: str) -> int:
    """Write the before/after picture of every joint; 1 (with the reason) if it cannot."""
    from .. import plot

    curves = [joint_curves(result, joint.index) for joint in result.original.joints]
    try:
        plot.plot_joints(
            curves, png_path, before_title="naive conversion",
            title="eulerfilter demo: Euler curves before and after repair (same rotations)",
        )
    except plot.MissingMatplotlibError as exc:
        return fail(COMMAND, f"{exc}; demo.png was not drawn")
    except OSError as exc:
        return fail(COMMAND, describe_error(exc, png_path))
    return ExitCode.OK
