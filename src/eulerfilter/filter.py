"""Per-frame filtering: well-behaved Euler angles for rotations that arrive one at a time.

A rotation manipulator in a UI, a physics step, a live mocap or IMU stream, a game's per-bone
update: there the whole curve is never available, only the next rotation. :class:`EulerFilter`
applies :func:`~eulerfilter.unroll`'s rule one frame at a time: each output is the triplet
closest (L1) to the previous output, so a curve fed frame by frame comes out as ``unroll``
gives it. Conventions: see :mod:`eulerfilter`.
"""

from __future__ import annotations

import math

import numpy as np

from . import _checks, _scalar
from ._seq import parse_seq
from .conversions import euler_to_quat, matrix_to_euler, quat_to_euler


def _check_jump_threshold(value: object) -> float | None:
    """Validate ``jump_threshold`` with unroll's wording."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"jump_threshold: expected a number (an angle) or None, got {type(value).__name__}"
        )
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"jump_threshold: expected a positive angle or None, got {value!r}")
    return float(value)


def _rotation_angle(p, q) -> float:
    """Angle (radians) of the rotation between unit quaternions ``p`` and ``q``.

    ``4 atan2(|q - p|, |q + p|)`` with ``q`` on ``p``'s hemisphere, the formula of
    ``unroll(jump_threshold=...)``.
    """
    if p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0:
        q = (-q[0], -q[1], -q[2], -q[3])
    minus = math.sqrt(sum((b - a) ** 2 for a, b in zip(p, q, strict=True)))
    plus = math.sqrt(sum((b + a) ** 2 for a, b in zip(p, q, strict=True)))
    return 4.0 * math.atan2(minus, plus)


class EulerFilter:
    """Continuous Euler angles one frame at a time: each the triplet closest to the last.

    Feed rotations with :meth:`update` (quaternions), :meth:`update_matrix` or
    :meth:`update_euler`; each call returns the equivalent triplet nearest in L1 to the
    previous output, among whole-turn shifts of each angle, both branches and, within
    ``lock_tol`` of gimbal lock, the continuum on which only ``a + s*c`` is fixed: exactly
    :func:`~eulerfilter.unroll`'s rule for every frame after the first, so a curve fed frame by
    frame gives ``unroll``'s result (see ``docs/per-frame.md`` for the one place where they may
    differ: inside runs of frames locked to rounding, where ``unroll`` sees the whole run).
    The first call returns the triplet closest to ``reference``, or without one the canonical
    triplet (for :meth:`update_euler`, the angles as given, like ``unroll``'s frame 0).

    One rotation per call takes a scalar path in plain Python floats (a few microseconds);
    an ``(n_bones, 4)`` array (or any ``(..., 4)``) filters every bone with its own state.

    Parameters
    ----------
    seq : str
        Three letters; lowercase = extrinsic, uppercase = intrinsic (see Conventions).
    degrees : bool, optional
        Outputs, ``update_euler`` inputs, ``reference`` and ``jump_threshold`` in degrees.
    reference : array_like, shape (3,) or the frame's shape, optional
        Triplet(s) the first output stays close to.
    lock_tol : float, optional
        Radians from gimbal lock within which a middle angle counts as locked.
    bounds : None
        Per-angle limits; reserved for the limits feature (``closest_euler(..., bounds=)``).
        Anything but None raises NotImplementedError in this version.
    scalar_first : bool, optional
        Quaternions given to :meth:`update` are ``(w, x, y, z)``.
    jump_threshold : float, optional
        As in :func:`~eulerfilter.unroll`: a frame whose rotation moves by an angle ``j``
        above this from the previous input is a real jump; it leaves its own branch only for
        one nearer by more than ``j`` (unless the previous frame was on its second branch).

    Examples
    --------
    A constant spin about x, a quarter turn per step, read the naive way wraps at 180
    degrees; the filter's x angle keeps growing:

    >>> import numpy as np
    >>> from eulerfilter import EulerFilter, quat_to_euler
    >>> f = EulerFilter("xyz", degrees=True)
    >>> quats = [[np.sin(t / 2), 0.0, 0.0, np.cos(t / 2)] for t in np.radians([0, 90, 180, 270])]
    >>> [float(quat_to_euler(q, "xyz", degrees=True)[0]) for q in quats]
    [0.0, 90.0, 180.0, -90.0]
    >>> [float(f.update(q)[0]) for q in quats]
    [0.0, 90.0, 180.0, 270.0]

    Many bones at once, each with its own history:

    >>> bones = EulerFilter("ZXY", degrees=True)
    >>> bones.update(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))).shape
    (2, 3)
    """

    def __init__(self, seq, *, degrees=False, reference=None, lock_tol=1e-9, bounds=None,
                 scalar_first=False, jump_threshold=None):
        self._seq = parse_seq(seq)
        self._degrees = _checks.check_flag(degrees, "degrees")
        self._scalar_first = _checks.check_flag(scalar_first, "scalar_first")
        self._lock_tol = _checks.check_lock_tol(lock_tol)
        if bounds is not None:
            # Wiring, once closest_euler takes bounds: store them here instead, and let
            # _step_single and _step_array (after their first frame) return
            # closest_euler(x, seq, reference=<previous output>, bounds=self._bounds, ...).
            raise NotImplementedError(
                "bounds: per-angle limits are not available in this version of eulerfilter "
                "(they need closest_euler(..., bounds=)); pass bounds=None"
            )
        self._jump = _check_jump_threshold(jump_threshold)
        self._initial = None if reference is None else _checks.check_angles(reference,
                                                                            "reference")
        self._reset_history(self._initial)

    # ----------------------------------------------------------------- state

    def _reset_history(self, reference) -> None:
        self._reference = reference
        self._shape = None  # None before the first update, () for one rotation, else a batch
        self._last = None  # one rotation: the last output as three floats
        self._output = None  # a batch: the last outputs, (..., 3)
        self._branch = None  # 1/0/-1 per item: second branch, first, locked
        self._z = None  # the last inputs on their chosen branch (for exact half-turn ties)
        self._quat = None  # the last input's unit quaternion(s); for jump_threshold
        self._frames = 0

    def reset(self, *, reference=None):
        """Forget the history: the next update is a first frame again.

        Parameters
        ----------
        reference : array_like, optional
            Triplet(s) the next output stays close to (to resume a stream from a known
            output, pass it). None (default): the ``reference`` given at construction.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("xyz", degrees=True)
        >>> f.update_euler([0.0, 0.0, 170.0]).tolist()
        [0.0, 0.0, 170.0]
        >>> f.reset(reference=[0.0, 0.0, 360.0])
        >>> f.update_euler([0.0, 0.0, -10.0]).tolist()
        [0.0, 0.0, 350.0]
        """
        ref = self._initial if reference is None else _checks.check_angles(reference,
                                                                         "reference")
        self._reset_history(ref)

    @property
    def state(self):
        """The last output (a copy), shape (3,) or the batch's (..., 3); None before any update.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("xyz")
        >>> f.state is None
        True
        >>> f.update([0.0, 0.0, 0.0, 1.0]).tolist() == f.state.tolist()
        True
        """
        if self._shape is None:
            return None
        if self._shape == ():
            return np.array(self._last)
        return self._output.reshape(self._shape + (3,)).copy()

    @property
    def frames(self) -> int:
        """Number of updates since construction or the last :meth:`reset`.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("xyz")
        >>> _ = f.update([0.0, 0.0, 0.0, 1.0])
        >>> f.frames
        1
        """
        return self._frames

    @property
    def seq(self) -> str:
        """The rotation sequence, as given.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> EulerFilter("ZXY").seq
        'ZXY'
        """
        return self._seq.text

    @property
    def degrees(self) -> bool:
        """Whether angles are in degrees.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> EulerFilter("xyz", degrees=True).degrees
        True
        """
        return self._degrees

    def __repr__(self) -> str:
        return (f"EulerFilter({self.seq!r}, degrees={self._degrees}, lock_tol={self._lock_tol!r}, "
                f"jump_threshold={self._jump!r}, frames={self._frames})")

    # ----------------------------------------------------------------- updates

    def update(self, quat):
        """Filter the next quaternion(s); return the triplet(s) closest to the previous output.

        Parameters
        ----------
        quat : array_like, shape (4,) or (..., 4), or scipy.spatial.transform.Rotation
            Scalar-last unless the filter was made with ``scalar_first=True``; any norm > 0,
            either sign. Every call must have the shape of the first (one state per item).

        Returns
        -------
        ndarray, shape (3,) or (..., 3)
            Angles in sequence order, in the filter's unit.

        Raises
        ------
        ValueError
            As :func:`~eulerfilter.quat_to_euler` (NaN, zero quaternion, shape), or for a
            shape other than the first update's. The filter's state is then unchanged.

        Examples
        --------
        >>> import numpy as np
        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("xyz", degrees=True, reference=[0.0, 0.0, 350.0])
        >>> f.update([0.0, 0.0, np.sin(-0.1), np.cos(-0.1)]).round(6).tolist()
        [0.0, 0.0, 348.540844]
        """
        if self._shape is None or self._shape == ():
            q = _scalar.read_vector(quat, 4)
            if q is not None:
                if self._scalar_first:
                    q = (q[1], q[2], q[3], q[0])
                x = _scalar.quat_to_angles(q[0], q[1], q[2], q[3], self._seq)
                if x is not None:
                    if self._degrees:
                        scale = _scalar.RAD_TO_DEG
                        x = (x[0] * scale, x[1] * scale, x[2] * scale)
                    return self._step_single(x)
        x = quat_to_euler(quat, self._seq.text, degrees=self._degrees,
                          scalar_first=self._scalar_first)
        return self._step_array(x, "quat")

    def update_matrix(self, matrix):
        """Filter the next rotation matrix (or matrices); see :meth:`update`.

        Parameters
        ----------
        matrix : array_like, shape (3, 3) or (..., 3, 3), or scipy.spatial.transform.Rotation
            Rotation matrices acting on column vectors; orthonormal to 1e-6, determinant > 0.

        Returns
        -------
        ndarray, shape (3,) or (..., 3)
            Angles in sequence order, in the filter's unit.

        Raises
        ------
        ValueError
            As :func:`~eulerfilter.matrix_to_euler`; the state is then unchanged.

        Examples
        --------
        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("ZYX", degrees=True, reference=[350.0, 0.0, 0.0])
        >>> f.update_matrix([[1, 0, 0], [0, 1, 0], [0, 0, 1]]).tolist()
        [360.0, 0.0, 0.0]
        """
        if self._shape is None or self._shape == ():
            m = _scalar.read_matrix(matrix)
            q = None if m is None else _scalar.matrix_to_quat4(m)
            if q is not None:
                x = _scalar.quat_to_angles(q[0], q[1], q[2], q[3], self._seq)
                if self._degrees:
                    scale = _scalar.RAD_TO_DEG
                    x = (x[0] * scale, x[1] * scale, x[2] * scale)
                return self._step_single(x)
        x = matrix_to_euler(matrix, self._seq.text, degrees=self._degrees)
        return self._step_array(x, "matrix")

    def update_euler(self, angles):
        """Filter the next Euler triplet(s) of the filter's ``seq``; see :meth:`update`.

        Parameters
        ----------
        angles : array_like, shape (3,) or (..., 3)
            Angles in sequence order, in the filter's unit. The first one (without
            ``reference``) comes back as given, like ``unroll``'s frame 0.

        Returns
        -------
        ndarray, shape (3,) or (..., 3)
            The equivalent triplet(s) closest to the previous output.

        Raises
        ------
        ValueError
            As :func:`~eulerfilter.closest_euler` (NaN, beyond +-1e8, shape); the state is
            then unchanged.

        Examples
        --------
        A 180-degree flip to the other branch is undone:

        >>> from eulerfilter import EulerFilter
        >>> f = EulerFilter("ZYX", degrees=True)
        >>> f.update_euler([10.0, 20.0, 30.0]).tolist()
        [10.0, 20.0, 30.0]
        >>> f.update_euler([-168.0, 159.0, -149.0]).tolist()
        [12.0, 21.0, 31.0]
        """
        if self._shape is None or self._shape == ():
            x = _scalar.read_vector(angles, 3)
            if x is not None and _scalar.finite_angles(x):
                return self._step_single(tuple(x))
        x = _checks.check_angles(angles).copy()
        return self._step_array(x, "angles")

    # ----------------------------------------------------------------- steps

    def _unit_quat(self, x):
        """Return the unit quaternion of one input triplet (what the jump rule compares)."""
        return _scalar.euler_to_quat4(x[0], x[1], x[2], self._seq, self._degrees)

    def _step_single(self, x):
        """Advance a one-rotation filter by the (validated) input triplet ``x``."""
        quat = None if self._jump is None else self._unit_quat(x)
        if self._last is None:
            ref = self._reference
            if ref is None:
                y, branch, z = x, 0, x
            else:
                r = np.broadcast_to(_checks.check_reference(ref, (3,), frame=True), (3,))
                r = r.tolist()
                out = _scalar.closest_angles(x[0], x[1], x[2], r[0], r[1], r[2], self._seq,
                                             self._degrees, self._lock_tol)
                y, branch = out[:3], out[3]
                z = _scalar.branch_input(x, branch, self._seq, self._half)
        else:
            margin = 0.0
            if quat is not None:
                angle = _rotation_angle(self._quat, quat) * self._unit
                if angle > self._jump:
                    margin = angle
            y, branch, z = _scalar.filter_step(x, self._last, self._z, self._branch, self._seq,
                                               self._degrees, self._lock_tol, margin)
        self._shape = ()
        self._last, self._branch, self._z, self._quat = y, branch, z, quat
        self._frames += 1
        return np.array(y)

    def _step_array(self, x: np.ndarray, name: str):
        """Advance by the canonical (or given) triplets ``x`` of a validated array input."""
        shape = x.shape[:-1]
        if self._shape is not None and shape != self._shape:
            tail = {"quat": (4,), "matrix": (3, 3), "angles": (3,)}[name]
            raise ValueError(
                f"{name}: expected shape {self._shape + tail}, the shape of the first update "
                f"(the filter keeps one state per item; reset() to change it), got shape "
                f"{shape + tail}"
            )
        if shape == ():
            return self._step_single(tuple(x.tolist()))
        flat = x.reshape(-1, 3)
        quat = None
        if self._jump is not None:
            quat = euler_to_quat(flat, self._seq.text, degrees=self._degrees)
        if self._shape is None:
            ref = self._reference
            if ref is None:
                y, branch, z = flat, np.zeros(len(flat), dtype=np.int8), flat
            else:
                ref = _checks.check_reference(ref, x.shape, frame=True)
                ref = np.broadcast_to(ref, x.shape).reshape(-1, 3)
                y, branch, z = _batch_step(flat, ref, None, None, None, self._seq,
                                           self._degrees, self._lock_tol)
        else:
            margin = None
            if quat is not None:
                angle = _rotation_angles(self._quat, quat) * self._unit
                margin = np.where(angle > self._jump, angle, 0.0)
            y, branch, z = _batch_step(flat, self._output, self._z, self._branch, margin,
                                       self._seq, self._degrees, self._lock_tol)
        self._shape = shape
        self._output, self._branch, self._z, self._quat = y, branch, z, quat
        self._frames += 1
        return y.reshape(x.shape).copy()  # the caller may write to it; the state stays

    @property
    def _half(self) -> float:
        return 180.0 if self._degrees else np.pi

    @property
    def _unit(self) -> float:
        """Radians to the filter's unit."""
        return _scalar.RAD_TO_DEG if self._degrees else 1.0


