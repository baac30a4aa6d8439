"""Blender rotation modes as eulerfilter sequences (see Conventions in the package docstring).

Blender's Euler mode names list the axes in the order they are applied to a vector, about
fixed axes: mode ``"XYZ"`` is ``R = Rz @ Ry @ Rx``, which is the extrinsic sequence ``"xyz"``
here. Blender stores the triplet by axis (``rotation_euler[0]`` is the X angle whatever the
mode), eulerfilter by sequence position, so the angles are permuted on the way in and out.
"""

import numpy as np

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
"""Blender's six Euler rotation modes."""

QUATERNION = "QUATERNION"
AXIS_ANGLE = "AXIS_ANGLE"
ROTATION_MODES = (*EULER_MODES, QUATERNION, AXIS_ANGLE)

_AXIS = {"x": 0, "y": 1, "z": 2}


def check_mode(mode, name="mode", allowed=ROTATION_MODES):
    """Return ``mode`` if it is one of ``allowed``, else raise a ValueError naming ``name``.

    Parameters
    ----------
    mode : str
        A Blender rotation mode such as ``"ZXY"`` or ``"QUATERNION"``.
    name : str, optional
        The parameter name used in the error message.
    allowed : tuple of str, optional
        The accepted modes.

    Returns
    -------
    str
        ``mode`` unchanged.

    Examples
    --------
    >>> check_mode("ZXY")
    'ZXY'
    >>> check_mode("zxy", allowed=("XYZ", "ZXY"))
    Traceback (most recent call last):
    ...
    ValueError: mode: expected one of XYZ, ZXY; got 'zxy'
    """
    if not isinstance(mode, str):
        raise TypeError(f"{name}: expected a rotation mode string, got {type(mode).__name__}")
    if mode not in allowed:
        raise ValueError(f"{name}: expected one of {', '.join(allowed)}; got {mode!r}")
    return mode


def mode_to_seq(mode):
    """Return the eulerfilter sequence of a Blender Euler rotation mode.

    Parameters
    ----------
    mode : str
        One of ``"XYZ"``, ``"XZY"``, ``"YXZ"``, ``"YZX"``, ``"ZXY"``, ``"ZYX"``.

    Returns
    -------
    str
        The extrinsic sequence (lowercase, the same letters): ``"XYZ"`` is ``"xyz"``,
        ``R = Rz @ Ry @ Rx``.

    Examples
    --------
    >>> mode_to_seq("ZXY")
    'zxy'
    """
    return check_mode(mode, allowed=EULER_MODES).lower()


def axis_to_seq_order(angles, mode):
    """Permute Blender triplets stored by axis ``(rx, ry, rz)`` into sequence order.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles by axis, as in ``rotation_euler``.
    mode : str
        A Blender Euler rotation mode.

    Returns
    -------
    ndarray, shape (..., 3)
        The angles in the order of ``mode_to_seq(mode)``.

    Examples
    --------
    >>> axis_to_seq_order([0.1, 0.2, 0.3], "ZXY")
    array([0.3, 0.1, 0.2])
    """
    order = [_AXIS[letter] for letter in mode_to_seq(mode)]
    return np.asarray(angles, dtype=float)[..., order]


def seq_to_axis_order(angles, mode):
    """Permute angles in sequence order back to Blender's by-axis ``(rx, ry, rz)``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in the order of ``mode_to_seq(mode)``.
    mode : str
        A Blender Euler rotation mode.

    Returns
    -------
    ndarray, shape (..., 3)
        The angles by axis, as ``rotation_euler`` stores them.

    Examples
    --------
    >>> seq_to_axis_order([0.3, 0.1, 0.2], "ZXY")
    array([0.1, 0.2, 0.3])
    """
    order = [_AXIS[letter] for letter in mode_to_seq(mode)]
    angles = np.asarray(angles, dtype=float)
    out = np.empty_like(angles)
    out[..., order] = angles
    return out


def middle_axis(mode):
    """Return the by-axis index (0 = X) of the middle angle of an Euler mode.

    The middle angle is the one a branch change reflects (``pi - b``).

    Parameters
    ----------
    mode : str
        A Blender Euler rotation mode.

    Returns
    -------
    int

    Examples
    --------
    >>> middle_axis("ZXY")
    0
    """
    return _AXIS[mode_to_seq(mode)[1]]
