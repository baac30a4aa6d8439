"""EulerFilter: frame by frame it is unroll's rule; bad samples leave it as it was.

The filter is ``unroll(causal=True)`` bit for bit for every option (tests/test_causal.py,
and below wherever plain ``unroll`` is compared). Equality with plain ``unroll`` on whole
curves is tested wherever it has nothing to look ahead at:
curves with no frame within ``lock_tol`` of gimbal lock (random smooth motions, curves passing
1e-8 .. 1e-4 rad from lock, curves full of exact ties, real jumps), in both units, and curves
whose locked frames are single frames after an output. Where ``unroll`` looks ahead (runs of
locked frames, a locked frame 0 without reference) the test checks that the frames before the
run agree and that every output encodes its rotation and is an L1-closest triplet to the
previous output. With ``bounds`` each update is a ``closest_euler(..., bounds=)`` step.
"""

from __future__ import annotations

import importlib.util
import pickle
from pathlib import Path

import numpy as np
import pytest
from conftest import SEQS, TAIT_BRYAN_SEQS
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import (
    TWO_PI,
    brute_force,
    l1,
    limits,
    lock_distance,
    lock_values,
    matrix_from_euler,
    matrix_from_quat,
    rotation_error,
    second_branch,
)

import eulerfilter as ef
from eulerfilter.bvh import read_bvh

CURVE_EXAMPLES = 8


def smooth_quats(seed: int, count: int, step: float) -> np.ndarray:
    """A random walk of the rotation vector, with random quaternion signs."""
    rng = np.random.default_rng(seed)
    rotvec = np.cumsum(rng.normal(0.0, step, (count, 3)), axis=0)
    quat = Rotation.from_rotvec(rotvec).as_quat()
    return quat * rng.choice([-1.0, 1.0], (count, 1))


def first_jump(angles, seq: str, degrees: bool, threshold: float) -> int:
    """The first frame whose rotation moves by more than ``threshold`` (len if none)."""
    m = matrix_from_euler(np.asarray(angles), seq, degrees)
    moved = rotation_error(m[1:], m[:-1])
    limit = np.deg2rad(threshold) if degrees else threshold
    over = np.flatnonzero(moved > limit)
    return int(over[0]) + 1 if over.size else len(angles)


def run_filter(f: ef.EulerFilter, frames, method: str = "update") -> np.ndarray:
    return np.array([getattr(f, method)(frame) for frame in frames])


def lock_gap(angles, seq, degrees=False) -> float:
    """Smallest distance (radians) of a middle angle to gimbal lock."""
    period = 360.0 if degrees else TWO_PI
    dist, _ = lock_distance(np.asarray(angles)[..., 1], seq, period)
    return float(dist.min() * (TWO_PI / period))


def assert_close_angles(got, expected, degrees):
    atol = 1e-10 if degrees else 1e-12
    np.testing.assert_allclose(got, expected, rtol=0, atol=atol * (1 + np.abs(expected).max()))


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=CURVE_EXAMPLES, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), step=st.sampled_from([0.02, 0.2, 0.6]),
       with_reference=st.booleans())
def test_matches_unroll_on_smooth_curves(seq, degrees, seed, step, with_reference):
    quat = smooth_quats(seed, 120, step)
    canonical = ef.quat_to_euler(quat, seq, degrees=degrees)
    assert lock_gap(canonical, seq, degrees) > 1e-7  # no locked frame (1e-9) in these
    period = 360.0 if degrees else TWO_PI
    reference = canonical[0] + np.array([1, -2, 3]) * period if with_reference else None
    expected = ef.unroll(canonical, seq, degrees=degrees, reference=reference)
    got = run_filter(ef.EulerFilter(seq, degrees=degrees, reference=reference), quat)
    assert_close_angles(got, expected, degrees)


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", SEQS)
@settings(max_examples=CURVE_EXAMPLES, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), gap=st.sampled_from([1e-8, 1e-6, 1e-4]))
def test_matches_unroll_near_lock(seq, degrees, seed, gap):
    # The middle angle sweeps towards a lock value and back, passing within ``gap`` of it,
    # while the outer angles move fast: near lock their steps are large and branches flip.
    rng = np.random.default_rng(seed)
    count = 81  # odd: the middle frame is the closest to lock
    lock = lock_values(seq)[rng.integers(0, 2)]
    side = rng.choice([-1.0, 1.0])
    middle = lock + side * (gap + 0.3 * np.abs(np.linspace(-1, 1, count)) ** 2)
    angles = np.column_stack([np.cumsum(rng.normal(0, 0.4, count)), middle,
                              np.cumsum(rng.normal(0, 0.4, count))])
    quat = Rotation.from_euler(seq, angles).as_quat()
    canonical = ef.quat_to_euler(quat, seq, degrees=degrees)
    assert 0.5 * gap < lock_gap(canonical, seq, degrees) < 2 * gap
    got = run_filter(ef.EulerFilter(seq, degrees=degrees), quat)
    assert_close_angles(got, ef.unroll(canonical, seq, degrees=degrees), degrees)


