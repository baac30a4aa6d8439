"""The parsed form of a BVH file: :class:`Joint` and :class:`Motion`.

A :class:`Motion` keeps the file's original bytes and where each frame's line is, so a writer
can reproduce the file byte for byte and rewrite only the values that change.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Joint:
    """One ROOT or JOINT of the hierarchy.

    Attributes
    ----------
    name : str
        The joint name as written (rest of the ROOT/JOINT line).
    index : int
        Position in :attr:`Motion.joints` (depth-first file order).
    parent : int or None
        Index of the parent joint; None for a root.
    offset : tuple of float
        The OFFSET of the joint.
    channels : tuple of str
        Channel names in file order, canonical spelling (``"Zrotation"``).
    columns : tuple of int
        Column of each channel in the frame table :attr:`Motion.values`.
    rotation_columns : tuple of int
        Columns of the rotation channels, in channel order.
    seq : str or None
        ``channels_to_seq(channels)``: e.g. ``"ZXY"`` for ``Zrotation Xrotation Yrotation``,
        i.e. ``R = Rz(a) @ Rx(b) @ Ry(c)`` with angles in channel order (uppercase =
        intrinsic). None for joints with fewer than three rotation channels.
    end_site : tuple of float or None
        The OFFSET of the joint's End Site, if it has one.
    line : int
        1-based line of the ROOT/JOINT keyword.
    """

    name: str
    index: int
    parent: int | None
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    columns: tuple[int, ...]
    rotation_columns: tuple[int, ...]
    seq: str | None
    end_site: tuple[float, float, float] | None = None
    line: int = 0

    @property
    def position_columns(self) -> tuple[int, ...]:
        """Columns of the position channels, in channel order."""
        pairs = zip(self.columns, self.channels, strict=True)
        return tuple(column for column, name in pairs if name.endswith("position"))


@dataclass(frozen=True, eq=False)
class Motion:
    """A BVH file: hierarchy, frame table and the original text.

    Attributes
    ----------
    joints : tuple of Joint
        Every ROOT and JOINT in file order.
    values : ndarray, shape (frames, channels)
        The frame table, float64, read-only; rotations in degrees as in the file.
    frame_time : float
        Seconds per frame.
    source : str
        File name (or ``"<string>"``) used in error messages.
    data : bytes
        The file's bytes, unchanged.
    data_start : int
        Offset in ``data`` of the first byte after the ``Frame Time`` line.
    frame_spans : ndarray, shape (frames, 2)
        Start and end offsets (end excludes the newline) of each frame's line in ``data``.
    frame_lines : ndarray, shape (frames,)
        1-based line number of each frame.
    warnings : tuple of str
        What the reader accepted but a stricter one would not, one ``file:line: ...`` message
        each: a ``Frames:`` count off by one (``parse_bvh(..., strict=True)`` refuses it).
        Empty for a clean file. Nothing is printed; the application decides.
    """

    joints: tuple[Joint, ...]
    values: np.ndarray
    frame_time: float
    source: str
    data: bytes = field(repr=False)
    data_start: int = field(repr=False)
    frame_spans: np.ndarray = field(repr=False)
    frame_lines: np.ndarray = field(repr=False)
    warnings: tuple[str, ...] = ()

    @property
    def frame_count(self) -> int:
        """Number of frames."""
        return int(self.values.shape[0])

    @property
    def channel_count(self) -> int:
        """Number of channels (columns of :attr:`values`)."""
        return int(self.values.shape[1])

    @property
    def newline(self) -> str:
        r"""The file's line ending: ``"\r\n"`` or ``"\n"``."""
        end = self.data.find(b"\n")
        return "\r\n" if end > 0 and self.data[end - 1 : end] == b"\r" else "\n"

    @property
    def text(self) -> str:
        """The file as text (undecodable bytes kept as surrogates, so nothing is lost)."""
        return self.data.decode("utf-8", "surrogateescape")

    def joint(self, name: str) -> Joint:
        """Return the first joint called ``name``; ``KeyError`` listing the names if none."""
        for joint in self.joints:
            if joint.name == name:
                return joint
        names = ", ".join(j.name for j in self.joints)
        raise KeyError(f"no joint named {name!r}; joints: {names}")

    def __repr__(self) -> str:
        return (
            f"Motion(source={self.source!r}, joints={len(self.joints)}, "
            f"frames={self.frame_count}, channels={self.channel_count}, "
            f"frame_time={self.frame_time!r})"
        )
