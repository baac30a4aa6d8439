r"""Joint limits for ``fix`` and ``check``: the ``--limits FILE`` TOML file and ``--range``.

The file holds one table per joint name or glob pattern, and in it one ``[low, high]`` pair
of degrees per rotation channel, named as in the BVH file (``Xrotation``) or by its axis
(``X``), in any case::

    ["LeftKnee"]                # quote names with dots or spaces
    Xrotation = [-10, 170]
    Zrotation = [-15, 15]

    ["*UpLeg"]                  # fnmatch glob: * ? [seq], case-sensitive
    X = [-120, 45]
    Z = [-inf, 90]              # inf: no limit on that side

A joint takes the table of its exact name if there is one, otherwise the first glob (in
file order) that matches it; tables are not merged. ``--range LOW:HIGH`` limits every
rotation channel of every joint; where the joint's table names a channel, the table wins.
A channel the joint does not have is ignored (a glob may match joints with fewer channels).
"""

from __future__ import annotations

import argparse
import fnmatch
import math
import re
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..fileio import MAX_LIMITS_BYTES, read_regular

if TYPE_CHECKING:
    from ..bvh import Joint

__all__ = ["Limits", "LimitsFileError", "add_limit_options", "limit_range", "read_limits"]

_MAX_DEGREES = 1e8  # the library's bound on angles and limits
_AXES = ("X", "Y", "Z")


#: One joint's limits: ``(axis, low, high)`` per limited channel, in degrees.
_Entries = tuple[tuple[str, float, float], ...]
#: What Limits looks names up in: exact names, and the globs compiled, in file order.
_Lookup = tuple[dict[str, _Entries], tuple[tuple[Callable[[str], bool], _Entries], ...]]

class LimitsFileError(ValueError):
    """A limits file that cannot be used: the message names the file and the key."""


@dataclass(frozen=True)
class Limits:
    """Limits from a file and ``--range``, resolved per joint by :meth:`for_joints`.

    Attributes
    ----------
    tables : tuple of (str, tuple of (str, float, float))
        Per joint name or glob, in file order: ``(axis, low, high)`` per named channel.
    default : tuple of (float, float) or None
        ``--range LOW:HIGH`` for every rotation channel not named by the joint's table.
    """

    tables: tuple[tuple[str, tuple[tuple[str, float, float], ...]], ...] = ()
    default: tuple[float, float] | None = None

    def __reduce__(self) -> tuple[type[Limits], tuple[Any, ...]]:
        # Only the tables cross to a worker process; the compiled globs are made there.
        return (Limits, (self.tables, self.default))

    def _lookup(self) -> _Lookup:
        """Exact names (first wins) and the globs compiled once, in file order (cached)."""
        cached = self.__dict__.get("_compiled")
        if cached is None:
            exact: dict[str, _Entries] = {}
            globs = []
            for pattern, entries in self.tables:
                exact.setdefault(pattern, entries)
                if any(c in pattern for c in "*?["):
                    # fnmatch caches 32,768 patterns only: past that it compiled every one
                    # again for every name (50,000 globs took minutes); made once here.
                    globs.append((glob_matcher(pattern), entries))
            cached = (exact, tuple(globs))
            object.__setattr__(self, "_compiled", cached)
        return cached

    def table_for(self, name: str) -> _Entries:
        """Return the ``(axis, low, high)`` entries of joint ``name`` (exact, else first glob).

        Examples
        --------
        >>> limits = Limits((("*Arm", (("X", -90.0, 90.0),)), ("LeftArm", (("Z", 0.0, 1.0),))))
        >>> limits.table_for("LeftArm"), limits.table_for("RightArm"), limits.table_for("Hip")
        ((('Z', 0.0, 1.0),), (('X', -90.0, 90.0),), ())
        """
        exact, globs = self._lookup()
        if name in exact:
            return exact[name]
        for match, entries in globs:
            if match(name):
                return entries
        return ()

    def unmatched(self, joints: Iterable[Joint]) -> tuple[str, ...]:
        """Return the joint names and globs of the file that match no joint (typos, a glob's case).

        Examples
        --------
        >>> from types import SimpleNamespace as Joint
        >>> limits = Limits((("*knee", (("X", 0.0, 1.0),)), ("*Knee", (("X", 0.0, 1.0),))))
        >>> limits.unmatched([Joint(name="LeftKnee"), Joint(name="Hips")])
        ('*knee',)
        """
        names = [joint.name for joint in joints]
        present = set(names)
        _, globs = self._lookup()  # compiled once, in file order, one per glob table
        matchers = iter(globs)
        missing = []
        for pattern, _ in self.tables:
            if any(c in pattern for c in "*?["):
                match = next(matchers)[0]
                if pattern in present or any(match(name) for name in names):
                    continue
            elif pattern in present:
                continue
            missing.append(pattern)
        return tuple(missing)

    def for_joints(self, joints: Iterable[Joint]) -> dict[str, list[list[float] | None]]:
        r"""Map joint name to ``[low, high]`` per rotation channel, channel order.

        Parameters
        ----------
        joints : iterable of eulerfilter.bvh.Joint
            The motion's joints; those without rotation channels or without any limit are
            left out.

        Returns
        -------
        dict
            What :func:`eulerfilter.bvh.repair` takes as ``limits=``.

        Examples
        --------
        >>> from eulerfilter.bvh import parse_bvh
        >>> motion = parse_bvh("HIERARCHY\nROOT Knee\n{\n OFFSET 0 0 0\n"
        ...     " CHANNELS 3 Zrotation Xrotation Yrotation\n}\nMOTION\nFrames: 1\n"
        ...     "Frame Time: 0.1\n0 10 0\n")
        >>> Limits((("Knee", (("X", -10.0, 170.0),)),), (-180.0, 180.0)).for_joints(
        ...     motion.joints)
        {'Knee': [[-180.0, 180.0], [-10.0, 170.0], [-180.0, 180.0]]}
        """
        found = {}
        for joint in joints:
            rotations = set(joint.rotation_columns)
            axes = [channel[0] for channel, column in zip(joint.channels, joint.columns,
                                                          strict=True) if column in rotations]
            if not axes:
                continue
            named = {axis: (low, high) for axis, low, high in self.table_for(joint.name)}
            rows = [named.get(axis, self.default) for axis in axes]
            if any(row is not None for row in rows):
                found[joint.name] = [None if row is None else list(row) for row in rows]
        return found


