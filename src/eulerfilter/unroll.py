"""Curves: unroll Euler-angle curves, unwrap single angles, and make quaternions sign-continuous.

Conventions: ``seq`` is three letters, lowercase = extrinsic (``"xyz"``:
``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``);
angles in sequence order on the last axis; the time axis is ``axis``.
"""


from __future__ import annotations

import numpy as np

from . import _checks
from ._jumps import real_jump_angles
from ._seq import parse_seq
from ._unroll_general import unroll_kernel
from .closest import apply_turns, period_of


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
    >>> from eulerfilter import unwrap_angles
    >>> unwrap_angles([170.0, -175.0, -160.0, 179.0], degrees=True)
    array([170., 185., 200., 179.])
    """
    degrees = _checks.check_flag(degrees, "degrees")
    array = _checks.as_float_array(values, "values")
    if array.ndim == 0:
        raise ValueError("values: expected at least one dimension (the time axis), got a scalar")
    _checks.check_finite(array[..., None], "values")
    if array.size and max(array.max(), -array.min()) > _checks.MAX_ANGLE:
        raise ValueError(
            f"values: expected angles within +-{_checks.MAX_ANGLE:g} (radians or degrees), "
            f"got {float(np.abs(array).max())!r}"
        )
    if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)):
        raise TypeError(f"axis: expected an int, got {type(axis).__name__}")
    if not -array.ndim <= axis < array.ndim:
        raise ValueError(f"axis: expected an axis in [{-array.ndim}, {array.ndim - 1}], got {axis}")
    moved = np.moveaxis(array, axis, 0)
    if moved.shape[0] < 2:
        return array.copy()
    period = period_of(degrees)
    out = apply_turns(moved, _cumulative_turns(moved, period), period)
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
    _checks.check_series(quat, "quat", "4 components")
    axis = _checks.check_axis(axis, quat.ndim)
    components = np.moveaxis(quat, -1, 0)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        norm2 = np.einsum("i...,i...->...", components, components)
    _checks.check_quat_norms(norm2, components)
    moved = np.moveaxis(quat, axis, 0)
    if moved.shape[0] < 2:
        return quat.copy()
    # A flip between raw neighbours toggles the sign of every later quaternion.
    flips = np.einsum("...i,...i->...", moved[1:], moved[:-1]) < 0
    negate = np.zeros(moved.shape[:-1], dtype=bool)
    negate[1:] = np.cumsum(flips, axis=0) % 2 == 1
    out = np.where(negate[..., None], -moved, moved)
    return np.moveaxis(out, 0, axis)


def unroll(
    angles, seq, *, axis=0, reference=None, degrees=False, lock_tol=1e-9, jump_threshold=None,
    bounds=None,
):
    """Make Euler-angle curves continuous: each frame the triplet closest to the one before.

    Frame 0 stays as given (or moves to the triplet closest to ``reference``); every later
    frame becomes the equivalent triplet nearest in L1 to the *output* of the frame before,
    among whole-turn shifts of each angle, both branches (Tait-Bryan
    ``(a + pi, pi - b, c + pi)``, proper Euler ``(a + pi, -b, c + pi)``) and, within
    ``lock_tol`` of gimbal lock, the continuum on which only ``a + s*c`` is fixed. The result
    has no 360-degree sawtooth and no 180-degree flip, keeps multi-turn windings, and leaves
    real jumps of the motion (the rotation itself moving far) as jumps.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``), with a
        time axis ``axis``; every position along the other leading axes is its own curve.
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
    axis : int, optional
        The time axis; any axis but the last (component) one.
    reference : array_like, optional
        Triplets for frame 0 to stay close to; its shape must broadcast against one frame.
    degrees : bool, optional
        Angles are in degrees (shifts of 360); otherwise radians.
    lock_tol : float, optional
        Radians from gimbal lock within which a middle angle counts as locked.
    jump_threshold : float, optional
        Rotation angle (in the unit of ``angles``) above which a frame-to-frame change is a
        real jump of the motion (a marker swap, a spliced T-pose) rather than a conversion
        artefact. Across a jump of angle ``j`` nearness cannot tell a flip from motion (the
        branch nearest a spliced T-pose would carry the rest of the take onto the other
        branch), so such a frame leaves its own branch only for one nearer by more than
        ``j``, and returns to its own branch when that is no farther than staying on the
        other. Whole turns still follow, and the rotation jump itself stays. None (default):
        no frame is treated as a jump.
    bounds : array_like, shape (3, 2) or (..., 3, 2), optional
        Joint limits: per angle ``[low, high]`` or None, in the unit of ``angles``; an array
        broadcasts to one frame's leading shape (one limit per curve). The curve is then the
        best path over the whole take inside the limits, not frame by frame: least total
        violation first (see :func:`bounds_violation`), then least total L1 length; a branch
        change needed to stay inside happens where it costs least (see docs/near-lock.md).
        ``jump_threshold`` is not used then: no step drags the rest of the take.

    Returns
    -------
    ndarray
        Same shape, float64. Every frame encodes its input rotation to rounding (within
        ``pi * lock_tol`` where the continuum was used). A curve that is already continuous
        comes back bit-identical, and ``unroll(unroll(x)) == unroll(x)``. Angles beyond
        +-1e8 (radians or degrees) are rejected: whole turns stay exact arithmetic below.

    Notes
    -----
    Vectorised: off lock, the choice of branch given the previous branch is a two-state
    recurrence (keep, swap, or reset on an exact tie) solved with cumulative sums of swaps;
    whole turns follow from a cumulative sum of integer step counts, applied to the input as
    ``angle + 2*pi*k`` so that no rounding accumulates. Inside a run of locked frames, the
    input's own step is kept where it is already optimal, else the residual is split evenly
    (cumulative too). Only the frame entering each locked run needs its predecessor's output,
    so runs are visited in order: one vectorised pass per run, not per frame.

    Examples
    --------
    A spin about z at 100 degrees per frame, sampled the naive way, wraps at 180; unrolled it
    grows linearly:

    >>> from eulerfilter import unroll
    >>> unroll([[0, 0, 0], [0, 0, 100], [0, 0, -160], [0, 0, -60]], "xyz", degrees=True)
    array([[  0.,   0.,   0.],
           [  0.,   0., 100.],
           [  0.,   0., 200.],
           [  0.,   0., 300.]])

    A 180-degree flip to the other branch is undone:

    >>> unroll([[10, 20, 30], [-168, 159, -149]], "ZYX", degrees=True)
    array([[10., 20., 30.],
           [12., 21., 31.]])
    """
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    lock_tol = _checks.check_lock_tol(lock_tol)
    angles = _checks.check_angles(angles)
    _checks.check_series(angles, "angles", "3 angles")
    axis = _checks.check_axis(axis, angles.ndim)
    moved = np.moveaxis(angles, axis, 0)
    frame_shape = moved.shape[1:]
    ref = None
    if reference is not None:
        ref = _checks.check_reference(reference, frame_shape, frame=True)
        ref = np.broadcast_to(ref, frame_shape).reshape(-1, 3)
    if jump_threshold is not None:
        if isinstance(jump_threshold, bool) or not isinstance(
            jump_threshold, (int, float, np.integer, np.floating)
        ):
            raise TypeError(
                f"jump_threshold: expected a number (an angle) or None, "
                f"got {type(jump_threshold).__name__}"
            )
        if not np.isfinite(jump_threshold) or jump_threshold <= 0:
            raise ValueError(
                f"jump_threshold: expected a positive angle or None, got {jump_threshold!r}"
            )
    if bounds is not None:
        from ._bounds import check_bounds, unroll_within

        limits = check_bounds(bounds, frame_shape[:-1])
    if moved.shape[0] == 0 or moved.size == 0:
        return angles.copy()
    flat = np.ascontiguousarray(moved).reshape(moved.shape[0], -1, 3)
    if bounds is not None:
        out = unroll_within(flat, ref, limits.reshape(-1, 3, 2), seq_info, degrees, lock_tol)
        return np.moveaxis(out.reshape(moved.shape), 0, axis)
    jumps = None
    if jump_threshold is not None:
        jumps = real_jump_angles(flat, seq_info, degrees, float(jump_threshold))
    out = unroll_kernel(flat, ref, seq_info, degrees, lock_tol, jumps)
    return np.moveaxis(out.reshape(moved.shape), 0, axis)
