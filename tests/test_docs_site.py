"""The documentation site: ``mkdocs build --strict`` into a temporary folder, then checks.

The build executes the tutorials (``docs/tutorials/*.py``, cached in ``.cache/docs-notebooks``
by ``tools/docs_hooks.py``); the checks are the acceptance criteria of the site: an API page
per public name, a CLI page with every subcommand's flags, and every tutorial page opened in
headless Chromium with all its images loaded and no console errors.
"""

from __future__ import annotations

import argparse
import html
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

import twistkit
from twistkit.cli import build_parser
from twistkit.reproduce.browser import check_report, find_chromium

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = sorted(p.stem for p in (ROOT / "docs" / "tutorials").glob("*.py"))
CHROMIUM = find_chromium()

needs_mkdocs = pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("jupytext") is None,
    reason="the docs extra is not installed (pip install -e '.[docs]'): site not built",
)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
         str(ROOT / "mkdocs.yml"), "-d", str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=900, check=False)
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stderr[-4000:]}"
    return out


def _text(page: Path) -> str:
    return html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))


@needs_mkdocs
def test_site_has_an_api_page_per_public_name(site):
    assert (site / "index.html").is_file()
    missing = [name for name in twistkit.__all__
               if not (site / "reference" / "api" / (name if name != "__version__" else "version")
                       / "index.html").is_file()]
    assert not missing, f"no API page for {missing}"
    # each page carries its own docstring's summary line, rendered by mkdocstrings
    for name in ("simulate", "Params", "run_sweep", "Status"):
        summary = getattr(twistkit, name).__doc__.strip().splitlines()[0]
        words = re.sub(r"[`:]|\b(?:class|func|data|meth)\b", "", summary).split()[:4]
        text = " ".join(_text(site / "reference" / "api" / name / "index.html").split())
        assert " ".join(words) in text, (name, words)


@needs_mkdocs
def test_cli_page_lists_every_subcommand_and_flag(site):
    text = _text(site / "reference" / "cli" / "index.html")
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert sub.choices
    for name, p in sub.choices.items():
        assert f"twistkit {name}" in text
        flags = [f for a in p._actions if a.help != argparse.SUPPRESS for f in a.option_strings
                 if f not in ("-h", "--help")]
        absent = [f for f in flags if f not in text]
        assert not absent, f"twistkit {name}: flags missing from the CLI page: {absent}"


@needs_mkdocs
def test_every_tutorial_is_built_with_figures_and_sources(site):
    assert len(TUTORIALS) >= 3
    for stem in TUTORIALS:
        page = site / "tutorials" / stem / "index.html"
        assert page.is_file(), stem
        assert (site / "tutorials" / f"{stem}.py").is_file()
        assert (site / "tutorials" / f"{stem}.ipynb").is_file()
        pngs = re.findall(r'<img[^>]+src="([^"]+\.png)"', page.read_text())
        assert pngs, f"tutorial {stem} shows no figure"
        for src in pngs:
            assert (page.parent / src).resolve().stat().st_size > 5_000, (stem, src)
        assert "Traceback" not in page.read_text(), f"tutorial {stem} shows an error"


@needs_mkdocs
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed "
                    "(.ci/install-chromium.sh): the browser check of the tutorials was skipped")
@pytest.mark.parametrize("stem", TUTORIALS)
def test_tutorial_page_in_chromium(site, stem):
    res = check_report(site / "tutorials" / stem / "index.html", chromium=CHROMIUM,
                       screenshot=False, root=site)
    assert res["images"], f"tutorial {stem}: no images"
    broken = [i["src"] for i in res["images"] if i["naturalWidth"] <= 0]
    assert not broken, f"tutorial {stem}: images that did not load: {broken}"
    assert not res["errors"], f"tutorial {stem}: console errors: {res['errors']}"


@needs_mkdocs
def test_architecture_page_shows_the_generated_layer_diagram(site):
    page = site / "architecture" / "index.html"
    svgs = re.findall(r'<img[^>]+src="([^"]+\.svg)"', page.read_text())
    assert svgs, "the architecture page shows no layer diagram"
    for src in svgs:
        svg = (page.parent / src).resolve()
        assert svg.is_file(), src
        text = svg.read_text()
        assert "<svg" in text and all(f">{name}<" in text for name in ("cli", "models")), src
    assert not (ROOT / "docs" / "img" / "generated").exists(), "the diagram is generated"


@needs_mkdocs
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed "
                    "(.ci/install-chromium.sh): the browser check of the architecture page "
                    "was skipped")
def test_architecture_page_in_chromium(site):
    res = check_report(site / "architecture" / "index.html", chromium=CHROMIUM,
                       screenshot=False, root=site)
    broken = [i["src"] for i in res["images"] if i["naturalWidth"] <= 0]
    assert res["images"] and not broken, broken
    assert not res["errors"], res["errors"]
