"""Independent reference implementations and hypothesis strategies for the eulerfilter tests.

Nothing in this module imports eulerfilter. Rotations, lock signs and the brute-force closest
triplet are rebuilt here from the definitions of docs/conventions.md, so that the tests
compare the library against a second, deliberately simple implementation:

- ``elementary`` / ``matrix_from_euler``: rotation matrices from hand-written ``Rx, Ry, Rz``
  (extrinsic ``"xyz"``: ``R = Rz(c) @ Ry(b) @ Rx(a)``; intrinsic ``"ZXY"``:
  ``R = Rz(a) @ Rx(b) @ Ry(c)``);
- ``rotation_error``: the angle of ``R1.T @ R2`` without ``arccos`` (accurate for tiny errors);
- ``numeric_lock_sign``: the sign ``s`` of the invariant ``a + s*c`` found numerically;
- ``brute_force``: every candidate of both branches times shifts in ``[-4, 4]^3`` around the
  reference (2 * 9**3 candidates per case, vectorised), plus the closed-form optimum on the
  gimbal-lock continuum (``|middle distance| + |wrapped residual of a + s*c|``).
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st

TWO_PI = 2.0 * np.pi

#: The 24 valid sequences, derived here independently of ``eulerfilter._seq``.
TAIT_BRYAN = ["".join(p) for p in itertools.permutations("xyz")]
PROPER = [a + b + a for a in "xyz" for b in "xyz" if a != b]
ALL_SEQS = [s for s in TAIT_BRYAN + PROPER] + [s.upper() for s in TAIT_BRYAN + PROPER]

#: Distances from gimbal lock at which accuracy is tested (radians).
LOCK_DISTANCES = [0.0, 1e-15, 1e-12, 1e-9, 1e-6]


def is_proper(seq: str) -> bool:
    """First letter == last letter."""
    return seq[0].lower() == seq[2].lower()


def lock_values(seq: str, period: float = TWO_PI) -> tuple[float, float]:
    """The two lock values of the middle angle: (lower, upper) as in ``Sequence.lock_sign``."""
    half = 0.5 * period
    return (0.0, half) if is_proper(seq) else (-0.5 * half, 0.5 * half)


# --------------------------------------------------------------------------- rotations


def elementary(letter: str, angle) -> np.ndarray:
    """Active right-handed rotation about a coordinate axis, shape (..., 3, 3)."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    rows = {
        "x": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[letter.lower()]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def matrix_from_euler(angles, seq: str, degrees: bool = False) -> np.ndarray:
    """Hand-built ``R`` of Euler angles (sequence order) by the formulas of docs/conventions.md."""
    angles = np.asarray(angles, dtype=float)
    if degrees:
        angles = np.deg2rad(angles)
    m = [elementary(seq[n], angles[..., n]) for n in range(3)]
    if seq.islower():  # extrinsic: first letter applied first, i.e. rightmost
        return m[2] @ m[1] @ m[0]
    return m[0] @ m[1] @ m[2]


