"""Curves: unroll Euler-angle curves, unwrap single angles, and make quaternions sign-continuous.

The public fronts over :mod:`eulerfilter._unroll`; conventions: see the package docstring and
docs/conventions.md. The time axis is ``axis``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

from . import _checks, _compiled
from . import _convert as kernels
from ._equivalents import apply_turns, fold_into_range, period_of, working_units
from ._jumps import real_jump_angles
from ._seq import Sequence, parse_seq
from ._step import StepRule
from ._unroll.causal import unroll_causal
from ._unroll.fast import unroll_off_lock
from ._unroll.general import unroll_general

if TYPE_CHECKING:
    import numpy.typing as npt

#: Seconds the NumPy path takes per triplet, roughly (this machine): plain unroll, and the
#: limits programme over many curves. They only decide whether a call is big enough to load
#: the compiled kernels (see eulerfilter._compiled); results are the same either way.
_NUMPY_SECONDS_PLAIN = 6e-8
_NUMPY_SECONDS_BOUNDS = 2e-6

__all__ = ["unflip_quat", "unroll", "unwrap_angles"]


def _cumulative_turns(values: np.ndarray, period: float) -> np.ndarray:
    """Whole turns to add to each frame (time axis 0) so every step is at most half a turn."""
    steps = np.round((values[:-1] - values[1:]) / period)
    turns = np.zeros(values.shape)
    np.cumsum(steps, axis=0, out=turns[1:])
    return turns


def unwrap_angles(values: npt.ArrayLike, *, axis: int = 0,
                  degrees: bool = False) -> npt.NDArray[np.float64]:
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
    _checks.check_angle_range(array, "values", item_ndim=0)
    axis = _checks.check_axis(axis, array.ndim, components=False)
    moved = np.moveaxis(array, axis, 0)
    if moved.shape[0] < 2:
        return array.copy()
    period = period_of(degrees)
    out = apply_turns(moved, _cumulative_turns(moved, period), period)
    return np.moveaxis(fold_into_range(out, period), 0, axis)


def unflip_quat(quat: npt.ArrayLike, *, axis: int = 0) -> npt.NDArray[np.float64]:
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
    if norm2.size and not (norm2.min() > kernels.NORM2_LOW and norm2.max() < kernels.NORM2_HIGH):
        # Tiny or huge norms would underflow or overflow the dot products: scale each
        # quaternion by a power of two first (exact, so the signs read are those of any
        # other scale).
        scaled = kernels.rescaled(moved)
    else:
        scaled = moved
    # A flip between raw neighbours toggles the sign of every later quaternion.
    flips = np.einsum("...i,...i->...", scaled[1:], scaled[:-1]) < 0
    negate = np.zeros(moved.shape[:-1], dtype=bool)
    negate[1:] = np.cumsum(flips, axis=0) % 2 == 1
    out = np.where(negate[..., None], -moved, moved)
    return np.moveaxis(out, 0, axis)


def unroll(
    angles: npt.ArrayLike, seq: str, *, axis: int = 0, reference: npt.ArrayLike | None = None,
    degrees: bool = False, lock_tol: float = 1e-9, jump_threshold: float | None = None,
    bounds: npt.ArrayLike | None = None, causal: bool = False,
) -> npt.NDArray[np.float64]:
    """Make Euler-angle curves continuous: each frame the triplet closest to the one before.

    The rule (see Conventions for the equivalent triplets and the L1 distance): frame 0 stays
    as given (or moves to the triplet closest to ``reference``); every later frame off gimbal
    lock is exactly ``closest_euler`` of its input from the *output* of the frame before, ties
    included. The one exception is frames within ``lock_tol`` of lock, where only
    ``a + s*c`` is fixed: a locked run keeps its own reading (whole turns only) where its
    free combination ``a - s*c`` is continuous with the frames around it, so keys at exactly
    90 degrees come back as they are; otherwise unroll looks ahead, so that the curve meets,
    where it leaves the lock, the triplet its next frame needs, moving ``a - s*c`` evenly
    across the locked run (a run at frame 0 with no reference takes it from the first frame
    off lock); a locked run that nothing follows is the ``closest_euler`` loop too. The
    result has no 360-degree sawtooth, no 180-degree flip and no jump on the way out of a
    lock, keeps multi-turn windings, and leaves real jumps of the motion as jumps.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``), with a
        time axis ``axis``; every position along the other leading axes is its own curve.
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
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
        artefact. The motion around each such frame tells what it is (docs/conventions.md,
        real jumps): a step that keeps the motion's heading is fast motion and nothing
        special; after a glitch that comes back (a marker swap, a spliced pose) the clean
        take connects to the clean take before it as if the glitch were absent; a jump
        within the first frames ends a pose spliced there and the take keeps its reading;
        any other jump keeps the branch the frame before had relative to its input, with the
        whole turns nearest the take. The rotation jump itself stays, and a locked run does
        not look ahead across it. None (default): no frame is treated as a jump.
    bounds : array_like, shape (3, 2) or (..., 3, 2), optional
        Joint limits: per angle ``[low, high]`` or None, in the unit of ``angles``; an array
        broadcasts to one frame's leading shape (one limit per curve). The curve is then the
        best path over the whole take inside the limits, not frame by frame: least total
        violation first (see :func:`bounds_violation`), then least total L1 length; a branch
        change needed to stay inside happens where it costs least (see docs/near-lock.md;
        exactly optimal where every limited range is at most one turn wide). With
        ``jump_threshold`` too, a curve that the closest-step rule with its jump rule keeps
        inside the limits comes back as that rule makes it (a real jump does not drag the
        take onto the other branch), and only curves that would leave the limits take the
        whole-curve optimum, in which jumps have no special role.
    causal : bool, optional
        Decide every frame from the frames before it only, by the step rule of
        :class:`~eulerfilter.EulerFilter` (the same kernel, ``eulerfilter._step``): frame 0
        as above (with ``bounds``, the triplet inside closest to ``reference`` or to itself);
        every later frame ``closest_euler`` of it from the previous output, with ``bounds``
        the closest inside them; with ``jump_threshold`` an off-lock frame whose rotation
        moves by ``j`` above it from the input before keeps its input as given unless a
        triplet nearer the previous output by more than ``j`` exists (or it leaves the
        bounds). No look-ahead: locked runs are the ``closest_euler`` loop, jumps are not
        classified, bounds are greedy. ``unroll(x, seq, causal=True, **options)`` equals
        ``EulerFilter(seq, **options)`` fed ``x`` by ``update_euler``, bit for bit (and fed
        quaternions ``q`` by ``update``, for ``x = quat_to_euler(q, seq)``): offline work can
        reproduce a live stream. Default False: the look-ahead above.

    Returns
    -------
    ndarray
        Same shape, float64. Every frame encodes its input rotation to rounding (within
        ``pi * lock_tol`` where the continuum was used). A curve that is already continuous
        comes back bit-identical, and ``unroll(unroll(x)) == unroll(x)``. Angles beyond
        +-1e8 (radians or degrees) are rejected, and no output goes beyond it: a curve that
        winds past the bound is moved back by whole turns there (see Conventions).

    Notes
    -----
    Vectorised: off lock, the choice of branch given the previous branch is a two-state
    recurrence solved with cumulative sums of swaps; whole turns follow from a cumulative sum
    of integer step counts, applied to the input as ``angle + 2*pi*k`` so that no rounding
    accumulates; an exact tie restarts the recurrence at closest's own decision. Curves with
    locked frames or real jumps are cut at them: the stretches between go through the same
    blocked recurrence, and each locked run is solved on its own, its outputs built per frame
    as ``input + whole turns + offset`` (no drift), so a few locked frames cost about what
    none do.

    With numba installed (``pip install 'eulerfilter[fast]'``) the blocked recurrence, the
    ``bounds`` programme and a whole curve with locked runs (event loop and look-ahead
    included) run compiled, with the same arithmetic in the same order: the same results bit
    for bit, faster. The environment variable ``EULERFILTER_NO_COMPILED=1`` forces the NumPy
    path; the event loop of a curve with a real jump is NumPy's on both paths.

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

    A T-pose spliced at frame 0: the jump rule keeps the take's reading; ``causal=True``
    gives what a live :class:`~eulerfilter.EulerFilter` gives, frame by frame:

    >>> from eulerfilter import EulerFilter
    >>> take = [[0, 0, 0], [154.4, -36.8, -111.4], [-24.0, -144.0, 70.0]]
    >>> unroll(take, "ZYX", degrees=True, jump_threshold=30, causal=True)
    array([[   0. ,    0. ,    0. ],
           [ 154.4,  -36.8, -111.4],
           [ 156. ,  -36. , -110. ]])
    >>> live = EulerFilter("ZYX", degrees=True, jump_threshold=30)
    >>> [live.update_euler(frame).tolist() for frame in take][-1]
    [156.0, -36.0, -110.0]
    """
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    causal = _checks.check_flag(causal, "causal")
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
    threshold = _checks.check_positive_finite(
        jump_threshold, "jump_threshold", "angle", optional=True
    )
    if bounds is not None:
        from ._bounds import check_bounds

        limits = check_bounds(bounds, frame_shape[:-1])
    if moved.shape[0] == 0 or moved.size == 0:
        return angles.copy()
    period, tol = working_units(degrees, lock_tol)
    flat = np.ascontiguousarray(moved).reshape(moved.shape[0], -1, 3)
    # What the NumPy path would take, so that a small call does not load the compiled one.
    per_triplet = _NUMPY_SECONDS_PLAIN if bounds is None else _NUMPY_SECONDS_BOUNDS
    with _compiled.worth(flat.shape[0] * flat.shape[1] * per_triplet):
        if causal:
            rule = StepRule(seq_info, degrees, lock_tol, threshold)
            if bounds is not None:
                limits = np.broadcast_to(limits, frame_shape[:-1] + (3, 2)).reshape(-1, 3, 2)
            out = unroll_causal(flat, ref, None if bounds is None else limits, rule)
            return np.moveaxis(out.reshape(moved.shape), 0, axis)
        return _unroll(flat, moved.shape, axis, ref, seq_info, degrees, period, tol, lock_tol,
                       threshold, None if bounds is None else limits, frame_shape)


def _unroll(flat: np.ndarray, shape: tuple[int, ...], axis: int, ref: np.ndarray | None,
            seq_info: Sequence, degrees: bool, period: float, tol: float, lock_tol: float,
            threshold: float | None, limits: np.ndarray | None,
            frame_shape: tuple[int, ...]) -> np.ndarray:
    """Unroll (frames, curves, 3) ``flat`` and return it in the caller's ``shape``."""
    if limits is None:
        out = _closest_steps(flat, ref, seq_info, degrees, period, tol, threshold)
        return np.moveaxis(out.reshape(shape), 0, axis)
    limits = np.broadcast_to(limits, frame_shape[:-1] + (3, 2)).reshape(-1, 3, 2)
    out = np.empty_like(flat)
    todo = np.ones(flat.shape[1], dtype=bool)
    if threshold is not None:
        # With a jump rule, a curve that the closest-step rule already keeps inside its limits
        # stays as that rule makes it: the whole-curve optimum would otherwise carry the take
        # after a real jump (a spliced T-pose) onto the other branch to save length.
        plain = _closest_steps(flat, ref, seq_info, degrees, period, tol, threshold)
        low, high = limits[None, :, :, 0], limits[None, :, :, 1]
        inside = cast(np.ndarray, ((plain >= low) & (plain <= high)).all(axis=(0, 2)))  # per curve
        out[:, inside] = plain[:, inside]
        todo = ~inside
    if todo.any():
        from ._bounds import unroll_within

        out[:, todo] = unroll_within(flat[:, todo], None if ref is None else ref[todo],
                                     limits[todo], seq_info, degrees, lock_tol)
    return np.moveaxis(out.reshape(shape), 0, axis)


def _closest_steps(flat: np.ndarray, ref: np.ndarray | None, seq_info: Sequence, degrees: bool,
                   period: float, tol: float, threshold: float | None) -> np.ndarray:
    """Return the closest-step curves of ``flat`` (frames, curves, 3), jump rule if given."""
    jumps = None
    if threshold is not None:
        jumps = real_jump_angles(flat, seq_info, degrees, threshold)
        if not jumps.any():
            jumps = None
    # The dispatch: the blocked fast path serves curves with no locked frame, no real jump and
    # no exact tie (it returns None otherwise); the general path serves every curve.
    out = None
    if jumps is None and flat.shape[0] > 1:
        out = unroll_off_lock(flat, ref, seq_info, period, tol)
    if out is None:
        out = unroll_general(flat, ref, seq_info, period, tol, jumps, threshold)
    return fold_into_range(out, period)
