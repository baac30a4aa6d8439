"""Joint limits: the closest triplet, and the best curve, inside per-angle bounds.

Bounds are per angle ``[low, high]`` in the caller's unit; ``None`` (or ``-inf`` / ``inf``)
means no limit on that side. Among the equivalent triplets of a rotation (see Conventions:
whole turns per angle, the second branch, the lock continuum) those inside the bounds are
preferred; where none is inside, the one that leaves them least:

* the *violation* of a triplet is, per angle, its distance outside ``[low, high]`` (0 inside),
  summed over the three angles;
* candidates are ranked by violation first, then by L1 distance to the reference.

Both criteria are sums over the angles, and the whole turns of each angle are free, so per
branch each angle takes its own best shift: the admissible whole-turn counts form a range,
and the nearest shift to the reference is the unconstrained one clipped to that range. At
gimbal lock only ``a + s*c`` is fixed; the closest point of that line inside the box is found
in closed form (see :func:`_continuum_in_box`).

For curves, :func:`unroll_within` runs a dynamic programme over the two branches of every
frame, so the path is the best over the whole curve, not frame by frame.
"""

from __future__ import annotations

import numpy as np

from . import _checks, _compiled
from ._equivalents import (
    apply_turns,
    branch_with_turns,
    continuum_point,
    lock_sign_and_mask,
    other_branch,
    period_of,
    shift_nearest,
    turn_parts,
)
from ._unroll.fast import block_frames

_ANGLE_NAMES = ("a (first)", "b (middle)", "c (third)")

#: At lock the mirrored middle angle replaces the given one (inside the bounds alike) only
#: when nearer the reference by more than this many lock tolerances: the two are 2 * tol
#: apart at most modulo a turn (rounding aside), so only a whole turn of difference counts.
LOCK_SLACK = 4.0


# --------------------------------------------------------------------------- validation


def _side(value: object, default: float, index: int, which: str) -> float:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"bounds: expected a number or None for the {which} limit of angle "
            f"{_ANGLE_NAMES[index]}, got {type(value).__name__}"
        )
    return float(value)


def _per_angle(value: object) -> np.ndarray:
    """Read the list form ``[[low, high] or None] * 3`` (sides may be None too)."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise TypeError(
            "bounds: expected per angle [low, high] or None (3 items, shape (3, 2)), or an "
            f"array of shape (..., 3, 2), got {type(value).__name__}"
        )
    rows = []
    for index, item in enumerate(value):
        if item is None:
            rows.append((-np.inf, np.inf))
            continue
        if not isinstance(item, (list, tuple, np.ndarray)) or len(item) != 2:
            raise ValueError(
                f"bounds: expected [low, high] or None for angle {_ANGLE_NAMES[index]}, "
                f"got {item!r}"
            )
        rows.append(
            (_side(item[0], -np.inf, index, "low"), _side(item[1], np.inf, index, "high"))
        )
    return np.array(rows, dtype=np.float64)


def check_bounds(value: object, batch_shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Validate ``bounds`` and return them as a float array of shape ``batch_shape + (3, 2)``.

    With ``batch_shape=None`` the bounds keep their own leading shape.

    Accepted: per angle ``[low, high]`` or None (sides may be None), or an array of shape
    ``(3, 2)`` or ``(..., 3, 2)`` that broadcasts to ``batch_shape`` (one limit per curve or
    per triplet), with ``-inf`` / ``inf`` for "no limit". Limits must satisfy
    ``low <= high`` and lie within +-1e8.
    """
    try:
        array = _checks.as_float_array(value, "bounds")
    except (TypeError, ValueError):
        array = _per_angle(value)
    if array.ndim < 2 or array.shape[-2:] != (3, 2):
        raise ValueError(
            "bounds: expected shape (3, 2) (per angle [low, high]) or (..., 3, 2), got shape "
            f"{array.shape}"
        )
    low, high = array[..., 0], array[..., 1]

    def where(bad: np.ndarray) -> str:
        spot = tuple(int(i) for i in np.argwhere(bad)[0])
        batch = f" at index {spot[:-1]}" if len(spot) > 1 else ""
        return f"for angle {_ANGLE_NAMES[spot[-1]]}{batch}"

    bad = np.isnan(array).any(axis=-1)
    if bad.any():
        raise ValueError(f"bounds: expected numbers or None, got NaN {where(bad)}")
    bad = (low == np.inf) | (high == -np.inf)
    if bad.any():
        raise ValueError(
            f"bounds: expected a finite low (or None / -inf) and a finite high (or None / inf), "
            f"got an infinite limit on the wrong side {where(bad)}"
        )
    big = np.isfinite(array) & (np.abs(array) > _checks.MAX_ANGLE)
    bad = big.any(axis=-1)
    if bad.any():
        raise ValueError(
            f"bounds: expected limits within +-{_checks.MAX_ANGLE:g}, got "
            f"{float(np.abs(array[big]).max())!r} {where(bad)}"
        )
    bad = low > high
    if bad.any():
        spot = tuple(np.argwhere(bad)[0])
        raise ValueError(
            f"bounds: expected low <= high, got [{low[spot]!r}, {high[spot]!r}] {where(bad)}"
        )
    if batch_shape is None:
        return array
    try:
        shape = np.broadcast_shapes(array.shape[:-2], tuple(batch_shape))
    except ValueError:
        shape = None
    if shape != tuple(batch_shape):
        raise ValueError(
            f"bounds: expected shape (3, 2) or (..., 3, 2) broadcasting to {tuple(batch_shape)} "
            f"+ (3, 2), got shape {array.shape}"
        )
    return np.broadcast_to(array, tuple(batch_shape) + (3, 2))


