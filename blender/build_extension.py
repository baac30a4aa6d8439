"""Build the Blender extension zip: dist/eulerfilter-blender-<version>.zip.

The zip holds ``blender_manifest.toml`` (from ``blender_manifest.toml.in``), the add-on entry
point (``addon/__init__.py``) and the eulerfilter wheel under ``wheels/``, which Blender
installs when the extension is enabled ("Install from Disk"). The wheel is built from this
checkout with ``pip wheel --no-deps`` unless ``--wheel`` names one. The zip is written to a
temporary file and renamed, so a failed build leaves no partial zip; it gets the mode any
new file gets (0644 under the usual umask 022), not the temporary file's private 0600.

    python blender/build_extension.py [--out-dir dist] [--wheel PATH]
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def project_version():
    """Return the version in pyproject.toml's [project] table (the wheel's version)."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    project = text.split("[project]", 1)[1].split("\n[", 1)[0]
    match = re.search(r'^version\s*=\s*"([^"]+)"', project, flags=re.M)
    if match is None:
        raise ValueError("pyproject.toml: no version in the [project] table")
    return match.group(1)


def build_wheel(work_dir):
    """Build eulerfilter's wheel into ``work_dir`` and return its path."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--wheel-dir", str(work_dir), str(ROOT)], check=True)
    wheels = sorted(Path(work_dir).glob("eulerfilter-*.whl"))
    if len(wheels) != 1:
        raise RuntimeError(f"expected one eulerfilter wheel in {work_dir}, found {wheels}")
    return wheels[0]


def manifest_text(version, wheel_name):
    """Return the manifest with the version and wheel file name filled in."""
    text = (HERE / "blender_manifest.toml.in").read_text(encoding="utf-8")
    return text.replace("@VERSION@", version).replace("@WHEEL@", wheel_name)


def new_file_mode():
    """Return the mode ``open(path, "w")`` gives a new file: 0666 less the umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def build(out_dir, wheel=None):
    """Write the extension zip into ``out_dir`` and return its path."""
    version = project_version()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"eulerfilter-blender-{version}.zip"
    with tempfile.TemporaryDirectory() as work:
        wheel = Path(wheel) if wheel else build_wheel(work)
        if f"-{version}-" not in wheel.name:
            raise ValueError(f"--wheel: expected eulerfilter {version}, got {wheel.name}")
        fd, tmp = tempfile.mkstemp(prefix=".eulerfilter-blender-", suffix=".zip", dir=out_dir)
        os.close(fd)
        try:
            with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
                zf.writestr("blender_manifest.toml", manifest_text(version, wheel.name))
                zf.write(HERE / "addon" / "__init__.py", "__init__.py")
                zf.write(wheel, f"wheels/{wheel.name}")
            os.chmod(tmp, new_file_mode())  # mkstemp made it 0600, for its owner alone
            os.replace(tmp, target)
        except BaseException:
            os.unlink(tmp)
            raise
    return target


def main(argv=None):
    """Build the zip and print its path."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default=str(ROOT / "dist"), help="default: dist/")
    parser.add_argument("--wheel", help="use this eulerfilter wheel instead of building one")
    args = parser.parse_args(argv)
    print(build(args.out_dir, args.wheel))


if __name__ == "__main__":
    main()
