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

import re
from dataclasses import dataclass

import numpy as np

from ..conversions import euler_to_quat
from ..unroll import unroll, unwrap_angles
from .channels import padded_seq
from .model import Motion
from .numbers import MAX_EXTRA_DECIMALS, format_like

#: Largest rotation change (degrees) a rewritten joint-frame may show against the input.
ROTATION_TOL_DEG = 1e-6
#: Default size (degrees) of a one-frame rotation change reported as a real jump.
REAL_JUMP_DEG = 30.0
#: Default distance (degrees) of the middle angle from gimbal lock that counts as near lock.
LOCK_MARGIN_DEG = 10.0

_TOKEN = re.compile(rb"\S+")
_TURN_TOL = 1e-6  # degrees: a difference this close to whole turns is a wrap, not a flip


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
        previous frame (marker swap, spliced T-pose). Reported, never changed.
    near_lock_frames : tuple of int
        Frames whose middle angle is within the lock margin of +-90 degrees.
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
    """Remove 360-degree wraps and 180-degree flips from every joint of a motion.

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
    >>> motion = parse_bvh("HIERARCHY\\nROOT Hips\\n{\\n OFFSET 0 0 0\\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\\n}\\n"
    ...                    "MOTION\\nFrames: 3\\nFrame Time: 0.01\\n"
    ...                    "170.0 10.0 0.0\\n-175.0 10.0 0.0\\n-20.0 170.0 -170.0\\n")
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
            target[:, columns] = unroll(values[:, columns], seq, axis=0, degrees=True)
        partial = [c for j in motion.joints if j.seq is None for c in j.rotation_columns]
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
    """Rotation columns, shape (joints, 3), of the three-channel joints sharing each seq."""
    groups: dict[str, list[tuple[int, ...]]] = {}
    for joint in motion.joints:
        if joint.seq is not None:
            groups.setdefault(joint.seq, []).append(joint.rotation_columns)
    return {seq: np.array(columns, dtype=np.intp) for seq, columns in groups.items()}


def joint_quats(motion: Motion, values: np.ndarray, frames=slice(None)) -> np.ndarray:
    """Quaternions, shape (frames, joints, 4), of every joint's rotation channels.

    Joints without rotation channels get the identity; joints with one or two get their
    partial product (missing angles 0, see :func:`padded_seq`).
    """
    rows = values[frames]
    quats = np.zeros((rows.shape[0], len(motion.joints), 4))
    quats[..., 3] = 1.0
    groups: dict[str, list] = {}
    for joint in motion.joints:
        if joint.rotation_columns:
            groups.setdefault(padded_seq(joint.channels), []).append(joint)
    for seq, joints in groups.items():
        angles = np.zeros((rows.shape[0], len(joints), 3))
        for slot, joint in enumerate(joints):
            count = len(joint.rotation_columns)
            angles[:, slot, :count] = rows[:, joint.rotation_columns]
        quats[:, [j.index for j in joints]] = euler_to_quat(angles, seq, degrees=True)
    return quats


def rotation_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Angle in degrees of the rotation taking ``p`` to ``q`` (unit quaternions, any sign).

    ``4 * atan2(|q - p|, |q + p|)`` after putting ``q`` on ``p``'s hemisphere (the two norms
    are ``2 sin(angle / 4)`` and ``2 cos(angle / 4)``): accurate for small angles too, where
    ``arccos`` of a dot product loses half the digits.

    Examples
    --------
    >>> import numpy as np
    >>> half = np.deg2rad(60.0) / 2
    >>> float(rotation_distance(np.array([0, 0, 0, 1.0]),
    ...                         np.array([np.sin(half), 0, 0, -np.cos(half)])))
    60.0...
    """
    sign = np.where(np.einsum("...i,...i->...", p, q) < 0, -1.0, 1.0)[..., None]
    q = q * sign
    return np.rad2deg(
        4.0 * np.arctan2(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))
    )


