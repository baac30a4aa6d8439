r"""One file's summary as people read it: ``check``'s report and ``fix``'s table.

Both are made from the summaries of :mod:`.report` (one type for every format), so what
``check`` prints is what ``fix`` changes; a format shows in its words only (a USD "joint" is
an attribute and its frames time codes, a glTF one a channel and its frames keys).
"""

from __future__ import annotations

import math
from typing import Any, cast

from ..repair import WOBBLE_DEG
from ._common import plural, printable
from .report import FileSummary, JointSummary

#: USD op types holding quaternions (``eulerfilter.usd.QUATERNION_OPS``, which needs pxr).
_QUATERNION_OPS = ("rotations", "orient")
#: The words of a report: (changed item, what holds rotations, where they change, one step).
_WORDS = {"bvh": ("joint-frame", "joint", "frame", "in one frame"),
          "usd": ("sample", "attribute", "time code", "from one sample to the next"),
          "gltf": ("key", "channel", "key", "from one key to the next")}


def frame_text(frame, step=1) -> str:
    """Show a frame number or time code for people: rounded to a thousandth of ``step``.

    Whole numbers lose their ``.0``; converters' float noise (``39.0000020340085``) goes.

    Examples
    --------
    >>> frame_text(12), frame_text(39.0000020340085), frame_text(40.5), frame_text(2.0)
    ('12', '39', '40.5', '2')
    >>> frame_text(0.0416667, step=1 / 24), frame_text(1e-9)
    ('0.04167', '0')
    """
    if isinstance(frame, int):
        return str(frame)
    step = abs(float(step)) or 1.0
    digits = max(0, math.ceil(-math.log10(step / 1000)))
    text = f"{round(float(frame), digits):.{digits}f}"
    text = text.rstrip("0").rstrip(".") if "." in text else text
    return "0" if text in ("-0", "") else text


def frame_ranges(frames, limit: int = 6, step=1) -> str:
    """Frames as compact ranges, e.g. ``"3-5, 9, 12-40 (+2 more ranges)"``.

    Frames ``step`` apart (within a hundredth of it) make one range: BVH frames 1 apart, USD
    time codes their attribute's own spacing; each is shown by :func:`frame_text`.

    Examples
    --------
    >>> frame_ranges([3, 4, 5, 9, 12, 13])
    '3-5, 9, 12-13'
    >>> frame_ranges(range(0, 20, 2), limit=3)
    '0, 2, 4 (+7 more ranges)'
    >>> frame_ranges([39.0000020340085, 40.00000208616257, 41.0000021, 47.5], step=1.0000000521)
    '39-41, 47.5'
    >>> frame_ranges([0.0, 0.5, 1.0, 3.0], step=0.5)
    '0-1, 3'
    """
    runs: list[list] = []
    tolerance = abs(step) / 100
    for frame in frames:
        if runs and abs(frame - runs[-1][1] - step) <= tolerance:
            runs[-1][1] = frame
        else:
            runs.append([frame, frame])
    text = ", ".join(f"{frame_text(a, step)}-{frame_text(b, step)}" if b != a
                     else frame_text(a, step) for a, b in runs[:limit])
    if len(runs) > limit:
        text += f" (+{len(runs) - limit} more ranges)"
    return text


