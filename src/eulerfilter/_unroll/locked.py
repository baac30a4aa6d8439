"""Runs of frames at gimbal lock, one curve at a time.

At lock only ``w = a + s*c`` (and the middle angle) is fixed by the rotation; the free
combination ``d = a - s*c`` is whatever the curve needs. In a run of locked frames:

- the run's own reading (its input moved by whole turns only) is kept where ``d`` is
  continuous with the curve around it (:func:`own_is_continuous`): keyed animation with a key
  at exactly 90 degrees needs nothing and comes back as it is;
- otherwise the entry frame is the closest triplet to the output before the run (or to
  unroll's ``reference``); a run at frame 0 with no reference starts from frame 0 as given;
- the middle angle and ``w`` follow the input's own steps, wrapped to at most half a turn
  (they move as the rotation does);
- when an off-lock frame follows the run (and it is no real jump), ``unroll`` looks ahead:
  that frame's closest triplet to the end of the run (``d`` held) gives the ``d`` the curve
  needs where it leaves, and ``d`` moves there evenly from the output before the run, so the
  way out is no jump. A run at frame 0 with no reference takes that ``d`` from its first frame
  (frame 0's free combination comes from the first frame off lock);
- otherwise (the run ends the curve, or a real jump or another lock follows) each frame is
  the closest triplet to the output before it, as a loop of ``closest_euler`` gives.

Outputs are built as ``input + whole turns + a small offset`` from per-frame quantities,
never by summing offsets over frames, so long runs do not drift, and an offset that rounds to
nothing is dropped, so ``unroll(unroll(x)) == unroll(x)`` bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _compiled
from .._checks import MAX_ANGLE
from .._equivalents import (
    EPS,
    TIE_ULPS,
    apply_turns,
    closest,
    continuum_keeps,
    nearest_turns,
    shift_nearest,
    tie_band,
    turn_parts,
)
from .._seq import Sequence

#: Rounds of the keep-or-split fixed point before a frame-by-frame loop takes over.
ROUNDS = 12

#: On the NumPy path, the event loop's single triplets (:func:`closest_one`, and the
#: decision at the start of each stretch) go through plain Python floats
#: (:func:`scalar_closest`): the same operations in the same order as the NumPy kernels,
#: without NumPy's per-call cost, which is most of an event's time. False keeps the NumPy
#: kernels (the reference the tests compare with).
SCALAR_EVENTS = True


def _rint(value: float) -> float:
    """``np.rint`` of one float (round half to even)."""
    return float(round(value))


def _apply(value: float, turns: float, high: float, low: float) -> float:
    """``apply_turns`` of one value: unchanged without turns, the exact part first."""
    if turns == 0.0:
        return value
    shifted = value + turns * high
    if low != 0.0:
        shifted += turns * low
    return shifted


def _nearest_turns(angle: float, target: float, period: float) -> float:
    """``nearest_turns`` of one value: at a half turn (within the tie band) the fewer."""
    quotient = (target - angle) / period
    toward = float(math.trunc(quotient))
    band = TIE_ULPS * EPS * (max(abs(target), abs(angle)) + period) / period
    if abs(abs(quotient - toward) - 0.5) <= band:
        return toward
    return _rint(quotient)


def scalar_branch(
    a0: float, a1: float, a2: float, r0: float, r1: float, r2: float, proper: bool,
    period: float,
) -> tuple[bool, float, float, float, float, float, float]:
    """``nearest_branch`` of one triplet from one reference, in Python floats.

    Returns ``(second, t0, t1, t2, f0, f1, f2)``: whether the second branch is strictly
    closer (beyond the tie band), the whole turns to add to the chosen branch of the input,
    and the first-branch candidate shifted next to the reference.
    """
    high, low = turn_parts(period)
    half = 0.5 * period
    u0 = _nearest_turns(a0, r0, period)
    u1 = _nearest_turns(a1, r1, period)
    u2 = _nearest_turns(a2, r2, period)
    f0 = _apply(a0, u0, high, low)
    f1 = _apply(a1, u1, high, low)
    f2 = _apply(a2, u2, high, low)
    scale = max(max(abs(a0), abs(r0)), max(abs(a1), abs(r1)), max(abs(a2), abs(r2)))
    s0 = f0 + half
    s1 = -f1 if proper else half - f1
    s2 = f2 + half
    v0 = _nearest_turns(s0, r0, period)
    v1 = _nearest_turns(s1, r1, period)
    v2 = _nearest_turns(s2, r2, period)
    s0 = _apply(s0, v0, high, low)
    s1 = _apply(s1, v1, high, low)
    s2 = _apply(s2, v2, high, low)
    # NumPy sums three values left to right.
    far_second = (abs(s0 - r0) + abs(s1 - r1)) + abs(s2 - r2)
    far_first = (abs(f0 - r0) + abs(f1 - r1)) + abs(f2 - r2)
    if far_second < far_first - TIE_ULPS * EPS * (scale + period):
        # other_branch(first) is other_branch(angles) moved by the first turns, the middle
        # negated.
        return True, v0 + u0, v1 + (-u1), v2 + u2, f0, f1, f2
    return False, u0, u1, u2, f0, f1, f2


def _fold(value: float, period: float, high: float, low: float) -> float:
    """``fold_into_range`` of one value."""
    if abs(value) > MAX_ANGLE:
        turns = float(math.ceil((abs(value) - MAX_ANGLE) / period))
        value = _apply(value, -math.copysign(1.0, value) * turns, high, low)
        if abs(value) > MAX_ANGLE:
            value = _apply(value, -math.copysign(1.0, value), high, low)
    return value


def scalar_closest(
    a0: float, a1: float, a2: float, r0: float, r1: float, r2: float, seq: Sequence,
    period: float, tol: float,
) -> tuple[float, float, float]:
    """``closest`` of one finite triplet from one finite reference, in Python floats.

    The steps of the NumPy kernels in their order (``nearest_branch``, ``branch_with_turns``,
    ``continuum_point`` at lock, ``fold_into_range``), each operation an IEEE double one as
    NumPy's, so the result is theirs bit for bit.
    """
    high, low = turn_parts(period)
    half = 0.5 * period
    proper = seq.proper
    second, t0, t1, t2, f0, f1, f2 = scalar_branch(a0, a1, a2, r0, r1, r2, proper, period)
    if second:
        o0 = _apply(a0, t0, high, low) + half
        o1 = _apply(a1, -t1, high, low)
        o1 = -o1 if proper else half - o1
        o2 = _apply(a2, t2, high, low) + half
    else:
        o0 = _apply(a0, t0, high, low)
        o1 = _apply(a1, t1, high, low)
        o2 = _apply(a2, t2, high, low)
    # lock_distances and lock_sign_and_mask of the middle angle.
    turns = _rint(a1 / period)
    wrapped = a1 - turns * high
    if low != 0.0:
        wrapped -= turns * low
    if proper:
        lower = abs(wrapped)
        upper = half - lower
    else:
        upper = abs(wrapped - 0.25 * period)
        lower = abs(wrapped + 0.25 * period)
    if upper <= tol or lower <= tol:
        sign = float(seq.lock_sign(upper <= tol))
        u = f0 - r0
        v = sign * (f2 - r2)
        total = u + v
        slack = 8 * EPS * (abs(r0) + abs(r2) + period)
        if abs(u) + abs(v) <= abs(total) + slack and abs(total) <= 0.5 * period + slack:
            o0, o2 = f0, f2
        else:
            residual = total - period * _rint(total / period)
            half_residual = 0.5 * residual
            o0 = r0 if half_residual == 0 else r0 + half_residual
            o2 = r2 if half_residual == 0 else r2 + sign * half_residual
        o1 = f1
    return _fold(o0, period, high, low), _fold(o1, period, high, low), _fold(o2, period, high,
                                                                             low)


def closest_one(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, period: float, tol: float
) -> np.ndarray:
    """``closest`` of one triplet (3,) from one reference (3,): compiled where available.

    The event loops call it a few times per event, where NumPy's per-call cost is most of
    the time; the compiled version does the same operations in the same order.
    """
    compiled = _compiled.unroll_kernels()
    if np.shape(angles) != (3,) or np.shape(reference) != (3,):
        return closest(angles, reference, seq, period, tol)
    if compiled is None:
        if SCALAR_EVENTS:
            a0, a1, a2 = (float(v) for v in angles)
            r0, r1, r2 = (float(v) for v in reference)
            if math.isfinite(a0 + a1 + a2 + r0 + r1 + r2):  # no inf or nan: no NumPy case
                return np.array(scalar_closest(a0, a1, a2, r0, r1, r2, seq, period, tol))
        return closest(angles, reference, seq, period, tol)
    return compiled.closest(np.asarray(angles, dtype=float), np.asarray(reference, dtype=float),
                            seq.proper, seq.lock_sign(True), seq.lock_sign(False), period,
                            *turn_parts(period), tol, MAX_ANGLE)


def own_steps(frames: np.ndarray, sign: float, period: float) -> np.ndarray:
    """Whole turns (L-1, 3) that make each step of ``frames`` (L, 3) at most half a turn.

    The step of ``w = a + s*c`` is wrapped too, by a turn of ``a``. (Compiled where available.)
    """
    compiled = _compiled.unroll_kernels()
    if compiled is not None:
        return compiled.own_steps(frames, float(sign), period, *turn_parts(period))
    steps = frames[1:] - frames[:-1]
    zero = np.zeros(())
    turns = nearest_turns(steps, zero, period)
    wrapped = apply_turns(steps, turns, period)
    turns[:, 0] += nearest_turns(wrapped[:, 0] + sign * wrapped[:, 2], zero, period)
    return turns


def free_part(values: np.ndarray, sign: float) -> np.ndarray:
    """``d = a - s*c`` of triplets (or of differences of triplets)."""
    return values[..., 0] - sign * values[..., 2]


def fixed_part(values: np.ndarray, sign: float) -> np.ndarray:
    """``w = a + s*c`` of triplets (or of differences of triplets)."""
    return values[..., 0] + sign * values[..., 2]


def with_free_part(triplet: np.ndarray, free: float | np.ndarray, sign: float) -> np.ndarray:
    """``triplet`` with ``d = a - s*c`` set to ``free``, ``w = a + s*c`` and ``b`` kept."""
    fixed = fixed_part(triplet, sign)
    out = triplet.copy()
    out[0] = 0.5 * (fixed + free)
    out[2] = sign * 0.5 * (fixed - free)
    return out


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
        the whole turns that put it next to the anchor's. (Compiled where available.)
        """
        compiled = _compiled.unroll_kernels()
        if compiled is not None:
            return compiled.from_anchor(
                self.w_change, self.frames, self.turns, anchor, anchor_frame,
                np.empty(0) if free is None else np.asarray(free, dtype=float),
                free is not None, float(self.sign), self.period, *turn_parts(self.period))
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
        middle_turns = self.turns[:, 1] + nearest_turns(
            apply_turns(self.frames[anchor_frame, 1], self.turns[anchor_frame, 1], self.period),
            anchor[:, 1], self.period)
        out[:, 1] = apply_turns(self.frames[:, 1], middle_turns, self.period)
        return out

    def own_path(self, previous: np.ndarray | None) -> np.ndarray:
        """Return the run's input moved by whole turns only: its own path, next to ``previous``.

        The first frame's angles each take the whole turns nearest ``previous`` (then ``w``'s
        step from it is wrapped too, by a turn of ``a``); later frames follow the own path.
        Without ``previous`` the first frame stays as given. (Compiled where available.)
        """
        compiled = _compiled.unroll_kernels()
        if compiled is not None:
            return compiled.own_path(
                self.frames, self.turns, np.zeros(3) if previous is None else previous,
                previous is not None, float(self.sign), self.period, *turn_parts(self.period))
        entry_turns = np.zeros(3)
        if previous is not None:
            entry_turns = nearest_turns(self.frames[0], previous, self.period)
            step = apply_turns(self.frames[0], entry_turns, self.period) - previous
            entry_turns[0] += nearest_turns(fixed_part(step, self.sign), np.zeros(()),
                                            self.period)
        return apply_turns(self.frames, self.turns + entry_turns, self.period)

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
    before: np.ndarray | None = None,
    exit_next: int | None = None,
) -> np.ndarray:
    """Return the outputs (L, 3) of the locked frames ``first..last`` of one curve ``x`` (T, 3).

    ``previous`` is the output before the run (or unroll's ``reference`` for a run at frame
    0), None if there is neither, and ``before`` the output before ``previous`` (None if
    there is none). ``exit_frame`` is the off-lock frame after the run to look ahead to, or
    None; ``exit_next`` the off-lock frame after that one, if it can show the motion's trend.
    The run's own reading (its input moved by whole turns only) is kept wherever it is
    continuous (:func:`own_is_continuous`); otherwise the look-ahead or the closest loop.
    """
    frames = x[first : last + 1]
    count = frames.shape[0]
    run = Run(frames, sign, period)
    entry = frames[0] if previous is None else closest_one(frames[0], previous, seq, period, tol)
    at_entry = np.zeros(count, dtype=np.int64)
    anchors = np.broadcast_to(entry, frames.shape)
    held = run.from_anchor(anchors, at_entry)  # d held at the entry's, w as the input's
    at_reference = first == 0 and previous is not None
    # The exit's reading is aimed at from the run's end with d held at the output before the
    # run: not from the own run (a converter's spike of d would pull the exit onto the other
    # branch and look monotone), and not from the entry's d, which closest keeps from the
    # input where it can (a second pass over this run's output must aim at the same exit).
    aim = held[-1]
    if previous is not None and not at_reference:
        aim = with_free_part(held[-1], free_part(previous, sign), sign)
    target = None if exit_frame is None else closest_one(x[exit_frame], aim, seq, period, tol)
    own = run.own_path(previous)
    if keeps_own_reading(x, run, own, previous, before, target, exit_frame, exit_next, entry,
                         aim, first == 0, seq, period, tol):
        return own
    if exit_frame is None:
        return run.snapped(closest_chain(run, entry, seq, period, tol))
    gap = free_part(target - held[-1], sign)  # the change of d that the exit needs
    if previous is None:
        share = np.full(count, gap)
    elif at_reference:
        share = gap * np.arange(count) / count  # frame 0 stays the closest to the reference
    else:
        # d moves evenly over the run's count + 1 steps, from the output before the run
        # (whose d the entry may not hold, if its own outer angles were kept) to the exit.
        start = free_part(previous - entry, sign)
        total = gap - start
        share = start + total * np.arange(1, count + 1) / (count + 1)
    return run.snapped(run.from_anchor(anchors, at_entry, share))


