"""Keys on different frames per curve, Bezier handles, frame ranges and NLA strips."""

import math

import bpy
import numpy as np
import pytest
from blender_helpers import (
    LAYERED,
    action_curves,
    angle_between,
    curves,
    evaluate,
    find_curves_of,
    key_table,
    key_values,
    matrix_of,
    naive_values,
    new_object,
    step_excess,
)

from eulerfilter.blender import channels, euler_filter

PI = math.pi


def test_curves_keyed_on_different_frames_get_keys_on_the_union(scene):
    ob = new_object(scene, "ZXY")
    frames = np.arange(1, 61, dtype=float)
    naive = naive_values("ZXY", np.random.default_rng(5), frames)
    own_frames = [np.append(frames, 10.5), frames[::3], frames[::2]]
    for axis, keyed in enumerate(own_frames):
        for t in keyed:
            ob.rotation_euler[axis] = np.interp(t, frames, naive[:, axis])
            ob.keyframe_insert("rotation_euler", index=axis, frame=float(t))
    union = np.union1d(own_frames[0], np.union1d(own_frames[1], own_frames[2]))
    before = evaluate(curves(ob, "", "ZXY"), union)
    report = euler_filter(ob)
    keyed, after = key_table(curves(ob, "", "ZXY"))
    np.testing.assert_array_equal(keyed, union)
    assert report.keys_added == sum(union.size - f.size for f in own_frames) > 0
    errors = [angle_between(matrix_of(b, "ZXY"), matrix_of(a, "ZXY"))
              for b, a in zip(before, after, strict=True)]
    assert max(errors) < 1e-5
    assert step_excess(before, "ZXY").max() > 1.0
    assert step_excess(after, "ZXY").max() < 1e-4


def test_a_missing_curve_of_the_rotation_is_created(scene):
    ob = new_object(scene, "ZXY")  # middle angle X
    ob.rotation_euler = (0.0, 0.4, 0.0)  # Y is not animated: this value holds at every frame
    # Keys of X and Z only; frame 2 is the other branch of (0.2, 0.4, 0.3) in all but Y,
    # which only a keyed Y can represent: pi + 0.4.
    for t, (rx, rz) in [(1, (0.1, 0.2)), (2, (math.pi - 0.2, 0.3 + math.pi)), (3, (0.3, 0.4))]:
        ob.rotation_euler[0], ob.rotation_euler[2] = rx, rz
        ob.keyframe_insert("rotation_euler", index=0, frame=t)
        ob.keyframe_insert("rotation_euler", index=2, frame=t)
    fx, _, fz = curves(ob, "", "ZXY")
    before = [(fx.evaluate(t), 0.4, fz.evaluate(t)) for t in (1, 2, 3)]
    report = euler_filter(ob)
    keyed, after = key_table(curves(ob, "", "ZXY"))
    np.testing.assert_array_equal(keyed, [1, 2, 3])
    assert report.keys_added == 3
    errors = [angle_between(matrix_of(b, "ZXY"), matrix_of(a, "ZXY"))
              for b, a in zip(before, after, strict=True)]
    assert max(errors) < 1e-5
    assert step_excess(after, "ZXY").max() < 1e-4
    assert step_excess(np.array(before), "ZXY").max() > 1.0


def _free_keys(ob, values, frames):
    for axis in range(3):
        fc = curves(ob, "", ob.rotation_mode)[axis] if ob.animation_data else None
        for t, v in zip(frames, values[:, axis], strict=True):
            ob.rotation_euler[axis] = v
            ob.keyframe_insert("rotation_euler", index=axis, frame=t)
        fc = curves(ob, "", ob.rotation_mode)[axis]
        for i, kp in enumerate(fc.keyframe_points):
            kp.handle_left_type = kp.handle_right_type = "FREE"
            kp.handle_left = (kp.co[0] - 0.3, kp.co[1] - 0.05 * (i + 1))
            kp.handle_right = (kp.co[0] + 0.4, kp.co[1] + 0.07 * (axis + 1))
        fc.update()


def test_handles_follow_a_branch_change_and_a_whole_turn(scene):
    ob = new_object(scene, "ZXY")  # sequence zxy: (rz, rx, ry); the middle angle is X
    values = np.array([
        [0.1, 0.2, 0.3],
        [PI - 0.15, 0.25 + PI, 0.35 + PI],  # other branch of (0.15, 0.25, 0.35)
        [0.2, 0.3, 0.4 + 2 * PI],  # Z one turn off
    ])
    _free_keys(ob, values, [1.0, 2.0, 3.0])
    old = [[(tuple(kp.handle_left), tuple(kp.co), tuple(kp.handle_right))
            for kp in fc.keyframe_points] for fc in curves(ob, "", "ZXY")]
    euler_filter(ob)
    expected_values = np.array([[0.1, 0.2, 0.3], [0.15, 0.25, 0.35], [0.2, 0.3, 0.4]])
    for axis, fc in enumerate(curves(ob, "", "ZXY")):
        for i, kp in enumerate(fc.keyframe_points):
            (lx, ly), (x, y), (rx, ry) = old[axis][i]
            new = expected_values[i, axis]
            assert kp.co[1] == pytest.approx(new, abs=1e-6)
            reflected = axis == 0 and i == 1  # the middle angle at the branch change
            sign = -1.0 if reflected else 1.0
            assert tuple(kp.handle_left) == pytest.approx((lx, new + sign * (ly - y)), abs=1e-6)
            assert tuple(kp.handle_right) == pytest.approx((rx, new + sign * (ry - y)), abs=1e-6)
            assert kp.handle_left_type == kp.handle_right_type == "FREE"


