r"""Give BVH joints another rotation order: their CHANNELS line and values, every rotation kept.

BVH lets every joint list its rotation channels in its own order (``Zrotation Xrotation
Yrotation`` is ``seq = "ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``, angles in channel order), and
Blender and Maya read each joint's order. Near gimbal lock no Euler reading is smooth in the
joint's order; another order moves the lock away (:func:`eulerfilter.recommend_order`).
:func:`reorder_joints` rewrites the CHANNELS line of the joints named (the rotation channels
take the new axes in their places; position channels stay where they are) and their values,
each frame's triplet of the new order for the same rotation. Every other byte stays.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import cast

import numpy as np

from ..conversions import euler_to_quat, reorder
from ..unroll import unroll
from .errors import BvhError
from .model import Motion
from .numbers import MAX_EXTRA_DECIMALS, format_tokens
from .parse import parse_bvh

__all__ = ["REORDER_TOL_DEG", "bvh_order", "reorder_joints"]

#: Largest rotation change (degrees) a reordered joint-frame may show against the input.
REORDER_TOL_DEG = 1e-8

_KEYWORD = re.compile(rb"(?im)^[ \t]*(ROOT|JOINT|CHANNELS)\b[^\r\n]*")
_ROTATION = re.compile(rb"(?i)\b([xyz])rotation\b")


def bvh_order(text: str) -> str:
    """Validate a BVH rotation order: three different axes, any case; return it uppercase.

    Examples
    --------
    >>> bvh_order("xzy")
    'XZY'
    >>> bvh_order("ZXZ")
    Traceback (most recent call last):
    ...
    ValueError: expected a BVH rotation order of three different axes (XYZ, XZY, YXZ, YZX, \
ZXY, ZYX), got 'ZXZ'
    """
    order = str(text).upper()
    if len(order) != 3 or set(order) != {"X", "Y", "Z"}:
        raise ValueError("expected a BVH rotation order of three different axes (XYZ, XZY, "
                         f"YXZ, YZX, ZXY, ZYX), got {text!r}")
    return order


def reorder_joints(
    motion: Motion, orders: Mapping[str, str],
) -> tuple[Motion, tuple[tuple[str, str, str], ...]]:
    r"""Rewrite joints in other rotation orders, keeping every rotation.

    Parameters
    ----------
    motion : Motion
        From :func:`read_bvh` or :func:`parse_bvh`.
    orders : mapping of str to str
        Joint name -> new order (``"XZY"``: channels ``Xrotation Zrotation Yrotation``,
        ``R = Rx(a) @ Rz(b) @ Ry(c)``). Only joints with three rotation channels can be
        reordered; a joint already in its order is left as it is.

    Returns
    -------
    motion : Motion
        The rewritten motion: each reordered joint's values are the triplets of the new
        order, frame 0 canonical (first and third angle in [-180, 180], middle in
        [-90, 90]) and every later frame the one nearest the frame before
        (:func:`eulerfilter.unroll`), written in the style of the tokens they replace with
        as many more decimals as keep each rotation within ``REORDER_TOL_DEG``. Every other
        byte is the input's.
    reordered : tuple of (str, str, str)
        ``(joint, old order, new order)`` per joint rewritten, file order.

    Raises
    ------
    ValueError
        For an unknown joint, a joint with fewer than three rotation channels, or a bad
        order.
    BvhError
        When a joint's rotation channels are not all on its CHANNELS line.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh
    >>> motion = parse_bvh("HIERARCHY\nROOT Arm\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
    ...                    "MOTION\nFrames: 1\nFrame Time: 0.1\n0.00 30.00 0.00\n")
    >>> moved, done = reorder_joints(motion, {"Arm": "XZY"})
    >>> done
    (('Arm', 'ZXY', 'XZY'),)
    >>> print(moved.text.splitlines()[4], "|", moved.text.splitlines()[-1])
     CHANNELS 3 Xrotation Zrotation Yrotation | 30.00 0.00 0.00
    """
    if not isinstance(motion, Motion):
        raise TypeError(
            f"motion: expected a Motion (from parse_bvh or read_bvh), got {type(motion).__name__}"
        )
    by_name: dict[str, list] = {}
    for joint in motion.joints:
        by_name.setdefault(joint.name, []).append(joint)
    wanted: dict[int, str] = {}
    for name, order in orders.items():
        if name not in by_name:
            raise ValueError(f"orders: no joint named {name!r} in {motion.source}")
        order = bvh_order(order)
        for joint in by_name[name]:
            if joint.seq is None:
                raise ValueError(f"orders[{name!r}]: the joint has fewer than three rotation "
                                 "channels; only three can be reordered")
            if joint.seq != order:
                wanted[joint.index] = order
    if not wanted:
        return motion, ()
    header = _rewrite_header(motion, wanted)
    body = _rewrite_values(motion, wanted)
    data = header + body
    moved = parse_bvh(data, motion.source)
    # Every joint in ``wanted`` has three rotation channels (checked above), so a seq.
    done = tuple((motion.joints[i].name, cast(str, motion.joints[i].seq), order)
                 for i, order in sorted(wanted.items()))
    return moved, done


def _rewrite_header(motion: Motion, wanted: dict[int, str]) -> bytes:
    """Return the hierarchy bytes with the rotation axes of the joints in ``wanted`` replaced."""
    header = motion.data[: motion.data_start]
    pieces = []
    cursor = 0
    current = -1
    for match in _KEYWORD.finditer(header):
        word = match.group(1).upper()
        if word != b"CHANNELS":
            current += 1
            continue
        if current not in wanted:
            continue
        joint = motion.joints[current]
        found = list(_ROTATION.finditer(header, match.start(), match.end()))
        if len(found) != 3:
            raise BvhError(f"cannot reorder joint {joint.name!r}: its rotation channels are "
                           "not all on its CHANNELS line", path=motion.source, line=joint.line)
        for axis, rotation in zip(wanted[current], found, strict=True):
            letter = axis if rotation.group(1).isupper() else axis.lower()
            pieces += [header[cursor: rotation.start(1)], letter.encode()]
            cursor = rotation.end(1)
    pieces.append(header[cursor:])
    return b"".join(pieces)


def _rewrite_values(motion: Motion, wanted: dict[int, str]) -> bytes:
    """Return the frame bytes with the reordered joints' values replaced (every frame)."""
    from .render import splice, token_spans

    body_start = motion.data_start
    if motion.frame_count == 0:
        return motion.data[body_start:]
    starts, ends = token_spans(motion, 0, motion.frame_count - 1)
    channel_count = motion.channel_count
    frame_parts: list[np.ndarray] = []
    column_parts: list[np.ndarray] = []
    texts: list[bytes] = []
    for index, order in wanted.items():
        joint = motion.joints[index]
        cols = list(joint.rotation_columns)
        old = motion.values[:, cols]
        # Continuous from the first frame: canonical triplets would wrap, and a wrap beside a
        # real jump stays through the repair's jump rule.
        seq = cast(str, joint.seq)  # a joint in ``wanted`` has three rotation channels
        new = unroll(reorder(old, seq, order, degrees=True), order, degrees=True)
        where = (np.arange(motion.frame_count)[:, None] * channel_count + np.array(cols))
        tokens = [motion.data[s:e] for s, e in zip(starts[where].ravel(), ends[where].ravel(),
                                                      strict=True)]
        written = _written(old, joint.seq, new, order, tokens)
        frame_parts.append(np.repeat(np.arange(motion.frame_count), 3))
        column_parts.append(np.tile(cols, motion.frame_count))
        texts += written
    frames = np.concatenate(frame_parts)
    columns = np.concatenate(column_parts)
    index = frames * channel_count + columns
    same = np.zeros(index.size, dtype=bool)
    data, _ = splice(motion.data, motion.frame_spans, frames, starts[index].tolist(),
                      ends[index].tolist(), texts, same)
    return data[body_start:]


def _written(old, seq, new, order, tokens) -> list[bytes]:
    """Texts of ``new`` (frames, 3) in the tokens' style, decimals added per frame as needed."""
    from .repair import rotation_distance

    count = new.shape[0]
    extra = np.zeros(count, dtype=np.intp)
    target = euler_to_quat(old, seq, degrees=True)
    texts: list = [None] * (3 * count)
    pending = np.arange(count)
    while pending.size:
        flat = (pending[:, None] * 3 + np.arange(3)).ravel()
        more = np.repeat(extra[pending], 3)
        out = format_tokens(new[pending].ravel().tolist(), [tokens[i] for i in flat],
                            more.tolist())
        for i, text in zip(flat.tolist(), out, strict=True):
            texts[i] = text
        back = np.array(out, dtype="S").astype(float).reshape(-1, 3)
        drift = rotation_distance(target[pending], euler_to_quat(back, order, degrees=True))
        bad = (drift > REORDER_TOL_DEG) & (extra[pending] <= MAX_EXTRA_DECIMALS)
        pending = pending[bad]
        extra[pending] += 1
    return texts
