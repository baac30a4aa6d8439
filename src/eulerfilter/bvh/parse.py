"""Read BVH text: the hierarchy, the ``MOTION`` header and the frame table.

Accepted: any CHANNELS layout (positions on any joint, one to three rotation channels in any
order, different orders per joint), CRLF or LF, tabs or spaces, ``Frames:`` and
``Frame Time:`` with any whitespace, numbers such as ``.0083333``, ``5.`` or ``5.1072e-06``,
a UTF-8 byte-order mark. Everything else raises :class:`BvhError` with the file and line.

Words are separated by ASCII whitespace and numbers are ASCII (``1_0`` and other scripts'
digits are refused, although Python's ``float`` reads them); the hierarchy may nest to any
depth (no recursion); a ``Frames:`` count one off is read with a warning
(:attr:`Motion.warnings`) unless ``strict=True``.

Both parts have a fast path and a reference grammar. A plainly laid out hierarchy is read
with one regular expression per construct, and the frame table by numpy's C reader when it is
plain (one frame per line); at any doubt the token grammar (hierarchy) or the line-by-line
pass (frames) decides, and names the exact line of a problem.
"""

from __future__ import annotations

import io
import math
import os
import re
from dataclasses import dataclass
from typing import cast

import numpy as np

from ..checks import MAX_ANGLE
from ..fileio import MAX_MOTION_BYTES, read_regular
from .channels import CHANNEL_NAMES, channels_to_seq
from .errors import BvhError
from .model import Joint, Motion