def bounds_violation(angles, bounds):
    """How far each angle lies outside its bounds (0 inside).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Euler angles in sequence order (see Conventions), in any unit.
    bounds : array_like, shape (3, 2) or (..., 3, 2)
        Per angle ``[low, high]`` in the unit of ``angles``; ``None`` (or ``-inf`` / ``inf``)
        for no limit. An array broadcasts against the leading dimensions of ``angles``.

    Returns
    -------
    ndarray, shape (..., 3)
        ``max(low - angle, 0) + max(angle - high, 0)`` per angle. A frame is inside its
        limits where ``violation.any(axis=-1)`` is False; ``violation.sum(axis=-1)`` is the
        total that ``closest_euler(..., bounds=...)`` and ``unroll(..., bounds=...)`` minimise
        first.

    Examples
    --------
    >>> from eulerfilter import bounds_violation
    >>> bounds_violation([[10, 95, 0], [10, 80, 200]], [None, [-90, 90], [-180, 180]])
    array([[ 0.,  5.,  0.],
           [ 0.,  0., 20.]])
    """
    array = _checks.check_angles(angles)
    limits = check_bounds(bounds)
    try:
        np.broadcast_shapes(array.shape[:-1], limits.shape[:-2])
    except ValueError:
        raise ValueError(
            f"bounds: expected a shape (..., 3, 2) that broadcasts against the angles "
            f"{array.shape}, got shape {limits.shape}"
        ) from None
    return _violation(array, limits[..., 0], limits[..., 1])


