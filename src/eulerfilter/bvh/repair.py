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

This module is the BVH adapter: it maps each joint's channels to triplets (padded to three
for one or two channels), hands them to :mod:`eulerfilter.repair` grouped by sequence (the
new values, and the wraps, flips, real jumps, near-lock frames and wobble of what was
written), and turns its events into per-joint reports. The byte-preserving rendering (the
tokens and the fixed-point loop) is :mod:`eulerfilter.bvh.render`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np

from ..checks import check_bounds, check_positive_finite
from ..measures import recommend_order
from ..repair import (
    ADVICE_GAIN_DEG,
    LOCK_MARGIN_DEG,
    REAL_JUMP_DEG,
    WIND_DEG,
    WOBBLE_DEG,
    CurveRepair,
    advises,
    classify_repair,
    lock_distance,
    quat_angle,
    repair_values,
    worst_wobble,
)
from .channels import padded_seq
from .model import Motion
from .render import ROTATION_TOL_DEG, render, with_values
from .reorder import reorder_joints

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = [
    "ADVICE_GAIN_DEG",
    "LOCK_MARGIN_DEG",
    "REAL_JUMP_DEG",
    "ROTATION_TOL_DEG",
    "WIND_DEG",
    "WOBBLE_DEG",
    "JointReport",
    "RepairResult",
    "order_advice",
    "repair",
    "rotation_distance",
]

_FIXED_STEP_DEG = 60.0  # see eulerfilter.repair: a curve stepping less, off lock, is unrolled
_LOCK_GUARD_DEG = 1e-6  # wider than unroll's lock_tol (1e-9 rad = 5.7e-8 degrees)
_SETTLE_ROUNDS = 4  # renders tried until the output is its own repair (ties: see render.render)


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
        For a joint near lock, winding or wobbling over ``WOBBLE_DEG`` after the repair: the
        order :func:`eulerfilter.repair.advise_order` ranks first (six Tait-Bryan orders:
        what the joint shows between keys first, then how far its middle angle stays from
        lock) and that order's clearance from lock, degrees. It may be the joint's own order.
    advice_wobbles : tuple of (str, float) or None
        Where the advice read the joint in other orders: each order read and the worst
        wobble (degrees) of its repaired curve, the joint's own order first. None where the
        advice weighs lock clearance alone.
    advice_winding : tuple of str
        The orders read whose repaired outer angles wind (empty where none was read).
    reordered_from : str or None
        The joint's order in the file, where the repair was given another one
        (:func:`eulerfilter.bvh.reorder_joints`).
    repair : CurveRepair or None
        The engine's classification of the joint's curve (:meth:`CurveRepair.curve`, the
        ``(frames, 3)`` form; one or two channels padded with zero columns after them):
        ``before`` and ``values`` are the rotation values read and written, in channel
        order. None for a joint without rotation channels. Not compared, not in the repr.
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
    advice_wobbles: tuple[tuple[str, float], ...] | None = None
    advice_winding: tuple[str, ...] = ()
    repair: CurveRepair | None = field(default=None, compare=False, repr=False)

    @property
    def advised(self) -> bool:
        """Another order is worth taking (:func:`eulerfilter.repair.advises`).

        Examples
        --------
        >>> arm = JointReport("Arm", "ZYX", (), (), (), 0, (), (), 1.0, 1.0,
        ...                   lock_clearance=2.0, advice=("XZY", 80.0))
        >>> arm.advised  # 78 degrees farther from lock
        True
        """
        wobbles = None if self.advice_wobbles is None else dict(self.advice_wobbles)
        return advises(self.advice, self.lock_clearance, self.seq, wobbles=wobbles)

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


def repair(motion: Motion, *, threshold: float = REAL_JUMP_DEG,
           lock_margin: float = LOCK_MARGIN_DEG,
           limits: Mapping[str, npt.ArrayLike | Sequence[Sequence[float] | None]] | None = None,
           orders: Mapping[str, str] | None = None) -> RepairResult:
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

    def again(written: Motion, joints) -> np.ndarray:
        return _targets(written, layout, threshold, only=joints)

    for _ in range(_SETTLE_ROUNDS):
        fixed, changed, data, spans, proposal = render(motion, layout, target, again)
        if proposal is None:
            break
        target = proposal
    fixed.flags.writeable = False
    changed.flags.writeable = False
    repaired = with_values(motion, fixed, data, spans)
    reports = _reports(motion, layout, fixed, changed, threshold, lock_margin)
    if reordered:
        changed = changed | (fixed != source.values)
        changed.flags.writeable = False
        reports = _as_in_source(source, reports, {name: seq for name, seq, _ in reordered},
                                threshold)
        return RepairResult(motion, repaired, changed, reports, threshold, lock_margin,
                            reordered, source)
    return RepairResult(motion, repaired, changed, reports, threshold, lock_margin)


