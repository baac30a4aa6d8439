"""Filter and convert the rotation F-curves of objects and pose bones (see Conventions).

Plain functions over datablocks: they never need a UI context, so scripts and tests call
them headless; the operators in :mod:`eulerfilter.blender.operators` only gather the
selection and print the report.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from eulerfilter import euler_to_quat, quat_to_euler, recommend_order, unflip_quat, unroll
from eulerfilter.repair import ADVICE_GAIN_DEG, classify_repair, repair_quaternions

from . import channels, modes

FRAME_TOL = 1e-3
"""Keys closer than this (in frames) are on the same frame."""

_TURN_TOL = 1e-6  # radians: a middle-angle change this close to whole turns is a shift


@dataclass
class RotationReport:
    """What :func:`euler_filter` or :func:`convert_rotation_mode` did.

    Attributes
    ----------
    operation : str
        ``"filtered"`` or ``"converted to <MODE>"``.
    rotations : int
        Rotations (one object's or bone's rotation curves in one action) written.
    curves : int
        Rotation F-curves seen.
    keys_changed : int
        Keyframe values changed (for a conversion: keys written in the new mode).
    keys_added : int
        Keys inserted where the curves of one rotation were keyed on different frames.
    skipped : list of str
        Each rotation left alone, with the reason.
    notes : list of str
        Anything else worth knowing (NLA strips left alone, curves removed).
    """

    operation: str
    rotations: int = 0
    curves: int = 0
    keys_changed: int = 0
    keys_added: int = 0
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def changed(self):
        """bool: True if any curve, key or rotation mode was written."""
        return self.rotations > 0

    def summary(self):
        """Return the one-line summary for the status bar.

        Returns
        -------
        str

        Examples
        --------
        >>> RotationReport("filtered", rotations=12, keys_changed=340, keys_added=18).summary()
        '12 rotations filtered, 340 keys changed, 18 keys added'
        >>> RotationReport("filtered", skipped=["Cube: AXIS_ANGLE left alone"]).summary()
        '0 rotations filtered, 0 keys changed, 0 keys added, 1 skipped (Cube: AXIS_ANGLE ...)'
        """
        noun = "rotation" if self.rotations == 1 else "rotations"
        written = "keys written" if self.operation.startswith("converted") else "keys changed"
        text = f"{self.rotations} {noun} {self.operation}, {self.keys_changed} {written}"
        if not self.operation.startswith("converted"):
            text += f", {self.keys_added} keys added"
        if self.skipped:
            text += f", {len(self.skipped)} skipped ({self.skipped[0]}"
            text += ", ...)" if len(self.skipped) > 1 else ")"
        return text


@dataclass(frozen=True)
class _Target:
    """One rotation owner: the object itself or one of its pose bones."""

    owner: object  # bpy.types.Object or bpy.types.PoseBone
    label: str
    prefix: str  # RNA path prefix inside the object's action
    group: str  # channel group for new curves


def _targets(obj, bones, include_object):
    """Return the rotation owners of ``obj`` named by ``bones`` (None: all).

    ``include_object=None`` means: the object too unless ``bones`` names the bones, so a call
    that names bones touches only those.
    """
    if not hasattr(obj, "animation_data") or not hasattr(obj, "rotation_mode"):
        raise TypeError(f"obj: expected a bpy.types.Object, got {type(obj).__name__}")
    if include_object is None:
        include_object = bones is None
    targets = [_Target(obj, obj.name, "", "Object Transforms")] if include_object else []
    pose = getattr(obj, "pose", None)
    if bones is None:
        names = [pb.name for pb in pose.bones] if pose is not None else []
    else:
        if isinstance(bones, str):
            raise TypeError("bones: expected a list of bone names, got a single string")
        names = list(bones)
        if names and pose is None:
            raise ValueError(f"bones: object {obj.name!r} has no pose bones, got {names[:3]}")
        missing = [name for name in names if name not in pose.bones]
        if missing:
            raise ValueError(f"bones: no pose bone named {missing[0]!r} in object {obj.name!r}")
    for name in names:
        escaped = name.replace("\\", "\\\\").replace('"', '\\"')
        targets.append(_Target(pose.bones[name], f"{obj.name}: {name}",
                               f'pose.bones["{escaped}"].', name))
    return targets


def _check_frame_range(frame_range):
    """Return ``frame_range`` as two floats, or raise naming the parameter."""
    if frame_range is None:
        return None
    try:
        start, end = (float(value) for value in frame_range)
    except (TypeError, ValueError):
        raise TypeError(
            f"frame_range: expected (start, end) numbers, got {frame_range!r}") from None
    if not (math.isfinite(start) and math.isfinite(end)) or start > end:
        raise ValueError(f"frame_range: expected finite start <= end, got {frame_range!r}")
    return start, end


def _read_only_reason(obj, source):
    """Why the curves of ``source`` cannot be edited, or None."""
    if obj.library is not None:
        return f"object linked from library {obj.library.filepath!r}"
    action = source.action
    if action.library is not None:
        return f"action {action.name!r} linked from library {action.library.filepath!r}"
    if not action.is_editable:
        return f"action {action.name!r} is not editable (library override)"
    return None


def _curve_problem(curves):
    """Why a set of F-curves cannot be edited as keys, or None."""
    for curve in curves:
        if curve is None:
            continue
        name = f"{curve.data_path}[{curve.array_index}]"
        if curve.lock or (curve.group is not None and curve.group.lock):
            return f"F-curve {name} is locked"
        if len(curve.modifiers):
            return f"F-curve {name} has modifiers (the keys are not the evaluated values)"
        if len(curve.keyframe_points) == 0 and curve.sampled_points:
            return f"F-curve {name} is baked to samples, not keys"
    return None


def _key_frames(curve):
    """Return the frames of the keys of ``curve`` (sorted, as Blender keeps them)."""
    frames = np.empty(len(curve.keyframe_points) * 2, dtype=np.float32)
    curve.keyframe_points.foreach_get("co", frames)
    return frames[0::2].astype(float)


def _union_frames(curves, frame_range):
    """Return the sorted union of the key frames of ``curves`` (within ``frame_range``)."""
    frames = np.unique(np.concatenate([_key_frames(c) for c in curves if c is not None]))
    if frames.size:
        keep = np.concatenate([[True], np.diff(frames) > FRAME_TOL])
        frames = frames[keep]
    if frame_range is not None:
        start, end = frame_range
        frames = frames[(frames >= start - FRAME_TOL) & (frames <= end + FRAME_TOL)]
    return frames


def _keys_at(curve, frames):
    """Map each of ``frames`` to the index of the key of ``curve`` on it, -1 where none."""
    if curve is None:
        return np.full(frames.size, -1)
    own = _key_frames(curve)
    if own.size == 0:
        return np.full(frames.size, -1)
    if own.size == 1:
        best = np.zeros(frames.size, dtype=int)
    else:
        right = np.clip(np.searchsorted(own, frames), 1, own.size - 1)
        left = right - 1
        best = np.where(np.abs(own[left] - frames) <= np.abs(own[right] - frames), left, right)
    return np.where(np.abs(own[best] - frames) <= FRAME_TOL, best, -1)


def _sample(curves, static, frames):
    """Values of each curve at ``frames`` (keys where present), and the key indices."""
    values = np.empty((frames.size, len(curves)))
    indices = []
    for i, curve in enumerate(curves):
        at = _keys_at(curve, frames)
        indices.append(at)
        if curve is None:
            values[:, i] = static[i]
            continue
        coords = np.empty(len(curve.keyframe_points) * 2, dtype=np.float32)
        curve.keyframe_points.foreach_get("co", coords)
        keyed = at >= 0
        values[keyed, i] = coords[1::2][at[keyed]]
        for j in np.flatnonzero(~keyed):
            values[j, i] = curve.evaluate(float(frames[j]))
    return values, indices


def _segment_interpolations(curve, frames):
    """Return, per frame, the interpolation (enum value) of the segment of ``curve`` holding it.

    A segment takes the interpolation of its left key; frames before the first key take the
    first key's.
    """
    points = curve.keyframe_points
    values = np.empty(len(points), dtype=np.int32)
    points.foreach_get("interpolation", values)
    left = np.searchsorted(_key_frames(curve), frames, side="right") - 1
    return values[np.clip(left, 0, len(points) - 1)]


def _enum_name(point, prop, value):
    """Return the identifier of enum value ``value`` of a keyframe property."""
    items = point.bl_rna.properties[prop].enum_items
    return next(item.identifier for item in items if item.value == value)


def _move_key(point, value, sign):
    """Set a key's value; its handles follow (``sign = -1`` reflects them about the key)."""
    old = point.co[1]
    left = point.handle_left[1]
    right = point.handle_right[1]
    point.co[1] = value
    point.handle_left[1] = value + sign * (left - old)
    point.handle_right[1] = value + sign * (right - old)


