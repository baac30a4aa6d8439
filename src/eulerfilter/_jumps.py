"""Real jumps: frames where the rotation itself moves far, as opposed to its Euler triplet.

One definition serves both ``unroll(jump_threshold=...)`` and the BVH reports, so what
``eulerfilter check`` calls a real jump is exactly where the filter treats one.
"""

from __future__ import annotations

import numpy as np

from ._convert import euler_to_quat, quat_multiply
from ._equivalents import period_of
from ._seq import Sequence


def rotation_angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the angle (radians) of the rotation taking unit quaternion ``p`` to ``q``.

    ``4 * atan2(|q - p|, |q + p|)`` after putting ``q`` on ``p``'s hemisphere (the two norms
    are ``2 sin(angle / 4)`` and ``2 cos(angle / 4)``): accurate for small angles too, where
    ``arccos`` of a dot product loses half the digits.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import rotation_angle
    >>> half = np.deg2rad(60.0) / 2
    >>> p, q = np.array([0, 0, 0, 1.0]), np.array([np.sin(half), 0, 0, -np.cos(half)])
    >>> round(float(np.rad2deg(rotation_angle(p, q))), 9)
    60.0
    """
    sign = np.where(np.einsum("...i,...i->...", p, q) < 0, -1.0, 1.0)[..., None]
    q = q * sign
    # The two norms as np.linalg.norm takes them (the same bits), without its per-call cost.
    apart, together = q - p, q + p
    return 4.0 * np.arctan2(np.sqrt(np.add.reduce(apart * apart, axis=-1)),
                            np.sqrt(np.add.reduce(together * together, axis=-1)))


def real_jump_angles(
    angles: np.ndarray, seq: Sequence, degrees: bool, threshold: float
) -> np.ndarray:
    """Rotation change of each frame from the one before, where it exceeds ``threshold``.

    Parameters
    ----------
    angles : ndarray, shape (T, N, 3)
        N curves along axis 0, in the unit given by ``degrees``.
    seq : Sequence
        Their rotation sequence.
    degrees : bool
        Unit of ``angles``, ``threshold`` and the result.
    threshold : float
        Smallest rotation change (exclusive) that counts as a real jump.

    Returns
    -------
    ndarray, shape (T, N)
        The rotation angle of every real jump, 0 elsewhere (and at frame 0).

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import real_jump_angles
    >>> from eulerfilter._seq import parse_seq
    >>> curve = np.array([[[0.0, 0.0, 0.0]], [[5.0, 0.0, 0.0]], [[5.0, 0.0, 50.0]]])
    >>> real_jump_angles(curve, parse_seq("xyz"), True, 30.0).round(6)
    array([[ 0.],
           [ 0.],
           [50.]])
    """
    period = period_of(degrees)
    steps = angles[1:] - angles[:-1]
    steps -= period * np.rint(steps / period)
    jumps = np.zeros(angles.shape[:-1])
    # A rotation moves at most the sum of its angle changes (each factor of R = R1 R2 R3 by
    # its own), so quaternions are only built for the few steps that could be real jumps.
    frame, series = np.nonzero(np.abs(steps).sum(axis=-1) > threshold)
    if len(frame):
        scale = np.pi / 180.0 if degrees else 1.0
        before = euler_to_quat(angles[frame, series] * scale, seq)
        after = euler_to_quat(angles[frame + 1, series] * scale, seq)
        angle = rotation_angle(before, after) / scale
        jumps[frame + 1, series] = np.where(angle > threshold, angle, 0.0)
    return jumps


#: A glitch is at most this many frames long: a run that leaves the motion and comes back.
MAX_GLITCH = 10
#: Steps before a jump whose mean is the heading a glitch is measured against.
HEADING_STEPS = 3
#: Frames before a frame whose median deviation is the typical deviation of the motion there.
TYPICAL_WINDOW = 10
#: Frames on either side of a candidate that its decisions read (at most 12 before it: the
#: typical windows; 12 after: its watch, the look-ahead and the two frames after a return).
REACH = TYPICAL_WINDOW + MAX_GLITCH + HEADING_STEPS


def quat_power(quat: np.ndarray, power) -> np.ndarray:
    """Return ``quat`` (x, y, z, w) turned ``power`` times as far about its own axis.

    ``power`` is a number or an array that broadcasts against ``quat``'s leading axes (one
    quaternion turned by several powers at once, row by row the same bits as one at a time).
    """
    quat = np.where(quat[..., 3:] < 0, -quat, quat)  # the short way
    vector = quat[..., :3]
    sine = np.sqrt(np.add.reduce(vector * vector, axis=-1))  # np.linalg.norm's bits
    half = np.arctan2(sine, quat[..., 3])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sine > 0, np.sin(power * half) / sine, power)
    out = np.empty(np.broadcast_shapes(quat.shape, scale.shape + (4,)))
    out[..., :3] = quat[..., :3] * scale[..., None]
    out[..., 3] = np.cos(power * half)
    return out


def inverse(quat: np.ndarray) -> np.ndarray:
    """Return the inverse of unit quaternions (x, y, z, w)."""
    return quat * np.array([-1.0, -1.0, -1.0, 1.0])


def typical_deviations(deviation: np.ndarray, threshold: float) -> np.ndarray:
    """Per frame, the median deviation of the ``TYPICAL_WINDOW`` frames before it.

    Frames that deviate by more than ``threshold`` (jumps, glitches) are left out, so a
    glitch does not make the motion after it look rougher than it is; 0 where none is left.
    The median of ``n`` values is the mean of the sorted values ``(n - 1) // 2`` and
    ``n // 2`` (``(v + v) / 2 == v`` for odd ``n``): what ``np.nanmedian`` gives, bit for
    bit, for a fraction of its time on many short windows.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import typical_deviations
    >>> typical_deviations(np.array([0.0, 1.0, 3.0, 50.0, 2.0]), 30.0)
    array([0. , 0. , 0.5, 1. , 1. ])
    """
    count = deviation.shape[0]
    padded = np.concatenate([np.full(TYPICAL_WINDOW, np.nan),
                             np.where(deviation > threshold, np.nan, deviation)])
    windows = np.lib.stride_tricks.sliding_window_view(padded[:-1], TYPICAL_WINDOW)
    ordered = np.sort(windows, axis=1)  # NaN sorts last
    valid = TYPICAL_WINDOW - np.isnan(windows).sum(axis=1)
    rows = np.arange(count)
    low = ordered[rows, np.maximum(valid - 1, 0) // 2]
    high = ordered[rows, valid // 2]
    return np.where(valid > 0, (low + high) / 2, 0.0)


def classify_jumps(
    angles: np.ndarray, candidates: np.ndarray, seq: Sequence, degrees: bool, threshold: float
) -> tuple[np.ndarray, dict[int, tuple[int, np.ndarray]]]:
    """Tell the real jumps of one curve (T, 3) apart: motion, jumps, returns.

    The rules below are stated frame by frame; the work is not: only candidates and returns
    are visited, and each watch asks all of its frames in one vectorised call (the decisions
    are those of a loop over frames, bit for bit: ``tests/jumps_reference.py``).

    ``candidates`` (T,) holds each frame's rotation change from the frame before where it
    exceeds ``threshold`` (0 elsewhere), as :func:`real_jump_angles` gives. A frame's
    *deviation* is the rotation from where the motion was heading (the frame before turned on
    by the step into it) to the frame itself; the *typical* deviation is the median over the
    ``TYPICAL_WINDOW`` frames before (those within ``threshold``). Every decision uses only
    the frames up to the one decided, and a return (and frame 1) also the frame after it:

    - a candidate whose deviation is no more than ``threshold`` above the typical one is
      **fast motion** (a spin at 150 degrees a frame keeps its heading): nothing special;
    - any other candidate is a **jump**, and so is every candidate whose heading would come
      from a jump frame (the two frames after a jump): the frame keeps its own branch
      (``unroll``'s ``jump_step``; a jump within ``MAX_GLITCH`` frames of the start ends a
      pose spliced there and keeps its reading as given). Frame 1 has no step before it: it
      takes frame 2's deviation from the heading that frame 1 sets (a spin from frame 0 is
      motion, a pose spliced at frame 0 is a jump). The first jump after clean motion (two
      clean frames before it, to give a heading; within the first ``MAX_GLITCH`` frames,
      only after motion with no jump before) opens a watch of ``MAX_GLITCH`` frames;
    - a frame in the watch that lies within ``threshold`` (plus the typical deviation for
      each frame of the gap, up to another ``threshold``) of where the motion before the
      jump was heading, and whose next frame lies as near one such step on, at the motion's
      pace (the one look ahead), ends a glitch, if the glitch is shorter than the motion
      before it. The **return** is the last real jump (candidate) after the watch's jump up
      to that frame: the frames from the jump to the return were a glitch, and the return
      connects to the clean frames before the glitch as if the glitch were absent (the
      frames from the return on move within ``threshold`` of each other: clean motion).
      With no real jump after the watch's own, the take came back without one, and there
      is no glitch. The watch closes.

    Returns
    -------
    jumps : ndarray, shape (T,)
        The jump angle at each jump, 0 elsewhere.
    returns : dict
        For each return frame ``u``: the first frame ``t`` of its glitch and the step
        (quaternion, x y z w) of the motion into frame ``t - 1``, its heading.

    Examples
    --------
    >>> import numpy as np
    >>> from eulerfilter._jumps import classify_jumps, real_jump_angles
    >>> from eulerfilter._seq import parse_seq
    >>> spin = np.stack([np.zeros(11), np.zeros(11), np.arange(11) * 50.0], -1)
    >>> spin[5] = 0.0                                   # a T-pose spliced into the spin
    >>> seq = parse_seq("xyz")
    >>> candidates = real_jump_angles(spin[:, None], seq, True, 30.0)[:, 0]
    >>> int((candidates > 0).sum())                     # every step is over 30 degrees
    10
    >>> jumps, returns = classify_jumps(spin, candidates, seq, True, 30.0)
    >>> np.flatnonzero(jumps).tolist(), {u: t for u, (t, _) in returns.items()}
    ([5], {6: 5})
    """
    count = angles.shape[0]
    jumps = np.zeros(count)
    returns: dict[int, tuple[int, np.ndarray]] = {}
    if not (candidates > 0).any():
        return jumps, returns
    scale = np.pi / 180.0 if degrees else 1.0
    # Only the frames near a candidate are worked out (the rest stay NaN, so a read of one
    # would change a decision, which the tests would see): each decision reads frames
    # within REACH of a candidate, its typical windows before it and its watch after it.
    marks = np.zeros(count + 1, dtype=np.intp)
    found = np.flatnonzero(candidates > 0)
    np.add.at(marks, np.maximum(found - REACH, 0), 1)
    np.add.at(marks, np.minimum(found + REACH + 1, count), -1)
    near = np.flatnonzero(np.cumsum(marks[:-1]) > 0)
    quats = np.full((count, 4), np.nan)
    quats[near] = euler_to_quat(angles[near] * scale, seq)
    # steps[t]: the step into frame t - 1, in the world frame and in the body frame (a spin
    # about a moving axis keeps one of them); identity for t < 2.
    steps = np.zeros((count, 2, 4))
    steps[..., 3] = 1.0
    later = near[near >= 2]
    steps[later, 0] = quat_multiply(quats[later - 1], inverse(quats[later - 2]))
    steps[later, 1] = quat_multiply(inverse(quats[later - 2]), quats[later - 1])
    later = near[near >= 1]
    deviation = np.full(count, np.nan)
    deviation[0] = 0.0
    deviation[later] = np.minimum(
        rotation_angle(quat_multiply(steps[later, 0], quats[later - 1]), quats[later]),
        rotation_angle(quat_multiply(quats[later - 1], steps[later, 1]), quats[later])) / scale
    if count > 2:
        # Frame 1 has no step before it to give a heading: it deviates as frame 2 does from
        # the heading frame 1 sets (a spin from frame 0 is motion; a pose spliced at frame 0
        # sets a heading that frame 2 does not follow).
        deviation[1] = deviation[2]
    typical = typical_deviations(deviation, threshold)
    moved = np.full(count, np.nan)
    moved[0] = 0.0
    moved[later] = rotation_angle(quats[later - 1], quats[later]) / scale
    speed = typical_deviations(moved, np.inf)  # the median step of the frames before
    identity = np.zeros((2, 4))
    identity[:, 3] = 1.0

    def missed(start, step: np.ndarray, frames_on, frame) -> np.ndarray:
        """How far ``frame`` is from frame ``start`` turned on ``frames_on`` times by ``step``.

        Slow motion (steps under ``threshold``) may also have stood still: a random walk's
        last step says little about the next ones. ``start``, ``frames_on`` and ``frame``
        are integers or equal-length arrays of them: one row per frame asked about.
        """
        world = quat_multiply(quat_power(step[0], frames_on), quats[start])
        body = quat_multiply(quats[start], quat_power(step[1], frames_on))
        miss = np.minimum(rotation_angle(world, quats[frame]), rotation_angle(body, quats[frame]))
        still = speed[start] < threshold
        if np.any(still):
            miss = np.where(still, np.minimum(miss, rotation_angle(quats[start], quats[frame])),
                            miss)
        return miss / scale

    def mean_step(last: int, clean: int) -> np.ndarray:
        """Return the mean step into frame ``last`` over up to ``HEADING_STEPS`` clean steps.

        In the world and the body frame: one step alone carries the motion's noise into a
        long gap.
        """
        span = max(1, min(HEADING_STEPS, last - max(clean, 0)))
        # The steps together must stay under half a turn to be taken the short way.
        while span > 1 and moved[last - span + 1 : last + 1].sum() * scale > 0.8 * np.pi:
            span -= 1
        world = quat_multiply(quats[last], inverse(quats[last - span]))
        body = quat_multiply(inverse(quats[last - span]), quats[last])
        return np.stack([quat_power(world, 1.0 / span), quat_power(body, 1.0 / span)])

    def return_of(first: int, step: np.ndarray) -> tuple[int | None, int]:
        """Return the return frame of the glitch that starts with the jump at ``first``, or None.

        Also the last frame the watch is open for (a later jump may open another watch):
        its ``MAX_GLITCH - 1``-th after ``first``, or the frame that comes back if sooner.

        The first frame of the watch (``MAX_GLITCH`` frames after the jump) that lies within
        ``threshold`` (plus the typical deviation for each frame of the gap, up to another
        ``threshold``) of where the motion before the jump was heading, and whose next frame
        lies as near one such step on, at the motion's own pace (a glitch pose that a fast
        spin passes by chance is not followed by the motion); near the start, only while the
        glitch is shorter than the motion before it (else what came before was a spliced
        pose). The return is the last real jump up to that frame (None if there is none
        after ``first``): every boundary of a glitch is a real jump. The decisions depend
        on the jump and its heading alone, so every frame of the watch is asked at once.
        """
        frames = np.arange(first + 1, min(first + MAX_GLITCH, count - 1, 2 * first - 1) + 1)
        if not frames.size:
            return None, first + MAX_GLITCH - 1
        gap = frames - first + 1
        pace = rotation_angle(step[0], identity[0]) / scale  # the motion's speed before
        # (At most twice the threshold: a rough motion does not make anything a return.)
        bound = threshold + np.minimum(gap * typical[first], threshold)
        # The frame after: one step on from the frame, as the motion would go (the last
        # frame of the take has none, and passes). Both asked in one call.
        after = np.minimum(frames + 1, count - 1)
        starts = np.concatenate([np.full(frames.size, first - 1), frames])
        misses = missed(starts, step, np.concatenate([gap, np.ones_like(gap)]),
                        np.concatenate([frames, after]))
        near = misses[: frames.size] <= bound
        ahead = misses[frames.size :] <= bound
        ahead &= np.abs(moved[after] - pace) <= threshold + typical[first]
        ahead |= frames + 1 == count
        found = np.flatnonzero(near & ahead)
        if not found.size:
            return None, first + MAX_GLITCH - 1
        # The glitch ends with the last real jump up to that frame: the frames from there on
        # move within the threshold, so they are clean motion, nearest each other. With no
        # real jump after the first, the take came back without one: no glitch, and the
        # watch closes there.
        end = int(frames[found[0]])
        back = first + 1 + np.flatnonzero(candidates[first + 1 : end + 1] > 0)
        return (int(back[-1]) if back.size else None), min(end, first + MAX_GLITCH - 1)

    watch = None  # (first frame of the jump, the step before it, its return, its last frame)
    clean_since = 0  # first frame whose step into it is clean motion
    carried = None  # (the frame after a return, the heading carried over the glitch)
    # Only candidates and returns decide anything: the frames between them are skipped.
    pending = np.flatnonzero(candidates[1:] > 0).tolist()
    pending = [frame + 1 for frame in pending]
    next_pending = 0
    t = 1
    while True:
        while next_pending < len(pending) and pending[next_pending] < t:
            next_pending += 1
        t = pending[next_pending] if next_pending < len(pending) else count
        if watch is not None and watch[2] is not None:
            t = min(t, watch[2])
        if t >= count:
            break
        if watch is not None:
            first, step, back, end = watch
            if t == back:
                returns[t] = (first, step[0])
                watch = None
                clean_since = t + 1
                carried = (t + 1, step)
                # The steps into t and t + 1 may come from the glitch: the two frames after it
                # head on as the motion before it did.
                later = np.arange(t + 1, min(t + 3, count))
                if later.size:
                    misses = missed(np.concatenate([later - 1, np.full(later.size, first - 1)]),
                                    step, np.concatenate([np.ones_like(later), later - first + 1]),
                                    np.concatenate([later, later]))
                    deviation[later] = np.minimum(misses[: later.size], misses[later.size :])
                t += 1
                continue
            if t > end:
                watch = None
        # The heading into t comes from a jump frame (and is none) right after a jump; after
        # a return the heading carried over the glitch stands in for the next two frames.
        carried_on = carried is not None and carried[0] <= t <= carried[0] + 1
        no_heading = t >= 2 and t - 2 < clean_since and not carried_on
        if no_heading or deviation[t] > typical[t] + threshold:
            jumps[t] = candidates[t]
            # Near the start the frames before may be a spliced pose, whose heading is none:
            # there only motion with no jump before (and not one pose held) gives one.
            headed = t > MAX_GLITCH or (not jumps[:t].any() and moved[1:t].max(initial=0) > 0)
            if watch is None and headed and t - 2 >= clean_since:
                # The step before, if it is no faster than the motion before it (else it was
                # itself a glitch too small to be told, and gives no heading).
                fair = moved[t - 1] <= max(threshold, 2 * speed[t - 1])
                step = mean_step(t - 1, clean_since) if fair else identity
                watch = (t, step, *return_of(t, step))
            elif watch is None and carried is not None and carried_on:
                step = carried[1]  # right after a return: the heading carried over
                watch = (t, step, *return_of(t, step))
            if not no_heading:  # a frame that only lacks a heading is motion to head on by
                clean_since = t + 1
        t += 1
    return jumps, returns
