"""What a user sees of an Euler curve: the wobble between keys and the best rotation order.

Blender, Maya and MotionBuilder interpolate Euler keys component by component. Between two
keys they show the rotation of the averaged angles, which is the rotation halfway between the
keys (their slerp midpoint) only when the two triplets are near each other as triplets. The
*wobble* of a step measures the difference: a wrap has a wobble of 180 degrees, a flip a large
one, a good step one near 0.

Near gimbal lock no Euler reading of a rotation is smooth in its order. The cure riggers use
is another rotation order: :func:`recommend_order` tells which one keeps its middle angle
farthest from lock over a take (:func:`eulerfilter.repair.advise_order`, the rule the
command line's automatic reorder follows, weighs first what each order's repaired curve
shows between keys).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from . import _checks, _convert
from ._jumps import rotation_angle
from ._seq import parse_seq
from .conversions import _to_radians, euler_to_quat, quat_to_euler

if TYPE_CHECKING:
    import numpy.typing as npt

__all__ = ["OrderAdvice", "recommend_order", "wobble"]

#: The Tait-Bryan orders, then the proper Euler orders (uppercase; lowercase for extrinsic).
TAIT_BRYAN = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
PROPER = ("XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ")


def wobble(angles: npt.ArrayLike, seq: str, *, axis: int = 0,
           degrees: bool = False) -> npt.NDArray[np.float64]:
    """Return, per step of a curve, how far component-wise interpolation strays from slerp.

    For consecutive keys ``p`` and ``q`` (triplets of ``seq``), the wobble of the step is the
    angle of the rotation between ``R((p + q) / 2)``, what a DCC shows halfway between the
    keys when it interpolates each angle on its own, and the slerp midpoint of ``R(p)`` and
    ``R(q)`` (the rotation halfway along the shortest path between them). A continuous
    reading of a smooth motion has a wobble near 0; a 360-degree wrap has one of 180
    degrees, and a 180-degree flip (``(a + pi, pi - b, c + pi)``, whose averaged middle
    angle sits at lock) a large one.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Triplets in sequence order (angle ``a`` belongs to the first letter of ``seq``),
        radians unless ``degrees``; ``axis`` is the time axis.
    seq : str
        Three letters, scipy's rule: lowercase = extrinsic (``"xyz"``:
        ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
        ``R = Rz(a) @ Rx(b) @ Ry(c)``).
    axis : int, optional
        The time axis (not the last one).
    degrees : bool, optional
        Angles in, and wobble out, in degrees.

    Returns
    -------
    ndarray
        The shape of ``angles`` without its last axis, one shorter along ``axis``: the
        wobble of the step into each key from the key before, in ``[0, pi]`` (or
        ``[0, 180]`` degrees). Where two keys are exactly half a turn apart the slerp
        midpoint is not unique; the one through ``p + q`` (quaternions on one hemisphere)
        is used.

    Raises
    ------
    ValueError
        For a bad ``seq``, shape or ``axis``, or angles that are not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter import wobble
    >>> keys = [[170.0, 10.0, 0.0], [-175.0, 10.0, 0.0], [-160.0, 10.0, 0.0]]
    >>> np.round(wobble(keys, "ZXY", degrees=True), 6) + 0  # a 360-degree wrap, a fine step
    array([180.,   0.])
    >>> flip = [[10.0, 20.0, 30.0], [190.0, 160.0, 210.0]]  # the other branch: same rotation
    >>> float(np.round(wobble(flip, "ZYX", degrees=True)[0], 6))
    70.0
    """
    parse_seq(seq)  # validates seq first
    degrees = _checks.check_flag(degrees, "degrees")
    array = _checks.check_angles(angles)
    _checks.check_series(array, "angles", "three Euler angles in sequence order")
    axis = _checks.check_axis(axis, array.ndim)
    array = np.moveaxis(array, axis, 0)
    if array.shape[0] < 2:
        return np.moveaxis(np.zeros((0,) + array.shape[1:-1]), 0, axis)
    seq_info = parse_seq(seq)
    curves = array.reshape(array.shape[0], -1, 3)  # (frames, curves, 3)
    result = np.empty((curves.shape[0] - 1, curves.shape[1]))
    # Blocks of frames, all curves at once: the temporaries stay in cache and no fresh pages
    # are taken per call; every value is computed as on the whole array (row by row).
    frames = max(1, _convert.BLOCK // max(curves.shape[1], 1))
    for start in range(0, result.shape[0] if curves.shape[1] else 0, frames):
        block = curves[start : start + frames + 1]  # one frame more: the last step's key
        first, second = block[:-1], block[1:]
        keys = _convert.euler_to_quat(_to_radians(block, degrees), seq_info)  # each key once
        p, q = keys[:-1], keys[1:]
        shown = _convert.euler_to_quat(_to_radians(0.5 * first + 0.5 * second, degrees),
                                       seq_info)
        q = np.where((np.einsum("...i,...i->...", p, q) < 0)[..., None], -q, q)
        middle = p + q
        middle /= np.linalg.norm(middle, axis=-1, keepdims=True)
        result[start : start + frames] = rotation_angle(shown, middle)
    if degrees:
        result = np.rad2deg(result)
    return np.moveaxis(result.reshape((array.shape[0] - 1,) + array.shape[1:-1]), 0, axis)


class OrderAdvice(NamedTuple):
    """The answer of :func:`recommend_order`.

    Attributes
    ----------
    seq : str
        The order whose middle angle stays farthest from gimbal lock.
    clearance : float
        Its smallest distance from lock over all the rotations (degrees or radians, as asked).
    current : float or None
        The same for the order given (None when quaternions came without one).
    clearances : dict of str to float
        Every candidate order and its clearance, in candidate order.
    wobbles : dict of str to float or None
        Where the advice was ranked by what a user sees
        (:func:`eulerfilter.repair.advise_order`): the worst wobble of the repaired curve in
        every order evaluated, the given one first. None for :func:`recommend_order`, which
        ranks by clearance alone.
    winding : tuple of str
        The orders evaluated whose repaired outer angles wind (both span more than 1.5
        turns); empty for :func:`recommend_order`.

    Examples
    --------
    >>> import numpy as np
    >>> advice = recommend_order(np.array([[0.0, 88, 0], [10, 89, 5]]), "ZXY", degrees=True)
    >>> advice.seq, round(advice.current, 3), advice.wobbles
    ('ZYX', 1.0, None)
    """

    seq: str
    clearance: float
    current: float | None
    clearances: dict
    wobbles: dict | None = None
    winding: tuple[str, ...] = ()


def _candidates(seq: str | None) -> tuple[str, ...]:
    """Tait-Bryan orders, and proper ones where ``seq`` is proper, in ``seq``'s case."""
    orders: tuple[str, ...] = TAIT_BRYAN
    if seq is not None and seq[0] == seq[2]:
        orders = TAIT_BRYAN + PROPER
    if seq is not None and seq.islower():
        orders = tuple(order.lower() for order in orders)
    return orders


