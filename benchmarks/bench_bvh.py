"""BVH ``fix`` throughput against a plain read-and-write with bvhio, side by side in one run.

Both sides process the same files from ``../shared/data/bvh`` (beside the repository) and
write to a temporary folder; each side runs ``--repeat`` times and the best run counts.

- eulerfilter fix: read, repair every joint (unroll / unwrap), write atomically (temporary
  file, fsync, rename): exactly what ``eulerfilter fix`` does per file, in one process.
- bvhio: ``readAsBvh`` + ``writeBvh`` (no repair at all).

Run: ``.venv/bin/python benchmarks/bench_bvh.py`` (needs ``pip install 'eulerfilter[bench]'``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from eulerfilter.commands.files import FileTask, fix_file

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"


def best_time(function, files, out_dir: Path, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for file in files:
            function(file, out_dir / file.name)
        best = min(best, time.perf_counter() - start)
    return best


def eulerfilter_fix(source: Path, target: Path) -> None:
    summary = fix_file(FileTask(str(source), str(target)))
    if summary.failed:
        raise RuntimeError(summary.message)


def bvhio_read_write(source: Path, target: Path) -> None:
    import bvhio

    bvhio.writeBvh(str(target), bvhio.readAsBvh(str(source)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per side (best counts)")
    parser.add_argument("--data", type=Path, default=DATA, help="folder of .bvh files")
    args = parser.parse_args(argv)
    files = sorted(args.data.glob("*.bvh"))
    if not files:
        print(f"no .bvh files in {args.data}", file=sys.stderr)
        return 1
    megabytes = sum(f.stat().st_size for f in files) / 1e6
    sides = [("eulerfilter fix (read + repair + atomic write)", eulerfilter_fix)]
    try:
        import bvhio  # noqa: F401

        sides.append(("bvhio readAsBvh + writeBvh (no repair)", bvhio_read_write))
    except ImportError:
        print("bvhio is not installed: pip install 'eulerfilter[bench]'", file=sys.stderr)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name, function in sides:
            seconds = best_time(function, files, Path(folder), args.repeat)
            rows.append((name, seconds, megabytes / seconds))
    print(f"{len(files)} files, {megabytes:.2f} MB, best of {args.repeat} runs, one process\n")
    print("| tool | seconds | MB/s | speed-up |")
    print("|---|---:|---:|---:|")
    slowest = max(seconds for _, seconds, _ in rows)
    for name, seconds, rate in rows:
        print(f"| {name} | {seconds:.3f} | {rate:.1f} | {slowest / seconds:.1f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
