"""MkDocs hooks of the twistkit site (``hooks:`` in ``mkdocs.yml``).

At every build they generate, so that nothing of it is written by hand:

* ``reference/cli.md``: every subcommand with its usage and a table of its flags, from the
  argparse parsers (:func:`twistkit.cli.build_parser`);
* ``reference/api/<name>.md``: one page per public name in ``twistkit.__all__``, rendered by
  mkdocstrings from the docstrings, and the "API reference" section of the navigation;
* ``img/generated/layers.svg``: the layers of the import-linter contract and the imports
  between twistkit's top-level packages, read from ``pyproject.toml`` and the code by
  ``tools/layer_diagram.py`` (shown on ``architecture.md``);
* the navigation of the tutorials, how-to guides and explanation: a page of
  ``docs/tutorials/*.py``, ``docs/howto/*.md`` or ``docs/explanation/*.md`` that the ``nav`` of
  ``mkdocs.yml`` does not list is appended to its section (:data:`NAV_SECTIONS`);
* ``tutorials/<name>.md``: each Jupytext notebook ``docs/tutorials/<name>.py`` (py:percent)
  executed by a Jupyter kernel running this interpreter (nbclient), converted to Markdown by
  nbconvert, with its figures as PNG files beside it; the executed ``.ipynb`` is published too.

Executed notebooks are cached in ``.cache/docs-notebooks/`` (``TWISTKIT_DOCS_CACHE`` overrides),
keyed by a hash of the notebook, of every file under ``src/twistkit`` and of this file, so a
rebuild re-executes a notebook only when it or the code it runs has changed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

# layer_diagram is tools/layer_diagram.py: MkDocs puts tools/ on sys.path while it loads
# this hook
import layer_diagram
import schema_docs
from mkdocs.structure.files import File, Files

log = logging.getLogger("mkdocs.hooks.twistkit")

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "twistkit"
API_DIR = "reference/api"
CLI_PAGE = "reference/cli.md"
TUTORIALS = "tutorials"
LAYERS_FIGURE = "img/generated/layers.svg"
FIGURES_DIR = "img/figures"
FIGURES_SCRIPT = ROOT / "tools" / "docs_figures.py"
BENCHMARK_JSON = "data/benchmark.json"
BENCHMARK_PAGE = "reference/benchmarks.md"
KATEX_DIST = ROOT / ".cache" / "katex" / "node_modules" / "katex" / "dist"
KATEX_FILES = ("katex.min.js", "katex.min.css", "contrib/auto-render.min.js")
NOTEBOOK_TIMEOUT_S = 600

# Sections of the API reference: defining-module prefixes -> title, in navigation order.
API_SECTIONS = [
    (("twistkit.params", "twistkit.errors", "twistkit.expressions"), "Parameters and errors"),
    (("twistkit.graphs",), "Graphs and graphons"),
    (("twistkit.models",), "Models"),
    (("twistkit.solve",), "Solvers and solutions"),
    (("twistkit.estimators",), "Estimators"),
    (("twistkit.io",), "Input and output"),
    (("twistkit.theory",), "Theory"),
    (("twistkit.continuation",), "Continuation"),
    (("twistkit.experiments.basin",), "Basins of attraction"),
    (("twistkit.experiments",), "Experiments"),
    (("twistkit.design",), "Controller design"),
    (("twistkit.viz",), "Figures"),
]


def _in_section(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def _section_of(module: str) -> str | None:
    """The title of the first section of :data:`API_SECTIONS` that holds ``module``."""
    return next((title for prefixes, title in API_SECTIONS if _in_section(module, prefixes)),
                None)


# ----------------------------------------------------------------------------- API reference
def _exports() -> dict[str, str]:
    sys.path.insert(0, str(ROOT / "src"))
    import twistkit

    return dict(twistkit._EXPORTS)


def _api_pages() -> dict[str, str]:
    """``{src_uri: markdown}`` of the API pages (the index and one per public name)."""
    exports = _exports()
    pages: dict[str, str] = {}
    index = [
        "# API reference",
        "",
        "Every public name of `twistkit` (`twistkit.__all__`), generated from its docstring. "
        "All are importable from the top level (`import twistkit as tk; tk.simulate(...)`); "
        "each page names the module that defines it. Equations are written as in the "
        "[explanation pages](../../explanation/model.md).",
    ]
    for _prefixes, title in API_SECTIONS:
        names = [n for n, m in exports.items() if _section_of(m) == title]
        if not names:
            continue
        index += ["", f"## {title}", ""]
        for name in names:
            index.append(f"- [`{name}`]({name}.md) (`{exports[name]}`)")
            pages[f"{API_DIR}/{name}.md"] = (
                f"::: {exports[name]}.{name}\n"
                "    options:\n"
                "      show_root_heading: true\n"
                "      show_root_full_path: false\n"
                "      heading_level: 1\n\n"
                f"Importable as `twistkit.{name}`; defined in `{exports[name]}`.\n"
            )
    pages[f"{API_DIR}/index.md"] = "\n".join(index) + "\n"
    return pages


def _api_nav() -> list[Any]:
    exports = _exports()
    nav: list[Any] = [{"Overview": f"{API_DIR}/index.md"}]
    for _prefixes, title in API_SECTIONS:
        names = [n for n, m in exports.items() if _section_of(m) == title]
        if names:
            nav.append({title: [{n: f"{API_DIR}/{n}.md"} for n in names]})
    return nav


# ----------------------------------------------------------------------------- CLI reference
_MD_SPECIAL = re.compile(r"([\\`*_\[\]|<>&#])")


def _md(text: str) -> str:
    """Text as Markdown that renders literally (table-cell safe)."""
    text = " ".join(str(text).split())
    return _MD_SPECIAL.sub(lambda m: {"<": "&lt;", ">": "&gt;", "&": "&amp;"}.get(
        m.group(1), "\\" + m.group(1)), text)


def _help(action: argparse.Action, prog: str) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    params = {k: v for k, v in vars(action).items() if v is not argparse.SUPPRESS}
    params["prog"] = prog
    if params.get("choices") is not None:
        params["choices"] = ", ".join(map(str, params["choices"]))
    try:
        return action.help % params
    except (KeyError, TypeError, ValueError):
        return action.help


def _flag_cell(action: argparse.Action) -> str:
    names = action.option_strings or [action.metavar or action.dest]
    cell = ", ".join(f"`{n}`" for n in names)
    if action.option_strings and action.nargs != 0:
        metavar = action.metavar or action.dest.upper()
        if isinstance(metavar, tuple):
            metavar = " ".join(metavar)
        cell += f" `{metavar}`"
    return cell


def _default_cell(action: argparse.Action) -> str:
    d = action.default
    if d is None or d is argparse.SUPPRESS or action.nargs == 0 or not action.option_strings:
        return ""
    return f"`{d}`" if "`" not in str(d) else _md(d)


def _cli_page() -> str:
    sys.path.insert(0, str(ROOT / "src"))
    from twistkit.cli import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "80"
    try:
        parser = build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        summaries = {a.dest: a.help for a in sub._choices_actions}
        out = [
            "# Command-line reference",
            "",
            "Generated at build time from the argparse parsers of `twistkit` "
            "(`twistkit.cli.build_parser()`); `twistkit COMMAND --help` prints the same. "
            "Every number accepts an expression such as `pi/3` or `2/5`; a bad value gets one "
            "line naming the flag, exit status 2 and no output file.",
            "",
            "```text",
            parser.format_usage().strip(),
            "```",
            "",
            "| command | what it does |",
            "|---|---|",
        ]
        out += [f"| [`{n}`](#{n}) | {_md(summaries.get(n) or '')} |" for n in sub.choices]
        for name, p in sub.choices.items():
            out += ["", f"## `twistkit {name}` {{#{name}}}", ""]
            if p.description:
                out += [_md(p.description), ""]
            out += ["```text", p.format_usage().strip(), "```"]
            for group in p._action_groups:
                actions = [a for a in group._group_actions if a.help != argparse.SUPPRESS
                           and not isinstance(a, argparse._HelpAction)]
                if not actions:
                    continue
                out += ["", f"**{_md(group.title or 'options')}**", ""]
                if group.description:
                    out += [_md(group.description), ""]
                out += ["| flag | default | meaning |", "|---|---|---|"]
                for a in actions:
                    choices = ""
                    if a.choices is not None and not isinstance(a.choices, dict):
                        choices = " (one of " + ", ".join(f"`{c}`" for c in a.choices) + ")"
                    out.append(f"| {_flag_cell(a)} | {_default_cell(a)} | "
                               f"{_md(_help(a, p.prog))}{choices} |")
        return "\n".join(out) + "\n"
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


# ----------------------------------------------------------------------------- tutorials
def _code_hash() -> str:
    h = hashlib.sha256()
    for path in sorted(SRC.rglob("*.py")) + [Path(__file__)]:
        h.update(str(path.relative_to(ROOT)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_dir() -> Path:
    return Path(os.environ.get("TWISTKIT_DOCS_CACHE", ROOT / ".cache" / "docs-notebooks"))


def _kernel_env(tmp: Path) -> str:
    """A kernelspec running *this* interpreter, so the notebooks see the installed twistkit."""
    spec = tmp / "kernels" / "twistkit-docs"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        # log level ERROR: no warning that the loopback TCP transport is unencrypted
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}",
                 "--IPKernelApp.log_level=ERROR"],
        "display_name": "twistkit docs", "language": "python",
    }))
    return "twistkit-docs"


def _execute(src: Path, code_hash: str) -> Any:
    """The executed notebook of ``src`` (from the cache when neither it nor the code changed)."""
    import jupytext
    import nbformat
    from nbclient import NotebookClient

    key = hashlib.sha256(src.read_bytes() + code_hash.encode()).hexdigest()[:16]
    cache = _cache_dir() / f"{src.stem}-{key}.ipynb"
    if cache.exists():
        log.info("tutorial %s: executed notebook from the cache", src.name)
        return nbformat.read(cache, as_version=4)
    nb = jupytext.read(src)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="twistkit-docs-") as tmp:
        old = os.environ.get("JUPYTER_PATH")
        os.environ["JUPYTER_PATH"] = os.pathsep.join(filter(None, [tmp, old]))
        try:
            kernel = _kernel_env(Path(tmp))
            work = Path(tmp) / "work"
            work.mkdir()
            client = NotebookClient(nb, timeout=NOTEBOOK_TIMEOUT_S, kernel_name=kernel,
                                    resources={"metadata": {"path": str(work)}})
            client.execute()
        finally:
            if old is None:
                os.environ.pop("JUPYTER_PATH", None)
            else:
                os.environ["JUPYTER_PATH"] = old
    log.info("tutorial %s: executed in %.1f s", src.name, time.perf_counter() - start)
    cache.parent.mkdir(parents=True, exist_ok=True)
    for old_file in cache.parent.glob(f"{src.stem}-*.ipynb"):
        old_file.unlink()
    part = cache.with_suffix(".ipynb.part")
    nbformat.write(nb, part)
    part.replace(cache)
    return nb


def _tutorial(src: Path, code_hash: str) -> tuple[str, dict[str, bytes], str]:
    """(markdown, {relative image path: bytes}, executed .ipynb text) of one tutorial."""
    import nbformat
    from nbconvert import MarkdownExporter

    nb = _execute(src, code_hash)
    body, resources = MarkdownExporter().from_notebook_node(
        nb, resources={"unique_key": src.stem, "output_files_dir": f"{src.stem}_files"})
    outputs = {k: v for k, v in resources.get("outputs", {}).items()}
    header = (f"[Download this notebook]({src.name}) (Jupytext, py:percent; "
              f"`jupytext --to ipynb {src.name}` makes a notebook of it) or "
              f"[the executed notebook]({src.stem}.ipynb).\n\n")
    lines = body.splitlines()
    # the first Markdown heading is the page title: the download note goes right after it
    for i, line in enumerate(lines):
        if line.startswith("# "):
            body = "\n".join(lines[: i + 1]) + "\n\n" + header + "\n".join(lines[i + 1:])
            break
    else:
        body = header + body
    return body, outputs, nbformat.writes(nb)


# ----------------------------------------------------------------------------- KaTeX
def _katex_files() -> dict[str, bytes]:
    """``{site path: bytes}`` of KaTeX (script, style sheet, auto-render, fonts).

    KaTeX comes from the npm registry (``tools/install-katex.sh``, run here when its files are
    missing and npm is available), so the built site renders equations offline.
    """
    import shutil
    import subprocess

    if not (KATEX_DIST / KATEX_FILES[0]).is_file() and shutil.which("npm"):
        subprocess.run(["bash", str(ROOT / "tools" / "install-katex.sh")], check=False)
    if not (KATEX_DIST / KATEX_FILES[0]).is_file():
        from mkdocs.exceptions import PluginError

        raise PluginError("KaTeX is missing: run tools/install-katex.sh (needs npm) to install "
                          f"it into {KATEX_DIST.relative_to(ROOT)}")
    out = {f"assets/katex/{rel}": (KATEX_DIST / rel).read_bytes() for rel in KATEX_FILES}
    for font in sorted((KATEX_DIST / "fonts").glob("*.woff2")):
        out[f"assets/katex/fonts/{font.name}"] = font.read_bytes()
    return out


# ----------------------------------------------------------------------------- figures
def _figures(code_hash: str) -> dict[str, bytes]:
    """``{name.png: bytes}`` of ``tools/docs_figures.py`` (cached like the tutorials, keyed
    also by the scripts under ``docs/scripts`` and the data under ``docs/data`` it draws)."""
    import subprocess

    inputs = [FIGURES_SCRIPT, *sorted((ROOT / "docs" / "scripts").glob("*.py")),
              *sorted((ROOT / "docs" / "data").glob("*.json"))]
    key = hashlib.sha256(b"".join(p.read_bytes() for p in inputs)
                         + code_hash.encode()).hexdigest()[:16]
    cache = _cache_dir() / f"figures-{key}"
    if not (cache / "done").is_file():
        start = time.perf_counter()
        part = _cache_dir() / f"figures-{key}.part"
        part.mkdir(parents=True, exist_ok=True)
        env = {**os.environ, "MPLBACKEND": "Agg"}
        proc = subprocess.run([sys.executable, str(FIGURES_SCRIPT), str(part)], env=env,
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            from mkdocs.exceptions import PluginError

            raise PluginError(f"tools/docs_figures.py failed:\n{proc.stderr[-3000:]}")
        (part / "done").write_text(key)
        for old in _cache_dir().glob("figures-*"):
            if old != part and old.is_dir():
                for f in old.iterdir():
                    f.unlink()
                old.rmdir()
        part.rename(cache)
        log.info("figures: computed in %.1f s", time.perf_counter() - start)
    return {f.name: f.read_bytes() for f in sorted(cache.glob("*.png"))}


# ----------------------------------------------------------------------------- benchmarks
def _benchmark_page(docs: Path) -> tuple[str, dict[str, bytes]]:
    """The benchmark page: the tables and figure of ``docs/data/benchmark.json``
    (``twistkit benchmark --json`` output), with its machine line and date."""
    from twistkit.bench.report import plot_rhs, write_report

    src = docs / BENCHMARK_JSON
    res = json.loads(src.read_text())
    tables = write_report(res).replace("## Measured results", "## Tables", 1)
    date = res.get("date") or time.strftime("%Y-%m-%d", time.gmtime(src.stat().st_mtime))
    images: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "rhs.png"
        plot_rhs(res["rhs"], png, res.get("rhs_single_core"), res.get("goals"))
        images["img/generated/benchmark_rhs.png"] = png.read_bytes()
    text = ("# Benchmark results\n\n"
            f"Generated by the docs build from `{BENCHMARK_JSON}`, the output of "
            "`twistkit benchmark --json` (regenerate it with `twistkit benchmark --quick --json "
            f"> docs/{BENCHMARK_JSON}`). Measured on {date}. Figures depend on the machine "
            "and on its load; compare only figures from one run.\n\n"
            "![right-hand side cost against n, and the goals](../img/generated/"
            "benchmark_rhs.png)\n\n" + tables)
    return text, images


#: Markers in pages that the build replaces by tables generated from benchmark output:
#: ``{page: (marker, data file under docs/, renderer)}``.
GENERATED_SECTIONS = {
    "explanation/matrix-free-continuation.md": (
        "<!-- generated: continuation-scaling -->", "data/continuation-scaling.json",
        "twistkit.bench.continuation_scaling:scaling_report"),
}


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace a page's marker of :data:`GENERATED_SECTIONS` by the tables and paragraphs
    rendered from its benchmark output (a missing file is an error: ``mkdocs build
    --strict`` must not publish a page without its measurements)."""
    import importlib

    got = GENERATED_SECTIONS.get(page.file.src_uri)
    if got is None:
        return markdown
    marker, data, renderer = got
    if marker not in markdown:
        raise ValueError(f"{page.file.src_uri}: no {marker!r} to replace")
    module, name = renderer.split(":")
    render = getattr(importlib.import_module(module), name)
    src = Path(config["docs_dir"]) / data
    res = json.loads(src.read_text())
    date = res.get("date") or time.strftime("%Y-%m-%d", time.gmtime(src.stat().st_mtime))
    text = render(res) + f"\n(Measured on {date}; generated from `docs/{data}`.)\n"
    return markdown.replace(marker, text)


