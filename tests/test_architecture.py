"""The package's structure, read from its import graph (``ast``, every import, at module level or
inside a function): each package sits in a layer and imports only from its own layer or below,
no two modules import each other (directly or round a loop), no module is longer than
MAX_MODULE_LINES, and only ``bellerophon/commands/`` reads ``argparse`` arguments."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "bellerophon"
MAX_MODULE_LINES = 600

LAYERS = (
    # foundation: no physics, no package of its own
    ("constants", "errors", "units", "checks", "tables", "rundir", "signals", "progress", "version"),
    ("core",),           # the compiled model
    ("vehicle",),        # vehicle files
    ("params",),         # vehicle -> compiled parameter tuples
    ("flight",),         # one flight: phases, staging, trim, output columns
    ("linear",),         # linear models of the same right-hand side: modes, TVC loop margins
    ("results",),        # what results mean: requirement, statistics
    ("montecarlo",),     # campaigns
    ("studies",),        # steering optimisation, sweeps
    ("analysis",),       # campaign metrics: dispersion regions, sensitivity, bands, footprints
    ("figures",),        # every figure, one module per family
    ("report",),         # the HTML report of a run directory
    ("commands",),       # one module per command
    ("cli", "__main__", "__init__"),   # the command table and the public API
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _modules():
    """{dotted module name: path} of every module of the package."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


MODULES = _modules()


def _imports(name, path):
    """The package modules that ``name`` imports anywhere in its source."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(a.name for a in node.names if a.name.split(".")[0] == "bellerophon")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "bellerophon":
                continue
            for alias in node.names:
                full = f"{module}.{alias.name}"
                targets.add(full if full in MODULES else module)
    return {t for t in targets if t in MODULES and t != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _room(name):
    """The layer key of a module: its package below ``bellerophon``, or its own name at the top."""
    parts = name.split(".")
    if len(parts) == 1:
        return "__init__"
    return parts[1]


def test_every_package_has_a_layer():
    assert {_room(n) for n in MODULES} - set(RANK) == set()


def test_no_upward_import():
    upward = sorted(f"{src} -> {dst}" for src, dsts in GRAPH.items() for dst in dsts
                    if RANK[_room(dst)] > RANK[_room(src)])
    assert upward == []


def test_no_import_cycle():
    """Tarjan's strongly connected components of the module graph: every one is a single module."""
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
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
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert cycles == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_is_short(name):
    lines = MODULES[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_MODULE_LINES, f"{MODULES[name]}: {lines} lines"


def test_only_commands_read_argparse():
    readers = sorted(name for name, path in MODULES.items()
                     if _room(name) not in ("commands", "cli") and "argparse" in path.read_text(encoding="utf-8"))
    assert readers == []


def test_the_cycle_finder_finds_a_cycle(monkeypatch):
    """The check itself: a two-module loop added to the graph is reported."""
    a, b = "bellerophon.flight.simulate", "bellerophon.flight.output"
    monkeypatch.setitem(GRAPH, a, GRAPH[a] | {b})
    monkeypatch.setitem(GRAPH, b, GRAPH[b] | {a})
    with pytest.raises(AssertionError):
        test_no_import_cycle()
