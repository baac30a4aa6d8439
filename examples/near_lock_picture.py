"""Draw docs/near-lock.png: two takes near gimbal lock, without and with joint limits.

Run: ``python examples/near_lock_picture.py [-o docs/near-lock.png]``. It needs matplotlib
only (``pip install 'eulerfilter[plot]'``, which ``make demo`` installs); the rotations are
composed with eulerfilter and NumPy. Both takes are synthetic, made from rotations, and saved
as a file would hold them (canonical ZXY triplets in degrees):

- a knee: a hinge about X from 16 degrees past 90 to 145 and back, with 1.5 degrees of smooth
  noise about all axes, so it passes near lock twice; limits Z, Y in [-90, 90], X in
  [-10, 170];
- an upper arm held near 90 degrees while its orientation circles the lock eight times;
  limits [-180, 180] on all three angles.

Rows: the file, ``unroll`` without limits (the shortest steps), what ``fix`` writes (the
shortest steps, then the file's own reading near lock where it shows nothing between keys:
:func:`eulerfilter.repair.repair_values`), and ``unroll`` with ``bounds=``.

``--knee-only`` draws the knee as the file has it and as ``fix`` writes it, side by side
(docs/knee.png, on the README's first screen).
"""

from __future__ import annotations

import argparse

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from eulerfilter import bounds_violation, euler_to_quat, quat_to_euler, unroll
from eulerfilter.repair import repair_values

KNEE_LIMITS = [[-90, 90], [-10, 170], [-90, 90]]
ARM_LIMITS = [[-180, 180]] * 3
#: Curves take their axis colour, as in every animation package (X red, Y green, Z blue).
AXIS_COLORS = {"X": "#d62728", "Y": "#2ca02c", "Z": "#1f77b4"}


def rotvec_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """Scalar-last quaternions of rotation vectors (axis times angle, radians), shape (..., 4)."""
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    # sin(angle / 2) / angle, with its limit 1/2 at angle 0
    scale = np.where(angle > 1e-12, np.sin(angle / 2) / np.where(angle > 0, angle, 1), 0.5)
    return np.concatenate([scale * rotvec, np.cos(angle / 2)], axis=-1)


def multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products ``p * q`` of scalar-last quaternions: ``q`` first, then ``p``."""
    p, q = np.broadcast_arrays(p, q)
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack([pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw,
                     pw * qw - px * qx - py * qy - pz * qz], axis=-1)


def knee(frames: int = 240, seed: int = 3) -> np.ndarray:
    """Canonical ZXY degrees of a noisy hinge about X: 16 -> 145 -> 16."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, frames)
    hinge = 16.0 + (145.0 - 16.0) * np.sin(np.pi * t) ** 2
    noise = rng.normal(size=(frames + 16, 3))
    for _ in range(3):
        noise = np.apply_along_axis(lambda v: np.convolve(v, np.ones(9) / 9, "same"), 0, noise)
    noise = noise[8:-8] / noise[8:-8].std() * np.deg2rad(1.5)
    zeros = np.zeros(frames)
    bend = euler_to_quat(np.stack([hinge, zeros, zeros], -1), "XYZ", degrees=True)
    return quat_to_euler(multiply(bend, rotvec_to_quat(noise)), "ZXY", degrees=True)


def held_arm(frames: int = 400, circles: int = 8) -> np.ndarray:
    """Canonical ZXY degrees of an orientation circling the lock at b = 90."""
    phase = 2 * np.pi * circles * np.arange(frames) / frames
    wobble = np.deg2rad(6.0) * np.stack([np.cos(phase), 0 * phase, np.sin(phase)], -1)
    held = euler_to_quat([10.0, 90.0, -5.0], "ZXY", degrees=True)
    return quat_to_euler(multiply(held, rotvec_to_quat(wobble)), "ZXY", degrees=True)


def main() -> None:
    """Draw the six panels and write the PNG."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=None,
                        help="default: docs/near-lock.png (docs/knee.png with --knee-only)")
    parser.add_argument("--knee-only", action="store_true",
                        help="the knee as the file has it and as fix writes it")
    args = parser.parse_args()
    if args.knee_only:
        draw_knee(args.output or "docs/knee.png")
        return
    args.output = args.output or "docs/near-lock.png"
    takes = [("knee (ZXY)", knee(), KNEE_LIMITS, "Z, Y in [-90, 90], X in [-10, 170]"),
             ("upper arm held near 90 (ZXY)", held_arm(), ARM_LIMITS, "all in [-180, 180]")]
    figure = Figure(figsize=(11, 10), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(4, 2, sharex="col")
    for col, (name, x, limits, limit_text) in enumerate(takes):
        rows = [("file", x), ("unroll, no limits (shortest steps)",
                              unroll(x, "ZXY", degrees=True)),
                ("fix: the file's own reading near lock", fixed(x)),
                (f"unroll, bounds: {limit_text}",
                 unroll(x, "ZXY", degrees=True, bounds=limits))]
        for row, (title, curve) in enumerate(rows):
            ax = axes[row, col]
            for channel, letter in enumerate("ZXY"):
                ax.plot(curve[:, channel], color=AXIS_COLORS[letter], lw=1.2, label=letter)
            ax.set_title(f"{name}: {title}", fontsize=9)
            ax.set_ylabel("degrees")
            ax.grid(alpha=0.3)
            if row == 3:
                outside = np.flatnonzero(bounds_violation(curve, limits).any(axis=-1))
                if len(outside):
                    ax.plot(outside, np.full(len(outside), ax.get_ylim()[0]), "|",
                            color="#333333", ms=10, label="outside limits")
                ax.set_xlabel("frame")
            ax.legend(fontsize=7, loc="upper right", ncol=4)
    figure.savefig(args.output, dpi=90)
    print(f"wrote {args.output}")


def fixed(x: np.ndarray) -> np.ndarray:
    """Return what ``eulerfilter fix`` writes for a joint without limits (threshold 30)."""
    return repair_values(x, "ZXY", degrees=True, threshold=30.0)


def draw_knee(output: str) -> None:
    """Draw the knee as the file has it, its shortest steps, and what ``fix`` writes."""
    # fix --limits: the engine with the limits, as the command line passes them
    x = knee()
    figure = Figure(figsize=(11, 5.6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 2, sharex=True, sharey=True).ravel()
    limited = repair_values(x, "ZXY", degrees=True, threshold=30.0,
                            bounds=np.array(KNEE_LIMITS, dtype=float))
    panels = [("the file (canonical ZXY, wraps at +-180)", x),
              ("shortest steps: ends on the other branch", unroll(x, "ZXY", degrees=True)),
              ("eulerfilter fix: the file's own reading", fixed(x)),
              ("eulerfilter fix --limits (X in [-10, 170]): the bend", limited)]
    for ax, (title, curve) in zip(axes, panels, strict=True):
        for channel, letter in enumerate("ZXY"):
            ax.plot(curve[:, channel], color=AXIS_COLORS[letter], lw=1.2, label=letter)
        ax.set_title(f"knee: {title}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    for ax in axes[2:]:
        ax.set_xlabel("frame")
    for ax in axes[::2]:
        ax.set_ylabel("degrees")
    figure.savefig(output, dpi=90)
    print(f"wrote {output}")


if __name__ == "__main__":
    main()
