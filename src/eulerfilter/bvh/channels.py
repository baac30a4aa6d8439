"""BVH channel names and the one mapping from a joint's rotation channels to ``seq``.

BVH applies a joint's rotation channels in the order they are listed, each about the joint's
current (moving) axes: ``CHANNELS 3 Zrotation Xrotation Yrotation`` means
``R = Rz(a) @ Rx(b) @ Ry(c)`` with ``(a, b, c)`` the values in channel order. In eulerfilter's
convention (uppercase = intrinsic) that is exactly ``seq = "ZXY"``, angles in channel order.
"""

from __future__ import annotations

from collections.abc import Sequence

from .errors import BvhError

#: Canonical channel names, keyed by their lowercase spelling (BVH readers ignore case).
CHANNEL_NAMES = {
    name.lower(): name
    for name in (
        "Xposition",
        "Yposition",
        "Zposition",
        "Xrotation",
        "Yrotation",
        "Zrotation",
    )
}


def canonical_channel(name: str) -> str:
    """Return the standard spelling of a channel name, or ``BvhError`` for an unknown one.

    Examples
    --------
    >>> canonical_channel("ZROTATION")
    'Zrotation'
    """
    try:
        return CHANNEL_NAMES[name.lower()]
    except KeyError:
        expected = ", ".join(CHANNEL_NAMES.values())
        raise BvhError(f"unknown channel {name!r} (expected one of {expected})") from None


def rotation_axes(channels: Sequence[str]) -> str:
    """Return the axis letters of the rotation channels, in channel order (e.g. ``"ZX"``).

    Parameters
    ----------
    channels : sequence of str
        Channel names of one joint, canonical spelling.

    Examples
    --------
    >>> rotation_axes(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation"])
    'ZX'
    """
    return "".join(name[0] for name in channels if name.endswith("rotation"))


def channels_to_seq(channels: Sequence[str]) -> str | None:
    """Return the rotation sequence of a joint with three rotation channels, else None.

    ``Zrotation Xrotation Yrotation`` gives ``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)`` with the
    angles in channel order (uppercase = intrinsic, moving axes). Position channels are ignored
    wherever they stand. Joints with one or two rotation channels have no sequence (None).

    Parameters
    ----------
    channels : sequence of str
        Channel names of one joint, canonical spelling (see :func:`canonical_channel`).

    Returns
    -------
    str or None

    Examples
    --------
    >>> channels_to_seq(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
    ...                  "Yrotation"])
    'ZXY'
    >>> channels_to_seq(["Yrotation"]) is None
    True
    """
    axes = rotation_axes(channels)
    return axes if len(axes) == 3 else None


def padded_seq(channels: Sequence[str]) -> str:
    """Return a three-letter sequence whose first letters are the joint's rotation axes.

    With the missing angles set to 0 it gives the joint's rotation: ``Zrotation Xrotation``
    is ``Rz @ Rx`` = ``"ZXY"`` with a zero third angle. Used for rotation distances of joints
    with fewer than three rotation channels (no joint gets an Euler filter from it).

    Examples
    --------
    >>> padded_seq(["Zrotation", "Xrotation"]), padded_seq(["Yrotation"])
    ('ZXY', 'YZX')
    """
    axes = rotation_axes(channels)
    rest = [axis for axis in "XYZ" if axis not in axes]
    if len(axes) == 1:
        # Consecutive axes must differ; any two others do: start from the next axis cyclically.
        following = "XYZ"[("XYZ".index(axes) + 1) % 3]
        rest = [following, *[axis for axis in rest if axis != following]]
    return (axes + "".join(rest))[:3]
