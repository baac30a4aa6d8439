"""convert_rotation_mode: same rotation at every key, continuous curves, the mode set."""

import math

import numpy as np
import pytest
from blender_helpers import (
    ALL_MODES,
    EULER_MODES,
    FRAMES,
    angle_between,
    curves,
    key_table,
    key_values,
    naive_values,
    new_armature,
    new_object,
    owner_matrices,
    step_excess,
)

from eulerfilter.blender import convert_rotation_mode


def _continuous(ob, prefix, mode):
    _, values = key_table(curves(ob, prefix, mode))
    if mode == "QUATERNION":
        return np.einsum("ij,ij->i", values[1:], values[:-1]).min() >= 0
    return step_excess(values, mode).max() < 1e-4


def _assert_same_pose(before, after):
    errors = [angle_between(b, a) for b, a in zip(before, after, strict=True)]
    assert max(errors) < 1e-5


@pytest.mark.parametrize(("old_mode", "new_mode"),
                         [(a, b) for a in ALL_MODES for b in ALL_MODES if a != b])
def test_convert_object_keeps_the_pose_at_every_key(scene, old_mode, new_mode):
    ob = new_object(scene, old_mode)
    key_values(ob, old_mode, naive_values(old_mode, np.random.default_rng(6)))
    before = owner_matrices(ob, scene, FRAMES)
    report = convert_rotation_mode(ob, new_mode)
    assert ob.rotation_mode == new_mode
    assert report.rotations == 1 and report.keys_changed == FRAMES.size * (
        4 if new_mode == "QUATERNION" else 3)
    frames, _ = key_table(curves(ob, "", new_mode))
    np.testing.assert_array_equal(frames, FRAMES)
    _assert_same_pose(before, owner_matrices(ob, scene, FRAMES))
    assert _continuous(ob, "", new_mode)
    if (new_mode == "QUATERNION") != (old_mode == "QUATERNION"):
        assert all(fc is None for fc in curves(ob, "", old_mode))


@pytest.mark.parametrize("new_mode", ["XYZ", "QUATERNION"])
def test_convert_bones_in_mixed_modes(scene, new_mode):
    modes = ["ZXY", "YXZ", "QUATERNION", "ZYX"]
    ob = new_armature(scene, modes)
    rng = np.random.default_rng(8)
    for i, mode in enumerate(modes):
        key_values(ob.pose.bones[f"Bone.{i}"], mode, naive_values(mode, rng), group=f"Bone.{i}")
    before = {pb.name: owner_matrices(pb, scene, FRAMES) for pb in ob.pose.bones}
    report = convert_rotation_mode(ob, new_mode, bones=["Bone.0", "Bone.1", "Bone.2"],
                                   include_object=False)
    assert [pb.rotation_mode for pb in ob.pose.bones][:3] == [new_mode] * 3
    assert ob.pose.bones["Bone.3"].rotation_mode == "ZYX" and ob.rotation_mode == "XYZ"
    assert report.rotations == sum(m != new_mode for m in modes[:3])
    for i, pb in enumerate(ob.pose.bones):
        _assert_same_pose(before[pb.name], owner_matrices(pb, scene, FRAMES))
        mode = new_mode if i < 3 else "ZYX"
        fcs = curves(ob, f'pose.bones["Bone.{i}"].', mode)
        assert all(fc.group.name == pb.name for fc in fcs)
        if i < 3 and modes[i] != new_mode:  # a bone already in new_mode is left as it is
            assert _continuous(ob, f'pose.bones["Bone.{i}"].', mode)


def test_convert_from_axis_angle(scene):
    ob = new_object(scene, "AXIS_ANGLE")
    for t in FRAMES:
        ob.rotation_axis_angle = (0.2 * t, math.sin(t), 1.0, math.cos(0.1 * t))
        ob.keyframe_insert("rotation_axis_angle", frame=float(t))
    before = owner_matrices(ob, scene, FRAMES)
    convert_rotation_mode(ob, "ZXY")
    _assert_same_pose(before, owner_matrices(ob, scene, FRAMES))
    assert _continuous(ob, "", "ZXY")


