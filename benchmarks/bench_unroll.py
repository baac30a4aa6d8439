"""Speed of continuous Euler curves from quaternions, side by side with scipy in one run.

Run: ``make bench`` or ``python benchmarks/bench_unroll.py [--sizes 10000 100000 1000000]``.

Every method gets the same quaternions: a smooth random motion (a random walk of the rotation
vector), so the naive conversions are full of wraps and flips. For each size it prints ns per
rotation (best of several repeats) and the ratio to scipy's plain ``as_euler``:

- scipy ``Rotation.from_quat(q).as_euler(seq)``: canonical angles, discontinuous;
- scipy plus ``np.unwrap``: continuous per channel, but 180-degree flips remain;
- per-frame Python loops (timed on the first 10,000 frames, reported per rotation): scipy's
  single ``from_quat(q).as_euler(seq)`` per frame (what a stream with scipy costs before any
  continuity), and ``closest_euler`` of each frame from the previous output (the continuous
  curve one frame at a time);
- eulerfilter ``unroll(quat_to_euler(q, seq), seq)``: continuous, no flips.

It also reports eulerfilter's peak memory (tracemalloc, which sees NumPy's buffers) relative
to the size of the input array, and a second table: ``unroll`` alone on the same curve with a
few frames (``--locked``, default 10) put exactly at gimbal lock, against the lock-free curve.

Last, issue 21's rows for unroll, each a ratio to its peer in the same run (median of
``--repeats``), on the NumPy path and on the compiled one (extra ``[fast]``, when numba is
installed): ``unroll(quat_to_euler(q))`` on 1M smooth and 1M random rotations against scipy's
``as_euler``, and 1000 exactly locked frames in 1M and in 1e4 frames against none.
``--rows-only`` prints just these.
"""

from __future__ import annotations

import argparse
import tracemalloc

import numpy as np
from kernel_paths import PATHS, kernel_path, median_ratio
from scipy.spatial.transform import Rotation
from timing import best_time

from eulerfilter import closest_euler, quat_to_euler, unroll

LOOP_FRAMES = 10_000


def smooth_motion(count: int, seed: int = 0) -> np.ndarray:
    """Scalar-last quaternions of a random walk of the rotation vector (0.05 rad per step)."""
    rng = np.random.default_rng(seed)
    rotvec = np.cumsum(rng.normal(0.0, 0.05, (count, 3)), axis=0)
    return Rotation.from_rotvec(rotvec).as_quat()


def with_locked_frames(quat: np.ndarray, seq: str, count: int) -> np.ndarray:
    """The same motion with ``count`` evenly spread frames moved exactly to gimbal lock."""
    angles = Rotation.from_quat(quat).as_euler(seq)
    lock = np.pi / 2 if seq[0].lower() != seq[2].lower() else 0.0
    frames = np.linspace(1, len(quat) - 1, count).astype(int)
    angles[frames, 1] = lock
    return Rotation.from_euler(seq, angles).as_quat()




def python_loop(quat: np.ndarray, seq: str) -> np.ndarray:
    """The per-frame loop a user writes without a vectorised unroll."""
    canonical = Rotation.from_quat(quat).as_euler(seq)
    out = canonical.copy()
    for frame in range(1, len(out)):
        out[frame] = closest_euler(canonical[frame], seq, reference=out[frame - 1])
    return out


def scipy_loop(quat: np.ndarray, seq: str) -> np.ndarray:
    """One scipy conversion per frame, as a stream or a per-bone update does it."""
    return np.array([Rotation.from_quat(q).as_euler(seq) for q in quat])


def peak_memory_ratio(quat: np.ndarray, seq: str) -> float:
    """Peak traced memory of the eulerfilter pipeline over the input's size."""
    tracemalloc.start()
    unroll(quat_to_euler(quat, seq), seq)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / quat.nbytes


