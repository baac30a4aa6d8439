"""Curves: unroll Euler-angle curves, unwrap single angles, and make quaternions sign-continuous.

Conventions: ``seq`` is three letters, lowercase = extrinsic (``"xyz"``:
``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``);
angles in sequence order on the last axis; the time axis is ``axis``.
"""

from __future__ import annotations

import numpy as np

from . import _checks
from ._seq import parse_seq
from .closest import closest_kernel, period_of


def _cumulative_turns(values: np.ndarray, period: float) -> np.ndarray:
    """Whole turns to add to each frame (time axis 0) so every step is at most half a turn."""
    steps = np.round((values[:-1] - values[1:]) / period)
    turns = np.zeros(values.shape)
    np.cumsum(steps, axis=0, out=turns[1:])
    return turns


def unwrap_angles(values, *, axis=0, degrees=False):
    """Remove whole-turn jumps from independent angle curves.

    Each value moves by whole turns (2*pi, or 360 with ``degrees=True``) so that every step
    along ``axis`` is at most half a turn. Unlike ``np.unwrap`` the shifts are integers counted
    exactly, so no rounding accumulates over long curves, and values that need no change come
    back bit-identical. Used for joints with fewer than three rotation channels.

    Parameters
    ----------
    values : array_like
        Angles of any shape; every position along the other axes is its own curve.
    axis : int, optional
        The time axis.
    degrees : bool, optional
        Values are in degrees.

    Returns
    -------
    ndarray
        The unwrapped curves, float64, same shape.

    Examples
    --------
    >>> from eulerfilter.unroll import unwrap_angles
    >>> unwrap_angles([170.0, -175.0, -160.0, 179.0], degrees=True)
    array([170., 185., 200., 179.])
    """
    degrees = _checks.check_flag(degrees, "degrees")
    array = _checks.as_float_array(values, "values")
    if array.ndim == 0:
        raise ValueError("values: expected at least one dimension (the time axis), got a scalar")
    _checks.check_finite(array[..., None], "values")
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)):
        raise TypeError(f"axis: expected an int, got {type(axis).__name__}")
    if not -array.ndim <= axis < array.ndim:
        raise ValueError(f"axis: expected an axis in [{-array.ndim}, {array.ndim - 1}], got {axis}")
    moved = np.moveaxis(array, axis, 0)
    if moved.shape[0] < 2:
        return array.copy()
    period = period_of(degrees)
    turns = _cumulative_turns(moved, period)
    out = np.where(turns == 0, moved, moved + turns * period)
    return np.moveaxis(out, 0, axis)


def unflip_quat(quat, *, axis=0):
    """Make a quaternion curve sign-continuous.

    ``q`` and ``-q`` are the same rotation, so converters and solvers may hand back either;
    the sign flips break interpolation (slerp takes the long way round), averaging and finite
    differences. This puts each quaternion on the hemisphere of the one before it along
    ``axis``: ``q[t]`` is negated when its dot product with the (already corrected) ``q[t-1]``
    is negative. The first quaternion keeps its sign; a dot product of exactly 0 keeps the sign.
    Only signs change: values are otherwise returned as given (norms included), so a curve
    that is already continuous comes back bit-identical.

    Parameters
    ----------
    quat : array_like, shape (..., 4)
        Quaternions in either component order (the rule does not depend on it).
    axis : int, optional
        The time axis; not the last (component) axis.

    Returns
    -------
    ndarray
        Same shape, float64, with ``dot(q[t], q[t-1]) >= 0`` for every step.

    Examples
    --------
    >>> from eulerfilter import unflip_quat
    >>> unflip_quat([[0.0, 0.0, 0.0, 1.0], [0.1, -0.1, -0.1, -0.98], [-0.1, 0.1, 0.2, 0.97]])
    array([[ 0.  ,  0.  ,  0.  ,  1.  ],
           [-0.1 ,  0.1 ,  0.1 ,  0.98],
           [-0.1 ,  0.1 ,  0.2 ,  0.97]])
    """
    quat = _checks.check_quat(quat)
    axis = _checks.check_axis(axis, quat.ndim)
    moved = np.moveaxis(quat, axis, 0)
    if moved.shape[0] < 2:
        return quat.copy()
    # A flip between raw neighbours toggles the sign of every later quaternion.
    flips = np.einsum("...i,...i->...", moved[1:], moved[:-1]) < 0
    negate = np.zeros(moved.shape[:-1], dtype=bool)
    negate[1:] = np.cumsum(flips, axis=0) % 2 == 1
    out = np.where(negate[..., None], -moved, moved)
    return np.moveaxis(out, 0, axis)


def unroll(angles, seq, *, axis=0, reference=None, degrees=False, lock_tol=1e-9):
    """Placeholder: per-frame loop until the vectorised version lands."""
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    lock_tol = _checks.check_lock_tol(lock_tol)
    angles = _checks.check_angles(angles)
    axis = _checks.check_axis(axis, angles.ndim)
    moved = np.moveaxis(angles, axis, 0).copy()
    if moved.shape[0] == 0:
        return angles.copy()
    if reference is not None:
        ref = _checks.check_reference(reference, moved.shape[1:])
        moved[0] = closest_kernel(moved[0], ref, seq_info, degrees, lock_tol)
    for f in range(1, moved.shape[0]):
        moved[f] = closest_kernel(moved[f], moved[f - 1], seq_info, degrees, lock_tol)
    return np.moveaxis(moved, 0, axis)
