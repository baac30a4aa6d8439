"""Compiled loop of the per-frame step over bones: each row's closest triplet.

:func:`closest_rows` is ``_equivalents.closest`` of (N, 3) triplets from (N, 3) references,
one row at a time through the compiled ``closest`` of one triplet that unroll's locked runs
use (:mod:`._unroll_loops`: the same operations as the NumPy kernel, in the same order, so
the same doubles). The filter's N bones then cost one call instead of NumPy's few dozen
array operations. Imported only by :func:`eulerfilter._compiled.filter_kernels`.
"""

from __future__ import annotations

import numba
import numpy as np

from ._unroll_loops import closest

_jit = numba.njit(cache=True, nogil=True)


@_jit
def closest_rows(angles, reference, proper, upper_sign, lower_sign, period, high, low, tol,
                 bound):
    """``_equivalents.closest`` of each row of ``angles`` (N, 3) from ``reference`` (N, 3)."""
    out = np.empty_like(angles)
    for n in range(angles.shape[0]):
        out[n] = closest(angles[n], reference[n], proper, upper_sign, lower_sign, period, high,
                         low, tol, bound)
    return out


@_jit
def quat_parts(quat, axes, proper, even, scalar_first, top, bottom):
    """Fill in the arguments of each quaternion row's three ``atan2``s (``_convert``'s).

    ``quat`` (N, 4) as given, ``axes`` the indices ``(i, j, k)`` of ``q_i, q_j, q_k`` (k the
    remaining axis of a proper sequence); fills ``top`` and ``bottom`` (N, 3) with the middle
    angle's, the intrinsic first one's and the third one's, as ``quat_rows_to_euler`` forms
    them. Returns False, at the first row it meets, where that kernel would do more than
    this (NaN, infinity, zero, a norm it rescales, lock to rounding): the caller then runs
    the NumPy path, which also raises its messages.
    """
    noise = (2.0 * np.finfo(np.float64).eps) ** 2
    shift = 1 if scalar_first else 0
    for n in range(quat.shape[0]):
        w = quat[n, 0] if scalar_first else quat[n, 3]
        qi = quat[n, axes[0] + shift]
        qj = quat[n, axes[1] + shift]
        qk = quat[n, axes[2] + shift]
        if proper:
            p_w, p_i, p_j = w, qi, qj
            p_k = qk if even else -qk
        elif even:
            p_w, p_i, p_j, p_k = w - qj, qi - qk, qj + w, qk + qi
        else:
            p_w, p_i, p_j, p_k = w - qj, qi + qk, qj + w, qi - qk
        outer = p_w * p_w + p_i * p_i
        inner = p_j * p_j + p_k * p_k
        norm2 = outer + inner
        if not (norm2 > 1e-140 and norm2 < 1e140):
            return False
        if inner <= outer * noise or outer <= inner * noise:
            return False
        ij = p_i * p_j
        wk = p_w * p_k
        wj = p_w * p_j
        ik = p_i * p_k
        top[n, 0] = np.sqrt(outer * inner) * 2.0
        bottom[n, 0] = outer - inner
        top[n, 1] = ij + wk
        bottom[n, 1] = wj - ik
        top[n, 2] = ij - wk
        bottom[n, 2] = wj + ik
    return True


@_jit
def step_rows(raw, proper, even, extrinsic, scale, previous, upper_sign, lower_sign, period,
              high, low, tol, bound):
    """Canonical triplets from the ``atan2``s ``raw`` (N, 3), and each one's closest step.

    ``raw`` holds per row the middle, intrinsic first and third angles (radians, as
    :func:`quat_parts` set them up); ``scale`` multiplies them into the filter's unit (1.0:
    radians, where no product is taken). Returns ``(angles, outputs)``, both (N, 3): the
    canonical triplets as ``quat_to_euler`` gives them and ``closest`` of each from its row
    of ``previous``.
    """
    count = raw.shape[0]
    angles = np.empty((count, 3))
    outputs = np.empty((count, 3))
    half_pi = 0.5 * np.pi
    for n in range(count):
        middle = raw[n, 0]
        first = raw[n, 1]
        third = raw[n, 2]
        if not proper:
            middle -= half_pi
            if even:
                third = 0.0 - third
        if extrinsic:
            first, third = third, first
        if scale != 1.0:
            first *= scale
            middle *= scale
            third *= scale
        angles[n, 0] = first
        angles[n, 1] = middle
        angles[n, 2] = third
        outputs[n] = closest(angles[n], previous[n], proper, upper_sign, lower_sign, period,
                             high, low, tol, bound)
    return angles, outputs
