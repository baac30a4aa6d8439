"""eulerfilter.usd: files written with usd-core, repaired, and checked with USD's own evaluation.

The meaning of each rotate op is taken from ``UsdGeom.Xformable.GetLocalTransformation``; the
optimality of every step from an exhaustive search over the equivalent triplets; the rest of
the layer from a field-by-field comparison of every spec.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import EXCERPT_DIR
from hypothesis import given, settings
from hypothesis import strategies as st
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt  # usd-core: the test extra installs it

from eulerfilter import closest_euler, euler_to_matrix, euler_to_quat, quat_to_euler, wobble
from eulerfilter.bvh import parse_bvh, read_bvh
from eulerfilter.commands.report import summarize_usd
from eulerfilter.usd import (
    UsdRepairError,
    check_file,
    repair_file,
    repair_layer,
    repair_stage,
    rotate_op,
)

THREE = ["rotateXYZ", "rotateXZY", "rotateYXZ", "rotateYZX", "rotateZXY", "rotateZYX"]
SINGLE = ["rotateX", "rotateY", "rotateZ"]
OP_TYPE = {name: getattr(UsdGeom.XformOp, "Type" + name[0].upper() + name[1:])
           for name in THREE + SINGLE}
PRECISION = {"float": UsdGeom.XformOp.PrecisionFloat, "double": UsdGeom.XformOp.PrecisionDouble,
             "half": UsdGeom.XformOp.PrecisionHalf}
VEC = {"float": Gf.Vec3f, "double": Gf.Vec3d, "half": Gf.Vec3h}
DTYPE = {"float": np.float32, "double": np.float64, "half": np.float16}
# Matrix tolerance (radians, per entry) from the stored precision at the magnitudes used here.
MATRIX_TOL = {"float": 2e-6, "double": 1e-11, "half": 1e-2}
REAL_BVH = "cmu_iclone_005_07.bvh"  # real flips and many near-lock frames, no real jumps
TURNS = np.arange(-4, 5) * 360.0


def usd_json(report):
    """The command line's JSON summary of a report (every quaternion flip counted)."""
    return summarize_usd(report, report.file, report.output, strict_quaternions=True).to_json()


# ----------------------------------------------------------------------------------------
# Helpers: an independent statement of each op's meaning, motions, and comparisons
# ----------------------------------------------------------------------------------------

def usd_matrix(prim, time) -> np.ndarray:
    """USD's local transform at ``time`` as a column-vector 3x3 (GfMatrix4d is v * M)."""
    m = np.array(UsdGeom.Xformable(prim).GetLocalTransformation(time))
    return m[:3, :3].T


def hand_seq(op_type: str) -> tuple[str, list[int]]:
    """rotateABC: X applied first for rotateXYZ, so extrinsic 'abc'; angles in letter order."""
    letters = op_type[6:]
    return letters.lower(), ["XYZ".index(c) for c in letters]


def smooth_quats(frames: int, rng, speed=9.0) -> np.ndarray:
    """A smooth motion (scalar-last quaternions): a wandering axis, turning ``speed`` deg/frame."""
    t = np.arange(frames)[:, None]
    phase = rng.uniform(0, 2 * np.pi, 3)
    axis = np.sin(0.031 * t * np.array([1.0, 1.7, 2.3]) + phase)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    step = np.deg2rad(speed) * (0.6 + 0.4 * np.sin(0.05 * t))
    quats = [np.array([0.0, 0.0, 0.0, 1.0])]
    for k in range(1, frames):
        half = step[k, 0] / 2
        dq = np.concatenate([axis[k] * np.sin(half), [np.cos(half)]])
        q = quats[-1]
        quats.append(np.array([  # dq * q, Hamilton, scalar-last
            dq[3] * q[0] + dq[0] * q[3] + dq[1] * q[2] - dq[2] * q[1],
            dq[3] * q[1] - dq[0] * q[2] + dq[1] * q[3] + dq[2] * q[0],
            dq[3] * q[2] + dq[0] * q[1] - dq[1] * q[0] + dq[2] * q[3],
            dq[3] * q[3] - dq[0] * q[0] - dq[1] * q[1] - dq[2] * q[2],
        ]))
    return np.array(quats)


