"""The per-frame step: one frame's output from the output and the input before it.

The one rule of :class:`~eulerfilter.EulerFilter` and of ``unroll(causal=True)``. Both take
every decision about a frame from these kernels and from nothing else, so the two cannot
drift apart; ``unroll`` without ``causal`` adds its look-ahead on top (docs/per-frame.md).

- **First frame**: the triplet closest (L1) to ``reference``, or without one the angles as
  given; with bounds, ``closest_within`` of them from ``reference`` (or from themselves).
- **Every later frame**: ``closest_euler`` of the frame from the previous output (whole turns,
  both branches, within ``tol`` of lock the continuum; ties as ``closest``), with bounds
  ``closest_within`` from the previous output (least violation, then nearest).
- **A real jump** (with a threshold): an off-lock frame whose input rotation moves by an
  angle ``j`` above the threshold from the previous *input* keeps its input as given (its
  own branch and whole turns), unless a triplet nearer to the previous output by more than
  ``j`` exists, or, with bounds, the given triplet leaves them: then the step above.

Two forms with the same decisions: rows (``(N, 3)`` arrays: the filter's bones, unroll's
event frames) and one (Python floats: the filter's one-rotation path, a few microseconds),
equal bit for bit. Each first tries a stream's common case (off lock, whole turns far from a
half turn, the first branch sure: :func:`near_rows`, ``_scalar.near_step``), which gives
the kernel's doubles with fewer operations, and the rows' ``closest`` runs compiled where
numba imports (``tests/test_filter_fast.py`` compares them). Nothing is validated here.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from . import _compiled, _scalar
from ._bounds import closest_within
from ._checks import MAX_ANGLE
from ._equivalents import closest, lock_sign_and_mask, turn_parts, working_units
from ._jumps import real_jump_angles
from ._seq import Sequence


class StepRule:
    """The options of the step: sequence, unit, lock tolerance, jump threshold.

    ``lock_tol`` is in radians; ``period`` and ``tol`` are one turn and the lock tolerance in
    the working unit; ``threshold`` (working unit) is None for no jump rule.
    """

    def __init__(self, seq: Sequence, degrees: bool, lock_tol: float,
                 threshold: float | None) -> None:
        self.seq = seq
        self.degrees = degrees
        self.lock_tol = lock_tol
        self.threshold = threshold
        self.period, self.tol = working_units(degrees, lock_tol)
        self.units = _scalar.units(degrees, lock_tol)
        self.plan = _scalar.step_plan(seq, degrees, lock_tol, False)  # for near_step
        # The arguments of the compiled closest_rows after the two arrays.
        self.compiled_args = (seq.proper, seq.lock_sign(True), seq.lock_sign(False),
                              self.period, *turn_parts(self.period), self.tol, MAX_ANGLE)

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if "plan" not in state:  # pickled before it
            StepRule.__init__(self, self.seq, self.degrees, self.lock_tol, self.threshold)


# --------------------------------------------------------------------------- rows


def closest_rows(x: np.ndarray, reference: np.ndarray, rule: StepRule) -> np.ndarray:
    """``closest`` of triplets ``x`` (N, 3) from ``reference`` (N, 3): compiled if available.

    The compiled loop does the NumPy kernel's operations in the same order (the same
    doubles); it serves C-contiguous float arrays, the filter's and unroll's rows.
    """
    kernels = _compiled.filter_kernels()
    if kernels is not None and x.flags.c_contiguous and reference.flags.c_contiguous and (
            x.dtype == np.float64 and reference.dtype == np.float64):
        return kernels.closest_rows(x, reference, *rule.compiled_args)
    y = near_rows(x, reference, rule)
    return closest(x, reference, rule.seq, rule.period, rule.tol) if y is None else y


def near_rows(x: np.ndarray, reference: np.ndarray, rule: StepRule) -> np.ndarray | None:
    """``closest`` of (N, 3) rows in a stream's common case, in fewer array operations; or None.

    The rows of :func:`eulerfilter._scalar.near_step`'s case: every middle angle within half
    a turn and off lock, every angle within ``NO_TURN`` of a whole number of turns from its
    reference (where ``nearest_turns`` rounds, far from its tie band), the first branch
    sure, the result within ``MAX_ANGLE``. ``closest`` then returns the input moved by those
    turns (``apply_turns``), which this forms with the same operations; otherwise None.
    """
    period = rule.period
    high, low = turn_parts(period)
    half = 0.5 * period
    middle = x[:, 1]
    if not (np.abs(middle) < half).all():
        return None  # a middle angle beyond half a turn: its wrap, as the kernel does it
    # lock_distances of a middle angle within half a turn (its turns are 0).
    if rule.seq.proper:
        lower = np.abs(middle)
        upper = half - lower
    else:
        upper = np.abs(middle - 0.25 * period)
        lower = np.abs(middle + 0.25 * period)
    if not (np.minimum(upper, lower) > rule.tol).all():
        return None
    quotient = (reference - x) / period
    turns = np.rint(quotient)
    if not (np.abs(quotient - turns) < _scalar.NO_TURN).all():
        return None
    shifted = x + turns * high
    if low:
        shifted += turns * low
    y = np.where(turns == 0, x, shifted)
    if not (np.abs(y - reference).sum(axis=-1) < _scalar.FIRST_BRANCH_SURE * period).all():
        return None
    if not np.abs(y).max(initial=0.0) <= MAX_ANGLE:
        return None
    return y


def first_rows(x: np.ndarray, reference: np.ndarray | None, limits: np.ndarray | None,
               rule: StepRule) -> np.ndarray:
    """Return the outputs of first frames ``x`` (N, 3).

    ``reference`` is (N, 3) or None, ``limits`` (N, 3, 2) or None.
    """
    if limits is not None:
        return closest_within(x, x if reference is None else reference, limits, rule.seq,
                              rule.degrees, rule.lock_tol)
    if reference is None:
        return x.copy()
    return closest_rows(x, reference, rule)


def keeps_input_rows(x: np.ndarray, prev_in: np.ndarray, prev_out: np.ndarray,
                     nearest: np.ndarray, rule: StepRule,
                     jumps: np.ndarray | None = None) -> np.ndarray:
    """Where the jump rule keeps the input as given (N,): real jumps off lock, not beaten.

    ``nearest`` is the closest triplet to ``prev_out``; ``jumps`` (N,), if given, the rotation
    change from ``prev_in`` as :func:`~eulerfilter._jumps.real_jump_angles` gives it (unroll
    has it for the whole curve), else it is computed here.
    """
    if jumps is None:
        jumps = real_jump_angles(np.stack([prev_in, x]), rule.seq, rule.degrees,
                                 float(rule.threshold))[1]  # type: ignore[arg-type]
    locked, _ = lock_sign_and_mask(x[:, 1], rule.seq, rule.period, rule.tol)
    near = np.abs(nearest - prev_out).sum(axis=-1)
    given = np.abs(x - prev_out).sum(axis=-1)
    return cast(np.ndarray, (jumps > 0) & ~locked & ~(near + jumps < given))


def inside_rows(values: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Whether each triplet (N, 3) lies inside its limits (N, 3, 2), every angle."""
    return cast(np.ndarray, ((values >= limits[..., 0]) & (values <= limits[..., 1])).all(axis=-1))


