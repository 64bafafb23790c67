"""The picture of twistkit's layers and of the imports between its top-level packages.

Nothing of the layout is written here: the layers are those of the import-linter ``layers``
contract in ``pyproject.toml`` (``[tool.importlinter]``, read with :mod:`tomllib`), the
imports are those grimp finds in the code (the graph ``lint-imports`` checks), and each box's
caption is the first sentence of the module's docstring.  :func:`architecture` returns both;
:func:`render` draws them with matplotlib.  The documentation build
(``tools/docs_hooks.py``) writes the SVG into the site at every build, so the picture on
``docs/architecture.md`` follows the code.

Layer strings follow import-linter's syntax: ``"a | b"`` are independent siblings (neither may
import the other), ``"a : b"`` siblings that may import each other, ``"(a)"`` an optional
layer, absent from the picture while the module does not exist.  Top-level modules with
dunder names (``__main__``, the ``python -m`` entry point) are no part of the layering.

Example
-------
>>> arch = architecture()                                # doctest: +SKIP
>>> arch.layers[0].modules                               # doctest: +SKIP
('twistkit.cli',)
>>> Path("layers.svg").write_bytes(render(arch))     # doctest: +SKIP
"""

from __future__ import annotations

import ast
import importlib.util
import io
import re
import textwrap
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"


@dataclass(frozen=True)
class Layer:
    """One layer of the contract: its modules, and whether they are independent siblings."""

    modules: tuple[str, ...]
    independent: bool = True


@dataclass(frozen=True)
class Architecture:
    """Layers (top first), the top-level modules found in the code, the imports between them.

    ``edges`` holds ``(importer, imported)`` pairs of top-level modules: some module of
    ``importer`` (the package or one of its submodules) imports some module of ``imported``.
    """

    root: str
    layers: tuple[Layer, ...]
    modules: tuple[str, ...]
    edges: frozenset[tuple[str, str]]

    def layer_of(self, module: str) -> int | None:
        """Index of the layer holding ``module`` (0 is the top), ``None`` if none does."""
        for i, layer in enumerate(self.layers):
            if module in layer.modules:
                return i
        return None

    def allowed(self, importer: str, imported: str) -> bool:
        """Whether the layers contract allows ``importer`` to import ``imported``."""
        a, b = self.layer_of(importer), self.layer_of(imported)
        if a is None or b is None:
            return True  # outside the layers: the contract says nothing
        return a < b or (a == b and not self.layers[a].independent)


def parse_layer(text: str) -> tuple[list[tuple[str, bool]], bool]:
    """``([(module, optional), ...], independent)`` of one layer string of the contract.

    >>> parse_layer("pkg.a | (pkg.b)")
    ([('pkg.a', False), ('pkg.b', True)], True)
    >>> parse_layer("pkg.a : pkg.b")
    ([('pkg.a', False), ('pkg.b', False)], False)
    """
    if "|" in text and ":" in text:
        raise ValueError(f"layer {text!r} mixes independent (|) and dependent (:) siblings")
    independent = ":" not in text
    out = []
    for item in re.split(r"[|:]", text):
        name = item.strip()
        optional = name.startswith("(") and name.endswith(")")
        out.append((name[1:-1].strip() if optional else name, optional))
    return out, independent


def read_contract(pyproject: Path = PYPROJECT) -> dict[str, Any]:
    """The ``[tool.importlinter]`` table, its ``layers`` contract under the key ``"layers"``.

    The layers contract is the one of type ``layers`` without ``containers`` (the layering of
    the root package itself); exactly one must exist.
    """
    with open(pyproject, "rb") as f:
        table = tomllib.load(f)["tool"]["importlinter"]
    found = [c for c in table.get("contracts", [])
             if c.get("type") == "layers" and not c.get("containers")]
    if len(found) != 1:
        raise ValueError(f"{pyproject}: expected one layers contract without containers, "
                         f"found {len(found)}")
    return {**table, "layers": found[0]}


def _pattern(expression: str) -> re.Pattern[str]:
    """import-linter's module expression (``*`` one segment, ``**`` any) as a regex."""
    parts = []
    for part in expression.strip().split("."):
        parts.append({"*": r"[^.]+", "**": r"[^.]+(?:\.[^.]+)*"}.get(part, re.escape(part)))
    return re.compile(r"\.".join(parts) + "$")


def _drop_ignored(graph: Any, expressions: Iterable[str]) -> None:
    """Remove the imports the contract's ``ignored_imports`` (``"a -> b"``) name."""
    for expression in expressions:
        importer, imported = (_pattern(s) for s in expression.split("->"))
        for module in list(graph.modules):
            if not importer.match(module):
                continue
            for target in list(graph.find_modules_directly_imported_by(module)):
                if imported.match(target):
                    graph.remove_import(importer=module, imported=target)


