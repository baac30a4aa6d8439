"""Before/after pictures of Euler-angle curves (matplotlib, imported only when a plot is drawn).

matplotlib is an optional dependency: ``pip install 'eulerfilter[plot]'``. Figures are drawn
on the Agg canvas directly (no pyplot, no global backend switch), so plotting works without a
display and does not disturb a caller's own matplotlib setup.

Each joint gets one row of two panels, *before* (as read or as converted naively) and *after*
(repaired), with the frames that changed marked along the bottom and the frames near gimbal
lock shaded.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ._atomic import atomic_output

#: The message shown when matplotlib is missing.
INSTALL_HINT = "plotting needs matplotlib: pip install 'eulerfilter[plot]'"

_CHANGED_COLOR = "#d62728"
_LOCK_COLOR = "0.82"
_CURVE_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c")
_ORDINALS = ("1st", "2nd", "3rd")


class MissingMatplotlibError(ImportError):
    """matplotlib is not installed; the message says how to install it."""


@dataclass(frozen=True)
class JointCurves:
    """One joint's rotation curves before and after repair.

    Attributes
    ----------
    name : str
        The joint name, shown in the row title.
    order : str
        The rotation order, e.g. ``"ZXY"`` (BVH ``Zrotation Xrotation Yrotation``: angles in
        channel order, ``R = Rz(a) @ Rx(b) @ Ry(c)``), or the axis letters of a joint with fewer
        than three rotation channels.
    before, after : ndarray, shape (frames, k)
        Angles in degrees, ``k`` = ``len(order)`` curves in channel order.
    labels : tuple of str, optional
        One legend label per curve; default ``"Z (1st)"``, ``"X (2nd)"``...
    near_lock : ndarray of bool, shape (frames,), optional
        Frames near gimbal lock, shaded.
    """

    name: str
    order: str
    before: np.ndarray
    after: np.ndarray
    labels: tuple[str, ...] | None = None
    near_lock: np.ndarray | None = None

    @property
    def changed(self) -> np.ndarray:
        """Frames where any of the joint's values changed, shape (frames,)."""
        return (np.asarray(self.before) != np.asarray(self.after)).any(axis=1)

    def curve_labels(self) -> tuple[str, ...]:
        """Return the legend labels: :attr:`labels`, or each axis letter and its place.

        Examples
        --------
        >>> JointCurves("Hips", "ZXY", np.zeros((1, 3)), np.zeros((1, 3))).curve_labels()
        ('Z (1st)', 'X (2nd)', 'Y (3rd)')
        """
        if self.labels is not None:
            return tuple(self.labels)
        return tuple(f"{axis} ({_ORDINALS[i]})" for i, axis in enumerate(self.order))


