"""The operators: selection, the status-bar line, undo flags, and no exception into the UI."""

import bpy
import numpy as np
import pytest
from blender_helpers import (
    curves,
    editor,
    key_table,
    key_values,
    naive_values,
    new_armature,
    new_object,
    select_pose_bone,
    step_excess,
)

import eulerfilter.blender
from eulerfilter.blender import operators


@pytest.fixture
def registered(scene):
    eulerfilter.blender.register()
    yield scene
    eulerfilter.blender.unregister()


def _object(scene, mode, name, seed=0):
    ob = new_object(scene, mode, name=name)
    key_values(ob, mode, naive_values(mode, np.random.default_rng(seed)))
    return ob


def _rig(scene):
    ob = new_armature(scene, ["ZXY", "YZX", "QUATERNION"])
    rng = np.random.default_rng(3)
    for i, mode in enumerate(["ZXY", "YZX", "QUATERNION"]):
        name = f"Bone.{i}"
        key_values(ob.pose.bones[name], mode, naive_values(mode, rng), group=name)
    return ob


def _minimal(ob, prefix, mode):
    _, values = key_table(curves(ob, prefix, mode))
    if mode == "QUATERNION":
        return np.einsum("ij,ij->i", values[1:], values[:-1]).min() >= 0
    return step_excess(values, mode).max() < 1e-4


@pytest.mark.parametrize("cls", operators._CLASSES)
def test_operators_are_undoable_and_named_for_their_editor(cls):
    assert cls.bl_options == {"REGISTER", "UNDO"}
    prefix = {"GRAPH": "graph", "ACTION": "action", "OBJECT": "object", "POSE": "pose"}
    assert cls.bl_idname.split(".")[0] == prefix[cls.__name__.split("_OT_")[0]]


def test_object_operator_filters_the_selected_objects(registered, capfd):
    picked = _object(registered, "ZXY", "Picked")
    other = _object(registered, "ZXY", "Other", seed=1)
    _, other_before = key_table(curves(other, "", "ZXY"))
    picked.select_set(True)
    bpy.context.view_layer.objects.active = picked
    assert bpy.ops.object.eulerfilter_filter() == {"FINISHED"}
    assert _minimal(picked, "", "ZXY")
    np.testing.assert_array_equal(key_table(curves(other, "", "ZXY"))[1], other_before)
    out = capfd.readouterr().out
    assert "1 rotation filtered, " in out and " keys changed, 0 keys added" in out


def test_pose_operator_filters_the_selected_bones_only(registered):
    ob = _rig(registered)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="POSE")
    for pb in ob.pose.bones:
        select_pose_bone(pb, pb.name != "Bone.1")
    _, untouched = key_table(curves(ob, 'pose.bones["Bone.1"].', "YZX"))
    assert bpy.ops.pose.eulerfilter_filter() == {"FINISHED"}
    assert _minimal(ob, 'pose.bones["Bone.0"].', "ZXY")
    assert _minimal(ob, 'pose.bones["Bone.2"].', "QUATERNION")
    np.testing.assert_array_equal(
        key_table(curves(ob, 'pose.bones["Bone.1"].', "YZX"))[1], untouched)


@pytest.mark.parametrize(("area", "ui_type", "op"), [
    ("GRAPH_EDITOR", None, "graph"), ("DOPESHEET_EDITOR", "DOPESHEET", "action")])
def test_curve_operators_filter_the_selected_curves(registered, area, ui_type, op):
    ob = _rig(registered)
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    for pb in ob.pose.bones:
        select_pose_bone(pb, True)  # the editors show the channels of selected bones only
    for i, mode in enumerate(["ZXY", "YZX", "QUATERNION"]):
        for fc in curves(ob, f'pose.bones["Bone.{i}"].', mode):
            fc.select = i == 1 and fc.array_index == 2  # one curve of Bone.1's rotation
            fc.group.select = False
    _, untouched = key_table(curves(ob, 'pose.bones["Bone.0"].', "ZXY"))
    with editor(area, ui_type):
        assert getattr(bpy.ops, op).eulerfilter_filter() == {"FINISHED"}
    assert _minimal(ob, 'pose.bones["Bone.1"].', "YZX")
    np.testing.assert_array_equal(
        key_table(curves(ob, 'pose.bones["Bone.0"].', "ZXY"))[1], untouched)


