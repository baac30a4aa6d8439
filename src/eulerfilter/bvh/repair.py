"""Repair a BVH motion: the one computation behind both ``eulerfilter fix`` and ``check``.

Per joint with three rotation channels, :func:`eulerfilter.unroll` with the joint's own
``seq`` (``Zrotation Xrotation Yrotation`` is ``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``, angles
in channel order, uppercase = intrinsic): every frame becomes the equivalent triplet nearest
the previous one, which removes 360-degree wraps and 180-degree branch flips without changing
any rotation. Joints with one or two rotation channels get whole-turn unwrapping only. Changed
values are written in their token's own style with as many decimals as needed to keep each
joint-frame's rotation within ``ROTATION_TOL_DEG``; a value whose text would not change is not
a change. The written file is its own repair (``fix`` is idempotent): where rounding to the
token's style would change which triplet is nearest, the value gets more decimals.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._bounds import _allowed_turns, bounds_violation, check_bounds
from .._checks import check_positive_finite
from .._equivalents import apply_turns, lock_distances, other_branch
from .._jumps import real_jump_angles, rotation_angle
from .._seq import parse_seq
from ..closest import closest_euler
from ..conversions import euler_to_quat
from ..measures import recommend_order, wobble
from ..unroll import unroll, unwrap_angles
from .._natural import keep_own_reading
from .channels import padded_seq
from .model import Motion
from .numbers import MAX_EXTRA_DECIMALS, format_tokens
from .reorder import reorder_joints

#: Largest rotation change (degrees) a rewritten joint-frame may show against the input.
ROTATION_TOL_DEG = 1e-6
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

_TURN_TOL = 1e-6  # degrees: a difference this close to whole turns is a wrap, not a flip
_FIXED_STEP_DEG = 60.0  # below this per-channel step (and off lock) a curve is already unrolled
_LOCK_GUARD_DEG = 1e-6  # wider than unroll's lock_tol (1e-9 rad = 5.7e-8 degrees)
_HALF_TURN_SAFE = 179.0  # unwrap_angles leaves every step of at most half a turn as it is
_SETTLE_ROUNDS = 4  # renders tried until the output is its own repair (ties: see _render)


@dataclass(frozen=True)
class JointReport:
    """What the repair does to one joint, and what it must leave alone.

    Attributes
    ----------
    name, seq : str, str or None
        The joint and its rotation sequence (None for one or two rotation channels).
    wrap_frames : tuple of int
        Frames whose rotation values change by whole turns only (360-degree wraps).
    flip_frames : tuple of int
        Frames moved to the other branch ``(a + 180, 180 - b, c + 180)`` (or along the
        gimbal-lock continuum): 180-degree flips.
    repaired_steps : tuple of int
        Frames ``f`` whose step from ``f - 1`` changes: the discontinuities removed.
    changed_channels : int
        Rotation channels of this joint with at least one changed value.
    real_jumps : tuple of (int, float)
        ``(frame, degrees)`` where the rotation itself moves more than the threshold from the
        previous frame (marker swap, spliced T-pose). The jump stays; such a frame leaves its
        own branch only for one nearer by more than the jump (see ``unroll``'s
        ``jump_threshold``).
    near_lock_frames : tuple of int
        Frames whose middle angle is within the lock margin of gimbal lock (+-90 degrees:
        a BVH joint's three rotation channels name three different axes, a Tait-Bryan order).
    worst_step_before, worst_step_after : float
        Largest one-frame change of any rotation channel, degrees, before and after.
    limited : bool
        The joint has limits (``repair(..., limits=)``).
    outside_frames : tuple of int
        Frames whose input values lie outside the joint's limits.
    unreachable_frames : tuple of int
        Frames where no equivalent triplet (no whole turn, for one or two channels) is inside
        the limits: the repair leaves them as close to the limits as it can, and only there.
    worst_wobble_before, worst_wobble_after : float
        Largest wobble (:func:`eulerfilter.wobble`, degrees) of a step that is not a real
        jump, before and after: how far a DCC's component-wise interpolation strays from the
        rotation halfway between the keys.
    lock_clearance : float or None
        Three channels: the smallest distance (degrees) of the input's middle angle from
        gimbal lock over the take.
    winds : bool
        Both outer angles of the repaired curve span more than ``WIND_DEG`` (1.5 turns):
        near lock they wind against each other. (A spin about one axis winds one angle,
        which is how it should read.)
    advice : tuple of (str, float) or None
        For a joint near lock or winding: the order whose middle angle stays farthest from
        lock (:func:`eulerfilter.recommend_order`, six Tait-Bryan orders) and how far,
        degrees. It may be the joint's own order.
    reordered_from : str or None
        The joint's order in the file, where the repair was given another one
        (:func:`eulerfilter.bvh.reorder_joints`).
    """

    name: str
    seq: str | None
    wrap_frames: tuple[int, ...]
    flip_frames: tuple[int, ...]
    repaired_steps: tuple[int, ...]
    changed_channels: int
    real_jumps: tuple[tuple[int, float], ...]
    near_lock_frames: tuple[int, ...]
    worst_step_before: float
    worst_step_after: float
    limited: bool = False
    outside_frames: tuple[int, ...] = ()
    unreachable_frames: tuple[int, ...] = ()
    worst_wobble_before: float = 0.0
    worst_wobble_after: float = 0.0
    lock_clearance: float | None = None
    winds: bool = False
    advice: tuple[str, float] | None = None
    reordered_from: str | None = None

    @property
    def advised(self) -> bool:
        """Near lock or winding, with an order at least ``ADVICE_GAIN_DEG`` farther from it."""
        return (self.advice is not None and self.lock_clearance is not None
                and self.advice[0] != self.seq
                and self.advice[1] >= self.lock_clearance + ADVICE_GAIN_DEG)

    @property
    def changed_frames(self) -> tuple[int, ...]:
        """Every frame with a changed value, sorted."""
        return tuple(sorted(self.wrap_frames + self.flip_frames))


@dataclass(frozen=True, eq=False)
class RepairResult:
    """The repaired motion and the report of what changed.

    Attributes
    ----------
    original : Motion
        The input.
    motion : Motion
        The output: same hierarchy and bytes except the changed rotation values; its
        ``values`` are exactly what its text reads back as.
    changed : ndarray of bool, shape (frames, channels)
        The values whose text changes.
    joints : tuple of JointReport
        One report per joint, in file order.
    threshold, lock_margin : float
        Degrees used for real jumps and near-lock frames.
    reordered : tuple of (str, str, str)
        ``(joint, old order, new order)`` for each joint given another rotation order
        (``repair(..., orders=)``). Then ``original`` is the motion with those joints
        rewritten in their new order (the repair's input) and ``source`` the file as read;
        ``changed`` marks every value of a reordered joint whose text changed.
    source : Motion or None
        The motion as given, before any reordering (None: same as ``original``).
    """

    original: Motion
    motion: Motion
    changed: np.ndarray
    joints: tuple[JointReport, ...]
    threshold: float
    lock_margin: float
    reordered: tuple[tuple[str, str, str], ...] = ()
    source: Motion | None = None

    @property
    def needs_fix(self) -> bool:
        """True if any value changes (what ``eulerfilter check`` exits 1 for)."""
        return bool(self.changed.any()) or bool(self.reordered)

    @property
    def data(self) -> bytes:
        """The repaired file's bytes."""
        return self.motion.data


def repair(motion: Motion, *, threshold=REAL_JUMP_DEG, lock_margin=LOCK_MARGIN_DEG, limits=None,
           orders=None):
    r"""Remove 360-degree wraps and 180-degree flips from every joint of a motion.

    Parameters
    ----------
    motion : Motion
        From :func:`read_bvh` or :func:`parse_bvh`. Each joint's ``seq`` comes from its
        channels: ``Zrotation Xrotation Yrotation`` is ``"ZXY"``, ``R = Rz(a) @ Rx(b) @ Ry(c)``
        with angles in channel order (uppercase = intrinsic).
    threshold : float, optional
        Degrees: a one-frame rotation change above it is reported as a real jump.
    lock_margin : float, optional
        Degrees: a middle angle this close to +-90 is reported as near gimbal lock.
    limits : mapping of str to array_like, optional
        Joint limits: joint name -> per rotation channel ``[low, high]`` in degrees, in the
        joint's channel order (shape (3, 2) for three channels, (n, 2) for n), ``-inf`` /
        ``inf`` (or None) where unlimited. A three-channel joint with limits becomes the
        best curve inside them (``unroll(..., bounds=)``: least violation, then least total
        length, frame 0 the triplet inside them closest to its own; ``threshold`` does not
        steer it); one with fewer channels is unwrapped and
        each value moved by whole turns into its range where one fits (the turn nearest the
        unwrapped curve, anchored at frame 0). Rotations stay as they are. With ``orders``,
        the channel order is each joint's new one.
    orders : mapping of str to str, optional
        Joint name -> another rotation order (``"XZY"``), applied first by
        :func:`reorder_joints`: the joint's CHANNELS line and values are rewritten in that
        order (every rotation kept), then repaired like any joint. :func:`order_advice`
        tells which order keeps a joint farthest from gimbal lock.

    Returns
    -------
    RepairResult
        The repaired motion (bytes identical to the input except changed rotation values,
        written in their token's style with enough decimals that each joint-frame's rotation
        stays within ``ROTATION_TOL_DEG`` of the input) and per-joint reports.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 3\nFrame Time: 0.01\n"
    ...                    "170.0 10.0 0.0\n-175.0 10.0 0.0\n-20.0 170.0 -170.0\n")
    >>> result = repair(motion)
    >>> result.motion.values
    array([[170., 10.,  0.],
           [185., 10.,  0.],
           [160., 10., 10.]])
    >>> result.joints[0].wrap_frames, result.joints[0].flip_frames
    ((1,), (2,))
    >>> print(result.data.decode().splitlines()[-1])
    160.0 10.0 10.0

    With limits (Zrotation in [-180, 180], Yrotation in [-90, 90]) frame 1 keeps its text
    and frame 2, outside the limits in the file, is moved inside:

    >>> limited = repair(motion, limits={"Hips": [[-180, 180], [-90, 90], None]})
    >>> limited.motion.values
    array([[ 170.,   10.,    0.],
           [-175.,   10.,    0.],
           [ 160.,   10.,   10.]])
    >>> limited.joints[0].outside_frames, limited.joints[0].unreachable_frames
    ((2,), ())
    """
    if not isinstance(motion, Motion):
        raise TypeError(
            f"motion: expected a Motion (from parse_bvh or read_bvh), got {type(motion).__name__}"
        )
    threshold = check_positive_finite(threshold, "threshold", "number of degrees")
    lock_margin = check_positive_finite(lock_margin, "lock_margin", "number of degrees")
    source = motion
    reordered: tuple = ()
    if orders:
        motion, reordered = reorder_joints(motion, orders)
    layout = _Layout(motion, _check_limits(motion, limits))
    target = _targets(motion, layout, threshold)
    for _ in range(_SETTLE_ROUNDS):
        fixed, changed, data, spans, proposal = _render(motion, layout, target, threshold)
        if proposal is None:
            break
        target = proposal
    fixed.flags.writeable = False
    changed.flags.writeable = False
    repaired = _with_values(motion, fixed, data, spans)
    reports = _reports(motion, layout, fixed, changed, threshold, lock_margin)
    if reordered:
        changed = changed | (fixed != source.values)
        changed.flags.writeable = False
        reports = _as_in_source(source, reports, {name: seq for name, seq, _ in reordered},
                                threshold)
        return RepairResult(motion, repaired, changed, reports, threshold, lock_margin,
                            reordered, source)
    return RepairResult(motion, repaired, changed, reports, threshold, lock_margin)


def _with_values(motion: Motion, values: np.ndarray, data: bytes, spans: np.ndarray) -> Motion:
    """Return the motion with new frame values, bytes and frame spans (same hierarchy)."""
    return Motion(
        joints=motion.joints,
        values=values,
        frame_time=motion.frame_time,
        source=motion.source,
        data=data,
        data_start=motion.data_start,
        frame_spans=spans,
        frame_lines=motion.frame_lines,
        warnings=motion.warnings,
    )


class _Layout:
    """Where each joint's rotation sits in the frame table, grouped for whole-table work.

    ``padded`` holds, per joint, its rotation columns padded to three with the index of an
    all-zero column appended to the table (:meth:`padded_values`), so that joints with one or
    two rotation channels read as three-angle triplets of their :func:`padded_seq`.
    """

    def __init__(self, motion: Motion, bounds: np.ndarray | None = None):
        joints = motion.joints
        if bounds is None:
            bounds = np.tile([-np.inf, np.inf], (len(joints), 3, 1))
        #: Per joint, (3, 2) degrees per rotation channel (padded rows unlimited).
        self.bounds = bounds
        self.limited = np.isfinite(bounds).any(axis=(1, 2))
        self.count = len(joints)
        self.zero = motion.channel_count  # the appended zero column
        pad = (self.zero,) * 3
        self.padded = np.array(
            [(j.rotation_columns + pad)[:3] for j in joints], dtype=np.intp
        ).reshape(self.count, 3)
        self.owner = np.full(motion.channel_count, -1, dtype=np.intp)
        columns = np.fromiter(
            (c for j in joints for c in j.columns), dtype=np.intp, count=motion.channel_count
        )
        self.owner[columns] = np.repeat(np.arange(self.count), [len(j.columns) for j in joints])
        self.by_padded_seq: dict[str, list[int]] = {}
        seqs: dict[tuple[str, ...], str] = {}
        for joint in joints:
            if joint.rotation_columns:
                if joint.channels not in seqs:
                    seqs[joint.channels] = padded_seq(joint.channels)
                self.by_padded_seq.setdefault(seqs[joint.channels], []).append(joint.index)

    def padded_values(self, values: np.ndarray) -> np.ndarray:
        """``values`` with the zero column appended."""
        return np.concatenate([values, np.zeros((values.shape[0], 1))], axis=1)


def _targets(motion: Motion, layout: _Layout, threshold: float, only=None) -> np.ndarray:
    """Return the repaired values before rendering: ``unroll`` or ``unwrap_angles``.

    Joints with limits go first (a single frame too is moved inside them); ``only``: indices
    of the joints to compute (the others keep their values).
    """
    values = motion.values
    target = values.copy()
    for seq, (columns, bounds) in _limited_groups(motion, layout, only, True).items():
        # Frame 0 is anchored to itself (its closest triplet inside the limits), so that a
        # take that starts inside them starts as the file has it; with the jump rule, a joint
        # the ordinary repair keeps inside its limits is repaired as without limits.
        angles = values[:, columns]
        target[:, columns] = unroll(angles, seq, axis=0, degrees=True, bounds=bounds,
                                    reference=angles[0] if len(angles) else None,
                                    jump_threshold=threshold)
    limited_partial = [
        j for j in motion.joints
        if j.seq is None and j.rotation_columns and layout.limited[j.index]
        and (only is None or j.index in only)
    ]
    if limited_partial:
        columns = [c for j in limited_partial for c in j.rotation_columns]
        bounds = np.concatenate(
            [layout.bounds[j.index, : len(j.rotation_columns)] for j in limited_partial]
        )
        target[:, columns] = _partial_within(values[:, columns], bounds)
    if motion.frame_count < 2:
        return target
    free = np.flatnonzero(~layout.limited).tolist()
    only = set(free) if only is None else set(only) & set(free)
    for seq, columns in _three_channel_groups(motion, only).items():
        # Across a real jump nearness cannot tell a flip from motion: the branch nearest
        # the pose before a spliced T-pose or a marker swap would carry the rest of the
        # take onto the other branch, so jumps get unroll's jump rule.
        target[:, columns] = unroll(
            values[:, columns], seq, axis=0, degrees=True, jump_threshold=threshold
        )
        for index in range(columns.shape[0]):
            target[:, columns[index]] = keep_own_reading(
                values[:, columns[index]], target[:, columns[index]], seq, degrees=True,
                margin=LOCK_MARGIN_DEG, threshold=threshold, bar=WOBBLE_DEG)
    partial = [
        c
        for j in motion.joints
        if j.seq is None and (only is None or j.index in only)
        for c in j.rotation_columns
    ]
    if partial:
        # unwrap_angles only moves a curve with a step over half a turn.
        steps = np.abs(np.diff(values[:, partial], axis=0)).max(axis=0)
        partial = [c for c, step in zip(partial, steps, strict=True) if step > _HALF_TURN_SAFE]
    if partial:
        target[:, partial] = unwrap_angles(values[:, partial], axis=0, degrees=True)
    return target


def _check_limits(motion: Motion, limits) -> np.ndarray | None:
    """Validate ``limits``; return per joint (3, 2) degrees (padded rows unlimited) or None."""
    if limits is None:
        return None
    if not hasattr(limits, "items"):
        raise TypeError(
            "limits: expected a mapping of joint name to per-channel [low, high], got "
            f"{type(limits).__name__}"
        )
    by_name: dict[str, list] = {}
    for joint in motion.joints:
        by_name.setdefault(joint.name, []).append(joint)
    bounds = np.tile([-np.inf, np.inf], (len(motion.joints), 3, 1))
    for name, value in limits.items():
        if name not in by_name:
            raise ValueError(f"limits: no joint named {name!r} in {motion.source}")
        for joint in by_name[name]:
            _set_limits(bounds, joint, name, value)
    return bounds


def _set_limits(bounds: np.ndarray, joint, name: str, value) -> None:
    """Validate one joint's limits into its row of ``bounds``."""
    count = len(joint.rotation_columns)
    if count == 0:
        raise ValueError(f"limits[{name!r}]: the joint has no rotation channels")
    rows = value
    if count < 3:
        array = np.asarray(value, dtype=object)
        if array.shape[:1] != (count,):
            raise ValueError(
                f"limits[{name!r}]: expected {count} [low, high] pairs (one per rotation "
                f"channel), got {value!r}"
            )
        rows = list(value) + [None] * (3 - count)
    try:
        bounds[joint.index] = check_bounds(rows)
    except (TypeError, ValueError) as error:
        raise type(error)(f"limits[{name!r}]: {error}") from None


def _limited_groups(motion: Motion, layout: _Layout, only=None, skip_fixed=False):
    """Per seq, rotation columns (joints, 3) and bounds (joints, 3, 2) of limited joints.

    ``skip_fixed``: leave out the joints the bounded ``unroll`` would return as they are:
    inside their limits at every frame and a fixed point of the closest-step rule (see
    :func:`_three_channel_groups`: every step under ``_FIXED_STEP_DEG``, off lock). Their
    path has no violation and each step is the shortest, so no other path is as good.
    """
    joints = [
        joint for joint in motion.joints
        if joint.seq is not None and layout.limited[joint.index]
        and (only is None or joint.index in only)
    ]
    if skip_fixed and joints and motion.frame_count >= 1:
        columns = np.array([j.rotation_columns for j in joints], dtype=np.intp)
        angles = motion.values[:, columns]  # (frames, joints, 3)
        bounds = layout.bounds[[j.index for j in joints]]
        moving = (bounds_violation(angles, bounds) > 0).any(axis=(0, 2))
        if motion.frame_count >= 2:
            moving |= np.abs(np.diff(angles, axis=0)).max(axis=(0, 2)) >= _FIXED_STEP_DEG
        moving |= (_lock_distance(angles[:, :, 1]) <= _LOCK_GUARD_DEG).any(axis=0)
        joints = [j for j, keep in zip(joints, moving.tolist(), strict=True) if keep]
    groups: dict[str, list] = {}
    for joint in joints:
        groups.setdefault(joint.seq, []).append(joint)
    return {
        seq: (np.array([j.rotation_columns for j in members], dtype=np.intp),
              layout.bounds[[j.index for j in members]])
        for seq, members in groups.items()
    }


def _partial_turns(values: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whole turns putting one- or two-channel curves inside ``bounds``, and what is left.

    ``values`` (frames, n) degrees, ``bounds`` (n, 2). The curves are unwrapped, then each
    value takes, among the turns of least violation, the one nearest the unwrapped curve
    shifted as its frame 0 needs (so a repaired curve is its own repair). Returns the turns
    relative to ``values`` and the violation no turn removes.
    """
    unwrapped = unwrap_angles(values, axis=0, degrees=True)
    turns = np.round((unwrapped - values) / 360.0)
    low, high = bounds[:, 0], bounds[:, 1]
    klo, khi, violation = _allowed_turns(unwrapped, low, high, 360.0)
    anchor = np.clip(0.0, klo[0], khi[0])
    extra = np.clip(anchor, klo, khi)
    return turns + extra, violation


def _partial_within(values: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """One- and two-channel curves unwrapped and moved by whole turns into ``bounds``."""
    if values.shape[0] == 0:
        return values.copy()
    turns, _ = _partial_turns(values, bounds)
    return apply_turns(values, turns, 360.0)


def _three_channel_groups(motion: Motion, only=None) -> dict[str, np.ndarray]:
    """Rotation columns, shape (joints, 3), of the three-channel joints sharing each seq.

    A joint whose curve is already a fixed point of ``unroll`` is left out (unroll would
    return it bit-identical): every channel step is under ``_FIXED_STEP_DEG`` and no middle
    angle is near lock. Then any other triplet of the same rotation is farther from the
    previous frame: the other branch moves both outer angles by 180 (at least
    ``2 * (180 - 60) = 240`` more than the step's ``3 * 60 = 180``), a whole turn adds at
    least ``360 - 60``, and away from lock there is no continuum. ``only``: joint indices to
    consider (all if None).
    """
    joints = [j for j in motion.joints if j.seq is not None and (only is None or j.index in only)]
    if not joints or motion.frame_count < 2:
        return {}
    columns = np.array([j.rotation_columns for j in joints], dtype=np.intp)
    angles = motion.values[:, columns]  # (frames, joints, 3)
    big_step = np.abs(np.diff(angles, axis=0)).max(axis=(0, 2)) >= _FIXED_STEP_DEG
    near_lock = (_lock_distance(angles[:, :, 1]) <= _LOCK_GUARD_DEG).any(axis=0)
    groups: dict[str, list[tuple[int, ...]]] = {}
    for joint, active in zip(joints, big_step | near_lock, strict=True):
        if active:
            groups.setdefault(joint.seq, []).append(joint.rotation_columns)
    return {seq: np.array(cols, dtype=np.intp) for seq, cols in groups.items()}


def rotation_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the angle in degrees of the rotation taking unit quaternion ``p`` to ``q``.

    Examples
    --------
    >>> import numpy as np
    >>> half = np.deg2rad(60.0) / 2
    >>> round(float(rotation_distance(np.array([0, 0, 0, 1.0]),
    ...                               np.array([np.sin(half), 0, 0, -np.cos(half)]))), 9)
    60.0
    """
    return np.rad2deg(rotation_angle(p, q))


def _render(motion: Motion, layout: _Layout, target: np.ndarray, threshold: float):
    """Write the changed values as text; return values, changed mask, bytes and frame spans.

    Each changed value is written in its token's style, with more decimals where the
    joint-frame's rotation would otherwise move by more than ``ROTATION_TOL_DEG``, and where
    the rounded text would not be a fixed point of the repair: rounding moves a value, and
    near a lock or a tie the moved value may have another nearest triplet (a second repair
    would change it again). So the written output is repaired once more, and the values of
    every joint-frame that would change (with the frame before it) get one more decimal,
    until the output is its own repair. Where every value is exact already and the second
    repair still differs, it broke a tie (a step of exactly half a turn) the other way; its
    values are returned as ``proposal`` (None once settled) for the caller to render instead.
    """
    values = motion.values
    frames, columns = np.nonzero(target != values)
    if frames.size == 0:
        unchanged = np.zeros(values.shape, dtype=bool)
        return values.copy(), unchanged, motion.data, motion.frame_spans, None
    token_starts, token_ends = _token_spans(motion, int(frames.min()), int(frames.max()))
    first = int(frames.min()) * motion.channel_count
    where = frames * motion.channel_count + columns - first
    starts, ends = token_starts[where].tolist(), token_ends[where].tolist()
    originals = [motion.data[s:e] for s, e in zip(starts, ends, strict=True)]
    wanted = target[frames, columns]
    owner = layout.owner[columns]
    keys = frames * layout.count + owner  # joint-frame of every changed value
    extra = np.zeros(frames.size, dtype=np.intp)
    changed_joints = set(np.unique(owner).tolist())
    proposal = None
    while True:
        texts, fixed = _write(motion, layout, frames, columns, originals, wanted, extra, keys)
        same = np.array([new == old for new, old in zip(texts, originals, strict=True)])
        fixed[frames[same], columns[same]] = values[frames[same], columns[same]]
        data, spans = _splice(motion.data, motion.frame_spans, frames, starts, ends, texts, same)
        written = _with_values(motion, fixed, data, spans)
        again = _targets(written, layout, threshold, only=changed_joints)
        moved_frames, moved_columns = np.nonzero(again != fixed)
        if moved_frames.size == 0:
            break
        # Text the second repair would write for them: unchanged text is no change.
        moved = _moved_keys(written, layout, again, moved_frames, moved_columns)
        if moved.size == 0:
            break
        # The culprit is a rounded value of that joint-frame or of the frame before; values
        # whose text reads back exactly as wanted cannot be it.
        open_ = (fixed[frames, columns] != wanted) & (extra <= MAX_EXTRA_DECIMALS)
        retry = open_ & np.isin(keys, moved)
        if not retry.any():
            retry = open_ & np.isin(keys, moved - layout.count)
        if not retry.any():
            # Widen to the joints' other changed values (an earlier frame's rounding).
            retry = open_ & np.isin(owner, np.unique(moved % layout.count))
            if not retry.any():
                # Every value is exact: the second repair breaks a tie (a step of exactly
                # half a turn) the other way. Its choice is as near; the caller adopts it.
                proposal = again
                break
        extra[retry] += 1
    changed = np.zeros(values.shape, dtype=bool)
    changed[frames[~same], columns[~same]] = True
    return fixed, changed, data, spans, proposal


def _write(motion, layout, frames, columns, originals, wanted, extra, keys):
    """Texts and read-back values of the changed tokens; raises ``extra`` where rotations drift.

    A joint-frame whose rotation moves by more than ``ROTATION_TOL_DEG`` gets one more decimal
    on each of its changed values whose text does not read back exactly.
    """
    values = motion.values
    fixed = values.copy()
    texts = list(originals)
    pending = np.arange(frames.size)
    while pending.size:
        chosen = pending.tolist()
        written = format_tokens(
            wanted[pending].tolist(), [originals[i] for i in chosen], extra[pending].tolist()
        )
        for i, text in zip(chosen, written, strict=True):
            texts[i] = text
        fixed[frames[pending], columns[pending]] = np.array(written, dtype="S").astype(float)
        bad = _drifted(layout, values, fixed, keys[pending])
        inexact = fixed[frames, columns] != wanted
        retry = np.isin(keys, bad) & inexact & (extra <= MAX_EXTRA_DECIMALS)
        extra[retry] += 1
        pending = np.flatnonzero(retry)
    return texts, fixed


def _moved_keys(written: Motion, layout: _Layout, again, moved_frames, moved_columns):
    """Joint-frames whose text a repair of ``written`` would change."""
    token_starts, token_ends = _token_spans(
        written, int(moved_frames.min()), int(moved_frames.max())
    )
    first = int(moved_frames.min()) * written.channel_count
    where = moved_frames * written.channel_count + moved_columns - first
    tokens = [written.data[s:e] for s, e in zip(token_starts[where], token_ends[where],
                                                 strict=True)]
    texts = format_tokens(again[moved_frames, moved_columns].tolist(), tokens,
                          [0] * len(tokens))
    differs = np.array([new != old for new, old in zip(texts, tokens, strict=True)])
    keys = moved_frames * layout.count + layout.owner[moved_columns]
    return np.unique(keys[differs])


def _token_spans(motion: Motion, first: int, last: int) -> tuple[np.ndarray, np.ndarray]:
    """Byte offsets of every token in frames ``first..last``, in frame-major order.

    The parser guarantees exactly ``channel_count`` tokens per frame line and nothing else
    between them, so token ``c`` of frame ``f`` is item ``(f - first) * channel_count + c``.
    """
    begin, end = int(motion.frame_spans[first, 0]), int(motion.frame_spans[last, 1])
    # Validated frame lines hold only number bytes (all >= b"+") and ASCII whitespace (<= b" ").
    space = np.frombuffer(motion.data, dtype=np.uint8, count=end - begin, offset=begin) <= 32
    # Positions where space and text alternate; they come in (start, end) pairs once the
    # region is padded with space on both sides.
    edges = np.flatnonzero(space[1:] != space[:-1]) + 1
    if not space[0]:
        edges = np.concatenate([[0], edges])
    if not space[-1]:
        edges = np.concatenate([edges, [space.size]])
    return edges[0::2] + begin, edges[1::2] + begin


def _drifted(layout: _Layout, values, fixed, keys) -> np.ndarray:
    """Keys ``frame * joints + joint`` (of ``keys``) whose rotation moved too far."""
    keys = np.unique(keys)
    frames, joints = np.divmod(keys, layout.count)
    before = layout.padded_values(values)
    after = layout.padded_values(fixed)
    bad = []
    for seq, members in layout.by_padded_seq.items():
        mine = np.isin(joints, members)
        if not mine.any():
            continue
        rows, cols = frames[mine][:, None], layout.padded[joints[mine]]
        distance = rotation_distance(
            euler_to_quat(before[rows, cols], seq, degrees=True),
            euler_to_quat(after[rows, cols], seq, degrees=True),
        )
        bad.append(keys[mine][distance > ROTATION_TOL_DEG])
    return np.concatenate(bad) if bad else np.zeros(0, dtype=np.intp)


def _splice(data, spans, frames, starts, ends, texts, same):
    """Return new file bytes with the changed tokens replaced, and the new frame spans."""
    keep = np.asarray(same, dtype=bool)
    if keep.all():
        return data, spans
    order = np.argsort(np.asarray(starts)[~keep], kind="stable")
    chosen = np.flatnonzero(~keep)[order].tolist()
    pieces = []
    cursor = 0
    for i in chosen:
        pieces.append(data[cursor : starts[i]])
        pieces.append(texts[i])
        cursor = ends[i]
    pieces.append(data[cursor:])
    growth = np.zeros(len(spans), dtype=np.int64)
    sizes = np.array([len(texts[i]) - (ends[i] - starts[i]) for i in chosen], dtype=np.int64)
    np.add.at(growth, frames[chosen], sizes)
    total = np.cumsum(growth)
    new_spans = spans + np.stack([total - growth, total], axis=1)
    return b"".join(pieces), new_spans


def _lock_distance(middle: np.ndarray) -> np.ndarray:
    """Degrees from the middle angle to the nearer gimbal lock, +-90 (modulo a turn).

    Only Tait-Bryan orders: a BVH joint's three rotation channels name three different axes.
    """
    return np.minimum(*lock_distances(middle, False, 360.0))


def _is_turns(delta: np.ndarray) -> np.ndarray:
    return np.abs(delta - 360.0 * np.round(delta / 360.0)) <= _TURN_TOL


def _real_jumps(motion: Motion, layout: _Layout, threshold: float):
    """``(joint, frame, degrees)`` for every one-frame rotation change above ``threshold``.

    The same definition :func:`eulerfilter.unroll` acts on (``jump_threshold``), computed for
    all joints of one (padded) sequence at once; joints with fewer than three rotation
    channels are read through their padded sequence.
    """
    padded = layout.padded_values(motion.values)
    found = []
    for seq, members in layout.by_padded_seq.items():
        angles = padded[:, layout.padded[members]]  # (frames, joints, 3)
        jumps = real_jump_angles(angles, parse_seq(seq), True, threshold)
        frames, slots = np.nonzero(jumps)
        found += [
            (members[slot], frame, degrees)
            for frame, slot, degrees in zip(
                frames.tolist(), slots.tolist(), jumps[frames, slots].tolist(), strict=True
            )
        ]
    found.sort()
    return found


def _representation_state(before: np.ndarray, after: np.ndarray, seq: str | None) -> np.ndarray:
    """Per frame, how ``after`` re-writes ``before``: (branch, turns of each angle).

    ``before`` and ``after`` are (..., width) angles; the result is (..., width + 1).

    Branch 0 is ``before`` shifted by whole turns, branch 1 the other branch
    (:func:`eulerfilter.closest.other_branch`) shifted by whole turns; anything else (a move
    along the gimbal-lock continuum) gets a code unique to its frame. A step is repaired
    where the state changes from one frame to the next.
    """
    delta = after - before
    same = _is_turns(delta).all(axis=-1)
    state = np.zeros(before.shape[:-1] + (before.shape[-1] + 1,))
    state[..., 1:] = np.round(delta / 360.0)
    if seq is not None:
        other = other_branch(before, parse_seq(seq), 180.0)
        flipped = ~same & _is_turns(after - other).all(axis=-1)
        state[flipped, 0] = 1
        state[flipped, 1:] = np.round((after - other)[flipped] / 360.0)
        loose = ~same & ~flipped
        state[loose, 0] = 2 + np.flatnonzero(loose)  # unique per joint-frame
    return state


def _per_joint(mask: np.ndarray) -> list[tuple[int, ...]]:
    """For a (frames, joints) mask, each joint's True frames as a tuple."""
    joints, frames = np.nonzero(mask.T)
    bounds = np.searchsorted(joints, np.arange(mask.shape[1] + 1)).tolist()
    frames = frames.tolist()
    return [tuple(frames[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _reports(motion, layout, fixed, changed, threshold, lock_margin) -> tuple[JointReport, ...]:
    """One report per joint, computed for all joints at once (padded to three angles)."""
    values = motion.values
    frame_count = motion.frame_count
    padded = layout.padded  # (joints, 3), the zero column where a joint has fewer angles
    before = layout.padded_values(values)[:, padded]  # (frames, joints, 3)
    after = layout.padded_values(fixed)[:, padded]
    changed_cells = np.concatenate([changed, np.zeros((frame_count, 1), dtype=bool)], axis=1)
    changed_rows = changed_cells[:, padded].any(axis=2)  # (frames, joints)
    wraps = changed_rows & _is_turns(after - before).all(axis=2)
    repaired = np.zeros((frame_count, layout.count), dtype=bool)
    near = np.zeros((frame_count, layout.count), dtype=bool)
    real_by_joint: dict[int, list] = {}
    worst_before = worst_after = np.zeros(layout.count)
    if frame_count >= 2:
        for joint_index, frame, degrees in _real_jumps(motion, layout, threshold):
            real_by_joint.setdefault(joint_index, []).append((frame, degrees))
        zero = np.zeros(1)
        worst_before = np.concatenate([np.abs(np.diff(values, axis=0)).max(axis=0), zero])
        worst_after = np.concatenate([np.abs(np.diff(fixed, axis=0)).max(axis=0), zero])
        worst_before, worst_after = worst_before[padded].max(1), worst_after[padded].max(1)
        active = np.flatnonzero(changed_rows.any(axis=0))
        seqs = [motion.joints[j].seq for j in active.tolist()]
        for seq in set(seqs):
            members = active[[s == seq for s in seqs]]
            width = 3 if seq is not None else None
            state = _representation_state(before[:, members, :width], after[:, members, :width],
                                          seq)
            repaired[1:, members] = (state[1:] != state[:-1]).any(axis=2)
    three = np.array([j.index for j in motion.joints if j.seq is not None], dtype=np.intp)
    if three.size and frame_count:
        near[:, three] = _lock_distance(before[:, three, 1]) <= lock_margin
    outside, unreachable = _limit_frames(motion, layout, before)
    wobble_before = _worst_wobbles(motion, layout, values, threshold)
    wobble_after = wobble_before.copy()  # the same where a joint keeps its values
    moved = np.flatnonzero(changed_rows.any(axis=0))
    if moved.size:
        wobble_after[moved] = _worst_wobbles(motion, layout, fixed, threshold, moved)[moved]
    clearance, winds, advice = _order_reports(motion, fixed, lock_margin)
    changed_columns = np.concatenate([changed.any(axis=0), [False]])[padded].sum(axis=1)
    wrap_frames = _per_joint(wraps)
    flip_frames = _per_joint(changed_rows & ~wraps)
    repaired_steps = _per_joint(repaired)
    near_frames = _per_joint(near)
    return tuple(
        JointReport(
            name=joint.name,
            seq=joint.seq,
            wrap_frames=wrap_frames[joint.index],
            flip_frames=flip_frames[joint.index],
            repaired_steps=repaired_steps[joint.index],
            changed_channels=int(changed_columns[joint.index]),
            real_jumps=tuple(real_by_joint.get(joint.index, ())),
            near_lock_frames=near_frames[joint.index],
            worst_step_before=float(worst_before[joint.index]),
            worst_step_after=float(worst_after[joint.index]),
            limited=bool(layout.limited[joint.index]),
            outside_frames=outside[joint.index],
            unreachable_frames=unreachable[joint.index],
            worst_wobble_before=float(wobble_before[joint.index]),
            worst_wobble_after=float(wobble_after[joint.index]),
            lock_clearance=clearance[joint.index],
            winds=winds[joint.index],
            advice=advice[joint.index],
        )
        for joint in motion.joints
    )


def _as_in_source(source: Motion, reports, old: dict, threshold: float):
    """Return the reports of reordered joints: their ``before`` measures as the file has them."""
    done = []
    for joint, report in zip(source.joints, reports, strict=True):
        if joint.name not in old:
            done.append(report)
            continue
        angles = source.values[:, list(joint.rotation_columns)]
        before = {"worst_step_before": 0.0, "worst_wobble_before": 0.0}
        if source.frame_count >= 2:
            steps = wobble(angles, joint.seq, degrees=True)
            jumps = real_jump_angles(angles[:, None], parse_seq(joint.seq), True,
                                     threshold)[1:, 0]
            before = {"worst_step_before": float(np.abs(np.diff(angles, axis=0)).max()),
                      "worst_wobble_before": float(np.where(jumps > 0, 0.0, steps).max())}
        done.append(dataclasses.replace(report, reordered_from=joint.seq, **before))
    return tuple(done)


def _worst_wobbles(motion: Motion, layout: _Layout, values: np.ndarray, threshold: float,
                   only=None):
    """Per joint, the largest wobble (degrees) of a step that is not a real jump.

    Joints with fewer than three rotation channels are read through their padded sequence;
    ``only``: the joint indices to measure (the others are 0).
    """
    worst = np.zeros(layout.count)
    if motion.frame_count < 2:
        return worst
    padded = layout.padded_values(values)
    wanted = None if only is None else set(only.tolist())
    for seq, members in layout.by_padded_seq.items():
        if wanted is not None:
            members = [m for m in members if m in wanted]
            if not members:
                continue
        angles = padded[:, layout.padded[members]]  # (frames, joints, 3)
        steps = wobble(angles, seq, degrees=True)
        jumps = real_jump_angles(angles, parse_seq(seq), True, threshold)[1:]
        worst[members] = np.where(jumps > 0, 0.0, steps).max(axis=0)
    return worst


def _order_reports(motion: Motion, fixed: np.ndarray, lock_margin: float):
    """Per joint: lock clearance of the input, whether the repair winds, and order advice.

    Advice (:func:`order_advice`) is given for three-channel joints near lock (within
    ``lock_margin``) or winding.
    """
    clearance: list = [None] * len(motion.joints)
    winds = [False] * len(motion.joints)
    advice: list = [None] * len(motion.joints)
    for joint in motion.joints:
        if joint.seq is None or motion.frame_count == 0:
            continue
        columns = list(joint.rotation_columns)
        clearance[joint.index] = float(_lock_distance(motion.values[:, columns[1]]).min())
        spans = np.ptp(fixed[:, [columns[0], columns[2]]], axis=0)
        winds[joint.index] = bool((spans > WIND_DEG).all())
        if clearance[joint.index] <= lock_margin or winds[joint.index]:
            advice[joint.index] = order_advice(motion.values[:, columns], joint.seq)
    return clearance, winds, advice


def order_advice(angles: np.ndarray, seq: str) -> tuple[str, float]:
    """Return the Tait-Bryan order whose middle angle stays farthest from lock, and how far.

    ``angles``: one joint's (frames, 3) rotation values in degrees, channel order ``seq``
    (:func:`eulerfilter.recommend_order`; ties go to ``seq``).

    Examples
    --------
    >>> import numpy as np
    >>> arm = np.stack([np.zeros(20), np.linspace(0, 85, 20), np.linspace(-20, 20, 20)], -1)
    >>> seq, clearance = order_advice(arm, "ZXY")
    >>> seq, round(clearance, 1)
    ('XZY', 90.0)
    """
    best = recommend_order(angles, seq, degrees=True)
    return best.seq, round(best.clearance, 6)


def _limit_frames(motion: Motion, layout: _Layout, before: np.ndarray):
    """Per joint, the frames outside its limits and those no equivalent brings inside.

    ``before``: the input's padded angles, (frames, joints, 3). Three-channel joints are
    compared with the closest triplet inside their limits (``closest_euler(..., bounds=)``,
    which leaves them least where none is inside); the others with their best whole turns.
    """
    shape = before.shape[:2]
    outside = np.zeros(shape, dtype=bool)
    unreachable = np.zeros(shape, dtype=bool)
    if layout.limited.any() and shape[0]:
        members = np.flatnonzero(layout.limited)
        outside[:, members] = (
            bounds_violation(before[:, members], layout.bounds[members]) > 0
        ).any(axis=2)
        for seq, (columns, bounds) in _limited_groups(motion, layout).items():
            angles = motion.values[:, columns]
            best = closest_euler(angles, seq, reference=angles, degrees=True, bounds=bounds)
            index = [layout.owner[c[0]] for c in columns.tolist()]
            unreachable[:, index] = (bounds_violation(best, bounds) > 0).any(axis=2)
        for joint in motion.joints:
            if joint.seq is None and joint.rotation_columns and layout.limited[joint.index]:
                count = len(joint.rotation_columns)
                _, left = _partial_turns(motion.values[:, list(joint.rotation_columns)],
                                         layout.bounds[joint.index, :count])
                unreachable[:, joint.index] = (left > 0).any(axis=1)
    return _per_joint(outside), _per_joint(unreachable)
