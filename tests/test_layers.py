"""The layering of docs/architecture.md: nothing below ``commands/`` knows the command line."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from eulerfilter.cli import build_parser

SRC = Path(__file__).resolve().parents[1] / "src" / "eulerfilter"
LIBRARY = sorted(p for p in SRC.rglob("*.py")
                 if "commands" not in p.relative_to(SRC).parts and p.name not in ("cli.py",
                                                                                  "__main__.py"))


def long_options() -> set[str]:
    """Every ``--flag`` of every subcommand, read from the parser itself."""
    parser = build_parser()
    [subparsers] = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    flags = set()
    for sub in subparsers.choices.values():
        for action in sub._actions:
            flags |= {o for o in action.option_strings if o.startswith("--") and o != "--help"}
    return flags


def test_the_parser_has_the_flags_this_test_looks_for():
    assert {"--threshold", "--lock-margin", "--columns", "--joint", "--in-place"} <= long_options()


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: str(p.relative_to(SRC)))
def test_no_library_module_names_a_flag_or_imports_the_application(path):
    text = path.read_text()
    assert [flag for flag in long_options() if flag in text] == []
    assert "commands" not in "".join(line for line in text.splitlines() if "import" in line)
