"""The file's own reading where continuity allows: a pass after the repair, near lock only.

Off gimbal lock the repair's steps are the smallest there are, and each one is kept. Near
lock the two branches of a rotation meet: the triplets ``(a, b, c)`` and
``(a + pi, pi - b, c + pi)`` (``-b`` for proper sequences) are a short move along the lock's
continuum apart, and the repair may cross from one to the other where the file did not, or
stay on the other branch where the file came back. Both look the same between keys; only the
file's own values tell them apart, and the person who edits the curves wants those.

So the curve is cut at its *free* steps: steps whose two keys both have their middle angle
within the lock margin (in the file's own reading) and whose rotation moves no more than the
real-jump threshold. Every piece between free steps keeps the repair's steps exactly, up to
one symmetry of the whole piece: the branch map and whole turns per angle. A dynamic
programme over the pieces picks those symmetries. It minimises the distance of the values to
the file's own values (in turns, a branch change counting more than two), allowing at a free
step no wobble over ``max(bar, the repair's own wobble there)``, no angle stepping by more
than half a turn (that would be a 360-degree sawtooth in a curve editor, however little the
rotation shows), and no step longer (L1) than both the file's and the repair's by more than
half a turn (a change of branch beside lock swings the outer angles by up to about that;
unwinding whole turns there would add a spike neither had). Among equal distances it
prefers smaller free steps. The repair's own
curve is always a candidate, so the pass never does worse than the repair by that measure;
where the file's own reading is continuous as a user sees it, that reading comes back.
"""

from __future__ import annotations

import numpy as np

from . import _classify
from ._checks import MAX_ANGLE
from ._convert import euler_to_quat as _quats
from ._equivalents import other_branch
from ._jumps import rotation_angle
from ._seq import parse_seq
from .conversions import euler_to_quat

#: Per-piece states kept in the dynamic programme (the cheapest ones; the repair's own is
#: always kept too). Four gave the same results as eight and twelve on the CMU takes.
MAX_STATES = 4
#: Weight of the free steps' length against the distance to the file's values: small, so it
#: only breaks ties between readings equally near the file.
_STEP_WEIGHT = 1e-3
#: What the other branch costs, in turns, against the file's own branch.
_BRANCH_TURNS = 2.5
#: Values this close (in units of a turn) to the file's value plus whole turns are written as
#: exactly that, so that a reading brought back to the file's comes back bit for bit.
_SNAP_TURNS = 1e-9


def _angle(p: np.ndarray, q: np.ndarray, degrees: bool) -> np.ndarray:
    """Rotation angle between unit quaternions, as :func:`~eulerfilter.wobble` measures it."""
    angle = rotation_angle(p, q)
    return np.rad2deg(angle) if degrees else angle


def _free_steps(own: np.ndarray, distance: np.ndarray, seq: str, degrees: bool,
                margin: float, threshold: float) -> np.ndarray:
    """Which steps of one curve (T, 3) are free: near lock at both keys, not a real jump."""
    near = distance <= margin
    free = near[:-1] & near[1:]
    if free.any():
        free &= _classify.rotation_change(own[:-1], own[1:], seq, degrees) <= threshold
    return free