def _rotation_angles(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Row-wise :func:`_rotation_angle` of (n, 4) unit quaternions."""
    q = np.where((np.einsum("ij,ij->i", p, q) < 0)[:, None], -q, q)
    return 4.0 * np.arctan2(np.linalg.norm(q - p, axis=1), np.linalg.norm(q + p, axis=1))


def _batch_step(x, prev, z_prev, prev_branch, margin, seq, degrees, lock_tol):
    """:func:`eulerfilter._scalar.filter_step` for (n, 3) rows, with the same arithmetic.

    The closest triplets are ``closest_euler``'s, operation for operation (so one bone of a
    batch and a filter of one rotation agree bit for bit), with the branch of each row, the
    margin of a real jump and unroll's rule at exact half-turn ties. ``z_prev`` None: a first
    frame (no tie rule). Returns ``(y, branch, z)`` as the scalar step.
    """
    period, high, low = (360.0, 360.0, 0.0) if degrees else (
        _scalar.TWO_PI, _scalar.TURN_HIGH, _scalar.TURN_LOW)
    half = 0.5 * period

    def shift(angle, target):
        turns = np.round((target - angle) / period)
        shifted = angle + turns * high
        if low:
            shifted += turns * low
        return np.where(turns == 0, angle, shifted)

    def other_branch(t):
        middle = -t[:, 1] if seq.proper else half - t[:, 1]
        return np.stack([t[:, 0] + half, middle, t[:, 2] + half], axis=-1)

    first = shift(x, prev)
    second = shift(other_branch(first), prev)
    dist_second = np.abs(second - prev).sum(axis=-1)
    dist_first = np.abs(first - prev).sum(axis=-1)
    if margin is not None:
        dist_second = dist_second + np.where(prev_branch == 1, 0.0, margin)
    use_second = dist_second < dist_first
    y = np.where(use_second[:, None], second, first)

    tol = lock_tol * _scalar.RAD_TO_DEG if degrees else lock_tol
    middle = x[:, 1]
    wrapped = middle - np.rint(middle / period) * period
    if seq.proper:
        lower = np.abs(wrapped)
        upper = half - lower
    else:
        upper = np.abs(wrapped - 0.25 * period)
        lower = np.abs(wrapped + 0.25 * period)
    is_upper = upper <= tol
    locked = is_upper | (lower <= tol)
    if locked.any():
        # The continuum point of closest_euler, on the given branch's shifted outer angles.
        sign = np.where(is_upper, seq.lock_sign(True), seq.lock_sign(False))[locked]
        chosen = first[locked]
        ref_first, ref_third = prev[locked, 0], prev[locked, 2]
        u = chosen[:, 0] - ref_first
        v = sign * (chosen[:, 2] - ref_third)
        total = u + v
        slack = _scalar.SLACK * (np.abs(ref_first) + np.abs(ref_third) + period)
        keep = (np.abs(u) + np.abs(v) <= np.abs(total) + slack) & (np.abs(total) <= half)
        half_residual = 0.5 * (total - period * np.round(total / period))
        split_first = np.where(half_residual == 0, ref_first, ref_first + half_residual)
        split_third = np.where(half_residual == 0, ref_third, ref_third + sign * half_residual)
        chosen[:, 0] = np.where(keep, chosen[:, 0], split_first)
        chosen[:, 2] = np.where(keep, chosen[:, 2], split_third)
        y[locked] = chosen
    branch = np.where(locked, -1, use_second).astype(np.int8)
    z = np.where((branch == 1)[:, None], other_branch(x), x)

    if z_prev is not None:
        tied = (np.abs(y - prev) == half) & ((prev_branch >= 0) & (branch >= 0))[:, None]
        if tied.any():
            turns = np.round((prev - z_prev) / period) + np.round((z_prev - z) / period)
            value = z + turns * high
            if low:
                value += turns * low
            y = np.where(tied, np.where(turns == 0, z, value), y)
    return y, branch, z
