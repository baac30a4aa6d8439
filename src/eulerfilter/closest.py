"""The equivalent-triplet mathematics: branches, 2*pi shifts and the gimbal-lock continuum.

Every rotation has infinitely many Euler triplets ``(a, b, c)`` in a sequence ``seq``:

1. each angle may move by a whole turn (2*pi, or 360 degrees);
2. the second branch: ``(a + pi, pi - b, c + pi)`` for Tait-Bryan sequences and
   ``(a + pi, -b, c + pi)`` for proper Euler sequences (the *middle* angle is reflected);
3. at gimbal lock (Tait-Bryan ``b = +-pi/2``, proper ``b = 0`` or ``pi``) a continuum: only
   ``a + s*c`` (mod 2*pi) is fixed, with ``s = +1`` or ``-1`` by sequence and lock.

:func:`closest_euler` returns, among all of them, the triplet nearest in L1 to a reference.
The kernels here work in the caller's unit (radians or degrees), so that values needing no
change are never converted and come back bit-identical.
"""

from __future__ import annotations

import numpy as np

from . import _checks, _scalar
from ._seq import Sequence, parse_seq


def period_of(degrees: bool) -> float:
    """One full turn in the working unit."""
    return 360.0 if degrees else 2.0 * np.pi


#: 2*pi as a sum of two doubles (Cody-Waite): the high part has 27 significant bits, so
#: ``k * TURN_HIGH`` is exact for ``|k| < 2**26`` and whole turns of huge angles come off
#: without the ~1e-16-per-turn error of the rounded 2*pi.
TURN_HIGH = float(np.floor(2.0 * np.pi * 2**24) / 2**24)
TURN_LOW = (2.0 * np.pi - TURN_HIGH) + 2.4492935982947064e-16  # + (2*pi - float(2*pi))


def turn_parts(period: float) -> tuple[float, float]:
    """Split a period into ``(high, low)`` with ``k * high`` exact (360 is exact already)."""
    return (period, 0.0) if period == 360.0 else (TURN_HIGH, TURN_LOW)


def shift_nearest(angle: np.ndarray, target: np.ndarray, period: float) -> np.ndarray:
    """Move ``angle`` by whole periods to the value nearest ``target`` (exact, no search).

    Values that need no shift are returned as they are (also ``-0.0``).
    """
    return apply_turns(angle, np.round((target - angle) / period), period)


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
    # b = -tol are the same distance from the lock at 0.
    wrapped = np.divide(middle, period, out=lower)
    np.rint(wrapped, out=wrapped)
    wrapped *= period
    np.subtract(middle, wrapped, out=wrapped)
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
    half = 0.5 * period
    u = outer_first - ref_first
    v = sign * (outer_third - ref_third)
    total = u + v
    # On the optimal segment both angles move the same way (|u| + |v| == |u + v|) and the sum
    # needs no wrap; a few ulps of slack keep already-split values where they are.
    slack = 8 * np.finfo(float).eps * (np.abs(ref_first) + np.abs(ref_third) + period)
    keep = (np.abs(u) + np.abs(v) <= np.abs(total) + slack) & (np.abs(total) <= half)
    residual = total - period * np.round(total / period)
    half_residual = 0.5 * residual
    split_first = np.where(half_residual == 0, ref_first, ref_first + half_residual)
    split_third = np.where(half_residual == 0, ref_third, ref_third + sign * half_residual)
    return np.where(keep, outer_first, split_first), np.where(keep, outer_third, split_third)


