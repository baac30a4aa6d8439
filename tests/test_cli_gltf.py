"""``eulerfilter fix`` and ``check`` on glTF files (through ``cli.main``), alone and in batches."""

from __future__ import annotations

import json

import numpy as np
import pytest
from gltf_synth import FLOAT, Asset, decoded, elements, shepperd, simple, spin

from eulerfilter.cli import main
from eulerfilter.commands.files import file_format


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


def flipped(tmp_path, name="walk.glb", container="glb"):
    return simple(tmp_path / name, shepperd(spin(30, 25.0)).astype("<f4"), container=container)


def continuous(values):
    values = decoded(values)
    return bool((np.sum(values[1:] * values[:-1], axis=1) >= 0).all())


def test_check_reports_flips_then_fix_makes_it_pass(tmp_path, capsys):
    source = flipped(tmp_path)
    code, out, err = run(capsys, "check", source)
    assert code == 1 and err == ""
    assert "NEEDS FIX" in out and "quaternion sign flip" in out and "Take/Hips (LINEAR)" in out
    code, out, err = run(capsys, "fix", source, "-o", tmp_path / "fixed.glb")
    assert code == 0, err
    assert continuous(elements(tmp_path / "fixed.glb", 0))
    code, out, _ = run(capsys, "check", tmp_path / "fixed.glb")
    assert code == 0 and out.strip().endswith("ok")


def test_fix_gltf_writes_the_bin_beside_the_output(tmp_path, capsys):
    source = flipped(tmp_path, "scene.gltf", "gltf")
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out" / "scene.gltf")
    assert code == 0, err
    assert (tmp_path / "out" / "scene.bin").exists()
    assert continuous(elements(tmp_path / "out" / "scene.gltf", 0))
    assert not continuous(elements(source, 0))  # the input is only read


def test_fix_in_place(tmp_path, capsys):
    source = flipped(tmp_path, "scene.gltf", "gltf")
    code, _, err = run(capsys, "fix", "--in-place", source)
    assert code == 0, err
    assert continuous(elements(source, 0))


def test_json_summary(tmp_path, capsys):
    source = flipped(tmp_path)
    code, out, _ = run(capsys, "check", "--json", source)
    [summary] = json.loads(out)
    assert code == 1 and summary["format"] == "gltf" and summary["container"] == "glb"
    assert summary["flips"] > 0 and summary["joints"] == 1
    assert summary["joint_details"][0]["interpolation"] == "LINEAR"


def test_folders_collect_gltf_and_glb(tmp_path, capsys):
    flipped(tmp_path, "a.glb")
    flipped(tmp_path, "b.gltf", "gltf")
    code, out, _ = run(capsys, "check", tmp_path)
    assert code == 1 and "a.glb: NEEDS FIX" in out and "b.gltf: NEEDS FIX" in out


@pytest.mark.parametrize(("source", "target"), [("a.glb", "b.gltf"), ("a.gltf", "b.glb"),
                                                ("a.glb", "b.bvh")])
def test_output_keeps_the_container(tmp_path, capsys, source, target):
    path = flipped(tmp_path, source, "glb" if source.endswith("glb") else "gltf")
    code, _, err = run(capsys, "fix", path, "-o", tmp_path / target)
    assert code == 2 and "the output keeps its format" in err
    assert not (tmp_path / target).exists()


def test_a_file_that_cannot_be_repaired_is_one_line_and_the_batch_goes_on(tmp_path, capsys):
    asset = Asset()
    output = asset.keys(shepperd(spin(20, 40.0)))
    asset.doc["meshes"] = [{"primitives": [{"attributes": {"COLOR_0": output}}]}]
    asset.rotation(asset.node("Hips"), output, asset.times(20))
    bad = asset.write_glb(tmp_path / "bad.glb")
    good = flipped(tmp_path, "good.glb")
    code, out, err = run(capsys, "fix", "--out-dir", tmp_path / "out", bad, good)
    assert code == 1
    [line] = err.splitlines()
    assert line.startswith(f"eulerfilter fix: error: {bad}: /accessors/0:")
    assert "not repaired" in line
    assert (tmp_path / "out" / "good.glb").exists() and not (tmp_path / "out" / "bad.glb").exists()
    code, _, err = run(capsys, "check", bad)
    assert code == 3 and "not repaired" in err


def test_content_decides_for_other_extensions(tmp_path, capsys):
    path = flipped(tmp_path, "walk.model")
    assert file_format(path) == "gltf"
    text = flipped(tmp_path, "scene.json-model", "data")
    assert file_format(text) == "gltf"
    code, out, _ = run(capsys, "check", path)
    assert code == 1 and "NEEDS FIX" in out


