r"""Give USD three-axis rotate ops another rotation order, keeping every rotation.

``xformOp:rotateZXY[:suffix]`` becomes ``xformOp:rotateXZY[:suffix]`` (say): a new attribute
of the same value type whose default value and every time sample hold the same rotation in
the new order (:func:`eulerfilter.reorder`; ``rotateABC`` is ``seq = "abc"`` with the angles
taken from the Vec3 in letter order, see :mod:`eulerfilter.usd.ops`), made continuous by the
repair engine (:func:`eulerfilter.repair.repair_values`); the old attribute is removed and its
name in the prim's ``xformOpOrder`` replaced in place. Near gimbal lock no Euler reading is
smooth in the op's order; another order moves the lock away
(:func:`eulerfilter.recommend_order`).

An op is left in its order, with a note, where renaming it could change what a stage shows:
an ``!invert!`` entry or more than one entry for it in ``xformOpOrder``, an ``xformOpOrder``
not authored beside it, an op inside a variant, on a prim with composition arcs or that other
prims of the layer inherit, specialize or reference, a layer with sublayers (they may hold
opinions on it), attribute connections to or from it, and a ``float3``/``half3`` op whose new
values the type cannot hold (as :func:`eulerfilter.usd.repair_layer` refuses them).

>>> from pxr import Gf, Usd, UsdGeom
>>> from eulerfilter.usd.reorder import reorder_layer
>>> stage = Usd.Stage.CreateInMemory()
>>> op = UsdGeom.Xform.Define(stage, "/Arm").AddRotateZXYOp()
>>> _ = op.Set(Gf.Vec3f(89.0, 0.0, 30.0), 0)
>>> done, notes = reorder_layer(stage.GetRootLayer(), {"/Arm.xformOp:rotateZXY": "XZY"})
>>> done, notes
((('/Arm.xformOp:rotateZXY', 'rotateZXY', 'rotateXZY'),), ())
>>> UsdGeom.Xform.Get(stage, "/Arm").GetXformOpOrderAttr().Get()
Vt.TokenArray(1, ('xformOp:rotateXZY',))
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from pxr import Sdf, Vt

from ..checks import MAX_ANGLE
from ..conversions import euler_to_quat, reorder
from ..repair import REAL_JUMP_DEG, quat_angle, repair_values
from .ops import rotate_op
from .repair import _HOLD_DEG, _VEC3, _check_degrees, _finite, _Plan

__all__ = ["reorder_layer", "usd_order"]

_SKIP = ("typeName", "default", "custom", "variability", "timeSamples")


def usd_order(text: str) -> str:
    """Validate a rotation order of three different axes, any case; return it uppercase.

    Examples
    --------
    >>> usd_order("xzy")
    'XZY'
    >>> usd_order("XYX")
    Traceback (most recent call last):
    ...
    ValueError: expected a rotation order of three different axes (XYZ, XZY, YXZ, YZX, ZXY, \
ZYX), got 'XYX'
    """
    order = str(text).upper()
    if len(order) != 3 or set(order) != {"X", "Y", "Z"}:
        raise ValueError("expected a rotation order of three different axes (XYZ, XZY, YXZ, "
                         f"YZX, ZXY, ZYX), got {text!r}")
    return order


def _shared(layer) -> tuple[set, set]:
    """Prim paths other prims of ``layer`` arc to, and attribute paths connected to."""
    targets: set = set()
    connected: set = set()

    def visit(path) -> None:
        if path.IsPropertyPath():
            spec = layer.GetAttributeAtPath(path)
            if spec is not None:
                connected.update(spec.connectionPathList.GetAddedOrExplicitItems())
            return
        if not path.IsPrimPath() and not path.IsPrimVariantSelectionPath():
            return
        prim = layer.GetPrimAtPath(path)
        if prim is None:
            return
        targets.update(prim.inheritPathList.GetAddedOrExplicitItems())
        targets.update(prim.specializesList.GetAddedOrExplicitItems())
        for arc in prim.referenceList.GetAddedOrExplicitItems():
            if not arc.assetPath and not arc.primPath.isEmpty:
                targets.add(arc.primPath)

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return targets, {Sdf.Path(str(p)) for p in connected}


def _why_kept(layer, spec, targets, connected) -> str | None:
    """Why an op must keep its order (a note), or None."""
    prim = spec.owner
    path = spec.path
    if layer.subLayerPaths:
        return "the layer has sublayers, which may hold opinions on it"
    if path.ContainsPrimVariantSelection():
        return "it is inside a variant"
    if (prim.referenceList.GetAddedOrExplicitItems() or prim.payloadList.GetAddedOrExplicitItems()
            or prim.inheritPathList.GetAddedOrExplicitItems()
            or prim.specializesList.GetAddedOrExplicitItems()):
        return "its prim has composition arcs (another layer may hold opinions on it)"
    prim_path = path.GetPrimPath()
    if any(prim_path.HasPrefix(target) for target in targets):
        return "other prims of the layer inherit, specialize or reference its prim"
    if spec.connectionPathList.GetAddedOrExplicitItems() or path in connected:
        return "it has attribute connections"
    order = layer.GetAttributeAtPath(prim_path.AppendProperty("xformOpOrder"))
    if order is None or not order.HasInfo("default") or not isinstance(order.default,
                                                                      Vt.TokenArray):
        return "its prim's xformOpOrder is not authored in this layer"
    tokens = list(order.default)
    if "!invert!" + spec.name in tokens:
        return "xformOpOrder inverts it (!invert!)"
    if tokens.count(spec.name) != 1:
        return f"xformOpOrder names it {tokens.count(spec.name)} times"
    return None


def _held(target: np.ndarray, rotations: np.ndarray, new_seq: str, dtype):
    """``target`` rounded to ``dtype``, and whether every row keeps its rotation.

    The tolerance is the USD repair's: two steps of the type at the row's magnitude (a turn
    at least), never finer than ``_HOLD_DEG``.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        after = target.astype(dtype).astype(np.float64)
        step = np.finfo(dtype).eps * np.exp2(np.floor(np.log2(np.maximum(np.abs(target),
                                                                          360.0))))
        step = np.maximum(2.0 * step, _HOLD_DEG).max(axis=-1)
        ok = np.isfinite(after).all(axis=-1)
        error = np.full(len(after), np.inf)
        if ok.any():
            error[ok] = quat_angle(rotations[ok], euler_to_quat(after[ok], new_seq,
                                                                degrees=True), degrees=True)
    return after, bool((error <= step).all()), float(np.max(error, initial=0.0))