def keeps_own_reading(
    x: np.ndarray,
    run: Run,
    own: np.ndarray,
    previous: np.ndarray | None,
    before: np.ndarray | None,
    target: np.ndarray | None,
    exit_frame: int | None,
    exit_next: int | None,
    entry: np.ndarray,
    held_end: np.ndarray,
    at_start: bool,
    seq: Sequence,
    period: float,
    tol: float,
) -> bool:
    """Whether the locked run keeps its own reading ``own`` (``run.own_path(previous)``)."""
    sign = run.sign
    if at_start and previous is not None and not np.array_equal(own[0], entry):
        return False  # frame 0 with a reference is the closest triplet to it
    if target is not None:
        exit_own = closest_one(x[exit_frame], own[-1], seq, period, tol)
        if not np.array_equal(exit_own, target):
            # The exit would read otherwise after the own run: only a tie may (a second pass
            # over a look-ahead's output); a converter's spike of d pulls it farther away.
            scale = max(np.abs(held_end).max(), np.abs(target).max(), np.abs(exit_own).max())
            if np.abs(exit_own - held_end).sum() > np.abs(target - held_end).sum() + tie_band(
                    scale, period):
                return False
            target = exit_own
    trend = None
    if previous is not None and before is not None:
        trend = free_part(previous - before, sign)
    elif previous is None and target is not None and exit_next is not None:
        after = closest_one(x[exit_next], target, seq, period, tol)
        trend = free_part(after - target, sign)
    # The step between the run and its one neighbour, in what the rotation fixes (b and w):
    # the scale of the motion there when no trend beyond it can be seen.
    motion = 0.0
    if previous is not None and target is None:
        motion = motion_between(previous, own[0], sign)
    elif previous is None and target is not None:
        motion = motion_between(own[-1], target, sign)
    return own_is_continuous(own, previous, target, trend, sign, period, motion)


