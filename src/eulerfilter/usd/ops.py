r"""What each USD rotate xformOp means in eulerfilter's conventions (pure Python, no pxr).

USD's ``xformOp:rotateXYZ`` holds a Vec3 of degrees packed by axis name, ``(x, y, z)``, and
applies X first, then Y, then Z (USD's row-vector matrix is ``Rx * Ry * Rz``; its transpose,
the column-vector matrix, is ``Rz @ Ry @ Rx``). That is eulerfilter's extrinsic ``"xyz"`` with
the angles in sequence order. In general ``rotateABC`` is the lowercase sequence ``"abc"``
with the angles taken from the Vec3 in the order of the letters: ``rotateZXY`` stores
``(x, y, z)`` and is ``seq = "zxy"`` with angles ``(z, x, y)``.

>>> from eulerfilter.usd.ops import rotate_op
>>> rotate_op("xformOp:rotateZXY:pivot")
RotateOp(op_type='rotateZXY', suffix='pivot', seq='zxy', order=(2, 0, 1))
>>> rotate_op("xformOp:translate") is None
True
"""

from __future__ import annotations

from typing import NamedTuple

_AXES = "XYZ"
#: The six three-axis rotate op types of UsdGeomXformOp.
THREE_AXIS_OPS = ("rotateXYZ", "rotateXZY", "rotateYXZ", "rotateYZX", "rotateZXY", "rotateZYX")
#: The single-axis rotate op types: their value is one angle in degrees.
SINGLE_AXIS_OPS = ("rotateX", "rotateY", "rotateZ")


class RotateOp(NamedTuple):
    """One rotate xformOp attribute name, read.

    Attributes
    ----------
    op_type : str
        ``"rotateXYZ"`` ... ``"rotateZYX"`` or ``"rotateX"``/``"rotateY"``/``"rotateZ"``.
    suffix : str
        The op's suffix, e.g. ``"pivot"`` in ``xformOp:rotateXYZ:pivot``, or ``""``.
    seq : str or None
        eulerfilter sequence of a three-axis op (lowercase = extrinsic, first letter applied
        first, see Conventions); None for a single-axis op.
    order : tuple of int
        Indices into the stored Vec3 ``(x, y, z)`` giving the angles in sequence order:
        ``angles = vec[list(order)]``; for a single-axis op, the axis index alone.
    """

    op_type: str
    suffix: str
    seq: str | None
    order: tuple[int, ...]


def rotate_op(name: str) -> RotateOp | None:
    """Return what a property name means if it is a rotate xformOp, else None.

    Parameters
    ----------
    name : str
        A property name such as ``"xformOp:rotateYXZ"`` or ``"xformOp:rotateX:tilt"``
        (not the ``"!invert!"`` form of ``xformOpOrder``: the inverse op reads the same
        attribute, whose Euler representation is what changes).

    Returns
    -------
    RotateOp or None

    Examples
    --------
    >>> rotate_op("xformOp:rotateXYZ").seq, rotate_op("xformOp:rotateYZX").order
    ('xyz', (1, 2, 0))
    >>> rotate_op("xformOp:rotateY:a:b")
    RotateOp(op_type='rotateY', suffix='a:b', seq=None, order=(1,))
    >>> rotate_op("primvars:rotateXYZ") is None
    True
    """
    parts = name.split(":", 2)
    if len(parts) < 2 or parts[0] != "xformOp":
        return None
    op_type = parts[1]
    suffix = parts[2] if len(parts) == 3 else ""
    if op_type in THREE_AXIS_OPS:
        letters = op_type[len("rotate"):]
        order = tuple(_AXES.index(letter) for letter in letters)
        return RotateOp(op_type, suffix, letters.lower(), order)
    if op_type in SINGLE_AXIS_OPS:
        return RotateOp(op_type, suffix, None, (_AXES.index(op_type[-1]),))
    return None
