"""The file's own reading near lock (issue 19, item 2): ``_natural.keep_own_reading``.

Takes are made the way a converter writes them: a smooth motion that passes near gimbal lock,
converted frame by frame to its canonical triplet (wraps at +-180, the outer angles swinging
near lock). The repair (``unroll``) may cross to the other branch at such a swing; the pass
must bring the file's reading back wherever that shows nothing between keys, keep every
rotation and every step away from lock, and never end farther from the file than the repair.
Branches and turns are found here by brute force over ``(branch, turns in [-4, 4]^3)``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import (
    TAIT_BRYAN,
    is_proper,
    lock_distance,
    matrix_from_euler,
    rotation_error,
    second_branch,
)

from eulerfilter import quat_to_euler, unroll, wobble
from eulerfilter._natural import keep_own_reading
from eulerfilter.conversions import euler_to_quat

MARGIN_DEG, THRESHOLD_DEG, BAR_DEG = 10.0, 30.0, 5.0
SEQS = TAIT_BRYAN + ["zxz", "XYX"] + [s.upper() for s in TAIT_BRYAN[:3]]
SHIFTS = np.array(list(itertools.product(range(-4, 5), repeat=3)), dtype=float)


def quat_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product of scalar-last quaternions (x, y, z, w)."""
    pv, pw, qv, qw = p[..., :3], p[..., 3:], q[..., :3], q[..., 3:]
    return np.concatenate([pw * qv + qw * pv + np.cross(pv, qv), pw * qw - (pv * qv).sum(-1,
                           keepdims=True)], axis=-1)


