"""A library at once: ``fix`` throughput in files per second, ``--jobs`` and Dask side by side.

The BVH excerpts of ``tests/data/bvh`` (or ``--data``) are copied ``--copies`` times into a
temporary library, then ``eulerfilter fix LIB --out-dir OUT`` runs (in this process, through
``cli.main``) as:

- ``--jobs 1`` (everything in this process);
- ``--jobs 2`` (the process pool of ``commands.batch``);
- ``--scheduler local --jobs 1`` and ``--jobs 2`` (a Dask LocalCluster of 1 or 2 worker
  processes; the cluster's start, about a second, counts).

Each prints files per second; every output is compared with the ``--jobs 1`` one (the bytes
must be identical). Run: ``.venv/bin/python benchmarks/bench_batch.py`` (Dask:
``pip install 'eulerfilter[dask]'``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import shutil
import tempfile
import time
from pathlib import Path

from eulerfilter.cli import main

EXCERPTS = Path(__file__).resolve().parents[1] / "tests" / "data" / "bvh"


def tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def run(argv) -> float:
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(argv)
    if code != 0:
        raise SystemExit(f"eulerfilter {' '.join(argv)}: exit {code}")
    return time.perf_counter() - start


def main_bench() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=EXCERPTS)
    parser.add_argument("--copies", type=int, default=20)
    options = parser.parse_args()
    with tempfile.TemporaryDirectory() as temporary:
        library = Path(temporary) / "lib"
        sources = sorted(options.data.glob("*.bvh"))
        for copy in range(options.copies):
            folder = library / f"{copy:03d}"
            folder.mkdir(parents=True)
            for source in sources:
                shutil.copyfile(source, folder / source.name)
        count = len(sources) * options.copies
        size = sum(p.stat().st_size for p in library.rglob("*.bvh")) / 1e6
        print(f"{count} BVH files, {size:.1f} MB")
        reference = None
        runs = [("--jobs 1", ["--jobs", "1"]), ("--jobs 2", ["--jobs", "2"]),
                ("--scheduler local, 1 worker", ["--scheduler", "local", "--jobs", "1"]),
                ("--scheduler local, 2 workers", ["--scheduler", "local", "--jobs", "2"])]
        for index, (name, extra) in enumerate(runs):
            out = Path(temporary) / f"out{index}"
            seconds = run(["fix", str(library), "--out-dir", str(out), "--no-progress", *extra])
            outputs = tree(out)
            reference = reference or outputs
            same = "identical" if outputs == reference else "DIFFERENT"
            print(f"{name:30s} {count / seconds:7.1f} files/s  ({seconds:.2f} s, outputs {same})")


if __name__ == "__main__":
    main_bench()
