"""eulerfilter.repair: the repaired curves and their events against brute-force definitions.

The definitions the engine must meet, computed here independently of it:

- the repair of a frame is, among its input shifted by whole turns and its other branch shifted
  by whole turns (shifts in [-3, 3] per angle), the one nearest (L1) the repaired frame before;
- a **wrap** is a frame that whole turns bring nearer, a **flip** one the other branch does;
  a **repaired step** is a frame whose (branch, turns) differs from the frame before's;
- a **real jump** is a step whose rotation angle (from the matrices, by the Frobenius norm)
  exceeds the threshold;
- **near lock** is a middle angle within the margin of a lock value, modulo a turn.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import (
    ALL_SEQS,
    is_proper,
    l1,
    lock_distance,
    matrix_from_euler,
    rotation_error,
    second_branch,
)

from eulerfilter.bvh import parse_bvh, repair
from eulerfilter.repair import (
    WOBBLE_DEG,
    CurveRepair,
    classify_repair,
    quat_angle,
    repair_curves,
    repair_values,
    rotation_change,
)
from eulerfilter.repair import lock_distance as engine_lock_distance

SHIFTS = np.array(list(itertools.product(range(-3, 4), repeat=3)), dtype=float)  # (343, 3)


def smooth_take(rng, seq: str, frames: int, curves: int, period: float) -> np.ndarray:
    """Curves of small steps (under 2% of a turn), their middle angle far from lock."""
    turn = period / 360.0
    start = rng.uniform(-150, 150, size=(curves, 3))
    start[:, 1] = rng.uniform(30, 150) if is_proper(seq) else rng.uniform(-50, 50, size=curves)
    steps = rng.uniform(-6, 6, size=(frames, curves, 3))
    steps[0] = 0
    take = start + np.cumsum(steps, axis=0)
    middle_low, middle_high = (20, 160) if is_proper(seq) else (-70, 70)
    take[..., 1] = np.clip(take[..., 1], middle_low, middle_high)
    return take * turn


def corrupt(rng, take: np.ndarray, seq: str, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Whole turns and branch flips at random frames (never frame 0); returns input, events.

    ``events``: 0 none, 1 whole turns, 2 other branch (plus whole turns).
    """
    given_ = take.copy()
    events = rng.choice([0, 1, 2], size=take.shape[:2], p=[0.5, 0.25, 0.25])
    events[0] = 0
    for frame, curve in zip(*np.nonzero(events), strict=True):
        turns = rng.integers(-2, 3, size=3).astype(float)
        if events[frame, curve] == 1 and not turns.any():
            turns[rng.integers(3)] = rng.choice([-1.0, 1.0])
        value = take[frame, curve]
        if events[frame, curve] == 2:
            value = second_branch(value, seq, period)
        given_[frame, curve] = value + turns * period
    return given_, events


