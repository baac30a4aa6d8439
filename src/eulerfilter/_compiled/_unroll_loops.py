"""Compiled loops of unroll: the blocked path, the locked runs, whole curves with events.

Each function is the NumPy kernel of the same name (in :mod:`eulerfilter._unroll.fast`,
:mod:`eulerfilter._unroll.locked` or :mod:`eulerfilter._equivalents`) written as a loop over
frames and curves, with the floating-point operations of the NumPy version in the same order
(no fastmath), so branches, whole turns and ties come out the same and the values bit for
bit. One exception, in :func:`follow`'s decisions only: dividing by the period is multiplying
by its reciprocal there, which moves the costs and quotients by an ulp, far inside the tie
band that restarts the recurrence; the values written are formed as NumPy forms them. The
tie band of a block comes from the same block as NumPy's (``block`` frames).
:func:`unroll_event_curve` is ``general.unroll_curve``, the whole event loop in one call
(the real jumps told apart by the classifier beforehand, in NumPy, and passed in per
frame), so a locked frame or a real jump costs about a microsecond instead of NumPy's tens
or hundred calls; its sums of many values add as NumPy's pairwise sum does (:func:`_sum`).
Imported only by :func:`eulerfilter._compiled.unroll_kernels`.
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
def curves_locked(x, proper, period, high, low, tol):
    """Per curve of ``x`` (T, N, 3): whether a middle angle is within ``tol`` of a lock."""
    series = x.shape[1]
    found = np.zeros(series, dtype=np.bool_)
    for n in range(series):
        for t in range(x.shape[0]):
            upper, lower = lock_distances(x[t, n, 1], proper, period, high, low)
            if upper <= tol or lower <= tol:
                found[n] = True
                break
    return found


@_jit
def _lock_at(middle, proper, period, high, low, tol, upper_sign, lower_sign):
    """``lock_sign_and_mask`` of one middle angle: (locked, sign)."""
    upper, lower = lock_distances(middle, proper, period, high, low)
    return upper <= tol or lower <= tol, upper_sign if upper <= tol else lower_sign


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
def _branch3(a0, a1, a2, r0, r1, r2, proper, period, high, low):
    """``nearest_branch`` of one triplet, as scalars: the branch, its turns, the first branch.

    Returns ``(second, t0, t1, t2, f0, f1, f2)``: whether the second branch is strictly
    closer (beyond the tie band), the whole turns to add to the chosen branch of the input,
    and the first-branch candidate shifted next to the reference.
    """
    half = 0.5 * period
    u0 = _nearest_turns(a0, r0, period)
    u1 = _nearest_turns(a1, r1, period)
    u2 = _nearest_turns(a2, r2, period)
    f0 = _apply(a0, u0, high, low)
    f1 = _apply(a1, u1, high, low)
    f2 = _apply(a2, u2, high, low)
    scale = max(max(max(abs(a0), abs(r0)), max(abs(a1), abs(r1))), max(abs(a2), abs(r2)))
    s0 = f0 + half
    s1 = -f1 if proper else half - f1
    s2 = f2 + half
    v0 = _nearest_turns(s0, r0, period)
    v1 = _nearest_turns(s1, r1, period)
    v2 = _nearest_turns(s2, r2, period)
    s0 = _apply(s0, v0, high, low)
    s1 = _apply(s1, v1, high, low)
    s2 = _apply(s2, v2, high, low)
    far_second = (abs(s0 - r0) + abs(s1 - r1)) + abs(s2 - r2)
    far_first = (abs(f0 - r0) + abs(f1 - r1)) + abs(f2 - r2)
    second = far_second < far_first - TIE_ULPS * EPS * (scale + period)
    if second:
        # other_branch(first) is other_branch(angles) moved by the first turns, the middle
        # negated.
        return True, v0 + u0, v1 + (-u1), v2 + u2, f0, f1, f2
    return False, u0, u1, u2, f0, f1, f2


@_jit
def _fold(value, bound, period, high, low):
    """``fold_into_range`` of one value."""
    if abs(value) > bound:
        turns = np.ceil((abs(value) - bound) / period)
        value = _apply(value, -np.sign(value) * turns, high, low)
        if abs(value) > bound:
            value = _apply(value, -np.sign(value), high, low)
    return value


@_jit
def _closest3(a0, a1, a2, r0, r1, r2, proper, upper_sign, lower_sign, period, high, low, tol,
              bound):
    """``_equivalents.closest`` of one triplet from one reference, as three scalars.

    The same steps in the same order: the branch and whole turns (``nearest_branch``), the
    result rebuilt from the input (``branch_with_turns``), the lock continuum where the
    middle angle is within ``tol`` of lock (``continuum_point``), folded within ``bound``.
    """
    half = 0.5 * period
    second, t0, t1, t2, f0, f1, f2 = _branch3(a0, a1, a2, r0, r1, r2, proper, period, high,
                                              low)
    if second:
        o0 = _apply(a0, t0, high, low) + half
        o1 = _apply(a1, -t1, high, low)
        o1 = -o1 if proper else half - o1
        o2 = _apply(a2, t2, high, low) + half
    else:
        o0 = _apply(a0, t0, high, low)
        o1 = _apply(a1, t1, high, low)
        o2 = _apply(a2, t2, high, low)
    # The lock (lock_distances, lock_sign_and_mask).
    upper, lower = lock_distances(a1, proper, period, high, low)
    if upper <= tol or lower <= tol:
        sign = np.float64(upper_sign if upper <= tol else lower_sign)
        u = f0 - r0
        v = sign * (f2 - r2)
        total = u + v
        slack = 8 * EPS * (abs(r0) + abs(r2) + period)
        if abs(u) + abs(v) <= abs(total) + slack and abs(total) <= 0.5 * period + slack:
            o0, o2 = f0, f2
        else:
            residual = total - period * np.rint(total / period)
            half_residual = 0.5 * residual
            o0 = r0 if half_residual == 0 else r0 + half_residual
            o2 = r2 if half_residual == 0 else r2 + sign * half_residual
        o1 = f1
    return (_fold(o0, bound, period, high, low), _fold(o1, bound, period, high, low),
            _fold(o2, bound, period, high, low))


@_jit
def closest(angles, reference, proper, upper_sign, lower_sign, period, high, low, tol,
            bound):
    """``_equivalents.closest`` of one triplet (3,) from one reference (3,), as a new (3,)."""
    out = np.empty(3)
    out[0], out[1], out[2] = _closest3(angles[0], angles[1], angles[2], reference[0],
                                       reference[1], reference[2], proper, upper_sign,
                                       lower_sign, period, high, low, tol, bound)
    return out


@_jit
def nearest_branch(angles, reference, proper, period, high, low):
    """``_equivalents.nearest_branch``'s decision for (N, 3) triplets: ``(second, turns)``.

    ``second`` (N,) bool: the second branch is strictly closer (beyond the tie band);
    ``turns`` (N, 3): the whole turns to add to the chosen branch of ``angles``.
    """
    series = angles.shape[0]
    use = np.zeros(series, dtype=np.bool_)
    turns = np.empty((series, 3))
    for n in range(series):
        use[n], turns[n, 0], turns[n, 1], turns[n, 2], _, _, _ = _branch3(
            angles[n, 0], angles[n, 1], angles[n, 2], reference[n, 0], reference[n, 1],
            reference[n, 2], proper, period, high, low)
    return use, turns


@_jit
def _anchor_row(w_change, frames, turns, i, j, a0, a1, a2, free, has_free, sign, period, high,
                low):
    """One frame ``i`` of :func:`from_anchor`, from anchor ``(a0, a1, a2)`` at frame ``j``."""
    change = w_change[i] - w_change[j]
    slack = 8 * EPS * (abs(frames[i, 0]) + abs(frames[i, 2]) + period)
    half_w = 0.5 * (0.0 if abs(change) <= slack else change)
    half_d = 0.5 * free if has_free else 0.0
    da, dc = half_w + half_d, sign * (half_w - half_d)
    o0 = a0 if da == 0 else a0 + da
    o2 = a2 if dc == 0 else a2 + dc
    middle_turns = turns[i, 1] + _nearest_turns(
        _apply(frames[j, 1], turns[j, 1], high, low), a1, period)
    return o0, _apply(frames[i, 1], middle_turns, high, low), o2


@_jit
def from_anchor(w_change, frames, turns, anchor, anchor_frame, free, has_free, sign, period,
                high, low):
    """``locked.Run.from_anchor``: a locked run's outputs (L, 3) from anchor triplets (L, 3)."""
    count = frames.shape[0]
    out = np.empty((count, 3))
    for i in range(count):
        out[i, 0], out[i, 1], out[i, 2] = _anchor_row(
            w_change, frames, turns, i, anchor_frame[i], anchor[i, 0], anchor[i, 1],
            anchor[i, 2], free[i] if has_free else 0.0, has_free, sign, period, high, low)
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