def tie_count(curve, seq):
    """Frames whose two branches are exactly equally near the previous output."""
    prev, x = curve[:-1], curve[1:]
    first = l1(x + 360.0 * np.round((prev - x) / 360.0), prev)
    second = second_branch(x, seq, 360.0)
    second = l1(second + 360.0 * np.round((prev - second) / 360.0), prev)
    return int(np.count_nonzero(first == second))


def tie_curves(seq, seed, shape):
    """Multiples of 45 degrees (exact arithmetic: many half-turn and branch ties), off lock."""
    rng = np.random.default_rng(seed)
    angles = rng.integers(-8, 9, shape + (3,)) * 45.0
    low, high = lock_values(seq, 360.0)
    at_lock = np.isin(np.mod(angles[..., 1], 360.0), np.mod([low, high], 360.0))
    angles[..., 1] = np.where(at_lock, 45.0, angles[..., 1])
    return angles


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("seed", range(4))
def test_matches_unroll_with_exact_ties(seq, seed):
    angles = tie_curves(seq, seed, (200,))
    expected = ef.unroll(angles, seq, degrees=True)
    assert tie_count(expected, seq) > 0
    got = run_filter(ef.EulerFilter(seq, degrees=True), angles, "update_euler")
    np.testing.assert_array_equal(got, expected)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
def test_jump_threshold_matches_unroll_with_exact_ties(seq):
    # Steps of many multiples of 45 degrees are real jumps above 60; nearness ties and the
    # jump rule's own comparison (nearer by more than the jump) meet in exact arithmetic.
    angles = tie_curves(seq, 3, (150,))
    expected = ef.unroll(angles, seq, degrees=True, jump_threshold=60.0)
    got = run_filter(ef.EulerFilter(seq, degrees=True, jump_threshold=60.0), angles,
                     "update_euler")
    # unroll tells glitches, cuts and fast motion apart by the motion around each jump (issue
    # 16); the filter sees one frame and keeps the per-frame rule: the two agree up to the
    # first real jump (docs/per-frame.md).
    first = first_jump(angles, seq, True, 60.0)
    np.testing.assert_array_equal(got[:first], expected[:first])
    assert not np.array_equal(expected, ef.unroll(angles, seq, degrees=True))  # jumps matter
    # The filter's own rule, all the way: unroll without look-ahead.
    np.testing.assert_array_equal(
        got, ef.unroll(angles, seq, degrees=True, jump_threshold=60.0, causal=True))


@pytest.mark.parametrize("seq", ["xyz", "ZYZ", "yxy"])
def test_bones_match_unroll_with_exact_ties(seq):
    angles = tie_curves(seq, 9, (150, 6))
    expected = ef.unroll(angles, seq, degrees=True)
    got = run_filter(ef.EulerFilter(seq, degrees=True), angles, "update_euler")
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("offset", [0.0, 1e-15, -1e-12, 5e-10], ids=str)
def test_locked_frames_closest_to_previous_output(seq, offset):
    # A third of the frames exactly at (or within lock_tol of) gimbal lock.
    rng = np.random.default_rng(abs(hash((seq, offset))) % 2**32)
    count = 90
    angles = np.cumsum(rng.normal(0, 0.3, (count, 3)), axis=0)
    locked = rng.random(count) < 0.35
    locks = np.array(lock_values(seq))[rng.integers(0, 2, count)]
    angles[locked, 1] = locks[locked] + offset
    quat = Rotation.from_euler(seq, angles).as_quat()
    got = run_filter(ef.EulerFilter(seq), quat)

    err = rotation_error(matrix_from_euler(got, seq), matrix_from_quat(quat))
    assert err.max() <= np.pi * 1e-9 * 1.01 + 1e-12
    discrete, _, continuum, lock_dist = brute_force(got[1:], got[:-1], seq)
    at_lock = lock_dist < 1e-9
    best = np.where(at_lock, np.minimum(discrete, continuum), discrete)
    slack = 1e-12 * (1 + np.abs(got).max()) + np.where(at_lock, 2 * lock_dist, 0.0)
    assert np.all(l1(got[1:], got[:-1]) <= best + slack)


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", TAIT_BRYAN_SEQS)
def test_constant_spin_about_x_grows_linearly(seq, degrees):
    rate = 0.7  # rad per step: 60 steps are about 6.7 turns
    t = np.arange(60)
    quat = Rotation.from_rotvec(np.outer(rate * t, [1.0, 0.0, 0.0])).as_quat()
    got = run_filter(ef.EulerFilter(seq, degrees=degrees), quat)
    x = seq.lower().index("x")
    expected = np.rad2deg(rate * t) if degrees else rate * t
    np.testing.assert_allclose(got[:, x], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.delete(got, x, axis=1), 0.0, atol=1e-12)


