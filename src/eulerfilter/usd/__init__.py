r"""USD scenes: repair rotation time samples with Pixar's own library (usd-core).

Rotate xformOps are Euler triplets in degrees: ``xformOp:rotateXYZ`` stores ``(x, y, z)`` and
applies X first, which is eulerfilter's extrinsic ``seq = "xyz"`` (``R = Rz(c) @ Ry(b) @ Rx(a)``
for column vectors; USD's row-vector matrix is its transpose). ``rotateABC`` in general is
``seq = "abc"`` with the angles taken from the Vec3 in the order of the letters, see
:mod:`eulerfilter.usd.ops`. USD interpolates time samples linearly per component, so a wrap or
a flip between samples spins the object the wrong way; :func:`repair_layer`,
:func:`repair_stage` and :func:`repair_file` choose, per sample, the equivalent triplet nearest
the previous one, keeping every rotation. Needs ``pip install 'eulerfilter[usd]'``.

>>> from pxr import Gf, Usd, UsdGeom
>>> from eulerfilter.usd import repair_stage
>>> stage = Usd.Stage.CreateInMemory()
>>> op = UsdGeom.Xform.Define(stage, "/Box").AddRotateXYZOp()
>>> _ = op.Set(Gf.Vec3f(0, 0, 170), 0)
>>> _ = op.Set(Gf.Vec3f(0, 0, -175), 1)
>>> report = repair_stage(stage)
>>> op.Get(1), report.ops[0].wrap_samples
(Gf.Vec3f(0.0, 0.0, 185.0), (1.0,))
"""

try:
    import pxr  # noqa: F401
    from pxr import Sdf, Usd  # noqa: F401
except ImportError as exc:  # pragma: no cover - exercised in a subprocess by the tests
    raise ImportError(
        "eulerfilter.usd needs Pixar's USD Python package (usd-core): "
        "pip install 'eulerfilter[usd]'"
    ) from exc

from .errors import UsdRepairError
from .files import check_file, repair_file, rotation_curves
from .layers import USD_EXTENSIONS, is_usd_path, read_layer, write_layer
from .ops import RotateOp, rotate_op
from .reorder import reorder_layer, usd_order
from .repair import LOCK_MARGIN_DEG, REAL_JUMP_DEG, repair_layer, repair_stage, stage_layers
from .report import QUATERNION_OPS, OpReport, RotationCurve, UsdReport

__all__ = [
    "LOCK_MARGIN_DEG",
    "OpReport",
    "QUATERNION_OPS",
    "REAL_JUMP_DEG",
    "RotateOp",
    "RotationCurve",
    "USD_EXTENSIONS",
    "UsdReport",
    "UsdRepairError",
    "check_file",
    "is_usd_path",
    "read_layer",
    "repair_file",
    "repair_layer",
    "reorder_layer",
    "repair_stage",
    "rotate_op",
    "rotation_curves",
    "stage_layers",
    "usd_order",
    "write_layer",
]
