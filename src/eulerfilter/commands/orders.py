"""``--reorder auto|JOINT=ORDER`` for ``fix``, ``check`` and ``plot``: other rotation orders.

``--reorder JOINT=ORDER`` (repeatable) gives the BVH joints named (an exact name, else a
case-sensitive fnmatch glob) the order ``ORDER`` (``XZY``: channels ``Xrotation Zrotation
Yrotation``, ``R = Rx(a) @ Rz(b) @ Ry(c)``). ``--reorder auto`` gives each joint the order
``check`` advises (:func:`eulerfilter.repair.advise_order`): a joint that wobbles over 5
degrees or winds after the repair takes the order whose repaired curve shows least; one near
gimbal lock that shows nothing, an order that keeps the middle angle at least
``ADVICE_GAIN_DEG`` farther from lock and shows nothing either. A joint named by a
``JOINT=ORDER`` entry takes that order instead. Every rotation is kept; the CHANNELS line and
the values change.

For a USD file the same options name three-axis rotate ops by their prim (an exact prim path
or name, else a glob over either): :meth:`Reorder.for_ops`; ``xformOp:rotateZXY`` becomes
``xformOp:rotateXZY`` (see :func:`eulerfilter.usd.reorder_layer`).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

from .limits import glob_matcher

if TYPE_CHECKING:
    from ..bvh import Joint, JointReport
    from ..usd.report import OpReport

__all__ = ["Reorder", "add_reorder_option", "reorder_entry", "reorder_from_args"]


def reorder_entry(text: str) -> tuple[str, str]:
    """Argument type of ``--reorder``: ``auto`` or ``JOINT=ORDER``.

    Examples
    --------
    >>> reorder_entry("auto"), reorder_entry("*UpperArm*=xzy")
    (('*', 'auto'), ('*UpperArm*', 'XZY'))
    >>> reorder_entry("Hips")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected auto or JOINT=ORDER (ORDER one of XYZ, XZY, YXZ, \
YZX, ZXY, ZYX), got 'Hips'
    """
    from ..bvh import bvh_order  # here, not above: building the parser must not load bvh

    if text.strip().lower() == "auto":
        return ("*", "auto")
    name, sep, order = text.rpartition("=")
    problem = argparse.ArgumentTypeError(
        "expected auto or JOINT=ORDER (ORDER one of XYZ, XZY, YXZ, YZX, ZXY, ZYX), "
        f"got {text!r}")
    if not sep or not name:
        raise problem
    try:
        return (name, bvh_order(order.strip()))
    except ValueError:
        raise problem from None


@dataclass(frozen=True)
class Reorder:
    """What ``--reorder`` asks, resolved per file by :meth:`orders_for`.

    Attributes
    ----------
    entries : tuple of (str, str)
        ``(joint name or glob, order)`` in command-line order.
    auto : bool
        ``--reorder auto`` was given.
    """

    entries: tuple[tuple[str, str], ...] = ()
    auto: bool = False

    def named(self, joints: Iterable[Joint]) -> dict[str, str]:
        """Joint name -> order of the ``JOINT=ORDER`` entries (exact name, else first glob).

        Only joints with three rotation channels take an order.

        Examples
        --------
        >>> from types import SimpleNamespace as J
        >>> joints = [J(name="LeftArm", seq="ZXY"), J(name="RightArm", seq="ZXY"),
        ...           J(name="Hips", seq=None)]
        >>> Reorder((("*Arm", "XZY"), ("RightArm", "YZX"))).named(joints)
        {'LeftArm': 'XZY', 'RightArm': 'YZX'}
        """
        exact: dict[str, str] = {}
        globs = []
        for pattern, order in self.entries:
            exact.setdefault(pattern, order)
            if any(c in pattern for c in "*?["):
                globs.append((glob_matcher(pattern), order))
        found = {}
        for joint in joints:
            if joint.seq is None:
                continue
            if joint.name in exact:
                found[joint.name] = exact[joint.name]
                continue
            for match, order in globs:
                if match(joint.name):
                    found[joint.name] = order
                    break
        return found

    def unmatched(self, joints: Iterable[Joint]) -> tuple[str, ...]:
        """Return the ``JOINT=ORDER`` patterns that match no joint with three rotation channels.

        Examples
        --------
        >>> from types import SimpleNamespace as J
        >>> Reorder((("*arm", "XZY"), ("Hips", "YZX"))).unmatched([J(name="Hips", seq="ZYX")])
        ('*arm',)
        """
        return tuple(pattern for pattern, order in self.entries
                     if not Reorder(((pattern, order),)).named(joints))

    def for_ops(self, ops: Iterable[OpReport]) -> tuple[dict[str, str], tuple[str, ...]]:
        """USD: attribute path -> new order, and the ``JOINT=ORDER`` patterns matching no op.

        ``ops``: the :class:`~eulerfilter.usd.OpReport` of a check without reordering. Only
        three-axis rotate ops take an order; ``auto`` gives each advised op its advice. A
        pattern names a prim: its exact path or name, else a glob over either (the first
        entry that matches wins).

        Examples
        --------
        >>> from types import SimpleNamespace as Op
        >>> ops = [Op(attribute="/Rig/Arm.xformOp:rotateZXY", seq="zxy", advised=True,
        ...           advice=("xzy", 80.0)),
        ...        Op(attribute="/Rig/Box.xformOp:rotateXYZ", seq="xyz", advised=False,
        ...           advice=None)]
        >>> Reorder(auto=True).for_ops(ops)
        ({'/Rig/Arm.xformOp:rotateZXY': 'XZY'}, ())
        >>> Reorder((("B*", "YZX"), ("Leg", "XZY"))).for_ops(ops)
        ({'/Rig/Box.xformOp:rotateXYZ': 'YZX'}, ('Leg',))
        """
        ops = [op for op in ops if op.seq is not None]
        found = {}
        if self.auto:
            found = {op.attribute: cast("tuple[str, float]", op.advice)[0].upper() for op in ops
                     if op.advised}  # an advised op has its advice
        globs = [(pattern, glob_matcher(pattern), order) for pattern, order in self.entries
                 if any(c in pattern for c in "*?[")]
        used: set[str] = set()
        for op in ops:
            prim = op.attribute.rpartition(".")[0]
            names = (prim, prim.rpartition("/")[2])
            exact = [(p, o) for p, o in self.entries if p in names]
            matched = exact + [(p, o) for p, match, o in globs if any(map(match, names))]
            used.update(p for p, _ in matched)
            if matched:
                found[op.attribute] = matched[0][1]
        return found, tuple(p for p, _ in self.entries if p not in used)

    def orders_for(self, joints: Iterable[Joint],
                   reports: Iterable[JointReport] | None = None) -> dict[str, str]:
        """Joint name -> new order: ``auto`` from ``reports`` (advised joints), then the entries.

        ``reports``: the :class:`~eulerfilter.bvh.JointReport` of a repair without
        reordering (needed for ``auto`` only).
        """
        found = {}
        if self.auto and reports is not None:
            # An advised joint has its advice.
            found = {r.name: cast("tuple[str, float]", r.advice)[0] for r in reports if r.advised}
        found.update(self.named(joints))
        return found


def add_reorder_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--reorder auto|JOINT=ORDER`` (repeatable) to a ``fix``, ``check`` or ``plot`` parser.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_reorder_option(parser)
    >>> reorder_from_args(parser.parse_args(["--reorder", "auto", "--reorder", "Hips=YZX"]))
    Reorder(entries=(('Hips', 'YZX'),), auto=True)
    """
    parser.add_argument(
        "--reorder", action="append", type=reorder_entry, metavar="auto|JOINT=ORDER",
        help="give BVH joints (USD: three-axis rotate ops) another rotation order, keeping "
        "every rotation: auto (each joint near gimbal lock, winding or wobbling takes the "
        "order check advises) or JOINT=ORDER (a name or glob, e.g. '*UpperArm*=XZY'; for USD "
        "a prim path or name; repeatable)",
    )


def reorder_from_args(args: argparse.Namespace) -> Reorder | None:
    """Return the :class:`Reorder` of ``--reorder`` (None if not given)."""
    given = getattr(args, "reorder", None)
    if not given:
        return None
    auto = any(order == "auto" for _, order in given)
    return Reorder(tuple(entry for entry in given if entry[1] != "auto"), auto)
