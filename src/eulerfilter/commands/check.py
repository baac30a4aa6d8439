"""``eulerfilter check``: report what ``fix`` would change; exit 1 if anything, else 0.

Reported per file: the joint-frames ``fix`` would change, split into 360-degree wraps and
180-degree flips (the same computation ``fix`` runs), and for information only the real jumps
(the rotation itself moves more than ``--threshold`` degrees in one frame: a marker swap or a
spliced T-pose, which no filter may "fix") and the joints near gimbal lock. A file that cannot
be checked (unreadable, malformed, an internal error) is reported on stderr with its line and
gives exit 3, so the command works as a lint in an asset pipeline: 0 clean, 1 needs fix,
3 not checked.
"""

from __future__ import annotations

import json
import sys

from ._common import ExitCode, add_bvh_options, plain, print_error, print_warning, usage_error
from .batch import Progress, collect_bvh_files, run_batch
from .files import FileTask, check_file, failure
from .report import check_text

COMMAND = "check"
DESCRIPTION = plain(__doc__.split("\n\n", 1)[1])


def add_parser(subparsers) -> None:
    """Register ``check`` and its options."""
    parser = subparsers.add_parser(
        "check",
        help="report wraps, flips, real jumps and near-lock joints; exit 1 if fix would change",
        description="Check BVH files or folders of them (recursive *.bvh). " + DESCRIPTION,
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="BVH files or folders")
    add_bvh_options(parser, "check")
    parser.add_argument("-v", "--verbose", action="store_true", help="list every real jump")
    parser.set_defaults(run=run, parser=parser)


def run(args) -> int:
    """Check the files; 3 if any could not be checked, else 1 if any would change, else 0."""
    files = collect_bvh_files(args.inputs)
    if not files:
        return usage_error(COMMAND, "no .bvh files found in " + ", ".join(args.inputs))
    tasks = [FileTask(str(file), None, args.threshold, args.lock_margin, args.strict)
             for file, _ in files]
    progress = Progress(len(tasks), sys.stderr, enabled=False if args.no_progress else None)
    summaries = run_batch(check_file, tasks, failure=failure, jobs=args.jobs, progress=progress)
    for summary in summaries:
        if summary.failed:
            print_error(COMMAND, summary.message)
        else:
            for warning in summary.warnings:
                print_warning(COMMAND, warning)
    if args.json:
        print(json.dumps([s.to_json() for s in summaries], indent=2))
    else:
        for summary in summaries:
            if not summary.failed:
                print(check_text(summary, verbose=args.verbose))
    if any(s.failed for s in summaries):
        return ExitCode.UNCHECKED
    return ExitCode.FAILURE if any(s.needs_fix for s in summaries) else ExitCode.OK
