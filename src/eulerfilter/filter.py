"""Per-frame filtering: well-behaved Euler angles for rotations that arrive one at a time.

A rotation manipulator in a UI, a physics step, a live mocap or IMU stream, a game's per-bone
update: there the whole curve is never available, only the next rotation. :class:`EulerFilter`
applies one step rule frame by frame (``eulerfilter._step``: the closest triplet to the
previous output, with bounds and the per-frame jump rule when asked), the very kernel that
``unroll(..., causal=True)`` runs along a whole curve: a curve fed frame by frame comes out
as ``unroll(causal=True)`` gives it, bit for bit. Plain ``unroll`` adds look-ahead on top of
the same step (docs/per-frame.md says where). Conventions: see :mod:`eulerfilter`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from . import _checks, _compiled, _scalar, _step
from ._seq import parse_seq
from .conversions import matrix_to_euler, quat_to_euler

if TYPE_CHECKING:
    from collections.abc import Sequence

    import numpy.typing as npt


#: Seconds of one bone's NumPy step (conversion and closest), for the compiled path's estimate.
_NUMPY_SECONDS_PER_BONE = 2e-6


class EulerFilter:
    """Continuous Euler angles one frame at a time: each the triplet closest to the last.

    Feed rotations with :meth:`update` (quaternions), :meth:`update_matrix` or
    :meth:`update_euler`. Each call after the first returns
    ``closest_euler(frame, seq, reference=<previous output>)`` (see Conventions for the
    equivalent triplets and the L1 distance; ties as there; within ``lock_tol`` of gimbal
    lock the closest point of the continuum). The first call returns the triplet closest to
    ``reference``, or without one the canonical triplet (for :meth:`update_euler`, the angles
    as given). ``bounds`` and ``jump_threshold`` refine the step as below.

    This is the step rule of ``unroll(..., causal=True)``, taken from the same kernel: for
    every combination of options, ``unroll(quat_to_euler(q, seq), seq, causal=True, ...)``
    equals the filter fed ``q`` frame by frame, bit for bit. Plain :func:`~eulerfilter.unroll`
    also looks ahead, which a filter cannot: across runs of locked frames and a locked first
    frame, at real jumps (glitches, spliced poses, cuts) and with ``bounds`` (the best path
    over the whole curve). Without those (no frame within ``lock_tol`` of lock, no
    ``jump_threshold``, no ``bounds``) plain ``unroll`` is the same curve too
    (docs/per-frame.md).

    One rotation per call takes a scalar path in plain Python floats (a few microseconds;
    without ``bounds`` and ``jump_threshold`` one function does the whole step); an
    ``(n_bones, 4)`` array (or any ``(..., 4)``) filters every bone with its own state, in two
    compiled calls where numba imports (docs/per-frame.md, Speed).

    Parameters
    ----------
    seq : str
        Three letters; lowercase = extrinsic, uppercase = intrinsic (see Conventions).
    degrees : bool, optional
        Outputs, ``update_euler`` inputs, ``reference``, ``bounds`` and ``jump_threshold`` in
        degrees.
    reference : array_like, shape (3,) or the frame's shape, optional
        Triplet(s) the first output stays close to.
    lock_tol : float, optional
        Radians from gimbal lock within which a middle angle counts as locked.
    bounds : array_like, shape (3, 2) or (..., 3, 2), optional
        Joint limits, per angle ``[low, high]`` or None, in the filter's unit (see
        :func:`~eulerfilter.closest_euler`); an array broadcasts to the frame's leading shape
        (one limit per bone). Each update is then
        ``closest_euler(frame, seq, reference=<previous output>, bounds=bounds)``: the closest
        triplet inside the bounds (or the one leaving them least). The first update takes
        that triplet from ``reference``, or without one from the canonical triplet (or the
        given angles). Greedy, frame by frame, as ``unroll(bounds=..., causal=True)``; plain
        ``unroll(bounds=...)`` chooses the best path over the whole curve and can differ.
    scalar_first : bool, optional
        Quaternions given to :meth:`update` are ``(w, x, y, z)``.
    jump_threshold : float, optional
        An off-lock frame whose input rotation moves by an angle ``j`` above this from the
        previous input is a real jump; it keeps its input as given (its own branch and
        turns) unless a triplet nearer to the previous output by more than ``j`` exists, or
        with ``bounds`` the given triplet leaves them; then it takes the step above. The
        per-frame jump rule, as ``unroll(jump_threshold=..., causal=True)``; plain ``unroll``
        also tells glitches, spliced poses and cuts apart by the motion around the jump
        (docs/conventions.md, real jumps).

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

    With limits the same spin stays inside them (here its turns wrap, as asked):

    >>> g = EulerFilter("xyz", degrees=True, bounds=[[-180, 180], None, None])
    >>> [float(g.update(q)[0]) for q in quats]
    [0.0, 90.0, 180.0, -90.0]

    Many bones at once, each with its own history:

    >>> bones = EulerFilter("ZXY", degrees=True)
    >>> bones.update(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))).shape
    (2, 3)
    """

    def __init__(self, seq: str, *, degrees: bool = False, reference: npt.ArrayLike | None = None,
                 lock_tol: float = 1e-9, bounds: npt.ArrayLike | None = None,
                 scalar_first: bool = False, jump_threshold: float | None = None) -> None:
        self._seq = parse_seq(seq)
        self._degrees = _checks.check_flag(degrees, "degrees")
        self._scalar_first = _checks.check_flag(scalar_first, "scalar_first")
        self._lock_tol = _checks.check_lock_tol(lock_tol)
        self._bounds = None
        if bounds is not None:
            from ._bounds import check_bounds

            self._bounds = check_bounds(bounds)
        self._jump = _checks.check_positive_finite(jump_threshold, "jump_threshold", "angle",
                                                   optional=True)
        self._initial = None if reference is None else _checks.check_angles(reference,
                                                                            "reference")
        self._scratch = _scalar.scratch()  # this filter's own, for the one-rotation path
        self._make_fast()
        # The step rule, shared with unroll(causal=True): every decision about a frame.
        self._rule = _step.StepRule(self._seq, self._degrees, self._lock_tol, self._jump)
        self._reset_history(self._initial)

    # ----------------------------------------------------------------- state

    def _reset_history(self, reference) -> None:
        self._reference = reference
        # None before the first update, () for one rotation, else a batch
        self._shape: tuple[int, ...] | None = None
        self._last: Any = None  # one rotation: the last output as three floats
        self._output: Any = None  # a batch: the last outputs, (n, 3)
        self._input: Any = None  # the last input triplet(s), for the jump rule
        # the bounds broadcast to the batch, (n, 3, 2), or for one rotation _step.Limits
        self._limits: Any = None
        self._frames = 0

    def __setstate__(self, state: dict) -> None:
        # A filter pickled before the step kernel (no _rule; one rotation's bounds as an array
        # with their sides apart) resumes as it was.
        self.__dict__.update(state)
        if "_rule" not in state:
            self._rule = _step.StepRule(self._seq, self._degrees, self._lock_tol, self._jump)
        self._make_fast()
        sides = self.__dict__.pop("_sides", None)
        if sides is not None and isinstance(self._limits, np.ndarray):
            self._limits = _step.Limits(self._limits)

    def _make_fast(self) -> None:
        """Bind the common one-rotation step (no bounds, no jump rule), or None."""
        self._plan = None
        self._fast = None
        if self._bounds is None and self._jump is None:
            self._plan = _scalar.step_plan(self._seq, self._degrees, self._lock_tol,
                                           self._scalar_first)
            top, bottom, _ = self._scratch
            self._fast = _scalar.quat_stepper(self._plan, top, bottom)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_fast", None)  # a closure: rebuilt on unpickling
        return state

    def reset(self, *, reference: npt.ArrayLike | None = None) -> None:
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
    def state(self) -> npt.NDArray[np.float64] | None:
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

    def update(self, quat: npt.ArrayLike) -> npt.NDArray[np.float64]:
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
        fast = self._fast
        if fast is not None and self._shape == ():
            # The common call (one plain quaternion, no bounds, no threshold, off lock):
            # the step of the general path below, in one scalar function.
            step = fast(quat, self._last)
            if step is not None:
                self._input, self._last, out = step
                self._frames += 1
                return out
        elif fast is not None and self._shape is not None:
            out = self._bones_step(quat)  # compiled, where it is
            if out is not None:
                return out
        if self._shape is None or self._shape == ():
            q: Sequence[float] | None = _scalar.read_vector(quat, 4)
            if q is not None:
                if self._scalar_first:
                    q = (q[1], q[2], q[3], q[0])
                x = _scalar.quat_to_angles(q[0], q[1], q[2], q[3], self._seq, self._scratch)
                if x is not None:
                    if self._degrees:
                        scale = _scalar.RAD_TO_DEG
                        x = (x[0] * scale, x[1] * scale, x[2] * scale)
                    return self._step_single(x)
        x = quat_to_euler(quat, self._seq.text, degrees=self._degrees,
                          scalar_first=self._scalar_first)
        return self._step_array(x, "quat")

    def update_matrix(self, matrix: npt.ArrayLike) -> npt.NDArray[np.float64]:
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
                x = _scalar.quat_to_angles(q[0], q[1], q[2], q[3], self._seq, self._scratch)
                if self._degrees:
                    scale = _scalar.RAD_TO_DEG
                    x = (x[0] * scale, x[1] * scale, x[2] * scale)
                return self._step_single(x)
        x = matrix_to_euler(matrix, self._seq.text, degrees=self._degrees)
        return self._step_array(x, "matrix")

    def update_euler(self, angles: npt.ArrayLike) -> npt.NDArray[np.float64]:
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

    def _bones_step(self, quat):
        """Take the bones' common step: two compiled calls around NumPy's ``atan2``; or None.

        For a C-contiguous float64 array of the first update's shape (no bounds, no jump
        rule, after the first update), where the compiled path is on: the canonical triplets
        as ``quat_to_euler`` forms them and each bone's ``closest`` from its last output,
        the same doubles as the general path. None (nothing changed) for anything else, or
        for a frame with a bone that the conversion would rescale, reject or find at lock
        to rounding; the general path then takes the frame (and raises its messages). Unless
        the compiled path is forced (``EULERFILTER_NO_COMPILED=0``) or already loaded, it
        is taken once the stream's bone-frames would have cost a second on the NumPy path.
        """
        # The stream's NumPy time so far decides whether to load the compiled path (about a
        # second, once): a long stream loads it, a short one never waits for it.
        with _compiled.worth(self._frames * self._output.shape[0] * _NUMPY_SECONDS_PER_BONE):
            kernels = _compiled.filter_kernels()
        if kernels is None or type(quat) is not np.ndarray or quat.dtype != np.float64 or (
                not quat.flags.c_contiguous or quat.shape[:-1] != self._shape
                or quat.shape[-1:] != (4,)):
            return None
        rows = quat.reshape(-1, 4)
        top, bottom = np.empty((len(rows), 3)), np.empty((len(rows), 3))
        i, j, k, proper, even, extrinsic, scalar_first, scale = self._plan[:8]
        if not kernels.quat_parts(rows, (i, j, k), proper, even, scalar_first, top, bottom):
            return None
        np.arctan2(top, bottom, out=top)  # NumPy's own, as quat_to_euler's
        angles, y = kernels.step_rows(top, proper, even, extrinsic,
                                      1.0 if scale is None else scale, self._output,
                                      *self._rule.compiled_args[1:])
        self._output, self._input = y, angles
        self._frames += 1
        return y.reshape(quat.shape[:-1] + (3,)).copy()  # the caller may write to it

    def _step_single(self, x):
        """Advance a one-rotation filter by the (validated) input triplet ``x``."""
        if self._last is None:
            ref = self._reference
            if ref is not None:
                ref = np.broadcast_to(_checks.check_reference(ref, (3,), frame=True),
                                      (3,)).tolist()
            limits = None
            if self._bounds is not None:
                limits = _step.Limits(_single_limits(self._bounds))
            y = _step.first_one(x, ref, limits, self._rule)
            self._limits = limits
        else:
            y = _step.step_one(x, self._input, self._last, self._limits, self._rule)
        self._shape = ()
        self._last, self._input = y, x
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
        if self._shape is None:
            ref = self._reference
            if ref is not None:
                ref = _checks.check_reference(ref, x.shape, frame=True)
                ref = np.broadcast_to(ref, x.shape).reshape(-1, 3)
            limits = None
            if self._bounds is not None:
                from ._bounds import check_bounds

                limits = check_bounds(self._bounds, shape).reshape(-1, 3, 2)
            y = _step.first_rows(flat, ref, limits, self._rule)
            self._limits = limits
        else:
            y = _step.step_rows(flat, self._input, self._output, self._limits, self._rule)
        self._shape = shape
        self._output, self._input = y, flat
        self._frames += 1
        return y.reshape(x.shape).copy()  # the caller may write to it; the state stays


def _single_limits(bounds: np.ndarray) -> np.ndarray:
    """Bounds for a one-rotation filter: (3, 2), with the batch-broadcast message otherwise."""
    from ._bounds import check_bounds

    return check_bounds(bounds, ())
