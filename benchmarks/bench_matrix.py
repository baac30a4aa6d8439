"""``matrix_to_euler`` on many matrices beside scipy's ``Rotation.from_matrix(m).as_euler(seq)``.

Both sides convert the same random rotation matrices (``--count``, 1M by default) in this one
process, ``--repeats`` times taking turns (the best run of each counts), so that a busy
moment on a shared machine falls on both alike. The ratio is eulerfilter's time over scipy's
(the goal of issue 21: at most 0.5x). scipy orthonormalises and reads through its own
quaternion; eulerfilter validates each matrix (orthonormal to 1e-6, det > 0) and converts
through the largest-component quaternion, accurate to 1e-12 rad at every distance from lock.

Run: ``python benchmarks/bench_matrix.py [--count 1000000] [--repeats 5] [--seq ZXY]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from eulerfilter import matrix_to_euler


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seq", default="ZXY")
    args = parser.parse_args()
    matrix = Rotation.from_quat(np.random.default_rng(0).normal(size=(args.count, 4)))
    matrix = matrix.as_matrix()
    sides = [("scipy `Rotation.from_matrix(m).as_euler(seq)`",
              lambda: Rotation.from_matrix(matrix).as_euler(args.seq)),
             ("`matrix_to_euler(m, seq)`", lambda: matrix_to_euler(matrix, args.seq))]
    best = [float("inf")] * len(sides)
    for _ in range(args.repeats):
        for n, (_, function) in enumerate(sides):
            start = time.perf_counter()
            function()
            best[n] = min(best[n], time.perf_counter() - start)
    print(f"{args.count:,} matrices, sequence {args.seq!r}, best of {args.repeats}\n")
    print("| side | ms | ratio to scipy |")
    print("|---|---:|---:|")
    for (name, _), seconds in zip(sides, best, strict=True):
        print(f"| {name} | {seconds * 1e3:.1f} | {seconds / best[0]:.2f}x |")


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal-lock warning
        main()