def reorder_layer(layer: Sdf.Layer, orders: Mapping[str, str], *,
                  threshold: float = REAL_JUMP_DEG,
                  name: str | None = None,
                  ) -> tuple[tuple[tuple[str, str, str], ...], tuple[str, ...]]:
    r"""Rewrite three-axis rotate ops of one Sdf layer in other orders, in place.

    Parameters
    ----------
    layer : pxr.Sdf.Layer
    orders : mapping of str to str
        Attribute path (``"/Rig/Arm.xformOp:rotateZXY"``) -> new order (``"XZY"``, any
        case: ``xformOp:rotateXZY``, ``seq = "xzy"``). An op already in its order is left.
    threshold : float, optional
        Degrees: the real-jump rule of the repair that makes the new curve continuous.
    name : str, optional
        The layer's name in notes and errors (default: its identifier).

    Returns
    -------
    done : tuple of (str, str, str)
        ``(old attribute path, old op type, new op type)`` per op rewritten.
    notes : tuple of str
        One line per op left in its order, and why.

    Raises
    ------
    ValueError
        An attribute that is not a three-axis rotate op of the layer, or a bad order.
    UsdRepairError
        A sample that is not finite or beyond +-1e8 degrees, or a read-only layer with
        changes; nothing is written then.

    Examples
    --------
    >>> import numpy as np
    >>> from pxr import Gf, Usd, UsdGeom
    >>> stage = Usd.Stage.CreateInMemory()
    >>> xform = UsdGeom.Xform.Define(stage, "/Arm")
    >>> op = xform.AddRotateZXYOp(precision=UsdGeom.XformOp.PrecisionDouble)
    >>> _ = op.Set(Gf.Vec3d(88.0, 10.0, 20.0), 1)
    >>> before = xform.GetLocalTransformation(1)
    >>> _ = reorder_layer(stage.GetRootLayer(), {"/Arm.xformOp:rotateZXY": "xzy"})
    >>> [o.GetOpName() for o in xform.GetOrderedXformOps()]
    ['xformOp:rotateXZY']
    >>> bool(np.allclose(xform.GetLocalTransformation(1), before, atol=1e-12))
    True
    """
    threshold = _check_degrees(threshold, "threshold")
    if not isinstance(layer, Sdf.Layer):
        raise TypeError(f"layer: expected a pxr.Sdf.Layer, got {type(layer).__name__}")
    if not orders:
        return (), ()
    name = layer.identifier if name is None else name
    plan = _Plan(layer, name)
    targets, connected = _shared(layer)
    work, done, notes = [], [], []
    for attribute, order in orders.items():
        order = usd_order(order)
        spec = layer.GetAttributeAtPath(Sdf.Path(attribute))
        op = None if spec is None else rotate_op(spec.name)
        if op is None or op.seq is None:
            raise ValueError(f"orders: {attribute!r} is not a three-axis rotate op of {name}")
        if spec.typeName.cppTypeName not in _VEC3:
            raise plan.error(f"a {op.op_type} op must be float3, double3 or half3, got "
                             f"{spec.typeName}", spec.path)
        new_type = "rotate" + order
        if new_type == op.op_type:
            continue
        new_name = f"xformOp:{new_type}" + (f":{op.suffix}" if op.suffix else "")
        why = _why_kept(layer, spec, targets, connected)
        if why is None and new_name in spec.owner.properties:
            why = f"its prim already has {new_name}"
        if why is None:
            why, values = _values(plan, spec, op, order.lower(), threshold)
        if why is not None:
            notes.append(f"{name}: {attribute}: kept as {op.op_type}: {why}")
            continue
        work.append((spec, new_name, values))
        done.append((attribute, op.op_type, new_type))
    if work and not layer.permissionToEdit:
        raise plan.error("the layer is not editable (permissionToEdit is off)")
    with Sdf.ChangeBlock():
        for spec, new_name, values in work:
            _rewrite(layer, spec, new_name, values)
    return tuple(done), tuple(notes)


