"""eulerfilter for Blender: continuous rotation curves in every rotation mode.

Plain functions over datablocks, usable from any script (``bpy`` from PyPI included):

- :func:`euler_filter` makes the rotation F-curves of an object and its pose bones
  continuous, each in its own rotation mode;
- :func:`convert_rotation_mode` rewrites the rotation animation in another mode with the
  same rotation at every key;

both return a :class:`RotationReport`. :func:`register` and :func:`unregister` add and remove
the operators and menu entries (Graph Editor and Dope Sheet: Key menu; 3D Viewport:
Object > Animation and Pose > Animation).

Conventions: Blender's Euler mode ``"XYZ"`` applies X first about fixed axes,
``R = Rz @ Ry @ Rx``, which is eulerfilter's extrinsic ``seq="xyz"``; in general a mode is its
lowercase sequence (``"ZXY"`` is ``"zxy"``, ``R = Ry @ Rx @ Rz``). Blender stores the triplet
by axis (``rotation_euler[0]`` is X) and eulerfilter by sequence position, so ``"ZXY"`` values
``(rx, ry, rz)`` are ``(rz, rx, ry)`` here. Quaternions are ``(w, x, y, z)``, scalar first.

Importing this package does not import ``bpy``; only :func:`register` does.
"""

from .modes import EULER_MODES, ROTATION_MODES, mode_to_seq
from .rotations import RotationReport, convert_rotation_mode, euler_filter

__all__ = [
    "EULER_MODES",
    "ROTATION_MODES",
    "RotationReport",
    "convert_rotation_mode",
    "euler_filter",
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