def _write(rotation, curves, frames, indices, new, signs):
    """Write ``new[j, i]`` as the key of curve ``i`` at ``frames[j]``; return (changed, added).

    Existing keys move (with their handles); missing keys are inserted; a missing curve is
    created with keys on every frame.
    """
    changed = added = 0
    stored = new.astype(np.float32)
    for i, curve in enumerate(curves):
        if curve is None:
            continue
        points = curve.keyframe_points
        for j in range(frames.size):
            k = int(indices[i][j])
            # A negated key moves its handles even where its value is 0 (-0 == 0).
            if k >= 0 and (np.float32(points[k].co[1]) != stored[j, i] or signs[j, i] < 0):
                _move_key(points[k], float(new[j, i]), signs[j, i])
                changed += 1
    for i, curve in enumerate(curves):
        missing = np.flatnonzero(indices[i] < 0)
        if missing.size == 0:
            continue
        template = curve if curve is not None else next(c for c in curves if c is not None)
        interpolations = _segment_interpolations(template, frames[missing])
        if curve is None:
            curve = channels.new_curve(rotation.source, rotation.data_path, i,
                                       rotation.group_name)
            curves[i] = curve
        for j, interpolation in zip(missing, interpolations, strict=True):
            point = curve.keyframe_points.insert(float(frames[j]), float(new[j, i]),
                                                 options={"FAST"})
            point.interpolation = _enum_name(point, "interpolation", interpolation)
            added += 1
    for curve in curves:
        curve.update()
    return changed, added


