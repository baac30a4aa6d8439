"""Conversion kernels: Euler angles, quaternions and matrices, in radians, without validation.

The public fronts in :mod:`eulerfilter.conversions` validate and then call these. Quaternions
are scalar-last here. Quaternion to Euler uses a direct method (Bernardes & Viollet, PLoS ONE
17(11) e0276302, 2022): the middle angle and the half sum and half difference of the outer
angles each come from one ``atan2``, so the result is accurate to rounding at every distance
from gimbal lock, without the tolerance band of scipy's ``as_euler`` or the lost digits of an
``arcsin`` formula.
"""

from __future__ import annotations

import numpy as np

from ._checks import check_quat_norms
from ._seq import Sequence

#: Rows per block in the vectorised kernels: large enough to amortise NumPy's per-call cost,
#: small enough that the temporaries stay in cache and are reused between blocks.
BLOCK = 1 << 14

#: Squared norms inside which no product of the kernel over- or underflows. The kernel forms
#: products of two squared terms (``outer * inner``, up to ``norm2**2 / 4``), so the band is
#: the square root of the float range, with margin: ``norm2**2`` stays within 1e-280..1e280,
#: where an underflowing product loses at most 2**-1074 (its root about 2e-162, against a
#: norm of at least 1e-70) and nothing overflows. Outside it the rows are rescaled first.
NORM2_LOW, NORM2_HIGH = 1e-140, 1e140


def rescaled(quat: np.ndarray) -> np.ndarray:
    """Scale each quaternion (last axis) by a power of two: its largest component in [0.5, 1).

    A power of two is exact (every component keeps its digits, also subnormal ones), so
    ``q * 2**k`` gives bit for bit the angles of ``q``, and every atan2 is unchanged: the
    conversion is scale-free for every finite non-zero quaternion. Rows must be non-zero.
    """
    _, exponent = np.frexp(np.abs(quat).max(axis=-1, keepdims=True))
    return np.ldexp(quat, -exponent)


