"""Input validation shared by the library, its file formats and its command line.

The public front over the private validators, so that a format or a command checks its
numbers, sequences and limits with the library's own rules and messages.

Examples
--------
>>> from eulerfilter.checks import MAX_ANGLE, parse_seq
>>> MAX_ANGLE, parse_seq("ZXY").proper
(100000000.0, False)
"""

from ._bounds import check_bounds
from ._checks import MAX_ANGLE, as_float_array, check_positive_finite
from ._seq import Sequence, parse_seq

__all__ = [
    "MAX_ANGLE",
    "Sequence",
    "as_float_array",
    "check_bounds",
    "check_positive_finite",
    "parse_seq",
]
