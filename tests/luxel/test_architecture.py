"""The layers of docs/architecture.md, enforced on the import statements of the source.

Every ``import`` and ``from ... import`` in ``src/luxel`` (at module level or inside a
function: a lazy import is still a dependency) becomes an edge between modules. Each
top-level package or module of luxel belongs to one layer; an edge may stay in its
layer or go down, never up, and neither the packages nor the modules may form a cycle.
The checker runs on the real tree and, to show it can fail, on small synthetic trees
that break each rule.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"

#: Bottom to top, as drawn in docs/architecture.md. ``luxel`` is the package's own
#: ``__init__`` (the public API).
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("luxel.errors", "luxel.util", "luxel.io", "luxel.ui")),
    ("kernel contract", ("luxel.kernel",)),
    (
        "plugins",
        (
            "luxel.shapes",
            "luxel.accel",
            "luxel.cameras",
            "luxel.samplers",
            "luxel.film",
            "luxel.textures",
            "luxel.materials",
            "luxel.lights",
        ),
    ),
    ("integrators", ("luxel.integrators",)),
    ("rendering", ("luxel.rendering",)),
    ("distributed", ("luxel.distributed",)),
    ("scene", ("luxel.scene",)),
    ("api", ("luxel.api", "luxel")),
    (
        "frontends",
        (
            "luxel.raster",
            "luxel.viewer",
            "luxel.tools",
            "luxel.commands",
            "luxel.cli",
            "luxel.__main__",
        ),
    ),
]


def modules(src: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under ``src``."""
    out = {}
    for path in src.rglob("*.py"):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def import_edges(src: Path, root: str = "luxel") -> dict[str, set[str]]:
    """Module -> the modules of ``root`` it imports (explicit targets only: importing
    ``a.b.c`` also runs ``a.b``'s ``__init__``, but that is how packages work, not a
    dependency of the importer's making)."""
    mods = modules(src)
    edges: dict[str, set[str]] = defaultdict(set)
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if is_pkg else name.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                for a in node.names:
                    sub = f"{module}.{a.name}"
                    targets.append(sub if sub in mods else module)
            for t in targets:
                if t == root or t.startswith(root + "."):
                    while t not in mods and "." in t:
                        t = t.rsplit(".", 1)[0]
                    if t != name:
                        edges[name].add(t)
    for name in mods:
        edges.setdefault(name, set())
    return edges


def unit(module: str) -> str:
    """The top-level package or module of luxel that ``module`` belongs to."""
    return ".".join(module.split(".")[:2])


def layer_of(layers, module: str) -> int:
    u = unit(module)
    for i, (_, members) in enumerate(layers):
        if u in members:
            return i
    raise KeyError(u)


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def violations(src: Path, layers=LAYERS) -> list[str]:
    """Every broken rule in the tree under ``src``, one line each."""
    edges = import_edges(src)
    problems = []
    for name in sorted(edges):
        try:
            layer_of(layers, name)
        except KeyError:
            problems.append(f"{name}: {unit(name)} is in no layer (add it to LAYERS)")
    if problems:
        return problems
    for name, targets in sorted(edges.items()):
        here = layer_of(layers, name)
        for t in sorted(targets):
            there = layer_of(layers, t)
            if there > here:
                problems.append(
                    f"{name} ({layers[here][0]}) imports {t} ({layers[there][0]}): "
                    "an import up a layer"
                )
    packages: dict[str, set[str]] = defaultdict(set)
    for name, targets in edges.items():
        for t in targets:
            if unit(t) != unit(name):
                packages[unit(name)].add(unit(t))
    cycle = find_cycle(packages)
    if cycle:
        problems.append("package cycle: " + " -> ".join(cycle))
    cycle = find_cycle(edges)
    if cycle:
        problems.append("module cycle: " + " -> ".join(cycle))
    return problems


def test_luxel_imports_only_downward_and_without_cycles():
    assert violations(SRC) == []


def test_layers_name_every_package_once():
    units = {unit(m) for m in modules(SRC)}
    listed = [u for _, members in LAYERS for u in members]
    assert len(listed) == len(set(listed))
    assert units <= set(listed), sorted(units - set(listed))


# ---- The checker can fail ---------------------------------------------------------


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = tmp_path / "luxel" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return tmp_path


TOY = [
    ("low", ("luxel.util",)),
    ("mid", ("luxel.materials",)),
    ("top", ("luxel.scene", "luxel")),
]


def test_checker_reports_an_upward_import(tmp_path):
    src = _tree(tmp_path, {
        "__init__.py": "", "util/__init__.py": "", "scene/__init__.py": "",
        "materials/__init__.py": "", "util/maths.py": "import luxel.materials\n",
    })  # fmt: skip
    found = violations(src, TOY)
    assert any("luxel.util.maths (low) imports luxel.materials (mid)" in p for p in found)


def test_checker_reports_a_lazy_upward_import(tmp_path):
    src = _tree(tmp_path, {
        "__init__.py": "", "util/__init__.py": "", "scene/__init__.py": "",
        "materials/__init__.py": "",
        "materials/diffuse.py": "def f():\n    from luxel.scene import model\n",
        "scene/model.py": "",
    })  # fmt: skip
    found = violations(src, TOY)
    wanted = "luxel.materials.diffuse (mid) imports luxel.scene.model"
    assert any(wanted in p for p in found)


def test_checker_reports_module_and_package_cycles(tmp_path):
    src = _tree(tmp_path, {
        "__init__.py": "", "util/__init__.py": "",
        "materials/__init__.py": "from luxel.materials.diffuse import Diffuse\n",
        "materials/diffuse.py": "from luxel.materials import helpers\n",
        "materials/helpers.py": "",
        "scene/__init__.py": "",
    })  # fmt: skip
    assert violations(src, TOY) == []  # a package importing its own modules is fine
    (src / "luxel/materials/diffuse.py").write_text("from luxel.materials import _rgb\n")
    found = violations(src, TOY)
    assert any(p.startswith("module cycle: luxel.materials") for p in found)
    layers = [("one", ("luxel", "luxel.util", "luxel.materials", "luxel.scene"))]
    (src / "luxel/util/a.py").write_text("import luxel.scene.b\n")
    (src / "luxel/scene/b.py").write_text("import luxel.util\n")
    found = violations(src, layers)
    assert any(p.startswith("package cycle:") for p in found)


def test_checker_reports_a_package_outside_the_layers(tmp_path):
    src = _tree(tmp_path, {"__init__.py": "", "util/__init__.py": "", "extra.py": ""})
    assert violations(src, TOY) == [
        "luxel.extra: luxel.extra is in no layer (add it to LAYERS)"
    ]


@pytest.mark.parametrize("name", ["luxel.scene.compile", "luxel.integrators.path"])
def test_units_of_real_modules(name):
    assert layer_of(LAYERS, name) >= 0