def brute_repair(given_: np.ndarray, seq: str, period: float):
    """Frame by frame the nearest candidate; returns values and (branch, turns) states."""
    frames, curves = given_.shape[:2]
    values = given_.copy()
    states = np.zeros((frames, curves, 4))
    for curve in range(curves):
        for frame in range(1, frames):
            own = given_[frame, curve]
            candidates = np.concatenate([own + SHIFTS * period,
                                         second_branch(own, seq, period) + SHIFTS * period])
            best = int(np.argmin(l1(candidates, values[frame - 1, curve])))
            values[frame, curve] = candidates[best]
            states[frame, curve] = [best // len(SHIFTS), *SHIFTS[best % len(SHIFTS)]]
    return values, states


@given(seq=st.sampled_from(ALL_SEQS), degrees=st.booleans(), seed=st.integers(0, 2**32 - 1),
       frames=st.integers(2, 25), curves=st.integers(1, 3))
def test_wraps_flips_and_repaired_steps_match_the_brute_force(seq, degrees, seed, frames, curves):
    period = 360.0 if degrees else 2 * np.pi
    rng = np.random.default_rng(seed)
    take = smooth_take(rng, seq, frames, curves, period)
    given_, events = corrupt(rng, take, seq, period)
    expected, states = brute_repair(given_, seq, period)
    found = repair_curves(given_, seq, degrees=degrees)
    np.testing.assert_allclose(found.values, expected, rtol=0, atol=1e-9 * period)
    np.testing.assert_allclose(found.values, take, rtol=0, atol=1e-9 * period)
    branch, turns = states[..., 0], states[..., 1:]
    np.testing.assert_array_equal(found.wraps, (branch == 0) & turns.any(axis=-1))
    np.testing.assert_array_equal(found.flips, branch == 1)
    # Off lock the other branch reflects the middle angle; whole turns never do.
    np.testing.assert_array_equal(found.reflected, branch == 1)
    np.testing.assert_array_equal(found.flips | found.wraps, events > 0)
    step_changes = np.zeros(found.wraps.shape, dtype=bool)
    step_changes[1:] = (states[1:] != states[:-1]).any(axis=-1)
    np.testing.assert_array_equal(found.repaired_steps, step_changes)
    assert not found.jumps.any()  # every step of the motion is small
    # Every repaired triplet is its input's rotation.
    error = rotation_error(matrix_from_euler(given_, seq, degrees),
                           matrix_from_euler(found.values, seq, degrees))
    assert error.max() <= (1e-11 if degrees else 1e-12)


@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), frames=st.integers(2, 30))
def test_real_jumps_are_the_steps_whose_rotation_angle_exceeds_the_threshold(seq, seed, frames):
    rng = np.random.default_rng(seed)
    take = smooth_take(rng, seq, frames, 2, 360.0)
    # Splices: from a random frame on, the take continues from another pose.
    for curve in range(2):
        for frame in rng.integers(1, frames, size=2):
            take[frame:, curve] += rng.uniform(70, 100) * rng.choice([-1, 1], size=3)
    angle = np.degrees(rotation_error(matrix_from_euler(take[:-1], seq, True),
                                      matrix_from_euler(take[1:], seq, True)))
    threshold = 30.0
    # Keep away from the threshold, where the two formulas may round either way.
    assert not (np.abs(angle - threshold) < 1e-6).any()
    found = repair_curves(take, seq, degrees=True, threshold=threshold)
    expected = np.zeros(take.shape[:2])
    expected[1:] = np.where(angle > threshold, angle, 0.0)
    np.testing.assert_array_equal(found.jumps > 0, expected > 0)
    np.testing.assert_allclose(found.jumps, expected, rtol=0, atol=1e-6)


# Random angles wobble everywhere: the advice reads each curve in every other order.
@settings(deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       margin=st.floats(0.5, 40.0))
def test_near_lock_frames_and_clearance_match_the_lock_distance(seq, seed, margin):
    rng = np.random.default_rng(seed)
    take = rng.uniform(-400, 400, size=(12, 2, 3))
    distance = np.degrees(lock_distance(np.radians(take[..., 1]), seq)[0])
    assert not (np.abs(distance - margin) < 1e-9).any()
    found = repair_curves(take, seq, degrees=True, lock_margin=margin)
    np.testing.assert_array_equal(found.near_lock, distance <= margin)
    np.testing.assert_allclose(found.lock_clearance, distance.min(axis=0), rtol=0, atol=1e-9)
    advised = [a is not None for a in found.advice]
    shows = (found.worst_wobble_after > WOBBLE_DEG) | found.winds  # advice reads other orders
    assert advised == ((found.lock_clearance <= margin) | shows).tolist()
    plain = classify_repair(take, found.values, seq, degrees=True, lock_margin=margin,
                            advise=False)  # events only (the Blender filter's call)
    assert plain.advice == (None, None)
    np.testing.assert_array_equal(plain.flips, found.flips)


def test_a_continuous_curve_comes_back_bit_identical_with_no_event(rng):
    take = smooth_take(rng, "ZXY", 40, 3, 360.0)
    found = repair_curves(take, "ZXY", degrees=True)
    assert np.array_equal(found.values, take)
    assert not (found.wraps.any() or found.flips.any() or found.repaired_steps.any())
    np.testing.assert_array_equal(found.worst_step_before, found.worst_step_after)
    np.testing.assert_array_equal(found.worst_wobble_before, found.worst_wobble_after)