def check_text(summary: FileSummary, verbose: bool = False) -> str:
    r"""Return the ``eulerfilter check`` report of one file (from :func:`.report.summarize`).

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> from eulerfilter.commands.report import summarize
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> print(check_text(summarize(repair(motion), "a.bvh")))
    a.bvh: NEEDS FIX: 1 joint-frame (1 360-degree wrap, 0 180-degree flips) in 1 joint
      wraps      Hips (ZYX): frames 1
      wobble     Hips (ZYX): up to 180.0 deg between keys as in the file, 0.0 after fix
    """
    item, holder, frame, step = _WORDS[summary.format]
    head = f"{printable(summary.file)}: "
    if summary.needs_fix:
        fixing = [j for j in summary.joint_details if j.wrap_frames or j.flip_frames]
        if summary.format == "gltf":
            steps = sum(len(j.repaired_steps) for j in fixing)
            head += (f"NEEDS FIX: {plural(summary.flips, 'key')} to negate "
                     f"({plural(steps, 'quaternion sign flip')}) in "
                     f"{plural(len(fixing), holder)}")
        else:
            reorder = summary.reordered
            parts = []
            if summary.joint_frames_changed or not reorder:
                parts.append(
                    f"{plural(summary.joint_frames_changed, item)} "
                    f"({plural(summary.wraps, '360-degree wrap')}, "
                    f"{plural(summary.flips, '180-degree flip')}) in "
                    f"{plural(len(fixing), holder)}")
            if reorder:
                parts.append(f"{plural(len(reorder), holder)} to reorder")
            head += "NEEDS FIX: " + "; ".join(parts)
    else:
        head += "ok"
    lines = [head]
    for joint in summary.joint_details:
        kind = joint.seq or joint.op or joint.interpolation
        name = f"{joint.name} ({kind or 'partial'})"
        ranges: dict[str, Any] = {"step": joint.time_step}
        if joint.wrap_frames:
            lines.append(f"  wraps      {name}: {frame}s "
                         f"{frame_ranges(joint.wrap_frames, **ranges)}")
        note = (summary.format == "usd" and joint.op in _QUATERNION_OPS
                and not summary.strict_quaternions)
        if joint.flip_frames and note:
            lines.append(f"  note       {name}: {frame}s "
                         f"{frame_ranges(joint.flip_frames, **ranges)} "
                         "change quaternion sign (USD interpolates along the shortest path, "
                         "engines that blend components do not; --strict-quaternions fails "
                         "on them)")
        elif joint.flip_frames and summary.format == "gltf":
            lines.append(f"  flips      {name}: sign flips at {frame}s "
                         f"{frame_ranges(joint.repaired_steps)}; {frame}s "
                         f"{frame_ranges(joint.flip_frames)} negated")
        elif joint.flip_frames:
            lines.append(f"  flips      {name}: {frame}s "
                         f"{frame_ranges(joint.flip_frames, **ranges)}")
        lines += limit_lines(joint, name)
        lines += order_lines(joint, name)
        for key, degrees in joint.wide_steps:
            lines.append(f"  wide step  {name}: {frame} {key}: {degrees:.1f} deg from the key "
                         "before (a spin past 180 deg cannot be stored in two keys: resample)")
    jumps = summary.real_jumps
    if jumps:
        lines.append(
            f"  real jumps (rotation moves > {summary.threshold:g} deg {step}; "
            "the jump stays, no filter removes it):"
        )
        shown = jumps if verbose else jumps[:10]
        lines += [f"    {j.joint} {frame} {frame_text(j.frame)}: {j.degrees:.1f} deg"
                  for j in shown]
        if len(shown) < len(jumps):
            lines.append(f"    ... {len(jumps) - len(shown)} more (--verbose lists all)")
    near = summary.near_lock_joints
    if near:
        shown_near = near if verbose else near[:8]
        more = f" and {len(near) - len(shown_near)} more" if len(shown_near) < len(near) else ""
        lines.append(
            f"  near gimbal lock (middle angle within {summary.lock_margin:g} deg of +-90): "
            f"{', '.join(shown_near)}{more}"
        )
    if summary.unmatched_limits:
        count = len(summary.unmatched_limits)
        lines.append(f"  limits: {count} {'entry matches' if count == 1 else 'entries match'} "
                     "no joint (names and globs are case-sensitive): "
                     + ", ".join(map(printable, summary.unmatched_limits)))
    if summary.unmatched_reorder:
        count = len(summary.unmatched_reorder)
        what = ("no joint with three rotation channels" if summary.format != "usd" else
                "no prim with a three-axis rotate op")
        lines.append(f"  reorder: {plural(count, 'pattern')} "
                     f"{'matches' if count == 1 else 'match'} {what}: "
                     + ", ".join(map(printable, summary.unmatched_reorder)))
    if any(j.advised for j in summary.joint_details):
        lines.append("  (fix --reorder auto gives each joint the order advised; every rotation "
                     "is kept)" if summary.format == "bvh" else
                     "  (fix --reorder auto gives each op the order advised; every rotation "
                     "is kept)")
    if len(summary.layers) > 1:  # USD with --follow-references
        changed = summary.layers_changed
        lines.append(f"  layers: {len(summary.layers)} examined, "
                     + (f"changes in {', '.join(map(printable, changed))}" if changed
                        else "no changes"))
    return "\n".join(lines)