def _render(motion: Motion, target: np.ndarray):
    """Write the changed values as text; return values, changed mask, bytes and frame spans."""
    values = motion.values
    frames, columns = np.nonzero(target != values)
    fixed = values.copy()
    spans = motion.frame_spans
    if frames.size == 0:
        return fixed, np.zeros(values.shape, dtype=bool), motion.data, spans
    data = motion.data
    # Token spans only of the lines that change.
    line_tokens = {}
    for frame in np.unique(frames).tolist():
        start, end = spans[frame]
        line_tokens[frame] = [m.span() for m in _TOKEN.finditer(data, start, end)]
    originals = [data[slice(*line_tokens[f][c])] for f, c in zip(frames.tolist(), columns.tolist())]
    wanted = target[frames, columns].tolist()
    extra = np.zeros(frames.size, dtype=np.intp)
    texts = list(originals)
    owner = _column_owner(motion)
    pending = np.arange(frames.size)
    while pending.size:
        for i in pending.tolist():
            texts[i] = format_like(wanted[i], originals[i], int(extra[i]))
            fixed[frames[i], columns[i]] = float(texts[i])
        bad = _drifted(motion, values, fixed, frames[pending], owner[columns[pending]])
        # Every changed value of a drifted joint-frame gets one more decimal.
        retry = np.isin(frames * len(motion.joints) + owner[columns], bad)
        extra[retry] += 1
        pending = np.flatnonzero(retry & (extra <= MAX_EXTRA_DECIMALS + 1))
    same = np.array([new == old for new, old in zip(texts, originals)], dtype=bool)
    fixed[frames[same], columns[same]] = values[frames[same], columns[same]]
    changed = np.zeros(values.shape, dtype=bool)
    changed[frames[~same], columns[~same]] = True
    return fixed, changed, *_splice(data, spans, line_tokens, frames, columns, texts, same)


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


def _splice(data, spans, line_tokens, frames, columns, texts, same):
    """New file bytes with the changed tokens replaced, and the new frame spans."""
    replacements: dict[int, dict[int, bytes]] = {}
    for frame, column, text, keep in zip(frames.tolist(), columns.tolist(), texts, same):
        if not keep:
            replacements.setdefault(frame, {})[column] = text
    if not replacements:
        return data, spans
    pieces = []
    previous = 0
    growth = np.zeros(len(spans), dtype=np.int64)
    for frame in sorted(replacements):
        tokens = line_tokens[frame]
        line_start, line_end = (int(x) for x in spans[frame])
        pieces.append(data[previous:line_start])
        cursor = line_start
        for column, text in sorted(replacements[frame].items()):
            start, end = tokens[column]
            pieces.append(data[cursor:start])
            pieces.append(text)
            growth[frame] += len(text) - (end - start)
            cursor = end
        pieces.append(data[cursor:line_end])
        previous = line_end
    pieces.append(data[previous:])
    total = np.cumsum(growth)
    new_spans = spans + np.stack([total - growth, total], axis=1)
    return b"".join(pieces), new_spans


def _near_lock(middle: np.ndarray, margin: float) -> np.ndarray:
    """Middle angles (degrees) within ``margin`` of +-90 (mod 360)."""
    offset = np.mod(middle - 90.0, 180.0)
    return np.minimum(offset, 180.0 - offset) <= margin


def _is_turns(delta: np.ndarray) -> np.ndarray:
    return np.abs(delta - 360.0 * np.round(delta / 360.0)) <= _TURN_TOL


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
    if frame_count >= 2:
        quats = joint_quats(motion, values)
        steps = rotation_distance(quats[:-1], quats[1:])  # (frames - 1, joints)
        before = np.abs(np.diff(values, axis=0))
        after = np.abs(np.diff(fixed, axis=0))
    reports = []
    for joint in motion.joints:
        rc = list(joint.rotation_columns)
        rows = np.flatnonzero(changed[:, rc].any(axis=1)) if rc else np.zeros(0, dtype=np.intp)
        wraps = np.ones(0, dtype=bool)
        if rows.size:
            wraps = _is_turns(fixed[np.ix_(rows, rc)] - values[np.ix_(rows, rc)]).all(axis=1)
        if rc and frame_count >= 2:
            jumps = np.flatnonzero(steps[:, joint.index] > threshold)
            real = tuple((int(f) + 1, float(steps[f, joint.index])) for f in jumps)
            state = _representation_state(values[:, rc], fixed[:, rc])
            repaired = np.flatnonzero((state[1:] != state[:-1]).any(axis=1)) + 1
            worst = (float(before[:, rc].max()), float(after[:, rc].max()))
        else:
            real, repaired, worst = (), np.zeros(0, dtype=int), (0.0, 0.0)
        near = ()
        if joint.seq is not None:
            near = tuple(np.flatnonzero(_near_lock(values[:, rc[1]], lock_margin)).tolist())
        reports.append(
            JointReport(
                name=joint.name,
                seq=joint.seq,
                wrap_frames=tuple(rows[wraps].tolist()),
                flip_frames=tuple(rows[~wraps].tolist()),
                repaired_steps=tuple(repaired.tolist()),
                changed_channels=int(changed[:, rc].any(axis=0).sum()) if rc else 0,
                real_jumps=real,
                near_lock_frames=near,
                worst_step_before=worst[0],
                worst_step_after=worst[1],
            )
        )
    return tuple(reports)
