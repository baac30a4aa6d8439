"""Equivalent-triplet kernels: branches, whole turns and the gimbal-lock continuum.

Private; :func:`eulerfilter.closest.closest_euler` is their public front, and the unroll
kernels build on them. Everything here works in the caller's unit (radians or degrees): a
``period`` is one turn in that unit and a ``tol`` is a lock tolerance in that unit, so values
needing no change are never converted and come back bit-identical. Nothing is validated.
"""

from __future__ import annotations

import numpy as np

from ._checks import MAX_ANGLE
from ._seq import Sequence


def period_of(degrees: bool) -> float:
    """One full turn in the working unit."""
    return 360.0 if degrees else 2.0 * np.pi


def working_units(degrees: bool, lock_tol: float) -> tuple[float, float]:
    """``(period, tol)`` in the working unit, from ``degrees`` and a ``lock_tol`` in radians."""
    return period_of(degrees), (float(np.rad2deg(lock_tol)) if degrees else lock_tol)


#: 2*pi as a sum of two doubles (Cody-Waite): the high part has 27 significant bits, so
#: ``k * TURN_HIGH`` is exact for ``|k| < 2**26`` and whole turns of huge angles come off
#: without the ~1e-16-per-turn error of the rounded 2*pi.
TURN_HIGH = float(np.floor(2.0 * np.pi * 2**24) / 2**24)
TURN_LOW = (2.0 * np.pi - TURN_HIGH) + 2.4492935982947064e-16  # + (2*pi - float(2*pi))


def turn_parts(period: float) -> tuple[float, float]:
    """Split a period into ``(high, low)`` with ``k * high`` exact (360 is exact already)."""
    return (period, 0.0) if period == 360.0 else (TURN_HIGH, TURN_LOW)


#: Ties are decided within this many ulps of the magnitudes involved (plus a turn): inputs
#: such as ``1.5 * np.pi`` are not exact multiples of pi, so a tie in exact arithmetic is a
#: near-tie of a few ulps in doubles, and its side must not depend on how it rounded.
TIE_ULPS = 32
EPS = float(np.finfo(float).eps)


def tie_band(scale: float | np.ndarray, period: float) -> float | np.ndarray:
    """Width within which two L1 distances (or a half turn) count as a tie."""
    return TIE_ULPS * EPS * (scale + period)


def nearest_turns(angle: np.ndarray, target: np.ndarray, period: float) -> np.ndarray:
    """Whole turns that move ``angle`` nearest ``target``; at a half turn, the fewer turns.

    A value half a turn from the target (within :func:`tie_band`) has two nearest shifts; it
    takes the one that moves it least (toward zero turns), whatever the rounding, so a
    value exactly half a turn away stays and a second pass keeps what the first chose.
    """
    quotient = (target - angle) / period
    toward = np.trunc(quotient)
    band = tie_band(np.maximum(np.abs(target), np.abs(angle)), period) / period
    tie = np.abs(np.abs(quotient - toward) - 0.5) <= band
    return np.where(tie, toward, np.round(quotient))


def shift_nearest(angle: np.ndarray, target: np.ndarray, period: float) -> np.ndarray:
    """Move ``angle`` by whole periods to the value nearest ``target`` (exact, no search).

    Values that need no shift are returned as they are (also ``-0.0``); at a half turn the
    value moves least (:func:`nearest_turns`), so a value half a turn from the target stays.
    """
    return apply_turns(angle, nearest_turns(angle, target, period), period)


def other_branch(angles: np.ndarray, seq: Sequence, half: float) -> np.ndarray:
    """Return the second-branch triplet of the same rotation (the middle angle reflected)."""
    a, b, c = np.moveaxis(angles, -1, 0)
    middle = -b if seq.proper else half - b
    return np.stack([a + half, middle, c + half], axis=-1)


