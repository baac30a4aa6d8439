"""The types that ``py.typed`` promises: mypy, with the committed configuration, finds no error.

The configuration is ``[tool.mypy]`` in pyproject.toml (the modules fully annotated so far
keep full annotations through its override). Skipped where mypy is not installed.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mypy_finds_no_error_in_the_package():
    api = pytest.importorskip("mypy.api", reason="mypy is not installed: the type check is skipped")
    here = os.getcwd()
    os.chdir(ROOT)  # pyproject.toml's [tool.mypy] and its relative paths
    try:
        stdout, stderr, status = api.run(["--config-file", str(ROOT / "pyproject.toml"),
                                          "--no-incremental", "--cache-dir", os.devnull,
                                          "src/eulerfilter"])
    finally:
        os.chdir(here)
    assert status == 0, stdout + stderr
    assert "Success: no issues found" in stdout
