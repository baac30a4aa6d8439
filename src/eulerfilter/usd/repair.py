"""Repair the rotation time samples of USD layers through Pixar's Sdf/Usd API.

What changes, per attribute spec of a layer (its time samples only; default values, metadata,
every other attribute and prim stay as they are):

- a three-axis rotate op (``xformOp:rotateXYZ`` ... ``rotateZYX``, any suffix) is unrolled in
  its own order: ``rotateABC`` is ``seq = "abc"`` (lowercase = extrinsic, X of ``rotateXYZ``
  applied first) with the angles taken from the Vec3 in letter order, see
  :mod:`eulerfilter.usd.ops`; every sample becomes the equivalent triplet nearest the
  previous one (:func:`eulerfilter.unroll`, ``degrees=True``);
- a single-axis op (``rotateX/Y/Z``) gets whole-turn unwrapping (:func:`eulerfilter.unwrap_angles`);
- the ``rotations`` quaternion array of a SkelAnimation gets sign continuity per joint
  (:func:`eulerfilter.unflip_quat` along time), and so does an ``xformOp:orient`` op
  (``quatf``, ``quatd`` or ``quath``; any suffix): only signs change, so the transform at
  every time code stays bit-identical. USD itself interpolates quaternion samples along the
  shortest path, so these flips matter to consumers that blend components (engines, DCC
  keys), and a report counts them apart (:attr:`UsdReport.needs_euler_fix`).

The inverse flag of ``xformOpOrder`` (``!invert!xformOp:rotateXYZ``) reads the same attribute,
so the same repair keeps its matrix too. Values keep their type (``Gf.Vec3f`` stays ``Vec3f``,
``half`` stays ``half``); a repaired value is the repaired angle rounded to that type.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import shutil
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, Vt

from .. import unflip_quat
from ..checks import MAX_ANGLE
from ..fileio import OutputGroup, atomic_output, check_regular, open_regular, private_folder
from ..repair import (
    LOCK_MARGIN_DEG,
    REAL_JUMP_DEG,
    WIND_DEG,  # noqa: F401 (part of eulerfilter.usd.repair, as before)
    classify_repair,
    quat_angle,
    repair_values,
    rotation_change,
)
from .errors import UsdRepairError
from .ops import RotateOp, rotate_op
from .report import OpReport, RotationCurve, UsdReport

#: File extensions USD reads and writes here (``.usd`` may hold either encoding).
USD_EXTENSIONS = (".usd", ".usda", ".usdc")

_HOLD_DEG = 1e-3  # degrees a repaired float or half sample may round off, at least
# cppTypeName -> (Gf class, NumPy dtype)
_VEC3 = {"GfVec3f": (Gf.Vec3f, np.float32, Vt.Vec3fArray),
         "GfVec3d": (Gf.Vec3d, np.float64, Vt.Vec3dArray),
         "GfVec3h": (Gf.Vec3h, np.float16, Vt.Vec3hArray)}
_SCALAR = {"float": (Vt.Float, np.float32), "double": (Vt.Double, np.float64),
           "GfHalf": (Vt.Half, np.float16)}
_QUATS = {"VtArray<GfQuatf>": (Vt.QuatfArray, np.float32),
          "VtArray<GfQuatd>": (Vt.QuatdArray, np.float64),
          "VtArray<GfQuath>": (Vt.QuathArray, np.float16)}
_QUAT = {"GfQuatf": (Gf.Quatf, np.float32, Vt.QuatfArray),
         "GfQuatd": (Gf.Quatd, np.float64, Vt.QuatdArray),
         "GfQuath": (Gf.Quath, np.float16, Vt.QuathArray)}
_ORIENT = re.compile(r"\AxformOp:orient(:.+)?\Z")
_SKEL_TYPES = ("SkelAnimation", "")  # "" : an over or untyped def, typed in another layer


def _check_degrees(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number of degrees, got {type(value).__name__}")
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive number of degrees, got {value!r}")
    return float(value)


class _Plan:
    """The reports and the pending writes of one layer: nothing is written before all is read."""

    def __init__(self, layer: Sdf.Layer, name: str):
        self.layer = layer
        self.name = name
        self.reports: list[OpReport] = []
        self.curves: list[RotationCurve] = []  # rotate ops only, for pictures
        self.writes: list[tuple[Sdf.Path, float, object]] = []

    def error(self, message: str, attribute=None) -> UsdRepairError:
        return UsdRepairError(message, path=self.name,
                              attribute=None if attribute is None else str(attribute))

    def apply(self) -> None:
        if not self.writes:
            return
        if not self.layer.permissionToEdit:
            raise self.error("the layer is not editable (permissionToEdit is off)")
        with Sdf.ChangeBlock():
            for path, time, value in self.writes:
                self.layer.SetTimeSample(path, time, value)


def _samples(plan: _Plan, spec) -> tuple[list[float], list[object]]:
    """Sorted time codes and values of an attribute spec, value blocks left out."""
    samples = spec.GetInfo("timeSamples") if spec.HasInfo("timeSamples") else {}
    times = sorted(samples)
    kept = [t for t in times if not isinstance(samples[t], Sdf.ValueBlock)]
    return kept, [samples[t] for t in kept]


def _finite(plan: _Plan, spec, times, array: np.ndarray) -> None:
    if not len(times):
        return  # an empty timeSamples dictionary: nothing to check, nothing to repair
    bad = ~np.isfinite(array).reshape(len(times), -1).all(axis=1)
    if bad.any():
        raise plan.error(f"time code {_fmt(times[int(np.argmax(bad))])}: the sample is not "
                         "finite (NaN or infinity)", spec.path)
    big = np.abs(array).reshape(len(times), -1).max(axis=1, initial=0.0) > MAX_ANGLE
    if big.any():
        raise plan.error(f"time code {_fmt(times[int(np.argmax(big))])}: expected angles within "
                         f"+-{MAX_ANGLE:g} degrees, got {float(np.abs(array).max())!r}",
                         spec.path)


def _check_types(plan: _Plan, spec, times, values, cls) -> None:
    if all(type(value) is cls for value in values):
        return
    for t, value in zip(times, values, strict=True):
        if not isinstance(value, cls):
            raise plan.error(f"time code {_fmt(t)}: expected a {spec.typeName} sample, got "
                             f"{type(value).__name__}", spec.path)


def _time_step(times) -> float:
    """Return the attribute's own spacing of time codes: the median step between samples.

    1.0 for fewer than two samples. Holes (a missing sample) do not move a median.
    """
    if len(times) < 2:
        return 1.0
    return float(np.median(np.diff(np.asarray(times, dtype=np.float64))))


def _fmt(t: float) -> str:
    return f"{t:g}"


def _stored(plan: _Plan, spec, times, before: np.ndarray, target: np.ndarray, dtype):
    """``target`` as the value type stores it, or ``before`` with a warning if it cannot.

    A repaired sample must keep its rotation to the type's precision near its own value
    (two steps of the type at its own magnitude, a turn at least; never finer than
    ``_HOLD_DEG``, 0.001 degrees): a ``float`` or ``half``
    moved to a large magnitude rounds to another rotation (``float`` 12.3 unrolled next to
    99999992 would turn by 3.7 degrees; a ``half`` past 65504 becomes infinite). Then the
    attribute keeps every sample as it is, and the warning says where and by how much.
    Returns ``(after, warnings)``.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        after = target.astype(dtype).astype(np.float64)
        # One step of the type at the sample's own magnitude (a turn at least), or
        # _HOLD_DEG where that is finer (a float spinning for dozens of turns is repaired).
        step = np.finfo(dtype).eps * np.exp2(np.floor(np.log2(np.maximum(np.abs(before),
                                                                          360.0))))
        step = np.maximum(2.0 * step, _HOLD_DEG)
        error = np.abs(after - target)
    lost = ~(error <= step)  # NaN and infinity count as lost
    if not lost.any():
        return after, ()
    flat = lost.reshape(len(times), -1).any(axis=1)
    row = int(np.argmax(flat))
    worst = error.reshape(len(times), -1)[row].max()
    if np.isfinite(after.reshape(len(times), -1)[row]).all():
        what = f"would turn its rotation by {worst:.3g} degrees"
    else:
        what = "would pass the largest value the type holds"
    warning = (f"{plan.name}: {spec.path}: left unchanged: stored as {spec.typeName}, the "
               f"repair of time code {_fmt(times[row])} {what} ({int(flat.sum())} of "
               f"{len(times)} samples cannot be held); store it as double to repair it")
    return before.copy(), (warning,)