def architecture(pyproject: Path = PYPROJECT) -> Architecture:
    """The layers of the contract and the imports between top-level modules in the code.

    Returns
    -------
    Architecture
        ``layers`` as the contract lists them, top first, without optional modules that do
        not exist; ``modules``: every top-level module of the root package except dunder
        ones; ``edges``: the imports between them (``ignored_imports`` of the contract left
        out, imports under ``TYPE_CHECKING`` counted unless the contract excludes them).

    Examples
    --------
    >>> arch = architecture()                                    # doctest: +SKIP
    >>> all(arch.allowed(a, b) for a, b in arch.edges)           # doctest: +SKIP
    True
    """
    import grimp

    table = read_contract(pyproject)
    root = table["root_package"]
    contract = table["layers"]
    graph = grimp.build_graph(
        root, exclude_type_checking_imports=bool(table.get("exclude_type_checking_imports")),
        cache_dir=None)
    _drop_ignored(graph, contract.get("ignored_imports", []))
    ignores = {f"{root}.{name}" for name in contract.get("exhaustive_ignores", [])}
    modules = tuple(sorted(m for m in graph.find_children(root)
                           if not m.rpartition(".")[2].startswith("__") and m not in ignores))
    layers = []
    for text in contract["layers"]:
        items, independent = parse_layer(text)
        present = tuple(name for name, optional in items
                        if not optional or name in graph.modules)
        if present:
            layers.append(Layer(present, independent))
    edges = frozenset(
        (a, b) for a in modules for b in modules
        if a != b and graph.direct_import_exists(importer=a, imported=b, as_packages=True))
    return Architecture(root, tuple(layers), modules, edges)


def summary(module: str) -> str:
    """The first sentence of ``module``'s docstring's first paragraph, reST markup removed
    (``""`` if none).

    The source is read, not imported.
    """
    head, _, tail = module.partition(".")
    spec = importlib.util.find_spec(head)
    if spec is None or not spec.submodule_search_locations:
        return ""
    base = Path(next(iter(spec.submodule_search_locations))).joinpath(*tail.split("."))
    path = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
    if not path.is_file():
        return ""
    doc = (ast.get_docstring(ast.parse(path.read_text())) or "").split("\n\n")[0]
    doc = re.sub(r":\w+:`~?([^`]+)`", r"\1", doc).replace("``", "").replace("`", "")
    doc = " ".join(doc.split())
    # a sentence ends at a full stop before a capital ("e.g." and "eq. (1)" do not end one)
    first = re.split(r"(?<!\be\.g)(?<!\bi\.e)\.\s+(?=[A-Z])", doc, maxsplit=1)[0]
    return first.rstrip(".")


# ----------------------------------------------------------------------------- drawing
ROW = 0.72       # inches per module row
BOX_H = 0.58
BOX_W = 5.4
GAP = 0.16       # extra space between layers
LEFT = 1.25      # the layer labels
TOP = 0.85       # the title
BOTTOM = 0.75    # the legend


def _positions(
        arch: Architecture) -> tuple[float, dict[str, float], list[tuple[float, float, Layer]]]:
    """The figure's height, the centre height of each module's box (inches from the bottom)
    and each layer's band ``(bottom, top, layer)``."""
    rows = sum(len(layer.modules) for layer in arch.layers)
    height = TOP + BOTTOM + rows * ROW + (len(arch.layers) - 1) * GAP
    y = height - TOP
    pos: dict[str, float] = {}
    bands = []
    for layer in arch.layers:
        top = y
        for module in layer.modules:
            pos[module] = y - ROW / 2
            y -= ROW
        bands.append((y, top, layer))
        y -= GAP
    return height, pos, bands


def _ports(arch: Architecture, pos: dict[str, float]) -> dict[tuple[str, str], tuple[float, ...]]:
    """Where each arrow leaves its source and enters its target (heights), spread over the
    box's edge so that nested arcs do not cross at the boxes: arrows leave from the lower
    half, the farthest from the top, and enter the upper half, the farthest at the bottom."""
    out: dict[str, list[tuple[str, str]]] = {}
    inc: dict[str, list[tuple[str, str]]] = {}
    for a, b in arch.edges:
        out.setdefault(a, []).append((a, b))
        inc.setdefault(b, []).append((a, b))
    start: dict[tuple[str, str], float] = {}
    end: dict[tuple[str, str], float] = {}
    for module, edges in out.items():
        edges.sort(key=lambda e: abs(pos[e[0]] - pos[e[1]]), reverse=True)
        for i, e in enumerate(edges):
            start[e] = pos[module] - BOX_H * (0.05 + 0.4 * i / max(len(edges) - 1, 1))
    for module, edges in inc.items():
        edges.sort(key=lambda e: abs(pos[e[0]] - pos[e[1]]))
        for i, e in enumerate(edges):
            end[e] = pos[module] + BOX_H * (0.05 + 0.4 * i / max(len(edges) - 1, 1))
    return {e: (start[e], end[e]) for e in arch.edges}


