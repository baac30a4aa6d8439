"""A fast start (issue 18, item 6): ``--help`` imports only what it shows.

``eulerfilter --help`` lists the commands from ``eulerfilter.commands.SUMMARIES``, and a
command's module loads the formats, the report and the executors when it runs, not when its
parser is built. What each start imports is read from ``sys.modules`` of a fresh interpreter;
no test here times anything.
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys

import pytest

from eulerfilter.cli import COMMANDS, _named_command, build_parser
from eulerfilter.commands import SUMMARIES

# Run as `python -m eulerfilter ARGS`, then print the imported modules on stderr's last line.
PROBE = """\
import json, runpy, sys
sys.argv = ["eulerfilter", *sys.argv[1:]]
try:
    runpy.run_module("eulerfilter", run_name="__main__", alter_sys=True)
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""

#: What no ``--help`` needs: the formats, the report, the per-file work, the executors, the
#: TOML parser, and ``numpy.ma`` (which NumPy imports on first use, in tens of milliseconds).
HEAVY = ("eulerfilter.bvh", "eulerfilter.usd", "eulerfilter.gltf", "eulerfilter.commands.report",
         "eulerfilter.commands.files", "eulerfilter.commands.library", "eulerfilter.plot",
         "multiprocessing", "numpy.ma", "matplotlib", "tomllib")


def imported(*argv: str) -> tuple[int, set[str], str]:
    """Exit code, imported modules and standard output of ``python -m eulerfilter ARGV``."""
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True,
                          check=False)
    probe = json.loads(done.stderr.splitlines()[-1])
    return probe["code"], set(probe["modules"]), done.stdout


def loaded(modules: set[str], packages) -> list[str]:
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in packages))


def test_top_level_help_imports_no_command():
    code, modules, out = imported("--help")
    assert code == 0 and "usage: eulerfilter" in out
    assert loaded(modules, HEAVY) == []
    assert loaded(modules, [f"eulerfilter.commands.{name}" for name in COMMANDS]) == []


@pytest.mark.parametrize("command", ["check", "fix"])
def test_command_help_imports_neither_the_work_nor_the_report(command):
    code, modules, out = imported(command, "--help")
    assert code == 0 and f"usage: eulerfilter {command}" in out
    assert loaded(modules, HEAVY) == []
    others = [f"eulerfilter.commands.{name}" for name in COMMANDS if name != command]
    assert loaded(modules, others) == []


def test_a_command_that_runs_still_finds_what_it_imports_late(tmp_path):
    walk = tmp_path / "walk.bvh"
    walk.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n"
                    " CHANNELS 3 Zrotation Xrotation Yrotation\n}\n"
                    "MOTION\nFrames: 2\nFrame Time: 0.01\n170 0 0\n-170 0 0\n")
    code, modules, out = imported("check", str(walk))
    assert code == 1 and "walk.bvh" in out
    assert "eulerfilter.commands.report" in modules


def test_the_listed_summaries_are_the_commands_own():
    """The stubs of a partly built parser show what the full parser shows."""
    assert COMMANDS == tuple(SUMMARIES) == ("fix", "check", "plot", "convert", "demo")
    full = build_parser().format_help()
    assert build_parser([]).format_help() == full
    assert build_parser(["plot"]).format_help() == full


@pytest.mark.parametrize("argv,expected", [
    ([], []),
    (["--help"], []),
    (["--version"], []),
    (["check", "a.bvh"], ["check"]),
    (["--bogus", "fix", "a.bvh"], ["fix"]),  # argparse too: the unknown option is reported later
    (["--", "demo"], ["demo"]),
    (["-", "fix"], []),  # "-" is the (invalid) command, as argparse reads it
    (["-1", "fix"], []),  # so is a negative number
    (["walk.bvh", "check"], []),
    (["fix", "check"], ["fix"]),
])
def test_the_named_command_is_the_one_argparse_reads(argv, expected):
    assert _named_command(argv) == expected


def fresh_output(code: str, compiled: str | None = None) -> str:
    """What ``code`` prints in a fresh interpreter; ``compiled`` the EULERFILTER_NO_COMPILED
    value (None: unset, the automatic choice)."""
    env = {k: v for k, v in os.environ.items() if k != "EULERFILTER_NO_COMPILED"}
    if compiled is not None:
        env["EULERFILTER_NO_COMPILED"] = compiled
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=env)
    return done.stdout


def test_the_library_does_not_load_numpy_ma_to_refuse_masked_arrays():
    code = ("import sys, numpy as np, eulerfilter as ef\n"
            "q = ef.euler_to_quat(np.linspace(0, 9, 30).reshape(10, 3), 'ZXY')\n"
            "ef.unroll(ef.quat_to_euler(q, 'ZXY'), 'ZXY')\n"
            "ef.closest_euler(np.zeros(3), 'xyz', reference=np.ones(3))\n"
            "print('numpy.ma' in sys.modules)\n")
    # The NumPy path: numba, where the compiled path runs, loads numpy.ma itself.
    assert fresh_output(code, compiled="1") == "False\n"


def test_the_command_line_defaults_are_the_librarys():
    """``_common`` names the defaults so that no parser loads a format; they must agree."""
    from eulerfilter import gltf
    from eulerfilter.commands import _common

    bvh_repair = importlib.import_module("eulerfilter.bvh.repair")  # (not the function)

    usd = pytest.importorskip("eulerfilter.usd", exc_type=ImportError)
    assert _common.REAL_JUMP_DEG == bvh_repair.REAL_JUMP_DEG == usd.REAL_JUMP_DEG \
        == gltf.REAL_JUMP_DEG
    assert _common.LOCK_MARGIN_DEG == bvh_repair.LOCK_MARGIN_DEG == usd.LOCK_MARGIN_DEG


def test_a_small_call_does_not_load_the_compiled_path():
    # Loading numba and its cached kernels costs about a second: a small call stays on NumPy
    # unless the kernels are loaded already (the result is the same either way).
    code = ("import sys, numpy as np, eulerfilter as ef\n"
            "x = np.cumsum(np.full((500, 3), 0.3), axis=0)\n"
            "x[100:103, 1] = np.pi / 2\n"  # locked frames: the compiled path's pieces too
            "ef.unroll(x, 'xyz'); ef.unroll(x, 'xyz', bounds=[[-4, 4]] * 3)\n"
            "print('numba' in sys.modules)\n")
    assert fresh_output(code) == "False\n"


def test_a_call_worth_it_loads_the_compiled_path_and_gives_the_same_values():
    pytest.importorskip("numba")
    code = ("import sys, numpy as np, eulerfilter as ef\n"
            "from eulerfilter import _compiled\n"
            "x = np.cumsum(np.full((500, 3), 0.3), axis=0)\n"
            "x[100:103, 1] = np.pi / 2\n"
            "small = ef.unroll(x, 'xyz')\n"
            "with _compiled.worth(2 * _compiled.LOAD_SECONDS):\n"
            "    big = ef.unroll(x, 'xyz')\n"
            "print('numba' in sys.modules, np.array_equal(small, big))\n")
    assert fresh_output(code) == "True True\n"
