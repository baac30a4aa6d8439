"""What every subcommand shares: exit codes, the one error format, argument types, BVH options.

Nothing here computes anything; it turns the library's values and exceptions into what the
user sees. Every message a command prints goes through :func:`print_error` or
:func:`print_warning` (``eulerfilter CMD: error: ...``), every exception becomes its one-line
text through :func:`describe_error`, and every name read from a file is shown through
:func:`printable`.
"""

from __future__ import annotations

import argparse
import enum
import errno
import math
import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import TypeAlias

    from .tables import RotationFormat

    #: What each command's ``add_parser`` registers its parser with.
    Subparsers: TypeAlias = argparse._SubParsersAction[argparse.ArgumentParser]

__all__ = [
    "ExitCode",
    "add_bvh_options",
    "describe_error",
    "fail",
    "jobs",
    "lock_margin",
    "os_error_message",
    "plain",
    "plural",
    "positive_degrees",
    "print_error",
    "print_warning",
    "printable",
    "report_path",
    "rotation_format",
    "scheduler",
    "usage_error",
    "write_error_message",
]


class ExitCode(enum.IntEnum):
    """The exit statuses of ``eulerfilter`` (documented in the README, section Command line).

    Examples
    --------
    >>> int(ExitCode.USAGE), ExitCode(3).name
    (2, 'UNCHECKED')
    """

    #: Everything done (``check``: nothing to fix).
    OK = 0
    #: A file could not be processed; for ``check``: a fixable discontinuity was found.
    FAILURE = 1
    #: The command line is wrong (nothing was read or written).
    USAGE = 2
    #: ``check`` only: a file could not be checked (unreadable, malformed, internal error).
    UNCHECKED = 3
    #: Interrupted by Ctrl-C (SIGINT), as shells report it (128 + 2).
    INTERRUPTED = 130
    #: The reader of the output went away (``| head``): 128 + SIGPIPE, as Unix tools end.
    BROKEN_PIPE = 141
    #: Stopped by SIGTERM (128 + 15).
    TERMINATED = 143


def printable(text: str) -> str:
    r"""Return ``text`` safe to print and draw: undecodable bytes and control codes escaped.

    Names read from files keep bytes that are not UTF-8 as lone surrogates
    (``surrogateescape``); they come out as ``\xNN``, the form ``--joint`` also accepts.

    Examples
    --------
    >>> printable(b"\xc9paule".decode("utf-8", "surrogateescape"))
    '\\xc9paule'
    >>> printable("Hips\x1b[2J"), printable("Épaule")
    ('Hips\\x1b[2J', 'Épaule')
    """
    if text.isprintable():
        return text
    try:
        data = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:  # a surrogate that no decoding made
        data = text.encode("utf-8", "backslashreplace")
    text = data.decode("utf-8", "backslashreplace")
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)


def plural(count: int, noun: str) -> str:
    """``"1 joint"``, ``"2 joints"``.

    Examples
    --------
    >>> plural(1, "joint"), plural(0, "frame")
    ('1 joint', '0 frames')
    """
    return f"{count} {noun}" + ("" if count == 1 else "s")


def plain(doc: str) -> str:
    """Return docstring text for ``--help``: reStructuredText markup removed.

    Examples
    --------
    >>> plain("the ``--threshold`` of :func:`eulerfilter.unroll`")
    'the --threshold of eulerfilter.unroll'
    """
    for role in (":mod:", ":func:", ":class:", ":data:"):
        doc = doc.replace(role, "")
    return doc.replace("``", "").replace("`", "")


def print_error(command: str, message: str) -> None:
    r"""Print ``eulerfilter COMMAND: error: MESSAGE`` on stderr (the one error format).

    Examples
    --------
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> with contextlib.redirect_stderr(err):
    ...     print_error("fix", "a.bvh:3: bad")
    >>> err.getvalue()
    'eulerfilter fix: error: a.bvh:3: bad\n'
    """
    print(f"eulerfilter {command}: error: {printable(message)}", file=sys.stderr)


def print_warning(command: str, message: str) -> None:
    r"""Print ``eulerfilter COMMAND: warning: MESSAGE`` on stderr.

    Examples
    --------
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> with contextlib.redirect_stderr(err):
    ...     print_warning("check", "a.bvh:8: Frames: says 3, the file has 2")
    >>> err.getvalue()
    'eulerfilter check: warning: a.bvh:8: Frames: says 3, the file has 2\n'
    """
    print(f"eulerfilter {command}: warning: {printable(message)}", file=sys.stderr)


