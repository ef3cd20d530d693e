"""The package's layers, read from the source: imports run down the layers, never in a circle,
and the package's own light modules are imported at the top of a module (a function-level import
is kept for what is heavy to load: torch, OMPL, Drake, Ray, matplotlib, numba and the modules
that load them at import time)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "nicol_drake"

#: The layers, lowest first: a module may import its own layer and the layers below it.
LAYERS = (
    ("nicol_drake", "nicol_drake.errors", "nicol_drake.io", "nicol_drake.configs", "nicol_drake.validate",
     "nicol_drake.resources"),
    ("nicol_drake.robot",),
    ("nicol_drake.scene",),
    ("nicol_drake.collision",),
    ("nicol_drake.queries", "nicol_drake.perception"),
    ("nicol_drake.learning",),
    ("nicol_drake.planning", "nicol_drake.timing"),
    ("nicol_drake.data",),
    ("nicol_drake.systems", "nicol_drake.render", "nicol_drake.visualization", "nicol_drake.evaluation"),
    ("nicol_drake.cli",),
)
HEAVY = {"torch", "ompl", "pydrake", "ray", "matplotlib", "numba", "trimesh", "zarr", "toppra", "scipy",
         "safetensors", "tqdm", "yaml"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(name: str) -> int:
    best, layer = -1, None
    for k, names in enumerate(LAYERS):
        for prefix in names:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, layer = len(prefix), k
    assert layer is not None, f"{name}: in no layer of tests/test_architecture.py"
    return layer


def _imports():
    """{module: [(target module, top level?, line)]} of the package's imports of itself, and each
    module's heavy third-party imports at its top level."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    edges, heavy_top = {}, {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        is_package = path.name == "__init__.py"
        top = {id(n) for n in tree.body}
        # typing-only imports are not imports at run time
        typing_only = {id(m) for n in tree.body if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test)
                       for m in ast.walk(n)}
        out, heavy = [], False
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if is_package else name.split(".")[:-1]
                    base = base[:len(base) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module
                submodules = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in modules]
                # ``from . import x`` of submodules only imports those (the package is loading already)
                targets = submodules if len(submodules) == len(node.names) else [module] + submodules
            for t in targets:
                if t.split(".")[0] in HEAVY and id(node) in top:
                    heavy = True
                if t == "nicol_drake" or t.startswith("nicol_drake."):
                    out.append((t, id(node) in top, node.lineno))
        edges[name], heavy_top[name] = out, heavy
    return modules, edges, heavy_top


def _heavy_modules(modules, edges, heavy_top) -> set[str]:
    """Modules that load a heavy package when imported (directly, through their package's
    ``__init__``, or through a top-level import of another such module)."""
    heavy = {m for m, h in heavy_top.items() if h}
    changed = True
    while changed:
        changed = False
        for m in modules:
            if m in heavy:
                continue
            parents = [".".join(m.split(".")[:k]) for k in range(1, m.count(".") + 1)]
            deps = [t for t, top, _ in edges[m] if top] + parents
            if any(d in heavy for d in deps):
                heavy.add(m)
                changed = True
    return heavy


def test_imports_run_down_the_layers():
    _, edges, _ = _imports()
    upward = [f"{m}:{line} imports {t}" for m, out in edges.items() for t, _, line in out if _layer(t) > _layer(m)]
    assert not upward, "imports that run back up a layer:\n" + "\n".join(sorted(upward))


def test_the_import_graph_has_no_circle():
    """Every import counts, top-level or not: a function-level import that closes a circle is a
    circle all the same."""
    modules, edges, _ = _imports()
    graph = {m: sorted({t for t, _, _ in out if t in modules and t != m}) for m, out in edges.items()}
    state, stack, circles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == 1:
                circles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif state.get(t) is None:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_the_package_imports_its_light_modules_at_the_top():
    modules, edges, heavy_top = _imports()
    heavy = _heavy_modules(modules, edges, heavy_top)
    lazy = [f"{m}:{line} imports {t} inside a function" for m, out in edges.items() for t, top, line in out
            if not top and t not in heavy]
    assert not lazy, "function-level imports of light modules (move them to the top):\n" + "\n".join(sorted(lazy))


def test_the_layers_cover_every_module():
    modules, _, _ = _imports()
    for m in modules:
        _layer(m)