class _Layout:
    """Where each joint's rotation sits in the frame table, grouped for whole-table work.

    ``padded`` holds, per joint, its rotation columns padded to three with the index of an
    all-zero column appended to the table (:meth:`padded_values`), so that joints with one or
    two rotation channels read as three-angle triplets of their :func:`padded_seq`.
    ``groups`` maps ``(seq, turns_only)`` to the joints repaired together by
    :mod:`eulerfilter.repair`: three-channel joints by their ``seq``, the others (whole
    turns only) by their padded one.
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
        self.groups: dict[tuple[str, bool], list[int]] = {}
        seqs: dict[tuple[str, ...], str] = {}
        for joint in joints:
            if joint.rotation_columns:
                if joint.channels not in seqs:
                    seqs[joint.channels] = padded_seq(joint.channels)
                self.by_padded_seq.setdefault(seqs[joint.channels], []).append(joint.index)
                key = (seqs[joint.channels], True) if joint.seq is None else (joint.seq, False)
                self.groups.setdefault(key, []).append(joint.index)

    def padded_values(self, values: np.ndarray) -> np.ndarray:
        """``values`` with the zero column appended."""
        return np.concatenate([values, np.zeros((values.shape[0], 1))], axis=1)

    def group_bounds(self, members) -> np.ndarray | None:
        """Return the joints' limits, or None where none of them has any."""
        return self.bounds[members] if self.limited[members].any() else None


def _targets(motion: Motion, layout: _Layout, threshold: float, only=None) -> np.ndarray:
    """Return the repaired values before rendering (:func:`eulerfilter.repair.repair_values`).

    ``only``: indices of the joints to compute (the others keep their values).
    """
    padded = layout.padded_values(motion.values)
    target = padded.copy()
    for (seq, turns_only), members in layout.groups.items():
        if only is not None:
            members = [m for m in members if m in only]
            if not members:
                continue
        columns = layout.padded[members]  # (joints, 3)
        target[:, columns] = repair_values(
            padded[:, columns], seq, degrees=True, threshold=threshold,
            bounds=layout.group_bounds(members), turns_only=turns_only,
        )
    return target[:, : layout.zero]


def _three_channel_groups(motion: Motion, only=None) -> dict[str, np.ndarray]:
    """Rotation columns, shape (joints, 3), of the three-channel joints ``unroll`` would move.

    A joint whose curve is already a fixed point of ``unroll`` is left out (unroll would
    return it bit-identical): every channel step is under ``_FIXED_STEP_DEG`` and no middle
    angle is near lock (see :mod:`eulerfilter.repair`, which skips them the same way).
    ``only``: joint indices to consider (all if None).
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
            # ``joints`` holds only joints with a seq.
            groups.setdefault(cast(str, joint.seq), []).append(joint.rotation_columns)
    return {seq: np.array(cols, dtype=np.intp) for seq, cols in groups.items()}


def rotation_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the angle in degrees of the rotation taking unit quaternion ``p`` to ``q``.

    (:func:`eulerfilter.repair.quat_angle`, the engine's one formula.)

    Examples
    --------
    >>> import numpy as np
    >>> half = np.deg2rad(60.0) / 2
    >>> round(float(rotation_distance(np.array([0, 0, 0, 1.0]),
    ...                               np.array([np.sin(half), 0, 0, -np.cos(half)]))), 9)
    60.0
    """
    return quat_angle(p, q, degrees=True)


def _lock_distance(middle: np.ndarray) -> np.ndarray:
    """Degrees from the middle angle to the nearer gimbal lock, +-90 (modulo a turn).

    Only Tait-Bryan orders: a BVH joint's three rotation channels name three different axes.
    """
    return lock_distance(middle, "XYZ", degrees=True)


