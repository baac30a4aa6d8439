"""Compiled loops of unroll: the blocked path and pieces of the locked runs.

Each function is the NumPy kernel of the same name (in :mod:`eulerfilter._unroll.fast`,
:mod:`eulerfilter._unroll.locked` or :mod:`eulerfilter._equivalents`) written as a loop over
frames and curves, with the floating-point operations of the NumPy version in the same order
(no fastmath), so branches, whole turns and ties come out the same and the values bit for
bit. One exception, in :func:`follow`'s decisions only: dividing by the period is multiplying
by its reciprocal there, which moves the costs and quotients by an ulp, far inside the tie
band that restarts the recurrence; the values written are formed as NumPy forms them. The
tie band of a block comes from the same block as NumPy's (``block`` frames). Imported only
by :func:`eulerfilter._compiled.unroll_kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

from .._equivalents import EPS, TIE_ULPS

_jit = numba.njit(cache=True, nogil=True)


@_jit
def lock_distances(middle, proper, period, high, low):
    """``_equivalents.lock_distances`` of one middle angle: (to the upper, to the lower lock)."""
    quarter = 0.25 * period
    half = 0.5 * period
    turns = np.rint(middle / period)
    wrapped = middle - turns * high
    if low != 0.0:
        wrapped -= turns * low
    if proper:
        lower = abs(wrapped)
        upper = half - lower
    else:
        upper = abs(wrapped - quarter)
        lower = abs(wrapped + quarter)
    return upper, lower


@_jit
def any_locked(x, proper, period, high, low, tol):
    """Whether a middle angle of ``x`` (T, N, 3) is within ``tol`` of a lock (lock_distances)."""
    for t in range(x.shape[0]):
        for n in range(x.shape[1]):
            upper, lower = lock_distances(x[t, n, 1], proper, period, high, low)
            if upper <= tol or lower <= tol:
                return True
    return False


@_jit
def _write(x, t, n, t0, t1, t2, second, proper, half, high, low, out):
    """One frame of ``write_frames``: the branch of ``x[t, n]`` plus whole turns, exactly."""
    if second:
        t1 = -t1
    n0, n1, n2 = np.float64(-t0), np.float64(-t1), np.float64(-t2)
    v0 = x[t, n, 0] - n0 * high
    v1 = x[t, n, 1] - n1 * high
    v2 = x[t, n, 2] - n2 * high
    if low != 0.0:
        v0 -= n0 * low
        v1 -= n1 * low
        v2 -= n2 * low
    if second:
        v0 += half
        v2 += half
        v1 = (0.0 if proper else half) - v1
    out[t, n, 0] = v0
    out[t, n, 1] = v1
    out[t, n, 2] = v2


@_jit
def _floor_near(quotient, inverse, near):
    """Whole turns of a step quotient (rounded half up) and whether it is near a half turn."""
    quotient = quotient * inverse + 0.5
    whole = np.floor(quotient)
    quotient -= whole
    return np.int64(whole), quotient <= near or quotient >= 1 - near


@_jit
def follow(x, branch, turns, proper, period, high, low, block, out):
    """Loop version of ``fast.follow``: fill ``out[:k]``, return ``k`` (the first tie or T).

    ``branch`` (N,) int8 and ``turns`` (N, 3) int64 are frame 0's state; both are updated
    in place as frames are written (and left partly updated at a tie: the caller restarts).
    """
    half = 0.5 * period
    offset = 0.0 if proper else half
    # Multiplying by the reciprocal rounds differently from dividing, by an ulp at most: that
    # moves the costs and quotients by far less than the tie band, and the values not at all.
    inverse = 1.0 / period
    count, series = x.shape[0], x.shape[1]
    for n in range(series):
        _write(x, 0, n, turns[n, 0], turns[n, 1], turns[n, 2], branch[n] != 0, proper, half,
               high, low, out)
    for start in range(1, count, block):
        stop = min(count, start + block)
        # The band of NumPy's block: the largest magnitude over its frames and turns.
        biggest = 0.0
        for t in range(start - 1, stop):
            for n in range(series):
                for k in range(3):
                    biggest = max(biggest, abs(x[t, n, k]))
        most = 0
        for n in range(series):
            for k in range(3):
                most = max(most, abs(turns[n, k]))
        scale = biggest + period * np.float64(most + (stop - start) + 1)
        band = 2 * (TIE_ULPS * EPS * (scale + period))
        near = band / period
        # Curve by curve; a tie ends every curve's block there (the caller restarts all of
        # them at the first tie frame of any curve, as NumPy does).
        limit = stop
        for n in range(series):
            before = branch[n]
            t0, t1, t2 = turns[n, 0], turns[n, 1], turns[n, 2]
            b_before = x[start - 1, n, 1]
            m_before = (b_before * -2.0 + offset) * np.float64(before) + b_before
            for t in range(start, limit):
                b_now = x[t, n, 1]
                s0 = x[t, n, 0] - x[t - 1, n, 0]
                s1 = b_now - b_before
                s2 = x[t, n, 2] - x[t - 1, n, 2]
                w0 = abs(s0 - np.rint(s0 * inverse) * period)
                w1 = abs(s1 - np.rint(s1 * inverse) * period)
                w2 = abs(s2 - np.rint(s2 * inverse) * period)
                same = w0 + w1 + w2
                cross = (b_now + b_before) - offset
                cross = abs(cross - np.rint(cross * inverse) * period) + period
                cross -= w0
                cross -= w2
                now = before ^ np.int8(cross < same)
                change = np.float64(before) * half - np.float64(now) * half
                m_now = (b_now * -2.0 + offset) * np.float64(now) + b_now
                k0, tie0 = _floor_near(change - s0, inverse, near)
                k1, tie1 = _floor_near(m_before - m_now, inverse, near)
                k2, tie2 = _floor_near(change - s2, inverse, near)
                if abs(cross - same) <= band or tie0 or tie1 or tie2:
                    limit = t
                    break
                t0 += k0
                t1 += k1
                t2 += k2
                _write(x, t, n, t0, t1, t2, now != 0, proper, half, high, low, out)
                before, b_before, m_before = now, b_now, m_now
            branch[n] = before
            turns[n, 0], turns[n, 1], turns[n, 2] = t0, t1, t2
        if limit < stop:
            return limit
    return count


@_jit
def _apply(value, turns, high, low):
    """``apply_turns`` of one value: unchanged without turns, the exact part first."""
    if turns == 0.0:
        return value
    shifted = value + turns * high
    if low != 0.0:
        shifted += turns * low
    return shifted


@_jit
def _nearest_turns(angle, target, period):
    """``nearest_turns`` of one value: at a half turn (within the tie band) the fewer."""
    quotient = (target - angle) / period
    toward = np.trunc(quotient)
    band = TIE_ULPS * EPS * (max(abs(target), abs(angle)) + period) / period
    if abs(abs(quotient - toward) - 0.5) <= band:
        return toward
    return np.rint(quotient)


@_jit
def closest(angles, reference, proper, upper_sign, lower_sign, period, high, low, tol,
            bound):
    """``_equivalents.closest`` of one triplet (3,) from one reference (3,), as a new (3,).

    The same steps in the same order: the branch and whole turns (``nearest_branch``), the
    result rebuilt from the input (``branch_with_turns``), the lock continuum where the
    middle angle is within ``tol`` of lock (``continuum_point``), folded within ``bound``.
    """
    half = 0.5 * period
    first_turns = np.empty(3)
    first = np.empty(3)
    second = np.empty(3)
    second_turns = np.empty(3)
    scale = 0.0
    for k in range(3):
        first_turns[k] = _nearest_turns(angles[k], reference[k], period)
        first[k] = _apply(angles[k], first_turns[k], high, low)
        scale = max(scale, max(abs(angles[k]), abs(reference[k])))
    second[0] = first[0] + half
    second[1] = -first[1] if proper else half - first[1]
    second[2] = first[2] + half
    far_first = 0.0
    far_second = 0.0
    for k in range(3):
        second_turns[k] = _nearest_turns(second[k], reference[k], period)
        second[k] = _apply(second[k], second_turns[k], high, low)
        far_second = abs(second[k] - reference[k]) if k == 0 else (
            far_second + abs(second[k] - reference[k]))
        far_first = abs(first[k] - reference[k]) if k == 0 else (
            far_first + abs(first[k] - reference[k]))
    use_second = far_second < far_first - TIE_ULPS * EPS * (scale + period)
    out = np.empty(3)
    for k in range(3):
        if use_second:
            # other_branch(first) is other_branch(angles) moved by the first turns, the
            # middle negated; its turns then come off the input with the middle's negated.
            turns = second_turns[k] + (-first_turns[k] if k == 1 else first_turns[k])
            if k == 1:
                turns = -turns
        else:
            turns = first_turns[k]
        out[k] = _apply(angles[k], turns, high, low)
    if use_second:
        out[0] += half
        out[1] = -out[1] if proper else half - out[1]
        out[2] += half
    # The lock (lock_distances, lock_sign_and_mask).
    upper, lower = lock_distances(angles[1], proper, period, high, low)
    if upper <= tol or lower <= tol:
        sign = np.float64(upper_sign if upper <= tol else lower_sign)
        u = first[0] - reference[0]
        v = sign * (first[2] - reference[2])
        total = u + v
        slack = 8 * EPS * (abs(reference[0]) + abs(reference[2]) + period)
        if abs(u) + abs(v) <= abs(total) + slack and abs(total) <= 0.5 * period + slack:
            out[0], out[2] = first[0], first[2]
        else:
            residual = total - period * np.rint(total / period)
            half_residual = 0.5 * residual
            out[0] = reference[0] if half_residual == 0 else reference[0] + half_residual
            out[2] = reference[2] if half_residual == 0 else (
                reference[2] + sign * half_residual)
        out[1] = first[1]
    for k in range(3):  # fold_into_range
        value = out[k]
        if abs(value) > bound:
            turns = np.ceil((abs(value) - bound) / period)
            value = _apply(value, -np.sign(value) * turns, high, low)
            if abs(value) > bound:
                value = _apply(value, -np.sign(value), high, low)
            out[k] = value
    return out


@_jit
def nearest_branch(angles, reference, proper, period, high, low):
    """``_equivalents.nearest_branch``'s decision for (N, 3) triplets: ``(second, turns)``.

    ``second`` (N,) bool: the second branch is strictly closer (beyond the tie band);
    ``turns`` (N, 3): the whole turns to add to the chosen branch of ``angles``.
    """
    half = 0.5 * period
    series = angles.shape[0]
    use = np.zeros(series, dtype=np.bool_)
    turns = np.empty((series, 3))
    first_turns = np.empty(3)
    first = np.empty(3)
    second = np.empty(3)
    second_turns = np.empty(3)
    for n in range(series):
        scale = 0.0
        for k in range(3):
            first_turns[k] = _nearest_turns(angles[n, k], reference[n, k], period)
            first[k] = _apply(angles[n, k], first_turns[k], high, low)
            scale = max(scale, max(abs(angles[n, k]), abs(reference[n, k])))
        second[0] = first[0] + half
        second[1] = -first[1] if proper else half - first[1]
        second[2] = first[2] + half
        far_first = 0.0
        far_second = 0.0
        for k in range(3):
            second_turns[k] = _nearest_turns(second[k], reference[n, k], period)
            second[k] = _apply(second[k], second_turns[k], high, low)
            far_second = abs(second[k] - reference[n, k]) if k == 0 else (
                far_second + abs(second[k] - reference[n, k]))
            far_first = abs(first[k] - reference[n, k]) if k == 0 else (
                far_first + abs(first[k] - reference[n, k]))
        use[n] = far_second < far_first - TIE_ULPS * EPS * (scale + period)
        for k in range(3):
            if use[n]:
                turns[n, k] = second_turns[k] + (-first_turns[k] if k == 1 else first_turns[k])
            else:
                turns[n, k] = first_turns[k]
    return use, turns


@_jit
def from_anchor(w_change, frames, turns, anchor, anchor_frame, free, has_free, sign, period,
                high, low):
    """``locked.Run.from_anchor``: a locked run's outputs (L, 3) from anchor triplets (L, 3)."""
    count = frames.shape[0]
    out = np.empty((count, 3))
    for i in range(count):
        j = anchor_frame[i]
        change = w_change[i] - w_change[j]
        slack = 8 * EPS * (abs(frames[i, 0]) + abs(frames[i, 2]) + period)
        half_w = 0.5 * (0.0 if abs(change) <= slack else change)
        half_d = 0.5 * free[i] if has_free else 0.0
        da, dc = half_w + half_d, sign * (half_w - half_d)
        out[i, 0] = anchor[i, 0] if da == 0 else anchor[i, 0] + da
        out[i, 2] = anchor[i, 2] if dc == 0 else anchor[i, 2] + dc
        middle_turns = turns[i, 1] + _nearest_turns(
            _apply(frames[j, 1], turns[j, 1], high, low), anchor[i, 1], period)
        out[i, 1] = _apply(frames[i, 1], middle_turns, high, low)
    return out