def lock_distances(
    middle: np.ndarray, proper: bool, period: float, out: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Distances of middle angles from the upper and the lower gimbal lock, modulo a turn.

    Upper lock: ``+pi/2`` (Tait-Bryan) or ``pi`` (proper Euler, ``proper=True``); lower:
    ``-pi/2`` or ``0``. ``out``, if given, is a ``(2,) + middle.shape`` buffer for them.
    """
    if out is None:
        out = np.empty((2,) + np.shape(middle))
    upper, lower = out[0, ...], out[1, ...]  # views, also for a single angle
    # Wrap to [-half, half] with round (not mod): exact for small angles, so b = +tol and
    # b = -tol are the same distance from the lock at 0. The turns come off in two parts
    # (see TURN_HIGH), so huge radian middles are reduced exactly too.
    turns = np.rint(np.divide(middle, period))
    high, low = turn_parts(period)
    wrapped = np.multiply(turns, high, out=lower)
    np.subtract(middle, wrapped, out=wrapped)
    if low:
        turns *= low
        wrapped -= turns
    if proper:
        np.abs(wrapped, out=lower)
        np.subtract(0.5 * period, lower, out=upper)
    else:
        np.subtract(wrapped, 0.25 * period, out=upper)
        np.abs(upper, out=upper)
        wrapped += 0.25 * period
        np.abs(wrapped, out=lower)
    return upper, lower


def lock_sign_and_mask(
    middle: np.ndarray, seq: Sequence, period: float, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Which middle angles are within ``tol`` of gimbal lock, and the sign ``s`` there.

    Returns
    -------
    locked : ndarray of bool
        Middle angle within ``tol`` (working unit) of a lock value, modulo a full turn.
    sign : ndarray of int
        ``s`` such that only ``a + s*c`` is fixed at that lock (meaningful where locked).
    """
    upper, lower = lock_distances(middle, seq.proper, period)
    is_upper = upper <= tol
    locked = is_upper | (lower <= tol)
    sign = np.where(is_upper, seq.lock_sign(True), seq.lock_sign(False))
    return locked, sign


def continuum_keeps(
    outer_first: np.ndarray,
    outer_third: np.ndarray,
    ref_first: np.ndarray,
    ref_third: np.ndarray,
    sign: np.ndarray | float,
    period: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Whether given outer angles already lie on the optimal segment of a lock continuum.

    Returns the mask and ``u + v``, the change of ``first + sign*third`` from the reference.
    On the optimal segment both angles move the same way (``|u| + |v| == |u + v|``) and the
    sum needs no wrap; a few ulps of slack keep already-split values where they are, and at
    a sum of half a turn (both ends optimal; ``1.75 * pi/4 + 2.25 * pi/4`` may round above
    pi) keep given values on either end, so a second pass keeps what the first chose.
    """
    u = outer_first - ref_first
    v = sign * (outer_third - ref_third)
    total = u + v
    slack = 8 * np.finfo(float).eps * (np.abs(ref_first) + np.abs(ref_third) + period)
    keep = (np.abs(u) + np.abs(v) <= np.abs(total) + slack) & (
        np.abs(total) <= 0.5 * period + slack)
    return keep, total


def continuum_point(
    outer_first: np.ndarray,
    outer_third: np.ndarray,
    ref_first: np.ndarray,
    ref_third: np.ndarray,
    sign: np.ndarray,
    period: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Closest point to the reference on a gimbal-lock continuum.

    At lock only ``first + sign*third`` (mod a period) is fixed. The L1 optimum is a segment;
    if the given outer angles (already shifted next to the reference) lie on it they are kept,
    otherwise the residual is split evenly between the two angles (the L2 optimum, continuous
    in the reference).
    """
    keep, total = continuum_keeps(outer_first, outer_third, ref_first, ref_third, sign, period)
    residual = total - period * np.round(total / period)
    half_residual = 0.5 * residual
    split_first = np.where(half_residual == 0, ref_first, ref_first + half_residual)
    split_third = np.where(half_residual == 0, ref_third, ref_third + sign * half_residual)
    return np.where(keep, outer_first, split_first), np.where(keep, outer_third, split_third)


def nearest_branch(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, period: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Off-lock optimum: which branch, and how many whole turns per angle.

    The one place where the closest triplet's branch and turns are decided (ties within
    :func:`tie_band`: the first branch; a half turn: the fewer turns, :func:`nearest_turns`),
    for :func:`closest` and for the frames of unroll that start from a given output.

    Returns
    -------
    use_second : ndarray of bool, shape (...)
        True where the second branch is strictly closer.
    turns : ndarray, shape (..., 3)
        Whole turns to add to the chosen branch of ``angles`` (for the second branch, of
        ``other_branch(angles)``), per angle: what :func:`branch_with_turns` takes.
    first, second : ndarray, shape (..., 3)
        The candidates of both branches, already shifted next to the reference.
    """
    first_turns = nearest_turns(angles, reference, period)
    first = apply_turns(angles, first_turns, period)
    second = other_branch(first, seq, 0.5 * period)
    second_turns = nearest_turns(second, reference, period)
    second = apply_turns(second, second_turns, period)
    # Strictly closer beyond rounding: a tie within tie_band stays on the given branch.
    scale = np.maximum(np.abs(angles), np.abs(reference)).max(axis=-1)
    use_second = np.abs(second - reference).sum(axis=-1) < (
        np.abs(first - reference).sum(axis=-1) - tie_band(scale, period))
    # other_branch(first) is other_branch(angles) moved by the first turns, the middle negated.
    first_turns[..., 1] = np.negative(first_turns[..., 1])
    second_turns += first_turns
    first_turns[..., 1] = np.negative(first_turns[..., 1])
    turns = np.where(use_second[..., None], second_turns, first_turns)
    return use_second, turns, first, second


def apply_turns(angles: np.ndarray, turns: np.ndarray, period: float) -> np.ndarray:
    """``angles + turns * period``, leaving the values with no turn bit-identical.

    The big exact part of the shift comes off first, so the result is accurate to its own
    rounding even for angles of 1e8 rad.
    """
    high, low = turn_parts(period)
    shifted = angles + turns * high
    if low:
        shifted += turns * low
    return np.where(turns == 0, angles, shifted)


def fold_into_range(values: np.ndarray, period: float) -> np.ndarray:
    """Move values beyond ``+-MAX_ANGLE`` by whole turns toward 0, into ``(B - period, B]``.

    Values within the bound (all of them, but for curves that wind past it) are returned as
    they are, so the library never returns an angle that it refuses as input.
    """
    if values.size == 0 or max(values.max(), -values.min()) <= MAX_ANGLE:
        return values
    magnitude = np.abs(values)
    turns = np.where(magnitude > MAX_ANGLE, np.ceil((magnitude - MAX_ANGLE) / period), 0.0)
    folded = apply_turns(values, -np.sign(values) * turns, period)
    # A rounded quotient may leave one turn too few.
    still = np.abs(folded) > MAX_ANGLE
    if still.any():
        folded = apply_turns(folded, np.where(still, -np.sign(folded), 0.0), period)
    return folded


def branch_with_turns(
    angles: np.ndarray, second: np.ndarray, turns: np.ndarray, seq: Sequence, period: float
) -> np.ndarray:
    """Return the chosen branch of ``angles`` moved by ``turns`` turns, without cancellation.

    Equal to ``apply_turns(other_branch(angles) if second else angles, turns)``, but the turns
    come off the input first and the branch is formed from the reduced triplet, so a huge
    input with a small result loses no digits. ``second`` is a bool array of the batch shape.
    """
    first_turns = turns.copy()
    first_turns[..., 1] = np.where(second, -turns[..., 1], turns[..., 1])  # middle: off - b
    reduced = apply_turns(angles, first_turns, period)
    return np.where(second[..., None], other_branch(reduced, seq, 0.5 * period), reduced)


def closest(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, period: float, tol: float
) -> np.ndarray:
    """Triplets equivalent to ``angles`` nearest (L1) to ``reference``; no validation.

    ``period`` (one turn) and ``tol`` (the lock tolerance) are in the working unit.
    """
    angles, reference = np.broadcast_arrays(angles, reference)
    # The branch and turns are nearest_branch's; the result is rebuilt from the input with
    # all its turns at once and the branch applied to the reduced triplet (as unroll writes
    # its frames, so the two agree bit for bit): a huge second branch rounds at its own
    # size only, not three times (turns, branch, turns again), and a huge input close to
    # the reference loses no digits on either branch.
    use_second, turns, first, _ = nearest_branch(angles, reference, seq, period)
    result = branch_with_turns(angles, use_second, turns, seq, period)

    locked, sign = lock_sign_and_mask(angles[..., 1], seq, period, tol)
    if np.any(locked):
        # At lock both branches lie on one continuum, and their middle angles differ by at
        # most 2 * tol (mirror images about the lock value): the given branch is kept, so the
        # given outer angles can be kept too, and the outer angles take the closest point.
        ref_l = reference[locked]
        chosen = first[locked]
        new_first, new_third = continuum_point(
            chosen[:, 0], chosen[:, 2], ref_l[:, 0], ref_l[:, 2], sign[locked], period
        )
        chosen[:, 0] = new_first
        chosen[:, 2] = new_third
        result[locked] = chosen
    return fold_into_range(result, period)
