"""Repair rotation curves and say what changed: the one engine behind every file format.

A format (BVH, USD, glTF, a Blender action) reads its rotation curves, maps its channels to
triplets of one sequence ``seq`` (see Conventions in :mod:`eulerfilter`: lowercase =
extrinsic, ``"xyz"`` is ``R = Rz(c) @ Ry(b) @ Rx(a)``; uppercase = intrinsic, ``"ZXY"`` is
``R = Rz(a) @ Rx(b) @ Ry(c)``; angles in sequence order) and hands them here as an array of
shape ``(frames, 3)`` or ``(frames, curves, 3)``, time along axis 0. It gets back the repaired
values and the classified events, and keeps only its own reading, writing and channel mapping.

The values are ``unroll``'s (with its real-jump rule), then, for curves without limits, one
pass near gimbal lock: where the two branches meet, the file's own reading is taken back
wherever it shows nothing between keys (docs/near-lock.md: wobble, sawtooth and spike rules).

The words, the same for every format:

- **wrap**: a frame whose values change by whole turns only (a 360-degree sawtooth removed);
- **flip**: any other changed frame, the second branch ``(a + pi, pi - b, c + pi)``
  (Tait-Bryan; proper Euler ``(a + pi, -b, c + pi)``) or a move along the gimbal-lock
  continuum, shifted by whole turns;
- **repaired step**: a frame ``f`` whose step from ``f - 1`` changes;
- **real jump**: a frame where the *rotation itself* moves more than ``threshold`` from the
  frame before (a marker swap, a spliced T-pose): the repair keeps it;
- **near lock**: a frame whose middle angle is within ``lock_margin`` of gimbal lock
  (Tait-Bryan ``b = +-pi/2``, proper ``b = 0`` or ``pi``);
- **wobble**: :func:`eulerfilter.wobble`, the worst of a curve's steps that are not real jumps;
- **advice**: for a curve near lock, winding or wobbling over ``WOBBLE_DEG`` once repaired,
  :func:`advise_order`: the order that shows least between keys, then farthest from lock.

Examples
--------
>>> import numpy as np
>>> from eulerfilter.repair import repair_curves
>>> take = np.array([[170.0, 10, 0], [-175, 10, 0], [-20, 170, -170]])
>>> result = repair_curves(take, "ZYX", degrees=True)
>>> result.values
array([[170.,  10.,   0.],
       [185.,  10.,   0.],
       [160.,  10.,  10.]])
>>> result.wraps.nonzero()[0], result.flips.nonzero()[0]
(array([1]), array([2]))
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from . import _classify
from ._bounds import bounds_violation, check_bounds
from ._checks import MAX_ANGLE, check_angles, check_positive_finite
from ._natural import keep_own_reading
from ._seq import parse_seq
from .closest import closest_euler
from .conversions import reorder
from .measures import OrderAdvice, recommend_order
from .unroll import unflip_quat, unroll, unwrap_angles

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = [
    "ADVICE_GAIN_DEG",
    "LOCK_MARGIN_DEG",
    "MAX_ANGLE",
    "REAL_JUMP_DEG",
    "TURN_TOL_DEG",
    "WIND_DEG",
    "WOBBLE_DEG",
    "CurveRepair",
    "QuatRepair",
    "advise_order",
    "advises",
    "classify_repair",
    "lock_distance",
    "quat_angle",
    "repair_curves",
    "repair_quaternions",
    "repair_values",
    "rotation_change",
    "worst_wobble",
]

#: Default size (degrees) of a one-frame rotation change reported as a real jump.
REAL_JUMP_DEG = 30.0
#: Default distance (degrees) of the middle angle from gimbal lock that counts as near lock.
LOCK_MARGIN_DEG = 10.0
#: Repaired outer angles both spanning more than this (degrees, 1.5 turns) wind: near lock
#: they turn against each other (a spin about one axis winds one angle, as it should).
WIND_DEG = 540.0
#: A step whose wobble exceeds this (degrees) shows between the keys in a DCC.
WOBBLE_DEG = 5.0
#: Another order is advised only if its middle angle stays this much farther from lock.
ADVICE_GAIN_DEG = 5.0
#: Degrees: a difference this close to whole turns is a wrap, not a flip.
TURN_TOL_DEG = 1e-6

_FIXED_STEP_DEG = 60.0  # below this per-angle step (and off lock) a curve is already unrolled
_LOCK_GUARD_DEG = 1e-6  # wider than unroll's lock_tol (1e-9 rad = 5.7e-8 degrees)
_HALF_TURN_SAFE_DEG = 179.0  # unwrap_angles leaves every step of at most half a turn as it is


@dataclass(frozen=True, eq=False)
class CurveRepair:
    """Repaired curves and the classified events, per frame and per curve.

    Shapes are for ``(frames, curves, 3)`` input; for ``(frames, 3)`` input the ``curves``
    axis is dropped (per-curve values are then 0-d, ``advice`` one OrderAdvice or None).
    Angles in the unit of the input.

    Attributes
    ----------
    seq : str
        The sequence of the triplets.
    before, values : ndarray, shape (frames, curves, 3)
        The input and the repaired curves.
    wraps, flips, repaired_steps, near_lock : ndarray of bool, shape (frames, curves)
        See the module docstring. ``near_lock`` is False everywhere for ``turns_only``.
    reflected : ndarray of bool, shape (frames, curves)
        Flips whose middle angle is not its input's shifted by whole turns: there the middle
        angle's slope changes sign (a format that stores tangents negates them).
    jumps : ndarray, shape (frames, curves)
        The rotation change of every real jump (from the frame before), 0 elsewhere.
    outside, unreachable : ndarray of bool, shape (frames, curves)
        With ``bounds``: frames of the input outside them, and frames that no equivalent
        triplet (no whole turn, for ``turns_only``) brings inside.
    worst_step_before, worst_step_after : ndarray, shape (curves,)
        Largest one-frame change of any angle.
    worst_wobble_before, worst_wobble_after : ndarray, shape (curves,)
        Largest wobble of a step that is not a real jump.
    lock_clearance : ndarray, shape (curves,)
        Smallest distance of the input's middle angle from lock (NaN for ``turns_only`` or
        no frame).
    winds : ndarray of bool, shape (curves,)
        Both outer angles of the repaired curve span more than 1.5 turns.
    advice : tuple of OrderAdvice or None
        Per curve near lock, winding or wobbling over ``WOBBLE_DEG`` after the repair,
        :func:`advise_order` of its input (curves with ``bounds``:
        :func:`eulerfilter.recommend_order`, lock clearance alone).
    threshold, lock_margin : float
        The real-jump size and the lock margin used, in the unit of the angles.

    Examples
    --------
    >>> import numpy as np
    >>> found = repair_curves(np.array([[170.0, 10, 0], [-175, 10, 0]]), "ZYX", degrees=True)
    >>> found.values[1].tolist(), found.wraps.tolist(), float(found.worst_step_after)
    ([185.0, 10.0, 0.0], [False, True], 15.0)
    """

    seq: str
    before: np.ndarray
    values: np.ndarray
    wraps: np.ndarray
    flips: np.ndarray
    reflected: np.ndarray
    repaired_steps: np.ndarray
    jumps: np.ndarray
    near_lock: np.ndarray
    outside: np.ndarray
    unreachable: np.ndarray
    worst_step_before: np.ndarray
    worst_step_after: np.ndarray
    worst_wobble_before: np.ndarray
    worst_wobble_after: np.ndarray
    lock_clearance: np.ndarray
    winds: np.ndarray
    advice: tuple[OrderAdvice | None, ...]
    threshold: float
    lock_margin: float

    @property
    def changed(self) -> np.ndarray:
        """(frames, curves) bool: frames whose values change (wraps and flips)."""
        return self.wraps | self.flips

    def curve(self, index: int) -> CurveRepair:
        """Return one curve's repair: the ``(frames, 3)`` form, per-curve values 0-d.

        The arrays are views of this repair's (nothing is copied).

        Examples
        --------
        >>> import numpy as np
        >>> from eulerfilter.repair import repair_curves
        >>> take = np.array([[[0.0, 0, 0], [170, 0, 0]], [[0, 0, 0], [-175, 0, 0]]])
        >>> second = repair_curves(take, "xyz", degrees=True).curve(1)
        >>> second.values[:, 0], second.wraps, float(second.worst_step_after)
        (array([170., 185.]), array([False,  True]), 15.0)
        """
        return CurveRepair(**cast("dict[str, Any]", {
            name: (value[:, index] if isinstance(value, np.ndarray) and value.ndim >= 2
                   else value[index] if isinstance(value, np.ndarray) or name == "advice"
                   else value)
            for name, value in vars(self).items()
        }))


def _unit(degrees: bool) -> tuple[float, float]:
    """(period, degrees-to-unit scale)."""
    return (360.0, 1.0) if degrees else (2.0 * np.pi, np.pi / 180.0)


def _as_curves(angles, name: str) -> tuple[np.ndarray, bool]:
    array = check_angles(angles, name)
    if array.ndim not in (2, 3):
        raise ValueError(
            f"{name}: expected shape (frames, 3) or (frames, curves, 3), got shape {array.shape}"
        )
    single = array.ndim == 2
    return (array[:, None] if single else array), single


def _options(degrees, threshold, lock_margin) -> tuple[float, float]:
    scale = _unit(bool(degrees))[1]
    threshold = REAL_JUMP_DEG * scale if threshold is None else threshold
    lock_margin = LOCK_MARGIN_DEG * scale if lock_margin is None else lock_margin
    return (check_positive_finite(threshold, "threshold", "angle"),
            check_positive_finite(lock_margin, "lock_margin", "angle"))


def _bounds(bounds, curves: int) -> np.ndarray | None:
    if bounds is None:
        return None
    return check_bounds(bounds, (curves,))


def repair_values(angles: npt.ArrayLike, seq: str, *, degrees: bool = False,
                  threshold: float | None = None, bounds: npt.ArrayLike | None = None,
                  turns_only: bool = False) -> npt.NDArray[np.float64]:
    """Return repaired curves only: what :func:`repair_curves` returns as ``values``.

    The fast path for a format that repairs again what it wrote (to make its rounded output
    its own repair); the parameters are those of :func:`repair_curves`.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import repair_values
    >>> repair_values(np.array([[170.0, 0, 0], [-170, 0, 0]]), "xyz", degrees=True)
    array([[170.,   0.,   0.],
           [190.,   0.,   0.]])
    """
    curves, single = _as_curves(angles, "angles")
    sequence = parse_seq(seq)
    threshold, _ = _options(degrees, threshold, None)
    limits = _bounds(bounds, curves.shape[1])
    values = _values(curves, sequence, bool(degrees), threshold, limits, bool(turns_only))
    return values[:, 0] if single else values


def _values(angles, seq, degrees, threshold, bounds, turns_only) -> np.ndarray:
    """Repair (frames, curves, 3) ``angles``, skipping the curves that need nothing."""
    period, scale = _unit(degrees)
    target = angles.copy()
    frames, count = angles.shape[:2]
    limited = (np.zeros(count, dtype=bool) if bounds is None
               else np.isfinite(bounds).any(axis=(1, 2)))
    if frames == 0:
        return target
    if limited.any():
        members = np.flatnonzero(limited)
        sub = angles[:, members]
        if turns_only:
            turns, _ = _classify.turns_within(sub, bounds[members, :, 0], bounds[members, :, 1],
                                              period)
            target[:, members] = _classify.shift_turns(sub, turns, period)
        else:
            # A curve inside its limits at every frame that the closest-step rule leaves as
            # it is has no violation and only shortest steps: no other path is as good.
            moving = (bounds_violation(sub, bounds[members]) > 0).any(axis=(0, 2))
            moving |= _needs_unroll(sub, seq, period, scale)
            members = members[moving]
            if members.size:
                # Frame 0 anchored to itself (its closest triplet inside the limits), so a
                # take that starts inside them starts as given.
                sub = angles[:, members]
                target[:, members] = unroll(sub, seq.text, axis=0, degrees=degrees,
                                            bounds=bounds[members], reference=sub[0],
                                            jump_threshold=threshold)
    if frames < 2:
        return target
    free = np.flatnonzero(~limited)
    if turns_only:
        # unwrap_angles only moves a curve with a step over half a turn.
        steps = np.abs(np.diff(angles[:, free], axis=0)).max(axis=0)  # (free, 3)
        cells = steps > _HALF_TURN_SAFE_DEG * scale
        if cells.any():
            curve, column = np.nonzero(cells)
            curve = free[curve]
            target[:, curve, column] = unwrap_angles(angles[:, curve, column], axis=0,
                                                     degrees=degrees)
        return target
    members = free[_needs_unroll(angles[:, free], seq, period, scale)]
    if members.size:
        # Across a real jump nearness cannot tell a flip from motion, hence the jump rule.
        target[:, members] = unroll(angles[:, members], seq.text, axis=0, degrees=degrees,
                                    jump_threshold=threshold)
        # Near lock, the file's own reading where continuity allows (docs/near-lock.md).
        steps = REAL_JUMP_DEG * scale if threshold is None else threshold
        for member in members.tolist():
            target[:, member] = keep_own_reading(
                angles[:, member], target[:, member], seq.text, degrees=degrees,
                margin=LOCK_MARGIN_DEG * scale, threshold=steps, bar=WOBBLE_DEG * scale)
    return target


def _needs_unroll(angles, seq, period, scale) -> np.ndarray:
    """Per curve: False where ``unroll`` would return the curve bit-identical.

    Every angle step under 60 degrees and no middle angle near lock: then any other triplet
    of the same rotation is farther from the previous frame (the other branch moves both
    outer angles by half a turn, at least ``2 * (180 - 60) = 240`` degrees more than the
    step's ``3 * 60``; a whole turn adds at least ``360 - 60``; off lock there is no
    continuum).
    """
    moving = np.zeros(angles.shape[1], dtype=bool)
    if angles.shape[0] >= 2:
        moving = np.abs(np.diff(angles, axis=0)).max(axis=(0, 2)) >= _FIXED_STEP_DEG * scale
    near = _classify.lock_distance(angles[:, :, 1], seq, period) <= _LOCK_GUARD_DEG * scale
    return moving | near.any(axis=0)


def classify_repair(before: npt.ArrayLike, after: npt.ArrayLike, seq: str, *, degrees: bool = False,
                    threshold: float | None = None, lock_margin: float | None = None,
                    bounds: npt.ArrayLike | None = None, turns_only: bool = False,
                    changed: npt.ArrayLike | None = None,
                    turn_tol: float | npt.ArrayLike | None = None,
                    advise: bool = True) -> CurveRepair:
    """Classify how ``after`` re-writes ``before``: the events of :func:`repair_curves`.

    For a format whose written values are not exactly the repair (rounded to a file's
    precision, stored as float32): it classifies what it wrote.

    Parameters
    ----------
    before, after : array_like, shape (frames, 3) or (frames, curves, 3)
        The input and its repair, same shape.
    seq, degrees, threshold, lock_margin, bounds, turns_only
        As for :func:`repair_curves`.
    changed : array_like of bool, shape (frames, curves), optional
        The frames that changed (default: where any value differs). A format that keeps a
        value whose text would not change passes its own.
    turn_tol : float or array_like, optional
        How close to whole turns a difference is a wrap (default ``TURN_TOL_DEG`` degrees);
        broadcasts against the angles (a float32 format's tolerance grows with magnitude).
    advise : bool, optional
        Give order advice (:func:`advise_order`, which may repair a curve in other orders);
        False leaves every ``advice`` None, for a caller that needs the events only.

    Returns
    -------
    CurveRepair

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import classify_repair
    >>> before = np.array([[0.0, 0, 0], [350, 0, 0], [5, 0, 0]])
    >>> after = np.array([[0.0, 0, 0], [-10, 0, 0], [5, 0, 0]])
    >>> found = classify_repair(before, after, "xyz", degrees=True)
    >>> found.wraps.tolist(), found.repaired_steps.tolist()
    ([False, True, False], [False, True, True])
    """
    old, single = _as_curves(before, "before")
    new, _ = _as_curves(after, "after")
    if new.shape != old.shape:
        raise ValueError(f"after: expected the shape of before {old.shape}, got {new.shape}")
    sequence = parse_seq(seq)
    threshold, lock_margin = _options(degrees, threshold, lock_margin)
    limits = _bounds(bounds, old.shape[1])
    if changed is None:
        changed = (new != old).any(axis=-1)
    else:
        changed = np.asarray(changed, dtype=bool).reshape(old.shape[:2])
    period, scale = _unit(bool(degrees))
    tol = TURN_TOL_DEG * scale if turn_tol is None else np.asarray(turn_tol, dtype=np.float64)
    if single and np.ndim(tol) >= 2:
        tol = cast(np.ndarray, tol)[:, None]  # per frame and angle, like the angles
    found = _classified(old, new, sequence, bool(degrees), threshold, lock_margin, limits,
                        bool(turns_only), changed, tol, period, bool(advise))
    return found.curve(0) if single else found


def _classified(before, after, seq, degrees, threshold, lock_margin, bounds, turns_only,
                changed, tol, period, advise=True) -> CurveRepair:
    frames, count = before.shape[:2]
    wraps = changed & _classify.is_turns(after - before, period, tol).all(axis=2)
    repaired = np.zeros((frames, count), dtype=bool)
    jumps = _classify.real_jumps(before, seq, degrees, threshold)
    moved = np.flatnonzero(changed.any(axis=0))
    if frames >= 2 and moved.size:
        turns_tol = tol if np.ndim(tol) == 0 else np.broadcast_to(tol, before.shape)[:, moved]
        state = _classify.representation_state(before[:, moved], after[:, moved],
                                               None if turns_only else seq, period, turns_tol)
        repaired[1:, moved] = (state[1:] != state[:-1]).any(axis=2)
    wobble_before = _classify.worst_wobbles(before, seq, degrees, threshold, jumps)
    wobble_after = wobble_before.copy()  # the same where a curve keeps its values
    if moved.size:
        wobble_after[moved] = _classify.worst_wobbles(after[:, moved], seq, degrees, threshold)
    near = np.zeros((frames, count), dtype=bool)
    clearance = np.full(count, np.nan)
    winds = np.zeros(count, dtype=bool)
    advice: list[OrderAdvice | None] = [None] * count
    if not turns_only and frames:
        distance = _classify.lock_distance(before[:, :, 1], seq, period)
        near = distance <= lock_margin
        clearance = distance.min(axis=0)
        winds = _winding(after, period)
        shows = (wobble_after > WOBBLE_DEG * _unit(degrees)[1]) | winds
        limited = (np.zeros(count, dtype=bool) if bounds is None
                   else np.isfinite(bounds).any(axis=(1, 2)))
        wanted = ((clearance <= lock_margin) | shows) & advise
        for curve in np.flatnonzero(wanted).tolist():
            if limited[curve]:  # another order's limits are not these: lock clearance only
                advice[curve] = recommend_order(before[:, curve], seq.text, degrees=degrees)
                continue
            advice[curve] = _advise(before[:, curve], seq, degrees, threshold,
                                    (float(wobble_after[curve]), bool(winds[curve])))
    outside = np.zeros((frames, count), dtype=bool)
    unreachable = np.zeros((frames, count), dtype=bool)
    if bounds is not None and frames:
        members = np.flatnonzero(np.isfinite(bounds).any(axis=(1, 2)))
        sub, limits = before[:, members], bounds[members]
        outside[:, members] = (bounds_violation(sub, limits) > 0).any(axis=2)
        if turns_only:
            _, left = _classify.turns_within(sub, limits[:, :, 0], limits[:, :, 1], period)
        else:
            best = closest_euler(sub, seq.text, reference=sub, degrees=degrees, bounds=limits)
            left = bounds_violation(best, limits)
        unreachable[:, members] = (left > 0).any(axis=2)
    return CurveRepair(
        seq=seq.text, before=before, values=after, wraps=wraps, flips=changed & ~wraps,
        reflected=changed & ~_classify.is_turns(after[..., 1] - before[..., 1], period,
                                                tol if np.ndim(tol) == 0 else tol[..., 1]),
        repaired_steps=repaired, jumps=jumps, near_lock=near, outside=outside,
        unreachable=unreachable, worst_step_before=_classify.worst_steps(before),
        worst_step_after=_classify.worst_steps(after), worst_wobble_before=wobble_before,
        worst_wobble_after=wobble_after, lock_clearance=clearance, winds=winds,
        advice=tuple(advice), threshold=threshold, lock_margin=lock_margin,
    )


def repair_curves(angles: npt.ArrayLike, seq: str, *, degrees: bool = False,
                  threshold: float | None = None, lock_margin: float | None = None,
                  bounds: npt.ArrayLike | None = None, turns_only: bool = False) -> CurveRepair:
    r"""Remove wraps and flips from Euler curves; classify what changed and what must stay.

    Every curve becomes :func:`eulerfilter.unroll` of itself with ``jump_threshold=threshold``
    (each frame the equivalent triplet nearest the frame before, a real jump kept), or with
    ``bounds`` the best curve inside them (``unroll(..., bounds=, reference=angles[0])``).
    Rotations never change. A curve that is already continuous comes back bit-identical.

    Parameters
    ----------
    angles : array_like, shape (frames, 3) or (frames, curves, 3)
        Triplets of ``seq`` in sequence order, time along axis 0; radians unless ``degrees``.
    seq : str
        Three letters, scipy's rule: lowercase = extrinsic (``"xyz"``:
        ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
        ``R = Rz(a) @ Rx(b) @ Ry(c)``). With ``turns_only`` it is how the padded triplets
        are read (for real jumps and wobble).
    degrees : bool, optional
        Angles, ``threshold``, ``lock_margin``, ``bounds`` and the results in degrees.
    threshold : float, optional
        A one-frame rotation change above it is a real jump (default 30 degrees).
    lock_margin : float, optional
        A middle angle this close to lock is near lock (default 10 degrees).
    bounds : array_like, shape (3, 2) or (curves, 3, 2), optional
        Per angle ``[low, high]`` (``-inf``/``inf`` or None: unlimited); curves with no
        finite limit are repaired as without.
    turns_only : bool, optional
        The curves are one or two angles padded with zeros to triplets (a joint with fewer
        than three rotation channels): whole-turn unwrapping only, no flips, no lock.

    Returns
    -------
    CurveRepair
        The repaired ``values`` and the events (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import repair_curves
    >>> spin = np.array([[0.0, 0, 0], [170, 0, 0], [-20, 0, 0], [120, 0, 0]])
    >>> result = repair_curves(spin, "xyz", degrees=True, threshold=100.0)
    >>> result.values[:, 0]
    array([  0., 170., 340., 480.])
    >>> result.jumps.round(6)
    array([  0., 170., 170., 140.])
    """
    curves, single = _as_curves(angles, "angles")
    sequence = parse_seq(seq)
    threshold, lock_margin = _options(degrees, threshold, lock_margin)
    limits = _bounds(bounds, curves.shape[1])
    values = _values(curves, sequence, bool(degrees), threshold, limits, bool(turns_only))
    return classify_repair(curves[:, 0] if single else curves, values[:, 0] if single else values,
                           seq, degrees=degrees, threshold=threshold, lock_margin=lock_margin,
                           bounds=limits, turns_only=turns_only)


def rotation_change(before: npt.ArrayLike, after: npt.ArrayLike, seq: str, *,
                    degrees: bool = False) -> npt.NDArray[np.float64]:
    """Return the angle of the rotation from each triplet of ``before`` to ``after``'s.

    ``4 * atan2(|q - p|, |q + p|)`` of their quaternions on one hemisphere: accurate for
    tiny angles too. ``before`` and ``after`` broadcast, shape (..., 3), sequence ``seq``
    (see Conventions); radians unless ``degrees``.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import rotation_change
    >>> float(rotation_change([0.0, 0, 0], [0.0, 0, 60], "xyz", degrees=True).round(9))
    60.0
    """
    sequence = parse_seq(seq)
    old = check_angles(before, "before")
    new = check_angles(after, "after")
    return _classify.rotation_change(old, new, sequence.text, bool(degrees))


@dataclass(frozen=True, eq=False)
class QuatRepair:
    """Quaternion keys given sign continuity, and what the sign flips did between keys.

    A player that interpolates the four components (glTF LINEAR and CUBICSPLINE, USD
    ``quath``/``quatf`` samples, Blender's quaternion curves) turns the long way round
    between ``q`` and a neighbour stored near ``-q``. The repair negates keys so that every
    step has a non-negative dot product (:func:`eulerfilter.unflip_quat`); every rotation
    stays the same. Shapes are for ``(frames, curves, 4)`` input; for
    ``(frames, 4)`` the ``curves`` axis is dropped. Steps are indexed by their later frame:
    row 0 of a per-step array is 0 (False).

    Attributes
    ----------
    before, values : ndarray, shape (frames, curves, 4)
        The keys as given and after the repair.
    flips : ndarray of bool, shape (frames, curves)
        Keys the repair negates.
    repaired_steps : ndarray of bool, shape (frames, curves)
        Frames whose step from the frame before changes (one key of the two negated).
    sweep_before, sweep_after : ndarray, shape (frames, curves)
        Degrees the component-wise interpolation sweeps into each frame, as stored and after.
    moves : ndarray, shape (frames, curves)
        Degrees of the rotation of each step (:func:`quat_angle`: the sign does not count).
    jumps : ndarray, shape (frames, curves)
        ``moves`` where it exceeds ``threshold`` (real jumps, kept as they are), 0 elsewhere.
    threshold : float or None
        The real-jump size used, degrees.

    Examples
    --------
    >>> found = repair_quaternions([[0, 0, 0, 1.0], [0, 0, 0, -1.0]])
    >>> found.flips.tolist(), found.sweep_before.tolist(), found.sweep_after.tolist()
    ([False, True], [0.0, 360.0], [0.0, 0.0])
    """

    before: np.ndarray
    values: np.ndarray
    flips: np.ndarray
    repaired_steps: np.ndarray
    sweep_before: np.ndarray
    sweep_after: np.ndarray
    moves: np.ndarray
    jumps: np.ndarray
    threshold: float | None


def repair_quaternions(quat: npt.ArrayLike, *,
                       threshold: float | None = REAL_JUMP_DEG) -> QuatRepair:
    """Repair quaternion keys along time (axis 0): sign continuity, and what it changed.

    Parameters
    ----------
    quat : array_like, shape (frames, 4) or (frames, curves, 4)
        Keys along time, either component order (scalar-last or scalar-first: nothing here
        depends on it); need not be unit (players normalise), must be finite and nonzero.
    threshold : float or None, optional
        Degrees: a step whose rotation moves more than this is reported as a real jump.
        Default ``REAL_JUMP_DEG``; None reports none.

    Returns
    -------
    QuatRepair

    Raises
    ------
    ValueError
        A wrong shape, a non-finite value or a zero quaternion (the message names the index),
        or a threshold that is not a positive number.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import repair_quaternions
    >>> keys = [[0, 0, 0, 1.0], [0, 0, 0.5, -0.866], [0, 0, 0.866, -0.5]]
    >>> found = repair_quaternions(keys)
    >>> found.flips.tolist(), found.values[1].tolist()
    ([False, True, True], [-0.0, -0.0, -0.5, 0.866])
    >>> np.round(found.sweep_before, 1).tolist(), np.round(found.sweep_after, 1).tolist()
    ([0.0, 300.0, 60.0], [0.0, 60.0, 60.0])
    """
    threshold = check_positive_finite(threshold, "threshold", "an angle", optional=True)
    before = np.asarray(quat, dtype=np.float64)
    if before.ndim not in (2, 3) or before.shape[-1] != 4:
        raise ValueError(f"quat: expected shape (frames, 4) or (frames, curves, 4), "
                         f"got {before.shape}")
    # unflip_quat checks finite and nonzero (naming the index) and makes each dot >= 0.
    values = unflip_quat(before, axis=0) if len(before) else before
    flips = (values != before).any(axis=-1)
    steps = np.zeros(before.shape[:-1])
    sweep_before, sweep_after, moves = steps.copy(), steps.copy(), steps.copy()
    if len(before) >= 2:
        sweep_before[1:] = np.rad2deg(_classify.quat_sweep(before[:-1], before[1:]))
        sweep_after[1:] = np.rad2deg(_classify.quat_sweep(values[:-1], values[1:]))
        unit = before / np.linalg.norm(before, axis=-1, keepdims=True)
        moves[1:] = np.rad2deg(_classify.quat_angle(unit[:-1], unit[1:]))
    repaired = np.zeros_like(flips)
    repaired[1:] = flips[1:] != flips[:-1]
    jumps = np.where(moves > threshold, moves, 0.0) if threshold is not None else steps
    return QuatRepair(before=before, values=values, flips=flips, repaired_steps=repaired,
                      sweep_before=sweep_before, sweep_after=sweep_after, moves=moves,
                      jumps=jumps, threshold=threshold)


def quat_angle(p: npt.ArrayLike, q: npt.ArrayLike, *,
               degrees: bool = False) -> npt.NDArray[np.float64]:
    """Return the angle of the rotation taking unit quaternion ``p`` to ``q`` (either sign).

    The one rotation-angle formula of the engine: ``4 * atan2(|q - p|, |q + p|)`` after
    putting ``q`` on ``p``'s hemisphere, accurate for tiny angles too (``arccos`` of a dot
    product loses half the digits there). Quaternions scalar-last, shape (..., 4).

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import quat_angle
    >>> half = np.deg2rad(60.0) / 2
    >>> p, q = [0, 0, 0, 1.0], [np.sin(half), 0, 0, -np.cos(half)]
    >>> round(float(quat_angle(p, q, degrees=True)), 9)
    60.0
    """
    angle = _classify.quat_angle(np.asarray(p, dtype=np.float64), np.asarray(q, dtype=np.float64))
    return np.rad2deg(angle) if degrees else angle


def advises(advice: tuple[str, float] | None, clearance: float | None,
            seq: str | None, *, wobbles: Mapping[str, float] | None = None) -> bool:
    """Tell whether order advice is worth acting on.

    Parameters
    ----------
    advice : (str, float) or None
        The advised order and its clearance from lock (degrees), as the reports keep it.
    clearance : float or None
        The curve's own clearance from lock in ``seq`` (degrees).
    seq : str or None
        The curve's order now.
    wobbles : mapping of str to float, optional
        :attr:`OrderAdvice.wobbles` where :func:`advise_order` ranked the orders by what a
        user sees: then the advice already weighs wobble, winding and clearance, and any
        other order it names is worth taking.

    Returns
    -------
    bool
        Without ``wobbles``: True when the advice names another order whose middle angle
        stays at least ``ADVICE_GAIN_DEG`` (5 degrees) farther from lock. With them: True
        when it names another order.

    Examples
    --------
    >>> from eulerfilter.repair import advises
    >>> advises(("XZY", 79.0), 8.0, "ZXY"), advises(("ZXY", 8.0), 8.0, "ZXY")
    (True, False)
    >>> advises(("XZY", 4.1), 8.3, "ZYX", wobbles={"ZYX": 6.3, "XZY": 0.4})
    True
    """
    if advice is None or clearance is None or advice[0] == seq:
        return False
    return wobbles is not None or advice[1] >= clearance + ADVICE_GAIN_DEG


def advise_order(angles: npt.ArrayLike, seq: str, *, degrees: bool = False,
                 threshold: float | None = None) -> OrderAdvice:
    """Return the rotation order a curve reads best in: what a user sees first, then lock.

    The rule behind the order advice of the command line and its automatic reorder
    (docs/reorder.md). An order is *read* the one same way for every order, ``seq``
    included: each rotation's canonical triplet in it, made continuous from frame 0 by
    :func:`eulerfilter.unroll`, then repaired (:func:`repair_curves`). A reading *shows*
    something when a step of it wobbles more than ``WOBBLE_DEG`` (5 degrees;
    :func:`eulerfilter.wobble`, real jumps aside) or its outer angles wind (both span more
    than 1.5 turns).

    - The curve repaired as given shows nothing and no order stays ``ADVICE_GAIN_DEG``
      farther from lock (:func:`eulerfilter.recommend_order`): ``seq`` is kept, nothing is
      read.
    - Else ``seq`` is read. If it shows something, every candidate order is read and the
      one that shows least is the base: not winding first, then the smallest worst wobble,
      then the largest clearance, then ``seq``; else ``seq`` is. The farthest order from
      lock that stays ``ADVICE_GAIN_DEG`` farther than the base and shows nothing wins;
      none: the base.

    Every reading depends on the rotations alone, so the rule is a fixed point: the curve
    rewritten in the advised order (the same rotations) reads the same in every order, and
    the advice names that order again.

    Parameters
    ----------
    angles : array_like, shape (frames, 3)
        One curve: triplets of ``seq`` in sequence order, time along axis 0; radians unless
        ``degrees``.
    seq : str
        Three letters, scipy's rule: lowercase = extrinsic (``"xyz"``:
        ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
        ``R = Rz(a) @ Rx(b) @ Ry(c)``). The candidates are those of
        :func:`eulerfilter.recommend_order`.
    degrees : bool, optional
        Angles, ``threshold`` and the results in degrees.
    threshold : float, optional
        A one-frame rotation change above it is a real jump (default 30 degrees).

    Returns
    -------
    OrderAdvice
        ``seq`` is the order advised (``seq`` itself when none is worth it, or, where nothing
        was read in another order, the order of largest clearance, as
        :func:`eulerfilter.recommend_order`); ``wobbles`` the worst repaired wobble of
        every order read (None where none was: then :func:`advises` weighs clearance alone),
        ``winding`` those that wind.

    Examples
    --------
    A forearm keyed in ZYX spins fast about its parent's x axis (28 degrees a frame), its
    Y angle at 81 degrees, then tours slowly through poses near lock in every other order.
    ZYX stays farthest from lock (9 degrees), yet its repaired curve wobbles 7 degrees
    between keys; ZXY reads the spin on one angle:

    >>> import numpy as np
    >>> from eulerfilter import recommend_order, reorder, unroll
    >>> from eulerfilter.repair import advise_order
    >>> spin = np.stack([np.arange(7) * 28.0, np.full(7, 81.0), np.zeros(7)], -1)  # XYZ
    >>> spin = reorder(spin, "XYZ", "ZYX", degrees=True)
    >>> keys = np.vstack([spin[-1], [90, 0, 93], [87, 0, 0], [0, 0, -87]])
    >>> tour = np.vstack([np.linspace(a, b, 60)[1:] for a, b in zip(keys[:-1], keys[1:])])
    >>> arm = unroll(np.vstack([spin, tour]), "ZYX", degrees=True)
    >>> recommend_order(arm, "ZYX", degrees=True).seq
    'ZYX'
    >>> advice = advise_order(arm, "ZYX", degrees=True)
    >>> advice.seq, round(advice.wobbles["ZYX"], 1), round(advice.wobbles["ZXY"], 1)
    ('ZXY', 7.0, 0.1)
    """
    curves, single = _as_curves(angles, "angles")
    if not single:
        raise ValueError(f"angles: expected one curve, shape (frames, 3), got shape "
                         f"{curves.shape}")
    sequence = parse_seq(seq)
    threshold, _ = _options(degrees, threshold, None)
    return _advise(curves[:, 0], sequence, bool(degrees), threshold, None)


def _advise(curve, seq, degrees, threshold, shown) -> OrderAdvice:
    """:func:`advise_order` of one (frames, 3) curve; ``shown``: its (wobble, winds) in seq.

    ``shown`` (the file's own repair; None: read it) only decides whether anything is read:
    a curve that shows nothing with no order ``ADVICE_GAIN_DEG`` farther from lock keeps its
    order. Every order ranked, the curve's own included, is read one way
    (:func:`_read_in`), from the rotations alone, so the ranking does not depend on the
    branch the file's triplets are on: from the advised order the same orders are read
    alike, and the rule names it again (docs/reorder.md, the fixed point).
    """
    advice = recommend_order(curve, seq.text, degrees=degrees)
    if curve.shape[0] < 2:  # no step: nothing can show between keys
        return advice
    period, scale = _unit(degrees)
    gain, bar = ADVICE_GAIN_DEG * scale, WOBBLE_DEG * scale
    read: dict[str, tuple[float, bool]] = {}  # order -> (worst wobble, winds) once repaired

    def shows(order: str) -> bool:
        if order not in read:
            read[order] = _read_in(curve, seq, order, degrees, threshold, period)
        return read[order][0] > bar or read[order][1]

    clearances = advice.clearances
    if shown is None:
        shown = _read_in(curve, seq, seq.text, degrees, threshold, period)
    if not (shown[0] > bar or shown[1]) and clearances[advice.seq] < clearances[seq.text] + gain:
        return advice  # nothing shows, no order much farther from lock: nothing to read
    base = seq.text
    if shows(base):
        for order in clearances:
            shows(order)
        base = _least_shown(read, clearances, seq.text)
    # Farther from lock by the gain and showing nothing wins over base, the farthest first:
    # then the curve rewritten in the advice is not advised again.
    farther = sorted((o for o in clearances if clearances[o] >= clearances[base] + gain),
                     key=lambda o: (-clearances[o], o != seq.text))
    best = next((o for o in farther if not shows(o)), base)
    return advice._replace(seq=best, clearance=clearances[best],
                           wobbles={o: read[o][0] for o in read},
                           winding=tuple(o for o in read if read[o][1]))


def _least_shown(read: dict, clearances: dict, own: str) -> str:
    """Return the order that shows least: not winding, least wobble, most clearance, ``own``."""
    return min(clearances, key=lambda o: (read[o][1], read[o][0], -clearances[o], o != own))


def _read_in(curve, seq, order, degrees, threshold, period) -> tuple[float, bool]:
    """(worst wobble, winds) of ``curve`` read in ``order`` and repaired there.

    The one reading of every order, ``seq`` included: each rotation's canonical triplet in
    ``order``, made continuous from frame 0 (as the formats rewrite a reordered curve), then
    repaired. It depends on the rotations only, not on the branch of the triplets given.
    """
    target = parse_seq(order)
    values = unroll(reorder(curve[:, None], seq.text, order, degrees=degrees), order, axis=0,
                    degrees=degrees)
    values = _values(values, target, degrees, threshold, None, False)
    wobbles = _classify.worst_wobbles(values, target, degrees, threshold)
    return float(wobbles[0]), bool(_winding(values, period)[0])


def _winding(values: np.ndarray, period: float) -> np.ndarray:
    """Per curve of (frames, curves, 3): both outer angles span more than ``WIND_DEG``."""
    spans = np.ptp(values[:, :, [0, 2]], axis=0)
    return (spans > WIND_DEG / 360.0 * period).all(axis=1)


def lock_distance(middle: npt.ArrayLike, seq: str, *,
                  degrees: bool = False) -> npt.NDArray[np.float64]:
    """Return how far each middle angle is from the nearer gimbal lock, modulo a turn.

    Locks: Tait-Bryan ``b = +-pi/2``, proper Euler ``b = 0`` or ``pi``.

    Examples
    --------
    >>> from eulerfilter.repair import lock_distance
    >>> lock_distance([85.0, -100.0, 450.0], "ZXY", degrees=True)
    array([ 5., 10.,  0.])
    """
    sequence = parse_seq(seq)
    period = _unit(bool(degrees))[0]
    return _classify.lock_distance(np.asarray(middle, dtype=np.float64), sequence, period)


def worst_wobble(angles: npt.ArrayLike, seq: str, *, degrees: bool = False,
                 threshold: float | None = None) -> npt.NDArray[np.float64]:
    """Return per curve the largest wobble of a step that is not a real jump.

    ``angles`` (frames, curves, 3) in sequence order; see :func:`eulerfilter.wobble`.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter.repair import worst_wobble
    >>> wrap = np.array([[[170.0, 0, 0]], [[-170, 0, 0]]])
    >>> worst_wobble(wrap, "xyz", degrees=True, threshold=90.0).round(6)
    array([180.])
    """
    curves, _ = _as_curves(angles, "angles")
    threshold, _ = _options(degrees, threshold, None)
    return _classify.worst_wobbles(curves, parse_seq(seq), bool(degrees), threshold)
