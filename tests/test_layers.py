"""The package's layers import only downward, no two modules import each other (directly or in a circle), and the
fast path never loads Drake (README, section Layout)."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import nasp_drake

PACKAGE = Path(nasp_drake.__file__).resolve().parent
REPO = PACKAGE.parent

#: bottom to top; a module may import from its own layer and the layers below it
LAYERS = (
    ("nasp_drake.runtime",),
    ("nasp_drake.model",),
    ("nasp_drake.gnc",),
    ("nasp_drake.outcome",),
    ("nasp_drake.systems",),
    ("nasp_drake.simulation",),
    ("nasp_drake.campaign",),
    ("nasp_drake.measure", "sensitivity"),
)
#: the command faces at the top of the package (python -m nasp_drake.<name>) and the package itself
TOP = len(LAYERS)
#: modules of the fast path (the optimiser's and the sweeps' ascents): never Drake, never a LeafSystem
DRAKE_FREE = ("nasp_drake.runtime", "nasp_drake.model", "nasp_drake.gnc", "nasp_drake.outcome",
              "nasp_drake.simulation.fast", "nasp_drake.simulation.integrator", "nasp_drake.simulation.evaluate", "nasp_drake.simulation.scenario",
              "nasp_drake.simulation.trajectory")


def _within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def layer_of(module: str) -> int | None:
    """Index of ``module``'s layer in LAYERS; TOP for the command faces; None outside the project."""
    for index, prefixes in enumerate(LAYERS):
        if any(_within(module, p) for p in prefixes):
            return index
    if _within(module, "nasp_drake"):
        return TOP
    return None


def violation(importer: str, imported: str) -> str | None:
    """Why ``importer`` may not import ``imported`` (None when it may)."""
    if any(_within(importer, p) for p in DRAKE_FREE) and (
            _within(imported, "pydrake") or _within(imported, "nasp_drake.systems")
            or _within(imported, "nasp_drake.simulation.builders") or _within(imported, "nasp_drake.simulation.rk4")
            or _within(imported, "nasp_drake.simulation.runner")):
        return f"{importer} is on the fast path and may not import Drake ({imported})"
    low, high = layer_of(importer), layer_of(imported)
    if low is None or high is None or imported == "nasp_drake":
        return None
    if high > low:
        return f"{importer} (layer {low}) imports {imported} (layer {high}) from above"
    return None


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _project_files():
    for root in (PACKAGE, REPO / "sensitivity"):
        yield from (p for p in sorted(root.rglob("*.py")) if "__pycache__" not in p.parts)


def imports_of(path: Path) -> set[str]:
    """Absolute names of every module ``path`` imports, at module level or inside a function."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            found.add(target)
            for alias in node.names:  # ``from . import budget``: the submodule is the dependency
                candidate = f"{target}.{alias.name}"
                if (REPO / Path(*candidate.split("."))).with_suffix(".py").exists() or \
                        (REPO / Path(*candidate.split(".")) / "__init__.py").exists():
                    found.add(candidate)
    return found


def import_graph() -> dict[str, set[str]]:
    graph = {}
    for path in _project_files():
        graph[_module_name(path)] = imports_of(path)
    return graph


def test_every_module_has_a_layer():
    for module in import_graph():
        assert layer_of(module) is not None, module


def test_no_module_imports_from_a_layer_above_it():
    problems = [why for module, targets in import_graph().items() for target in sorted(targets)
                if (why := violation(module, target))]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("importer, imported", [
    # the three back-imports the layers were cut to remove: objectives taking the termination codes from the
    # simulators' layer above, the plots importing the optimise command, the fast path's trajectory importing the
    # plant LeafSystem (and so Drake)
    ("nasp_drake.gnc.objectives", "nasp_drake.simulation.termination"),
    ("nasp_drake.campaign.plots", "nasp_drake.optimize"),
    ("nasp_drake.simulation.trajectory", "nasp_drake.systems.plant"),
    ("nasp_drake.model.orbit", "nasp_drake.gnc.layout"),
    ("nasp_drake.runtime.records", "nasp_drake.model.mission"),
])
def test_the_checker_refuses_a_back_import(importer, imported):
    assert violation(importer, imported) is not None


def test_the_checker_accepts_downward_imports():
    assert violation("nasp_drake.campaign.report", "nasp_drake.simulation.evaluate") is None
    assert violation("nasp_drake.simulation.builders", "nasp_drake.systems.plant") is None
    assert violation("nasp_drake.optimize", "nasp_drake.campaign.optimizer") is None
    assert violation("sensitivity.sweep", "nasp_drake.simulation.evaluate") is None


def _cycles(graph):
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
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
                out.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_circle_between_modules():
    graph = import_graph()
    # a package's __init__ re-exporting its own modules is not a circle of knowledge
    for module in list(graph):
        graph[module] = {t for t in graph[module] if not (t == module.rpartition(".")[0])}
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_fast_path_loads_no_drake():
    code = ("import sys; import nasp_drake.simulation.evaluate, nasp_drake.campaign.problem; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pydrake'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"
