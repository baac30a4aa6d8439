"""Small before/after pictures of a curve: its values thinned to a few hundred frames.

A report's page (``--report R.html``) draws, for each flagged file, its worst curves before
and after the repair. What it draws is a :class:`Sketch`: plain tuples, small enough to
travel back from a worker process with the file's summary, made by :func:`sketch_curve` from
any curve of any format (a BVH joint's channels, a USD rotate op's angles, a glTF channel's
quaternion components).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Sketch:
    """A curve before and after the repair, thinned for a small picture.

    Attributes
    ----------
    joint, seq : str, str or None
        The curve (joint, attribute, channel) and how its columns read: a rotation
        sequence, one axis letter, ``"xyzw"`` for quaternion components, or None for a
        joint of one or two channels.
    frames : tuple of int or float
        The frames kept (at most a few hundred, evenly spread, first and last included):
        frame numbers, key indices or time codes.
    before, after : tuple of tuple of float
        Per column, the values at ``frames``.
    unit : str
        What ``frames`` count: ``"frames"``, ``"time codes"`` or ``"keys"``.

    Examples
    --------
    >>> sketch = Sketch("Hips", "ZYX", (0, 1), ((170.0, -175.0),), ((170.0, 185.0),))
    >>> sketch.unit, sketch.after[0]
    ('frames', (170.0, 185.0))
    """

    joint: str
    seq: str | None
    frames: tuple[float, ...]
    before: tuple[tuple[float, ...], ...]
    after: tuple[tuple[float, ...], ...]
    unit: str = "frames"


def thinned(frames: int, points: int = 200) -> np.ndarray:
    """Return at most ``points`` frame indices of ``range(frames)``, evenly spread, ends kept.

    Examples
    --------
    >>> thinned(10, 4).tolist(), thinned(3).tolist()
    ([0, 3, 6, 9], [0, 1, 2])
    """
    return np.unique(np.linspace(0, frames - 1, min(points, frames)).round().astype(int))


def sketch_curve(name: str, seq: str | None, before, after, times=None, *, points: int = 200,
                 digits: int = 3, unit: str = "frames") -> Sketch:
    """Return the sketch of one curve: ``before`` and ``after`` at ``points`` frames.

    Parameters
    ----------
    name : str
        The curve, as the report names it.
    seq : str or None
        How the columns read (see :class:`Sketch`).
    before, after : array_like, shape (frames, columns)
        The values read and the values written.
    times : sequence, optional
        The time of each frame (time codes); default the frame indices.
    points : int, optional
        Frames kept, evenly spread.
    digits : int, optional
        Decimals kept of each value (3 for degrees, 5 for quaternion components).
    unit : str, optional
        What the frames count (see :class:`Sketch`).

    Examples
    --------
    >>> sketch = sketch_curve("Lid", "x", [[170.0], [-175.0]], [[170.0], [185.0]],
    ...                       times=[0.0, 0.5])
    >>> sketch.frames, sketch.before, sketch.after
    ((0, 0.5), ((170.0, -175.0),), ((170.0, 185.0),))
    """
    old = np.asarray(before, dtype=float)
    new = np.asarray(after, dtype=float)
    kept = thinned(len(old), points)
    at = kept.tolist() if times is None else [times[k] for k in kept.tolist()]
    return Sketch(name, seq, tuple(time_code(t) for t in at),
                  tuple(tuple(map(float, row)) for row in old[kept].T.round(digits)),
                  tuple(tuple(map(float, row)) for row in new[kept].T.round(digits)), unit)


def time_code(t) -> float:
    """Return a time as a report shows it: an int where it is a whole number.

    Examples
    --------
    >>> time_code(24.0), time_code(0.5)
    (24, 0.5)
    """
    return int(t) if float(t).is_integer() else float(t)
