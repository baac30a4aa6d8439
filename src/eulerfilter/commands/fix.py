"""``eulerfilter fix``: repair BVH files (360-degree wraps and 180-degree flips), atomically.

Where the output goes must be named: ``-o OUT`` (one input file), ``--out-dir DIR`` (folder
arguments keep their sub-folders), ``--suffix S`` (``walk.bvh`` -> ``walk{S}.bvh`` beside the
input) or ``--in-place``. Without one of them the command refuses with a usage error (exit 2):
an input is never overwritten unless ``--in-place`` says so. Every output is written to a
temporary file in its folder and renamed over the destination. A bad file is reported on
stderr with its name and line and the others still go on (exit 1).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from ..bvh import BvhError, read_bvh, repair, write_bvh
from ..bvh.batch import Progress, collect_bvh_files, run_batch
from ..bvh.report import error_summary, fix_table, summarize

DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_parser(subparsers) -> None:
    """Register ``fix`` and its options."""
    parser = subparsers.add_parser(
        "fix",
        help="repair BVH files: no 360-degree wraps, no 180-degree flips",
        description="Repair BVH files or folders of them (recursive *.bvh). " + DESCRIPTION,
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="BVH files or folders")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("-o", "--output", metavar="OUT", help="output file (one input file only)")
    where.add_argument("--out-dir", metavar="DIR", help="folder for the outputs (created)")
    where.add_argument("--suffix", metavar="S", help="write IN as <stem>S.bvh beside it")
    where.add_argument("--in-place", action="store_true", help="overwrite the inputs")
    parser.add_argument("--jobs", type=_jobs, default=1, metavar="N",
                        help="process N files in parallel (default 1)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--threshold", type=_degrees, default=30.0, metavar="DEG",
                        help="one-frame rotation change that is a real jump (default 30): "
                             "reported, and its frame leaves its own branch only for a much "
                             "nearer one")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (it is shown for batches on a terminal)")
    parser.set_defaults(run=run)


def _jobs(text: str) -> int:
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _degrees(text: str) -> float:
    import argparse
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of degrees, got {text!r}")
    return value


def usage_error(command: str, message: str) -> int:
    """Print a usage error the way argparse does and return exit code 2."""
    print(f"eulerfilter {command}: error: {message}", file=sys.stderr)
    return 2


def plan_outputs(args) -> list[tuple[str, str]] | str:
    """``(input, output)`` pairs, or a usage-error message."""
    if not (args.output or args.out_dir or args.suffix is not None or args.in_place):
        return (
            "name where to write: -o OUT, --out-dir DIR, --suffix S or --in-place "
            "(the input is never overwritten without --in-place)"
        )
    if args.suffix is not None and (not args.suffix or os.sep in args.suffix or "/" in args.suffix):
        return f"--suffix: expected a non-empty name part without '/', got {args.suffix!r}"
    files = collect_bvh_files(args.inputs, skip_suffix=args.suffix, skip_folder=args.out_dir)
    if not files:
        return "no .bvh files found in " + ", ".join(args.inputs)
    if args.output:
        if len(files) != 1 or files[0][1] is not None:
            return "-o/--output takes exactly one input file; use --out-dir for several"
        pairs = [(files[0][0], Path(args.output))]
    elif args.out_dir:
        out_dir = Path(args.out_dir)
        pairs = [
            (file, out_dir / (file.relative_to(root) if root is not None else file.name))
            for file, root in files
        ]
    elif args.suffix:
        pairs = [(file, file.with_name(file.stem + args.suffix + file.suffix)) for file, _ in files]
    else:
        pairs = [(file, file) for file, _ in files]
    seen: dict[str, Path] = {}
    for source, target in pairs:
        key = os.path.normcase(os.path.abspath(target))
        if key in seen:
            return f"{seen[key]} and {source} would both be written to {target}"
        seen[key] = source
        same = os.path.abspath(source) == os.path.abspath(target)
        if same and not args.in_place:
            return f"{source}: the output is the input; pass --in-place to overwrite it"
    return [(str(source), str(target)) for source, target in pairs]


def fix_file(task: tuple[str, str, float]) -> dict:
    """Read, repair and write one file; errors come back as a summary entry, never raised."""
    source, target, threshold = task
    try:
        motion = read_bvh(source)
        result = repair(motion, threshold=threshold)
    except (BvhError, OSError) as error:
        return error_summary(source, error)
    in_place = os.path.abspath(source) == os.path.abspath(target)
    if result.needs_fix or not in_place:
        try:
            folder = os.path.dirname(os.path.abspath(target))
            os.makedirs(folder, exist_ok=True)
            write_bvh(result, target)
        except OSError as error:
            return {"file": source, "error": f"{target}: cannot write: {error.strerror or error}",
                    "line": None}
    return summarize(result, source, target)


def run(args) -> int:
    """Repair the files; 0 if all were written, 1 if any failed, 2 for a usage error."""
    pairs = plan_outputs(args)
    if isinstance(pairs, str):
        return usage_error("fix", pairs)
    tasks = [(source, target, args.threshold) for source, target in pairs]
    progress = Progress(len(tasks), sys.stderr, enabled=False if args.no_progress else None)
    summaries = run_batch(fix_file, tasks, jobs=args.jobs, progress=progress)
    failed = [s for s in summaries if "error" in s]
    for summary in failed:
        print(f"eulerfilter fix: {summary['error']}", file=sys.stderr)
    if args.json:
        print(json.dumps(summaries, indent=2))
    else:
        print(fix_table(summaries))
    return 1 if failed else 0
