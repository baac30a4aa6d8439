"""BVH ``fix`` throughput (MB/s): real mocap, a many-joint skeleton, and bvhio side by side.

Every side runs in this one process on the same machine, ``--repeat`` times (the best run
counts), and writes to a temporary folder:

- eulerfilter, real mocap: ``read_bvh`` + ``repair`` + ``write_bvh`` (atomic: temporary file,
  fsync, rename) over the files of ``../shared/data/bvh`` (or ``--data``), i.e. what
  ``eulerfilter fix`` does per file;
- eulerfilter, many joints: the same on a synthetic skeleton of ``--joints`` joints (16,000)
  and 2 frames, every joint flipped or wrapped. Its time per byte against the real files'
  shows whether the per-joint work is vectorised (a loop per joint costs ~100x per byte);
- the same two without the write (read + repair only: the per-file fsync weighs on seven
  real files more than on one synthetic one);
- bvhio ``readAsBvh`` + ``writeBvh`` on the real files (no repair at all), if installed.

Run: ``.venv/bin/python benchmarks/bench_bvh.py`` (bvhio: ``pip install 'eulerfilter[bench]'``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from eulerfilter.bvh import JointSpec, format_bvh, read_bvh, repair, write_bvh

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
EXCERPTS = Path(__file__).resolve().parents[1] / "tests" / "data" / "bvh"


def many_joints(count: int, folder: Path) -> Path:
    """A flat skeleton of ``count`` ZXY joints, 2 frames, the second frame flipped or wrapped."""
    rng = np.random.default_rng(16_000)
    channels = ("Zrotation", "Xrotation", "Yrotation")
    specs = [JointSpec("Root", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition",
                                                  *channels))]
    specs += [JointSpec(f"J{i}", 0, (0, 1, 0), channels) for i in range(1, count)]
    first = rng.uniform(-170, 170, size=(count, 3))
    first[:, 1] = rng.uniform(-60, 60, size=count)
    second = first + rng.normal(0, 2, size=(count, 3))
    flip = rng.random(count) < 0.5
    second[flip] += [180.0, 0.0, 180.0]
    second[flip, 1] = 180.0 - second[flip, 1]
    second = (second + 180.0) % 360.0 - 180.0
    rows = np.stack([first.ravel(), second.ravel()])
    values = np.hstack([np.zeros((2, 3)), rows])
    path = folder / f"many_{count}.bvh"
    path.write_text(format_bvh(specs, values, 1 / 30, decimals=2))
    return path


def best_time(function, files, out_dir: Path, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for file in files:
            function(file, out_dir / file.name)
        best = min(best, time.perf_counter() - start)
    return best


def eulerfilter_fix(source: Path, target: Path) -> None:
    write_bvh(repair(read_bvh(source)), target)


def eulerfilter_repair(source: Path, target: Path) -> None:
    del target
    repair(read_bvh(source))


def bvhio_read_write(source: Path, target: Path) -> None:
    import bvhio

    bvhio.writeBvh(str(target), bvhio.readAsBvh(str(source)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per side (best counts)")
    parser.add_argument("--data", type=Path, default=DATA, help="folder of real .bvh files")
    parser.add_argument("--joints", type=int, default=16_000, help="joints of the synthetic file")
    args = parser.parse_args(argv)
    data = args.data if any(args.data.glob("*.bvh")) else EXCERPTS
    real = sorted(data.glob("*.bvh"))
    if not real:
        print(f"no .bvh files in {args.data} or {EXCERPTS}", file=sys.stderr)
        return 1
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "out"
        out.mkdir()
        many = [many_joints(args.joints, Path(folder))]
        sides = [
            (f"eulerfilter fix, real mocap ({len(real)} files)", eulerfilter_fix, real),
            (f"eulerfilter fix, {args.joints:,} joints x 2 frames", eulerfilter_fix, many),
            ("eulerfilter read + repair (no write), real mocap", eulerfilter_repair, real),
            (f"eulerfilter read + repair (no write), {args.joints:,} joints", eulerfilter_repair,
             many),
        ]
        try:
            import bvhio  # noqa: F401

            sides.append(("bvhio readAsBvh + writeBvh, real mocap (no repair)",
                          bvhio_read_write, real))
        except ImportError:
            print("bvhio is not installed: pip install 'eulerfilter[bench]'", file=sys.stderr)
        for name, function, files in sides:
            megabytes = sum(f.stat().st_size for f in files) / 1e6
            seconds = best_time(function, files, out, args.repeat)
            rows.append((name, megabytes, seconds, megabytes / seconds))
    print(f"data: {data}; best of {args.repeat} runs, one process\n")
    print("| side | MB | seconds | MB/s | time per byte vs real mocap fix |")
    print("|---|---:|---:|---:|---:|")
    reference = rows[0][3]
    for name, megabytes, seconds, rate in rows:
        ratio = reference / rate
        print(f"| {name} | {megabytes:.2f} | {seconds:.3f} | {rate:.1f} | {ratio:.2f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