def glob_matcher(pattern: str) -> Callable[[str], bool]:
    """Return ``match(name) -> bool``, :func:`fnmatch.fnmatchcase` for one glob, made once.

    A glob of text and ``*`` only (the usual kind) needs no regular expression: its pieces
    are found in order; ``?`` and ``[...]`` are compiled once through :func:`fnmatch.translate`.

    Examples
    --------
    >>> match = glob_matcher("Left*Arm*")
    >>> match("LeftForeArm"), match("LeftArmRoll"), match("RightArm")
    (True, True, False)
    >>> glob_matcher("Spine[12]")("Spine2")
    True
    """
    if "?" in pattern or "[" in pattern:
        compiled = re.compile(fnmatch.translate(pattern)).match
        return lambda name: compiled(name) is not None
    head, *middle, tail = pattern.split("*")

    def match(name: str) -> bool:
        end = len(name) - len(tail)
        if end < len(head) or not name.startswith(head) or not name.endswith(tail):
            return False
        position = len(head)
        for piece in middle:
            found = name.find(piece, position, end)
            if found < 0:
                return False
            position = found + len(piece)
        return True

    return match


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LimitsFileError(f"{where}: expected a number of degrees, got {value!r}")
    number = float(value)
    if math.isnan(number) or (math.isfinite(number) and abs(number) > _MAX_DEGREES):
        raise LimitsFileError(
            f"{where}: expected degrees within +-{_MAX_DEGREES:g} (or +-inf), got {value!r}"
        )
    return number