def keep_own_reading(own, repaired, seq: str, *, degrees: bool, margin: float,
                     threshold: float, bar: float) -> np.ndarray:
    """Return ``repaired`` (T, 3) moved, piece by piece, toward the file's ``own`` values.

    ``margin``, ``threshold`` and ``bar`` are in the units of the angles. The result keeps
    every rotation of ``repaired`` and every step that is not free; it is ``repaired``
    itself (bit for bit) where the programme keeps a piece as the repair had it.
    """
    own = np.asarray(own, dtype=float)
    repaired = np.asarray(repaired, dtype=float)
    if own.shape[0] < 3 or np.array_equal(own, repaired):
        return repaired
    sequence = parse_seq(seq)
    proper = sequence.proper
    half = 180.0 if degrees else np.pi
    period = 2.0 * half
    distance = _classify.lock_distance(own[:, 1], sequence, period)  # from the nearer lock
    free = _free_steps(own, distance, seq, degrees, margin, threshold)
    if not free.any():
        return repaired
    cuts = _cuts(own, repaired, free, distance, half) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [own.shape[0]]])
    branches = (repaired, other_branch(repaired, sequence, half))
    # Every symmetry keeps the rotation, so the slerp midpoint of a free step is the same
    # whichever readings its two keys take: one per cut, computed once.
    keys = euler_to_quat(repaired, seq, degrees=degrees)
    p, q = keys[cuts - 1], keys[cuts]
    q = np.where((np.einsum("...i,...i->...", p, q) < 0)[..., None], -q, q)
    midpoints = (p + q) / np.linalg.norm(p + q, axis=-1, keepdims=True)
    shown = euler_to_quat(0.5 * repaired[cuts - 1] + 0.5 * repaired[cuts], seq, degrees=degrees)
    allowed = np.maximum(bar, _angle(shown, midpoints, degrees))
    repaired_steps = np.abs(repaired[cuts] - repaired[cuts - 1])
    longest = np.maximum(half, repaired_steps.max(axis=-1))
    own_steps = own[cuts] - own[cuts - 1]
    own_steps -= period * np.round(own_steps / period)
    length = np.maximum(np.abs(own_steps).sum(axis=-1), repaired_steps.sum(axis=-1))

    # Each state: (total cost, branch, turns (3,), back pointer); per piece a list.
    history: list[list[tuple[float, int, np.ndarray, int]]] = []
    previous: list[tuple[float, int, np.ndarray, int]] = []
    for piece, (start, end) in enumerate(zip(starts, ends, strict=True)):
        span = slice(start, end)
        which, turns = _candidates(own, branches, span, previous, period)
        values = np.where(which[:, None, None] == 1, branches[1][span], branches[0][span])
        values = values + period * turns[:, None, :]
        distances = _distance(values, own[span], proper, half)
        scored = list(zip(distances.tolist(), which.tolist(), turns, strict=True))
        if piece == 0:
            states = [(distance, branch, t, -1) for distance, branch, t in scored]
        else:
            states = _link(previous, scored, branches, start, period, seq, degrees,
                           midpoints[piece - 1], float(allowed[piece - 1]),
                           float(longest[piece - 1]), float(length[piece - 1]))
        states.sort(key=lambda state: state[0])
        previous = states[:MAX_STATES]
        # The repair's own reading stays a candidate: it is admissible at every free step
        # (its wobble is the bound), so the programme always has a way through.
        if not any(b == 0 and not t.any() for _, b, t, _ in previous):
            previous.append(next(s for s in states if s[1] == 0 and not s[2].any()))
        history.append(previous)

    result = _trace(history, starts, ends, branches, own, repaired, period)
    # Every output stays a valid input (angles within +-MAX_ANGLE, as unroll keeps them):
    # a take that lives at that bound keeps the repair's reading.
    return result if np.abs(result).max() <= MAX_ANGLE else repaired


def _cuts(own, repaired, free, distance, half) -> np.ndarray:
    """Return the free steps where a piece may end.

    Those where the repair leaves or changes its relation to the file (it can be undone
    there), and in each run of consecutive free steps the one nearest lock, where the two
    branches are nearest and a change shows least. Other free steps could only offer a
    change that shows more.
    """
    scale = np.abs(own).max() + np.abs(repaired).max() + half
    differs = (np.abs(np.diff(repaired, axis=0) - np.diff(own, axis=0)).max(axis=-1)
               > 1e-12 * scale)
    step_distance = np.maximum(distance[:-1], distance[1:])
    chosen = free & differs
    edges = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
    for first, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
        chosen[first + int(np.argmin(step_distance[first:stop]))] = True
    return np.flatnonzero(chosen)


def _candidates(own, branches, span, previous, period):
    """Return the symmetries tried for one piece: (branch, turns per angle), each once.

    The repair's own (no change); per branch, the whole turns nearest the file's values over
    the piece, and those that join the piece best to each state kept for the piece before.
    """
    firsts = np.stack([branches[0][span.start], branches[1][span.start]])  # (2, 3)
    gaps = own[span] - np.stack([branches[0][span], branches[1][span]])
    nearest = (np.median(gaps, axis=1) if gaps.shape[1] > 1 else gaps[:, 0]) / period
    rows = [np.zeros((1, 4)), np.column_stack([[0.0, 1.0], np.round(nearest)])]
    if previous:
        befores = np.array([branches[b][span.start - 1] + period * t for _, b, t, _ in previous])
        joins = np.round((befores[None, :, :] - firsts[:, None, :]) / period)  # (2, S, 3)
        which = np.repeat([[0.0], [1.0]], len(previous), axis=0)
        rows.append(np.column_stack([which, joins.reshape(-1, 3)]))
    table = np.concatenate(rows) + 0.0  # + 0.0: -0.0 and 0.0 are one candidate
    _, first = np.unique(table, axis=0, return_index=True)
    table = table[np.sort(first)]
    return table[:, 0].astype(int), table[:, 1:]