@dataclass(frozen=True)
class _Rotation:
    """The rotation curves of one target in one action, in the target's rotation mode."""

    target: _Target
    source: object  # channels.CurveSource
    mode: str
    data_path: str
    group_name: str
    curves: list


def _rotation_path(mode):
    if mode in modes.EULER_MODES:
        return "rotation_euler", 3
    if mode == modes.QUATERNION:
        return "rotation_quaternion", 4
    return "rotation_axis_angle", 4


def _static_value(owner, mode):
    if mode in modes.EULER_MODES:
        return list(owner.rotation_euler)
    if mode == modes.QUATERNION:
        return list(owner.rotation_quaternion)
    return list(owner.rotation_axis_angle)


def _group_name(curves, target):
    for curve in curves:
        if curve is not None and curve.group is not None:
            return curve.group.name
    return target.group


def _filter_rotation(rotation, frame_range, report):
    """Filter one rotation's curves in place; add to ``report``."""
    curves = list(rotation.curves)
    frames = _union_frames(curves, frame_range)
    where = f"{rotation.target.label} ({rotation.source.label})"
    if frames.size < 2:
        report.skipped.append(f"{where}: {frames.size} key(s), nothing to filter")
        return
    static = _static_value(rotation.target.owner, rotation.mode)
    old, indices = _sample(curves, static, frames)
    try:
        new, signs = _filtered(old, rotation.mode)
    except ValueError as error:  # a zero quaternion, a non-finite or huge angle
        report.skipped.append(f"{where}: {error}")
        return
    if np.all(new.astype(np.float32) == old.astype(np.float32)):
        return
    changed, added = _write(rotation, curves, frames, indices, new, signs)
    report.rotations += 1
    report.keys_changed += changed
    report.keys_added += added


