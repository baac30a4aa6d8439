"""eulerfilter.bvh.repair on the real CMU files and on synthetic motions.

The real-file facts (which frames wrap, flip or jump) come from shared/data/bvh/README.md; they
run on the committed excerpts (tests/data/bvh) and, in the extended run, on the full files. Frame
numbers are the full files'; ``real_bvh.frame`` maps them to the copy at hand.
"""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from strategies import LOCK_SIGNS, lock_distance

from eulerfilter import closest_euler, euler_to_quat, quat_to_euler, unroll, wobble
from eulerfilter.bvh import JointSpec, bvh_bytes, format_bvh, parse_bvh, read_bvh, repair
from eulerfilter.bvh.repair import ROTATION_TOL_DEG, rotation_distance

CLEAN = "cmu_crlf_02_01.bvh"
# Only a real jump (the T-pose spliced onto frame 0): nothing to fix, the jump is reported.
SPLICED = "cmu_cgspeed_01_01.bvh"
# Only near-lock swings of the outer angles that show nothing between keys (the README calls
# them branch flips): the file's own reading, kept as it is.
SWINGS = "cmu_iclone_002_05.bvh"
FLAWED = [
    "cmu_crlf_05_06.bvh",
    "cmu_iclone_005_06.bvh",
    "cmu_iclone_005_07.bvh",
    "cmu_iclone_005_19.bvh",
]
ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]
_TOKEN = re.compile(rb"\S+")


@pytest.fixture(scope="module")
def repaired(real_bvh):
    """Each real file's input motion, repair result and re-parsed output (computed once)."""
    cache = {}

    def get(name):
        if name not in cache:
            motion = read_bvh(real_bvh.path(name))
            result = repair(motion)
            cache[name] = (motion, result, parse_bvh(result.data, source=f"fixed {name}"))
        return cache[name]

    return get


def joint_rotation_error(before, after, joint) -> np.ndarray:
    """Rotation distance (degrees) per frame between two value tables for one joint."""
    columns = list(joint.rotation_columns)
    return rotation_distance(euler_to_quat(before[:, columns], joint.seq, degrees=True),
                             euler_to_quat(after[:, columns], joint.seq, degrees=True))


def data_tokens(motion):
    body = motion.data[motion.data_start:]
    return _TOKEN.findall(body), _TOKEN.split(body)


def test_clean_walk_comes_back_byte_identical_and_passes(repaired, real_bvh):
    motion, result, _ = repaired(CLEAN)
    assert result.data == real_bvh.path(CLEAN).read_bytes()
    assert not result.needs_fix and not result.changed.any()
    assert all(not j.changed_frames and not j.real_jumps for j in result.joints)


def test_spliced_t_pose_is_a_real_jump_not_a_flip(repaired, real_bvh):
    # From the T-pose at frame 0, the other branch of LeftForeArm's frame 1 is nearer in L1;
    # a plain filter would carry all later frames onto it. A real jump restarts it.
    motion, result, _ = repaired(SPLICED)
    assert result.data == real_bvh.path(SPLICED).read_bytes()
    assert not result.needs_fix
    forearm = result.joints[motion.joint("LeftForeArm").index]
    assert [frame for frame, _ in forearm.real_jumps] == [1]
    columns = list(motion.joint("LeftForeArm").rotation_columns)
    greedy = unroll(motion.values[:, columns], "ZYX", degrees=True)
    assert np.abs(greedy[1:] - motion.values[1:, columns]).max() > 90


def test_real_jump_frame_keeps_its_own_branch(repaired, real_bvh):
    # LeftFoot in cmu_crlf_05_06 turns 135 degrees between frames 269 and 270 (source glitch).
    name = "cmu_crlf_05_06.bvh"
    motion, result, output = repaired(name)
    joint = motion.joint("LeftFoot")
    [jump] = real_bvh.frames(name, [270])
    assert jump in {frame for frame, _ in result.joints[joint.index].real_jumps}
    columns = list(joint.rotation_columns)
    turns = (output.values[jump, columns] - motion.values[jump, columns]) / 360.0
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", FLAWED)
def test_every_joint_frame_keeps_its_rotation(repaired, name):
    motion, result, output = repaired(name)
    np.testing.assert_array_equal(output.values, result.motion.values)
    worst = max(joint_rotation_error(motion.values, output.values, j).max()
                for j in motion.joints)
    assert worst <= ROTATION_TOL_DEG * (1 + 1e-9)