# The whole general path of one curve with locked runs and no real jump, in one call: the
# event loop of ``general.unroll_curve``, ``locked.locked_run`` and its helpers, and
# ``fast.follow_from``, with NumPy's operations in NumPy's order (sums of more than two
# values as NumPy's pairwise sum adds them, :func:`_sum`).


@_jit
def _sum_leaf(values, start, stop):
    """NumPy's pairwise sum of at most 128 values: eight running sums, then the rest."""
    n = stop - start
    if n < 8:
        total = -0.0
        for i in range(start, stop):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    end = start + n - n % 8
    for i in range(start + 8, end, 8):
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(end, stop):
        total += values[i]
    return total


@_jit
def _sum(values, start, stop):
    """``values[start:stop].sum()`` as NumPy adds a contiguous float64 array (pairwise).

    Above 128 values NumPy adds the sums of two halves (the first a multiple of 8 long),
    recursively; here the same tree with explicit stacks (numba's cache does not keep
    recursive functions).
    """
    if stop - start <= 128:
        return _sum_leaf(values, start, stop)
    task_start = np.empty(256, dtype=np.int64)
    task_stop = np.empty(256, dtype=np.int64)  # -1: add the two values on top
    sums = np.empty(128)
    tasks, held = 1, 0
    task_start[0], task_stop[0] = start, stop
    while tasks:
        tasks -= 1
        first, last = task_start[tasks], task_stop[tasks]
        if last < 0:
            held -= 1
            sums[held - 1] = sums[held - 1] + sums[held]
            continue
        n = last - first
        if n <= 128:
            sums[held] = _sum_leaf(values, first, last)
            held += 1
            continue
        half = n // 2
        half -= half % 8
        task_start[tasks], task_stop[tasks] = 0, -1  # after both halves: add them
        task_start[tasks + 1], task_stop[tasks + 1] = first + half, last
        task_start[tasks + 2], task_stop[tasks + 2] = first, first + half
        tasks += 3
    return sums[0]


