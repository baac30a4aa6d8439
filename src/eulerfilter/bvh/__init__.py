r"""BVH motion files: read, repair and write them, keeping every byte that does not change.

A joint's rotation channels map to a sequence by :func:`channels_to_seq`:
``CHANNELS 3 Zrotation Xrotation Yrotation`` is ``seq = "ZXY"``, ``R = Rz(a) @ Rx(b) @ Ry(c)``
with the angles in channel order (uppercase = intrinsic: each rotation about the moving axes).

>>> from eulerfilter.bvh import parse_bvh, repair, render_bvh
>>> text = ("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
...         "\tCHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
...         "MOTION\nFrames: 2\nFrame Time: 0.01\n179.5 0 0\n-179.5 0 0\n")
>>> print(render_bvh(repair(parse_bvh(text))).splitlines()[-1])
180.5 0 0
"""

from .channels import channels_to_seq
from .errors import BvhError
from .model import Joint, Motion
from .parse import parse_bvh, read_bvh
from .reorder import bvh_order, reorder_joints
from .repair import JointReport, RepairResult, order_advice, repair
from .write import JointSpec, bvh_bytes, format_bvh, render_bvh, write_bvh

__all__ = [
    "BvhError",
    "Joint",
    "JointReport",
    "JointSpec",
    "Motion",
    "RepairResult",
    "bvh_bytes",
    "bvh_order",
    "channels_to_seq",
    "format_bvh",
    "order_advice",
    "parse_bvh",
    "read_bvh",
    "render_bvh",
    "reorder_joints",
    "repair",
    "write_bvh",
]
