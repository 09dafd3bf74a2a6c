"""The package's walls, asserted from its import graph.

The physics layers (loads, scene, constraints, theory, discrete, solvers, the check, results, options,
tolerances) never import the application layers (sweeps and grids, file I/O, plotting, the command
line, dynamics studies); the theory never imports a solver; module-level imports have no cycles; and
importing the load algebra alone loads neither the sweep nor the file layer.  The graph is read from
the source with ``ast`` (every ``import`` statement, also those inside functions), so a lazy import
cannot hide a dependency.
"""

from __future__ import annotations

import ast
import functools
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "eqopt"

#: application layers: nothing below them may import them
APPLICATION = ("eqopt.continuation", "eqopt.sweep", "eqopt.grid", "eqopt.io", "eqopt.plot", "eqopt.cli")
#: the physics layers (module-name prefixes)
PHYSICS = ("eqopt.loads", "eqopt.scene", "eqopt.constraints", "eqopt.theory", "eqopt.discrete", "eqopt.solvers",
           "eqopt.check", "eqopt.result", "eqopt.options", "eqopt.tolerances", "eqopt.geometry")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(module: str, is_package: bool, level: int, target: str | None) -> str:
    if level == 0:
        return target or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(imported eqopt module, at module level?) for every import statement of one file."""
    module = _module_name(path)
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = set(id(n) for n in tree.body)
    for node in tree.body:  # imports under a module-level `if TYPE_CHECKING:` / try count as top level
        if isinstance(node, (ast.If, ast.Try)):
            top.update(id(n) for n in ast.walk(node))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node.level, node.module)
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            if name == "eqopt" or name.startswith("eqopt."):
                out.append((name, id(node) in top))
    return out


@functools.cache  # one parse of the package per test run; the three graph tests only read it
def _graph():
    files = sorted(PACKAGE.rglob("*.py"))
    known = {_module_name(f) for f in files}
    edges = {}
    for f in files:
        src = _module_name(f)
        for name, at_top in _imports(f):
            # `from pkg import name` names a submodule only when it is one
            while name not in known and "." in name:
                name = name.rsplit(".", 1)[0]
            if name != src:
                edges.setdefault(src, set()).add((name, at_top))
    return known, edges


def _in(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_physics_layers_never_import_application_layers():
    _, edges = _graph()
    bad = sorted(f"{src} -> {dst}" for src, dsts in edges.items() if _in(src, PHYSICS)
                 for dst, _ in dsts if _in(dst, APPLICATION))
    assert not bad, "physics modules import application layers:\n" + "\n".join(bad)


def test_theory_never_imports_solvers():
    _, edges = _graph()
    bad = sorted(f"{src} -> {dst}" for src, dsts in edges.items() if _in(src, ("eqopt.theory",))
                 for dst, _ in dsts if _in(dst, ("eqopt.solvers", "eqopt.solve", "eqopt.stability", "eqopt.regime")))
    assert not bad, "the theory imports solvers:\n" + "\n".join(bad)


def test_no_module_level_import_cycles():
    known, edges = _graph()
    top = {src: {d for d, at_top in dsts if at_top and d in known} for src, dsts in edges.items()}

    def parents(name):  # importing a.b.c runs a and a.b first: not an edge of the cycle check
        parts = name.split(".")
        return {".".join(parts[:k]) for k in range(1, len(parts))}

    state, stack, cycles = {}, [], []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(top.get(node, ())):
            if nxt in parents(node) or node in parents(nxt):
                continue
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(known):
        if node not in state:
            visit(node)
    assert not cycles, "module-level import cycles:\n" + "\n".join(cycles)


LAYERS = ("eqopt.loads", "eqopt.theory", "eqopt.scene")


@pytest.fixture(scope="module")
def loaded_after_import():
    """One fresh interpreter imports the layers one after another and lists the eqopt modules loaded after
    each.  After importing ``X`` it holds the union of the import closures of ``X`` and the layers before
    it, so "no application module after importing X" in this one process is the same statement as "none
    in X's own closure" for every X (the closure of each is inside the union; the union holds nothing the
    separate imports would not) -- one interpreter start instead of one per layer."""
    code = ("import importlib, sys\n"
            f"for name in {LAYERS!r}:\n"
            "    importlib.import_module(name)\n"
            "    print(name, *(m for m in sys.modules if m.startswith('eqopt')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return {line.split()[0]: line.split()[1:] for line in out.splitlines()}


@pytest.mark.parametrize("module", LAYERS)
def test_importing_a_physics_layer_loads_no_application_layer(module, loaded_after_import):
    loaded = sorted(m for m in loaded_after_import[module] if _in(m, APPLICATION))
    assert not loaded, f"import {module} (after {LAYERS[:LAYERS.index(module)]}) loaded {loaded}"


def test_no_module_is_over_500_lines():
    long = sorted(f"{_module_name(f)}: {n}" for f in PACKAGE.rglob("*.py")
                  if (n := len(f.read_text(encoding="utf-8").splitlines())) > 500)
    assert not long, "modules over 500 lines:\n" + "\n".join(long)


#: the package's layers, bottom first (module-name prefixes; the longest prefix decides).  Every import -
#: at module level or inside a function - goes to the same layer or one below: the pipeline's core never
#: reaches its stages or the entry point, a back-end never calls eqopt.solve, the physics never the files.
LAYER_ORDER = (
    ("base", ("eqopt.tolerances", "eqopt.cache", "eqopt.geometry", "eqopt.progress", "eqopt.files")),
    ("model", ("eqopt.loads", "eqopt.constraints", "eqopt.scene")),
    ("theory", ("eqopt.theory", "eqopt.discrete", "eqopt.mooring")),
    ("results", ("eqopt.result", "eqopt.evidence", "eqopt.options", "eqopt.warm", "eqopt.check", "eqopt.regime",
                 "eqopt.readout", "eqopt.families")),
    ("solvers", ("eqopt.solvers", "eqopt.stability")),
    ("pipeline core", ("eqopt.pipeline.core", "eqopt.pipeline.certificate", "eqopt.pipeline.stacked")),
    ("stages", ("eqopt.accuracy", "eqopt.verdict", "eqopt.verdict_levels")),
    ("entry", ("eqopt.pipeline", "eqopt.solve", "eqopt.testing")),
    ("folders", ("eqopt.store", "eqopt.io")),
    ("applications", ("eqopt.continuation", "eqopt.dynamics", "eqopt.membrane", "eqopt.snow", "eqopt.discovery")),
    ("presentation", ("eqopt.plot", "eqopt.plot_trace", "eqopt.mooring.plot", "eqopt.plot_discovery")),
    ("command line", ("eqopt.cli", "eqopt.__main__", "eqopt")),
)


def _layer(name: str) -> int | None:
    best = None
    for rank, (_, prefixes) in enumerate(LAYER_ORDER):
        for p in prefixes:
            # the package itself ("eqopt") only by name: a prefix of every module, it would place them all
            if (name == p if p == "eqopt" else _in(name, (p,))) and (best is None or len(p) > best[1]):
                best = (rank, len(p))
    return None if best is None else best[0]


def test_every_module_has_a_layer():
    known, _ = _graph()
    assert not sorted(m for m in known if _layer(m) is None), "modules outside LAYER_ORDER (place them)"


def test_no_import_goes_up_a_layer():
    """Counts imports inside functions too: a lazy import cannot hide an arrow from a lower layer up."""
    known, edges = _graph()
    bad = sorted(f"{src} ({LAYER_ORDER[_layer(src)][0]}) -> {dst} ({LAYER_ORDER[_layer(dst)][0]})"
                 for src, dsts in edges.items() for dst, _ in dsts
                 if dst in known and dst != "eqopt" and _layer(dst) > _layer(src))
    assert not bad, "imports that go up a layer:\n" + "\n".join(bad)


def test_no_import_cycles_even_through_functions():
    """No circle of imports between modules, counting imports inside functions (a package and its own
    submodules excepted: importing a.b runs a first)."""
    known, edges = _graph()
    graph = {src: {d for d, _ in dsts if d in known and not (d.startswith(src + ".") or src.startswith(d + "."))}
             for src, dsts in edges.items()}
    index, low, stack, on, cycles, counter = {}, {}, [], set(), [], [0]

    def strongly_connected(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strongly_connected(w)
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
                cycles.append(" <-> ".join(sorted(comp)))

    for node in sorted(known):
        if node not in index:
            strongly_connected(node)
    assert not cycles, "import cycles (imports inside functions counted):\n" + "\n".join(cycles)