def lock_step_is_within_its_run(angles: np.ndarray, seq: str, excess: np.ndarray) -> np.ndarray:
    """Per step: it ends at a locked frame and ``excess`` is within its run's change of d."""
    distance, upper = lock_distance(np.deg2rad(angles[:, 1]), seq)
    locked = distance < 1e-9
    within = np.zeros(len(angles) - 1, dtype=bool)
    for t in np.nonzero(locked[1:])[0] + 1:
        sign = LOCK_SIGNS[(seq, bool(upper[t]))]
        first, last = t, t
        while first > 0 and locked[first - 1]:
            first -= 1
        while last + 1 < len(angles) and locked[last + 1]:
            last += 1
        ends = angles[[max(first - 1, 0), min(last + 1, len(angles) - 1)]]
        change = abs(np.diff(ends[:, 0] - sign * ends[:, 2])[0])
        within[t - 1] = excess[t - 1] <= change + 1e-4
    return within


@pytest.mark.parametrize("name", FLAWED)
def test_no_step_is_left_that_an_equivalent_triplet_would_shorten(repaired, name):
    motion, result, output = repaired(name)
    for joint, report in zip(output.joints, result.joints, strict=True):
        angles = output.values[:, list(joint.rotation_columns)]
        previous, current = angles[:-1], angles[1:]
        best = closest_euler(current, joint.seq, reference=previous, degrees=True)
        taken = np.abs(current - previous).sum(axis=1)
        shortest = np.abs(best - previous).sum(axis=1)
        # Across a real jump the frame keeps its own branch (whole turns only): exempt.
        jumps = np.array([frame - 1 for frame, _ in report.real_jumps], dtype=int)
        optimal = taken <= shortest + 1e-4
        optimal[jumps] = True
        # Into a locked frame, a - s*c is free: the run keeps its own reading or moves it
        # evenly to the exit. The step may exceed the shortest by no more than the whole
        # change of a - s*c across its run (from the output before to the one after).
        optimal |= lock_step_is_within_its_run(angles, joint.seq, taken - shortest)
        # Near lock (both keys within the lock margin, not a real jump) the two branches
        # meet, and the repair may take the file's own reading there instead of the shortest
        # step, as long as the step shows no more between keys than the shortest one would.
        near = np.rad2deg(lock_distance(np.deg2rad(angles[:, 1]), joint.seq)[0]) <= 10.0
        shown = wobble(np.stack([previous, current]), joint.seq, degrees=True)[0]
        shortest_shown = wobble(np.stack([previous, best]), joint.seq, degrees=True)[0]
        optimal |= near[:-1] & near[1:] & (shown <= np.maximum(5.0, shortest_shown) + 1e-6)
        assert optimal.all(), joint.name
    # ...whereas the input had such steps (otherwise the test above proves nothing).
    steps_in = max(
        (np.abs(np.diff(motion.values[:, list(j.rotation_columns)], axis=0)).max())
        for j in motion.joints
    )
    assert steps_in > 100


@pytest.mark.parametrize("name", FLAWED)
def test_only_changed_rotation_values_differ_in_the_bytes(repaired, name):
    motion, result, output = repaired(name)
    assert output.data[: output.data_start] == motion.data[: motion.data_start]
    tokens_in, gaps_in = data_tokens(motion)
    tokens_out, gaps_out = data_tokens(output)
    assert gaps_out == gaps_in  # every space, tab and line ending is where it was
    changed = result.changed.ravel()
    assert changed.any()
    differs = np.array([a != b for a, b in zip(tokens_in, tokens_out, strict=True)])
    np.testing.assert_array_equal(differs, changed)
    rotation = np.zeros(motion.channel_count, dtype=bool)
    for joint in motion.joints:
        rotation[list(joint.rotation_columns)] = True
    assert not result.changed[:, ~rotation].any()