def test_quaternion_handles_are_negated_with_their_key(scene):
    ob = new_object(scene, "QUATERNION")
    quats = np.array([[1.0, 0, 0, 0], [-0.99, -0.1, 0, 0], [0.98, 0.2, 0, 0]])
    key_values(ob, "QUATERNION", quats, frames=[1, 2, 3])
    fcs = curves(ob, "", "QUATERNION")
    for fc in fcs:
        kp = fc.keyframe_points[1]
        kp.handle_left_type = kp.handle_right_type = "FREE"
        kp.handle_left = (1.6, kp.co[1] + 0.01)
        kp.handle_right = (2.5, kp.co[1] - 0.02)
    euler_filter(ob)
    for component, fc in enumerate(fcs):
        kp = fc.keyframe_points[1]
        assert kp.co[1] == pytest.approx(-quats[1, component], abs=1e-7)
        assert kp.handle_left[1] == pytest.approx(kp.co[1] - 0.01, abs=1e-6)
        assert kp.handle_right[1] == pytest.approx(kp.co[1] + 0.02, abs=1e-6)


def test_frame_range_changes_only_keys_inside(scene):
    ob = new_object(scene, "YZX")
    naive = naive_values("YZX", np.random.default_rng(2))
    key_values(ob, "YZX", naive)
    _, before = key_table(curves(ob, "", "YZX"))
    euler_filter(ob, frame_range=(30, 80))
    _, after = key_table(curves(ob, "", "YZX"))
    inside = slice(29, 80)  # frames 30..80 are rows 29..79
    np.testing.assert_array_equal(after[:29], before[:29])
    np.testing.assert_array_equal(after[80:], before[80:])
    np.testing.assert_array_equal(after[29], before[29])
    assert step_excess(after[inside], "YZX").max() < 1e-4
    assert step_excess(before[inside], "YZX").max() > 1.0


@pytest.mark.parametrize("bad", [(5, 1), (1, float("nan"))])
def test_bad_frame_range(scene, bad):
    ob = new_object(scene, "XYZ")
    with pytest.raises(ValueError, match="frame_range: expected finite start <= end"):
        euler_filter(ob, frame_range=bad)


def test_frame_range_must_be_a_pair(scene):
    with pytest.raises(TypeError, match="frame_range: expected \\(start, end\\) numbers"):
        euler_filter(new_object(scene, "XYZ"), frame_range=3)


def _nla_scene(scene):
    ob = new_object(scene, "ZXY")
    rng = np.random.default_rng(9)
    key_values(ob, "ZXY", naive_values("ZXY", rng))
    pushed = ob.animation_data.action
    track = ob.animation_data.nla_tracks.new()
    track.strips.new("walk", 1, pushed)
    ob.animation_data.action = None
    key_values(ob, "ZXY", naive_values("ZXY", rng))
    return ob, pushed


def _values(action):
    return [kp.co[1] for fc in action_curves(action) for kp in fc.keyframe_points]


def test_nla_strips_are_left_alone_by_default(scene):
    ob, pushed = _nla_scene(scene)
    strip_values = _values(pushed)
    report = euler_filter(ob)
    assert report.rotations == 1
    assert _values(pushed) == strip_values
    assert report.notes == ["Target: NLA strips left alone"]


def test_nla_strips_are_filtered_when_asked(scene):
    ob, pushed = _nla_scene(scene)
    strip_values = _values(pushed)
    report = euler_filter(ob, include_nla=True)
    assert report.rotations == 2
    assert _values(pushed) != strip_values
    strip = ob.animation_data.nla_tracks[0].strips[0]
    slot = strip.action_slot if LAYERED else None
    _, after = key_table(find_curves_of(pushed, slot, "rotation_euler", 3))
    assert step_excess(after, "ZXY").max() < 1e-4


def test_the_action_api_of_this_blender(scene):
    # Which API holds the curves depends on the series, and the module must pick the right
    # one: 4.2 has only action.fcurves; 4.4/4.5 the layered API plus action.fcurves as a view
    # of the first slot (both must agree on what was written); 5.x the layered API only.
    ob = new_object(scene, "XZY")
    key_values(ob, "XZY", naive_values("XZY", np.random.default_rng(4)))
    euler_filter(ob)
    action = ob.animation_data.action
    assert channels.is_layered(action) == LAYERED
    written = [[kp.co[1] for kp in fc.keyframe_points] for fc in curves(ob, "", "XZY")]
    assert step_excess(np.array(written).T, "XZY").max() < 1e-4
    if bpy.app.version < (4, 4):
        assert not hasattr(action, "layers") and not hasattr(ob.animation_data, "action_slot")
        assert [fc.data_path for fc in action.fcurves] == ["rotation_euler"] * 3
    elif bpy.app.version < (5, 0):
        legacy = [[kp.co[1] for kp in fc.keyframe_points] for fc in action.fcurves]
        assert legacy == written
    else:
        assert not hasattr(bpy.types.Action, "fcurves")
        assert len(action.layers) == 1 and len(action.slots) == 1
