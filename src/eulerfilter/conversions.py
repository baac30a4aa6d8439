"""Conversions between Euler angles, quaternions and rotation matrices for all 24 sequences.

Conventions (the same in every docstring): ``seq`` is three letters, lowercase = extrinsic
(``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
``R = Rz(a) @ Rx(b) @ Ry(c)``); angles are in sequence order on the last axis; rotations are
active, right-handed, acting on column vectors; quaternions are scalar-last ``(x, y, z, w)``
unless ``scalar_first=True``.

Quaternion to Euler uses a direct method (Bernardes & Viollet, PLoS ONE 17(11) e0276302, 2022):
the middle angle and the half sum and half difference of the outer angles each come from one
``atan2``, so the result is accurate to rounding at every distance from gimbal lock, without the
tolerance band of scipy's ``as_euler`` or the lost digits of an ``arcsin`` formula.
"""

from __future__ import annotations

import numpy as np

from . import _checks, _scalar
from ._seq import Sequence, parse_seq
from .closest import closest_kernel

#: Rows per block in the vectorised kernels: large enough to amortise NumPy's per-call cost,
#: small enough that the temporaries stay in cache and are reused between blocks.
BLOCK = 1 << 14

def _axis_quat(angle: np.ndarray, axis: int) -> np.ndarray:
    """Quaternions (scalar-last) of rotations by ``angle`` about a coordinate axis."""
    half = 0.5 * angle
    quat = np.zeros(angle.shape + (4,))
    quat[..., axis] = np.sin(half)
    quat[..., 3] = np.cos(half)
    return quat


def _quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-last quaternions."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )


def _intrinsic_angles(angles: np.ndarray, seq: Sequence) -> np.ndarray:
    """Angles in intrinsic order: an extrinsic triplet is the reversed intrinsic one."""
    return angles[..., ::-1] if seq.extrinsic else angles


def _euler_to_quat_kernel(angles: np.ndarray, seq: Sequence) -> np.ndarray:
    """Return unit quaternions (scalar-last) of radian angles; no validation."""
    a, b, c = np.moveaxis(_intrinsic_angles(angles, seq), -1, 0)
    i, j, k = seq.axes
    return _quat_multiply(_quat_multiply(_axis_quat(a, i), _axis_quat(b, j)), _axis_quat(c, k))


