"""Fixtures for the Blender tests: a fresh empty scene per test, and the shared BVH data.

``make test-blender-<series>`` sets ``EULERFILTER_BPY_SERIES`` (e.g. ``4.2``); the run refuses
to start when the bpy it imports is another series, and its first and last lines name it.
"""

import os
from pathlib import Path

import bpy
import pytest
from hypothesis import settings

HERE = Path(__file__).resolve().parent
EXCERPT = HERE / "data" / "cmu_iclone_005_06_first130.bvh"
SHARED_BVH = HERE.parent.parent / "shared" / "data" / "bvh"

# The suite is deterministic: every run (and CI) tries the same examples, chosen from each
# test's name. HYPOTHESIS_PROFILE=explore draws new ones, to hunt for cases not yet seen.
settings.register_profile("deterministic", derandomize=True, print_blob=True, deadline=None)
settings.register_profile("explore", derandomize=False, print_blob=True, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))



def shared_bvh_files():
    """The shared CMU BVH files, or [] when ../shared is not there (a user's clone)."""
    return sorted(SHARED_BVH.glob("*.bvh")) if SHARED_BVH.is_dir() else []


def pytest_configure(config):
    wanted = os.environ.get("EULERFILTER_BPY_SERIES")
    found = "{}.{}".format(*bpy.app.version[:2])
    if wanted and wanted != found:
        raise pytest.UsageError(f"EULERFILTER_BPY_SERIES={wanted} but bpy is "
                                f"{bpy.app.version_string} (from {bpy.__file__})")


def pytest_report_header(config):
    files = shared_bvh_files()
    if files:
        state = f"{len(files)} shared CMU files in {SHARED_BVH}"
    else:
        state = (f"ABSENT ({SHARED_BVH} not found): the extended BVH tests run on the "
                 f"committed excerpt {EXCERPT.name} only")
    return [f"bpy {bpy.app.version_string}; BVH data: {state}"]


def pytest_terminal_summary(terminalreporter):
    terminalreporter.write_line(f"eulerfilter.blender tested against bpy {bpy.app.version_string}")
    if not shared_bvh_files():
        terminalreporter.write_line(
            f"NOTE: shared BVH data absent ({SHARED_BVH}); the imported-BVH tests ran on "
            f"{EXCERPT.name} only, not on the seven shared CMU files.", yellow=True)


@pytest.fixture
def scene():
    """An empty scene (factory settings, nothing in it) with frames 1..250."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene
