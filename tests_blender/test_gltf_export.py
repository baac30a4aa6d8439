"""glTF files from a real exporter: Blender's own glTF exporter on the committed BVH excerpt.

The exporter's rotation keys are re-signed the way a matrix-based converter does (each
quaternion with its largest component positive), then repaired by ``eulerfilter.gltf``. The
repair must leave every key equal to the exporter's up to its sign, make every consecutive
dot product >= 0, change no byte outside the rotation keys, and pass the Khronos glTF
validator (npm ``gltf-validator`` under node, installed into ``.cache/gltf-validator``;
skipped with one line where node is absent).
"""

import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import EXCERPT

from eulerfilter.gltf import check_file, repair_file

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tests" / "gltf_validate.js"


@pytest.fixture(scope="module")
def validator():
    if shutil.which("node") is None:
        pytest.skip("node is not installed: the Khronos glTF validator cannot run")
    folder = Path(os.environ.get("EULERFILTER_GLTF_VALIDATOR", ROOT / ".cache" / "gltf-validator"))
    if not (folder / "node_modules" / "gltf-validator" / "package.json").exists():
        npm = shutil.which("npm")
        assert npm is not None, "node is installed but npm is not: cannot install gltf-validator"
        folder.mkdir(parents=True, exist_ok=True)
        done = subprocess.run([npm, "install", "--prefix", str(folder), "--no-audit",
                               "--no-fund", "--silent", "gltf-validator"], capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
    return folder


def validation_errors(validator, path):
    done = subprocess.run(["node", str(SCRIPT), str(validator), str(path)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    return [m for m in report["issues"]["messages"] if m["severity"] == 0]


#: Blender's import and export, in a process of its own: bpy 4.2 crashes at exit once its
#: glTF exporter has run, so the child leaves with os._exit once the file is written.
EXPORT = """
import os, sys
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
done = bpy.ops.import_anim.bvh(filepath=sys.argv[1], rotate_mode="NATIVE") == {"FINISHED"}
done = done and bpy.ops.export_scene.gltf(filepath=sys.argv[2], export_format=sys.argv[3],
                                          export_animations=True) == {"FINISHED"}
sys.stdout.flush()
sys.stderr.flush()
os._exit(0 if done else 1)
"""


def export(tmp_path, fmt):
    name = "walk.glb" if fmt == "GLB" else "walk.gltf"
    path = tmp_path / "export" / name
    path.parent.mkdir()
    done = subprocess.run([sys.executable, "-c", EXPORT, str(EXCERPT), str(path), fmt],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert path.exists()
    return path


def parts(path):
    """(document, buffer bytes, how to write them back) of a GLB or a .gltf with one .bin."""
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        size = struct.unpack_from("<I", raw, 12)[0]
        doc = json.loads(raw[20:20 + size])
        start = 20 + size + 8
        data = bytearray(raw[start:start + struct.unpack_from("<I", raw, 20 + size)[0]])

        def save(new):
            path.write_bytes(raw[:start] + bytes(new) + raw[start + len(new):])
    else:
        doc = json.loads(raw)
        binary = path.parent / doc["buffers"][0]["uri"]
        data = bytearray(binary.read_bytes())

        def save(new):
            binary.write_bytes(bytes(new))
    return doc, data, save


def rotation_keys(doc, data):
    """{accessor: (byte offsets of each key, keys)} of every rotation sampler output."""
    out = {}
    for animation in doc.get("animations", []):
        for channel in animation["channels"]:
            if channel["target"].get("path") != "rotation":
                continue
            index = animation["samplers"][channel["sampler"]]["output"]
            accessor = doc["accessors"][index]
            assert accessor["componentType"] == 5126 and "sparse" not in accessor
            view = doc["bufferViews"][accessor["bufferView"]]
            stride = view.get("byteStride", 16)
            start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
            offsets = start + stride * np.arange(accessor["count"])
            keys = np.array([struct.unpack_from("<4f", data, int(o)) for o in offsets])
            out[index] = (offsets, keys)
    return out


def resign(path):
    """Re-sign every rotation key Shepperd-style in place; return the exporter's keys."""
    doc, data, save = parts(path)
    exported = rotation_keys(doc, data)
    for offsets, keys in exported.values():
        biggest = np.abs(keys).argmax(axis=1)
        sign = np.sign(keys[np.arange(len(keys)), biggest])
        for offset, key in zip(offsets, keys * sign[:, None], strict=True):
            struct.pack_into("<4f", data, int(offset), *key.astype(np.float32))
    save(data)
    return exported


@pytest.mark.parametrize("fmt", ["GLB", "GLTF_SEPARATE"])
def test_blender_export_resigned_then_repaired(tmp_path, validator, fmt):
    source = export(tmp_path, fmt)
    exported = resign(source)
    assert validation_errors(validator, source) == []
    report = check_file(source)
    assert report.needs_fix and len(report.channels) == len(exported)
    target = tmp_path / "out" / source.name
    target.parent.mkdir()
    repair_file(source, target)
    assert validation_errors(validator, target) == []
    doc_in, data_in, _ = parts(source)
    doc_out, data_out, _ = parts(target)
    assert doc_out == doc_in and len(data_out) == len(data_in)
    repaired = rotation_keys(doc_out, data_out)
    changed = np.zeros(len(data_in), dtype=bool)
    for index, (offsets, keys) in repaired.items():
        original = exported[index][1].astype(np.float32).astype(float)
        # Each key is the exporter's up to its sign, exactly; consecutive keys agree in sign.
        assert ((keys == original) | (keys == -original)).all(axis=1).all()
        assert (np.sum(keys[1:] * keys[:-1], axis=1) >= 0).all()
        for offset in offsets:
            changed[int(offset):int(offset) + 16] = True
    before = np.frombuffer(bytes(data_in), dtype=np.uint8)
    after = np.frombuffer(bytes(data_out), dtype=np.uint8)
    assert (before[~changed] == after[~changed]).all()
    assert not check_file(target).needs_fix