def _filtered(old, mode):
    """Return the continuous values and, per value, +1 (shifted) or -1 (reflected)."""
    if mode == modes.QUATERNION:
        found = repair_quaternions(old, threshold=None)
        return found.values, np.where(found.flips[:, None], -1.0, 1.0) * np.ones((1, 4))
    seq = modes.mode_to_seq(mode)
    angles = modes.axis_to_seq_order(old, mode)
    new = unroll(angles, seq)
    # Which keys the repair reflects (the middle angle's slope changes sign) is the engine's
    # classification; Blender's tolerance for a whole turn is 1e-6 radians.
    found = classify_repair(angles, new, seq, turn_tol=_TURN_TOL, advise=False)
    signs = np.ones_like(new)
    signs[found.reflected, modes.middle_axis(mode)] = -1.0
    return modes.seq_to_axis_order(new, mode), signs


def _rotations(obj, targets, sources, report):
    """Return the rotations to work on and the targets left alone (recorded in ``report``)."""
    found = []
    blocked = set()
    for source in sources:
        reason = _read_only_reason(obj, source)
        for target in targets:
            where = f"{target.label} ({source.label})"
            if channels.find_curves(source, target.prefix + "rotation_mode", 1)[0] is not None:
                report.skipped.append(f"{where}: the rotation mode is animated")
                blocked.add(target)
                continue
            mode = target.owner.rotation_mode
            name, count = _rotation_path(mode)
            curves = channels.find_curves(source, target.prefix + name, count)
            if all(curve is None for curve in curves):
                continue
            report.curves += sum(curve is not None for curve in curves)
            problem = reason if reason is not None else _curve_problem(curves)
            if problem is not None:
                report.skipped.append(f"{where}: {problem}")
                blocked.add(target)
                continue
            found.append(_Rotation(target, source, mode, target.prefix + name,
                                   _group_name(curves, target), curves))
    return found, blocked


