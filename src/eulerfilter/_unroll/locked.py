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
    turns = -np.round(steps / period)
    wrapped = apply_turns(steps, turns, period)
    turns[:, 0] -= np.round((wrapped[:, 0] + sign * wrapped[:, 2]) / period)
    return turns


def free_part(values: np.ndarray, sign: float) -> np.ndarray:
    """``d = a - s*c`` of triplets (or of differences of triplets)."""
    return values[..., 0] - sign * values[..., 2]


class Run:
    """One run of locked frames and its path along the input's own steps.

    ``own`` is the input moved by whole turns along its own wrapped steps from the entry;
    ``offset`` the entry's offset from it (the entry's split, if any); ``drift`` the change of
    ``d`` along ``own`` from the entry. Any output is ``own + offset`` plus a change of ``d``
    alone (``a`` by ``+f/2``, ``c`` by ``-s*f/2``), which keeps ``w`` and so the rotation.
    """

    def __init__(self, frames: np.ndarray, entry: np.ndarray, sign: float, period: float):
        self.frames = frames
        self.sign = sign
        self.period = period
        entry_turns = np.round((entry - frames[0]) / period)
        self.offset = entry - apply_turns(frames[0], entry_turns, period)
        turns = np.zeros(frames.shape)
        np.cumsum(own_steps(frames, sign, period), axis=0, out=turns[1:])
        relative = apply_turns(frames - frames[0], turns, period)
        self.drift = free_part(relative, sign)
        self.own = apply_turns(frames, turns + entry_turns, period)

    def output(self, free: np.ndarray) -> np.ndarray:
        """``own + offset`` with ``d`` changed by ``free`` (L,); changes within rounding dropped."""
        slack = 16 * np.finfo(float).eps * (np.abs(self.own[:, 0]) + np.abs(self.own[:, 2])
                                             + self.period)
        free = np.where(np.abs(free) <= slack, 0.0, free)
        offset = np.tile(self.offset, (len(free), 1))
        offset[:, 0] += 0.5 * free
        offset[:, 2] -= self.sign * 0.5 * free
        return np.where(offset == 0, self.own, self.own + offset)

    def held(self) -> np.ndarray:
        """Return the outputs with ``d`` held at the entry's value."""
        return self.output(-self.drift)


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
    entry = frames[0] if previous is None else closest(frames[0], previous, seq, period, tol)
    run = Run(frames, entry, sign, period)
    if exit_frame is None:
        return closest_chain(run, seq, period, tol)
    held = run.held()
    target = closest(x[exit_frame], held[-1], seq, period, tol)
    gap = free_part(target - held[-1], sign)  # the d the exit needs, from the held d
    count = frames.shape[0]
    share = np.full(count, gap) if previous is None else gap * np.arange(count) / count
    return run.output(share - run.drift)


def closest_chain(run: Run, seq: Sequence, period: float, tol: float) -> np.ndarray:
    """Each frame after the entry the closest triplet to the output before it.

    At lock closest keeps a frame whose outer angles already lie on the optimal segment and
    otherwise holds ``d`` (the even split). Which frames keep depends on the outputs before
    them, so the pattern is found as a fixed point (start: all held; each round recomputes
    every frame's decision from the previous round's outputs, vectorised), which settles in a
    round or two; a frame-by-frame loop finishes if it has not after ``ROUNDS`` rounds.
    """
    frames, sign = run.frames, run.sign
    count = frames.shape[0]
    out = run.held()
    if count < 2:
        return out
    kept = np.zeros(count, dtype=bool)
    shifted = None
    for _ in range(ROUNDS):
        new_shifted = shift_nearest(frames[1:], out[:-1], period)
        keeps, _ = continuum_keeps(new_shifted[:, 0], new_shifted[:, 2], out[:-1, 0],
                                   out[:-1, 2], sign, period)
        new_kept = np.r_[False, keeps]
        if shifted is not None and np.array_equal(new_kept, kept) and np.array_equal(
            new_shifted, shifted
        ):
            return out
        kept, shifted = new_kept, new_shifted
        out = chain_outputs(run, kept, shifted)
    for t in range(1, count):  # rare: decisions that keep changing from round to round
        out[t] = closest(frames[t], out[t - 1], seq, period, tol)
    return out


def chain_outputs(run: Run, kept: np.ndarray, shifted: np.ndarray) -> np.ndarray:
    """Return outputs for a keep pattern: kept frames as shifted, others hold the last ``d``."""
    count = kept.shape[0]
    frame_index = np.arange(count)
    anchor = np.maximum.accumulate(np.where(kept, frame_index, 0))
    # d of a kept frame relative to the own path; the entry (frame 0) is on it.
    relative = np.zeros(count)
    relative[1:] = free_part(shifted - run.own[1:] - run.offset, run.sign)
    free = relative[anchor] + run.drift[anchor] - run.drift
    out = run.output(free)
    out[1:][kept[1:]] = shifted[kept[1:]]
    return out
