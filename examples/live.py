"""A rotation manipulator: drag to turn a box (a trackball), read its Euler angles live.

Run: ``python examples/live.py`` (needs matplotlib, ``pip install 'eulerfilter[plot]'``, and
a display), or ``python examples/live.py --snapshot docs/live.png`` to script a drag and save
a picture without a display. Where matplotlib has no window to open (no display, or a
non-interactive backend such as Agg), the plain command says so, scripts the drag and writes
``live.png`` in the current folder instead.

Dragging with the mouse rotates the box about the axis perpendicular to the drag (a virtual
trackball). Two read-outs show its orientation as "xyz" Euler angles in degrees: the naive
``quat_to_euler(q, "xyz")`` (canonical ranges, so it jumps by 360 at +-180 and flips all three
angles when y passes 90) and ``EulerFilter.update(q)`` (each triplet the closest to the one
before, so the numbers move as the box does). The strip chart below keeps their history.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from eulerfilter import EulerFilter, euler_to_matrix, quat_to_euler

SEQ = "xyz"
HISTORY = 400
#: matplotlib backends that draw to files only: ``plt.show()`` opens no window with them.
FILE_BACKENDS = {"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"}
#: Where the picture goes when no window can be opened.
HEADLESS_SNAPSHOT = Path("live.png")

#: The box: half-extents and its 12 edges as pairs of corner indices.
HALF = np.array([1.0, 0.6, 0.35])
CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * HALF
EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8)
         if np.count_nonzero(CORNERS[a] != CORNERS[b]) == 1]


def sphere_point(x: float, y: float) -> np.ndarray:
    """Lift a screen point (unit disc coordinates) onto the trackball (Bell's sphere)."""
    r2 = x * x + y * y
    z = math.sqrt(1.0 - r2) if r2 <= 0.5 else 0.5 / math.sqrt(r2)  # sphere, then hyperbola
    p = np.array([x, y, z])
    return p / np.linalg.norm(p)


def drag_rotation(start, end) -> np.ndarray:
    """Scalar-last quaternion turning ``start`` onto ``end`` (screen points) on the ball."""
    p, q = sphere_point(*start), sphere_point(*end)
    axis = np.cross(p, q)
    s = np.linalg.norm(axis)
    if s == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    angle = 2.0 * math.atan2(s, float(np.dot(p, q)))  # twice the arc: a livelier ball
    return np.append(math.sin(angle / 2) * axis / s, math.cos(angle / 2))


def multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-last quaternions."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return np.array([
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    ])


