"""The layer diagram of docs/architecture.md (``tools/layer_diagram.py``), checked on the code.

The diagram reads the layers from the import-linter contract and the imports from grimp; these
tests hold it to the contract's rule (every import goes down), check that it places every
top-level module of twistkit in exactly one layer, and that it draws the figure.
"""

from __future__ import annotations

import doctest
import importlib.util
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "twistkit"

pytest.importorskip("grimp")


def _load():
    spec = importlib.util.spec_from_file_location("layer_diagram", ROOT / "tools" /
                                                  "layer_diagram.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("layer_diagram", module)
    spec.loader.exec_module(module)
    return module


ld = _load()


@pytest.fixture(scope="module")
def arch():
    return ld.architecture(ROOT / "pyproject.toml")


def _layer_index(arch) -> dict[str, int]:
    return {m: i for i, layer in enumerate(arch.layers) for m in layer.modules}


def test_every_import_goes_from_a_higher_layer_to_a_lower_one(arch):
    index = _layer_index(arch)
    assert arch.edges, "grimp found no imports between top-level packages"
    wrong = []
    for a, b in sorted(arch.edges):
        assert a in index and b in index, (a, b)
        same_layer_allowed = index[a] == index[b] and not arch.layers[index[a]].independent
        if not (index[a] < index[b] or same_layer_allowed):
            wrong.append(f"{a} -> {b}")
    assert wrong == []


def test_every_top_level_module_is_in_exactly_one_layer(arch):
    counts = Counter(m for layer in arch.layers for m in layer.modules)
    assert {m for m, c in counts.items() if c > 1} == set()
    # the top-level modules, from the file system rather than grimp
    on_disk = {f"twistkit.{p.stem}" for p in SRC.glob("*.py")} | {
        f"twistkit.{p.parent.name}" for p in SRC.glob("*/__init__.py")}
    on_disk = {m for m in on_disk if not m.rpartition(".")[2].startswith("__")}
    assert set(arch.modules) == on_disk
    assert set(counts) == on_disk, (sorted(on_disk - set(counts)), sorted(set(counts) - on_disk))


def test_the_figure_is_produced(arch, tmp_path):
    out = tmp_path / "layers.svg"
    out.write_bytes(ld.render(arch))
    svg = ET.parse(out).getroot()
    assert svg.tag.endswith("svg")
    texts = " ".join(t.text or "" for t in svg.iter() if t.tag.endswith("text"))
    for module in arch.modules:
        assert module.removeprefix("twistkit.") in texts.split(), module
    assert ld.render(arch) == out.read_bytes()  # the same code draws the same bytes


def test_a_forbidden_import_is_drawn_in_red(arch):
    bottom, top = arch.layers[-1].modules[0], arch.layers[0].modules[0]
    bad = ld.Architecture(arch.root, arch.layers, arch.modules,
                          frozenset({*arch.edges, (bottom, top)}))
    assert not bad.allowed(bottom, top)
    assert b"#ff0000" not in ld.render(arch)
    assert b"#ff0000" in ld.render(bad)


def _pyproject(tmp_path, contract: str) -> Path:
    path = tmp_path / "pyproject.toml"
    path.write_text('[tool.importlinter]\nroot_package = "twistkit"\n\n'
                    '[[tool.importlinter.contracts]]\nname = "layers"\ntype = "layers"\n'
                    + contract)
    return path


def test_optional_layers_that_do_not_exist_are_left_out(tmp_path):
    arch = ld.architecture(_pyproject(tmp_path, 'layers = ["twistkit.cli", "(twistkit.absent)",'
                                      ' "twistkit.params : (twistkit.absent2)"]\n'))
    assert [layer.modules for layer in arch.layers] == [("twistkit.cli",), ("twistkit.params",)]
    assert not arch.layers[1].independent


def test_ignored_imports_of_the_contract_are_not_drawn(tmp_path, arch):
    a, b = sorted(arch.edges)[0]
    ignored = [f"{a} -> {b}", f"{a}.** -> {b}", f"{a} -> {b}.**", f"{a}.** -> {b}.**"]
    less = ld.architecture(_pyproject(tmp_path, f'layers = ["{a}", "{b}"]\n'
                                      f"ignored_imports = {ignored!r}\n".replace("'", '"')))
    assert less.edges == arch.edges - {(a, b)}


def test_layer_strings_and_captions():
    assert doctest.testmod(ld, optionflags=doctest.ELLIPSIS).failed == 0
    with pytest.raises(ValueError, match="mixes"):
        ld.parse_layer("a | b : c")
    assert ld.summary("twistkit.progress").startswith("A progress bar")
    assert ld.summary("twistkit.absent") == ""