def _quat_to_matrix_kernel(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit scalar-last quaternions."""
    x, y, z, w = np.moveaxis(quat, -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    rows = [
        [1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
        [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
        [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def _matrix_to_quat_kernel(matrix: np.ndarray) -> np.ndarray:
    """Scalar-last quaternions of rotation matrices, robust for every angle.

    Each matrix is read through the largest of ``w, x, y, z`` (Shepperd's choice), so no
    component is found by dividing by a small number; the result is the quaternion of the
    nearest rotation for matrices that are orthonormal to rounding.
    """
    m = matrix
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    # 4*w^2 - 1 = trace, 4*x^2 - 1 = 2*m00 - trace, ...: pick the largest square per item.
    squares = np.stack(
        [
            2 * m[..., 0, 0] - trace,
            2 * m[..., 1, 1] - trace,
            2 * m[..., 2, 2] - trace,
            trace,
        ],
        axis=-1,
    )
    choice = np.argmax(squares, axis=-1)
    # Off-diagonal sums and differences: 4*w*x = m21 - m12, 4*x*y = m10 + m01, ...
    wx = m[..., 2, 1] - m[..., 1, 2]
    wy = m[..., 0, 2] - m[..., 2, 0]
    wz = m[..., 1, 0] - m[..., 0, 1]
    xy = m[..., 1, 0] + m[..., 0, 1]
    xz = m[..., 0, 2] + m[..., 2, 0]
    yz = m[..., 2, 1] + m[..., 1, 2]
    # Row r holds 4*q_r*(x, y, z, w) for the chosen component r.
    candidates = np.stack(
        [
            np.stack([1 + squares[..., 0], xy, xz, wx], axis=-1),
            np.stack([xy, 1 + squares[..., 1], yz, wy], axis=-1),
            np.stack([xz, yz, 1 + squares[..., 2], wz], axis=-1),
            np.stack([wx, wy, wz, 1 + squares[..., 3]], axis=-1),
        ],
        axis=-2,
    )
    quat = np.take_along_axis(candidates, choice[..., None, None], axis=-2)[..., 0, :]
    return quat / np.linalg.norm(quat, axis=-1, keepdims=True)


def _quat_to_euler_kernel(quat: np.ndarray, seq: Sequence) -> np.ndarray:
    """Canonical radian angles (sequence order) of non-zero scalar-last quaternions.

    The first and third angles are in [-pi, pi], the middle one in [-pi/2, pi/2] (Tait-Bryan)
    or [0, pi] (proper Euler). At lock to rounding, where the outer angles are numerically
    indeterminate, the third angle in sequence order is 0.
    """
    rows = quat.reshape(-1, 4)
    angles = np.empty((rows.shape[0], 3))
    # Blocks keep every temporary small and reused (in cache, no fresh pages to fault in).
    for start in range(0, rows.shape[0], BLOCK):
        stop = start + BLOCK
        _quat_rows_to_euler(rows[start:stop], seq, angles[start:stop], quat.shape[:-1], start)
    return angles.reshape(quat.shape[:-1] + (3,))


def _proper_components(comps: np.ndarray, seq: Sequence) -> tuple[np.ndarray, ...]:
    """``(p_w, p_i, p_j, p_k)`` of the proper sequence ``(i, j, i)`` the quaternion reads as.

    For a proper sequence, ``q = q_i(a) q_j(b) q_i(c)`` is
    ``cos(b/2) (cos hs + sin hs e_i) + sin(b/2) (cos hd e_j + parity * sin hd e_k)`` with
    ``hs = (a + c) / 2`` and ``hd = (a - c) / 2``. A Tait-Bryan ``q`` times ``q_j(pi/2)`` is
    that proper sequence with middle ``b + pi/2`` and third angle ``-parity * c`` (a quarter
    turn about ``j`` carries axis ``i`` onto ``-parity`` times axis ``k``); the product is
    taken unnormalised, ``q (1 + e_j)``, which scales every component alike.
    """
    i, j, k = seq.axes
    e = seq.parity
    w, qi, qj = comps[3], comps[i], comps[j]
    if seq.proper:
        qk = comps[3 - i - j]
        return w, qi, qj, (qk if e == 1 else np.negative(qk))
    qk = comps[k]
    if e == 1:
        return w - qj, qi - qk, qj + w, qk + qi
    return w - qj, qi + qk, qj + w, qi - qk


def _quat_rows_to_euler(
    quat: np.ndarray, seq: Sequence, out: np.ndarray, batch_shape: tuple[int, ...], offset: int
) -> None:
    """Fill ``out`` (n, 3) with the canonical angles of the (n, 4) quaternions ``quat``.

    The rows are items ``offset`` to ``offset + n`` of a batch of shape ``batch_shape`` (for
    error messages). Written with few temporaries, since this decides quat_to_euler's speed.
    """
    comps = quat.T
    # Extreme norms may overflow or underflow here; they are rescaled below.
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        p_w, p_i, p_j, p_k = _proper_components(comps, seq)
        buffer = np.multiply(p_i, p_i)
        outer = np.multiply(p_w, p_w)
        outer += buffer  # cos^2(b/2), up to the common scale
        inner = np.multiply(p_j, p_j)
        inner += np.multiply(p_k, p_k, out=buffer)  # sin^2(b/2)
        norm2 = np.add(outer, inner, out=buffer)
    _checks.check_quat_norms(norm2, comps, batch_shape, offset)
    if not (norm2.min() > 1e-200 and norm2.max() < 1e200):
        # Scaling leaves every atan2 unchanged; it guards the products against overflow and
        # underflow.
        scaled = quat / np.abs(quat).max(axis=1, keepdims=True)
        _quat_rows_to_euler(scaled, seq, out, batch_shape, offset)
        return

    col_first, col_third = (2, 0) if seq.extrinsic else (0, 2)
    # b = 2 atan2(sqrt(inner), sqrt(outer)) = atan2(2 sqrt(inner * outer), outer - inner).
    root = np.multiply(outer, inner, out=buffer)
    np.sqrt(root, out=root)
    root *= 2.0
    np.arctan2(root, outer - inner, out=out[:, 1])
    # first = hs + hd and third = hs - hd are the arguments of (p_w + i p_i)(p_j +- i p_k):
    # one atan2 each, already in [-pi, pi].
    ij, wk = np.multiply(p_i, p_j), np.multiply(p_w, p_k)
    wj, ik = np.multiply(p_w, p_j), np.multiply(p_i, p_k)
    np.arctan2(np.add(ij, wk, out=buffer), wj - ik, out=out[:, col_first])
    np.arctan2(np.subtract(ij, wk, out=ij), np.add(wj, ik, out=wj), out=out[:, col_third])

    # Lock to rounding: one half angle is atan2 of rounding noise (at an exact lock, of zeros).
    # Only the other is known, and the convention puts all of it into the first angle (in
    # sequence order). In this band (about 1e-15 rad of lock) dropping the noise moves the
    # rotation by less than 3e-15 rad.
    noise = (2.0 * np.finfo(np.float64).eps) ** 2
    lock_low = inner <= np.multiply(outer, noise, out=buffer)
    lock_high = outer <= np.multiply(inner, noise, out=buffer)
    if lock_low.any() or lock_high.any():
        _canonical_at_lock(out, lock_low, lock_high, p_w, p_i, p_j, p_k, seq)

    if not seq.proper:
        out[:, 1] -= 0.5 * np.pi
        if seq.parity == 1:  # c = -c' (not negative(): a zero third angle stays +0.0)
            np.subtract(0.0, out[:, col_third], out=out[:, col_third])


def _canonical_at_lock(out, lock_low, lock_high, p_w, p_i, p_j, p_k, seq: Sequence) -> None:
    """Put the determinate half angle into the first angle and zero the third, at lock."""
    col_first, col_third = (2, 0) if seq.extrinsic else (0, 2)
    low = np.flatnonzero(lock_low)
    high = np.flatnonzero(lock_high & ~lock_low)
    twice_sum = np.arctan2(2.0 * p_w[low] * p_i[low], p_w[low] ** 2 - p_i[low] ** 2)  # 2 hs
    twice_diff = np.arctan2(2.0 * p_j[high] * p_k[high], p_j[high] ** 2 - p_k[high] ** 2)
    # Intrinsic angles: a + c' = 2 hs at the low lock, a - c' = 2 hd at the high one.
    if seq.extrinsic:  # the sequence's third angle is the intrinsic first one: zero it
        out[low, col_first], out[low, col_third] = 0.0, twice_sum
        out[high, col_first], out[high, col_third] = 0.0, -twice_diff
    else:
        out[low, col_first], out[low, col_third] = twice_sum, 0.0
        out[high, col_first], out[high, col_third] = twice_diff, 0.0


def _to_radians(angles: np.ndarray, degrees: bool) -> np.ndarray:
    return np.deg2rad(angles) if degrees else angles


def _finish(angles_rad: np.ndarray, seq: Sequence, reference: object, degrees: bool,
            lock_tol: float) -> np.ndarray:
    """Convert canonical radians to the caller's unit and move them next to ``reference``."""
    angles = np.rad2deg(angles_rad) if degrees else angles_rad
    if reference is None:
        return angles
    ref = _checks.check_reference(reference, angles.shape)
    return closest_kernel(angles, ref, seq, degrees, lock_tol)


def euler_to_quat(angles, seq, *, degrees=False, scalar_first=False):
    """Convert Euler angles to unit quaternions.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``).
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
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
    quat = _euler_to_quat_kernel(_to_radians(angles, degrees), seq_info)
    return np.roll(quat, 1, axis=-1) if scalar_first else quat


def euler_to_matrix(angles, seq, *, degrees=False):
    """Convert Euler angles to rotation matrices.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in sequence order (angle ``a`` belongs to the first letter of ``seq``).
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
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
    quat = _euler_to_quat_kernel(_to_radians(angles, degrees), seq_info)
    return _quat_to_matrix_kernel(quat)


def quat_to_euler(quat, seq, *, reference=None, degrees=False, scalar_first=False, lock_tol=1e-9):
    """Convert quaternions to Euler angles: canonical, or the triplet closest to a reference.

    Parameters
    ----------
    quat : array_like, shape (..., 4), or scipy.spatial.transform.Rotation
        Quaternions, scalar-last ``(x, y, z, w)`` unless ``scalar_first=True``. Any norm > 0 and
        either sign is accepted. A scipy ``Rotation`` is read through ``as_quat()`` (always
        scalar-last, so ``scalar_first`` does not apply to it).
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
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
    return _finish(_quat_to_euler_kernel(quat, seq_info), seq_info, reference, degrees, lock_tol)


def matrix_to_euler(matrix, seq, *, reference=None, degrees=False, lock_tol=1e-9):
    """Convert rotation matrices to Euler angles: canonical, or closest to a reference.

    Parameters
    ----------
    matrix : array_like, shape (..., 3, 3)
        Rotation matrices acting on column vectors; orthonormal to 1e-6 with determinant > 0.
    seq : str
        Three letters; lowercase = extrinsic (``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``),
        uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``), scipy's rule.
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
    matrix = _checks.check_matrix(matrix)
    quat = _matrix_to_quat_kernel(matrix)
    return _finish(_quat_to_euler_kernel(quat, seq_info), seq_info, reference, degrees, lock_tol)


def reorder(angles, seq, new_seq, *, reference=None, degrees=False):
    """Express the rotations of ``angles`` (in ``seq``) as Euler angles of ``new_seq``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Angles in the order of ``seq``.
    seq, new_seq : str
        Source and target sequences; lowercase = extrinsic (``"xyz"``:
        ``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``:
        ``R = Rz(a) @ Rx(b) @ Ry(c)``).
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
    quat = _euler_to_quat_kernel(_to_radians(angles, degrees), seq_info)
    return _finish(_quat_to_euler_kernel(quat, new_info), new_info, reference, degrees, 1e-9)