def test_hand_checked_wrap_and_flip():
    # Frame 1 wraps (-175 is 185 less a turn); frame 2 is the other branch of
    # (160, 10, 10): (160 - 180, 180 - 10, 10 - 180) = (-20, 170, -170).
    take = np.array([[170.0, 10, 0], [-175, 10, 0], [-20, 170, -170]])
    found = repair_curves(take, "ZYX", degrees=True)
    np.testing.assert_array_equal(found.values, [[170, 10, 0], [185, 10, 0], [160, 10, 10]])
    assert found.wraps.tolist() == [False, True, False]
    assert found.flips.tolist() == [False, False, True]
    assert found.reflected.tolist() == [False, False, True]  # 170 = 180 - 10: reflected
    assert found.repaired_steps.tolist() == [False, True, True]
    assert found.worst_step_before == 345.0  # -175 -> -20 is 155, 170 -> -175 is 345
    assert found.worst_step_after == 25.0
    # A wrap's component-wise midpoint (170 - 175) / 2 = -2.5 is half a turn from the slerp
    # midpoint (177.5): a wobble of 180.
    assert found.worst_wobble_before == pytest.approx(180.0, abs=1e-9)
    assert found.worst_wobble_after < 1.0
    assert found.jumps.tolist() == [0.0, 0.0, 0.0]  # the motion moves 15, then 25 degrees
    assert found.near_lock.tolist() == [False, False, False]
    assert found.lock_clearance == pytest.approx(80.0)


def test_real_jump_is_kept_and_reported():
    # A 90-degree spin about x between frames 1 and 2: a real jump, not a flip.
    take = np.array([[0.0, 0, 0], [1, 0, 0], [91, 0, 0], [92, 0, 0]])
    found = repair_curves(take, "xyz", degrees=True)
    assert np.array_equal(found.values, take)
    np.testing.assert_allclose(found.jumps, [0, 0, 90, 0], atol=1e-9)
    assert found.worst_wobble_before < 1e-9  # the jump's own step does not count


def test_single_frame_and_empty_takes():
    one = repair_curves(np.array([[10.0, 20, 30]]), "XYZ", degrees=True)
    assert np.array_equal(one.values, [[10, 20, 30]])
    assert one.worst_step_before == 0.0 and not one.jumps.any()
    empty = repair_curves(np.zeros((0, 4, 3)), "XYZ")
    assert empty.values.shape == (0, 4, 3) and empty.wraps.shape == (0, 4)
    assert np.isnan(empty.lock_clearance).all() and empty.advice == (None,) * 4


def test_turns_only_unwraps_whole_turns_and_reports_no_lock():
    take = np.array([[170.0, 0, 0], [-170, 0, 0], [-150, 0, 0]])  # one channel, padded
    found = repair_curves(take, "XYZ", degrees=True, turns_only=True)
    np.testing.assert_array_equal(found.values[:, 0], [170, 190, 210])
    assert found.wraps.tolist() == [False, True, True]
    assert found.repaired_steps.tolist() == [False, True, False]
    assert not found.near_lock.any() and np.isnan(found.lock_clearance)


def test_bounds_report_outside_and_unreachable_frames():
    take = np.array([[10.0, 0, 0], [20, 0, 0], [200, 0, 0]])
    # Within [-180, 180]: frame 2's 200 is outside; (200 - 360) = -160 is inside.
    found = repair_curves(take, "xyz", degrees=True, bounds=[[-180, 180], None, None])
    assert found.outside.tolist() == [False, False, True]
    assert not found.unreachable.any()
    # Within [0, 30] no equivalent of 100 fits: whole turns give ..., -260, 100, 460, ...
    # and the other branch (a + 180) gives ..., -80, 280, ...
    take[2, 0] = 100.0
    tight = repair_curves(take, "xyz", degrees=True, bounds=[[0, 30], None, None])
    assert tight.outside.tolist() == tight.unreachable.tolist() == [False, False, True]


