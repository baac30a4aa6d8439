"""``eulerfilter check``: report what ``fix`` would change in BVH, USD, glTF files; exit 1 if any.

Reported per file: the joint-frames ``fix`` would change, split into 360-degree wraps and
180-degree flips (the same computation ``fix`` runs), and for information only the real jumps
(the rotation itself moves more than ``--threshold`` degrees in one frame: a marker swap or a
spliced T-pose, which no filter may "fix") and the joints near gimbal lock. A file that cannot
be checked (unreadable, malformed, an internal error) is reported on stderr with its line and
gives exit 3, so the command works as a lint in an asset pipeline: 0 clean, 1 needs fix,
3 not checked. In a USD file a joint is a rotation attribute and a frame a time code;
``--follow-references`` also checks the layers it brings in. In a glTF file a joint is an
animation's rotation channel and a frame a key: the keys whose quaternion changes sign are
flips, and keys at least 170 degrees from the one before are reported as wide (a spin that
no pair of quaternions can hold: resample). USD quaternion sign flips are a note that does
not fail the file (USD interpolates them along the shortest path) unless
``--strict-quaternions``.
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING

from . import SUMMARIES
from ._common import ExitCode, add_bvh_options, fail, plain, print_warning, usage_error
from .batch import FOLDER_KINDS, collect_files, empty_folders
from .limits import LimitsFileError, limits_from_args
from .orders import reorder_from_args
from .urls import local_paths, report_problem

if TYPE_CHECKING:
    from ._common import Subparsers
    from .files import FileFailure, FileSummary, FileTask

COMMAND = "check"
DESCRIPTION = plain(__doc__.split("\n\n", 1)[1])


def add_parser(subparsers: Subparsers) -> None:
    """Register ``check`` and its options."""
    parser = subparsers.add_parser(
        COMMAND,
        help=SUMMARIES[COMMAND],
        description="Check BVH, USD and glTF files or folders of them (recursive *.bvh, "
        "*.usd, *.usda, *.usdc, *.gltf, *.glb). " + DESCRIPTION,
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="BVH, USD or glTF files or folders")
    add_bvh_options(parser, "check")
    parser.add_argument("-v", "--verbose", action="store_true", help="list every real jump")
    parser.add_argument(
        "--strict-quaternions", action="store_true",
        help="USD: quaternion sign flips (SkelAnimation rotations, xformOp:orient) fail the "
        "file; by default they are a note, as USD interpolates them along the shortest path",
    )
    parser.set_defaults(run=run, parser=parser)


def check_file(task: FileTask) -> FileSummary | FileFailure:
    """Check one file: :func:`eulerfilter.commands.files.check_file`, loaded on first use.

    :func:`run` calls the work through this name, so that it can be replaced here.

    Examples
    --------
    >>> from eulerfilter.commands.files import FileTask
    >>> check_file(FileTask("missing.bvh")).message
    'missing.bvh: No such file or directory'
    """
    from . import files

    return files.check_file(task)


def run(args: argparse.Namespace) -> int:
    """Check the files; 3 if any could not be checked, else 1 if any would change, else 0."""
    # The formats and the report load here, not with the parser: --help starts fast.
    from .files import BatchError, FileTask, report_sketches, run_files
    from .text import check_text

    local_paths(args)
    if "-" in args.inputs and not os.path.exists("-"):
        return usage_error(COMMAND, "'-' (standard input) is not supported: name the files "
                           "to check")
    problem = report_problem(getattr(args, "report", None))
    if problem:
        return usage_error(COMMAND, problem)
    files = collect_files(args.inputs)
    if not files:
        return usage_error(COMMAND, f"no {FOLDER_KINDS} found in "
                           + ", ".join(args.inputs))
    try:
        limits = limits_from_args(args)
    except LimitsFileError as error:
        return usage_error(COMMAND, str(error))
    for folder in empty_folders(args.inputs, files):
        print_warning(COMMAND, f"{folder}: no {FOLDER_KINDS} in this folder")
    tasks = [FileTask(str(file), None, args.threshold, args.lock_margin, args.strict,
                      follow_references=args.follow_references, limits=limits,
                      reorder=reorder_from_args(args),
                      strict_quaternions=args.strict_quaternions,
                      sketches=report_sketches(args))
             for file, _ in files]
    try:
        summaries = run_files(COMMAND, check_file, tasks, args)
    except BatchError as error:
        return fail(COMMAND, str(error))
    if not args.json:
        for summary in summaries:
            if not summary.failed:
                print(check_text(summary, verbose=args.verbose))
    if any(s.failed for s in summaries):
        return ExitCode.UNCHECKED
    return ExitCode.FAILURE if any(s.needs_fix for s in summaries) else ExitCode.OK
