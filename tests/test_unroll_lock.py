"""Curves through gimbal lock (issue 12): exact lock detection, no drift, one definition,
no jump on the way out of a lock, real jumps that do not shift the rest of the take.

The oracles are independent: exact rational arithmetic for lock distances, a plain loop of
``closest_euler`` for the definition, and the continuous curve the motion was generated from
for the bar on steps.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import both_paths  # noqa: F401 (the fixture)
from strategies import ALL_SEQS, LOCK_SIGNS, is_proper, lock_distance, lock_values, rotation_error
from strategies import matrix_from_euler as matrix

import eulerfilter as ef

# Every test of the module runs on the NumPy and on the compiled kernel path.
pytestmark = pytest.mark.usefixtures("both_paths")

PI = Fraction("3.14159265358979323846264338327950288419716939937510582097494459")
TOL = 1e-9


def steps(curve: np.ndarray) -> np.ndarray:
    return np.abs(np.diff(curve, axis=0)).sum(axis=-1)


def true_lock_distance(b: float, seq: str) -> float:
    """Distance of the double ``b`` from the nearest lock value, in exact arithmetic."""
    exact = Fraction(b)
    locks = [Fraction(0), PI] if is_proper(seq) else [-PI / 2, PI / 2]
    best = None
    for lock in locks:
        turns = round((exact - lock) / (2 * PI))
        d = abs(exact - lock - turns * 2 * PI)
        best = d if best is None else min(best, d)
    return float(best)


def doubles_near_lock(seq: str, turns: int, wanted) -> float:
    """A double near ``lock + turns * 2 pi`` whose true lock distance satisfies ``wanted``."""
    lock = PI / 2 if not is_proper(seq) else PI
    for k in range(turns, turns + 400):
        centre = float(lock + k * 2 * PI)
        for m in range(-4, 5):
            b = centre + m * np.spacing(centre)
            if wanted(true_lock_distance(b, seq)):
                return b
    raise AssertionError("no such double")


class TestLockDetectionForHugeMiddles:
    @pytest.mark.parametrize("seq", ["xyz", "ZXY", "zxz", "YZY"])
    @pytest.mark.parametrize("turns", [1_600_000, 15_000_000])
    def test_truly_locked_is_locked(self, seq, turns):
        b = doubles_near_lock(seq, turns, lambda d: d < 0.5 * TOL)
        s = LOCK_SIGNS[(seq, True)]
        angles = np.array([0.3, b, -0.2])
        reference = np.array([0.9, b, -0.2 - s * 0.6])  # the same lock, outer angles moved
        out = ef.closest_euler(angles, seq, reference=reference)
        # Locked: the reference itself is on the continuum, at distance ~0 (not 1.2 rad).
        assert np.abs(out - reference).sum() < 1e-6

    @pytest.mark.parametrize("seq", ["xyz", "ZXY", "zxz", "YZY"])
    @pytest.mark.parametrize("turns", [1_600_000, 15_000_000])
    def test_truly_off_lock_is_not_split(self, seq, turns):
        b = doubles_near_lock(seq, turns, lambda d: 3 * TOL < d < 3e-8)
        s = LOCK_SIGNS[(seq, True)]
        angles = np.array([0.3, b, -0.2])
        reference = np.array([0.9, b, -0.2 - s * 0.6])
        out = ef.closest_euler(angles, seq, reference=reference)
        np.testing.assert_array_equal(out, angles)  # not split: the rotation does not move


class TestNoDrift:
    @pytest.mark.parametrize("frames", [1000, 100_000])
    @pytest.mark.parametrize("seq", ["XYZ", "zxz"])
    def test_counter_rotating_run_gives_a_constant(self, frames, seq):
        # At lock, a and c counter-rotate so that a + s*c stays put: the rotation is constant,
        # and so is every closest triplet from the output before it.
        s = LOCK_SIGNS[(seq, True)]
        t = np.arange(frames) * 1e-3
        lock = lock_values(seq)[1]
        curve = np.stack([0.4 + t, np.full(frames, lock), -0.1 - s * t], -1)
        out = ef.unroll(curve, seq)
        np.testing.assert_array_equal(out, np.broadcast_to(out[0], out.shape))
        np.testing.assert_array_equal(out[0], curve[0])

    @settings(max_examples=40, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
           degrees=st.booleans())
    def test_idempotent_bit_for_bit(self, seq, seed, degrees):
        curve = motion_near_lock(seq, seed, 150)
        naive = ef.quat_to_euler(ef.euler_to_quat(curve, seq), seq)
        if degrees:
            naive = np.rad2deg(naive)
        once = ef.unroll(naive, seq, degrees=degrees)
        np.testing.assert_array_equal(ef.unroll(once, seq, degrees=degrees), once)


def motion_near_lock(seq: str, seed: int, frames: int) -> np.ndarray:
    """A smooth curve (radians) that passes through, parks at or starts at gimbal lock."""
    rng = np.random.default_rng(seed)
    kind = seed % 3
    lock = lock_values(seq)[seed % 2]
    t = np.linspace(0, 1, frames)
    a = rng.uniform(-3, 3) + np.cumsum(rng.normal(0, 0.02, frames))
    c = rng.uniform(-3, 3) + np.cumsum(rng.normal(0, 0.02, frames))
    if kind == 0:  # passes through lock
        b = lock + rng.uniform(0.05, 0.4) * (t - rng.uniform(0.3, 0.7))
    elif kind == 1:  # parks at lock for a while, outer angles counter-rotating
        start, stop = sorted(rng.choice(np.arange(10, frames - 10), 2, replace=False))
        b = lock + 0.3 * np.clip(t - t[stop], 0, None) - 0.3 * np.clip(t[start] - t, 0, None)
        s = LOCK_SIGNS[(seq, lock == lock_values(seq)[1])]
        spin = np.zeros(frames)
        spin[start:stop] = np.cumsum(np.full(stop - start, rng.uniform(-0.05, 0.05)))
        spin[stop:] = spin[stop - 1] if stop > start else 0.0
        a, c = a + spin, c - s * spin
    else:  # starts at lock (frame 0 exactly at it) and leaves
        b = lock + rng.uniform(0.05, 0.4) * t * rng.choice([-1.0, 1.0])
    return np.stack([a, b, c], -1)


class TestThroughLock:
    @settings(max_examples=80, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1))
    def test_no_step_beyond_a_few_times_the_motion(self, seq, seed):
        truth = motion_near_lock(seq, seed, 150)
        quat = ef.euler_to_quat(truth, seq)
        naive = ef.quat_to_euler(quat, seq)
        out = ef.unroll(naive, seq)
        assert rotation_error(matrix(out, seq), matrix(truth, seq)).max() < np.pi * TOL + 1e-12
        assert steps(out).max() <= 3 * steps(truth).max() + 1e-9

    def test_parked_then_leaving_hand_checked(self):
        # ZXY parked at b = 90 degrees while a and c counter-rotate by 80 degrees, then it
        # leaves lock by 0.05 degrees: the truth never steps more than 0.81 degrees (L1).
        frames = 200
        a = np.linspace(0.0, 80.0, frames)
        s = LOCK_SIGNS[("ZXY", True)]
        b = np.full(frames, 90.0)
        b[150:] -= np.linspace(0.0, 0.05, 50)
        truth = np.stack([a, b, -s * a], -1)
        naive = ef.quat_to_euler(ef.euler_to_quat(truth, "ZXY", degrees=True), "ZXY",
                                 degrees=True)
        out = ef.unroll(naive, "ZXY", degrees=True)
        assert steps(truth).max() < 0.81
        assert steps(out).max() < 0.81  # before the look-ahead: a 121-degree jump at the exit

    def test_frame_zero_at_exact_lock_takes_its_free_part_from_frame_one(self):
        truth = np.stack([np.linspace(30, 40, 50), 90 - np.linspace(0, 10, 50),
                          np.linspace(-50, -40, 50)], -1)
        naive = ef.quat_to_euler(ef.euler_to_quat(truth, "ZXY", degrees=True), "ZXY",
                                 degrees=True)
        np.testing.assert_allclose(naive[0], [-20.0, 90.0, 0.0], atol=1e-9)  # canonical
        out = ef.unroll(naive, "ZXY", degrees=True)
        np.testing.assert_allclose(out, truth, atol=1e-9)  # before: a 100-degree first step

    def test_frame_zero_locked_with_a_reference_is_closest_to_it(self):
        curve = np.array([[-20.0, 90.0, 0.0], [30.2, 89.8, -49.8]])
        reference = np.array([10.0, 80.0, 5.0])
        out = ef.unroll(curve, "ZXY", degrees=True, reference=reference)
        np.testing.assert_array_equal(
            out[0], ef.closest_euler(curve[0], "ZXY", reference=reference, degrees=True))


class TestOneDefinition:
    """Every frame off lock is closest_euler of its input from unroll's previous output."""

    @settings(max_examples=80, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
           quantum=st.sampled_from([1.0, 45.0, 90.0, 180.0]))
    def test_matches_a_loop_of_closest_euler(self, seq, seed, quantum):
        # Whole-number degrees in steps of ``quantum``: exact ties between branches and steps
        # of exactly half a turn are frequent, and so are exact locks.
        rng = np.random.default_rng(seed)
        curve = rng.integers(-4, 5, (60, 3)) * quantum + rng.integers(-2, 3, (60, 3))
        curve = curve.astype(float)
        out = ef.unroll(curve, seq, degrees=True)
        off_lock = lock_distance(curve[1:, 1], seq, 360.0)[0] > np.rad2deg(TOL)
        # Each frame from unroll's own previous output: one vectorised call does the loop.
        expected = ef.closest_euler(curve[1:], seq, reference=out[:-1], degrees=True)
        np.testing.assert_allclose(out[1:][off_lock], expected[off_lock], rtol=0, atol=1e-9)

    @settings(max_examples=40, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1))
    def test_locked_runs_that_end_the_curve_follow_the_loop(self, seq, seed):
        # With no frame after a locked run there is nothing to look ahead to: the run is the
        # loop of closest_euler too.
        rng = np.random.default_rng(seed)
        curve = np.cumsum(rng.normal(0, 0.3, (40, 3)), axis=0)
        curve[25:, 1] = lock_values(seq)[seed % 2]
        out = ef.unroll(curve, seq)
        expected = ef.closest_euler(curve[1:], seq, reference=out[:-1])
        np.testing.assert_allclose(out[1:], expected, rtol=0, atol=1e-12)