def test_classify_repair_takes_the_frames_a_format_changed():
    before = np.array([[0.0, 0, 0], [350, 0, 0], [5, 0, 0]])
    after = np.array([[0.0, 0, 0], [-10, 0, 0], [5, 0, 0]])
    found = classify_repair(before, after, "xyz", degrees=True, changed=[False, False, False])
    assert not found.wraps.any()  # the format kept every text as it was
    found = classify_repair(before, after, "xyz", degrees=True)
    assert found.wraps.tolist() == [False, True, False]
    with pytest.raises(ValueError, match="after: expected the shape of before"):
        classify_repair(before, after[:2], "xyz", degrees=True)


def test_repair_values_is_repair_curves_values(rng):
    take, _ = corrupt(rng, smooth_take(rng, "YXZ", 30, 4, 360.0), "YXZ", 360.0)
    assert np.array_equal(repair_values(take, "YXZ", degrees=True),
                          repair_curves(take, "YXZ", degrees=True).values)


def test_one_rotation_angle_formula():
    half = np.radians(70.0) / 2
    p, q = np.array([0, 0, 0, 1.0]), np.array([0, np.sin(half), 0, -np.cos(half)])
    assert quat_angle(p, q, degrees=True) == pytest.approx(70.0, abs=1e-12)
    assert rotation_change([0.0, 0, 0], [0.0, 70, 0], "xyz", degrees=True) == pytest.approx(70.0)
    assert engine_lock_distance([90.0, 0.0], "ZXZ", degrees=True).tolist() == [90.0, 0.0]


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="angles: expected shape"):
        repair_curves(np.zeros((2, 2, 2, 3)), "xyz")
    with pytest.raises(ValueError, match="threshold"):
        repair_curves(np.zeros((2, 3)), "xyz", threshold=-1.0)
    with pytest.raises(ValueError, match="seq"):
        repair_curves(np.zeros((2, 3)), "xxz")


def test_bvh_reports_are_the_engines_events():
    motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
                       " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
                       "MOTION\nFrames: 4\nFrame Time: 0.01\n"
                       "170.0 10.0 0.0\n-175.0 10.0 0.0\n-20.0 170.0 -170.0\n-18 171 -171\n")
    report = repair(motion).joints[0]
    found = repair_curves(motion.values, "ZYX", degrees=True)
    assert isinstance(found, CurveRepair)
    assert report.wrap_frames == tuple(np.flatnonzero(found.wraps))
    assert report.flip_frames == tuple(np.flatnonzero(found.flips))
    assert report.repaired_steps == tuple(np.flatnonzero(found.repaired_steps))
    assert report.worst_wobble_before == found.worst_wobble_before


def test_a_move_along_the_lock_continuum_is_a_flip_of_its_own():
    # At b = 90 (xyz) only a - c is fixed: (40, 90, 10) and (25, 90, -5) are one rotation,
    # neither whole turns nor the other branch (220, 90, 190) shifted by whole turns of it.
    before = np.array([[0.0, 0, 0], [40, 90, 10], [41, 90, 11]])
    after = np.array([[0.0, 0, 0], [25, 90, -5], [26, 90, -4]])
    error = rotation_error(matrix_from_euler(before, "xyz", True),
                           matrix_from_euler(after, "xyz", True))
    assert error.max() < 1e-12
    found = classify_repair(before, after, "xyz", degrees=True)
    assert found.flips.tolist() == [False, True, True] and not found.wraps.any()
    # Each such frame is its own state: both steps are repaired ones.
    assert found.repaired_steps.tolist() == [False, True, True]


def test_one_curve_of_a_repair_is_the_repair_of_that_curve_alone(rng):
    # CurveRepair.curve(i) is what formats hand their reports: the same facts as repairing
    # curve i on its own (every field; no curve of the batch leaks into another).
    take, _ = corrupt(rng, smooth_take(rng, "ZXY", 40, 3, 360.0), "ZXY", 360.0)
    together = repair_curves(take, "ZXY", degrees=True)
    for index in range(take.shape[1]):
        one, alone = together.curve(index), repair_curves(take[:, index], "ZXY", degrees=True)
        for name, value in vars(alone).items():
            got = getattr(one, name)
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(got, value, err_msg=name)
            else:
                assert got == value, name
