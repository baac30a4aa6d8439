"""Causal path of unroll (``causal=True``): the per-frame step rule along whole curves.

Every frame is :mod:`eulerfilter._step`'s step from the output and the input before it, as
:class:`~eulerfilter.EulerFilter` makes it; nothing looks ahead. Vectorised as the other
paths are: most frames are plain steps (the closest triplet to the previous output, off
lock, inside any bounds), which the blocked recurrence (:func:`.fast.follow_from`, compiled
where numba imports) computes for whole stretches at once and bit for bit as ``closest``
would. The *events*, where the step needs more than that, go to the step kernel one frame
at a time:

- frames within ``tol`` of gimbal lock (the continuum);
- with a jump threshold, frames whose rotation moves by more than it from the input before
  (:func:`~eulerfilter._jumps.real_jump_angles`: the jump rule may keep the input as given);
- with bounds, a frame after an output outside them, and the first frame of a stretch whose
  plain step would leave them (the bounded kernel then decides);
- a frame whose plain step would go beyond the angle bound (``closest`` folds it back).
"""

from __future__ import annotations

import numpy as np

from .._checks import MAX_ANGLE
from .._equivalents import lock_sign_and_mask
from .._jumps import real_jump_angles
from .._step import StepRule, first_rows, inside_rows, step_rows
from .fast import follow_from

#: Frames of the first stretch after a bounded event; doubled while no stretch leaves the
#: bounds, so curves that leave them often cost no more than short stretches, others little.
WINDOW = 32


def unroll_causal(x: np.ndarray, reference: np.ndarray | None, limits: np.ndarray | None,
                  rule: StepRule) -> np.ndarray:
    """Unroll (T, N, 3) curves along axis 0 by the step rule; ``reference`` None or (N, 3).

    ``limits`` is None or (N, 3, 2), in the working unit, as ``rule``.
    """
    count = x.shape[0]
    out = np.empty_like(x)
    out[0] = first_rows(x[0], reference, limits, rule)
    if count == 1:
        return out
    events, _ = lock_sign_and_mask(x[..., 1], rule.seq, rule.period, rule.tol)
    jumps = None
    if rule.threshold is not None:
        jumps = real_jump_angles(x, rule.seq, rule.degrees, rule.threshold)
        events |= jumps > 0
    events[0] = False
    plain = np.flatnonzero(~events.any(axis=0))
    if limits is None and plain.size:
        # Curves with no event are one stretch each: the blocked recurrence does them at once.
        block = np.empty((count - 1, plain.size, 3))
        follow_from(x[1:, plain], out[0, plain], rule.seq, rule.period, block)
        out[1:, plain] = block
        redo = np.abs(block).max(axis=(0, 2)) > MAX_ANGLE  # rare: curves winding past 1e8
        rest = np.concatenate([np.flatnonzero(events.any(axis=0)), plain[redo]])
    else:
        rest = np.arange(x.shape[1])
    for n in np.sort(rest):
        curve_causal(x[:, n], out[:, n], events[:, n], None if jumps is None else jumps[:, n],
                     None if limits is None else limits[n], rule)
    return out


def curve_causal(x: np.ndarray, out: np.ndarray, events: np.ndarray, jumps: np.ndarray | None,
                 limits: np.ndarray | None, rule: StepRule) -> None:
    """Fill ``out[1:]`` of one curve (T, 3) by the step rule; ``out[0]`` is set."""
    count = x.shape[0]
    frames = np.flatnonzero(events)
    bounded = None if limits is None else limits[None]
    window = WINDOW

    def step(t: int) -> None:
        out[t] = step_rows(x[t : t + 1], x[t - 1 : t], out[t - 1 : t], bounded, rule,
                           None if jumps is None else jumps[t : t + 1])[0]

    t = 1
    while t < count:
        if events[t] or (bounded is not None and not inside_rows(out[t - 1 : t], bounded)[0]):
            step(t)
            t += 1
            continue
        later = frames[np.searchsorted(frames, t):]
        stop = int(later[0]) if later.size else count
        if bounded is not None:
            stop = min(stop, t + window)
        follow_from(x[t:stop, None], out[t - 1][None], rule.seq, rule.period, out[t:stop, None])
        # The first frame whose plain step needs the step kernel: beyond the angle bound,
        # or outside the bounds (before it, closest and closest_within agree bit for bit).
        needs = np.abs(out[t:stop]).max(axis=-1) > MAX_ANGLE
        if bounded is not None:
            needs |= ~inside_rows(out[t:stop], bounded)
        found = np.flatnonzero(needs)
        if found.size:
            t += int(found[0])
            step(t)
            t += 1
            window = WINDOW
        else:
            t = stop
            window *= 2
