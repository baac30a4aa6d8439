"""Conversions between Euler angles, quaternions and rotation matrices for all 24 sequences.

The public fronts: they validate, then call the kernels of :mod:`eulerfilter._convert` (and of
:mod:`eulerfilter._equivalents` for ``reference=``). Conventions: see the package docstring
and docs/conventions.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from . import _checks, _scalar
from . import _convert as kernels
from ._equivalents import closest, working_units
from ._seq import Sequence, parse_seq

if TYPE_CHECKING:
    import numpy.typing as npt

    class _HasAsMatrix(Protocol):
        """A rotation object with an ``as_matrix()`` method (e.g. SciPy's ``Rotation``)."""

        def as_matrix(self) -> npt.ArrayLike: ...

__all__ = ["euler_to_matrix", "euler_to_quat", "matrix_to_euler", "quat_to_euler", "reorder"]

def _to_radians(angles: np.ndarray, degrees: bool) -> np.ndarray:
    """Radians; degrees first lose pairs of whole turns exactly (``fmod`` by 720 is exact).

    Pairs of turns, so that quaternions keep their sign (a half angle moves by 2*pi); this
    keeps huge degree angles as accurate as small ones.
    """
    return np.deg2rad(np.fmod(angles, 720.0)) if degrees else angles


def _finish(angles_rad: np.ndarray, seq: Sequence, reference: object, degrees: bool,
            lock_tol: float) -> np.ndarray:
    """Convert canonical radians to the caller's unit and move them next to ``reference``."""
    angles = np.rad2deg(angles_rad) if degrees else angles_rad
    if reference is None:
        return angles
    ref = _checks.check_reference(reference, angles.shape)
    period, tol = working_units(degrees, lock_tol)
    return closest(angles, ref, seq, period, tol)


def euler_to_quat(angles: npt.ArrayLike, seq: str, *, degrees: bool = False,
                  scalar_first: bool = False) -> npt.NDArray[np.float64]:
    """Convert Euler angles to unit quaternions.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``).
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    degrees : bool, optional
        Angles are in degrees instead of radians.
    scalar_first : bool, optional
        Return ``(w, x, y, z)`` instead of the default scalar-last ``(x, y, z, w)``.

    Returns
    -------
    ndarray, shape (..., 4)
        Unit quaternions (Hamilton product, active rotation of column vectors), float64.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter import euler_to_quat
    >>> np.round(euler_to_quat([90, 0, 0], "xyz", degrees=True), 6)
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    single = _scalar.euler_to_quat(angles, seq, degrees, scalar_first)
    if single is not None:  # one rotation: the scalar path, bit-identical (see _scalar)
        return single
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    scalar_first = _checks.check_flag(scalar_first, "scalar_first")
    angles = _checks.check_angles(angles)
    quat = kernels.euler_to_quat(_to_radians(angles, degrees), seq_info)
    return np.roll(quat, 1, axis=-1) if scalar_first else quat


def euler_to_matrix(angles: npt.ArrayLike, seq: str, *,
                    degrees: bool = False) -> npt.NDArray[np.float64]:
    """Convert Euler angles to rotation matrices.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``).
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    degrees : bool, optional
        Angles are in degrees instead of radians.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Rotation matrices ``R`` acting on column vectors (``v' = R @ v``), float64.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter import euler_to_matrix
    >>> np.round(euler_to_matrix([90, 0, 0], "ZYX", degrees=True), 6) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    angles = _checks.check_angles(angles)
    quat = kernels.euler_to_quat(_to_radians(angles, degrees), seq_info)
    return kernels.quat_to_matrix(quat)


def quat_to_euler(quat: npt.ArrayLike, seq: str, *, reference: npt.ArrayLike | None = None,
                  degrees: bool = False, scalar_first: bool = False,
                  lock_tol: float = 1e-9) -> npt.NDArray[np.float64]:
    """Convert quaternions to Euler angles: canonical, or the triplet closest to a reference.

    Parameters
    ----------
    quat : array_like, shape (..., 4), or scipy.spatial.transform.Rotation
        Quaternions, scalar-last ``(x, y, z, w)`` unless ``scalar_first=True``. Any norm > 0 and
        either sign is accepted. A scipy ``Rotation`` is read through ``as_quat()`` (always
        scalar-last, so ``scalar_first`` does not apply to it).
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    reference : array_like, shape broadcastable to (..., 3), optional
        Triplets (in the output unit) to stay close to; see :func:`closest_euler`.
    degrees : bool, optional
        Return (and read ``reference``) in degrees instead of radians.
    scalar_first : bool, optional
        Read the quaternion as ``(w, x, y, z)``.
    lock_tol : float, optional
        With ``reference``: radians from gimbal lock within which the middle angle counts as
        locked (see :func:`closest_euler`).

    Returns
    -------
    ndarray, shape (..., 3)
        Angles in sequence order. Without ``reference`` the canonical triplet: first and third
        angle in [-pi, pi], middle in [-pi/2, pi/2] (Tait-Bryan) or [0, pi] (proper Euler); at
        gimbal lock (within rounding, about 1e-15 rad, where the outer angles are numerically
        indeterminate) the third angle is 0, as in scipy. With ``reference``, the equivalent triplet
        with the smallest L1 distance to it. Every result encodes the input rotation to
        rounding (about 1e-15 rad), also next to gimbal lock; the one exception is a
        reference-decided split within ``lock_tol`` of lock (at most ``pi * lock_tol``).

    Raises
    ------
    ValueError
        For a bad ``seq``, shape, a non-finite value or a zero quaternion (with its index).

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter import quat_to_euler
    >>> s = np.sqrt(0.5)
    >>> quat_to_euler([0.0, 0.0, s, s], "xyz", degrees=True)
    array([ 0.,  0., 90.])
    >>> quat_to_euler([0.0, 0.0, s, s], "xyz", degrees=True, reference=[0, 0, 400])
    array([  0.,   0., 450.])
    """
    single = _scalar.quat_to_euler(quat, seq, reference, degrees, scalar_first, lock_tol)
    if single is not None:  # one rotation: the scalar path, bit-identical (see _scalar)
        return single
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    scalar_first = _checks.check_flag(scalar_first, "scalar_first")
    lock_tol = _checks.check_lock_tol(lock_tol)
    from_rotation = hasattr(quat, "as_quat")
    quat = _checks.check_quat(quat)
    if scalar_first and not from_rotation:
        quat = np.roll(quat, -1, axis=-1)
    return _finish(kernels.quat_to_euler(quat, seq_info), seq_info, reference, degrees, lock_tol)


def matrix_to_euler(matrix: npt.ArrayLike | _HasAsMatrix, seq: str, *,
                    reference: npt.ArrayLike | None = None, degrees: bool = False,
                    lock_tol: float = 1e-9) -> npt.NDArray[np.float64]:
    """Convert rotation matrices to Euler angles: canonical, or closest to a reference.

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices acting on column vectors; orthonormal to 1e-6 with determinant > 0.
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    reference : array_like, shape broadcastable to (..., 3), optional
        Triplets (in the output unit) to stay close to; see :func:`closest_euler`.
    degrees : bool, optional
        Return (and read ``reference``) in degrees instead of radians.
    lock_tol : float, optional
        With ``reference``: radians from gimbal lock within which the middle angle counts as
        locked (see :func:`closest_euler`).

    Returns
    -------
    ndarray, shape (..., 3)
        Angles in sequence order, with the ranges of :func:`quat_to_euler`. The matrix is read
        through its quaternion (largest-component method) and never through ``arcsin``, so the
        result stays accurate next to gimbal lock.

    Raises
    ------
    ValueError
        For a bad ``seq`` or shape, non-finite values, a determinant <= 0 or a matrix that is
        not orthonormal, with the index of the first bad matrix.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter import matrix_to_euler
    >>> rz90 = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    >>> matrix_to_euler(rz90, "ZYX", degrees=True)
    array([90.,  0.,  0.])
    """
    single = _scalar.matrix_to_euler(matrix, seq, reference, degrees, lock_tol)
    if single is not None:  # one rotation: the scalar path, bit-identical (see _scalar)
        return single
    seq_info = parse_seq(seq)
    degrees = _checks.check_flag(degrees, "degrees")
    lock_tol = _checks.check_lock_tol(lock_tol)
    # The happy path validates as it converts: a cheap screen per block (orthonormal well
    # within tolerance, det > 0). Anything it does not pass gets the full check, whose error
    # names the first bad matrix, and is converted only if that accepts it.
    array = (cast(Any, matrix).as_matrix() if callable(getattr(matrix, "as_matrix", None))
             else matrix)
    array = _checks.as_float_array(array, "matrix")
    angles = None
    if array.ndim >= 2 and array.shape[-2:] == (3, 3):
        angles = kernels.matrix_to_euler(array, seq_info, screen=True)
    if angles is None:
        angles = kernels.matrix_to_euler(_checks.check_matrix(array), seq_info, screen=False)
    # (The full check raised, or the kernel converted.)
    return _finish(cast(np.ndarray, angles), seq_info, reference, degrees, lock_tol)


def reorder(angles: npt.ArrayLike, seq: str, new_seq: str, *,
            reference: npt.ArrayLike | None = None,
            degrees: bool = False) -> npt.NDArray[np.float64]:
    """Express the rotations of ``angles`` (in ``seq``) as Euler angles of ``new_seq``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in the order of ``seq``.
    seq, new_seq : str
        Source and target sequences; see Conventions.
    reference : array_like, shape broadcastable to (..., 3), optional
        Triplets of ``new_seq`` to stay close to; without it the canonical triplet.
    degrees : bool, optional
        Angles (input, output and reference) are in degrees.

    Returns
    -------
    ndarray, shape (..., 3)
        The same rotations in ``new_seq``.

    Examples
    --------
    >>> from eulerfilter import reorder
    >>> reorder([30.0, 0.0, 0.0], "xyz", "ZYX", degrees=True)
    array([ 0.,  0., 30.])
    """
    seq_info = parse_seq(seq)
    new_info = parse_seq(new_seq)
    degrees = _checks.check_flag(degrees, "degrees")
    angles = _checks.check_angles(angles)
    quat = kernels.euler_to_quat(_to_radians(angles, degrees), seq_info)
    return _finish(kernels.quat_to_euler(quat, new_info), new_info, reference, degrees, 1e-9)
