"""The import graph of sampling/ and kernels/, imports inside functions included.

Rules: no import cycles; no module imports a private (``_name``) attribute of another module; the
kernels import only Warp, NumPy, the standard library and each other (``sampling.kernels.*``).
"""

import ast
import pathlib
import re
import subprocess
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


def _is_type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    name = test.id if isinstance(test, ast.Name) else test.attr if isinstance(test, ast.Attribute) else None
    return isinstance(node, ast.If) and name == "TYPE_CHECKING"


def _runtime_nodes(tree: ast.AST, module_level: bool = False):
    """Every node but those under ``if TYPE_CHECKING:`` (annotations only, never imported at run time).

    Imports inside functions count (a lazy import still makes a cycle, or loads Warp once called);
    with ``module_level``, function and lambda bodies are left out: what runs when the module is imported.
    """
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if module_level and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            if _is_type_checking(child):
                todo.extend(child.orelse)
                continue
            todo.append(child)


def _imports(name: str, module_level: bool = False) -> list[tuple[str, str | None, int]]:
    """(imported module, imported attribute or None, line) for every import statement of ``name``."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in _runtime_nodes(tree, module_level):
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


# ----------------------------------------------------------------------------------------------
# The layer order docs/architecture.md documents ("The dependency rule"), read from the document itself


def _documented_layers() -> list[list[str]]:
    """The rule's chain ``a`` ← ``b``, ``c`` ← …, lowest layer first, as module-name prefixes."""
    text = ROOT.joinpath("docs", "architecture.md").read_text()
    rule = text.split("**The dependency rule:**", 1)[1].split("\n\n", 1)[0]
    chain = re.split(r"\.\s", rule.split("—", 1)[1], maxsplit=1)[0]
    layers = []
    for part in chain.split("←"):
        names = re.findall(r"`([^`]+)`", part)
        assert names, f"a layer of the documented chain names no module: {part!r}"
        layers.append([_doc_name_to_module(n) for n in names])
    return layers


def _doc_name_to_module(name: str) -> str:
    name = name.removesuffix("/*").removesuffix(".py").replace("/", ".")
    return name if name.startswith("sampling") else f"sampling.{name}"


def _layer_of(module: str, layers: list[list[str]]) -> int | None:
    """The layer of the longest documented prefix that names ``module`` (None: a module beside the chain)."""
    best = None
    for rank, prefixes in enumerate(layers):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (rank, len(prefix))
    return None if best is None else best[0]


def _upward_imports(graph: dict[str, set[str]], layers: list[list[str]]) -> list[str]:
    bad = []
    for name, deps in graph.items():
        own = _layer_of(name, layers)
        for dep in deps:
            theirs = _layer_of(dep, layers)
            if own is not None and theirs is not None and theirs > own:
                bad.append(f"{name} (layer {own}) imports {dep} (layer {theirs})")
    return sorted(bad)


def test_the_documented_chain_is_read_whole():
    layers = _documented_layers()
    assert layers[0] == ["sampling.kernels.types"] and layers[1] == ["sampling.kernels"]
    assert "sampling.lookup" in layers[2] and {"sampling.sample", "sampling.sample_cube"} <= set(layers[3])
    assert {"sampling.environment", "sampling.scene", "sampling.report", "sampling.commands"} <= set(layers[-1])
    assert "sampling.environment.cube_faces" not in layers[-1]
    assert _layer_of("sampling.kernels.types", layers) == 0 and _layer_of("sampling.kernels.lod", layers) == 1
    assert _layer_of("sampling.texture", layers) is None


def test_upward_import_detection_finds_one():  # the positive control of the next test
    layers = [["sampling.kernels"], ["sampling.lookup"], ["sampling.scene"]]
    graph = {"sampling.lookup.plan": {"sampling.scene.render"}, "sampling.scene.render": {"sampling.kernels.lod"}}
    assert _upward_imports(graph, layers) == ["sampling.lookup.plan (layer 1) imports sampling.scene.render (layer 2)"]


def test_no_module_imports_a_layer_above_its_own():
    assert _upward_imports(_graph(), _documented_layers()) == []


def test_the_reference_shares_no_code_with_the_lookups():
    own_allowed = {"sampling.procedural", "sampling._validate"}
    external_allowed = {"numpy", *sys.stdlib_module_names}
    bad = []
    for name in (n for n in MODULES if n.startswith("sampling.reference")):
        for mod, _, line in _imports(name):
            top = mod.split(".")[0]
            own_ok = mod.startswith("sampling.reference") or mod in own_allowed
            if (top == "sampling" and not own_ok) or (top != "sampling" and top not in external_allowed):
                bad.append(f"{name}:{line} imports {mod}")
    assert bad == []


# `import sampling` stays light: NumPy and the standard library only (Warp loads on the first lookup).
LIGHT_IMPORT_ALLOWED = {"sampling", "numpy", *sys.stdlib_module_names}


def _module_level_closure(start: str) -> dict[str, str]:
    """Every module ``start`` imports when it is imported (module-level statements, transitively): name -> via."""
    seen, todo = {start: start}, [start]
    while todo:
        name = todo.pop()
        parts = name.split(".")
        parents = [".".join(parts[:i]) for i in range(1, len(parts))]  # importing a.b.c runs a and a.b first
        for mod in [*parents, *(m for m, _, _ in _imports(name, module_level=True))]:
            if mod not in seen:
                seen[mod] = name
                if mod in MODULES:
                    todo.append(mod)
    return seen


def test_import_sampling_loads_no_warp_and_no_optional_library_statically():
    heavy = {mod: via for mod, via in _module_level_closure("sampling").items()
             if mod.split(".")[0] not in LIGHT_IMPORT_ALLOWED}
    assert heavy == {}, f"imported at `import sampling` (module: imported by): {heavy}"


def test_import_sampling_loads_no_warp_and_no_optional_library_when_run():
    """The same in a fresh interpreter, which also sees imports inside functions run at import time."""
    code = ("import sys; before = set(sys.modules); import sampling; "
            "print(' '.join(sorted({m.split('.')[0] for m in set(sys.modules) - before})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    loaded = set(out.stdout.split())
    assert "sampling" in loaded and "numpy" in loaded
    assert loaded - LIGHT_IMPORT_ALLOWED == set()
