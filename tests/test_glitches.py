"""Real jumps in continuous takes (issue 16, class 2): a glitch, a spliced pose or a marker
swap must not move the rest of the take, and fast motion is still unwrapped.

The oracle is the take itself: it is generated continuous (every step well under half a
turn), so every frame outside the glitch must come back exactly as given.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import ALL_SEQS, best_distance, is_proper, lock_values, rotation_error
from strategies import matrix_from_euler as matrix

import eulerfilter as ef

THRESHOLD = 30.0  # degrees: the command line's default


def continuous_take(seq: str, rng: np.random.Generator, frames: int, fast: bool,
                    top_speed: float = 120.0) -> np.ndarray:
    """A continuous take in degrees, away from gimbal lock; ``fast``: a spin on one axis of
    35 to ``top_speed`` degrees a frame."""
    t = np.arange(frames)
    middle = (90.0 if is_proper(seq) else 0.0) + 40.0 * np.sin(t / rng.uniform(8, 40) + rng.uniform(0, 6))
    spread = rng.uniform(0.2, 3.0)
    a = rng.uniform(-170, 170) + np.cumsum(rng.normal(0, spread, frames))
    c = rng.uniform(-170, 170) + np.cumsum(rng.normal(0, spread, frames))
    if fast:
        a = a + rng.choice([-1.0, 1.0]) * rng.uniform(35.0, top_speed) * t
    return np.stack([a, middle, c], -1)


def glitch_rotations(seq: str, rng: np.random.Generator, take: np.ndarray, kind: str):
    """Rotations (degrees, canonical readings) for the glitch frames of ``take``."""
    if kind == "t-pose":
        return np.zeros_like(take)
    if kind == "random":
        quat = rng.normal(size=(len(take), 4))
        quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
        return ef.quat_to_euler(quat, seq, degrees=True)
    # A marker swap: the take's own rotation turned about 175 degrees about one axis.
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.deg2rad(rng.uniform(170, 180))
    swap = np.append(axis * np.sin(angle / 2), np.cos(angle / 2))
    own = ef.euler_to_quat(take, seq, degrees=True)
    x, y, z, w = own[:, 0], own[:, 1], own[:, 2], own[:, 3]
    sx, sy, sz, sw = swap
    turned = np.stack([sw * x + sx * w + sy * z - sz * y, sw * y - sx * z + sy * w + sz * x,
                       sw * z + sx * y - sy * x + sz * w, sw * w - sx * x - sy * y - sz * z], -1)
    return ef.quat_to_euler(turned, seq, degrees=True)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1), fast=st.booleans(),
       kind=st.sampled_from(["t-pose", "random", "swap"]),
       where=st.sampled_from(["inside", "start", "end"]), length=st.integers(1, 10))
def test_a_glitch_leaves_the_rest_of_the_take_as_it_is(seq, seed, fast, kind, where, length):
    # Fast takes spin at up to 120 degrees a frame: faster, a glitch pose can lie as near the
    # spin's next frame as its own (see docs/conventions.md, real jumps).
    rng = np.random.default_rng(seed)
    frames = 80
    if fast:
        # In fast motion the heading is known to the typical deviation a frame, which adds
        # up over a gap: glitches of up to 3 frames are told apart (docs/conventions.md).
        length = min(length, 3)
    take = continuous_take(seq, rng, frames, fast)
    first = {"inside": int(rng.integers(12, frames - length - 12)), "start": 0,
             "end": frames - length}[where]
    glitch = slice(first, first + length)
    curve = take.copy()
    curve[glitch] = glitch_rotations(seq, rng, take[glitch], kind)
    if where == "start" and kind == "random":
        curve[glitch] = curve[first]  # a pose spliced at the start: one pose, held
    # A glitch pose that lies within reach of the take's frames beside it or where the take
    # was meanwhile is no glitch the motion can tell: it could be the take's own frame.
    beside = [frame for frame in range(first - 1, first + length + 1) if 0 <= frame < frames]
    reach = rotation_error(matrix(curve[glitch][:, None], seq, degrees=True),
                           matrix(take[beside][None], seq, degrees=True))
    assume(np.rad2deg(reach).min() > 2 * THRESHOLD)
    out = ef.unroll(curve, seq, degrees=True, jump_threshold=THRESHOLD)
    clean = np.ones(frames, dtype=bool)
    clean[glitch] = False
    if where == "start":
        # A pose spliced at the start: frame 0 is kept as given, and the take after it too
        # (it keeps its own reading across the jump).
        clean[glitch] = False
    np.testing.assert_array_equal(out[clean], take[clean])
    assert rotation_error(matrix(out, seq, degrees=True),
                          matrix(curve, seq, degrees=True)).max() < 1e-9


@settings(max_examples=100, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1))
def test_fast_motion_read_canonically_is_unwrapped_whatever_the_threshold(seq, seed):
    # Every step of a spin at 35 to 165 degrees a frame (plus noise: the steps stay under half
    # a turn) exceeds the 30-degree threshold; read
    # back canonically it wraps every few frames, and unroll must give the spin back.
    rng = np.random.default_rng(seed)
    take = continuous_take(seq, rng, 60, fast=True, top_speed=165.0)
    take -= 360.0 * np.round(take[0] / 360.0)  # frame 0 canonical, as the reading gives it
    naive = ef.quat_to_euler(ef.euler_to_quat(take, seq, degrees=True), seq, degrees=True)
    out = ef.unroll(naive, seq, degrees=True, jump_threshold=THRESHOLD)
    expected = ef.unroll(naive, seq, degrees=True)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[:, [0, 2]] - out[0, [0, 2]],
                               take[:, [0, 2]] - take[0, [0, 2]], rtol=0, atol=1e-6)


def test_hand_checked_spin_with_a_t_pose():
    # A spin of 50 degrees a frame with the T-pose spliced at frame 5: the tail stays
    # 300 .. 500 (before: -60, -10, 40, 90, 140 with the threshold).
    spin = np.stack([np.zeros(11), np.zeros(11), np.arange(11) * 50.0], -1)
    spin[5] = 0.0
    out = ef.unroll(spin, "xyz", degrees=True, jump_threshold=THRESHOLD)
    np.testing.assert_array_equal(out[6:, 2], np.arange(6, 11) * 50.0)
    np.testing.assert_array_equal(out[:5, 2], np.arange(5) * 50.0)


def dense_glitch_take(seq: str, rng: np.random.Generator, frames: int, step: float,
                      share: float) -> np.ndarray:
    """A random walk (``step`` degrees a frame per angle) with ``share`` of its frames
    replaced by random rotations, read back canonically (degrees)."""
    walk = np.cumsum(rng.normal(0.0, step, (frames, 3)), axis=0)
    glitch = rng.random(frames) < share
    quat = rng.normal(size=(int(glitch.sum()), 4))
    walk[glitch] = ef.quat_to_euler(quat / np.linalg.norm(quat, axis=-1, keepdims=True), seq,
                                    degrees=True)
    return ef.quat_to_euler(ef.euler_to_quat(walk, seq, degrees=True), seq, degrees=True)


def assert_small_steps_are_closest(curve: np.ndarray, seq: str, degrees: bool) -> None:
    """Off lock, every step whose rotation moves no more than the threshold is the closest.

    The rotation move is measured on the input with rotation matrices and the closest step
    by brute force (``tests/strategies.py``), independently of the library. Steps within
    1e-9 radians of the threshold and frames within 1e-6 radians of lock are left out.
    """
    period = 360.0 if degrees else 2 * np.pi
    scale = np.pi / 180.0 if degrees else 1.0
    threshold = THRESHOLD if degrees else np.deg2rad(THRESHOLD)
    out = ef.unroll(curve, seq, degrees=degrees, jump_threshold=threshold)
    rot = matrix(curve, seq, degrees=degrees)
    moved = rotation_error(rot[:-1], rot[1:]) / scale
    middle = out[:, 1, None] - np.array(lock_values(seq, period))
    lock = np.abs(middle - period * np.round(middle / period)).min(axis=1) * scale
    off = (lock[:-1] > 1e-6) & (lock[1:] > 1e-6)
    ask = np.flatnonzero(off & (moved * scale <= np.deg2rad(THRESHOLD) - 1e-9)) + 1
    if not ask.size:
        return
    step = np.abs(out[ask] - out[ask - 1]).sum(axis=1)
    best = best_distance(out[ask], out[ask - 1], seq, degrees)
    worse = step - best > 1e-9 / scale  # 1e-9 radians
    assert not worse.any(), (ask[worse].tolist(), out[ask[worse] - 1].tolist(),
                             out[ask[worse]].tolist(), (step - best)[worse].tolist())


@settings(max_examples=150, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       step=st.sampled_from([3.0, 10.0, 25.0]), share=st.sampled_from([0.05, 0.2, 0.5]),
       degrees=st.booleans(), frames=st.integers(3, 120))
def test_dense_glitches_leave_every_small_step_the_closest(seq, seed, step, share, degrees,
                                                           frames):
    # Glitch frames chain nearest each other, clean frames nearest each other, and every
    # boundary between clean frames and a glitch (or at a cut, or a spliced pose) is a real
    # jump: a step whose rotation moves no more than the threshold is the closest step.
    curve = dense_glitch_take(seq, np.random.default_rng(seed), frames, step, share)
    assert_small_steps_are_closest(curve if degrees else np.deg2rad(curve), seq, degrees)


#: The smallest takes found where a small step was not the closest (before the fix).
#: xyz: a jump at frame 12 came back at 13 without a real jump (a 16-degree step), which
#: was taken for the glitch's return and placed near frame 11 instead of next to frame 12.
#: YXY: poses spliced at the start (jumps 1, 4, 5, 9): the frames before the last jump took
#: the triplet nearest the frame after them back to frame 6, and the 12-degree step 5 -> 6
#: was left a long way round.
SMALL_STEP_TAKES = {
    "xyz": np.array([
        [-35.5, 11.1, -109.5],
        [-26.5, 11.7, -0.8],
        [-19.5, 15.2, 3.1],
        [-136.6, -32.8, -95.1],
        [8.5, -8.8, 18.1],
        [8.8, -6.0, 23.3],
        [72.1, -52.4, 70.3],
        [30.9, 18.9, 28.7],
        [36.3, 34.4, 40.9],
        [0.5, 15.4, 176.3],
        [28.2, 21.8, 35.8],
        [-27.1, 29.6, -108.4],
        [23.0, 18.2, 43.9],
        [34.0, 7.5, 41.3],
    ]),
    "YXY": np.array([
        [2.5, 144.4, -100.7],
        [-9.6, 7.2, -0.9],
        [-0.3, 6.6, 0.4],
        [173.3, 4.3, 168.4],
        [50.0, 129.4, 107.6],
        [160.3, 0.7, 154.3],
        [172.7, 12.8, 154.7],
        [-166.0, 38.3, 140.6],
        [-173.2, 37.2, 123.5],
        [-10.8, 84.3, -18.1],
    ]),
}


@pytest.mark.parametrize("seq", sorted(SMALL_STEP_TAKES))
@pytest.mark.parametrize("degrees", [True, False])
def test_small_steps_around_jumps_are_the_closest(seq, degrees):
    curve = SMALL_STEP_TAKES[seq]
    assert_small_steps_are_closest(curve if degrees else np.deg2rad(curve), seq, degrees)
