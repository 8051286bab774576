"""The package's house rules (issue 7), checked from the source: every public name has a
docstring, no module exceeds 500 lines, and the ``vbi`` modules import each other without
cycles (top-level imports; a function-level import is how a deliberate late edge is written)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "vbi"
MODULES = sorted(PACKAGE.rglob("*.py"))
MAX_LINES = 500


def _name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _undocumented(tree: ast.Module) -> list[str]:
    out = [] if ast.get_docstring(tree) else ["<module>"]

    def visit(node, prefix, public):
        for n in ast.iter_child_nodes(node):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                pub = public and not n.name.startswith("_")
                if pub and not ast.get_docstring(n):
                    out.append(prefix + n.name)
                # methods of public classes are public; nested functions are not
                visit(n, prefix + n.name + ".", pub and isinstance(n, ast.ClassDef))

    visit(tree, "", True)
    return out


@pytest.mark.parametrize("path", MODULES, ids=lambda p: _name(p))
def test_public_names_have_docstrings(path):
    assert _undocumented(ast.parse(path.read_text(encoding="utf-8"))) == []


@pytest.mark.parametrize("path", MODULES, ids=lambda p: _name(p))
def test_module_size(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{_name(path)} has {n} lines (at most {MAX_LINES})"


def _top_level_imports(path: Path) -> set[str]:
    """``vbi`` modules imported at module level (not inside functions)."""
    mod = _name(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out: set[str] = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.If):  # `if TYPE_CHECKING:` blocks do not run
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == "vbi"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "vbi":
                continue
            for a in node.names:  # `from . import beam` names a module
                sub = f"{target}.{a.name}"
                out.add(sub if (PACKAGE.parent / (sub.replace(".", "/") + ".py")).exists() else target)
    out.discard(mod)
    return out


PACKAGES = {_name(p) for p in MODULES if p.name == "__init__.py"}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle in ``graph`` (module -> imported modules) as a path, or None.  Edges to a
    package (its ``__init__``) are left out: a submodule importing its package is normal."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if d in PACKAGES or d not in graph:
                continue
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state:
                found = visit(d)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_find_cycle_sees_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycles():
    graph = {_name(p): _top_level_imports(p) for p in MODULES}
    assert graph["vbi.oma.study"] >= {"vbi.beam", "vbi.oma.detection"}  # the parser sees imports
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