class TestRealJumpKeepsTheTail:
    def test_glitch_does_not_shift_the_tail_by_a_turn(self):
        # A marker swap of ~180 degrees for four frames whose values cross +-180; before,
        # the clean tail came back 360 degrees higher (-6 .. -16 became 354 .. 344).
        pre = np.stack([np.linspace(-4, -6, 20), np.full(20, 5.0), np.full(20, 5.0)], -1)
        glitch = np.array([[174.0, 5, 5], [177, 5, 5], [-179, 5, 5], [-176, 5, 5]])
        tail = np.stack([np.linspace(-6, -16, 30), np.full(30, 5.0), np.full(30, 5.0)], -1)
        curve = np.vstack([pre, glitch, tail])
        out = ef.unroll(curve, "ZYX", degrees=True, jump_threshold=30.0)
        np.testing.assert_array_equal(out[24:], tail)
        np.testing.assert_array_equal(out[20:24, 0], [174.0, 177.0, 181.0, 184.0])

    def test_a_much_nearer_candidate_still_wins(self):
        # From 700 degrees (a take held there), the jump frame's own value (0) takes the
        # whole turns nearest the take (720): a cut keeps its branch, not its turns.
        curve = np.vstack([np.tile([0.0, 0.0, 700.0], (15, 1)), [[90.0, 0.0, 0.0]]])
        out = ef.unroll(curve, "xyz", degrees=True, jump_threshold=30.0)
        np.testing.assert_allclose(out[-1], [90.0, 0.0, 720.0])


