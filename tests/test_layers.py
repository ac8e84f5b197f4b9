"""The package's layers, read from the source (nothing is imported): no import circle between
modules or between subpackages, the layer rules of the architecture, and no scene-kind name
compared outside the kind registry.

The circle search is the one of the project's ``shared/tools/import_circles.py`` (Tarjan's
strongly connected components over ``import`` statements, function-level ones included),
kept here so that CI runs it on a clean clone.
"""

from __future__ import annotations

import ast
import itertools
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("workbench", "dem_inputs", "gsh_model", "comparisons")


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            rel = p.relative_to(ROOT)
            mods[".".join(rel.with_suffix("").parts).removesuffix(".__init__")] = p
    return mods


def _imports(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    out: set[str] = set()
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, ast.Import):
            out |= {a.name for a in n.names}
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ""
            if n.level:
                parts = name.split(".")
                keep = len(parts) - n.level + (1 if path.name == "__init__.py" else 0)
                base = ".".join(parts[:keep] + ([base] if base else []))
            out.add(base)
            out |= {f"{base}.{a.name}" for a in n.names}
    return {d for d in out if d in mods and d != name}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    index, low, stack, on, found, counter = {}, {}, [], set(), [], itertools.count()

    def visit(v):
        index[v] = low[v] = next(counter)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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
                found.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return found


def _graphs():
    mods = _modules()
    graph = {m: _imports(m, p, mods) for m, p in mods.items()}
    sub: dict[str, set[str]] = {}
    for m, deps in graph.items():
        a = ".".join(m.split(".")[:2])
        for d in deps:
            b = ".".join(d.split(".")[:2])
            if a != b and a.count(".") == b.count(".") == 1:
                sub.setdefault(a, set()).add(b)
    return graph, sub


def test_no_import_circles():
    graph, sub = _graphs()
    assert len(graph) > 80  # the scan saw the packages
    assert _circles(graph) == []
    assert _circles(sub) == []


def _reaches(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [m for m in graph if m == start or m.startswith(start + ".")]
    while todo:
        m = todo.pop()
        for d in graph.get(m, ()):
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


def test_layer_rules():
    """Readers and statistics sit below the coarse-graining, which sits below the
    measurement; the core imports nothing of the project; comparisons read tables, never job
    directories or runs."""
    graph, _ = _graphs()

    def imports_of(pkg):
        return {d for m, deps in graph.items() if m == pkg or m.startswith(pkg + ".")
                for d in deps}

    def under(names, pkg):
        return sorted(n for n in names if n == pkg or n.startswith(pkg + "."))

    core = imports_of("workbench.core")
    assert all(d.startswith("workbench.core") for d in core), core
    for low in ("workbench.readers", "workbench.stats"):
        reach = _reaches(graph, low)
        for high in ("workbench.cg", "workbench.measure", "workbench.runner",
                     "workbench.pipeline", "workbench.kinds"):
            assert under(reach, high) == [], (low, high)
    assert under(_reaches(graph, "workbench.cg"), "workbench.measure") == []
    comp = _reaches(graph, "comparisons")
    for high in ("workbench.jobs", "workbench.runner", "workbench.pipeline", "workbench.kinds",
                 "workbench.scenes", "workbench.measure"):
        assert under(comp, high) == [], high
    # the studies live under benchmarks/, not in the package
    assert not (ROOT / "workbench" / "pipeline" / "accuracy.py").exists()


KIND_COMPARE = re.compile(r"""(==|!=)\s*["'](simple_shear|tapping)["']"""
                          r"""|["'](simple_shear|tapping)["']\s*(==|!=)""")


def test_no_scene_kind_compared_outside_the_registry():
    """A scene kind is one registration: outside workbench/kinds no code compares a kind to
    a string."""
    hits = []
    for pkg in ("workbench", "dem_inputs", "comparisons"):
        for p in (ROOT / pkg).rglob("*.py"):
            if "kinds" in p.relative_to(ROOT).parts:
                continue
            for i, line in enumerate(p.read_text().splitlines(), 1):
                if KIND_COMPARE.search(line):
                    hits.append(f"{p.relative_to(ROOT)}:{i}: {line.strip()}")
    assert hits == []


def test_running_and_status_import_no_fitting_code():
    """``workbench run`` and ``status`` start in a second or two: the scene kinds' registration
    (their report sections, :mod:`comparisons.sections`) imports neither scipy's optimisers nor
    matplotlib; the fits import them when they run. (Measured 2026-12-16: the import of
    ``workbench.runner`` fell from 4.1 s to 2.2 s.)"""
    import subprocess
    import sys

    code = ("import sys, workbench.cli.main, workbench.runner, workbench.pipeline.status; "
            "print(sorted({m.split('.')[0] + '.' + (m.split('.') + [''])[1] for m in "
            "sys.modules if m.startswith(('scipy.optimize', 'scipy.integrate', 'matplotlib', "
            "'gsh_model', 'comparisons.fitting'))}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out
