"""Runs of frames at gimbal lock, one curve at a time.

At lock only ``w = a + s*c`` (and the middle angle) is fixed by the rotation; the free
combination ``d = a - s*c`` is whatever the curve needs. In a run of locked frames:

- the entry frame is the closest triplet to the output before the run (or to unroll's
  ``reference``); a run at frame 0 with no reference starts from frame 0 as given;
- the middle angle and ``w`` follow the input's own steps, wrapped to at most half a turn
  (they move as the rotation does);
- when an off-lock frame follows the run (and it is no real jump), ``unroll`` looks ahead:
  that frame's closest triplet to the end of the run (``d`` held) gives the ``d`` the curve
  needs where it leaves, and ``d`` moves there evenly over the run's steps, so the way out is
  no jump. A run at frame 0 with no reference takes that ``d`` from its first frame (frame 0's
  free combination comes from the first frame off lock);
- otherwise (the run ends the curve, or a real jump or another lock follows) each frame is
  the closest triplet to the output before it, as a loop of ``closest_euler`` gives.

Outputs are built as ``input + whole turns + a small offset`` from per-frame quantities,
never by summing offsets over frames, so long runs do not drift, and an offset that rounds to
nothing is dropped, so ``unroll(unroll(x)) == unroll(x)`` bit for bit.
"""

from __future__ import annotations

import numpy as np

from .._equivalents import apply_turns, closest, continuum_keeps, shift_nearest
from .._seq import Sequence

#: Rounds of the keep-or-split fixed point before a frame-by-frame loop takes over.
ROUNDS = 12


def own_steps(frames: np.ndarray, sign: float, period: float) -> np.ndarray:
    """Whole turns (L-1, 3) that make each step of ``frames`` (L, 3) at most half a turn.

    The step of ``w = a + s*c`` is wrapped too, by a turn of ``a``.
    """
    steps = frames[1:] - frames[:-1]
    turns = np.round(-steps / period)
    wrapped = apply_turns(steps, turns, period)
    turns[:, 0] += np.round(-(wrapped[:, 0] + sign * wrapped[:, 2]) / period)
    return turns


def free_part(values: np.ndarray, sign: float) -> np.ndarray:
    """``d = a - s*c`` of triplets (or of differences of triplets)."""
    return values[..., 0] - sign * values[..., 2]


def fixed_part(values: np.ndarray, sign: float) -> np.ndarray:
    """``w = a + s*c`` of triplets (or of differences of triplets)."""
    return values[..., 0] + sign * values[..., 2]


class Run:
    """One run of locked frames and the input's own path through it.

    The own path moves each frame by whole turns so that every step (each angle's and that of
    ``w = a + s*c``) is at most half a turn. ``w_change`` is the change of ``w`` along it from
    the first frame, computed from each frame's input alone (no sums over frames), and
    ``turns`` the whole turns of the path. Outputs change ``w`` as the own path does and
    ``d = a - s*c`` as the caller decides, from an anchor triplet.
    """

    def __init__(self, frames: np.ndarray, sign: float, period: float):
        self.frames = frames
        self.sign = sign
        self.period = period
        turns = np.zeros(frames.shape)
        np.cumsum(own_steps(frames, sign, period), axis=0, out=turns[1:])
        relative = apply_turns(frames - frames[0], turns, period)
        self.w_change = fixed_part(relative, sign)
        self.turns = turns

    def from_anchor(
        self, anchor: np.ndarray, anchor_frame: np.ndarray, free: np.ndarray | None = None
    ) -> np.ndarray:
        """Return outputs from anchor triplets (L, 3) at frames ``anchor_frame`` (L,).

        ``w`` follows the own path from the anchor's, ``d`` keeps the anchor's plus ``free``;
        a frame with nothing to add (changes of ``w`` within the inputs' rounding count as
        none) is the anchor's outer angles exactly. The middle angle is the input's, moved by
        the whole turns that put it next to the anchor's.
        """
        change = self.w_change - self.w_change[anchor_frame]
        slack = 8 * np.finfo(float).eps * (
            np.abs(self.frames[:, 0]) + np.abs(self.frames[:, 2]) + self.period
        )
        half_w = 0.5 * np.where(np.abs(change) <= slack, 0.0, change)
        half_d = np.zeros_like(half_w) if free is None else 0.5 * free
        out = np.empty_like(anchor)
        da, dc = half_w + half_d, self.sign * (half_w - half_d)
        out[:, 0] = np.where(da == 0, anchor[:, 0], anchor[:, 0] + da)
        out[:, 2] = np.where(dc == 0, anchor[:, 2], anchor[:, 2] + dc)
        middle_turns = self.turns[:, 1] + np.round(
            (anchor[:, 1] - apply_turns(self.frames[anchor_frame, 1],
                                        self.turns[anchor_frame, 1], self.period))
            / self.period)
        out[:, 1] = apply_turns(self.frames[:, 1], middle_turns, self.period)
        return out

    def snapped(self, out: np.ndarray) -> np.ndarray:
        """``out`` with values within a few ulps of the input replaced by the input."""
        slack = 16 * np.finfo(float).eps * (np.abs(self.frames) + self.period)
        return np.where(np.abs(out - self.frames) <= slack, self.frames, out)


