"""The package's import graph: no cycles, no upward imports between layers, no private names across packages.

Every import statement counts, at module level or inside a function: a cycle hidden in a
function is still a cycle a reader has to untangle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import wallchaos

ROOT = Path(wallchaos.__file__).resolve().parent

#: Lowest first. A module may import from its own layer and the layers below it.
LAYERS = [
    ("wallchaos.config", "wallchaos._version", "wallchaos._numba_cache", "wallchaos.labels"),
    ("wallchaos.model",),
    ("wallchaos.io",),
    ("wallchaos.integrate",),
    ("wallchaos.swarm",),
    ("wallchaos.sweep",),
    ("wallchaos.measures", "wallchaos.control"),
    ("wallchaos.plots",),
    ("wallchaos.paper", "wallchaos.hybrid"),
    ("wallchaos.explore",),
    ("wallchaos.cli",),
    ("wallchaos", "wallchaos.__main__"),
]


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(importer: str, module: str | None, level: int) -> str:
    if level == 0:
        return module or ""
    base = importer.split(".")
    if not _is_package(importer):
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _imports(name: str):
    """(target module, imported name or None, line) for every import of the package in ``name``."""
    tree = ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "wallchaos" or a.name.startswith("wallchaos."):
                    yield a.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(name, node.module, node.level)
            if not (target == "wallchaos" or target.startswith("wallchaos.")):
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    yield sub, None, node.lineno
                else:
                    yield target, a.name, node.lineno


def _layer(name: str) -> int:
    best, best_len = None, -1
    for i, group in enumerate(LAYERS):
        for prefix in group:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = i, len(prefix)
    if best is None:
        raise AssertionError(f"module {name} belongs to no layer of tests/package/test_layout.py")
    return best


def _package(name: str) -> str:
    return name if _is_package(name) else name.rsplit(".", 1)[0]


def _edges():
    for name in MODULES:
        for target, attr, line in _imports(name):
            if target not in MODULES:
                raise AssertionError(f"{name}:{line} imports {target}, which is not a module of the package")
            yield name, target, attr, line


def test_every_module_has_a_layer():
    for name in MODULES:
        _layer(name)


def test_no_upward_imports():
    bad = [f"{a}:{line} imports {b} (layer {_layer(b)} above {_layer(a)})"
           for a, b, _attr, line in _edges() if _layer(b) > _layer(a)]
    assert not bad, "\n".join(bad)


def test_no_private_names_across_packages():
    bad = [f"{a}:{line} imports {b}.{attr}"
           for a, b, attr, line in _edges()
           if attr and attr.startswith("_") and not attr.startswith("__") and _package(a) != _package(b)]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for a, b, _attr, _line in _edges():
        if a != b:
            graph[a].add(b)
    # A package's __init__ importing its own submodules is how a package exports; a
    # submodule importing its parent package back is the cycle that matters.
    cycles = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u):
        state[u] = 1
        stack.append(u)
        for w in sorted(graph[u]):
            if state.get(w) == 1:
                cycles.append(stack[stack.index(w):] + [w])
            elif w not in state:
                visit(w)
        stack.pop()
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize("layer", range(len(LAYERS)))
def test_layers_listed_exist_or_are_future(layer):
    # Names for packages still to come (swarm, control, explore, hybrid) are allowed; a
    # typo in a present one is not.
    for prefix in LAYERS[layer]:
        if prefix in MODULES:
            continue
        assert prefix.split(".")[1] in {"swarm", "control", "explore", "hybrid", "_version"}, prefix
