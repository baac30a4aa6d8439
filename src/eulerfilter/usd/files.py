"""Repair or check whole USD files: read the layer (and what it brings in), repair, write.

Built on :mod:`eulerfilter.usd.layers` (layer I/O) and :mod:`eulerfilter.usd.repair` (the
traversal of a layer or a stage).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
from collections.abc import Mapping
from pathlib import Path

from pxr import Sdf, Tf, Usd

from ..fileio import OutputGroup, check_regular
from ..repair import (
    LOCK_MARGIN_DEG,
    REAL_JUMP_DEG,
)
from .errors import UsdRepairError

#: File extensions USD reads and writes here (``.usd`` may hold either encoding).
from .layers import (
    _check_encoding,
    _encoding,
    _tf_message,
    _usd_errors,
    is_usd_path,
    read_layer,
    write_layer,
)
from .reorder import reorder_layer
from .repair import _check_degrees, _Plan, _plan_layer, stage_layers
from .report import RotationCurve, UsdReport


@_usd_errors
def repair_file(path_in: str | os.PathLike[str], path_out: str | os.PathLike[str], *,
                follow_references: bool = False, threshold: float = REAL_JUMP_DEG,
                lock_margin: float = LOCK_MARGIN_DEG, encoding: str | None = None,
                orders: Mapping[str, str] | None = None) -> UsdReport:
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
    orders : mapping of str to str, optional
        Attribute path -> new rotation order for three-axis rotate ops of the file's own
        layer (``{"/Rig/Arm.xformOp:rotateZXY": "XZY"}``), given before the repair by
        :func:`eulerfilter.usd.reorder_layer` (every rotation kept; ops it must keep in
        their order are named in ``reorder_notes``). Not with ``follow_references``.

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
        _no_orders(orders, source)
        return _repair_in_place_with_references(source, target, threshold, lock_margin)
    layer = read_layer(source, encoding=encoding)
    done, notes = reorder_layer(layer, orders or {}, threshold=threshold, name=str(source))
    plan = _plan_layer(layer, str(source), threshold, lock_margin)
    plan.apply()
    reports = _mark_reordered(plan.reports, done)
    same = target.exists() and os.path.samefile(source, target)
    if same and not plan.writes and not done:
        return UsdReport(str(source), (str(source),), reports, threshold, lock_margin,
                         reorder_notes=notes)
    moved = ()
    if target.parent.resolve() != source.parent.resolve():
        moved = tuple(path for path in layer.GetCompositionAssetDependencies()
                      if _is_relative_asset(path))
    write_layer(layer, target, encoding=_encoding(source, encoding), follow_links=same)
    return UsdReport(str(source), (str(source),), reports, threshold, lock_margin,
                     output=str(target), moved_relative_paths=moved, reordered=done,
                     reorder_notes=notes)


def _no_orders(orders, source: Path) -> None:
    if orders:
        raise UsdRepairError("rotate ops are given other orders in the file's own layer only, "
                             "not with follow_references", path=str(source))


def _mark_reordered(reports, done) -> tuple:
    """Return the op reports, with ``reordered_from`` on the ops given another order."""
    if not done:
        return tuple(reports)
    new = {}
    for attribute, old_type, new_type in done:
        prim, _, name = attribute.rpartition(".")
        new[f"{prim}.{name.replace(old_type, new_type, 1)}"] = old_type
    return tuple(dataclasses.replace(r, reordered_from=new[r.attribute])
                 if r.attribute in new else r for r in reports)


def _is_relative_asset(path: str) -> bool:
    """Anchored relative paths (``./``, ``../``) and plain ones (``asset.usd``, ``sub/a.usd``).

    Search paths and URIs (``scheme:...``) resolve the same from any folder; plain relative
    paths are tried next to the layer first, so they count too.
    """
    return bool(path) and not os.path.isabs(path) and ":" not in path


@_usd_errors
def check_file(path: str | os.PathLike[str], *, follow_references: bool = False,
               threshold: float = REAL_JUMP_DEG, lock_margin: float = LOCK_MARGIN_DEG,
               encoding: str | None = None,
               orders: Mapping[str, str] | None = None) -> UsdReport:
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
    orders : mapping of str to str, optional
        As for :func:`repair_file`: the check is of the file with those ops reordered (in
        memory), and ``reordered`` names them.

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
    if follow_references:
        _no_orders(orders, source)
    if orders:
        layer = read_layer(source, encoding=encoding)
        done, notes = reorder_layer(layer, orders, threshold=threshold, name=str(source))
        plan = _plan_layer(layer, str(source), threshold, lock_margin)
        return UsdReport(str(source), (str(source),), _mark_reordered(plan.reports, done),
                         threshold, lock_margin, reordered=done, reorder_notes=notes)
    plans, skipped = _plan_file(source, follow_references, threshold, lock_margin, encoding)
    return UsdReport(str(source), tuple(p.name for p in plans),
                     tuple(r for p in plans for r in p.reports), threshold, lock_margin,
                     skipped_assets=skipped)


def rotation_curves(path: str | os.PathLike[str], *, follow_references: bool = False,
                    threshold: float = REAL_JUMP_DEG, lock_margin: float = LOCK_MARGIN_DEG,
                    encoding: str | None = None) -> tuple[RotationCurve, ...]:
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