def issue_rows(seq: str, repeats: int, frames: int = 1_000_000, locked: int = 1000) -> None:
    """Print issue 21's unroll rows: ratios to the peer, per kernel path."""
    smooth = smooth_motion(frames)
    random = Rotation.random(frames, random_state=0).as_quat()
    free_long = quat_to_euler(smooth, seq)
    locked_long = quat_to_euler(with_locked_frames(smooth, seq, locked), seq)
    short = smooth_motion(10_000)
    free_short = quat_to_euler(short, seq)
    locked_short = quat_to_euler(with_locked_frames(short, seq, locked), seq)
    print(f"issue 21 rows, sequence {seq!r}: time / peer's time, median of {repeats} "
          "(each repeat times the two back to back)")
    print()
    print("| operation | " + " | ".join(PATHS) + " |")
    print("|---|" + "---:|" * len(PATHS))
    rows: dict[str, list[str]] = {}
    for path in PATHS:
        with kernel_path(path):
            for name, q in (("smooth", smooth), ("random", random)):
                ratio = median_ratio(lambda q=q: unroll(quat_to_euler(q, seq), seq),
                                     lambda q=q: Rotation.from_quat(q).as_euler(seq), repeats)
                rows.setdefault(f"`unroll(quat_to_euler(q))`, {frames:,} {name} rotations, "
                                "vs scipy `as_euler`", []).append(f"{ratio:.2f}x")
            for label, free, with_lock in (
                    (f"{locked} exactly locked frames in {frames:,}, vs none", free_long,
                     locked_long),
                    (f"{locked} locked frames in 10,000, vs none", free_short, locked_short)):
                ratio = median_ratio(lambda a=with_lock: unroll(a, seq),
                                     lambda a=free: unroll(a, seq), repeats)
                rows.setdefault(label, []).append(f"{ratio:.2f}x")
    for label, cells in rows.items():
        print(f"| {label} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--seq", default="xyz")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--data", choices=["smooth", "random"], default="smooth",
                        help="a smooth random walk (default) or independent random rotations")
    parser.add_argument("--locked", type=int, default=10,
                        help="frames at gimbal lock for the second table (default 10)")
    parser.add_argument("--rows-only", action="store_true",
                        help="print only issue 21's rows (both kernel paths)")
    args = parser.parse_args()
    seq = args.seq
    if args.rows_only:
        issue_rows(seq, args.repeats)
        return

    print(f"{args.data} motion, sequence {seq!r}; ns per rotation, best of {args.repeats}; "
          "ratio = time / scipy")
    print()
    print("| rotations | scipy as_euler | scipy + np.unwrap | Python loop of scipy "
          "| Python loop + closest_euler | eulerfilter unroll(quat_to_euler) "
          "| eulerfilter / scipy | loops / eulerfilter | peak memory / input |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for count in args.sizes:
        quat = (smooth_motion(count) if args.data == "smooth"
                else Rotation.random(count, random_state=0).as_quat())
        scipy_time = best_time(lambda q=quat: Rotation.from_quat(q).as_euler(seq), args.repeats)
        unwrap_time = best_time(
            lambda q=quat: np.unwrap(Rotation.from_quat(q).as_euler(seq), axis=0), args.repeats
        )
        loop_quat = quat[:LOOP_FRAMES]
        loop_time = best_time(lambda q=loop_quat: python_loop(q, seq), 1) * count / len(loop_quat)
        scipy_loop_time = (best_time(lambda q=loop_quat: scipy_loop(q, seq), 1)
                           * count / len(loop_quat))
        ours_time = best_time(lambda q=quat: unroll(quat_to_euler(q, seq), seq), args.repeats)
        memory = peak_memory_ratio(quat, seq)
        per = 1e9 / count
        print(
            f"| {count:,} | {scipy_time * per:.0f} ns | {unwrap_time * per:.0f} ns "
            f"({unwrap_time / scipy_time:.2f}x) | {scipy_loop_time * per:,.0f} ns "
            f"| {loop_time * per:,.0f} ns | {ours_time * per:.0f} ns "
            f"| {ours_time / scipy_time:.2f}x "
            f"| {scipy_loop_time / ours_time:.0f}x, {loop_time / ours_time:.0f}x "
            f"| {memory:.1f}x |"
        )

    print()
    print(f"unroll alone on canonical angles: lock-free vs {args.locked} frames exactly at lock")
    print()
    print("| rotations | lock-free | with locked frames | ratio |")
    print("|---:|---:|---:|---:|")
    for count in args.sizes:
        quat = smooth_motion(count)
        free = quat_to_euler(quat, seq)
        locked = quat_to_euler(with_locked_frames(quat, seq, args.locked), seq)
        free_time = best_time(lambda a=free: unroll(a, seq), args.repeats)
        locked_time = best_time(lambda a=locked: unroll(a, seq), args.repeats)
        per = 1e9 / count
        print(f"| {count:,} | {free_time * per:.0f} ns | {locked_time * per:.0f} ns "
              f"| {locked_time / free_time:.2f}x |")
    print()
    issue_rows(seq, args.repeats)


if __name__ == "__main__":
    main()