@pytest.mark.parametrize("seq", ["xyz", "ZXY", "zxz", "YXY"])
def test_each_step_is_closest_euler_from_the_previous_output(seq):
    quat = smooth_quats(7, 60, 0.5)
    f = ef.EulerFilter(seq, degrees=True)
    prev = f.update(quat[0])
    for q in quat[1:]:
        out = f.update(q)
        assert np.array_equal(out, ef.quat_to_euler(q, seq, degrees=True, reference=prev))
        m = Rotation.from_quat(q).as_matrix()
        g = ef.EulerFilter(seq, degrees=True, reference=prev)
        assert np.array_equal(g.update_matrix(m),
                              ef.matrix_to_euler(m, seq, degrees=True, reference=prev))
        prev = out


@pytest.mark.parametrize("seq", ["xyz", "ZYZ"])
@pytest.mark.parametrize("jump_threshold", [None, 40.0])
def test_bones_filter_like_separate_filters(seq, jump_threshold):
    bones, count = 7, 40
    quat = np.stack([smooth_quats(b, count, 0.6) for b in range(bones)], axis=1)
    reference = np.arange(bones * 3).reshape(bones, 3) * 100.0
    kwargs = dict(degrees=True, reference=reference, jump_threshold=jump_threshold)
    rig = ef.EulerFilter(seq, **kwargs)
    together = run_filter(rig, quat)
    assert together.shape == (count, bones, 3)
    assert np.array_equal(rig.state, together[-1])
    out, state = rig.update(quat[-1]), rig.state
    out += 1.0  # the returned array is the caller's, not the filter's state
    assert np.array_equal(rig.state, state)
    for b in range(bones):
        single = dict(kwargs, reference=reference[b])
        alone = run_filter(ef.EulerFilter(seq, **single), quat[:, b])
        assert np.array_equal(together[:, b], alone)


def test_scalar_first_reads_w_first():
    quat = smooth_quats(3, 30, 0.4)
    last = run_filter(ef.EulerFilter("zyx"), quat)
    first = run_filter(ef.EulerFilter("zyx", scalar_first=True), np.roll(quat, 1, axis=1))
    assert np.array_equal(first, last)


def test_jump_threshold_keeps_own_branch_across_a_real_jump():
    # From [0, 0, 0] the rotation jumps far. Its second branch (-80, 100, -80) is 20 degrees
    # nearer than its own (100, 80, 100): the plain rule flips, the jump rule keeps it.
    frames = np.array([[0.0, 0.0, 0.0], [100.0, 80.0, 100.0]])
    plain = run_filter(ef.EulerFilter("xyz", degrees=True), frames, "update_euler")
    jump = run_filter(ef.EulerFilter("xyz", degrees=True, jump_threshold=30.0), frames,
                      "update_euler")
    assert plain[1].tolist() == [-80.0, 100.0, -80.0]
    assert jump[1].tolist() == [100.0, 80.0, 100.0]
    expected = ef.unroll(frames, "xyz", degrees=True, jump_threshold=30.0)
    np.testing.assert_allclose(jump, expected, atol=1e-12)


