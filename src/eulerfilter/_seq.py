"""Parse and validate the rotation sequence string ``seq``.

This is the only module that reads the letters of ``seq``. Everything else works with the
:class:`Sequence` it returns, which describes the rotation in *intrinsic* form: an extrinsic
sequence is the intrinsic sequence of the reversed letters with its angles reversed (see
Conventions), so the kernels only ever handle intrinsic products ``R = R_i(a) R_j(b) R_k(c)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}

#: All 24 valid sequences: 12 extrinsic (lowercase) and 12 intrinsic (uppercase).
ALL_SEQUENCES: tuple[str, ...] = tuple(
    s
    for case in (str.lower, str.upper)
    for s in (
        case(a + b + c)
        for a in "xyz"
        for b in "xyz"
        for c in "xyz"
        if a != b and b != c
    )
)


@dataclass(frozen=True)
class Sequence:
    """A validated rotation sequence, described in intrinsic form.

    Attributes
    ----------
    text : str
        The sequence as the user wrote it, e.g. ``"xyz"`` or ``"ZXZ"``.
    extrinsic : bool
        True for lowercase (fixed-axis) sequences. Their angles are reversed before and after the
        intrinsic kernels.
    axes : tuple of int
        Intrinsic axis indices ``(i, j, k)`` (0 = x, 1 = y, 2 = z), ``R = R_i(a) R_j(b) R_k(c)``.
    proper : bool
        True for proper Euler sequences (first axis == last axis), False for Tait-Bryan.
    parity : int
        +1 if ``(i, j, k')`` is a cyclic permutation of ``(x, y, z)``, else -1, where ``k'`` is the
        axis not in ``{i, j}``.
    """

    text: str
    extrinsic: bool
    axes: tuple[int, int, int]
    proper: bool
    parity: int

    def lock_sign(self, upper_lock: bool) -> int:
        """Return ``s`` such that only ``a + s*c`` is fixed at this gimbal lock (intrinsic angles).

        Parameters
        ----------
        upper_lock : bool
            For Tait-Bryan sequences True means the middle angle is ``+pi/2``, False ``-pi/2``;
            for proper Euler sequences True means ``pi``, False ``0``.
        """
        if self.proper:
            # R_i(a) R_j(0) R_i(c) = R_i(a + c); R_i(a) R_j(pi) R_i(c) = R_i(a - c) R_j(pi).
            return -1 if upper_lock else 1
        # Tait-Bryan locks follow from the proper case of the shifted sequence (i, j, i), whose
        # third angle is -parity times ours (see _convert.proper_components).
        return self.parity if upper_lock else -self.parity


@lru_cache(maxsize=64)
def _parse(seq: str) -> Sequence:
    if len(seq) == 4 and seq[0] in "sr" and all(ch in "xyz" for ch in seq[1:]):
        # transforms3d writes the frame as a prefix: 's' static (extrinsic), 'r' rotating.
        equivalent = seq[1:] if seq[0] == "s" else seq[1:].upper()
        raise ValueError(
            f"seq: expected 3 axis letters, got {seq!r}, a transforms3d name; here it is "
            f"{equivalent!r} (lowercase = extrinsic, uppercase = intrinsic)"
        )
    if len(seq) != 3:
        raise ValueError(
            f"seq: expected 3 axis letters such as 'xyz' or 'ZXZ', got {seq!r} "
            f"({len(seq)} characters)"
        )
    if not all(ch in "xyzXYZ" for ch in seq):
        hint = ""
        if seq[0] in "sSrR":
            hint = " (transforms3d-style prefixes 's'/'r' are not used: write 'xyz' or 'XYZ')"
        raise ValueError(
            f"seq: expected only the letters x, y, z (lowercase = extrinsic) or X, Y, Z "
            f"(uppercase = intrinsic), got {seq!r}{hint}"
        )
    if not (seq.islower() or seq.isupper()):
        raise ValueError(
            f"seq: expected all lowercase (extrinsic) or all uppercase (intrinsic) letters, "
            f"got mixed case {seq!r}"
        )
    lower = seq.lower()
    if lower[0] == lower[1] or lower[1] == lower[2]:
        raise ValueError(
            f"seq: consecutive axes must differ, got {seq!r} (a rotation about the same axis "
            f"twice in a row is one rotation)"
        )
    extrinsic = seq.islower()
    letters = lower[::-1] if extrinsic else lower
    i, j, k = (_AXIS_INDEX[ch] for ch in letters)
    proper = i == k
    # (i, j, third) is cyclic exactly when j follows i in x -> y -> z -> x.
    parity = 1 if (j - i) % 3 == 1 else -1
    return Sequence(seq, extrinsic, (i, j, k), proper, parity)


def parse_seq(seq: object) -> Sequence:
    """Validate ``seq`` and describe it; raise a clear error for anything else.

    Parameters
    ----------
    seq : str
        Three axis letters; lowercase = extrinsic, uppercase = intrinsic (see Conventions).

    Returns
    -------
    Sequence
        The parsed sequence in intrinsic form.

    Raises
    ------
    TypeError
        If ``seq`` is not a string.
    ValueError
        For a wrong length, letters other than x/y/z, mixed case or equal consecutive axes.

    Examples
    --------
    >>> from eulerfilter._seq import parse_seq
    >>> s = parse_seq("xyz")
    >>> s.extrinsic, s.axes, s.proper
    (True, (2, 1, 0), False)
    """
    if not isinstance(seq, str):
        raise TypeError(f"seq: expected a str such as 'xyz', got {type(seq).__name__}")
    return _parse(seq)
