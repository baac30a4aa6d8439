"""eulerfilter: well-behaved Euler angles.

Orientations have infinitely many Euler triplets; eulerfilter converts between Euler angles,
quaternions and matrices for all 24 sequences and picks, among the equivalent triplets, the one
closest to a reference or to the previous frame, so curves show no 360-degree sawtooth and no
180-degree flip.

Conventions
-----------
Stated here once (docs/conventions.md has the details); every docstring refers to this.

- ``seq``: three letters, scipy's rule. Lowercase = extrinsic (fixed axes, first letter applied
  first): ``"xyz"`` means ``R = Rz(c) @ Ry(b) @ Rx(a)``. Uppercase = intrinsic (moving axes):
  ``"ZXY"`` means ``R = Rz(a) @ Rx(b) @ Ry(c)``. Consecutive letters differ; 6 Tait-Bryan and
  6 proper Euler (first letter == last) sequences of each kind.
- Angles: the last axis, in sequence order (``a`` belongs to the first letter); radians unless
  ``degrees=True``. Rotations are active, right-handed, acting on column vectors.
- Quaternions: the last axis, scalar-last ``(x, y, z, w)`` unless ``scalar_first=True``,
  Hamilton product; any norm > 0 and either sign.
- Equivalent triplets: whole turns of each angle; the second branch, Tait-Bryan
  ``(a + pi, pi - b, c + pi)``, proper Euler ``(a + pi, -b, c + pi)``; at gimbal lock
  (Tait-Bryan ``b = +-pi/2``, proper ``b = 0`` or ``pi``) a continuum on which only
  ``a + s*c`` (mod a turn) is fixed, ``s = +1`` or ``-1`` by sequence and lock. A middle angle
  within ``lock_tol`` radians of lock counts as locked wherever a reference decides.
- Closest: the equivalent triplet with the smallest L1 distance to the reference.
- Curves (``unroll``): every frame off lock is the closest triplet to the output before it;
  locked frames look ahead so that the curve leaves the lock without a jump.
- Angles up to +-1e8 are accepted, and no function returns a larger one.

Files and curves: :mod:`eulerfilter.repair` repairs rotation curves of any format and says
what changed (wraps, flips, real jumps, near-lock frames, wobble, order advice); the
formats (:mod:`eulerfilter.bvh`, ``.usd``, ``.gltf``, ``.blender``) are built on it.
"""

from ._bounds import bounds_violation
from .closest import closest_euler
from .conversions import euler_to_matrix, euler_to_quat, matrix_to_euler, quat_to_euler, reorder
from .filter import EulerFilter
from .measures import OrderAdvice, recommend_order, wobble
from .unroll import unflip_quat, unroll, unwrap_angles

__version__ = "0.1.0"

__all__ = [
    "EulerFilter",
    "OrderAdvice",
    "bounds_violation",
    "closest_euler",
    "euler_to_matrix",
    "euler_to_quat",
    "matrix_to_euler",
    "quat_to_euler",
    "recommend_order",
    "reorder",
    "unflip_quat",
    "unroll",
    "unwrap_angles",
    "wobble",
    "__version__",
]
