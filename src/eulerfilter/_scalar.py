"""Scalar fast path: one rotation at a time in plain Python floats, bit-identical to the arrays.

For a single rotation the NumPy machinery (array creation, broadcasting, masks, blocks) costs
far more than the arithmetic. The kernels here redo the array kernels' arithmetic on Python
floats, operation for operation and in the same order, so each result is the same double as
the array path's (``tests/test_scalar.py`` checks this bit for bit). Two rules keep it so:

- every rounding step is mirrored exactly: ``(a + b) + c`` where NumPy sums three terms,
  ``((a + b) + c) + d`` for a norm of four, ``round`` (half to even) where NumPy rounds;
- transcendental functions come from NumPy's own ufuncs (``np.arctan2``, ``np.sin``,
  ``np.cos``), one call on a short array per kind, because NumPy's SIMD loops may round
  differently from the ``math`` module (here ``np.arctan2`` and ``math.atan2`` differ by an
  ulp on about 7% of inputs).

Validation is shared with the arrays in a simple way: the readers below accept only plain
input (Python floats and ints, tuples, lists, 1-D float arrays) and every kernel returns None
for anything it would have to reject (NaN, infinity, a zero quaternion, an angle beyond
``MAX_ANGLE``, a matrix that is not clearly a rotation). The public function then runs its
array path, which raises the usual error, word for word. Valid borderline cases take the
array path too: a matrix near the orthonormality tolerance, and a closest triplet beyond
``MAX_ANGLE``, which the array kernel moves back by whole turns (``fold_into_range``). The
exact reductions of the array kernels are mirrored: degrees lose pairs of whole turns by
``fmod(angle, 720)`` before conversion, and whole turns of a middle angle come off in the two
parts of 2*pi (``TURN_HIGH``, ``TURN_LOW``) before the lock test.

Conventions: see :mod:`eulerfilter` (``seq``, sequence-order angles, scalar-last quaternions).
"""

from __future__ import annotations

import math
import operator
import sys
from typing import Any

import numpy as np

from . import _checks
from ._seq import Sequence, parse_seq

_atan2 = np.arctan2
_sin = np.sin
_cos = np.cos
_array = np.array
_ndarray = np.ndarray
_FLOAT64 = np.dtype(np.float64)
_isfinite = math.isfinite
_fmod = math.fmod
_frexp = math.frexp
_ldexp = math.ldexp

#: The constants of the array kernels, computed the same way (``test_scalar`` compares them).
TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
TURN_HIGH = math.floor(2.0 * math.pi * 2**24) / 2**24
TURN_LOW = (2.0 * math.pi - TURN_HIGH) + 2.4492935982947064e-16
RAD_TO_DEG = 180.0 / math.pi  # np.rad2deg multiplies by this constant, as math.degrees does
DEG_TO_RAD = math.pi / 180.0
#: Lock to rounding in the quaternion kernel: (2 eps)**2.
LOCK_NOISE = (2.0 * sys.float_info.epsilon) ** 2
#: Slack of the continuum test: 8 eps.
SLACK = 8 * sys.float_info.epsilon
#: Ties within this many ulps (``_equivalents.TIE_ULPS``, ``EPS``).
TIE_ULPS = 32
EPS = sys.float_info.epsilon
#: Below and above these squared norms the array kernel rescales the quaternion first.
TINY, HUGE = 1e-140, 1e140
#: Quotients (turns to the target) below this round to no turn, ties or not.
NO_TURN = 0.49
#: An L1 distance below this many turns rules the second branch out (it is then at least a
#: turn minus twice the distance away, far beyond any tie band).
FIRST_BRANCH_SURE = 0.24
#: Largest integer every reader converts to float exactly.
_EXACT_INT = 2**53


# --------------------------------------------------------------------------- readers


def _number(value: object) -> float | None:
    """Return ``value`` as a Python float when it is a plain real number, else None."""
    if isinstance(value, float):
        return float(value)
    if type(value) is int and -_EXACT_INT <= value <= _EXACT_INT:
        return float(value)
    return None