# ----------------------------------------------------------------------------- navigation
#: Navigation sections whose pages are found on disk: a page of the folder that the ``nav`` of
#: ``mkdocs.yml`` does not list is appended to its section, titled by its first heading, so a
#: page dropped into the folder is published without further edits (list it in ``nav`` to
#: choose its place and title). Tutorials are the Jupytext notebooks ``tutorials/*.py``.
NAV_SECTIONS = {"Tutorials": "tutorials", "How-to guides": "howto", "Explanation": "explanation"}


def _nav_pages(nav: Any) -> set[str]:
    if isinstance(nav, str):
        return {nav}
    if isinstance(nav, list):
        return set().union(*(_nav_pages(x) for x in nav)) if nav else set()
    if isinstance(nav, dict):
        return set().union(*(_nav_pages(x) for x in nav.values())) if nav else set()
    return set()


def _title(path: Path) -> str:
    """The first Markdown heading of a page (or of a Jupytext notebook's first cell)."""
    for line in path.read_text().splitlines():
        text = line[2:] if path.suffix == ".py" and line.startswith("# ") else line
        if text.startswith("# "):
            return text[2:].strip()
    return path.stem.replace("_", " ").replace("-", " ").capitalize()


def _unlisted(docs: Path, folder: str, listed: set[str]) -> list[dict[str, str]]:
    """``[{title: uri}]`` of the pages of ``folder`` missing from the navigation."""
    out = []
    for path in sorted((docs / folder).glob("*.md")) + sorted((docs / folder).glob("*.py")):
        uri = f"{folder}/{path.stem}.md"
        if path.stem != "index" and uri not in listed:
            log.info("page %s is not in the nav of mkdocs.yml: appended to its section", uri)
            out.append({_title(path): uri})
    return out