def _pair(value: object, where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise LimitsFileError(f"{where}: expected [low, high] in degrees, got {value!r}")
    low = _number(value[0], where)
    high = _number(value[1], where)
    if low == math.inf or high == -math.inf:
        raise LimitsFileError(f"{where}: expected low < inf and high > -inf, got {value!r}")
    if low > high:
        raise LimitsFileError(f"{where}: expected low <= high, got {value!r}")
    return low, high


def _axis(key: str, where: str) -> str:
    text = key.strip()
    spelled = text[:1].upper() + text[1:].lower()
    if spelled in _AXES or (spelled[:1] in _AXES and spelled[1:] == "rotation"):
        return spelled[0]
    raise LimitsFileError(
        f"{where}: unknown channel {key!r} (expected Xrotation, Yrotation, Zrotation or "
        "X, Y, Z)"
    )


def parse_limits(text: str, source: str) -> Limits:
    r"""Read limits from TOML text; ``source`` names the file in messages.

    Examples
    --------
    >>> parse_limits('["*Knee"]\nXrotation = [-10, 170]\n', "limits.toml").tables
    (('*Knee', (('X', -10.0, 170.0),)),)
    >>> parse_limits('[Knee]\nX = [170, -10]\n', "limits.toml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    eulerfilter.commands.limits.LimitsFileError: limits.toml: Knee.X: expected low <= high, ...
    """
    # Here, not above: the TOML parser loads when a limits file is read, not for --help.
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib

    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise LimitsFileError(f"{source}: not a valid TOML file: {error}") from None
    except RecursionError:
        raise LimitsFileError(f"{source}: not a valid TOML file: its arrays or tables are "
                              "nested too deeply") from None
    tables = []
    for name, table in document.items():
        if not isinstance(table, dict):
            raise LimitsFileError(
                f"{source}: {name}: expected a table of channel = [low, high] "
                f"(write [\"{name}\"] above its channels), got {table!r}"
            )
        entries = {}
        for key, value in table.items():
            where = f"{source}: {name}.{key}"
            if isinstance(value, dict):
                raise LimitsFileError(
                    f"{where}: expected [low, high]; quote joint names that hold a dot "
                    f"([\"{name}.{key}\"])"
                )
            axis = _axis(key, where)
            if axis in entries:
                raise LimitsFileError(f"{where}: the {axis} channel is limited twice")
            entries[axis] = _pair(value, where)
        tables.append((name, tuple((axis, *pair) for axis, pair in entries.items())))
    return Limits(tuple(tables))


def read_limits(path: str, default: tuple[float, float] | None = None) -> Limits:
    """Read a limits file (see the module docs); :class:`LimitsFileError` if it is bad.

    Examples
    --------
    >>> read_limits("missing.toml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    eulerfilter.commands.limits.LimitsFileError: missing.toml: cannot read the limits file: ...
    """
    try:
        data = read_regular(path, MAX_LIMITS_BYTES)  # never /dev/zero, never a FIFO
    except OSError as error:
        reason = error.strerror or str(error)
        raise LimitsFileError(f"{path}: cannot read the limits file: {reason}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise LimitsFileError(f"{path}: not a valid TOML file: not UTF-8 ({error})") from None
    limits = parse_limits(text, path)
    return Limits(limits.tables, default)


def limit_range(text: str) -> tuple[float, float]:
    """Argument type of ``--range``: ``LOW:HIGH`` degrees, ``LOW <= HIGH``.

    Examples
    --------
    >>> limit_range("-180:180")
    (-180.0, 180.0)
    >>> limit_range("0:inf")
    (0.0, inf)
    >>> limit_range("180")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected LOW:HIGH in degrees with LOW <= HIGH, got '180'
    """
    from .tables import _NUMBER  # here, not above: building the parser must not load tables

    parts = text.split(":")
    problem = argparse.ArgumentTypeError(
        f"expected LOW:HIGH in degrees with LOW <= HIGH, got {text!r}"
    )
    if len(parts) != 2 or not all(_NUMBER.match(part) for part in parts):
        raise problem  # (ASCII digits only, no "1_0": what the CSV reader takes)
    try:
        low, high = (float(part) for part in parts)
    except ValueError:
        raise problem from None
    # inf is "no limit on that side", as in a limits file; NaN and the wrong infinity are not.
    if math.isnan(low) or math.isnan(high) or low > high or low == math.inf or high == -math.inf:
        raise problem
    if any(math.isfinite(v) and abs(v) > _MAX_DEGREES for v in (low, high)):
        raise problem
    return low, high


# ``--range -180:180``: argparse takes a word that starts with "-" for an option unless it
# looks like a negative number; a LOW:HIGH pair with a negative LOW does too.
_NEGATIVE = re.compile(r"^-\d+$|^-\d*\.\d+$|^-(?:inf|[\d.eE+-]*):[-+]?(?:inf|[\d.eE+-]*)$")


def add_limit_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--limits FILE`` and ``--range LOW:HIGH`` to a ``fix`` or ``check`` parser.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_limit_options(parser)
    >>> args = parser.parse_args(["--range", "-180:180"])
    >>> args.limits, args.range
    (None, (-180.0, 180.0))
    """
    parser.add_argument(
        "--limits", metavar="FILE",
        help="joint limits, TOML: per joint name or glob, per rotation channel [low, high] "
        "degrees; each joint's curve becomes the best one inside them",
    )
    parser.add_argument(
        "--range", type=limit_range, metavar="LOW:HIGH",
        help="limit every rotation channel to [LOW, HIGH] degrees (-180:180 stops a joint "
        "hovering near gimbal lock from winding, but brings back the wraps of a spinning "
        "root: name such joints in --limits instead); --limits wins where it names a channel",
    )
    if hasattr(parser, "_negative_number_matcher"):
        parser._negative_number_matcher = _NEGATIVE


def limits_from_args(args: argparse.Namespace) -> Limits | None:
    """Return the :class:`Limits` of ``--limits`` and ``--range`` (None if neither given).

    Raises :class:`LimitsFileError` for a bad file (the caller's usage error).

    Examples
    --------
    >>> limits_from_args(argparse.Namespace(limits=None, range=(-180.0, 180.0)))
    Limits(tables=(), default=(-180.0, 180.0))
    """
    path = getattr(args, "limits", None)
    default = getattr(args, "range", None)
    if path is None:
        return None if default is None else Limits((), default)
    return read_limits(path, default)