def read_vector(value: Any, length: int) -> list[float] | None:
    """``value`` as ``length`` Python floats when it is one plain vector, else None.

    Plain means a tuple or list of Python floats and ints (no bools, no NumPy scalars other
    than ``np.float64``), or a 1-D ``np.ndarray`` of float64 or float32 of that length.
    Anything else (batches, other dtypes, objects) is left to the array path.
    """
    kind = type(value)
    if kind is _ndarray:
        if value.shape != (length,) or value.dtype.kind != "f" or value.dtype.itemsize > 8:
            return None
        return value.tolist()
    if kind is not list and kind is not tuple or len(value) != length:
        return None
    out = []
    for item in value:
        if type(item) is float:
            out.append(item)
            continue
        number = _number(item)
        if number is None:
            return None
        out.append(number)
    return out


def read_matrix(value: Any) -> list[float] | None:
    """Return a 3x3 matrix (nested tuples/lists or a (3, 3) float array) as 9 floats."""
    kind = type(value)
    if kind is _ndarray:
        if value.shape != (3, 3) or value.dtype.kind != "f" or value.dtype.itemsize > 8:
            return None
        return value.ravel().tolist()
    if kind is not list and kind is not tuple or len(value) != 3:
        return None
    out = []
    for row in value:
        if type(row) is _ndarray:  # rows that are arrays: leave to NumPy's conversion rules
            return None
        floats = read_vector(row, 3)
        if floats is None:
            return None
        out.extend(floats)
    return out


def finite_angles(values: list[float]) -> bool:
    """Tell whether every angle is finite and within ``MAX_ANGLE`` (check_angles' rule)."""
    limit = _checks.MAX_ANGLE
    for v in values:
        if not -limit <= v <= limit:  # also False for NaN
            return False
    return True


# --------------------------------------------------------------------------- kernels


def scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three float arrays of 3 for :func:`quat_to_angles`'s ``np.arctan2``, owned by one caller.

    Filling them item by item costs less than building arrays from tuples on every call. A
    caller that keeps one (an :class:`~eulerfilter.EulerFilter`) must not share it between
    threads; the module-level fronts pass none.
    """
    return np.empty(3), np.empty(3), np.empty(3)


def quat_to_angles(x: float, y: float, z: float, w: float, seq: Sequence, buffers=None):
    """Canonical radian angles of one scalar-last quaternion; None for NaN/inf or zero.

    Mirrors ``_convert.quat_rows_to_euler`` (and ``canonical_at_lock``) step by step.
    ``buffers``: a :func:`scratch` of the caller's for the three ``atan2``s (same values).
    """
    comps = (x, y, z, w)
    i, j, k = seq.axes
    if seq.proper:
        p_w, p_i, p_j = w, comps[i], comps[j]
        p_k = comps[3 - i - j] if seq.parity == 1 else -comps[3 - i - j]
    else:
        qi, qj, qk = comps[i], comps[j], comps[k]
        if seq.parity == 1:
            p_w, p_i, p_j, p_k = w - qj, qi - qk, qj + w, qk + qi
        else:
            p_w, p_i, p_j, p_k = w - qj, qi + qk, qj + w, qi - qk
    outer = p_w * p_w + p_i * p_i
    inner = p_j * p_j + p_k * p_k
    norm2 = outer + inner
    if not TINY < norm2 < HUGE:
        if not all(map(_isfinite, comps)) or not any(comps):
            return None  # the array path raises its message
        # _convert.rescaled: by the power of two that puts the largest component in
        # [0.5, 1) (exact, as np.frexp / np.ldexp are).
        shift = -_frexp(max(abs(x), abs(y), abs(z), abs(w)))[1]
        return quat_to_angles(_ldexp(x, shift), _ldexp(y, shift), _ldexp(z, shift),
                              _ldexp(w, shift), seq, buffers)

    ij, wk = p_i * p_j, p_w * p_k
    wj, ik = p_w * p_j, p_i * p_k
    if buffers is None:
        middle, first, third = _atan2(
            (math.sqrt(outer * inner) * 2.0, ij + wk, ij - wk), (outer - inner, wj - ik, wj + ik)
        ).tolist()
    else:
        top, bottom, out = buffers
        top[0], top[1], top[2] = math.sqrt(outer * inner) * 2.0, ij + wk, ij - wk
        bottom[0], bottom[1], bottom[2] = outer - inner, wj - ik, wj + ik
        middle, first, third = _atan2(top, bottom, out=out).tolist()
    if inner <= outer * LOCK_NOISE:
        twice = _atan2(2.0 * p_w * p_i, p_w * p_w - p_i * p_i).item()
        first, third = (0.0, twice) if seq.extrinsic else (twice, 0.0)
    elif outer <= inner * LOCK_NOISE:
        twice = _atan2(2.0 * p_j * p_k, p_j * p_j - p_k * p_k).item()
        first, third = (0.0, -twice) if seq.extrinsic else (twice, 0.0)
    if not seq.proper:
        middle -= HALF_PI
        if seq.parity == 1:  # c = -c' (0.0 - c', so that a zero stays +0.0)
            third = 0.0 - third
    # ``first`` and ``third`` are intrinsic; an extrinsic triplet is the reversed one.
    return (third, middle, first) if seq.extrinsic else (first, middle, third)


def euler_to_quat4(a: float, b: float, c: float, seq: Sequence, degrees: bool):
    """Scalar-last unit quaternion of one triplet; mirrors ``_convert.euler_to_quat``."""
    if degrees:  # pairs of whole turns off first, exactly (conversions._to_radians)
        a, b, c = (_fmod(a, 720.0) * DEG_TO_RAD, _fmod(b, 720.0) * DEG_TO_RAD,
                   _fmod(c, 720.0) * DEG_TO_RAD)
    if seq.extrinsic:
        a, c = c, a
    halves = (0.5 * a, 0.5 * b, 0.5 * c)
    sines = _sin(halves).tolist()
    cosines = _cos(halves).tolist()
    axes = seq.axes
    factors = []
    for n in range(3):
        q = [0.0, 0.0, 0.0, cosines[n]]
        q[axes[n]] = sines[n]
        factors.append(q)
    return _multiply(_multiply(factors[0], factors[1]), factors[2])


def _multiply(p, q):
    """Hamilton product of scalar-last quaternions (``_convert.quat_multiply``'s order)."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
        pw * qw - px * qx - py * qy - pz * qz,
    )


