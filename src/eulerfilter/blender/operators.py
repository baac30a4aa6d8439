"""Blender operators and menu entries over :mod:`eulerfilter.blender.rotations`.

Thin: each operator gathers its selection, calls the plain function, and prints the
report's one-line summary in the status bar. Nothing raises into Blender's UI: an unexpected
error becomes an error report and the operator is cancelled (nothing is changed then, or
undo restores the state). Importing this module imports ``bpy``.
"""

import bpy

from . import channels, modes
from .rotations import RotationReport, convert_rotation_mode, euler_filter

_ROTATION_PATHS = ("rotation_euler", "rotation_quaternion", "rotation_axis_angle")
_MODE_ITEMS = [(mode, mode, f"Euler {mode}") for mode in modes.EULER_MODES] + [
    (modes.QUATERNION, "Quaternion", "Quaternion (w, x, y, z)"),
    ("AUTO", "Auto (farthest from gimbal lock)",
     "Each rotation the Euler order whose middle angle stays farthest from gimbal lock"),
]


def _merge(reports, operation):
    total = RotationReport(operation)
    for report in reports:
        total.rotations += report.rotations
        total.curves += report.curves
        total.keys_changed += report.keys_changed
        total.keys_added += report.keys_added
        total.skipped.extend(report.skipped)
        total.notes.extend(report.notes)
    return total


def _finish(operator, report):
    """Report ``report`` in the status bar and return the operator result."""
    level = {"WARNING"} if report.skipped else {"INFO"}
    operator.report(level, report.summary())
    for line in report.skipped[1:]:
        operator.report({"INFO"}, f"skipped: {line}")
    for line in report.notes:
        operator.report({"INFO"}, line)
    return {"FINISHED"} if report.changed else {"CANCELLED"}


def _run(operator, jobs, operation):
    """Call each job (a zero-argument function returning a report), never raising."""
    try:
        return _finish(operator, _merge([job() for job in jobs], operation))
    except Exception as error:  # noqa: BLE001 - nothing may escape into Blender's UI
        operator.report({"ERROR"}, f"eulerfilter: {type(error).__name__}: {error}")
        return {"CANCELLED"}


def _owner_of_curve(curve):
    """``("object", None)`` or ``("bone", name)`` for a rotation F-curve; None otherwise."""
    path = curve.data_path
    if path in _ROTATION_PATHS:
        return "object", None
    prefix = 'pose.bones["'
    for name in _ROTATION_PATHS:
        if path.startswith(prefix) and path.endswith(f'"].{name}'):
            bone = path[len(prefix):-len(f'"].{name}')]
            return "bone", bone.replace('\\"', '"').replace("\\\\", "\\")
    return None


def _selected_curves(context):
    """Return the editable F-curves shown whose channel (or channel group) is selected.

    ``context.selected_editable_fcurves`` means selected channels in the Graph Editor but
    curves with selected keys in the Dope Sheet, so the channel flags are read directly.
    """
    return [curve for curve in (getattr(context, "editable_fcurves", None) or [])
            if curve.select or (curve.group is not None and curve.group.select)]


def _curve_selection(context):
    """Map each object to (include_object, bone names) from the selected rotation F-curves."""
    selected = _selected_curves(context)
    wanted = {}
    for ob in context.view_layer.objects:
        sources = channels.curve_sources(ob)
        if not sources:
            continue
        for curve in selected:
            owner = _owner_of_curve(curve)
            if owner is None:
                continue
            found = channels.find_curves(sources[0], curve.data_path, 4)
            if not any(c is not None and c == curve for c in found):
                continue
            include, bones = wanted.setdefault(ob, [False, []])
            if owner[0] == "object":
                wanted[ob][0] = True
            elif ob.pose is not None and owner[1] in ob.pose.bones and owner[1] not in bones:
                bones.append(owner[1])
    return wanted