def recommend_order(rotations: npt.ArrayLike, seq: str | None = None, *, degrees: bool = False,
                    scalar_first: bool = False) -> OrderAdvice:
    """Return the rotation order whose middle angle stays farthest from gimbal lock.

    Near lock (Tait-Bryan middle angle ``b = +-pi/2``, proper Euler ``b = 0`` or ``pi``) no
    Euler reading of a motion is smooth: the outer angles swing fast and wind. Another order
    puts the lock elsewhere. Each candidate order reads every rotation (its canonical
    triplet, middle angle in ``[-pi/2, pi/2]`` or ``[0, pi]``); its *clearance* is the
    smallest distance of that middle angle from lock over all the rotations (a take). The
    order of largest clearance wins.

    Parameters
    ----------
    rotations : array_like, shape (..., 3) or (..., 4)
        Euler triplets in the order of ``seq`` (last axis 3), or quaternions (last axis 4,
        scalar-last ``(x, y, z, w)`` unless ``scalar_first``; any norm > 0, either sign). A
        scipy ``Rotation`` is taken as quaternions. Every rotation counts, whatever the
        leading axes.
    seq : str, optional
        The order of the triplets (required for them): lowercase = extrinsic
        (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
        ``R = Rz(a) @ Rx(b) @ Ry(c)``). With quaternions it is the order they are keyed in
        now, reported as ``current``. The candidates are the six Tait-Bryan orders, and
        the six proper ones too where ``seq`` is proper, in ``seq``'s case (uppercase
        without it).
    degrees : bool, optional
        Triplets in, and clearances out, in degrees.
    scalar_first : bool, optional
        Quaternions are ``(w, x, y, z)``.

    Returns
    -------
    OrderAdvice
        ``(seq, clearance, current, clearances)`` (``wobbles`` None, ``winding`` empty:
        clearance alone; :func:`eulerfilter.repair.advise_order` also reads what each order
        shows between keys). Ties go to the order given, then to the first candidate
        (``XYZ, XZY, YXZ, YZX, ZXY, ZYX``, then ``XYX ... ZYZ``). With no rotation at all
        every clearance is a quarter turn.

    Raises
    ------
    ValueError
        For a bad ``seq`` or shape, triplets without ``seq``, non-finite values or a zero
        quaternion.

    Examples
    --------
    An upper arm raised to the side, keyed in ZXY: its X angle passes near 90 degrees.

    >>> import numpy as np
    >>> from eulerfilter import recommend_order
    >>> arm = np.stack([np.linspace(-10, 25, 50), np.linspace(0, 82, 50),
    ...                 np.linspace(-20, 20, 50)], axis=-1)
    >>> advice = recommend_order(arm, "ZXY", degrees=True)
    >>> advice.seq, round(advice.clearance, 1), round(advice.current, 1)
    ('XZY', 80.0, 8.0)
    >>> round(advice.clearances["ZYX"], 1)
    70.0
    """
    if seq is not None:
        parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    array = rotations.as_quat() if hasattr(rotations, "as_quat") else rotations
    array = _checks.as_float_array(array, "rotations")
    if array.ndim == 0 or array.shape[-1] not in (3, 4):
        raise ValueError("rotations: expected a last axis of 3 Euler angles or 4 quaternion "
                         f"components, got shape {array.shape}")
    if array.shape[-1] == 3:
        if seq is None:
            raise ValueError("seq: expected the order of the Euler triplets (rotations has a "
                             "last axis of 3), got None")
        quat = euler_to_quat(array, seq, degrees=degrees)
    else:
        quat = array
    quat = quat.reshape(-1, 4)
    quarter = 90.0 if degrees else np.pi / 2
    clearances = {}
    for order in _candidates(seq):
        if quat.shape[0] == 0:
            clearances[order] = quarter
            continue
        middle = np.abs(quat_to_euler(quat, order, degrees=degrees,
                                      scalar_first=scalar_first)[:, 1])
        if order[0] == order[2]:  # proper: locks at 0 and a half turn
            distance = np.minimum(middle, 2 * quarter - middle)
        else:  # Tait-Bryan: locks at +-a quarter turn
            distance = quarter - middle
        clearances[order] = float(max(distance.min(), 0.0))
    current = None
    if seq is not None:
        current = clearances[seq] if seq in clearances else None
    best = max(clearances, key=lambda order: (clearances[order], order == seq))
    return OrderAdvice(best, clearances[best], current, clearances)