def step_rows(x: np.ndarray, prev_in: np.ndarray, prev_out: np.ndarray,
              limits: np.ndarray | None, rule: StepRule,
              jumps: np.ndarray | None = None) -> np.ndarray:
    """Return the outputs of frames ``x`` (N, 3) after inputs ``prev_in``, outputs ``prev_out``.

    ``limits`` is (N, 3, 2) or None; ``jumps`` as :func:`keeps_input_rows` takes it.
    """
    keep = None
    nearest = None
    if rule.threshold is not None:
        nearest = closest_rows(x, prev_out, rule)
        keep = keeps_input_rows(x, prev_in, prev_out, nearest, rule, jumps)
    if limits is None:
        if nearest is None:
            return closest_rows(x, prev_out, rule)
        return np.where(keep[:, None], x, nearest)  # type: ignore[index]
    y = closest_within(x, prev_out, limits, rule.seq, rule.degrees, rule.lock_tol)
    if keep is not None:
        keep &= inside_rows(x, limits)
        y = np.where(keep[:, None], x, y)
    return y


# --------------------------------------------------------------------------- one rotation


class Limits:
    """Bounds of one rotation: the (3, 2) array for the kernel, ``(lows, highs)`` as floats."""

    def __init__(self, array: np.ndarray) -> None:
        self.array = array
        self.low = tuple(array[:, 0].tolist())
        self.high = tuple(array[:, 1].tolist())

    def inside(self, y) -> bool:
        low, high = self.low, self.high
        return low[0] <= y[0] <= high[0] and low[1] <= y[1] <= high[1] and (
            low[2] <= y[2] <= high[2])


