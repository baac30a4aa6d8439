"""General path of unroll: exact ties, real jumps and runs of frames at gimbal lock.

Off lock the branch choice is a two-state recurrence (keep, swap, or reset to the given
branch) solved with cumulative sums; whole turns are integer cumulative sums. A run of locked
frames needs the output just before it, so runs are visited in order, one vectorised pass per
run ordinal over all curves, each O(1) per curve thanks to precomputed trajectories.
"""

from __future__ import annotations

import numpy as np

from .._equivalents import (
    apply_turns,
    branch_with_turns,
    closest,
    lock_sign_and_mask,
    nearest_branch,
    other_branch,
)
from .._seq import Sequence
from .branches import branch_costs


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
    at the start of each off-lock segment) are filled in by :func:`unroll_general`.
    """

    def __init__(
        self, x: np.ndarray, seq: Sequence, period: float, tol: float, jumps: np.ndarray | None
    ):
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
        same, cross = branch_costs(x, x[1:] - x[:-1], seq, period)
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
        self.swap_parity = ((swaps - _take_frames(swaps, last_anchor)) & 1).astype(bool)
        self.from_start = _take_frames(self.segment_start, last_anchor)
        self.segment_of = _forward_fill_index(self.segment_start)

    def trajectory(self, start_branch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chosen branches and cumulative turns, given each segment's start branch.

        ``start_branch`` is a (T, N) bool array read at each frame's segment start. Returns
        ``branch`` (T, N), True where a frame takes its second branch, and ``turns``
        (T, N, 3), the cumulative whole turns from frame 0 (only differences within a
        segment matter).
        """
        branch = (self.from_start & _take_frames(start_branch, self.segment_of)) ^ self.swap_parity
        z = np.where(branch[..., None], self.second, self.x)
        steps = np.round((z[:-1] - z[1:]) / self.period)
        steps[self.segment_start[1:] | self.locked[1:]] = 0.0
        turns = np.zeros(z.shape)
        np.cumsum(steps, axis=0, out=turns[1:])
        return branch, turns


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


def unroll_general(
    x: np.ndarray,
    reference: np.ndarray | None,
    seq: Sequence,
    period: float,
    tol: float,
    jumps: np.ndarray | None = None,
) -> np.ndarray:
    """Unroll (T, N, 3) curves along axis 0; ``reference`` is None or (N, 3).

    ``jumps`` (T, N), if given, holds each frame's real-jump angle (0 if none): such a frame
    leaves its own branch only for one nearer by more than that, and returns to it when that
    is no farther than staying.
    """
    count, series = x.shape[:2]
    curves = _Curves(x, seq, period, tol, jumps)
    locked = curves.locked

    start_branch = np.zeros((count, series), dtype=bool)
    start_turns = np.zeros(x.shape)
    if reference is not None:
        _, use_second, turns = nearest_branch(x[0], reference, seq, period)
        start_branch[0] = use_second & ~locked[0]
        start_turns[0] = np.where(locked[0][:, None], 0.0, turns)

    if not locked.any():
        branch, turns = curves.trajectory(start_branch)
        seg = curves.segment_of
        total = _take_frames(start_turns, seg) + turns - _take_frames(turns, seg)
        return branch_with_turns(x, branch, total, seq, period)

    # Runs of locked frames: each needs the output just before it, which depends on everything
    # earlier, so runs are visited in order (one pass per run *ordinal*, all series at once);
    # each visit is O(1) per series thanks to the precomputed trajectories and sums.
    branch_first, turns_first = curves.trajectory(np.zeros((count, series), dtype=bool))
    branch_second, turns_second = curves.trajectory(np.ones((count, series), dtype=bool))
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
        # the input plus whole turns (the entry's and the run's) and a small offset (the
        # entry's split and the run's). Splitting the entry's offset into whole turns and a
        # remainder keeps huge inputs with small outputs exact.
        entry_turns = np.round((y0 - x0) / period)
        delta = y0 - apply_turns(x0, entry_turns, period)
        delta[:, 0] += rel_offset
        delta[:, 2] -= s * rel_offset
        turned = apply_turns(xf, entry_turns + rel_turns, period)
        return np.where(delta == 0, turned, turned + delta)

    def segment_output(frame: np.ndarray, n: np.ndarray) -> np.ndarray:
        """Return outputs of off-lock frames whose segment start is already resolved."""
        s = curves.segment_of[frame, n]
        second = start_branch[s, n]
        branch = np.where(second, branch_second[frame, n], branch_first[frame, n])
        cumulative = np.where(second[:, None], turns_second[frame, n] - turns_second[s, n],
                              turns_first[frame, n] - turns_first[s, n])
        return branch_with_turns(x[frame, n], branch, start_turns[s, n] + cumulative, seq,
                                 period)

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
        y0[~at_start] = closest(x[f0[~at_start], n[~at_start]], prev[~at_start], seq,
                                period, tol)
        if at_start.any():
            first = x[0, n[at_start]]
            y0[at_start] = (first if reference is None else
                            closest(first, reference[n[at_start]], seq, period, tol))
        entry[run] = y0
        f1 = run_end_frame[run]
        y1 = run_output(run, f1)
        last_output[n] = y1
        nxt = f1 + 1
        has_next = nxt < count
        has_next[has_next] = ~locked[nxt[has_next], n[has_next]]
        if has_next.any():
            sn, nn = nxt[has_next], n[has_next]
            # After a locked frame there is no branch to keep; a real jump still only leaves
            # the frame's own branch for one nearer by more than the jump.
            margin = 0.0 if jumps is None else jumps[sn, nn]
            _, use_second, turns = nearest_branch(x[sn, nn], y1[has_next], seq, period, margin)
            start_branch[sn, nn] = use_second
            start_turns[sn, nn] = turns

    out = np.empty_like(x)
    free = ~locked
    segment = curves.segment_of
    on_second = _take_frames(start_branch, segment)
    branch = np.where(on_second, branch_second, branch_first)
    cumulative = np.where(
        on_second[..., None],
        turns_second - _take_frames(turns_second, segment),
        turns_first - _take_frames(turns_first, segment),
    )
    total = _take_frames(start_turns, segment) + cumulative
    all_free = branch_with_turns(x, branch, total, seq, period)
    out[free] = all_free[free]
    lock_frames = np.argwhere(locked)
    run_index = np.full(locked.shape, -1, dtype=np.int64)
    run_index[starts[:, 0], starts[:, 1]] = np.arange(len(starts))
    run_index = np.maximum.accumulate(run_index, axis=0)
    if len(lock_frames):
        lf, ln = lock_frames[:, 0], lock_frames[:, 1]
        out[lf, ln] = run_output(run_index[lf, ln], lf)
    return out
