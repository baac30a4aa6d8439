"""The examples run as shipped (issue 23, item 5): each says what it did or writes its picture.

Each runs in its own process as a user runs it, from a fresh folder, with no display.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from pictures import png_size

pytest.importorskip("matplotlib")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(tmp_path, name, *args, prelude=""):
    """Run ``examples/NAME`` in ``tmp_path`` without a display; ``prelude`` runs first."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY",
                                                             "MPLBACKEND")}
    code = (f"{prelude}\nimport runpy, sys\nsys.argv = {[name, *args]!r}\n"
            f"runpy.run_path({str(EXAMPLES / name)!r}, run_name='__main__')\n")
    return subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_live_without_a_display_says_so_and_writes_its_picture(tmp_path):
    done = run_example(tmp_path, "live.py")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("no window to open (matplotlib backend 'agg'")
    assert done.stdout.splitlines()[-1] == "wrote live.png"
    assert png_size(tmp_path / "live.png") == (900, 650)


@pytest.mark.slow
def test_near_lock_picture_needs_no_scipy(tmp_path):
    block = "import sys\nfor name in ('scipy', 'scipy.spatial', 'scipy.spatial.transform'):\n" \
            "    sys.modules[name] = None  # import scipy now fails, as after make demo\n"
    done = run_example(tmp_path, "near_lock_picture.py", "-o", "near-lock.png", prelude=block)
    assert (done.returncode, done.stderr) == (0, "")
    assert done.stdout == "wrote near-lock.png\n"
    assert png_size(tmp_path / "near-lock.png")[0] > 0


@pytest.mark.slow
def test_spin_writes_its_picture(tmp_path):
    done = run_example(tmp_path, "spin.py", "--output", "spin.png")
    assert done.returncode == 0, done.stderr
    assert "spin.png" in done.stdout
    assert png_size(tmp_path / "spin.png")[0] > 0
