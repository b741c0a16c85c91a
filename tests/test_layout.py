"""The house by domain: no import circles between hepsopt's modules (deferred imports inside functions included),
and the package's public names listed and importable."""

import ast
from pathlib import Path

import hepsopt

ROOT = Path(hepsopt.__file__).resolve().parent


def _module_graph(unresolved: list[str] | None = None) -> dict[str, set[str]]:
    """Each module's hepsopt imports (every ``import``/``from ... import`` anywhere in it), by module name; a relative
    import of no module of the package is added to ``unresolved``."""
    files = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        files[name] = path
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = package.split(".")[:len(package.split(".")) - max(node.level - 1, 0)] if node.level else []
                module = ".".join([*base, node.module] if node.module else base) if node.level else node.module
                if node.level and module not in files and unresolved is not None:
                    unresolved.append(f"{name}: from {'.' * node.level}{node.module or ''} import ...")
                subs = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in files]
                for target in subs if len(subs) == len(node.names) else [module, *subs]:
                    if target in files and target != name:
                        graph[name].add(target)
            elif isinstance(node, ast.Import):
                graph[name].update(a.name for a in node.names if a.name in files and a.name != name)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))
    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_every_relative_import_names_a_module_of_the_package():
    """Deferred imports inside functions included: a module moved into a package keeps its relative imports right
    (a ``from .physics`` left in a moved function failed only when that function ran)."""
    unresolved: list[str] = []
    _module_graph(unresolved)
    assert unresolved == []


def test_no_import_circles():
    graph = _module_graph()
    assert "hepsopt.hybrid.powertrain" in graph["hepsopt.hybrid.mission"]  # the graph sees relative imports
    assert "hepsopt.hybrid.ems" in graph["hepsopt.hybrid.run"]  # and deferred ones
    assert _cycles(graph) == []
    # a circle is found when there is one
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_public_names_are_listed_and_importable():
    assert set(hepsopt.__all__) <= set(dir(hepsopt))
    for name in hepsopt.__all__:
        assert getattr(hepsopt, name) is not None
    from hepsopt.hybrid import Powertrain, run_mission  # the domain package keeps its names
    assert Powertrain.__module__ == "hepsopt.hybrid.powertrain" and callable(run_mission)


#: the house's size limits (issue 27): a module holds one concern, a class one job
MODULE_LINES, CLASS_LINES = 500, 300


def _oversized(limit_module: int = MODULE_LINES, limit_class: int = CLASS_LINES) -> list[str]:
    found = []
    for path in sorted(ROOT.rglob("*.py")):
        text = path.read_text()
        where = path.relative_to(ROOT.parent)
        if text.count("\n") > limit_module:
            found.append(f"{where}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef) and node.end_lineno - node.lineno + 1 > limit_class:
                found.append(f"{where}: class {node.name} {node.end_lineno - node.lineno + 1} lines")
    return found


def test_no_module_or_class_over_the_size_limits():
    assert _oversized() == []
    # the check sees a large module and a large class: with tighter limits the solver is named twice
    tight = _oversized(limit_module=300, limit_class=200)
    assert any(s.startswith("hepsopt/egress/solver.py: ") and "lines" in s for s in tight)
    assert any("class EgressSolver" in s for s in tight)


def test_the_domains_are_packages_and_their_old_flat_modules_are_gone():
    """The layout shows the domains: each is a folder, and none of the flat modules it replaced is left beside it."""
    for package in ("cli", "doe", "egress", "hybrid", "ocp", "paper", "physics", "reports", "sizing"):
        assert (ROOT / package / "__init__.py").is_file(), package
    for old in ("egress_phases", "solution_report", "sizing_spec", "sizing_report", "ems", "energy_sizing",
                "mission_report", "calibrate", "report", "plots", "figure_pool", "html_report", "doe_report"):
        assert not (ROOT / f"{old}.py").exists(), old
    from hepsopt import paper
    assert paper.replay_paper.__module__ == "hepsopt.paper.replay"
