"""``eulerfilter check``: not written yet (placeholder so the command line can be assembled)."""

from __future__ import annotations

import sys


def add_parser(subparsers) -> None:
    """Register the subcommand."""
    parser = subparsers.add_parser("check", help="(not available yet)")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Report that the command does not exist yet."""
    print("eulerfilter check: not implemented yet", file=sys.stderr)
    return 2