def order_lines(joint: JointSummary, name: str) -> list[str]:
    """Return the ``check`` lines of a joint's wobble, rotation order advice and reordering.

    Examples
    --------
    >>> joint = JointSummary("UpperArm_R", "ZXY", (), (), (), (), 3, 1.0, 1.0,
    ...                      worst_wobble_before=12.5, worst_wobble_after=7.25,
    ...                      lock_clearance=8.0, advice=("XZY", 79.0), advised=True)
    >>> for line in order_lines(joint, "UpperArm_R (ZXY)"):
    ...     print(line)
      wobble     UpperArm_R (ZXY): up to 12.5 deg between keys as in the file, 7.2 after fix
      order      UpperArm_R: ZXY comes within 8.0 deg of lock; XZY stays 79 deg away
    """
    lines = []
    if joint.reordered_from:
        lines.append(f"  reorder    {joint.name}: {joint.reordered_from} -> {joint.seq} "
                     "(every rotation kept)")
    before, after = joint.worst_wobble_before, joint.worst_wobble_after
    # The two wobbles are measured together.
    if before is not None and max(before, cast(float, after)) > WOBBLE_DEG:
        lines.append(f"  wobble     {name}: up to {before:.1f} deg between keys as in the "
                     f"file, {after:.1f} after fix")
    why = advice_sentence(joint)
    if why is not None:
        lines.append(f"  order      {joint.name}: {why}")
    return lines


def _places(degrees: float) -> str:
    """Return a clearance as the advice says it: whole degrees from 10 on, else one decimal."""
    return f"{degrees:.{0 if degrees >= 10 else 1}f}"


def advice_sentence(joint: JointSummary) -> str | None:
    """Return the rotation-order advice of a joint: the one sentence every report gives.

    ``check``'s ``order`` line (after the joint's name), the report page's advice list and
    the CSV's ``advice`` column are this text, so they cannot disagree. Where the advice
    read other orders (:attr:`JointSummary.advice_wobbles`), it names what each order
    read shows: its worst repaired wobble, and whether its outer angles wind (a winding
    order shows more than any that does not, whatever the wobble; see
    :func:`eulerfilter.repair.advise_order`). Elsewhere it weighs lock clearance alone.

    Returns
    -------
    str or None
        None for a joint without advice.

    Examples
    --------
    Ranked by wobble (the reason the order won is what it shows between keys):

    >>> joint = JointSummary("Arm", "ZYX", (), (), (), (), 0, 1.0, 1.0, worst_wobble_before=6.3,
    ...                      worst_wobble_after=6.3, lock_clearance=8.3, advice=("XZY", 4.1),
    ...                      advised=True, advice_wobbles=(("ZYX", 6.3), ("XZY", 0.35)))
    >>> advice_sentence(joint)
    'ZYX wobbles 6.3 deg; XZY 0.3 deg (4.1 deg from lock)'

    Ranked by lock clearance:

    >>> joint = JointSummary("UpperArm_R", "ZXY", (), (), (), (), 3, 1.0, 1.0,
    ...                      worst_wobble_before=2.0, worst_wobble_after=2.0,
    ...                      lock_clearance=8.0, advice=("XZY", 79.0), advised=True)
    >>> advice_sentence(joint)
    'ZXY comes within 8.0 deg of lock; XZY stays 79 deg away'
    """
    if joint.advice is None or joint.lock_clearance is None:
        return None
    why = _wobble_sentence(joint)
    if why is not None:
        return why
    winds = " and its outer angles wind past 1.5 turns" if joint.winds else ""
    head = f"{joint.seq} comes within {_places(joint.lock_clearance)} deg of lock{winds}; "
    if joint.advised:
        return head + f"{joint.advice[0]} stays {joint.advice[1]:.0f} deg away"
    return head + ("no other order stays much farther "
                   f"(best {joint.advice[0]}, {joint.advice[1]:.0f} deg)")