@pytest.mark.parametrize("name", FLAWED)
def test_changed_values_keep_the_file_number_style(repaired, name):
    motion, result, output = repaired(name)
    tokens_in, _ = data_tokens(motion)
    tokens_out, _ = data_tokens(output)
    for index in np.flatnonzero(result.changed.ravel())[:2000]:
        before, after = tokens_in[index], tokens_out[index]
        decimals_in = len(before.partition(b".")[2])
        decimals_out = len(after.partition(b".")[2])
        assert decimals_out >= decimals_in
        assert b"e" not in after.lower()


@pytest.mark.parametrize("name", [*FLAWED, CLEAN])
def test_line_endings_stay(repaired, name):
    motion, result, _ = repaired(name)
    assert result.data.count(b"\n") == motion.data.count(b"\n")
    assert result.data.count(b"\r\n") == motion.data.count(b"\r\n")
    if "crlf" in name:
        assert result.data.count(b"\r\n") == result.data.count(b"\n")


@pytest.mark.parametrize("name", FLAWED)
def test_check_flags_the_input_and_passes_the_output(repaired, name):
    _, result, output = repaired(name)
    assert result.needs_fix
    again = repair(output)
    assert not again.needs_fix
    assert again.data == output.data


# (file, joint, frames) of real jumps listed in the README: the rotation itself moves.
REAL_JUMPS = [
    ("cmu_cgspeed_01_01.bvh", "LeftForeArm", [1]),
    ("cmu_crlf_05_06.bvh", "RightUpLeg", [121, 128, 146, 156, 165]),
    ("cmu_crlf_05_06.bvh", "RightFoot", [121, 128, 146, 156, 165]),
    ("cmu_crlf_05_06.bvh", "RightArm", [133, 143]),
    ("cmu_iclone_005_06.bvh", "CC_Base_R_Thigh", [60, 64, 73, 78, 82]),
    ("cmu_iclone_005_19.bvh", "CC_Base_R_Thigh", [118, 129, 137]),
]


@pytest.mark.parametrize(("name", "joint_name", "frames"), REAL_JUMPS)
def test_real_jumps_stay_and_are_reported(repaired, real_bvh, name, joint_name, frames):
    frames = real_bvh.frames(name, frames)
    motion, result, output = repaired(name)
    joint = output.joint(joint_name)
    columns = list(joint.rotation_columns)
    quats = euler_to_quat(output.values[:, columns], joint.seq, degrees=True)
    for frame in frames:
        assert rotation_distance(quats[frame - 1], quats[frame]) > result.threshold
    reported = {f for f, _ in result.joints[joint.index].real_jumps}
    assert set(frames) <= reported
    assert {f for f, _ in repair(output).joints[joint.index].real_jumps} == reported


# (file, joint, frames) of wraps and branch flips listed in the README: the steps repaired.
REPAIRS = [
    ("cmu_crlf_05_06.bvh", "Hips", [231, 266, 310, 311, 312, 411], "wrap"),
    ("cmu_crlf_05_06.bvh", "LeftFoot", [273, 279, 301, 312], None),  # 270: real jump
    ("cmu_iclone_005_06.bvh", "CC_Base_R_Hand", [110, 121, 176, 177, 252], None),
    ("cmu_iclone_005_07.bvh", "CC_Base_R_Hand", [249, 250], None),
    # The file's step into 199 shows a flip (wobble 7.4); the repair takes the other branch
    # earlier, at 178, where the branches meet near lock and nothing shows, so that from 199
    # on the take is on the file's own branch (the plain filter stays on the other one).
    ("cmu_iclone_005_19.bvh", "CC_Base_R_Upperarm", [199], None),
    ("cmu_iclone_005_19.bvh", "CC_Base_R_Hand", [297], None),
]


