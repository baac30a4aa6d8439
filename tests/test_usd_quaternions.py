"""USD quaternions: USD's own interpolation, orient ops, and how ``check`` counts sign flips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from eulerfilter.cli import main
from eulerfilter.usd import check_file, repair_file

QUATS = {"quatf": (Gf.Quatf, Vt.QuatfArray, UsdGeom.XformOp.PrecisionFloat),
         "quatd": (Gf.Quatd, Vt.QuatdArray, UsdGeom.XformOp.PrecisionDouble),
         "quath": (Gf.Quath, Vt.QuathArray, UsdGeom.XformOp.PrecisionHalf)}


TOLERANCE = {"quatf": 1e-6, "quatd": 1e-12, "quath": 1e-6}


def quat(cls, degrees, sign=1.0, axis=(0.0, 0.0, 1.0)):
    half = math.radians(degrees) / 2
    axis = np.asarray(axis) / np.linalg.norm(axis)
    return cls(sign * math.cos(half), *(sign * math.sin(half) * axis))


def angle(q) -> float:
    return math.degrees(2 * math.acos(min(1.0, abs(q.GetReal()) / q.GetLength())))


@pytest.mark.parametrize("kind", QUATS)
def test_usd_interpolates_quaternions_along_the_shortest_path(kind):
    # What docs/usd.md says: a negated sample does not make USD go the long way.
    cls, array, precision = QUATS[kind]
    stage = Usd.Stage.CreateInMemory()
    op = UsdGeom.Xform.Define(stage, "/A").AddOrientOp(precision)
    op.Set(quat(cls, 10), 0)
    op.Set(quat(cls, 30, -1.0), 1)
    assert angle(op.Get(0.5)) == pytest.approx(20, abs=0.1)
    anim = UsdSkel.Animation.Define(stage, "/Anim")
    anim.CreateJointsAttr(["j"])
    rotations = anim.CreateRotationsAttr()
    if kind == "quatf":  # the schema's type
        rotations.Set(array([quat(cls, 10)]), 0)
        rotations.Set(array([quat(cls, 30, -1.0)]), 1)
        assert angle(rotations.Get(0.5)[0]) == pytest.approx(20, abs=0.1)


def write_orient(path, kind, frames=40):
    """An Xform with a translate, an orient op re-signed Shepperd-style, and a scale."""
    cls, _, precision = QUATS[kind]
    stage = Usd.Stage.CreateNew(str(path))
    xform = UsdGeom.Xform.Define(stage, "/Rig/Arm")
    xform.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    op = xform.AddOrientOp(precision)
    xform.AddScaleOp().Set(Gf.Vec3f(1, 2, 1))
    signs = []
    for t in range(frames):
        q = quat(cls, 25.0 * t, 1.0, axis=(0.2, 0.5, 1.0))
        parts = np.array([*q.GetImaginary(), q.GetReal()])
        sign = 1.0 if parts[np.abs(parts).argmax()] > 0 else -1.0
        signs.append(sign)
        op.Set(quat(cls, 25.0 * t, sign, axis=(0.2, 0.5, 1.0)), t)
    stage.GetRootLayer().Save()
    assert -1.0 in signs
    return xform


@pytest.mark.parametrize("kind", QUATS)
def test_orient_samples_become_sign_continuous_with_transforms_unchanged(tmp_path, kind):
    source, target = tmp_path / "in.usda", tmp_path / "out.usda"
    write_orient(source, kind)
    report = repair_file(source, target)
    [op] = report.ops
    assert op.op_type == "orient" and op.value_type == kind and op.flip_samples
    assert report.needs_fix and not report.needs_euler_fix
    before, after = Usd.Stage.Open(str(source)), Usd.Stage.Open(str(target))
    attr = "/Rig/Arm.xformOp:orient"
    old = [before.GetAttributeAtPath(attr).Get(t) for t in range(40)]
    new = [after.GetAttributeAtPath(attr).Get(t) for t in range(40)]
    assert type(new[0]) is type(old[0])
    parts = np.array([[*q.GetImaginary(), q.GetReal()] for q in new], dtype=float)
    assert (np.sum(parts[1:] * parts[:-1], axis=1) >= 0).all()
    for t in range(40):
        assert new[t] == old[t] or new[t] == -old[t]
        m_before = UsdGeom.Xformable(before.GetPrimAtPath("/Rig/Arm")).GetLocalTransformation(t)
        m_after = UsdGeom.Xformable(after.GetPrimAtPath("/Rig/Arm")).GetLocalTransformation(t)
        # Only signs changed; USD's matrix goes through an axis and angle, so it may differ
        # in the last bits.
        np.testing.assert_allclose(np.array(m_after), np.array(m_before), rtol=0,
                                   atol=TOLERANCE[kind])
    assert not check_file(target).needs_fix


def test_orient_of_another_type_is_an_error(tmp_path):
    layer = Sdf.Layer.CreateNew(str(tmp_path / "a.usda"))
    prim = Sdf.CreatePrimInLayer(layer, "/A")
    spec = Sdf.AttributeSpec(prim, "xformOp:orient", Sdf.ValueTypeNames.Float4)
    layer.SetTimeSample(spec.path, 0, Gf.Vec4f(0, 0, 0, 1))
    layer.Save()
    with pytest.raises(ValueError, match="an orient op must be quatf, quatd or quath, got float4"):
        check_file(tmp_path / "a.usda")


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def test_check_notes_quaternion_flips_unless_strict(tmp_path, capsys):
    source = tmp_path / "arm.usda"
    write_orient(source, "quatf")
    code, out, _ = run(capsys, "check", source)
    assert code == 0
    assert out.splitlines()[0] == f"{source}: ok"
    assert "note" in out and "change quaternion sign" in out and "/Rig/Arm.xformOp:orient" in out
    code, out, _ = run(capsys, "check", "--strict-quaternions", source)
    assert code == 1 and "NEEDS FIX" in out
    code, _, _ = run(capsys, "fix", source, "-o", tmp_path / "fixed.usda")
    assert code == 0
    code, out, _ = run(capsys, "check", "--strict-quaternions", tmp_path / "fixed.usda")
    assert code == 0 and "change quaternion sign" not in out
