"""The architecture's rules, checked on the code itself (docs/architecture.md)."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "twistkit"


def _module_cycles() -> list[list[str]]:
    """Strongly connected components (size > 1) of twistkit's module import graph, imports
    inside functions included (grimp reads every import statement)."""
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("twistkit")
    mods = sorted(graph.modules)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan, iterative enough for ~120 modules
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.find_modules_directly_imported_by(v)):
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

    for m in mods:
        if m not in index:
            visit(m)
    return out


def test_no_import_cycles_between_modules():
    # a package imports its own submodules in __init__; a cycle through a package and one of
    # its submodules is only the package re-exporting, so compare modules, not packages
    cycles = [c for c in _module_cycles()
              if not all(any(o.startswith(m + ".") or m.startswith(o + ".") for o in c if o != m)
                         for m in c)]
    assert cycles == []


@pytest.mark.parametrize("name", ["run_sweep", "bifurcation_diagram", "simulate_ensemble",
                                  "run_to_steady_state", "convergence_study"])
def test_entry_points_take_option_objects(name):
    import twistkit as tk

    assert len(inspect.signature(getattr(tk, name)).parameters) <= 8


def test_no_model_name_switches_outside_the_models():
    """Only twistkit.models (and the CLI, which parses the user's words, and viz, which reads
    the model name stored in a result or dataset) compare against the model names "km"/"cl";
    every other layer asks the problem or its ModelSpec."""
    offenders = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC).as_posix()
        if rel.startswith(("models/", "cli/", "viz/")):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                for c in [node.left, *node.comparators]:
                    if isinstance(c, ast.Constant) and c.value in ("km", "cl"):
                        offenders.append(f"{rel}:{node.lineno}")
    assert offenders == [], offenders


def test_no_private_names_imported_across_modules():
    offenders = []
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and "twistkit" in node.module:
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        offenders.append(f"{path.relative_to(SRC)}: {alias.name}")
    assert offenders == []


def test_bottom_layer_names_have_one_home():
    """The errors, the expression parser, the guards and the name registry are importable from
    their own modules only, never through ``twistkit.params``."""
    import importlib

    import twistkit.params

    leaked = [f"{mod}.{name}" for mod in ("errors", "expressions", "guards", "registry")
              for name in importlib.import_module(f"twistkit.{mod}").__all__
              if hasattr(twistkit.params, name)]
    assert leaked == []


def test_no_subcommand_imports_the_cli_package():
    """``twistkit.cli`` loads its subcommand modules; they never import it back (what they
    share is in ``twistkit.cli.base`` and ``twistkit.cli.common``)."""
    offenders = []
    for path in sorted((SRC / "cli").glob("*.py")):
        if path.name == "__init__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            if isinstance(node, ast.ImportFrom) and node.level == 1 and not node.module:
                names = ["twistkit.cli"]
            if "twistkit.cli" in names or (isinstance(node, ast.ImportFrom)
                                           and node.module == "twistkit"
                                           and any(a.name == "cli" for a in node.names)):
                offenders.append(f"cli/{path.name}:{node.lineno}")
    assert offenders == []