def spliced_quats(seed: int, shape: tuple[int, ...]) -> np.ndarray:
    """Smooth motion with random rotations spliced in (marker swaps, T-poses)."""
    rng = np.random.default_rng(seed)
    quat = smooth_quats(seed, int(np.prod(shape)), 0.05).reshape(shape + (4,))
    spliced = rng.random(shape) < 0.1
    quat[spliced] = Rotation.random(int(spliced.sum()), random_state=seed).as_quat()
    return quat


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", ["xyz", "ZXY", "zyz", "XZX"])
@settings(max_examples=CURVE_EXAMPLES, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_jump_threshold_matches_unroll(seq, degrees, seed):
    quat = spliced_quats(seed, (100,))
    canonical = ef.quat_to_euler(quat, seq, degrees=degrees)
    assert lock_gap(canonical, seq, degrees) > 1e-7
    threshold = 30.0 if degrees else np.deg2rad(30.0)
    expected = ef.unroll(canonical, seq, degrees=degrees, jump_threshold=threshold)
    got = run_filter(ef.EulerFilter(seq, degrees=degrees, jump_threshold=threshold), quat)
    first = first_jump(canonical, seq, degrees, threshold)  # as in the test above
    assert_close_angles(got[:first], expected[:first], degrees)
    np.testing.assert_array_equal(got, ef.unroll(canonical, seq, degrees=degrees,
                                                 jump_threshold=threshold, causal=True))


@pytest.mark.parametrize("seq", ["ZYX", "yzy"])
def test_bones_jump_threshold_matches_unroll(seq):
    # Spliced frames along time for one bone at a time: each bone its own jumps. The time
    # axis is 0 (the splices were drawn over a (frames, bones) grid).
    quat = spliced_quats(17, (80, 5))
    canonical = ef.quat_to_euler(quat, seq, degrees=True)
    assert lock_gap(canonical, seq, True) > 1e-7
    expected = ef.unroll(canonical, seq, degrees=True, jump_threshold=30.0)
    got = run_filter(ef.EulerFilter(seq, degrees=True, jump_threshold=30.0), quat)
    for bone in range(canonical.shape[1]):  # each bone agrees up to its own first jump
        first = first_jump(canonical[:, bone], seq, True, 30.0)
        assert_close_angles(got[:first, bone], expected[:first, bone], True)
    np.testing.assert_array_equal(
        got, ef.unroll(canonical, seq, degrees=True, jump_threshold=30.0, causal=True))


BAD_SAMPLES = [
    ("update", [np.nan, 0.0, 0.0, 1.0], "quat"),
    ("update", [0.0, 0.0, 0.0, 0.0], "quat"),
    ("update", [0.0, 0.0, 1.0], "quat"),
    ("update", "wxyz", "quat"),
    ("update_matrix", 2.0 * np.eye(3), "matrix"),
    ("update_matrix", np.diag([1.0, 1.0, -1.0]), "matrix"),
    ("update_matrix", np.eye(3)[:2], "matrix"),
    ("update_matrix", [[1, 0, 0], [0, np.nan, 0], [0, 0, 1]], "matrix"),
    ("update_euler", [0.0, np.inf, 0.0], "euler"),
    ("update_euler", [2e8, 0.0, 0.0], "euler"),
    ("update_euler", [[0.0, 0.0, 0.0]], "shape"),
    ("update", np.array([[0.0, 0.0, 0.0, 1.0]]), "shape"),
]


def expected_error(kind, sample, seq):
    """The error the array functions raise for the same sample, or the filter's shape rule."""
    if kind == "shape":
        name, tail = ("quat", "(4,)") if np.shape(sample)[-1] == 4 else ("angles", "(3,)")
        return ValueError, (
            f"{name}: expected shape {tail}, the shape of the first update (the filter keeps one "
            f"state per item; reset() to change it), got shape (1, {tail[1]})")
    with pytest.raises((ValueError, TypeError)) as info:
        if kind == "quat":
            ef.quat_to_euler(sample, seq)
        elif kind == "matrix":
            ef.matrix_to_euler(sample, seq)
        else:
            ef.closest_euler(sample, seq, reference=[0.0, 0.0, 0.0])
    return info.type, str(info.value)


@pytest.mark.parametrize(("method", "sample", "kind"), BAD_SAMPLES,
                         ids=[f"{m}-{i}" for i, (m, _, _) in enumerate(BAD_SAMPLES)])
def test_a_bad_sample_leaves_the_stream_as_it_was(method, sample, kind):
    quat = smooth_quats(11, 20, 0.5)
    stream, twin = ef.EulerFilter("ZXY"), ef.EulerFilter("ZXY")
    run_filter(stream, quat[:10])
    run_filter(twin, quat[:10])
    before = stream.state
    with pytest.raises((ValueError, TypeError)) as info:
        getattr(stream, method)(sample)
    assert (info.type, str(info.value)) == expected_error(kind, sample, "ZXY")
    assert np.array_equal(stream.state, before) and stream.frames == 10
    assert np.array_equal(run_filter(stream, quat[10:]), run_filter(twin, quat[10:]))


def test_a_bad_bone_names_its_index_and_leaves_every_bone():
    quat = np.stack([smooth_quats(b, 5, 0.3) for b in range(3)], axis=1)
    f = ef.EulerFilter("xyz")
    run_filter(f, quat[:3])
    before = f.state
    bad = quat[3].copy()
    bad[1] = 0.0
    with pytest.raises(ValueError, match="got a zero quaternion at index 1$"):
        f.update(bad)
    assert np.array_equal(f.state, before)
    with pytest.raises(ValueError, match=r"expected shape \(3, 4\), the shape of the first"):
        f.update(quat[3, :2])
    with pytest.raises(ValueError, match=r"expected shape \(3, 4\), the shape of the first"):
        f.update(quat[3, 0])
    assert np.array_equal(f.state, before) and f.frames == 3


def test_one_rotation_then_a_batch_is_a_shape_error():
    f = ef.EulerFilter("xyz")
    f.update([0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"quat: expected shape \(4,\), the shape of the first"):
        f.update(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)))


