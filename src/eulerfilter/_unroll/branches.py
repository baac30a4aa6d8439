"""The branch recurrence's costs: what staying on a branch or changing it costs per frame.

Shared by the blocked fast path (:mod:`.fast`) and the general path (:mod:`.general`), so
both decide branches by the same arithmetic.
"""

from __future__ import annotations

import numpy as np

from .._seq import Sequence


def branch_costs(x: np.ndarray, steps: np.ndarray, seq: Sequence,
                 period: float) -> tuple[np.ndarray, np.ndarray]:
    """L1 costs of staying on a branch and of changing it, between consecutive frames.

    ``x`` is (T', N, 3) and ``steps`` its ``x[1:] - x[:-1]``. Staying costs the wrapped
    steps; changing costs half a turn minus each outer step, plus the wrapped cross step of
    the middle angle (Tait-Bryan: (half - b) - b_prev; proper: -b - b_prev). Both are
    symmetric in the previous branch. Returns ``(same, cross)``, each (T'-1, N).
    """
    wrapped = np.divide(steps, period)
    np.rint(wrapped, out=wrapped)
    wrapped *= period
    np.subtract(steps, wrapped, out=wrapped)
    np.abs(wrapped, out=wrapped)
    same = wrapped[..., 0] + wrapped[..., 1]
    same += wrapped[..., 2]
    b = x[..., 1]
    cross = b[1:] + b[:-1]
    if not seq.proper:
        cross -= 0.5 * period
    cross_turns = np.divide(cross, period)
    np.rint(cross_turns, out=cross_turns)
    cross_turns *= period
    cross -= cross_turns
    np.abs(cross, out=cross)
    cross += period
    cross -= wrapped[..., 0]
    cross -= wrapped[..., 2]
    return same, cross


def branch_offsets(b: np.ndarray, branch: np.ndarray, seq: Sequence,
                   half: float) -> tuple[np.ndarray, np.ndarray]:
    """Return what the chosen branch adds to the outer angles (0 or half) and to the middle angle.

    The second branch is ``(a + half, half - b, c + half)`` (Tait-Bryan) or
    ``(a + half, -b, c + half)`` (proper): the middle gains ``(half or 0) - 2 b``.
    """
    outer = branch * half
    middle = b * -2.0
    if not seq.proper:
        middle += half
    middle *= branch
    return outer, middle
