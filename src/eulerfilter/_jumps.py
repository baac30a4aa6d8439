"""Real jumps: frames where the rotation itself moves far, as opposed to its Euler triplet.

One definition serves both ``unroll(jump_threshold=...)`` and the BVH reports, so what
``eulerfilter check`` calls a real jump is exactly where the filter treats one.
"""

from __future__ import annotations

import numpy as np

from ._convert import euler_to_quat
from ._equivalents import period_of
from ._seq import Sequence


def rotation_angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the angle (radians) of the rotation taking unit quaternion ``p`` to ``q``.

    ``4 * atan2(|q - p|, |q + p|)`` after putting ``q`` on ``p``'s hemisphere (the two norms
    are ``2 sin(angle / 4)`` and ``2 cos(angle / 4)``): accurate for small angles too, where
    ``arccos`` of a dot product loses half the digits.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import rotation_angle
    >>> half = np.deg2rad(60.0) / 2
    >>> p, q = np.array([0, 0, 0, 1.0]), np.array([np.sin(half), 0, 0, -np.cos(half)])
    >>> round(float(np.rad2deg(rotation_angle(p, q))), 9)
    60.0
    """
    sign = np.where(np.einsum("...i,...i->...", p, q) < 0, -1.0, 1.0)[..., None]
    q = q * sign
    return 4.0 * np.arctan2(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))


def real_jump_angles(
    angles: np.ndarray, seq: Sequence, degrees: bool, threshold: float
) -> np.ndarray:
    """Rotation change of each frame from the one before, where it exceeds ``threshold``.

    Parameters
    ----------
    angles : ndarray, shape (T, N, 3)
        N curves along axis 0, in the unit given by ``degrees``.
    seq : Sequence
        Their rotation sequence.
    degrees : bool
        Unit of ``angles``, ``threshold`` and the result.
    threshold : float
        Smallest rotation change (exclusive) that counts as a real jump.

    Returns
    -------
    ndarray, shape (T, N)
        The rotation angle of every real jump, 0 elsewhere (and at frame 0).

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import real_jump_angles
    >>> from eulerfilter._seq import parse_seq
    >>> curve = np.array([[[0.0, 0.0, 0.0]], [[5.0, 0.0, 0.0]], [[5.0, 0.0, 50.0]]])
    >>> real_jump_angles(curve, parse_seq("xyz"), True, 30.0).round(6)
    array([[ 0.],
           [ 0.],
           [50.]])
    """
    period = period_of(degrees)
    steps = angles[1:] - angles[:-1]
    steps -= period * np.rint(steps / period)
    jumps = np.zeros(angles.shape[:-1])
    # A rotation moves at most the sum of its angle changes (each factor of R = R1 R2 R3 by
    # its own), so quaternions are only built for the few steps that could be real jumps.
    frame, series = np.nonzero(np.abs(steps).sum(axis=-1) > threshold)
    if len(frame):
        scale = np.pi / 180.0 if degrees else 1.0
        before = euler_to_quat(angles[frame, series] * scale, seq)
        after = euler_to_quat(angles[frame + 1, series] * scale, seq)
        angle = rotation_angle(before, after) / scale
        jumps[frame + 1, series] = np.where(angle > threshold, angle, 0.0)
    return jumps