def euler_filter(obj, *, bones=None, include_object=None, frame_range=None, include_nla=False):
    """Make the rotation F-curves of an object and its pose bones continuous.

    Each rotation is filtered in its own rotation mode: Euler modes (``XYZ`` ... ``ZYX``, see
    Conventions for the mapping to sequences) with :func:`eulerfilter.unroll`, so every key
    becomes the triplet nearest the key before (no 360-degree wrap, no 180-degree flip) and
    the rotation at every key stays the same; ``QUATERNION`` curves get sign continuity with
    :func:`eulerfilter.unflip_quat` (Blender interpolates the components linearly, so a sign
    flip spins the long way round). ``AXIS_ANGLE`` rotations are left alone and reported.

    Where the curves of one rotation are keyed on different frames, the missing keys are
    evaluated and inserted on the union of the frames (counted in ``keys_added``), so every
    frame the filter changes is a key of all the rotation's curves. Bezier handles move with
    their key: by the same whole turns, and reflected about the key where a branch change
    reflects the middle angle (``pi - b``, or ``-b`` for a quaternion sign flip).

    Read-only data (a linked object or action, a library override), locked curves, curves
    with F-modifiers, animated rotation modes and rotations with fewer than two keys are
    reported in ``skipped`` and not changed. Only the active action is edited; NLA strips are
    left alone unless ``include_nla``.

    Parameters
    ----------
    obj : bpy.types.Object
        The object.
    bones : list of str, optional
        Names of the pose bones to filter; None (default) filters all of them.
    include_object : bool, optional
        Filter the object's own rotation too. Default: yes when ``bones`` is None, no when
        it names bones (only what is named is touched).
    frame_range : (float, float), optional
        Only keys in ``[start, end]`` change; the first key in the range stays as it is.
    include_nla : bool, optional
        Also filter the actions of the object's NLA strips.

    Returns
    -------
    RotationReport

    Raises
    ------
    TypeError, ValueError
        ``obj`` is not an object, ``bones`` names a bone that does not exist, or
        ``frame_range`` is not ``(start, end)`` with ``start <= end``.

    Examples
    --------
    A ZXY rotation keyed the naive way flips to the other branch at frame 2:

    >>> import math, bpy
    >>> ob = bpy.data.objects.new("Flipped", None)
    >>> ob.rotation_mode = "ZXY"
    >>> for frame, euler in enumerate([(0.1, 0.2, 0.3), (math.pi - 0.12, 0.2 + math.pi,
    ...                                  0.3 + math.pi)], start=1):
    ...     ob.rotation_euler = euler
    ...     _ = ob.keyframe_insert("rotation_euler", frame=frame)
    >>> euler_filter(ob).summary()
    '1 rotation filtered, 3 keys changed, 0 keys added'
    >>> bpy.context.scene.collection.objects.link(ob)
    >>> bpy.context.scene.frame_set(2)
    >>> [round(angle, 4) for angle in ob.rotation_euler]
    [0.12, 0.2, 0.3]
    """
    targets = _targets(obj, bones, include_object)
    frame_range = _check_frame_range(frame_range)
    report = RotationReport("filtered")
    sources = channels.curve_sources(obj, include_nla=include_nla)
    if not sources:
        report.skipped.append(f"{obj.name}: no animation")
        return report
    if not include_nla and channels.nla_strip_count(obj):
        report.notes.append(f"{obj.name}: NLA strips left alone")
    for rotation in _rotations(obj, targets, sources, report)[0]:
        if rotation.mode == modes.AXIS_ANGLE:
            report.skipped.append(f"{rotation.target.label} ({rotation.source.label}): "
                                  "AXIS_ANGLE left alone")
            continue
        _filter_rotation(rotation, frame_range, report)
    if report.curves == 0 and not report.skipped:
        report.skipped.append(f"{obj.name}: no rotation curves")
    return report


def _to_quat(values, mode):
    """Quaternions ``(w, x, y, z)`` of Blender rotation values in ``mode``."""
    if mode in modes.EULER_MODES:
        return euler_to_quat(modes.axis_to_seq_order(values, mode), modes.mode_to_seq(mode),
                             scalar_first=True)
    if mode == modes.QUATERNION:
        norm = np.linalg.norm(values, axis=-1, keepdims=True)
        return np.where(norm > 0, values / np.where(norm > 0, norm, 1.0), [1.0, 0, 0, 0])
    angle = values[:, 0]
    axis = values[:, 1:]
    length = np.linalg.norm(axis, axis=-1)
    unit = np.where(length[:, None] > 0, axis / np.where(length > 0, length, 1.0)[:, None], 0.0)
    return np.column_stack([np.cos(angle / 2), np.sin(angle / 2)[:, None] * unit])


def _from_quat(quat, mode):
    """Continuous Blender rotation values in ``mode`` from quaternions ``(w, x, y, z)``."""
    if mode == modes.QUATERNION:
        quat = np.where(quat[:1, :1] < 0, -quat, quat)
        return unflip_quat(quat)
    seq = modes.mode_to_seq(mode)
    return modes.seq_to_axis_order(unroll(quat_to_euler(quat, seq, scalar_first=True), seq), mode)


