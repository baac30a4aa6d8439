"""Repair a BVH motion: the one computation behind both ``eulerfilter fix`` and ``check``.

Per joint with three rotation channels, :func:`eulerfilter.unroll` with the joint's own
``seq`` (``Zrotation Xrotation Yrotation`` is ``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``, angles
in channel order, uppercase = intrinsic): every frame becomes the equivalent triplet nearest
the previous one, which removes 360-degree wraps and 180-degree branch flips without changing
any rotation. Joints with one or two rotation channels get whole-turn unwrapping only. Changed
values are written in their token's own style with as many decimals as needed to keep each
joint-frame's rotation within ``ROTATION_TOL_DEG``; a value whose text would not change is not
a change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jumps import real_jump_angles, rotation_angle
from .._seq import parse_seq
from ..closest import lock_distances
from ..conversions import euler_to_quat
from ..unroll import unroll, unwrap_angles
from .channels import padded_seq
from .model import Motion
from .numbers import MAX_EXTRA_DECIMALS, format_tokens

#: Largest rotation change (degrees) a rewritten joint-frame may show against the input.
ROTATION_TOL_DEG = 1e-6
#: Default size (degrees) of a one-frame rotation change reported as a real jump.
REAL_JUMP_DEG = 30.0
#: Default distance (degrees) of the middle angle from gimbal lock that counts as near lock.
LOCK_MARGIN_DEG = 10.0

_TURN_TOL = 1e-6  # degrees: a difference this close to whole turns is a wrap, not a flip
_FIXED_STEP_DEG = 60.0  # below this per-channel step (and off lock) a curve is already unrolled
_LOCK_GUARD_DEG = 1e-6  # wider than unroll's lock_tol (1e-9 rad = 5.7e-8 degrees)
_HALF_TURN_SAFE = 179.0  # unwrap_angles leaves every step of at most half a turn as it is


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
        Frames whose middle angle is within the lock margin of gimbal lock (+-90 degrees;
        0 or 180 for a proper Euler order, which the parser never produces).
    worst_step_before, worst_step_after : float
        Largest one-frame change of any rotation channel, degrees, before and after.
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
    """

    original: Motion
    motion: Motion
    changed: np.ndarray
    joints: tuple[JointReport, ...]
    threshold: float
    lock_margin: float

    @property
    def needs_fix(self) -> bool:
        """True if any value changes (what ``eulerfilter check`` exits 1 for)."""
        return bool(self.changed.any())

    @property
    def data(self) -> bytes:
        """The repaired file's bytes."""
        return self.motion.data


