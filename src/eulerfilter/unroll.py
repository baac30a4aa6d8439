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
from .closest import (
    apply_turns,
    closest_kernel,
    lock_distances,
    lock_sign_and_mask,
    nearest_branch,
    other_branch,
    period_of,
    turn_parts,
)
from .conversions import BLOCK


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


def _take_frames(array: np.ndarray, frame_index: np.ndarray) -> np.ndarray:
    """``array[frame_index[t, n], n]`` for a (T, N, ...) array and a (T, N) index."""
    index = frame_index.reshape(frame_index.shape + (1,) * (array.ndim - 2))
    return np.take_along_axis(array, index, axis=0)


def _forward_fill_index(mark: np.ndarray) -> np.ndarray:
    """For each (t, n), the last t' <= t with ``mark[t', n]`` (0 if none)."""
    frames = np.arange(mark.shape[0]).reshape((-1,) + (1,) * (mark.ndim - 1))
    return np.maximum.accumulate(np.where(mark, frames, 0), axis=0)


class _Curves:
    """The per-frame data of one unroll: inputs, branches and the branch recurrence.

    Everything here depends on the input only; the recurrence's unknowns (the branch and turns
    at the start of each off-lock segment) are filled in by :func:`_unroll_kernel`.
    """

    def __init__(self, x: np.ndarray, seq, period: float, tol: float, jumps: np.ndarray | None):
        """``jumps``: None, or (T, N) real-jump angles (0 where a frame is no jump)."""
        self.x = x
        self.seq = seq
        self.period = period
        half = 0.5 * period
        self.second = other_branch(x, seq, half)
        self.locked, self.sign = lock_sign_and_mask(x[..., 1], seq, period, tol)
        count = x.shape[0]

        # Off lock, the closest triplet to the previous output is a branch of this frame plus
        # whole turns. Staying on the same branch costs the wrapped steps; changing branch
        # costs half a turn minus each outer step and the wrapped "cross" step of the middle.
        # The costs are symmetric in the previous branch, so each frame either keeps the branch
        # (identity), swaps it, or - on an exact tie - returns to the first branch (constant).
        # Across a real jump of angle t nearness cannot tell a flip from motion: the frame
        # leaves its own branch only for one nearer by more than t, and returns to it when
        # that is no farther than staying (``jumps``; t = 0 gives the plain rule).
        same, cross = _branch_costs(x, x[1:] - x[:-1], seq, period)
        swap = np.zeros(self.locked.shape, dtype=bool)
        reset = np.zeros(self.locked.shape, dtype=bool)
        gain = same - cross  # how much nearer the other branch is
        margin = 0.0 if jumps is None else jumps[1:]
        swap[1:] = gain > margin
        reset[1:] = (gain >= 0) & (gain <= margin)

        # Off-lock segments start at frame 0 and after each run of locked frames.
        self.segment_start = ~self.locked
        if count > 1:
            self.segment_start[1:] &= self.locked[:-1]
        anchor = self.segment_start | self.locked | reset
        swap &= ~anchor
        last_anchor = _forward_fill_index(anchor)
        swaps = np.cumsum(swap, axis=0)
        self.parity = ((swaps - _take_frames(swaps, last_anchor)) & 1).astype(bool)
        self.from_start = _take_frames(self.segment_start, last_anchor)
        self.segment_of = _forward_fill_index(self.segment_start)

    def trajectory(self, start_branch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chosen branch triplets and cumulative turns, given each segment's start branch.

        ``start_branch`` is a (T, N) bool array read at each frame's segment start. Returns
        ``z`` (T, N, 3), the branch triplet of every frame, and ``turns`` (T, N, 3), the
        cumulative whole turns from frame 0 (only differences within a segment matter).
        """
        branch = (self.from_start & _take_frames(start_branch, self.segment_of)) ^ self.parity
        z = np.where(branch[..., None], self.second, self.x)
        steps = np.round((z[:-1] - z[1:]) / self.period)
        steps[self.segment_start[1:] | self.locked[1:]] = 0.0
        turns = np.zeros(z.shape)
        np.cumsum(steps, axis=0, out=turns[1:])
        return z, turns


def _lock_run_steps(curves: _Curves) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative turns and continuum offsets for frames inside runs of locked frames.

    Inside a run every frame is a continuum; the step from the previous output is kept as the
    input's own step when that step is already optimal (so locked stretches that need no change
    stay bit-identical), otherwise the residual of ``a + s*c`` is split evenly. Both depend on
    the input only, so they accumulate with ``cumsum``.
    """
    x, period = curves.x, curves.period
    count = x.shape[0]
    turns = np.zeros(x.shape)
    offset = np.zeros(x.shape[:-1])
    if count < 2:
        return turns, offset
    inside = curves.locked[1:] & curves.locked[:-1] & (curves.sign[1:] == curves.sign[:-1])
    sign = curves.sign[1:]
    raw = x[1:] - x[:-1]
    step_turns = -np.round(raw / period)
    step = raw + step_turns * period
    total = step[..., 0] + sign * step[..., 2]
    wrap_count = np.round(total / period)
    residual = total - wrap_count * period
    step_turns[..., 2] -= sign * wrap_count
    third = step[..., 2] - sign * wrap_count * period
    slack = 8 * np.finfo(float).eps * (np.abs(x[1:, ..., 0]) + np.abs(x[1:, ..., 2]) + period)
    keep = np.abs(step[..., 0]) + np.abs(third) <= np.abs(residual) + slack
    split = np.where(keep, 0.0, 0.5 * residual - step[..., 0])
    step_turns[~inside] = 0.0
    split[~inside] = 0.0
    np.cumsum(step_turns, axis=0, out=turns[1:])
    np.cumsum(split, axis=0, out=offset[1:])
    return turns, offset


def _locked_runs(locked: np.ndarray, sign: np.ndarray):
    """Maximal runs of locked frames with one lock sign, ordered by (series, start frame).

    Returns ``starts`` (R, 2) as (frame, series) pairs, the last frame of each run (R,), and
    each run's ordinal within its series (R,).
    """
    run_start = locked.copy()
    run_start[1:] &= ~locked[:-1] | (sign[1:] != sign[:-1])
    continues = np.zeros(locked.shape, dtype=bool)
    continues[1:] = locked[1:] & ~run_start[1:]
    run_end = locked.copy()
    run_end[:-1] &= ~continues[1:]

    def by_series(pairs: np.ndarray) -> np.ndarray:
        return pairs[np.lexsort((pairs[:, 0], pairs[:, 1]))]

    starts = by_series(np.argwhere(run_start))
    ends = by_series(np.argwhere(run_end))
    new_series = np.r_[True, starts[1:, 1] != starts[:-1, 1]]
    index = np.arange(len(starts))
    ordinal = index - np.maximum.accumulate(np.where(new_series, index, 0))
    return starts, ends[:, 0], ordinal


def _branch_costs(x: np.ndarray, steps: np.ndarray, seq, period: float):
    """L1 costs of staying on a branch and of changing it, between consecutive frames.

    ``x`` is (T', N, 3) and ``steps`` its ``x[1:] - x[:-1]``. Staying costs the wrapped
    steps; changing costs half a turn minus each outer step, plus the wrapped cross step of
    the middle angle (Tait-Bryan: (half - b) - b_prev; proper: -b - b_prev). Both are
    symmetric in the previous branch. Returns ``(same, cross)``, each (T'-1, N).
    """
    wrapped = np.divide(steps, period)
    np.rint(wrapped, out=wrapped)
    wrapped *= period
    np.subtract(steps, wrapped, out=wrapped)
    np.abs(wrapped, out=wrapped)
    same = wrapped[..., 0] + wrapped[..., 1]
    same += wrapped[..., 2]
    b = x[..., 1]
    cross = b[1:] + b[:-1]
    if not seq.proper:
        cross -= 0.5 * period
    cross_turns = np.divide(cross, period)
    np.rint(cross_turns, out=cross_turns)
    cross_turns *= period
    cross -= cross_turns
    np.abs(cross, out=cross)
    cross += period
    cross -= wrapped[..., 0]
    cross -= wrapped[..., 2]
    return same, cross


def _branch_offsets(b: np.ndarray, branch: np.ndarray, seq, half: float):
    """Return what the chosen branch adds to the outer angles (0 or half) and to the middle angle.

    The second branch is ``(a + half, half - b, c + half)`` (Tait-Bryan) or
    ``(a + half, -b, c + half)`` (proper): the middle gains ``(half or 0) - 2 b``.
    """
    outer = branch * half
    middle = b * -2.0
    if not seq.proper:
        middle += half
    middle *= branch
    return outer, middle


def _unroll_off_lock(
    x: np.ndarray, reference: np.ndarray | None, seq, period: float, tol: float
) -> np.ndarray | None:
    """Fast path of :func:`_unroll_kernel` for curves with no locked frame and no exact tie.

    Returns None when the general path is needed. Same recurrence as :class:`_Curves`, in
    one pass over blocks of frames: the temporaries stay small and in cache, and only the
    branch and the whole-turn counts of the last frame are carried from block to block.
    """
    half = 0.5 * period
    out = np.empty_like(x)
    turns = np.zeros(x.shape[1:], dtype=np.int64)  # whole turns of the latest frame
    branch = np.zeros(x.shape[1:-1], dtype=np.int8)  # its branch (1 = second)
    if reference is not None:
        _, use_second, start_turns = nearest_branch(x[0], reference, seq, period)
        if np.abs(start_turns).max() >= 2**52:
            return None  # a reference too far away for exact turn counts
        turns = start_turns.astype(np.int64)
        branch = use_second.astype(np.int8)

    high, low = turn_parts(period)

    def write(frames: slice, block_turns: np.ndarray, block_branch: np.ndarray) -> None:
        # out = x + turns * high + (branch offsets + turns * low): the big exact part first.
        # Each sum is written as a - (-b) with -b's zeros made +0.0: subtracting +0.0 returns
        # every value (-0.0 included) bit-identical, so unchanged values stay unchanged.
        negative = np.negative(block_turns).astype(np.float64)
        negative *= high
        np.subtract(x[frames], negative, out=out[frames])
        outer, middle = _branch_offsets(x[frames, ..., 1], block_branch, seq, half)
        np.multiply(block_turns, -low, out=negative)
        negative[..., 0] -= outer
        negative[..., 2] -= outer
        negative[..., 1] -= middle
        negative += 0.0
        out[frames] -= negative

    count = x.shape[0]
    for start in range(0, count, BLOCK):
        stop = min(count, start + BLOCK)
        upper, lower = lock_distances(x[start:stop, ..., 1], seq, period)
        if (upper <= tol).any() or (lower <= tol).any():
            return None
    write(slice(0, 1), turns[None].copy(), branch[None])
    for start in range(1, count, BLOCK):
        stop = min(count, start + BLOCK)
        span = x[start - 1 : stop]
        steps = span[1:] - span[:-1]
        same, cross = _branch_costs(span, steps, seq, period)
        if np.any(cross == same):
            return None  # an exact tie resets to the first branch: the general path
        swap = cross < same
        block_branch = np.empty((stop - start + 1,) + branch.shape, dtype=np.int8)
        block_branch[0] = branch
        np.cumsum(swap, axis=0, dtype=np.int8, out=block_branch[1:])  # int8 wraps; parity kept
        block_branch[1:] &= 1
        block_branch[1:] ^= branch
        # Whole turns between consecutive chosen branch triplets.
        # (Integers: NumPy's cumulative sums are faster on integers than on float64.)
        outer, middle = _branch_offsets(span[..., 1], block_branch, seq, half)
        step_turns = np.empty(steps.shape, dtype=np.int64)
        change = outer[:-1] - outer[1:]
        for col in (0, 2):
            step = np.subtract(change, steps[..., col])
            step /= period
            step_turns[..., col] = np.rint(step, out=step)
        middle += span[..., 1]
        step = middle[:-1] - middle[1:]
        step /= period
        step_turns[..., 1] = np.rint(step, out=step)
        np.cumsum(step_turns, axis=0, out=step_turns)
        step_turns += turns
        turns = step_turns[-1].copy()
        branch = block_branch[-1].copy()
        write(slice(start, stop), step_turns, block_branch[1:])
    return out


def _unroll_kernel(
    x: np.ndarray,
    reference: np.ndarray | None,
    seq,
    degrees: bool,
    lock_tol: float,
    jumps: np.ndarray | None = None,
) -> np.ndarray:
    """Unroll (T, N, 3) curves along axis 0; ``reference`` is None or (N, 3).

    ``jumps`` (T, N), if given, holds each frame's real-jump angle (0 if none): such a frame
    leaves its own branch only for one nearer by more than that, and returns to it when that
    is no farther than staying.
    """
    period = period_of(degrees)
    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    count, series = x.shape[:2]
    if jumps is not None and not jumps.any():
        jumps = None
    if count > 1 and jumps is None:
        fast = _unroll_off_lock(x, reference, seq, period, tol)
        if fast is not None:
            return fast
    curves = _Curves(x, seq, period, tol, jumps)
    locked = curves.locked

    start_branch = np.zeros((count, series), dtype=bool)
    start_turns = np.zeros(x.shape)
    if reference is not None:
        _, use_second, turns = nearest_branch(x[0], reference, seq, period)
        start_branch[0] = use_second & ~locked[0]
        start_turns[0] = np.where(locked[0][:, None], 0.0, turns)

    if not locked.any():
        z, turns = curves.trajectory(start_branch)
        seg = curves.segment_of
        return apply_turns(z, _take_frames(start_turns, seg) + turns - _take_frames(turns, seg),
                           period)

    # Runs of locked frames: each needs the output just before it, which depends on everything
    # earlier, so runs are visited in order (one pass per run *ordinal*, all series at once);
    # each visit is O(1) per series thanks to the precomputed trajectories and sums.
    z_first, turns_first = curves.trajectory(np.zeros((count, series), dtype=bool))
    z_second, turns_second = curves.trajectory(np.ones((count, series), dtype=bool))
    run_turns, run_offset = _lock_run_steps(curves)
    sign = curves.sign
    starts, run_end_frame, ordinal = _locked_runs(locked, sign)

    entry = np.empty((len(starts), 3))
    last_output = np.empty((series, 3))

    def run_output(run: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Return outputs of locked frames ``frame`` belonging to runs ``run``."""
        f0, n = starts[run, 0], starts[run, 1]
        s = sign[f0, n]
        rel_turns = run_turns[frame, n] - run_turns[f0, n]
        rel_offset = run_offset[frame, n] - run_offset[f0, n]
        xf, x0, y0 = x[frame, n], x[f0, n], entry[run]
        # The entry keeps the input's branch (closest_kernel does at lock), so each angle is
        # the input plus its whole turns, the entry's offset and the split offsets.
        delta = y0 - x0
        delta[:, 0] += rel_offset
        delta[:, 2] -= s * rel_offset
        turned = apply_turns(xf, rel_turns, period)
        return np.where(delta == 0, turned, turned + delta)

    def segment_output(frame: np.ndarray, n: np.ndarray) -> np.ndarray:
        """Return outputs of off-lock frames whose segment start is already resolved."""
        s = curves.segment_of[frame, n]
        second = start_branch[s, n][:, None]
        z = np.where(second, z_second[frame, n], z_first[frame, n])
        cumulative = np.where(second, turns_second[frame, n] - turns_second[s, n],
                              turns_first[frame, n] - turns_first[s, n])
        return apply_turns(z, start_turns[s, n] + cumulative, period)

    for level in range(int(ordinal.max()) + 1):
        run = np.flatnonzero(ordinal == level)
        f0, n = starts[run, 0], starts[run, 1]
        before = f0 - 1
        prev = np.empty((len(run), 3))
        at_start = before < 0
        after_run = ~at_start & locked[np.maximum(before, 0), n]
        after_segment = ~at_start & ~after_run
        prev[after_run] = last_output[n[after_run]]
        if after_segment.any():
            prev[after_segment] = segment_output(before[after_segment], n[after_segment])
        y0 = np.empty((len(run), 3))
        y0[~at_start] = closest_kernel(x[f0[~at_start], n[~at_start]], prev[~at_start], seq,
                                       degrees, lock_tol)
        if at_start.any():
            first = x[0, n[at_start]]
            y0[at_start] = (first if reference is None else
                            closest_kernel(first, reference[n[at_start]], seq, degrees, lock_tol))
        entry[run] = y0
        f1 = run_end_frame[run]
        y1 = run_output(run, f1)
        last_output[n] = y1
        nxt = f1 + 1
        has_next = nxt < count
        has_next[has_next] = ~locked[nxt[has_next], n[has_next]]
        if has_next.any():
            sn, nn = nxt[has_next], n[has_next]
            _, use_second, turns = nearest_branch(x[sn, nn], y1[has_next], seq, period)
            start_branch[sn, nn] = use_second
            start_turns[sn, nn] = turns

    out = np.empty_like(x)
    free = ~locked
    z = np.where(start_branch[curves.segment_of, np.arange(series)][..., None], z_second, z_first)
    cumulative = np.where(
        start_branch[curves.segment_of, np.arange(series)][..., None],
        turns_second - _take_frames(turns_second, curves.segment_of),
        turns_first - _take_frames(turns_first, curves.segment_of),
    )
    all_free = apply_turns(z, _take_frames(start_turns, curves.segment_of) + cumulative, period)
    out[free] = all_free[free]
    lock_frames = np.argwhere(locked)
    run_index = np.full(locked.shape, -1, dtype=np.int64)
    run_index[starts[:, 0], starts[:, 1]] = np.arange(len(starts))
    run_index = np.maximum.accumulate(run_index, axis=0)
    if len(lock_frames):
        lf, ln = lock_frames[:, 0], lock_frames[:, 1]
        out[lf, ln] = run_output(run_index[lf, ln], lf)
    return out


def unroll(
    angles, seq, *, axis=0, reference=None, degrees=False, lock_tol=1e-9, jump_threshold=None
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
        artefact. Across a jump of angle ``t`` nearness cannot tell a flip from motion (the
        branch nearest a spliced T-pose would carry the rest of the take onto the other
        branch), so such a frame leaves its own branch only for one nearer by more than
        ``t``, and returns to its own branch when that is no farther than staying on the
        other. Whole turns still follow, and the rotation jump itself stays. None (default):
        no frame is treated as a jump.

    Returns
    -------
    ndarray
        Same shape, float64. Every frame encodes its input rotation (exactly off lock; within
        ``pi * lock_tol`` where the continuum was used). A curve that is already continuous
        comes back bit-identical, and ``unroll(unroll(x)) == unroll(x)``.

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
    if moved.shape[0] == 0 or moved.size == 0:
        return angles.copy()
    flat = np.ascontiguousarray(moved).reshape(moved.shape[0], -1, 3)
    jumps = None
    if jump_threshold is not None:
        jumps = real_jump_angles(flat, seq_info, degrees, float(jump_threshold))
    out = _unroll_kernel(flat, ref, seq_info, degrees, lock_tol, jumps)
    return np.moveaxis(out.reshape(moved.shape), 0, axis)
