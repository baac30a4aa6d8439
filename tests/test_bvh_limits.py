"""``eulerfilter.bvh.repair(..., limits=)``: joint limits on BVH motions.

Properties on synthetic motions (hypothesis): the rotation of every joint-frame is kept, the
output is its own repair byte for byte, and the frames left outside the limits are exactly
those where no equivalent triplet is inside, checked against a brute force over both
branches and whole turns.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eulerfilter import euler_to_quat
from eulerfilter.bvh import JointSpec, format_bvh, parse_bvh, repair
from eulerfilter.bvh.repair import ROTATION_TOL_DEG, rotation_distance

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def channels(order: str) -> tuple[str, ...]:
    return tuple(f"{axis}rotation" for axis in order)


def motion_text(orders, table, decimals=4) -> str:
    spec = [JointSpec(f"J{i}", None if i == 0 else i - 1, (0, 1, 0), channels(order))
            for i, order in enumerate(orders)]
    return format_bvh(spec, table, 0.04, decimals=decimals)


def other_branch(angles: np.ndarray) -> np.ndarray:
    """Tait-Bryan second branch (a + 180, 180 - b, c + 180), written out here on purpose."""
    return np.stack([angles[..., 0] + 180, 180 - angles[..., 1], angles[..., 2] + 180], -1)


def brute_reachable(angles: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Per frame: is some equivalent triplet (branch x turns in [-3, 3]^3) inside bounds?"""
    turns = 360.0 * np.array(list(itertools.product(range(-3, 4), repeat=3)))
    inside = np.zeros(angles.shape[0], dtype=bool)
    for branch in (angles, other_branch(angles)):
        candidates = branch[:, None, :] + turns[None]
        ok = (candidates >= bounds[:, 0]) & (candidates <= bounds[:, 1])
        inside |= ok.all(axis=2).any(axis=1)
    return inside


def outside(angles: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    return ((angles < bounds[:, 0]) | (angles > bounds[:, 1])).any(axis=-1)


@st.composite
def limited_motions(draw):
    """Two three-channel joints and a one-channel joint: a smooth motion written with wraps
    and flips, and limits (some generous, some tight, some impossible)."""
    frames = draw(st.integers(2, 30))
    orders = [draw(st.sampled_from(ORDERS)), draw(st.sampled_from(ORDERS)), "Y"]
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    start = rng.uniform(-180, 180, 7)
    speed = rng.uniform(-25, 25, 7)
    smooth = start + speed * np.arange(frames)[:, None]
    smooth[:, [1, 4]] = np.clip(smooth[:, [1, 4]], -85, 85)  # off lock
    # Write every triplet on a random branch and wrapped into [-180, 180).
    table = smooth.copy()
    for cols in ([0, 1, 2], [3, 4, 5]):
        flip = rng.random(frames) < 0.3
        table[np.ix_(flip, cols)] = other_branch(smooth[np.ix_(flip, cols)])
    table = (table + 180.0) % 360.0 - 180.0
    rows = []
    for _ in range(7):
        kind = draw(st.sampled_from(["none", "wide", "tight", "turn"]))
        centre = float(rng.uniform(-150, 150))
        width = {"none": np.inf, "wide": 300.0, "tight": float(rng.uniform(0, 60)),
                 "turn": 360.0}[kind]
        rows.append([-np.inf, np.inf] if kind == "none"
                    else [centre - width / 2, centre + width / 2])
    limits = {"J0": rows[0:3], "J1": rows[3:6], "J2": [rows[6]]}
    return orders, np.round(table, 4), limits


def joint_angles(values, joint):
    return values[:, list(joint.rotation_columns)]


@pytest.mark.slow
@SETTINGS
@given(limited_motions())
def test_limits_keep_rotations_and_are_idempotent(case):
    orders, table, limits = case
    text = motion_text(orders, table)
    motion = parse_bvh(text)
    result = repair(motion, limits=limits)
    output = parse_bvh(result.data)
    np.testing.assert_array_equal(output.values, result.motion.values)
    for joint in motion.joints[:2]:
        moved = rotation_distance(
            euler_to_quat(joint_angles(motion.values, joint), joint.seq, degrees=True),
            euler_to_quat(joint_angles(output.values, joint), joint.seq, degrees=True))
        assert moved.max() <= ROTATION_TOL_DEG * (1 + 1e-9)
    single = output.values[:, motion.joints[2].rotation_columns[0]]
    before = motion.values[:, motion.joints[2].rotation_columns[0]]
    turns = (single - before) / 360.0
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)
    again = repair(output, limits=limits)
    assert again.data == result.data
    assert not again.needs_fix


