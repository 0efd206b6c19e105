"""The import graph of usdgarment has no cycle, counting the imports inside functions too
(a lazy import hides a cycle from Python, not from the reader: the arrows must follow the
data, from the modules that make it to the ones that use it)."""

import ast
from pathlib import Path

import usdgarment

PACKAGE = Path(usdgarment.__file__).parent


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package) of every module of usdgarment."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_package)
    return out


def _lazy_names() -> dict[str, str]:
    """The names that ``usdgarment`` imports on first use (its ``_LAZY`` table)."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets
        ):
            return ast.literal_eval(node.value)
    return {}


def import_graph() -> dict[str, dict[str, int]]:
    """Module -> {imported usdgarment module: line of the first such import}, from every
    ``import``, ``from ... import`` and ``importlib.import_module("...")`` anywhere in the
    module (module level, functions, methods). ``from package import name`` points at the
    submodule ``package.name`` when there is one, else at the package."""
    modules = _modules()
    lazy = _lazy_names()

    def owner(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, dict[str, int]] = {}
    for name, (path, is_package) in modules.items():
        here = name if is_package else name.rpartition(".")[0]
        edges = graph.setdefault(name, {})
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = node.module or ""
                if node.level:
                    base = here.split(".")[: len(here.split(".")) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                for alias in node.names:
                    full = f"{source}.{alias.name}"
                    if full in modules:
                        targets.append(full)
                    elif source == "usdgarment" and alias.name in lazy:
                        targets.append(lazy[alias.name])
                    else:
                        targets.append(source)
            elif (
                isinstance(node, ast.Call)
                and getattr(node.func, "attr", getattr(node.func, "id", None)) == "import_module"
                and node.args
                and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)
            ):
                targets = [node.args[0].value]
            for target in targets:
                if target == "usdgarment" or target.startswith("usdgarment."):
                    module = owner(target)
                    if module and module != name:
                        edges.setdefault(module, node.lineno)
    return graph


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_finder_sees_a_cycle_through_a_function_level_import():
    graph = {"a": {"b": 1}, "b": {"c": 3}, "c": {"a": 7}, "d": {"a": 2}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b": 1}, "b": {}}) == []


def test_the_graph_holds_function_level_imports():
    graph = import_graph()
    # usdgarment.bake imports the farm engines inside bake() only.
    assert "usdgarment.farm" in graph["usdgarment.bake"]
    # usdgarment registers the schema through usdgarment.usd.schema inside a function.
    assert "usdgarment.usd.schema" in graph["usdgarment"]


def test_no_import_cycle_in_usdgarment():
    graph = import_graph()
    found = cycles(graph)
    shown = [
        ", ".join(f"{a}:{line} -> {b}" for a in c for b, line in graph[a].items() if b in c)
        for c in found
    ]
    assert not found, "import cycles (module-level or inside functions):\n" + "\n".join(shown)