def naive_angles(quats, seq, rng, inject=True) -> np.ndarray:
    """An exporter's conversion: canonical triplets, plus random whole turns and branch flips."""
    angles = quat_to_euler(quats, seq, degrees=True)
    if inject:
        n = len(angles)
        wraps = rng.choice(n, size=max(1, n // 8), replace=False)
        angles[wraps] += 360.0 * rng.integers(-2, 3, size=(wraps.size, 3))
        flips = rng.choice(n, size=max(1, n // 8), replace=False)
        angles[flips] = other_branch(angles[flips])
    return angles


def other_branch(angles: np.ndarray) -> np.ndarray:
    out = angles + np.array([180.0, 0.0, 180.0])
    out[..., 1] = 180.0 - angles[..., 1]
    return out


def smallest_steps(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Per step t >= 1, the smallest L1 distance from after[t-1] to any equivalent of before[t].

    Exhaustive over both Tait-Bryan branches and whole turns in [-4, 4] of each angle (the L1
    distance is a sum over angles, so each angle's 9 shifts are searched independently).
    """
    best = np.full(len(before) - 1, np.inf)
    for branch in (before[1:], other_branch(before[1:])):
        cost = np.abs(branch[:, :, None] + TURNS - after[:-1, :, None]).min(axis=2).sum(axis=1)
        best = np.minimum(best, cost)
    return best


def quiet_near_lock(before: np.ndarray, after: np.ndarray, seq: str, slack: float) -> np.ndarray:
    """Per step t >= 1: both keys within 10 degrees of lock in the file's reading, and the
    step shows no more between keys than the shortest step would (wobble at most 5 degrees or
    the shortest's). There the repair may keep the file's own reading (docs/near-lock.md)."""
    near = np.abs(90.0 - np.abs((before[:, 1] + 180.0) % 360.0 - 180.0)) <= 10.0
    best = closest_euler(before[1:], seq, reference=after[:-1], degrees=True)
    shown = wobble(np.stack([after[:-1], after[1:]]), seq, degrees=True)[0]
    best_shown = wobble(np.stack([after[:-1], best]), seq, degrees=True)[0]
    return near[:-1] & near[1:] & (shown <= np.maximum(5.0, best_shown) + slack)


def layer_fields(layer: Sdf.Layer) -> dict:
    """Every spec's every field, keyed by path (time samples split out)."""
    fields = {}
    paths = []
    layer.Traverse(Sdf.Path.absoluteRootPath, paths.append)
    for path in paths:
        spec = layer.GetObjectAtPath(path)
        fields[str(path)] = {key: spec.GetInfo(key) for key in spec.ListInfoKeys()}
    return fields


def assert_only_rotations_changed(before: Sdf.Layer, after: Sdf.Layer, rotations: set[str]):
    """Same specs, same fields and values, except the time-sample values of ``rotations``."""
    old, new = layer_fields(before), layer_fields(after)
    assert old.keys() == new.keys()
    for path, fields in old.items():
        assert fields.keys() == new[path].keys(), path
        for key, value in fields.items():
            if key == "timeSamples" and path in rotations:
                assert sorted(value) == sorted(new[path][key]), path
                assert [type(value[t]) for t in sorted(value)] == [
                    type(new[path][key][t]) for t in sorted(value)]
            else:
                assert new[path][key] == value, (path, key)


def rotation_paths(layer: Sdf.Layer) -> set[str]:
    out = set()
    paths = []
    layer.Traverse(Sdf.Path.absoluteRootPath, paths.append)
    for path in paths:
        if path.IsPropertyPath() and (rotate_op(path.name) or path.name == "rotations"):
            out.add(str(path))
    return out


def stage_of(path) -> Usd.Stage:
    """A stage on a fresh anonymous copy of the file (no layer-registry cache)."""
    return Usd.Stage.Open(Sdf.Layer.OpenAsAnonymous(str(path)))


def transforms(stage: Usd.Stage, times) -> dict:
    return {str(prim.GetPath()): np.array([usd_matrix(prim, t) for t in times])
            for prim in stage.Traverse() if prim.IsA(UsdGeom.Xformable)}


def op_curve(layer: Sdf.Layer, attribute: str, order: list[int]) -> np.ndarray:
    times = layer.ListTimeSamplesForPath(attribute)
    return np.array([list(layer.QueryTimeSample(attribute, t)) for t in times])[:, order]


# ----------------------------------------------------------------------------------------
# The meaning of each op, from USD itself
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("inverse", [False, True])
@pytest.mark.parametrize("op_type", THREE)
def test_three_axis_op_is_extrinsic_seq_in_letter_order(op_type, inverse, rng):
    stage = Usd.Stage.CreateInMemory()
    prim = UsdGeom.Xform.Define(stage, "/P")
    op = prim.AddXformOp(OP_TYPE[op_type], PRECISION["double"], "pivot", inverse)
    vecs = rng.uniform(-400, 400, (12, 3))
    for t, v in enumerate(vecs):
        op.GetAttr().Set(Gf.Vec3d(*v), t)
    seq, order = hand_seq(op_type)
    assert rotate_op(op.GetName())[2:] == (seq, tuple(order))
    expected = euler_to_matrix(vecs[:, order], seq, degrees=True)
    if inverse:
        expected = np.swapaxes(expected, -1, -2)
    got = np.array([usd_matrix(prim.GetPrim(), t) for t in range(12)])
    np.testing.assert_allclose(got, expected, atol=1e-12)


@pytest.mark.parametrize("op_type", SINGLE)
def test_single_axis_op(op_type, rng):
    stage = Usd.Stage.CreateInMemory()
    prim = UsdGeom.Xform.Define(stage, "/P")
    op = prim.AddXformOp(OP_TYPE[op_type], PRECISION["double"])
    angles = rng.uniform(-400, 400, 5)
    for t, a in enumerate(angles):
        op.Set(float(a), t)
    triplet = np.zeros((5, 3))
    axis = "XYZ".index(op_type[-1])
    triplet[:, axis] = angles
    got = np.array([usd_matrix(prim.GetPrim(), t) for t in range(5)])
    np.testing.assert_allclose(got, euler_to_matrix(triplet, "xyz", degrees=True), atol=1e-12)
    assert rotate_op(op.GetName()).order == (axis,)


def test_rotate_xyz_hand_checked():
    # rotateXYZ (90, 0, 0): the y axis goes to z (active, right-handed); then (0, 0, 90) on
    # top (Z applied last) takes that z to z and x to y.
    stage = Usd.Stage.CreateInMemory()
    prim = UsdGeom.Xform.Define(stage, "/P")
    prim.AddRotateXYZOp().Set(Gf.Vec3f(90, 0, 90))
    m = usd_matrix(prim.GetPrim(), Usd.TimeCode.Default())
    np.testing.assert_allclose(m @ [0, 1, 0], [0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(m @ [1, 0, 0], [0, 1, 0], atol=1e-7)


# ----------------------------------------------------------------------------------------
# An Xform hierarchy with every op, naive conversion of a known motion
# ----------------------------------------------------------------------------------------

FRAMES = 120


def write_hierarchy(path: Path, precision: str, rng) -> dict:
    """Every rotate op under /Rig, nested, time-sampled from a naive conversion; extras around.

    Returns {attribute path: (op_type, smooth quaternions)} for the three-axis ops.
    """
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(FRAMES - 1)
    stage.SetMetadata("comment", "naive export")
    times = [0.5 * t for t in range(FRAMES)]  # non-integer time codes too
    parent = "/Rig"
    UsdGeom.Xform.Define(stage, parent)
    truth = {}
    for index, op_type in enumerate(THREE + SINGLE):
        prim_path = f"{parent}/J{index}"
        xform = UsdGeom.Xform.Define(stage, prim_path)
        xform.AddTranslateOp().Set(Gf.Vec3d(0, 1, 0))
        pivot = xform.AddTranslateOp(opSuffix="pivot")
        pivot.Set(Gf.Vec3d(0.1, 0, 0))
        suffix = "pivot" if index % 2 else ""
        op = xform.AddXformOp(OP_TYPE[op_type], PRECISION[precision], suffix)
        xform.AddTranslateOp(opSuffix="pivot", isInverseOp=True)
        if op_type in THREE:
            seq, order = hand_seq(op_type)
            quats = smooth_quats(FRAMES, rng)
            angles = naive_angles(quats, seq, rng)
            vec = np.empty_like(angles)
            vec[:, order] = angles
            for t, v in zip(times, vec, strict=True):
                op.Set(VEC[precision](*v), t)
            op.Set(VEC[precision](0, 350, -720))  # a default value: never changed
            truth[str(op.GetAttr().GetPath())] = (op_type, quats)
        else:
            spin = np.cumsum(rng.uniform(5, 25, FRAMES))
            wrapped = (spin + 180) % 360 - 180 + 360 * rng.integers(-1, 2, FRAMES)
            for t, a in zip(times, wrapped, strict=True):
                op.Set(float(a), t)
        # An inverted rotate op on a child: the same attribute read inverted.
        if op_type in ("rotateYXZ", "rotateZ"):
            inverse = UsdGeom.Xform.Define(stage, prim_path + "/Inv")
            inv = inverse.AddXformOp(OP_TYPE[op_type], PRECISION[precision], "tilt", True)
            values = op.GetAttr().GetTimeSamples()
            for t in values:
                inv.GetAttr().Set(op.GetAttr().Get(t), t)
        parent = prim_path  # nest: each joint under the previous one
    # Unrelated animated values and metadata that must survive untouched.
    extra = stage.GetPrimAtPath("/Rig").CreateAttribute("userAngle", Sdf.ValueTypeNames.Float3)
    for t in times[:5]:
        extra.Set(Gf.Vec3f(0, 0, 170 - 100 * t), t)
    stage.GetPrimAtPath("/Rig").SetCustomDataByKey("note", "keep me")
    stage.GetRootLayer().Save()
    return truth


def write_skel(path: Path, rng, half=False) -> np.ndarray:
    stage = Usd.Stage.CreateNew(str(path))
    anim = UsdSkel.Animation.Define(stage, "/Anim")
    joints = 5
    anim.CreateJointsAttr([f"j{k}" for k in range(joints)])
    smooth = np.stack([smooth_quats(60, rng, speed=20) for _ in range(joints)], axis=1)
    signs = rng.choice([-1.0, 1.0], size=(60, joints, 1))
    flipped = smooth * signs
    anim.CreateTranslationsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 1, 0)] * joints), 0)
    layer = stage.GetRootLayer()
    if half:  # the schema says quatf[]; a layer may still hold quath[] (Sdf does not check)
        spec = Sdf.AttributeSpec(layer.GetPrimAtPath("/Anim"), "rotations",
                                 Sdf.ValueTypeNames.QuathArray)
        make, dtype = Vt.QuathArray, np.float16
    else:
        spec = anim.CreateRotationsAttr()
        make, dtype = Vt.QuatfArray, np.float32
    for t in range(60):
        layer.SetTimeSample(spec.path if half else spec.GetPath(), t,
                            make.FromNumpy(flipped[t].astype(dtype)))
    layer.Save()
    return smooth


@pytest.fixture(params=["usda", "usdc", "usd"])
def ext(request):
    return request.param


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["float", "double", "half"])
def test_hierarchy_repair(tmp_path, ext, precision, rng):
    source = tmp_path / f"rig.{ext}"
    truth = write_hierarchy(source, precision, rng)
    original_bytes = source.read_bytes()
    target = tmp_path / f"fixed.{ext}"
    report = repair_file(source, target)
    assert source.read_bytes() == original_bytes
    assert report.needs_fix and report.output == str(target)

    before_layer = Sdf.Layer.OpenAsAnonymous(str(source))
    after_layer = Sdf.Layer.OpenAsAnonymous(str(target))
    assert after_layer.GetFileFormat().formatId == before_layer.GetFileFormat().formatId
    assert_only_rotations_changed(before_layer, after_layer, rotation_paths(before_layer))

    # The same matrix at every time code, within the stored precision.
    times = before_layer.ListAllTimeSamples()
    old = transforms(stage_of(source), times)
    new = transforms(stage_of(target), times)
    assert old.keys() == new.keys()
    for prim in old:
        np.testing.assert_allclose(new[prim], old[prim], atol=MATRIX_TOL[precision], err_msg=prim)

    # Every step the smallest possible one.
    for attribute, (op_type, _quats) in truth.items():
        seq, order = hand_seq(op_type)
        before, after = op_curve(before_layer, attribute, order), op_curve(after_layer, attribute,
                                                                           order)
        steps = np.abs(np.diff(after, axis=0)).sum(axis=1)
        slack = 1e-6 if precision == "double" else 1e-3 if precision == "float" else 1.0
        shortest = steps <= smallest_steps(before, after) + slack
        # ...or, near lock, the file's own reading where it shows nothing more.
        assert (shortest | quiet_near_lock(before, after, seq, slack)).all(), attribute
        np.testing.assert_array_equal(after.astype(DTYPE[precision]), after)  # stored type
    # Single-axis ops: whole turns only, every step at most half a turn.
    for op_report in report.ops:
        if op_report.seq is None:
            curve = np.array([after_layer.QueryTimeSample(op_report.attribute, t)
                              for t in after_layer.ListTimeSamplesForPath(op_report.attribute)])
            assert np.abs(np.diff(curve)).max() <= 180.0
            assert op_report.wrap_samples and not op_report.flip_samples
    # check flags the input and passes the output.
    assert check_file(source).needs_fix
    assert not check_file(target).needs_fix


def test_report_contents(tmp_path, rng):
    source = tmp_path / "rig.usda"
    write_hierarchy(source, "double", rng)
    report = check_file(source)
    by_op = {op.attribute: op for op in report.ops}
    # Every time-sampled rotate op (the inverted child ops included), not the translate ops.
    assert len(report.ops) == len(THREE) + len(SINGLE) + 2
    assert all(op.value_type in ("double3", "double") for op in report.ops)
    zxy = next(op for path, op in by_op.items() if "rotateZXY" in path)
    assert zxy.seq == "zxy" and zxy.samples == FRAMES
    assert zxy.flip_samples and zxy.wrap_samples
    assert zxy.worst_step_before > 100 and zxy.worst_step_after < 40
    assert zxy.real_jumps == ()
    summary = usd_json(report)
    assert summary["needs_fix"] and summary["format"] == "usd"
    assert summary["wraps"] == sum(len(op.wrap_samples) for op in report.ops)
    assert summary["frames_changed"] <= FRAMES
    assert {"file", "output", "frames", "joints", "joint_frames_changed", "flips",
            "channels_changed", "worst_step_before", "worst_step_after", "near_lock_joints",
            "real_jumps", "threshold", "lock_margin", "joint_details"} <= summary.keys()
    detail = next(d for d in summary["joint_details"] if d["name"] == zxy.attribute)
    assert detail["flip_frames"] == [int(t) if t.is_integer() else t for t in zxy.flip_samples]


def test_defaults_and_other_values_untouched(tmp_path, rng):
    source = tmp_path / "rig.usda"
    write_hierarchy(source, "float", rng)
    target = tmp_path / "out.usda"
    repair_file(source, target)
    after = stage_of(target)
    for prim in after.Traverse():
        for op in UsdGeom.Xformable(prim).GetOrderedXformOps():
            if op.GetOpType() in (OP_TYPE[n] for n in THREE) and op.GetAttr().HasAuthoredValue():
                default = op.GetAttr().Get(Usd.TimeCode.Default())
                if default is not None and not op.IsInverseOp():
                    assert default == Gf.Vec3f(0, 350, -720)
    extra = after.GetPrimAtPath("/Rig").GetAttribute("userAngle")
    assert [extra.Get(t)[2] for t in extra.GetTimeSamples()] == [170, 120, 70, 20, -30]


def test_unchanged_file_reports_nothing(tmp_path, rng):
    source = tmp_path / "rig.usdc"
    write_hierarchy(source, "double", rng)
    once = tmp_path / "once.usdc"
    repair_file(source, once)
    again = tmp_path / "again.usdc"
    report = repair_file(once, again)
    assert not report.needs_fix and usd_json(report)["joint_frames_changed"] == 0
    assert layer_fields(Sdf.Layer.OpenAsAnonymous(str(once))) == layer_fields(
        Sdf.Layer.OpenAsAnonymous(str(again)))


def test_in_place(tmp_path, rng):
    source = tmp_path / "rig.usda"
    write_hierarchy(source, "double", rng)
    first = repair_file(source, source)
    assert first.needs_fix and not check_file(source).needs_fix
    mtime = source.stat().st_mtime_ns
    second = repair_file(source, source)
    assert second.output is None and source.stat().st_mtime_ns == mtime
    assert sorted(os.listdir(tmp_path)) == ["rig.usda"]  # no temporary file left


# ----------------------------------------------------------------------------------------
# UsdSkel: quaternion sign continuity per joint
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("half", [False, True])
def test_skel_rotations_sign_continuity(tmp_path, half, rng):
    source = tmp_path / "anim.usda"
    smooth = write_skel(source, rng, half=half)
    before = Sdf.Layer.OpenAsAnonymous(str(source))
    target = tmp_path / "fixed.usdc"
    report = repair_file(source, target)
    after = Sdf.Layer.OpenAsAnonymous(str(target))
    assert report.needs_fix and report.ops[0].op_type == "rotations"
    assert report.ops[0].value_type == ("quath[]" if half else "quatf[]")
    attr = "/Anim.rotations"
    old = np.array([np.array(before.QueryTimeSample(attr, t)) for t in range(60)], dtype=float)
    new = np.array([np.array(after.QueryTimeSample(attr, t)) for t in range(60)], dtype=float)
    # Only signs change, and the result is the smooth truth up to one sign per joint.
    assert ((new == old) | (new == -old)).all()
    assert (np.einsum("tjc,tjc->tj", new[1:], new[:-1]) >= 0).all()
    sign = np.sign(np.einsum("jc,jc->j", new[0], smooth[0]))
    np.testing.assert_allclose(new, smooth * sign[None, :, None], atol=2e-3 if half else 1e-6)
    # Gf.Quatf is (real, imaginary): read one back through its accessors.
    q = after.QueryTimeSample(attr, 7)[2]
    np.testing.assert_allclose([*q.GetImaginary(), q.GetReal()], new[7, 2], atol=0)
    assert type(after.QueryTimeSample(attr, 0)) is type(before.QueryTimeSample(attr, 0))
    assert_only_rotations_changed(before, after, {attr})
    assert report.ops[0].worst_step_before > 180 >= report.ops[0].worst_step_after
    assert check_file(source).needs_fix and not check_file(target).needs_fix


# ----------------------------------------------------------------------------------------
# A real motion: a BVH skeleton as a USD Xform hierarchy, one prim per joint
# ----------------------------------------------------------------------------------------

def bvh_to_usd(motion, path: Path, frames: int, naive: bool) -> dict:
    """Each joint a prim under its parent, with the USD op equal to its BVH channel order.

    BVH ``Zrotation Xrotation Yrotation`` is intrinsic ``"ZXY"`` (R = Rz @ Rx @ Ry), the same
    rotation as extrinsic ``"yxz"`` with the angles reversed: USD's ``rotateYXZ``.
    """
    stage = Usd.Stage.CreateNew(str(path))
    paths = {}
    ops = {}
    for joint in motion.joints:
        parent = paths[joint.parent] if joint.parent is not None else ""
        paths[joint.index] = f"{parent}/{joint.name}"
        xform = UsdGeom.Xform.Define(stage, paths[joint.index])
        xform.AddTranslateOp().Set(Gf.Vec3d(*joint.offset))
        if joint.seq is None:
            continue
        op_type = "rotate" + joint.seq[::-1].upper()
        seq, order = hand_seq(op_type)
        angles = motion.values[:frames, list(joint.rotation_columns)][:, ::-1]  # seq order
        if naive:  # what an exporter converting from matrices writes
            angles = quat_to_euler(euler_to_quat(angles, seq, degrees=True), seq, degrees=True)
        vec = np.empty_like(angles)
        vec[:, order] = angles
        op = xform.AddXformOp(OP_TYPE[op_type], PRECISION["double"])
        for t, v in enumerate(vec):
            op.Set(Gf.Vec3d(*v), t)
        ops[str(op.GetAttr().GetPath())] = (op_type, angles)
    stage.GetRootLayer().Save()
    return ops


def synthetic_bvh(frames: int, rng) -> str:
    """A small skeleton with every channel order and a smooth motion written naively."""
    orders = ["".join(p) for p in itertools.permutations("XYZ")]
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition "
             + " ".join(f"{c}rotation" for c in orders[0])]
    for k, order in enumerate(orders[1:]):
        lines += [f"  JOINT J{k}", "  {", "    OFFSET 0 1 0",
                  "    CHANNELS 3 " + " ".join(f"{c}rotation" for c in order), "  }"]
    lines += ["}", "MOTION", f"Frames: {frames}", "Frame Time: 0.033"]
    columns = [np.zeros((frames, 3))]
    for order in orders:
        columns.append(naive_angles(smooth_quats(frames, rng, speed=12), order, rng))
    table = np.concatenate(columns, axis=1)
    lines += [" ".join(f"{v:.6f}" for v in row) for row in table]
    return "\n".join(lines) + "\n"


@pytest.mark.slow
@pytest.mark.parametrize("naive", [False, True], ids=["as-file", "naive-export"])
@pytest.mark.parametrize("source_kind", ["synthetic", "cmu-excerpt", "cmu-full"])
def test_bvh_motion_as_usd(request, tmp_path, source_kind, naive, rng):
    if source_kind.startswith("cmu"):
        # The committed excerpt always; the full take in the extended run (skips, saying so).
        folder = EXCERPT_DIR if source_kind == "cmu-excerpt" else request.getfixturevalue(
            "shared_bvh_dir")
        motion, frames = read_bvh(folder / REAL_BVH), 700
    else:
        motion = parse_bvh(synthetic_bvh(300, rng))
        frames = 300
    source = tmp_path / "mocap.usdc"
    ops = bvh_to_usd(motion, source, min(frames, motion.frame_count), naive)
    target = tmp_path / "fixed.usda"
    report = repair_file(source, target)
    before_layer = Sdf.Layer.OpenAsAnonymous(str(source))
    after_layer = Sdf.Layer.OpenAsAnonymous(str(target))
    assert_only_rotations_changed(before_layer, after_layer, set(ops))
    times = before_layer.ListAllTimeSamples()
    old, new = transforms(stage_of(source), times), transforms(stage_of(target), times)
    for prim in old:
        np.testing.assert_allclose(new[prim], old[prim], atol=1e-11, err_msg=prim)
    jumps = {op.attribute: {int(t) for t, _ in op.real_jumps} for op in report.ops}
    for attribute, (op_type, _) in ops.items():
        seq, order = hand_seq(op_type)
        before = op_curve(before_layer, attribute, order)
        after = op_curve(after_layer, attribute, order)
        steps = np.abs(np.diff(after, axis=0)).sum(axis=1)
        ok = steps <= smallest_steps(before, after) + 1e-7
        ok |= quiet_near_lock(before, after, seq, 1e-7)
        # A real jump of the motion is the one place nearness is not the rule (unroll's
        # jump_threshold): every other step is the smallest possible, or near lock one that
        # keeps the file's reading and shows nothing more between keys.
        bad = {int(t) + 1 for t in np.flatnonzero(~ok)}
        assert bad <= jumps[attribute], attribute
    assert not check_file(target).needs_fix
    if naive:  # the naive export wraps at +-180 (its swings beside lock show nothing: kept)
        assert check_file(source).needs_fix
        assert usd_json(report)["wraps"] > 0


def test_synthetic_bvh_has_every_channel_order(rng):
    motion = parse_bvh(synthetic_bvh(50, rng))
    assert len([j for j in motion.joints if j.seq]) == 6


# ----------------------------------------------------------------------------------------
# Side by side with Gf.Rotation.DecomposeRotation(..., useHint=True)
# ----------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("op_type", THREE)
def test_never_farther_than_gf_decompose_with_hint(tmp_path, op_type, rng):
    seq, order = hand_seq(op_type)
    quats = smooth_quats(200, rng, speed=15)
    # Pass close to gimbal lock, where the hint matters most.
    angles = naive_angles(quats, seq, rng)
    angles[80:90, 1] = 90.0 - np.geomspace(1e-2, 1e-9, 10)
    stage = Usd.Stage.CreateInMemory()
    prim = UsdGeom.Xform.Define(stage, "/P")
    op = prim.AddXformOp(OP_TYPE[op_type], PRECISION["double"])
    for t, a in enumerate(angles):
        vec = np.empty(3)
        vec[order] = a
        op.Set(Gf.Vec3d(*vec), t)
    matrices = [prim.GetLocalTransformation(t) for t in range(200)]
    repair_stage(stage)
    ours = np.array([[list(op.Get(t))[i] for i in order] for t in range(200)])
    axes = [Gf.Vec3d.XAxis(), Gf.Vec3d.YAxis(), Gf.Vec3d.ZAxis()]
    a, b, c = (axes[i] for i in order)
    quiet = quiet_near_lock(angles, ours, seq, 1e-6)
    for t in range(1, 200):
        hint = np.deg2rad(ours[t - 1])
        gf = Gf.Rotation.DecomposeRotation(matrices[t], a, b, c, 1.0, *hint.tolist(), None,
                                           True, None)
        gf = np.rad2deg(np.array(gf[:3]))
        # Both encode the sample (Gf's decomposition loses digits close to lock).
        np.testing.assert_allclose(euler_to_matrix(gf, seq, degrees=True),
                                   euler_to_matrix(ours[t], seq, degrees=True), atol=1e-5)
        # Near lock the file's own reading may be kept where it shows nothing more.
        assert (np.abs(ours[t] - ours[t - 1]).sum() <= np.abs(gf - ours[t - 1]).sum() + 1e-6
                or quiet[t - 1])


# ----------------------------------------------------------------------------------------
# References and payloads
# ----------------------------------------------------------------------------------------

def write_shot(tmp_path: Path) -> tuple[Path, Path]:
    """shot.usda references asset.usda, whose rotateXYZ wraps at time 1."""
    child = tmp_path / "asset.usda"
    stage = Usd.Stage.CreateNew(str(child))
    op = UsdGeom.Xform.Define(stage, "/Asset").AddRotateXYZOp()
    for t, z in enumerate([170.0, -175.0, -160.0]):
        op.Set(Gf.Vec3f(0, 0, z), t)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Asset"))
    stage.GetRootLayer().Save()
    root = tmp_path / "shot.usda"
    shot = Usd.Stage.CreateNew(str(root))
    shot.DefinePrim("/Shot").GetReferences().AddReference("./asset.usda")
    shot.GetRootLayer().Save()
    return root, child


def test_follow_references_files(tmp_path):
    root, child = write_shot(tmp_path)
    child_bytes, root_bytes = child.read_bytes(), root.read_bytes()
    assert check_file(root).ops == () and not check_file(root).needs_fix
    deep = check_file(root, follow_references=True)
    assert deep.needs_fix and deep.changed_layers == (str(child),)
    beside = repair_file(root, tmp_path / "shot_fixed.usda")
    assert beside.moved_relative_paths == ()
    assert child.read_bytes() == child_bytes  # a reference is another file: untouched
    (tmp_path / "out").mkdir()
    away = repair_file(root, tmp_path / "out" / "shot.usda")
    assert away.moved_relative_paths == ("./asset.usda",)
    assert usd_json(away)["moved_relative_paths"] == ["./asset.usda"]
    with pytest.raises(UsdRepairError, match="in-place"):
        repair_file(root, tmp_path / "elsewhere.usda", follow_references=True)
    assert child.read_bytes() == child_bytes

    report = repair_file(root, root, follow_references=True)
    assert report.changed_layers == (str(child),)
    assert root.read_bytes() == root_bytes  # nothing to change in the root: not rewritten
    fixed = Sdf.Layer.OpenAsAnonymous(str(child))
    assert [fixed.QueryTimeSample("/Asset.xformOp:rotateXYZ", t)[2] for t in range(3)] == [
        170.0, 185.0, 200.0]
    assert not check_file(root, follow_references=True).needs_fix
    assert sorted(p.name for p in tmp_path.iterdir()) == ["asset.usda", "out", "shot.usda",
                                                          "shot_fixed.usda"]


@pytest.mark.skipif(Sdf.FileFormat.FindByExtension("mtlx") is not None,
                    reason="this USD opens .mtlx files as layers (the usdMtlx plugin)")
def test_follow_references_skips_assets_that_are_no_layers(tmp_path):
    """A MaterialX reference is noted in skipped_assets; the referenced asset is repaired."""
    root, child = write_shot(tmp_path)
    material = tmp_path / "Bishop_mat.mtlx"
    material.write_text('<?xml version="1.0"?>\n<materialx version="1.38">\n</materialx>\n')
    shot = Usd.Stage.Open(str(root))
    shot.DefinePrim("/Shot/Looks").GetReferences().AddReference("./Bishop_mat.mtlx")
    shot.GetRootLayer().Save()
    del shot
    report = check_file(root, follow_references=True)
    assert report.skipped_assets == (str(material),)
    assert usd_json(report)["skipped_assets"] == [str(material)]
    assert report.changed_layers == (str(child),)
    assert check_file(root).skipped_assets == ()  # without following, nothing is opened
    fixed = repair_file(root, root, follow_references=True)
    assert fixed.skipped_assets == (str(material),) and fixed.changed_layers == (str(child),)
    material.unlink()  # missing or not, it is no layer: still no reason to fail
    assert check_file(root, follow_references=True).skipped_assets == (str(material),)
    child.unlink()  # a missing USD layer is
    with pytest.raises(UsdRepairError, match="a layer it brings in cannot be used"):
        check_file(root, follow_references=True)


def test_follow_references_stage_in_memory(tmp_path):
    root, child = write_shot(tmp_path)
    child_bytes = child.read_bytes()
    opened = Usd.Stage.Open(str(root))
    assert not repair_stage(opened).needs_fix  # the root layer alone has no rotations
    report = repair_stage(opened, follow_references=True)
    assert report.needs_fix
    attr = opened.GetPrimAtPath("/Shot").GetAttribute("xformOp:rotateXYZ")
    assert [attr.Get(t)[2] for t in range(3)] == [170.0, 185.0, 200.0]
    assert child.read_bytes() == child_bytes  # repair_stage does not save
    # The files are what the file functions read: unsaved edits of this process are refused.
    with pytest.raises(UsdRepairError, match="unsaved changes"):
        check_file(root, follow_references=True)
    Sdf.Layer.Find(str(child)).Reload()
    assert check_file(root, follow_references=True).needs_fix


def test_dry_run_changes_nothing(rng):
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateXOp()
    for t, x in enumerate([170.0, -175.0]):
        op.Set(x, t)
    text = stage.GetRootLayer().ExportToString()
    assert repair_layer(stage.GetRootLayer(), dry_run=True).needs_fix
    assert stage.GetRootLayer().ExportToString() == text


# ----------------------------------------------------------------------------------------
# Bad input: a clear error naming the file, the input untouched, nothing written
# ----------------------------------------------------------------------------------------

def _nan_file(path: Path):
    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateZXYOp()
    op.Set(Gf.Vec3f(0, 0, 0), 0)
    op.Set(Gf.Vec3f(0, float("nan"), 0), 3)
    stage.GetRootLayer().Save()


def _typed_file(path: Path, name: str, type_name, value):
    stage = Usd.Stage.CreateNew(str(path))
    prim = UsdGeom.Xform.Define(stage, "/P").GetPrim()
    attr = prim.CreateAttribute(name, type_name)
    attr.Set(value, 0)
    attr.Set(value, 1)
    stage.GetRootLayer().Save()


def _zero_quat_file(path: Path):
    stage = Usd.Stage.CreateNew(str(path))
    rotations = UsdSkel.Animation.Define(stage, "/Anim").CreateRotationsAttr()
    rotations.Set(Vt.QuatfArray([Gf.Quatf(1, 0, 0, 0)]), 0)
    rotations.Set(Vt.QuatfArray([Gf.Quatf(0, 0, 0, 0)]), 1)
    stage.GetRootLayer().Save()


def _truncated_crate(path: Path):
    good = path.with_name("good.usdc")
    stage = Usd.Stage.CreateNew(str(good))
    UsdGeom.Xform.Define(stage, "/P").AddRotateXOp().Set(1.0, 0)
    stage.GetRootLayer().Save()
    data = good.read_bytes()
    path.write_bytes(data[: len(data) // 2])


BAD = {
    "bvh text named .usda": ("scene.usda", lambda p: p.write_text("HIERARCHY\nROOT Hips\n{\n"),
                             "not a USD layer"),
    "binary noise named .usd": ("scene.usd", lambda p: p.write_bytes(bytes(range(256)) * 4),
                                "not a USD layer"),
    "truncated crate": ("scene.usdc", _truncated_crate, "not a USD layer"),
    "not a USD extension": ("scene.txt", lambda p: p.write_text("#usda 1.0\n"), ".txt"),
    "NaN sample": ("scene.usda", _nan_file, "time code 3: the sample is not finite"),
    "rotateXYZ typed float": ("scene.usda", lambda p: _typed_file(
        p, "xformOp:rotateXYZ", Sdf.ValueTypeNames.Float, 1.0), "rotateXYZ op must be float3"),
    "rotateXYZ typed string": ("scene.usda", lambda p: _typed_file(
        p, "xformOp:rotateXYZ:pivot", Sdf.ValueTypeNames.String, "x"), "got string"),
    "rotateY typed float3": ("scene.usdc", lambda p: _typed_file(
        p, "xformOp:rotateY", Sdf.ValueTypeNames.Float3, Gf.Vec3f(1, 2, 3)),
        "rotateY op must be float, double or half, got float3"),
    "zero quaternion": ("anim.usda", _zero_quat_file, "rotations"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input(tmp_path, case):
    name, make, words = BAD[case]
    source = tmp_path / name
    make(source)
    data = source.read_bytes()
    for call in (lambda: repair_file(source, tmp_path / "out.usda"),
                 lambda: repair_file(source, source), lambda: check_file(source)):
        with pytest.raises(UsdRepairError) as info:
            call()
        assert isinstance(info.value, ValueError)
        assert str(source) in str(info.value) and words in str(info.value)
    assert source.read_bytes() == data
    assert not (tmp_path / "out.usda").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_missing_file_is_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        check_file(tmp_path / "nope.usda")


def test_bad_options(tmp_path):
    stage = Usd.Stage.CreateInMemory()
    with pytest.raises(ValueError, match="threshold"):
        repair_stage(stage, threshold=-1)
    with pytest.raises(TypeError, match="lock_margin"):
        repair_layer(stage.GetRootLayer(), lock_margin="10")
    with pytest.raises(TypeError, match="layer"):
        repair_layer(stage)
    with pytest.raises(UsdRepairError, match="output"):
        repair_file(tmp_path / "a.usda", tmp_path / "a.bvh")


def test_error_pickles():
    import pickle

    err = UsdRepairError("bad", path="a.usd", attribute="/P.xformOp:rotateX")
    back = pickle.loads(pickle.dumps(err))
    assert str(back) == str(err) and back.attribute == err.attribute


def test_import_error_names_the_extra():
    code = ("import sys; sys.modules['pxr'] = None\n"
            "try:\n    import eulerfilter.usd\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "pip install 'eulerfilter[usd]'" in out


def test_value_blocks_stay_and_are_skipped():
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateXYZOp()
    layer = stage.GetRootLayer()
    path = op.GetAttr().GetPath()
    for t, z in [(0, 170.0), (2, -175.0), (3, -160.0)]:
        op.Set(Gf.Vec3f(0, 0, z), t)
    layer.SetTimeSample(path, 1, Sdf.ValueBlock())
    report = repair_layer(layer)
    assert report.ops[0].samples == 3 and report.ops[0].wrap_samples == (2.0, 3.0)
    assert isinstance(layer.QueryTimeSample(path, 1), Sdf.ValueBlock)
    assert [layer.QueryTimeSample(path, t)[2] for t in (0, 2, 3)] == [170.0, 185.0, 200.0]


def test_real_jump_reported_and_kept():
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateXYZOp(UsdGeom.XformOp.PrecisionDouble)
    for t, z in enumerate([0.0, 5.0, 100.0, 104.0]):
        op.Set(Gf.Vec3d(0, 0, z), t)
    report = repair_stage(stage)
    assert not report.needs_fix
    [(time, degrees)] = report.ops[0].real_jumps
    assert time == 2.0 and degrees == pytest.approx(95.0, abs=1e-9)
    assert usd_json(report)["real_jumps"] == [{"joint": "/P.xformOp:rotateXYZ", "frame": 2,
                                               "degrees": 95.0}]
    assert repair_stage(stage, threshold=120).ops[0].real_jumps == ()


def test_near_lock_reported():
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateYXZOp(UsdGeom.XformOp.PrecisionDouble)
    for t, x in enumerate([70.0, 85.0, 95.0, 60.0]):  # rotateYXZ: the middle angle is x
        op.Set(Gf.Vec3d(x, 0, 0), t)
    report = repair_stage(stage, dry_run=True)
    assert report.ops[0].near_lock_samples == (1.0, 2.0)
    assert usd_json(report)["near_lock_joints"] == ["/P.xformOp:rotateYXZ"]


@pytest.mark.parametrize("encoding", ["usda", "usdc"])
def test_dot_usd_keeps_its_encoding(tmp_path, encoding):
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/P").AddRotateXOp()
    for t, x in enumerate([170.0, -175.0]):
        op.Set(x, t)
    source = tmp_path / "a.usd"
    stage.GetRootLayer().Export(str(source), args={"format": encoding})
    target = tmp_path / "b.usd"
    repair_file(source, target)
    magic = b"PXR-USDC" if encoding == "usdc" else b"#usda 1."
    assert source.read_bytes()[:8] == magic and target.read_bytes()[:8] == magic
    assert Sdf.Layer.OpenAsAnonymous(str(target)).QueryTimeSample("/P.xformOp:rotateX", 1) == 185


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(op_type=st.sampled_from(THREE), precision=st.sampled_from(["float", "double"]),
       data=st.data())
def test_property_every_step_smallest_and_matrix_kept(op_type, precision, data):
    samples = data.draw(st.integers(2, 12))
    angle = st.floats(-720, 720, allow_nan=False, width=32)
    vecs = np.array(data.draw(st.lists(st.tuples(angle, angle, angle), min_size=samples,
                                       max_size=samples)), dtype=float)
    vecs = vecs.astype(DTYPE[precision]).astype(float)  # exactly what the file stores
    stage = Usd.Stage.CreateInMemory()
    prim = UsdGeom.Xform.Define(stage, "/P")
    op = prim.AddXformOp(OP_TYPE[op_type], PRECISION[precision])
    for t, v in enumerate(vecs):
        op.Set(VEC[precision](*v), t)
    before = [usd_matrix(prim.GetPrim(), t) for t in range(samples)]
    report = repair_stage(stage, threshold=180.0)  # no sample counts as a real jump
    seq, order = hand_seq(op_type)
    after = np.array([list(op.Get(t)) for t in range(samples)])[:, order]
    steps = np.abs(np.diff(after, axis=0)).sum(axis=1)
    slack = 1e-6 if precision == "double" else 2e-3
    excess = steps - smallest_steps(vecs[:, order], after)
    # Into a frame at gimbal lock the free a - s*c moves as its run needs (its own reading
    # kept, or moved evenly to the exit): by no more than the outer angles move across it.
    locked = np.abs(np.abs(vecs[:, order][:, 1]) - 90.0) < 1e-7
    allowed = np.full(len(steps), slack)
    for t in np.flatnonzero(locked[1:]) + 1:
        ends = after[[t - 1, min(t + 1, samples - 1)]]
        allowed[t - 1] += np.abs(ends[1, [0, 2]] - ends[0, [0, 2]]).sum()
    # Near lock the file's own reading may be kept where it shows nothing more.
    quiet = quiet_near_lock(vecs[:, order], after, seq, slack)
    assert ((excess <= allowed) | quiet).all()
    for t in range(samples):
        np.testing.assert_allclose(usd_matrix(prim.GetPrim(), t), before[t],
                                   atol=MATRIX_TOL[precision])
    assert report.needs_fix == bool((after != vecs[:, order]).any())
