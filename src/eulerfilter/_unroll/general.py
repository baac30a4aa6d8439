"""General path of unroll: curves with frames at gimbal lock or real jumps.

Curves with neither go through the blocked path together. Each other curve is cut into
events (runs of locked frames, real jumps) and the off-lock stretches between them; the
stretches go through the blocked path, starting from the output just before them, so a curve
with a few locked frames costs about what a lock-free one does. On the compiled path each such
curve goes through the whole loop in one compiled call (:func:`_unroll_compiled`; a curve
with real jumps after the classifier has told them apart here), bit for bit what the loop
here gives.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from .. import _compiled
from .._checks import MAX_ANGLE
from .._equivalents import lock_sign_and_mask, other_branch, shift_nearest, turn_parts
from .._jumps import MAX_GLITCH, classify_jumps, rotation_angle
from .._seq import Sequence
from .fast import block_frames, follow_from
from .locked import ROUNDS, closest_one, locked_run

#: Off-lock stretches up to this many frames between events are done frame by frame.
SHORT = 8

#: Where the compiled kernels load, a curve with locked runs or real jumps goes through them
#: in one call (:func:`_unroll_compiled`); False keeps the per-event loop (the reference the
#: tests compare it with).
WHOLE_CURVE_COMPILED = True


def unroll_general(
    x: np.ndarray,
    reference: np.ndarray | None,
    seq: Sequence,
    period: float,
    tol: float,
    jumps: np.ndarray | None = None,
    threshold: float | None = None,
) -> np.ndarray:
    """Unroll (T, N, 3) curves along axis 0; ``reference`` is None or (N, 3).

    ``jumps`` (T, N), if given, holds each frame's real-jump angle (0 if none), found with
    ``threshold``; each curve's are told apart by :func:`~eulerfilter._jumps.classify_jumps`.
    """
    compiled = _compiled.unroll_kernels() if WHOLE_CURVE_COMPILED else None
    if compiled is not None:
        return _unroll_compiled(compiled, x, reference, seq, period, tol, jumps, threshold)
    locked, sign = lock_sign_and_mask(x[..., 1], seq, period, tol)
    eventful = cast(np.ndarray, locked.any(axis=0))
    if jumps is not None:
        eventful |= (jumps > 0).any(axis=0)
    out = _plain_curves(x, reference, eventful, seq, period)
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
            threshold,
        )
    return out


def _plain_curves(x: np.ndarray, reference: np.ndarray | None, eventful: np.ndarray,
                  seq: Sequence, period: float) -> np.ndarray:
    """Return an output array whose curves without events the blocked recurrence has filled."""
    out = np.empty_like(x)
    plain = np.flatnonzero(~eventful)
    if plain.size:
        block = np.empty((x.shape[0], plain.size, 3))
        follow_from(x[:, plain], None if reference is None else reference[plain], seq, period,
                    block)
        out[:, plain] = block
    return out


def _unroll_compiled(
    compiled: Any, x: np.ndarray, reference: np.ndarray | None, seq: Sequence, period: float,
    tol: float, jumps: np.ndarray | None, threshold: float | None,
) -> np.ndarray:
    """:func:`unroll_general` on the compiled path: what the per-event loop gives, bit for bit.

    A curve with locked frames and no real jump goes through one compiled call
    (``_compiled._unroll_loops.unroll_locked_curve``: the event loop, the locked runs and the
    stretches between them, with the operations of the NumPy kernels in the same order); a
    curve with a real jump too (``unroll_event_curve``), once the classifier has told its
    jumps apart in NumPy (:func:`_jump_events`); the others together through the blocked
    recurrence.
    """
    high, low = turn_parts(period)
    jumpy = np.zeros(x.shape[1], dtype=bool)
    if jumps is not None:
        jumpy = cast(np.ndarray, (jumps > 0).any(axis=0))
    eventful = jumpy | compiled.curves_locked(x, seq.proper, period, high, low, tol)
    out = _plain_curves(x, reference, eventful, seq, period)
    for n in np.flatnonzero(eventful):
        curve = np.ascontiguousarray(x[:, n])
        ref = np.zeros(3) if reference is None else np.ascontiguousarray(reference[n],
                                                                         dtype=float)
        constants = (seq.proper, seq.lock_sign(True), seq.lock_sign(False), period, high, low,
                     tol, MAX_ANGLE, ROUNDS, SHORT, block_frames(1))
        if jumpy[n]:
            curve_jumps = np.ascontiguousarray(cast(np.ndarray, jumps)[:, n], dtype=float)
            out[:, n] = compiled.unroll_event_curve(
                curve[:, None], ref, reference is not None,
                *_jump_events(curve, reference is None, curve_jumps, seq, period, tol,
                              float(cast(float, threshold))),
                curve_jumps, *constants)[:, 0]
            continue
        out[:, n] = compiled.unroll_locked_curve(curve[:, None], ref, reference is not None,
                                                 *constants)[:, 0]
    return out


def _jump_events(
    x: np.ndarray, no_reference: bool, jumps: np.ndarray, seq: Sequence, period: float,
    tol: float, threshold: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return the decisions :func:`unroll_curve` takes before its loop, as per-frame arrays.

    They are ``jump`` (the cuts), ``special`` (the cuts and the glitch frames), ``splices``,
    ``resume_first`` (a return's first glitch frame, -1 elsewhere) and ``resume_far``
    (:func:`carried_over`'s test: the motion turns by more than 0.4 of a turn over the gap),
    for the compiled event loop. The same rules as :func:`unroll_curve`'s (kept side by side:
    the compiled tests compare the two bit for bit).
    """
    count = x.shape[0]
    locked, _ = lock_sign_and_mask(x[:, 1], seq, period, tol)
    cuts, resume = classify_jumps(x, jumps, seq, period == 360.0, threshold)
    in_glitch = np.zeros(count, dtype=bool)
    resume_first = np.full(count, -1, dtype=np.int64)
    resume_far = np.zeros(count, dtype=bool)
    for after, (first, heading) in resume.items():
        in_glitch[first:after] = True
        resume_first[after] = first
        turned = (after - first + 1) * rotation_angle(heading, np.array([0.0, 0.0, 0.0, 1.0]))
        resume_far[after] = not turned <= 0.8 * np.pi
    jump = (cuts > 0) & ~locked & ~in_glitch
    splice_end = min([MAX_GLITCH + 1] + [first for first, _ in resume.values()])
    splices = np.zeros(count, dtype=bool)
    if no_reference:
        splices[:splice_end] = jump[:splice_end] & (cuts[:splice_end] > 0.125 * period)
    return jump, jump | in_glitch, splices, resume_first, resume_far