def _advised_mode(target, rotation):
    """Return (the advised Euler mode of one rotation, a note saying why)."""
    mode = target.owner.rotation_mode
    if rotation is not None:
        frames = _union_frames(rotation.curves, None)
        static = _static_value(target.owner, rotation.mode)
        values, _ = _sample(rotation.curves, static, frames)
        quats = _to_quat(values, rotation.mode)
    else:
        quats = _to_quat(np.array([_static_value(target.owner, mode)], dtype=float), mode)
    current = modes.mode_to_seq(mode) if mode in modes.EULER_MODES else None
    # recommend_order's candidates follow the case of the order given: lowercase here,
    # extrinsic, which is how Blender's modes read (mode "XYZ" is seq "xyz").
    advice = recommend_order(quats, current or "xyz", degrees=True, scalar_first=True)
    best = advice.seq.upper()
    if current is not None and advice.clearance < advice.current + ADVICE_GAIN_DEG:
        return mode, (f"{target.label}: {mode} kept: it comes within {advice.current:.1f} deg "
                      f"of lock, and no order stays {ADVICE_GAIN_DEG:g} deg farther")
    if current is None:
        return best, (f"{target.label}: {mode} -> {best}, which stays {advice.clearance:.1f} "
                      "deg from lock")
    return best, (f"{target.label}: {mode} -> {best}: {mode} comes within "
                  f"{advice.current:.1f} deg of lock, {best} stays {advice.clearance:.1f} deg away")


def _converted(rotation, new_mode):
    """Return (frames, interpolations, values in ``new_mode``) of one rotation.

    Raises ValueError for values eulerfilter rejects (non-finite or huge angles).
    """
    frames = _union_frames(rotation.curves, None)
    static = _static_value(rotation.target.owner, rotation.mode)
    old, _ = _sample(rotation.curves, static, frames)
    template = next(c for c in rotation.curves if c is not None)
    new = _from_quat(_to_quat(old, rotation.mode), new_mode)
    return frames, _segment_interpolations(template, frames), new


def _write_converted(rotation, new_mode, converted, report):
    """Replace one rotation's curves by new ones in ``new_mode``; add to ``report``."""
    frames, interpolations, new = converted
    template = next(c for c in rotation.curves if c is not None)
    auto_clamped = template.keyframe_points[0].bl_rna.properties[
        "handle_left_type"].enum_items["AUTO_CLAMPED"].value
    for curve in rotation.curves:
        if curve is not None:
            channels.remove_curve(rotation.source, curve)
    name, count = _rotation_path(new_mode)
    for i in range(count):
        curve = channels.new_curve(rotation.source, rotation.target.prefix + name, i,
                                   rotation.group_name)
        points = curve.keyframe_points
        points.add(frames.size)
        points.foreach_set("co", np.column_stack([frames, new[:, i]]).ravel().astype(np.float32))
        points.foreach_set("interpolation", interpolations)
        handles = np.full(frames.size, auto_clamped, dtype=np.int32)
        points.foreach_set("handle_left_type", handles)
        points.foreach_set("handle_right_type", handles)
        curve.update()
    report.keys_changed += frames.size * count


#: The pseudo-mode of :func:`convert_rotation_mode` that picks each rotation's best order.
AUTO = "AUTO"


