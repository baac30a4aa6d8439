"""wobble and recommend_order against independent references (scipy's Slerp, brute force)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation, Slerp
from strategies import ALL_SEQS, PROPER, TAIT_BRYAN

from eulerfilter import recommend_order, wobble

ANGLES = arrays(np.float64, (5, 3), elements=st.floats(-400, 400, allow_nan=False))


def scipy_wobble(angles, seq):
    """Per step: angle between R(component midpoint) and scipy's slerp at 0.5 (degrees)."""
    out = []
    for p, q in zip(angles[:-1], angles[1:], strict=True):
        ends = Rotation.from_euler(seq, [p, q], degrees=True)
        halfway = Slerp([0.0, 1.0], ends)([0.5])[0]
        shown = Rotation.from_euler(seq, (p + q) / 2, degrees=True)
        out.append(np.rad2deg((halfway.inv() * shown).magnitude()))
    return np.array(out)


@pytest.mark.slow
@pytest.mark.parametrize("seq", ALL_SEQS)
@settings(max_examples=25, deadline=None)
@given(angles=ANGLES)
def test_wobble_matches_scipy_slerp(seq, angles):
    got = wobble(angles, seq, degrees=True)
    expected = scipy_wobble(angles, seq)
    # Slerp is ambiguous only for keys exactly half a turn apart: skip those steps.
    ends = Rotation.from_euler(seq, angles, degrees=True)
    apart = np.rad2deg((ends[:-1].inv() * ends[1:]).magnitude())
    keep = apart < 179.9
    assert got.shape == (4,)
    np.testing.assert_allclose(got[keep], expected[keep], atol=1e-6)


def test_wobble_radians_axis_and_broadcast(rng):
    angles = rng.uniform(-np.pi, np.pi, (6, 2, 3))
    by_time_first = wobble(angles, "zxz")
    moved = wobble(np.moveaxis(angles, 0, 1), "zxz", axis=1)
    assert by_time_first.shape == (5, 2)
    np.testing.assert_allclose(moved.T, by_time_first, rtol=0, atol=0)
    np.testing.assert_allclose(np.rad2deg(by_time_first),
                               wobble(np.rad2deg(angles), "zxz", degrees=True), atol=1e-9)


def test_wobble_of_a_continuous_curve_is_small_and_of_a_wrap_is_half_a_turn():
    t = np.linspace(0, 1, 100)[:, None]
    smooth = np.hstack([200 * t, 40 * t - 20, 90 * t])
    assert wobble(smooth, "ZXY", degrees=True).max() < 0.5
    wrapped = (smooth + 180) % 360 - 180
    steps = wobble(wrapped, "ZXY", degrees=True)
    assert steps.max() == pytest.approx(180.0, abs=0.01)  # the curve moves 2 deg a step
    assert (steps > 90).sum() == 1  # the one wrap of the first angle


def test_wobble_short_curves_and_errors():
    assert wobble(np.zeros((1, 3)), "xyz").shape == (0,)
    assert wobble(np.zeros((0, 4, 3)), "xyz").shape == (0, 4)
    with pytest.raises(ValueError, match="seq"):
        wobble(np.zeros((2, 3)), "xxy")
    with pytest.raises(ValueError, match="angles"):
        wobble(np.zeros(3), "xyz")
    with pytest.raises(ValueError, match="axis"):
        wobble(np.zeros((2, 3)), "xyz", axis=1)


def brute_clearance(quat, order):
    """Smallest distance of ``order``'s middle angle from lock, via scipy (degrees)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: the middle is still right
        middle = Rotation.from_quat(quat).as_euler(order, degrees=True)[:, 1]
    if order[0] == order[2]:
        return float(np.minimum(np.abs(middle), 180 - np.abs(middle)).min())
    return float((90 - np.abs(middle)).min())


@settings(max_examples=40, deadline=None)
@given(quat=arrays(np.float64, (7, 4), elements=st.floats(-1, 1, allow_nan=False)),
       seq=st.sampled_from(ALL_SEQS))
def test_recommend_order_is_the_best_clearance(quat, seq):
    norms = np.linalg.norm(quat, axis=1)
    quat = quat[norms > 1e-3]
    if quat.shape[0] == 0:
        return
    advice = recommend_order(quat, seq, degrees=True)
    candidates = TAIT_BRYAN + (PROPER if seq[0] == seq[2] else [])
    candidates = [c if seq.islower() else c.upper() for c in candidates]
    assert list(advice.clearances) == candidates
    for order in candidates:
        # scipy's own band near lock costs up to 1e-7 rad.
        assert advice.clearances[order] == pytest.approx(brute_clearance(quat, order), abs=1e-5)
    assert advice.clearance == max(advice.clearances.values())
    assert advice.current == advice.clearances[seq]
    if advice.current == advice.clearance:
        assert advice.seq == seq  # ties go to the order given


def test_recommend_order_angles_quaternions_and_rotation_agree(rng):
    angles = np.stack([rng.uniform(-30, 30, 40), rng.uniform(80, 89, 40),
                       rng.uniform(-50, 50, 40)], axis=-1)
    from_angles = recommend_order(angles, "ZXY", degrees=True)
    rotation = Rotation.from_euler("ZXY", angles, degrees=True)
    from_rotation = recommend_order(rotation, "ZXY", degrees=True)
    from_wxyz = recommend_order(rotation.as_quat(scalar_first=True), "ZXY", degrees=True,
                                scalar_first=True)
    assert from_angles.seq == from_rotation.seq == from_wxyz.seq != "ZXY"
    assert from_angles.current < 10.5
    assert from_angles.clearance > 45
    assert from_rotation.clearance == pytest.approx(from_angles.clearance, abs=1e-9)
    radians = recommend_order(np.deg2rad(angles), "ZXY")
    assert radians.seq == from_angles.seq
    assert np.rad2deg(radians.clearance) == pytest.approx(from_angles.clearance, abs=1e-9)
    no_seq = recommend_order(rotation.as_quat(), degrees=True)
    assert no_seq.current is None and no_seq.seq == from_angles.seq


def test_recommend_order_errors_and_empty():
    with pytest.raises(ValueError, match="seq"):
        recommend_order(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="rotations"):
        recommend_order(np.zeros((2, 5)), "XYZ")
    empty = recommend_order(np.zeros((0, 3)), "ZXY", degrees=True)
    assert empty.seq == "ZXY" and empty.clearance == 90.0