@pytest.mark.parametrize(("jump_threshold", "bounds"),
                         [(None, None), (0.5, None), (None, [[-1.0, 4.0], None, [-3.0, 3.0]])],
                         ids=["plain", "jumps", "bounds"])
@pytest.mark.parametrize("bones", [None, 4])
def test_pickled_filter_continues_the_same_stream(jump_threshold, bounds, bones):
    count = 30
    if bones is None:
        quat = smooth_quats(5, count, 0.5)
    else:
        quat = np.stack([smooth_quats(b, count, 0.5) for b in range(bones)], axis=1)
    f = ef.EulerFilter("YXZ", jump_threshold=jump_threshold, bounds=bounds)
    run_filter(f, quat[:15])
    copy = pickle.loads(pickle.dumps(f))
    assert copy.frames == 15 and np.array_equal(copy.state, f.state)
    assert np.array_equal(run_filter(copy, quat[15:]), run_filter(f, quat[15:]))


def test_reset_starts_a_new_stream():
    s = np.sqrt(0.5)
    f = ef.EulerFilter("xyz", degrees=True, reference=[0.0, 0.0, 720.0])
    assert f.state is None and f.frames == 0
    assert f.update([0.0, 0.0, s, s]).tolist() == [0.0, 0.0, 810.0]
    assert f.update([0.0, 0.0, 1.0, 0.0]).tolist() == [0.0, 0.0, 900.0]
    f.reset()
    assert f.state is None and f.frames == 0
    assert f.update([0.0, 0.0, s, s]).tolist() == [0.0, 0.0, 810.0]  # the constructor's
    f.reset(reference=[0.0, 0.0, -360.0])
    assert f.update([0.0, 0.0, s, s]).tolist() == [0.0, 0.0, -270.0]
    g = ef.EulerFilter("xyz", degrees=True)
    assert g.update([0.0, 0.0, 1.0, 0.0]).tolist() == [0.0, 0.0, 180.0]  # canonical


def test_first_euler_frame_comes_back_as_given():
    f = ef.EulerFilter("zxz")
    assert f.update_euler([7.0, -0.5, 9.0]).tolist() == [7.0, -0.5, 9.0]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(seq="xyy"), ValueError, "seq: consecutive axes must differ"),
        (dict(seq="xyz", degrees="yes"), TypeError, "degrees: expected True or False, got str"),
        (dict(seq="xyz", lock_tol=1.0), ValueError, "lock_tol: expected a value in [0, 1e-3]"),
        (dict(seq="xyz", jump_threshold=-1.0), ValueError,
         "jump_threshold: expected a positive angle or None, got -1.0"),
        (dict(seq="xyz", jump_threshold="30"), TypeError,
         "jump_threshold: expected a number or None, got str"),
        (dict(seq="xyz", reference=[0.0, np.nan, 0.0]), ValueError,
         "reference: expected finite values, got NaN or inf"),
        (dict(seq="xyz", bounds=[(1.0, -1.0), None, None]), ValueError, "bounds: expected"),
        (dict(seq="xyz", bounds=np.zeros((3, 3))), ValueError,
         "bounds: expected shape (3, 2) (per angle [low, high]) or (..., 3, 2), got shape (3, 3)"),
    ],
    ids=["seq", "degrees", "lock_tol", "jump-value", "jump-type", "reference", "bounds-order",
         "bounds-shape"],
)
def test_construction_errors(kwargs, error, message):
    seq = kwargs.pop("seq")
    with pytest.raises(error) as info:
        ef.EulerFilter(seq, **kwargs)
    assert str(info.value).startswith(message)


def test_reference_shape_must_fit_the_first_frame():
    f = ef.EulerFilter("xyz", reference=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="reference: expected a shape that broadcasts"):
        f.update([0.0, 0.0, 0.0, 1.0])
    assert f.state is None
    assert f.update(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))).shape == (2, 3)



