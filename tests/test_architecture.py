"""The architecture's rules, checked on the code itself (docs/architecture.md)."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "twistkit"


def _module_cycles() -> list[list[str]]:
    """Strongly connected components (size > 1) of twistkit's module import graph, imports
    inside functions included (grimp reads every import statement); a package's
    ``__init__`` is a node of its own."""
    grimp = pytest.importorskip("grimp")
    graph = grimp.build_graph("twistkit")
    return _cycles({m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules})


def _cycles(imports: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of size > 1 of the graph ``imports``."""
    mods = sorted(imports)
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
        for w in sorted(imports.get(v, ())):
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
    """No strongly connected component of more than one module in twistkit's import graph,
    package ``__init__`` modules included as nodes of their own."""
    assert _module_cycles() == []


def _public_callables():
    """Every public function and method defined in twistkit, with its qualified name."""
    import importlib
    import pkgutil

    import twistkit

    seen = set()
    for info in pkgutil.walk_packages(twistkit.__path__, "twistkit."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                items = [(name, obj)]
            elif inspect.isclass(obj):
                items = [(f"{name}.{k}", v) for k, v in vars(obj).items()
                         if inspect.isfunction(v) and not k.startswith("_")]
            else:
                continue
            for qual, fn in items:
                key = f"{module.__name__}.{qual}"
                if key not in seen:
                    seen.add(key)
                    yield key, fn


def test_public_functions_take_at_most_eight_parameters():
    """Algorithms take a problem plus option objects: no public function or method of the
    package takes more than 8 parameters (``self`` and ``cls`` not counted)."""
    wide = []
    for key, fn in _public_callables():
        params = [p for p in inspect.signature(fn).parameters if p not in ("self", "cls")]
        if len(params) > 8:
            wide.append(f"{key} ({len(params)})")
    assert wide == []


def test_option_objects_have_at_most_ten_fields():
    """Option objects of more than about 10 fields are split into sub-objects."""
    import dataclasses
    import importlib
    import pkgutil

    import twistkit

    wide = []
    for info in pkgutil.walk_packages(twistkit.__path__, "twistkit."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if (inspect.isclass(obj) and dataclasses.is_dataclass(obj)
                    and getattr(obj, "__module__", None) == module.__name__
                    and (name.endswith(("Options", "Settings", "Control"))
                         or name in ("Params", "ModelSpec", "Execution", "Perturbations"))):
                n = len(dataclasses.fields(obj))
                if n > 10:
                    wide.append(f"{module.__name__}.{name} ({n})")
    assert wide == []


def test_the_cycle_check_counts_a_package_init_as_a_module():
    """A package whose ``__init__`` imports a submodule that imports the package back is a
    cycle; a package that only re-exports its submodules is not."""
    back = {"pkg": {"pkg.sub"}, "pkg.sub": {"pkg"}}
    assert _cycles(back) == [["pkg", "pkg.sub"]]
    assert _cycles({"pkg": {"pkg.sub"}, "pkg.sub": set()}) == []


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


def _conversions(source: str) -> list[int]:
    """Lines of ``except`` handlers whose body raises ``CliError`` (the library's own
    error converted, where :func:`twistkit.cli.main` would print it as it is)."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.ExceptHandler):
            continue
        for stmt in node.body:
            for sub in ast.walk(stmt):
                exc = sub.exc if isinstance(sub, ast.Raise) else None
                target = exc.func if isinstance(exc, ast.Call) else exc
                name = (target.id if isinstance(target, ast.Name)
                        else target.attr if isinstance(target, ast.Attribute) else None)
                if name == "CliError":
                    lines.append(node.lineno)
    return lines


def test_no_subcommand_converts_a_library_error_to_a_cli_error():
    """The library's input errors derive from ``twistkit.errors.InputError``, which
    :func:`twistkit.cli.main` prints (exit status 2): a subcommand lets them through."""
    offenders = [f"cli/{path.name}:{line}" for path in sorted((SRC / "cli").glob("*.py"))
                 for line in _conversions(path.read_text())]
    assert offenders == [], offenders


def test_the_conversion_check_finds_a_handler_raising_cli_error():
    caught = ("try:\n    run()\nexcept (StoreError, OSError) as err:\n"
              "    if err.errno:\n        raise base.CliError(str(err)) from None\n")
    assert _conversions(caught) == [3]
    assert _conversions("try:\n    run()\nexcept KeyError:\n    raise\n") == []
    assert _conversions("if bad:\n    raise CliError('--out: must end with .nc')\n") == []
