"""The byte-preserving rendering of a repaired BVH motion: tokens and the fixed-point loop.

:mod:`eulerfilter.bvh.repair` decides the new values (through :mod:`eulerfilter.repair`);
this module writes them into the file's own bytes. Every other byte stays: a changed value is
written in its token's own style (:func:`eulerfilter.bvh.numbers.format_tokens`) with as many
decimals as keep its joint-frame's rotation within ``ROTATION_TOL_DEG``, and the output is
repaired again until it is its own repair (``fix`` is idempotent).
"""

from __future__ import annotations

import numpy as np

from ..repair import rotation_change
from .model import Motion
from .numbers import MAX_EXTRA_DECIMALS, format_tokens

#: Largest rotation change (degrees) a rewritten joint-frame may show against the input.
ROTATION_TOL_DEG = 1e-6


def with_values(motion: Motion, values: np.ndarray, data: bytes, spans: np.ndarray) -> Motion:
    """Return the motion with new frame values, bytes and frame spans (same hierarchy)."""
    return Motion(
        joints=motion.joints,
        values=values,
        frame_time=motion.frame_time,
        source=motion.source,
        data=data,
        data_start=motion.data_start,
        frame_spans=spans,
        frame_lines=motion.frame_lines,
        warnings=motion.warnings,
    )


def render(motion: Motion, layout, target: np.ndarray, repair_again):
    """Write the changed values as text; return values, changed mask, bytes and frame spans.

    Each changed value is written in its token's style, with more decimals where the
    joint-frame's rotation would otherwise move by more than ``ROTATION_TOL_DEG``, and where
    the rounded text would not be a fixed point of the repair: rounding moves a value, and
    near a lock or a tie the moved value may have another nearest triplet (a second repair
    would change it again). So the written output is repaired once more, and the values of
    every joint-frame that would change (with the frame before it) get one more decimal,
    until the output is its own repair. Where every value is exact already and the second
    repair still differs, it broke a tie (a step of exactly half a turn) the other way; its
    values are returned as ``proposal`` (None once settled) for the caller to render instead.

    ``layout`` places each joint's rotation in the frame table (``bvh.repair._Layout``);
    ``repair_again(motion, joints)`` returns the repair's values of a motion for those joint
    indices (the others as they are).
    """
    values = motion.values
    frames, columns = np.nonzero(target != values)
    if frames.size == 0:
        unchanged = np.zeros(values.shape, dtype=bool)
        return values.copy(), unchanged, motion.data, motion.frame_spans, None
    token_starts, token_ends = token_spans(motion, int(frames.min()), int(frames.max()))
    first = int(frames.min()) * motion.channel_count
    where = frames * motion.channel_count + columns - first
    starts, ends = token_starts[where].tolist(), token_ends[where].tolist()
    originals = [motion.data[s:e] for s, e in zip(starts, ends, strict=True)]
    wanted = target[frames, columns]
    owner = layout.owner[columns]
    keys = frames * layout.count + owner  # joint-frame of every changed value
    extra = np.zeros(frames.size, dtype=np.intp)
    changed_joints = set(np.unique(owner).tolist())
    proposal = None
    while True:
        texts, fixed = _write(motion, layout, frames, columns, originals, wanted, extra, keys)
        same = np.array([new == old for new, old in zip(texts, originals, strict=True)])
        fixed[frames[same], columns[same]] = values[frames[same], columns[same]]
        data, spans = splice(motion.data, motion.frame_spans, frames, starts, ends, texts, same)
        written = with_values(motion, fixed, data, spans)
        again = repair_again(written, changed_joints)
        moved_frames, moved_columns = np.nonzero(again != fixed)
        if moved_frames.size == 0:
            break
        # Text the second repair would write for them: unchanged text is no change.
        moved = _moved_keys(written, layout, again, moved_frames, moved_columns)
        if moved.size == 0:
            break
        # The culprit is a rounded value of that joint-frame or of the frame before; values
        # whose text reads back exactly as wanted cannot be it.
        open_ = (fixed[frames, columns] != wanted) & (extra <= MAX_EXTRA_DECIMALS)
        retry = open_ & np.isin(keys, moved)
        if not retry.any():
            retry = open_ & np.isin(keys, moved - layout.count)
        if not retry.any():
            # Widen to the joints' other changed values (an earlier frame's rounding).
            retry = open_ & np.isin(owner, np.unique(moved % layout.count))
            if not retry.any():
                # Every value is exact: the second repair breaks a tie (a step of exactly
                # half a turn) the other way. Its choice is as near; the caller adopts it.
                proposal = again
                break
        extra[retry] += 1
    changed = np.zeros(values.shape, dtype=bool)
    changed[frames[~same], columns[~same]] = True
    return fixed, changed, data, spans, proposal