def locked_run(
    x: np.ndarray,
    first: int,
    last: int,
    sign: float,
    previous: np.ndarray | None,
    exit_frame: int | None,
    seq: Sequence,
    period: float,
    tol: float,
) -> np.ndarray:
    """Return the outputs (L, 3) of the locked frames ``first..last`` of one curve ``x`` (T, 3).

    ``previous`` is the output before the run (or unroll's ``reference`` for a run at frame
    0), None if there is neither. ``exit_frame`` is the off-lock frame after the run to look
    ahead to, or None.
    """
    frames = x[first : last + 1]
    count = frames.shape[0]
    entry = frames[0] if previous is None else closest(frames[0], previous, seq, period, tol)
    run = Run(frames, sign, period)
    if exit_frame is None:
        return run.snapped(closest_chain(run, entry, seq, period, tol))
    at_entry = np.zeros(count, dtype=np.int64)
    anchors = np.broadcast_to(entry, frames.shape)
    held = run.from_anchor(anchors, at_entry)
    target = closest(x[exit_frame], held[-1], seq, period, tol)
    gap = free_part(target - held[-1], sign)  # the change of d that the exit needs
    share = np.full(count, gap) if previous is None else gap * np.arange(count) / count
    return run.snapped(run.from_anchor(anchors, at_entry, share))


def closest_chain(
    run: Run, entry: np.ndarray, seq: Sequence, period: float, tol: float
) -> np.ndarray:
    """Each frame after the entry the closest triplet to the output before it.

    At lock closest keeps a frame whose outer angles already lie on the optimal segment and
    otherwise holds ``d`` (the even split). Which frames keep depends on the outputs before
    them, so the pattern is found as a fixed point (start: all held; each round recomputes
    every frame's decision from the previous round's outputs, vectorised), which settles in a
    round or two; a frame-by-frame loop finishes if it has not after ``ROUNDS`` rounds.
    """
    frames, sign = run.frames, run.sign
    count = frames.shape[0]
    kept = np.zeros(count, dtype=bool)
    shifted = np.broadcast_to(entry, (count - 1, 3))
    out = chain_outputs(run, entry, kept, shifted)
    for _ in range(ROUNDS):
        new_shifted = shift_nearest(frames[1:], out[:-1], period)
        keeps, _ = continuum_keeps(new_shifted[:, 0], new_shifted[:, 2], out[:-1, 0],
                                   out[:-1, 2], sign, period)
        new_kept = np.r_[False, keeps]
        if np.array_equal(new_kept, kept) and np.array_equal(new_shifted[keeps],
                                                             shifted[keeps]):
            return out
        kept, shifted = new_kept, new_shifted
        out = chain_outputs(run, entry, kept, shifted)
    for t in range(1, count):  # rare: decisions that keep changing from round to round
        out[t] = closest(frames[t], out[t - 1], seq, period, tol)
    return out


def chain_outputs(
    run: Run, entry: np.ndarray, kept: np.ndarray, shifted: np.ndarray
) -> np.ndarray:
    """Return outputs for a keep pattern: kept frames as shifted, others from the last kept."""
    count = kept.shape[0]
    anchor_frame = np.maximum.accumulate(np.where(kept, np.arange(count), 0))
    values = np.empty((count, 3))
    values[0] = entry
    values[1:] = shifted
    return run.from_anchor(values[anchor_frame], anchor_frame)
