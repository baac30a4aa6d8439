"""Command line: ``eulerfilter fix|check|plot|convert|demo`` (also ``python -m eulerfilter``).

Each subcommand lives in its own module under :mod:`eulerfilter.commands` and offers
``add_parser(subparsers)`` and ``run(args) -> int``. Exit codes: 0 success, 1 processing
failure (a bad file, a fixable discontinuity found by ``check``), 2 usage error. Errors go to
stderr with the file and line.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS = ("fix", "check", "plot", "convert", "demo")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="eulerfilter",
        description="Repair Euler-angle curves: no 360-degree sawtooths, no 180-degree flips.",
    )
    parser.add_argument("--version", action="version", version=f"eulerfilter {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS:
        module = importlib.import_module(f".commands.{name}", __package__)
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; ``sys.argv[1:]`` when omitted.

    Returns
    -------
    int
        0 on success, 1 on a processing failure, 2 on a usage error.

    Examples
    --------
    >>> from eulerfilter.cli import main
    >>> main(["--version"])  # doctest: +SKIP
    eulerfilter 0.1.0
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help/--version
        return int(exc.code or 0)
    return int(args.run(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