def _real_jumps(times, jumps: np.ndarray):
    """``(time, degrees)`` of every real jump: ``jumps`` per sample, 0 where none."""
    frames = np.flatnonzero(jumps > 0)
    return tuple((float(times[f]), float(jumps[f])) for f in frames)


def _at(times, mask: np.ndarray) -> tuple:
    """Return the time codes where ``mask`` is True."""
    return tuple(times[r] for r in np.flatnonzero(mask).tolist())


def _turn_tol(before: np.ndarray, after: np.ndarray, dtype) -> np.ndarray:
    """How close to whole turns a stored difference is a wrap: the type's rounding, and 1e-6."""
    return 1e-6 + 4.0 * np.finfo(dtype).eps * np.maximum(np.abs(before), np.abs(after))


def _repair_three(plan: _Plan, spec, op: RotateOp, threshold: float, lock_margin: float):
    cls, dtype, array_type = _VEC3[spec.typeName.cppTypeName]
    times, values = _samples(plan, spec)
    _check_types(plan, spec, times, values, cls)
    # Through a Vt array: one C++ copy, then NumPy reads its buffer (exact for every type).
    stored = np.array(array_type(values), dtype=np.float64).reshape(-1, 3)
    _finite(plan, spec, times, stored)
    order = list(op.order)
    before = stored[:, order]
    target = repair_values(before, op.seq, degrees=True, threshold=threshold)
    after, warnings = _stored(plan, spec, times, before, target, dtype)  # the value as stored
    rows = np.flatnonzero((after != before).any(axis=1))
    if rows.size:
        back = np.empty((rows.size, 3), dtype=dtype)
        back[:, order] = after[rows]
        written = array_type.FromNumpy(back)  # one conversion; items are `cls` values
        plan.writes += [(spec.path, times[r], written[i]) for i, r in enumerate(rows.tolist())]
    found = classify_repair(before, after, op.seq, degrees=True, threshold=threshold,
                            lock_margin=lock_margin, turn_tol=_turn_tol(before, after, dtype))
    change = (rotation_change(before[rows], after[rows], op.seq, degrees=True) if rows.size
              else np.zeros(0))
    plan.curves.append(RotationCurve(plan.name, str(spec.path), op.op_type, op.seq,
                                     np.array(times, dtype=np.float64), before, after,
                                     found.near_lock))
    plan.reports.append(
        OpReport(
            layer=plan.name,
            attribute=str(spec.path),
            op_type=op.op_type,
            seq=op.seq,
            value_type=str(spec.typeName),
            samples=len(times),
            wrap_samples=_at(times, found.wraps),
            flip_samples=_at(times, found.flips),
            repaired_steps=_at(times, found.repaired_steps),
            channels_changed=int((after != before).any(axis=0).sum()),
            real_jumps=_real_jumps(times, found.jumps),
            near_lock_samples=_at(times, found.near_lock),
            worst_step_before=float(found.worst_step_before),
            worst_step_after=float(found.worst_step_after),
            max_rotation_change=float(change.max(initial=0.0)),
            warnings=warnings,
            time_step=_time_step(times),
            **_order_report(found),
        )
    )


def _order_report(found) -> dict:
    """Worst wobble before and after (real jumps aside), lock clearance, winding, advice."""
    if len(found.before) == 0:
        return {}
    advice = found.advice
    return {
        "worst_wobble_before": float(found.worst_wobble_before),
        "worst_wobble_after": float(found.worst_wobble_after),
        "lock_clearance": float(found.lock_clearance),
        "winds": bool(found.winds),
        "advice": None if advice is None else (advice.seq, round(advice.clearance, 6)),
    }


