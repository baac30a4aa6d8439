"""A physics loop spinning a body about x at a constant rate, read out as Euler angles.

Run: ``python examples/spin.py [--output docs/spin.png] [--seconds 4]``.

Each step integrates the angular velocity into the orientation quaternion, as a physics
engine does, and reports the Euler angles ("xyz", degrees) two ways: the naive conversion
``quat_to_euler(q, "xyz")`` wraps at +-180 degrees (a sawtooth), while ``EulerFilter`` gives
the triplet closest to the previous frame, so the x angle grows linearly: the spin itself.
The picture shows both; the printed table a few of the frames.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from eulerfilter import EulerFilter, quat_to_euler

RATE = 5.0  # rad/s about x: a turn every 1.26 s
DT = 1.0 / 60.0  # a 60 Hz physics step


def integrate(quat: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """Advance a scalar-last quaternion by the world-frame angular velocity ``omega``."""
    angle = float(np.linalg.norm(omega)) * dt
    if angle == 0.0:
        return quat
    axis = omega / np.linalg.norm(omega)
    sx, sy, sz = math.sin(angle / 2) * axis
    step_w = math.cos(angle / 2)
    x, y, z, w = quat
    product = np.array([  # step * quat (Hamilton): the step is applied in the world frame
        step_w * x + sx * w + sy * z - sz * y,
        step_w * y - sx * z + sy * w + sz * x,
        step_w * z + sx * y - sy * x + sz * w,
        step_w * w - sx * x - sy * y - sz * z,
    ])
    return product / np.linalg.norm(product)


def simulate(seconds: float = 4.0, rate: float = RATE, dt: float = DT):
    """Run the loop; return times (s), naive and filtered angles (degrees, (n, 3))."""
    steps = int(round(seconds / dt)) + 1
    omega = np.array([rate, 0.0, 0.0])
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    stream = EulerFilter("xyz", degrees=True)
    naive, filtered = [], []
    for _ in range(steps):
        naive.append(quat_to_euler(quat, "xyz", degrees=True))
        filtered.append(stream.update(quat))
        quat = integrate(quat, omega, dt)
    return np.arange(steps) * dt, np.array(naive), np.array(filtered)


def plot(times, naive, filtered, rate: float, path: Path) -> None:
    """Write the x angle, naive against filtered, to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
    ax.plot(times, naive[:, 0], color="tab:red", lw=1.5,
            label='naive quat_to_euler(q, "xyz"): wraps at 180')
    ax.plot(times, filtered[:, 0], color="tab:blue", lw=2.0,
            label="EulerFilter.update(q): the spin itself")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("x angle (degrees)")
    ax.set_title(f"Constant spin about x at {rate:g} rad/s, integrated at {1 / DT:.0f} Hz")
    ax.axhline(180, color="0.8", lw=0.8, zorder=0)
    ax.axhline(-180, color="0.8", lw=0.8, zorder=0)
    ax.legend(loc="upper left", frameon=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    """Simulate, print a few frames and write the picture."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("docs/spin.png"))
    parser.add_argument("--seconds", type=float, default=4.0)
    args = parser.parse_args(argv)
    times, naive, filtered = simulate(args.seconds)
    print("  time   naive x   filtered x")
    for n in range(0, len(times), max(1, len(times) // 8)):
        print(f"{times[n]:6.2f} {naive[n, 0]:9.1f} {filtered[n, 0]:12.1f}")
    plot(times, naive, filtered, RATE, args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
