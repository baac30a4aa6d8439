"""Compiled dynamic programme of ``unroll(bounds=)`` (:func:`eulerfilter._bounds.unroll_within`).

The NumPy programme written as one loop over frames and curves, with the same operations in
the same order (no fastmath), so both choose the same path and give the same values. Each
frame's candidates (branches, whole turns of least violation) are formed where they are
used instead of in arrays over the whole take, which keeps memory at the programme's own
(the hypotheses and back pointers). It serves curves with no frame at gimbal lock after
frame 0 (the lock continuum inside the box stays NumPy's); frame 0 comes from the caller.
Imported only by :func:`eulerfilter._compiled.bounds_kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

from ._unroll_loops import _apply, _nearest_turns, lock_distances

_jit = numba.njit(cache=True, nogil=True)


@_jit
def _allowed(value, low, high, period, turn_high, turn_low):
    """``_allowed_turns`` of one value: ``(klo, khi, violation)``."""
    has_low, has_high = np.isfinite(low), np.isfinite(high)
    kmin, kmax = -np.inf, np.inf
    if has_low:
        k = np.ceil((low - value) / period)
        if _apply(value, k, turn_high, turn_low) < low:
            k += 1
        if _apply(value, k - 1, turn_high, turn_low) >= low:
            k -= 1
        kmin = k
    if has_high:
        k = np.floor((high - value) / period)
        if _apply(value, k, turn_high, turn_low) > high:
            k -= 1
        if _apply(value, k + 1, turn_high, turn_low) <= high:
            k += 1
        kmax = k
    if kmin <= kmax:
        return kmin, kmax, 0.0
    # Both sides finite and no shift between them: kmax just below low, kmin just above high.
    over_low = low - _apply(value, kmax, turn_high, turn_low)
    over_high = _apply(value, kmin, turn_high, turn_low) - high
    klo = kmax if over_low <= over_high else kmin
    khi = kmin if over_high <= over_low else kmax
    return klo, khi, min(over_low, over_high)


@_jit
def _better(va, da, sa, vb, db, sb, tol):
    """``_bounds._better`` for one pair of totals (violation, length, changes)."""
    return va < vb - tol or (abs(va - vb) <= tol and (da < db - tol or (
        abs(da - db) <= tol and sa < sb)))


@_jit
def _bases(x, t, n, low, high, limited, centre, proper, period, turn_high, turn_low, bases,
           klo, khi, violation):
    """Frame ``t`` of curve ``n``: both branch triplets, their turn ranges and violations."""
    half = 0.5 * period
    for k in range(3):
        value = x[t, n, k]
        if limited[n, k]:
            value = _apply(value, _nearest_turns(value, centre[n, k], period), turn_high,
                           turn_low)
        bases[0, k] = value
    bases[1, 0], bases[1, 1], bases[1, 2] = _other(bases[0, 0], bases[0, 1], bases[0, 2],
                                                   proper, half)
    for j in range(2):
        total = 0.0
        for k in range(3):
            klo[j, k], khi[j, k], over = _allowed(bases[j, k], low[n, k], high[n, k], period,
                                                  turn_high, turn_low)
            total = over if k == 0 else total + over
        violation[j] = total


@_jit
def programme(x, low, high, limited, centre, start, score, first_locked, proper, period,
              turn_high, turn_low, eps_scale):
    """Best paths inside the bounds of (T, N, 3) curves: outputs (T, N, 3), exact.

    ``low``, ``high``, ``limited`` and ``centre`` (N, 3) are the bounds, where an angle has
    one, and the value nearest 0 inside them; ``start`` and ``score`` (N, 2, 3) frame 0's
    hypotheses and totals (``score`` is overwritten), ``first_locked`` (N,) whether frame 0
    is within the lock tolerance. Returns the outputs rebuilt from the input (as
    ``branch_with_turns`` does) but frame 0 where it is locked (the hypothesis as chosen).
    """
    count, series = x.shape[0], x.shape[1]
    half = 0.5 * period
    values = np.empty((count, series, 2, 3))
    values[0] = start
    pointer = np.zeros((count, series, 2), dtype=np.int8)
    bases = np.empty((2, 3))
    klo = np.empty((2, 3))
    khi = np.empty((2, 3))
    violation = np.empty(2)
    cand = np.empty((2, 3))
    totals = np.empty((2, 3))
    new_score = np.empty((2, 3))
    new_values = np.empty((2, 3))
    for t in range(1, count):
        tol = eps_scale * t
        for n in range(series):
            _bases(x, t, n, low, high, limited, centre, proper, period, turn_high, turn_low,
                   bases, klo, khi, violation)
            for to in range(2):
                for origin in range(2):
                    distance = 0.0
                    for k in range(3):
                        target = values[t - 1, n, origin, k]
                        turns = np.rint((target - bases[to, k]) / period)
                        turns = min(max(turns, klo[to, k]), khi[to, k])
                        value = _apply(bases[to, k], turns, turn_high, turn_low)
                        cand[origin, k] = value
                        distance = abs(value - target) if k == 0 else (
                            distance + abs(value - target))
                    totals[origin, 0] = score[n, origin, 0] + violation[to]
                    totals[origin, 1] = distance + score[n, origin, 1]
                    totals[origin, 2] = score[n, origin, 2] + (0.0 if origin == to else 1.0)
                other = 1 - to
                pick = to
                if _better(totals[other, 0], totals[other, 1], totals[other, 2],
                           totals[to, 0], totals[to, 1], totals[to, 2], tol):
                    pick = other
                pointer[t, n, to] = pick
                for k in range(3):
                    new_score[to, k] = totals[pick, k]
                    new_values[to, k] = cand[pick, k]
            for j in range(2):
                for k in range(3):
                    score[n, j, k] = new_score[j, k]
                    values[t, n, j, k] = new_values[j, k]
    out = np.empty((count, series, 3))
    tol = eps_scale * count
    raw = np.empty(3)
    state = np.zeros(series, dtype=np.int8)
    for n in range(series):
        if _better(score[n, 1, 0], score[n, 1, 1], score[n, 1, 2],
                   score[n, 0, 0], score[n, 0, 1], score[n, 0, 2], tol):
            state[n] = 1
    for t in range(count - 1, -1, -1):  # frame by frame: the curves of a frame are together
        for n in range(series):
            chosen = state[n]
            if t == 0 and first_locked[n]:
                for k in range(3):
                    out[t, n, k] = values[t, n, chosen, k]
                continue
            second = chosen == 1
            # The output rebuilt from the input: its whole turns off the input first, then
            # the branch (branch_with_turns), so huge inputs lose no digits.
            raw[0], raw[1], raw[2] = x[t, n, 0], x[t, n, 1], x[t, n, 2]
            if second:
                raw[0], raw[1], raw[2] = _other(raw[0], raw[1], raw[2], proper, half)
            for k in range(3):
                turns = np.rint((values[t, n, chosen, k] - raw[k]) / period)
                if k == 1 and second:
                    turns = -turns
                out[t, n, k] = _apply(x[t, n, k], turns, turn_high, turn_low)
            if second:
                out[t, n, 0], out[t, n, 1], out[t, n, 2] = _other(
                    out[t, n, 0], out[t, n, 1], out[t, n, 2], proper, half)
            state[n] = pointer[t, n, chosen]
    return out


@_jit
def _other(a, b, c, proper, half):
    """``other_branch`` of one triplet (the middle angle reflected)."""
    return a + half, (-b if proper else half - b), c + half


@_jit
def locked_after_first(x, proper, period, turn_high, turn_low, tol):
    """Per curve of ``x`` (T, N, 3): whether a frame after the first is within ``tol`` of lock."""
    found = np.zeros(x.shape[1], dtype=np.bool_)
    for t in range(1, x.shape[0]):
        for n in range(x.shape[1]):
            upper, lower = lock_distances(x[t, n, 1], proper, period, turn_high, turn_low)
            if upper <= tol or lower <= tol:
                found[n] = True
    return found