def repair(motion: Motion, *, threshold=REAL_JUMP_DEG, lock_margin=LOCK_MARGIN_DEG):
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
    """
    threshold = _positive(threshold, "threshold")
    lock_margin = _positive(lock_margin, "lock_margin")
    values = motion.values
    target = values.copy()
    if motion.frame_count >= 2:
        for seq, columns in _three_channel_groups(motion).items():
            # Across a real jump nearness cannot tell a flip from motion: the branch nearest
            # the pose before a spliced T-pose or a marker swap would carry the rest of the
            # take onto the other branch, so jumps get unroll's jump rule.
            target[:, columns] = unroll(
                values[:, columns], seq, axis=0, degrees=True, jump_threshold=threshold
            )
        partial = [c for j in motion.joints if j.seq is None for c in j.rotation_columns]
        if partial:
            # unwrap_angles only moves a curve with a step over half a turn.
            steps = np.abs(np.diff(values[:, partial], axis=0)).max(axis=0)
            partial = [c for c, step in zip(partial, steps, strict=True) if step > _HALF_TURN_SAFE]
        if partial:
            target[:, partial] = unwrap_angles(values[:, partial], axis=0, degrees=True)
    fixed, changed, data, spans = _render(motion, target)
    fixed.flags.writeable = False
    changed.flags.writeable = False
    repaired = Motion(
        joints=motion.joints,
        values=fixed,
        frame_time=motion.frame_time,
        source=motion.source,
        data=data,
        data_start=motion.data_start,
        frame_spans=spans,
        frame_lines=motion.frame_lines,
    )
    reports = _reports(motion, fixed, changed, threshold, lock_margin)
    return RepairResult(motion, repaired, changed, reports, threshold, lock_margin)


def _positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number of degrees, got {type(value).__name__}")
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive number of degrees, got {value!r}")
    return float(value)


def _three_channel_groups(motion: Motion) -> dict[str, np.ndarray]:
    """Rotation columns, shape (joints, 3), of the three-channel joints sharing each seq.

    A joint whose curve is already a fixed point of ``unroll`` is left out (unroll would
    return it bit-identical): every channel step is under ``_FIXED_STEP_DEG`` and no middle
    angle is near lock. Then any other triplet of the same rotation is farther from the
    previous frame: the other branch moves both outer angles by 180 (at least
    ``2 * (180 - 60) = 240`` more than the step's ``3 * 60 = 180``), a whole turn adds at
    least ``360 - 60``, and away from lock there is no continuum.
    """
    joints = [j for j in motion.joints if j.seq is not None]
    if not joints or motion.frame_count < 2:
        return {}
    columns = np.array([j.rotation_columns for j in joints], dtype=np.intp)
    angles = motion.values[:, columns]  # (frames, joints, 3)
    big_step = np.abs(np.diff(angles, axis=0)).max(axis=(0, 2)) >= _FIXED_STEP_DEG
    proper = np.array([j.seq[0] == j.seq[2] for j in joints])
    near_lock = (_lock_distance(angles[:, :, 1], proper) <= _LOCK_GUARD_DEG).any(axis=0)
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


def _render(motion: Motion, target: np.ndarray):
    """Write the changed values as text; return values, changed mask, bytes and frame spans."""
    values = motion.values
    frames, columns = np.nonzero(target != values)
    fixed = values.copy()
    spans = motion.frame_spans
    if frames.size == 0:
        return fixed, np.zeros(values.shape, dtype=bool), motion.data, spans
    data = motion.data
    token_starts, token_ends = _token_spans(motion, int(frames.min()), int(frames.max()))
    first = int(frames.min()) * motion.channel_count
    where = frames * motion.channel_count + columns - first
    starts, ends = token_starts[where].tolist(), token_ends[where].tolist()
    originals = [data[s:e] for s, e in zip(starts, ends, strict=True)]
    wanted = target[frames, columns].tolist()
    extra = np.zeros(frames.size, dtype=np.intp)
    texts = list(originals)
    owner = _column_owner(motion)
    pending = np.arange(frames.size)
    while pending.size:
        chosen = pending.tolist()
        written = format_tokens([wanted[i] for i in chosen], [originals[i] for i in chosen],
                                extra[pending].tolist())
        for i, text in zip(chosen, written, strict=True):
            texts[i] = text
        fixed[frames[pending], columns[pending]] = np.array(written, dtype="S").astype(float)
        bad = _drifted(motion, values, fixed, frames[pending], owner[columns[pending]])
        # Every changed value of a drifted joint-frame gets one more decimal.
        retry = np.isin(frames * len(motion.joints) + owner[columns], bad)
        extra[retry] += 1
        pending = np.flatnonzero(retry & (extra <= MAX_EXTRA_DECIMALS + 1))
    same = np.array([new == old for new, old in zip(texts, originals, strict=True)], dtype=bool)
    fixed[frames[same], columns[same]] = values[frames[same], columns[same]]
    changed = np.zeros(values.shape, dtype=bool)
    changed[frames[~same], columns[~same]] = True
    return fixed, changed, *_splice(data, spans, frames, starts, ends, texts, same)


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


def _column_owner(motion: Motion) -> np.ndarray:
    """Joint index of every column."""
    owner = np.full(motion.channel_count, -1, dtype=np.intp)
    for joint in motion.joints:
        owner[list(joint.columns)] = joint.index
    return owner


def _drifted(motion, values, fixed, frames, joints) -> np.ndarray:
    """Keys ``frame * n_joints + joint`` of joint-frames whose rotation moved too far."""
    n_joints = len(motion.joints)
    keys = np.unique(frames * n_joints + joints)
    bad = []
    for joint_index in np.unique(keys % n_joints).tolist():
        rows = keys[keys % n_joints == joint_index] // n_joints
        joint = motion.joints[joint_index]
        seq = padded_seq(joint.channels)
        count = len(joint.rotation_columns)
        before = np.zeros((rows.size, 3))
        after = np.zeros((rows.size, 3))
        before[:, :count] = values[np.ix_(rows, joint.rotation_columns)]
        after[:, :count] = fixed[np.ix_(rows, joint.rotation_columns)]
        distance = rotation_distance(
            euler_to_quat(before, seq, degrees=True), euler_to_quat(after, seq, degrees=True)
        )
        bad.append(rows[distance > ROTATION_TOL_DEG] * n_joints + joint_index)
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


def _lock_distance(middle: np.ndarray, proper) -> np.ndarray:
    """Degrees from the middle angle to the nearer gimbal lock: +-90, or 0/180 where ``proper``.

    ``proper`` is a bool or an array broadcasting against ``middle`` (one per joint column).
    """
    tait_bryan = np.minimum(*lock_distances(middle, False, 360.0))
    proper_euler = np.minimum(*lock_distances(middle, True, 360.0))
    return np.where(proper, proper_euler, tait_bryan)


def _is_turns(delta: np.ndarray) -> np.ndarray:
    return np.abs(delta - 360.0 * np.round(delta / 360.0)) <= _TURN_TOL


def _real_jumps(motion: Motion, threshold: float):
    """``(joint, frame, degrees)`` for every one-frame rotation change above ``threshold``.

    The same definition :func:`eulerfilter.unroll` acts on (``jump_threshold``); joints with
    fewer than three rotation channels are read through their padded sequence.
    """
    found = []
    for joint in motion.joints:
        if not joint.rotation_columns:
            continue
        count = len(joint.rotation_columns)
        angles = np.zeros((motion.frame_count, 1, 3))
        angles[:, 0, :count] = motion.values[:, list(joint.rotation_columns)]
        jumps = real_jump_angles(angles, parse_seq(padded_seq(joint.channels)), True, threshold)
        frames = np.flatnonzero(jumps[:, 0])
        found += [(joint.index, int(f), float(jumps[f, 0])) for f in frames]
    return found


def _representation_state(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Per frame, how ``after`` re-writes ``before``: (branch, turns of each angle).

    Branch 0 is ``before`` shifted by whole turns, branch 1 the other branch
    ``(a + 180, 180 - b, c + 180)`` shifted by whole turns; anything else (a move along the
    gimbal-lock continuum) gets a code unique to its frame. A step is repaired where the state
    changes from one frame to the next.
    """
    frames, width = before.shape
    delta = after - before
    same = _is_turns(delta).all(axis=1)
    state = np.zeros((frames, width + 1))
    state[:, 1:] = np.round(delta / 360.0)
    if width == 3:
        other = before + np.array([180.0, 0.0, 180.0])
        other[:, 1] = 180.0 - before[:, 1]
        flipped = ~same & _is_turns(after - other).all(axis=1)
        state[flipped, 0] = 1
        state[flipped, 1:] = np.round((after - other)[flipped] / 360.0)
        loose = ~same & ~flipped
        state[loose, 0] = 2 + np.flatnonzero(loose)
    return state


def _reports(motion, fixed, changed, threshold, lock_margin) -> tuple[JointReport, ...]:
    values = motion.values
    frame_count = motion.frame_count
    # Whole-table work first; the per-joint loop below only slices small results.
    real_by_joint: dict[int, tuple] = {}
    worst_before = worst_after = np.zeros(motion.channel_count)
    if frame_count >= 2:
        for joint_index, frame, degrees in _real_jumps(motion, threshold):
            real_by_joint.setdefault(joint_index, []).append((frame, degrees))
        worst_before = np.abs(np.diff(values, axis=0)).max(axis=0)
        worst_after = np.abs(np.diff(fixed, axis=0)).max(axis=0)
    locked = {}
    three = [j for j in motion.joints if j.seq is not None]
    if three and frame_count:
        proper = np.array([j.seq[0] == j.seq[2] for j in three])
        middle = values[:, [j.rotation_columns[1] for j in three]]
        middles = _lock_distance(middle, proper) <= lock_margin
        locked = {j.index: middles[:, slot] for slot, j in enumerate(three)}
    changed_columns = changed.any(axis=0)
    reports = []
    for joint in motion.joints:
        rc = list(joint.rotation_columns)
        rows = np.zeros(0, dtype=np.intp)
        wraps = np.ones(0, dtype=bool)
        repaired = np.zeros(0, dtype=np.intp)
        if rc and changed_columns[rc].any():
            rows = np.flatnonzero(changed[:, rc].any(axis=1))
            wraps = _is_turns(fixed[np.ix_(rows, rc)] - values[np.ix_(rows, rc)]).all(axis=1)
            state = _representation_state(values[:, rc], fixed[:, rc])
            repaired = np.flatnonzero((state[1:] != state[:-1]).any(axis=1)) + 1
        near = np.flatnonzero(locked[joint.index]) if joint.index in locked else rows[:0]
        reports.append(
            JointReport(
                name=joint.name,
                seq=joint.seq,
                wrap_frames=tuple(rows[wraps].tolist()),
                flip_frames=tuple(rows[~wraps].tolist()),
                repaired_steps=tuple(repaired.tolist()),
                changed_channels=int(changed_columns[rc].sum()) if rc else 0,
                real_jumps=tuple(real_by_joint.get(joint.index, ())),
                near_lock_frames=tuple(near.tolist()),
                worst_step_before=float(worst_before[rc].max()) if rc else 0.0,
                worst_step_after=float(worst_after[rc].max()) if rc else 0.0,
            )
        )
    return tuple(reports)

