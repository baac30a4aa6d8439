"""The one classifier behind :mod:`eulerfilter.repair`: how repaired curves re-write their input.

Every format reads its rotation curves into ``(frames, curves, 3)`` arrays of one sequence and
hands them here (through the public front), so that a wrap, a flip, a real jump and a near-lock
frame mean the same thing in a BVH file, a USD layer and a Blender action. The angle between two
rotations has one formula, :func:`eulerfilter._jumps.rotation_angle`.

All functions take the angles' ``period`` (360 or 2*pi) and trust their inputs.
"""

from __future__ import annotations

import numpy as np

from ._bounds import _allowed_turns
from ._equivalents import apply_turns, lock_distances, other_branch
from ._jumps import real_jump_angles, rotation_angle
from ._seq import Sequence
from .conversions import euler_to_quat
from .measures import wobble
from .unroll import unwrap_angles

__all__ = [
    "is_turns",
    "lock_distance",
    "quat_angle",
    "real_jumps",
    "representation_state",
    "rotation_change",
    "turns_within",
    "worst_steps",
    "worst_wobbles",
]


def is_turns(delta: np.ndarray, period: float, tol) -> np.ndarray:
    """Return True where ``delta`` is whole turns, within ``tol`` (same unit)."""
    return np.abs(delta - period * np.round(delta / period)) <= tol


def representation_state(before: np.ndarray, after: np.ndarray, seq: Sequence | None,
                         period: float, tol) -> np.ndarray:
    """Per frame, how ``after`` re-writes ``before``: (branch, turns of each angle).

    ``before`` and ``after`` are (..., width) angles; the result is (..., width + 1).
    Branch 0 is ``before`` shifted by whole turns, branch 1 the other branch shifted by whole
    turns (``seq`` None: whole turns only); anything else (a move along the gimbal-lock
    continuum) gets a code unique to its frame. A step is repaired where the state changes
    from one frame to the next.
    """
    delta = after - before
    same = is_turns(delta, period, tol).all(axis=-1)
    state = np.zeros(before.shape[:-1] + (before.shape[-1] + 1,))
    state[..., 1:] = np.round(delta / period)
    if seq is not None:
        other = other_branch(before, seq, 0.5 * period)
        flipped = ~same & is_turns(after - other, period, tol).all(axis=-1)
        state[flipped, 0] = 1
        state[flipped, 1:] = np.round((after - other)[flipped] / period)
        loose = ~same & ~flipped
        state[loose, 0] = 2 + np.flatnonzero(loose)  # unique per curve-frame
    return state


def lock_distance(middle: np.ndarray, seq: Sequence, period: float) -> np.ndarray:
    """Distance of each middle angle from the nearer gimbal lock, modulo a turn."""
    return np.minimum(*lock_distances(middle, seq.proper, period))


def rotation_change(before: np.ndarray, after: np.ndarray, seq: str, degrees: bool) -> np.ndarray:
    """Angle of the rotation between two triplet arrays of ``seq`` (unit of ``degrees``)."""
    p = euler_to_quat(before, seq, degrees=degrees)
    q = euler_to_quat(after, seq, degrees=degrees)
    angle = rotation_angle(p, q)
    return np.rad2deg(angle) if degrees else angle


def quat_angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Radians of the rotation taking unit quaternion ``p`` to ``q``."""
    return rotation_angle(p, q)


def quat_sweep(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Radians component-wise interpolation sweeps from ``p`` to ``q`` as stored (sign counts).

    Not the rotation angle: ``q`` and ``-q`` are one rotation, but a player that blends the
    four numbers goes the long way round to ``-q`` (``2 * arccos`` of the signed dot).
    """
    dot = np.sum(p * q, axis=-1) / (np.linalg.norm(p, axis=-1) * np.linalg.norm(q, axis=-1))
    return 2.0 * np.arccos(np.clip(dot, -1.0, 1.0))


def real_jumps(angles: np.ndarray, seq: Sequence, degrees: bool, threshold: float) -> np.ndarray:
    """(frames, curves): the rotation change of every real jump, 0 elsewhere."""
    if angles.shape[0] < 2:
        return np.zeros(angles.shape[:-1])
    return real_jump_angles(angles, seq, degrees, threshold)


def worst_steps(angles: np.ndarray) -> np.ndarray:
    """Per curve, the largest one-frame change of any angle (0 for fewer than two frames)."""
    if angles.shape[0] < 2:
        return np.zeros(angles.shape[1])
    return np.abs(np.diff(angles, axis=0)).max(axis=(0, 2))


def worst_wobbles(angles: np.ndarray, seq: Sequence, degrees: bool, threshold: float,
                  jumps: np.ndarray | None = None) -> np.ndarray:
    """Per curve, the largest wobble of a step that is not a real jump.

    ``jumps``: :func:`real_jumps` of ``angles`` when the caller has them already.
    """
    if angles.shape[0] < 2:
        return np.zeros(angles.shape[1])
    if jumps is None:
        jumps = real_jump_angles(angles, seq, degrees, threshold)
    steps = wobble(angles, seq.text, degrees=degrees)
    return np.where(jumps[1:] > 0, 0.0, steps).max(axis=0)


def turns_within(values: np.ndarray, low: np.ndarray, high: np.ndarray,
                 period: float) -> tuple[np.ndarray, np.ndarray]:
    """Whole turns putting unwrapped curves inside ``[low, high]``, and what is left.

    ``values`` (frames, ...) along axis 0, ``low``/``high`` broadcast against one frame. The
    curves are unwrapped, then each value takes, among the turns of least violation, the one
    nearest the unwrapped curve shifted as its frame 0 needs (so a repaired curve is its own
    repair). Returns the turns relative to ``values`` and the violation no turn removes.
    """
    unwrapped = unwrap_angles(values, axis=0, degrees=period == 360.0)
    turns = np.round((unwrapped - values) / period)
    klo, khi, violation = _allowed_turns(unwrapped, low, high, period)
    anchor = np.clip(0.0, klo[0], khi[0])
    extra = np.clip(anchor, klo, khi)
    return turns + extra, violation


def shift_turns(values: np.ndarray, turns: np.ndarray, period: float) -> np.ndarray:
    """``values + turns * period``, the values with no turn bit-identical."""
    return apply_turns(values, turns, period)
