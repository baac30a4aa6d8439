"""Tests of unroll, unwrap_angles and unflip_quat (the curve functions).

The oracle is the independent brute force of tests/strategies.py: for each frame, every
candidate triplet (both branches times whole-turn shifts in [-4, 4]^3 around the reference,
plus the lock continuum) is scored, and unroll's step must be the smallest one.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from scipy.spatial.transform import Rotation
from strategies import best_distance, is_proper, lock_distance, lock_values

from eulerfilter import (
    closest_euler,
    euler_to_matrix,
    euler_to_quat,
    quat_to_euler,
    unflip_quat,
    unroll,
    unwrap_angles,
)
from eulerfilter._seq import ALL_SEQUENCES
from eulerfilter._unroll.fast import block_frames

# The classes of unroll's own rules run on the NumPy and on the compiled kernel path. The jump
# rule's tests do not: real jumps go through the same (NumPy) code on both paths.
both = pytest.mark.usefixtures("both_paths")

LOCK_TOL = 1e-9


def brute_force_best(angles: np.ndarray, reference: np.ndarray, seq: str) -> np.ndarray:
    """The oracle of tests/strategies.py, in radians, shaped like the batch of ``angles``."""
    shape = np.broadcast_shapes(np.shape(angles), np.shape(reference))[:-1]
    return best_distance(angles, reference, seq, lock_tol=LOCK_TOL).reshape(shape)


def rotation_error(angles: np.ndarray, quat: np.ndarray, seq: str) -> np.ndarray:
    """Angle (radians) between the rotation of ``angles`` and the quaternions ``quat``."""
    q = euler_to_quat(angles, seq)
    p = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    # Chord between unit quaternions (closer sign): |q - p| = 2 sin(angle / 4); accurate near 0,
    # unlike arccos of the dot product.
    chord = np.minimum(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))
    return 4 * np.arcsin(np.clip(chord / 2, 0.0, 1.0))


def assert_steps_minimal(out: np.ndarray, raw: np.ndarray, seq: str, slack: float = 3e-9):
    """Every step into a frame off lock is the smallest possible given the previous output.

    Steps into locked frames may be longer: there unroll looks ahead (see TestThroughLock).
    """
    steps = np.abs(np.diff(out, axis=0)).sum(axis=-1)
    best = brute_force_best(raw[1:], out[:-1], seq)
    off_lock = lock_distance(raw[1:, ..., 1], seq)[0] > LOCK_TOL
    excess = np.where(off_lock, steps - best, 0.0)
    assert np.all(excess <= slack), float(np.max(excess))


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def axis_spin(seq: str, position: int, step_deg: float, frames: int) -> np.ndarray:
    """Triplets of a constant spin about the axis of letter ``position`` of ``seq``."""
    angles = np.zeros((frames, 3))
    angles[:, position] = step_deg * np.arange(frames)
    return angles


@both
class TestConstantSpin:
    @pytest.mark.parametrize("seq", ALL_SEQUENCES)
    @pytest.mark.parametrize("position", [0, 1, 2])
    @pytest.mark.parametrize("degrees", [True, False])
    def test_spin_gives_linear_ramp(self, seq, position, degrees):
        frames, step = 200, 7.0  # 1393 degrees: almost four turns, with exact locks sampled
        truth = axis_spin(seq, position, step, frames)
        quat = euler_to_quat(truth, seq, degrees=True)
        unit = 1.0 if degrees else np.pi / 180
        naive = quat_to_euler(quat, seq, degrees=degrees)
        out = unroll(naive, seq, degrees=degrees)
        if is_proper(seq) and position != 1:
            # First and last axis are the same axis and b = 0 is a lock: only a + c is fixed,
            # and the spin shows up as a ramp of the first angle (the third stays put).
            np.testing.assert_allclose(out[:, 0] + out[:, 2], truth[:, position] * unit,
                                       atol=1e-9 * unit * 360)
            np.testing.assert_allclose(out[:, 2], 0.0, atol=1e-9)
            np.testing.assert_allclose(out[:, 1], 0.0, atol=1e-9)
        else:
            np.testing.assert_allclose(out, truth * unit, atol=1e-9 * unit * 360)
        # The naive curve really had sawtooths or flips for the test to mean something.
        assert np.abs(np.diff(naive, axis=0)).max() > 90 * unit


@both
class TestSmoothMotion:
    @settings(max_examples=40, deadline=None)
    @given(
        seq=st.sampled_from(ALL_SEQUENCES),
        seed=st.integers(0, 2**32 - 1),
        speed=st.floats(0.01, 0.6),
        near_lock=st.booleans(),
    )
    def test_steps_minimal_and_rotation_kept(self, seq, seed, speed, near_lock):
        rng = np.random.default_rng(seed)
        frames = 120
        angles = np.cumsum(rng.normal(0, speed, (frames, 3)), axis=0)
        if near_lock:
            # A middle angle that sweeps through lock, with some frames exactly on it.
            lock = lock_values(seq)[seed % 2]
            angles[:, 1] = lock + np.linspace(-0.5, 0.5, frames) * speed
            angles[rng.choice(frames, 10, replace=False), 1] = lock
        quat = euler_to_quat(angles, seq)
        naive = quat_to_euler(quat, seq)
        out = unroll(naive, seq)
        if lock_distance(naive[0, 1], seq)[0] > LOCK_TOL:  # a locked frame 0 may look ahead
            assert np.array_equal(out[0], naive[0])
        assert rotation_error(out, quat, seq).max() <= np.pi * LOCK_TOL + 1e-12
        assert_steps_minimal(out, naive, seq)

    @settings(max_examples=30, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQUENCES), seed=st.integers(0, 2**32 - 1))
    def test_matches_per_frame_closest_off_lock(self, seq, seed):
        rng = np.random.default_rng(seed)
        quat = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.2, (150, 3)), axis=0)).as_quat()
        naive = quat_to_euler(quat, seq)
        expected = naive.copy()
        for frame in range(1, len(expected)):
            expected[frame] = closest_euler(naive[frame], seq, reference=expected[frame - 1])
        np.testing.assert_allclose(unroll(naive, seq), expected, atol=1e-12)

    @pytest.mark.slow
    @settings(max_examples=30, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQUENCES), seed=st.integers(0, 2**32 - 1),
           lock_frames=st.booleans())
    def test_fixed_point_and_idempotent(self, seq, seed, lock_frames):
        rng = np.random.default_rng(seed)
        angles = np.cumsum(rng.normal(0, 0.3, (100, 3)), axis=0)
        if lock_frames:
            angles[rng.choice(100, 25, replace=False), 1] = lock_values(seq)[seed % 2]
            angles[40:60, 1] = lock_values(seq)[seed % 2]
        once = unroll(quat_to_euler(euler_to_quat(angles, seq), seq), seq)
        twice = unroll(once, seq)
        assert np.array_equal(once, twice)


@both
class TestSignedZeros:
    @pytest.mark.parametrize("locked", [False, True])
    def test_negative_zeros_survive(self, locked):
        curve = np.array([[-0.0, 0.1, -0.0], [0.01, 0.2, -0.0], [-0.0, 0.3, 0.01]])
        if locked:
            curve = np.vstack([curve, [[0.2, np.pi / 2, -0.0]]])  # the general path
        out = unroll(curve, "xyz")
        assert np.array_equal(np.signbit(out), np.signbit(curve))
        assert np.array_equal(out, curve)

    def test_negative_zeros_survive_in_degrees_with_turns_elsewhere(self):
        curve = np.array([[-0.0, 10.0, 170.0], [-0.0, 11.0, -175.0]])
        out = unroll(curve, "XYZ", degrees=True)
        assert np.signbit(out[:, 0]).all() and out[1, 2] == 185.0


@both
class TestRepairs:
    @pytest.mark.parametrize("seq", ALL_SEQUENCES)
    def test_added_flips_and_turns_are_undone(self, seq, rng):
        frames = 300
        # A continuous curve that stays away from lock.
        base = np.cumsum(rng.normal(0, 0.05, (frames, 3)), axis=0)
        centre = 1.0 if is_proper(seq) else 0.0
        base[:, 1] = centre + 0.6 * np.sin(np.linspace(0, 6, frames))
        damaged = base.copy()
        flip = rng.random(frames) < 0.2
        flip[0] = False
        a, b, c = damaged[flip].T
        damaged[flip] = np.stack([a + np.pi, (-b if is_proper(seq) else np.pi - b), c + np.pi], -1)
        turns = rng.integers(-3, 4, (frames, 3))
        turns[0] = 0
        damaged += 2 * np.pi * turns
        out = unroll(damaged, seq)
        np.testing.assert_allclose(out, base, atol=1e-12)
        untouched = ~flip & np.all(turns == 0, axis=1)
        assert np.array_equal(out[untouched], base[untouched])

    def test_multi_turn_winding_kept(self):
        degrees = np.linspace(0, 720, 73)
        quat = euler_to_quat(np.stack([np.zeros(73), np.zeros(73), degrees], -1), "xyz",
                             degrees=True)
        out = unroll(quat_to_euler(quat, "xyz", degrees=True), "xyz", degrees=True)
        assert out[-1, 2] == pytest.approx(720.0, abs=1e-9)
        np.testing.assert_allclose(out[:, 2], degrees, atol=1e-9)

    def test_real_jump_stays(self):
        # A genuine 120-degree jump of the rotation between frames 20 and 21.
        angles = np.zeros((40, 3))
        angles[:, 0] = np.linspace(0, 30, 40)
        angles[21:, 2] = 120.0
        out = unroll(angles, "ZYX", degrees=True)
        quat = euler_to_quat(angles, "ZYX", degrees=True)
        assert rotation_error(np.deg2rad(out), quat, "ZYX").max() < 1e-12
        assert np.abs(out[21] - out[20]).sum() > 100
        assert np.array_equal(out, angles)

    def test_reference_moves_frame_zero(self):
        naive = np.array([[10.0, 20.0, 30.0], [11.0, 21.0, 31.0]])
        out = unroll(naive, "XYZ", degrees=True, reference=[370.0, 20.0, 30.0])
        np.testing.assert_allclose(out, naive + [360.0, 0.0, 0.0])

    def test_constant_exact_lock_is_bit_identical(self):
        # Like the eyes in the iClone BVH files: Y exactly -90 in every frame.
        eyes = np.tile([0.0, -90.0, 180.0001], (500, 1))
        assert np.array_equal(unroll(eyes, "ZYX", degrees=True), eyes)

    def test_locked_run_with_moving_outer_angles(self, rng):
        # Locked for 80 frames while a - s*c drifts: canonical output piles it into one angle.
        frames = 80
        outer = np.cumsum(rng.normal(0, 0.1, frames))
        angles = np.stack([outer, np.full(frames, np.pi / 2), 0.3 * outer], -1)
        quat = euler_to_quat(angles, "XYZ")
        naive = quat_to_euler(quat, "XYZ")
        out = unroll(naive, "XYZ")
        assert rotation_error(out, quat, "XYZ").max() < 1e-12
        assert_steps_minimal(out, naive, "XYZ")


@both
class TestShapes:
    def test_time_axis_anywhere(self, rng):
        curves = rng.normal(0, 3, (4, 50, 5, 3))
        out = unroll(curves, "zxz", axis=1)
        for i, j in itertools.product(range(4), range(5)):
            np.testing.assert_array_equal(out[i, :, j], unroll(curves[i, :, j], "zxz"))

    def test_negative_axis(self, rng):
        curves = rng.normal(0, 3, (30, 2, 3))
        np.testing.assert_array_equal(unroll(curves, "xyz", axis=-3), unroll(curves, "xyz"))

    @pytest.mark.parametrize("axis", [1, -1])
    def test_component_axis_rejected(self, axis):
        with pytest.raises(ValueError, match=rf"axis: expected a time axis other than the last.*got {axis}$"):
            unroll(np.zeros((5, 3)), "xyz", axis=axis)

    def test_reference_may_not_widen_a_frame(self):
        with pytest.raises(ValueError, match=r"reference: expected a shape that broadcasts to one frame, \(2, 3\), got shape \(5, 2, 3\)"):
            unroll(np.zeros((5, 2, 3)), "xyz", reference=np.zeros((5, 2, 3)))

    def test_single_triplet_rejected(self):
        with pytest.raises(ValueError, match=r"angles: expected a time axis"):
            unroll([1.0, 2.0, 3.0], "xyz")

    @pytest.mark.parametrize("shape", [(0, 3), (0, 4, 3), (5, 0, 3)])
    def test_empty(self, shape):
        assert unroll(np.zeros(shape), "xyz").shape == shape

    def test_single_frame(self):
        np.testing.assert_array_equal(unroll([[1.0, 2.0, 3.0]], "xyz"), [[1.0, 2.0, 3.0]])

    def test_float32_input(self, rng):
        curve = rng.normal(0, 3, (40, 3)).astype(np.float32)
        out = unroll(curve, "xyz")
        assert out.dtype == np.float64
        np.testing.assert_allclose(out, unroll(curve.astype(np.float64), "xyz"))

    def test_nan_names_index(self):
        curve = np.zeros((6, 3))
        curve[4, 1] = np.nan
        with pytest.raises(ValueError, match=r"angles: expected finite values.*index 4"):
            unroll(curve, "xyz")

    def test_reference_shape_checked(self):
        with pytest.raises(ValueError, match=r"reference: expected a shape that broadcasts"):
            unroll(np.zeros((5, 2, 3)), "xyz", reference=np.zeros((3, 3)))

    def test_reference_broadcasts_per_curve(self):
        curves = np.zeros((3, 2, 3))
        out = unroll(curves, "xyz", reference=[[0, 0, 2 * np.pi], [0, 0, 0]])
        np.testing.assert_allclose(out[:, 0, 2], 2 * np.pi)
        np.testing.assert_allclose(out[:, 1, 2], 0.0)

    def test_bad_seq(self):
        with pytest.raises(ValueError, match=r"seq: .*mixed case"):
            unroll(np.zeros((2, 3)), "xYz")


class TestUnwrapAngles:
    @settings(max_examples=50, deadline=None)
    @given(seed=st.integers(0, 2**32 - 1), degrees=st.booleans())
    def test_recovers_continuous_curve(self, seed, degrees):
        rng = np.random.default_rng(seed)
        period = 360.0 if degrees else 2 * np.pi
        truth = np.cumsum(rng.uniform(-0.45, 0.45, (200, 2)) * period, axis=0)
        wrapped = (truth + period / 2) % period - period / 2
        out = unwrap_angles(wrapped, degrees=degrees)
        np.testing.assert_allclose(out - out[0] + truth[0], truth, atol=1e-9 * period)
        assert np.all(np.abs(np.diff(out, axis=0)) <= period / 2 + 1e-9)

    def test_continuous_is_bit_identical(self):
        values = np.array([-0.0, 10.0, 20.0, 30.0])
        out = unwrap_angles(values, degrees=True)
        assert np.array_equal(out, values) and np.signbit(out[0])


class TestUnflipQuat:
    @settings(max_examples=50, deadline=None)
    @given(seed=st.integers(0, 2**32 - 1))
    def test_recovers_signs(self, seed):
        rng = np.random.default_rng(seed)
        truth = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.1, (100, 3)), axis=0)).as_quat()
        truth *= np.sign(truth[0, 3]) if truth[0, 3] else 1.0
        for frame in range(1, 100):  # make the truth itself sign-continuous
            if truth[frame] @ truth[frame - 1] < 0:
                truth[frame] *= -1
        signs = rng.choice([-1.0, 1.0], 100)
        signs[0] = 1.0
        out = unflip_quat(truth * signs[:, None])
        np.testing.assert_array_equal(out, truth)
        assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) >= 0)

    def test_axis_and_batch(self, rng):
        quat = rng.normal(size=(3, 20, 4))
        out = unflip_quat(quat, axis=1)
        assert np.all(np.einsum("bij,bij->bi", out[:, 1:], out[:, :-1]) >= 0)
        assert np.all(np.abs(out) == np.abs(quat))

    def test_single_quaternion_rejected(self):
        with pytest.raises(ValueError, match=r"quat: expected a time axis and a last axis of 4"):
            unflip_quat([0.0, 0.0, 0.0, -1.0])

    def test_zero_quaternion_rejected(self):
        with pytest.raises(ValueError, match=r"quat: .*zero quaternion at index 2"):
            unflip_quat([[0, 0, 0, 1], [0, 0, 0, 1], [0, 0, 0, 0]])

    def test_component_axis_rejected(self):
        with pytest.raises(ValueError, match=r"axis: expected a time axis other than the last"):
            unflip_quat(np.ones((4, 4)), axis=-1)


@both
class TestExactTie:
    def test_tie_goes_to_the_given_branch(self):
        # From (0, 0, 0), (135, 0, 135) and its other branch (-45, 180, -45) are both 270
        # degrees away: the tie keeps the given branch, and later frames follow it.
        naive = np.array([[0.0, 0.0, 0.0], [135.0, 0.0, 135.0], [136.0, 1.0, 136.0]])
        out = unroll(naive, "xyz", degrees=True)
        np.testing.assert_array_equal(out, naive)

    def test_tie_after_second_branch_returns_to_given_branch(self):
        # Frame 1 is a flip (second branch is closer); frame 2 is an exact tie (250 degrees
        # to (135, 20, 155) and to its other branch (-45, 160, -25)), so it takes its own
        # (given) branch, as closest_euler does.
        frame1 = np.array([10.0 + 180.0, 180.0 - 20.0, 30.0 + 180.0])
        reference = np.array([10.0, 20.0, 30.0])
        expected1 = reference.copy()
        tie_frame = expected1 + [125.0, 0.0, 125.0]
        naive = np.array([reference, frame1, tie_frame])
        out = unroll(naive, "xyz", degrees=True)
        np.testing.assert_allclose(out[1], expected1 + [0.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_array_equal(out[2], tie_frame)


class TestJumpThreshold:
    def spliced_pose(self):
        # A T-pose spliced onto frame 0 before a smooth motion (LeftForeArm in the cgspeed
        # CMU file): frame 1's own branch is 302.6 degrees (L1) from the T-pose, its other
        # branch 237.4 - nearer, but by less than the 136-degree jump of the rotation itself.
        motion = np.stack([np.linspace(154.4073, 164.4, 50), np.linspace(-36.8037, -30.0, 50),
                           np.linspace(-111.3575, -101.4, 50)], -1)
        return np.vstack([[[0.0, 0.0, 0.0]], motion])

    def test_without_threshold_the_jump_moves_the_branch(self):
        curve = self.spliced_pose()
        out = unroll(curve, "ZYX", degrees=True)
        assert np.abs(out[1:] - curve[1:]).max() > 90  # greedy: the rest changes branch

    def test_real_jump_keeps_the_given_branch(self):
        curve = self.spliced_pose()
        out = unroll(curve, "ZYX", degrees=True, jump_threshold=30.0)
        np.testing.assert_array_equal(out, curve)

    def test_a_jump_does_not_undo_an_earlier_repair(self):
        # CC_Base_R_Hand, frames 358-359 of cmu_iclone_005_07: the output is on the other
        # branch of its input (repaired earlier); at a 39-degree jump, returning to the
        # input's own branch would be 380 degrees farther, so the frame stays on the other.
        previous_in = np.array([359.624176, -29.310966, 358.782501])
        previous_out = np.array([179.624176, 209.310966, 178.782501])  # its other branch
        jump_in = np.array([355.188751, -68.162163, 366.228333])
        assert np.abs(euler_to_matrix(previous_in, "ZYX", degrees=True)
                      - euler_to_matrix(previous_out, "ZYX", degrees=True)).max() < 1e-12
        curve = np.array([previous_in, jump_in])
        # The reference puts frame 0 on the other branch of its input, as the repair had.
        out = unroll(curve, "ZYX", degrees=True, jump_threshold=30.0, reference=previous_out)
        np.testing.assert_allclose(out[0], previous_out, atol=1e-9)
        np.testing.assert_allclose(out[1], [175.188751, 248.162163, 186.228333], atol=1e-9)

    def test_a_jump_ends_a_repaired_flip_when_no_farther(self):
        # Frame 1 is a flip (repaired onto the other branch of its input); frame 2 is a real
        # jump given on its own branch, which is also the nearer: it comes back unchanged.
        curve = np.array([[0.0, 20.0, 0.0], [181.0, 159.0, 181.0], [60.0, 40.0, 10.0]])
        out = unroll(curve, "ZYX", degrees=True, jump_threshold=30.0)
        np.testing.assert_allclose(out[1], [1.0, 21.0, 1.0], atol=1e-12)
        np.testing.assert_array_equal(out[2], curve[2])

    def test_jump_rule_also_after_a_locked_frame(self):
        # Frame 0 is exactly locked; frame 1 is a 152-degree jump (so frame 0 does not look
        # ahead to it) whose nearest triplet, (-269, 11, 152), is only 52 degrees (L1) nearer
        # than the frame as given: it keeps its own branch and turns, as after any frame.
        curve = np.array([[-115.0, 90.0, 89.0], [91.0, 11.0, 152.0]])
        out = unroll(curve, "xyz", degrees=True, jump_threshold=30.0)
        np.testing.assert_array_equal(out, curve)

    def test_whole_turns_still_follow_across_a_jump(self):
        # A take wound up to 700 degrees, then a cut whose reading is canonical: the cut keeps
        # its branch and takes the whole turns nearest the take (720, not 0).
        held = np.tile([0.0, 0.0, 700.0], (15, 1))
        curve = np.vstack([held, [[90.0, 0.0, 0.0], [91.0, 0.0, 1.0]]])
        out = unroll(curve, "xyz", degrees=True, jump_threshold=30.0)
        np.testing.assert_allclose(out[15:], [[90.0, 0.0, 720.0], [91.0, 0.0, 721.0]])

    def test_a_jump_near_the_start_ends_a_spliced_pose(self):
        # Within the first frames a jump ends a pose spliced at the start: the take after it
        # keeps its reading as given (here frame 0 may be the pose, at 700).
        curve = np.array([[0.0, 0.0, 700.0], [90.0, 0.0, 0.0], [91.0, 0.0, 1.0]])
        out = unroll(curve, "xyz", degrees=True, jump_threshold=30.0)
        np.testing.assert_array_equal(out, curve)

    def test_small_changes_are_not_jumps(self, rng):
        naive = quat_to_euler(Rotation.from_rotvec(
            np.cumsum(rng.normal(0, 0.05, (200, 3)), axis=0)).as_quat(), "XYZ")
        np.testing.assert_array_equal(unroll(naive, "XYZ", jump_threshold=0.5),
                                      unroll(naive, "XYZ"))

    @settings(max_examples=30, deadline=None)
    @given(seq=st.sampled_from([s for s in ALL_SEQUENCES if not is_proper(s)]),
           seed=st.integers(0, 2**32 - 1))
    # Glitches at frames 45, 48, 49 and 51: the jump at 48 came two frames after the return
    # from 45, and opened no watch (only the frame right after a return carried the heading
    # over), so 48..51 were cuts and the tail stayed a turn off the clean take.
    @example(seq="xzy", seed=2936607099)
    def test_glitches_are_repaired_as_if_absent(self, seq, seed):
        # Issue 16: a smooth take with five one-frame glitches (a random rotation added to a
        # frame). Away from the glitch frames the output is the output of the same take
        # without the glitches: the clean frames after a glitch connect to those before it.
        # (Tait-Bryan: the walk starts at the identity, far from their lock. Near lock the
        # reading of a take depends on the exact path through it, glitch or none; there
        # TestGlitchesKeepTheTail checks the tail against a take that is continuous as given.)
        rng = np.random.default_rng(seed)
        rotvec = np.cumsum(rng.normal(0, 0.05, (150, 3)), axis=0)
        clean = quat_to_euler(Rotation.from_rotvec(rotvec).as_quat(), seq)
        # (Glitches from frame 12 on: within the first frames a jump ends a spliced pose.)
        frames = np.sort(rng.choice(np.arange(12, 149), 5, replace=False))
        rotvec[frames] += rng.normal(0, 2.0, (5, 3))
        quat = Rotation.from_rotvec(rotvec).as_quat()
        naive = quat_to_euler(quat, seq)
        # Near lock the take's reading depends on its exact path, glitch or none: keep the
        # walk clear of lock around the glitches.
        around = np.clip(np.add.outer(frames, np.arange(-2, 3)), 0, 149).ravel()
        assume(lock_distance(clean[around, 1], seq)[0].min() > 0.3)
        out = unroll(naive, seq, jump_threshold=0.5)
        assert rotation_error(out, quat, seq).max() < 1e-12
        # Clean frames between two glitches a few frames apart may be read as one glitch
        # (its frames nearest their neighbours): the check is on frames clear of them.
        away = np.ones(150, dtype=bool)
        away[frames] = False
        close = frames[np.flatnonzero(np.diff(frames) <= 4)]
        for start in close:
            away[start:start + 5] = False
        expected = unroll(clean, seq)
        np.testing.assert_allclose(out[away], expected[away], rtol=0, atol=1e-9)

    @pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
    def test_bad_threshold(self, bad):
        with pytest.raises(ValueError, match=r"jump_threshold: expected a positive angle"):
            unroll(np.zeros((3, 3)), "xyz", jump_threshold=bad)

    @pytest.mark.parametrize("bad", [True, "30"])
    def test_threshold_type(self, bad):
        with pytest.raises(TypeError, match=r"jump_threshold: expected a number"):
            unroll(np.zeros((3, 3)), "xyz", jump_threshold=bad)


@both
class TestLongCurves:
    """Curves longer than one processing block, so that carries between blocks count."""

    @pytest.mark.parametrize("seq", ["xyz", "ZXZ", "YXZ"])
    def test_blocks_agree_with_the_general_path(self, seq, rng):
        frames = 2 * block_frames(1) + 123
        quat = Rotation.from_rotvec(np.cumsum(rng.normal(0, 0.2, (frames, 3)), axis=0)).as_quat()
        naive = quat_to_euler(quat, seq)
        fast = unroll(naive, seq, reference=[7.0, 0.3, -7.0])
        # An exactly locked frame appended at the end sends the same frames down the general
        # (unblocked) path; the frames before it must come out the same.
        locked = np.vstack([naive, [[0.2, lock_values(seq)[0], 0.1]]])
        general = unroll(locked, seq, reference=[7.0, 0.3, -7.0])
        np.testing.assert_allclose(fast, general[:-1], rtol=0, atol=1e-9)
        assert_steps_minimal(fast[-2000:], naive[-2000:], seq)
        assert rotation_error(fast, quat, seq).max() < 1e-12


@both
class TestHugeAngles:
    def test_large_winding_is_a_fixed_point(self):
        curve = np.stack([1e6 + np.linspace(0, 1, 50), np.linspace(0.1, 0.2, 50),
                          -1e6 + np.linspace(0, 1, 50)], -1)
        assert np.array_equal(unroll(curve, "XYZ"), curve)

    def test_many_turns_in_one_step_are_removed(self):
        curve = np.array([[0.1, 0.2, 0.3], [0.1 + 2 * np.pi * 1e5, 0.2, 0.3 - 2 * np.pi * 3e4]])
        out = unroll(curve, "xyz")
        np.testing.assert_allclose(out[1], [0.1, 0.2, 0.3], atol=1e-9)


@both
class TestAccuracyOfWholeTurns:
    @pytest.mark.parametrize("big", [1e3, 1e5, 1e6, 1e7, 9e7])
    def test_huge_angles_reduced_exactly(self, big):
        # The rotation of the result must match the input's to 1e-12 rad although the shift
        # is about big / (2 pi) whole turns (an inexact 2 pi would cost ~1e-16 per turn).
        angles = np.array([[big, 0.1, 0.2], [big + 0.01, 0.11, 0.21]])
        out = unroll(angles, "xyz", reference=[0.0, 0.0, 0.0])
        assert np.abs(out[0]).max() < np.pi
        assert rotation_error(out, euler_to_quat(angles, "xyz"), "xyz").max() < 1e-12

    def test_beyond_the_limit_is_an_error(self):
        with pytest.raises(ValueError, match=r"angles: expected angles within \+-1e\+08 .*got 1e\+20 at index 0"):
            unroll([[1e20, 0.1, 0.2], [0.0, 0.0, 0.0]], "xyz")

    def test_unwrap_angles_has_the_same_limit(self):
        with pytest.raises(ValueError, match=r"values: expected angles within \+-1e\+08"):
            unwrap_angles([0.0, 1e300])

    @pytest.mark.parametrize("degrees", [False, True])
    def test_second_branch_of_a_huge_input_near_the_reference(self, degrees):
        # closest_euler: whole turns first, then the other branch, so no digits are lost.
        half = 180.0 if degrees else np.pi
        angles = np.array([0.1, 0.2, 0.3]) * (180 / np.pi if degrees else 1.0)
        angles = angles + (360.0 * 2.5e5 if degrees else 9e7)
        # The rotation of the huge input, computed where it is exact: in degrees 9e7 is a
        # whole number of turns (angles - 9e7 is exact); NumPy reduces sin/cos of radians.
        exact = angles - 9e7 if degrees else angles
        quat = euler_to_quat(exact, "xyz", degrees=degrees)
        near = closest_euler(angles, "xyz", reference=[0.0, 0.0, 0.0], degrees=degrees)
        reference = near + np.array([half, half - 2 * near[1], half]) + 0.01  # other branch
        out = closest_euler(angles, "xyz", reference=reference, degrees=degrees)
        assert np.abs(out - reference).max() < 0.1  # it took the second branch
        scale = np.pi / 180 if degrees else 1.0
        assert rotation_error(out * scale, quat, "xyz") < (1e-11 if degrees else 1e-12)

    def test_degrees_second_branch_of_a_huge_step(self):
        # A step of 9e7 degrees (exactly 250,000 turns) onto the other branch: the middle angle
        # must be exact, as closest_euler gives it.
        curve = np.array([[10.0, 20.0, 30.0], [9e7 + 190, 9e7 + 159.123456789, 9e7 + 210]])
        expected = closest_euler(curve[1], "xyz", reference=curve[0], degrees=True)
        out = unroll(curve, "xyz", degrees=True)
        np.testing.assert_array_equal(out[1], expected)

    @pytest.mark.parametrize("jump", [None, 0.5])
    @pytest.mark.parametrize("locked_tail", [False, True])
    def test_radians_second_branch_far_from_the_input(self, jump, locked_tail):
        curve = np.array([[0.1, 0.2, 0.3],
                          [9e7 + 0.1 + np.pi, 9e7 + np.pi - 0.25, 9e7 + 0.3 + np.pi]])
        if locked_tail:  # one exactly locked frame sends the curve down the general path
            curve = np.vstack([curve, [[0.2, np.pi / 2, 0.1]]])
        out = unroll(curve, "xyz", reference=[0.0, 0.0, 0.0], jump_threshold=jump)
        assert np.abs(out[:2]).max() < 10.0
        assert rotation_error(out, euler_to_quat(curve, "xyz"), "xyz").max() < 1e-12

    def test_locked_run_of_huge_inputs_near_the_reference(self):
        angles = np.tile([9e7 + 0.1, np.pi / 2, 9e7 + 0.3], (3, 1))
        out = unroll(angles, "xyz", reference=[0.0, 0.0, 0.0])
        assert np.abs(out[:, [0, 2]]).max() < 1.0
        assert rotation_error(out, euler_to_quat(angles, "xyz"), "xyz").max() < 1e-12
