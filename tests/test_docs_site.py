"""The documentation site: ``mkdocs build --strict`` into a temporary folder, then checks.

The build executes the tutorials (``docs/tutorials/*.py``, cached in ``.cache/docs-notebooks``
by ``tools/docs_hooks.py``); the checks are the acceptance criteria of the site: an API page
per public name, a CLI page with every subcommand's flags, and every page opened in one
headless Chromium (a harness page loading them in iframes) with its images loaded, its
equations rendered by KaTeX, no code line wider than the page and no console errors.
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
from twistkit.reproduce.browser import CHROMIUM_FLAGS, find_chromium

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


# ----------------------------------------------------------------------------- every page
#: Width of the browser window the pages are checked at: a desktop window at which the site
#: shows both side bars, so its text column is at its narrowest.
VIEWPORT = (1280, 900)
#: Pages loaded at the same time by the harness.
PARALLEL = 6
#: Longest wait for one page, in milliseconds of the browser's (virtual) time.
PAGE_TIMEOUT_MS = 30_000

# Injected into each page before it loads: collects console errors, failed loads, the images,
# the state of the equations after KaTeX ran and the code blocks wider than their box, and
# writes them into the DOM.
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
var wide=Array.prototype.filter.call(body.querySelectorAll('pre > code'),function(c){
return c.scrollWidth>c.clientWidth+1;}).map(function(c){
var l=c.textContent.split('\n').reduce(function(a,b){return b.length>a.length?b:a;},'');
return l.slice(0,100);});
var clone=body.cloneNode(true);
clone.querySelectorAll('pre,code,script,.katex').forEach(function(n){n.remove();});
var raw=(clone.textContent.match(/\\\(|\\\[|\$[^$\s][^$]*\$/g)||[]).slice(0,5);
var p=document.createElement('pre');p.id='tk-page';
p.textContent=JSON.stringify({images:imgs,errors:log,math:math.length,
rendered:rendered.length,raw:raw,wide:wide});
document.body.appendChild(p);},300);});
})();</script>"""

# The one page Chromium opens: it loads the probes in iframes, PARALLEL at a time, reads what
# each probe's checker wrote, and writes every result into its own DOM (read by --dump-dom).
_HARNESS = r"""<!doctype html><html><head><meta charset="utf-8"></head><body>
<pre id="tk-all"></pre><script>
var pages=%(pages)s, results={}, next=0, running=0;
function report(){document.getElementById('tk-all').textContent=
'TKALL'+JSON.stringify(results)+'TKEND';}
function launch(page){
  running++;
  var f=document.createElement('iframe'), done=false, waited=0;
  f.style.width='%(width)dpx'; f.style.height='%(height)dpx';
  function finish(res){if(done)return; done=true; results[page]=res; f.remove(); running--;
    fill();}
  var poll=setInterval(function(){
    waited+=50;
    var el=null;
    try{el=f.contentDocument&&f.contentDocument.getElementById('tk-page');}
    catch(e){clearInterval(poll); finish({missing:'not readable: '+e}); return;}
    if(el){clearInterval(poll); finish(JSON.parse(el.textContent));}
    else if(waited>%(timeout)d){clearInterval(poll); finish({missing:'no result'});}
  },50);
  f.src=page; document.body.appendChild(f);
}
function fill(){
  while(running<%(parallel)d && next<pages.length){launch(pages[next++]);}
  if(running===0 && next>=pages.length){report();}
}
fill();
</script></body></html>"""


def _check_pages(site: Path, pages: list[Path]) -> dict[str, dict]:
    """Open every page in one headless Chromium, over HTTP; what :data:`_PAGE_CHECKER` found.

    One browser process loads a harness page that opens the pages in iframes,
    :data:`PARALLEL` at a time, each page a copy with the checker injected into its head.
    """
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
    rels = {probe.relative_to(site).as_posix(): page.relative_to(site).as_posix()
            for page, probe in zip(pages, probes, strict=True)}
    harness = site / ".page-check-harness.html"
    harness.write_text(_HARNESS % {
        "pages": json.dumps(["/" + r for r in rels]), "width": VIEWPORT[0],
        "height": VIEWPORT[1], "timeout": PAGE_TIMEOUT_MS, "parallel": PARALLEL})
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Quiet, directory=str(site)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    budget_ms = PAGE_TIMEOUT_MS * (len(pages) // PARALLEL + 2)
    try:
        with tempfile.TemporaryDirectory() as profile:
            proc = subprocess.run(
                [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                 f"--window-size={VIEWPORT[0] + 40},{VIEWPORT[1]}",
                 f"--virtual-time-budget={budget_ms}", "--dump-dom",
                 base + harness.name],
                capture_output=True, text=True, timeout=900, check=False)
    finally:
        server.shutdown()
        server.server_close()
        for path in [*probes, harness]:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
    m = re.search(r"TKALL(.*?)TKEND", proc.stdout, re.S)
    assert m, f"the harness reported nothing:\n{proc.stderr[-2000:]}"
    found = json.loads(html.unescape(m.group(1)))
    return {page: found.get("/" + probe, {"missing": "not loaded"})
            for probe, page in rels.items()}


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
            problems[rel] = f"no check result ({res['missing']})"
            continue
        broken = [i["src"] for i in res["images"] if i["w"] <= 0]
        bad = ([f"images that did not load: {broken}"] if broken else []) + res["errors"]
        if res["rendered"] < res["math"]:
            bad.append(f"{res['math'] - res['rendered']} of {res['math']} equations unrendered")
        if res["raw"]:
            bad.append(f"raw TeX left: {res['raw']}")
        if res["wide"]:
            bad.append(f"code lines wider than the page at {VIEWPORT[0]} px: {res['wide']}")
        if bad:
            problems[rel] = bad
    assert not problems, problems
    # the equations of the explanation pages and of the theory's API pages are rendered
    assert results["explanation/model/index.html"]["rendered"] >= 3
    assert results["reference/api/critical_b1/index.html"]["rendered"] >= 2
    # every tutorial shows its figures, loaded
    for stem in TUTORIALS:
        assert results[f"tutorials/{stem}/index.html"]["images"], stem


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