def test_curve_operator_is_greyed_out_without_selected_curves(registered):
    ob = _object(registered, "ZXY", "Plain")
    ob.select_set(True)
    for fc in curves(ob, "", "ZXY"):
        fc.select = fc.group.select = False
    with editor("GRAPH_EDITOR"):
        assert not bpy.ops.graph.eulerfilter_filter.poll()


@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_convert_operators(registered, mode):
    ob = _rig(registered)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="POSE")
    for pb in ob.pose.bones:
        select_pose_bone(pb, pb.name == "Bone.0")
    assert bpy.ops.pose.eulerfilter_convert_rotation_mode(mode=mode) == {"FINISHED"}
    assert [pb.rotation_mode for pb in ob.pose.bones] == [mode, "YZX", "QUATERNION"]
    assert _minimal(ob, 'pose.bones["Bone.0"].', mode)
    bpy.ops.object.mode_set(mode="OBJECT")
    ob.select_set(True)
    assert bpy.ops.object.eulerfilter_convert_rotation_mode(mode=mode) == {"FINISHED"}
    assert {pb.rotation_mode for pb in ob.pose.bones} == {mode}


def test_read_only_data_is_a_warning_not_an_exception(registered, tmp_path, capfd):
    _object(registered, "ZXY", "Target")
    path = str(tmp_path / "library.blend")
    bpy.data.libraries.write(path, {bpy.data.objects["Target"]})
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with bpy.data.libraries.load(path, link=True) as (_, target):
        target.objects = ["Target"]
    ob = target.objects[0]
    bpy.context.scene.collection.objects.link(ob)
    ob.select_set(True)
    assert bpy.ops.object.eulerfilter_filter() == {"CANCELLED"}
    assert "Warning: 0 rotations filtered" in capfd.readouterr().out


def test_an_unexpected_error_becomes_an_error_report(registered, monkeypatch):
    ob = _object(registered, "ZXY", "Picked")
    ob.select_set(True)

    def broken(*args, **kwargs):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(operators, "euler_filter", broken)
    # bpy.ops turns an operator's ERROR report into a RuntimeError for Python callers; in
    # the UI it is the red status-bar line. The operator itself did not raise.
    with pytest.raises(RuntimeError, match="eulerfilter: ZeroDivisionError: boom"):
        bpy.ops.object.eulerfilter_filter()


def test_menus_draw_the_operators(registered):
    drawn = []

    class Layout:
        operator_context = "EXEC_DEFAULT"

        def separator(self):
            pass

        def operator(self, idname):
            drawn.append(idname)

    class Menu:
        layout = Layout()

    class Context:
        mode = "POSE"

    for _, draw in operators._MENUS:
        draw(Menu(), Context())
    assert drawn == ["graph.eulerfilter_filter", "action.eulerfilter_filter",
                     "pose.eulerfilter_filter", "pose.eulerfilter_convert_rotation_mode"]
    for idname in drawn:
        module, name = idname.split(".")
        assert getattr(getattr(bpy.ops, module), name).idname()


class _RecordingLayout:
    """Stands in for a UILayout: records the submenus drawn, accepts every other call."""

    def __init__(self, menus):
        object.__setattr__(self, "menus", menus)

    def menu(self, name, *args, **kwargs):
        self.menus.append(name)

    def __getattr__(self, name):
        return lambda *args, **kwargs: self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.mark.parametrize(("header", "area", "ui_type", "mode", "ours"), [
    ("GRAPH_MT_editor_menus", "GRAPH_EDITOR", None, "OBJECT", 0),
    ("DOPESHEET_MT_editor_menus", "DOPESHEET_EDITOR", "DOPESHEET", "OBJECT", 1),
    ("VIEW3D_MT_object", "VIEW_3D", None, "OBJECT", 2),
    ("VIEW3D_MT_pose", "VIEW_3D", None, "POSE", 2),
])
def test_the_menus_we_extend_are_the_ones_this_blender_shows(scene, header, area, ui_type,
                                                             mode, ours):
    # Blender's own menu code for this series (Graph Editor and Dope Sheet headers, Object
    # and Pose menus) must draw the submenu the operators are appended to.
    new_armature(scene, ["ZXY"])
    bpy.ops.object.mode_set(mode=mode)
    menus = []

    class Menu:
        layout = _RecordingLayout(menus)

    with editor(area, ui_type):
        getattr(bpy.types, header).draw(Menu(), bpy.context)
    assert operators._MENUS[ours][0] in menus, menus
