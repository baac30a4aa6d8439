"""``check``/``fix --report R.html|.csv|.json``: one report of a batch, the same facts in each."""

from __future__ import annotations

import csv
import html.parser
import io
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from eulerfilter.bvh import JointSpec, format_bvh
from eulerfilter.cli import main

SPEC = [JointSpec("Hips", None, (0, 0, 0), ("Xposition", "Yposition", "Zposition",
                                            "Zrotation", "Yrotation", "Xrotation"))]
WRAPPED = format_bvh(SPEC, [[0, 0, 0, 170, 10, 0], [0, 0, 0, -175, 10, 0],
                            [0, 0, 0, -20, 170, -170]], 0.01, decimals=4)
CLEAN = format_bvh(SPEC, [[0, 0, 0, 10, 10, 0], [1, 2, 3, 12, 11, 1]], 0.01, decimals=4)
BROKEN = "HIERARCHY\nROOT Hips\n{\n"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def library(tmp_path):
    folder = tmp_path / "lib"
    (folder / "sub").mkdir(parents=True)
    (folder / "wrapped.bvh").write_text(WRAPPED)
    (folder / "sub" / "clean.bvh").write_text(CLEAN)
    (folder / "broken.bvh").write_text(BROKEN)
    return folder


def json_report(capsys, library, tmp_path, command="check", *extra):
    path = tmp_path / "r.json"
    code, out, err = run(capsys, command, library, *extra, "--report", path, "--json")
    return code, json.loads(out), json.loads(path.read_text()), err


def test_json_report_summary_matches_the_per_file_summaries(capsys, library, tmp_path):
    code, printed, report, err = json_report(capsys, library, tmp_path)
    assert code == 3  # one file not checked
    checked = [s for s in printed if "error" not in s]
    summary = report["summary"]
    assert report["command"] == "check"
    assert summary["files"] == 3 and summary["checked"] == 2 and summary["flagged"] == 1
    assert summary["wraps"] == sum(s["wraps"] for s in checked) == 1
    assert summary["flips"] == sum(s["flips"] for s in checked) == 1
    assert summary["joints"] == sum(s["joints"] for s in checked)
    assert summary["real_jumps"] == sum(len(s["real_jumps"]) for s in checked)
    [missing] = summary["not_checked"]
    assert missing["file"].endswith("broken.bvh") and missing["reason"] in err
    statuses = {Path(f["file"]).name: f["status"] for f in report["files"]}
    assert statuses == {"wrapped.bvh": "needs fix", "clean.bvh": "ok",
                        "broken.bvh": "not checked"}


def test_csv_rows_are_the_json_rows(capsys, library, tmp_path):
    _, _, report, _ = json_report(capsys, library, tmp_path)
    path = tmp_path / "r.csv"
    run(capsys, "check", library, "--report", path)
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    assert rows == [{k: str(v) for k, v in row.items()} for row in report["rows"]]
    hips = [r for r in rows if r["file"].endswith("wrapped.bvh")]
    assert [(r["joint"], r["seq"], r["wraps"], r["flips"]) for r in hips] == [
        ("Hips", "ZYX", "1", "1")]


def test_fix_report_adds_what_changed(capsys, library, tmp_path):
    out_dir = tmp_path / "out"
    code, printed, report, _ = json_report(capsys, library, tmp_path, "fix",
                                           "--out-dir", out_dir)
    assert code == 1  # the broken file
    assert report["command"] == "fix" and report["summary"]["changed"] == 1
    [wrapped] = [f for f in report["files"] if f["file"].endswith("wrapped.bvh")]
    assert wrapped["status"] == "fixed" and Path(wrapped["output"]) == out_dir / "wrapped.bvh"
    assert wrapped["channels_changed"] == [s for s in printed if "error" not in s
                                           and s["needs_fix"]][0]["channels_changed"] > 0
    [row] = [r for r in report["rows"] if r["file"].endswith("wrapped.bvh")]
    assert row["repaired_steps"] == 2 and Path(row["output"]).is_file()


class Page(html.parser.HTMLParser):
    """What the tests look for in the page: tags, resource attributes, text by section."""

    def __init__(self):
        super().__init__()
        self.tags, self.resources, self.ids, self.text = [], [], [], []
        self.cells_by_table, self.flagged = [], []
        self.svgs = {}  # flagged file -> pictures drawn under its heading
        self._in_flagged = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append(tag)
        self.resources += [attrs[a] for a in ("src", "href") if a in attrs]
        if "id" in attrs:
            self.ids.append(attrs["id"])
        if tag == "table":
            self.cells_by_table.append(0)
        if tag == "tr" and self.cells_by_table:
            self.cells_by_table[-1] += 1
        self._in_flagged = tag == "h3" and attrs.get("class") == "flagged-file"
        if tag == "svg" and self.flagged:
            self.svgs[self.flagged[-1]] += 1

    def handle_data(self, data):
        self.text.append(data)
        if self._in_flagged:
            self.flagged.append(data)
            self.svgs[data] = 0
            self._in_flagged = False


