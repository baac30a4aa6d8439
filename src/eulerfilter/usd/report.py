"""What a USD repair changes, for people and programs.

One :class:`OpReport` per rotation attribute, one :class:`UsdReport` per file or stage, and
its JSON-ready summary (the same keys as a BVH summary); :class:`RotationCurve` holds one
rotate op's values before and after, for pictures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..repair import CurveRepair, advises

#: Op types whose values are quaternions: only their signs change, and USD itself
#: interpolates them along the shortest path, so their flips are counted apart.
QUATERNION_OPS = ("rotations", "orient")


@dataclass(frozen=True, eq=False)
class RotationCurve:
    """One time-sampled rotate op of one layer: its angles before and after the repair.

    Attributes
    ----------
    layer : str
        The layer's identifier (its file path for a file).
    attribute : str
        The attribute's path, e.g. ``"/Rig/Hips.xformOp:rotateZXY"``.
    op_type : str
        ``"rotateXYZ"`` ... ``"rotateZYX"`` or ``"rotateX"``/``"rotateY"``/``"rotateZ"``.
    seq : str
        The sequence of the angles' columns: a three-axis op's eulerfilter sequence
        (``rotateZXY`` is ``"zxy"``, lowercase = extrinsic, see Conventions), or the one
        lowercase axis letter of a single-axis op.
    times : ndarray, shape (samples,)
        The time codes of the samples (value blocks left out), increasing.
    before, after : ndarray, shape (samples, len(seq))
        Degrees in sequence order (``rotateZXY``: ``(z, x, y)`` of the stored ``(x, y, z)``),
        as stored and as the repair stores them.
    near_lock : ndarray of bool, shape (samples,)
        Samples whose middle angle is within the lock margin of +-90 degrees.
    """

    layer: str
    attribute: str
    op_type: str
    seq: str
    times: np.ndarray
    before: np.ndarray
    after: np.ndarray
    near_lock: np.ndarray

    @property
    def changed(self) -> np.ndarray:
        """Samples with a changed value, shape (samples,)."""
        return (self.before != self.after).any(axis=1)


@dataclass(frozen=True)
class OpReport:
    """What the repair does to one time-sampled rotation attribute of one layer.

    Time codes are the attribute's own sample times in the layer (``float``).

    Attributes
    ----------
    layer : str
        The layer's identifier (its file path for a file).
    attribute : str
        The attribute's path, e.g. ``"/Rig/Hips.xformOp:rotateZXY"``.
    op_type : str
        ``"rotateXYZ"`` ... ``"rotateZYX"``, ``"rotateX"``/``"rotateY"``/``"rotateZ"``, or
        ``"rotations"`` for a UsdSkelAnimation's joint quaternions, ``"orient"`` for an
        ``xformOp:orient`` quaternion.
    seq : str or None
        eulerfilter sequence of a three-axis op (``rotateZXY`` is ``"zxy"``), else None.
    value_type : str
        The attribute's USD type name (``"float3"``, ``"half"``, ``"quatf[]"``, ...); kept.
    samples : int
        Time samples read (value blocks excluded).
    wrap_samples : tuple of float
        Time codes whose values change by whole turns only (360-degree wraps).
    flip_samples : tuple of float
        Time codes moved to the other Euler branch ``(a + 180, 180 - b, c + 180)`` or along
        the gimbal-lock continuum; for ``rotations`` and ``orient``, time codes where a
        quaternion changes sign.
    repaired_steps : tuple of float
        Time codes ``t`` whose step from the previous sample changes: discontinuities removed.
    channels_changed : int
        Vec3 components (or joints, for ``rotations``) with at least one changed sample.
    real_jumps : tuple of (float, float)
        ``(time code, degrees)`` where the rotation itself moves more than the threshold
        from the previous sample. The jump stays.
    near_lock_samples : tuple of float
        Time codes whose middle angle is within the lock margin of +-90 degrees.
    worst_step_before, worst_step_after : float
        Degrees: the largest change of one angle between consecutive samples (for
        ``rotations``, the largest angle interpolation sweeps between two samples).
    warnings : tuple of str
        What was left alone, and why (a repair the value type cannot hold: the attribute
        keeps its samples).
    max_rotation_change : float
        Degrees: the largest rotation difference between a sample before and after, from
        rounding to the stored precision (0 where nothing changes).
    time_step : float
        The attribute's own spacing of time codes: the median step between consecutive
        samples (1.0 with fewer than two). Reports group samples one step apart as ranges.
    worst_wobble_before, worst_wobble_after : float or None
        Three-axis ops: the largest wobble (:func:`eulerfilter.wobble`, degrees) of a step
        that is not a real jump, before and after.
    lock_clearance : float or None
        Three-axis ops: the smallest distance (degrees) of the middle angle from lock.
    winds : bool
        Both outer angles of the repaired curve span more than 1.5 turns.
    advice : tuple of (str, float) or None
        For an op near lock, winding or wobbling over 5 degrees after the repair: the order
        (:func:`eulerfilter.repair.advise_order`, lowercase like the op's) ranked first by
        what it shows between keys, then by how far its middle angle stays from lock, and
        that order's clearance.
        :func:`eulerfilter.usd.reorder_layer` (``orders=`` of the repair) gives the op that
        order.
    reordered_from : str or None
        The op type in the file (``"rotateZXY"``) where the op was given another order
        (``repair_file(..., orders=)``); ``attribute`` and ``op_type`` are then the new op's.
    advice_wobbles : tuple of (str, float) or None
        Where the advice read the op in other orders: each order read and the worst wobble
        (degrees) of its repaired curve, the op's own order first; None where the advice
        weighs lock clearance alone.
    advice_winding : tuple of str
        The orders read whose repaired outer angles wind (empty where none was read).
    repair : CurveRepair or None
        Rotate ops: the engine's classification of the curve as stored (``before`` and
        ``values`` in sequence order, one angle padded with two zero columns for a
        single-axis op); None for quaternions. Not compared, not in the repr.
    times : tuple of float
        Rotate ops: the time code of each row of ``repair`` (value blocks left out).
    """

    layer: str
    attribute: str
    op_type: str
    seq: str | None
    value_type: str
    samples: int
    wrap_samples: tuple[float, ...]
    flip_samples: tuple[float, ...]
    repaired_steps: tuple[float, ...]
    channels_changed: int
    real_jumps: tuple[tuple[float, float], ...]
    near_lock_samples: tuple[float, ...]
    worst_step_before: float
    worst_step_after: float
    max_rotation_change: float
    warnings: tuple[str, ...] = ()
    time_step: float = 1.0
    worst_wobble_before: float | None = None
    worst_wobble_after: float | None = None
    lock_clearance: float | None = None
    winds: bool = False
    advice: tuple[str, float] | None = None
    reordered_from: str | None = None
    advice_wobbles: tuple[tuple[str, float], ...] | None = None
    advice_winding: tuple[str, ...] = ()
    repair: CurveRepair | None = field(default=None, compare=False, repr=False)
    times: tuple[float, ...] = field(default=(), compare=False, repr=False)

    @property
    def advised(self) -> bool:
        """Another order is worth taking (:func:`eulerfilter.repair.advises`).

        Examples
        --------
        >>> op = OpReport("a.usda", "/Arm.xformOp:rotateXYZ", "rotateXYZ", "xyz", "float3", 2,
        ...               (), (), (), 0, (), (), 1.0, 1.0, 0.0, lock_clearance=2.0,
        ...               advice=("yxz", 80.0))
        >>> op.advised  # 78 degrees farther from lock
        True
        """
        wobbles = None if self.advice_wobbles is None else dict(self.advice_wobbles)
        return advises(self.advice, self.lock_clearance, self.seq, wobbles=wobbles)

    @property
    def changed_samples(self) -> tuple[float, ...]:
        """Every time code with a changed value, sorted."""
        return tuple(sorted(self.wrap_samples + self.flip_samples))


@dataclass(frozen=True)
class UsdReport:
    """The report of one repair or check: every rotation attribute of every layer looked at.

    Attributes
    ----------
    file : str
        The input file (or the stage's root layer identifier).
    layers : tuple of str
        Identifiers of the layers examined (the file's own layer first).
    ops : tuple of OpReport
        One per time-sampled rotation attribute, layer by layer in Sdf's traversal order
        (a prim's children before its own attributes).
    threshold, lock_margin : float
        Degrees used for real jumps and near-lock samples.
    output : str or None
        Where the repaired file was written (None for a check or an in-memory repair).
    moved_relative_paths : tuple of str
        Relative asset paths of the file's composition (sublayers, references, payloads),
        as authored, when the output is in another folder than the input: they are kept
        as they are, so they now resolve against the output's folder.
    skipped_assets : tuple of str
        With ``follow_references``: assets the file brings in that USD cannot open as
        layers here (no file format for their extension, such as a MaterialX ``.mtlx``
        without the usdMtlx plugin). They hold no time samples USD composes, so they are
        noted (sorted), not checked, and not a reason to fail.
    reordered : tuple of (str, str, str)
        ``(old attribute path, old op type, new op type)`` per op given another order
        (``orders=``); a reordered op counts as a change.
    reorder_notes : tuple of str
        The ops asked for that keep their order, and why (see
        :func:`eulerfilter.usd.reorder_layer`).
    """

    file: str
    layers: tuple[str, ...]
    ops: tuple[OpReport, ...]
    threshold: float
    lock_margin: float
    output: str | None = None
    moved_relative_paths: tuple[str, ...] = ()
    skipped_assets: tuple[str, ...] = ()
    reordered: tuple[tuple[str, str, str], ...] = ()
    reorder_notes: tuple[str, ...] = ()

    @property
    def needs_fix(self) -> bool:
        """True if any stored value changes or an op is reordered (``check`` exits 1 then)."""
        return bool(self.reordered) or any(op.changed_samples for op in self.ops)

    @property
    def needs_euler_fix(self) -> bool:
        """True if a value other than a quaternion's sign changes.

        USD interpolates ``quatf``/``quatd``/``quath`` samples along the shortest path (a
        10-degree sample followed by a negated 30-degree one evaluates to 20 degrees
        halfway), so quaternion sign flips do not change what USD shows; they matter to
        consumers that blend components. A check may treat them as a note.
        """
        return bool(self.reordered) or any(op.changed_samples for op in self.ops
                                           if op.op_type not in QUATERNION_OPS)

    @property
    def quaternion_flips(self) -> int:
        """Time codes where a quaternion attribute's sign changes, over all attributes."""
        return sum(len(op.flip_samples) for op in self.ops if op.op_type in QUATERNION_OPS)

    @property
    def changed_layers(self) -> tuple[str, ...]:
        """Identifiers of the layers with at least one changed value, in ``layers`` order."""
        changed = {op.layer for op in self.ops if op.changed_samples or op.reordered_from}
        return tuple(layer for layer in self.layers if layer in changed)

    @property
    def sample_count(self) -> int:
        """The largest number of time samples of one attribute."""
        return max((op.samples for op in self.ops), default=0)
