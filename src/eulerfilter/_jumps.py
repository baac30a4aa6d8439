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
    return 4.0 * np.arctan2(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))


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


def quat_power(quat: np.ndarray, power: float) -> np.ndarray:
    """Return ``quat`` (x, y, z, w) turned ``power`` times as far about its own axis."""
    quat = np.where(quat[..., 3:] < 0, -quat, quat)  # the short way
    sine = np.linalg.norm(quat[..., :3], axis=-1)
    half = np.arctan2(sine, quat[..., 3])
    out = np.empty_like(quat)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sine > 0, np.sin(power * half) / sine, power)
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
    """
    count = deviation.shape[0]
    padded = np.concatenate([np.full(TYPICAL_WINDOW, np.nan),
                             np.where(deviation > threshold, np.nan, deviation)])
    windows = np.lib.stride_tricks.sliding_window_view(padded[:-1], TYPICAL_WINDOW)
    out = np.zeros(count)
    usable = ~np.isnan(windows).all(axis=1)
    if usable.any():
        out[usable] = np.nanmedian(windows[usable], axis=1)
    return out


def classify_jumps(
    angles: np.ndarray, candidates: np.ndarray, seq: Sequence, degrees: bool, threshold: float
) -> tuple[np.ndarray, dict[int, tuple[int, np.ndarray]]]:
    """Tell the real jumps of one curve (T, 3) apart, frame by frame: motion, jumps, returns.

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
      pace (the one look ahead), is a **return**, if the glitch is shorter than the motion
      before it: the frames from the jump to it were a glitch, and it connects to the clean
      frames before the glitch as if the glitch were absent. The watch closes.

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
    quats = euler_to_quat(angles * scale, seq)
    # steps[t]: the step into frame t - 1, in the world frame and in the body frame (a spin
    # about a moving axis keeps one of them); identity for t < 2.
    steps = np.zeros((count, 2, 4))
    steps[..., 3] = 1.0
    steps[2:, 0] = quat_multiply(quats[1:-1], inverse(quats[:-2]))
    steps[2:, 1] = quat_multiply(inverse(quats[:-2]), quats[1:-1])
    deviation = np.zeros(count)
    deviation[1:] = np.minimum(
        rotation_angle(quat_multiply(steps[1:, 0], quats[:-1]), quats[1:]),
        rotation_angle(quat_multiply(quats[:-1], steps[1:, 1]), quats[1:])) / scale
    if count > 2:
        # Frame 1 has no step before it to give a heading: it deviates as frame 2 does from
        # the heading frame 1 sets (a spin from frame 0 is motion; a pose spliced at frame 0
        # sets a heading that frame 2 does not follow).
        deviation[1] = deviation[2]
    typical = typical_deviations(deviation, threshold)
    moved = np.zeros(count)
    moved[1:] = rotation_angle(quats[:-1], quats[1:]) / scale
    speed = typical_deviations(moved, np.inf)  # the median step of the frames before
    identity = np.zeros((2, 4))
    identity[:, 3] = 1.0

    def missed(start: int, step: np.ndarray, frames_on: int, frame: int) -> float:
        """How far ``frame`` is from frame ``start`` turned on ``frames_on`` times by ``step``.

        Slow motion (steps under ``threshold``) may also have stood still: a random walk's
        last step says little about the next ones.
        """
        world = quat_multiply(quat_power(step[0], frames_on), quats[start])
        body = quat_multiply(quats[start], quat_power(step[1], frames_on))
        miss = min(rotation_angle(world, quats[frame]), rotation_angle(body, quats[frame]))
        if speed[start] < threshold:
            miss = min(miss, rotation_angle(quats[start], quats[frame]))
        return float(miss) / scale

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

    watch = None  # (first frame of the jump, the step before it) while watching
    clean_since = 0  # first frame whose step into it is clean motion
    carried = None  # (the frame after a return, the heading carried over the glitch)
    t = 1
    while t < count:
        if watch is not None:
            first, step = watch
            gap = t - first + 1
            pace = rotation_angle(step[0], identity[0]) / scale  # the motion's speed before
            # (At most twice the threshold: a rough motion does not make anything a return.)
            bound = threshold + min(gap * typical[first], threshold)
            # On the heading, and the frame after one such step on, at the motion's own pace
            # (a glitch pose that a fast spin passes by chance is not followed by the motion);
            # the motion's own step drifts by the typical deviation a frame.
            # (Near the start, a glitch no shorter than the motion before it is the motion:
            # what came before was a spliced pose.)
            if t - first < first and missed(first - 1, step, gap, t) <= bound and (
                    t + 1 == count or (
                    missed(t, step, 1, t + 1) <= bound
                    and abs(moved[t + 1] - pace) <= threshold + typical[first])):
                returns[t] = (first, step[0])
                watch = None
                clean_since = t + 1
                carried = (t + 1, step)
                # The steps into t and t + 1 may come from the glitch: the two frames after it
                # head on as the motion before it did.
                for later in range(t + 1, min(t + 3, count)):
                    deviation[later] = min(missed(later - 1, step, 1, later),
                                           missed(first - 1, step, later - first + 1, later))
                t += 1
                continue
            if gap > MAX_GLITCH:
                watch = None
        # The heading into t comes from a jump frame (and is none) right after a jump; after
        # a return the heading carried over the glitch stands in for the next two frames.
        carried_on = carried is not None and carried[0] <= t <= carried[0] + 1
        no_heading = t >= 2 and t - 2 < clean_since and not carried_on
        if candidates[t] > 0 and (no_heading or deviation[t] > typical[t] + threshold):
            jumps[t] = candidates[t]
            # Near the start the frames before may be a spliced pose, whose heading is none:
            # there only motion with no jump before (and not one pose held) gives one.
            headed = t > MAX_GLITCH or (not jumps[:t].any() and moved[1:t].max(initial=0) > 0)
            if watch is None and headed and t - 2 >= clean_since:
                # The step before, if it is no faster than the motion before it (else it was
                # itself a glitch too small to be told, and gives no heading).
                fair = moved[t - 1] <= max(threshold, 2 * speed[t - 1])
                watch = (t, mean_step(t - 1, clean_since) if fair else identity)
            elif watch is None and carried is not None and carried[0] == t:
                watch = (t, carried[1])  # right after a return: the heading carried over
            if not no_heading:  # a frame that only lacks a heading is motion to head on by
                clean_since = t + 1
        t += 1
    return jumps, returns