def axis_quat(angle: np.ndarray, axis: int) -> np.ndarray:
    """Quaternions (scalar-last) of rotations by ``angle`` about a coordinate axis."""
    half = 0.5 * angle
    quat = np.zeros(angle.shape + (4,))
    quat[..., axis] = np.sin(half)
    quat[..., 3] = np.cos(half)
    return quat


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-last quaternions.

    Written into one preallocated array (no ``moveaxis`` or ``stack``): the per-call cost
    matters where the product is taken of single quaternions.
    """
    px, py, pz, pw = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qx, qy, qz, qw = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    x = pw * qx + px * qw + py * qz - pz * qy
    out = np.empty(np.shape(x) + (4,))
    out[..., 0] = x
    out[..., 1] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 2] = pw * qz + px * qy - py * qx + pz * qw
    out[..., 3] = pw * qw - px * qx - py * qy - pz * qz
    return out


def intrinsic_angles(angles: np.ndarray, seq: Sequence) -> np.ndarray:
    """Angles in intrinsic order: an extrinsic triplet is the reversed intrinsic one."""
    return angles[..., ::-1] if seq.extrinsic else angles


#: The Hamilton product term by term, as :func:`quat_multiply` sums it (left to right): for
#: each component of ``p * q``, the (sign, component of p, component of q) of its four terms.
PRODUCT_TERMS = (
    ((1, 3, 0), (1, 0, 3), (1, 1, 2), (-1, 2, 1)),
    ((1, 3, 1), (-1, 0, 2), (1, 1, 3), (1, 2, 0)),
    ((1, 3, 2), (1, 0, 1), (-1, 1, 0), (1, 2, 3)),
    ((1, 3, 3), (-1, 0, 0), (-1, 1, 1), (-1, 2, 2)),
)


def sparse_multiply(p: list, q: list) -> list:
    """:func:`quat_multiply` of quaternions given as lists of 4 components, None for zero.

    Terms with a zero factor are left out and the others summed in the same order. Adding a
    zero leaves a non-zero sum as it is and only the sign of a zero sum can change, so each
    component equals :func:`quat_multiply`'s wherever it is not zero (checked by the caller).
    """
    out = []
    for terms in PRODUCT_TERMS:
        total = None
        for sign, left, right in terms:
            if p[left] is None or q[right] is None:
                continue
            term = p[left] * q[right]
            if total is None:
                total = term if sign > 0 else np.negative(term)
            elif sign > 0:
                total = total + term
            else:
                total = total - term
        out.append(total)
    return out


def euler_to_quat(angles: np.ndarray, seq: Sequence) -> np.ndarray:
    """Return unit quaternions (scalar-last) of radian angles; no validation.

    The product of the three axis quaternions skips the terms that are zero by construction
    (12 products instead of 32, in blocks that stay in cache); rows with a zero component,
    whose sign the skipped terms could set, are redone with the full product, so every bit
    is :func:`quat_multiply`'s.
    """
    angles = intrinsic_angles(angles, seq)
    rows = angles.reshape(-1, 3)
    out = np.empty((rows.shape[0], 4))
    i, j, k = seq.axes
    for start in range(0, rows.shape[0], BLOCK):
        block = rows[start : start + BLOCK]
        factors = []
        for column, axis in zip(range(3), (i, j, k), strict=True):
            half = 0.5 * block[:, column]
            factor: list = [None] * 4
            factor[axis], factor[3] = np.sin(half), np.cos(half)
            factors.append(factor)
        quat = sparse_multiply(sparse_multiply(factors[0], factors[1]), factors[2])
        target = out[start : start + BLOCK]
        for component in range(4):
            target[:, component] = quat[component]
        zero = np.flatnonzero((target == 0.0).any(axis=1))
        if zero.size:
            a, b, c = block[zero].T
            target[zero] = quat_multiply(quat_multiply(axis_quat(a, i), axis_quat(b, j)),
                                         axis_quat(c, k))
    return out.reshape(angles.shape[:-1] + (4,))


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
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


def matrix_to_quat(matrix: np.ndarray) -> np.ndarray:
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


def matrix_rows_to_quat(m: np.ndarray) -> np.ndarray:
    """:func:`matrix_to_quat`, bit for bit, of matrices given component-major, shape (9, n).

    ``m[3 * r + c]`` is entry ``(r, c)`` of every matrix: contiguous rows for every
    operation, and each component picked from its four candidates by the chosen row (no
    (n, 4, 4) stack of candidates).
    """
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    trace = m00 + m11 + m22
    squares = np.empty((4, m.shape[1]))
    np.subtract(2 * m00, trace, out=squares[0])
    np.subtract(2 * m11, trace, out=squares[1])
    np.subtract(2 * m22, trace, out=squares[2])
    squares[3] = trace
    choice = np.argmax(squares, axis=0)
    first, second, third = choice == 0, choice == 1, choice == 2
    wx, wy, wz = m21 - m12, m02 - m20, m10 - m01
    xy, xz, yz = m10 + m01, m02 + m20, m21 + m12
    ones = np.add(1, squares, out=squares)
    quat = np.empty((m.shape[1], 4))
    for component, candidates in enumerate(((ones[0], xy, xz, wx), (xy, ones[1], yz, wy),
                                            (xz, yz, ones[2], wz), (wx, wy, wz, ones[3]))):
        quat[:, component] = np.where(first, candidates[0], np.where(
            second, candidates[1], np.where(third, candidates[2], candidates[3])))
    return quat / np.linalg.norm(quat, axis=-1, keepdims=True)


#: Screening margin: a matrix whose ``R.T @ R`` is within this of the identity, computed term
#: by term, is certainly within ``_checks.ORTHONORMAL_TOL`` as ``check_matrix`` computes it
#: (the two differ by rounding, ~1e-16, for entries of about 1).
SCREEN_TOL = 0.9e-6


def clearly_rotations(m: np.ndarray) -> bool:
    """Whether every matrix (component-major, (9, n)) is well within tolerance a rotation.

    True means ``_checks.check_matrix`` would accept them all (orthonormal, det > 0; NaN and
    infinity fail here); False says nothing: the caller runs the full check, which raises its
    usual error or accepts a borderline matrix. A fraction of the full check's time.
    """
    columns = (m[0::3], m[1::3], m[2::3])  # R.T @ R holds the dot products of the columns
    worst = np.zeros(m.shape[1])
    for left, right in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)):
        p, q = columns[left], columns[right]
        dot = p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
        if left == right:
            dot -= 1.0
        np.maximum(worst, np.abs(dot, out=dot), out=worst)  # NaN propagates
    if not worst.max(initial=0.0) < SCREEN_TOL:  # NaN compares False
        return False
    # Orthonormal to 1e-6: det is +-1 to 3e-6, so its sign is that of any formula for it.
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    det = (m00 * (m11 * m22 - m12 * m21) - m01 * (m10 * m22 - m12 * m20)
           + m02 * (m10 * m21 - m11 * m20))
    return bool(det.min(initial=1.0) > 0.5)


def matrix_to_euler(matrix: np.ndarray, seq: Sequence, screen: bool) -> np.ndarray | None:
    """Canonical radian angles of (..., 3, 3) rotation matrices, in blocks that stay in cache.

    ``quat_to_euler(matrix_to_quat(matrix))``, bit for bit. With ``screen``, each block is
    first screened (:func:`clearly_rotations`) and None comes back at the first that fails,
    for the caller to validate the whole input as usual.
    """
    rows = matrix.reshape(-1, 9)
    angles = np.empty((rows.shape[0], 3))
    for start in range(0, rows.shape[0], BLOCK):
        block = np.ascontiguousarray(rows[start : start + BLOCK].T)
        if screen and not clearly_rotations(block):
            return None
        quat_rows_to_euler(matrix_rows_to_quat(block), seq, angles[start : start + BLOCK],
                           matrix.shape[:-2], start)
    return angles.reshape(matrix.shape[:-2] + (3,))


def quat_to_euler(quat: np.ndarray, seq: Sequence) -> np.ndarray:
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
        quat_rows_to_euler(rows[start:stop], seq, angles[start:stop], quat.shape[:-1], start)
    return angles.reshape(quat.shape[:-1] + (3,))


def proper_components(comps: np.ndarray, seq: Sequence) -> tuple[np.ndarray, ...]:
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


def quat_rows_to_euler(
    quat: np.ndarray, seq: Sequence, out: np.ndarray, batch_shape: tuple[int, ...], offset: int
) -> None:
    """Fill ``out`` (n, 3) with the canonical angles of the (n, 4) quaternions ``quat``.

    The rows are items ``offset`` to ``offset + n`` of a batch of shape ``batch_shape`` (for
    error messages). Written with few temporaries, since this decides quat_to_euler's speed.
    """
    comps = quat.T
    # Extreme norms may overflow or underflow here; they are rescaled below.
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        p_w, p_i, p_j, p_k = proper_components(comps, seq)
        buffer = np.multiply(p_i, p_i)
        outer = np.multiply(p_w, p_w)
        outer += buffer  # cos^2(b/2), up to the common scale
        inner = np.multiply(p_j, p_j)
        inner += np.multiply(p_k, p_k, out=buffer)  # sin^2(b/2)
        norm2 = np.add(outer, inner, out=buffer)
    check_quat_norms(norm2, comps, batch_shape, offset)
    if not (norm2.min() > NORM2_LOW and norm2.max() < NORM2_HIGH):
        quat_rows_to_euler(rescaled(quat), seq, out, batch_shape, offset)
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
        canonical_at_lock(out, lock_low, lock_high, p_w, p_i, p_j, p_k, seq)

    if not seq.proper:
        out[:, 1] -= 0.5 * np.pi
        if seq.parity == 1:  # c = -c' (not negative(): a zero third angle stays +0.0)
            np.subtract(0.0, out[:, col_third], out=out[:, col_third])


def canonical_at_lock(out, lock_low, lock_high, p_w, p_i, p_j, p_k, seq: Sequence) -> None:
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