def test_html_report_is_self_contained_and_shows_the_flagged_file(capsys, library, tmp_path):
    path = tmp_path / "r.html"
    _, _, report, _ = json_report(capsys, library, tmp_path)
    code, _, _ = run(capsys, "check", library, "--report", path)
    assert code == 3
    page = Page()
    page.feed(path.read_text())
    assert page.resources == [] and "link" not in page.tags and "iframe" not in page.tags
    assert "http" not in path.read_text().replace("http://www.w3.org/2000/svg", "")
    assert [Path(name).name for name in page.flagged] == ["wrapped.bvh"]
    assert page.tags.count("svg") == 1 and "polyline" in page.tags  # the worst joint, drawn
    assert page.tags.count("script") == 1
    # files table: head + 3 files; joints table: head + one row per file and joint
    assert page.cells_by_table == [1 + 3, 1 + sum(1 for r in report["rows"] if r["joint"])]
    text = "".join(page.text)
    assert "broken.bvh" in text and report["summary"]["not_checked"][0]["reason"] in text


def test_report_with_another_extension_is_a_usage_error(capsys, library, tmp_path):
    code, _, err = run(capsys, "check", library, "--report", tmp_path / "r.txt")
    assert code == 2 and ".html, .csv or .json" in err
    assert not (tmp_path / "r.txt").exists()


def test_report_that_cannot_be_written_fails_with_its_name(capsys, library, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run(capsys, "check", library / "wrapped.bvh", "--report", blocker / "r.json")
    assert code == 1 and "--report" in err and "r.json" in err


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium absent (Debian: apt-get "
                    "install chromium): the rendering of the HTML report is not tested")
def test_html_report_renders_in_headless_chromium(capsys, library, tmp_path):
    path = tmp_path / "r.html"
    run(capsys, "check", library, "--report", path)
    command = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
               f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run([*command, "--dump-dom", path.as_uri()], capture_output=True,
                         text=True, timeout=120, check=True).stdout
    page = Page()
    page.feed(dom)
    assert [Path(name).name for name in page.flagged] == ["wrapped.bvh"]
    assert "svg" in page.tags and "polyline" in page.tags
    shot = tmp_path / "shot.png"
    subprocess.run([*command, "--window-size=900,700", f"--screenshot={shot}", path.as_uri()],
                   capture_output=True, timeout=120, check=True)
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 5000


def test_gltf_files_are_in_the_report_too(capsys, library, tmp_path):
    from gltf_synth import shepperd, simple, spin

    simple(library / "spin.glb", shepperd(spin(30, 25.0)).astype("<f4"))
    code, printed, report, _ = json_report(capsys, library, tmp_path)
    [gltf] = [s for s in printed if s.get("format") == "gltf"]
    assert gltf["flips"] > 0
    [entry] = [f for f in report["files"] if f["format"] == "gltf"]
    assert entry["status"] == "needs fix" and entry["flips"] == gltf["flips"]
    assert report["summary"]["flagged"] == 2
    assert report["summary"]["flips"] == sum(s["flips"] for s in printed if "error" not in s)
    path = tmp_path / "r.html"
    run(capsys, "check", library, "--report", path)
    page = Page()
    page.feed(path.read_text())
    assert sorted(Path(name).name for name in page.flagged) == ["spin.glb", "wrapped.bvh"]
    assert page.tags.count("svg") == 2  # the glTF channel's keys, before and after, too
    assert "Hips (xyzw)" in "".join(page.text)


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium absent (Debian: apt-get "
                    "install chromium): the sorting script of the HTML report is not tested")
def test_clicking_a_column_head_sorts_the_table_in_chromium(capsys, library, tmp_path):
    for index in range(3):  # files with 0, 1, 2, 3 wraps, written out of order
        (library / f"w{index}.bvh").write_text(format_bvh(SPEC, [
            [0, 0, 0, 170, 10, 0], *([[0, 0, 0, -175, 10, 0], [0, 0, 0, 170, 10, 0]]
                                     * (2 - index))][:1 + 2 * (2 - index)], 0.01, decimals=4))
    path = tmp_path / "r.html"
    _, _, report, _ = json_report(capsys, library, tmp_path)
    run(capsys, "check", library, "--report", path)
    column = ["file", "format", "status", "frames", "joints", "wraps"].index("wraps") + 1
    click = (f"<script>var th = document.querySelector('table th:nth-child({column})');"
             "th.click(); th.click();</script></body>")  # twice: largest first
    clicked = tmp_path / "clicked.html"
    clicked.write_text(path.read_text().replace("</body>", click))
    dom = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                          f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom",
                          clicked.as_uri()], capture_output=True, text=True, timeout=120,
                         check=True).stdout
    table = dom.split("<table", 1)[1].split("</table>", 1)[0]
    names = [row.split("<td>", 1)[1].split("<", 1)[0] for row in table.split("<tr")[2:]]
    wraps = {f["file"]: -1 if f["wraps"] == "" else f["wraps"] for f in report["files"]}
    assert len(names) == len(wraps) == 6
    assert [wraps[n] for n in names] == sorted(wraps.values(), reverse=True)
    assert names != [f["file"] for f in report["files"]]  # the order did change