def _wobble_sentence(joint: JointSummary) -> str | None:
    """Return the advice where it read other orders (None: the lock wording says it).

    Every wobble and winding named is the advice's own reading, the joint's order included,
    so an order said to show less does (docs/reorder.md).
    """
    read = dict(joint.advice_wobbles or ())
    own = cast(str, joint.seq)
    if joint.advice is None or own not in read:
        return None
    winding = set(joint.advice_winding)

    def shown(order: str) -> str:
        return f"{order} {read[order]:.1f} deg" + (" and winds" if order in winding else "")

    shows = read[own] > WOBBLE_DEG or own in winding
    mine = (f"{own} wobbles {read[own]:.1f} deg"
            + (" and its outer angles wind past 1.5 turns" if own in winding else ""))
    other = joint.advice[0]
    if joint.advised and shows:
        return f"{mine}; {shown(other)} ({_places(joint.advice[1])} deg from lock)"
    refused = ", ".join(shown(o) for o in read if o != own)
    if joint.advised or not refused:
        return None  # farther from lock, showing nothing (or nothing else read): lock wording
    if shows:
        return f"{mine}; no order shows less ({refused})"
    return (f"{own} comes within {_places(cast(float, joint.lock_clearance))} deg of lock; "
            f"the orders farther from it would show more between keys ({refused})")


def limit_lines(joint: JointSummary, name: str) -> list[str]:
    """Return the ``check`` lines of a joint's limits: frames outside, frames none can meet.

    Examples
    --------
    >>> joint = JointSummary("Knee", "ZXY", (), (4, 5), (4,), (), 0, 1.0, 1.0, limited=True,
    ...                      outside_limit_frames=(4, 5, 9), unreachable_frames=(9,))
    >>> for line in limit_lines(joint, "Knee (ZXY)"):
    ...     print(line)
      outside limits  Knee (ZXY): frames 4-5 (fix moves them inside)
      cannot meet limits  Knee (ZXY): frames 9 (no equivalent triplet is inside; left nearest)
    """
    unreachable = set(joint.unreachable_frames)
    movable = [f for f in joint.outside_limit_frames if f not in unreachable]
    lines = []
    if movable:
        lines.append(f"  outside limits  {name}: frames {frame_ranges(movable)} "
                     "(fix moves them inside)")
    if unreachable:
        lines.append(f"  cannot meet limits  {name}: frames "
                     f"{frame_ranges(sorted(unreachable))} (no equivalent triplet is inside; "
                     "left nearest)")
    return lines


def fix_table(summaries) -> str:
    """Return the ``eulerfilter fix`` summary: one row per file (failed files included).

    A failed file's row says ``failed``; its message is printed once, on stderr.

    Examples
    --------
    >>> from eulerfilter.commands.report import FileFailure
    >>> table = fix_table([FileFailure("a.bvh", "a.bvh:3: bad", 3)]).splitlines()
    >>> table[0].split("  ")[:2], table[2]
    (['file', ' channels changed'], 'a.bvh  failed (see the error above)')
    """
    headers = ["file", "channels changed", "frames changed", "wraps", "flips", "worst step (deg)",
               "near-lock joints", "real jumps", "output"]
    reordering = any(not s.failed and s.reordered for s in summaries)
    if reordering:  # --reorder: the joints given another order
        headers.insert(-1, "reordered")
    rows = []
    for s in summaries:
        if s.failed:
            rows.append([printable(s.file), "failed (see the error above)"])
            continue
        rows.append(
            [
                printable(s.file),
                str(s.channels_changed),
                str(s.frames_changed),
                str(s.wraps),
                str(s.flips),
                f"{s.worst_step_before:.1f} -> {s.worst_step_after:.1f}",
                str(len(s.near_lock_joints)),
                str(len(s.real_jumps)),
                _output_cell(s),
            ]
        )
        if reordering:
            rows[-1].insert(-1, str(len(s.reordered)))
    widths = [len(h) for h in headers]
    for row in rows:
        if len(row) == len(headers):
            widths = [max(w, len(cell)) for w, cell in zip(widths, row, strict=False)]
        else:
            widths[0] = max(widths[0], len(row[0]))
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=False)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    for row in rows:  # failed rows are shorter than the header
        lines.append("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)).rstrip())
    return "\n".join(lines)


def _output_cell(summary: FileSummary) -> str:
    cell = printable(summary.output) if summary.output else "-"
    others = summary.other_layers_changed
    if others:  # --follow-references rewrote the files it brings in
        cell += f" (+{plural(len(others), 'referenced layer')})"
    return cell
