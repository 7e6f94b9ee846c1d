"""The layout is the architecture: import rules checked on the source, not by convention.

- no import cycle between wakeml's modules, and no wakeml import inside a function (which
  is how a cycle is usually hidden);
- no library module imports a CLI verb (``wakeml.commands``): verbs call libraries, never
  the other way round;
- no module reads another's private names (``obj._name`` on anything but ``self``/``cls``,
  or ``from module import _name``);
- each lower package imports only the base and the layers below it (docs/design.md §2).
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "wakeml"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


ALLOWED_PRIVATE = {
    # The only gamma sampler in torch that takes a Generator (per-scene reproducible speckle);
    # torch.distributions.Gamma draws from the global generator.
    "torch._standard_gamma",
    # What torch.compile raises when its backend (the C++ compiler) fails: no public alias exists,
    # and sim.compile falls back to the eager kernels on it.
    "torch._dynamo",
}
"""Private names of third-party packages read on purpose, each with its reason."""

MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _imported(node: ast.Import | ast.ImportFrom) -> list[str]:
    """The wakeml modules an import statement loads (a ``from pkg import sub`` loads ``pkg.sub``)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names if alias.name.split(".")[0] == "wakeml"]
    if node.level or not node.module or node.module.split(".")[0] != "wakeml":
        return []
    submodules = [f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in MODULES]
    # ``from wakeml import plugins`` loads the subpackage; the parent is initialised first
    # for any import, so it counts only when a name is read from it.
    return submodules if len(submodules) == len(node.names) else [node.module, *submodules]


def _tree(name: str) -> ast.Module:
    return ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))


def _top_level_imports(name: str) -> set[str]:
    imports: set[str] = set()
    for node in _tree(name).body:
        if isinstance(node, ast.Import | ast.ImportFrom):
            imports.update(m for m in _imported(node) if m in MODULES and m != name)
    return imports


def _nested_imports(name: str) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(_tree(name)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            for inner in ast.walk(node):
                if isinstance(inner, ast.Import | ast.ImportFrom):
                    found += [(inner.lineno, m) for m in _imported(inner)]
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


def test_there_are_modules_to_check():
    assert {"wakeml.simulator", "wakeml.plugins", "wakeml.bench", "wakeml.training"} <= set(MODULES)


def test_no_import_cycle_between_modules():
    graph = {name: _top_level_imports(name) for name in MODULES}
    assert _cycles(graph) == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_wakeml_import_inside_a_function(name):
    assert _nested_imports(name) == [], f"{name} imports wakeml modules inside functions"


def test_no_library_module_imports_a_verb():
    offenders = {
        name: sorted(m for m in _top_level_imports(name) | {m for _, m in _nested_imports(name)})
        for name in MODULES
        if not name.startswith("wakeml.commands") and name != "wakeml.cli"
    }
    offenders = {
        name: [m for m in imports if m.startswith("wakeml.commands")] for name, imports in offenders.items()
    }
    assert {name: imports for name, imports in offenders.items() if imports} == {}


def _private_reads(name: str) -> list[str]:
    found = []
    for node in ast.walk(_tree(name)):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            owner = node.value
            allowed = isinstance(owner, ast.Name) and (
                owner.id in ("self", "cls") or f"{owner.id}.{node.attr}" in ALLOWED_PRIVATE
            )
            if not allowed:
                found.append(f"line {node.lineno}: .{node.attr}")
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("wakeml"):
            found += [
                f"line {node.lineno}: from {node.module} import {a.name}"
                for a in node.names
                if a.name.startswith("_") and not a.name.startswith("__")
            ]
    return found


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_reads_private_names_of_another_object(name):
    assert _private_reads(name) == []


BASE = {"errors", "settings", "seeds", "ships", "scene", "batch", "config", "io", "plugins", "native"}
"""The base every package may build on (docs/design.md §2)."""
LAYERS = {
    "physics": BASE | {"physics"},
    "simulator": BASE | {"physics", "simulator"},
    "data": BASE | {"physics", "simulator", "data"},
    "models": BASE | {"models"},
    "reporting": BASE | {"reporting"},
}
"""What each lower package may import; ``training`` and ``bench`` may use any of these, and
``commands`` and ``cli`` sit on top."""


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


@pytest.mark.parametrize("package", sorted(LAYERS))
def test_each_package_imports_only_the_layers_below_it(package):
    wrong = {
        (name, imported)
        for name in MODULES
        if _package(name) == package
        for imported in _top_level_imports(name)
        if _package(imported) not in LAYERS[package] and imported != "wakeml"
    }
    assert not wrong, f"{package} may import only {sorted(LAYERS[package])}: {sorted(wrong)}"
