"""The import structure docs/architecture.md states: evalsite's apps in one layer order, synthesis's
folders without a cycle, and no branch on a task kind's name outside the kinds' own modules."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Each layer may import the layers before it, never one after it. The project's wiring (settings,
# urls, wsgi) sits above them all.
EVALSITE_LAYERS = ["dburl", "core", "stats", "tasks", "studies", "participation", "analysis", "demo"]
EVALSITE_WIRING = {"settings", "urls", "wsgi", "__init__"}
KIND_NAMES = {"preference", "realism", "emotion"}


def _unit(package: str, parts: tuple[str, ...]) -> str | None:
    """The folder or top-level module of ``package`` that a dotted module path belongs to."""
    if len(parts) < 2 or parts[0] != package:
        return None
    return parts[1]


def _imports(package: str) -> dict[tuple[str, str], list[str]]:
    """(importing unit, imported unit) -> the files where that import is, for every import in the
    package's sources (those inside functions too), migrations left out."""
    out: dict[tuple[str, str], list[str]] = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        if "migrations" in path.parts:
            continue
        parts = path.relative_to(ROOT).with_suffix("").parts
        source = _unit(package, parts) or "__init__"
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                # ``from package import unit`` imports the unit itself.
                extra = [f"{node.module}.{a.name}" for a in node.names] if node.module == package else []
                names = [node.module, *extra]
            else:
                continue
            for name in names:
                target = _unit(package, tuple(name.split(".")))
                if target and target != source:
                    out.setdefault((source, target), []).append(str(path.relative_to(ROOT)))
    return out


def test_evalsite_apps_import_only_the_layers_below_them():
    edges = _imports("evalsite")
    units = {u for edge in edges for u in edge}
    assert units - EVALSITE_WIRING <= set(EVALSITE_LAYERS), "an app missing from the documented layer order"
    wrong = [
        f"{source} imports {target} ({', '.join(sorted(set(files)))})"
        for (source, target), files in edges.items()
        if source not in EVALSITE_WIRING
        and target not in EVALSITE_WIRING - {"settings"}
        and (target == "settings" or EVALSITE_LAYERS.index(target) > EVALSITE_LAYERS.index(source))
    ]
    assert not wrong, wrong


def test_the_layer_check_sees_an_upward_import():
    # The check above is only as good as its parser: an import inside a function counts.
    code = "def f():\n    from evalsite.analysis import results\n"
    nodes = [n for n in ast.walk(ast.parse(code)) if isinstance(n, ast.ImportFrom)]
    assert _unit("evalsite", tuple(nodes[0].module.split("."))) == "analysis"


def _cycles(edges: set[tuple[str, str]]) -> list[list[str]]:
    """Every strongly connected component of more than one unit (Tarjan's algorithm)."""
    graph: dict[str, list[str]] = {}
    for a, b in edges:
        graph.setdefault(a, []).append(b)
        graph.setdefault(b, [])
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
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
    return found


def test_cycle_finder_finds_a_three_unit_cycle():
    assert _cycles({("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")}) == [["a", "b", "c"]]
    assert _cycles({("a", "b"), ("b", "c")}) == []


def test_synthesis_folders_and_modules_have_no_import_cycle():
    edges = {edge for edge in _imports("synthesis") if "__init__" not in edge and "__main__" not in edge}
    assert not _cycles(edges)


def test_evalsite_apps_have_no_import_cycle():
    assert not _cycles({edge for edge in _imports("evalsite") if not set(edge) & EVALSITE_WIRING})


def _where(path: Path) -> str:
    return str(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)


def _kind_name_comparisons(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            named = [o.value for o in operands if isinstance(o, ast.Constant) and o.value in KIND_NAMES]
            if named:
                found.append(f"{_where(path)}:{node.lineno} compares with {named[0]!r}")
    return found


def test_no_branch_on_a_kind_name_outside_the_kinds_modules():
    sources = [
        p
        for p in (ROOT / "evalsite").rglob("*.py")
        if "migrations" not in p.parts and p.parent != ROOT / "evalsite" / "tasks"
    ]
    found = [hit for path in sources for hit in _kind_name_comparisons(path)]
    templates = [p for p in (ROOT / "evalsite").rglob("*.html") if "tasks" not in p.parts]
    found += [
        f"{p.relative_to(ROOT)} compares a kind"
        for p in templates
        if re.search(r"kind\s*(==|!=)|==\s*[\"'](preference|realism|emotion)[\"']", p.read_text())
    ]
    assert not found, found


def test_the_kind_check_would_see_a_branch(tmp_path):
    path = tmp_path / "probe.py"
    path.write_text(
        'def f(study):\n    if study.kind == "realism":\n        return 1\n    return "emotion" != study.kind\n'
    )
    assert len(_kind_name_comparisons(path)) == 2
