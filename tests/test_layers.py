"""Imports only point down: cli -> bench -> scorer -> (api, registry) -> placer -> geometry -> io / types."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).parents[1]
PACKAGES = {"gopi_geo": ROOT / "gopi_geo", "gopi_geo.scorer": ROOT / "scorer", "gopi_geo.bench": ROOT / "bench"}
# layer of each module prefix (the longest matching prefix wins); higher layers may import lower ones
LAYERS = [
    ("gopi_geo.cli", 6), ("gopi_geo.bench", 5), ("gopi_geo.scorer", 4), ("gopi_geo.api", 3), ("gopi_geo.methods", 3),
    ("gopi_geo.capture", 3),
    ("gopi_geo.placer", 2), ("gopi_geo.viz", 2), ("gopi_geo.export", 2), ("gopi_geo.generate", 2), ("gopi_geo.geometry", 1),
    ("gopi_geo", 0),
]


def layer(module: str) -> int:
    return max((p for p in LAYERS if module == p[0] or module.startswith(p[0] + ".")), key=lambda p: len(p[0]))[1]


def modules():
    for pkg, root in PACKAGES.items():
        for path in root.rglob("*.py"):
            parts = [p for p in path.relative_to(root).with_suffix("").parts if p != "__init__"]
            yield ".".join([pkg] + parts), path, path.name == "__init__.py"


def imports(name: str, path: Path, is_pkg: bool, known: set):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for a in node.names:  # "from pkg import submodule" imports the submodule, not the package
                yield f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod


def test_imports_only_point_down():
    mods = list(modules())
    known = {m for m, _, _ in mods}
    bad = []
    for name, path, is_pkg in mods:
        if name == "gopi_geo":  # the package's public face re-exports the core (lazily for the placer)
            continue
        for target in imports(name, path, is_pkg, known):
            if target.startswith("gopi_geo") and layer(target) > layer(name):
                bad.append(f"{path.relative_to(ROOT)} imports {target}")
    assert bad == []


def test_the_layer_rule_catches_an_upward_import(tmp_path):
    # the checker itself: a core module importing the scorer is reported
    p = tmp_path / "mod.py"
    p.write_text("from ..scorer.ranker import load_ranker\n")
    targets = list(imports("gopi_geo.placer.mod", p, False, {"gopi_geo.scorer.ranker"}))
    assert targets == ["gopi_geo.scorer.ranker"] and layer(targets[0]) > layer("gopi_geo.placer.mod")
