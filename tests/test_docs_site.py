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
from twistkit.reproduce.browser import CHROMIUM_FLAGS, check_report, find_chromium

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
    missing = [name for name in twistkit.__all__ if name != "__version__"
               and not (site / "reference" / "api" / name / "index.html").is_file()]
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
    page = site / "explanation" / "architecture" / "index.html"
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
    res = check_report(site / "explanation" / "architecture" / "index.html", chromium=CHROMIUM,
                       screenshot=False, root=site)
    broken = [i["src"] for i in res["images"] if i["naturalWidth"] <= 0]
    assert res["images"] and not broken, broken
    assert not res["errors"], res["errors"]


# ----------------------------------------------------------------------------- every page
# Injected into each page before it loads: collects console errors, failed loads, the images
# and the state of the equations after KaTeX ran, and writes them into the DOM.
_PAGE_CHECKER = r"""<script>(function(){
var log=[];
['error','warn'].forEach(function(k){var o=console[k];console[k]=function(){
log.push(k+': '+Array.prototype.map.call(arguments,String).join(' '));
return o.apply(console,arguments);};});
window.addEventListener('error',function(e){var t=e.target||{};
log.push((t.tagName?'load failed: ':'exception: ')+(t.src||t.href||e.message));},true);
window.addEventListener('load',function(){setTimeout(function(){
var imgs=Array.prototype.map.call(document.images,function(i){
return {src:i.getAttribute('src'),w:i.naturalWidth};});
var math=document.querySelectorAll('.arithmatex');
var rendered=Array.prototype.filter.call(math,function(m){return m.querySelector('.katex');});
var body=document.querySelector('article')||document.body;
var clone=body.cloneNode(true);
clone.querySelectorAll('pre,code,script,.katex').forEach(function(n){n.remove();});
var raw=(clone.textContent.match(/\\\(|\\\[|\$[^$\s][^$]*\$/g)||[]).slice(0,5);
var p=document.createElement('pre');p.id='tk-page';
p.textContent='TK'+'PAGE'+JSON.stringify({images:imgs,errors:log,math:math.length,
rendered:rendered.length,raw:raw})+'TK'+'END';
document.body.appendChild(p);},300);});
})();</script>"""


def _check_pages(site: Path, pages: list[Path]) -> dict[str, dict]:
    """Open each page over HTTP in headless Chromium; what :data:`_PAGE_CHECKER` found."""
    import contextlib
    import functools
    import http.server
    import json
    import tempfile
    import threading

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, format, *args):  # noqa: A002 - the base class's signature
            pass

    probes = []
    for page in pages:
        probe = page.with_name(".page-check.html")
        probe.write_text(page.read_text().replace("<head>", "<head>" + _PAGE_CHECKER, 1))
        probes.append(probe)
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    out: dict[str, dict] = {}
    try:
        for page, probe in zip(pages, probes, strict=True):
            rel = page.relative_to(site).as_posix()
            with tempfile.TemporaryDirectory() as profile:
                proc = subprocess.run(
                    [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                     "--virtual-time-budget=5000", "--dump-dom",
                     base + probe.relative_to(site).as_posix()],
                    capture_output=True, text=True, timeout=120, check=False)
            m = re.search(r"TKPAGE(.*?)TKEND", proc.stdout, re.S)
            out[rel] = json.loads(html.unescape(m.group(1))) if m else {"missing": True}
    finally:
        server.shutdown()
        server.server_close()
        for probe in probes:
            with contextlib.suppress(FileNotFoundError):
                probe.unlink()
    return out


@needs_mkdocs
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed "
                    "(.ci/install-chromium.sh): the browser check of the site was skipped")
def test_every_page_in_chromium_loads_its_images_and_renders_its_math(site):
    pages = sorted(p for p in site.rglob("index.html") if not p.name.startswith("."))
    assert len(pages) > 40
    results = _check_pages(site, pages)
    problems = {}
    for rel, res in results.items():
        if res.get("missing"):
            problems[rel] = "no check result"
            continue
        broken = [i["src"] for i in res["images"] if i["w"] <= 0]
        bad = ([f"images that did not load: {broken}"] if broken else []) + res["errors"]
        if res["rendered"] < res["math"]:
            bad.append(f"{res['math'] - res['rendered']} of {res['math']} equations unrendered")
        if res["raw"]:
            bad.append(f"raw TeX left: {res['raw']}")
        if bad:
            problems[rel] = bad
    assert not problems, problems
    # the equations of the explanation pages are rendered by KaTeX
    assert results["explanation/model/index.html"]["rendered"] >= 3


@needs_mkdocs
def test_every_howto_and_explanation_page_shows_a_generated_figure(site):
    sections = [p for d in ("howto", "explanation") for p in (site / d).glob("*/index.html")]
    assert len(sections) >= 14
    for page in sections:
        srcs = re.findall(r'<img[^>]+src="([^"]+)"', page.read_text())
        generated = [s for s in srcs if "img/figures/" in s or "img/generated/" in s
                     or "tutorials/" in s]
        assert generated, f"{page.parent.relative_to(site)} shows no generated figure"
        for src in generated:
            assert (page.parent / src).resolve().stat().st_size > 2_000, (page, src)


@needs_mkdocs
def test_site_ships_katex_and_no_cdn(site):
    assert (site / "assets" / "katex" / "katex.min.js").is_file()
    assert list((site / "assets" / "katex" / "fonts").glob("*.woff2"))
    index = (site / "index.html").read_text()
    assert "assets/katex/katex.min.js" in index
    assert not re.search(r'(src|href)="https?://[^"]*(katex|mathjax|jsdelivr|cdnjs)', index)


@needs_mkdocs
def test_benchmark_page_is_generated_with_machine_and_date(site):
    text = _text(site / "reference" / "benchmarks" / "index.html")
    assert "Machine:" in text and "Measured on" in text
