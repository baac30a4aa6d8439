"""``eulerfilter fix/check --limits FILE`` and ``--range LOW:HIGH`` end to end (``cli.main``).

Hand-checked cases from issue 12: a knee that passes near gimbal lock twice, an upper arm held
near 90 degrees whose outer angles wind, limits that nothing can meet, glob matching and bad
limits files.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import EXCERPT_DIR

from eulerfilter import euler_to_matrix, euler_to_quat, matrix_to_euler, unroll, wobble
from eulerfilter.bvh import JointSpec, format_bvh, read_bvh
from eulerfilter.bvh.repair import ROTATION_TOL_DEG, rotation_distance
from eulerfilter.cli import main

ZXY = ("Zrotation", "Xrotation", "Yrotation")
KNEE_LIMITS = '["*Knee"]\nZrotation = [-90, 90]\nXrotation = [-10, 170]\nY = [-90, 90]\n'


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write_motion(path, names, angles, channels=ZXY):
    """One ZXY joint per name (a chain); ``angles`` (frames, joints, 3) degrees."""
    spec = [JointSpec(name, None if i == 0 else i - 1, (0, 1, 0), channels)
            for i, name in enumerate(names)]
    table = np.asarray(angles, dtype=float).reshape(len(angles), -1)
    path.write_text(format_bvh(spec, table, 0.03, decimals=6))
    return path


def naive(angles: np.ndarray) -> np.ndarray:
    """The naive (canonical, frame by frame) conversion a file exporter writes."""
    return matrix_to_euler(euler_to_matrix(angles, "ZXY", degrees=True), "ZXY", degrees=True)


def rotation_moved(before: np.ndarray, after: np.ndarray) -> float:
    return float(rotation_distance(euler_to_quat(before, "ZXY", degrees=True),
                                   euler_to_quat(after, "ZXY", degrees=True)).max())


def knee_beside_lock(frames=120, seed=1):
    """A hinge 16 -> 145 -> 16 with a small wobble of the thigh in world axes: the rotation
    passes beside gimbal lock (X = 90) twice, so every Euler curve swings there."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, frames)
    bend = 16 + 129 * np.sin(np.pi * t)
    wz = rng.normal(0, 1.5) * np.sin(2 * np.pi * t * rng.uniform(0.5, 2) + rng.uniform(0, 6))
    wy = rng.normal(0, 1.5) * np.cos(2 * np.pi * t * rng.uniform(0.5, 2) + rng.uniform(0, 6))
    world = euler_to_matrix(np.stack([wz, wy, np.zeros(frames)], -1), "zyx", degrees=True)
    hinge = euler_to_matrix(np.stack([np.zeros(frames), bend, np.zeros(frames)], -1), "ZXY",
                            degrees=True)
    return matrix_to_euler(world @ hinge, "ZXY", degrees=True)


def test_knee_beside_lock_ends_as_the_file_had_it(tmp_path, capsys):
    given = knee_beside_lock()
    source = write_motion(tmp_path / "knee.bvh", ["LeftKnee"], given[:, None])
    (tmp_path / "limits.toml").write_text(KNEE_LIMITS)
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "free.bvh")
    assert code == 0, err
    free = read_bvh(tmp_path / "free.bvh").values
    # The shortest steps would leave the straight knee on the other branch after the second
    # swing: X 164 where the file has 16. Default fix takes the file's own reading back
    # where the branches meet beside the lock, with nothing shown between keys.
    given_values = read_bvh(source).values
    shortest = unroll(given_values, "ZXY", degrees=True)
    assert abs(shortest[-1, 1] - 164.0) < 0.01 and abs(given_values[-1, 1] - 16) < 0.01
    np.testing.assert_array_equal(free[-20:], given_values[-20:])
    assert wobble(free, "ZXY", degrees=True).max() < 5.0
    assert wobble(given_values, "ZXY", degrees=True).max() > 90  # the file itself wraps
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh",
                       "--limits", tmp_path / "limits.toml")
    assert code == 0, err
    out = read_bvh(tmp_path / "out.bvh").values
    file_values = read_bvh(source).values
    np.testing.assert_array_equal(out[-20:], file_values[-20:])
    np.testing.assert_array_equal(out[:20], file_values[:20])
    assert (out[:, 0] >= -90).all() and (out[:, 0] <= 90).all()
    assert (out[:, 1] >= -10).all() and (out[:, 1] <= 170).all()
    assert (out[:, 2] >= -90).all() and (out[:, 2] <= 90).all()
    assert out[:, 1].max() > 140  # the bend past 90 reads as a bend, not as its mirror
    assert rotation_moved(file_values, out) <= ROTATION_TOL_DEG
    # Tighter twist limits cannot hold where the thigh passes beside the lock (the outer
    # angles must swing there): check names those frames, fix leaves the limits only there.
    (tmp_path / "tight.toml").write_text(KNEE_LIMITS.replace("90", "60"))
    code, report, _ = run(capsys, "check", source, "--limits", tmp_path / "tight.toml",
                          "--json")
    [joint] = json.loads(report)[0]["joint_details"]
    unreachable = joint["unreachable_frames"]
    assert code == 1 and 0 < len(unreachable) <= 4
    assert (np.abs(90 - file_values[unreachable, 1]) < 10).all()  # near lock
    run(capsys, "fix", source, "-o", tmp_path / "tight.bvh", "--limits", tmp_path / "tight.toml")
    tight = read_bvh(tmp_path / "tight.bvh").values
    left = (np.abs(tight[:, [0, 2]]) > 60).any(axis=1) | (tight[:, 1] < -10) | (tight[:, 1] > 170)
    assert np.flatnonzero(left).tolist() == unreachable


