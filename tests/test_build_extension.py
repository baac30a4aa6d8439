"""blender/build_extension.py without Blender: the zip's name, contents and file mode.

The wheel is a stand-in (the builder checks its name only), so no ``pip wheel`` runs here;
tests_blender/test_extension.py builds the real one and has Blender validate and install it.
"""

from __future__ import annotations

import os
import stat
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "blender"))
import build_extension  # noqa: E402


@pytest.fixture
def wheel(tmp_path):
    version = build_extension.project_version()
    path = tmp_path / f"eulerfilter-{version}-py3-none-any.whl"
    path.write_bytes(b"stand-in")
    return path


@pytest.fixture
def umask():
    """Set the process umask for one test, then restore it."""
    previous = os.umask(0o022)
    yield os.umask
    os.umask(previous)


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_zip_gets_the_mode_of_any_new_file(tmp_path, wheel, umask, mask, mode):
    umask(mask)
    target = build_extension.build(tmp_path / "dist", wheel)
    assert stat.S_IMODE(target.stat().st_mode) == mode
    assert sorted(p.name for p in target.parent.iterdir()) == [target.name]  # no temporary
    with zipfile.ZipFile(target) as zf:
        assert zf.read(f"wheels/{wheel.name}") == b"stand-in"
        assert "blender_manifest.toml" in zf.namelist()