def test_convert_keys_on_the_union_of_frames(scene):
    ob = new_object(scene, "YZX")
    naive = naive_values("YZX", np.random.default_rng(12))
    for axis, step in enumerate([1, 2, 5]):
        for t in FRAMES[::step]:
            ob.rotation_euler[axis] = naive[t - 1, axis]
            ob.keyframe_insert("rotation_euler", index=axis, frame=float(t))
    before = owner_matrices(ob, scene, FRAMES)
    convert_rotation_mode(ob, "QUATERNION")
    frames, _ = key_table(curves(ob, "", "QUATERNION"))
    np.testing.assert_array_equal(frames, FRAMES)
    _assert_same_pose(before, owner_matrices(ob, scene, FRAMES))


def test_convert_unanimated_object_converts_the_static_value(scene):
    ob = new_object(scene, "ZXY")
    ob.rotation_euler = (0.3, -1.2, 2.5)
    before = owner_matrices(ob, scene, [1])
    report = convert_rotation_mode(ob, "QUATERNION")
    assert report.rotations == 1 and report.keys_changed == 0
    assert ob.rotation_mode == "QUATERNION"
    _assert_same_pose(before, owner_matrices(ob, scene, [1]))


def test_inactive_curves_of_the_new_kind_are_replaced(scene):
    ob = new_object(scene, "ZXY")
    key_values(ob, "ZXY", naive_values("ZXY", np.random.default_rng(13)))
    ob.rotation_quaternion = (0.0, 1.0, 0.0, 0.0)  # stray keys, unused in ZXY mode
    ob.keyframe_insert("rotation_quaternion", frame=50)
    before = owner_matrices(ob, scene, FRAMES)
    report = convert_rotation_mode(ob, "QUATERNION")
    assert report.notes == ["Target: replaced 4 unused rotation_quaternion curves"]
    _assert_same_pose(before, owner_matrices(ob, scene, FRAMES))


def test_convert_to_the_same_mode_changes_nothing(scene):
    ob = new_object(scene, "ZXY")
    key_values(ob, "ZXY", naive_values("ZXY", np.random.default_rng(14)))
    _, before = key_table(curves(ob, "", "ZXY"))
    report = convert_rotation_mode(ob, "ZXY")
    assert not report.changed and report.notes == ["Target: already ZXY"]
    np.testing.assert_array_equal(key_table(curves(ob, "", "ZXY"))[1], before)


def test_convert_with_nla_strips_says_they_are_left_alone(scene):
    ob = new_object(scene, "ZXY")
    key_values(ob, "ZXY", naive_values("ZXY", np.random.default_rng(15)))
    ob.animation_data.nla_tracks.new().strips.new("walk", 1, ob.animation_data.action)
    report = convert_rotation_mode(ob, "XYZ")
    assert report.notes == ["Target: NLA strips left alone (their curves keep the old mode)"]


@pytest.mark.parametrize("mode", EULER_MODES)
def test_blender_setting_the_mode_does_not_convert_the_animation(scene, mode):
    # The problem convert_rotation_mode solves: Blender converts the static value only.
    ob = new_object(scene, "QUATERNION")
    key_values(ob, "QUATERNION", naive_values("QUATERNION", np.random.default_rng(16)))
    before = owner_matrices(ob, scene, FRAMES)
    ob.rotation_mode = mode
    errors = [angle_between(b, a) for b, a in
              zip(before, owner_matrices(ob, scene, FRAMES), strict=True)]
    assert max(errors) > 0.5


def _all_keys(ob):
    """Every key of the object's active action: {(data_path, index): [(frame, value), ...]}."""
    from blender_helpers import action_curves

    anim = ob.animation_data
    slot = anim.action_slot if hasattr(anim, "action_slot") else None
    return {(fc.data_path, fc.array_index): [tuple(p.co) for p in fc.keyframe_points]
            for fc in action_curves(anim.action, slot)}