def _values(plan, spec, op, new_seq, threshold):
    """``(note, None)`` if the type cannot hold the new values, else ``(None, values)``.

    ``values`` is ``(times, new samples, new default)``: time code -> value (a value block
    stays one), and the default value (or None where there is none).
    """
    cls, dtype, array_type = _VEC3[spec.typeName.cppTypeName]
    samples = spec.GetInfo("timeSamples") if spec.HasInfo("timeSamples") else {}
    times = sorted(samples)
    kept = [t for t in times if not isinstance(samples[t], Sdf.ValueBlock)]
    rows = [samples[t] for t in kept]
    default = spec.default if spec.HasInfo("default") else None
    has_default = default is not None and not isinstance(default, Sdf.ValueBlock)
    if has_default:
        rows.append(default)
    for row in rows:
        if not isinstance(row, cls):
            raise plan.error(f"expected {spec.typeName} values, got {type(row).__name__}",
                             spec.path)
    stored = (np.array(array_type(rows), dtype=np.float64).reshape(-1, 3) if rows
              else np.zeros((0, 3)))
    _finite(plan, spec, kept, stored[: len(kept)])
    if has_default and not (np.isfinite(stored[-1]).all()
                            and np.abs(stored[-1]).max() <= MAX_ANGLE):
        raise plan.error(f"the default value is not finite or beyond +-{MAX_ANGLE:g} degrees",
                         spec.path)
    before = stored[:, list(op.order)]
    new = reorder(before, op.seq, new_seq, degrees=True)
    curve = new[: len(kept)]
    if len(kept):
        curve = repair_values(curve, new_seq, degrees=True, threshold=threshold)
    target = np.concatenate([curve, new[len(kept):]])
    rotations = euler_to_quat(before, op.seq, degrees=True)
    after, held, worst = _held(target, rotations, new_seq, dtype)
    if not held:
        return (f"stored as {spec.typeName}, the new values would turn the rotation by up to "
                f"{worst:.3g} degrees; store it as double to reorder it"), None
    back = np.empty((len(after), 3), dtype=dtype)
    axes = ["XYZ".index(letter) for letter in new_seq.upper()]
    back[:, axes] = after
    written = array_type.FromNumpy(back)
    new_samples = {}
    index = 0
    for t in times:
        if isinstance(samples[t], Sdf.ValueBlock):
            new_samples[t] = Sdf.ValueBlock()
        else:
            new_samples[t] = written[index]
            index += 1
    new_default = written[index] if has_default else default
    return None, (new_samples, new_default)


def _rewrite(layer, spec, new_name: str, values) -> None:
    """Make the new attribute, move the old one's values and metadata, rename in the order."""
    samples, default = values
    prim = spec.owner
    new = Sdf.AttributeSpec(prim, new_name, spec.typeName, spec.variability, spec.custom)
    for key in spec.ListInfoKeys():
        if key not in _SKIP:
            new.SetInfo(key, spec.GetInfo(key))
    if default is not None:
        new.default = default
    for t, value in samples.items():
        layer.SetTimeSample(new.path, t, value)
    order = layer.GetAttributeAtPath(prim.path.AppendProperty("xformOpOrder"))
    order.default = Vt.TokenArray([new_name if token == spec.name else token
                                   for token in order.default])
    prim.RemoveProperty(spec)