def test_a_broken_glb_is_one_line_naming_the_problem(tmp_path, capsys):
    path = tmp_path / "a.glb"
    path.write_bytes(b"glTF\x02\x00\x00\x00\x10\x00\x00\x00")
    code, _, err = run(capsys, "check", path)
    assert code == 3
    assert err == (f"eulerfilter check: error: {path}: the GLB header says 16 bytes, the file "
                   "has 12 (truncated or padded)\n")


def test_nothing_to_fix_copies_byte_for_byte(tmp_path, capsys):
    path = simple(tmp_path / "a.glb", spin(10).astype("<f4"))
    code, _, _ = run(capsys, "fix", path, "--suffix", ".fixed")
    assert code == 0
    assert (tmp_path / "a.fixed.glb").read_bytes() == path.read_bytes()
    assert FLOAT  # the synthetic file is FLOAT


def test_parallel_jobs_report_each_file(tmp_path, capsys):
    good = flipped(tmp_path, "good.glb")
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF\x01\x00\x00\x00\x0c\x00\x00\x00")
    code, out, err = run(capsys, "check", "--jobs", "2", good, bad)
    assert code == 3
    assert err == (f"eulerfilter check: error: {bad}: expected a GLB container of version 2, "
                   "got version 1\n")
    assert f"{good}: NEEDS FIX" in out


def test_unwritable_output_folder_is_one_line(tmp_path, capsys):
    source = flipped(tmp_path, "scene.gltf", "gltf")
    (tmp_path / "blocked").write_text("a file where a folder should be")
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "blocked" / "scene.gltf")
    assert code == 1
    [line] = err.splitlines()
    assert line.startswith("eulerfilter fix: error: ") and "cannot write" in line
    assert "Traceback" not in err


def test_suffix_beside_the_input_gives_the_output_its_own_bin(tmp_path, capsys):
    source = flipped(tmp_path, "scene.gltf", "gltf")
    bin_before = (tmp_path / "scene.bin").read_bytes()
    code, _, err = run(capsys, "fix", source, "--suffix", ".fixed")
    assert code == 0, err
    assert (tmp_path / "scene.bin").read_bytes() == bin_before
    doc = json.loads((tmp_path / "scene.fixed.gltf").read_text())
    assert doc["buffers"][0]["uri"] == "scene.fixed.bin"
    assert continuous(elements(tmp_path / "scene.fixed.gltf", 0))


def test_relative_images_of_a_moved_output_are_a_warning(tmp_path, capsys):
    asset = Asset()
    asset.rotation(asset.node("Hips"), asset.keys(shepperd(spin(20, 40.0))), asset.times(20))
    asset.doc["images"] = [{"uri": "skin.png"}]
    source = asset.write_gltf(tmp_path / "scene.gltf")
    code, _, err = run(capsys, "fix", source, "-o", tmp_path / "out" / "scene.gltf")
    assert code == 0
    assert err == (f"eulerfilter fix: warning: {tmp_path / 'out' / 'scene.gltf'}: 1 relative "
                   "image path kept as authored now resolves from the output's folder: "
                   "skin.png\n")


def test_two_documents_naming_one_buffer_file_into_one_folder_are_refused(tmp_path, capsys):
    for sub, degrees in (("a", 25.0), ("b", 40.0)):
        (tmp_path / sub).mkdir()
        simple(tmp_path / sub / "data.gltf", shepperd(spin(30, degrees)).astype("<f4"),
               container="gltf")
        (tmp_path / sub / "data.gltf").rename(tmp_path / sub / f"{sub}.gltf")  # uri data.bin
    code, _, err = run(capsys, "fix", tmp_path / "a" / "a.gltf", tmp_path / "b" / "b.gltf",
                       "--out-dir", tmp_path / "out")
    assert code == 2
    assert err == (f"eulerfilter fix: error: {tmp_path}/a/a.gltf and {tmp_path}/b/b.gltf would "
                   f"both write the buffer file {tmp_path}/out/data.bin (buffer uris 'data.bin' "
                   "and 'data.bin'), and one document would read the other's data; write them "
                   "to different folders\n")
    assert not (tmp_path / "out").exists()
    # Beside their inputs they do not meet: each keeps its own buffer.
    code, _, err = run(capsys, "fix", tmp_path / "a" / "a.gltf", tmp_path / "b" / "b.gltf",
                       "--suffix", "_fixed")
    assert code == 0, err


def test_limits_on_a_gltf_file_are_named_as_not_applied(tmp_path, capsys):
    source = flipped(tmp_path)
    code, _, err = run(capsys, "check", source, "--range", "-10:10")
    assert code == 1  # the flips, as without limits
    assert (f"warning: {source}: --limits and --range apply to BVH joints; not applied to "
            "this glTF file") in err