# --------------------------------------------------------------------------- lock runs


def curve_with_locked_frames(seq, seed, locked_frames, offset=0.0):
    """A random-walk curve (radians) whose ``locked_frames`` sit at a lock value + offset."""
    rng = np.random.default_rng(seed)
    count = 60
    angles = np.cumsum(rng.normal(0, 0.3, (count, 3)), axis=0)
    locks = np.array(lock_values(seq))[rng.integers(0, 2, count)]
    angles[locked_frames, 1] = locks[locked_frames] + offset
    return angles


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("offset", [0.0, 4e-10], ids=["exact", "within-tol"])
def test_single_locked_frames_match_unroll(seq, offset):
    # A locked frame between off-lock frames is a run of one: unroll looks ahead across it
    # (issue 16: a keyed ramp through a key at lock comes back as it is), the filter cannot
    # and takes closest_euler from its previous output. Off lock the curves agree; at each
    # locked frame both encode the rotation and differ only in the free a - s*c.
    locked = np.arange(3, 60, 7)
    angles = curve_with_locked_frames(seq, 5, locked, offset)
    assert lock_gap(angles[locked], seq) < 1e-9
    got = run_filter(ef.EulerFilter(seq), angles, "update_euler")
    expected = ef.unroll(angles, seq)
    off = np.ones(len(angles), dtype=bool)
    off[locked] = False
    assert_close_angles(got[off], expected[off], False)
    for t in locked:
        assert np.array_equal(got[t], ef.closest_euler(angles[t], seq, reference=got[t - 1]))
    np.testing.assert_array_equal(got, ef.unroll(angles, seq, causal=True))
    err = rotation_error(matrix_from_euler(got, seq), matrix_from_euler(expected, seq))
    assert err.max() <= 2 * np.pi * 1e-9 + 1e-12


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("first", [0, 20], ids=["at-frame-0", "inside"])
def test_locked_run_differs_only_from_the_run_on(seq, first):
    # Four locked frames in a row: unroll looks ahead across them, the filter cannot. Before
    # the run the two agree; from the run on every output is still the closest triplet to
    # the filter's previous output and encodes its rotation.
    run = np.arange(first, first + 4)
    angles = curve_with_locked_frames(seq, 8, run)
    got = run_filter(ef.EulerFilter(seq), angles, "update_euler")
    expected = ef.unroll(angles, seq)
    atol = 1e-12 * (1 + np.abs(expected).max())
    np.testing.assert_allclose(got[:first], expected[:first], rtol=0, atol=atol)
    assert np.array_equal(got[0], angles[0])  # frame 0 without reference: as given
    err = rotation_error(matrix_from_euler(got, seq), matrix_from_euler(angles, seq))
    assert err.max() <= np.pi * 1e-9 * 1.01 + 1e-12
    for t in range(1, len(got)):
        closest = ef.closest_euler(angles[t], seq, reference=got[t - 1])
        assert np.array_equal(got[t], closest)
    np.testing.assert_array_equal(got, ef.unroll(angles, seq, causal=True))


# --------------------------------------------------------------------------- bounds


def closest_loop(frames, seq, bounds, reference, degrees):
    """The filter's rule with bounds, as a loop of the public closest_euler."""
    ref = frames[0] if reference is None else reference
    out = [ef.closest_euler(frames[0], seq, reference=ref, bounds=bounds, degrees=degrees)]
    for frame in frames[1:]:
        out.append(ef.closest_euler(frame, seq, reference=out[-1], bounds=bounds,
                                    degrees=degrees))
    return np.array(out)


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
@pytest.mark.parametrize("seq", ["xyz", "ZXY", "zxz", "YZY"])
@settings(max_examples=CURVE_EXAMPLES, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), data=st.data(), with_reference=st.booleans())
def test_bounds_is_a_loop_of_closest_euler_with_bounds(seq, degrees, seed, data,
                                                       with_reference):
    quat = smooth_quats(seed, 60, 0.3)
    bounds = data.draw(limits(degrees))
    canonical = ef.quat_to_euler(quat, seq, degrees=degrees)
    reference = canonical[0] + 400.0 if with_reference else None
    expected = closest_loop(canonical, seq, bounds, reference, degrees)
    kwargs = dict(degrees=degrees, bounds=bounds, reference=reference)
    got = run_filter(ef.EulerFilter(seq, **kwargs), quat)
    assert np.array_equal(got, expected)
    from_euler = run_filter(ef.EulerFilter(seq, **kwargs), canonical, "update_euler")
    assert np.array_equal(from_euler, expected)
    assert np.array_equal(ef.unroll(canonical, seq, causal=True, **kwargs), expected)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("seed", range(2))