@pytest.mark.slow
@SETTINGS
@given(limited_motions())
def test_frames_left_outside_are_exactly_the_unreachable_ones(case):
    orders, table, limits = case
    motion = parse_bvh(motion_text(orders, table))
    result = repair(motion, limits=limits)
    for joint, report in zip(motion.joints[:2], result.joints[:2], strict=True):
        bounds = np.array(limits[joint.name], dtype=float)
        given_angles = joint_angles(motion.values, joint)
        reachable = brute_reachable(given_angles, bounds)
        assert report.unreachable_frames == tuple(np.flatnonzero(~reachable).tolist())
        assert report.outside_frames == tuple(np.flatnonzero(outside(given_angles,
                                                                     bounds)).tolist())
        left = outside(joint_angles(result.motion.values, joint), bounds)
        # Text rounding may put a value a hair past a limit it touches: 1e-6 degrees.
        loose = np.stack([bounds[:, 0] - 1e-6, bounds[:, 1] + 1e-6], axis=-1)
        left_loose = outside(joint_angles(result.motion.values, joint), loose)
        assert not (left_loose & reachable).any()
        assert (left | reachable).all()


@pytest.mark.parametrize(
    ("values", "low", "high", "expected"),
    [
        # Unwrapped, then each value moved by whole turns into [-180, 180].
        ([170.0, -170.0, -150.0, 170.0], -180, 180, [170.0, -170.0, -150.0, 170.0]),
        # A range narrower than a turn: the one value inside it.
        # (10, 350, 730 unwrap to 10, -10, 10; no turn puts -10 inside, 350 is farther).
        ([10.0, 350.0, 730.0], 0, 30, [10.0, -10.0, 10.0]),
        # No turn fits [100, 110] for 200 + 360k: 200 is nearer to 110 than -160 to 100.
        ([200.0, 200.0], 100, 110, [200.0, 200.0]),
        # Unlimited below: only above the high side moves.
        ([170.0, 190.0, 560.0], -np.inf, 180, [170.0, -170.0, -160.0]),
    ],
)
def test_one_channel_joints_move_by_whole_turns_into_range(values, low, high, expected):
    text = motion_text(["Y"], np.array(values)[:, None], decimals=1)
    result = repair(parse_bvh(text), limits={"J0": [[low, high]]})
    np.testing.assert_allclose(result.motion.values[:, 0], expected)
    lost = tuple(i for i, v in enumerate(expected) if not low <= v <= high)
    assert result.joints[0].unreachable_frames == lost


def test_a_single_frame_is_moved_inside_its_limits():
    text = motion_text(["Z", "ZXY"], np.array([[200.0, 10.0, 150.0, 20.0]]), decimals=1)
    result = repair(parse_bvh(text), limits={"J0": [[-180, 180]],
                                              "J1": [[-180, 180], [-90, 90], [-180, 180]]})
    np.testing.assert_allclose(result.motion.values, [[-160.0, -170.0, 30.0, -160.0]])
    assert result.joints[1].outside_frames == (0,) and result.joints[1].unreachable_frames == ()


def test_joints_without_limits_are_repaired_as_before():
    table = np.array([[170, 10, 0, 170, 10, 0], [-175, 10, 0, -175, 10, 0],
                      [-20, 170, -170, -20, 170, -170]], dtype=float)
    text = motion_text(["ZYX", "ZYX"], table, decimals=1)
    plain = repair(parse_bvh(text))
    limited = repair(parse_bvh(text), limits={"J1": [[-180, 180], [-90, 90], None]})
    np.testing.assert_array_equal(limited.motion.values[:, :3], plain.motion.values[:, :3])
    np.testing.assert_array_equal(limited.motion.values[:, 3:],
                                  [[170, 10, 0], [-175, 10, 0], [160, 10, 10]])
    assert not plain.joints[0].limited and limited.joints[1].limited


@pytest.mark.parametrize(
    ("limits", "error", "words"),
    [
        ({"Nobody": [None, None, None]}, ValueError, "no joint named 'Nobody'"),
        ({"J1": [[0, 1], [0, 1]]}, ValueError, "limits['J1']: bounds: expected shape (3, 2)"),
        ({"J1": [[5, 1], None, None]}, ValueError, "low <= high"),
        ({"J0": [[0, 1], [0, 1]]}, ValueError, "expected 1 [low, high] pairs"),
        ({"J1": [["a", 1], None, None]}, TypeError, "limits['J1']"),
        ([("J1", None)], TypeError, "mapping of joint name"),
    ],
)
def test_bad_limits_are_refused(limits, error, words):
    text = motion_text(["Y", "ZXY"], np.zeros((2, 4)), decimals=1)
    with pytest.raises(error) as caught:
        repair(parse_bvh(text), limits=limits)
    assert words in str(caught.value)
