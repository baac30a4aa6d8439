"""Bad input: a clear report, nothing changed, and errors that name the parameter."""

import bpy
import numpy as np
import pytest
from blender_helpers import (
    LAYERED,
    action_curves,
    curves,
    key_table,
    key_values,
    naive_values,
    new_armature,
    new_object,
)

from eulerfilter.blender import convert_rotation_mode, euler_filter


def _all_values(ob):
    anim = ob.animation_data
    if anim is None or anim.action is None:
        return []
    return [tuple(kp.co) + tuple(kp.handle_left) + tuple(kp.handle_right)
            for fc in action_curves(anim.action) for kp in fc.keyframe_points]


def test_object_without_animation(scene):
    ob = new_object(scene, "ZXY")
    report = euler_filter(ob)
    assert report.skipped == ["Target: no animation"] and not report.changed
    assert report.summary() == ("0 rotations filtered, 0 keys changed, 0 keys added, "
                                "1 skipped (Target: no animation)")


def test_object_with_only_location_keys(scene):
    ob = new_object(scene, "ZXY")
    ob.keyframe_insert("location", frame=1)
    report = euler_filter(ob)
    assert report.skipped == ["Target: no rotation curves"] and not report.changed


def test_curve_with_one_key(scene):
    ob = new_object(scene, "ZXY")
    ob.rotation_euler = (3.0, 2.0, -3.0)
    ob.keyframe_insert("rotation_euler", frame=1)
    before = _all_values(ob)
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): 1 key(s), nothing to filter"]
    assert _all_values(ob) == before


def _flipped(scene, mode="ZXY"):
    ob = new_object(scene, mode)
    key_values(ob, mode, naive_values(mode, np.random.default_rng(1)))
    return ob


def test_locked_curve_is_reported_and_nothing_changes(scene):
    ob = _flipped(scene)
    curves(ob, "", "ZXY")[1].lock = True
    before = _all_values(ob)
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): F-curve rotation_euler[1] is locked"]
    assert _all_values(ob) == before and not report.changed


def test_locked_group_is_reported(scene):
    ob = _flipped(scene)
    curves(ob, "", "ZXY")[0].group.lock = True
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): F-curve rotation_euler[0] is locked"]


def test_curve_with_modifier_is_reported(scene):
    ob = _flipped(scene)
    curves(ob, "", "ZXY")[2].modifiers.new("NOISE")
    before = _all_values(ob)
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): F-curve rotation_euler[2] has modifiers "
                              "(the keys are not the evaluated values)"]
    assert _all_values(ob) == before


def test_axis_angle_is_left_alone(scene):
    ob = new_object(scene, "AXIS_ANGLE")
    for t, angle in [(1, 0.5), (2, 0.5 + 2 * np.pi)]:
        ob.rotation_axis_angle = (angle, 0.0, 0.0, 1.0)
        ob.keyframe_insert("rotation_axis_angle", frame=t)
    before = _all_values(ob)
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): AXIS_ANGLE left alone"]
    assert _all_values(ob) == before


def test_animated_rotation_mode_is_reported(scene):
    ob = _flipped(scene)
    ob.keyframe_insert("rotation_mode", frame=1)
    before = _all_values(ob)
    report = euler_filter(ob)
    assert report.skipped == ["Target (active action): the rotation mode is animated"]
    assert _all_values(ob) == before


@pytest.fixture
def linked(scene, tmp_path):
    """An animated object linked from another .blend file (read-only data)."""
    _flipped(scene)
    path = str(tmp_path / "library.blend")
    bpy.data.libraries.write(path, {bpy.data.objects["Target"]})
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with bpy.data.libraries.load(path, link=True) as (source, target):
        target.objects = ["Target"]
    ob = target.objects[0]
    bpy.context.scene.collection.objects.link(ob)
    return ob


def test_linked_object_is_reported_and_nothing_changes(linked):
    assert linked.library is not None
    before = _all_values(linked)
    report = euler_filter(linked)
    assert len(report.skipped) == 1
    assert report.skipped[0].startswith("Target (active action): object linked from library")
    assert _all_values(linked) == before and not report.changed


def test_linked_object_is_not_converted(linked):
    report = convert_rotation_mode(linked, "XYZ")
    assert report.skipped == ["Target: object is linked or not editable"]
    assert linked.rotation_mode == "ZXY"


def test_linked_action_on_a_local_object(linked, scene):
    ob = new_object(bpy.context.scene, "ZXY", name="Local")
    ob.animation_data_create()
    ob.animation_data.action = linked.animation_data.action
    if LAYERED:  # 4.4+: the object animates through the action's slot for the linked object
        ob.animation_data.action_slot = linked.animation_data.action_slot
    before = _all_values(ob)
    report = euler_filter(ob)
    assert len(report.skipped) == 1
    assert "action 'TargetAction' linked from library" in report.skipped[0]
    assert _all_values(ob) == before


def test_not_an_object():
    with pytest.raises(TypeError, match="obj: expected a bpy.types.Object, got str"):
        euler_filter("Cube")


def test_unknown_bone(scene):
    ob = new_armature(scene, ["XYZ"])
    with pytest.raises(ValueError, match="bones: no pose bone named 'Arm' in object 'Rig'"):
        euler_filter(ob, bones=["Arm"])


def test_bones_on_an_object_without_pose(scene):
    with pytest.raises(ValueError, match="bones: object 'Target' has no pose bones"):
        euler_filter(new_object(scene, "XYZ"), bones=["Arm"])


def test_bones_must_be_a_list(scene):
    ob = new_armature(scene, ["XYZ"])
    with pytest.raises(TypeError, match="bones: expected a list of bone names"):
        euler_filter(ob, bones="Bone.0")


@pytest.mark.parametrize("mode", ["AXIS_ANGLE", "xyz", "Quaternion"])
def test_bad_new_mode(scene, mode):
    with pytest.raises(ValueError, match=f"new_mode: expected one of XYZ, .*QUATERNION, AUTO; "
                                         f"got {mode!r}"):
        convert_rotation_mode(new_object(scene, "XYZ"), mode)


def test_filter_twice_changes_nothing_the_second_time(scene):
    ob = _flipped(scene, "YXZ")
    assert euler_filter(ob).changed
    _, once = key_table(curves(ob, "", "YXZ"))
    report = euler_filter(ob)
    _, twice = key_table(curves(ob, "", "YXZ"))
    np.testing.assert_array_equal(twice, once)
    assert report.rotations == 0 and report.keys_changed == 0 and report.skipped == []


def test_zero_quaternion_key_is_reported_and_nothing_changes(scene):
    ob = new_object(scene, "QUATERNION")
    key_values(ob, "QUATERNION", [(1, 0, 0, 0), (0, 0, 0, 0), (-1, 0, 0, 0)], frames=[1, 2, 3])
    before = _all_values(ob)
    report = euler_filter(ob)
    assert len(report.skipped) == 1
    assert report.skipped[0].startswith("Target (active action): quat")
    assert "index 1" in report.skipped[0]
    assert _all_values(ob) == before


def test_non_finite_key_is_reported_by_convert_and_nothing_changes(scene):
    ob = _flipped(scene)
    curves(ob, "", "ZXY")[0].keyframe_points[5].co[1] = float("nan")
    before = _all_values(ob)
    report = convert_rotation_mode(ob, "QUATERNION")
    assert len(report.skipped) == 1 and report.skipped[0].startswith("Target (active action): ")
    assert "finite" in report.skipped[0]
    assert ob.rotation_mode == "ZXY" and not report.changed
    assert str(_all_values(ob)) == str(before)  # NaN != NaN, so compare the text