def nearest_branch(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, period: float, margin=0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Off-lock optimum: which branch, and how many whole turns per angle.

    The second branch wins only when it is nearer by more than ``margin`` (0: strictly
    nearer; unroll passes a real jump's angle).

    Returns
    -------
    second : ndarray, shape (..., 3)
        The second-branch triplets of ``angles`` (before any shift).
    use_second : ndarray of bool, shape (...)
        True where the second branch is closer by more than ``margin`` (ties go to the first).
    turns : ndarray, shape (..., 3)
        Whole turns to add to the chosen branch, per angle.
    """
    second = other_branch(angles, seq, 0.5 * period)
    turns_first = np.round((reference - angles) / period)
    turns_second = np.round((reference - second) / period)
    dist_first = np.abs(angles + turns_first * period - reference).sum(axis=-1)
    dist_second = np.abs(second + turns_second * period - reference).sum(axis=-1)
    use_second = dist_second + margin < dist_first
    turns = np.where(use_second[..., None], turns_second, turns_first)
    return second, use_second, turns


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


def closest_kernel(
    angles: np.ndarray, reference: np.ndarray, seq: Sequence, degrees: bool, lock_tol: float
) -> np.ndarray:
    """Triplets equivalent to ``angles`` nearest (L1) to ``reference``; no validation.

    ``lock_tol`` is in radians whatever the working unit.
    """
    period = period_of(degrees)
    angles, reference = np.broadcast_arrays(angles, reference)
    # Whole turns first (exact), then the other branch from the reduced triplet, so that a
    # huge input close to the reference loses no digits on either branch.
    first = shift_nearest(angles, reference, period)
    second = shift_nearest(other_branch(first, seq, 0.5 * period), reference, period)
    use_second = np.abs(second - reference).sum(axis=-1) < np.abs(first - reference).sum(axis=-1)
    result = np.where(use_second[..., None], second, first)

    tol = np.rad2deg(lock_tol) if degrees else lock_tol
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
    return result


def closest_euler(angles, seq, *, reference, degrees=False, lock_tol=1e-9):
    """Among all triplets equivalent to ``angles``, return the one nearest to ``reference``.

    The candidates are every whole-turn shift of each angle, on both branches
    (Tait-Bryan ``(a + pi, pi - b, c + pi)``, proper Euler ``(a + pi, -b, c + pi)``), and at
    gimbal lock the continuum on which only ``a + s*c`` is fixed. Distance is L1:
    ``|a' - a_r| + |b' - b_r| + |c' - c_r|``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``).
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
    reference : array_like, shape broadcastable against ``angles``
        Triplets to stay close to, in the same unit.
    degrees : bool, optional
        Angles and reference are in degrees (shifts of 360); otherwise radians.
    lock_tol : float, optional
        A middle angle within ``lock_tol`` radians of gimbal lock counts as locked. The outer
        angles are then chosen on the continuum, which moves the rotation by at most
        ``pi * lock_tol``; the middle angle keeps its branch (the mirrored one is at most
        ``2 * lock_tol`` closer).

    Returns
    -------
    ndarray, shape (..., 3)
        The closest triplets (broadcast shape of ``angles`` and ``reference``). Per branch each
        angle takes its nearest whole-turn shift (``round``, exact); the closer branch wins,
        ties going to the first (the given) branch. At lock, given outer angles that are
        already closest are kept; otherwise the residual of ``a + s*c`` is split evenly.
        Values that need no change come back bit-identical.

    Examples
    --------
    The second branch of extrinsic ``"xyz"`` angles, chosen because it is closer:

    >>> from eulerfilter import closest_euler
    >>> closest_euler([200, 120, 10], "xyz", reference=[15, 65, -165], degrees=True)
    array([  20.,   60., -170.])

    At gimbal lock (middle angle -90) only ``a + c`` is fixed here; the residual is split:

    >>> closest_euler([180, -90, 0], "zxy", reference=[170, -80, 10], degrees=True)
    array([170., -90.,  10.])
    """
    single = _scalar.closest_euler(angles, seq, reference, degrees, lock_tol)
    if single is not None:  # one rotation: the scalar path, bit-identical (see _scalar)
        return single
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    lock_tol = _checks.check_lock_tol(lock_tol)
    angles = _checks.check_angles(angles)
    reference = _checks.check_reference(reference, angles.shape)
    return closest_kernel(angles, reference, seq_info, degrees, lock_tol)