def near_lock_take(seq: str, seed: int, frames: int = 90) -> np.ndarray:
    """A converter's reading (degrees) of a steady turn that passes near gimbal lock.

    The rotation turns at a constant rate about a fixed axis and passes, at the middle frame,
    a rotation whose middle angle is a little off lock: its canonical triplets (wrapped to
    +-180, middle inside its range) swing their outer angles through the pass.
    """
    rng = np.random.default_rng(seed)
    lock = 0.0 if is_proper(seq) else 90.0
    off = rng.uniform(0.3, 8.0) * rng.choice([-1.0, 1.0])
    if is_proper(seq):
        off = abs(off)
    passing = euler_to_quat([rng.uniform(-180, 180), lock + off, rng.uniform(-180, 180)],
                            seq, degrees=True)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    speed = np.deg2rad(rng.uniform(1.0, 12.0))  # per frame
    half = 0.5 * speed * (np.arange(frames) - frames // 2)
    turn = np.column_stack([np.sin(half)[:, None] * axis, np.cos(half)])
    canonical = quat_to_euler(quat_product(turn, passing), seq, degrees=True)
    return np.round(canonical, 6)  # as a file writes it


def relation(values: np.ndarray, own: np.ndarray, seq: str):
    """Per frame, (branch, turns) with values == branch(own) + 360 * turns, by brute force."""
    bases = (own, np.rad2deg(second_branch(np.deg2rad(own), seq)))
    found = []
    for v, o0, o1 in zip(values, *bases, strict=True):
        hit = None
        for branch, base in enumerate((o0, o1)):
            gaps = np.abs(base + 360.0 * SHIFTS - v).max(axis=1)
            if gaps.min() < 1e-6:
                hit = (branch, SHIFTS[int(np.argmin(gaps))])
                break
        found.append(hit)
    return found


def turn_cost(rel, seq: str) -> float:
    """What a reading costs against the file's: turns per angle, a branch costs 2.5 turns.

    On the other branch each angle may be read a half turn either way (``a + 180`` or
    ``a - 180``; ``180 - b`` or ``-180 - b``), so its turns count from the nearer one.
    """
    cost = 0.0
    for branch, turns in rel:
        if branch == 0:
            cost += np.abs(turns).sum()
        else:
            sym = np.minimum(np.abs(turns), np.abs(turns + 1))
            if is_proper(seq):
                sym[1] = abs(turns[1])
            cost += 2.5 + sym.sum()
    return cost


def free_steps(own: np.ndarray, seq: str) -> np.ndarray:
    near = np.rad2deg(lock_distance(np.deg2rad(own[:, 1]), seq)[0]) <= MARGIN_DEG
    m = matrix_from_euler(own, seq, degrees=True)
    moved = np.rad2deg(rotation_error(m[:-1], m[1:]))
    return near[:-1] & near[1:] & (moved <= THRESHOLD_DEG)


def step_wobble(values: np.ndarray, seq: str) -> np.ndarray:
    return wobble(values, seq, degrees=True)


@settings(max_examples=60, deadline=None)
@given(seq=st.sampled_from(SEQS), seed=st.integers(0, 2**32 - 1))
def test_the_pass_keeps_rotations_and_far_steps_and_never_ends_farther_from_the_file(seq, seed):
    own = near_lock_take(seq, seed)
    repaired = unroll(own, seq, degrees=True, jump_threshold=THRESHOLD_DEG)
    result = keep_own_reading(own, repaired, seq, degrees=True, margin=MARGIN_DEG,
                              threshold=THRESHOLD_DEG, bar=BAR_DEG)
    # every rotation kept
    error = rotation_error(matrix_from_euler(result, seq, degrees=True),
                           matrix_from_euler(own, seq, degrees=True))
    assert np.rad2deg(error).max() < 1e-9
    free = free_steps(own, seq)
    # every step that is not free is the repair's own step (its length to rounding)
    taken = np.abs(np.diff(result, axis=0)).sum(axis=1)
    before = np.abs(np.diff(repaired, axis=0)).sum(axis=1)
    np.testing.assert_allclose(taken[~free], before[~free], atol=1e-9)
    # at a free step, nothing shows that the repair's step did not show
    allowed = np.maximum(BAR_DEG, step_wobble(repaired, seq))
    assert (step_wobble(result, seq)[free] <= allowed[free] + 1e-6).all()
    # ...no angle steps by more than half a turn (a sawtooth) unless the repair's did, and
    # no step is longer than both the file's (the short way) and the repair's by over 180
    steps, repaired_steps = np.abs(np.diff(result, axis=0)), np.abs(np.diff(repaired, axis=0))
    assert (steps.max(axis=1)[free] <= np.maximum(180.0, repaired_steps.max(axis=1))[free]
            + 1e-9).all()
    file_steps = (np.diff(own, axis=0) + 180.0) % 360.0 - 180.0
    longest = np.maximum(np.abs(file_steps).sum(axis=1), repaired_steps.sum(axis=1)) + 180.0
    assert (steps.sum(axis=1)[free] <= longest[free] + 1e-6).all()
    # never farther from the file than the repair, in branches and turns
    rel_result, rel_repaired = relation(result, own, seq), relation(repaired, own, seq)
    if None not in rel_result and None not in rel_repaired:
        assert turn_cost(rel_result, seq) <= turn_cost(rel_repaired, seq) + 1e-9


@settings(max_examples=60, deadline=None)
@given(seq=st.sampled_from(SEQS), seed=st.integers(0, 2**32 - 1))
def test_where_the_file_reading_is_admissible_it_comes_back_bit_for_bit(seq, seed):
    # The file's reading is one the pass can reach when the repair's relation to it changes
    # only at free steps, and it shows nothing there beyond what the repair's steps show.
    own = near_lock_take(seq, seed, frames=30)
    repaired = unroll(own, seq, degrees=True, jump_threshold=THRESHOLD_DEG)
    result = keep_own_reading(own, repaired, seq, degrees=True, margin=MARGIN_DEG,
                              threshold=THRESHOLD_DEG, bar=BAR_DEG)
    if reachable_and_admissible(own, repaired, seq):
        np.testing.assert_array_equal(result, own)


def reachable_and_admissible(own, repaired, seq) -> bool:
    """Whether the file's reading is one the pass may return (see the test above)."""
    rel = relation(repaired, own, seq)
    if None in rel:
        return False
    free = free_steps(own, seq)
    allowed = np.maximum(BAR_DEG, step_wobble(repaired, seq))
    for t in range(len(own) - 1):
        same = rel[t][0] == rel[t + 1][0] and (rel[t][1] == rel[t + 1][1]).all()
        if not (same or free[t]):
            return False
    own_steps = np.abs(np.diff(own, axis=0))
    short = np.maximum(180.0, np.abs(np.diff(repaired, axis=0)).max(axis=1))
    return bool((step_wobble(own, seq)[free] <= allowed[free]).all()
                and (own_steps.max(axis=1)[free] <= short[free]).all())


def test_the_generated_takes_exercise_the_pass():
    # Without takes where the plain repair leaves the file's branch, and some where the file's
    # reading can come back, the tests above prove little: count them.
    crossed = nearer = exact = 0
    for seed in range(40):
        own = near_lock_take("ZYX", seed, frames=30)
        repaired = unroll(own, "ZYX", degrees=True, jump_threshold=THRESHOLD_DEG)
        rel = relation(repaired, own, "ZYX")
        if None in rel or not any(r[0] == 1 for r in rel):
            continue
        crossed += 1
        result = keep_own_reading(own, repaired, "ZYX", degrees=True, margin=MARGIN_DEG,
                                  threshold=THRESHOLD_DEG, bar=BAR_DEG)
        nearer += turn_cost(relation(result, own, "ZYX"), "ZYX") < turn_cost(rel, "ZYX")
        if reachable_and_admissible(own, repaired, "ZYX"):
            assert np.array_equal(result, own)
            exact += 1
    assert crossed >= 10 and nearer >= crossed // 2 and exact >= 3, (crossed, nearer, exact)


# Frames 325-330 of CC_Base_Hip in cmu_iclone_002_05.bvh (ZYX, degrees): near lock the outer
# angles swing together by about 100 degrees between 327 and 328 while the middle stays at
# 88 degrees. The shortest step crosses lock onto the other branch (and stays there for the
# rest of the take); the file's swing shows nothing between keys (wobble 0.6 degrees).
HIP = np.array([
    [-10.230589, 83.477417, -15.320146],
    [-21.366049, 85.710655, -25.816872],
    [-33.283123, 88.135117, -37.165745],
    [-134.931015, 88.577286, -137.847733],
    [-166.721664, 86.478569, -168.69931],
    [-163.733704, 84.210869, -165.09317],
])


def test_a_near_lock_swing_of_a_real_hip_keeps_the_file_reading():
    plain = unroll(HIP, "ZYX", degrees=True)
    assert plain[3, 1] > 90  # the shortest step crosses lock: the other branch
    assert wobble(HIP, "ZYX", degrees=True).max() < 1.0
    result = keep_own_reading(HIP, plain, "ZYX", degrees=True, margin=MARGIN_DEG,
                              threshold=THRESHOLD_DEG, bar=BAR_DEG)
    np.testing.assert_array_equal(result, HIP)


def test_radians_give_the_same_decisions():
    own = near_lock_take("XZY", 7)
    repaired = unroll(own, "XZY", degrees=True, jump_threshold=THRESHOLD_DEG)
    in_degrees = keep_own_reading(own, repaired, "XZY", degrees=True, margin=MARGIN_DEG,
                                  threshold=THRESHOLD_DEG, bar=BAR_DEG)
    in_radians = keep_own_reading(np.deg2rad(own), np.deg2rad(repaired), "XZY", degrees=False,
                                  margin=np.deg2rad(MARGIN_DEG),
                                  threshold=np.deg2rad(THRESHOLD_DEG), bar=np.deg2rad(BAR_DEG))
    np.testing.assert_allclose(np.rad2deg(in_radians), in_degrees, atol=1e-9)


@pytest.mark.parametrize("frames", [0, 1, 2])
def test_short_takes_are_returned_as_repaired(frames):
    own = HIP[:frames]
    np.testing.assert_array_equal(
        keep_own_reading(own, own + 360.0, "ZYX", degrees=True, margin=10.0, threshold=30.0,
                         bar=5.0), own + 360.0)


def test_a_take_at_the_angle_bound_stays_within_it():
    # Near +-1e8 (the largest angle any function takes or returns) the other branch of the
    # file's reading would step past the bound: the repair's reading is kept.
    own = HIP + [1e8 - 200.0, 0.0, 1e8 - 200.0]
    repaired = unroll(own, "ZYX", degrees=True)
    result = keep_own_reading(own, repaired, "ZYX", degrees=True, margin=MARGIN_DEG,
                              threshold=THRESHOLD_DEG, bar=BAR_DEG)
    assert np.abs(result).max() <= 1e8
    error = rotation_error(matrix_from_euler(result, "ZYX", degrees=True),
                           matrix_from_euler(own, "ZYX", degrees=True))
    assert np.rad2deg(error).max() < 1e-6  # doubles near 1e8 hold about 1e-8 degrees
