"""Before/after pictures of Euler-angle curves (matplotlib, imported only when a plot is drawn).

matplotlib is an optional dependency: ``pip install 'eulerfilter[plot]'``. Figures are drawn
on the Agg canvas directly (no pyplot, no global backend switch), so plotting works without a
display and does not disturb a caller's own matplotlib setup.

Each joint gets one row of two panels, *before* (as read or as converted naively) and *after*
(repaired), on one y-range, with the frames that change marked along the bottom and the
frames near gimbal lock shaded. Curves are coloured by axis as in every animation package
(X red, Y green, Z blue) whatever their place in the rotation order; the changed-frame marks
use a colour that is not an axis colour. Names are drawn as given (callers escape bytes that
are not text).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._atomic import atomic_output

if TYPE_CHECKING:  # matplotlib is optional: imported when a picture is drawn
    from matplotlib.axes import Axes
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

#: The message shown when matplotlib is missing.
INSTALL_HINT = "plotting needs matplotlib: pip install 'eulerfilter[plot]'"

#: Curve colour of each rotation axis (the convention of Blender, Maya, Houdini...).
AXIS_COLORS = {"X": "#d62728", "Y": "#2ca02c", "Z": "#1f77b4"}
#: Colour of the changed-frame marks: dark grey, not an axis colour.
CHANGED_COLOR = "#303030"
_LOCK_COLOR = "0.85"
_ORDINALS = ("1st", "2nd", "3rd")


class MissingMatplotlibError(ImportError):
    """matplotlib is not installed; the message says how to install it."""


@dataclass(frozen=True)
class JointCurves:
    """One joint's rotation curves before and after repair.

    Attributes
    ----------
    name : str
        The joint name (or a USD attribute path), shown in the row title.
    order : str
        The rotation order, e.g. ``"ZXY"`` (BVH ``Zrotation Xrotation Yrotation``, angles in
        channel order) or ``"zxy"`` (USD ``rotateZXY``; see Conventions), or the axis letters
        of a joint with fewer than three rotation channels. Each curve takes its axis colour.
    before, after : ndarray, shape (frames, k)
        Angles in degrees, ``k`` = ``len(order)`` curves in channel order.
    labels : tuple of str, optional
        One legend label per curve; default ``"Z (1st)"``, ``"X (2nd)"``...
    near_lock : ndarray of bool, shape (frames,), optional
        Frames near gimbal lock, shaded.
    times : ndarray, shape (frames,), optional
        Where each frame lies on the horizontal axis, increasing (USD time codes, glTF
        seconds); default: the frame numbers 0, 1, 2... With times, the panel titles count
        samples rather than frames.
    time_label : str, optional
        The horizontal axis label (default ``"frame"``).
    """

    name: str
    order: str
    before: np.ndarray
    after: np.ndarray
    labels: tuple[str, ...] | None = None
    near_lock: np.ndarray | None = None
    times: np.ndarray | None = None
    time_label: str = "frame"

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
        return tuple(f"{axis.upper()} ({_ORDINALS[i]})" for i, axis in enumerate(self.order))

    def positions(self) -> np.ndarray:
        """Return where each frame lies on the horizontal axis: :attr:`times` or 0, 1, 2...

        Examples
        --------
        >>> JointCurves("Hips", "Z", np.zeros((3, 1)), np.zeros((3, 1))).positions()
        array([0., 1., 2.])
        """
        if self.times is not None:
            return np.asarray(self.times, dtype=np.float64)
        return np.arange(len(self.after), dtype=np.float64)


def load_matplotlib() -> tuple[type[Figure], type[FigureCanvasAgg]]:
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


def frame_runs(mask: ArrayLike) -> list[tuple[int, int]]:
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


def supported_formats() -> tuple[str, ...]:
    """Return the file extensions (without dot) matplotlib can write, e.g. png, svg, pdf.

    Examples
    --------
    >>> {"png", "svg", "pdf"} <= set(supported_formats())
    True
    """
    _, FigureCanvasAgg = load_matplotlib()
    return tuple(sorted(FigureCanvasAgg.get_supported_filetypes()))


def curve_style(order: str, k: int) -> tuple[str, str]:
    """Return ``(colour, line style)`` of curve ``k``: its axis colour, dashed on a repeat.

    Examples
    --------
    >>> curve_style("ZXY", 0), curve_style("zxz", 2)
    (('#1f77b4', '-'), ('#1f77b4', '--'))
    """
    axis = order[k].upper()
    repeated = axis in order[:k].upper()
    return AXIS_COLORS[axis], ("--" if repeated else "-")


def frame_edges(positions: ArrayLike) -> np.ndarray:
    """Return the edges of the cells around each frame: midpoints, half a step at both ends.

    Examples
    --------
    >>> frame_edges([0.0, 1.0, 2.0]).tolist()
    [-0.5, 0.5, 1.5, 2.5]
    >>> frame_edges([10.0, 10.5, 12.5]).tolist()
    [9.75, 10.25, 11.5, 13.5]
    >>> frame_edges([7.0]).tolist()
    [6.5, 7.5]
    """
    x = np.asarray(positions, dtype=np.float64)
    if x.size < 2:
        return np.concatenate([x - 0.5, x + 0.5])
    middle = (x[1:] + x[:-1]) / 2
    return np.concatenate([[x[0] - (x[1] - x[0]) / 2], middle, [x[-1] + (x[-1] - x[-2]) / 2]])


def _mark_frames(ax: Axes, edges: np.ndarray, mask: ArrayLike, color: str, height: float,
                 label: str) -> None:
    """Mark runs of frames: a band across the bottom ``height`` of the panel (axes fraction)."""
    spans = [(edges[first], edges[last + 1] - edges[first]) for first, last in frame_runs(mask)]
    ax.broken_barh(spans, (0.0, height), transform=ax.get_xaxis_transform(), color=color,
                   linewidth=0, label=label)


def _angle_ticks(ax: Axes) -> None:
    """Ticks at multiples of 90 degrees, where wraps and flips land, unless the range is huge."""
    from matplotlib.ticker import MultipleLocator

    low, high = ax.get_ylim()
    if high - low <= 600:
        ax.yaxis.set_major_locator(MultipleLocator(90 if high - low > 200 else 45))
    elif high - low <= 1500:
        ax.yaxis.set_major_locator(MultipleLocator(180))


def _y_range(curves: JointCurves) -> tuple[float, float]:
    """One range for both panels of a joint: both curves fit, 5% headroom, never empty."""
    values = np.concatenate([np.ravel(curves.before), np.ravel(curves.after)])
    values = values[np.isfinite(values)]
    low, high = (float(values.min()), float(values.max())) if values.size else (-1.0, 1.0)
    pad = 0.05 * (high - low) if high > low else 1.0
    return low - pad, high + pad


def _draw_panel(ax: Axes, curves: JointCurves, values: np.ndarray, title: str,
                ylim: tuple[float, float]) -> None:
    frames = curves.positions()
    edges = frame_edges(frames)
    if curves.near_lock is not None and np.any(curves.near_lock):
        _mark_frames(ax, edges, curves.near_lock, _LOCK_COLOR, 1.0, "near gimbal lock")
    for k, label in enumerate(curves.curve_labels()):
        color, style = curve_style(curves.order, k)
        ax.plot(frames, values[:, k], color=color, linestyle=style, linewidth=1.6, label=label)
    ax.set_ylim(*ylim)
    _angle_ticks(ax)
    if curves.changed.any():
        # The band sits in a margin added below the curves, so it never hides them.
        low, high = ax.get_ylim()
        ax.set_ylim(low - 0.07 * (high - low), high)
        _mark_frames(ax, edges, curves.changed, CHANGED_COLOR, 0.04, "changed frames")
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(curves.time_label)
    ax.set_ylabel(f"{curves.order} angles (degrees)")
    ax.set_xlim(edges[0], edges[-1])
    ax.grid(True, color="0.9", linewidth=0.8)
    ax.set_axisbelow(True)


def plot_joints(joints: Iterable[JointCurves], path: str | os.PathLike[str], *, title: str,
                before_title: str = "before", after_title: str = "after repair") -> Figure:
    """Draw one row of before/after panels per joint and write the picture atomically.

    Parameters
    ----------
    joints : sequence of JointCurves
        The joints to draw, top to bottom.
    path : str or path-like
        The picture to write, in the format its extension names (any of
        :func:`supported_formats`: ``.png``, ``.svg``, ``.pdf``...); its folder must exist. It
        is replaced atomically: a reader never sees a partial file.
    title : str
        The figure title, e.g. the file name.
    before_title, after_title : str, optional
        Panel titles (after the joint name) of the left and right column. The left one gets
        the number of frames (samples, for curves with ``times``) the repair changes, the
        right one the count of all frames.

    Returns
    -------
    matplotlib.figure.Figure
        The figure written (two axes per joint, row by row), for callers that look inside.

    Raises
    ------
    MissingMatplotlibError
        If matplotlib is not installed (the message gives the install command).
    ValueError
        If there is no joint, or matplotlib cannot write the extension of ``path``.

    Examples
    --------
    >>> import os, tempfile
    >>> before = np.array([[170.0, 0, 0], [-175.0, 0, 0], [-160.0, 0, 0]])
    >>> after = np.array([[170.0, 0, 0], [185.0, 0, 0], [200.0, 0, 0]])
    >>> path = os.path.join(tempfile.mkdtemp(), "curves.svg")
    >>> figure = plot_joints([JointCurves("Hips", "ZXY", before, after)], path, title="example")
    >>> Path(path).read_text().count("<svg")
    1
    """
    Figure, FigureCanvasAgg = load_matplotlib()
    joints = list(joints)
    if not joints:
        raise ValueError("joints: expected at least one joint to plot, got none")
    kind = Path(path).suffix.lower().lstrip(".")
    if kind not in FigureCanvasAgg.get_supported_filetypes():
        raise ValueError(
            f"path: expected a picture extension ({', '.join(supported_formats())}), "
            f"got {os.fspath(path)!r}"
        )
    figure = Figure(figsize=(13, 1.0 + 3.3 * len(joints)), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(joints), 2, squeeze=False)
    for row, curves in zip(axes, joints, strict=True):
        n_changed = int(curves.changed.sum())
        frames = len(curves.after)
        heading = f"{curves.name} ({curves.order})"
        ylim = _y_range(curves)
        noun = "frame" if curves.times is None else "sample"
        will = f"{noun} fix will change" if n_changed == 1 else f"{noun}s fix will change"
        _draw_panel(row[0], curves, np.asarray(curves.before),
                    f"{heading}: {before_title} ({n_changed} {will})", ylim)
        _draw_panel(row[1], curves, np.asarray(curves.after),
                    f"{heading}: {after_title} ({n_changed} of {frames} {noun}s changed)", ylim)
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
        figure.savefig(file, format=kind)
    return figure