def matrix_to_quat4(m: list[float]):
    """Return the unit quaternion of a row-major 3x3 rotation; None unless clearly one.

    The checks decide as ``_checks.check_matrix`` does, with a margin: a matrix within 10% of
    the orthonormality tolerance (or with a determinant below 0.5) returns None and takes
    the array path, so the two paths never disagree on what is valid. The quaternion mirrors
    ``_convert.matrix_to_quat``.
    """
    if not all(map(_isfinite, m)):
        return None
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    det = m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20) + m02 * (
        m10 * m21 - m11 * m20
    )
    if not det > 0.5:
        return None
    limit = 0.9 * _checks.ORTHONORMAL_TOL
    # R.T @ R - I, entry by entry (symmetric: six entries).
    gram = (
        m00 * m00 + m10 * m10 + m20 * m20 - 1.0,
        m01 * m01 + m11 * m11 + m21 * m21 - 1.0,
        m02 * m02 + m12 * m12 + m22 * m22 - 1.0,
        m00 * m01 + m10 * m11 + m20 * m21,
        m00 * m02 + m10 * m12 + m20 * m22,
        m01 * m02 + m11 * m12 + m21 * m22,
    )
    if max(map(abs, gram)) > limit:
        return None
    trace = m00 + m11 + m22
    squares = (2 * m00 - trace, 2 * m11 - trace, 2 * m22 - trace, trace)
    choice = 0
    for n in (1, 2, 3):
        if squares[n] > squares[choice]:  # np.argmax: the first maximum
            choice = n
    wx, wy, wz = m21 - m12, m02 - m20, m10 - m01
    xy, xz, yz = m10 + m01, m02 + m20, m21 + m12
    if choice == 0:
        q = (1 + squares[0], xy, xz, wx)
    elif choice == 1:
        q = (xy, 1 + squares[1], yz, wy)
    elif choice == 2:
        q = (xz, yz, 1 + squares[2], wz)
    else:
        q = (wx, wy, wz, 1 + squares[3])
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm


def _shift(angle: float, target: float, period: float, high: float, low: float) -> float:
    """``_equivalents.shift_nearest`` for one angle (``apply_turns`` of ``nearest_turns``).

    Within 0.49 turns of the target no turn is taken, whatever the tie band (at most 1e-7
    turns for angles up to ``MAX_ANGLE``): the angle itself, without the rest of the test.
    """
    if -NO_TURN < (target - angle) / period < NO_TURN:
        return angle
    return _apply(angle, _turns(angle, target, period), high, low)