def _violation(values: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Distance of each value outside ``[low, high]`` (0 inside; infinite sides never bind)."""
    below = np.where(values < low, low - values, 0.0)
    return below + np.where(values > high, values - high, 0.0)


# --------------------------------------------------------------------------- per angle


def _turn_range(values, low, high, period):
    """Whole-turn counts ``k`` with ``low <= values + k*period <= high`` as floats (kmin, kmax).

    Estimated by division, then corrected by one where rounding misjudged the boundary, so
    the range agrees with the shifted values as they are computed (``apply_turns``).
    Infinite sides give infinite counts.
    """
    with np.errstate(invalid="ignore"):
        kmin = np.ceil((low - values) / period)
        kmax = np.floor((high - values) / period)
    has_low = np.broadcast_to(np.isfinite(low), kmin.shape)
    has_high = np.broadcast_to(np.isfinite(high), kmax.shape)
    k = np.where(has_low, kmin, 0.0)
    k = np.where(has_low & (apply_turns(values, k, period) < low), k + 1, k)
    k = np.where(has_low & (apply_turns(values, k - 1, period) >= low), k - 1, k)
    kmin = np.where(has_low, k, -np.inf)
    k = np.where(has_high, kmax, 0.0)
    k = np.where(has_high & (apply_turns(values, k, period) > high), k - 1, k)
    k = np.where(has_high & (apply_turns(values, k + 1, period) <= high), k + 1, k)
    kmax = np.where(has_high, k, np.inf)
    return kmin, kmax


def _allowed_turns(values, low, high, period):
    """Per angle, the whole-turn counts of least violation and that violation.

    Returns ``(klo, khi, violation)``: every ``k`` in ``[klo, khi]`` puts the value inside
    the bounds (violation 0) when any does; otherwise the one or two shifts next to the
    bounds that leave them least (both when they leave them equally).
    """
    kmin, kmax = _turn_range(values, low, high, period)
    feasible = kmin <= kmax
    if feasible.all():
        return kmin, kmax, np.zeros(values.shape)
    # Infeasible means both sides finite and no shift between them: kmax is the shift just
    # below ``low``, kmax + 1 == kmin the one just above ``high``.
    below_k = np.where(feasible, 0.0, kmax)
    above_k = np.where(feasible, 0.0, kmin)
    over_low = low - apply_turns(values, below_k, period)
    over_high = apply_turns(values, above_k, period) - high
    klo = np.where(feasible, kmin, np.where(over_low <= over_high, below_k, above_k))
    khi = np.where(feasible, kmax, np.where(over_high <= over_low, above_k, below_k))
    violation = np.where(feasible, 0.0, np.minimum(over_low, over_high))
    return klo, khi, violation


def _shift_within(values, target, klo, khi, period):
    """Shift ``values`` to the value nearest ``target`` among the turns ``[klo, khi]``."""
    turns = np.minimum(np.maximum(np.round((target - values) / period), klo), khi)
    return apply_turns(values, turns, period)


# --------------------------------------------------------------------------- lock continuum


def _continuum_in_box(a0, c0, ra, rc, sign, low, high, period):
    """Closest point to ``(ra, rc)`` on the lock line through ``(a0, c0)`` inside a box.

    The line is ``a + sign*c = a0 + sign*c0 + m*period`` (any integer ``m``); the box is
    ``low[..., 0] <= a <= high[..., 0]``, ``low[..., 2] <= c <= high[..., 2]``. With
    ``u = a - ra`` and ``v = sign*(c - rc)`` the line is ``u + v = D_m`` and the cost is
    ``|u| + |v|``, which for a fixed ``D`` is convex in ``u`` with minimum ``|D|`` on
    ``[min(0, D), max(0, D)]``: the even split ``u = D/2`` clipped to the part of the line
    inside the box is optimal. Over ``m`` the cost is convex too, minimal near the ``D`` of
    the box point nearest the reference, so two neighbouring ``m`` suffice. When no ``m``
    meets the box (only if both angles are limited to less than a turn together), the ``m``
    that misses it least is taken, and the violation is spread so the cost stays least.

    Returns ``(a, c, violation)`` (violation summed over the two angles).
    """
    lo_a, hi_a, lo_c, hi_c = low[..., 0], high[..., 0], low[..., 2], high[..., 2]
    positive = sign > 0
    with np.errstate(invalid="ignore", over="ignore"):
        w = (a0 - ra) + sign * (c0 - rc)
        u0, u1 = lo_a - ra, hi_a - ra
        v0 = np.where(positive, lo_c - rc, rc - hi_c)
        v1 = np.where(positive, hi_c - rc, rc - lo_c)
        s0, s1 = u0 + v0, u1 + v1
        slack = 1e-14
        mlo = np.ceil((s0 - w) / period - slack)
        mhi = np.floor((s1 - w) / period + slack)
        feasible = mlo <= mhi
        nearest = np.minimum(np.maximum(0.0, u0), u1) + np.minimum(np.maximum(0.0, v0), v1)
        star = (nearest - w) / period

        def inside(m):
            d = w + m * period
            u = np.minimum(np.maximum(0.5 * d, np.maximum(u0, d - v1)), np.minimum(u1, d - v0))
            return d, u, np.abs(u) + np.abs(d - u)

        d_a, u_a, cost_a = inside(np.minimum(np.maximum(np.floor(star), mlo), mhi))
        d_b, u_b, cost_b = inside(np.minimum(np.maximum(np.ceil(star), mlo), mhi))
        take_b = (cost_b < cost_a) | ((cost_b == cost_a) & (np.abs(d_b) < np.abs(d_a)))
        d_in = np.where(take_b, d_b, d_a)
        u_in = np.where(take_b, u_b, u_a)

        # No m meets the box: the line just below it (D < s0) or just above it (D > s1).
        d_lo = w + mhi * period
        d_hi = w + mlo * period
        u_lo = np.minimum(np.maximum(0.5 * d_lo, d_lo - v0), u0)
        u_hi = np.minimum(np.maximum(0.5 * d_hi, u1), d_hi - v1)
        over_lo, over_hi = s0 - d_lo, d_hi - s1
        cost_lo = np.abs(u_lo) + np.abs(d_lo - u_lo)
        cost_hi = np.abs(u_hi) + np.abs(d_hi - u_hi)
        take_lo = (over_lo < over_hi) | ((over_lo == over_hi) & (cost_lo <= cost_hi))
        d_out = np.where(take_lo, d_lo, d_hi)
        u_out = np.where(take_lo, u_lo, u_hi)
        violation = np.where(feasible, 0.0, np.where(take_lo, over_lo, over_hi))

    d = np.where(feasible, d_in, d_out)
    u = np.where(feasible, u_in, u_out)
    a = ra + u
    c = rc + sign * (d - u)
    # Inside the box to rounding: clip the last ulps (moves the rotation by ulps only).
    a = np.where(feasible, np.minimum(np.maximum(a, lo_a), hi_a), a)
    c = np.where(feasible, np.minimum(np.maximum(c, lo_c), hi_c), c)
    return a, c, violation


# --------------------------------------------------------------------------- closest triplet


def _locked_middle(b, mid, mid_over, ref_b, low_b, high_b, seq, period, tol):
    """Return the middle angle of a triplet within ``tol`` of lock, inside limits where possible.

    ``mid`` and ``mid_over`` (n, 2) are the given and the mirrored middle angle at their
    best whole turns (formed from the reduced triplet, exact for huge inputs) and their
    violations. The same two are also formed from the raw input ``b``: at a limit on the
    lock value the reduction can leave a value an ulp outside (``3*pi/2 - 2*pi`` below
    ``-pi/2``) where the raw mirror (``pi - 3*pi/2``) is exactly on it. Among the four, the
    given one (reduced) is kept unless another leaves the limits less (beyond rounding), or
    as little and is nearer the reference by more than ``LOCK_SLACK * tol``: a whole turn.
    """
    mirrored = -b if seq.proper else 0.5 * period - b
    raw = np.stack([b, mirrored], axis=-1)
    lo, hi = low_b[:, None], high_b[:, None]
    klo, khi, raw_over = _allowed_turns(raw, lo, hi, period)
    raw_mid = _shift_within(raw, ref_b[:, None], klo, khi, period)
    values = np.concatenate([mid, raw_mid], axis=-1)  # given, mirrored, raw given, raw mirror
    overs = np.concatenate([mid_over, raw_over], axis=-1)
    dists = np.abs(values - ref_b[:, None])
    rounding = 16 * np.finfo(float).eps * period  # violations equal to rounding are equal
    best = values[:, 0]
    best_over, best_dist = overs[:, 0], dists[:, 0]
    for k in (1, 2, 3):
        less = overs[:, k] < best_over - rounding
        level = np.abs(overs[:, k] - best_over) <= rounding
        take = less | (level & (dists[:, k] + LOCK_SLACK * tol < best_dist))
        best = np.where(take, values[:, k], best)
        best_over = np.where(take, overs[:, k], best_over)
        best_dist = np.where(take, dists[:, k], best_dist)
    return best


def _rebuilt(angles, chosen, second, seq, period, low, high):
    """``chosen`` (a branch of ``angles`` plus whole turns) rebuilt from ``angles`` exactly.

    The candidates were formed in steps (turns, branch, turns again), each rounding at the
    size of the values; rebuilt with all the turns off the input first and the branch formed
    from the reduced triplet (``branch_with_turns``, as ``closest`` and ``unroll`` do), a
    huge result rounds once, at its own size. Where the rebuilt value would leave the bounds
    by an ulp more (a value on a limit), the candidate stays.
    """
    raw = np.where(second[..., None], other_branch(angles, seq, 0.5 * period), angles)
    turns = np.round((chosen - raw) / period)
    exact = branch_with_turns(angles, second, turns, seq, period)
    worse = _violation(exact, low, high) > _violation(chosen, low, high)
    return np.where(worse, chosen, exact)


def closest_within(
    angles: np.ndarray,
    reference: np.ndarray,
    bounds: np.ndarray,
    seq,
    degrees: bool,
    lock_tol: float,
) -> np.ndarray:
    """Return the equivalent triplet of least violation, then nearest (L1) to ``reference``.

    ``angles`` and ``reference`` broadcast to the batch shape ``bounds.shape[:-2]`` (checked
    by the caller); no validation here. ``lock_tol`` is in radians.
    """
    period = period_of(degrees)
    half = 0.5 * period
    batch = bounds.shape[:-2]
    angles = np.broadcast_to(angles, batch + (3,))
    low, high = bounds[..., 0], bounds[..., 1]
    # A reference more than a turn beyond a limit ranks every candidate as one a turn beyond
    # does (the distance changes by a constant), and keeps the arithmetic small.
    reference = np.minimum(np.maximum(np.broadcast_to(reference, batch + (3,)), low - 2 * period),
                           high + 2 * period)
    target = np.minimum(np.maximum(reference, low), high)
    reduced = shift_nearest(angles, target, period)
    bases = np.stack([reduced, other_branch(reduced, seq, half)], axis=-2)
    klo, khi, over = _allowed_turns(bases, low[..., None, :], high[..., None, :], period)
    candidates = _shift_within(bases, reference[..., None, :], klo, khi, period)
    violation = over.sum(axis=-1)
    distance = np.abs(candidates - reference[..., None, :]).sum(axis=-1)
    second = (violation[..., 1] < violation[..., 0]) | (
        (violation[..., 1] == violation[..., 0]) & (distance[..., 1] < distance[..., 0])
    )
    result = np.where(second[..., None], candidates[..., 1, :], candidates[..., 0, :])
    result = _rebuilt(angles, result, second, seq, period, low, high)

    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    locked, sign = lock_sign_and_mask(angles[..., 1], seq, period, tol)
    if np.any(locked):
        result = np.array(result, copy=True)
        ref_l, lo_l, hi_l = reference[locked], low[locked], high[locked]
        # Middle: at lock both branches lie on one continuum of the outer angles (the same
        # ``a + s*c``), so the middle angle is chosen on its own, by the rule of the whole
        # triplet: least violation, then nearest the reference. Each branch's middle is
        # already at its best whole turns. Modulo a turn the two differ by twice the lock
        # distance (at most 2 * tol), and there the given one is kept, as without bounds;
        # but a bound can put them a turn apart (b = 180 + 3e-8 inside [-180, 180] is
        # -179.99999997 on the given branch, 179.99999997 on the mirrored one), and then
        # the nearer one is taken: violation alone would take the far one.
        middle = _locked_middle(angles[locked][:, 1], candidates[locked][:, :, 1],
                                over[locked][:, :, 1], ref_l[:, 1], lo_l[:, 1], hi_l[:, 1],
                                seq, period, tol)
        # Outer angles: the unbounded continuum optimum when it is inside, else the box's.
        free = shift_nearest(angles[locked], ref_l, period)
        s = sign[locked]
        fa, fc = continuum_point(free[:, 0], free[:, 2], ref_l[:, 0], ref_l[:, 2], s, period)
        ba, bc, _ = _continuum_in_box(reduced[locked][:, 0], reduced[locked][:, 2],
                                      ref_l[:, 0], ref_l[:, 2], s, lo_l, hi_l, period)
        keep = (fa >= lo_l[:, 0]) & (fa <= hi_l[:, 0]) & (fc >= lo_l[:, 2]) & (fc <= hi_l[:, 2])
        result[locked] = np.stack(
            [np.where(keep, fa, ba), middle, np.where(keep, fc, bc)], axis=-1
        )
    return result


# --------------------------------------------------------------------------- curves


def _better(a, b, tol):
    """Where totals ``a`` rank strictly before ``b``: violation, then length, then changes.

    ``a`` and ``b`` hold (violation, length, changes) on their last axis; violations and
    lengths within ``tol`` count as equal (their rounding differs by path).
    """
    va, da, sa = a[..., 0], a[..., 1], a[..., 2]
    vb, db, sb = b[..., 0], b[..., 1], b[..., 2]
    with np.errstate(invalid="ignore"):  # inf - inf between two unreachable hypotheses
        return (va < vb - tol) | (
            (np.abs(va - vb) <= tol)
            & ((da < db - tol) | ((np.abs(da - db) <= tol) & (sa < sb)))
        )


def unroll_within(
    x: np.ndarray,
    reference: np.ndarray | None,
    bounds: np.ndarray,
    seq,
    degrees: bool,
    lock_tol: float,
) -> np.ndarray:
    """Best path inside ``bounds`` for (T, N, 3) curves along axis 0; ``bounds`` is (N, 3, 2).

    A dynamic programme with two hypotheses per frame and curve, one per branch of the
    frame's triplet. Each hypothesis holds the output of the best path ending in it and that
    path's totals: violation, L1 length, branch changes. From each hypothesis of the frame
    before, each branch of this frame takes its whole turns nearest that output among the
    turns of least violation (per angle, as in :func:`closest_within`); the best predecessor
    wins, ties going to staying on the same branch. A frame within ``lock_tol`` of gimbal lock
    has one candidate per predecessor: ``closest_within`` of the frame from that predecessor's
    output (the lock continuum inside the box). Frame 0 is ``closest_within(reference)`` when
    a reference is given; otherwise both of its branches start the programme (the given one
    preferred on ties), each with its own whole turns where the bounds allow them.
    The path is read back from the best final hypothesis.

    Cost: one pass over the frames, each a fixed number of NumPy operations over the N
    curves (O(T * N) work, O(T * N) memory for the back pointers and outputs).
    """
    period = period_of(degrees)
    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    count, series = x.shape[:2]
    low, high = bounds[..., 0], bounds[..., 1]
    limited = np.isfinite(low) | np.isfinite(high)
    centre = np.minimum(np.maximum(0.0, low), high)
    eps_scale = 16 * np.finfo(float).eps * period
    start, score = _first_frame(x, reference, bounds, limited, centre, seq, degrees, lock_tol)
    out = np.empty_like(x)
    rest = np.arange(series)
    compiled = _compiled.bounds_kernels()
    if compiled is not None:
        # The compiled programme takes the curves with no locked frame after frame 0 (the
        # lock continuum inside the box stays NumPy's, closest_within); NumPy the others.
        turn_high, turn_low = turn_parts(period)
        after = compiled.locked_after_first(x, seq.proper, period, turn_high, turn_low, tol)
        done = np.flatnonzero(~after)
        if done.size:
            first_locked = lock_sign_and_mask(x[0, done, 1], seq, period, tol)[0]
            out[:, done] = compiled.programme(
                np.ascontiguousarray(x[:, done]), low[done], high[done], limited[done],
                centre[done], start[done], score[done], first_locked, seq.proper, period,
                turn_high, turn_low, eps_scale)
        rest = np.flatnonzero(after)
    if rest.size:
        part = x[:, rest]
        bases, klo, khi, state_violation, locked = _candidates(
            part, bounds[rest], limited[rest], centre[rest], seq, period, tol)
        path, branch = _programme(part, bounds[rest], bases, klo, khi, state_violation, locked,
                                  start[rest], score[rest], seq, degrees, lock_tol, eps_scale)
        # Off lock each output is a branch of its input plus whole turns: rebuild it from
        # the input with the turns taken off first (exact for huge inputs, bit-identical for
        # none).
        raw = np.where(branch[..., None], other_branch(part, seq, 0.5 * period), part)
        turns = np.round((path - raw) / period)
        exact = branch_with_turns(part, branch, turns, seq, period)
        out[:, rest] = np.where(locked[..., None], path, exact)
    return out


def _candidates(x, bounds, limited, centre, seq, period, tol):
    """Each frame's two branch triplets (T, N, 2, 3), their turn ranges, violations, locks.

    Returns ``(bases, klo, khi, violation, locked)``: ``klo`` and ``khi`` are the whole turns
    of least violation of each branch angle (:func:`_allowed_turns`), ``violation`` (T, N, 2)
    that violation summed over the angles, ``locked`` (T, N) the frames within ``tol`` of
    lock. Computed block by block (sized in bytes, so the temporaries stay in cache).
    """
    count, series = x.shape[:2]
    half = 0.5 * period
    low, high = bounds[..., 0], bounds[..., 1]
    bases = np.empty((count, series, 2, 3))
    klo, khi = np.empty_like(bases), np.empty_like(bases)
    violation = np.empty((count, series, 2))
    locked = np.empty((count, series), dtype=bool)
    step = block_frames(4 * series)
    for first in range(0, count, step):
        part = slice(first, first + step)
        frames = x[part]
        reduced = np.where(limited, shift_nearest(frames, np.broadcast_to(centre, frames.shape),
                                                  period), frames)
        bases[part, :, 0], bases[part, :, 1] = reduced, other_branch(reduced, seq, half)
        klo[part], khi[part], over = _allowed_turns(bases[part], low[:, None, :],
                                                    high[:, None, :], period)
        violation[part] = over.sum(axis=-1)
        locked[part] = lock_sign_and_mask(frames[..., 1], seq, period, tol)[0]
    return bases, klo, khi, violation, locked


def _first_frame(x, reference, bounds, limited, centre, seq, degrees, lock_tol):
    """Frame 0's two hypotheses (N, 2, 3) and their totals (N, 2, 3) for the programme.

    Totals: violation, L1 length, branch changes. With a reference, one hypothesis (the
    other closed); without, both branches of the frame (the given one preferred on ties).
    """
    period = period_of(degrees)
    half = 0.5 * period
    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    series = x.shape[1]
    low, high = bounds[..., 0], bounds[..., 1]
    bases, klo, khi, state_violation, locked = _candidates(x[:1], bounds, limited, centre, seq,
                                                           period, tol)
    values = np.empty((series, 2, 3))
    # Each hypothesis's totals: violation, L1 length, branch changes (ranked in that order).
    score = np.zeros((series, 2, 3))
    rows = np.arange(series)
    if reference is not None:
        start = closest_within(x[0], reference, bounds, seq, degrees, lock_tol)
        # The start goes into the hypothesis of the branch it lies on (its middle angle is the
        # given one or the mirrored one, plus whole turns), so the rebuild below takes its
        # turns from the right branch; the other hypothesis is closed.
        given = start[:, 1] - x[0, :, 1]
        mirrored = start[:, 1] - other_branch(x[0], seq, half)[:, 1]
        on_second = np.abs(mirrored - period * np.round(mirrored / period)) < np.abs(
            given - period * np.round(given / period))
        values[:] = start[:, None, :]
        score[:, :, 0] = np.inf  # one start only
        score[rows, on_second.astype(int), 0] = _violation(start, low, high).sum(axis=-1)
    else:
        own = np.stack([x[0], other_branch(x[0], seq, half)], axis=1)
        values[:] = _shift_within(bases[0], own, klo[0], khi[0], period)
        score[:, :, 0] = state_violation[0]
        score[:, 1, 2] = 1.0  # leaving the given branch counts as a change
        lock0 = np.flatnonzero(locked[0])
        if len(lock0):
            start = closest_within(x[0, lock0], x[0, lock0], bounds[lock0], seq, degrees,
                                   lock_tol)
            values[lock0] = start[:, None, :]
            score[lock0, 0, 0] = _violation(start, low[lock0], high[lock0]).sum(axis=-1)
            score[lock0, 1, 0] = np.inf

    return values, score


def _programme(x, bounds, bases, klo, khi, state_violation, locked, start, score, seq,
               degrees, lock_tol, eps_scale):
    """Run :func:`unroll_within`'s programme after frame 0 and read the best path back.

    ``start`` (N, 2, 3) and ``score`` (N, 2, 3) are frame 0's hypotheses and totals. Returns
    the best path's outputs (T, N, 3) and its branches (T, N) (True: the second).
    """
    count, series = x.shape[:2]
    low, high = bounds[..., 0], bounds[..., 1]
    period = period_of(degrees)
    values = np.empty((count, series, 2, 3))
    values[0] = start
    pointer = np.zeros((count, series, 2), dtype=np.int8)
    rows = np.arange(series)
    change = 1.0 - np.eye(2)  # [from, to]
    same, other = [0, 1], [1, 0]  # stay on each branch / come from the other one
    any_locked = locked.any(axis=1)
    klo_to, khi_to = klo[:, :, None], khi[:, :, None]  # broadcast over the previous state
    for t in range(1, count):
        prev = values[t - 1]  # (N, 2, 3)
        # Off lock: candidate [from, to] = branch ``to`` of frame t nearest output ``from``.
        cand = _shift_within(bases[t][:, None], prev[:, :, None], klo_to[t], khi_to[t],
                             period)  # (N, from, to, 3)
        total = np.empty((series, 2, 2, 3))
        total[..., 0] = score[:, :, None, 0] + state_violation[t][:, None, :]
        total[..., 1] = np.abs(cand - prev[:, :, None]).sum(axis=-1)
        total[..., 1] += score[:, :, None, 1]
        total[..., 2] = score[:, :, None, 2] + change
        if any_locked[t]:
            # At lock both branches are one continuum: each hypothesis goes on by itself.
            lock_rows = np.flatnonzero(locked[t])
            n = len(lock_rows)
            near = closest_within(np.repeat(x[t, lock_rows], 2, axis=0),
                                  prev[lock_rows].reshape(-1, 3),
                                  np.repeat(bounds[lock_rows], 2, axis=0), seq, degrees,
                                  lock_tol).reshape(n, 2, 3)
            near_score = score[lock_rows].copy()
            near_score[..., 0] += _violation(near, low[lock_rows, None],
                                             high[lock_rows, None]).sum(-1)
            near_score[..., 1] += np.abs(near - prev[lock_rows]).sum(axis=-1)
            for k in (0, 1):
                cand[lock_rows, k, k] = near[:, k]
                total[lock_rows, k, k] = near_score[:, k]
                total[lock_rows, 1 - k, k, 0] = np.inf
        stay, cross = total[:, same, same], total[:, other, same]  # (N, to, 3)
        take = _better(cross, stay, eps_scale * t)
        pointer[t] = np.where(take, other, same)
        score = np.where(take[..., None], cross, stay)
        values[t] = np.where(take[..., None], cand[:, other, same], cand[:, same, same])

    state = _better(score[:, 1], score[:, 0], eps_scale * count).astype(np.int8)
    out = np.empty_like(x)
    branch = np.empty((count, series), dtype=bool)
    for t in range(count - 1, -1, -1):
        out[t] = values[t, rows, state]
        branch[t] = state == 1
        state = pointer[t, rows, state]
    return out, branch