def test_knee_with_euler_noise_comes_back_as_generated(tmp_path, capsys):
    frames = 160
    t = np.linspace(0, 1, frames)
    rng = np.random.default_rng(7)
    generated = np.stack([2 * np.sin(9 * t) + rng.normal(0, 0.3, frames),
                          16 + 129 * np.sin(np.pi * t),
                          2 * np.cos(6 * t) + rng.normal(0, 0.3, frames)], -1)
    source = write_motion(tmp_path / "knee.bvh", ["RightKnee"], naive(generated)[:, None])
    assert np.abs(read_bvh(source).values[:, 1]).max() <= 90  # the file is on both branches
    (tmp_path / "limits.toml").write_text(KNEE_LIMITS)
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh",
                       "--limits", tmp_path / "limits.toml")
    assert code == 0, err
    np.testing.assert_allclose(read_bvh(tmp_path / "out.bvh").values, generated, atol=1e-5)


def held_arm(frames=300):
    """An upper arm held near X = 90 whose outer angles counter-rotate 7 degrees a frame
    (the rotation moves under half a degree a frame): unrolled, they wind to 2093."""
    t = np.arange(frames)
    theta = 7.0 * t
    return np.stack([theta, 88 + 1.5 * np.sin(t / 9), -theta], -1)


def test_held_arm_with_range_stays_inside(tmp_path, capsys):
    source = write_motion(tmp_path / "arm.bvh", ["LeftArm"], naive(held_arm())[:, None])
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "free.bvh")
    assert code == 0, err
    assert np.abs(read_bvh(tmp_path / "free.bvh").values).max() > 2000  # it winds
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh", "--range", "-180:180")
    assert code == 0, err
    out = read_bvh(tmp_path / "out.bvh").values
    assert np.abs(out).max() <= 180
    assert rotation_moved(read_bvh(source).values, out) <= ROTATION_TOL_DEG


def test_check_counts_frames_fix_would_move_inside(tmp_path, capsys):
    # Continuous and lock-free: plain check finds nothing; X = 100 on the first branch is
    # outside [-90, 90], its other branch (a + 180, 80, c + 180) is inside [-180, 180].
    angles = np.array([[[10.0, 80.0, 5.0]], [[10.0, 100.0, 5.0]], [[10.0, 100.0, 5.0]]])
    source = write_motion(tmp_path / "a.bvh", ["Arm"], angles)
    (tmp_path / "limits.toml").write_text('[Arm]\nX = [-90, 90]\n')
    code, out, _ = run(capsys, "check", source)
    assert code == 0 and "ok" in out
    code, out, _ = run(capsys, "check", source, "--limits", tmp_path / "limits.toml",
                       "--range", "-180:180")
    assert code == 1
    assert "outside limits  Arm (ZXY): frames 1-2 (fix moves them inside)" in out
    code, out, _ = run(capsys, "check", source, "--limits", tmp_path / "limits.toml",
                       "--range", "-180:180", "--json")
    [summary] = json.loads(out)
    assert summary["needs_fix"] and summary["outside_limits"] == 2
    assert summary["unreachable_limits"] == 0
    [joint] = summary["joint_details"]
    assert joint["outside_limit_frames"] == [1, 2] and joint["unreachable_frames"] == []
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh",
                       "--limits", tmp_path / "limits.toml", "--range=-180:180")
    assert code == 0, err
    np.testing.assert_allclose(read_bvh(tmp_path / "out.bvh").values,
                               [[10, 80, 5], [-170, 80, -175], [-170, 80, -175]])
    code, _, _ = run(capsys, "check", tmp_path / "out.bvh", "--limits",
                     tmp_path / "limits.toml", "--range", "-180:180")
    assert code == 0


