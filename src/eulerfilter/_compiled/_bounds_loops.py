"""Compiled dynamic programme of ``unroll(bounds=)`` (:func:`eulerfilter._bounds._programme`).

The NumPy programme's frames after the first, written as a loop over frames and curves with
the same operations in the same order (no fastmath), so both choose the same path and give
the same values, for curves with no frame at gimbal lock after frame 0 (the caller sends the
others to NumPy). Imported only by :func:`eulerfilter._compiled.bounds_kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)


@_jit
def _better(va, da, sa, vb, db, sb, tol):
    """``_bounds._better`` for one pair of totals (violation, length, changes)."""
    return va < vb - tol or (abs(va - vb) <= tol and (da < db - tol or (
        abs(da - db) <= tol and sa < sb)))


@_jit
def programme(bases, klo, khi, state_violation, start, score, period, high, low, eps_scale):
    """Best paths of (T, N) frames: outputs (T, N, 3) and branches (T, N) (True: second).

    ``bases`` (T, N, 2, 3) holds each frame's two branch triplets, ``klo`` and ``khi`` their
    whole turns of least violation, ``state_violation`` (T, N, 2) that violation; ``start``
    and ``score`` (N, 2, 3) are frame 0's hypotheses and totals (``score`` is overwritten).
    """
    count, series = bases.shape[0], bases.shape[1]
    values = np.empty((count, series, 2, 3))
    values[0] = start
    pointer = np.zeros((count, series, 2), dtype=np.int8)
    cand = np.empty((2, 3))
    totals = np.empty((2, 3))
    new_score = np.empty((2, 3))
    new_values = np.empty((2, 3))
    for t in range(1, count):
        tol = eps_scale * t
        for n in range(series):
            for to in range(2):
                for origin in range(2):
                    distance = 0.0
                    for k in range(3):
                        value = bases[t, n, to, k]
                        target = values[t - 1, n, origin, k]
                        turns = np.rint((target - value) / period)
                        turns = min(max(turns, klo[t, n, to, k]), khi[t, n, to, k])
                        if turns != 0.0:
                            shifted = value + turns * high
                            if low != 0.0:
                                shifted += turns * low
                            value = shifted
                        cand[origin, k] = value
                        distance += abs(value - target)
                    totals[origin, 0] = score[n, origin, 0] + state_violation[t, n, to]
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
    branch = np.empty((count, series), dtype=np.bool_)
    tol = eps_scale * count
    for n in range(series):
        state = 0
        if _better(score[n, 1, 0], score[n, 1, 1], score[n, 1, 2],
                   score[n, 0, 0], score[n, 0, 1], score[n, 0, 2], tol):
            state = 1
        for t in range(count - 1, -1, -1):
            for k in range(3):
                out[t, n, k] = values[t, n, state, k]
            branch[t, n] = state == 1
            state = pointer[t, n, state]
    return out, branch
