"""The lint agrees with the repair (issue 19, item 4): ``check OPTS`` passes what ``fix OPTS``
wrote, for every option of ``fix`` that changes the answer; limits entries that match no
joint are named on stderr and counted."""

from __future__ import annotations

import json

import pytest
from conftest import EXCERPT_DIR

from eulerfilter.cli import main

KNEE = '["*Knee"]\nXrotation = [-10, 170]\n["*knee"]\nX = [-10, 170]\n[Tail]\nX = [0, 1]\n'

OPTIONS = {
    "default": [],
    "threshold": ["--threshold", "12"],
    "range": ["--range", "-360:360"],
    "limits": ["--limits", "{limits}"],
    "reorder-auto": ["--reorder", "auto"],
    "reorder-glob": ["--reorder", "*Upperarm=XZY", "--reorder", "*Hand=YXZ"],
    "all": ["--threshold", "45", "--limits", "{limits}", "--reorder", "auto"],
}
FILES = ["cmu_iclone_005_07.bvh", "cmu_crlf_05_06.bvh", "cmu_iclone_005_19.bvh"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
@pytest.mark.parametrize("options", sorted(OPTIONS))
@pytest.mark.parametrize("name", FILES)
def test_a_file_written_by_fix_opts_passes_check_opts(tmp_path, capsys, name, options):
    limits = tmp_path / "limits.toml"
    limits.write_text('["*Thigh"]\nX = [-120, 60]\n["*Upperarm"]\nZ = [-170, 170]\n')
    opts = [o.replace("{limits}", str(limits)) for o in OPTIONS[options]]
    fixed = tmp_path / "fixed.bvh"
    code, _, err = run(capsys, "fix", EXCERPT_DIR / name, "-o", fixed, *opts)
    assert code == 0, err
    code, out, err = run(capsys, "check", fixed, *opts)
    assert code == 0, out + err
    assert out.startswith(f"{fixed}: ok")
    # The original fails the same lint exactly when fix changed it (with a threshold of 12
    # the one flip of 005_07 is a real jump, which keeps the file's reading: nothing to do).
    changed = fixed.read_bytes() != (EXCERPT_DIR / name).read_bytes()
    assert run(capsys, "check", EXCERPT_DIR / name, *opts)[0] == int(changed)
    assert changed or options == "threshold"  # the other cases do repair something


def test_unmatched_limits_entries_are_named_and_counted(tmp_path, capsys):
    limits = tmp_path / "limits.toml"
    limits.write_text(KNEE)
    source = EXCERPT_DIR / "cmu_crlf_05_06.bvh"  # cgspeed names: LeftLeg, RightLeg, no knee
    code, out, err = run(capsys, "check", source, "--limits", limits)
    assert "limits entry '*Knee' matches no joint" in err
    assert "limits entry '*knee' matches no joint" in err
    assert "limits entry 'Tail' matches no joint" in err
    assert "  limits: 3 entries match no joint" in out
    code, out, err = run(capsys, "check", source, "--limits", limits, "--json")
    assert json.loads(out)[0]["unmatched_limits"] == ["*Knee", "*knee", "Tail"]
    # A glob that matches in one case only is named in the other.
    limits.write_text('["*Leg"]\nX = [-180, 180]\n["*leg"]\nX = [-180, 180]\n')
    code, out, err = run(capsys, "check", source, "--limits", limits, "--json")
    assert json.loads(out)[0]["unmatched_limits"] == ["*leg"]
    assert err.count("matches no joint") == 1
    fixed = tmp_path / "fixed.bvh"
    code, out, err = run(capsys, "fix", source, "-o", fixed, "--limits", limits)
    assert code == 0 and "limits entry '*leg' matches no joint" in err
