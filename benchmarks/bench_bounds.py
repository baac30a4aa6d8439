"""Cost of joint limits: ``unroll(..., bounds=...)`` per frame, beside plain ``unroll``.

Run: ``python benchmarks/bench_bounds.py [--frames 2000 20000] [--curves 1 50 1000]``.

The bounded unroll is a dynamic programme over the two branches of every frame: one pass
over the frames, each a fixed number of NumPy operations across all curves. Its cost is
therefore linear in frames, with a constant per-frame overhead (the Python loop) plus work
proportional to the number of curves. The table prints microseconds per frame (all curves
together), nanoseconds per frame and curve, and the ratio to plain ``unroll`` in the same
run; the per-frame cost is flat in the number of frames (linear total).

Input: each curve a smooth random walk of the rotation vector, as canonical ZXY triplets in
degrees (full of wraps and flips), with limits ``[-180, 180]`` on all angles.

The table runs on the default kernel path (compiled where numba is installed). Last come
issue 21's rows: one curve of 2000 frames and 1000 such curves, bounded over plain, median of
``--repeats``, on the NumPy path and the compiled one; ``--rows-only`` prints just these.
"""

from __future__ import annotations

import argparse

import numpy as np
from kernel_paths import PATHS, kernel_path, median_ratio
from scipy.spatial.transform import Rotation
from timing import best_time

from eulerfilter import quat_to_euler, unroll

LIMITS = [[-180.0, 180.0]] * 3


def curves(frames: int, count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rotvec = np.cumsum(rng.normal(0.0, 0.05, (frames, count, 3)), axis=0)
    quat = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_quat().reshape(frames, count, 4)
    return quat_to_euler(quat, "ZXY", degrees=True)




def issue_rows(repeats: int, frames: int = 2000) -> None:
    """Print issue 21's bounds rows: bounded unroll over plain unroll, per kernel path."""
    print()
    print(f"issue 21 rows: unroll(bounds=) time / plain unroll time, median of {repeats} "
          "(each repeat times the two back to back)")
    print()
    print("| operation | " + " | ".join(PATHS) + " |")
    print("|---|" + "---:|" * len(PATHS))
    for count, label in ((1, f"`unroll(bounds=)`, one curve of {frames} frames, vs plain"),
                         (1000, f"the same, 1000 curves of {frames} frames")):
        x = curves(frames, count)
        cells = []
        for path in PATHS:
            with kernel_path(path):
                ratio = median_ratio(
                    lambda x=x: unroll(x, "ZXY", degrees=True, bounds=LIMITS),
                    lambda x=x: unroll(x, "ZXY", degrees=True), repeats)
            cells.append(f"{ratio:.1f}x")
        print(f"| {label} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--curves", type=int, nargs="+", default=[1, 50, 1000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rows-only", action="store_true",
                        help="print only issue 21's rows (both kernel paths)")
    args = parser.parse_args()
    if args.rows_only:
        issue_rows(args.repeats)
        return
    print(f"{'frames':>7} {'curves':>6} {'us/frame':>9} {'ns/frame/curve':>15} "
          f"{'plain us/frame':>15} {'ratio':>7}")
    for count in args.curves:
        for frames in args.frames:
            if frames * count > 4_000_000:
                continue
            x = curves(frames, count)
            bounded = best_time(lambda x=x: unroll(x, "ZXY", degrees=True, bounds=LIMITS),
                                args.repeats)
            plain = best_time(lambda x=x: unroll(x, "ZXY", degrees=True), args.repeats)
            print(f"{frames:>7} {count:>6} {1e6 * bounded / frames:>9.1f} "
                  f"{1e9 * bounded / frames / count:>15.1f} {1e6 * plain / frames:>15.2f} "
                  f"{bounded / plain:>7.1f}")
    issue_rows(args.repeats)


if __name__ == "__main__":
    main()
