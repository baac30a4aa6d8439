"""Blender's own Graph Editor filter (graph.euler_filter) against eulerfilter's, on the
same data: Blender's treats every triplet as XYZ and so changes the pose of other modes.

If one of the "Blender gets it wrong" tests starts failing, Blender has fixed its filter.
"""

import math

import bpy
import numpy as np
import pytest
from blender_helpers import (
    FRAMES,
    angle_between,
    curves,
    editor,
    evaluate,
    key_table,
    key_values,
    matrix_of,
    naive_values,
    new_object,
    step_excess,
)

from eulerfilter.blender import euler_filter


def _keyed(scene, mode):
    ob = new_object(scene, mode)
    key_values(ob, mode, naive_values(mode, np.random.default_rng(11)))
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    for fc in curves(ob, "", mode):
        fc.select = True
    return ob


def _pose_errors(before, after, mode):
    return np.array([angle_between(matrix_of(b, mode), matrix_of(a, mode))
                     for b, a in zip(before, after, strict=True)])


def _blender_filter():
    with editor("GRAPH_EDITOR"):
        return bpy.ops.graph.euler_filter()


@pytest.mark.parametrize("mode", ["ZXY", "YXZ"])
def test_blenders_filter_changes_the_pose_of_non_xyz_rotations(scene, mode):
    ob = _keyed(scene, mode)
    _, before = key_table(curves(ob, "", mode))
    assert _blender_filter() == {"FINISHED"}
    _, after = key_table(curves(ob, "", mode))
    errors = _pose_errors(before, after, mode)
    print(f"Blender's graph.euler_filter on {mode}: {np.count_nonzero(errors > 1e-4)} of "
          f"{len(errors)} keys changed pose, worst {math.degrees(errors.max()):.1f} deg")
    assert np.count_nonzero(errors > math.radians(1)) >= 5


@pytest.mark.parametrize("mode", ["ZXY", "YXZ"])
def test_eulerfilter_on_the_same_data_keeps_the_pose(scene, mode):
    ob = _keyed(scene, mode)
    _, before = key_table(curves(ob, "", mode))
    euler_filter(ob)
    _, after = key_table(curves(ob, "", mode))
    assert _pose_errors(before, after, mode).max() < 1e-5


def test_blenders_filter_keeps_the_pose_of_xyz(scene):
    # The control: on XYZ data Blender's filter is right (so the failure above is the mode).
    ob = _keyed(scene, "XYZ")
    _, before = key_table(curves(ob, "", "XYZ"))
    assert _blender_filter() == {"FINISHED"}
    _, after = key_table(curves(ob, "", "XYZ"))
    assert _pose_errors(before, after, "XYZ").max() < 1e-5
    assert np.count_nonzero(after != before) > 0


def test_blenders_filter_gives_up_on_unequally_keyed_curves(scene, capfd):
    ob = _keyed(scene, "ZXY")
    fc_y = curves(ob, "", "ZXY")[1]
    for t in FRAMES[1::2][::-1]:
        fc_y.keyframe_points.remove(fc_y.keyframe_points[int(t) - 1])
    assert _blender_filter() == {"FINISHED"}
    assert "rotations not equally keyed" in capfd.readouterr().out
    # It fell back to whole-turn unwrapping per curve: the branch flips are still there.
    sampled = evaluate(curves(ob, "", "ZXY"), FRAMES)
    assert step_excess(sampled, "ZXY").max() > 1.0
    report = euler_filter(ob)
    assert report.keys_added == FRAMES.size // 2
    _, after = key_table(curves(ob, "", "ZXY"))
    assert step_excess(after, "ZXY").max() < 1e-4
    assert _pose_errors(sampled, after, "ZXY").max() < 1e-5
