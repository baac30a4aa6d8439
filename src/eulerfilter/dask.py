"""One long take across a Dask cluster: :func:`unroll` of a chunked array.

``pip install 'eulerfilter[dask]'``. The take is cut into chunks along time, each cut at a
frame away from gimbal lock, and the frames a locked run would look at across it too. Every
chunk is unrolled on its own, in parallel. A chunk's first frame then has to become the
triplet closest to the previous chunk's last output, as in one pass over the whole take; off
lock, the rest of the chunk follows by the same symmetry (the branch map and whole turns per
angle), because the closest-step rule commutes with it. Only the first and last frames
travel between the tasks.

Two kinds of chunk do not commute with the symmetry, so they are unrolled again, in order,
from the previous chunk's last output: a chunk with a frame at lock (a locked run keeps its
own reading where that is continuous) and a chunk with an exact tie (a step of half a turn
or two branches at equal distance, decided toward the given reading). The result equals
:func:`eulerfilter.unroll` of the whole take in memory, to rounding.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._equivalents import lock_distances, other_branch
from ._seq import parse_seq
from .closest import closest_euler
from .unroll import unroll as _unroll_in_memory

if TYPE_CHECKING:
    import dask.array as da
    import numpy.typing as npt

__all__ = ["unroll"]

#: Frames on each side of a chunk boundary searched for a cut away from lock.
CUT_WINDOW = 64
#: A cut needs every curve's middle angle this far (radians) from lock; where no frame of
#: the window is, the two chunks are joined.
CUT_CLEARANCE = 1e-3
#: Frames before and after a cut that must be off lock too.
_REACH_BEFORE, _REACH_AFTER = 3, 2
#: Steps this close (radians) to a tie (half a turn, or two branches equally near) make a
#: chunk one to unroll again in order.
_TIE_BAND = 1e-9


def unroll(angles: da.Array | npt.ArrayLike, seq: str, *, axis: int = 0,
           reference: npt.ArrayLike | None = None, degrees: bool = False,
           lock_tol: float = 1e-9) -> da.Array:
    """Unroll a Dask array of Euler curves chunk by chunk; equal to the in-memory unroll.

    Parameters
    ----------
    angles : dask.array.Array or array_like, shape (..., 3)
        Angles in sequence order, time along ``axis``; chunked along time (the chunks are
        moved to cuts away from gimbal lock). Every position along the other leading axes
        is its own curve.
    seq : str
        The rotation sequence, e.g. ``"xyz"`` (lowercase: extrinsic) or ``"ZXY"``
        (uppercase: intrinsic); see Conventions.
    axis : int, optional
        The time axis; any axis but the last.
    reference : array_like, optional
        Triplets for frame 0 to stay close to, as for :func:`eulerfilter.unroll`.
    degrees : bool, optional
        Angles in degrees; otherwise radians.
    lock_tol : float, optional
        Radians from gimbal lock within which a middle angle counts as locked.

    Returns
    -------
    dask.array.Array
        Same shape, float64, lazy: ``.compute()`` runs it (on a ``distributed`` client
        where one is active). Equal to ``eulerfilter.unroll`` of the whole array to
        rounding (about 1e-12 rad at angles of a few turns).

    Raises
    ------
    ValueError
        For a bad ``seq``, shape or ``axis``, or angles that are not finite (checked per
        chunk, as they are computed).

    Notes
    -----
    The real-jump rule (``jump_threshold``) and limits (``bounds``) look at the whole take
    (a glitch and its return, the best path inside the limits) and are not offered here.

    Examples
    --------
    >>> import dask.array as da
    >>> import numpy as np
    >>> import eulerfilter
    >>> import eulerfilter.dask
    >>> spin = np.column_stack([np.linspace(0, 20, 1000), np.full(1000, 0.3), np.zeros(1000)])
    >>> wrapped = (spin + np.pi) % (2 * np.pi) - np.pi  # as a converter writes it
    >>> lazy = eulerfilter.dask.unroll(da.from_array(wrapped, chunks=(250, 3)), "xyz")
    >>> bool(np.allclose(lazy.compute(), eulerfilter.unroll(wrapped, "xyz"), atol=1e-12))
    True
    """
    import dask
    import dask.array as da

    sequence = parse_seq(seq)
    array = angles if isinstance(angles, da.Array) else da.asarray(angles)
    if array.ndim < 2 or array.shape[-1] != 3:
        raise ValueError(f"angles: expected shape (..., 3) with a time axis, got {array.shape}")
    if not isinstance(axis, (int, np.integer)) or not -array.ndim <= axis < array.ndim:
        raise ValueError(f"axis: expected an axis of an array of {array.ndim} axes, got {axis!r}")
    axis = int(axis) % array.ndim
    if axis == array.ndim - 1:
        raise ValueError("axis: the last axis holds the three angles, not time")
    array = da.moveaxis(array.astype(float), axis, 0)
    array = array.rechunk({i: -1 for i in range(1, array.ndim)})  # chunks along time only
    period = 360.0 if degrees else 2.0 * np.pi
    array = array.rechunk({0: _cuts(array, sequence.proper, period)})

    blocks = list(array.to_delayed().reshape(len(array.chunks[0]), -1)[:, 0])
    settings = dict(seq=seq, degrees=degrees, lock_tol=lock_tol)
    starts = np.concatenate([[0], np.cumsum(array.chunks[0])[:-1]]).tolist()
    alone = [dask.delayed(_unroll_alone)(block, settings, reference if k == 0 else None, start)
             for k, (block, start) in enumerate(zip(blocks, starts, strict=True))]
    pieces = [alone[0]]
    last = dask.delayed(_last)(alone[0])
    for block, own in zip(blocks[1:], alone[1:], strict=True):
        piece = dask.delayed(_stitch)(own, block, last, settings)
        pieces.append(piece)
        last = dask.delayed(_last)(piece)
    parts = [da.from_delayed(piece, shape=(size,) + array.shape[1:], dtype=float)
             for piece, size in zip(pieces, array.chunks[0], strict=True)]
    return da.moveaxis(da.concatenate(parts, axis=0), 0, axis)


def _lock_distance(middle: np.ndarray, proper: bool, period: float) -> np.ndarray:
    """Distance of each middle angle from the nearer gimbal lock, modulo a turn."""
    return np.minimum(*lock_distances(middle, proper, period))


def _cuts(array, proper: bool, period: float) -> tuple[int, ...]:
    """Chunk sizes along time whose boundaries sit at frames away from lock."""
    import dask

    sizes = array.chunks[0]
    total = array.shape[0]
    bounds = np.cumsum(sizes)[:-1]
    if bounds.size == 0:
        return (total,)
    windows = [(max(int(b) - CUT_WINDOW, 1), min(int(b) + CUT_WINDOW, total - 1)) for b in bounds]
    middles = dask.compute(*[array[lo:hi, ..., 1] for lo, hi in windows])
    clearance = CUT_CLEARANCE * period / (2.0 * np.pi)
    cuts: list[int] = []
    for (lo, _), middle in zip(windows, middles, strict=True):
        distance = np.nan_to_num(_lock_distance(np.asarray(middle), proper, period), nan=-1.0)
        # A locked run looks at two frames on either side of it (the exit and the frame after
        # it, the neighbour and the step beyond it): the frames from three before a cut to
        # two after it are off lock, so that no run sees across a cut.
        per_frame = distance.reshape(distance.shape[0], -1).min(axis=1)
        worst = np.full_like(per_frame, -1.0)
        for at in range(_REACH_BEFORE, len(per_frame) - _REACH_AFTER):
            worst[at] = per_frame[at - _REACH_BEFORE : at + _REACH_AFTER + 1].min()
        best = int(np.argmax(worst))
        if worst[best] >= clearance and (not cuts or lo + best > cuts[-1]):
            cuts.append(lo + best)
    edges = [0, *cuts, total]
    return tuple(int(b - a) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a)


def _unroll_alone(block: np.ndarray, settings: dict, reference, start: int) -> np.ndarray:
    try:
        return _unroll_in_memory(block, axis=0, reference=reference, **settings)
    except ValueError as error:  # its index counts from the chunk's first frame
        raise ValueError(f"{error} (in the chunk that starts at frame {start}, time first)"
                         ) from None


def _last(piece: np.ndarray) -> np.ndarray:
    return piece[-1]


def _stitch(own: np.ndarray, block: np.ndarray, before: np.ndarray, settings: dict):
    """Return the chunk as the pass over the whole take gives it, after the output ``before``."""
    seq, degrees = settings["seq"], settings["degrees"]
    period = 360.0 if degrees else 2.0 * np.pi
    sequence = parse_seq(seq)
    if _needs_order(own, sequence.proper, period, settings["lock_tol"]):
        return _unroll_in_memory(block, axis=0, reference=before, **settings)
    # Frame 0 of the chunk alone is its input; the whole-take pass makes it the closest
    # triplet to the frame before. That is the input read on some branch with whole turns,
    # and the same symmetry carries the rest of the chunk.
    start = closest_euler(block[0], seq, reference=before, degrees=degrees,
                          lock_tol=settings["lock_tol"])
    # Per curve (the leading axes after time): which branch, and which whole turns.
    first_other = other_branch(own[0], sequence, 0.5 * period)
    same_turns = np.round((start - own[0]) / period)
    same_gap = np.abs(own[0] + period * same_turns - start).max(axis=-1, keepdims=True)
    other_turns = np.round((start - first_other) / period)
    other_gap = np.abs(first_other + period * other_turns - start).max(axis=-1, keepdims=True)
    keep = same_gap <= other_gap
    if keep.all():
        return own + period * same_turns
    other = other_branch(own, sequence, 0.5 * period) + period * other_turns
    if not keep.any():
        return other
    return np.where(keep, own + period * same_turns, other)


def _needs_order(own: np.ndarray, proper: bool, period: float, lock_tol: float) -> bool:
    """Whether a chunk has a frame at lock or an exact tie (see the module docstring)."""
    scale = period / (2.0 * np.pi)
    guard = max(lock_tol, 1e-6) * scale  # wider than the locked-run test, to be safe
    if (_lock_distance(own[..., 1], proper, period) <= guard).any():
        return True
    if own.shape[0] < 2:
        return False
    half = 0.5 * period
    band = _TIE_BAND * scale * (1.0 + np.abs(own).max() / period)
    # The chunk is unrolled: every step is the short way already (each angle within half a
    # turn), so the two lengths need no wrapping but the middle angle's on the other branch.
    step = np.abs(own[1:] - own[:-1])
    half_turn = (np.abs(step - half) <= band).any()
    own_length = step.sum(axis=-1)
    middle = own[1:, ..., 1] + own[:-1, ..., 1]
    middle = -middle if proper else half - middle
    middle = np.abs(np.remainder(middle + half, period) - half)
    other_length = (half - step[..., 0]) + (half - step[..., 2]) + middle
    return bool(half_turn or (np.abs(own_length - other_length) <= band).any())
