"""The extension zip: it builds, Blender's own validator accepts its manifest, and the wheel
inside holds eulerfilter.blender."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import bpy
import pytest
import tomllib

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "blender"))
import build_extension  # noqa: E402

VALIDATOR = Path(bpy.utils.system_resource("SCRIPTS")) / "addons_core/bl_pkg/cli/blender_ext.py"


@pytest.fixture(scope="module")
def extension(tmp_path_factory):
    return build_extension.build(tmp_path_factory.mktemp("dist"))


def _validate(path):
    return subprocess.run([sys.executable, str(VALIDATOR), "validate", str(path)],
                          capture_output=True, text=True)


def test_zip_is_named_after_the_version(extension):
    with open(ROOT / "pyproject.toml", "rb") as fh:
        version = tomllib.load(fh)["project"]["version"]
    assert extension.name == f"eulerfilter-blender-{version}.zip"


def test_blenders_validator_accepts_the_zip(extension):
    result = _validate(extension)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success" in result.stdout


def test_blenders_validator_rejects_a_broken_manifest(extension, tmp_path):
    # The control: the validator does check fields (a tagline may not end with a period).
    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(extension) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "blender_manifest.toml":
                data = data.replace(b'pose kept"', b'pose kept."')
            dst.writestr(item, data)
    result = _validate(broken)
    assert result.returncode != 0
    assert "tagline" in result.stdout + result.stderr


def test_manifest_fields_and_wheel(extension):
    with zipfile.ZipFile(extension) as zf:
        manifest = tomllib.loads(zf.read("blender_manifest.toml").decode())
        names = zf.namelist()
        (wheel,) = [n for n in names if n.startswith("wheels/")]
        assert manifest["wheels"] == [f"./{wheel}"]
        assert manifest["type"] == "add-on" and manifest["id"] == "eulerfilter"
        assert manifest["blender_version_min"] == "4.2.0"
        assert "__init__.py" in names
        wheel_path = Path(zipfile.Path(zf, wheel).root.filename)
        assert wheel_path == extension
        with zf.open(wheel) as fh, zipfile.ZipFile(fh) as wz:
            inside = wz.namelist()
    assert "eulerfilter/blender/operators.py" in inside
    assert "eulerfilter/__init__.py" in inside


def test_a_wrong_wheel_is_refused(tmp_path):
    wheel = tmp_path / "eulerfilter-9.9.9-py3-none-any.whl"
    wheel.write_bytes(b"")
    with pytest.raises(ValueError, match="--wheel: expected eulerfilter .*got eulerfilter-9.9.9"):
        build_extension.build(tmp_path / "out", wheel)
    assert list((tmp_path / "out").iterdir()) == []


def test_install_from_disk_registers_the_operators(extension, tmp_path):
    # What "Install from Disk" does, in a fresh Blender with its own user folder.
    code = (
        "import bpy, sys\n"
        f"result = bpy.ops.extensions.package_install_files(filepath={str(extension)!r},"
        " repo='user_default', enable_on_install=True)\n"
        "print(result, 'bl_ext.user_default.eulerfilter' in bpy.context.preferences.addons,"
        " hasattr(bpy.types, 'OBJECT_OT_eulerfilter_filter'))\n"
    )
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path)}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env=env, timeout=300)
    assert result.stdout.strip().splitlines()[-1] == "{'FINISHED'} True True", result.stderr
    site = tmp_path / "extensions" / ".local" / "lib" / "python3.11" / "site-packages"
    assert (site / "eulerfilter" / "blender" / "operators.py").is_file()