@_jit
def _run_path(frames, sign, period, high, low):
    """``locked.Run``: the own path's whole turns (L, 3) and ``w_change`` (L,)."""
    count = frames.shape[0]
    turns = np.zeros((count, 3))
    for i in range(1, count):  # own_steps, summed (np.cumsum's first value: the first step)
        s0 = frames[i, 0] - frames[i - 1, 0]
        s1 = frames[i, 1] - frames[i - 1, 1]
        s2 = frames[i, 2] - frames[i - 1, 2]
        k0 = _nearest_turns(s0, 0.0, period)
        k1 = _nearest_turns(s1, 0.0, period)
        k2 = _nearest_turns(s2, 0.0, period)
        k0 += _nearest_turns(_apply(s0, k0, high, low) + sign * _apply(s2, k2, high, low), 0.0,
                             period)
        if i == 1:
            turns[1, 0], turns[1, 1], turns[1, 2] = k0, k1, k2
        else:
            turns[i, 0] = turns[i - 1, 0] + k0
            turns[i, 1] = turns[i - 1, 1] + k1
            turns[i, 2] = turns[i - 1, 2] + k2
    w_change = np.empty(count)
    for i in range(count):
        r0 = _apply(frames[i, 0] - frames[0, 0], turns[i, 0], high, low)
        r2 = _apply(frames[i, 2] - frames[0, 2], turns[i, 2], high, low)
        w_change[i] = r0 + sign * r2
    return turns, w_change


