"""Real motion capture imported with Blender's own BVH importer (rotate mode NATIVE).

Runs on the committed excerpt always, and on the seven shared CMU files when ../shared is
there (the session header and summary say which; nothing is skipped silently).
"""

import bpy
import numpy as np
import pytest
from blender_helpers import curves, key_table, step_excess
from conftest import EXCERPT, shared_bvh_files
from mathutils import Euler

from eulerfilter.blender import convert_rotation_mode, euler_filter

FILES = [EXCERPT, *shared_bvh_files()]


def _import(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.import_anim.bvh(filepath=str(path), rotate_mode="NATIVE") == {"FINISHED"}
    ob = bpy.context.active_object
    assert ob.type == "ARMATURE"
    return ob


def _pose(ob, frames):
    """Blender's evaluated armature-space bone matrices, (frames, bones, 3, 3)."""
    scene = bpy.context.scene
    bones = ob.pose.bones
    out = np.empty((len(frames), len(bones) * 16), dtype=np.float32)
    for i, t in enumerate(frames):
        scene.frame_set(int(t))
        bones.foreach_get("matrix", out[i])
    return out.reshape(len(frames), len(bones), 4, 4)[..., :3, :3].astype(float)


def _worst_angle(a, b):
    """Largest rotation angle between matching matrices (well conditioned for small angles:
    the Frobenius distance is 2 sqrt(2) sin(angle / 2))."""
    dist = np.linalg.norm(a - b, axis=(-2, -1))
    return float((2 * np.arcsin(np.clip(dist / (2 * np.sqrt(2)), 0, 1))).max())


def _frames(ob):
    """The key frames of the import (every frame of the file)."""
    root = ob.pose.bones[0]
    return key_table(curves(ob, f'pose.bones["{root.name}"].', root.rotation_mode))[0]


def _naive_rewrite(ob):
    """Replace every rotation key by Blender's canonical Euler triplet of the same rotation
    (what a converter without a compatible reference writes)."""
    for pb in ob.pose.bones:
        fcs = curves(ob, f'pose.bones["{pb.name}"].', pb.rotation_mode)
        frames, values = key_table(fcs)
        canonical = np.array([Euler(tuple(v), pb.rotation_mode).to_matrix().to_euler(
            pb.rotation_mode) for v in values])
        for axis, fc in enumerate(fcs):
            co = np.column_stack([frames, canonical[:, axis]]).astype(np.float32).ravel()
            fc.keyframe_points.foreach_set("co", co)
            fc.update()


@pytest.fixture(params=FILES, ids=[p.name for p in FILES])
def imported(request):
    ob = _import(request.param)
    yield request.param, ob
    bpy.ops.wm.read_factory_settings(use_empty=True)


def test_imported_bones_keep_the_files_order(imported):
    # Blender names the bone mode after the channel order (Zrotation Yrotation Xrotation
    # becomes 'ZYX', which Blender applies X last) and converts the values to that mode.
    _, ob = imported
    assert {pb.rotation_mode for pb in ob.pose.bones} == {"ZYX"}


def test_filter_keeps_every_pose_and_leaves_no_flip(imported, capsys):
    path, ob = imported
    frames = _frames(ob)
    before = _pose(ob, frames)
    prefixes = [f'pose.bones["{pb.name}"].' for pb in ob.pose.bones]
    excess_before = [step_excess(key_table(curves(ob, p, "ZYX"))[1], "ZYX") for p in prefixes]
    report = euler_filter(ob)
    after = _pose(ob, frames)
    worst = _worst_angle(before, after)
    excess_after = [step_excess(key_table(curves(ob, p, "ZYX"))[1], "ZYX") for p in prefixes]
    with capsys.disabled():
        print(f"\n  {path.name}: {report.summary()}; non-minimal steps before "
              f"{sum(int((e > 1e-4).sum()) for e in excess_before)}, after "
              f"{sum(int((e > 1e-4).sum()) for e in excess_after)}; worst pose change "
              f"{np.degrees(worst):.2g} deg")
    assert worst < 1e-4  # float32 keys through the whole chain of bones
    assert max(e.max() for e in excess_after) < 1e-4
    assert report.skipped == []


def test_filter_repairs_naively_rewritten_imported_curves(imported, capsys):
    path, ob = imported
    _naive_rewrite(ob)
    frames = _frames(ob)
    before = _pose(ob, frames)
    prefixes = [f'pose.bones["{pb.name}"].' for pb in ob.pose.bones]
    naive = [step_excess(key_table(curves(ob, p, "ZYX"))[1], "ZYX") for p in prefixes]
    report = euler_filter(ob)
    with capsys.disabled():
        print(f"\n  {path.name} rewritten canonically: {report.summary()}; non-minimal steps "
              f"{sum(int((e > 1e-4).sum()) for e in naive)} before")
    # Each file that the rewrite broke is repaired; one that it did not (the clean walk
    # cmu_crlf_02_01, the negative control) is left exactly as it is.
    assert (report.keys_changed > 0) == (max(e.max() for e in naive) > 1e-4)
    assert report.skipped == []
    assert _worst_angle(before, _pose(ob, frames)) < 1e-4
    for p in prefixes:
        assert step_excess(key_table(curves(ob, p, "ZYX"))[1], "ZYX").max() < 1e-4


@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_convert_imported_rotations_keeps_every_pose(imported, mode):
    _, ob = imported
    frames = _frames(ob)
    before = _pose(ob, frames)
    report = convert_rotation_mode(ob, mode, include_object=False)
    assert {pb.rotation_mode for pb in ob.pose.bones} == {mode}
    assert report.rotations == len(ob.pose.bones)
    assert _worst_angle(before, _pose(ob, frames)) < 1e-4
    for pb in ob.pose.bones:
        fcs = curves(ob, f'pose.bones["{pb.name}"].', mode)
        _, values = key_table(fcs)
        # The importer keys every frame with linear interpolation; the new keys keep it.
        assert {kp.interpolation for fc in fcs for kp in fc.keyframe_points} == {"LINEAR"}
        if mode == "QUATERNION":
            assert np.einsum("ij,ij->i", values[1:], values[:-1]).min() >= 0
        else:
            assert step_excess(values, mode).max() < 1e-4
