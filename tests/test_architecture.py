"""The package's shape: no import circle, modules of modest size, and the case kind decided only
in the scenario registry (dropsph.scenarios) and the schema (dropsph.config)."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src" / "dropsph"
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict) -> set[str]:
    """Modules of dropsph that ``name`` imports anywhere (top level or inside functions); a
    package's ``__init__`` counts only where its own names are imported, not as the parent of a
    submodule (Python imports that parent first in any case)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            for a in node.names:  # a submodule imported by name, or a name of the module ``base``
                sub = f"{base}.{a.name}"
                found.add(sub if sub in modules else base)
    return {m for m in found if m in modules and m != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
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


def test_no_import_circle():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert graph["dropsph.runner"] >= {"dropsph.loop", "dropsph.run_folder", "dropsph.scenarios"}  # the scan sees imports
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_size(name):
    lines = len(_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name}: {lines} lines"


def _kind_comparisons(tree) -> list[int]:
    """Lines that compare ``geometry.kind`` (also through ``geo``) or ``crust.solid_fraction`` (the
    old switch of the crust model)."""
    def owner(node):
        return node.attr if isinstance(node, ast.Attribute) else node.id if isinstance(node, ast.Name) else None

    def names(node):
        return isinstance(node, ast.Attribute) and (
            (node.attr == "kind" and owner(node.value) in ("geometry", "geo"))
            or (node.attr == "solid_fraction" and owner(node.value) == "crust"))

    hits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and any(names(n) for n in [node.left, *node.comparators]):
            hits.append(node.lineno)
    return hits


def test_case_kind_is_decided_only_by_the_registry_and_the_schema():
    allowed = {SRC / "config.py"} | set((SRC / "scenarios").rglob("*.py"))
    found = {}
    for path in SRC.rglob("*.py"):
        if path not in allowed:
            hits = _kind_comparisons(ast.parse(path.read_text()))
            if hits:
                found[str(path.relative_to(SRC))] = hits
    assert found == {}
    assert _kind_comparisons(ast.parse("if case.geometry.kind == 'suspension':\n    pass\n")) == [1]
    assert _kind_comparisons(ast.parse("x = geo.kind != 'basin' or case.crust.solid_fraction > 0\n")) == [1, 1]
    assert _kind_comparisons(ast.parse("ok = a.dtype.kind in 'biu'\n")) == []
