"""Summaries of a :class:`RepairResult` for people (text) and programs (JSON-ready dicts).

``eulerfilter fix`` and ``eulerfilter check`` both print these, so what ``check`` reports is
exactly what ``fix`` changes.
"""

from __future__ import annotations

from .repair import RepairResult


def summarize(result: RepairResult, file: str, output: str | None = None) -> dict:
    r"""Return a JSON-ready summary of one file's repair.

    Parameters
    ----------
    result : RepairResult
        From :func:`eulerfilter.bvh.repair`.
    file : str
        The input's name as the user gave it.
    output : str, optional
        Where the repaired file was written.

    Returns
    -------
    dict
        ``needs_fix``, counts (``joint_frames_changed`` split into ``wraps`` and ``flips``,
        ``channels_changed``, ``frames_changed``), ``worst_step_before``/``after`` (degrees,
        largest one-frame change of a rotation channel), ``near_lock_joints``,
        ``real_jumps`` and per-joint details for the joints with anything to report.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> summary = summarize(repair(motion), "walk.bvh")
    >>> summary["needs_fix"], summary["wraps"], summary["flips"], summary["worst_step_after"]
    (True, 1, 0, 15.0)
    """
    joints = []
    real_jumps = []
    for report in result.joints:
        jumps = [{"joint": report.name, "frame": f, "degrees": round(d, 3)} for f, d in
                 report.real_jumps]
        real_jumps += jumps
        if report.changed_frames or jumps or report.near_lock_frames:
            joints.append(
                {
                    "name": report.name,
                    "seq": report.seq,
                    "wrap_frames": list(report.wrap_frames),
                    "flip_frames": list(report.flip_frames),
                    "repaired_steps": list(report.repaired_steps),
                    "real_jumps": [(j["frame"], j["degrees"]) for j in jumps],
                    "near_lock_frames": len(report.near_lock_frames),
                    "worst_step_before": round(report.worst_step_before, 6),
                    "worst_step_after": round(report.worst_step_after, 6),
                }
            )
    changed = result.changed
    return {
        "file": file,
        "output": output,
        "frames": result.motion.frame_count,
        "joints": len(result.joints),
        "needs_fix": result.needs_fix,
        "joint_frames_changed": sum(len(r.changed_frames) for r in result.joints),
        "wraps": sum(len(r.wrap_frames) for r in result.joints),
        "flips": sum(len(r.flip_frames) for r in result.joints),
        "channels_changed": int(changed.any(axis=0).sum()),
        "frames_changed": int(changed.any(axis=1).sum()),
        "worst_step_before": round(max((r.worst_step_before for r in result.joints), default=0), 6),
        "worst_step_after": round(max((r.worst_step_after for r in result.joints), default=0), 6),
        "near_lock_joints": [r.name for r in result.joints if r.near_lock_frames],
        "real_jumps": real_jumps,
        "threshold": result.threshold,
        "lock_margin": result.lock_margin,
        "joint_details": joints,
    }


def error_summary(file: str, error: Exception) -> dict:
    """Return a summary entry for a file that could not be processed (reported, others go on).

    Examples
    --------
    >>> from eulerfilter.bvh import BvhError
    >>> error_summary("a.bvh", BvhError("bad", path="a.bvh", line=3))
    {'file': 'a.bvh', 'error': 'a.bvh:3: bad', 'line': 3}
    """
    if isinstance(error, OSError):
        message = f"{file}: {error.strerror or error}"
    else:
        message = str(error)
    return {"file": file, "error": message, "line": getattr(error, "line", None)}


def frame_ranges(frames, limit: int = 6) -> str:
    """Frames as compact ranges, e.g. ``"3-5, 9, 12-40 (+2 more ranges)"``.

    Examples
    --------
    >>> frame_ranges([3, 4, 5, 9, 12, 13])
    '3-5, 9, 12-13'
    >>> frame_ranges(range(0, 20, 2), limit=3)
    '0, 2, 4 (+7 more ranges)'
    """
    runs: list[list[int]] = []
    for frame in frames:
        if runs and frame == runs[-1][1] + 1:
            runs[-1][1] = frame
        else:
            runs.append([frame, frame])
    text = ", ".join(f"{a}-{b}" if b > a else f"{a}" for a, b in runs[:limit])
    if len(runs) > limit:
        text += f" (+{len(runs) - limit} more ranges)"
    return text


