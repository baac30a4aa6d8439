"""Command line: ``eulerfilter fix|check|plot|convert|demo`` (also ``python -m eulerfilter``).

Each subcommand lives in its own module under :mod:`eulerfilter.commands` and offers
``add_parser(subparsers)`` and ``run(args) -> int``; what they share (exit codes, the error
format, argument types) is in ``eulerfilter.commands._common``. Only the module of the
command named on the line is imported, and each imports its heavy parts when it runs, so
``eulerfilter --help`` and ``eulerfilter check --help`` start fast; the other commands are
listed with their one-line help from ``eulerfilter.commands.SUMMARIES``. :func:`main` is the
one place that turns what escapes a command into an exit code: Ctrl-C and SIGTERM unwind
(temporary files are removed) and exit 130 and 143, a closed output pipe (``| head``) ends
quietly with 141, and an unexpected exception prints one "internal error" line instead of a
traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import re
import signal
import sys
from collections.abc import Collection, Iterator, Sequence
from typing import cast

from . import __version__
from .commands import SUMMARIES
from .commands._common import ExitCode, print_error

#: Subcommand names, in the order ``--help`` lists them.
COMMANDS = tuple(SUMMARIES)

# What argparse takes for a positional word although it starts with "-" (the top-level parser
# has no option that looks like a negative number).
_POSITIONAL_DASH = re.compile(r"-|-\d+|-\d*\.\d+")


def build_parser(commands: Collection[str] | None = None) -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand registered.

    Parameters
    ----------
    commands : collection of str, optional
        The subcommands to build in full (their modules are imported); the others are
        listed with their one-line help only and take no arguments. All of them when omitted.

    Returns
    -------
    argparse.ArgumentParser
        The parser of ``eulerfilter``; a full subcommand's namespace holds ``run`` and
        ``parser``.

    Examples
    --------
    >>> parser = build_parser(["check"])
    >>> args = parser.parse_args(["check", "walk.bvh", "--threshold", "45"])
    >>> args.command, args.inputs, args.threshold
    ('check', ['walk.bvh'], 45.0)
    """
    parser = argparse.ArgumentParser(
        prog="eulerfilter",
        description="Repair Euler-angle curves: no 360-degree sawtooths, no 180-degree flips.",
    )
    parser.add_argument("--version", action="version", version=f"eulerfilter {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS:
        if commands is None or name in commands:
            importlib.import_module(f".commands.{name}", __package__).add_parser(subparsers)
        else:
            subparsers.add_parser(name, help=SUMMARIES[name])
    return parser


def _named_command(argv: Sequence[str]) -> list[str]:
    """Return the subcommand ``argv`` names, as argparse reads it: ``[]`` when it names none.

    The top-level parser has only ``-h`` and ``--version``, so the first positional word
    is the command; an unknown option before it is reported later, with the command's usage.
    """
    words = iter(argv)
    for word in words:
        if word == "--":
            word = next(words, "")
        elif word.startswith("-") and not _POSITIONAL_DASH.fullmatch(word):
            continue
        return [word] if word in COMMANDS else []
    return []


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str]) -> argparse.Namespace:
    """Parse; an extra argument is reported with the subcommand's usage, not the top level's."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        getattr(args, "parser", parser).error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def _safe_streams() -> None:
    """Let any text reach the terminal: characters it cannot encode come out escaped."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError):
            cast(io.TextIOWrapper, stream).reconfigure(errors="backslashreplace")


def _open_closed_streams() -> set[str]:
    """Point a closed stdout or stderr (``>&-``: Python sets it to None) at /dev/null.

    Returns the names of the streams that were closed, so that :func:`main` can say so.
    """
    closed = set()
    for name in ("stdout", "stderr"):
        if getattr(sys, name) is None:
            closed.add(name)
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115
    return closed


def _silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so the final flush cannot fail again."""
    with contextlib.suppress(AttributeError, OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


@contextlib.contextmanager
def _sigterm_unwinds() -> Iterator[None]:
    """While running, SIGTERM raises :class:`Terminated` (so ``finally`` blocks run)."""
    from .commands.batch import raise_terminated

    try:
        previous = signal.signal(signal.SIGTERM, raise_terminated)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    int
        See ``ExitCode`` in ``eulerfilter.commands._common`` (and the README): 0 success,
        1 a processing failure, 2 a usage error, 3 a file ``check`` could not check.

    Examples
    --------
    >>> from eulerfilter.cli import main
    >>> main(["--version"])  # doctest: +SKIP
    eulerfilter 0.1.0
    """
    closed = _open_closed_streams()
    _safe_streams()
    if argv is None:
        argv = sys.argv[1:]
    parser = build_parser(_named_command(argv))
    try:
        args = _parse(parser, argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help/--version
        return int(exc.code or 0)
    from .commands.batch import Terminated  # (a command runs: --help never gets here)

    try:
        with _sigterm_unwinds():
            code = int(args.run(args))
            sys.stdout.flush()  # a closed pipe shows here, while we can still catch it
            if "stdout" in closed:  # the work is done, but nobody saw its report
                print_error(args.command, "cannot write the output: standard output is closed")
                return ExitCode.UNCHECKED if args.command == "check" else ExitCode.FAILURE
            return code
    except BrokenPipeError:
        _silence_stdout()
        return ExitCode.BROKEN_PIPE
    except KeyboardInterrupt:
        return ExitCode.INTERRUPTED
    except Terminated:
        return ExitCode.TERMINATED
    except OSError as exc:
        if exc.filename is not None:  # a file error a command did not expect: a bug
            return _internal_error(args.command, exc)
        # A stream error (the report going to a full disk, a vanished terminal): say so.
        _silence_stdout()
        print_error(args.command, f"cannot write the output: {exc.strerror or exc}")
        return ExitCode.UNCHECKED if args.command == "check" else ExitCode.FAILURE
    except Exception as exc:  # noqa: BLE001 - the last guard: no traceback reaches the user
        return _internal_error(args.command, exc)


def _internal_error(command: str, exc: BaseException) -> int:
    """Print the one line of an unexpected exception; return the command's failure code."""
    detail = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    print_error(command, f"internal error: {detail} (please report it)")
    return ExitCode.UNCHECKED if command == "check" else ExitCode.FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