def test_impossible_limits_are_reported_not_silently_violated(tmp_path, capsys):
    # Z in [10, 20] and Y in [10, 20]: (0, 30, 0) and its other branch (180, 150, 180) both
    # leave them; frames 0 and 2 fit.
    angles = np.array([[[15.0, 30.0, 15.0]], [[0.0, 30.0, 0.0]], [[15.0, 35.0, 15.0]]])
    source = write_motion(tmp_path / "a.bvh", ["Knee"], angles)
    (tmp_path / "limits.toml").write_text('[Knee]\nZ = [10, 20]\nYrotation = [10, 20]\n')
    code, out, _ = run(capsys, "check", source, "--limits", tmp_path / "limits.toml")
    assert code == 0  # nothing fix could change: not a fixable discontinuity
    assert "cannot meet limits  Knee (ZXY): frames 1 (no equivalent triplet is inside" in out
    code, out, _ = run(capsys, "check", source, "--limits", tmp_path / "limits.toml", "--json")
    [summary] = json.loads(out)
    assert summary["unreachable_limits"] == 1 and summary["outside_limits"] == 1
    assert summary["joint_details"][0]["unreachable_frames"] == [1]
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh",
                       "--limits", tmp_path / "limits.toml")
    assert code == 0, err
    np.testing.assert_array_equal(read_bvh(tmp_path / "out.bvh").values, angles[:, 0])


def test_glob_and_exact_names(tmp_path, capsys):
    # Every joint at X = 100 (outside [-90, 90] where limited): which joints are reported
    # shows which table each one took.
    names = ["LeftKnee", "RightKnee", "LeftArm", "Spine"]
    angles = np.tile([10.0, 100.0, 5.0], (2, len(names), 1))
    source = write_motion(tmp_path / "a.bvh", names, angles)
    (tmp_path / "limits.toml").write_text(
        '["*Knee"]\nX = [-90, 90]\n'
        '["Left*"]\nX = [-180, 180]\n'  # LeftKnee took *Knee (first glob in file order)
        '[RightKnee]\nX = [-180, 180]\n'  # the exact name beats *Knee
        '["?eft[A]rm"]\nX = [-90, 90]\n'  # LeftArm took Left* already
    )
    code, out, _ = run(capsys, "check", source, "--limits", tmp_path / "limits.toml", "--json")
    [summary] = json.loads(out)
    # A joint without limits has no limit keys at all (Spine matches no table).
    reported = {j["name"]: j.get("outside_limit_frames") for j in summary["joint_details"]}
    assert reported == {"LeftKnee": [0, 1], "RightKnee": [], "LeftArm": [], "Spine": None}
    assert code == 1


def test_range_and_file_together_the_file_wins_where_it_names_a_channel(tmp_path, capsys):
    angles = np.array([[[170.0, 10.0, 5.0]], [[-170.0, 10.0, 5.0]]])
    source = write_motion(tmp_path / "a.bvh", ["Arm"], angles)
    code, _, _ = run(capsys, "fix", source, "-o", tmp_path / "plain.bvh")
    assert read_bvh(tmp_path / "plain.bvh").values[1, 0] == 190.0  # unwrapped
    (tmp_path / "limits.toml").write_text('[Arm]\nZrotation = [0, 360]\n')
    for range_, first in (("-180:180", -170.0), ("0:360", 190.0)):
        code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out.bvh",
                           "--range", range_, "--limits", tmp_path / "limits.toml")
        assert code == 0, err
        assert read_bvh(tmp_path / "out.bvh").values[1, 0] == 190.0
        code, _, err = run(capsys, "fix", source, "-o", tmp_path / "only.bvh",
                           "--range", range_)
        assert read_bvh(tmp_path / "only.bvh").values[1, 0] == first


