"""A short synthetic motion that shows every problem eulerfilter repairs (for ``eulerfilter demo``).

Four joints, each in its own BVH rotation order, move smoothly; their rotations are then turned
into Euler angles the naive way, frame by frame with no memory of the previous frame
(``quat_to_euler(q, seq, degrees=True)``, the canonical triplet). That is what many
exporters, solvers and ML pipelines do, and it produces:

- ``Hips`` (``ZXY``): spins three turns about the vertical axis: a 360-degree sawtooth;
- ``Chest`` (``XYZ``): bends over backwards past 180 degrees: a wrap of the first angle;
- ``LeftArm`` (``ZYX``): raised through gimbal lock (middle angle past 90 degrees): the
  other branch ``(a + 180, 180 - b, c + 180)``, a 180-degree flip of two curves;
- ``Head`` (``YXZ``): turned around, looking back and forth over the shoulder: a wrap at
  +-180 degrees on every swing.

BVH channel orders map to ``seq`` directly (``Zrotation Xrotation Yrotation`` is ``"ZXY"``;
see Conventions). Nothing is random and nothing is read from disk, so every run gives the same file.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from ..bvh import JointSpec, channels_to_seq
from ..conversions import euler_to_quat, quat_to_euler

#: Frames and seconds per frame of the demo motion (4 seconds at 60 fps).
FRAMES = 240
FRAME_TIME = 1.0 / 60.0


def _joint(name: str, parent: int | None, offset: tuple[float, float, float], seq: str, *,
           positions: bool = False,
           end_site: tuple[float, float, float] | None = None) -> JointSpec:
    position = ("Xposition", "Yposition", "Zposition") if positions else ()
    rotation = tuple(f"{axis}rotation" for axis in seq)
    return JointSpec(name, parent, offset, position + rotation, end_site)


#: Hips -> Chest -> (LeftArm, Head), each in its own rotation order (see :data:`ORDERS`).
SKELETON: tuple[JointSpec, ...] = (
    _joint("Hips", None, (0.0, 95.0, 0.0), "ZXY", positions=True),
    _joint("Chest", 0, (0.0, 20.0, 0.0), "XYZ"),
    _joint("LeftArm", 1, (18.0, 25.0, 0.0), "ZYX", end_site=(28.0, 0.0, 0.0)),
    _joint("Head", 1, (0.0, 35.0, 0.0), "YXZ", end_site=(0.0, 20.0, 0.0)),
)

#: Each joint's rotation order, the ``seq`` of its rotation channels.
# (Every joint has its three rotation channels, so a seq.)
ORDERS: tuple[str, ...] = tuple(cast(str, channels_to_seq(joint.channels)) for joint in SKELETON)


def true_angles(frames: int = FRAMES) -> np.ndarray:
    """Return the smooth true motion, shape (frames, joints, 3), degrees in ``seq`` order.

    Examples
    --------
    >>> true_angles().shape
    (240, 4, 3)
    """
    t = np.linspace(0.0, 1.0, frames)
    wave = np.sin(2 * np.pi * t)
    hips = [10 * np.sin(4 * np.pi * t), 8 * wave, 1080 * t]  # Z lean, X sway, three Y turns
    chest = [200 * np.sin(np.pi * t), 15 * wave, 10 * np.cos(2 * np.pi * t)]  # X bend past 180
    # Arm raised through gimbal lock: the middle (Y) angle rises to 120 and comes back down.
    arm = [40 * wave, 120 * np.sin(np.pi * t), 30 + 20 * np.sin(4 * np.pi * t)]
    head = [180 + 40 * np.sin(6 * np.pi * t), 10 * wave, 5 * np.sin(8 * np.pi * t)]  # looks back
    return np.stack([np.column_stack(j) for j in (hips, chest, arm, head)], axis=1)


def naive_angles(frames: int = FRAMES) -> np.ndarray:
    """Convert the motion frame by frame without reference: full of wraps and flips.

    Each joint's rotation goes to a quaternion and back with ``quat_to_euler(q, seq,
    degrees=True)``: the canonical triplet, first and third angle in [-180, 180], middle in
    [-90, 90].

    Returns
    -------
    ndarray, shape (frames, joints, 3)
        Degrees, in each joint's ``seq`` order.

    Examples
    --------
    >>> angles = naive_angles()
    >>> bool(np.abs(angles).max() <= 180), bool(np.abs(np.diff(angles, axis=0)).max() > 300)
    (True, True)
    """
    truth = true_angles(frames)
    out = np.empty_like(truth)
    for j, seq in enumerate(ORDERS):
        quat = euler_to_quat(truth[:, j], seq, degrees=True)
        out[:, j] = quat_to_euler(quat, seq, degrees=True)
    return out


def root_positions(frames: int = FRAMES) -> np.ndarray:
    """Return the root's path, walking 2 m along z, bobbing: shape (frames, 3), centimetres.

    Examples
    --------
    >>> root_positions()[-1]
    array([  0., 95., 200.])
    """
    t = np.linspace(0.0, 1.0, frames)
    bob = 3 * np.sin(8 * np.pi * t) ** 2
    return np.column_stack([np.zeros(frames), 95 + bob, 200 * t])


def demo_values(frames: int = FRAMES) -> np.ndarray:
    """Return the BVH frame table of the naive motion, shape (frames, channels).

    Channels are those of :data:`SKELETON` in file order: root positions, then each joint's
    rotations; angles from :func:`naive_angles`.

    Examples
    --------
    >>> demo_values().shape
    (240, 15)
    """
    angles = naive_angles(frames)
    columns = [root_positions(frames)] + [angles[:, j] for j in range(len(SKELETON))]
    return np.concatenate(columns, axis=1)
