"""The package's layering rule (pymodel/README.md): core imports nothing above it, apps never import
hw, and the leaf modules (paths, paper) import nothing from the package. Checked statically on every
import statement (function-level imports too) and at run time in a fresh interpreter."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "pymodel"
# the layers each sub-package may import (besides itself)
ALLOWED = {
    "core": set(),
    "apps": {"core", "paths", "paper"},
    "hw": {"core", "apps", "paths", "paper"},
    "paths": set(),
    "paper": set(),
}


def _layer_of(module: str) -> str | None:
    """'pymodel.core.fixed' -> 'core'; 'pymodel' itself or a top-level module -> its name."""
    parts = module.split(".")
    return parts[1] if parts[0] == "pymodel" and len(parts) > 1 else None


def _imports(path: Path) -> set[str]:
    """The pymodel modules a file imports, resolved to absolute names."""
    rel = path.relative_to(PKG.parent).with_suffix("")
    here = list(rel.parts[:-1])  # the package the file is in
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("pymodel")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("pymodel"):
                out.add(mod)
                out |= {f"{mod}.{a.name}" for a in node.names}  # `from pymodel import apps` names a layer
    return out


def _files(layer: str):
    p = PKG / layer
    return sorted(p.rglob("*.py")) if p.is_dir() else [PKG / f"{layer}.py"]


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_imports_follow_the_layering_rule(layer):
    files = _files(layer)
    assert files, f"no files for layer {layer}"
    bad = []
    for f in files:
        for mod in _imports(f):
            target = _layer_of(mod)
            if target and target != layer and target in ALLOWED and target not in ALLOWED[layer]:
                bad.append(f"{f.relative_to(PKG.parent)} imports {mod}")
    assert not bad, "layering rule broken:\n" + "\n".join(bad)


@pytest.mark.parametrize("layer,forbidden", [("core", ("pymodel.apps", "pymodel.hw", "pymodel.mapping")),
                                             ("apps", ("pymodel.hw", "pymodel.mapping"))])
def test_importing_a_layer_loads_nothing_above_it(layer, forbidden):
    mods = [f"pymodel.{layer}.{f.stem}" for f in _files(layer) if f.stem != "__init__"]
    code = ("import sys, importlib\n" + "".join(f"importlib.import_module({m!r})\n" for m in mods)
            + "print('\\n'.join(sorted(sys.modules)))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    above = [m for m in loaded if m.startswith(forbidden)]
    assert not above, f"importing pymodel.{layer} loaded {above}"


def test_every_module_belongs_to_a_layer():
    top = {p.stem for p in PKG.glob("*.py")} - {"__init__"}
    assert top == {"api", "cli", "mapping", "outputs", "paths", "paper"}, f"unexpected top-level modules: {sorted(top)}"
    assert {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()} == {"core", "apps", "hw"}