@_jit
def own_steps(frames, sign, period, high, low):
    """``locked.own_steps``: whole turns (L-1, 3) that make each step at most half a turn."""
    turns = np.empty((frames.shape[0] - 1, 3))
    wrapped = np.empty(3)
    for i in range(frames.shape[0] - 1):
        for k in range(3):
            step = frames[i + 1, k] - frames[i, k]
            turns[i, k] = _nearest_turns(step, 0.0, period)
            wrapped[k] = _apply(step, turns[i, k], high, low)
        turns[i, 0] += _nearest_turns(wrapped[0] + sign * wrapped[2], 0.0, period)
    return turns


@_jit
def own_path(frames, turns, previous, has_previous, sign, period, high, low):
    """``locked.Run.own_path``: the run's input moved by whole turns, next to ``previous``."""
    entry = np.zeros(3)
    if has_previous:
        step = np.empty(3)
        for k in range(3):
            entry[k] = _nearest_turns(frames[0, k], previous[k], period)
            step[k] = _apply(frames[0, k], entry[k], high, low) - previous[k]
        entry[0] += _nearest_turns(step[0] + sign * step[2], 0.0, period)
    out = np.empty_like(frames)
    for i in range(frames.shape[0]):
        for k in range(3):
            out[i, k] = _apply(frames[i, k], turns[i, k] + entry[k], high, low)
    return out