class TestBatches:
    @pytest.mark.slow
    @settings(max_examples=20, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
           jumps=st.sampled_from([None, 0.5]))
    def test_a_batch_is_its_curves(self, seq, seed, jumps):
        # Curves with locked frames or real jumps are solved one by one, the others together:
        # either way each curve comes out as it does alone.
        curves = np.stack([motion_near_lock(seq, seed + n, 80) for n in range(4)], axis=1)
        curves[:, 1] = np.cumsum(np.random.default_rng(seed).normal(0, 0.3, (80, 3)), axis=0)
        reference = np.zeros((4, 3))
        out = ef.unroll(curves, seq, reference=reference, jump_threshold=jumps)
        for n in range(4):
            alone = ef.unroll(curves[:, n], seq, reference=reference[n], jump_threshold=jumps)
            np.testing.assert_array_equal(out[:, n], alone)


def keyed_through_lock(seq: str, frames: int, key: int, upper: bool, slopes, start) -> np.ndarray:
    """A keyed ramp in degrees whose frame ``key`` sits exactly at gimbal lock.

    Every angle moves linearly (the outer ones at their own speed and direction), so the
    curve is continuous and its free combination ``a - s*c`` is monotone through the lock.
    """
    lock = np.rad2deg(lock_values(seq)[int(upper)])
    t = np.arange(frames, dtype=float) - key
    a = start[0] + slopes[0] * t
    b = lock + slopes[1] * t
    c = start[2] + slopes[2] * t
    return np.stack([a, b, c], -1)