@_jit
def _snapped(out, frames, period):
    """``locked.Run.snapped``: values within a few ulps of the input are the input."""
    for i in range(out.shape[0]):
        for k in range(3):
            slack = 16 * EPS * (abs(frames[i, k]) + period)
            if abs(out[i, k] - frames[i, k]) <= slack:
                out[i, k] = frames[i, k]
    return out


@_jit
def _all_equal(first, second):
    """``np.array_equal`` of two triplets."""
    return first[0] == second[0] and first[1] == second[1] and first[2] == second[2]


@_jit
def _chain_outputs(w_change, frames, turns, entry, kept, shifted, sign, period, high, low):
    """``locked.chain_outputs``: kept frames as shifted, the others from the last kept."""
    count = kept.shape[0]
    anchor_frame = np.zeros(count, dtype=np.int64)
    anchors = np.empty((count, 3))
    last = 0
    for i in range(count):
        if kept[i] and i > last:
            last = i
        anchor_frame[i] = last
        for k in range(3):
            anchors[i, k] = entry[k] if last == 0 else shifted[last - 1, k]
    return from_anchor(w_change, frames, turns, anchors, anchor_frame, np.empty(0), False,
                       sign, period, high, low)


@_jit
def _closest_chain(w_change, frames, turns, entry, sign, proper, upper_sign, lower_sign,
                   period, high, low, tol, bound, rounds):
    """``locked.closest_chain``: the keep-or-split fixed point, then a loop if it has not."""
    count = frames.shape[0]
    kept = np.zeros(count, dtype=np.bool_)
    shifted = np.empty((count - 1, 3))
    for i in range(count - 1):
        shifted[i] = entry
    out = _chain_outputs(w_change, frames, turns, entry, kept, shifted, sign, period, high, low)
    new_shifted = np.empty((count - 1, 3))
    new_kept = np.zeros(count, dtype=np.bool_)
    for _ in range(rounds):
        for i in range(count - 1):
            for k in range(3):
                new_shifted[i, k] = _apply(frames[i + 1, k], _nearest_turns(
                    frames[i + 1, k], out[i, k], period), high, low)
            u = new_shifted[i, 0] - out[i, 0]
            v = sign * (new_shifted[i, 2] - out[i, 2])
            total = u + v
            slack = 8 * EPS * (abs(out[i, 0]) + abs(out[i, 2]) + period)
            new_kept[i + 1] = (abs(u) + abs(v) <= abs(total) + slack) and (
                abs(total) <= 0.5 * period + slack)
        same = True
        for i in range(count):
            if new_kept[i] != kept[i]:
                same = False
                break
            if new_kept[i] and not _all_equal(new_shifted[i - 1], shifted[i - 1]):
                same = False
                break
        if same:
            return out
        kept[:] = new_kept
        shifted[:] = new_shifted
        out = _chain_outputs(w_change, frames, turns, entry, kept, shifted, sign, period, high,
                             low)
    for t in range(1, count):
        out[t] = closest(frames[t], out[t - 1], proper, upper_sign, lower_sign, period, high,
                         low, tol, bound)
    return out


@_jit
def _free(a0, a2, sign):
    """``d = a - s*c``."""
    return a0 - sign * a2


