"""The import graph of sampling/ and kernels/, imports inside functions included.

Rules: no import cycles; no module imports a private (``_name``) attribute of another module; the
kernels import only Warp, NumPy, the standard library and each other (``sampling.kernels.*``).
"""

import ast
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _module_name(path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT)
    parts = list(rel.with_suffix("").parts)
    if parts[0] == "kernels":
        parts = ["sampling", *parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, pathlib.Path]:
    files = [*ROOT.joinpath("sampling").rglob("*.py"), *ROOT.joinpath("kernels").rglob("*.py")]
    return {_module_name(p): p for p in files if "data" not in p.parts}


MODULES = _modules()


def _runtime_nodes(tree: ast.AST, facade: bool):
    """Every node but those under ``if TYPE_CHECKING:`` (annotations only, never imported at run time).

    In the ``sampling`` package's own ``__init__`` (``facade``), its lazy ``__getattr__`` is left out
    too: it runs only once the package is initialised (``sampling.render`` loads the scene layer on
    first use), so what it imports cannot take part in an import cycle.
    """
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if facade and isinstance(child, ast.FunctionDef) and child.name == "__getattr__":
                continue
            if isinstance(child, ast.If) and isinstance(child.test, ast.Name) and child.test.id == "TYPE_CHECKING":
                todo.extend(child.orelse)
                continue
            todo.append(child)


def _imports(name: str) -> list[tuple[str, str | None, int]]:
    """(imported module, imported attribute or None, line) for every import statement of ``name``."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in _runtime_nodes(tree, facade=name == "sampling"):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, base] if base else parent)
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.append((sub, None, node.lineno) if sub in MODULES else (base, a.name, node.lineno))
    return out


def _graph() -> dict[str, set[str]]:
    """Edges between the package's own modules (a package's __init__ is reached only when named)."""
    graph = {}
    for name in MODULES:
        deps = set()
        for mod, _, _ in _imports(name):
            if mod in MODULES and mod != name:
                deps.add(mod)
        graph[name] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    sys.setrecursionlimit(10_000)
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_the_whole_package():
    assert "sampling.lookup.plan2d" in MODULES and "sampling.kernels.sample2d" in MODULES
    assert "sampling.kernels.types" in _graph()["sampling.kernels.sample2d"]


def test_cycle_detection_finds_a_cycle():  # the positive control of the next test
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_no_private_imports_across_modules():
    bad = []
    for name in MODULES:
        for mod, attr, line in _imports(name):
            own = mod.startswith("sampling")
            if own and attr is not None and attr.startswith("_") and not attr.startswith("__"):
                bad.append(f"{name}:{line} imports {mod}.{attr}")
    assert bad == []


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n.startswith("sampling.kernels")))
def test_kernels_import_only_warp_and_each_other(name):
    allowed_external = {"warp", "numpy", *sys.stdlib_module_names}
    for mod, _, line in _imports(name):
        top = mod.split(".")[0]
        if top == "sampling":
            assert mod.startswith("sampling.kernels"), f"{name}:{line} imports {mod}"
        else:
            assert top in allowed_external, f"{name}:{line} imports {mod}"
