"""Worst rotation error of Euler results, ours vs scipy's ``as_euler``, per distance from lock.

For each distance d in 0, 1e-15, 1e-12, 1e-9, 1e-6 (radians) and for random rotations, over all
24 sequences, both locks and both signs of the offset, N random outer angles: the rotation of
``(a, lock +- d, c)`` goes through ``quat_to_euler``, ``matrix_to_euler``,
``quat_to_euler(degrees=True)`` and scipy's ``Rotation.as_euler``; the table shows the largest
angle of ``R_in.T @ R_out`` (radians), measured with matrices built by hand from the angles.

A second table measures curves through gimbal lock (passing through, parked at with the outer
angles counter-rotating, starting at lock), generated smooth and converted the canonical way:
the largest step of ``unroll``'s output over the largest step of the generating curve (L1,
the bar is a few times), the worst rotation error, and the drift of a parked run.

Run: ``python benchmarks/accuracy.py [N]``.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from strategies import (  # noqa: E402
    ALL_SEQS,
    LOCK_SIGNS,
    lock_values,
    matrix_from_euler,
    matrix_from_quat,
    rotation_error,  # noqa: E402
)

import eulerfilter as ef  # noqa: E402

DISTANCES = [0.0, 1e-15, 1e-12, 1e-9, 1e-6, None]  # None: random rotations


def worst_errors(n: int, distance: float | None, rng: np.random.Generator) -> dict[str, float]:
    worst = {"quat_to_euler": 0.0, "matrix_to_euler": 0.0, "quat_to_euler deg": 0.0,
             "scipy as_euler": 0.0}
    for seq in ALL_SEQS:
        for lock in lock_values(seq):
            for side in (1.0, -1.0):
                angles = rng.uniform(-np.pi, np.pi, (n, 3))
                if distance is not None:
                    angles[:, 1] = lock + side * distance
                rot = Rotation.from_euler(seq, angles)
                quat = rot.as_quat()
                target = matrix_from_quat(quat)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal-lock warning
                    theirs = rot.as_euler(seq)
                results = {
                    "quat_to_euler": (ef.quat_to_euler(quat, seq), False),
                    "matrix_to_euler": (ef.matrix_to_euler(target, seq), False),
                    "quat_to_euler deg": (ef.quat_to_euler(quat, seq, degrees=True), True),
                    "scipy as_euler": (theirs, False),
                }
                for name, (out, degrees) in results.items():
                    err = rotation_error(matrix_from_euler(out, seq, degrees), target).max()
                    worst[name] = max(worst[name], float(err))
    return worst


def lock_curve(seq: str, kind: str, rng: np.random.Generator, frames: int = 200) -> np.ndarray:
    """A smooth curve (radians) that passes through, parks at or starts at gimbal lock."""
    lock = lock_values(seq)[1]
    t = np.linspace(0.0, 1.0, frames)
    a = rng.uniform(-3, 3) + np.cumsum(rng.normal(0, 0.02, frames))
    c = rng.uniform(-3, 3) + np.cumsum(rng.normal(0, 0.02, frames))
    if kind == "through":
        b = lock + 0.3 * (t - 0.5)
    elif kind == "parked":
        b = lock + 0.3 * np.clip(t - 0.7, 0, None) - 0.3 * np.clip(0.3 - t, 0, None)
        spin = np.cumsum(np.where((t > 0.3) & (t < 0.7), 0.02, 0.0))
        a, c = a + spin, c - LOCK_SIGNS[(seq, True)] * spin
    else:  # starts at lock
        b = lock - 0.3 * t
    return np.stack([a, b, c], -1)


def lock_curves(cases: int, rng: np.random.Generator) -> None:
    print()
    print(f"curves through gimbal lock, 24 sequences x {cases} curves of 200 frames each")
    print("| curve | worst max step / truth's max step | worst rotation error (rad) |")
    print("|---|---|---|")
    for kind in ("through", "parked", "starts"):
        ratio, error = 0.0, 0.0
        for seq in ALL_SEQS:
            for _ in range(cases):
                truth = lock_curve(seq, kind, rng)
                naive = ef.quat_to_euler(ef.euler_to_quat(truth, seq), seq)
                out = ef.unroll(naive, seq)
                steps = np.abs(np.diff(out, axis=0)).sum(-1).max()
                ratio = max(ratio, steps / np.abs(np.diff(truth, axis=0)).sum(-1).max())
                error = max(error, float(rotation_error(matrix_from_euler(out, seq),
                                                        matrix_from_euler(truth, seq)).max()))
        print(f"| {kind} | {ratio:.3f} | {error:.1e} |")
    frames = 1_000_000
    t = np.arange(frames) * 1e-3
    parked = np.stack([0.4 + t, np.full(frames, np.pi / 2), -0.1 - LOCK_SIGNS[("XYZ", True)] * t],
                      -1)
    out = ef.unroll(parked, "XYZ")
    print()
    print(f"parked run of {frames:,} frames, outer angles counter-rotating (exact: a constant): "
          f"drift {np.abs(out - out[0]).max():.1e} rad, "
          f"idempotent: {bool(np.array_equal(ef.unroll(out, 'XYZ'), out))}")


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    rng = np.random.default_rng(7)
    header = ["distance from lock", "quat_to_euler", "matrix_to_euler", "quat_to_euler deg",
              "scipy as_euler"]
    print(f"worst rotation error (rad), 24 sequences x 2 locks x 2 signs x {n} rotations")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for distance in DISTANCES:
        worst = worst_errors(n, distance, rng)
        label = "random" if distance is None else f"{distance:g}"
        print("| " + " | ".join([label] + [f"{worst[h]:.1e}" for h in header[1:]]) + " |")
    lock_curves(max(1, n // 400), rng)


if __name__ == "__main__":
    main()