@_jit
def _continuous(own, has_previous, p0, p1, p2, has_target, g0, g1, g2, trend, has_trend,
                sign, period, motion):
    """``locked.own_is_continuous`` of ``own`` (L, 3), the neighbours as scalars."""
    count = own.shape[0]
    biggest = 0.0
    for i in range(count):
        biggest = max(biggest, max(abs(own[i, 0]), abs(own[i, 2])))
    slack = 64 * EPS * (biggest + period)
    if has_previous and has_target:
        # Steps of d, of b and of w along previous, own..., target (pairwise sums, as NumPy).
        work = np.empty((3, count + 1))
        d_before, b_before, w_before = _free(p0, p2, sign), p1, p0 + sign * p2
        for i in range(count + 1):
            if i < count:
                d_now, b_now, w_now = (_free(own[i, 0], own[i, 2], sign), own[i, 1],
                                       own[i, 0] + sign * own[i, 2])
            else:
                d_now, b_now, w_now = _free(g0, g2, sign), g1, g0 + sign * g2
            work[0, i] = abs(d_now - d_before)
            work[1, i] = abs(b_now - b_before)
            work[2, i] = abs(w_now - w_before)
            d_before, b_before, w_before = d_now, b_now, w_now
        moved = _sum(work[1], 0, count + 1) + _sum(work[2], 0, count + 1)
        ends = abs(_free(g0, g2, sign) - _free(p0, p2, sign))
        return _sum(work[0], 0, count + 1) <= ends + slack + 1e-3 * moved
    if not (has_previous or has_target):
        return False
    if has_previous:
        d_before = _free(p0, p2, sign)
    else:
        d_before = _free(own[0, 0], own[0, 2], sign)
    direction = np.sign(trend)
    for i in range(count):
        if has_previous:
            d_now = _free(own[i, 0], own[i, 2], sign)
        elif i + 1 < count:
            d_now = _free(own[i + 1, 0], own[i + 1, 2], sign)
        else:
            d_now = _free(g0, g2, sign)
        step = d_now - d_before
        d_before = d_now
        if not has_trend:
            if not abs(step) <= 2 * motion + slack:
                return False
        elif abs(trend) <= slack:
            if not abs(step) <= slack:
                return False
        else:
            along = step * direction
            if not (along >= -slack and along <= 2 * abs(trend) + slack):
                return False
    return True