def check_text(summary: dict, verbose: bool = False) -> str:
    """Return the ``eulerfilter check`` report of one file (from :func:`summarize`).

    Examples
    --------
    >>> print(check_text({"file": "a.bvh", "needs_fix": False, "joint_frames_changed": 0,
    ...                   "wraps": 0, "flips": 0, "real_jumps": [], "near_lock_joints": [],
    ...                   "joint_details": [], "threshold": 30.0, "lock_margin": 10.0}))
    a.bvh: ok
    """
    head = f"{summary['file']}: "
    if summary["needs_fix"]:
        fixing = [j for j in summary["joint_details"] if j["wrap_frames"] or j["flip_frames"]]
        head += (
            f"NEEDS FIX: {summary['joint_frames_changed']} joint-frames "
            f"({summary['wraps']} 360-degree wraps, {summary['flips']} 180-degree flips) "
            f"in {len(fixing)} joints"
        )
    else:
        head += "ok"
    lines = [head]
    for joint in summary["joint_details"]:
        name = f"{joint['name']} ({joint['seq'] or 'partial'})"
        if joint["wrap_frames"]:
            lines.append(f"  wraps      {name}: frames {frame_ranges(joint['wrap_frames'])}")
        if joint["flip_frames"]:
            lines.append(f"  flips      {name}: frames {frame_ranges(joint['flip_frames'])}")
    jumps = summary["real_jumps"]
    if jumps:
        lines.append(
            f"  real jumps (rotation moves > {summary['threshold']:g} deg in one frame; "
            "the jump stays, no filter removes it):"
        )
        shown = jumps if verbose else jumps[:10]
        lines += [f"    {j['joint']} frame {j['frame']}: {j['degrees']:.1f} deg" for j in shown]
        if len(shown) < len(jumps):
            lines.append(f"    ... {len(jumps) - len(shown)} more (--verbose lists all)")
    near = summary["near_lock_joints"]
    if near:
        shown = near if verbose else near[:8]
        more = f" and {len(near) - len(shown)} more" if len(shown) < len(near) else ""
        lines.append(
            f"  near gimbal lock (middle angle within {summary['lock_margin']:g} deg of +-90): "
            f"{', '.join(shown)}{more}"
        )
    return "\n".join(lines)


def fix_table(summaries: list[dict]) -> str:
    """Return the ``eulerfilter fix`` summary: one row per file (errors included).

    Examples
    --------
    >>> table = fix_table([{"file": "a.bvh", "error": "a.bvh:3: bad"}]).splitlines()
    >>> table[0].split("  ")[:2], table[2]
    (['file', ' channels changed'], 'a.bvh  error: a.bvh:3: bad')
    """
    headers = ["file", "channels changed", "frames changed", "wraps", "flips", "worst step (deg)",
               "near-lock joints", "real jumps", "output"]
    rows = []
    for s in summaries:
        if "error" in s:
            rows.append([s["file"], f"error: {s['error']}"])
            continue
        rows.append(
            [
                s["file"],
                str(s["channels_changed"]),
                str(s["frames_changed"]),
                str(s["wraps"]),
                str(s["flips"]),
                f"{s['worst_step_before']:.1f} -> {s['worst_step_after']:.1f}",
                str(len(s["near_lock_joints"])),
                str(len(s["real_jumps"])),
                s["output"] or "-",
            ]
        )
    widths = [len(h) for h in headers]
    for row in rows:
        if len(row) == len(headers):
            widths = [max(w, len(cell)) for w, cell in zip(widths, row, strict=False)]
        else:
            widths[0] = max(widths[0], len(row[0]))
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=False)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    for row in rows:  # error rows are shorter than the header
        lines.append("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)).rstrip())
    return "\n".join(lines)
