"""Every file eulerfilter writes passes the Khronos glTF validator (and so does its input).

The validator is the npm package ``gltf-validator``, run by node. It is installed once into
``.cache/gltf-validator`` of the repository (``make test`` does it first; the folder can be
moved with ``EULERFILTER_GLTF_VALIDATOR``). Without node these tests are skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from gltf_synth import BYTE, FLOAT, SHORT, Asset, cubic, quantize, shepperd, simple, spin

from eulerfilter.gltf import repair_file

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = Path(__file__).with_name("gltf_validate.js")


@pytest.fixture(scope="session")
def validator() -> Path:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed: the Khronos glTF validator cannot run")
    folder = Path(os.environ.get("EULERFILTER_GLTF_VALIDATOR", ROOT / ".cache" / "gltf-validator"))
    if not (folder / "node_modules" / "gltf-validator" / "package.json").exists():
        npm = shutil.which("npm")
        assert npm is not None, "node is installed but npm is not: cannot install gltf-validator"
        folder.mkdir(parents=True, exist_ok=True)
        done = subprocess.run([npm, "install", "--prefix", str(folder), "--no-audit", "--no-fund",
                               "--silent", "gltf-validator"], capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, f"npm install gltf-validator failed: {done.stderr[-2000:]}"
    return folder


def validate(validator: Path, path: Path) -> dict:
    done = subprocess.run(["node", str(SCRIPT), str(validator), str(path)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def errors(report: dict) -> list:
    return [m for m in report["issues"]["messages"] if m["severity"] == 0]


def keys(n=24):
    return shepperd(spin(n, 40.0))


def linear(tmp_path, container, component=FLOAT, bounds=False):
    return simple(tmp_path / ("in" + (".glb" if container == "glb" else ".gltf")),
                  quantize(keys(), component), component=component, container=container,
                  bounds=bounds)


def cubicspline(tmp_path):
    smooth = spin(24, 40.0)
    signs = np.sign(np.sum(shepperd(smooth) * smooth, axis=1))
    stored = (cubic(smooth).reshape(-1, 3, 4) * signs[:, None, None]).reshape(-1, 4)
    return simple(tmp_path / "in.glb", stored.astype("<f4"), interpolation="CUBICSPLINE")


def sparse(tmp_path):
    asset = Asset()
    base = spin(20).astype("<f4")
    replaced = np.array([5, 6, 12], dtype="<u2")
    sparse = {"count": 3,
              "indices": {"bufferView": asset.view(replaced.tobytes()), "componentType": 5123},
              "values": {"bufferView": asset.view((-base[replaced]).tobytes())}}
    output = asset.accessor(asset.view(base.tobytes()), FLOAT, 20, "VEC4", sparse=sparse)
    asset.rotation(asset.node("Hips"), output, asset.times(20))
    return asset.write_glb(tmp_path / "in.glb")


def with_mesh(tmp_path):
    """A skinned-looking asset: a mesh, its own accessors, and two animations."""
    asset = Asset()
    position = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype="<f4")
    view = asset.view(position.tobytes(), target=34962)
    mesh_position = asset.accessor(view, FLOAT, 3, "VEC3", bounds=position)
    asset.doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": mesh_position}}]}]
    hips = asset.node("Hips")
    asset.doc["nodes"][hips]["mesh"] = 0
    spine = asset.node("Spine")
    times = asset.times(24)
    asset.rotation(hips, asset.keys(keys()), times, animation="Walk")
    asset.rotation(spine, asset.keys(quantize(keys(), SHORT), SHORT), times, animation="Run")
    return asset.write_gltf(tmp_path / "in.gltf")


CASES = {
    "glb": lambda p: linear(p, "glb"),
    "gltf-bin": lambda p: linear(p, "gltf"),
    "gltf-data-uri": lambda p: linear(p, "data"),
    "byte": lambda p: linear(p, "glb", BYTE),
    "short-min-max": lambda p: linear(p, "glb", SHORT, bounds=True),
    "float-min-max": lambda p: linear(p, "gltf", bounds=True),
    "cubicspline": cubicspline,
    "sparse": sparse,
    "mesh-two-animations": with_mesh,
}


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_repaired_files_pass_the_khronos_validator(tmp_path, validator, case):
    source = CASES[case](tmp_path)
    assert errors(validate(validator, source)) == []  # the synthetic input is valid glTF
    (tmp_path / "out").mkdir()
    target = tmp_path / "out" / ("out" + source.suffix)
    report = repair_file(source, target)
    assert report.needs_fix
    result = validate(validator, target)
    assert errors(result) == []
    assert result["issues"]["numWarnings"] == validate(validator, source)["issues"]["numWarnings"]


def test_the_validator_would_catch_stale_bounds(tmp_path, validator):
    # What the repair must avoid: negated keys under the old min/max are invalid glTF.
    source = linear(tmp_path, "gltf", bounds=True)
    doc = json.loads(source.read_text())
    data = np.frombuffer((tmp_path / "in.bin").read_bytes(), dtype="<f4").copy()
    data[:4 * 24] = -data[:4 * 24]
    (tmp_path / "in.bin").write_bytes(data.tobytes())
    source.write_text(json.dumps(doc))
    codes = {m["code"] for m in errors(validate(validator, source))}
    assert codes & {"ACCESSOR_MIN_MISMATCH", "ACCESSOR_MAX_MISMATCH"}