def test_bounds_with_exact_ties_is_a_loop_of_closest_euler(seq, seed):
    # Multiples of 45 degrees against limits on multiples of 45: ties between branches,
    # half-turn ties and values exactly on a limit, for one rotation and for bones.
    angles = tie_curves(seq, seed, (120, 3))
    bounds = np.array([[-135.0, 225.0], [-90.0, 180.0], [-405.0, 45.0]])
    expected = np.stack([closest_loop(angles[:, b], seq, bounds, None, True)
                         for b in range(3)], axis=1)
    alone = run_filter(ef.EulerFilter(seq, degrees=True, bounds=bounds), angles[:, 0],
                       "update_euler")
    assert np.array_equal(alone, expected[:, 0])
    together = run_filter(ef.EulerFilter(seq, degrees=True, bounds=bounds), angles,
                          "update_euler")
    assert np.array_equal(together, expected)


@pytest.mark.slow
@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("bones", [None, 4])
def test_bounds_that_every_rotation_meets_are_never_left(seq, bones):
    # [-180, 180] per angle holds a triplet of every rotation: the outputs stay inside, even
    # for a fast spin that would wind up turns, and still encode the input rotations.
    count = 80
    if bones is None:
        quat = smooth_quats(2, count, 0.7)
    else:
        quat = np.stack([smooth_quats(b, count, 0.7) for b in range(bones)], axis=1)
    bounds = [[-180.0, 180.0]] * 3
    got = run_filter(ef.EulerFilter(seq, degrees=True, bounds=bounds), quat)
    assert np.all(ef.bounds_violation(got, bounds) == 0)
    free = run_filter(ef.EulerFilter(seq, degrees=True), quat)
    assert np.abs(free).max() > 180.0  # without bounds the same stream leaves them
    err = rotation_error(matrix_from_euler(got, seq, degrees=True), matrix_from_quat(quat))
    assert err.max() < 1e-9


def test_bounds_first_frame_is_the_canonical_triplet_moved_inside():
    # Canonical (0, 0, 170) degrees; with c limited to [200, 600] the closest triplet inside
    # is (0, 0, 530); with a reference the one inside nearest to it.
    s, c = np.sin(np.deg2rad(85.0)), np.cos(np.deg2rad(85.0))
    bounds = [None, None, [200.0, 600.0]]
    f = ef.EulerFilter("xyz", degrees=True, bounds=bounds)
    np.testing.assert_allclose(f.update([0.0, 0.0, s, c]), [0.0, 0.0, 530.0], atol=1e-12)
    g = ef.EulerFilter("xyz", degrees=True, bounds=bounds, reference=[0.0, 0.0, 900.0])
    np.testing.assert_allclose(g.update([0.0, 0.0, s, c]), [0.0, 0.0, 530.0], atol=1e-12)
    h = ef.EulerFilter("xyz", degrees=True, bounds=[None, None, [-400.0, 600.0]],
                       reference=[0.0, 0.0, -500.0])
    np.testing.assert_allclose(h.update([0.0, 0.0, s, c]), [0.0, 0.0, -190.0], atol=1e-12)


def test_bounds_no_triplet_meets_least_violation():
    # A middle angle of 50 degrees about y (xyz): the branches have b = 50 and 130; bounds
    # [-10, 10] on b cannot be met, so the output leaves them least (b = 50, by 40).
    half = np.deg2rad(25.0)
    f = ef.EulerFilter("xyz", degrees=True, bounds=[None, [-10.0, 10.0], None])
    out = f.update([0.0, np.sin(half), 0.0, np.cos(half)])
    np.testing.assert_allclose(out, [0.0, 50.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(ef.bounds_violation(out, [None, [-10.0, 10.0], None]),
                               [0.0, 40.0, 0.0], atol=1e-12)


def test_bones_bounds_broadcast_per_bone_and_must_fit():
    quat = np.tile([0.0, 0.0, np.sin(np.deg2rad(85.0)), np.cos(np.deg2rad(85.0))], (2, 1))
    bounds = np.array([[[-np.inf, np.inf]] * 3, [[-np.inf, np.inf]] * 2 + [[200.0, 600.0]]])
    f = ef.EulerFilter("xyz", degrees=True, bounds=bounds)
    np.testing.assert_allclose(f.update(quat), [[0, 0, 170], [0, 0, 530]], atol=1e-12)
    g = ef.EulerFilter("xyz", degrees=True, bounds=bounds)
    with pytest.raises(ValueError, match="bounds"):
        g.update(quat[0])
    assert g.state is None


# --------------------------------------------------------------------------- examples

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_spin_example_x_grows_linearly_and_the_naive_one_wraps():
    spin = load_example("spin")
    times, naive, filtered = spin.simulate(seconds=3.0)
    np.testing.assert_allclose(filtered[:, 0], np.rad2deg(spin.RATE * times), atol=1e-9)
    np.testing.assert_allclose(filtered[:, 1:], 0.0, atol=1e-9)
    assert np.abs(naive[:, 0]).max() <= 180.0
    assert np.abs(np.diff(naive[:, 0])).max() > 300.0  # the sawtooth's drops


def test_spin_example_writes_its_picture_headless(tmp_path, capsys):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    out = tmp_path / "spin.png"
    load_example("spin").main(["--output", str(out), "--seconds", "1"])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out}" in capsys.readouterr().out


def test_live_example_snapshot_headless(tmp_path, capsys):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    out = tmp_path / "live.png"
    load_example("live").main(["--snapshot", str(out)])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out}" in capsys.readouterr().out