BAD_FILES = [
    (None, "cannot read the limits file"),
    (b"[Knee\nX = [0, 1]\n", "not a valid TOML file"),
    (b"\xff\xfe[Knee]\n", "not a valid TOML file"),
    (b"[Knee]\nX = [170, -10]\n", "Knee.X: expected low <= high"),
    (b"[Knee]\nWrotation = [0, 1]\n", "Knee.Wrotation: unknown channel"),
    (b"[Knee]\nXposition = [0, 1]\n", "Knee.Xposition: unknown channel"),
    (b'[Knee]\nX = ["a", 1]\n', "Knee.X: expected a number of degrees"),
    (b"[Knee]\nX = [true, 1]\n", "Knee.X: expected a number of degrees"),
    (b"[Knee]\nX = [0, 1, 2]\n", "Knee.X: expected [low, high]"),
    (b"[Knee]\nX = [nan, 1]\n", "Knee.X: expected degrees within"),
    (b"[Knee]\nX = [inf, inf]\n", "Knee.X: expected low < inf"),
    (b"[Knee]\nX = [0, 1]\nXrotation = [0, 2]\n", "Knee.Xrotation: the X channel is limited"),
    (b"Knee = [0, 1]\n", "Knee: expected a table"),
    (b"[Left.Knee]\nX = [0, 1]\n", "Left.Knee: expected [low, high]; quote"),
]


@pytest.mark.parametrize("command", ["fix", "check"])
@pytest.mark.parametrize(("content", "words"), BAD_FILES)
def test_bad_limits_file_is_a_usage_error(tmp_path, capsys, command, content, words):
    source = write_motion(tmp_path / "a.bvh", ["Knee"], np.zeros((2, 1, 3)))
    limits = tmp_path / "limits.toml"
    if content is not None:
        limits.write_bytes(content)
    extra = ["-o", tmp_path / "out.bvh"] if command == "fix" else []
    code, out, err = run(capsys, command, source, *extra, "--limits", limits)
    assert code == 2 and out == ""
    assert f"{limits}: " in err and words in err
    assert not (tmp_path / "out.bvh").exists()


@pytest.mark.parametrize("text", ["180", "10:-10", "a:b", "1:2:3", "0:1e9"])
def test_bad_range_is_a_usage_error(tmp_path, capsys, text):
    source = write_motion(tmp_path / "a.bvh", ["Knee"], np.zeros((2, 1, 3)))
    code, _, err = run(capsys, "check", source, f"--range={text}")
    assert code == 2 and "--range" in err and "LOW:HIGH" in err


def test_range_does_not_flip_a_take_after_a_spliced_t_pose(capsys):
    # The committed cgspeed excerpt: a T-pose on frame 0 (a real jump at frame 1), every value
    # inside [-180, 180], nothing to fix: --range must not move the take onto the other branch.
    path = EXCERPT_DIR / "cmu_cgspeed_01_01.bvh"
    assert run(capsys, "check", path)[0] == 0
    code, out, _ = run(capsys, "check", path, "--range", "-180:180", "--json")
    [summary] = json.loads(out)
    assert code == 0 and summary["joint_frames_changed"] == 0 and summary["outside_limits"] == 0


@pytest.mark.parametrize(("text", "expected"), [
    ("-inf:inf", (-np.inf, np.inf)), ("0:inf", (0.0, np.inf)), ("-inf:-10", (-np.inf, -10.0)),
])
def test_range_takes_inf_for_no_limit(tmp_path, capsys, text, expected):
    from eulerfilter.commands.limits import limit_range

    assert limit_range(text) == expected
    angles = np.array([[[170.0, 10.0, 5.0]], [[-170.0, 10.0, 5.0]]])
    source = write_motion(tmp_path / "a.bvh", ["Arm"], angles)
    assert run(capsys, "check", source, "--range", text)[0] == 1  # the wrap is still fixable


@pytest.mark.parametrize("text", ["inf:inf", "-inf:-inf", "nan:10", "10:nan", "inf:-inf"])
def test_range_refuses_nan_and_the_wrong_infinity(capsys, text):
    code, _, err = run(capsys, "check", "x.bvh", f"--range={text}")
    assert code == 2 and "--range" in err
