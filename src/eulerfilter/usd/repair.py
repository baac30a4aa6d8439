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
  (:func:`eulerfilter.repair.repair_quaternions` along time), and so does an ``xformOp:orient`` op
  (``quatf``, ``quatd`` or ``quath``; any suffix): only signs change, so the transform at
  every time code stays bit-identical. USD itself interpolates quaternion samples along the
  shortest path, so these flips matter to consumers that blend components (engines, DCC
  keys), and a report counts them apart (:attr:`UsdReport.needs_euler_fix`).

The inverse flag of ``xformOpOrder`` (``!invert!xformOp:rotateXYZ``) reads the same attribute,
so the same repair keeps its matrix too. Values keep their type (``Gf.Vec3f`` stays ``Vec3f``,
``half`` stays ``half``); a repaired value is the repaired angle rounded to that type.
"""

from __future__ import annotations

import re
from typing import Any, cast

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, Vt

from ..checks import MAX_ANGLE
from ..repair import (
    LOCK_MARGIN_DEG,
    REAL_JUMP_DEG,
    WIND_DEG,  # noqa: F401 (eulerfilter.usd.repair.WIND_DEG, as before)
    classify_repair,
    repair_quaternions,
    repair_values,
    rotation_change,
)
from .errors import UsdRepairError
from .layers import _tf_message
from .ops import RotateOp, rotate_op
from .report import OpReport, RotationCurve, UsdReport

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


def _samples(plan: _Plan, spec) -> tuple[list[float], list[Any]]:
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
    seq = cast(str, op.seq)  # a three-axis op (the only kind repaired here) has a seq
    cls, dtype, array_type = _VEC3[spec.typeName.cppTypeName]
    times, values = _samples(plan, spec)
    _check_types(plan, spec, times, values, cls)
    # Through a Vt array: one C++ copy, then NumPy reads its buffer (exact for every type).
    stored = np.array(array_type(values), dtype=np.float64).reshape(-1, 3)
    _finite(plan, spec, times, stored)
    order = list(op.order)
    before = stored[:, order]
    target = repair_values(before, seq, degrees=True, threshold=threshold)
    after, warnings = _stored(plan, spec, times, before, target, dtype)  # the value as stored
    rows = np.flatnonzero((after != before).any(axis=1))
    if rows.size:
        back = np.empty((rows.size, 3), dtype=dtype)
        back[:, order] = after[rows]
        written = array_type.FromNumpy(back)  # one conversion; items are `cls` values
        plan.writes += [(spec.path, times[r], written[i]) for i, r in enumerate(rows.tolist())]
    found = classify_repair(before, after, seq, degrees=True, threshold=threshold,
                            lock_margin=lock_margin, turn_tol=_turn_tol(before, after, dtype))
    change = (rotation_change(before[rows], after[rows], seq, degrees=True) if rows.size
              else np.zeros(0))
    plan.curves.append(RotationCurve(plan.name, str(spec.path), op.op_type, seq,
                                     np.array(times, dtype=np.float64), before, after,
                                     found.near_lock))
    plan.reports.append(
        OpReport(
            layer=plan.name,
            attribute=str(spec.path),
            op_type=op.op_type,
            seq=seq,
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
            repair=found,
            times=tuple(times),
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
        "advice_wobbles": (None if advice is None or advice.wobbles is None
                           else tuple((o, round(w, 6)) for o, w in advice.wobbles.items())),
        "advice_winding": () if advice is None else tuple(advice.winding),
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
            repair=found,
            times=tuple(times),
        )
    )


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
    try:
        found = repair_quaternions(before, threshold=threshold)
    except ValueError as exc:
        raise plan.error(str(exc).replace("quat:", f"{op_type}:", 1), spec.path) from None
    flipped = found.flips  # (times, joints)
    rows = np.flatnonzero(flipped.any(axis=1))
    for row in rows.tolist():
        plan.writes.append((spec.path, times[row], value(found.values[row])))
    repaired = np.flatnonzero(found.repaired_steps.any(axis=1))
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
            real_jumps=_real_jumps(times, found.jumps.max(axis=1, initial=0.0)),
            near_lock_samples=(),
            worst_step_before=float(found.sweep_before.max(initial=0.0)),
            worst_step_after=float(found.sweep_after.max(initial=0.0)),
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


def repair_layer(layer: Sdf.Layer, *, threshold: float = REAL_JUMP_DEG,
                 lock_margin: float = LOCK_MARGIN_DEG, dry_run: bool = False) -> UsdReport:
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


def stage_layers(stage: Usd.Stage, *, follow_references: bool = False) -> list:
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


def repair_stage(stage: Usd.Stage, *, follow_references: bool = False,
                 threshold: float = REAL_JUMP_DEG, lock_margin: float = LOCK_MARGIN_DEG,
                 dry_run: bool = False) -> UsdReport:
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
