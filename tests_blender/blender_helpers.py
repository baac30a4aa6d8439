"""Test helpers: scenes with known smooth motions keyed the naive way, and an independent
brute force over equivalent Euler triplets (written from the formulas, not from eulerfilter).

Rotations are checked with Blender's own ``mathutils`` (``Euler(values, mode).to_matrix()``),
so the tests do not trust eulerfilter's conversions.
"""

import math

import bpy
import numpy as np
from mathutils import Euler, Matrix, Quaternion

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
ALL_MODES = (*EULER_MODES, "QUATERNION")
AXIS = {"X": 0, "Y": 1, "Z": 2}
FRAMES = np.arange(1, 121)
# Slotted (layered) actions arrived in Blender 4.4 and are the only kind in 5.x; 4.2 LTS keeps
# its F-curves in action.fcurves. The tests choose by version number, the module by feature, so
# a disagreement between the two shows up as a failing test.
LAYERED = bpy.app.version >= (4, 4)


def path_of(mode):
    return ("rotation_quaternion", 4) if mode == "QUATERNION" else ("rotation_euler", 3)


def by_axis_to_seq(values, mode):
    """Blender's (rx, ry, rz) in the order the mode applies them (X first for 'XYZ')."""
    return np.asarray(values)[..., [AXIS[c] for c in mode]]


def seq_to_by_axis(values, mode):
    out = np.empty_like(np.asarray(values, dtype=float))
    out[..., [AXIS[c] for c in mode]] = values
    return out


def intended_seq(t):
    """A smooth motion as Euler curves in application order (a, b, c): two turns and more on
    the outer angles, the middle angle swinging past 90 degrees (never exactly locked)."""
    t = np.asarray(t, dtype=float)
    a = 0.3 + 2.0 * np.sin(0.045 * t) + 0.11 * t
    b = 0.6 + 1.25 * np.sin(0.05 * t + 0.2)
    c = 1.0 * np.cos(0.07 * t) - 0.09 * t
    return np.stack([a, b, c], axis=-1)


def intended_matrix(t, mode):
    """The intended rotation at time ``t`` (any mode's curves give one fixed motion: the
    Euler curves are read in ``mode``)."""
    return Euler(tuple(seq_to_by_axis(intended_seq(t), mode)), mode).to_matrix()


def matrix_of(values, mode):
    if mode == "QUATERNION":
        return Quaternion(tuple(values)).normalized().to_matrix()
    return Euler(tuple(values), mode).to_matrix()


def angle_between(m1, m2):
    """Rotation angle (radians) of m1^T m2."""
    return (m1.transposed() @ m2).to_quaternion().angle


def other_branch_seq(abc):
    """Tait-Bryan second branch (a + pi, pi - b, c + pi), in application order."""
    a, b, c = abc
    return np.array([a + math.pi, math.pi - b, c + math.pi])


def naive_values(mode, rng, frames=FRAMES):
    """Naive keys of the intended motion: Blender's canonical conversion (no compatible
    reference), then extra whole-turn wraps and other-branch flips on random keys after the
    first; for quaternions random sign flips."""
    out = []
    for i, t in enumerate(frames):
        m = intended_matrix(float(t), "ZXY" if mode == "QUATERNION" else mode)
        if mode == "QUATERNION":
            q = np.array(m.to_quaternion())
            out.append(-q if rng.random() < 0.3 and i else q)
            continue
        seq_values = by_axis_to_seq(np.array(m.to_euler(mode)), mode)
        if rng.random() < 0.2 and i:
            seq_values = other_branch_seq(seq_values)
        wrap = rng.random() < 0.3 and i
        seq_values = seq_values + 2 * math.pi * rng.integers(-1, 2, size=3) * wrap
        out.append(seq_to_by_axis(seq_values, mode))
    return np.array(out)


def new_object(scene, mode, name="Target"):
    ob = bpy.data.objects.new(name, None)
    scene.collection.objects.link(ob)
    ob.rotation_mode = mode
    return ob


