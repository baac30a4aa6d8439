"""The NumPy event loop's single triplets in Python floats, against the NumPy kernels (issue 21).

On the NumPy path the event loop of a curve with locked runs (or real jumps) decides a few
single triplets per event: ``closest_one`` (a locked run's entry, its exit, the frames of a
short stretch) and the branch at the start of each stretch (``fast.decide``). With
``locked.SCALAR_EVENTS`` they go through Python floats (``locked.scalar_closest``,
``locked.scalar_branch``) instead of NumPy calls; outputs must be what the NumPy kernels
give, bit for bit (values and signs of zero). Curves from ``test_locked_compiled``: every
sequence, many locked runs of random lengths (1 included) at either lock, first and last
frames locked, short and long stretches, keyed ramps, a reference, both units, real jumps.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import lock_values
from test_locked_compiled import assert_same, locked_curves

from eulerfilter import unroll
from eulerfilter._compiled import SWITCH
from eulerfilter._equivalents import closest, nearest_branch
from eulerfilter._seq import ALL_SEQUENCES, parse_seq
from eulerfilter._unroll import locked


def numpy_unroll(x: np.ndarray, seq: str, scalar: bool, **options) -> np.ndarray:
    """``unroll`` on the NumPy path, the event loop's single triplets in floats or not."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(SWITCH, "1")
        patch.setattr(locked, "SCALAR_EVENTS", scalar)
        return unroll(x, seq, **options)


@settings(max_examples=200, deadline=None)
@given(seq=st.sampled_from(ALL_SEQUENCES), frames=st.integers(1, 200),
       curves=st.integers(1, 2), seed=st.integers(0, 2**32 - 1), ramp=st.booleans(),
       first_locked=st.booleans(), last_locked=st.booleans(), degrees=st.booleans(),
       with_reference=st.booleans(), threshold=st.sampled_from([None, None, 2.5]),
       lock_tol=st.sampled_from([1e-9, 1e-9, 1e-6, 0.0]))
def test_float_events_equal_the_numpy_kernels(seq, frames, curves, seed, ramp, first_locked,
                                              last_locked, degrees, with_reference,
                                              threshold, lock_tol):
    x = locked_curves(seq, frames, curves, seed, ramp, first_locked, last_locked, degrees)
    options: dict = {"degrees": degrees, "lock_tol": lock_tol}
    if with_reference:
        options["reference"] = x[0] + (40.0 if degrees else 0.7)
    if threshold is not None:  # curves with real jumps: the same single triplets
        options["jump_threshold"] = np.rad2deg(threshold) if degrees else threshold
    assert_same(numpy_unroll(x, seq, False, **options), numpy_unroll(x, seq, True, **options))


@pytest.mark.parametrize("seq", ["xyz", "ZXZ"])
def test_the_benchmark_curve(seq):
    """1000 single locked frames in 10,000 (the benchmark row), stretches of 9 frames."""
    rng = np.random.default_rng(5)
    x = np.cumsum(rng.normal(0.0, 0.05, (10_000, 3)), axis=0)
    x[np.linspace(1, 9_999, 1000).astype(int), 1] = lock_values(seq)[1]
    assert_same(numpy_unroll(x, seq, False), numpy_unroll(x, seq, True))


def awkward(draw, period: float, lock: tuple[float, float]) -> float:
    """A value where rounding matters: near a lock, a half or whole turn, huge, or plain."""
    kind = draw(st.sampled_from(["plain", "lock", "half", "huge", "zero"]))
    if kind == "zero":
        return draw(st.sampled_from([0.0, -0.0]))
    if kind == "huge":
        return draw(st.floats(-1.2e8, 1.2e8, allow_nan=False))
    turns = draw(st.integers(-5, 5)) * period
    ulps = draw(st.integers(-40, 40)) * np.finfo(float).eps * period
    if kind == "lock":
        return draw(st.sampled_from(lock)) + turns + ulps
    if kind == "half":
        return 0.5 * period * draw(st.integers(-7, 7)) + ulps
    return draw(st.floats(-4 * period, 4 * period, allow_nan=False))


@st.composite
def single_triplets(draw):
    """A sequence, a unit, a lock tolerance and a triplet with a reference, both awkward."""
    seq = draw(st.sampled_from(ALL_SEQUENCES))
    degrees = draw(st.booleans())
    period = 360.0 if degrees else 2 * np.pi
    lock = lock_values(seq, period)
    tol = draw(st.sampled_from([0.0, 1e-9, 1e-6, 0.01])) * (180 / np.pi if degrees else 1.0)
    angles = np.array([awkward(draw, period, lock) for _ in range(3)])
    if draw(st.booleans()):  # the reference on the other branch, or half a turn off
        offset = draw(st.sampled_from([0.0, 0.5, 1.0, 2.5])) * period
        reference = angles + offset + draw(st.integers(-3, 3)) * np.finfo(float).eps
    else:
        reference = np.array([awkward(draw, period, lock) for _ in range(3)])
    return parse_seq(seq), period, tol, angles, reference


@settings(max_examples=2000, deadline=None)
@given(case=single_triplets())
def test_scalar_closest_equals_closest(case):
    seq, period, tol, angles, reference = case
    expected = closest(angles, reference, seq, period, tol)
    got = np.array(locked.scalar_closest(*angles, *reference, seq, period, tol))
    assert_same(expected, got)


@settings(max_examples=2000, deadline=None)
@given(case=single_triplets())
def test_scalar_branch_equals_nearest_branch(case):
    seq, period, _, angles, reference = case
    use, turns, first, _ = nearest_branch(angles, reference, seq, period)
    got = locked.scalar_branch(*angles, *reference, seq.proper, period)
    assert got[0] == bool(use)
    np.testing.assert_array_equal(turns, got[1:4])
    assert_same(first, np.array(got[4:]))