# Slopes and starts in multiples of 1/8 degree: exact in binary, so the key is exactly at lock.
eighths = st.integers(-240, 240).map(lambda n: n / 8)


class TestKeysAtExactLock:
    """Issue 16, class 1: a continuous keyed curve with keys at exactly gimbal lock needs
    nothing, and comes back bit-identical, wherever the locked key is."""

    def test_hand_checked_ramp_through_90_degrees(self):
        curve = np.array([[67.5, 67.5, 67.5], [90.0, 90.0, 90.0], [112.5, 112.5, 112.5]])
        out = ef.unroll(curve, "xyz", degrees=True)
        # Before: (67.5, 90, 67.5) in the middle, X and Z steps of 0 and 45 degrees.
        np.testing.assert_array_equal(out, curve)

    @pytest.mark.slow
    @settings(max_examples=300, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), upper=st.booleans(),
           frames=st.integers(3, 9), key=st.integers(0, 8),
           slopes=st.tuples(eighths, st.integers(1, 200).map(lambda n: n / 8), eighths),
           start=st.tuples(eighths, st.just(0.0), eighths), down=st.booleans())
    def test_linear_keys_through_lock_come_back_unchanged(self, seq, upper, frames, key,
                                                          slopes, start, down):
        # The locked key may be the first or the last frame; a third frame shows the trend
        # there (two-frame curves: see test_two_frames_with_a_locked_key).
        key = min(key, frames - 1)
        slopes = (slopes[0], -slopes[1] if down else slopes[1], slopes[2])
        curve = keyed_through_lock(seq, frames, key, upper, slopes, start)
        # Continuous: no step of any angle reaches a quarter turn.
        assert np.abs(np.diff(curve, axis=0)).max(initial=0) <= 30.0
        out = ef.unroll(curve, seq, degrees=True)
        np.testing.assert_array_equal(out, curve)

    @settings(max_examples=100, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), upper=st.booleans(), key=st.integers(1, 5),
           slopes=st.tuples(eighths, st.integers(1, 200).map(lambda n: n / 8), eighths))
    def test_a_locked_key_in_a_longer_take_keeps_the_take(self, seq, upper, key, slopes):
        # Held keys around the lock (an ease in and out) as well as the ramp itself.
        ramp = keyed_through_lock(seq, 7, key, upper, slopes, (10.0, 0.0, -20.0))
        curve = np.vstack([np.repeat(ramp[:1], 3, 0), ramp, np.repeat(ramp[-1:], 3, 0)])
        np.testing.assert_array_equal(ef.unroll(curve, seq, degrees=True), curve)

    def test_a_converter_reading_at_lock_is_still_repaired(self):
        # The converter's reading at exact lock (third angle 0) is a spike of a - s*c: the
        # run takes the look-ahead, and the curve comes out as the keyed ramp (to rounding).
        curve = keyed_through_lock("xyz", 7, 3, True, (5.0, 5.0, 5.0), (90.0, 0.0, 90.0))
        naive = ef.quat_to_euler(ef.euler_to_quat(curve, "xyz", degrees=True), "xyz",
                                 degrees=True)
        assert abs(naive[3, 2]) < 1e-9 or abs(naive[3, 0]) < 1e-9  # a spike of d
        out = ef.unroll(naive, "xyz", degrees=True)
        np.testing.assert_allclose(out, curve, atol=1e-9)
        assert rotation_error(matrix(out, "xyz", degrees=True),
                              matrix(naive, "xyz", degrees=True)).max() < 1e-12

    @pytest.mark.parametrize("first", [True, False])
    def test_two_frames_with_a_locked_key(self, first):
        # No trend to compare: the locked key keeps its reading while a - s*c moves no more
        # than twice b and w do over the step (a ramp moving every angle alike) ...
        ramp = np.array([[0.0, -90.0, 0.0], [0.125, -89.875, 0.125]])
        ramp = ramp if first else ramp[::-1].copy()
        np.testing.assert_array_equal(ef.unroll(ramp, "xyz", degrees=True), ramp)
        # ... and a converter's reading, whose a - s*c jumps by 100 degrees, is repaired.
        spike = np.array([[-20.0, 90.0, 0.0], [30.2, 89.8, -49.8]])
        spike = spike if first else spike[::-1].copy()
        out = ef.unroll(spike, "ZXY", degrees=True)
        assert steps(out).max() < 1.0 < steps(spike).max()
        assert rotation_error(matrix(out, "ZXY", degrees=True),
                              matrix(spike, "ZXY", degrees=True)).max() < 1e-12