def render(arch: Architecture, fmt: str = "svg") -> bytes:
    """The diagram as ``fmt`` (``"svg"``, ``"png"``, ...): a box per module in its layer's
    band, an arc per import.

    Each import is an arc on the right of the boxes, coloured by importer; an import the
    contract forbids is a thick red dashed arc.  Text stays text (searchable, scalable).
    """
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch
    from matplotlib.path import Path as MPath

    height, pos, bands = _positions(arch)
    longest = max((abs(pos[a] - pos[b]) for a, b in arch.edges), default=0.0)
    width = LEFT + BOX_W + 0.3 + 0.75 * (0.35 + 0.55 * longest)
    x0 = LEFT + BOX_W
    # tab20's dark colours, then its light ones, without its reds (red marks what is forbidden)
    tab20 = matplotlib.colormaps["tab20"]
    palette = [tab20(k) for k in (*range(0, 20, 2), *range(1, 20, 2)) if k not in (6, 7)]

    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "twistkit-layers",
                                "font.family": "DejaVu Sans"}):
        fig = Figure(figsize=(width, height))
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_xlim(0, width)
        ax.set_ylim(0, height)
        ax.set_axis_off()
        ax.text(0.2, height - 0.3, f"{arch.root}: layers and imports between top-level "
                "packages", fontsize=12, fontweight="bold", va="center")
        ax.text(0.2, height - 0.58, "Layers: the import-linter layers contract "
                "(pyproject.toml), top to bottom.  Arrows: imports found by grimp.",
                fontsize=8, va="center", color="0.3")
        for k, (lo, hi, layer) in enumerate(bands):
            ax.add_patch(FancyBboxPatch((0.15, lo + 0.03), LEFT + BOX_W - 0.05, hi - lo - 0.06,
                                        boxstyle="round,pad=0,rounding_size=0.06",
                                        facecolor="0.93" if k % 2 == 0 else "0.97",
                                        edgecolor="none", zorder=0))
            label = f"layer {k + 1}"
            if len(layer.modules) > 1:
                label += "\nindependent" if layer.independent else "\nmay import\neach other"
            ax.text(0.25, (lo + hi) / 2, label, fontsize=7.5, va="center", color="0.35")
        for module, y in pos.items():
            ax.add_patch(FancyBboxPatch((LEFT, y - BOX_H / 2), BOX_W, BOX_H,
                                        boxstyle="round,pad=0,rounding_size=0.05",
                                        facecolor="white", edgecolor="0.45", lw=0.8, zorder=2))
            ax.text(LEFT + 0.12, y + 0.14, module.removeprefix(arch.root + "."), fontsize=9.5,
                    fontweight="bold", va="center", zorder=3)
            caption = textwrap.wrap(summary(module), width=96, max_lines=2, placeholder=" …")
            ax.text(LEFT + 0.12, y - 0.1, "\n".join(caption), fontsize=6.8, va="center",
                    color="0.25", linespacing=1.25, zorder=3)
        sources = sorted({a for a, _ in arch.edges}, key=lambda m: -pos[m])
        colour = {m: palette[i % len(palette)] for i, m in enumerate(sources)}
        for (a, b), (ys, yt) in sorted(_ports(arch, pos).items()):
            ok = arch.allowed(a, b)
            bulge = 0.35 + 0.55 * abs(ys - yt)
            path = MPath([(x0, ys), (x0 + bulge, ys), (x0 + bulge, yt), (x0, yt)],
                         [MPath.MOVETO, MPath.CURVE4, MPath.CURVE4, MPath.CURVE4])
            ax.add_patch(FancyArrowPatch(
                path=path, arrowstyle="-|>", mutation_scale=7, lw=1.6 if not ok else 0.9,
                color=colour[a] if ok else "red", linestyle="-" if ok else "--",
                alpha=0.85, zorder=1 if ok else 4))
        ax.text(0.2, 0.45, "An arrow A → B: a module of A imports a module of B; coloured by "
                "A.  Red dashed: an import the layers contract forbids.",
                fontsize=7.5, va="center", color="0.3")
        ax.text(0.2, 0.22, "Generated from the code at every documentation build "
                "(tools/layer_diagram.py).", fontsize=7.5, va="center", color="0.3")
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=110,
                    metadata={"Date": None} if fmt in ("svg", "pdf") else None)
    return buf.getvalue()


if __name__ == "__main__":  # python tools/layer_diagram.py OUT.svg
    import sys

    target = Path(sys.argv[1] if len(sys.argv) > 1 else "layers.svg")
    target.write_bytes(render(architecture(), target.suffix.lstrip(".")))
    print(target)