#: One number token: optional sign, digits with an optional dot (or a leading dot), exponent.
#: ASCII only: Python's ``float`` would also read ``1_0`` and other scripts' digits.
NUMBER = re.compile(rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NUMBER_TEXT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z", re.ASCII)
_FRAMES = re.compile(r"\s*frames\s*:\s*(\S*)\s*\Z", re.IGNORECASE | re.ASCII)
_FRAME_TIME = re.compile(r"\s*frame\s+time\s*:\s*(\S*)\s*\Z", re.IGNORECASE | re.ASCII)
_BOM = b"\xef\xbb\xbf"
_COUNT = re.compile(r"[0-9]+\Z", re.ASCII)
_MAX_COUNT_DIGITS = 18
# A line whose only word is MOTION (any case), for the end of the hierarchy.
_MOTION_LINE = re.compile(
    rb"^[ \t\r\x0b\x0c]*MOTION[ \t\r\x0b\x0c]*$", re.MULTILINE | re.IGNORECASE
)
_SHOWN_CHARS = 60
# Words that end a CHANNELS list early (its count overstates it).
_BLOCK_WORDS = {"JOINT", "END", "}", "{", "OFFSET", "CHANNELS", "ROOT"}
_CHANNEL_LOOKUP = CHANNEL_NAMES

# Bytes of a plain frame table, for numpy's reader: digits, sign, dot, exponent, space, tab,
# line ends. Anything else (a lone CR, form feeds, letters) goes to the line-by-line pass.
_ALLOWED_BYTES = b"0123456789+-.eE \t\r\n"


def read_bvh(path: str | os.PathLike[str], *, strict: bool = False) -> Motion:
    r"""Read a BVH file.

    Parameters
    ----------
    path : str or os.PathLike
        The file; it is read as bytes, so line endings and every byte are kept.
    strict : bool, optional
        Refuse a ``Frames:`` count that is off by one (see :func:`parse_bvh`).

    Returns
    -------
    Motion
        Hierarchy, frame table (degrees for rotations, as in the file) and original bytes.

    Raises
    ------
    BvhError
        For a malformed file, naming the file and line.
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "one.bvh"
    >>> _ = path.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
    ...                     " CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
    ...                     "MOTION\nFrames: 1\nFrame Time: 0.01\n10 20 30\n")
    >>> read_bvh(path).joints[0].seq
    'ZXY'
    """
    data = read_regular(path, MAX_MOTION_BYTES)  # a FIFO or device is refused, never read
    return parse_bvh(data, source=os.fspath(path), strict=strict)


def parse_bvh(text: str | bytes, source: str = "<string>", *, strict: bool = False) -> Motion:
    r"""Parse BVH text.

    Parameters
    ----------
    text : str or bytes
        The whole file. ``str`` is encoded as UTF-8 (lone surrogates from
        ``surrogateescape`` decoding turn back into their bytes).
    source : str, optional
        Name used in error messages and kept as :attr:`Motion.source`.
    strict : bool, optional
        Some exporters write a ``Frames:`` count one more or one less than the frame lines
        present. By default the frames present are read and :attr:`Motion.warnings` says so
        (nothing is printed); ``strict=True`` makes that an error. A count off by more is
        always an error (a truncated file).

    Returns
    -------
    Motion
        Each joint's ``seq`` follows its CHANNELS: ``Zrotation Xrotation Yrotation`` is
        ``"ZXY"``, ``R = Rz(a) @ Rx(b) @ Ry(c)`` with angles in channel order (uppercase =
        intrinsic); None for fewer than three rotation channels.

    Raises
    ------
    BvhError
        For a malformed file: its message names ``source`` and the 1-based line.

    Examples
    --------
    >>> motion = parse_bvh(
    ...     "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
    ...     "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    ...     "\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\n"
    ...     "MOTION\nFrames: 2\nFrame Time: .0083333\n"
    ...     "0 0 0 170 0 0\n0 0 0 -175 0 5.1072e-06\n")
    >>> motion.frame_count, motion.joints[0].seq, motion.joints[0].rotation_columns
    (2, 'ZYX', (3, 4, 5))
    >>> motion.values[1]
    array([ 0.0000e+00,  0.0000e+00,  0.0000e+00, -1.7500e+02,  0.0000e+00,  5.1072e-06])

    A ``Frames:`` count off by one is a warning unless ``strict``:

    >>> short = parse_bvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\n"
    ...                   "MOTION\nFrames: 3\nFrame Time: 0.1\n1\n2\n", source="a.bvh")
    >>> short.frame_count, short.warnings
    (2, ("a.bvh:8: 'Frames:' declares 3 frames but the file has 2; the 2 present are read",))
    """
    if isinstance(text, str):
        data = text.encode("utf-8", "surrogateescape")
    elif isinstance(text, (bytes, bytearray, memoryview)):
        data = bytes(text)
    else:
        raise TypeError(f"text: expected str or bytes, got {type(text).__name__}")
    source = os.fspath(source)
    if not isinstance(source, str):
        raise TypeError(f"source: expected a str or path, got {type(source).__name__}")
    if not isinstance(strict, bool):
        raise TypeError(f"strict: expected True or False, got {type(strict).__name__}")
    header = _Header(data, source)
    joints, channel_count = header.hierarchy()
    declared, frames_line, frame_time, data_start, data_line = header.motion()
    values, spans, lines = _parse_frames(
        data, data_start, data_line, channel_count, declared, source, strict
    )
    warnings: tuple[str, ...] = ()
    if len(values) != declared:
        warnings = (
            f"{source}:{frames_line}: 'Frames:' declares {declared} frames but the file has "
            f"{len(values)}; the {len(values)} present are read",
        )
    _check_rotation_range(values, joints, lines, source)
    values.flags.writeable = False
    return Motion(
        joints=tuple(joints),
        values=values,
        frame_time=frame_time,
        source=source,
        data=data,
        data_start=data_start,
        frame_spans=spans,
        frame_lines=lines,
        warnings=warnings,
    )


@dataclass
class _OpenJoint:
    """A ROOT/JOINT block being read: what its lines have given so far."""

    name: str
    index: int
    parent: int | None
    line: int
    offset: tuple[float, float, float] | None = None
    channels: tuple[str, ...] | None = None
    columns: tuple[int, ...] = ()
    end_site: tuple[float, float, float] | None = None


def _finished(joint: _OpenJoint, line: int, layouts: dict) -> Joint:
    """Return the :class:`Joint` of a closed block (both parsers end here).

    ``layouts`` caches the rotation positions and sequence of each CHANNELS layout: the same
    line repeats over a skeleton, so it is derived once.
    """
    channels = joint.channels or ()
    known = layouts.get(channels)
    if known is None:
        rotations = tuple(i for i, c in enumerate(channels) if c.endswith("rotation"))
        known = layouts[channels] = (rotations, channels_to_seq(channels))
    rotations, seq = known
    first = joint.columns[0] if joint.columns else 0
    return Joint(
        name=joint.name,
        index=joint.index,
        parent=joint.parent,
        offset=cast("tuple[float, float, float]", joint.offset),  # '}' checked it is set
        channels=channels,
        columns=joint.columns,
        rotation_columns=tuple(first + i for i in rotations),
        seq=seq,
        end_site=joint.end_site,
        line=line,
    )


class _Header:
    """Line-by-line reader for everything before the frame table."""

    def __init__(self, data: bytes, source: str, fast: bool = True):
        self.data = data
        self.source = source
        self.fast = fast  # try _fast_hierarchy first (False: the token grammar only)
        self.pos = len(_BOM) if data.startswith(_BOM) else 0
        self.line = 0  # 1-based number of the last line read
        self.tokens: list[tuple[str, int]] = []
        self.index = 0
        self.layouts: dict[tuple[str, ...], tuple[tuple[int, ...], str | None]] = {}

    def error(self, message: str, line: int | None = None) -> BvhError:
        line = self.line if line is None else line
        return BvhError(message, path=self.source, line=max(line, 1))

    def next_line(self) -> bytes | None:
        """Return the next line's bytes (without the newline), or None at the end."""
        if self.pos >= len(self.data):
            return None
        end = self.data.find(b"\n", self.pos)
        end = len(self.data) if end < 0 else end
        raw = self.data[self.pos : end]
        self.pos = end + 1
        self.line += 1
        return raw

    # -- the hierarchy -------------------------------------------------------------------------
    def hierarchy(self) -> tuple[list[Joint], int]:
        """Tokenise up to the MOTION line, then parse the joints."""
        while True:  # the first word must be HIERARCHY
            raw = self.next_line()
            if raw is None:
                raise self.error("not a BVH file (no HIERARCHY): the file is empty", 1)
            if raw.split():
                break
        first = raw.split()[0].decode("utf-8", "surrogateescape")
        if first.upper() != "HIERARCHY":
            raise self.error(f"not a BVH file (no HIERARCHY): it starts with {_shown(first)}")
        self.pos -= len(raw) + 1
        self.line -= 1
        found = _MOTION_LINE.search(self.data, self.pos)
        if found is None:
            lines = self.data[self.pos :].split(b"\n")
            self.line += len(lines) - (lines[-1] == b"")
            self.motion_line = self.line
            raise self.error("no MOTION section: the file ends inside the hierarchy")
        fast = None
        if self.fast:
            fast = _fast_hierarchy(self.data, self.pos, found.start(), self.line + 1)
        header = self.data[self.pos : found.start()].split(b"\n")
        if header[-1] == b"":
            header.pop()  # the MOTION line starts after the newline
        if fast is None:
            # ASCII whitespace separates words (as in the frame table); names keep any other
            # byte, undecodable ones as surrogates.
            self.tokens = [
                (word.decode("utf-8", "surrogateescape"), number)
                for number, raw in enumerate(header, start=self.line + 1)
                for word in raw.split()
            ]
        self.line += len(header) + 1
        self.motion_line = self.line
        end = self.data.find(b"\n", found.start())
        self.pos = len(self.data) if end < 0 else end + 1
        if fast is not None:
            return fast
        self.index = 1
        self.joints: list[Joint | None] = []
        self.columns = 0
        while self.index < len(self.tokens):
            word, line = self.take()
            if word.upper() != "ROOT":
                raise self.error(f"expected 'ROOT' or 'MOTION', got {_shown(word)}", line)
            self.root(line)
        if not self.joints:
            raise self.error("the hierarchy has no ROOT joint", self.motion_line)
        if self.columns == 0:
            raise self.error("the hierarchy declares no channels", self.motion_line)
        return cast("list[Joint]", self.joints), self.columns  # each slot filled by root()

    def take(self) -> tuple[str, int]:
        if self.index >= len(self.tokens):
            raise self.error("the hierarchy ends too early (a '}' is missing)", self.motion_line)
        token = self.tokens[self.index]
        self.index += 1
        return token

    def expect(self, expected: str, context: str) -> int:
        word, line = self.take()
        if word.upper() != expected.upper():
            raise self.error(f"expected {expected!r} {context}, got {_shown(word)}", line)
        return line

    def offset(self, whose: str, name: str) -> tuple[float, float, float]:
        """Read three finite numbers: the OFFSET of ``whose`` joint ``name``."""
        if self.index + 3 > len(self.tokens):
            self.index = len(self.tokens)
            self.take()  # raises: the hierarchy ends too early
        words = self.tokens[self.index : self.index + 3]
        self.index += 3
        (x, _), (y, _), (z, _) = words
        match = _NUMBER_TEXT.match
        if match(x) and match(y) and match(z):
            values = (float(x), float(y), float(z))
            if math.isfinite(values[0] + values[1] + values[2]) or all(
                math.isfinite(v) for v in values
            ):
                return values
        where = f"in the OFFSET of {whose} {_shown(name)}"
        for word, line in words:
            if not _NUMBER_TEXT.match(word):
                raise self.error(f"expected a number {where}, got {_shown(word)}", line)
            if not math.isfinite(float(word)):
                raise self.error(f"expected a finite number {where}, got {_shown(word)}", line)
        raise AssertionError("unreachable")  # pragma: no cover

    def open_joint(self, parent: int | None, line: int) -> _OpenJoint:
        """Read a joint's name and ``{`` (the ROOT/JOINT keyword is already taken)."""
        tokens, start = self.tokens, self.index
        end = start
        while end < len(tokens) and tokens[end][1] == line and tokens[end][0] != "{":
            end += 1
        if end == start:
            raise self.error("a joint has no name", line)
        name = tokens[start][0] if end == start + 1 else " ".join(w for w, _ in tokens[start:end])
        self.index = end
        if end < len(tokens) and tokens[end][0] == "{":
            self.index += 1
        else:
            self.expect("{", f"after joint {_shown(name)}")
        index = len(self.joints)
        self.joints.append(None)  # pre-order index; filled in once the block is read
        return _OpenJoint(name, index, parent, line)

    def root(self, line: int) -> None:
        """Parse one ROOT block with an explicit stack: any depth, no recursion."""
        stack = [self.open_joint(None, line)]
        tokens = self.tokens
        while stack:
            joint = stack[-1]
            if self.index >= len(tokens):
                self.take()  # raises: a '}' is missing
            word, word_line = tokens[self.index]
            self.index += 1
            keyword = word.upper()
            if keyword == "}":
                self.close_joint(stack.pop())
            elif keyword == "OFFSET":
                if joint.offset is not None:
                    raise self.error(f"joint {_shown(joint.name)} has a second OFFSET", word_line)
                joint.offset = self.offset("joint", joint.name)
            elif keyword == "CHANNELS":
                if joint.channels is not None:
                    raise self.error(f"joint {_shown(joint.name)} has a second CHANNELS",
                                     word_line)
                joint.channels = self.channels(joint.name, word_line)
                joint.columns = tuple(range(self.columns, self.columns + len(joint.channels)))
                self.columns += len(joint.channels)
            elif keyword == "JOINT":
                stack.append(self.open_joint(joint.index, word_line))
            elif keyword == "END":
                self.expect("Site", "after 'End'")
                if joint.end_site is not None:
                    raise self.error(f"joint {_shown(joint.name)} has a second End Site",
                                     word_line)
                self.expect("{", "after 'End Site'")
                self.expect("OFFSET", "in End Site")
                joint.end_site = self.offset("the End Site of", joint.name)
                self.expect("}", "to close End Site")
            else:
                raise self.error(
                    f"unexpected {_shown(word)} in joint {_shown(joint.name)} "
                    "(expected OFFSET, CHANNELS, JOINT, End Site or '}')",
                    word_line,
                )

    def close_joint(self, joint: _OpenJoint) -> None:
        if joint.offset is None:
            raise self.error(f"joint {_shown(joint.name)} has no OFFSET", joint.line)
        self.joints[joint.index] = _finished(joint, joint.line, self.layouts)

    def channels(self, joint_name: str, line: int) -> tuple[str, ...]:
        word, count_line = self.take()
        count = _whole_number(word)
        if count is None:
            raise self.error(
                f"expected the number of channels of {_shown(joint_name)}, got {_shown(word)}",
                line,
            )
        words = self.tokens[self.index : self.index + min(count, 6)]
        names = [_CHANNEL_LOOKUP.get(w.lower()) for w, _ in words]
        if len(words) == count and None not in names and len(set(names)) == count:
            self.index += count
            return cast("tuple[str, ...]", tuple(names))  # None is not in names
        # Something is wrong: find what, in list order.
        channels: list[str] = []
        name = _shown(joint_name)
        for word_, word_line in words + [("", line)] * (count > 6):
            if word_.upper() in _BLOCK_WORDS or len(channels) == 6 or not word_:
                # No joint has more than the six channel names: the count overstates the list.
                raise self.error(
                    f"CHANNELS of {name} declares {_shown(word, quote=False)} channels but "
                    f"lists {len(channels)}",
                    line,
                )
            channel = _CHANNEL_LOOKUP.get(word_.lower())
            if channel is None:
                raise self.error(
                    f"unknown channel {_shown(word_)} in joint {name} (expected one of "
                    f"{', '.join(CHANNEL_NAMES.values())})",
                    word_line,
                )
            if channel in channels:
                raise self.error(f"channel {channel} is listed twice in joint {name}", word_line)
            channels.append(channel)
        raise self.error(  # the list ends with the hierarchy
            f"CHANNELS of {name} declares {_shown(word, quote=False)} channels but lists "
            f"{len(channels)}",
            line,
        )

    # -- the MOTION header ---------------------------------------------------------------------
    def motion(self) -> tuple[int, int, float, int, int]:
        """Read ``Frames:`` and ``Frame Time:``.

        Returns the declared frame count, its line, the frame time, the data offset and the
        data's first line.
        """
        frames_text = self.value_line(_FRAMES, "Frames: <count>")
        frame_count = _whole_number(frames_text)
        if frame_count is None:
            raise self.error(f"expected a whole number of frames, got {_shown(frames_text)}")
        frames_line = self.line
        time_text = self.value_line(_FRAME_TIME, "Frame Time: <seconds>")
        if not _NUMBER_TEXT.match(time_text) or not math.isfinite(float(time_text)):
            raise self.error(f"expected the frame time in seconds, got {_shown(time_text)}")
        frame_time = float(time_text)
        if frame_time < 0:
            raise self.error(f"expected a frame time >= 0, got {_shown(time_text)}")
        return frame_count, frames_line, frame_time, self.pos, self.line + 1

    def value_line(self, pattern: re.Pattern, expected: str) -> str:
        while True:
            raw = self.next_line()
            if raw is None:
                raise self.error(f"expected '{expected}', got the end of the file", self.line + 1)
            if raw.strip():
                break
        text = raw.decode("utf-8", "surrogateescape")
        match = pattern.match(text)
        if match is None:
            raise self.error(f"expected '{expected}', got {_shown(text.strip())}")
        return match.group(1)


_NUM = rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_TRIPLE = _NUM + rb"[ \t]+" + _NUM + rb"[ \t]+" + _NUM
_LINE_END = rb"(?=[ \t\r]*\n)"
_TOKEN_END = rb"(?=[ \t\r\n]|\Z)"
_FAST_HEAD = re.compile(rb"[ \t\r\n]*(?i:HIERARCHY)" + _TOKEN_END)
#: One construct of a plainly laid out hierarchy, each on its own line(s).
_FAST_ITEM = re.compile(
    rb"[ \t\r\n]*(?:"
    rb"(?P<keyword>(?i:ROOT|JOINT))[ \t]+(?P<name>[^ \t\r\n{}][^\r\n{}]*?)[ \t\r]*\n"
    rb"[ \t\r\n]*\{" + _TOKEN_END
    + rb"|(?i:OFFSET)[ \t]+(?P<offset>" + _TRIPLE + rb")" + _LINE_END
    + rb"|(?i:CHANNELS)[ \t]+(?P<count>[0-9])(?P<channels>(?:[ \t]+[A-Za-z]+)*)" + _LINE_END
    + rb"|(?i:END)[ \t]+(?i:SITE)[ \t\r]*\n[ \t\r\n]*\{[ \t\r\n]*(?i:OFFSET)[ \t]+"
    rb"(?P<site>" + _TRIPLE + rb")[ \t\r\n]*\}" + _TOKEN_END
    + rb"|(?P<close>\})" + _TOKEN_END
    + rb")"
)


def _fast_hierarchy(data: bytes, start: int, stop: int, first_line: int):
    """Parse a plainly laid out hierarchy in ``data[start:stop]`` with one regex per construct.

    Plain: each ROOT/JOINT name on its keyword's line and ``{`` on a later one, OFFSET and
    CHANNELS each on one line, ``End Site { OFFSET x y z }``, no duplicates, finite numbers.
    Returns ``(joints, columns)`` exactly as the token grammar of :class:`_Header` would, or
    None at the first doubt (anything else, or anything wrong): the token grammar then decides
    and names the line of a problem. ``first_line`` is the line number of ``data[start]``.
    """
    head = _FAST_HEAD.match(data, start, stop)
    if head is None:
        return None
    pos = head.end()
    stack: list[_OpenJoint] = []
    opened: list[_OpenJoint] = []
    where: list[int] = []  # byte offset of each joint's keyword
    layouts: dict[bytes, tuple] = {}
    columns = 0
    match_item = _FAST_ITEM.match
    while True:
        item = match_item(data, pos, stop)
        if item is None:
            break
        pos = item.end()
        kind = item.lastgroup
        if kind == "name":
            root = item.group("keyword").upper() == b"ROOT"
            if root == bool(stack):
                return None
            name = b" ".join(item.group("name").split()).decode("utf-8", "surrogateescape")
            joint = _OpenJoint(name, len(opened), stack[-1].index if stack else None, 0)
            opened.append(joint)
            where.append(item.start("keyword"))
            stack.append(joint)
        elif not stack:
            return None
        elif kind == "offset":
            values = tuple(float(x) for x in item.group("offset").split())
            if stack[-1].offset is not None or not all(math.isfinite(v) for v in values):
                return None
            stack[-1].offset = cast("tuple[float, float, float]", values)  # the regex: 3
        elif kind == "channels":
            words = item.group("channels")
            known = layouts.get(words)
            if known is None:
                names = tuple(_CHANNEL_LOOKUP.get(w.decode("ascii").lower()) for w in words.split())
                if None in names or len(set(names)) != len(names):
                    return None
                known = layouts[words] = (names, len(names))
            names, count = known
            if stack[-1].channels is not None or int(item.group("count")) != count:
                return None
            stack[-1].channels = names
            stack[-1].columns = tuple(range(columns, columns + count))
            columns += count
        elif kind == "site":
            values = tuple(float(x) for x in item.group("site").split())
            if stack[-1].end_site is not None or not all(math.isfinite(v) for v in values):
                return None
            stack[-1].end_site = cast("tuple[float, float, float]", values)  # the regex: 3
        else:  # "}"
            if stack[-1].offset is None:
                return None
            stack.pop()
    if stack or not opened or columns == 0 or data[pos:stop].strip():
        return None
    newlines = np.flatnonzero(np.frombuffer(data, np.uint8, count=stop - start, offset=start) == 10)
    lines = (first_line + np.searchsorted(newlines, np.array(where) - start)).tolist()
    seq_layouts: dict[tuple[str, ...], tuple] = {}
    joints = [_finished(joint, line, seq_layouts)
              for joint, line in zip(opened, lines, strict=True)]
    return joints, columns


def _whole_number(text: str) -> int | None:
    """Return the value of ASCII digits ``text``; None if not digits or over 18 of them.

    Python's ``int`` refuses strings of more than 4300 digits with a bare ``ValueError``; no
    count in a real file comes near 10**18, so longer ones are refused here first.
    """
    if not _COUNT.match(text):
        return None
    digits = text.lstrip("0") or "0"
    return int(digits) if len(digits) <= _MAX_COUNT_DIGITS else None


def _shown(text, quote: bool = True) -> str:
    """``repr(text)`` (or the text itself), cut to a readable length for messages."""
    shown = repr(text) if quote else str(text)
    if len(shown) > _SHOWN_CHARS:
        shown = f"{shown[: _SHOWN_CHARS - 20]}... ({len(text)} characters)"
    return shown


def _check_rotation_range(values, joints, lines, source: str) -> None:
    """Reject rotation values the filter cannot turn exactly (beyond +-MAX_ANGLE degrees)."""
    columns = [c for joint in joints for c in joint.rotation_columns]
    if not columns or values.size == 0:
        return
    rotations = values[:, columns]
    too_big = np.abs(rotations) > MAX_ANGLE
    if too_big.any():
        frame, slot = (int(i) for i in np.argwhere(too_big)[0])
        joint = next(j for j in joints if columns[slot] in j.rotation_columns)
        raise BvhError(
            f"rotation value {float(rotations[frame, slot])!r} of joint {joint.name!r} in frame "
            f"{frame} is outside +-{MAX_ANGLE:g} degrees",
            path=source,
            line=int(lines[frame]),
        )


def _parse_frames(
    data: bytes, start: int, first_line: int, channels: int, declared: int, source: str,
    strict: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the frame table, each frame's byte span and line number.

    ``declared`` is the ``Frames:`` count; unless ``strict``, one frame more or less is read.
    """
    body = data[start:]
    buffer = np.frombuffer(body, dtype=np.uint8)
    newlines = np.flatnonzero(buffer == 10)
    starts = np.concatenate([[0], newlines + 1])
    ends = np.concatenate([newlines, [len(body)]])
    if body[starts[-1] :].strip() == b"":
        starts, ends = starts[:-1], ends[:-1]  # text after the last newline is not a line
    frames = len(starts)
    if frames and abs(frames - declared) <= (0 if strict else 1):
        values = _fast_table(body, frames, channels)
        if values is not None:
            return values, np.stack([starts, ends], axis=1) + start, first_line + np.arange(frames)
    return _slow_table(body, starts, ends, start, first_line, channels, declared, source, strict)


def _fast_table(body: bytes, frames: int, channels: int) -> np.ndarray | None:
    """Parse with numpy's C reader (one frame per line); None if the line pass must decide."""
    if body.translate(None, _ALLOWED_BYTES) or body.count(b"\r") != body.count(b"\r\n"):
        return None
    try:
        values = np.loadtxt(io.BytesIO(body), dtype=np.float64, comments=None, ndmin=2)
    except ValueError:
        return None
    if values.shape != (frames, channels) or not np.isfinite(values).all():
        return None
    return values


def _slow_table(body, starts, ends, offset, first_line, channels, declared, source, strict):
    """Return the reference grammar: one frame per non-blank line, ``channels`` numbers each."""
    most = declared if strict else declared + 1
    rows, spans, lines = [], [], []
    for index, (begin, end) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        line = first_line + index
        tokens = body[begin:end].split()
        if not tokens:
            continue
        if len(rows) == most:
            raise BvhError(
                f"more frames than the {declared} declared by 'Frames:'", path=source, line=line
            )
        if len(tokens) != channels:
            raise BvhError(
                f"expected {channels} values in frame {len(rows)} (one per channel of the "
                f"hierarchy), got {len(tokens)}",
                path=source,
                line=line,
            )
        for position, token in enumerate(tokens):
            if not NUMBER.match(token):
                shown = _shown(token.decode("utf-8", "replace"))
                raise BvhError(
                    f"expected a number, got {shown} (value {position + 1} of frame {len(rows)})",
                    path=source,
                    line=line,
                )
        row = [float(token) for token in tokens]
        if not all(math.isfinite(value) for value in row):
            bad = next(t for t, v in zip(tokens, row, strict=True) if not math.isfinite(v))
            raise BvhError(
                f"expected a finite number, got {_shown(bad.decode())} (frame {len(rows)})",
                path=source,
                line=line,
            )
        rows.append(row)
        spans.append((offset + begin, offset + end))
        lines.append(line)
    if len(rows) < (declared if strict else declared - 1):
        raise BvhError(
            f"the file ends after {len(rows)} of the {declared} frames declared by 'Frames:'",
            path=source,
            line=first_line + len(starts),
        )
    frames = len(rows)
    values = np.array(rows, dtype=np.float64).reshape(frames, channels)
    spans_array = np.array(spans, dtype=np.int64).reshape(frames, 2)
    return values, spans_array, np.array(lines, dtype=np.int64)