def convert_rotation_mode(obj, new_mode, *, bones=None, include_object=None):
    """Rewrite the rotation animation of an object and its pose bones in another mode.

    Every key keeps its rotation: the curves of the current mode (Euler, quaternion or
    axis-angle) are evaluated on the union of their key frames, converted (see Conventions
    for the Euler mapping), made continuous (:func:`eulerfilter.unroll` for Euler modes,
    :func:`eulerfilter.unflip_quat` for quaternions) and written as new curves with keys on
    the same frames, each key with the interpolation of the old segment and auto-clamped
    handles; the old curves are removed and the rotation mode is set. Between keys the
    rotation follows the new curves. Unkeyed rotations just get the new mode (Blender converts
    the static value). Curves of the new mode's kind that were inactive are replaced, since
    they would otherwise take effect. NLA strips are left alone (reported in ``notes``).

    Parameters
    ----------
    obj : bpy.types.Object
        The object.
    new_mode : str
        ``"XYZ"`` ... ``"ZYX"``, ``"QUATERNION"``, or ``"AUTO"``: each rotation gets the
        Euler mode whose middle angle stays farthest from gimbal lock over its keys (or its
        value, unkeyed), :func:`eulerfilter.recommend_order` over the six orders. An Euler
        rotation keeps its mode unless another is at least
        ``eulerfilter.repair.ADVICE_GAIN_DEG`` (5 degrees) farther from lock; each change,
        and each mode kept, is named in ``notes``.
    bones : list of str, optional
        Names of the pose bones to convert; None (default) converts all of them.
    include_object : bool, optional
        Convert the object's own rotation (its mode and curves) too. Default: yes when
        ``bones`` is None, no when it names bones (only what is named is touched).

    Returns
    -------
    RotationReport

    Raises
    ------
    TypeError, ValueError
        ``new_mode`` is not an Euler mode or ``"QUATERNION"``; ``obj`` or ``bones`` as in
        :func:`euler_filter`.

    Examples
    --------
    >>> import bpy, mathutils
    >>> ob = bpy.data.objects.new("Converted", None)
    >>> ob.rotation_mode = "ZXY"
    >>> for frame, euler in enumerate([(0.1, 0.2, 0.3), (0.4, 0.5, 0.6)], start=1):
    ...     ob.rotation_euler = euler
    ...     _ = ob.keyframe_insert("rotation_euler", frame=frame)
    >>> convert_rotation_mode(ob, "QUATERNION").summary()
    '1 rotation converted to QUATERNION, 8 keys written'
    >>> bpy.context.scene.collection.objects.link(ob)
    >>> bpy.context.scene.frame_set(2)
    >>> ob.rotation_mode, ob.rotation_quaternion.rotation_difference(
    ...     mathutils.Euler((0.4, 0.5, 0.6), "ZXY").to_quaternion()).angle < 1e-6
    ('QUATERNION', True)
    """
    requested = modes.check_mode(new_mode, "new_mode",
                                 (*modes.EULER_MODES, modes.QUATERNION, AUTO))
    targets = _targets(obj, bones, include_object)
    report = RotationReport("converted to the advised Euler modes" if requested == AUTO
                            else f"converted to {requested}")
    sources = channels.curve_sources(obj)
    if channels.nla_strip_count(obj):
        report.notes.append(f"{obj.name}: NLA strips left alone (their curves keep the old mode)")
    if obj.library is not None or not obj.is_editable:
        report.skipped.append(f"{obj.name}: object is linked or not editable")
        return report
    found, blocked = _rotations(obj, targets, sources[:1], report) if sources else ([], set())
    animated = {rotation.target: rotation for rotation in found}
    for target in targets:
        if target in blocked:
            continue
        new_mode = requested
        if requested == AUTO:
            new_mode, note = _advised_mode(target, animated.get(target))
            report.notes.append(note)
            if new_mode == target.owner.rotation_mode:
                continue
        new_path, count = _rotation_path(new_mode)
        if target.owner.rotation_mode == new_mode:
            report.notes.append(f"{target.label}: already {new_mode}")
            continue
        rotation = animated.get(target)
        converted = None
        if rotation is not None:
            try:
                converted = _converted(rotation, new_mode)
            except ValueError as error:  # a non-finite or huge angle: nothing changed
                report.skipped.append(f"{target.label} ({rotation.source.label}): {error}")
                continue
        old_path = _rotation_path(target.owner.rotation_mode)[0]
        if sources and new_path != old_path:
            # Curves of the new kind are inactive now; left in place they would take over.
            stale = [curve for curve in channels.find_curves(sources[0], target.prefix + new_path,
                                                             count) if curve is not None]
            problem = _read_only_reason(obj, sources[0]) or _curve_problem(stale)
            if stale and problem is not None:
                report.skipped.append(f"{target.label}: unused {new_path} curves in the way: "
                                      f"{problem}")
                continue
            for curve in stale:
                channels.remove_curve(sources[0], curve)
            if stale:
                report.notes.append(f"{target.label}: replaced {len(stale)} unused {new_path} "
                                    "curves")
        if converted is not None:
            _write_converted(rotation, new_mode, converted, report)
        target.owner.rotation_mode = new_mode
        report.rotations += 1
    return report