def own_is_continuous(
    own: np.ndarray,
    previous: np.ndarray | None,
    target: np.ndarray | None,
    trend: np.ndarray | None,
    sign: float,
    period: float,
    motion: float = 0.0,
) -> bool:
    """Whether a locked run's own reading ``own`` (L, 3) needs nothing.

    At lock the rotation fixes ``w = a + s*c`` and leaves ``d = a - s*c`` free, so the own
    reading is one of many; it is kept when its ``d`` is continuous with the curve around:

    - between an output before (``previous``) and an exit (``target``, the exit frame's
      closest triplet to the run's own end), ``d`` goes monotonically from one to the other
      (a keyed ramp or ease through a key at exactly 90 degrees), to a thousandth of what
      ``b`` and ``w`` move over the run (keys rounded to a file's text precision);
    - at one end of the curve (nothing before, or nothing to look ahead to), ``d`` continues
      the motion beside it: every step of ``d`` between the run and its one neighbour goes
      the way of ``trend`` (the change of ``d`` over the step beyond that neighbour) and is at
      most twice as large. With no trend to compare (a curve of two frames), every step of
      ``d`` is at most twice ``motion``, the step of what the rotation fixes (``b`` and
      ``w``) between the run and its neighbour: a keyed ramp moves all its angles alike.

    A converter's reading at exact lock (third angle 0) is a spike of ``d`` and is not kept.
    """
    d = free_part(own, sign)
    slack = 64 * np.finfo(float).eps * (np.abs(own[:, [0, 2]]).max() + period)
    if previous is not None and target is not None:
        path = np.concatenate([[free_part(previous, sign)], d, [free_part(target, sign)]])
        steps = np.diff(path)
        # A detour of d a thousandth of what the rotation does over the run (keys rounded to
        # a file's text precision) is still monotone.
        frames = np.vstack([previous, own, target])
        moved = np.abs(np.diff(frames[:, 1])).sum() + np.abs(np.diff(
            fixed_part(frames, sign))).sum()
        return bool(np.abs(steps).sum() <= abs(path[-1] - path[0]) + slack + 1e-3 * moved)
    if previous is not None:
        path = np.concatenate([[free_part(previous, sign)], d])
    elif target is not None:
        path = np.concatenate([d, [free_part(target, sign)]])
    else:
        return False
    steps = np.diff(path)
    if trend is None:
        return bool(np.all(np.abs(steps) <= 2 * motion + slack))
    limit = float(trend)
    if abs(limit) <= slack:
        return bool(np.all(np.abs(steps) <= slack))
    along = steps * np.sign(limit)
    return bool(np.all((along >= -slack) & (along <= 2 * abs(limit) + slack)))


def motion_between(first: np.ndarray, second: np.ndarray, sign: float) -> float:
    """``|step of b| + |step of w|`` from triplet ``first`` to ``second``."""
    step = second - first
    return float(abs(step[1]) + abs(fixed_part(step, sign)))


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
        out[t] = closest_one(frames[t], out[t - 1], seq, period, tol)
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