def usage_error(command: str, message: str) -> ExitCode:
    """Print a usage error and return :attr:`ExitCode.USAGE`.

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()):
    ...     code = usage_error("fix", "name where to write")
    >>> code
    <ExitCode.USAGE: 2>
    """
    print_error(command, message)
    return ExitCode.USAGE


def fail(command: str, message: str) -> ExitCode:
    """Print a processing error and return :attr:`ExitCode.FAILURE`.

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()):
    ...     code = fail("plot", "a.bvh: no joint named 'Knee'")
    >>> int(code)
    1
    """
    print_error(command, message)
    return ExitCode.FAILURE


def os_error_message(error: OSError, path: str | os.PathLike | None = None) -> str:
    """Return ``FILE: reason`` for an OSError: the file it names, else ``path``.

    Examples
    --------
    >>> os_error_message(FileNotFoundError(2, "No such file or directory", "a.csv"))
    'a.csv: No such file or directory'
    >>> os_error_message(OSError("disk on fire"), "b.bvh")
    'b.bvh: disk on fire'
    """
    blocker = _file_in_the_way(error)
    if blocker is not None:  # "File exists" / "Not a directory" would not say which
        return f"{os.fsdecode(path if path is not None else error.filename)}: {blocker}"
    name = error.filename if error.filename is not None else path
    reason = error.strerror or str(error) or type(error).__name__
    return f"{os.fsdecode(name)}: {reason}" if name is not None else reason


def write_error_message(target: str | os.PathLike, error: OSError) -> str:
    """Return ``TARGET: cannot write: reason`` for an error met writing ``target``.

    Examples
    --------
    >>> write_error_message("out/a.bvh", PermissionError(13, "Permission denied", "out"))
    'out/a.bvh: cannot write: Permission denied'
    """
    reason = _file_in_the_way(error) or error.strerror or str(error) or type(error).__name__
    return f"{os.fsdecode(target)}: cannot write: {reason}"


def _file_in_the_way(error: OSError) -> str | None:
    """``'X is a file, not a folder'`` when a file stands where a folder of the path must be."""
    if error.errno not in (errno.EEXIST, errno.ENOTDIR) or error.filename is None:
        return None
    name = os.path.abspath(os.fsdecode(error.filename))
    while not os.path.lexists(name) and os.path.dirname(name) != name:
        name = os.path.dirname(name)
    if os.path.lexists(name) and not os.path.isdir(name):
        return f"{os.path.relpath(name)} is a file, not a folder"
    return None


def describe_error(error: BaseException, path: str | os.PathLike | None = None) -> str:
    """One line for an error message: an OSError as ``file: reason``, anything else as is.

    Examples
    --------
    >>> describe_error(FileNotFoundError(2, "No such file or directory", "a.csv"))
    'a.csv: No such file or directory'
    >>> describe_error(ValueError("a.csv: line 3: bad"))
    'a.csv: line 3: bad'
    """
    if isinstance(error, OSError):
        return os_error_message(error, path)
    return str(error)


#: The command line's defaults of ``--threshold`` and ``--lock-margin``, in degrees: those of
#: the library's repairs (``eulerfilter.bvh.repair``, ``.usd``, ``.gltf``; tests/test_start.py
#: checks that they agree). Named here, not imported: building a parser must not load a format.
REAL_JUMP_DEG = 30.0
LOCK_MARGIN_DEG = 10.0


# -- argument types ---------------------------------------------------------------------------

