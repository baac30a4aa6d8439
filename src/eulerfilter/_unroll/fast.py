"""Blocked fast path of unroll: curves with no frame at gimbal lock and no exact tie.

The common case, so it decides unroll's speed: one pass over blocks of frames, temporaries
small and reused, only the last frame's branch and whole turns carried between blocks.
"""

from __future__ import annotations

import numpy as np

from .._equivalents import lock_distances, nearest_branch, turn_parts
from .._seq import Sequence
from .branches import branch_costs, branch_offsets

#: Frames per block: large enough to amortise NumPy's per-call cost, small enough that the
#: temporaries stay in cache and are reused from block to block.
BLOCK = 1 << 14


def unroll_off_lock(
    x: np.ndarray, reference: np.ndarray | None, seq: Sequence, period: float, tol: float
) -> np.ndarray | None:
    """Unroll (T, N, 3) curves with no locked frame and no exact tie; ``reference``: None or (N, 3).

    Returns None when the general path is needed. Same recurrence as
    :func:`eulerfilter._unroll.general.unroll_general`, in
    one pass over blocks of frames: the temporaries stay small and in cache, and only the
    branch and the whole-turn counts of the last frame are carried from block to block.
    """
    half = 0.5 * period
    out = np.empty_like(x)
    turns = np.zeros(x.shape[1:], dtype=np.int64)  # whole turns of the latest frame
    branch = np.zeros(x.shape[1:-1], dtype=np.int8)  # its branch (1 = second)
    if reference is not None:
        _, use_second, start_turns = nearest_branch(x[0], reference, seq, period)
        turns = start_turns.astype(np.int64)
        branch = use_second.astype(np.int8)

    high, low = turn_parts(period)

    mid_offset = 0.0 if seq.proper else half  # second-branch middle: mid_offset - b

    def write(frames: slice, block_turns: np.ndarray, block_branch: np.ndarray) -> None:
        # Whole turns come off the input first (the exact high part, then the low part), and
        # the branch is applied to the reduced value, so huge inputs lose no digits. Each sum
        # is written as a - (-b) with -b's zeros +0.0: subtracting +0.0 returns every value
        # (-0.0 included) bit-identical, so unchanged values stay unchanged.
        second = block_branch.astype(bool)
        # The middle of the second branch is mid_offset - b: its turns come off b negated.
        block_turns[..., 1] = np.where(second, -block_turns[..., 1], block_turns[..., 1])
        negative = np.negative(block_turns).astype(np.float64)
        reduced = out[frames]
        np.multiply(negative, high, out=reduced)
        np.subtract(x[frames], reduced, out=reduced)
        if low:
            negative *= low
            reduced -= negative
        for col in (0, 2):  # only where the branch changes anything (adding 0.0 would not
            np.add(reduced[..., col], half, out=reduced[..., col], where=second)  # keep -0.0)
        np.subtract(mid_offset, reduced[..., 1], out=reduced[..., 1], where=second)

    count = x.shape[0]
    for start in range(0, count, BLOCK):
        stop = min(count, start + BLOCK)
        upper, lower = lock_distances(x[start:stop, ..., 1], seq.proper, period)
        if (upper <= tol).any() or (lower <= tol).any():
            return None
    write(slice(0, 1), turns[None].copy(), branch[None])
    for start in range(1, count, BLOCK):
        stop = min(count, start + BLOCK)
        span = x[start - 1 : stop]
        steps = span[1:] - span[:-1]
        same, cross = branch_costs(span, steps, seq, period)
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
        outer, middle = branch_offsets(span[..., 1], block_branch, seq, half)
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