@pytest.mark.parametrize(("name", "joint_name", "frames", "kind"), REPAIRS)
def test_readme_wraps_and_flips_are_repaired(repaired, real_bvh, name, joint_name, frames, kind):
    frames = real_bvh.frames(name, frames)
    motion, result, output = repaired(name)
    joint = motion.joint(joint_name)
    report = result.joints[joint.index]
    assert set(frames) <= set(report.repaired_steps)
    columns = list(joint.rotation_columns)
    for frame in frames:
        step_in = np.abs(motion.values[frame, columns] - motion.values[frame - 1, columns])
        step_out = np.abs(output.values[frame, columns] - output.values[frame - 1, columns])
        assert step_out.sum() < step_in.sum()
    if kind == "wrap":
        assert frames[0] in report.wrap_frames
    elif kind == "flip":
        assert frames[0] in report.flip_frames


# (file, joint, frames) the README lists as branch flips that are near-lock swings: the middle
# angle within 10 degrees of lock at both keys, the outer angles swinging together by 90-150
# degrees, and nothing shown between the keys (wobble under 5 degrees). Either reading swings
# as far; the file's own is kept (issue 19: the file's reading wherever continuity allows).
SWINGS_KEPT = [
    ("cmu_iclone_002_05.bvh", "CC_Base_Hip", [328, 586, 679]),
    ("cmu_iclone_005_07.bvh", "CC_Base_R_Hand", [205]),
    ("cmu_iclone_005_07.bvh", "CC_Base_R_Upperarm", [249, 250]),
]


@pytest.mark.parametrize(("name", "joint_name", "frames"), SWINGS_KEPT)
def test_readme_near_lock_swings_keep_the_file_reading(repaired, real_bvh, name, joint_name,
                                                       frames):
    frames = real_bvh.frames(name, frames)
    motion, result, output = repaired(name)
    joint = motion.joint(joint_name)
    columns = list(joint.rotation_columns)
    x = motion.values[:, columns]
    shortest = unroll(x, joint.seq, degrees=True)  # the plain L1 filter
    for frame in frames:
        steps = x[frame - 1 : frame + 1]
        assert np.abs(np.diff(steps, axis=0)).max() > 90  # a big swing in the file...
        assert wobble(steps, joint.seq, degrees=True)[0] < 5.0  # ...that shows nothing
        assert (lock_distance(np.deg2rad(steps[:, 1]), joint.seq)[0] < np.deg2rad(10)).all()
        # the plain filter steps otherwise here; the repair keeps the file's keys
        assert np.abs(np.diff(shortest[frame - 1 : frame + 1], axis=0) - np.diff(steps, axis=0)
                      ).max() > 90
        np.testing.assert_array_equal(output.values[frame - 1 : frame + 1, columns], steps)


def test_a_file_of_near_lock_swings_only_comes_back_byte_identical(repaired, real_bvh):
    motion, result, _ = repaired(SWINGS)
    assert result.data == real_bvh.path(SWINGS).read_bytes()
    assert not result.needs_fix and not result.changed.any()


def test_clean_frames_before_the_first_flip_are_untouched(repaired, real_bvh):
    name = "cmu_iclone_005_07.bvh"
    motion, result, _ = repaired(name)
    hand = result.joints[motion.joint("CC_Base_R_Hand").index]
    # 249 -> 250 is the first step whose file reading shows between keys (wobble 6.3); the
    # repair may start at 249, where either reading shows nothing.
    first_flip = real_bvh.frames(name, [249])[0]
    assert min(hand.changed_frames) == first_flip
    assert not result.changed[:first_flip].any()


def test_locked_eyes_are_near_lock_in_every_frame_and_unchanged(repaired):
    motion, result, _ = repaired("cmu_iclone_002_05.bvh")
    eye = result.joints[motion.joint("CC_Base_L_Eye").index]
    assert len(eye.near_lock_frames) == motion.frame_count  # exact lock, constant
    assert not eye.changed_frames


def test_near_lock_count_of_the_full_take_matches_the_readme(shared_bvh_dir):
    result = repair(read_bvh(shared_bvh_dir / "cmu_cgspeed_01_01.bvh"))
    hips = result.joints[result.motion.joint("Hips").index]
    assert len(hips.near_lock_frames) == 19