def locked_between_half_turns(grid: np.ndarray, seq: str) -> bool:
    """Whether a grid curve (units of an eighth of a turn) has a locked frame whose two
    neighbours differ by exactly a half turn in some angle (issue 16's open gap)."""
    lock = {0, 4} if seq[0].lower() == seq[2].lower() else {2, 6}
    for t in range(1, len(grid) - 1):
        if grid[t][1] % 8 in lock and ((grid[t + 1] - grid[t - 1]) % 8 == 4).any():
            return True
    return False


class TestTiesWithoutRounding:
    """Issue 16, class 5: exact ties (grids of a quarter of a half turn) are decided by a rule,
    not by how ``1.5 * pi`` happened to round: unroll is idempotent bit for bit in both units
    and, off lock, equals the loop of closest_euler."""

    def test_a_locked_frame_between_half_turns_is_idempotent(self):
        # Issue 16 (was a strict xfail): the locked frame's first output has outer angles
        # whose change of a + s*c is exactly half a turn, up to rounding; a second pass must
        # keep them (both half-turn points of the continuum are optimal), not split anew.
        curve = np.pi / 4 * np.array([[-12.0, 1, 1], [0, 0, 1], [0, 1, -2]])  # xyx: b = 0 lock
        assert locked_between_half_turns(np.array([[-12, 1, 1], [0, 0, 1], [0, 1, -2]]), "xyx")
        once = ef.unroll(curve, "xyx")
        np.testing.assert_array_equal(ef.unroll(once, "xyx"), once)

    def test_hand_checked_half_turn_in_radians(self):
        # Frame 1's third angle is exactly three half turns from frame 0's (1.5 pi - -1.5 pi):
        # the two nearest values are -0.5 pi and -2.5 pi; the one fewer turn away is taken.
        curve = np.pi * np.array([[1.5, 3.0, -1.5], [-0.5, -3.0, 1.5]])
        once = ef.unroll(curve, "xyz")
        np.testing.assert_allclose(once[1] / np.pi, [1.5, 3.0, -0.5], atol=1e-15)
        np.testing.assert_array_equal(ef.unroll(once, "xyz"), once)
        np.testing.assert_array_equal(
            once[1], ef.closest_euler(curve[1], "xyz", reference=once[0]))

    @pytest.mark.slow
    @settings(max_examples=300, deadline=None)
    @given(seq=st.sampled_from(ALL_SEQS), degrees=st.booleans(),
           grid=st.lists(st.lists(st.integers(-12, 12), min_size=3, max_size=3),
                         min_size=2, max_size=8))
    def test_quarter_grids_are_idempotent_and_the_closest_loop(self, seq, degrees, grid):
        unit = 45.0 if degrees else np.pi / 4
        curve = np.array(grid, dtype=float) * unit
        once = ef.unroll(curve, seq, degrees=degrees)
        period = 360.0 if degrees else 2 * np.pi
        tol = np.rad2deg(TOL) if degrees else TOL
        np.testing.assert_array_equal(ef.unroll(once, seq, degrees=degrees), once)
        off_lock = lock_distance(curve[1:, 1], seq, period)[0] > tol
        before_lock = np.cumprod(off_lock).astype(bool)  # a lock run looks ahead: stop there
        expected = ef.closest_euler(curve[1:], seq, reference=once[:-1], degrees=degrees)
        # The same triplet (branch and turns); its last bit may differ by the order in which
        # the branch's half turn and the whole turns were added.
        np.testing.assert_allclose(once[1:][before_lock], expected[before_lock], rtol=0,
                                   atol=1e-12 * period)
        matrices = matrix(curve, seq, degrees=degrees)
        assert rotation_error(matrix(once, seq, degrees=degrees), matrices).max() < 1e-12
