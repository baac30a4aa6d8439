"""Write BVH: the bytes of a parsed or repaired motion (atomically), or a brand-new file."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..checks import MAX_ANGLE, as_float_array
from ..fileio import atomic_output
from .channels import canonical_channel
from .errors import BvhError
from .model import Joint, Motion

if TYPE_CHECKING:
    import numpy.typing as npt

    from .repair import RepairResult

#: Most decimals :func:`format_bvh` writes (float64 holds about 17 significant digits).
MAX_DECIMALS = 20


@dataclass(frozen=True)
class JointSpec:
    """A joint to write with :func:`format_bvh`.

    Attributes
    ----------
    name : str
        Joint name (no line breaks, not ``"{"``).
    parent : int, str or None
        Index (in the list given to :func:`format_bvh`) or name of the parent, listed
        earlier; None for a root.
    offset : tuple of float
        OFFSET relative to the parent.
    channels : tuple of str
        Channel names in frame-column order, e.g.
        ``("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")``.
    end_site : tuple of float or None
        OFFSET of an End Site, written after the children.
    """

    name: str
    parent: int | str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    channels: tuple[str, ...] = ()
    end_site: tuple[float, float, float] | None = None


def bvh_bytes(motion_or_result: Motion | RepairResult) -> bytes:
    r"""Return the file bytes of a :class:`Motion` or a :class:`RepairResult` (its repaired motion).

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh
    >>> text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n}\n" \
    ...        "MOTION\nFrames: 1\nFrame Time: 1\n0\n"
    >>> bvh_bytes(parse_bvh(text)) == text.encode()
    True
    """
    motion = getattr(motion_or_result, "motion", motion_or_result)
    if not isinstance(motion, Motion):
        raise TypeError(
            f"expected a Motion or a RepairResult, got {type(motion_or_result).__name__}"
        )
    return motion.data


def render_bvh(motion_or_result: Motion | RepairResult) -> str:
    r"""Return the file text of a :class:`Motion` or :class:`RepairResult` (see :func:`bvh_bytes`).

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh
    >>> text = "HIERARCHY\r\nROOT A\r\n{\r\nOFFSET 0 0 0\r\nCHANNELS 1 Zrotation\r\n" \
    ...        "}\r\nMOTION\r\nFrames: 1\r\nFrame Time: 1\r\n0\r\n"
    >>> render_bvh(parse_bvh(text)) == text
    True
    """
    return bvh_bytes(motion_or_result).decode("utf-8", "surrogateescape")


def write_bvh(motion_or_result: Motion | RepairResult, path: str | os.PathLike[str], *,
              follow_links: bool = False) -> None:
    r"""Write a motion (or a repair's result) to ``path`` atomically.

    The bytes go to a temporary file in the destination folder, are flushed to disk, and the
    file is renamed over ``path`` (``os.replace``): readers see the old file or the new one,
    never a partial one, and a failure leaves no temporary file behind. An existing
    destination keeps its permission bits (and its owner and group where the process may
    set them; an ``OutputWarning`` says what could not be kept, and when the file has other
    hard links, which keep the old content).

    Parameters
    ----------
    motion_or_result : Motion or RepairResult
        What to write (a result writes its repaired motion).
    path : str or os.PathLike
        Destination; its folder must exist. A symbolic link there is replaced by the file
        (nothing is written where it points), unless ``follow_links``.
    follow_links : bool, optional
        Write through a symbolic link at ``path`` onto the file it names (an in-place
        repair).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from eulerfilter.bvh import parse_bvh, read_bvh
    >>> text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n}\n" \
    ...        "MOTION\nFrames: 1\nFrame Time: 1\n0\n"
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "out.bvh"
    >>> write_bvh(parse_bvh(text), path)
    >>> path.read_text() == text
    True
    """
    data = bvh_bytes(motion_or_result)
    with atomic_output(path, "wb", follow_links=follow_links) as stream:
        stream.write(data)


def format_bvh(joints: Sequence[JointSpec | Joint], values: npt.ArrayLike, frame_time: float, *,
               decimals: int = 6, indent: str = "\t", newline: str = "\n") -> str:
    r"""Write a brand-new BVH file from a skeleton description and a frame table.

    Signature: ``format_bvh(joints, values, frame_time, *, decimals=6, indent="\t",
    newline="\n") -> str``.

    Parameters
    ----------
    joints : sequence of JointSpec (or anything with the same attributes, e.g. ``Joint``)
        In file order: each joint after its parent. ``parent`` is None for a root, or the
        index or name of an earlier joint. Rotation channels are listed in the order they
        apply: ``Zrotation Xrotation Yrotation`` means ``R = Rz(a) @ Rx(b) @ Ry(c)`` (our
        ``seq = "ZXY"``, uppercase = intrinsic, angles in channel order).
    values : array_like, shape (frames, channels)
        The frame table, columns in the order of the joints' channels; rotations in degrees.
    frame_time : float
        Seconds per frame (> 0).
    decimals : int, optional
        Decimals written for every value and offset, 0 to ``MAX_DECIMALS`` (20).
    indent : str, optional
        One level of indentation (a tab, or spaces).
    newline : str, optional
        ``"\n"`` or ``"\r\n"``.

    Returns
    -------
    str
        The BVH text; :func:`parse_bvh` reads it back.

    Raises
    ------
    BvhError
        For anything :func:`parse_bvh` would refuse or read back differently: an unknown or
        repeated channel, no channel at all, a parent that is not an earlier joint, a name
        with braces or other than single spaces between its words, a table whose width is not
        the channel count, non-finite values or offsets, rotation values beyond +-1e8 degrees.
    TypeError, ValueError
        For ``decimals`` (an int in [0, 20]), ``frame_time``, ``indent`` or ``newline``.

    Examples
    --------
    >>> from eulerfilter.bvh import JointSpec, format_bvh, parse_bvh
    >>> skeleton = [
    ...     JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition",
    ...                                          "Zrotation", "Xrotation", "Yrotation")),
    ...     JointSpec("Spine", "Hips", (0, 10, 0), ("Zrotation", "Xrotation", "Yrotation"),
    ...               end_site=(0, 5, 0)),
    ... ]
    >>> text = format_bvh(skeleton, [[0, 90, 0, 10, 20, 30, 1, 2, 3]], 1 / 30, decimals=2)
    >>> print(text.splitlines()[-1])
    0.00 90.00 0.00 10.00 20.00 30.00 1.00 2.00 3.00
    >>> parse_bvh(text).joints[1].seq
    'ZXY'
    """
    if newline not in ("\n", "\r\n"):
        raise ValueError(f"newline: expected '\\n' or '\\r\\n', got {newline!r}")
    if not isinstance(indent, str) or indent.strip(" \t") or not indent:
        raise ValueError(f"indent: expected spaces or tabs, got {indent!r}")
    if isinstance(decimals, bool) or not isinstance(decimals, (int, np.integer)):
        raise TypeError(f"decimals: expected an int, got {type(decimals).__name__}")
    if not 0 <= decimals <= MAX_DECIMALS:
        raise ValueError(f"decimals: expected an int in [0, {MAX_DECIMALS}], got {decimals!r}")
    if (
        isinstance(frame_time, bool)
        or not isinstance(frame_time, (int, float, np.floating, np.integer))
        or not (math.isfinite(frame_time) and frame_time > 0)
    ):
        raise ValueError(f"frame_time: expected a positive number of seconds, got {frame_time!r}")
    specs = list(joints)
    if not specs:
        raise BvhError("joints: expected at least one joint, got none")
    parents, channels = _resolve(specs)
    offsets = [_triple(spec, "offset", spec.offset) for spec in specs]
    end_sites = [_end_site(spec) for spec in specs]
    table = as_float_array(values, "values")
    width = sum(len(c) for c in channels)
    if width == 0:
        raise BvhError("joints: expected at least one channel in the skeleton, got none")
    if table.ndim != 2 or table.shape[1] != width:
        raise BvhError(
            f"values: expected shape (frames, {width}) (one column per channel), "
            f"got shape {table.shape}"
        )
    if not np.isfinite(table).all():
        row = int(np.argwhere(~np.isfinite(table))[0][0])
        raise BvhError(f"values: expected finite values, got NaN or inf in frame {row}")
    _check_rotations(table, channels, specs)

    def number(x: float) -> str:
        return f"{float(x) + 0.0:.{decimals}f}"

    children: dict[int | None, list[int]] = {}
    for index, parent in enumerate(parents):
        children.setdefault(parent, []).append(index)
    lines = ["HIERARCHY"]
    # Depth first with an explicit stack (any depth): ("open", joint, depth) writes a joint's
    # head and schedules its children and its closing lines.
    stack: list[tuple[bool, int, int]] = [(True, root, 0) for root in children.get(None, [])]
    stack.reverse()
    while stack:
        opening, index, depth = stack.pop()
        pad = indent * depth
        if not opening:
            site = end_sites[index]
            if site is not None:
                lines.append(f"{pad}{indent}End Site")
                lines.append(f"{pad}{indent}{{")
                offset = " ".join(number(x) for x in site)
                lines.append(f"{pad}{indent * 2}OFFSET {offset}")
                lines.append(f"{pad}{indent}}}")
            lines.append(f"{pad}}}")
            continue
        keyword = "ROOT" if parents[index] is None else "JOINT"
        lines.append(f"{pad}{keyword} {specs[index].name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}{indent}OFFSET {' '.join(number(x) for x in offsets[index])}")
        if channels[index]:
            lines.append(
                f"{pad}{indent}CHANNELS {len(channels[index])} {' '.join(channels[index])}"
            )
        stack.append((False, index, depth))
        stack.extend((True, child, depth + 1) for child in reversed(children.get(index, [])))
    # The file's columns follow the depth-first order of the CHANNELS lines, which may differ
    # from the order of ``joints``: permute the table's column blocks to match.
    starts = np.cumsum([0] + [len(c) for c in channels])
    order = [i for i in _depth_first(children)]
    columns = [c for i in order for c in range(starts[i], starts[i + 1])]
    lines += ["MOTION", f"Frames: {table.shape[0]}", f"Frame Time: {float(frame_time):.10g}"]
    row_format = " ".join([f"%.{decimals}f"] * width)
    lines += [row_format % tuple(row) for row in (table[:, columns] + 0.0).tolist()]
    return newline.join(lines) + newline


def _check_rotations(table: np.ndarray, channels, specs) -> None:
    """Refuse rotation values the reader refuses (beyond +-``MAX_ANGLE`` degrees)."""
    rotation = np.array([c.endswith("rotation") for names in channels for c in names])
    if not table.size or not rotation.any():
        return
    beyond = (np.abs(table) > MAX_ANGLE) & rotation
    if beyond.any():
        frame, column = (int(i) for i in np.argwhere(beyond)[0])
        owner = np.repeat(np.arange(len(channels)), [len(c) for c in channels])[column]
        raise BvhError(
            f"values: rotation value {float(table[frame, column])!r} of joint "
            f"{str(specs[owner].name)!r} in frame {frame} is outside +-{MAX_ANGLE:g} degrees"
        )


def _depth_first(children: dict) -> list[int]:
    order: list[int] = []
    stack = list(reversed(children.get(None, [])))
    while stack:
        index = stack.pop()
        order.append(index)
        stack.extend(reversed(children.get(index, [])))
    return order


def _triple(spec, what: str, value) -> tuple[float, float, float]:
    try:
        offset = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        offset = None
    if offset is None or len(offset) != 3 or not all(math.isfinite(x) for x in offset):
        raise BvhError(f"joint {str(spec.name)!r}: expected a finite (x, y, z) {what}, "
                       f"got {value!r}")
    return offset


def _end_site(spec) -> tuple[float, float, float] | None:
    end_site = getattr(spec, "end_site", None)
    return None if end_site is None else _triple(spec, "End Site offset", end_site)


def _resolve(specs) -> tuple[list[int | None], list[tuple[str, ...]]]:
    """Parent indices and canonical channel names; BvhError for anything inconsistent."""
    parents: list[int | None] = []
    channels: list[tuple[str, ...]] = []
    first_index: dict[str, int] = {}
    for index, spec in enumerate(specs):
        name = spec.name
        if not isinstance(name, str):
            raise BvhError(f"joint {index}: expected a str name, got {type(name).__name__}")
        words = name.encode("utf-8", "surrogateescape").split()
        if (
            not words
            or b" ".join(words) != name.encode("utf-8", "surrogateescape")
            or any(ch in name for ch in "{}")
        ):
            # The reader splits lines at ASCII whitespace and joins a name's words with one
            # space: other names would not read back as themselves.
            raise BvhError(
                f"joint {index}: expected a non-empty one-line name of words separated by "
                f"single spaces, without braces, got {name!r}"
            )
        parent = spec.parent
        if isinstance(parent, str):
            if parent not in first_index:
                raise BvhError(f"joint {name!r}: parent {parent!r} is not an earlier joint")
            parent = first_index[parent]
        elif parent is not None and not (
            isinstance(parent, (int, np.integer)) and 0 <= parent < index
        ):
            raise BvhError(f"joint {name!r}: parent {parent!r} is not an earlier joint's index")
        parents.append(None if parent is None else int(parent))
        try:
            names = tuple(canonical_channel(str(c)) for c in spec.channels)
        except BvhError as exc:
            raise BvhError(f"joint {name!r}: {exc.reason}") from None
        if len(set(names)) != len(names):
            raise BvhError(f"joint {name!r}: a channel is listed twice in {names}")
        channels.append(names)
        first_index.setdefault(name, index)
    return parents, channels
