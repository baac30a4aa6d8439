"""The angle bound: inputs up to +-1e8 are accepted and no output goes beyond it.

Outputs are fed back as inputs (``euler_to_quat``, ``unroll``), so a value the library
produced and then refused would show up here as a ValueError.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from strategies import ALL_SEQS, matrix_from_euler, rotation_error

import eulerfilter as ef

# Every test of the module runs on the NumPy and on the compiled kernel path.
pytestmark = pytest.mark.usefixtures("both_paths")

BOUND = 1e8


def near_bound(draw_seed: int, frames: int, degrees: bool) -> np.ndarray:
    """Curves whose values sit within a few turns of +-1e8, plus small ones."""
    rng = np.random.default_rng(draw_seed)
    period = 360.0 if degrees else 2 * np.pi
    edge = rng.choice([-1.0, 1.0], (frames, 3)) * (BOUND - rng.uniform(0, 3 * period, (frames, 3)))
    small = rng.uniform(-period, period, (frames, 3))
    return np.where(rng.random((frames, 3)) < 0.5, edge, small)


@settings(max_examples=60, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), degrees=st.booleans())
def test_unroll_outputs_stay_in_range(seq, seed, degrees):
    curve = near_bound(seed, 40, degrees)
    out = ef.unroll(curve, seq, degrees=degrees)
    assert np.abs(out).max() <= BOUND
    again = ef.unroll(out, seq, degrees=degrees)  # accepted as input
    assert np.abs(again).max() <= BOUND
    # The rotation is kept (to the accuracy huge radians allow: 1e8 * eps = 1.5e-8).
    tol = 1e-9 if degrees else 4e-8
    err = rotation_error(matrix_from_euler(out, seq, degrees), matrix_from_euler(curve, seq, degrees))
    assert err.max() < tol
    ef.euler_to_quat(out, seq, degrees=degrees)


@settings(max_examples=60, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), degrees=st.booleans())
def test_closest_outputs_stay_in_range(seq, seed, degrees):
    angles = near_bound(seed, 50, degrees)
    reference = near_bound(seed + 1, 50, degrees)
    out = ef.closest_euler(angles, seq, reference=reference, degrees=degrees)
    assert np.abs(out).max() <= BOUND
    ef.euler_to_quat(out, seq, degrees=degrees)
    ef.closest_euler(out, seq, reference=out, degrees=degrees)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), degrees=st.booleans())
def test_unwrap_outputs_stay_in_range(seed, degrees):
    values = near_bound(seed, 30, degrees)
    out = ef.unwrap_angles(values, degrees=degrees)
    assert np.abs(out).max() <= BOUND
    ef.unwrap_angles(out, degrees=degrees)
    period = 360.0 if degrees else 2 * np.pi
    turns = (out - values) / period
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-6)


def test_the_issue_curve():
    # 99999999 then 90 degrees: the nearest whole-turn shift of 90 would be 100000170.
    out = ef.unroll([[99999999.0, 0.0, 0.0], [90.0, 0.0, 0.0]], "xyz", degrees=True)
    np.testing.assert_array_equal(out, [[99999999.0, 0.0, 0.0], [99999810.0, 0.0, 0.0]])
    np.testing.assert_allclose(ef.euler_to_matrix(out, "xyz", degrees=True),
                               matrix_from_euler([[279.0, 0, 0], [90.0, 0, 0]], "xyz", True),
                               atol=1e-12)


def test_a_spin_past_the_bound_is_moved_back_by_whole_turns():
    frames = np.arange(10)
    curve = np.stack([BOUND - 900 + 170.0 * frames, np.zeros(10), np.zeros(10)], -1)
    wrapped = (curve + 180) % 360 - 180
    out = ef.unroll(np.vstack([curve[:1], wrapped[1:]]), "xyz", degrees=True)
    assert np.abs(out).max() <= BOUND
    steps = np.diff(out[:, 0])
    # Inside the bound the spin keeps its 170-degree steps; a step that would cross the bound
    # loses a whole turn instead (the rotation keeps moving by 170 degrees).
    np.testing.assert_array_equal(steps[:5], 170.0)
    assert set(steps[5:]) == {170.0, 170.0 - 360.0}


@pytest.mark.parametrize("scale", [1e-160, 1e-154, 1e-100, 1e150, 1e160])
def test_unflip_quat_any_norm(scale, rng):
    quat = rng.normal(size=(50, 4))
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    for t in range(1, 50):  # sign-continuous truth
        if quat[t] @ quat[t - 1] < 0:
            quat[t] = -quat[t]
    signs = rng.choice([-1.0, 1.0], 50)
    signs[0] = 1.0
    out = ef.unflip_quat(quat * signs[:, None] * scale)
    np.testing.assert_array_equal(out, quat * scale)


@pytest.mark.parametrize("call", [
    lambda m: ef.euler_to_quat(m, "xyz"),
    lambda m: ef.unroll(np.ma.vstack([m, m]), "xyz"),
    lambda m: ef.closest_euler(m, "xyz", reference=[0, 0, 0]),
])
def test_masked_arrays_are_refused(call):
    masked = np.ma.masked_array([[1.0, 2.0, 3.0]], mask=[[False, True, False]])
    with pytest.raises(TypeError, match=r"angles: expected a plain array of numbers, got a masked array"):
        call(masked)


def test_masked_quaternions_are_refused():
    masked = np.ma.masked_array([[0.0, 0.0, 0.0, 1.0]], mask=[[False, True, False, False]])
    with pytest.raises(TypeError, match=r"quat: expected a plain array.*masked"):
        ef.quat_to_euler(masked, "xyz")