def _repair_single(plan: _Plan, spec, op: RotateOp, threshold: float):
    wrap, dtype = _SCALAR[spec.typeName.cppTypeName]
    times, values = _samples(plan, spec)
    for t, value in zip(times, values, strict=True):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise plan.error(f"time code {_fmt(t)}: expected a {spec.typeName} sample, got "
                             f"{type(value).__name__}", spec.path)
    before = np.array(values, dtype=np.float64)
    _finite(plan, spec, times, before)
    # One angle, read as a triplet of its axis first (the others 0): whole turns only.
    axis = op.op_type[-1]
    seq = axis + {"X": "YZ", "Y": "ZX", "Z": "XY"}[axis]
    padded = np.zeros((len(times), 3))
    padded[:, 0] = before
    target = repair_values(padded, seq, degrees=True, threshold=threshold, turns_only=True)
    after, warnings = _stored(plan, spec, times, before, target[:, 0], dtype)
    rows = np.flatnonzero(after != before)
    for row in rows.tolist():
        plan.writes.append((spec.path, times[row], wrap(float(after[row]))))
    repaired = padded.copy()
    repaired[:, 0] = after
    found = classify_repair(padded, repaired, seq, degrees=True, threshold=threshold,
                            turns_only=True, turn_tol=_turn_tol(padded, repaired, dtype))
    # About one axis the rotation change is the residual off whole turns, exactly.
    change = np.abs(np.mod(after[rows] - before[rows] + 180.0, 360.0) - 180.0)
    plan.curves.append(RotationCurve(plan.name, str(spec.path), op.op_type,
                                     op.op_type[-1].lower(), np.array(times, dtype=np.float64),
                                     before[:, None], after[:, None],
                                     np.zeros(len(times), dtype=bool)))
    plan.reports.append(
        OpReport(
            layer=plan.name,
            attribute=str(spec.path),
            op_type=op.op_type,
            seq=None,
            value_type=str(spec.typeName),
            samples=len(times),
            wrap_samples=_at(times, found.wraps),
            flip_samples=_at(times, found.flips),
            repaired_steps=_at(times, found.repaired_steps),
            channels_changed=int(rows.size > 0),
            real_jumps=_real_jumps(times, found.jumps),
            near_lock_samples=(),
            worst_step_before=float(found.worst_step_before),
            worst_step_after=float(found.worst_step_after),
            max_rotation_change=float(change.max(initial=0.0)),
            warnings=warnings,
            time_step=_time_step(times),
        )
    )