def _distance(values, own, proper, half) -> np.ndarray:
    """How far readings (K, L, 3) are from the file's (L, 3), per reading (K,).

    On the file's branch a value costs its L1 distance to the file's (its whole turns). On
    the other branch, ``(a +- half, half - b, c +- half)`` (``-b`` for proper sequences) is
    the file's key read the other way, so each angle costs its distance to the nearest of
    those, plus ``_BRANCH_TURNS`` turns for the branch: a key a turn away reads as the
    file's shape with one channel offset; one on the other branch reads as another pose (a
    knee at (-182, 164, 179) for the file's (-2, 16, -1)). A value on neither (a point of
    the lock's continuum) costs the lesser of the two.
    """
    period = 2.0 * half
    same_gap = values - own
    other_gap = values.copy()
    other_gap[..., 1] = values[..., 1] + own[..., 1] - (0.0 if proper else half)
    other_gap[..., 0] -= own[..., 0] + half
    other_gap[..., 2] -= own[..., 2] + half

    def residue(gap):
        return np.abs(np.remainder(gap + half, period) - half).max(axis=-1)

    same = np.abs(same_gap).sum(axis=-1)
    # Each outer angle of the other reading may be a half turn either way of the file's.
    other = (np.abs(np.abs(values[..., [0, 2]] - own[..., [0, 2]]) - half).sum(axis=-1)
             + _middle_other(values[..., 1], own[..., 1], proper, half)
             + _BRANCH_TURNS * period)
    tol = _SNAP_TURNS * period * 1e3
    on_same = residue(same_gap) <= tol
    on_other = residue(other_gap) <= tol
    cost = np.where(on_same, same, np.where(on_other, other, np.minimum(same, other)))
    return cost.sum(axis=-1)


def _middle_other(values, own, proper, half):
    """Distance of middle angles to the file's middle read on the other branch."""
    if proper:
        return np.abs(values + own)  # the other branch's middle is -b (+ whole turns)
    return np.abs(np.abs(values + own) - half)  # half - b or -half - b


def _link(previous, scored, branches, start, period, seq, degrees, midpoint, allowed, longest,
          length):
    """Return the cheapest admissible way into each candidate of a piece from the last one."""
    before = np.array([branches[b][start - 1] + period * t for _, b, t, _ in previous])
    after = np.array([branches[b][start] + period * t for _, b, t in scored])
    first = np.repeat(before, len(after), axis=0)
    second = np.tile(after, (len(before), 1))
    middle = 0.5 * first + 0.5 * second
    shown = _quats(np.deg2rad(middle) if degrees else middle, parse_seq(seq))
    admissible = _angle(shown, midpoint, degrees) <= allowed * (1 + 1e-9) + 1e-12
    # No angle may step by more than half a turn: whole turns fewer would shorten it, and in
    # a curve editor it is a 360-degree sawtooth, however little the rotation shows.
    admissible &= (np.abs(first - second) <= longest * (1 + 1e-12)).all(axis=-1)
    # Nor may the step be longer by more than half a turn than both the file's own (each
    # angle the short way) and the repair's: beside lock a change of branch swings the outer
    # angles by up to about that much, but unwinding whole turns there (a swing of a turn
    # and more that neither the file nor the repair has) is a new spike in the curves.
    admissible &= np.abs(first - second).sum(axis=-1) <= length * (1 + 1e-9) + 0.5 * period
    admissible = admissible.reshape(len(before), len(after))
    lengths = np.abs(first - second).sum(axis=-1).reshape(len(before), len(after))
    totals = np.array([state[0] for state in previous])[:, None] + _STEP_WEIGHT * lengths
    states = []
    for index, (distance, branch, turns) in enumerate(scored):
        options = np.where(admissible[:, index], totals[:, index], np.inf)
        best = int(np.argmin(options))
        if np.isfinite(options[best]):
            states.append((options[best] + distance, branch, turns, best))
    if not states:  # cannot happen while the repair's own state survives; kept as a guard
        raise AssertionError("no admissible reading at a free step")
    return states


def _trace(history, starts, ends, branches, own, repaired, period) -> np.ndarray:
    result = repaired.copy()
    state = 0  # the cheapest final state (history's lists are sorted)
    for piece in range(len(history) - 1, -1, -1):
        _, branch, turns, back = history[piece][state]
        if branch or turns.any():
            span = slice(starts[piece], ends[piece])
            values = branches[branch][span] + period * turns
            # Where the value is the file's own plus whole turns, write exactly that.
            near = np.round((values - own[span]) / period)
            exact = own[span] + period * near
            snap = np.abs(values - exact) <= _SNAP_TURNS * period
            result[span] = np.where(snap, exact, values)
        state = back
    return result