# ----------------------------------------------------------------------------- hooks
def on_config(config: Any) -> Any:
    docs = Path(config["docs_dir"])
    listed = _nav_pages(config["nav"] or [])
    for entry in config["nav"] or []:
        if isinstance(entry, dict) and "API reference" in entry:
            entry["API reference"] = _api_nav()
        if isinstance(entry, dict) and "Reference" in entry:
            for sub in entry["Reference"]:
                if isinstance(sub, dict) and "API" in sub:
                    sub["API"] = _api_nav()
        for title, folder in NAV_SECTIONS.items():
            if isinstance(entry, dict) and isinstance(entry.get(title), list):
                entry[title] += _unlisted(docs, folder, listed)
    return config


def on_files(files: Files, config: Any) -> Files:
    for uri, text in _api_pages().items():
        files.append(File.generated(config, uri, content=text))
    files.append(File.generated(config, CLI_PAGE, content=_cli_page()))
    files.append(File.generated(config, schema_docs.PAGE, content=schema_docs.page()))
    files.append(File.generated(config, LAYERS_FIGURE, content=layer_diagram.render(
        layer_diagram.architecture(ROOT / "pyproject.toml"))))
    docs = Path(config["docs_dir"])
    code_hash = _code_hash()
    files.append(File.generated(config, "reference/changelog.md",
                                content=(ROOT / "CHANGELOG.md").read_text()))
    for uri, data in _katex_files().items():
        files.append(File.generated(config, uri, content=data))
    for name, data in _figures(code_hash).items():
        files.append(File.generated(config, f"{FIGURES_DIR}/{name}", content=data))
    if (docs / BENCHMARK_JSON).is_file():
        text, images = _benchmark_page(docs)
        files.append(File.generated(config, BENCHMARK_PAGE, content=text))
        for uri, data in images.items():
            files.append(File.generated(config, uri, content=data))
    for src in sorted((docs / TUTORIALS).glob("*.py")):
        start = time.perf_counter()
        body, outputs, ipynb = _tutorial(src, code_hash)
        files.append(File.generated(config, f"{TUTORIALS}/{src.stem}.md", content=body))
        files.append(File.generated(config, f"{TUTORIALS}/{src.stem}.ipynb", content=ipynb))
        for rel, data in outputs.items():
            files.append(File.generated(config, f"{TUTORIALS}/{rel}", content=data))
        log.info("tutorial %s: %d figures, %.1f s", src.name, len(outputs),
                 time.perf_counter() - start)
    return files