def _turns(angle: float, target: float, period: float) -> int:
    """``_equivalents.nearest_turns`` for one angle: at a half turn, the fewer turns."""
    quotient = (target - angle) / period
    toward = math.trunc(quotient)
    band = TIE_ULPS * EPS * (max(abs(target), abs(angle)) + period) / period
    if abs(abs(quotient - toward) - 0.5) <= band:
        return toward
    return round(quotient)


def _apply(angle: float, turns: int, high: float, low: float) -> float:
    """``_equivalents.apply_turns`` for one angle: ``angle`` itself when no turn."""
    if not turns:
        return angle
    shifted = angle + turns * high
    if low:
        shifted += turns * low
    return shifted


def lock_side(b: float, seq: Sequence, period: float, high: float, low: float, tol: float):
    """``_equivalents.lock_sign_and_mask`` for one middle angle: None off lock, else ``s``.

    The whole turns come off in two parts (exact, as ``lock_distances`` does them), so huge
    radian middles are judged as small ones.
    """
    turns = round(b / period)
    wrapped = b - turns * high
    if low:
        wrapped -= turns * low
    if seq.proper:
        lower = abs(wrapped)
        upper = 0.5 * period - lower
    else:
        quarter = 0.25 * period
        upper = abs(wrapped - quarter)
        lower = abs(wrapped + quarter)
    if upper <= tol:
        return seq.lock_sign(True)
    if lower <= tol:
        return seq.lock_sign(False)
    return None


def units(degrees: bool, lock_tol: float) -> tuple[float, float, float, float]:
    """``(period, high, low, tol)``: ``_equivalents.working_units`` and ``turn_parts``."""
    if degrees:
        return 360.0, 360.0, 0.0, lock_tol * RAD_TO_DEG
    return TWO_PI, TURN_HIGH, TURN_LOW, lock_tol


def closest_angles(a: float, b: float, c: float, ra: float, rb: float, rc: float,
                   seq: Sequence, degrees: bool, lock_tol: float):
    """``_equivalents.closest`` for one triplet, bit for bit; None if the result needs folding.

    None where a result lies beyond ``MAX_ANGLE`` (``fold_into_range`` would move it): the
    caller then takes the array path, which folds it.
    """
    period, high, low, tol = units(degrees, lock_tol)
    half = 0.5 * period
    # Whole turns first, then the other branch from the reduced triplet (as the kernel).
    f0 = _shift(a, ra, period, high, low)
    f1 = _shift(b, rb, period, high, low)
    f2 = _shift(c, rc, period, high, low)
    sign = lock_side(b, seq, period, high, low, tol)  # judged on the given middle angle
    if sign is not None:
        # _equivalents.continuum_point on the given branch's shifted outer angles.
        u = f0 - ra
        v = sign * (f2 - rc)
        total = u + v
        slack = SLACK * (abs(ra) + abs(rc) + period)
        if not (abs(u) + abs(v) <= abs(total) + slack and abs(total) <= half + slack):
            residual = total - period * round(total / period)
            half_residual = 0.5 * residual
            if half_residual == 0:
                f0, f2 = ra, rc
            else:
                f0, f2 = ra + half_residual, rc + sign * half_residual
        result = (f0, f1, f2)
    elif abs(f0 - ra) + abs(f1 - rb) + abs(f2 - rc) < FIRST_BRANCH_SURE * period:
        # Near the reference (a stream's usual case): the outer angles of the second branch
        # are each at least half a turn minus this distance away, so it cannot be nearer.
        result = (f0, f1, f2)
    else:
        s0 = _shift(f0 + half, ra, period, high, low)
        s1 = _shift(-f1 if seq.proper else half - f1, rb, period, high, low)
        s2 = _shift(f2 + half, rc, period, high, low)
        scale = max(abs(a), abs(b), abs(c), abs(ra), abs(rb), abs(rc))
        if abs(s0 - ra) + abs(s1 - rb) + abs(s2 - rc) < abs(f0 - ra) + abs(f1 - rb) + abs(
            f2 - rc
        ) - TIE_ULPS * EPS * (scale + period):
            # _equivalents.branch_with_turns: all the turns off the input first, then the
            # branch of the reduced triplet (one rounding at the result's size, not three).
            k0 = _turns(a, ra, period) + _turns(f0 + half, ra, period)
            k1 = _turns(b, rb, period) - _turns(-f1 if seq.proper else half - f1, rb, period)
            k2 = _turns(c, rc, period) + _turns(f2 + half, rc, period)
            r1 = _apply(b, k1, high, low)
            result = (_apply(a, k0, high, low) + half, -r1 if seq.proper else half - r1,
                      _apply(c, k2, high, low) + half)
        else:
            result = (f0, f1, f2)
    limit = _checks.MAX_ANGLE
    if -limit <= result[0] <= limit and -limit <= result[1] <= limit and (
        -limit <= result[2] <= limit
    ):
        return result
    return None