def jobs(text: str) -> int:
    """Argument type: a whole number >= 1.

    Examples
    --------
    >>> jobs("4")
    4
    >>> jobs("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a whole number >= 1, got '0'
    """
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def report_path(text: str) -> str:
    """Argument type of ``--report``: a file name ending in ``.html``, ``.csv`` or ``.json``.

    Examples
    --------
    >>> report_path("library.html")
    'library.html'
    >>> report_path("r.pdf")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: expected a report name ending in .html, .csv or .json, got 'r.pdf'
    """
    from .library import report_format

    try:
        report_format(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return text


def scheduler(text: str) -> str:
    """Argument type of ``--scheduler``: ``local`` or a scheduler address ``tcp://HOST:PORT``.

    Examples
    --------
    >>> scheduler("local"), scheduler("tcp://10.0.0.5:8786")
    ('local', 'tcp://10.0.0.5:8786')
    >>> scheduler("10.0.0.5")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: expected 'local' or tcp://HOST:PORT, got '10.0.0.5'
    """
    import re

    if text == "local" or re.fullmatch(r"(tcp|tls|ucx)://[^\s/]+(:\d+)?/?|inproc://\S+", text):
        return text
    raise argparse.ArgumentTypeError(f"expected 'local' or tcp://HOST:PORT, got {text!r}")


def _degrees(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def positive_degrees(text: str) -> float:
    """Argument type: a positive finite number of degrees.

    Examples
    --------
    >>> positive_degrees("30")
    30.0
    >>> positive_degrees("inf")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive number of degrees, got 'inf'
    """
    value = _degrees(text)
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of degrees, got {text!r}")
    return value


def lock_margin(text: str) -> float:
    """Argument type: degrees from gimbal lock, more than 0 and less than 90.

    Examples
    --------
    >>> lock_margin("10")
    10.0
    >>> lock_margin("100")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected degrees above 0 and below 90, got '100'
    """
    value = _degrees(text)
    if not 0 < value < 90:
        raise argparse.ArgumentTypeError(f"expected degrees above 0 and below 90, got {text!r}")
    return value


def rotation_format(text: str) -> RotationFormat:
    """Argument type: ``quat``, ``quat:xyzw``, ``quat:wxyz`` or ``euler:SEQ``.

    Examples
    --------
    >>> rotation_format("euler:ZXY")
    RotationFormat(kind='euler', order='ZXY')
    """
    from .tables import parse_format  # here, not above: only convert's parser needs it

    try:
        return parse_format(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_bvh_options(parser: argparse.ArgumentParser, verb: str) -> None:
    """Add the options ``fix`` and ``check`` share (same names, defaults and help).

    They apply to BVH and USD files alike, except ``--strict`` (BVH only) and
    ``--follow-references`` (USD only).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    verb : str
        What the command does to a file, for the ``--jobs`` help (``"repair"``, ``"check"``).

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_bvh_options(parser, "check")
    >>> args = parser.parse_args([])
    >>> args.threshold, args.lock_margin, args.jobs, args.strict, args.follow_references
    (30.0, 10.0, 1, False, False)
    """
    from .limits import add_limit_options
    from .orders import add_reorder_option

    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument(
        "--threshold", type=positive_degrees, default=REAL_JUMP_DEG, metavar="DEG",
        help=f"one-frame rotation change that is a real jump (default {REAL_JUMP_DEG:g}): "
        "reported, and its frame leaves its own branch only for a much nearer one",
    )
    parser.add_argument(
        "--lock-margin", type=lock_margin, default=LOCK_MARGIN_DEG, metavar="DEG",
        help=f"middle angle this close to +-90 counts as near lock (default {LOCK_MARGIN_DEG:g})",
    )
    parser.add_argument("--jobs", type=jobs, default=1, metavar="N",
                        help=f"{verb} N files in parallel (default 1)")
    parser.add_argument(
        "--report", type=report_path, metavar="R",
        help="also write a report of the whole batch: R.html (a page that opens from disk: "
        "summary, sortable tables, the worst joints before and after), R.csv (one row per "
        "file and joint) or R.json" + (", with what was changed" if verb == "process" else "")
        + "; R may be an fsspec URL (uploaded as an output is)",
    )
    parser.add_argument(
        "--scheduler", type=scheduler, metavar="S",
        help=f"{verb} the files as tasks of a Dask cluster: 'local' (a LocalCluster here, "
        "--jobs workers) or tcp://HOST:PORT (a running scheduler; the workers must see the "
        "same paths); needs pip install 'eulerfilter[dask]'",
    )
    parser.add_argument(
        "--strict", action="store_true",
        help="refuse BVH files that readers usually accept with a warning (a Frames: count "
        "off by one)",
    )
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (it is shown for batches on a terminal)")
    parser.add_argument(
        "--follow-references", action="store_true",
        help="USD files: also the sublayers, references and payloads they bring in"
        + (", repaired where they are (needs --in-place)" if verb == "process" else ""),
    )
    add_limit_options(parser)  # --limits FILE, --range LOW:HIGH
    add_reorder_option(parser)  # --reorder auto|JOINT=ORDER