def test_names_from_files_are_text_in_the_page(capsys, tmp_path):
    spec = [JointSpec("<b>Hips&amp;", None, (0, 0, 0), ("Zrotation", "Yrotation", "Xrotation"))]
    folder = tmp_path / "lib"
    folder.mkdir()
    (folder / "<i>take.bvh").write_text(format_bvh(spec, [[170, 10, 0], [-175, 10, 0]], 0.01))
    path = tmp_path / "r.html"
    code, _, _ = run(capsys, "check", folder, "--report", path)
    assert code == 1
    page = Page()
    page.feed(path.read_text())
    cards = [name for name in page.ids if name.startswith("count-")]
    assert "i" not in page.tags and page.tags.count("b") == len(cards) == 8  # the cards' own
    text = "".join(page.text)
    assert "<b>Hips&amp;" in text and "<i>take.bvh" in text


def test_report_carries_wobble_and_order_advice(capsys, tmp_path):
    # An arm raised to within 2 degrees of lock in ZXY (an order check advises against):
    # the report's joint rows and the page say how much a step wobbles and which order
    # stays clear of lock, as check's own text does.
    import numpy as np

    t = np.linspace(0, 1, 120)
    arm = np.stack([40 * np.sin(5 * t), 88 * np.sin(np.pi * t), 60 * np.cos(4 * t)], -1)
    arm[60, 0] += 180.0  # one flipped frame, so the file is flagged
    arm[60, 1] = 180.0 - arm[60, 1]
    arm[60, 2] += 180.0
    channels = ("Zrotation", "Xrotation", "Yrotation")
    spec = [JointSpec("UpperArm_R", None, (0, 0, 0), channels)]
    (tmp_path / "arm.bvh").write_text(format_bvh(spec, arm, 1 / 30, decimals=6))
    code, out, _ = run(capsys, "check", tmp_path / "arm.bvh", "--report", tmp_path / "r.json")
    assert code == 1
    facts = json.loads((tmp_path / "r.json").read_text())
    [row] = [r for r in facts["rows"] if r["joint"] == "UpperArm_R"]
    assert row["worst_wobble_before"] > 90 > 5 > row["worst_wobble_after"]
    assert row["lock_clearance"] == pytest.approx(2.0, abs=0.1)
    # the CSV's advice is check's own order sentence (one function words both)
    [line] = [line for line in out.splitlines() if line.startswith("  order      UpperArm_R: ")]
    assert row["advice"] == line.split("UpperArm_R: ", 1)[1]
    assert row["advice"].startswith("ZXY comes within 2.0 deg of lock; ")
    assert row["advice"].endswith(" deg away") and "XZY" in row["advice"]
    code, _, _ = run(capsys, "check", tmp_path / "arm.bvh", "--report", tmp_path / "r.html")
    page = (tmp_path / "r.html").read_text()
    assert 'class="wobble"' in page and row["advice"] in page


def usd_lid(path, angles):
    """A USD file of one rotateXYZ op keyed at frames 0, 1, 2... with ``angles`` (x, y, z)."""
    pytest.importorskip("pxr", reason="usd-core absent: the USD pictures are not tested")
    from pxr import Gf, Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(path))
    op = UsdGeom.Xform.Define(stage, "/Lid").AddRotateXYZOp()
    for time, angle in enumerate(angles):
        op.Set(Gf.Vec3f(*angle), time)
    stage.GetRootLayer().Save()


@pytest.fixture
def usd_library(tmp_path):
    folder = tmp_path / "usd"
    folder.mkdir()
    # A wrap (170 -> -175 about z) and a flip (the other branch at frame 3): flagged.
    usd_lid(folder / "wrapped.usda", [(0, 0, 150), (0, 0, 170), (0, 0, -175),
                                      (-180, 170, 5), (0, 10, -170)])
    usd_lid(folder / "clean.usda", [(0, 0, 10), (0, 0, 20), (0, 0, 30)])
    return folder