def jump_candidate(x, prev_x, degrees: bool, threshold: float) -> bool:
    """Whether ``_jumps.real_jump_angles`` would build quaternions for this step.

    Its cheap pre-test, mirrored: the summed wrapped angle steps exceed ``threshold``.
    """
    period = 360.0 if degrees else TWO_PI
    total = 0.0
    for n in range(3):
        step = x[n] - prev_x[n]
        step -= period * round(step / period)
        total += abs(step)
    return total > threshold


# --------------------------------------------------------------------------- fronts


def _flag(value: object, name: str) -> bool:
    """``_checks.check_flag``, with the usual ``True`` / ``False`` let through at once."""
    if value is False or value is True:
        return value
    return _checks.check_flag(value, name)


def _lock_tol(value: object) -> float:
    """``_checks.check_lock_tol``, with a plain float in range let through at once."""
    if type(value) is float and 0.0 <= value <= 1e-3:  # NaN fails, and gets the message
        return value
    return _checks.check_lock_tol(value)


def quat_to_euler(quat, seq, reference, degrees, scalar_first, lock_tol):
    """``conversions.quat_to_euler`` for one plain quaternion, or None for the array path."""
    q = read_vector(quat, 4)
    if q is None:
        return None
    seq_info = parse_seq(seq)
    degrees = _flag(degrees, "degrees")
    scalar_first = _flag(scalar_first, "scalar_first")
    lock_tol = _lock_tol(lock_tol)
    if scalar_first:
        angles = quat_to_angles(q[1], q[2], q[3], q[0], seq_info)
    else:
        angles = quat_to_angles(q[0], q[1], q[2], q[3], seq_info)
    return _finish(angles, seq_info, reference, degrees, lock_tol)


def matrix_to_euler(matrix, seq, reference, degrees, lock_tol):
    """``conversions.matrix_to_euler`` for one plain matrix, or None for the array path."""
    m = read_matrix(matrix)
    if m is None:
        return None
    seq_info = parse_seq(seq)
    degrees = _flag(degrees, "degrees")
    lock_tol = _lock_tol(lock_tol)
    q = matrix_to_quat4(m)
    if q is None:
        return None
    return _finish(quat_to_angles(*q, seq_info), seq_info, reference, degrees, lock_tol)


def _finish(angles, seq_info, reference, degrees, lock_tol):
    """Convert the unit and apply the optional reference, as ``conversions._finish``."""
    if angles is None:
        return None
    a, b, c = angles
    if degrees:
        a, b, c = a * RAD_TO_DEG, b * RAD_TO_DEG, c * RAD_TO_DEG
    if reference is None:
        return _array((a, b, c))
    ref = read_vector(reference, 3)
    if ref is None or not finite_angles(ref):
        return None
    result = closest_angles(a, b, c, ref[0], ref[1], ref[2], seq_info, degrees, lock_tol)
    return None if result is None else _array(result)


def closest_euler(angles, seq, reference, degrees, lock_tol):
    """``closest.closest_euler`` for one plain triplet and reference, or None."""
    x = read_vector(angles, 3)
    if x is None:
        return None
    seq_info = parse_seq(seq)
    degrees = _flag(degrees, "degrees")
    lock_tol = _lock_tol(lock_tol)
    ref = read_vector(reference, 3)
    if ref is None or not finite_angles(x) or not finite_angles(ref):
        return None
    result = closest_angles(x[0], x[1], x[2], ref[0], ref[1], ref[2], seq_info, degrees,
                            lock_tol)
    return None if result is None else _array(result)


