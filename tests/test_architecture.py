"""The package's shape, read from its source with ``ast``: no import cycles, small modules.

The import graph
----------------
Nodes are the modules of ``covplan/`` (``covplan/x.py`` is ``covplan.x``,
``covplan/p/__init__.py`` is ``covplan.p``). Every ``import`` and
``from ... import`` statement counts, wherever it is (module level, inside a
function, under ``if TYPE_CHECKING``); each gives an edge from the importing
module to the module it names:

* ``import covplan.a.b`` -> ``covplan.a.b``;
* ``from covplan.a import b`` -> ``covplan.a.b`` when that is a module, else
  ``covplan.a`` (the name comes from the package's ``__init__``);
* relative imports are resolved against the importing module's package first
  (``from . import b`` in ``covplan/p/x.py`` is ``from covplan.p import b``).

Importing ``covplan.a.b`` makes Python run ``covplan/a/__init__.py`` first,
but that is load order, not a dependency of the importing code: it is *not*
an edge. So a package ``__init__`` that imports its submodule ``s`` is in a
cycle only when ``s`` (or a module it imports) imports a name from that
``__init__`` — a real cycle of modules. A registry that names modules in
strings and imports them with :func:`importlib.import_module` (the planners'
``METHODS``) is not an ``ast`` import and gives no edge.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "covplan"
MAX_LINES = 900
NX_PRIVATE = frozenset({"_node", "_adj", "_succ", "_pred", "_clear_cache", "__networkx_cache__"})


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PKG.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _package_of(module: str, path: Path) -> str:
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def _imports(module: str, path: Path) -> set[str]:
    """The covplan modules that ``module``'s source imports (the rules of the docstring)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                name = alias.name
                while name and name not in MODULES:  # a name inside a module
                    name = name.rpartition(".")[0]
                if name:
                    found.add(name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(module, path)
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                source = f"{base}.{node.module}" if node.module else base
            else:
                source = node.module or ""
            if source.split(".")[0] != "covplan":
                continue
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                found.add(sub if sub in MODULES else source)
    found.discard(module)
    return {m for m in found if m in MODULES}


def import_graph() -> nx.DiGraph:
    G = nx.DiGraph()
    G.add_nodes_from(MODULES)
    for module, path in MODULES.items():
        G.add_edges_from((module, target) for target in _imports(module, path))
    return G


def test_the_graph_sees_function_level_and_relative_imports(tmp_path):
    # the rules on a small made-up source (the real tree has no such imports)
    src = (
        "from covplan.planners import paper\n"
        "from covplan import _paths, plan_coverage\n"
        "def f():\n"
        "    from . import _tour\n"
        "    import covplan.planners.optimal\n"
    )
    fake = tmp_path / "lookahead.py"  # read as covplan/planners/lookahead.py
    fake.write_text(src, encoding="utf-8")
    tree_imports = _imports("covplan.planners.lookahead", fake)
    assert tree_imports == {
        "covplan.planners.paper",
        "covplan._paths",
        "covplan",  # plan_coverage is a name of the package's __init__
        "covplan.planners._tour",
        "covplan.planners.optimal",
    }


def test_no_import_cycle_between_covplan_modules():
    G = import_graph()
    assert G.number_of_edges() > 20  # the parser found the imports
    cycles = [sorted(c) for c in nx.strongly_connected_components(G) if len(c) > 1]
    assert cycles == [], f"import cycles: {cycles}"


def test_planners_depend_one_way():
    """paper <- lookahead <- optimal <- auto, and no planner imports a later one."""
    G = import_graph()
    order = ["paper", "lookahead", "optimal", "auto"]
    for i, name in enumerate(order):
        later = {f"covplan.planners.{m}" for m in order[i + 1 :]}
        reach = nx.descendants(G, f"covplan.planners.{name}")
        assert not reach & later, (name, sorted(reach & later))
    assert G.has_edge("covplan.planners.lookahead", "covplan.planners.paper")
    assert G.has_edge("covplan.planners.optimal", "covplan.planners.lookahead")
    assert G.has_edge("covplan.planners.auto", "covplan.planners.optimal")


def test_no_module_over_900_lines():
    sizes = {m: len(p.read_text(encoding="utf-8").splitlines()) for m, p in MODULES.items()}
    big = {m: n for m, n in sizes.items() if n > MAX_LINES}
    assert big == {}


def _uses_nx_private(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    used = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr in NX_PRIVATE:
            used.add(node.attr)
        elif isinstance(node, ast.Constant) and node.value in NX_PRIVATE:
            used.add(node.value)  # getattr(G, "_node", ...)
    return used


def test_networkx_private_attributes_in_one_module_only():
    users = {m: sorted(u) for m, p in MODULES.items() if (u := _uses_nx_private(p))}
    assert len(users) <= 1, users
    assert set(users) <= {"covplan._nxbulk"}


def _imports_argparse(path: Path) -> bool:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name == "argparse" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.module == "argparse":
            return True
    return False


def test_argparse_only_in_cli_modules():
    users = sorted(m for m, p in MODULES.items() if _imports_argparse(p))
    assert users, "the CLI modules use argparse"
    assert all(m == "covplan.cli" or m.startswith("covplan.cli.") for m in users), users


DESIGN = ROOT / "docs" / "design.md"
_LAYOUT_LINE = re.compile(r"^- `(covplan[\w.]*)` — .+ May import: (.+)\.$")


def design_layout() -> dict[str, set[str]]:
    """``docs/design.md``'s "The layout": module -> the covplan modules it may import."""
    text = DESIGN.read_text(encoding="utf-8")
    section = text.split("\n## The layout\n", 1)[1].split("\n## ", 1)[0]
    layout: dict[str, set[str]] = {}
    for line in section.splitlines():
        if not line.startswith("- `covplan"):
            continue
        m = _LAYOUT_LINE.match(line)
        assert m, f"docs/design.md: not '- `module` — owns. May import: ...': {line}"
        may = set() if m[2] == "nothing of covplan" else set(re.findall(r"`([\w.]+)`", m[2]))
        layout[m[1]] = {n if n == "covplan" else f"covplan.{n}" for n in may}
    return layout


def test_design_layout_lists_every_module_and_its_imports():
    layout = design_layout()
    assert set(layout) == set(MODULES), (
        f"docs/design.md's layout: missing {sorted(set(MODULES) - set(layout))}, "
        f"not modules {sorted(set(layout) - set(MODULES))}"
    )
    G = import_graph()
    for module in MODULES:
        extra = set(G.successors(module)) - layout[module]
        assert not extra, f"{module} imports {sorted(extra)}: not on its line of docs/design.md"