def _sweep(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Degrees interpolation sweeps from quaternion p to q (as stored: the sign counts)."""
    dot = np.sum(p * q, axis=-1) / (np.linalg.norm(p, axis=-1) * np.linalg.norm(q, axis=-1))
    return np.rad2deg(2.0 * np.arccos(np.clip(dot, -1.0, 1.0)))


def _repair_quats(plan: _Plan, spec, threshold: float):
    cls, dtype = _QUATS[spec.typeName.cppTypeName]
    times, values = _samples(plan, spec)
    _check_types(plan, spec, times, values, cls)
    sizes = {len(v) for v in values}
    if len(sizes) > 1:
        first = next(t for t, v in zip(times, values, strict=True) if len(v) != len(values[0]))
        raise plan.error(f"time code {_fmt(first)}: the number of joint rotations changes "
                         f"(expected {len(values[0])} as at time code {_fmt(times[0])})",
                         spec.path)
    joints = sizes.pop() if sizes else 0
    # Gf quaternions are (real, imaginary) to construct, but their memory (and NumPy) layout
    # is (i, j, k, real): scalar-last, eulerfilter's default.
    before = np.array([np.asarray(v, dtype=np.float64).reshape(joints, 4) for v in values],
                      dtype=np.float64).reshape(len(times), joints, 4)
    _quat_plan(plan, spec, times, before, "rotations", threshold,
               lambda row: cls.FromNumpy(row.astype(dtype)))


def _repair_orient(plan: _Plan, spec, threshold: float):
    cls, dtype, array_type = _QUAT[spec.typeName.cppTypeName]
    times, values = _samples(plan, spec)
    _check_types(plan, spec, times, values, cls)
    before = np.array(array_type(values), dtype=np.float64).reshape(len(times), 1, 4)

    def value(row):
        return array_type.FromNumpy(row.astype(dtype))[0]

    _quat_plan(plan, spec, times, before, "orient", threshold, value)


def _quat_plan(plan: _Plan, spec, times, before: np.ndarray, op_type: str, threshold: float,
               value) -> None:
    """Sign continuity along time for ``before`` (times, joints, 4); plan writes, report."""
    _finite(plan, spec, times, before)
    joints = before.shape[1]
    after = before
    if len(times) >= 2 and joints:
        try:
            after = unflip_quat(before, axis=0)
        except ValueError as exc:
            raise plan.error(str(exc).replace("quat:", f"{op_type}:", 1), spec.path) from None
    flipped = (after != before).any(axis=2)  # (times, joints)
    rows = np.flatnonzero(flipped.any(axis=1))
    for row in rows.tolist():
        plan.writes.append((spec.path, times[row], value(after[row])))
    sweep_before = _sweep(before[:-1], before[1:]) if len(times) >= 2 else np.zeros((0,))
    sweep_after = _sweep(after[:-1], after[1:]) if len(times) >= 2 else np.zeros((0,))
    # The rotation angle of each step (the engine's one formula), the largest over joints.
    unit = before / np.linalg.norm(before, axis=-1, keepdims=True)
    moves = np.zeros(len(times))
    if len(times) >= 2:
        moves[1:] = quat_angle(unit[:-1], unit[1:], degrees=True).max(axis=1, initial=0.0)
    sign = np.where(flipped, 1, 0)
    repaired = np.flatnonzero((sign[1:] != sign[:-1]).any(axis=1)) + 1
    plan.reports.append(
        OpReport(
            layer=plan.name,
            attribute=str(spec.path),
            op_type=op_type,
            seq=None,
            value_type=str(spec.typeName),
            samples=len(times),
            wrap_samples=(),
            flip_samples=tuple(times[r] for r in rows.tolist()),
            repaired_steps=tuple(times[r] for r in repaired.tolist()),
            channels_changed=int(flipped.any(axis=0).sum()),
            real_jumps=_real_jumps(times, np.where(moves > threshold, moves, 0.0)),
            near_lock_samples=(),
            worst_step_before=float(sweep_before.max(initial=0.0)),
            worst_step_after=float(sweep_after.max(initial=0.0)),
            max_rotation_change=0.0,
            time_step=_time_step(times),
        )
    )


def _plan_layer(layer: Sdf.Layer, name: str, threshold: float, lock_margin: float) -> _Plan:
    """Read every rotation attribute of ``layer`` and work out its repair (nothing written).

    A crate file's values are read only now: one USD cannot unpack (a corrupt file) is a
    :class:`UsdRepairError`, as is text that is not UTF-8.
    """
    try:
        return _plan_values(layer, name, threshold, lock_margin)
    except Tf.ErrorException as exc:
        raise UsdRepairError(f"USD cannot read a value of the layer: {_tf_message(exc)}",
                             path=name) from None
    except UnicodeError:
        raise UsdRepairError("the layer holds text that is not UTF-8", path=name) from None


def _plan_values(layer: Sdf.Layer, name: str, threshold: float, lock_margin: float) -> _Plan:
    plan = _Plan(layer, name)
    paths: list[Sdf.Path] = []
    layer.Traverse(Sdf.Path.absoluteRootPath,
                   lambda path: paths.append(path) if path.IsPropertyPath() else None)
    for path in paths:  # Sdf's traversal order: a prim's children before its own properties
        spec = layer.GetAttributeAtPath(path)
        if spec is None or not spec.HasInfo("timeSamples"):
            continue
        cpp = spec.typeName.cppTypeName
        op = rotate_op(spec.name)
        if op is not None:
            if op.seq is not None and cpp in _VEC3:
                _repair_three(plan, spec, op, threshold, lock_margin)
            elif op.seq is None and cpp in _SCALAR:
                _repair_single(plan, spec, op, threshold)
            else:
                wanted = "float3, double3 or half3" if op.seq else "float, double or half"
                raise plan.error(f"a {op.op_type} op must be {wanted}, got {spec.typeName}",
                                 path)
        elif (spec.name == "rotations" and cpp in _QUATS
              and spec.owner.typeName in _SKEL_TYPES):
            _repair_quats(plan, spec, threshold)
        elif _ORIENT.match(spec.name):
            if cpp not in _QUAT:
                raise plan.error(f"an orient op must be quatf, quatd or quath, got "
                                 f"{spec.typeName}", path)
            _repair_orient(plan, spec, threshold)
    return plan


def repair_layer(layer, *, threshold=REAL_JUMP_DEG, lock_margin=LOCK_MARGIN_DEG, dry_run=False):
    r"""Repair the rotation time samples of one Sdf layer in place; return the report.

    Every attribute spec of the layer (in every prim, variant and class) is looked at: three-axis
    rotate ops are unrolled in their own order (``rotateABC`` is ``seq = "abc"``, angles taken
    from the Vec3 in letter order, see Conventions), single-axis rotate ops unwrapped by whole
    turns, SkelAnimation ``rotations`` made sign-continuous per joint and ``xformOp:orient``
    quaternions along time (only signs change, so the transform at each time code stays). Only
    time samples whose stored value changes are written; default values, metadata and every
    other attribute stay.
    All values are read and checked before anything is written, so an error leaves the layer
    as it was.

    Parameters
    ----------
    layer : pxr.Sdf.Layer
        The layer to repair (references and payloads are other layers: see
        :func:`repair_stage`).
    threshold : float, optional
        Degrees: a one-sample rotation change above it is reported as a real jump, and
        unrolled with :func:`eulerfilter.unroll`'s ``jump_threshold`` rule.
    lock_margin : float, optional
        Degrees: a middle angle this close to +-90 is reported as near gimbal lock.
    dry_run : bool, optional
        Report only; change nothing (what ``check`` does).

    Returns
    -------
    UsdReport
        One :class:`OpReport` per time-sampled rotation attribute.

    Raises
    ------
    UsdRepairError
        A rotate op whose type is not a vector (or not a scalar, for ``rotateX/Y/Z``), an
        orient op that is not ``quatf``/``quatd``/``quath``, a
        sample that is not finite or beyond +-1e8 degrees, a zero quaternion, or a read-only
        layer with changes; the message names the layer, the attribute and the time code.

    Examples
    --------
    >>> from pxr import Gf, Sdf, Usd, UsdGeom
    >>> stage = Usd.Stage.CreateInMemory()
    >>> op = UsdGeom.Xform.Define(stage, "/Spin").AddRotateXYZOp()
    >>> for time, z in enumerate([0.0, 100.0, -160.0, -60.0]):
    ...     _ = op.Set(Gf.Vec3f(0.0, 0.0, z), time)
    >>> report = repair_layer(stage.GetRootLayer())
    >>> report.ops[0].wrap_samples
    (2.0, 3.0)
    >>> [op.Get(t)[2] for t in range(4)]
    [0.0, 100.0, 200.0, 300.0]
    """
    threshold = _check_degrees(threshold, "threshold")
    lock_margin = _check_degrees(lock_margin, "lock_margin")
    if not isinstance(layer, Sdf.Layer):
        raise TypeError(f"layer: expected a pxr.Sdf.Layer, got {type(layer).__name__}")
    plan = _plan_layer(layer, layer.identifier, threshold, lock_margin)
    if not dry_run:
        plan.apply()
    return UsdReport(layer.identifier, (layer.identifier,), tuple(plan.reports), threshold,
                     lock_margin)


def stage_layers(stage, *, follow_references=False) -> list:
    """Return the layers :func:`repair_stage` works on: the root layer, then the others.

    Parameters
    ----------
    stage : pxr.Usd.Stage
    follow_references : bool, optional
        Also every other layer the stage uses (sublayers, references, payloads, value clips),
        except the session layer and its sublayers and the layers USD generates for itself
        (the manifest of a value clip set that names none).

    Returns
    -------
    list of pxr.Sdf.Layer

    Examples
    --------
    >>> from pxr import Usd
    >>> stage = Usd.Stage.CreateInMemory()
    >>> stage_layers(stage) == [stage.GetRootLayer()]
    True
    """
    root = stage.GetRootLayer()
    layers = [root]
    if follow_references:
        session = set(stage.GetLayerStack(includeSessionLayers=True)) - set(
            stage.GetLayerStack(includeSessionLayers=False))
        others = [layer for layer in stage.GetUsedLayers()
                  if layer != root and layer not in session and not _generated(layer)]
        layers += sorted(others, key=lambda layer: layer.identifier)
    return layers


#: Display names of the anonymous layers USD makes for itself (a value clip set's manifest).
_GENERATED = ("generated_manifest.usda",)


def _generated(layer) -> bool:
    """Tell whether ``layer`` is one USD generated for itself (not a file of the user's)."""
    return layer.anonymous and layer.GetDisplayName() in _GENERATED


def repair_stage(stage, *, follow_references=False, threshold=REAL_JUMP_DEG,
                 lock_margin=LOCK_MARGIN_DEG, dry_run=False):
    """Repair the rotation time samples of an open stage's layers in memory; return the report.

    The root layer is repaired as :func:`repair_layer` does; with ``follow_references`` also
    every other layer the stage uses (sublayers, references, payloads; not the session
    layer). All layers are read and checked before any is changed. Nothing is saved: call
    ``layer.Save()`` or :func:`write_layer` for the layers in ``report.changed_layers``.

    Parameters
    ----------
    stage : pxr.Usd.Stage
    follow_references : bool, optional
        Repair the layers the root layer brings in, too.
    threshold, lock_margin : float, optional
        Degrees, as for :func:`repair_layer`.
    dry_run : bool, optional
        Report only; change nothing.

    Returns
    -------
    UsdReport

    Examples
    --------
    >>> from pxr import Gf, Usd, UsdGeom
    >>> stage = Usd.Stage.CreateInMemory()
    >>> op = UsdGeom.Xform.Define(stage, "/Lid").AddRotateXOp()
    >>> for time, x in enumerate([170.0, -175.0, -160.0]):
    ...     _ = op.Set(x, time)
    >>> repair_stage(stage).needs_fix, [op.Get(t) for t in range(3)]
    (True, [170.0, 185.0, 200.0])
    """
    threshold = _check_degrees(threshold, "threshold")
    lock_margin = _check_degrees(lock_margin, "lock_margin")
    if not isinstance(stage, Usd.Stage):
        raise TypeError(f"stage: expected a pxr.Usd.Stage, got {type(stage).__name__}")
    layers = stage_layers(stage, follow_references=follow_references)
    plans = [_plan_layer(layer, layer.identifier, threshold, lock_margin) for layer in layers]
    if not dry_run:
        for plan in plans:
            plan.apply()
    return UsdReport(layers[0].identifier, tuple(layer.identifier for layer in layers),
                     tuple(r for plan in plans for r in plan.reports), threshold, lock_margin)


def is_usd_path(path) -> bool:
    """Tell whether ``path`` has a USD layer extension (``.usd``, ``.usda``, ``.usdc``).

    Examples
    --------
    >>> is_usd_path("shot/scene.USDA"), is_usd_path("walk.bvh")
    (True, False)
    """
    return Path(path).suffix.lower() in USD_EXTENSIONS


def _check_encoding(encoding) -> None:
    if encoding not in (None, "usda", "usdc"):
        raise ValueError(f"encoding: expected 'usda', 'usdc' or None, got {encoding!r}")


def _encoding(path: Path, encoding=None) -> str:
    """``"usdc"`` for a crate file, ``"usda"`` for text (a ``.usd`` may be either).

    ``encoding`` is what a file without a USD extension holds (the caller read its content).
    """
    suffix = path.suffix.lower()
    if suffix in (".usda", ".usdc"):
        return suffix[1:]
    if suffix != ".usd" and encoding is not None:
        return encoding
    with open_regular(path) as file:
        return "usdc" if file.read(8) == b"PXR-USDC" else "usda"


def _tf_message(exc: Exception) -> str:
    """Return the last reason of a Tf error, without the C++ function and source line."""
    try:
        text = str(exc).strip()
    except UnicodeError:  # USD quotes the offending line, whose bytes are not UTF-8
        return "the file holds text that is not UTF-8"
    if not text:
        return repr(exc)
    # "Error in 'function' at line N in file F : 'message'", the message perhaps over lines.
    reasons = re.findall(r"Error in .*? : '(.*?)'(?=\s*Error in |\s*$)", text, re.DOTALL)
    text = reasons[0] if reasons else text.splitlines()[-1]
    text = re.sub(r"pxrInternal_v\w+?__pxrReserved__::", "", text)
    return " ".join(text.split())


def read_layer(path, *, encoding=None):
    """Open a USD file as a new anonymous layer of its own (USD's layer registry untouched).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.usd``, ``.usda`` or ``.usdc`` file.
    encoding : {"usda", "usdc"}, optional
        For a file with another extension: read it as text (``"usda"``) or crate
        (``"usdc"``). Without it such a file is refused.

    Returns
    -------
    pxr.Sdf.Layer

    Raises
    ------
    OSError
        The file does not exist or cannot be read.
    UsdRepairError
        Not a USD extension, or USD cannot read the file (not USD, truncated, corrupt).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "a.usda")
    >>> with open(path, "w") as file:
    ...     _ = file.write('#usda 1.0' + chr(10) + 'def Xform "A" {}' + chr(10))
    >>> layer = read_layer(path)
    >>> [str(prim.path) for prim in layer.rootPrims]
    ['/A']
    >>> os.rename(path, path[:-5] + ".scene")  # another extension: say what it holds
    >>> layer = read_layer(path[:-5] + ".scene", encoding="usda")
    >>> [str(prim.path) for prim in layer.rootPrims]
    ['/A']
    """
    path = Path(path)
    _check_encoding(encoding)
    if not is_usd_path(path) and encoding is None:
        got = path.suffix or "no extension"
        raise UsdRepairError(f"expected a .usd, .usda or .usdc file, got {got}", path=str(path))
    with open_regular(path):  # OSError with the file's name; a FIFO is refused, never read
        pass
    try:
        if is_usd_path(path):
            layer = Sdf.Layer.OpenAsAnonymous(str(path))
        else:
            layer = _open_as(path, encoding)
    except Tf.ErrorException as exc:
        raise UsdRepairError(f"not a USD layer USD can read: {_tf_message(exc)}",
                             path=str(path)) from None
    if layer is None:
        raise UsdRepairError("not a USD layer USD can read", path=str(path))
    return layer


def _open_as(path: Path, encoding: str):
    """Open a file with a foreign extension as an in-memory layer of ``encoding``.

    USD picks the format by extension only, so the file is read through a link named
    ``layer.usda``/``layer.usdc`` (a copy where links are refused) in a private temporary
    folder, removed before returning.
    """
    with private_folder() as folder:
        alias = os.path.join(folder, "layer." + encoding)
        try:
            os.symlink(os.path.abspath(path), alias)
        except OSError:
            shutil.copyfile(path, alias)
        opened = Sdf.Layer.OpenAsAnonymous(alias)
        if opened is None:
            return None
        layer = Sdf.Layer.CreateAnonymous("." + encoding)
        layer.TransferContent(opened)  # every value read now, while the alias exists
        del opened
    return layer


def write_layer(layer, path, *, encoding=None, follow_links=False, group=None) -> None:
    """Write a layer to ``path`` atomically: a temporary file beside it, then a rename.

    The temporary file has the destination's extension (USD picks the format from it), so a
    reader never sees a partial file and a failure leaves ``path`` as it was.

    Parameters
    ----------
    layer : pxr.Sdf.Layer
    path : str or os.PathLike
        ``.usda`` is written as text, ``.usdc`` as crate, ``.usd`` as ``encoding``.
    encoding : {"usda", "usdc"}, optional
        For a ``.usd`` destination (default: USD's default, crate); needed for a
        destination with another extension (its temporary file is named ``.usda`` or
        ``.usdc``, then renamed to ``path``).
    follow_links : bool, optional
        Write through a symbolic link at ``path`` onto the file it names (an in-place
        repair); otherwise the link itself is replaced.
    group : eulerfilter.fileio.OutputGroup, optional
        Write aside only: the file is renamed into place when the group ends (all or
        nothing for several layers).

    Examples
    --------
    >>> import os, tempfile
    >>> from pxr import Sdf
    >>> layer = Sdf.Layer.CreateAnonymous()
    >>> _ = Sdf.CreatePrimInLayer(layer, "/A")
    >>> path = os.path.join(tempfile.mkdtemp(), "a.usd")
    >>> write_layer(layer, path, encoding="usda")
    >>> with open(path) as file:
    ...     file.read(5)
    '#usda'
    """
    target = Path(path)
    _check_encoding(encoding)
    if not is_usd_path(target) and encoding is None:
        raise UsdRepairError(f"expected a .usd, .usda or .usdc output, got "
                             f"{target.suffix or 'no extension'}", path=str(target))
    args = {"format": encoding} if encoding and target.suffix.lower() == ".usd" else {}
    suffix = target.suffix if is_usd_path(target) else "." + encoding
    # USD writes only to a path whose extension names the format: export into a private
    # folder, then move the bytes into place through the one atomic writer, which writes
    # through symbolic links, keeps the file mode and leaves no temporary file behind.
    with private_folder() as folder:
        exported = os.path.join(folder, "layer" + suffix)
        try:
            written = layer.Export(exported, args=args)
        except Tf.ErrorException as exc:
            raise UsdRepairError(f"USD could not write the layer: {_tf_message(exc)}",
                                 path=str(target)) from None
        if not written:
            raise UsdRepairError("USD could not write the layer", path=str(target))
        output = atomic_output if group is None else group.open
        with open(exported, "rb") as source, output(target, "wb",
                                                    follow_links=follow_links) as destination:
            shutil.copyfileobj(source, destination)


def _usd_errors(function):
    """Turn what USD raises reading a bad file into a :class:`UsdRepairError` naming it.

    A Tf error or bytes that are not UTF-8: a bad input is never an internal error.
    """

    @functools.wraps(function)
    def guarded(path, *args, **kwargs):
        try:
            return function(path, *args, **kwargs)
        except Tf.ErrorException as exc:
            raise UsdRepairError(f"USD cannot read it: {_tf_message(exc)}",
                                 path=str(path)) from None
        except UnicodeError:
            raise UsdRepairError("the file holds text that is not UTF-8",
                                 path=str(path)) from None

    return guarded


@_usd_errors
def repair_file(path_in, path_out, *, follow_references=False, threshold=REAL_JUMP_DEG,
                lock_margin=LOCK_MARGIN_DEG, encoding=None):
    """Repair the rotation time samples of a USD file's own layer and write it to ``path_out``.

    References, payloads and sublayers are other files and are not changed, unless
    ``follow_references`` (in place only: then each changed file the stage uses is replaced
    where it is, all or none: every file is written aside first, and the renames start only
    when all are ready). ``path_out``
    is written atomically (temporary file with the same extension beside it, then a rename),
    as text for ``.usda``, crate for ``.usdc``; a ``.usd`` keeps the input's encoding. The
    input is only read (unless ``path_out`` is the same file: then it is replaced, and only
    if something changed). On any error nothing is written.

    Parameters
    ----------
    path_in, path_out : str or os.PathLike
        ``.usd``, ``.usda`` or ``.usdc`` files; they may be the same (in-place repair).
    follow_references : bool, optional
        Also repair the sublayers, references and payloads the file brings in (opened as a
        stage through USD's layer registry), in place; needs ``path_out`` to be ``path_in``.
    threshold, lock_margin : float, optional
        Degrees, as for :func:`repair_layer`.
    encoding : {"usda", "usdc"}, optional
        What ``path_in`` holds when its extension is not USD's (see :func:`read_layer`);
        ``path_out`` may then have a foreign extension too, and is written the same way.

    Returns
    -------
    UsdReport
        ``file`` is ``str(path_in)``, ``output`` is ``str(path_out)`` (None if the file was
        repaired in place with nothing to change, so nothing was written); with
        ``follow_references``, ``changed_layers`` names every file rewritten. When the
        output is in another folder, ``moved_relative_paths`` lists the relative sublayer,
        reference and payload paths (kept as authored, so they resolve from the new folder).

    Raises
    ------
    OSError
        The input cannot be read or the output folder cannot be written.
    UsdRepairError
        As for :func:`read_layer` and :func:`repair_layer`.

    Examples
    --------
    >>> import os, tempfile
    >>> from pxr import Gf, Sdf, Usd, UsdGeom
    >>> folder = tempfile.mkdtemp()
    >>> stage = Usd.Stage.CreateNew(os.path.join(folder, "in.usda"))
    >>> op = UsdGeom.Xform.Define(stage, "/Box").AddRotateZYXOp()
    >>> _ = op.Set(Gf.Vec3f(10, 20, 30), 0)
    >>> _ = op.Set(Gf.Vec3f(-168, 159, -149), 1)
    >>> _ = stage.Save()
    >>> report = repair_file(os.path.join(folder, "in.usda"), os.path.join(folder, "out.usda"))
    >>> report.ops[0].flip_samples
    (1.0,)
    >>> out = Sdf.Layer.OpenAsAnonymous(os.path.join(folder, "out.usda"))
    >>> out.QueryTimeSample("/Box.xformOp:rotateZYX", 1)
    Gf.Vec3f(12.0, 21.0, 31.0)
    """
    source, target = Path(path_in), Path(path_out)
    threshold = _check_degrees(threshold, "threshold")
    lock_margin = _check_degrees(lock_margin, "lock_margin")
    _check_encoding(encoding)
    if not is_usd_path(target) and (encoding is None or is_usd_path(source)):
        raise UsdRepairError(f"expected a .usd, .usda or .usdc output, got "
                             f"{target.suffix or 'no extension'}", path=str(target))
    if follow_references:
        _stage_extension(source)
        return _repair_in_place_with_references(source, target, threshold, lock_margin)
    layer = read_layer(source, encoding=encoding)
    plan = _plan_layer(layer, str(source), threshold, lock_margin)
    plan.apply()
    same = target.exists() and os.path.samefile(source, target)
    if same and not plan.writes:
        return UsdReport(str(source), (str(source),), tuple(plan.reports), threshold,
                         lock_margin)
    moved = ()
    if target.parent.resolve() != source.parent.resolve():
        moved = tuple(path for path in layer.GetCompositionAssetDependencies()
                      if _is_relative_asset(path))
    write_layer(layer, target, encoding=_encoding(source, encoding), follow_links=same)
    return UsdReport(str(source), (str(source),), tuple(plan.reports), threshold, lock_margin,
                     output=str(target), moved_relative_paths=moved)


def _is_relative_asset(path: str) -> bool:
    """Anchored relative paths (``./``, ``../``) and plain ones (``asset.usd``, ``sub/a.usd``).

    Search paths and URIs (``scheme:...``) resolve the same from any folder; plain relative
    paths are tried next to the layer first, so they count too.
    """
    return bool(path) and not os.path.isabs(path) and ":" not in path


@_usd_errors
def check_file(path, *, follow_references=False, threshold=REAL_JUMP_DEG,
               lock_margin=LOCK_MARGIN_DEG, encoding=None):
    """Report what :func:`repair_file` would change in a USD file, changing nothing.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.usd``, ``.usda`` or ``.usdc`` file.
    follow_references : bool, optional
        Also check the layers it brings in (sublayers, references, payloads), opened as a
        stage through USD's layer registry.
    threshold, lock_margin : float, optional
        Degrees, as for :func:`repair_layer`.
    encoding : {"usda", "usdc"}, optional
        What ``path`` holds when its extension is not USD's (see :func:`read_layer`).

    Returns
    -------
    UsdReport
        ``needs_fix`` is what ``eulerfilter check`` exits 1 for.

    Examples
    --------
    >>> import os, tempfile
    >>> from pxr import Usd, UsdGeom
    >>> path = os.path.join(tempfile.mkdtemp(), "lid.usda")
    >>> stage = Usd.Stage.CreateNew(path)
    >>> op = UsdGeom.Xform.Define(stage, "/Lid").AddRotateXOp()
    >>> _ = op.Set(170.0, 0)
    >>> _ = op.Set(-175.0, 1)
    >>> _ = stage.Save()
    >>> report = check_file(path)
    >>> report.needs_fix, report.ops[0].wrap_samples, op.Get(1)
    (True, (1.0,), -175.0)
    """
    source = Path(path)
    threshold = _check_degrees(threshold, "threshold")
    lock_margin = _check_degrees(lock_margin, "lock_margin")
    plans, skipped = _plan_file(source, follow_references, threshold, lock_margin, encoding)
    return UsdReport(str(source), tuple(p.name for p in plans),
                     tuple(r for p in plans for r in p.reports), threshold, lock_margin,
                     skipped_assets=skipped)


def rotation_curves(path, *, follow_references=False, threshold=REAL_JUMP_DEG,
                    lock_margin=LOCK_MARGIN_DEG, encoding=None):
    """Return the rotate ops of a USD file before and after :func:`repair_file`'s repair.

    The same computation as :func:`check_file` (nothing is written), kept as curves: one
    :class:`RotationCurve` per time-sampled rotate op (three-axis ops in their sequence
    order, see Conventions; single-axis ops as one angle), layer by layer. SkelAnimation
    ``rotations`` (quaternions) are not curves of angles and are left out.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.usd``, ``.usda`` or ``.usdc`` file.
    follow_references, threshold, lock_margin, encoding
        As for :func:`check_file`.

    Returns
    -------
    tuple of RotationCurve

    Raises
    ------
    OSError, UsdRepairError
        As for :func:`check_file`.

    Examples
    --------
    >>> import os, tempfile
    >>> from pxr import Gf, Usd, UsdGeom
    >>> path = os.path.join(tempfile.mkdtemp(), "wheel.usda")
    >>> stage = Usd.Stage.CreateNew(path)
    >>> op = UsdGeom.Xform.Define(stage, "/Wheel").AddRotateZXYOp()
    >>> for time, z in enumerate([170.0, -175.0, -160.0]):
    ...     _ = op.Set(Gf.Vec3f(0.0, 0.0, z), time)
    >>> _ = stage.Save()
    >>> [curve] = rotation_curves(path)
    >>> curve.attribute, curve.seq, curve.times.tolist(), curve.after[:, 0].tolist()
    ('/Wheel.xformOp:rotateZXY', 'zxy', [0.0, 1.0, 2.0], [170.0, 185.0, 200.0])
    """
    source = Path(path)
    threshold = _check_degrees(threshold, "threshold")
    lock_margin = _check_degrees(lock_margin, "lock_margin")
    plans, _ = _plan_file(source, follow_references, threshold, lock_margin, encoding)
    return tuple(curve for plan in plans for curve in plan.curves)


def _plan_file(source: Path, follow_references: bool, threshold: float, lock_margin: float,
               encoding) -> tuple[list[_Plan], tuple[str, ...]]:
    """Plan the repair of a file's layer (and with ``follow_references``, of all it uses).

    Returns the plans and the assets skipped as no USD layers (see :func:`_not_a_layer`).
    """
    if not follow_references:
        layer = read_layer(source, encoding=encoding)
        return [_plan_layer(layer, str(source), threshold, lock_margin)], ()
    _stage_extension(source)
    return _plan_stage_file(source, threshold, lock_margin)[1:]


def _stage_extension(source: Path) -> None:
    if not is_usd_path(source):
        got = source.suffix or "no extension"
        raise UsdRepairError("following references opens the file as a stage, which USD does "
                             f"by its extension: expected .usd, .usda or .usdc, got {got}",
                             path=str(source))


def _clip_assets(layer) -> list[str]:
    """Return the asset paths of the value clips authored in ``layer`` (clips and manifests)."""
    found: list[str] = []

    def visit(path) -> None:
        if not path.IsPrimPath():
            return
        spec = layer.GetPrimAtPath(path)
        if spec is None or not spec.HasInfo("clips"):
            return
        for clip_set in dict(spec.GetInfo("clips")).values():
            if not isinstance(clip_set, dict):
                continue
            assets = list(clip_set.get("assetPaths", ())) + [clip_set.get("manifestAssetPath")]
            found.extend(a.path for a in assets if isinstance(a, Sdf.AssetPath) and a.path)

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return found


def _check_brought_in(source: Path) -> None:
    """Refuse a stage that brings in a FIFO, a device or a folder, before USD opens it.

    USD would block forever opening a FIFO named by a reference; so every file the layers
    name (sublayers, references, payloads, value clips, recursively; the ones found next to
    the layer that names them, or by an absolute path) is looked at before the stage opens.
    """
    seen = {os.path.realpath(source)}
    todo = [(source, read_layer(source))]
    while todo:
        path, layer = todo.pop()
        for asset in [*layer.GetCompositionAssetDependencies(), *_clip_assets(layer)]:
            if not asset or ":" in asset and not os.path.isabs(asset):
                continue  # a URI or a resolver's own name: not a file here
            name = asset if os.path.isabs(asset) else os.path.join(os.path.dirname(path),
                                                                   asset)
            if not os.path.exists(name):
                continue  # USD's resolver may find it elsewhere, or report it missing
            try:
                check_regular(name)
            except OSError as exc:
                raise UsdRepairError(f"brings in {asset}, which is {exc.strerror}; the stage "
                                     "is not opened", path=str(path)) from None
            key = os.path.realpath(name)
            if key not in seen and is_usd_path(name):
                seen.add(key)
                todo.append((Path(name), read_layer(name)))


def _plan_stage_file(source: Path, threshold: float, lock_margin: float):
    """Open ``source`` as a stage; plan the repair of every layer it uses (session excluded)."""
    _check_brought_in(source)  # read_layer's errors first; no FIFO reaches USD's stage
    trap = getattr(Tf, "DiagnosticTrap", contextlib.nullcontext)
    try:
        with trap() as diagnostics:  # composition warnings: raised below, not printed
            stage = Usd.Stage.Open(str(source))
            if diagnostics is not None:
                diagnostics.Clear()
    except Tf.ErrorException as exc:
        raise UsdRepairError(f"USD cannot open the stage: {_tf_message(exc)}",
                             path=str(source)) from None
    errors = stage.GetCompositionErrors() if hasattr(stage, "GetCompositionErrors") else []
    # Sorted: USD reports composition errors in no fixed order.
    skipped = tuple(sorted({a for a in map(_not_a_layer, errors) if a is not None}))
    errors = [error for error in errors if _not_a_layer(error) is None]
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        first = " ".join(str(errors[0]).split())
        raise UsdRepairError(f"a layer it brings in cannot be used: {first}{more}",
                             path=str(source))
    for layer in stage_layers(stage, follow_references=True):
        # The registry may hold a layer of this process: the files are what counts here.
        if layer.dirty:
            raise UsdRepairError("the layer is open in this process with unsaved changes; "
                                 "save or reload it first", path=layer.realPath or
                                 layer.identifier)
        layer.Reload()  # a no-op unless the file changed on disk since it was opened
    layers = stage_layers(stage, follow_references=True)
    names = [str(source)] + [layer.realPath or layer.identifier for layer in layers[1:]]
    plans = [_plan_layer(layer, name, threshold, lock_margin)
             for layer, name in zip(layers, names, strict=True)]
    return stage, plans, skipped


_UNOPENED_ASSET = re.compile(r"Could not open asset @([^@]*)@")


def _not_a_layer(error) -> str | None:
    """Return the asset of a composition error that is no USD layer at all, else None.

    A reference to a file USD has no layer format for here (a MaterialX ``.mtlx`` without
    the usdMtlx plugin, say) cannot hold time-sampled rotations that USD composes: it is
    noted, not a reason to fail. A missing or broken USD layer still is.
    """
    found = _UNOPENED_ASSET.search(str(error))
    if found is None:
        return None
    asset = found.group(1)
    extension = os.path.splitext(asset.split(":SDF_FORMAT_ARGS:", 1)[0])[1].lstrip(".")
    if not extension or Sdf.FileFormat.FindByExtension(extension) is not None:
        return None
    return asset


def _repair_in_place_with_references(source: Path, target: Path, threshold, lock_margin):
    if not (target.exists() and os.path.samefile(source, target)):
        raise UsdRepairError("follow_references repairs the referenced files where they are, "
                             "so it needs an in-place repair (the output must be the input)",
                             path=str(source))
    stage, plans, skipped = _plan_stage_file(source, threshold, lock_margin)
    for plan in plans:  # every file checked before any is written
        if plan.writes and not plan.layer.realPath:
            raise plan.error("an in-memory layer with changes cannot be written")
        if plan.writes and not plan.layer.permissionToEdit:
            raise plan.error("the layer is not editable (permissionToEdit is off)")
    changing = [plan for plan in plans if plan.writes]
    # All or nothing: every file is written aside first (each destination checked as its
    # temporary file is made), and the renames start only when all are ready.
    try:
        with OutputGroup() as group:
            for plan in changing:
                plan.apply()
                path = Path(plan.layer.realPath)
                write_layer(plan.layer, path, encoding=_encoding(path), follow_links=True,
                            group=group)
    except OSError as exc:
        name = os.fsdecode(exc.filename) if exc.filename is not None else "a layer"
        reason = exc.strerror or str(exc)
        raise UsdRepairError(f"cannot write {name}: {reason}; no file was changed (the "
                             "layers are written all or none)", path=str(source)) from None
    finally:
        for plan in changing:
            plan.layer.Reload()  # the registry's copy matches the file again
    changed = any(plan.writes for plan in plans)
    del stage
    return UsdReport(str(source), tuple(p.name for p in plans),
                     tuple(r for p in plans for r in p.reports), threshold, lock_margin,
                     output=str(target) if changed else None, skipped_assets=skipped)
