r"""Summaries of one file's repair, for people (:mod:`.text`) and programs (``to_json()``).

``eulerfilter fix`` and ``eulerfilter check`` both print these, so what ``check`` reports is
exactly what ``fix`` changes. A file is summarised as a :class:`FileSummary` (repaired or
checked) or a :class:`FileFailure` (it could not be processed). A summary is one type for
every format: per file, one :class:`JointSummary` row per curve with something to report
(a BVH joint; a USD rotation attribute, its frames time codes; a glTF rotation channel, its
frames keys), and the totals of all its curves. :func:`summarize`, :func:`summarize_usd` and
:func:`summarize_gltf` only map a format's per-curve results to rows (for Euler curves the
facts of the engine's :class:`~eulerfilter.repair.CurveRepair`, whose before/after values
make the pictures); the totals, the rows worth showing and the pictures are built once, here.

The library's result types speak Python; only these summaries speak JSON. Names read from
the file are shown through :func:`~eulerfilter.commands._common.printable`, so bytes that are
not UTF-8 appear as ``\xNN`` escapes in the text and in the JSON.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

from ..bvh import RepairResult
from ..repair import WOBBLE_DEG
from ._common import plural, printable
from .pictures import Sketch, sketch_curve, time_code

if TYPE_CHECKING:  # eulerfilter.usd needs usd-core: imported only when a USD file is met
    import numpy as np

    from ..gltf import GltfReport
    from ..usd import UsdReport


@dataclass(frozen=True)
class RealJump:
    """A one-frame rotation change above the threshold: ``joint``, ``frame``, ``degrees``."""

    joint: str
    frame: float  # a frame number; a USD time code may be fractional
    degrees: float

    def to_json(self) -> dict:
        """Return ``{"joint", "frame", "degrees"}``."""
        return {"joint": self.joint, "frame": self.frame, "degrees": self.degrees}


#: The keys a format adds to a row's JSON, after the common ones.
_ROW_KEYS = {"bvh": (), "usd": ("layer", "op", "value_type", "max_rotation_change", "time_step"),
             "gltf": ("interpolation", "accessor", "component_type", "wide_steps")}
#: The keys a format adds to a file's JSON, after the common ones.
_FILE_KEYS = {"bvh": (), "usd": ("layers", "layers_changed", "ops_changed",
                                 "moved_relative_paths", "skipped_assets", "needs_euler_fix",
                                 "quaternion_flips"),
              "gltf": ("container", "wide_steps", "buffer_files")}


def _jsonable(value):
    """Tuples as lists (nested too), text through :func:`printable`."""
    if isinstance(value, tuple):
        return [_jsonable(item) for item in value]
    return printable(value) if isinstance(value, str) else value


@dataclass(frozen=True)
class JointSummary:
    r"""One curve of a file with something to report: a row of :class:`FileSummary`.

    A BVH joint, a USD rotation attribute (``name`` its path, the frames its time codes) or a
    glTF rotation channel (``name`` ``"animation/node"``, the frames key indices, the flips
    keys whose quaternion changes sign).

    Attributes
    ----------
    name, seq : str, str or None
        The curve and its rotation sequence (None: one or two channels, a quaternion).
    wrap_frames, flip_frames, repaired_steps : tuple
        The frames of the engine's wraps, flips and repaired steps.
    real_jumps : tuple of (frame, degrees)
        Where the rotation itself moves more than the threshold.
    near_lock_frames : int
        Frames whose middle angle is within the lock margin.
    worst_step_before, worst_step_after : float
        Largest one-frame change of an angle (a quaternion: the rotation swept), degrees.
    limited, outside_limit_frames, unreachable_frames : bool, tuple, tuple
        Joint limits (``--limits``/``--range``): whether the joint had any, the input
        frames outside them, and the frames no equivalent triplet brings inside.
    worst_wobble_before, worst_wobble_after : float or None
        Largest wobble (degrees) of a step that is not a real jump, before and after
        (None where not measured: single-axis USD ops, quaternions).
    lock_clearance : float or None
        Smallest distance (degrees) of the middle angle from gimbal lock (three channels).
    winds : bool
        The repaired curve winds (both outer angles span more than 1.5 turns).
    advice, advised : (str, float) or None, bool
        The order farthest from lock for a curve near lock or winding, and whether it is
        worth changing to (``fix --reorder auto`` does).
    advice_wobbles : tuple of (str, float) or None
        The orders the advice read (the curve's own first) and the worst wobble (degrees) of
        each one's repaired curve; None where it weighed lock clearance alone
        (:func:`eulerfilter.repair.advise_order`).
    advice_winding : tuple of str
        The orders read whose repaired outer angles wind (empty where none was read).
    reordered_from : str or None
        The curve's order in the file, where ``--reorder`` gave it another.
    format : {"bvh", "usd", "gltf"}
        The file's format: which of the keys below are in the JSON.
    time_step : float
        The spacing of frames, by which reports group them as ranges (USD: the attribute's).
    layer, op, value_type, max_rotation_change : str, str, str, float
        USD: the attribute's layer, op type and value type, and its largest rotation change
        from rounding to the stored type.
    interpolation, accessor, component_type, wide_steps : str, int, str, tuple
        glTF: the sampler's interpolation, output accessor and component type, and the
        ``(key, degrees)`` at least 170 degrees from the key before.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> [hips] = summarize(repair(motion), "walk.bvh").joint_details
    >>> hips.name, hips.seq, hips.wrap_frames, hips.worst_step_before, hips.worst_step_after
    ('Hips', 'ZYX', (1,), 345.0, 15.0)
    """

    name: str
    seq: str | None
    wrap_frames: tuple[float, ...]
    flip_frames: tuple[float, ...]
    repaired_steps: tuple[float, ...]
    real_jumps: tuple[tuple[float, float], ...]
    near_lock_frames: int
    worst_step_before: float
    worst_step_after: float
    limited: bool = False
    outside_limit_frames: tuple[int, ...] = ()
    unreachable_frames: tuple[int, ...] = ()
    worst_wobble_before: float | None = None
    worst_wobble_after: float | None = None
    lock_clearance: float | None = None
    winds: bool = False
    advice: tuple[str, float] | None = None
    advised: bool = False
    advice_wobbles: tuple[tuple[str, float], ...] | None = None
    advice_winding: tuple[str, ...] = ()
    reordered_from: str | None = None
    format: str = "bvh"
    time_step: float = 1
    layer: str = ""
    op: str = ""
    value_type: str = ""
    max_rotation_change: float = 0.0
    interpolation: str = ""
    accessor: int = -1
    component_type: str = ""
    wide_steps: tuple[tuple[int, float], ...] = ()

    @property
    def worth_showing(self) -> bool:
        """Anything to report: a change, a real jump, lock, limits, wobble, winding, a reorder."""
        wobble = max(self.worst_wobble_before or 0.0, self.worst_wobble_after or 0.0)
        return bool(self.wrap_frames or self.flip_frames or self.real_jumps
                    or self.near_lock_frames or self.outside_limit_frames or wobble > WOBBLE_DEG
                    or self.winds or self.reordered_from or self.wide_steps)

    def to_json(self) -> dict:
        """Return the JSON form (lists for the frame tuples; limit keys for limited joints)."""
        limits = {"outside_limit_frames": list(self.outside_limit_frames),
                  "unreachable_frames": list(self.unreachable_frames)} if self.limited else {}
        data = {
            **limits,
            "name": self.name,
            "seq": self.seq,
            "wrap_frames": list(self.wrap_frames),
            "flip_frames": list(self.flip_frames),
            "repaired_steps": list(self.repaired_steps),
            "real_jumps": [list(jump) for jump in self.real_jumps],
            "near_lock_frames": self.near_lock_frames,
            "worst_step_before": self.worst_step_before,
            "worst_step_after": self.worst_step_after,
            **self._order_json(),
        }
        data.update((key, _jsonable(getattr(self, key))) for key in _ROW_KEYS[self.format])
        return data

    def _order_json(self) -> dict:
        """Wobble, lock clearance, winding, advice and reordering (where measured)."""
        if self.worst_wobble_before is None:
            return {}
        data: dict[str, Any]
        data = {"worst_wobble_before": self.worst_wobble_before,
                "worst_wobble_after": self.worst_wobble_after,
                "lock_clearance": self.lock_clearance, "winds": self.winds,
                "advice": None if self.advice is None else
                {"seq": self.advice[0], "clearance": self.advice[1],
                 "advised": self.advised,
                 "wobbles": (None if self.advice_wobbles is None
                             else dict(self.advice_wobbles)),
                 "winding": list(self.advice_winding)}}
        if self.reordered_from is not None:
            data["reordered_from"] = self.reordered_from
        return data


@dataclass(frozen=True)
class FileSummary:
    r"""One file repaired (``fix``) or checked (``check``), whatever its format.

    Attributes
    ----------
    file, output : str, str or None
        The input as the user named it; where the repair was written (None for ``check``).
    frames, joints : int
        Size of the file (USD: the largest sample count of one attribute; joints are its
        curves: joints, rotation attributes, rotation channels).
    needs_fix : bool
        True if ``fix`` changes any value.
    joint_frames_changed, wraps, flips : int
        Joint-frames changed, split into 360-degree wraps and 180-degree flips.
    channels_changed, frames_changed : int
        Channels and frames of the file with a changed value.
    worst_step_before, worst_step_after : float
        Largest one-frame change of a rotation channel, degrees.
    near_lock_joints : tuple of str
        Joints with frames near gimbal lock.
    real_jumps : tuple of RealJump
        Every real jump, file order.
    threshold, lock_margin : float
        The degrees used.
    joint_details : tuple of JointSummary
        The curves with anything to report.
    warnings : tuple of str
        What the reader accepted with a warning (e.g. a ``Frames:`` count off by one).
    format : {"bvh", "usd", "gltf"}
        The file's format; the JSON holds the keys it adds (below).
    sketches : tuple of Sketch
        Before/after curves of the worst curves, for ``--report R.html`` (not in the JSON).
    layers, layers_changed, ops_changed, moved_relative_paths, skipped_assets
        USD: the layers examined (the file's own first) and changed, the attributes with a
        changed sample, the relative composition paths that resolve from another folder
        in the output, the assets it brings in that USD cannot open as layers.
    needs_euler_fix, quaternion_flips, strict_quaternions : bool, int, bool
        USD: a value other than a quaternion's sign changes; the time codes where a
        quaternion attribute changes sign; whether those count in ``needs_fix``.
    container, wide_steps, buffer_files : str, int, tuple of str
        glTF: JSON or binary, the keys at least 170 degrees from the key before, the
        external buffer files ``fix`` wrote beside the output.

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> summary = summarize(repair(motion), "walk.bvh")
    >>> summary.format, summary.needs_fix, summary.wraps, summary.to_json()["file"]
    ('bvh', True, 1, 'walk.bvh')
    """

    file: str
    output: str | None
    frames: int
    joints: int
    needs_fix: bool
    joint_frames_changed: int
    wraps: int
    flips: int
    channels_changed: int
    frames_changed: int
    worst_step_before: float
    worst_step_after: float
    near_lock_joints: tuple[str, ...]
    real_jumps: tuple[RealJump, ...]
    threshold: float
    lock_margin: float
    joint_details: tuple[JointSummary, ...]
    warnings: tuple[str, ...] = ()
    limited: bool = False  # joint limits were given for some joint of the file
    outside_limits: int = 0  # joint-frames of the input outside the joint limits
    unreachable: int = 0  # of those, joint-frames no equivalent triplet brings inside
    #: Largest wobble (degrees) of a step that is no real jump, any curve (None: unmeasured).
    worst_wobble_before: float | None = None
    worst_wobble_after: float | None = None
    #: ``(joint, old order, new order)`` per joint ``--reorder`` rewrote.
    reordered: tuple[tuple[str, str, str], ...] = ()
    #: Limits entries (names, globs) that match no joint of the file.
    unmatched_limits: tuple[str, ...] = ()
    #: ``--reorder JOINT=ORDER`` patterns that match no three-channel joint of the file.
    unmatched_reorder: tuple[str, ...] = ()
    #: ``(joint, worst wobble before, after)`` for every curve whose wobble is measured.
    joint_wobbles: tuple[tuple[str, float, float], ...] = ()
    sketches: tuple[Sketch, ...] = ()
    format: str = "bvh"
    layers: tuple[str, ...] = ()
    layers_changed: tuple[str, ...] = ()
    ops_changed: int = 0
    moved_relative_paths: tuple[str, ...] = ()
    skipped_assets: tuple[str, ...] = ()
    needs_euler_fix: bool = False
    quaternion_flips: int = 0
    strict_quaternions: bool = False
    container: str = ""
    wide_steps: int = 0
    buffer_files: tuple[str, ...] = ()

    failed = False

    def to_json(self) -> dict:
        """Return the JSON-ready dict (``warnings`` only when there are any)."""
        data: dict[str, Any] = {
            "file": printable(self.file),
            "output": None if self.output is None else printable(self.output),
            "format": self.format,
            "frames": self.frames,
            "joints": self.joints,
            "needs_fix": self.needs_fix,
            "joint_frames_changed": self.joint_frames_changed,
            "wraps": self.wraps,
            "flips": self.flips,
            "channels_changed": self.channels_changed,
            "frames_changed": self.frames_changed,
            "worst_step_before": self.worst_step_before,
            "worst_step_after": self.worst_step_after,
            "near_lock_joints": list(self.near_lock_joints),
            "real_jumps": [jump.to_json() for jump in self.real_jumps],
            "threshold": self.threshold,
            "lock_margin": self.lock_margin,
            "joint_details": [joint.to_json() for joint in self.joint_details],
        }
        if self.limited or self.unmatched_limits:  # without limits the JSON is as it was
            data.update(outside_limits=self.outside_limits, unreachable_limits=self.unreachable,
                        unmatched_limits=[printable(p) for p in self.unmatched_limits])
        reorder = {"reordered": [list(r) for r in self.reordered],
                   "unmatched_reorder": [printable(p) for p in self.unmatched_reorder]}
        if self.format == "bvh":  # every BVH joint's wobble is measured, and said per joint
            data.update(worst_wobble_before=self.worst_wobble_before or 0.0,
                        worst_wobble_after=self.worst_wobble_after or 0.0,
                        worst_wobble_per_joint={name: [before, after] for name, before, after
                                                in self.joint_wobbles},
                        advised_joints=[j.name for j in self.joint_details if j.advised],
                        **reorder)
        if self.warnings:
            data["warnings"] = [printable(w) for w in self.warnings]
        data.update((key, _jsonable(getattr(self, key))) for key in _FILE_KEYS[self.format])
        if self.format == "usd" and (self.reordered or self.unmatched_reorder):
            data.update(reorder)  # --reorder: as BVH says it
        return data

    @property
    def other_layers_changed(self) -> tuple[str, ...]:
        """USD: changed layers other than the file's own (``--follow-references``)."""
        return self.layers_changed[1:] if self.layers_changed[:1] == self.layers[:1] else (
            self.layers_changed)


@dataclass(frozen=True)
class FileFailure:
    """A file that could not be processed: one line naming it (and the line where known).

    Attributes
    ----------
    file : str
        The input as the user named it.
    message : str
        The whole line shown to the user, starting with the file name.
    line : int or None
        1-based line of the problem in the file, where known.
    internal : bool
        True for an unexpected error of eulerfilter itself (a bug to report).
    """

    file: str
    message: str
    line: int | None = None
    internal: bool = False

    failed = True

    def to_json(self) -> dict:
        """Return ``{"file", "error", "line"}``.

        Examples
        --------
        >>> FileFailure("a.bvh", "a.bvh:3: bad", 3).to_json()
        {'file': 'a.bvh', 'error': 'a.bvh:3: bad', 'line': 3}
        """
        return {"file": printable(self.file), "error": printable(self.message),
                "line": self.line}


@dataclass(frozen=True, eq=False)
class _Curve:
    """One curve of a file, as a format hands it to :func:`_file_summary`.

    ``row`` is its summary row (kept in ``joint_details`` if worth showing); ``before`` and
    ``after`` (frames, columns) its values for a picture (None: it has none), ``times`` the
    time of each frame (None: frame indices), ``seq`` how the columns read, ``digits`` the
    decimals a picture keeps, ``unit`` what its frames count.
    """

    row: JointSummary
    before: np.ndarray | None = None
    after: np.ndarray | None = None
    times: Sequence[float] | None = None
    seq: str | None = None
    digits: int = 3
    unit: str = "frames"


def _file_summary(kind: str, file: str, output: str | None, curves: Sequence[_Curve], *,
                  sketches: int, **facts) -> FileSummary:
    """Build a summary, the one way: totals of every curve's row, its details, its pictures.

    ``facts``: what only the format knows (``frames``, ``needs_fix``, ``channels_changed``,
    ``frames_changed``, ``threshold``, ``lock_margin``, ``warnings``, its own keys).
    """
    rows = [curve.row for curve in curves]
    details = tuple(row for row in rows if row.worth_showing)
    measured = [row for row in rows if row.worst_wobble_before is not None]
    return FileSummary(
        file=file,
        output=output,
        joints=len(rows),
        joint_frames_changed=sum(len(r.wrap_frames) + len(r.flip_frames) for r in rows),
        wraps=sum(len(r.wrap_frames) for r in rows),
        flips=sum(len(r.flip_frames) for r in rows),
        worst_step_before=max((r.worst_step_before for r in rows), default=0),
        worst_step_after=max((r.worst_step_after for r in rows), default=0),
        near_lock_joints=tuple(r.name for r in rows if r.near_lock_frames),
        real_jumps=tuple(RealJump(r.name, frame, degrees) for r in rows
                         for frame, degrees in r.real_jumps),
        joint_details=details,
        limited=any(r.limited for r in rows),
        outside_limits=sum(len(r.outside_limit_frames) for r in details),
        unreachable=sum(len(r.unreachable_frames) for r in details),
        worst_wobble_before=max((cast(float, r.worst_wobble_before) for r in measured),
                                default=None),
        worst_wobble_after=max((cast(float, r.worst_wobble_after) for r in measured),
                               default=None),
        joint_wobbles=tuple((r.name, cast(float, r.worst_wobble_before),
                             cast(float, r.worst_wobble_after)) for r in measured),
        sketches=_sketches(curves, sketches) if facts["needs_fix"] else (),
        format=kind,
        **facts,
    )


def _sketches(curves: Sequence[_Curve], count: int) -> tuple[Sketch, ...]:
    """Draw the ``count`` changed curves whose worst step the repair shrinks most."""
    changed = [c for c in curves if c.before is not None
               and (c.row.wrap_frames or c.row.flip_frames)]
    changed.sort(key=lambda c: -(c.row.worst_step_before - c.row.worst_step_after))
    return tuple(sketch_curve(c.row.name, c.seq, c.before, c.after, c.times, digits=c.digits,
                              unit=c.unit) for c in changed[:count])


def _advice(advice: tuple[str, float] | None) -> tuple[str, float] | None:
    return None if advice is None else (advice[0], round(advice[1], 3))


def summarize(result: RepairResult, file: str, output: str | None = None,
              warnings=(), notes=(), *, sketches: int = 0) -> FileSummary:
    r"""Return the summary of one BVH file's repair.

    Parameters
    ----------
    result : RepairResult
        From :func:`eulerfilter.bvh.repair`.
    file : str
        The input's name as the user gave it.
    output : str, optional
        Where the repaired file was written.
    warnings : sequence of str, optional
        The reader's warnings for the file.
    notes : sequence of (str, str), optional
        ``("limits" or "reorder", pattern)`` for each option entry that matches no joint;
        each becomes a warning and is counted.
    sketches : int, optional
        For a file that needs a fix, keep the before/after curves of this many joints (those
        whose worst one-frame step the repair shrinks most) in ``sketches``.

    Returns
    -------
    FileSummary

    Examples
    --------
    >>> from eulerfilter.bvh import parse_bvh, repair
    >>> motion = parse_bvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                    " CHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
    ...                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 10 0\n-175 10 0\n")
    >>> summary = summarize(repair(motion), "walk.bvh", sketches=1)
    >>> summary.needs_fix, summary.wraps, summary.flips, summary.worst_step_after
    (True, 1, 0, 15.0)
    >>> [sketch] = summary.sketches
    >>> sketch.joint, sketch.frames, sketch.before[0], sketch.after[0]
    ('Hips', (0, 1), (170.0, -175.0), (170.0, 185.0))
    """
    curves = []
    for report, joint in zip(result.joints, result.original.joints, strict=True):
        found, width = report.repair, len(joint.rotation_columns)
        measured = found is not None  # a joint with rotation channels
        row = JointSummary(
            name=printable(report.name),
            seq=report.seq,
            wrap_frames=tuple(report.wrap_frames),
            flip_frames=tuple(report.flip_frames),
            repaired_steps=tuple(report.repaired_steps),
            real_jumps=tuple((f, round(d, 3)) for f, d in report.real_jumps),
            near_lock_frames=len(report.near_lock_frames),
            worst_step_before=round(report.worst_step_before, 6),
            worst_step_after=round(report.worst_step_after, 6),
            limited=report.limited,
            outside_limit_frames=tuple(report.outside_frames),
            unreachable_frames=tuple(report.unreachable_frames),
            worst_wobble_before=round(report.worst_wobble_before, 3) if measured else None,
            worst_wobble_after=round(report.worst_wobble_after, 3) if measured else None,
            lock_clearance=(None if report.lock_clearance is None
                            else round(report.lock_clearance, 3)),
            winds=report.winds,
            advice=_advice(report.advice),
            advised=report.advised,
            advice_wobbles=report.advice_wobbles,
            advice_winding=report.advice_winding,
            reordered_from=report.reordered_from,
        )
        curves.append(_Curve(row, None if found is None else found.before[:, :width],
                             None if found is None else found.values[:, :width],
                             seq=report.seq))
    unmatched_limits = tuple(pattern for kind, pattern in notes if kind == "limits")
    unmatched_reorder = tuple(pattern for kind, pattern in notes if kind == "reorder")
    warnings = tuple(str(w) for w in warnings)
    warnings += tuple(f"{file}: limits entry {printable(p)!r} matches no joint (names and "
                      "globs are case-sensitive)" for p in unmatched_limits)
    warnings += tuple(f"{file}: --reorder {printable(p)!r} matches no joint with three "
                      "rotation channels" for p in unmatched_reorder)
    changed = result.changed
    return _file_summary(
        "bvh", file, output, curves, sketches=sketches,
        frames=result.motion.frame_count,
        needs_fix=result.needs_fix,
        channels_changed=int(changed.any(axis=0).sum()),
        frames_changed=int(changed.any(axis=1).sum()),
        threshold=result.threshold,
        lock_margin=result.lock_margin,
        warnings=warnings,
        reordered=tuple((printable(name), old, new) for name, old, new in result.reordered),
        unmatched_limits=unmatched_limits,
        unmatched_reorder=unmatched_reorder,
    )


def summarize_usd(report: UsdReport, file: str, output: str | None = None, *,
                  strict_quaternions: bool = False, notes=(), sketches: int = 0) -> FileSummary:
    """Return the summary of one USD file's repair or check, read from its Python report.

    A joint is a time-sampled rotation attribute, a frame a time code and ``frames`` the
    largest sample count of one attribute (see docs/usd.md, "The report").

    Parameters
    ----------
    report : eulerfilter.usd.UsdReport
        From :func:`eulerfilter.usd.check_file` or :func:`eulerfilter.usd.repair_file`.
    file : str
        The input's name as the user gave it.
    output : str, optional
        Where ``fix`` wrote the repair.
    strict_quaternions : bool, optional
        Count quaternion sign flips in ``needs_fix``; by default only Euler changes do
        (USD interpolates quaternions along the shortest path: the flips are a note).
    notes : sequence of (str, str), optional
        ``("reorder", pattern)`` for each ``--reorder`` pattern that matches no rotate op;
        each becomes a warning and is counted.
    sketches : int, optional
        For a file that needs a fix, keep the before/after curves of this many rotate ops
        (at their time codes) in ``sketches``.

    Returns
    -------
    FileSummary
        ``format`` is ``"usd"``; ``warnings`` holds one line when relative asset paths
        moved with the output.

    Examples
    --------
    >>> from pxr import Gf, Usd, UsdGeom
    >>> from eulerfilter.usd import repair_stage
    >>> stage = Usd.Stage.CreateInMemory()
    >>> op = UsdGeom.Xform.Define(stage, "/Lid").AddRotateXOp()
    >>> for time, x in enumerate([170.0, -175.0]):
    ...     _ = op.Set(x, time)
    >>> summary = summarize_usd(repair_stage(stage, dry_run=True), "lid.usda", sketches=1)
    >>> summary.wraps, summary.joint_details[0].name, summary.joint_details[0].wrap_frames
    (1, '/Lid.xformOp:rotateX', (1,))
    >>> summary.sketches[0].after
    ((170.0, 185.0),)
    """
    curves = []
    for op in report.ops:
        measured = op.worst_wobble_before is not None  # the three are set together
        row = JointSummary(
            name=printable(op.attribute),
            seq=op.seq,
            wrap_frames=tuple(time_code(t) for t in op.wrap_samples),
            flip_frames=tuple(time_code(t) for t in op.flip_samples),
            repaired_steps=tuple(time_code(t) for t in op.repaired_steps),
            real_jumps=tuple((time_code(t), round(d, 3)) for t, d in op.real_jumps),
            near_lock_frames=len(op.near_lock_samples),
            worst_step_before=round(op.worst_step_before, 6),
            worst_step_after=round(op.worst_step_after, 6),
            worst_wobble_before=round(cast(float, op.worst_wobble_before), 3) if measured else None,
            worst_wobble_after=round(cast(float, op.worst_wobble_after), 3) if measured else None,
            lock_clearance=round(cast(float, op.lock_clearance), 3) if measured else None,
            winds=op.winds if measured else False,
            advice=_advice(op.advice) if measured else None,
            advised=bool(measured and op.advice is not None and op.advised),
            advice_wobbles=op.advice_wobbles if measured else None,
            advice_winding=op.advice_winding if measured else (),
            reordered_from=(None if op.reordered_from is None
                            else op.reordered_from[len("rotate"):].lower()),
            format="usd",
            time_step=time_code(op.time_step),
            layer=op.layer,
            op=op.op_type,
            value_type=op.value_type,
            max_rotation_change=op.max_rotation_change,
        )
        found, width = op.repair, 1 if op.seq is None else 3
        curves.append(_Curve(row, None if found is None else found.before[:, :width],
                             None if found is None else found.values[:, :width], op.times,
                             op.seq or op.op_type[-1].lower(), unit="time codes"))
    moved = tuple(report.moved_relative_paths)
    skipped = tuple(report.skipped_assets)
    warnings = tuple(warning for op in report.ops for warning in op.warnings)
    if moved:
        verb = "resolves" if len(moved) == 1 else "resolve"
        warnings += (f"{output}: {plural(len(moved), 'relative asset path')} kept as authored "
                     f"now {verb} from the output's folder: {', '.join(moved)}",)
    if skipped:
        kinds = sorted({os.path.splitext(path)[1] for path in skipped})
        one = len(skipped) == 1
        warnings += (f"{file}: {plural(len(skipped), 'asset')} it brings in "
                     f"{'is not a USD layer' if one else 'are not USD layers'} here (no layer "
                     f"format for {', '.join(kinds)}), so {'it was' if one else 'they were'} "
                     f"not checked: {', '.join(skipped)}",)
    warnings += tuple(report.reorder_notes)
    unmatched_reorder = tuple(pattern for kind, pattern in notes if kind == "reorder")
    warnings += tuple(f"{file}: --reorder {printable(p)!r} matches no prim with a three-axis "
                      "rotate op" for p in unmatched_reorder)
    ops = report.ops
    return _file_summary(
        "usd", file, output, curves, sketches=sketches,
        frames=report.sample_count,
        needs_fix=report.needs_fix if strict_quaternions else report.needs_euler_fix,
        channels_changed=sum(op.channels_changed for op in ops),
        frames_changed=len({t for op in ops for t in op.changed_samples}),
        threshold=report.threshold,
        lock_margin=report.lock_margin,
        warnings=warnings,
        reordered=tuple((printable(a), old, new) for a, old, new in report.reordered),
        unmatched_reorder=unmatched_reorder,
        layers=tuple(report.layers),
        layers_changed=tuple(report.changed_layers),
        ops_changed=sum(1 for op in ops if op.changed_samples),
        moved_relative_paths=moved,
        skipped_assets=skipped,
        needs_euler_fix=report.needs_euler_fix,
        quaternion_flips=report.quaternion_flips,
        strict_quaternions=strict_quaternions,
    )


def summarize_gltf(report: GltfReport, file: str, output: str | None = None, *,
                   sketches: int = 0) -> FileSummary:
    """Return the summary of one glTF file's repair or check, read from its Python report.

    A joint is an animation's rotation channel, a frame a key (see docs/gltf.md).

    Parameters
    ----------
    report : eulerfilter.gltf.GltfReport
        From :func:`eulerfilter.gltf.check_file` or :func:`eulerfilter.gltf.repair_file`.
    file : str
        The input's name as the user gave it.
    output : str, optional
        Where ``fix`` wrote the repair.
    sketches : int, optional
        For a file that needs a fix, keep the quaternion components of this many channels,
        before and after keys are negated, in ``sketches``.

    Returns
    -------
    FileSummary
        ``format`` is ``"gltf"``; ``warnings`` holds one line when relative image paths
        moved with the output.

    Examples
    --------
    >>> from eulerfilter.gltf import GltfReport
    >>> summary = summarize_gltf(GltfReport("a.glb", "glb", (), 30.0), "a.glb")
    >>> summary.needs_fix, summary.format, summary.container
    (False, 'gltf', 'glb')
    """
    curves = []
    for c in report.channels:
        row = JointSummary(
            name=printable(c.name),
            seq=None,
            wrap_frames=(),
            flip_frames=tuple(c.flip_keys),
            repaired_steps=tuple(c.repaired_steps),
            real_jumps=tuple((k, round(d, 3)) for k, d in c.real_jumps),
            near_lock_frames=0,
            worst_step_before=round(c.worst_step_before, 6),
            worst_step_after=round(c.worst_step_after, 6),
            format="gltf",
            interpolation=c.interpolation,
            accessor=c.accessor,
            component_type=c.component_type,
            wide_steps=tuple((k, round(d, 3)) for k, d in c.wide_steps),
        )
        after = c.quat.copy()
        after[list(c.flip_keys)] *= -1
        curves.append(_Curve(row, c.quat, after, seq="xyzw", digits=5, unit="keys"))
    moved = tuple(report.moved_relative_paths)
    warnings: tuple[str, ...] = ()
    if moved:
        verb = "resolves" if len(moved) == 1 else "resolve"
        warnings = (f"{output}: {plural(len(moved), 'relative image path')} kept as authored "
                    f"now {verb} from the output's folder: {', '.join(moved)}",)
    channels = report.channels
    return _file_summary(
        "gltf", file, output, curves, sketches=sketches,
        frames=max((c.keys for c in channels), default=0),
        needs_fix=report.needs_fix,
        channels_changed=sum(1 for c in channels if c.flip_keys),
        frames_changed=len({(c.accessor, k) for c in channels for k in c.flip_keys}),
        threshold=report.threshold,
        lock_margin=0.0,
        warnings=warnings,
        container=report.container,
        wide_steps=sum(len(c.wide_steps) for c in channels),
        buffer_files=tuple(report.buffer_files),
    )
