"""USD rotate-op repair against Gf.Rotation.DecomposeRotation with a hint, side by side.

One in-memory stage: ``--prims`` Xform prims (each of the six rotateXYZ..rotateZYX ops in
turn, double precision), each with ``--samples`` time samples from the naive conversion of a
smooth motion (canonical triplets: wraps and flips where the motion crosses +-180 or the
branch boundary, and a stretch close to gimbal lock). Times per sample, best of ``--repeat``:

- eulerfilter repair_layer: read every sample through Sdf, unroll each op in its own order,
  write the changed samples back (what ``fix`` does to a layer, without the file I/O);
- eulerfilter unroll only: the same curves as NumPy arrays (the mathematics alone);
- Gf DecomposeRotation(useHint=True): the per-sample tool a USD user reaches for, each sample
  decomposed with the previous output as the hint (matrices precomputed, not timed);
- UsdGeom GetLocalTransformation: the matrix that loop would need per sample (context).

Then the curves: largest one-sample step and total path (L1, degrees) of each, and how often
Gf's answer is farther from the previous frame than eulerfilter's when both get the same hint.

Run: ``.venv/bin/python benchmarks/bench_usd.py`` (needs ``pip install 'eulerfilter[usd]'``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom
from timing import best_time

from eulerfilter import euler_to_matrix, quat_to_euler, unroll
from eulerfilter.usd import repair_layer, rotate_op

OPS = ["rotateXYZ", "rotateXZY", "rotateYXZ", "rotateYZX", "rotateZXY", "rotateZYX"]
AXES = [Gf.Vec3d.XAxis(), Gf.Vec3d.YAxis(), Gf.Vec3d.ZAxis()]


def motion(samples: int, rng) -> np.ndarray:
    """Scalar-last quaternions of a smooth motion: a wandering axis at 6-14 degrees a sample."""
    t = np.arange(samples)
    axis = np.stack([np.sin(0.013 * t + rng.uniform(0, 6)), np.cos(0.021 * t),
                     np.sin(0.017 * t + 1.0)], axis=1)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = np.cumsum(np.deg2rad(10 + 4 * np.sin(0.05 * t)))
    return np.concatenate([axis * np.sin(angle / 2)[:, None], np.cos(angle / 2)[:, None]], axis=1)


def build(prims: int, samples: int, rng):
    stage = Usd.Stage.CreateInMemory()
    curves = []
    for k in range(prims):
        op_type = OPS[k % 6]
        seq, order = rotate_op("xformOp:" + op_type)[2:]
        angles = quat_to_euler(motion(samples, rng), seq, degrees=True)
        lock = slice(samples // 3, samples // 3 + 20)
        angles[lock, 1] = 90.0 - np.geomspace(1.0, 1e-9, 20)  # a pass close to gimbal lock
        vec = np.empty_like(angles)
        vec[:, list(order)] = angles
        xform = UsdGeom.Xform.Define(stage, f"/P{k}")
        op = xform.AddXformOp(getattr(UsdGeom.XformOp, "Type" + op_type[0].upper() +
                                      op_type[1:]), UsdGeom.XformOp.PrecisionDouble)
        layer = stage.GetRootLayer()
        with Sdf.ChangeBlock():
            for t, v in enumerate(vec.tolist()):
                layer.SetTimeSample(op.GetAttr().GetPath(), t, Gf.Vec3d(*v))
        curves.append((xform.GetPrim(), seq, list(order), angles))
    return stage, curves




def gf_curve(matrices, order, first) -> np.ndarray:
    a, b, c = (AXES[i] for i in order)
    out = [np.deg2rad(first)]
    for m in matrices[1:]:
        hint = out[-1]
        out.append(np.array(Gf.Rotation.DecomposeRotation(
            m, a, b, c, 1.0, hint[0], hint[1], hint[2], None, True, None)[:3]))
    return np.rad2deg(np.array(out))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prims", type=int, default=12)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(7)
    total = args.prims * args.samples
    stage, curves = build(args.prims, args.samples, rng)
    layer = stage.GetRootLayer()
    text = layer.ExportToString()

    def run_repair():
        layer.ImportFromString(text)  # the naive samples again (not part of the timing below)
        start = time.perf_counter()
        repair_layer(layer)
        return time.perf_counter() - start

    repair_time = min(run_repair() for _ in range(args.repeat))
    repaired = [np.array([list(layer.QueryTimeSample(p.GetPath().AppendProperty(
        "xformOp:" + "rotate" + seq.upper()), t)) for t in range(args.samples)])[:, order]
        for p, seq, order, _ in curves]
    unroll_time = best_time(lambda: [unroll(a, s, degrees=True, jump_threshold=30.0)
                                for _, s, _, a in curves], args.repeat)
    layer.ImportFromString(text)
    local_time = best_time(lambda: [UsdGeom.Xformable(curves[0][0]).GetLocalTransformation(t)
                               for t in range(args.samples)], args.repeat) * args.prims
    matrices = [[Gf.Matrix4d(Gf.Matrix3d(*m.T.ravel().tolist()), Gf.Vec3d(0.0))
                 for m in euler_to_matrix(a, s, degrees=True)] for _, s, _, a in curves]
    gf_curves = []

    def run_gf():
        gf_curves.clear()
        for (_, _, order, angles), mats in zip(curves, matrices, strict=True):
            gf_curves.append(gf_curve(mats, order, angles[0]))

    gf_time = best_time(run_gf, args.repeat)

    farther = 0
    worst_extra = 0.0
    for (_, _, order, _), mats, ours in zip(curves, matrices, repaired, strict=True):
        a, b, c = (AXES[i] for i in order)
        for t in range(1, args.samples):
            hint = np.deg2rad(ours[t - 1])
            gf = np.rad2deg(np.array(Gf.Rotation.DecomposeRotation(
                mats[t], a, b, c, 1.0, hint[0], hint[1], hint[2], None, True, None)[:3]))
            extra = np.abs(gf - ours[t - 1]).sum() - np.abs(ours[t] - ours[t - 1]).sum()
            farther += extra > 1e-6
            worst_extra = max(worst_extra, extra)

    def path(curve_list):
        steps = np.concatenate([np.abs(np.diff(c, axis=0)).sum(axis=1) for c in curve_list])
        return steps.max(), steps.sum()

    print(f"{args.prims} rotate ops x {args.samples} samples = {total} samples "
          f"(best of {args.repeat})\n")
    print(f"{'side':58s} {'us/sample':>10s} {'vs Gf':>8s}")
    rows = [("eulerfilter repair_layer (Sdf read + unroll + write)", repair_time),
            ("eulerfilter unroll only (NumPy)", unroll_time),
            ("Gf.Rotation.DecomposeRotation(useHint=True), sequential", gf_time),
            ("UsdGeom GetLocalTransformation (the matrices Gf needs)", local_time)]
    for name, seconds in rows:
        print(f"{name:58s} {1e6 * seconds / total:10.2f} {gf_time / seconds:7.1f}x")
    ours_max, ours_sum = path(repaired)
    gf_max, gf_sum = path(gf_curves)
    naive_max, naive_sum = path([a for *_, a in curves])
    print(f"\n{'curve':24s} {'max step (deg, L1)':>20s} {'path (deg, L1)':>16s}")
    for name, (m, s) in [("naive export", (naive_max, naive_sum)),
                         ("eulerfilter", (ours_max, ours_sum)), ("Gf with hint", (gf_max, gf_sum))]:
        print(f"{name:24s} {m:20.3f} {s:16.1f}")
    print(f"\nsame hint (eulerfilter's previous sample): Gf farther in {farther} of "
          f"{total - args.prims} samples, by up to {worst_extra:.3f} deg (L1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
