"""Blocked path of unroll: stretches of frames with no frame at gimbal lock.

The common case, so it decides unroll's speed: one pass over blocks of frames, temporaries
small and reused, only the last frame's branch and whole turns carried between blocks. Off
lock, each frame is a branch of its input plus whole turns; the branch given the previous
branch is a two-state recurrence (the costs of keeping and of changing branch do not depend
on the previous branch), solved with a cumulative sum of swaps, and the whole turns are a
cumulative sum of integer step counts. A frame where the recurrence cannot decide as
:func:`~eulerfilter._equivalents.closest` does (a tie between the branches, or a step of
half a turn, within the rounding of either computation: ``tie_band``) restarts the
recurrence there with closest's own decision.

Where numba imports, :func:`follow` and :func:`any_locked` hand their loops to
:mod:`eulerfilter._compiled` (one pass per frame instead of about a hundred NumPy passes per
block); the restarts at ties stay here, so both paths restart at the same frames.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _compiled
from .._equivalents import lock_distances, nearest_branch, tie_band, turn_parts
from .._seq import Sequence
from . import locked
from .branches import branch_costs, branch_offsets

#: Bytes of one block of frames (all curves, three angles, float64): large enough to amortise
#: NumPy's per-call cost, small enough that the block's temporaries (about a dozen of this
#: size) stay in cache and are reused from block to block, however many curves there are.
BLOCK_BYTES = 3 << 17


def block_frames(series: int) -> int:
    """Frames per block for ``series`` curves (16384 for one curve; at least 2)."""
    return max(2, BLOCK_BYTES // (24 * max(series, 1)))


def any_locked(x: np.ndarray, seq: Sequence, period: float, tol: float) -> bool:
    """Whether any frame of ``x`` (T, N, 3) has its middle angle within ``tol`` of a lock."""
    compiled = _compiled.unroll_kernels()
    if compiled is not None:
        return bool(compiled.any_locked(x, seq.proper, period, *turn_parts(period), tol))
    block = block_frames(x.shape[1])
    for start in range(0, x.shape[0], block):
        upper, lower = lock_distances(x[start : start + block, ..., 1], seq.proper, period)
        if (upper <= tol).any() or (lower <= tol).any():
            return True
    return False


def unroll_off_lock(
    x: np.ndarray, reference: np.ndarray | None, seq: Sequence, period: float, tol: float
) -> np.ndarray | None:
    """Unroll (T, N, 3) curves with no locked frame; ``reference``: None or (N, 3).

    Returns None if a frame is within ``tol`` of gimbal lock (the general path is needed).
    """
    if any_locked(x, seq, period, tol):
        return None
    out = np.empty_like(x)
    follow_from(x, reference, seq, period, out)
    return out


def follow_from(
    x: np.ndarray, previous: np.ndarray | None, seq: Sequence, period: float, out: np.ndarray
) -> None:
    """Fill ``out`` (T, N, 3) with the unroll of off-lock frames ``x`` after ``previous``.

    ``previous`` (N, 3) is the output just before ``x`` (or unroll's ``reference``): frame 0
    becomes the closest triplet to it. None keeps frame 0 as given.
    """
    series = x.shape[1]
    if previous is None:
        second = np.zeros(series, dtype=bool)
        turns = np.zeros((series, 3))
    else:
        second, turns = decide(x[0], previous, seq, period)
    done = 0
    while True:
        done += follow(x[done:], second, turns, seq, period, out[done:])
        if done >= x.shape[0]:
            return
        # A tie: this frame takes closest's decision from the output before it.
        second, turns = decide(x[done], out[done - 1], seq, period)


def decide(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, period: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~eulerfilter._equivalents.nearest_branch`'s branch and turns, (N, 3) triplets."""
    compiled = _compiled.unroll_kernels()
    if compiled is not None:
        return compiled.nearest_branch(angles, reference, seq.proper, period,
                                       *turn_parts(period))
    if locked.SCALAR_EVENTS and angles.shape == (1, 3) and reference.shape == (1, 3):
        # One curve (the event loop's stretches): Python floats, without NumPy's per-call
        # cost; the same decision bit for bit.
        a0, a1, a2 = (float(v) for v in angles[0])
        r0, r1, r2 = (float(v) for v in reference[0])
        if math.isfinite(a0 + a1 + a2 + r0 + r1 + r2):  # no inf or nan: no NumPy case
            use, t0, t1, t2, _, _, _ = locked.scalar_branch(a0, a1, a2, r0, r1, r2,
                                                            seq.proper, period)
            return np.array([use]), np.array([[t0, t1, t2]])
    second, turns, _, _ = nearest_branch(angles, reference, seq, period)
    return second, turns


def write_frames(
    x: np.ndarray, out: np.ndarray, turns: np.ndarray, second: np.ndarray, period: float,
    seq: Sequence,
) -> None:
    """``out = branch of x plus turns`` for a block, exact for huge inputs, zeros kept.

    Whole turns come off the input first (the exact high part, then the low part), and the
    branch is applied to the reduced value, so huge inputs lose no digits. Each sum is written
    as ``a - (-b)`` with ``-b``'s zeros +0.0: subtracting +0.0 returns every value (-0.0
    included) bit-identical, so unchanged values stay unchanged. ``turns`` is overwritten.
    """
    half = 0.5 * period
    high, low = turn_parts(period)
    # The middle of the second branch is offset - b: its turns come off b negated.
    turns[..., 1] = np.where(second, -turns[..., 1], turns[..., 1])
    negative = np.negative(turns).astype(np.float64)
    np.multiply(negative, high, out=out)
    np.subtract(x, out, out=out)
    if low:
        negative *= low
        out -= negative
    for col in (0, 2):  # only where the branch changes anything (adding 0.0 would not keep -0.0)
        np.add(out[..., col], half, out=out[..., col], where=second)
    middle_offset = 0.0 if seq.proper else half
    np.subtract(middle_offset, out[..., 1], out=out[..., 1], where=second)


def follow(
    x: np.ndarray, second: np.ndarray, turns: np.ndarray, seq: Sequence, period: float,
    out: np.ndarray,
) -> int:
    """Fill ``out[:k]`` from frame 0's state, following the recurrence; return ``k``.

    ``second`` (N,) and ``turns`` (N, 3) are frame 0's branch and whole turns. ``k`` is the
    number of frames written: all of them, or up to (not including) the first exact tie
    between branches. The compiled loop, when available, does the same per frame.
    """
    half = 0.5 * period
    branch = second.astype(np.int8)
    turns = turns.astype(np.int64)
    block = block_frames(x.shape[1])
    compiled = _compiled.unroll_kernels()
    if compiled is not None:
        return compiled.follow(x, branch, turns, seq.proper, period, *turn_parts(period), block,
                               out)
    write_frames(x[:1], out[:1], turns[None].copy(), branch[None].astype(bool), period, seq)
    count = x.shape[0]
    for start in range(1, count, block):
        stop = min(count, start + block)
        span = x[start - 1 : stop]
        steps = span[1:] - span[:-1]
        same, cross = branch_costs(span, steps, seq, period)
        swap = cross < same
        block_branch = np.empty((stop - start + 1,) + branch.shape, dtype=np.int8)
        block_branch[0] = branch
        np.cumsum(swap, axis=0, dtype=np.int8, out=block_branch[1:])  # int8 wraps; parity kept
        block_branch[1:] &= 1
        block_branch[1:] ^= branch
        # Whole turns between consecutive chosen branch triplets, rounded half up; a step of
        # exactly half a turn (q + 1/2 an integer) is a tie.
        # (Integers: NumPy's cumulative sums are faster on integers than on float64.)
        outer, middle = branch_offsets(span[..., 1], block_branch, seq, half)
        step_turns = np.empty((stop - start,) + turns.shape, dtype=np.int64)
        change = outer[:-1] - outer[1:]
        middle += span[..., 1]
        quotients = [np.subtract(change, steps[..., 0]), middle[:-1] - middle[1:],
                     np.subtract(change, steps[..., 2])]
        # Near-ties restart too: closest decides them within tie_band of the magnitudes of
        # the outputs, which here grow by at most a turn a frame from the carried turns. Twice
        # that band covers both computations' rounding, so every frame the recurrence keeps is
        # one that closest decides the same way.
        scale = np.abs(span).max(initial=0.0) + period * (
            np.abs(turns).max(initial=0) + (stop - start) + 1)
        band = 2 * tie_band(scale, period)
        tied = np.abs(cross - same) <= band
        tie_found = bool(tied.any())
        for col, quotient in enumerate(quotients):
            quotient /= period
            quotient += 0.5
            whole = np.floor(quotient)
            step_turns[..., col] = whole
            quotient -= whole  # near 0 or 1 at a half-turn step
            near = (quotient <= band / period) | (quotient >= 1 - band / period)
            if near.any():
                tied |= near
                tie_found = True
        ties: np.ndarray | tuple[()] = ()
        if tie_found:  # stop before the first tie frame; the caller restarts there
            ties = np.flatnonzero(tied.reshape(tied.shape[0], -1).any(axis=1))
            stop = start + int(ties[0])
            block_branch = block_branch[: stop - start + 1]
            step_turns = step_turns[: stop - start]
        np.cumsum(step_turns, axis=0, out=step_turns)
        step_turns += turns
        if stop > start:
            turns = step_turns[-1].copy()
            branch = block_branch[-1].copy()
            write_frames(x[start:stop], out[start:stop], step_turns,
                         block_branch[1:].astype(bool), period, seq)
        if len(ties):
            return stop
    return count
