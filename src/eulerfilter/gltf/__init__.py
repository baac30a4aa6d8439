r"""glTF 2.0 files: sign-continuous rotation animation, repaired where the keys are stored.

A glTF node's ``rotation`` is a unit quaternion ``(x, y, z, w)``: scalar-last, eulerfilter's
default, Hamilton product, active rotation of column vectors. ``q`` and ``-q`` are the same
rotation, but between two keys of opposite sign a player that blends components goes the
long way round and a cubic spline dips through zero. :func:`repair_file` negates the keys
that need it (for CUBICSPLINE with their tangents), in the stored type, and changes nothing
else; :func:`check_file` reports what it would change. Only NumPy is needed.

>>> import numpy as np
>>> from eulerfilter.gltf import key_signs
>>> flips, _ = key_signs(np.array([[0, 0, 0, 1.0], [0, 0, 0.1, -0.995]]), "STEP")
>>> flips.tolist()
[False, True]
"""

from .accessors import Accessor, decode, negate, read_accessor, stored_values
from .container import GltfAsset, is_glb, read_gltf, write_gltf
from .errors import GltfError
from .repair import (
    GLTF_EXTENSIONS,
    INTERPOLATIONS,
    REAL_JUMP_DEG,
    WIDE_STEP_DEG,
    ChannelReport,
    GltfReport,
    check_file,
    key_signs,
    repair_asset,
    repair_file,
)

__all__ = [
    "GLTF_EXTENSIONS",
    "INTERPOLATIONS",
    "REAL_JUMP_DEG",
    "WIDE_STEP_DEG",
    "Accessor",
    "ChannelReport",
    "GltfAsset",
    "GltfError",
    "GltfReport",
    "check_file",
    "decode",
    "is_glb",
    "key_signs",
    "negate",
    "read_accessor",
    "read_gltf",
    "repair_asset",
    "repair_file",
    "stored_values",
    "write_gltf",
]