def euler_to_quat(angles, seq, degrees, scalar_first):
    """``conversions.euler_to_quat`` for one plain triplet, or None for the array path."""
    x = read_vector(angles, 3)
    if x is None:
        return None
    seq_info = parse_seq(seq)
    degrees = _flag(degrees, "degrees")
    scalar_first = _flag(scalar_first, "scalar_first")
    if not finite_angles(x):
        return None
    qx, qy, qz, qw = euler_to_quat4(x[0], x[1], x[2], seq_info, degrees)
    return _array((qw, qx, qy, qz) if scalar_first else (qx, qy, qz, qw))


# --------------------------------------------------------------------------- the filter's step


def step_plan(seq: Sequence, degrees: bool, lock_tol: float, scalar_first: bool) -> tuple:
    """Return the constants of :func:`quat_stepper` and :func:`near_step`, once per filter.

    ``(i, j, k, proper, even, extrinsic, scalar_first, scale, period, high, low, tol, half,
    quarter, sure)``: the sequence's axes and flags, the radians-to-unit factor (None for
    radians), :func:`units`, half and a quarter turn, and the first-branch-sure distance.
    """
    period, high, low, tol = units(degrees, lock_tol)
    i, j, k = seq.axes
    return (i, j, k if not seq.proper else 3 - i - j, seq.proper, seq.parity == 1,
            seq.extrinsic, scalar_first, RAD_TO_DEG if degrees else None, period, high, low,
            tol, 0.5 * period, 0.25 * period, FIRST_BRANCH_SURE * period)


def near_step(a: float, b: float, c: float, ra: float, rb: float, rc: float, plan: tuple):
    """``closest_angles`` of ``(a, b, c)`` from ``(ra, rb, rc)`` in its common case, or None.

    The common case of a stream: the middle angle off lock and the first branch sure (the
    L1 distance of the triplet moved by whole turns below ``FIRST_BRANCH_SURE`` turns), the
    result within ``MAX_ANGLE``. There ``closest_angles`` returns the shifted triplet, which
    this returns too, from the same operations; anywhere else None (the caller then runs
    ``closest_angles`` or the array kernel).
    """
    proper, period, high, low, tol, half, quarter, sure = (
        plan[3], plan[8], plan[9], plan[10], plan[11], plan[12], plan[13], plan[14])
    # lock_side(b) is None: off lock.
    turns = round(b / period)
    wrapped = b - turns * high
    if low:
        wrapped -= turns * low
    if proper:
        lower = abs(wrapped)
        upper = half - lower
    else:
        upper = abs(wrapped - quarter)
        lower = abs(wrapped + quarter)
    if upper <= tol or lower <= tol:
        return None
    # _shift of each angle.
    if -NO_TURN < (ra - a) / period < NO_TURN:
        f0 = a
    else:
        f0 = _apply(a, _turns(a, ra, period), high, low)
    if -NO_TURN < (rb - b) / period < NO_TURN:
        f1 = b
    else:
        f1 = _apply(b, _turns(b, rb, period), high, low)
    if -NO_TURN < (rc - c) / period < NO_TURN:
        f2 = c
    else:
        f2 = _apply(c, _turns(c, rc, period), high, low)
    if not abs(f0 - ra) + abs(f1 - rb) + abs(f2 - rc) < sure:
        return None
    limit = _checks.MAX_ANGLE
    if -limit <= f0 <= limit and -limit <= f1 <= limit and -limit <= f2 <= limit:
        return f0, f1, f2
    return None