@_jit
def locked_run(x, first, last, sign, previous, has_previous, exit_frame, before, has_before,
               exit_next, proper, upper_sign, lower_sign, period, high, low, tol, bound,
               rounds, dest):
    """``locked.locked_run`` (with ``keeps_own_reading``): a run's outputs into ``dest``.

    ``dest`` is (L, 3); ``exit_frame`` and ``exit_next`` are -1 for None.
    """
    frames = x[first : last + 1]
    count = frames.shape[0]
    turns, w_change = _run_path(frames, sign, period, high, low)
    if has_previous:
        e0, e1, e2 = _closest3(frames[0, 0], frames[0, 1], frames[0, 2], previous[0],
                               previous[1], previous[2], proper, upper_sign, lower_sign,
                               period, high, low, tol, bound)
    else:
        e0, e1, e2 = frames[0, 0], frames[0, 1], frames[0, 2]
    # The held end: d held at the entry's, w as the input's.
    h0, h1, h2 = _anchor_row(w_change, frames, turns, count - 1, 0, e0, e1, e2, 0.0, False,
                             sign, period, high, low)
    at_reference = first == 0 and has_previous
    m0, m1, m2 = h0, h1, h2  # the aim
    if has_previous and not at_reference:
        fixed = h0 + sign * h2
        free = _free(previous[0], previous[2], sign)
        m0 = 0.5 * (fixed + free)
        m2 = sign * 0.5 * (fixed - free)
    has_target = exit_frame >= 0
    g0, g1, g2 = 0.0, 0.0, 0.0
    if has_target:
        g0, g1, g2 = _closest3(x[exit_frame, 0], x[exit_frame, 1], x[exit_frame, 2], m0, m1,
                               m2, proper, upper_sign, lower_sign, period, high, low, tol,
                               bound)
    # The own path (``Run.own_path``) into dest.
    n0, n1, n2 = 0.0, 0.0, 0.0
    if has_previous:
        n0 = _nearest_turns(frames[0, 0], previous[0], period)
        n1 = _nearest_turns(frames[0, 1], previous[1], period)
        n2 = _nearest_turns(frames[0, 2], previous[2], period)
        step0 = _apply(frames[0, 0], n0, high, low) - previous[0]
        step2 = _apply(frames[0, 2], n2, high, low) - previous[2]
        n0 += _nearest_turns(step0 + sign * step2, 0.0, period)
    for i in range(count):
        dest[i, 0] = _apply(frames[i, 0], turns[i, 0] + n0, high, low)
        dest[i, 1] = _apply(frames[i, 1], turns[i, 1] + n1, high, low)
        dest[i, 2] = _apply(frames[i, 2], turns[i, 2] + n2, high, low)
    # keeps_own_reading
    keeps = not (at_reference and not (dest[0, 0] == e0 and dest[0, 1] == e1
                                       and dest[0, 2] == e2))
    s0, s1, s2 = g0, g1, g2  # the exit as the own reading sees it
    if keeps and has_target:
        o0, o1, o2 = _closest3(x[exit_frame, 0], x[exit_frame, 1], x[exit_frame, 2],
                               dest[count - 1, 0], dest[count - 1, 1], dest[count - 1, 2],
                               proper, upper_sign, lower_sign, period, high, low, tol, bound)
        if not (o0 == g0 and o1 == g1 and o2 == g2):
            scale = max(max(max(abs(m0), abs(m1)), abs(m2)),
                        max(max(abs(g0), abs(g1)), abs(g2)),
                        max(max(abs(o0), abs(o1)), abs(o2)))
            far_own = ((-0.0 + abs(o0 - m0)) + abs(o1 - m1)) + abs(o2 - m2)
            far_target = ((-0.0 + abs(g0 - m0)) + abs(g1 - m1)) + abs(g2 - m2)
            if far_own > far_target + TIE_ULPS * EPS * (scale + period):
                keeps = False
            s0, s1, s2 = o0, o1, o2
    if keeps:
        trend = 0.0
        has_trend = False
        if has_previous and has_before:
            trend = (previous[0] - before[0]) - sign * (previous[2] - before[2])
            has_trend = True
        elif not has_previous and has_target and exit_next >= 0:
            a0, a1, a2 = _closest3(x[exit_next, 0], x[exit_next, 1], x[exit_next, 2], s0, s1,
                                   s2, proper, upper_sign, lower_sign, period, high, low, tol,
                                   bound)
            trend = (a0 - s0) - sign * (a2 - s2)
            has_trend = True
        motion = 0.0
        if has_previous and not has_target:
            motion = abs(dest[0, 1] - previous[1]) + abs(
                (dest[0, 0] - previous[0]) + sign * (dest[0, 2] - previous[2]))
        elif not has_previous and has_target:
            motion = abs(s1 - dest[count - 1, 1]) + abs(
                (s0 - dest[count - 1, 0]) + sign * (s2 - dest[count - 1, 2]))
        p0, p1, p2 = (previous[0], previous[1], previous[2]) if has_previous else (0.0, 0.0,
                                                                                   0.0)
        if _continuous(dest, has_previous, p0, p1, p2, has_target, s0, s1, s2, trend,
                       has_trend, sign, period, motion):
            return
    if not has_target:
        entry = np.empty(3)
        entry[0], entry[1], entry[2] = e0, e1, e2
        dest[:] = _closest_chain(w_change, frames, turns, entry, sign, proper, upper_sign,
                                 lower_sign, period, high, low, tol, bound, rounds)
        _snapped(dest, frames, period)
        return
    gap = (g0 - h0) - sign * (g2 - h2)
    start = 0.0
    total = 0.0
    if has_previous and not at_reference:
        start = (previous[0] - e0) - sign * (previous[2] - e2)
        total = gap - start
    for i in range(count):
        if not has_previous:
            share = gap
        elif at_reference:
            share = gap * np.float64(i) / count
        else:
            share = start + total * np.float64(i + 1) / (count + 1)
        dest[i, 0], dest[i, 1], dest[i, 2] = _anchor_row(
            w_change, frames, turns, i, 0, e0, e1, e2, share, True, sign, period, high, low)
    _snapped(dest, frames, period)


@_jit
def _follow_one(x, start, stop, previous, has_previous, proper, period, high, low, block, out,
                branch, turns):
    """``fast.follow_from`` of frames ``start..stop-1`` of (T, 1, 3) ``x`` into ``out``.

    ``branch`` (1,) int8 and ``turns`` (1, 3) int64 are work space; restarts at ties.
    """
    branch[0] = 0
    turns[0, 0], turns[0, 1], turns[0, 2] = 0, 0, 0
    if has_previous:
        second, t0, t1, t2, _, _, _ = _branch3(
            x[start, 0, 0], x[start, 0, 1], x[start, 0, 2], previous[0], previous[1],
            previous[2], proper, period, high, low)
        branch[0] = 1 if second else 0
        turns[0, 0], turns[0, 1], turns[0, 2] = np.int64(t0), np.int64(t1), np.int64(t2)
    done = start
    while True:
        done += follow(x[done:stop], branch, turns, proper, period, high, low, block,
                       out[done:stop])
        if done >= stop:
            return
        second, t0, t1, t2, _, _, _ = _branch3(
            x[done, 0, 0], x[done, 0, 1], x[done, 0, 2], out[done - 1, 0, 0],
            out[done - 1, 0, 1], out[done - 1, 0, 2], proper, period, high, low)
        branch[0] = 1 if second else 0
        turns[0, 0], turns[0, 1], turns[0, 2] = np.int64(t0), np.int64(t1), np.int64(t2)


