"""The package layering of the architecture: imports point one way and form no cycle.

`geometry` knows nothing of PDDL, torch or `learn`; `learn` knows nothing of PDDL; inside
`afp_pddl` the front end knows nothing of the planner, the planner nothing of the TAMP layer,
and no layer of the library imports the command line. Every import that runs counts, also the ones
inside functions, since a lazy import is still a dependency."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("afp_pddl", "geometry", "learn")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node of `tree` except those under `if TYPE_CHECKING:` (imports for annotations
    only, which never run)."""
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return [n for n in ast.walk(tree) if id(n) not in skip]


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules that module `name` imports when it runs (resolved to modules, not
    packages' attributes)."""
    out: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{a.name}" for a in node.names] + [base]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    return {m: _imports(m, p, known) for m, p in mods.items()}


def _third_party(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_no_import_cycle() -> None:
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


RULES = {
    # (importer prefix, forbidden prefixes)
    "geometry": ("afp_pddl", "learn"),
    "learn": ("afp_pddl",),
    "afp_pddl.pddl": ("afp_pddl.planning", "afp_pddl.tamp", "afp_pddl.cli"),
    "afp_pddl.planning": ("afp_pddl.tamp", "afp_pddl.cli"),
    "afp_pddl.tamp": ("afp_pddl.cli",),
}


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def test_imports_point_one_way() -> None:
    bad = []
    for mod, deps in _graph().items():
        for prefix, forbidden in RULES.items():
            if _under(mod, prefix):
                bad += [f"{mod} -> {d}" for d in deps if any(_under(d, f) for f in forbidden)]
    assert not bad, "imports against the layering: " + ", ".join(sorted(bad))


def test_geometry_needs_no_torch() -> None:
    users = [m for m, p in _modules().items() if _under(m, "geometry") and "torch" in
             _third_party(p)]
    assert not users, f"geometry modules importing torch: {users}"


def test_the_checker_sees_a_cycle(tmp_path: Path) -> None:
    """The cycle finder is not vacuous: two modules importing each other are found."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("import b\n")
    b.write_text("from a import x\n")
    known = {"a", "b"}
    assert _imports("a", a, known) == {"b"} and _imports("b", b, known) == {"a"}
    b.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from a import x\n")
    assert _imports("b", b, known) == set()
