"""The import contract of docs/architecture.md: formats and the application use public names.

A format package (``bvh``, ``usd``, ``gltf``, ``blender``) or the application (``commands``)
may import its own modules freely, and anything else of eulerfilter only through public
names: no private module (``eulerfilter._jumps``, ``eulerfilter._unroll``, ``usd._x`` from
``bvh``) and no underscore name from another package. The mathematics reaches them through
public fronts (``eulerfilter.repair``, ``eulerfilter.checks``, ``eulerfilter.fileio``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "eulerfilter"
PACKAGES = ("bvh", "usd", "gltf", "blender", "commands")
MODULES = sorted(p for package in PACKAGES for p in (SRC / package).rglob("*.py"))


def module_name(path: Path) -> tuple[str, ...]:
    """``src/eulerfilter/bvh/parse.py`` -> ``("eulerfilter", "bvh", "parse")``."""
    parts = ("eulerfilter",) + path.relative_to(SRC).with_suffix("").parts
    return parts[:-1] if parts[-1] == "__init__" else parts


def imports(path: Path, text: str | None = None) -> list[tuple[int, tuple[str, ...], str | None]]:
    """Every import of a file (or of ``text`` read as that file) as ``(line, module, name)``.

    ``module`` is absolute, as parts; ``name`` is None for ``import a.b``.
    """
    tree = ast.parse(path.read_text() if text is None else text, filename=str(path))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, tuple(alias.name.split(".")), None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else ()
            module = base + tuple(node.module.split(".") if node.module else ())
            found += [(node.lineno, module, alias.name) for alias in node.names]
    return found


def violations(path: Path, text: str | None = None) -> list[str]:
    """The imports of ``path`` (or ``text`` read as it) that break the contract, one each."""
    own = module_name(path)[:2]  # ("eulerfilter", "bvh")
    bad = []
    for line, module, name in imports(path, text):
        if module[:1] != ("eulerfilter",) or module[:2] == own:
            continue  # another library, or the package's own modules
        target = module
        if name is not None and not (SRC.joinpath(*module[1:], f"{name}.py").exists()
                                     or SRC.joinpath(*module[1:], name).is_dir()):
            private_name = name.startswith("_")
        else:
            target, private_name = module + ((name,) if name else ()), False
        if any(part.startswith("_") for part in target[1:]) or private_name:
            shown = ".".join(module) + (f" import {name}" if name else "")
            bad.append(f"{path.relative_to(SRC)}:{line}: {shown}")
    return bad


def test_the_contract_sees_the_imports_it_checks():
    # The parser resolves relative imports: a known import of a known file, both ways.
    found = imports(SRC / "bvh" / "repair.py")
    assert (("eulerfilter", "repair"), "repair_values") in {(m, n) for _, m, n in found}
    assert (("eulerfilter", "bvh", "render"), "render") in {(m, n) for _, m, n in found}
    assert MODULES and {p.parent.name for p in MODULES} >= set(PACKAGES)


def test_a_private_import_is_caught():
    fake = SRC / "bvh" / "repair.py"
    text = ("from .._jumps import rotation_angle\nfrom ..repair import _values\n"
            "import eulerfilter._unroll.fast\nfrom .. import _classify\n"
            "from ..usd.repair import _whole_turns\nfrom .render import splice\n"
            "from .._bounds import check_bounds\n")
    assert [v.split(": ", 1)[1] for v in violations(fake, text)] == [
        "eulerfilter._jumps import rotation_angle",
        "eulerfilter.repair import _values",
        "eulerfilter._unroll.fast",
        "eulerfilter import _classify",
        "eulerfilter.usd.repair import _whole_turns",
        "eulerfilter._bounds import check_bounds",
    ]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_formats_and_commands_use_public_names_only(path):
    assert violations(path) == []