def load_matplotlib():
    """Import matplotlib's Figure and Agg canvas, or raise :class:`MissingMatplotlibError`.

    Examples
    --------
    >>> Figure, FigureCanvasAgg = load_matplotlib()
    >>> Figure.__name__
    'Figure'
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise MissingMatplotlibError(INSTALL_HINT) from exc
    return Figure, FigureCanvasAgg


def frame_runs(mask) -> list[tuple[int, int]]:
    """Find the runs of consecutive True frames, as ``(first, last)`` pairs.

    Examples
    --------
    >>> frame_runs([False, True, True, False, True])
    [(1, 2), (4, 4)]
    """
    mask = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[False], mask, [False]]).astype(np.int8))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(int(s), int(e)) for s, e in zip(starts, ends, strict=True)]


def _mark_frames(ax, mask, color, height, label) -> None:
    """Mark runs of frames: a band across the bottom ``height`` of the panel (axes fraction)."""
    spans = [(first - 0.5, last - first + 1) for first, last in frame_runs(mask)]
    ax.broken_barh(spans, (0.0, height), transform=ax.get_xaxis_transform(), color=color,
                   linewidth=0, label=label)


def _angle_ticks(ax) -> None:
    """Ticks at multiples of 90 degrees, where wraps and flips land, unless the range is huge."""
    from matplotlib.ticker import MultipleLocator

    low, high = ax.get_ylim()
    if high - low <= 600:
        ax.yaxis.set_major_locator(MultipleLocator(90 if high - low > 200 else 45))
    elif high - low <= 1500:
        ax.yaxis.set_major_locator(MultipleLocator(180))


def _draw_panel(ax, curves: JointCurves, values: np.ndarray, title: str) -> None:
    frames = np.arange(values.shape[0])
    if curves.near_lock is not None and np.any(curves.near_lock):
        _mark_frames(ax, curves.near_lock, _LOCK_COLOR, 1.0, "near gimbal lock")
    for k, label in enumerate(curves.curve_labels()):
        ax.plot(frames, values[:, k], color=_CURVE_COLORS[k], linewidth=1.6, label=label)
    _angle_ticks(ax)
    if curves.changed.any():
        # The band sits in a margin added below the curves, so it never hides them.
        low, high = ax.get_ylim()
        ax.set_ylim(low - 0.07 * (high - low), high)
        _mark_frames(ax, curves.changed, _CHANGED_COLOR, 0.04, "changed frames")
    ax.set_title(title, fontsize=11)
    ax.set_xlabel("frame")
    ax.set_ylabel(f"{curves.order} angles (degrees)")
    ax.set_xlim(-0.5, max(values.shape[0] - 0.5, 0.5))
    ax.grid(True, color="0.9", linewidth=0.8)
    ax.set_axisbelow(True)


def plot_joints(joints, path, *, title: str, before_title: str = "before",
                after_title: str = "after repair") -> None:
    """Draw one row of before/after panels per joint and write a PNG atomically.

    Parameters
    ----------
    joints : sequence of JointCurves
        The joints to draw, top to bottom.
    path : str or path-like
        The PNG to write (replaced atomically: a reader never sees a partial file).
    title : str
        The figure title, e.g. the file name.
    before_title, after_title : str, optional
        Panel titles (after the joint name) of the left and right column.

    Raises
    ------
    MissingMatplotlibError
        If matplotlib is not installed (the message gives the install command).

    Examples
    --------
    >>> import os, tempfile
    >>> before = np.array([[170.0, 0, 0], [-175.0, 0, 0], [-160.0, 0, 0]])
    >>> after = np.array([[170.0, 0, 0], [185.0, 0, 0], [200.0, 0, 0]])
    >>> path = os.path.join(tempfile.mkdtemp(), "curves.png")
    >>> plot_joints([JointCurves("Hips", "ZXY", before, after)], path, title="example")
    >>> png_size(path)[0]
    1300
    """
    Figure, FigureCanvasAgg = load_matplotlib()
    joints = list(joints)
    if not joints:
        raise ValueError("joints: expected at least one joint to plot, got none")
    figure = Figure(figsize=(13, 1.0 + 3.3 * len(joints)), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(joints), 2, squeeze=False)
    for row, curves in zip(axes, joints, strict=True):
        n_changed = int(curves.changed.sum())
        frames = len(curves.after)
        heading = f"{curves.name} ({curves.order})"
        _draw_panel(row[0], curves, np.asarray(curves.before), f"{heading}: {before_title}")
        _draw_panel(row[1], curves, np.asarray(curves.after),
                    f"{heading}: {after_title} ({n_changed} of {frames} frames changed)")
        # One legend per row: the curves, then the markings, each once.
        entries = dict(zip(*reversed(row[1].get_legend_handles_labels()), strict=True))
        for label, handle in zip(*reversed(row[0].get_legend_handles_labels()), strict=True):
            entries.setdefault(label, handle)
        order = [*curves.curve_labels(), "changed frames", "near gimbal lock"]
        labels = [label for label in order if label in entries]
        row[1].legend([entries[label] for label in labels], labels, loc="upper left",
                      bbox_to_anchor=(1.01, 1.0), fontsize=10, frameon=False)
    figure.suptitle(title, fontsize=13)
    with atomic_output(path, "wb") as file:
        figure.savefig(file, format="png")


def png_size(path: str | os.PathLike) -> tuple[int, int]:
    """Width and height in pixels of a PNG file, read from its header.

    Raises
    ------
    ValueError
        If the file does not start with the PNG signature.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "a.png")
    >>> plot_joints([JointCurves("J", "XYZ", np.zeros((2, 3)), np.zeros((2, 3)))], path,
    ...             title="t")
    >>> png_size(path)
    (1300, 430)
    """
    with open(path, "rb") as file:
        head = file.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