def test_live_example_read_outs_naive_jumps_filtered_follows():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    live = load_example("live")
    figure = plt.figure()
    try:
        manipulator = live.Manipulator(figure, live=False)
        live.scripted_drag(manipulator)
    finally:
        plt.close(figure)
    naive = np.array(manipulator.naive_history)
    filtered = np.array(manipulator.filtered_history)
    assert np.abs(np.diff(naive, axis=0)).max() > 150.0  # flips and wraps
    assert np.abs(np.diff(filtered, axis=0)).max() < 30.0  # each drag event moves a little
    err = rotation_error(matrix_from_euler(filtered, "xyz", degrees=True),
                         matrix_from_euler(naive, "xyz", degrees=True))
    assert err.max() < 1e-9  # the same orientations


@pytest.mark.parametrize("bones", [None, 5])
def test_matrices_and_rotations_filter_like_quaternions(bones):
    count = 40
    if bones is None:
        quat = smooth_quats(21, count, 0.5)
    else:
        quat = np.stack([smooth_quats(b, count, 0.5) for b in range(bones)], axis=1)
    from_quat = run_filter(ef.EulerFilter("zxz"), quat)
    from_matrix = run_filter(ef.EulerFilter("zxz"), Rotation.from_quat(
        quat.reshape(-1, 4)).as_matrix().reshape(quat.shape[:-1] + (3, 3)), "update_matrix")
    from_rotation = run_filter(ef.EulerFilter("zxz"), [Rotation.from_quat(q) for q in quat])
    np.testing.assert_allclose(from_matrix, from_quat, rtol=0, atol=1e-12)
    np.testing.assert_allclose(from_rotation, from_quat, rtol=0, atol=1e-12)


@pytest.mark.parametrize("degrees", [False, True], ids=["rad", "deg"])
def test_bounds_that_never_bind_keep_the_jump_rule(degrees, real_bvh):
    # Issue 16, class 7: with bounds and jump_threshold together the filter dropped the jump
    # rule; on this take (a T-pose spliced onto frame 0) 149 of 150 frames of LeftForeArm
    # went to the other branch. Limits that never bind must change nothing.
    motion = read_bvh(real_bvh.path("cmu_cgspeed_01_01.bvh"))
    joint = motion.joint("LeftForeArm")
    angles = motion.values[:, list(joint.rotation_columns)]
    if not degrees:
        angles = np.deg2rad(angles)
    threshold = 30.0 if degrees else np.deg2rad(30.0)
    wide = [[-1e6, 1e6]] * 3
    plain = run_filter(ef.EulerFilter(joint.seq, degrees=degrees, jump_threshold=threshold),
                       angles, "update_euler")
    bounded = run_filter(ef.EulerFilter(joint.seq, degrees=degrees, jump_threshold=threshold,
                                        bounds=wide), angles, "update_euler")
    np.testing.assert_array_equal(bounded, plain)
    expected = ef.unroll(angles, joint.seq, degrees=degrees, jump_threshold=threshold,
                         bounds=wide)
    assert_close_angles(bounded, expected, degrees)
    # The same for a batch of bones (the array path).
    several = np.stack([angles, angles], axis=1)
    batch = run_filter(ef.EulerFilter(joint.seq, degrees=degrees, jump_threshold=threshold,
                                      bounds=wide), several, "update_euler")
    np.testing.assert_array_equal(batch[:, 0], plain)