def locked_runs(locked: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last frames of the maximal runs of locked frames with one lock sign."""
    start = locked.copy()
    start[1:] &= ~locked[:-1] | (sign[1:] != sign[:-1])
    end = locked.copy()
    end[:-1] = locked[:-1] & ~(locked[1:] & ~start[1:])
    return np.flatnonzero(start), np.flatnonzero(end)


def jump_step(
    frame: np.ndarray, before_in: np.ndarray, before_out: np.ndarray, aim: np.ndarray,
    seq: Sequence, period: float,
) -> np.ndarray:
    """Return the output of a real jump (a cut) ``frame``.

    Across a jump nearness cannot tell a flip from motion, so the frame takes the branch that
    the frame before took relative to its own input (``before_in`` -> ``before_out``: a take
    repaired onto the other branch stays there, one on its own branch stays too); each angle
    then takes the whole turns nearest ``aim`` (a take wound up by turns stays wound).
    """
    half = 0.5 * period

    def whole_turns(value: float) -> bool:
        turns = value / period
        return abs(turns - round(turns)) <= 1e-9 * (1.0 + abs(turns))

    mirrored = -before_in[1] if seq.proper else half - before_in[1]
    # At lock both branches have the same middle angle: that counts as the own branch.
    other = not whole_turns(before_out[1] - before_in[1]) and whole_turns(
        before_out[1] - mirrored)
    chosen = other_branch(frame, seq, half) if other else frame
    return shift_nearest(chosen, aim, period)


def unroll_curve(
    x: np.ndarray,
    reference: np.ndarray | None,
    locked: np.ndarray,
    sign: np.ndarray,
    jumps: np.ndarray | None,
    seq: Sequence,
    period: float,
    tol: float,
    threshold: float | None = None,
) -> np.ndarray:
    """Unroll one curve ``x`` (T, 3), event by event; ``reference`` is None or (3,).

    Real jumps (``jumps``, found with ``threshold``) are told apart by
    :func:`~eulerfilter._jumps.classify_jumps`: fast motion is nothing special; a jump keeps
    the branch the frame before had relative to its input, with the whole turns nearest the
    take (:func:`jump_step`; one of over an eighth of a turn within ``MAX_GLITCH`` frames of
    the start, with no ``reference``, ends a spliced pose and keeps its reading as given),
    unless it starts a glitch,
    whose frames are the
    closest triplets to the frames before them; a return, the first clean frame after it, is
    the closest triplet to where the clean motion before the glitch was heading (its output
    and velocity carried over the gap), so the rest of the take connects as if the glitch
    were absent.
    """
    count = x.shape[0]
    cuts = np.zeros(count)
    resume: dict = {}  # a glitch's return frame -> (the glitch's first frame, its heading)
    if jumps is not None and jumps.any():
        cuts, resume = classify_jumps(x, jumps, seq, period == 360.0,
                                       float(cast(float, threshold)))
    in_glitch = np.zeros(count, dtype=bool)
    for after, (first, _) in resume.items():
        in_glitch[first:after] = True
    # Jumps keep their branch (jump_step); with hindsight a glitch's frames take the closest
    # triplet to the frame before them (nearest their own neighbours) instead.
    jump = (cuts > 0) & ~locked & ~in_glitch
    # Jumps of more than an eighth of a turn within MAX_GLITCH frames of the start, before
    # any glitch, end a spliced pose (a smaller one is a step of the take, to be repaired).
    splice_end = min([MAX_GLITCH + 1] + [first for first, _ in resume.values()])
    splices = np.zeros(count, dtype=bool)
    if reference is None:
        splices[:splice_end] = jump[:splice_end] & (cuts[:splice_end] > 0.125 * period)
    # Neither a cut nor a glitch is plain motion for a look-ahead across lock to aim at.
    special = jump | in_glitch
    run_first, run_last = locked_runs(locked, sign)
    run_of = dict(zip(run_first.tolist(), run_last.tolist(), strict=True))
    events = np.union1d(np.union1d(run_first, np.flatnonzero(jump)),
                        np.array(sorted(resume), dtype=np.int64))
    out = np.empty_like(x)
    previous = reference  # the output before frame t (for t = 0, the reference)
    t = 0
    while t < count:
        if t in resume:
            first, heading = resume[t]
            aim, moving = carried_over(out, first, t, heading, period)
            # After slow motion a return reads, each angle, within a quarter turn of the
            # output before the glitch plus what the motion's last step carries over the gap;
            # otherwise what looked like a glitch was motion, and the curve goes on from it.
            reach = 0.25 * period
            if first >= 2:
                reach += (t - first + 1) * np.abs(out[first - 1] - out[first - 2]).max()
            if moving or np.abs(closest_one(x[t], aim, seq, period, tol) - aim).max() <= reach:
                previous = aim
        if locked[t]:
            last = run_of[t]
            after = last + 1
            look = after < count and not locked[after] and not special[after]
            beyond = after + 1
            trend_after = look and beyond < count and not locked[beyond] and not special[beyond]
            # The output before ``previous`` shows the motion's trend, if it is plain motion.
            before = None
            if t >= 2 and not locked[t - 1] and not special[t - 1] and t not in resume:
                before = out[t - 2]
            out[t : last + 1] = locked_run(x, t, last, float(sign[t]), previous,
                                           after if look else None, seq, period, tol,
                                           before=before,
                                           exit_next=beyond if trend_after else None)
            t = after
        elif jump[t]:
            # A jump within MAX_GLITCH frames of the start ends (a frame of) a pose spliced
            # there: the take after it keeps its own reading as given.
            if splices[t]:
                out[t] = x[t]
            else:
                # In fast motion the cut's turns are those nearest where the motion was going.
                aim = cast(np.ndarray, previous)  # a jump has a frame before it
                if t >= 2 and not (special[t - 2 : t].any() or locked[t - 2 : t].any()):
                    step = out[t - 1] - out[t - 2]
                    if np.abs(step).max() > 0.25 * period:
                        aim = previous + step
                out[t] = jump_step(x[t], x[t - 1], out[t - 1], aim, seq, period)
            t += 1
        else:
            later = events[np.searchsorted(events, t, side="right"):]
            stop = int(later[0]) if later.size else count
            if stop - t <= SHORT and previous is not None:  # cheaper frame by frame
                for frame in range(t, stop):
                    out[frame] = closest_one(x[frame], out[frame - 1] if frame > t else previous,
                                         seq, period, tol)
            else:
                follow_from(x[t:stop, None], None if previous is None else previous[None], seq,
                            period, out[t:stop, None])
            t = stop
        previous = out[t - 1]
    spliced = np.flatnonzero(splices)
    if spliced.size > 1:
        # The take after a spliced pose (of several jumps) keeps its reading from the last
        # jump on; the plain frames just before that jump (back to the jump before it, and
        # that one too where the step out of it is no real jump) belong to the take too,
        # and take the triplet nearest the frame after them.
        last, stop = int(spliced[-1]), int(spliced[-2])
        if not cast(np.ndarray, jumps)[stop + 1] > 0:
            stop -= 1
        for frame in range(last - 1, stop, -1):
            if locked[frame]:
                break
            out[frame] = closest_one(x[frame], out[frame + 1], seq, period, tol)
    return out


def carried_over(
    out: np.ndarray, first: int, resume: int, heading: np.ndarray, period: float
) -> tuple[np.ndarray, bool]:
    """Return the output the clean motion before a glitch (frames ``first .. resume-1``) reaches.

    Also whether it was carried on by the motion (True) or is the output before it.

    Where the motion (``heading``, the step before the glitch as a quaternion) turns by more
    than 0.4 of a turn over the gap, the output before the glitch moves on by its last step
    for every frame of the gap (a fast spin goes on spinning). Slower motion: the output
    before the glitch itself, from which the frame after the gap is less than half a turn
    away (an extrapolated reading swings far on a small error, near gimbal lock above all).
    The first clean frame after the glitch takes the triplet closest to this.
    """
    last = out[first - 1]
    gap = resume - first + 1
    turned = gap * rotation_angle(heading, np.array([0.0, 0.0, 0.0, 1.0]))
    if first < 2 or turned <= 0.8 * np.pi:
        return last, False
    return last + gap * (last - out[first - 2]), True
