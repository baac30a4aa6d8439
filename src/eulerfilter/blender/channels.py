"""Find and create the F-curves of one datablock in an action, for both action APIs.

Blender 4.2 keeps an action's F-curves in ``action.fcurves``. From 4.4 actions are layered
("slotted"): each animated datablock has a slot, and its F-curves live in the channelbag of
that slot inside a keyframe strip of a layer (``action.layers[i].strips[j].channelbag(slot)``);
4.4 and 4.5 keep ``action.fcurves`` as a shim for the first slot only, 5.0 removes it. The
layered path is chosen by the presence of ``action.layers``, not by version number, so a
build with both APIs always uses the one that respects slots.

Nothing here imports ``bpy``: these functions take the datablocks Blender hands over.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class CurveSource:
    """An action and the slot whose F-curves animate one datablock.

    Attributes
    ----------
    action : bpy.types.Action
        The action.
    slot : bpy.types.ActionSlot or None
        The datablock's slot in a layered action (Blender 4.4+); None for legacy actions.
    label : str
        Where the action is used, for reports ("active action" or "NLA strip 'track/strip'").
    """

    action: object
    slot: object
    label: str


def is_layered(action):
    """Return True if ``action`` uses the layered (slotted) API of Blender 4.4+.

    Parameters
    ----------
    action : bpy.types.Action
        Any action.

    Returns
    -------
    bool

    Examples
    --------
    >>> import bpy
    >>> is_layered(bpy.data.actions.new("Example")) == (bpy.app.version >= (4, 4))
    True
    """
    return hasattr(action, "layers")


def curve_sources(id_block, *, include_nla=False):
    """List the actions (with their slots) that animate ``id_block``.

    Parameters
    ----------
    id_block : bpy.types.ID
        An object (or any animatable datablock).
    include_nla : bool, optional
        Also list the actions of the datablock's NLA strips.

    Returns
    -------
    list of CurveSource
        The active action first (if any), then NLA strip actions when asked.

    Examples
    --------
    >>> import bpy
    >>> curve_sources(bpy.data.objects.new("Unanimated", None))
    []
    """
    anim = id_block.animation_data
    if anim is None:
        return []
    sources = []
    if anim.action is not None:
        sources.append(CurveSource(anim.action, getattr(anim, "action_slot", None),
                                   "active action"))
    if include_nla:
        for track in anim.nla_tracks:
            for strip in track.strips:
                if strip.action is not None:
                    sources.append(CurveSource(strip.action, getattr(strip, "action_slot", None),
                                               f"NLA strip '{track.name}/{strip.name}'"))
    return sources


def nla_strip_count(id_block):
    """Return how many NLA strips with an action ``id_block`` has.

    Parameters
    ----------
    id_block : bpy.types.ID
        An object (or any animatable datablock).

    Returns
    -------
    int

    Examples
    --------
    >>> import bpy
    >>> nla_strip_count(bpy.data.objects.new("NoNla", None))
    0
    """
    anim = id_block.animation_data
    if anim is None:
        return 0
    return sum(strip.action is not None for track in anim.nla_tracks for strip in track.strips)


def _channelbag(source):
    """Return the channelbag of ``source.slot`` in a layered action, or None."""
    if source.slot is None:
        return None
    for layer in source.action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(source.slot)
            if bag is not None:
                return bag
    return None


def find_curves(source, data_path, count):
    """Return the F-curves ``data_path[0..count-1]`` of ``source``, None where missing.

    Parameters
    ----------
    source : CurveSource
        The action and slot.
    data_path : str
        The RNA path, e.g. ``'pose.bones["Arm"].rotation_euler'``.
    count : int
        Number of array indices (3 for Euler, 4 for quaternion and axis-angle).

    Returns
    -------
    list
        ``count`` entries, each a ``bpy.types.FCurve`` or None.

    Examples
    --------
    >>> import bpy
    >>> ob = bpy.data.objects.new("Found", None)
    >>> ob.keyframe_insert("rotation_euler", index=2, frame=1)
    True
    >>> [fc is not None for fc in find_curves(curve_sources(ob)[0], "rotation_euler", 3)]
    [False, False, True]
    """
    if is_layered(source.action):
        bag = _channelbag(source)
        if bag is None:
            return [None] * count
        return [bag.fcurves.find(data_path, index=i) for i in range(count)]
    return [source.action.fcurves.find(data_path, index=i) for i in range(count)]


def new_curve(source, data_path, index, group_name):
    """Create the F-curve ``data_path[index]`` in ``source``, in the group ``group_name``.

    Parameters
    ----------
    source : CurveSource
        The action and slot; for a layered action the slot's channelbag must exist (it does
        whenever the datablock already has a curve there).
    data_path : str
        The RNA path.
    index : int
        The array index.
    group_name : str
        The channel group (created when missing).

    Returns
    -------
    bpy.types.FCurve

    Examples
    --------
    >>> import bpy
    >>> ob = bpy.data.objects.new("Created", None)
    >>> ob.keyframe_insert("location", index=0, frame=1)
    True
    >>> fc = new_curve(curve_sources(ob)[0], "rotation_euler", 1, "Object Transforms")
    >>> (fc.data_path, fc.array_index, fc.group.name)
    ('rotation_euler', 1, 'Object Transforms')
    """
    if is_layered(source.action):
        bag = _channelbag(source)
        if bag is None:
            raise ValueError(f"{source.label}: the action has no channels for this datablock")
        curve = bag.fcurves.new(data_path, index=index)
        group = bag.groups.get(group_name) or bag.groups.new(group_name)
        curve.group = group
        return curve
    return source.action.fcurves.new(data_path, index=index, action_group=group_name)


def remove_curve(source, curve):
    """Delete ``curve`` from ``source``.

    Parameters
    ----------
    source : CurveSource
        The action and slot the curve belongs to.
    curve : bpy.types.FCurve
        The F-curve to delete.

    Examples
    --------
    >>> import bpy
    >>> ob = bpy.data.objects.new("Removed", None)
    >>> ob.keyframe_insert("rotation_euler", index=0, frame=1)
    True
    >>> src = curve_sources(ob)[0]
    >>> remove_curve(src, find_curves(src, "rotation_euler", 1)[0])
    >>> find_curves(src, "rotation_euler", 1)
    [None]
    """
    if is_layered(source.action):
        _channelbag(source).fcurves.remove(curve)
    else:
        source.action.fcurves.remove(curve)