class _CurvesFilter:
    """Shared body of the Graph Editor and Dope Sheet operators."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        """Say why the operator is greyed out (nothing suitable selected)."""
        if not _selected_curves(context):
            cls.poll_message_set("Select the rotation curves (channels) to filter")
            return False
        return True

    def execute(self, context):
        """Run on the selection and report in the status bar."""
        try:
            wanted = _curve_selection(context)
        except Exception as error:  # noqa: BLE001 - nothing may escape into Blender's UI
            self.report({"ERROR"}, f"eulerfilter: {type(error).__name__}: {error}")
            return {"CANCELLED"}
        if not wanted:
            self.report({"WARNING"}, "No rotation curves selected")
            return {"CANCELLED"}
        jobs = [
            (lambda ob=ob, inc=inc, bones=bones:
             euler_filter(ob, bones=bones, include_object=inc))
            for ob, (inc, bones) in wanted.items()
        ]
        return _run(self, jobs, "filtered")


class GRAPH_OT_eulerfilter_filter(_CurvesFilter, bpy.types.Operator):
    """Make the selected rotation curves continuous, each in its own rotation mode."""

    bl_description = "Make the selected rotation curves continuous, each in its own rotation mode"

    bl_idname = "graph.eulerfilter_filter"
    bl_label = "Euler Filter (all rotation modes)"


class ACTION_OT_eulerfilter_filter(_CurvesFilter, bpy.types.Operator):
    """Make the selected rotation channels continuous, each in its own rotation mode."""

    bl_description = "Make the selected rotation channels continuous, each in its own rotation mode"

    bl_idname = "action.eulerfilter_filter"
    bl_label = "Euler Filter (all rotation modes)"


class OBJECT_OT_eulerfilter_filter(bpy.types.Operator):
    """Make the rotation curves of the selected objects and their bones continuous."""

    bl_description = "Make the rotation curves of the selected objects and their bones continuous"

    bl_idname = "object.eulerfilter_filter"
    bl_label = "Euler Filter (all rotation modes)"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        """Say why the operator is greyed out (nothing suitable selected)."""
        if not context.selected_objects:
            cls.poll_message_set("Select the animated objects to filter")
            return False
        return True

    def execute(self, context):
        """Run on the selection and report in the status bar."""
        jobs = [(lambda ob=ob: euler_filter(ob)) for ob in context.selected_objects]
        return _run(self, jobs, "filtered")


def _selected_bones(context):
    by_object = {}
    for bone in context.selected_pose_bones or []:
        by_object.setdefault(bone.id_data, []).append(bone.name)
    return by_object


class POSE_OT_eulerfilter_filter(bpy.types.Operator):
    """Make the rotation curves of the selected bones continuous."""

    bl_description = "Make the rotation curves of the selected bones continuous"

    bl_idname = "pose.eulerfilter_filter"
    bl_label = "Euler Filter (all rotation modes)"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        """Say why the operator is greyed out (nothing suitable selected)."""
        if not context.selected_pose_bones:
            cls.poll_message_set("Select the pose bones to filter")
            return False
        return True

    def execute(self, context):
        """Run on the selection and report in the status bar."""
        jobs = [(lambda ob=ob, names=names: euler_filter(ob, bones=names, include_object=False))
                for ob, names in _selected_bones(context).items()]
        return _run(self, jobs, "filtered")


class OBJECT_OT_eulerfilter_convert_rotation_mode(bpy.types.Operator):
    """Change the rotation mode of the selected objects and bones, keep the animation."""

    bl_description = "Change the rotation mode of selected objects and bones, keep the animation"

    bl_idname = "object.eulerfilter_convert_rotation_mode"
    bl_label = "Convert Rotation Mode (keep animation)"
    bl_options = {"REGISTER", "UNDO"}

    # Blender reads its properties from class annotations that are calls (no stubs).
    mode: bpy.props.EnumProperty(name="Mode", items=_MODE_ITEMS, default="XYZ")  # type: ignore[valid-type]

    @classmethod
    def poll(cls, context):
        """Say why the operator is greyed out (nothing suitable selected)."""
        if not context.selected_objects:
            cls.poll_message_set("Select the objects to convert")
            return False
        return True

    def invoke(self, context, event):
        """Ask for the new rotation mode."""
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        """Run on the selection and report in the status bar."""
        jobs = [(lambda ob=ob: convert_rotation_mode(ob, self.mode))
                for ob in context.selected_objects]
        return _run(self, jobs, f"converted to {self.mode}")


class POSE_OT_eulerfilter_convert_rotation_mode(bpy.types.Operator):
    """Change the rotation mode of the selected bones, animation included."""

    bl_description = "Change the rotation mode of the selected bones, animation included"

    bl_idname = "pose.eulerfilter_convert_rotation_mode"
    bl_label = "Convert Rotation Mode (keep animation)"
    bl_options = {"REGISTER", "UNDO"}

    # Blender reads its properties from class annotations that are calls (no stubs).
    mode: bpy.props.EnumProperty(name="Mode", items=_MODE_ITEMS, default="XYZ")  # type: ignore[valid-type]

    @classmethod
    def poll(cls, context):
        """Say why the operator is greyed out (nothing suitable selected)."""
        if not context.selected_pose_bones:
            cls.poll_message_set("Select the pose bones to convert")
            return False
        return True

    def invoke(self, context, event):
        """Ask for the new rotation mode."""
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        """Run on the selection and report in the status bar."""
        jobs = [(lambda ob=ob, names=names: convert_rotation_mode(
                    ob, self.mode, bones=names, include_object=False))
                for ob, names in _selected_bones(context).items()]
        return _run(self, jobs, f"converted to {self.mode}")


_CLASSES = (
    GRAPH_OT_eulerfilter_filter,
    ACTION_OT_eulerfilter_filter,
    OBJECT_OT_eulerfilter_filter,
    POSE_OT_eulerfilter_filter,
    OBJECT_OT_eulerfilter_convert_rotation_mode,
    POSE_OT_eulerfilter_convert_rotation_mode,
)


def _draw_curves(operator_id):
    def draw(self, context):
        self.layout.separator()
        self.layout.operator(operator_id)

    return draw


def _draw_viewport(self, context):
    prefix = "pose" if context.mode == "POSE" else "object"
    self.layout.separator()
    self.layout.operator(f"{prefix}.eulerfilter_filter")
    self.layout.operator_context = "INVOKE_DEFAULT"
    self.layout.operator(f"{prefix}.eulerfilter_convert_rotation_mode")


_MENUS = (
    ("GRAPH_MT_key", _draw_curves("graph.eulerfilter_filter")),
    ("DOPESHEET_MT_key", _draw_curves("action.eulerfilter_filter")),
    ("VIEW3D_MT_object_animation", _draw_viewport),
)


def register():
    """Register the operators and append them to their menus.

    Examples
    --------
    >>> register()
    >>> hasattr(bpy.types, "POSE_OT_eulerfilter_filter")
    True
    >>> unregister()
    """
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    for menu, draw in _MENUS:
        getattr(bpy.types, menu).append(draw)


def unregister():
    """Remove the menu entries and operators added by :func:`register`.

    Examples
    --------
    >>> register()
    >>> unregister()
    >>> hasattr(bpy.types, "POSE_OT_eulerfilter_filter")
    False
    """
    for menu, draw in reversed(_MENUS):
        getattr(bpy.types, menu).remove(draw)
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