def _write(motion, layout, frames, columns, originals, wanted, extra, keys):
    """Texts and read-back values of the changed tokens; raises ``extra`` where rotations drift.

    A joint-frame whose rotation moves by more than ``ROTATION_TOL_DEG`` gets one more decimal
    on each of its changed values whose text does not read back exactly.
    """
    values = motion.values
    fixed = values.copy()
    texts = list(originals)
    pending = np.arange(frames.size)
    while pending.size:
        chosen = pending.tolist()
        written = format_tokens(
            wanted[pending].tolist(), [originals[i] for i in chosen], extra[pending].tolist()
        )
        for i, text in zip(chosen, written, strict=True):
            texts[i] = text
        fixed[frames[pending], columns[pending]] = np.array(written, dtype="S").astype(float)
        bad = _drifted(layout, values, fixed, keys[pending])
        inexact = fixed[frames, columns] != wanted
        retry = np.isin(keys, bad) & inexact & (extra <= MAX_EXTRA_DECIMALS)
        extra[retry] += 1
        pending = np.flatnonzero(retry)
    return texts, fixed


def _moved_keys(written: Motion, layout, again, moved_frames, moved_columns):
    """Joint-frames whose text a repair of ``written`` would change."""
    token_starts, token_ends = token_spans(
        written, int(moved_frames.min()), int(moved_frames.max())
    )
    first = int(moved_frames.min()) * written.channel_count
    where = moved_frames * written.channel_count + moved_columns - first
    tokens = [written.data[s:e] for s, e in zip(token_starts[where], token_ends[where],
                                                 strict=True)]
    texts = format_tokens(again[moved_frames, moved_columns].tolist(), tokens,
                          [0] * len(tokens))
    differs = np.array([new != old for new, old in zip(texts, tokens, strict=True)])
    keys = moved_frames * layout.count + layout.owner[moved_columns]
    return np.unique(keys[differs])


def token_spans(motion: Motion, first: int, last: int) -> tuple[np.ndarray, np.ndarray]:
    """Byte offsets of every token in frames ``first..last``, in frame-major order.

    The parser guarantees exactly ``channel_count`` tokens per frame line and nothing else
    between them, so token ``c`` of frame ``f`` is item ``(f - first) * channel_count + c``.
    """
    begin, end = int(motion.frame_spans[first, 0]), int(motion.frame_spans[last, 1])
    # Validated frame lines hold only number bytes (all >= b"+") and ASCII whitespace (<= b" ").
    space = np.frombuffer(motion.data, dtype=np.uint8, count=end - begin, offset=begin) <= 32
    # Positions where space and text alternate; they come in (start, end) pairs once the
    # region is padded with space on both sides.
    edges = np.flatnonzero(space[1:] != space[:-1]) + 1
    if not space[0]:
        edges = np.concatenate([[0], edges])
    if not space[-1]:
        edges = np.concatenate([edges, [space.size]])
    return edges[0::2] + begin, edges[1::2] + begin


def _drifted(layout, values, fixed, keys) -> np.ndarray:
    """Keys ``frame * joints + joint`` (of ``keys``) whose rotation moved too far."""
    keys = np.unique(keys)
    frames, joints = np.divmod(keys, layout.count)
    before = layout.padded_values(values)
    after = layout.padded_values(fixed)
    bad = []
    for seq, members in layout.by_padded_seq.items():
        mine = np.isin(joints, members)
        if not mine.any():
            continue
        rows, cols = frames[mine][:, None], layout.padded[joints[mine]]
        distance = rotation_change(before[rows, cols], after[rows, cols], seq, degrees=True)
        bad.append(keys[mine][distance > ROTATION_TOL_DEG])
    return np.concatenate(bad) if bad else np.zeros(0, dtype=np.intp)


def splice(data, spans, frames, starts, ends, texts, same):
    """Return new file bytes with the changed tokens replaced, and the new frame spans."""
    keep = np.asarray(same, dtype=bool)
    if keep.all():
        return data, spans
    order = np.argsort(np.asarray(starts)[~keep], kind="stable")
    chosen = np.flatnonzero(~keep)[order].tolist()
    pieces = []
    cursor = 0
    for i in chosen:
        pieces.append(data[cursor : starts[i]])
        pieces.append(texts[i])
        cursor = ends[i]
    pieces.append(data[cursor:])
    growth = np.zeros(len(spans), dtype=np.int64)
    sizes = np.array([len(texts[i]) - (ends[i] - starts[i]) for i in chosen], dtype=np.int64)
    np.add.at(growth, frames[chosen], sizes)
    total = np.cumsum(growth)
    new_spans = spans + np.stack([total - growth, total], axis=1)
    return b"".join(pieces), new_spans