def matrix_from_quat(quat) -> np.ndarray:
    """Rotation matrix of a scalar-last quaternion of any non-zero norm."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def rotation_error(m1, m2) -> np.ndarray:
    """Angle (radians) of the rotation ``m1.T @ m2``: ``2 asin(|m1 - m2|_F / (2 sqrt 2))``."""
    diff = np.linalg.norm(np.asarray(m1) - np.asarray(m2), axis=(-2, -1))
    return 2.0 * np.arcsin(np.clip(diff / (2.0 * np.sqrt(2.0)), 0.0, 1.0))


def numeric_lock_sign(seq: str, upper: bool) -> int:
    """The ``s`` for which ``(a + t, b_lock, c - s*t)`` is the rotation of ``(a, b_lock, c)``."""
    b_lock = lock_values(seq)[1 if upper else 0]
    a, c, t = 0.3, -0.5, 0.7
    base = matrix_from_euler([a, b_lock, c], seq)
    found = [
        s
        for s in (1, -1)
        if rotation_error(base, matrix_from_euler([a + t, b_lock, c - s * t], seq)) < 1e-12
    ]
    assert len(found) == 1, (seq, upper, found)
    return found[0]


LOCK_SIGNS = {(s, up): numeric_lock_sign(s, up) for s in ALL_SEQS for up in (False, True)}


def wrap(x, period: float = TWO_PI):
    """Map to [-period/2, period/2]."""
    return x - period * np.round(x / period)


def second_branch(angles, seq: str, period: float = TWO_PI) -> np.ndarray:
    """Tait-Bryan ``(a + pi, pi - b, c + pi)``; proper Euler ``(a + pi, -b, c + pi)``."""
    angles = np.asarray(angles, dtype=float)
    half = 0.5 * period
    a, b, c = np.moveaxis(angles, -1, 0)
    middle = -b if is_proper(seq) else half - b
    return np.stack([a + half, middle, c + half], axis=-1)


def lock_distance(middle, seq: str, period: float = TWO_PI) -> tuple[np.ndarray, np.ndarray]:
    """Distance of ``middle`` to the nearest lock value (mod a period), and whether it is upper."""
    low, up = lock_values(seq, period)
    d_low = np.abs(wrap(np.asarray(middle) - low, period))
    d_up = np.abs(wrap(np.asarray(middle) - up, period))
    return np.minimum(d_low, d_up), d_up < d_low


def l1(x, y) -> np.ndarray:
    return np.abs(np.asarray(x) - np.asarray(y)).sum(axis=-1)


def best_distance(angles, reference, seq: str, degrees: bool = False, lock_tol: float = 1e-9):
    """Smallest L1 distance to ``reference`` of any triplet equivalent to ``angles`` (flat, N).

    The discrete optimum, or within ``lock_tol`` (radians) of lock the smaller of it and the
    continuum optimum.
    """
    discrete, _, continuum, lock_dist = brute_force(angles, reference, seq, degrees)
    tol = np.rad2deg(lock_tol) if degrees else lock_tol
    return np.where(lock_dist <= tol, np.minimum(discrete, continuum), discrete)


def brute_force(angles, reference, seq: str, degrees: bool = False):
    """Exhaustive optimum over both branches and shifts in [-4, 4]^3 plus the lock continuum.

    Returns
    -------
    discrete : ndarray (N,)
        Smallest L1 distance among the 2 * 9**3 discrete candidates.
    candidate : ndarray (N, 3)
        The first (branch 0 first) candidate reaching it.
    continuum : ndarray (N,)
        Smallest L1 distance on the lock continuum *if* the middle angle were locked:
        the best middle distance plus ``|wrap((a + s*c) - (a_r + s*c_r))|``.
    lock_dist : ndarray (N,)
        Distance of the middle angle to gimbal lock (working unit).
    """
    period = 360.0 if degrees else TWO_PI
    angles, reference = np.broadcast_arrays(
        np.asarray(angles, dtype=float), np.asarray(reference, dtype=float)
    )
    angles = angles.reshape(-1, 3)
    reference = reference.reshape(-1, 3)
    n = len(angles)
    branches = np.stack([angles, second_branch(angles, seq, period)], axis=1)  # (N, 2, 3)
    # Centre the window on floor() (not round()) so it is not the library's formula.
    centre = np.floor((reference[:, None, :] - branches) / period)
    k = np.arange(-4, 5)
    cand = branches[..., None] + (centre[..., None] + k) * period  # (N, 2, 3, 9)
    d = np.abs(cand - reference[:, None, :, None])
    total = d[:, :, 0, :, None, None] + d[:, :, 1, None, :, None] + d[:, :, 2, None, None, :]
    flat = total.reshape(n, -1)
    best = np.argmin(flat, axis=1)
    discrete = flat[np.arange(n), best]
    br, i, j, m = np.unravel_index(best, total.shape[1:])
    rows = np.arange(n)
    candidate = np.stack(
        [cand[rows, br, 0, i], cand[rows, br, 1, j], cand[rows, br, 2, m]], axis=-1
    )

    ld, upper = lock_distance(angles[:, 1], seq, period)
    sign = np.where(upper, LOCK_SIGNS[(seq, True)], LOCK_SIGNS[(seq, False)])
    middle = d[:, :, 1, :].reshape(n, -1).min(axis=1)
    invariant = (angles[:, 0] + sign * angles[:, 2]) - (reference[:, 0] + sign * reference[:, 2])
    continuum = middle + np.abs(wrap(invariant, period))
    return discrete, candidate, continuum, ld


# --------------------------------------------------------------------------- strategies

#: Reference categories for :func:`batches` (also drawn as the focus of a batch).
REFERENCE_KINDS = ("near_first", "near_second", "far", "equal", "at_lock", "uniform")


def make_batch(seq: str, seed: int, focus: str, n: int = 2000, degrees: bool = False):
    """A vectorised batch of (angles, reference) rows; half of the rows are of kind ``focus``.

    Angles: arbitrary triplets in [-2 pi, 2 pi]^3, a third of them with the middle angle at a
    lock value plus a whole turn and one of the offsets 0, +-1e-15, +-1e-12, +-1e-9, +-1e-6 rad.
    References: near either branch (shifted by whole turns, noise 1e-6 .. 1), far (up to
    +-20 pi), equal to a shifted input, locked, or uniform.
    """
    rng = np.random.default_rng(seed)
    period = 360.0 if degrees else TWO_PI
    to_unit = (lambda x: np.rad2deg(x)) if degrees else (lambda x: x)
    angles = rng.uniform(-period, period, size=(n, 3))
    locked_rows = rng.random(n) < 1.0 / 3.0
    lock_choice = np.array(lock_values(seq, period))[rng.integers(0, 2, n)]
    offsets = np.array([0.0] + [s * d for d in LOCK_DISTANCES[1:] for s in (1.0, -1.0)])
    offset = to_unit(offsets[rng.integers(0, len(offsets), n)])
    turns = rng.integers(-1, 2, n) * period
    angles[:, 1] = np.where(locked_rows, lock_choice + turns + offset, angles[:, 1])

    kinds = np.where(
        rng.random(n) < 0.5,
        REFERENCE_KINDS.index(focus),
        rng.integers(0, len(REFERENCE_KINDS), n),
    )
    noise = to_unit(10.0 ** rng.uniform(-6, 0, (n, 1)) * rng.normal(size=(n, 3)))
    shifts = rng.integers(-3, 4, (n, 3)) * period
    near_first = angles + shifts + noise
    near_second = second_branch(angles, seq, period) + shifts + noise
    far = rng.uniform(-10 * period, 10 * period, (n, 3))
    equal = angles + shifts
    at_lock = rng.uniform(-period, period, (n, 3))
    at_lock[:, 1] = lock_choice + turns
    uniform = rng.uniform(-period, period, (n, 3))
    options = np.stack([near_first, near_second, far, equal, at_lock, uniform])
    reference = options[kinds, np.arange(n)]
    return angles, reference


def batches(seq: str, n: int = 2000, degrees: bool = False):
    """Hypothesis strategy of ``(angles, reference)`` batches from :func:`make_batch`."""
    return st.builds(
        make_batch,
        st.just(seq),
        st.integers(0, 2**63 - 1),
        st.sampled_from(REFERENCE_KINDS),
        st.just(n),
        st.just(degrees),
    )


def angle_floats(bound: float = TWO_PI):
    return st.floats(-bound, bound, allow_nan=False, allow_infinity=False)


def middles(seq: str):
    """Middle angles: anything, or a lock value plus a small signed offset (radians)."""
    near_lock = st.builds(
        lambda lock, turn, off, sign: lock + turn * TWO_PI + sign * off,
        st.sampled_from(lock_values(seq)),
        st.integers(-1, 1),
        st.sampled_from(LOCK_DISTANCES),
        st.sampled_from([1.0, -1.0]),
    )
    return st.one_of(angle_floats(), near_lock, st.sampled_from(lock_values(seq)))


@st.composite
def triplet_and_reference(draw, seq: str):
    """One (angles, reference) pair of radian triplets, shrinkable by hypothesis."""
    angles = np.array([draw(angle_floats()), draw(middles(seq)), draw(angle_floats())])
    kind = draw(st.sampled_from(["near_first", "near_second", "far", "equal", "lock"]))
    shift = np.array([draw(st.integers(-3, 3)) for _ in range(3)]) * TWO_PI
    noise = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(3)])
    if kind == "near_first":
        reference = angles + shift + noise
    elif kind == "near_second":
        reference = second_branch(angles, seq) + shift + noise
    elif kind == "equal":
        reference = angles + shift
    elif kind == "lock":
        reference = np.array(
            [draw(angle_floats()), draw(st.sampled_from(lock_values(seq))), draw(angle_floats())]
        )
    else:
        reference = np.array([draw(angle_floats(20 * np.pi)) for _ in range(3)])
    return angles, reference


@st.composite
def unit_quats(draw):
    """Quaternions of any sign and a norm in [1e-3, 1e3], including axis-aligned ones."""
    special = draw(st.booleans())
    if special:
        q = np.zeros(4)
        q[draw(st.integers(0, 3))] = draw(st.sampled_from([1.0, -1.0]))
        if draw(st.booleans()):
            q[draw(st.integers(0, 3))] += draw(st.sampled_from([1.0, -1.0]))
        if not q.any():
            q[3] = 1.0
    else:
        q = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(4)])
        if np.linalg.norm(q) < 1e-3:
            q[3] = 1.0
    return q * draw(st.sampled_from([1.0, 1e-3, 1e3]))


def forearm() -> np.ndarray:
    """A take (frames, 3) of ZYX degrees that stays farthest from lock in ZYX (9 deg), yet wobbles.

    First a fast spin about the parent's x axis, 28 degrees a frame with the Y angle at 81
    (XYZ triplets ``(28 k, 81, 0)``): ZYX reads it on all three angles, 9 degrees from lock,
    and component-wise interpolation strays 7 degrees from it; ZXY reads it on its middle
    angle alone (``Rx(s) @ Ry(81)`` is ZXY ``(0, s, 81)``). Then a slow tour (under 2
    degrees a frame, linear in ZYX) through poses 3 degrees from lock in every other order:
    ZYX ``(90, 0, 93)`` (XYZ, YZX, ZXY), ``(87, 0, 0)`` (XZY, YZX), ``(0, 0, -87)`` (YXZ, ZXY).
    """
    spin = np.stack([np.arange(7) * 28.0, np.full(7, 81.0), np.zeros(7)], -1)
    m = matrix_from_euler(spin, "XYZ", degrees=True)
    # ZYX: m = Rz(a) @ Ry(b) @ Rx(c); the canonical readings are continuous here.
    spin = np.degrees(np.stack([np.arctan2(m[:, 1, 0], m[:, 0, 0]), -np.arcsin(m[:, 2, 0]),
                                np.arctan2(m[:, 2, 1], m[:, 2, 2])], -1))
    keys = np.vstack([spin[-1], [90, 0, 93], [87, 0, 0], [0, 0, -87]])
    legs = zip(keys[:-1], keys[1:], strict=True)
    return np.vstack([spin] + [np.linspace(a, b, 60)[1:] for a, b in legs])


@st.composite
def limits(draw, degrees: bool):
    """Per angle None or ``[low, high]`` of width 30 .. 400 degrees around -200 .. 200 (the
    filter's and unroll's ``bounds``; radians unless ``degrees``)."""
    out = []
    for _ in range(3):
        if draw(st.booleans()):
            out.append(None)
            continue
        centre, width = draw(st.floats(-200, 200)), draw(st.floats(30, 400))
        side = [centre - width / 2, centre + width / 2]
        out.append(side if degrees else list(np.deg2rad(side)))
    return out
