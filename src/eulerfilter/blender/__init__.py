"""eulerfilter for Blender: continuous rotation curves in every rotation mode.

Plain functions over datablocks, usable from any script (``bpy`` from PyPI included):

- :func:`euler_filter` makes the rotation F-curves of an object and its pose bones
  continuous, each in its own rotation mode;
- :func:`convert_rotation_mode` rewrites the rotation animation in another mode with the
  same rotation at every key;

both return a :class:`RotationReport`. :func:`register` and :func:`unregister` add and remove
the operators and menu entries (Graph Editor and Dope Sheet: Key menu; 3D Viewport:
Object > Animation and Pose > Animation). With ``bpy`` imported as a Python module, a new
process enables no extension: :func:`enable` makes the operators available in one call.

Conventions: Blender's Euler mode ``"XYZ"`` applies X first about fixed axes,
``R = Rz @ Ry @ Rx``, which is eulerfilter's extrinsic ``seq="xyz"``; in general a mode is its
lowercase sequence (``"ZXY"`` is ``"zxy"``, ``R = Ry @ Rx @ Rz``). Blender stores the triplet
by axis (``rotation_euler[0]`` is X) and eulerfilter by sequence position, so ``"ZXY"`` values
``(rx, ry, rz)`` are ``(rz, rx, ry)`` here. Quaternions are ``(w, x, y, z)``, scalar first.

Importing this package does not import ``bpy``; only :func:`register` and :func:`enable` do.
"""

import atexit
import os

from .modes import EULER_MODES, ROTATION_MODES, mode_to_seq
from .rotations import RotationReport, convert_rotation_mode, euler_filter

#: The extension's id (its manifest's); Blender's module for it: ``bl_ext.<repository>.<id>``.
EXTENSION_ID = "eulerfilter"

__all__ = [
    "EULER_MODES",
    "EXTENSION_ID",
    "ROTATION_MODES",
    "RotationReport",
    "convert_rotation_mode",
    "enable",
    "euler_filter",
    "installed_extensions",
    "mode_to_seq",
    "register",
    "unregister",
]


def register():
    """Register the operators and their menu entries (call from inside Blender).

    Examples
    --------
    >>> import bpy
    >>> register()
    >>> bpy.ops.object.eulerfilter_filter.idname()
    'OBJECT_OT_eulerfilter_filter'
    >>> unregister()
    """
    from . import operators

    operators.register()


def unregister():
    """Remove what :func:`register` added.

    Examples
    --------
    >>> register()
    >>> unregister()
    """
    from . import operators

    operators.unregister()


def installed_extensions() -> list[str]:
    """Return the module names of the eulerfilter extension installed in enabled repositories.

    *Install from Disk* puts it in the ``user_default`` repository, so the usual answer is
    ``["bl_ext.user_default.eulerfilter"]``; ``[]`` when it is not installed.

    Examples
    --------
    >>> import bpy
    >>> set(installed_extensions()) <= {f"bl_ext.{repo.module}.eulerfilter"
    ...                                 for repo in bpy.context.preferences.extensions.repos}
    True
    """
    import bpy

    return [f"bl_ext.{repo.module}.{EXTENSION_ID}"
            for repo in bpy.context.preferences.extensions.repos
            if repo.enabled and os.path.isfile(os.path.join(repo.directory, EXTENSION_ID,
                                                            "blender_manifest.toml"))]


def enable() -> str:
    """Make the eulerfilter operators and menu entries available in this Blender process.

    Blender's application enables the extensions of its saved preferences when it starts.
    With ``bpy`` imported as a Python module (``pip install bpy``) a new process enables
    none, so ``bpy.ops.object.eulerfilter_filter`` and the other operators do not exist
    until a script enables them (``addon_utils.enable("bl_ext.user_default.eulerfilter")``).
    This does it in one call: it enables the installed extension if there is one (see
    :func:`installed_extensions`), else it registers this package's operators
    (:func:`register`) and unregisters them when the script ends (a ``bpy`` process with
    classes still registered does not exit). Calling it again changes nothing. The plain functions
    (:func:`euler_filter`, :func:`convert_rotation_mode`) need none of this.

    Returns
    -------
    str
        The module that provides the operators: the extension's
        (``"bl_ext.user_default.eulerfilter"``) or this package's (``"eulerfilter.blender"``).

    Raises
    ------
    RuntimeError
        If Blender fails to enable the installed extension (its reason in the message).

    Examples
    --------
    >>> import bpy
    >>> name = enable()
    >>> name in ("eulerfilter.blender", *installed_extensions())
    True
    >>> bpy.ops.object.eulerfilter_filter.idname()
    'OBJECT_OT_eulerfilter_filter'
    >>> enable() == name  # once is enough
    True
    >>> unregister()
    """
    import addon_utils
    import bpy

    extensions = installed_extensions()
    addons = bpy.context.preferences.addons
    for name in extensions:
        if name in addons:
            return name
    if hasattr(bpy.types, "OBJECT_OT_eulerfilter_filter"):  # register() was called
        return __name__
    for name in extensions:
        errors: list[object] = []
        module = addon_utils.enable(name, default_set=True, handle_error=errors.append)
        if module is None or errors:
            reason = f"{type(errors[0]).__name__}: {errors[0]}" if errors else "not found"
            raise RuntimeError(f"Blender could not enable the extension {name}: {reason}")
        return name
    register()
    # bpy as a module does not end a process whose classes are still registered (it waits
    # at exit): take them out again when the script ends, unless it did so itself.
    atexit.register(_unregister_at_exit)
    return __name__


def _unregister_at_exit():
    import bpy

    if hasattr(bpy.types, "OBJECT_OT_eulerfilter_filter"):
        unregister()
