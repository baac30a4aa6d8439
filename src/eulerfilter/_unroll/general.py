"""General path of unroll: curves with frames at gimbal lock or real jumps.

Curves with neither go through the blocked path together. Each other curve is cut into
events (runs of locked frames, real jumps) and the off-lock stretches between them; the
stretches go through the blocked path, starting from the output just before them, so a curve
with a few locked frames costs about what a lock-free one does.
"""

from __future__ import annotations

import numpy as np

from .._equivalents import closest, lock_sign_and_mask
from .._seq import Sequence
from .fast import follow_from
from .locked import locked_run

#: Off-lock stretches up to this many frames between events are done frame by frame.
SHORT = 8


def unroll_general(
    x: np.ndarray,
    reference: np.ndarray | None,
    seq: Sequence,
    period: float,
    tol: float,
    jumps: np.ndarray | None = None,
) -> np.ndarray:
    """Unroll (T, N, 3) curves along axis 0; ``reference`` is None or (N, 3).

    ``jumps`` (T, N), if given, holds each frame's real-jump angle (0 if none).
    """
    locked, sign = lock_sign_and_mask(x[..., 1], seq, period, tol)
    eventful = locked.any(axis=0)
    if jumps is not None:
        eventful |= (jumps > 0).any(axis=0)
    out = np.empty_like(x)
    plain = np.flatnonzero(~eventful)
    if plain.size:
        block = np.empty((x.shape[0], plain.size, 3))
        follow_from(x[:, plain], None if reference is None else reference[plain], seq, period,
                    block)
        out[:, plain] = block
    for n in np.flatnonzero(eventful):
        out[:, n] = unroll_curve(
            x[:, n],
            None if reference is None else reference[n],
            locked[:, n],
            sign[:, n],
            None if jumps is None else jumps[:, n],
            seq,
            period,
            tol,
        )
    return out


def locked_runs(locked: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last frames of the maximal runs of locked frames with one lock sign."""
    start = locked.copy()
    start[1:] &= ~locked[:-1] | (sign[1:] != sign[:-1])
    end = locked.copy()
    end[:-1] = locked[:-1] & ~(locked[1:] & ~start[1:])
    return np.flatnonzero(start), np.flatnonzero(end)


def jump_step(
    frame: np.ndarray, previous: np.ndarray, jump: float, seq: Sequence, period: float,
    tol: float,
) -> np.ndarray:
    """Return the output of a real jump of angle ``jump`` after the output ``previous``.

    The frame as given, unless a triplet nearer to ``previous`` by more than ``jump`` exists
    (then that one). Across a jump nearness cannot tell a flip from motion, so the frame
    keeps its own branch and its own whole turns, and the rest of the take after it is not
    dragged along.
    """
    nearest = closest(frame, previous, seq, period, tol)
    if np.abs(nearest - previous).sum() + jump < np.abs(frame - previous).sum():
        return nearest
    return frame.copy()


def unroll_curve(
    x: np.ndarray,
    reference: np.ndarray | None,
    locked: np.ndarray,
    sign: np.ndarray,
    jumps: np.ndarray | None,
    seq: Sequence,
    period: float,
    tol: float,
) -> np.ndarray:
    """Unroll one curve ``x`` (T, 3), event by event; ``reference`` is None or (3,)."""
    count = x.shape[0]
    jump = np.zeros(count, dtype=bool) if jumps is None else (jumps > 0) & ~locked
    run_first, run_last = locked_runs(locked, sign)
    run_of = dict(zip(run_first.tolist(), run_last.tolist(), strict=True))
    events = np.union1d(run_first, np.flatnonzero(jump))
    out = np.empty_like(x)
    previous = reference  # the output before frame t (for t = 0, the reference)
    t = 0
    while t < count:
        if locked[t] and run_of[t] == t and previous is not None:
            # One locked frame after an output: nothing to spread, it is the closest triplet.
            out[t] = closest(x[t], previous, seq, period, tol)
            t += 1
        elif locked[t]:
            last = run_of[t]
            after = last + 1
            look = after < count and not locked[after] and not jump[after]
            out[t : last + 1] = locked_run(x, t, last, float(sign[t]), previous,
                                           after if look else None, seq, period, tol)
            t = after
        elif jump[t]:
            out[t] = jump_step(x[t], previous, float(jumps[t]), seq, period, tol)
            t += 1
        else:
            later = events[np.searchsorted(events, t, side="right"):]
            stop = int(later[0]) if later.size else count
            if stop - t <= SHORT and previous is not None:  # cheaper frame by frame
                for frame in range(t, stop):
                    out[frame] = closest(x[frame], out[frame - 1] if frame > t else previous,
                                         seq, period, tol)
            else:
                follow_from(x[t:stop, None], None if previous is None else previous[None], seq,
                            period, out[t:stop, None])
            t = stop
        previous = out[t - 1]
    return out