def quat_stepper(plan: tuple, top: np.ndarray, bottom: np.ndarray):
    """Return ``step(quat, previous)``: one filter step of a plain quaternion, or None.

    The filter's common call, with the constants of ``plan`` (:func:`step_plan`) bound once.
    ``quat`` is a 1-D float64 array of 4 or a tuple or list of four Python floats;
    ``previous`` the last output (three floats). ``step`` returns ``(angles, output,
    array)``: the canonical triplet in the filter's unit (:func:`quat_to_angles`, scaled as
    the filter's general path scales it), :func:`near_step` of it from ``previous``, and that
    output as a new array; it returns None for anything else (other input types, NaN,
    infinity, a zero quaternion, a norm the kernel rescales, a quaternion at lock to
    rounding, no common case of ``near_step``), and the caller then runs its general path,
    which raises the usual errors. ``top`` and ``bottom`` are the caller's :func:`scratch`
    arrays; the function is the caller's own.
    """
    i, j, k, proper, even, extrinsic, scalar_first, scale = plan[:8]
    period, high, low, tol, half, quarter, sure = plan[8:]
    limit = _checks.MAX_ANGLE
    atan2, ndarray, float64, sqrt = _atan2, _ndarray, _FLOAT64, math.sqrt
    top_view: Any = top.data  # memoryviews: cheaper item writes than the arrays'
    bottom_view: Any = bottom.data

    # The components (q_i, q_j, q_k, w) in the order given: k is the third axis of a
    # Tait-Bryan sequence, the remaining one of a proper sequence.
    first = 1 if scalar_first else 0
    pick = operator.itemgetter(i + first, j + first, k + first, 0 if scalar_first else 3)

    def step(quat: Any, previous):
        kind = type(quat)
        if kind is ndarray:
            if quat.shape != (4,) or quat.dtype is not float64:
                return None
            qi, qj, qk, w = pick(quat.tolist())
        elif kind is tuple or kind is list:
            if len(quat) != 4:
                return None
            qi, qj, qk, w = pick(quat)
            if type(qi) is not float or type(qj) is not float or type(qk) is not float or (
                    type(w) is not float):
                return None
        else:
            return None
        # quat_to_angles, step by step (see there).
        if proper:
            p_w, p_i, p_j = w, qi, qj
            p_k = qk if even else -qk
        elif even:
            p_w, p_i, p_j, p_k = w - qj, qi - qk, qj + w, qk + qi
        else:
            p_w, p_i, p_j, p_k = w - qj, qi + qk, qj + w, qi - qk
        outer = p_w * p_w + p_i * p_i
        inner = p_j * p_j + p_k * p_k
        if not TINY < outer + inner < HUGE:
            return None  # NaN, infinity, zero, or a norm it rescales: the general path
        if inner <= outer * LOCK_NOISE or outer <= inner * LOCK_NOISE:
            return None
        ij, wk = p_i * p_j, p_w * p_k
        wj, ik = p_w * p_j, p_i * p_k
        top_view[0], top_view[1], top_view[2] = sqrt(outer * inner) * 2.0, ij + wk, ij - wk
        bottom_view[0], bottom_view[1], bottom_view[2] = outer - inner, wj - ik, wj + ik
        out = atan2(top, bottom)  # a new array: it becomes the output
        b, a, c = out.tolist()
        if not proper:
            b -= HALF_PI
            if even:
                c = 0.0 - c
        if extrinsic:
            a, c = c, a
        if scale is not None:
            a, b, c = a * scale, b * scale, c * scale
        # near_step(a, b, c, *previous), inline (see there).
        ra, rb, rc = previous
        # lock_side(b) is None; a canonical middle angle is within half a turn, where its
        # round(b / period) is 0 and the wrapped angle is b.
        if not -half < b < half:
            return None
        if proper:
            lower = abs(b)
            upper = half - lower
        else:
            upper = abs(b - quarter)
            lower = abs(b + quarter)
        if upper <= tol or lower <= tol:
            return None
        # _shift of each angle. Within NO_TURN of a whole number n of turns, _turns is n
        # (its tie band, at most 1e-7 turns, is far from there); nearer a half turn,
        # the general path decides.
        quotient = (ra - a) / period
        if -NO_TURN < quotient < NO_TURN:
            f0 = a
        else:
            turns = round(quotient)
            if not -NO_TURN < quotient - turns < NO_TURN:
                return None
            f0 = a + turns * high
            if low:
                f0 += turns * low
        quotient = (rb - b) / period
        if -NO_TURN < quotient < NO_TURN:
            f1 = b
        else:
            turns = round(quotient)
            if not -NO_TURN < quotient - turns < NO_TURN:
                return None
            f1 = b + turns * high
            if low:
                f1 += turns * low
        quotient = (rc - c) / period
        if -NO_TURN < quotient < NO_TURN:
            f2 = c
        else:
            turns = round(quotient)
            if not -NO_TURN < quotient - turns < NO_TURN:
                return None
            f2 = c + turns * high
            if low:
                f2 += turns * low
        if not abs(f0 - ra) + abs(f1 - rb) + abs(f2 - rc) < sure:
            return None
        if not (-limit <= f0 <= limit and -limit <= f1 <= limit and -limit <= f2 <= limit):
            return None
        view: Any = out.data
        view[0], view[1], view[2] = f0, f1, f2
        return (a, b, c), (f0, f1, f2), out

    return step
