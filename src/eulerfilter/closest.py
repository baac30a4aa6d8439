"""The closest equivalent triplet: the public front over :mod:`eulerfilter._equivalents`.

The equivalent triplets (whole turns, the second branch, the gimbal-lock continuum) and the
closest-triplet rule are stated once, in the package docstring (see Conventions) and in
docs/conventions.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _checks, _scalar
from ._equivalents import closest, working_units
from ._seq import parse_seq

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = ["closest_euler"]


def closest_euler(angles: npt.ArrayLike, seq: str, *, reference: npt.ArrayLike,
                  degrees: bool = False, lock_tol: float = 1e-9,
                  bounds: npt.ArrayLike | None = None) -> npt.NDArray[np.float64]:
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
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    reference : array_like, shape broadcastable against ``angles``
        Triplets to stay close to, in the same unit.
    degrees : bool, optional
        Angles and reference are in degrees (shifts of 360); otherwise radians.
    lock_tol : float, optional
        A middle angle within ``lock_tol`` radians of gimbal lock counts as locked. The outer
        angles are then chosen on the continuum, which moves the rotation by at most
        ``pi * lock_tol``; the middle angle keeps its branch (the mirrored one is at most
        ``2 * lock_tol`` closer).
    bounds : array_like, shape (3, 2) or (..., 3, 2), optional
        Joint limits: per angle ``[low, high]`` or None, in the unit of ``angles``. The result
        is then the closest triplet inside them (at lock: the continuum inside them), or where
        none is inside the one of least violation (summed distance outside), then closest.
        :func:`bounds_violation` tells which results are outside.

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
    if bounds is None:
        single = _scalar.closest_euler(angles, seq, reference, degrees, lock_tol)
        if single is not None:  # one rotation: the scalar path, bit-identical (see _scalar)
            return single
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    lock_tol = _checks.check_lock_tol(lock_tol)
    angles = _checks.check_angles(angles)
    reference = _checks.check_reference(reference, angles.shape)
    period, tol = working_units(degrees, lock_tol)
    if bounds is not None:
        from ._bounds import check_bounds, closest_within

        batch = np.broadcast_shapes(angles.shape, reference.shape)[:-1]
        return closest_within(angles, reference, check_bounds(bounds, batch), seq_info,
                              degrees, lock_tol)
    return closest(angles, reference, seq_info, period, tol)
