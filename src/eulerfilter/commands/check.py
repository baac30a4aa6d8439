"""``eulerfilter check``: report what ``fix`` would change; exit 1 if anything, else 0.

Reported per file: the joint-frames ``fix`` would change, split into 360-degree wraps and
180-degree flips (the same computation ``fix`` runs), and for information only the real jumps
(the rotation itself moves more than ``--threshold`` degrees in one frame: a marker swap or a
spliced T-pose, which no filter may "fix") and the joints near gimbal lock. A file that cannot
be read is reported on stderr with its line and also gives exit 1, so the command works as a
lint in an asset pipeline.
"""

from __future__ import annotations

import json
import sys

from ..bvh import BvhError, read_bvh, repair
from ..bvh.batch import Progress, collect_bvh_files, run_batch
from ..bvh.report import check_text, error_summary, summarize
from .fix import _degrees, _jobs, usage_error

DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_parser(subparsers) -> None:
    """Register ``check`` and its options."""
    parser = subparsers.add_parser(
        "check",
        help="report wraps, flips, real jumps and near-lock joints; exit 1 if fix would change",
        description="Check BVH files or folders of them (recursive *.bvh). " + DESCRIPTION,
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="BVH files or folders")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--threshold", type=_degrees, default=30.0, metavar="DEG",
                        help="one-frame rotation change that is a real jump (default 30): "
                             "reported, and its frame leaves its own branch only for a much "
                             "nearer one")
    parser.add_argument("--lock-margin", type=_degrees, default=10.0, metavar="DEG",
                        help="middle angle this close to +-90 counts as near lock (default 10)")
    parser.add_argument("--jobs", type=_jobs, default=1, metavar="N",
                        help="check N files in parallel (default 1)")
    parser.add_argument("-v", "--verbose", action="store_true", help="list every real jump")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (it is shown for batches on a terminal)")
    parser.set_defaults(run=run)


def check_file(task: tuple[str, float, float]) -> dict:
    """Read and analyse one file; errors come back as a summary entry, never raised."""
    source, threshold, lock_margin = task
    try:
        result = repair(read_bvh(source), threshold=threshold, lock_margin=lock_margin)
    except (BvhError, OSError) as error:
        return error_summary(source, error)
    return summarize(result, source)


def run(args) -> int:
    """Check the files; 1 if any would change or could not be read, else 0."""
    files = collect_bvh_files(args.inputs)
    if not files:
        return usage_error("check", "no .bvh files found in " + ", ".join(args.inputs))
    tasks = [(str(file), args.threshold, args.lock_margin) for file, _ in files]
    progress = Progress(len(tasks), sys.stderr, enabled=False if args.no_progress else None)
    summaries = run_batch(check_file, tasks, jobs=args.jobs, progress=progress)
    failed = [s for s in summaries if "error" in s]
    for summary in failed:
        print(f"eulerfilter check: {summary['error']}", file=sys.stderr)
    if args.json:
        print(json.dumps(summaries, indent=2))
    else:
        for summary in summaries:
            if "error" not in summary:
                print(check_text(summary, verbose=args.verbose))
    return 1 if failed or any(s.get("needs_fix") for s in summaries) else 0