def new_armature(scene, bone_modes):
    """An armature with one chain of bones (tilted rest poses), bone i in bone_modes[i]."""
    arm = bpy.data.armatures.new("Rig")
    ob = bpy.data.objects.new("Rig", arm)
    scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for i in range(len(bone_modes)):
        eb = arm.edit_bones.new(f"Bone.{i}")
        eb.head = (0.1 * i, 0.2 * i, 1.0 * i)
        eb.tail = (0.1 * i + 0.3, 0.2 * i - 0.2, 1.0 * i + 0.9)
        eb.roll = 0.4 * i
        eb.parent = parent
        parent = eb
    bpy.ops.object.mode_set(mode="OBJECT")
    for i, mode in enumerate(bone_modes):
        ob.pose.bones[f"Bone.{i}"].rotation_mode = mode
    return ob


def select_pose_bone(pb, state):
    """Select or deselect a pose bone: the flag is PoseBone.select from Blender 5.0, Bone.select
    before (5.0 separated pose selection from the armature's bones)."""
    if bpy.app.version >= (5, 0):
        pb.select = state
    else:
        pb.bone.select = state


def key_values(owner, mode, values, frames=FRAMES, group=None):
    path, _ = path_of(mode)
    for t, v in zip(frames, values, strict=True):
        setattr(owner, path, tuple(v))
        owner.keyframe_insert(path, frame=float(t), group=group or "")


def action_curves(action, slot=None):
    """All F-curves of ``action`` (only those of ``slot`` when given, Blender 4.4+)."""
    if not LAYERED:
        return list(action.fcurves)
    return [fc for layer in action.layers for strip in layer.strips
            for bag in strip.channelbags if slot is None or bag.slot == slot
            for fc in bag.fcurves]


def find_curves_of(action, slot, data_path, n):
    """F-curves ``data_path[0..n-1]`` of one slot of ``action`` (None where missing)."""
    found = {(fc.data_path, fc.array_index): fc for fc in action_curves(action, slot)}
    return [found.get((data_path, i)) for i in range(n)]


def curves(ob, prefix, mode):
    """The rotation F-curves of one owner in the object's active action."""
    path, n = path_of(mode)
    anim = ob.animation_data
    return find_curves_of(anim.action, anim.action_slot if LAYERED else None, prefix + path, n)


def _coords(fc):
    co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    return co.reshape(-1, 2).astype(float)


def key_table(fcurves):
    """(frames, values) of curves keyed on the same frames."""
    coords = [_coords(fc) for fc in fcurves]
    for c in coords[1:]:
        np.testing.assert_array_equal(c[:, 0], coords[0][:, 0])
    return coords[0][:, 0], np.stack([c[:, 1] for c in coords], axis=1)


def evaluate(fcurves, frames):
    return np.array([[fc.evaluate(float(t)) for fc in fcurves] for t in frames])


def step_excess(values, mode):
    """Per step, ours minus the smallest L1 step over equivalent triplets (>= -tol if minimal)."""
    seq = by_axis_to_seq(np.asarray(values, dtype=float), mode)
    k = np.arange(-3, 4) * 2 * math.pi
    shifts = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
    cur = seq[1:, None, :]
    flipped = np.stack([cur[..., 0] + math.pi, math.pi - cur[..., 1], cur[..., 2] + math.pi],
                       axis=-1)
    candidates = np.concatenate([cur + shifts, flipped + shifts], axis=1)
    best = np.abs(candidates - seq[:-1, None, :]).sum(axis=-1).min(axis=1)
    return np.abs(seq[1:] - seq[:-1]).sum(axis=-1) - best


def owner_matrices(owner, scene, frames):
    """Blender's evaluated local rotation of ``owner`` at (sub-)frames."""
    out = []
    for t in frames:
        scene.frame_set(int(math.floor(t)), subframe=float(t - math.floor(t)))
        out.append(Matrix(owner.matrix_basis).to_3x3().normalized())
    return out


class editor:
    """Context manager: run operators as if in an editor of ``area_type`` (headless works:
    the bpy module has a window and a screen; one of its areas is switched for the while)."""

    def __init__(self, area_type, ui_type=None):
        self.area_type = area_type
        self.ui_type = ui_type

    def __enter__(self):
        window = bpy.context.window
        self.area = window.screen.areas[0]
        self.old = self.area.type
        self.area.type = self.area_type
        if self.ui_type:
            self.area.ui_type = self.ui_type
        region = next(r for r in self.area.regions if r.type == "WINDOW")
        self.override = bpy.context.temp_override(window=window, area=self.area, region=region)
        self.override.__enter__()
        return self

    def __exit__(self, *exc):
        self.override.__exit__(*exc)
        self.area.type = self.old
        return False