class Manipulator:
    """The orientation, its two read-outs and the figure that shows them."""

    def __init__(self, figure, *, live: bool = True):
        """Lay out the box view, the read-outs and the strip chart on ``figure``.

        ``live``: redraw after every rotation (off for a scripted drag, drawn once at the end).
        """
        self.figure = figure
        self.live = live
        self.quat = np.array([0.0, 0.0, 0.0, 1.0])
        self.filter = EulerFilter(SEQ, degrees=True)
        self.naive_history: list[np.ndarray] = []
        self.filtered_history: list[np.ndarray] = []
        self.last = None

        grid = figure.add_gridspec(2, 2, height_ratios=[3, 2], width_ratios=[1, 1.25])
        self.view = figure.add_subplot(grid[0, 0])
        self.view.set(xlim=(-1.4, 1.4), ylim=(-1.4, 1.4), aspect="equal", xticks=[], yticks=[])
        self.view.set_title("drag to rotate")
        self.edges = [self.view.plot([], [], color="0.2", lw=1.6)[0] for _ in EDGES]
        self.axes = [self.view.plot([], [], color=c, lw=2.5)[0]
                     for c in ("tab:red", "tab:green", "tab:blue")]
        text = figure.add_subplot(grid[0, 1])
        text.axis("off")
        self.naive_text = text.text(0.0, 0.68, "", family="monospace", fontsize=11,
                                    color="tab:red", va="top")
        self.filtered_text = text.text(0.0, 0.30, "", family="monospace", fontsize=11,
                                       color="tab:blue", va="top")
        self.chart = figure.add_subplot(grid[1, :])
        self.chart.set(xlabel="drag events", ylabel="degrees")
        self.chart_lines = []
        for n, letter in enumerate(SEQ):
            colour = ("tab:red", "tab:green", "tab:blue")[n]
            self.chart_lines.append(self.chart.plot([], [], color=colour, lw=1.0, ls="--",
                                                    label=f"{letter} naive")[0])
            self.chart_lines.append(self.chart.plot([], [], color=colour, lw=2.0,
                                                    label=f"{letter} EulerFilter")[0])
        self.chart.legend(ncol=3, fontsize=8, loc="upper left", frameon=False)
        self.record()
        self.draw()

    # --------------------------------------------------------------- the model

    def rotate(self, start, end) -> None:
        """Apply the trackball rotation of a drag from ``start`` to ``end`` (screen units)."""
        self.quat = multiply(drag_rotation(start, end), self.quat)
        self.quat /= np.linalg.norm(self.quat)
        self.record()

    def record(self) -> None:
        """Read the orientation out both ways and redraw."""
        self.naive_history.append(quat_to_euler(self.quat, SEQ, degrees=True))
        self.filtered_history.append(self.filter.update(self.quat))
        del self.naive_history[:-HISTORY], self.filtered_history[:-HISTORY]
        if self.live:
            self.draw()

    # --------------------------------------------------------------- the view

    def draw(self) -> None:
        """Project the box (screen x right, y up, z to the viewer) and refresh the texts."""
        naive, filtered = self.naive_history[-1], self.filtered_history[-1]
        matrix = euler_to_matrix(filtered, SEQ, degrees=True)
        corners = CORNERS @ matrix.T
        for line, (a, b) in zip(self.edges, EDGES, strict=True):
            line.set_data(corners[[a, b], 0], corners[[a, b], 1])
        for n, line in enumerate(self.axes):
            tip = matrix[:, n] * 1.3
            line.set_data([0.0, tip[0]], [0.0, tip[1]])
        self.naive_text.set_text("naive quat_to_euler\n" + self.format(naive))
        self.filtered_text.set_text("EulerFilter.update\n" + self.format(filtered))
        naive_h, filtered_h = np.array(self.naive_history), np.array(self.filtered_history)
        steps = np.arange(len(naive_h))
        for n in range(3):
            self.chart_lines[2 * n].set_data(steps, naive_h[:, n])
            self.chart_lines[2 * n + 1].set_data(steps, filtered_h[:, n])
        self.chart.relim()
        self.chart.autoscale_view()
        self.figure.canvas.draw_idle()

    @staticmethod
    def format(angles) -> str:
        """Three angles as ``x = ...`` lines."""
        return "\n".join(f"  {letter} = {value:8.1f}" for letter, value in zip(SEQ, angles,
                                                                                  strict=True))

    # --------------------------------------------------------------- the mouse

    def screen(self, event):
        """Mouse position in the view's data units (the ball has radius 1), or None."""
        if event.inaxes is not self.view or event.xdata is None:
            return None
        return (event.xdata, event.ydata)

    def on_press(self, event) -> None:
        """Start a drag."""
        self.last = self.screen(event)

    def on_motion(self, event) -> None:
        """Rotate by the mouse's move since the last event."""
        point = self.screen(event)
        if self.last is None or point is None:
            return
        self.rotate(self.last, point)
        self.last = point

    def on_release(self, event) -> None:
        """End the drag."""
        self.last = None


def scripted_drag(manipulator: Manipulator) -> None:
    """Drag right (about y, past 90 degrees), then up (about x, a turn), then diagonally.

    About y the naive read-out flips x and z by 180 at y = 90; the long drag upwards turns
    the box about x through +-180, where the naive x angle jumps by 360.
    """
    for _ in range(45):  # about y (the vertical screen axis): 45 * 2.4 degrees
        manipulator.rotate((-0.01, 0.0), (0.011, 0.0))
    for _ in range(80):  # about x: 80 * 4.6 degrees, a turn
        manipulator.rotate((0.0, -0.02), (0.0, 0.02))
    for _ in range(40):  # a diagonal drag
        manipulator.rotate((-0.01, -0.01), (0.012, 0.008))


def main(argv: list[str] | None = None) -> None:
    """Open the window, or script a drag and save it with ``--snapshot PATH``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--snapshot", type=Path, metavar="PATH",
                        help="script a drag and save a PNG instead of opening a window")
    args = parser.parse_args(argv)
    import matplotlib

    if args.snapshot is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend().lower()
    if args.snapshot is None and backend in FILE_BACKENDS:
        print(f"no window to open (matplotlib backend {backend!r}: no display?); scripting "
              f"a drag and saving it as {HEADLESS_SNAPSHOT} instead (--snapshot PATH names "
              "the file)")
        args.snapshot = HEADLESS_SNAPSHOT

    figure = plt.figure(figsize=(9, 6.5), layout="constrained")
    manipulator = Manipulator(figure, live=args.snapshot is None)
    if args.snapshot is not None:
        scripted_drag(manipulator)
        manipulator.draw()
        args.snapshot.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(args.snapshot, dpi=100)
        plt.close(figure)
        print(f"wrote {args.snapshot}")
        return
    figure.canvas.mpl_connect("button_press_event", manipulator.on_press)
    figure.canvas.mpl_connect("motion_notify_event", manipulator.on_motion)
    figure.canvas.mpl_connect("button_release_event", manipulator.on_release)
    plt.show()


if __name__ == "__main__":
    main()