# -- synthetic motions ------------------------------------------------------------------------
def smooth_curve(seq: str, frames: int, rng, max_middle=60.0) -> np.ndarray:
    """A continuous triplet curve, middle angle away from lock, steps of a few degrees."""
    start = np.array([rng.uniform(-170, 170), rng.uniform(-30, 30), rng.uniform(-170, 170)])
    steps = rng.normal(0, 2.0, size=(frames, 3))
    steps[:, 0] += 1.5  # a steady spin: the first angle runs past +-180
    steps[0] = 0
    curve = start + np.cumsum(steps, axis=0)
    curve[:, 1] = np.clip(curve[:, 1], -max_middle, max_middle)
    return np.round(curve, 6)


def corrupt(curve: np.ndarray, rng) -> np.ndarray:
    """Scatter whole-turn wraps and second-branch flips over a curve (frame 0 untouched)."""
    out = curve.copy()
    frames = len(out)
    flips = rng.choice(np.arange(1, frames), size=frames // 5, replace=False)
    out[flips] = out[flips] + [180.0, 0.0, 180.0]
    out[flips, 1] = 180.0 - curve[flips, 1]
    out[1:] = (out[1:] + 180.0) % 360.0 - 180.0  # wrap everything else into [-180, 180)
    return np.round(out, 6)


@pytest.mark.parametrize("order", ORDERS)
def test_six_orders_recover_the_clean_curve(order, rng):
    curve = smooth_curve(order, 200, rng)
    bad = corrupt(curve, rng)
    channels = ("Xposition", "Yposition", "Zposition", *(f"{a}rotation" for a in order))
    positions = rng.uniform(-50, 50, size=(200, 3)).round(6)
    text = format_bvh([JointSpec("Root", None, (0, 0, 0), channels)],
                      np.hstack([positions, bad]), 1 / 60)
    result = repair(parse_bvh(text))
    assert result.motion.joints[0].seq == order
    np.testing.assert_allclose(result.motion.values[:, 3:], curve, atol=2e-6)
    np.testing.assert_array_equal(result.motion.values[:, :3], parse_bvh(text).values[:, :3])
    report = result.joints[0]
    assert report.flip_frames and report.wrap_frames


def test_mixed_orders_in_one_file_each_use_their_own_seq(rng):
    orders = ["ZXY", "XYZ", "YZX", "ZYX"]
    curves = [smooth_curve(o, 120, rng) for o in orders]
    skeleton = [JointSpec("J0", None, (0, 0, 0), tuple(f"{a}rotation" for a in orders[0]))]
    skeleton += [JointSpec(f"J{i}", f"J{i - 1}", (0, 1, 0), tuple(f"{a}rotation" for a in o))
                 for i, o in enumerate(orders) if i]
    text = format_bvh(skeleton, np.hstack([corrupt(c, rng) for c in curves]), 0.01)
    result = repair(parse_bvh(text))
    for joint, curve in zip(result.motion.joints, curves, strict=True):
        np.testing.assert_allclose(result.motion.values[:, list(joint.rotation_columns)],
                                   curve, atol=2e-6)
    assert [j.seq for j in result.motion.joints] == orders
    # The repair kept every joint's rotation in that joint's own sequence.
    bad = parse_bvh(text)
    for joint in bad.joints:
        assert joint_rotation_error(bad.values, result.motion.values, joint).max() < 1e-9


def test_joints_with_one_or_two_rotation_channels_are_only_unwrapped():
    skeleton = [
        JointSpec("Root", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation")),
        JointSpec("Elbow", "Root", (0, 1, 0), ("Xrotation",)),
        JointSpec("Wrist", "Elbow", (0, 1, 0), ("Yrotation", "Zrotation")),
    ]
    values = np.array([
        [0, 0, 0, 170, 10, 100],
        [0, 0, 0, -175, 30, -170],  # elbow wraps; wrist Z wraps
        [0, 0, 0, -160, -150, -160],  # wrist Y moves 180: a real move, not a wrap
        [0, 0, 0, 179, 170, 175],  # elbow wraps back by 339 -> 19 deg step
    ], dtype=float)
    result = repair(parse_bvh(format_bvh(skeleton, values, 0.1, decimals=2)))
    elbow, wrist = result.motion.joints[1:]
    assert elbow.seq is None and wrist.seq is None
    np.testing.assert_array_equal(result.motion.values[:, 3], [170, 185, 200, 179])
    np.testing.assert_array_equal(result.motion.values[:, 4], [10, 30, -150, -190])
    np.testing.assert_array_equal(result.motion.values[:, 5], [100, 190, 200, 175])
    assert result.joints[1].wrap_frames == (1, 2) and result.joints[1].flip_frames == ()
    assert result.joints[2].flip_frames == ()
    assert result.joints[1].real_jumps == ()  # 200 -> 179 is a 21-degree step
    assert 2 in {f for f, _ in result.joints[2].real_jumps}  # wrist Y really turns 180
    assert result.joints[0].changed_frames == ()


def test_positions_on_non_root_joints_are_never_touched():
    skeleton = [
        JointSpec("Root", None, (0, 0, 0), ("Xposition", "Zrotation", "Yrotation", "Xrotation")),
        JointSpec("Arm", "Root", (0, 1, 0), ("Yposition", "Zposition", "Xrotation", "Yrotation",
                                             "Zrotation", "Xposition")),
    ]
    values = np.array([
        [170, 179, 0, 0, 170, -179, 179, 10, 20, 170],
        [-170, -179, 0, 0, -170, 179, -179, 11, 21, -170],
    ], dtype=float)
    text = format_bvh(skeleton, values, 0.1, decimals=3)
    result = repair(parse_bvh(text))
    arm = result.motion.joints[1]
    assert arm.position_columns == (4, 5, 9)
    positions = [0, 4, 5, 9]
    np.testing.assert_array_equal(result.motion.values[:, positions], values[:, positions])
    assert result.changed[1, [1, 6]].all() and not result.changed[:, positions].any()


def test_lock_splits_get_extra_decimals_to_keep_the_rotation():
    # At an exact ZYX lock (Y = 90) only Z - X matters; the filter splits a big move evenly,
    # which needs more decimals than the file's two.
    values = np.array([[0.0, 90.0, 0.0], [60.03, 90.0, 40.0]])
    text = format_bvh([JointSpec("Head", None, (0, 0, 0),
                                 ("Zrotation", "Yrotation", "Xrotation"))], values, 0.1,
                      decimals=2)
    motion = parse_bvh(text)
    result = repair(motion)
    assert result.needs_fix and result.joints[0].flip_frames
    joint = motion.joints[0]
    assert joint_rotation_error(motion.values, result.motion.values, joint).max() <= 1e-6
    assert result.data.decode().splitlines()[-1] == "10.015 90.00 -10.015"


def test_a_value_whose_text_would_not_change_is_not_a_change():
    motion = parse_bvh(format_bvh([JointSpec("A", None, (0, 0, 0), ("Zrotation",))],
                                  [[10.0], [20.0]], 0.1, decimals=1))
    result = repair(motion)
    assert not result.needs_fix and result.data == motion.data
    assert result.motion is not motion and result.motion.values is not motion.values


def test_repair_of_a_single_frame_and_of_no_frames():
    spec = [JointSpec("A", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation"))]
    for rows in ([[400.0, 200.0, -500.0]], np.zeros((0, 3))):
        motion = parse_bvh(format_bvh(spec, rows, 0.1))
        result = repair(motion)
        assert not result.needs_fix and result.data == motion.data


def test_quaternion_round_trip_curves_are_repaired_like_unroll(rng):
    quats = rng.normal(size=(50, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    angles = np.round(quat_to_euler(quats, "YXZ", degrees=True), 6)
    text = format_bvh([JointSpec("A", None, (0, 0, 0), ("Yrotation", "Xrotation", "Zrotation"))],
                      angles, 0.1)
    result = repair(parse_bvh(text), threshold=180.0)  # random poses: no step counts as a jump
    out = result.motion.values
    best = closest_euler(out[1:], "YXZ", reference=out[:-1], degrees=True)
    assert (np.abs(out[1:] - out[:-1]).sum(1) <= np.abs(best - out[:-1]).sum(1) + 1e-4).all()
    assert bvh_bytes(result).count(b"\n") == text.count("\n")


@pytest.mark.parametrize(("threshold", "jumps"), [(30.0, 1), (100.0, 0)])
def test_threshold_decides_what_counts_as_a_real_jump(threshold, jumps):
    values = [[0.0, 0.0, 0.0], [0.0, 0.0, 60.0]]
    spec = [JointSpec("A", None, (0, 0, 0), ("Zrotation", "Xrotation", "Yrotation"))]
    result = repair(parse_bvh(format_bvh(spec, values, 0.1)), threshold=threshold)
    assert len(result.joints[0].real_jumps) == jumps
    assert not result.needs_fix


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), True, "30"])
def test_repair_rejects_bad_thresholds(bad):
    motion = parse_bvh(format_bvh([JointSpec("A", None, (0, 0, 0), ("Zrotation",))], [[0]], 1))
    with pytest.raises((TypeError, ValueError), match="threshold"):
        repair(motion, threshold=bad)


@pytest.mark.parametrize("name", FLAWED)
def test_joints_left_out_of_the_batch_are_fixed_points_of_unroll(repaired, name):
    """The speed-up that skips smooth joints must not change what unroll would decide."""
    from eulerfilter import unroll
    from eulerfilter.bvh.repair import _three_channel_groups

    motion, result, _ = repaired(name)
    batched = {tuple(c) for cols in _three_channel_groups(motion).values() for c in cols}
    skipped = [j for j in motion.joints if j.seq and tuple(j.rotation_columns) not in batched]
    assert skipped and batched
    for joint in skipped:
        angles = motion.values[:, list(joint.rotation_columns)]
        np.testing.assert_array_equal(unroll(angles, joint.seq, degrees=True), angles)


@pytest.mark.parametrize(
    ("previous", "token", "expected"),
    [
        ("170", "-175.00", "185.00"),
        ("170", "-175", "185"),
        ("170", "-175.", "185."),
        ("-170", "+170.0", "-190.0"),
        ("-.5", "+359.5", "-0.5"),
        ("350", ".5", "360.5"),
        ("170", "-1.75e+02", "1.85e+02"),
        ("170", "-1.75E+02", "1.85E+02"),
    ],
)
def test_rewritten_tokens_keep_their_own_style(previous, token, expected):
    text = ("HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 1 Zrotation\n}\n"
            f"MOTION\nFrames: 2\nFrame Time: 0.1\n{previous}\n {token} \n")
    result = repair(parse_bvh(text))
    assert result.data.decode() == text.replace(f" {token} ", f" {expected} ")
    assert result.joints[0].wrap_frames == (1,)


@pytest.mark.parametrize(("middle", "distance"),
                         [(89.0, 1.0), (-92.0, 2.0), (270.5, 0.5), (0.0, 90.0), (-449.0, 1.0)])
def test_lock_distance_is_to_the_nearer_of_plus_and_minus_90(middle, distance):
    from eulerfilter.bvh.repair import _lock_distance

    assert _lock_distance(np.array([middle]))[0] == pytest.approx(distance)


def test_a_needed_flip_is_taken_where_it_shows_nothing_and_the_take_ends_on_its_own_branch(
        shared_bvh_dir):
    # The full file only: the excerpt starts after frame 178, where the branches meet.
    motion = read_bvh(shared_bvh_dir / "cmu_iclone_005_19.bvh")
    output = parse_bvh(repair(motion).data)
    flip = 199
    joint = motion.joint("CC_Base_R_Upperarm")
    columns = list(joint.rotation_columns)
    x, out = motion.values[:, columns], output.values[:, columns]
    np.testing.assert_array_equal(out[flip:], x[flip:])  # the file's own reading from 199
    plain = unroll(x, joint.seq, degrees=True, jump_threshold=30.0)
    assert np.abs(plain[flip:] - x[flip:]).max() > 90  # which the plain filter does not keep
    shown = wobble(out, joint.seq, degrees=True)
    assert shown.max() <= max(5.0, wobble(plain, joint.seq, degrees=True).max())