def _per_joint(mask: np.ndarray) -> list[tuple[int, ...]]:
    """For a (frames, joints) mask, each joint's True frames as a tuple."""
    joints, frames = np.nonzero(mask.T)
    bounds = np.searchsorted(joints, np.arange(mask.shape[1] + 1)).tolist()
    frames = frames.tolist()
    return [tuple(frames[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _jumps_per_joint(jumps: np.ndarray) -> list[tuple[tuple[int, float], ...]]:
    """For (frames, joints) real-jump angles, each joint's ``(frame, degrees)`` pairs."""
    joints, frames = np.nonzero(jumps.T)
    degrees = jumps[frames, joints].tolist()
    bounds = np.searchsorted(joints, np.arange(jumps.shape[1] + 1)).tolist()
    pairs = list(zip(frames.tolist(), degrees, strict=True))
    return [tuple(pairs[a:b]) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _reports(motion, layout, fixed, changed, threshold, lock_margin) -> tuple[JointReport, ...]:
    """One report per joint: :func:`eulerfilter.repair.classify_repair` per joint group."""
    frame_count, count = motion.frame_count, layout.count
    before = layout.padded_values(motion.values)
    after = layout.padded_values(fixed)
    changed_cells = np.concatenate([changed, np.zeros((frame_count, 1), dtype=bool)], axis=1)
    masks = {name: np.zeros((frame_count, count), dtype=bool) for name in (
        "wraps", "flips", "repaired_steps", "near_lock", "outside", "unreachable")}
    jumps = np.zeros((frame_count, count))
    measures = {name: np.zeros(count) for name in (
        "worst_step_before", "worst_step_after", "worst_wobble_before", "worst_wobble_after")}
    clearance: list = [None] * count
    winds = [False] * count
    advice: list = [None] * count
    wobbles: list = [None] * count
    winding: list[tuple[str, ...]] = [()] * count
    curves: list[CurveRepair | None] = [None] * count
    for (seq, turns_only), members in layout.groups.items():
        columns = layout.padded[members]
        found = classify_repair(
            before[:, columns], after[:, columns], seq, degrees=True, threshold=threshold,
            lock_margin=lock_margin, bounds=layout.group_bounds(members), turns_only=turns_only,
            changed=changed_cells[:, columns].any(axis=2),
        )
        for name, mask in masks.items():
            mask[:, members] = getattr(found, name)
        jumps[:, members] = found.jumps
        for name, measure in measures.items():
            measure[members] = getattr(found, name)
        for i, joint in enumerate(members):
            curves[joint] = found.curve(i)
        if turns_only or not frame_count:
            continue
        for i, joint in enumerate(members):
            clearance[joint] = float(found.lock_clearance[i])
            winds[joint] = bool(found.winds[i])
            best = found.advice[i]
            advice[joint] = None if best is None else (best.seq, round(best.clearance, 6))
            if best is not None and best.wobbles is not None:
                wobbles[joint] = tuple((o, round(w, 6)) for o, w in best.wobbles.items())
                winding[joint] = best.winding
    changed_columns = np.concatenate([changed.any(axis=0), [False]])[layout.padded].sum(axis=1)
    frames = {name: _per_joint(mask) for name, mask in masks.items()}
    real = _jumps_per_joint(jumps)
    return tuple(
        JointReport(
            name=joint.name,
            seq=joint.seq,
            wrap_frames=frames["wraps"][i],
            flip_frames=frames["flips"][i],
            repaired_steps=frames["repaired_steps"][i],
            changed_channels=int(changed_columns[i]),
            real_jumps=real[i],
            near_lock_frames=frames["near_lock"][i],
            worst_step_before=float(measures["worst_step_before"][i]),
            worst_step_after=float(measures["worst_step_after"][i]),
            limited=bool(layout.limited[i]),
            outside_frames=frames["outside"][i],
            unreachable_frames=frames["unreachable"][i],
            worst_wobble_before=float(measures["worst_wobble_before"][i]),
            worst_wobble_after=float(measures["worst_wobble_after"][i]),
            lock_clearance=clearance[i],
            winds=winds[i],
            advice=advice[i],
            advice_wobbles=wobbles[i],
            advice_winding=winding[i],
            repair=curves[i],
        )
        for i, joint in enumerate(motion.joints)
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
            # (A joint in ``old`` was reordered: it has three rotation channels.)
            worst = worst_wobble(angles[:, None], cast(str, joint.seq), degrees=True,
                                 threshold=threshold)
            before = {"worst_step_before": float(np.abs(np.diff(angles, axis=0)).max()),
                      "worst_wobble_before": float(worst[0])}
        done.append(dataclasses.replace(report, reordered_from=joint.seq, **before))
    return tuple(done)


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
