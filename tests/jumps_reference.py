"""The real-jump classifier as it was written first: a loop over frames, one quaternion call
per watched frame. Frozen here as the reference that :func:`eulerfilter._jumps.classify_jumps`
(vectorised over each watch) must match decision for decision and bit for bit.

Its kernels (Euler to quaternion, the Hamilton product, the rotation angle) are frozen copies
too, so an optimisation of the library's kernels cannot move the reference along with it.
"""

from __future__ import annotations

import numpy as np

from eulerfilter._seq import Sequence

MAX_GLITCH = 10
HEADING_STEPS = 3
TYPICAL_WINDOW = 10


def quat_multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p * q`` of scalar-last quaternions."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )


def axis_quat(angle: np.ndarray, axis: int) -> np.ndarray:
    """Quaternions of rotations by ``angle`` about a coordinate axis."""
    half = 0.5 * angle
    quat = np.zeros(angle.shape + (4,))
    quat[..., axis] = np.sin(half)
    quat[..., 3] = np.cos(half)
    return quat


def euler_to_quat(angles: np.ndarray, seq) -> np.ndarray:
    """Unit quaternions of radian angles of the parsed sequence ``seq``."""
    angles = angles[..., ::-1] if seq.extrinsic else angles
    a, b, c = np.moveaxis(angles, -1, 0)
    i, j, k = seq.axes
    return quat_multiply(quat_multiply(axis_quat(a, i), axis_quat(b, j)), axis_quat(c, k))


def rotation_angle(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle of the rotation taking unit quaternion ``p`` to ``q``."""
    sign = np.where(np.einsum("...i,...i->...", p, q) < 0, -1.0, 1.0)[..., None]
    q = q * sign
    return 4.0 * np.arctan2(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))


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
    """Jumps and returns of one curve (T, 3), frame by frame (see the library's docstring)."""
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
            if t - first < first and (
                    missed(first - 1, step, gap, t) <= bound) and (
                    t + 1 == count or (
                    missed(t, step, 1, t + 1) <= bound
                    and abs(moved[t + 1] - pace) <= threshold + typical[first])):
                # The glitch ends with the last real jump up to t (every boundary of a
                # glitch is a real jump): back there, undoing that frame's jump; with none
                # after the watch's own, the take came back without a jump: no glitch.
                back = t
                while back > first and not candidates[back] > 0:
                    back -= 1
                if back == first:
                    watch = None
                    t += 1
                    continue
                t = back
                jumps[t] = 0.0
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
            elif watch is None and carried is not None and carried_on:
                watch = (t, carried[1])  # right after a return: the heading carried over
            if not no_heading:  # a frame that only lacks a heading is motion to head on by
                clean_since = t + 1
        t += 1
    return jumps, returns
