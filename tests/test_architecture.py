"""The house: one-way layering between cse1's packages, no import circle, and
docs/architecture.md true to the code (its table of packages is the rule set used here)."""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "cse1"
DOC = ROOT / "docs" / "architecture.md"


@dataclass(frozen=True)
class Edge:
    source: str  # importing module, dotted
    target: str  # imported module (or package), dotted
    where: str  # file:line: the statement


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(root: Path = ROOT) -> dict[str, Path]:
    return {module_name(p, root): p for p in sorted((root / "cse1").rglob("*.py"))}


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The cse1 module a dotted import name refers to (the longest known prefix)."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        cand = ".".join(parts[:k])
        if cand in known:
            return cand
    return None


def edges(root: Path = ROOT) -> list[Edge]:
    """Every import of a cse1 module by a cse1 module (top level, in functions, under
    TYPE_CHECKING: a dependency is one wherever it is written)."""
    known = modules(root)
    out = []
    for src, path in known.items():
        is_pkg = path.name == "__init__.py"
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text, filename=str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = src.split(".") if is_pkg else src.split(".")[:-1]
                    pkg = pkg[: len(pkg) - (node.level - 1)]
                    base = ".".join(pkg + ([base] if base else []))
                names = [f"{base}.{a.name}" for a in node.names] if base else []
                names = [n if _resolve(n, known) == n else base for n in names]
            for n in names:
                tgt = _resolve(n, known) if n.startswith("cse1") else None
                if tgt is not None and tgt != src:
                    where = f"{path.relative_to(root)}:{node.lineno}: {lines[node.lineno - 1].strip()}"
                    out.append(Edge(src, tgt, where))
    return out


def _table_rows() -> list[list[str]]:
    """The rows (layer, modules, may import) of the <!-- layers --> table in docs/architecture.md."""
    block = re.search(r"<!-- layers -->(.*?)<!-- /layers -->", DOC.read_text(encoding="utf-8"), re.S)
    assert block, "docs/architecture.md lacks its <!-- layers --> table"
    rows = [[c.strip() for c in row.strip().strip("|").split("|")] for row in block.group(1).splitlines()]
    return [r for r in rows if len(r) == 3 and r[0].startswith("`")]


def layer_rules() -> dict[str, set[str]]:
    """{layer: layers it may import} (the table's last column)."""
    return {r[0].strip("`"): set(re.findall(r"`([\w.]+)`", r[2])) for r in _table_rows()}


def layer_members() -> dict[str, set[str]]:
    """{layer: its modules} (the table's middle column)."""
    return {r[0].strip("`"): set(re.findall(r"`([\w.]+)`", r[1])) for r in _table_rows()}


def layer_of(module: str) -> str:
    """``cse1.physics.sim`` -> ``physics``; a top-level module is its own layer
    (``cse1.checks`` -> ``checks``); the package ``cse1`` -> ``cse1``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "cse1"


def upward(all_edges: list[Edge], rules: dict[str, set[str]]) -> list[str]:
    bad = []
    for e in dict.fromkeys(all_edges):
        a, b = layer_of(e.source), layer_of(e.target)
        if a == b or a == "cse1":
            continue
        if b not in rules.get(a, set()):
            bad.append(f"{e.where}  ({a} may not import {b})")
    return bad


def circles(all_edges: list[Edge]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {}
    for e in all_edges:
        graph.setdefault(e.source, set()).add(e.target)
        graph.setdefault(e.target, set())
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_upward():
    bad = upward(edges(), layer_rules())
    assert not bad, "imports against docs/architecture.md:\n" + "\n".join(bad)


def test_no_import_circle():
    # a package's __init__ that lazily loads its own modules is not a circle with them
    own = [e for e in edges() if not (modules()[e.source].name == "__init__.py" and e.target.startswith(e.source + "."))]
    found = circles(own)
    detail = []
    for comp in found:
        detail += [e.where for e in own if e.source in comp and e.target in comp]
    assert not found, f"import circles {found}:\n" + "\n".join(detail)


def test_the_table_lists_every_module_in_its_layer():
    members = layer_members()
    for name, path in modules().items():
        parts = name.split(".")
        if len(parts) == 1 or (len(parts) == 2 and path.name == "__init__.py"):
            continue  # the package, a subpackage's __init__
        layer, leaf = parts[1], parts[2] if len(parts) > 2 else parts[1]
        assert layer in members, f"{name}: no row {layer!r} in docs/architecture.md"
        assert leaf in members[layer], f"{name} is missing from the {layer!r} row of docs/architecture.md"
    for layer, mods in members.items():
        for m in mods:
            here = PACKAGE / layer if (PACKAGE / layer).is_dir() else PACKAGE
            assert (here / f"{m}.py").is_file() or (here / m).is_dir(), f"docs/architecture.md lists {layer}: {m}, not in cse1"


# the checker itself, on hand-built cases --------------------------------------------------------

def test_the_checker_finds_an_upward_import_and_a_circle():
    rules = {"physics": {"errors"}, "guidance": {"physics", "errors"}}
    es = [Edge("cse1.physics.kinematic", "cse1.guidance.hybrid_astar", "x.py:3: from cse1.guidance ..."),
          Edge("cse1.guidance.hybrid_astar", "cse1.physics.vessel", "y.py:5: ..."),
          Edge("cse1.guidance.a", "cse1.guidance.b", "a.py:1"), Edge("cse1.guidance.b", "cse1.guidance.a", "b.py:1")]
    bad = upward(es, rules)
    assert len(bad) == 1 and bad[0].startswith("x.py:3") and "physics may not import guidance" in bad[0]
    assert circles(es) == [["cse1.guidance.a", "cse1.guidance.b"]]
    assert circles(es[:2]) == []


def test_the_checker_sees_lazy_and_relative_imports(tmp_path):
    pkg = tmp_path / "cse1"
    (pkg / "physics").mkdir(parents=True)
    (pkg / "guidance").mkdir()
    for d in (pkg, pkg / "physics", pkg / "guidance"):
        (d / "__init__.py").write_text("")
    (pkg / "guidance" / "planner.py").write_text("x = 1\n")
    (pkg / "physics" / "kin.py").write_text("def f():\n    from ..guidance import planner\n    return planner\n")
    es = edges(tmp_path)
    assert [(e.source, e.target) for e in es] == [("cse1.physics.kin", "cse1.guidance.planner")]
    assert es[0].where.endswith(":2: from ..guidance import planner")


@pytest.mark.parametrize("layer", ["physics", "guidance", "navigation", "control", "viz", "systems"])
def test_every_layer_has_a_rule(layer):
    assert layer in layer_rules()
