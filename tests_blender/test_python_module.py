"""Blender as a Python module (issue 23, item 8): a new process enables no extension, so
``eulerfilter.blender.enable()`` does; the two scripts of docs/blender.md run as written.

Each case runs in new processes with their own user folder (``BLENDER_USER_RESOURCES``), as
a user's scripts do: one installs the extension as "Install from Disk" does, the next starts
fresh.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import EXCERPT

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "blender"))
import build_extension  # noqa: E402

EXTENSION = "bl_ext.user_default.eulerfilter"


def run_python(code, user, cwd=None):
    """Run ``code`` in a new Python process with bpy, Blender's user folder at ``user``.

    ``PWD`` is set as a shell sets it: Blender makes relative paths absolute with it.
    """
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(user)}
    if cwd is not None:
        env["PWD"] = str(cwd)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout.strip().splitlines()


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A user folder with the extension installed (and enabled, in that process only)."""
    zip_path = build_extension.build(tmp_path_factory.mktemp("dist"))
    user = tmp_path_factory.mktemp("user")
    out = run_python(
        "import bpy\n"
        f"print(bpy.ops.extensions.package_install_files(filepath={str(zip_path)!r}, "
        "repo='user_default', enable_on_install=True))\n", user)
    assert out[-1] == "{'FINISHED'}"
    return user


def docs_scripts():
    """The code blocks of docs/blender.md, section "Blender as a Python module"."""
    text = (ROOT / "docs" / "blender.md").read_text()
    section = text.split("## Blender as a Python module", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```\n(.*?)```", section, re.DOTALL)


STATE = ("import bpy\n"
         f"print({EXTENSION!r} in bpy.context.preferences.addons, "
         "hasattr(bpy.types, 'OBJECT_OT_eulerfilter_filter'))\n")


def test_a_new_process_does_not_enable_the_extension_and_enable_does(installed):
    code = (STATE + "from eulerfilter.blender import enable, installed_extensions\n"
            "print(installed_extensions())\n"
            "print(enable())\n" + STATE.split("\n", 1)[1] + "print(enable())\n")
    assert run_python(code, installed) == [
        "False False",  # the reported problem: installed, not enabled, no operators
        f"[{EXTENSION!r}]",
        EXTENSION,
        "True True",
        EXTENSION,  # a second call changes nothing
    ]


def test_without_the_extension_enable_registers_this_package(tmp_path):
    code = (STATE + "from eulerfilter.blender import enable, installed_extensions\n"
            "print(installed_extensions(), enable())\n" + STATE.split("\n", 1)[1])
    assert run_python(code, tmp_path / "user") == ["False False", "[] eulerfilter.blender",
                                                   "False True"]


@pytest.mark.parametrize("with_extension", [True, False], ids=["extension", "no extension"])
@pytest.mark.parametrize("index", [0, 1], ids=["functions", "operators"])
def test_the_documented_scripts_run_as_written(installed, tmp_path, index, with_extension):
    scripts = docs_scripts()
    assert len(scripts) == 2
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(EXCERPT, work / "walk.bvh")
    user = installed if with_extension else tmp_path / "user"
    out = run_python(scripts[index], user, cwd=work)
    if index == 0:  # the CMU import is already continuous: nothing to change, and it says so
        assert "0 rotations filtered, 0 keys changed, 0 keys added" in out, out
    else:
        assert out[0] == (EXTENSION if with_extension else "eulerfilter.blender")
    assert (work / "walk.blend").is_file(), (sorted(os.listdir(work)), out)
    # The saved file holds the armature and its animation.
    check = ("import bpy\n"
             f"bpy.ops.wm.open_mainfile(filepath={str(work / 'walk.blend')!r})\n"
             "ob = bpy.data.objects['walk']\n"
             "print(ob.type, ob.animation_data.action is not None, len(ob.pose.bones) > 10)\n")
    assert run_python(check, tmp_path / "other")[-1] == "ARMATURE True True"