@pytest.mark.parametrize("function", ["convert", "filter"])
def test_naming_bones_touches_only_those_bones(scene, function):
    # The armature object is animated too, in ZXY with flips: a call that names bones must
    # leave its mode and its curves alone (it used to convert the object as well).
    from eulerfilter.blender import euler_filter

    ob = new_armature(scene, ["ZXY", "YXZ"])
    ob.rotation_mode = "ZXY"
    rng = np.random.default_rng(11)
    key_values(ob, "ZXY", naive_values("ZXY", rng), group="Object Transforms")
    for i, mode in enumerate(["ZXY", "YXZ"]):
        key_values(ob.pose.bones[f"Bone.{i}"], mode, naive_values(mode, rng), group=f"Bone.{i}")
    before = _all_keys(ob)
    if function == "convert":
        report = convert_rotation_mode(ob, "QUATERNION", bones=["Bone.0"])
    else:
        report = euler_filter(ob, bones=["Bone.0"])
    assert report.rotations == 1  # the bone named, and nothing else
    after = _all_keys(ob)
    untouched = [key for key in before if not key[0].startswith('pose.bones["Bone.0"]')]
    assert untouched and all(after[key] == before[key] for key in untouched)
    assert ob.rotation_mode == "ZXY" and ob.pose.bones["Bone.1"].rotation_mode == "YXZ"
    assert ob.pose.bones["Bone.0"].rotation_mode == ("QUATERNION" if function == "convert"
                                                     else "ZXY")
    # Asking for the object as well still works.
    kwargs = {"bones": ["Bone.1"], "include_object": True}
    if function == "convert":
        report = convert_rotation_mode(ob, "XYZ", **kwargs)
        assert ob.rotation_mode == "XYZ" and ob.pose.bones["Bone.1"].rotation_mode == "XYZ"
    else:
        report = euler_filter(ob, **kwargs)
    assert report.rotations == 2


def _arm_near_lock(frames=40):
    """Keys (ZXY mode, radians, by axis X, Y, Z) of an arm raised to 85 degrees about X: ZXY's
    middle angle (X) comes within 5 degrees of lock; in XZY it stays far from it."""
    t = np.linspace(0.0, 1.0, frames)
    x = np.deg2rad(85.0) * np.sin(0.5 * np.pi * t)
    y = np.deg2rad(20.0) * np.sin(2 * np.pi * t)
    z = np.deg2rad(-15.0) * t
    return np.column_stack([x, y, z])


def test_auto_gives_a_rotation_near_lock_the_order_farthest_from_it(scene):
    ob = new_object(scene, "ZXY")
    values = _arm_near_lock()
    frames = np.arange(1, len(values) + 1)
    for frame, value in zip(frames, values, strict=True):
        ob.rotation_euler = value
        ob.keyframe_insert("rotation_euler", frame=int(frame))
    before = owner_matrices(ob, scene, frames)
    report = convert_rotation_mode(ob, "AUTO")
    assert ob.rotation_mode != "ZXY" and report.rotations == 1
    assert any("ZXY ->" in note for note in report.notes)
    _assert_same_pose(before, owner_matrices(ob, scene, frames))
    # Independently: the new mode's middle axis stays farther from lock than ZXY's did.
    matrices = owner_matrices(ob, scene, frames)

    def clearance(mode):
        rows = {"X": 0, "Y": 1, "Z": 2}
        first, last = rows[mode[0]], rows[mode[2]]
        # mode "ABC" is R = RC @ RB @ RA (extrinsic): sin(middle angle) = +-R[last, first]
        sine = np.abs([m[last][first] for m in matrices])
        return 90.0 - np.rad2deg(np.arcsin(np.clip(sine, 0, 1))).max()

    assert clearance(ob.rotation_mode) >= clearance("ZXY") + 5.0


def test_auto_keeps_a_mode_that_no_order_beats_by_5_degrees(scene):
    ob = new_object(scene, "XYZ")
    for frame, value in enumerate([(0.1, 0.2, 0.3), (0.2, 0.1, 0.0)], start=1):
        ob.rotation_euler = value
        ob.keyframe_insert("rotation_euler", frame=frame)
    report = convert_rotation_mode(ob, "AUTO")
    assert ob.rotation_mode == "XYZ" and report.rotations == 0
    assert any("XYZ kept" in note for note in report.notes)