def closest_one(x, ref, rule: StepRule) -> tuple[float, float, float]:
    """``closest`` of one triplet (the scalar kernel; the array one where it folds)."""
    y = _scalar.closest_angles(x[0], x[1], x[2], ref[0], ref[1], ref[2], rule.seq,
                               rule.degrees, rule.lock_tol)
    if y is None:
        y = tuple(closest(np.array(x), np.array(ref), rule.seq, rule.period,
                          rule.tol).tolist())
    return y


def within_one(x, ref, limits: Limits, rule: StepRule) -> tuple[float, float, float]:
    """``closest_within`` of one triplet from ``ref``, scalar where it may be.

    When ``ref`` and the unbounded closest triplet both lie inside the bounds, the bounded
    kernel returns that same triplet bit for bit (its reference is not clipped, its
    candidates are the unbounded ones and the inside one ranks first), so the scalar kernel
    serves; otherwise, and at lock (where the two kernels place the continuum's middle
    angle by different arithmetic, an ulp apart), the bounded kernel decides.
    """
    if limits.inside(ref) and _scalar.lock_side(x[1], rule.seq, *rule.units) is None:
        y = _scalar.closest_angles(x[0], x[1], x[2], ref[0], ref[1], ref[2], rule.seq,
                                   rule.degrees, rule.lock_tol)
        if y is not None and limits.inside(y):
            return y
    y = closest_within(np.array(x), np.array(ref), limits.array, rule.seq, rule.degrees,
                       rule.lock_tol)
    return tuple(y.tolist())


def first_one(x, reference, limits: Limits | None, rule: StepRule) -> tuple[float, float, float]:
    """:func:`first_rows` of one triplet (``reference``: three floats or None)."""
    if limits is not None:
        ref = x if reference is None else reference
        y = closest_within(np.array(x), np.array(ref), limits.array, rule.seq, rule.degrees,
                           rule.lock_tol)
        return tuple(y.tolist())
    if reference is None:
        return tuple(x)
    return closest_one(x, reference, rule)


def keeps_input_one(x, prev_in, prev_out, nearest, rule: StepRule) -> bool:
    """:func:`keeps_input_rows` of one triplet (Python floats)."""
    if _scalar.lock_side(x[1], rule.seq, *rule.units) is not None:
        return False  # a locked frame is no real jump
    if not _scalar.jump_candidate(x, prev_in, rule.degrees, float(rule.threshold)):  # type: ignore[arg-type]
        return False  # real_jump_angles' own pre-test: no quaternion needed
    pair = np.array([[prev_in], [x]])
    jump = float(real_jump_angles(pair, rule.seq, rule.degrees,
                                  float(rule.threshold))[1, 0])  # type: ignore[arg-type]
    if jump == 0.0:
        return False
    near = abs(nearest[0] - prev_out[0]) + abs(nearest[1] - prev_out[1]) + abs(
        nearest[2] - prev_out[2])
    given = abs(x[0] - prev_out[0]) + abs(x[1] - prev_out[1]) + abs(x[2] - prev_out[2])
    return not near + jump < given


def step_one(x, prev_in, prev_out, limits: Limits | None,
             rule: StepRule) -> tuple[float, float, float]:
    """:func:`step_rows` of one triplet: three floats in, three floats out."""
    if rule.threshold is not None and _scalar.jump_candidate(x, prev_in, rule.degrees,
                                                             rule.threshold):
        nearest = closest_one(x, prev_out, rule)
        if keeps_input_one(x, prev_in, prev_out, nearest, rule) and (
                limits is None or limits.inside(x)):
            return tuple(x)
        if limits is None:
            return nearest
    if limits is None:
        y = _scalar.near_step(x[0], x[1], x[2], prev_out[0], prev_out[1], prev_out[2],
                              rule.plan)  # the common case at once, else the whole kernel
        return closest_one(x, prev_out, rule) if y is None else y
    return within_one(x, prev_out, limits, rule)
