"""eulerfilter: well-behaved Euler angles.

Orientations have infinitely many Euler triplets; eulerfilter converts between Euler angles,
quaternions and matrices for all 24 sequences and picks, among the equivalent triplets, the one
closest to a reference or to the previous frame, so curves show no 360-degree sawtooth and no
180-degree flip.

Conventions: ``seq`` is three letters, lowercase = extrinsic (``"xyz"``:
``R = Rz(c) @ Ry(b) @ Rx(a)``), uppercase = intrinsic (``"ZXY"``: ``R = Rz(a) @ Rx(b) @ Ry(c)``);
angles in sequence order on the last axis, radians unless ``degrees=True``; quaternions
scalar-last ``(x, y, z, w)`` unless ``scalar_first=True``; active rotations of column vectors.
"""

from .closest import closest_euler
from .conversions import euler_to_matrix, euler_to_quat, matrix_to_euler, quat_to_euler, reorder
from .filter import EulerFilter
from .unroll import unflip_quat, unroll, unwrap_angles

__version__ = "0.1.0"

__all__ = [
    "EulerFilter",
    "closest_euler",
    "euler_to_matrix",
    "euler_to_quat",
    "matrix_to_euler",
    "quat_to_euler",
    "reorder",
    "unflip_quat",
    "unroll",
    "unwrap_angles",
    "__version__",
]
