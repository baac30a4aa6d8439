"""The real-jump classifier, vectorised over each watch, decides exactly as the frame loop did.

The reference is the first classifier, frozen in ``jumps_reference`` with its own kernels:
one quaternion call per watched frame. The library's classifier asks every frame of a watch
at once; its jumps, its returns and the headings they carry must be the same, bit for bit,
on takes built to exercise every rule: fast spins, held T-poses, glitches of one to twelve
frames (inside, at the start, at the end), spliced poses, returns and near misses.
"""

from __future__ import annotations

import jumps_reference
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import ALL_SEQS, is_proper

import eulerfilter as ef
from eulerfilter._jumps import classify_jumps, real_jump_angles, typical_deviations
from eulerfilter._seq import parse_seq
from eulerfilter.bvh import read_bvh


def assert_same_decisions(angles: np.ndarray, seq: str, degrees: bool, threshold: float):
    """Both classifiers on one curve (T, 3): equal jumps, returns and headings (bits)."""
    parsed = parse_seq(seq)
    candidates = real_jump_angles(angles[:, None], parsed, degrees, threshold)[:, 0]
    jumps, returns = classify_jumps(angles, candidates, parsed, degrees, threshold)
    want_jumps, want_returns = jumps_reference.classify_jumps(angles, candidates, parsed,
                                                              degrees, threshold)
    np.testing.assert_array_equal(jumps, want_jumps)
    assert sorted(returns) == sorted(want_returns)
    for frame, (first, heading) in want_returns.items():
        assert returns[frame][0] == first
        assert returns[frame][1].tobytes() == heading.tobytes()
    return candidates, jumps, returns


def take(seq: str, rng: np.random.Generator, frames: int, kind: str) -> np.ndarray:
    """A continuous take in degrees: a random walk, a fast spin, or a pose held still."""
    t = np.arange(frames)
    middle = (90.0 if is_proper(seq) else 0.0) + rng.uniform(10, 60) * np.sin(
        t / rng.uniform(5, 40) + rng.uniform(0, 6))
    spread = rng.uniform(0.1, 4.0)
    a = rng.uniform(-170, 170) + np.cumsum(rng.normal(0, spread, frames))
    c = rng.uniform(-170, 170) + np.cumsum(rng.normal(0, spread, frames))
    if kind == "spin":
        a = a + rng.choice([-1.0, 1.0]) * rng.uniform(25.0, 170.0) * t
    if kind == "held":
        return np.tile([a[0], middle[0], c[0]], (frames, 1))
    return np.stack([a, middle, c], -1)


def spoil(seq: str, rng: np.random.Generator, curve: np.ndarray, events: int) -> np.ndarray:
    """Put T-poses, random poses, marker swaps and held splices into ``curve`` (a copy)."""
    curve = curve.copy()
    frames = len(curve)
    for _ in range(events):
        length = int(rng.integers(1, min(12, frames) + 1))
        first = int(rng.choice([0, frames - length, rng.integers(0, frames - length + 1)]))
        piece = slice(first, first + length)
        kind = rng.choice(["t-pose", "random", "swap", "held", "nudge"])
        if kind == "t-pose":
            curve[piece] = 0.0
        elif kind == "random":
            quat = rng.normal(size=(len(curve[piece]), 4))
            curve[piece] = ef.quat_to_euler(quat, seq, degrees=True)
        elif kind == "swap":  # the motion's own rotation read on the other branch, turned
            curve[piece] += [180.0, 0.0, 180.0]
            curve[piece, 1] = (0.0 if is_proper(seq) else 180.0) - curve[piece, 1]
            curve[piece] += rng.normal(0, 40, size=3)
        elif kind == "held":
            curve[piece] = curve[first]
        else:  # a jump just over or under the threshold, then the motion goes on from it
            curve[first:] += rng.choice([-1.0, 1.0]) * rng.uniform(20.0, 45.0)
    return curve


@settings(max_examples=400, deadline=None)
@given(seq=st.sampled_from(ALL_SEQS), seed=st.integers(0, 2**32 - 1),
       kinds=st.lists(st.sampled_from(["walk", "spin", "held"]), min_size=1, max_size=3),
       events=st.integers(0, 6), frames=st.integers(2, 90),
       threshold=st.sampled_from([10.0, 30.0, 60.0, 100.0]), degrees=st.booleans())
def test_the_vectorised_classifier_decides_as_the_frame_loop(seq, seed, kinds, events, frames,
                                                             threshold, degrees):
    rng = np.random.default_rng(seed)
    pieces = [take(seq, rng, frames, kind) for kind in kinds]
    curve = spoil(seq, rng, np.concatenate(pieces), events)
    if not degrees:
        curve, threshold = np.deg2rad(curve), np.deg2rad(threshold)
    assert_same_decisions(curve, seq, degrees, threshold)


def test_the_spin_with_a_t_pose_has_its_hand_checked_glitch():
    # Ten steps of 50 degrees about z, frame 5 a T-pose: one jump into it, a return after it.
    spin = np.stack([np.zeros(11), np.zeros(11), np.arange(11) * 50.0], -1)
    spin[5] = 0.0
    candidates, jumps, returns = assert_same_decisions(spin, "xyz", True, 30.0)
    assert (candidates > 0).sum() == 10
    assert np.flatnonzero(jumps).tolist() == [5]
    assert {u: t for u, (t, _) in returns.items()} == {6: 5}
    # The heading carried over the glitch is the spin's own step: 50 degrees about z.
    half = np.deg2rad(25.0)
    np.testing.assert_allclose(returns[6][1], [0.0, 0.0, np.sin(half), np.cos(half)],
                               atol=1e-12)


@pytest.mark.parametrize("name", ["cmu_cgspeed_01_01.bvh", "cmu_crlf_05_06.bvh",
                                  "cmu_iclone_005_06.bvh", "cmu_iclone_005_19.bvh"])
def test_real_takes_are_classified_as_the_frame_loop_did(real_bvh, name):
    motion = read_bvh(real_bvh.path(name))
    checked = 0
    for joint in motion.joints:
        if joint.seq is None:
            continue
        angles = motion.values[:, list(joint.rotation_columns)]
        for threshold in (10.0, 30.0):
            candidates, _, _ = assert_same_decisions(angles, joint.seq, True, threshold)
            checked += bool((candidates > 0).any())
    assert checked > 0  # some joint of every file has candidates at 10 degrees


@settings(max_examples=300, deadline=None)
@given(values=st.lists(st.floats(0, 100) | st.sampled_from([0.0, 1.0, 2.0]), min_size=1,
                       max_size=40),
       threshold=st.sampled_from([0.5, 5.0, 30.0, np.inf]))
def test_typical_deviations_are_the_nan_median_of_the_window(values, threshold):
    deviation = np.array(values)
    got = typical_deviations(deviation, threshold)
    np.testing.assert_array_equal(got, jumps_reference.typical_deviations(deviation, threshold))
    # and by hand: the plain median of the kept values among the ten frames before
    for frame in range(len(values)):
        kept = [v for v in values[max(0, frame - 10):frame] if not v > threshold]
        assert got[frame] == (np.median(kept) if kept else 0.0)