@_jit
def unroll_locked_curve(x3, reference, has_reference, proper, upper_sign, lower_sign, period,
                        high, low, tol, bound, rounds, short, block):
    """``general.unroll_curve`` of one curve (T, 1, 3) with no real jump, as (T, 1, 3).

    :func:`unroll_event_curve` with no jump, glitch, return or splice.
    """
    count = x3.shape[0]
    none = np.zeros(count, dtype=np.bool_)
    return unroll_event_curve(x3, reference, has_reference, none, none, none,
                              np.full(count, -1, dtype=np.int64), none, np.zeros(count),
                              proper, upper_sign, lower_sign, period, high, low, tol, bound,
                              rounds, short, block)


@_jit
def _whole_turns(value, period):
    """``general.jump_step``'s test: whether ``value`` is a whole number of turns."""
    turns = value / period
    # Python's round, like np.rint, rounds half to even.
    return abs(turns - np.rint(turns)) <= 1e-9 * (1.0 + abs(turns))


@_jit
def unroll_event_curve(x3, reference, has_reference, jump, special, splices, resume_first,
                       resume_far, jumps, proper, upper_sign, lower_sign, period, high, low,
                       tol, bound, rounds, short, block):
    """``general.unroll_curve`` of one curve (T, 1, 3), as (T, 1, 3): the whole event loop.

    The classifier's decisions come in per frame (from ``general._jump_events``): ``jump``
    the cuts (``jump_step``), ``special`` the cuts and the glitch frames, ``splices`` the
    cuts that end a spliced pose, ``resume_first`` a return's first glitch frame (-1 if the
    frame is no return), ``resume_far`` whether the motion before that glitch turns by more
    than 0.4 of a turn over the gap (``carried_over``), ``jumps`` the real-jump angles.
    Which frames are locked, and at which lock, is read per frame as ``lock_sign_and_mask``
    reads it; a run of locked frames is a maximal one at one lock (``general.locked_runs``).
    """
    count = x3.shape[0]
    out3 = np.empty_like(x3)
    x = x3[:, 0]
    out = out3[:, 0]
    half = 0.5 * period
    locked = np.zeros(count, dtype=np.bool_)
    sign = np.zeros(count)
    for t in range(count):
        locked[t], s = _lock_at(x[t, 1], proper, period, high, low, tol, upper_sign,
                                lower_sign)
        sign[t] = np.float64(s)
    branch = np.zeros(1, dtype=np.int8)
    turns = np.zeros((1, 3), dtype=np.int64)
    previous = reference.copy()
    has_previous = has_reference
    before = np.zeros(3)
    aim = np.zeros(3)
    t = 0
    while t < count:
        first = resume_first[t]
        if first >= 0:
            # carried_over: the output before the glitch, moved on by its last step for
            # every frame of the gap where the motion was fast.
            gap = t - first + 1
            moving = first >= 2 and resume_far[t]
            for k in range(3):
                last_k = out[first - 1, k]
                aim[k] = last_k + gap * (last_k - out[first - 2, k]) if moving else last_k
            reach = 0.25 * period
            if first >= 2:
                reach += (t - first + 1) * max(max(abs(out[first - 1, 0] - out[first - 2, 0]),
                                                   abs(out[first - 1, 1] - out[first - 2, 1])),
                                               abs(out[first - 1, 2] - out[first - 2, 2]))
            c0, c1, c2 = _closest3(x[t, 0], x[t, 1], x[t, 2], aim[0], aim[1], aim[2], proper,
                                   upper_sign, lower_sign, period, high, low, tol, bound)
            if moving or max(max(abs(c0 - aim[0]), abs(c1 - aim[1])),
                             abs(c2 - aim[2])) <= reach:
                previous[:] = aim
                has_previous = True
        if locked[t]:
            last = t
            while last + 1 < count and locked[last + 1] and sign[last + 1] == sign[t]:
                last += 1
            after = last + 1
            look = after < count and not locked[after] and not special[after]
            beyond = after + 1
            trend_after = (look and beyond < count and not locked[beyond]
                           and not special[beyond])
            has_before = (t >= 2 and not locked[t - 1] and not special[t - 1]
                          and resume_first[t] < 0)
            if has_before:
                before[:] = out[t - 2]
            locked_run(x, t, last, sign[t], previous, has_previous,
                       after if look else -1, before, has_before, beyond if trend_after else -1,
                       proper, upper_sign, lower_sign, period, high, low, tol, bound, rounds,
                       out[t : last + 1])
            t = after
        elif jump[t]:
            if splices[t]:
                out[t] = x[t]  # the end of a spliced pose keeps its reading
            else:
                # jump_step, aimed where fast plain motion was going.
                aim[:] = previous
                if t >= 2 and not (special[t - 2] or special[t - 1] or locked[t - 2]
                                   or locked[t - 1]):
                    s0 = out[t - 1, 0] - out[t - 2, 0]
                    s1 = out[t - 1, 1] - out[t - 2, 1]
                    s2 = out[t - 1, 2] - out[t - 2, 2]
                    if max(max(abs(s0), abs(s1)), abs(s2)) > 0.25 * period:
                        aim[0] = previous[0] + s0
                        aim[1] = previous[1] + s1
                        aim[2] = previous[2] + s2
                b_in = x[t - 1, 1]
                mirrored = -b_in if proper else half - b_in
                other = (not _whole_turns(out[t - 1, 1] - b_in, period)
                         and _whole_turns(out[t - 1, 1] - mirrored, period))
                if other:
                    v0 = x[t, 0] + half
                    v1 = -x[t, 1] if proper else half - x[t, 1]
                    v2 = x[t, 2] + half
                else:
                    v0, v1, v2 = x[t, 0], x[t, 1], x[t, 2]
                out[t, 0] = _apply(v0, _nearest_turns(v0, aim[0], period), high, low)
                out[t, 1] = _apply(v1, _nearest_turns(v1, aim[1], period), high, low)
                out[t, 2] = _apply(v2, _nearest_turns(v2, aim[2], period), high, low)
            t += 1
        else:
            stop = t + 1
            while stop < count and not (locked[stop] or jump[stop] or resume_first[stop] >= 0):
                stop += 1
            if stop - t <= short and has_previous:
                r0, r1, r2 = previous[0], previous[1], previous[2]
                for frame in range(t, stop):
                    r0, r1, r2 = _closest3(x[frame, 0], x[frame, 1], x[frame, 2], r0, r1, r2,
                                           proper, upper_sign, lower_sign, period, high, low,
                                           tol, bound)
                    out[frame, 0], out[frame, 1], out[frame, 2] = r0, r1, r2
            else:
                _follow_one(x3, t, stop, previous, has_previous, proper, period, high, low,
                            block, out3, branch, turns)
            t = stop
        previous[:] = out[t - 1]
        has_previous = True
    # The splice's backward pass: the plain frames before the last jump of a spliced pose
    # take the triplet nearest the frame after them.
    last_splice, stop = -1, -1
    for frame in range(count):
        if splices[frame]:
            last_splice, stop = frame, last_splice
    if stop >= 0:
        if not jumps[stop + 1] > 0:
            stop -= 1
        for frame in range(last_splice - 1, stop, -1):
            if locked[frame]:
                break
            out[frame, 0], out[frame, 1], out[frame, 2] = _closest3(
                x[frame, 0], x[frame, 1], x[frame, 2], out[frame + 1, 0], out[frame + 1, 1],
                out[frame + 1, 2], proper, upper_sign, lower_sign, period, high, low, tol,
                bound)
    return out3