def test_a_flagged_usd_file_gets_its_picture_and_a_clean_one_none(capsys, usd_library,
                                                                  tmp_path):
    path = tmp_path / "r.html"
    code, _, _ = run(capsys, "check", usd_library, "--report", path)
    assert code == 1
    page = Page()
    page.feed(path.read_text())
    assert {Path(name).name: count for name, count in page.svgs.items()} == {"wrapped.usda": 1}
    text = "".join(page.text)
    assert "/Lid.xformOp:rotateXYZ (xyz): " in text  # the op, its sequence, its time codes
    assert "worst wobble" in text  # measured for a three-axis op, as for a BVH joint


def test_usd_picture_is_the_curve_before_and_after(usd_library):
    pytest.importorskip("pxr", reason="usd-core absent: the USD pictures are not tested")
    from eulerfilter.commands.files import FileTask, check_file

    summary = check_file(FileTask(str(usd_library / "wrapped.usda"), sketches=3))
    [sketch] = summary.sketches
    assert sketch.joint == "/Lid.xformOp:rotateXYZ" and sketch.seq == "xyz"
    assert sketch.frames == (0, 1, 2, 3, 4)
    assert sketch.before[2] == (150.0, 170.0, -175.0, 5.0, -170.0)  # z as stored
    assert sketch.after[2] == (150.0, 170.0, 185.0, 185.0, 190.0)  # z as fix writes it
    assert check_file(FileTask(str(usd_library / "clean.usda"), sketches=3)).sketches == ()


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium absent (Debian: apt-get "
                    "install chromium): the USD pictures of the HTML report are not rendered")
def test_usd_pictures_render_in_headless_chromium(capsys, usd_library, tmp_path):
    path = tmp_path / "r.html"
    run(capsys, "check", usd_library, "--report", path)
    dom = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                          "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
                          "--dump-dom", path.as_uri()], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    page = Page()
    page.feed(dom)
    assert {Path(name).name: count for name, count in page.svgs.items()} == {"wrapped.usda": 1}
    assert "polyline" in page.tags


def test_a_report_gathered_as_files_complete_is_the_report_of_the_batch(library, tmp_path):
    # Results handed over one by one, in the order workers finish them, give the report of
    # the whole batch at once: files in input order, the same facts, page, CSV and JSON.
    from eulerfilter.commands.files import FileTask, check_file
    from eulerfilter.commands.library import LibraryReport, report_facts, write_report

    names = sorted(str(p) for p in library.rglob("*.bvh"))
    summaries = [check_file(FileTask(name, sketches=3)) for name in names]
    report = LibraryReport("check")
    for index in reversed(range(len(summaries))):
        report.add(summaries[index], index=index)
    assert report.facts() == report_facts(summaries, "check")
    for suffix in (".html", ".csv", ".json"):
        write_report(tmp_path / f"all{suffix}", summaries)
        report.write(tmp_path / f"streamed{suffix}")
        assert (tmp_path / f"streamed{suffix}").read_text() == (
            tmp_path / f"all{suffix}").read_text()


def test_every_format_is_summarised_by_the_one_type(library, usd_library):
    from gltf_synth import shepperd, simple, spin

    from eulerfilter.commands.files import FileTask, check_file
    from eulerfilter.commands.report import FileSummary, JointSummary

    simple(library / "spin.glb", shepperd(spin(30, 25.0)).astype("<f4"))
    names = [library / "wrapped.bvh", usd_library / "wrapped.usda", library / "spin.glb"]
    summaries = [check_file(FileTask(str(name), sketches=3)) for name in names]
    assert [type(s) for s in summaries] == [FileSummary] * 3
    assert [s.format for s in summaries] == ["bvh", "usd", "gltf"]
    assert all(type(j) is JointSummary for s in summaries for j in s.joint_details)
    assert all(s.needs_fix and len(s.sketches) == 1 for s in summaries)  # a picture each
    assert [s.sketches[0].unit for s in summaries] == ["frames", "time codes", "keys"]


def test_the_command_line_hands_each_file_to_the_report_as_it_ends(capsys, library, tmp_path,
                                                                    monkeypatch):
    from eulerfilter.commands import batch
    from eulerfilter.commands import library as library_module
    added: list[str] = []
    moved: list[int] = []
    original_add, original_update = library_module.LibraryReport.add, batch.Progress.update

    def add(self, summary, index=None):
        added.append(Path(summary.file).name)
        original_add(self, summary, index=index)

    def update(self, name):
        moved.append(len(added))  # the bar moves once the report has the file
        original_update(self, name)

    monkeypatch.setattr(library_module.LibraryReport, "add", add)
    monkeypatch.setattr(batch.Progress, "update", update)
    path = tmp_path / "r.json"
    run(capsys, "check", library, "--report", path, "--jobs", "1")
    assert sorted(added) == ["broken.bvh", "clean.bvh", "wrapped.bvh"]
    assert moved == [1, 2, 3]
    assert [f["file"] for f in json.loads(path.read_text())["files"]] == sorted(
        str(p) for p in library.rglob("*.bvh"))
