"""The HTML report of a reproduction (``DIR/index.html``).

Self-contained: inline CSS, no scripts, no external URLs; images and data are relative links
to files inside ``DIR``.  The page is the Jinja2 template ``templates/report.html.j2``
(package data, autoescaped); :func:`markdown_to_html` renders ``docs/errata.md`` with
markdown-it-py (CommonMark plus tables, raw HTML escaped).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Any

from twistkit.io import write_text_atomic
from twistkit.registry import default_method

__all__ = ["write_report", "markdown_to_html", "find_errata"]

#: The template of ``index.html`` (in ``twistkit/reproduce/templates``).
TEMPLATE = "report.html.j2"


def find_errata() -> Path | None:
    """``docs/errata.md`` of the checkout twistkit was imported from (if present)."""
    import twistkit

    here = Path(twistkit.__file__).resolve()
    for parent in here.parents[:4]:
        cand = parent / "docs" / "errata.md"
        if cand.is_file():
            return cand
    return None


@functools.cache
def _markdown():
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False}).enable("table")

    def heading(self, tokens, idx, options, env):
        # The errata's own headings sit below the report's h2 "Errata": "#" -> h3, "##" -> h4.
        tok = tokens[idx]
        tok.tag = f"h{min(int(tok.tag[1:]) + 2, 6)}"
        return self.renderToken(tokens, idx, options, env)

    md.add_render_rule("heading_open", heading)
    md.add_render_rule("heading_close", heading)
    return md


def markdown_to_html(md: str) -> str:
    """Render Markdown (CommonMark with tables) to HTML; raw HTML in ``md`` is escaped.

    Headings are shifted down two levels (``#`` becomes ``<h3>``) to nest below the report's
    own sections.

    Examples
    --------
    >>> markdown_to_html("## E1. `x<y`")
    '<h4>E1. <code>x&lt;y</code></h4>\\n'
    """
    return _markdown().render(md)


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _rel(path: Path, root: Path) -> str:
    return Path(os.path.relpath(path, root)).as_posix()


@functools.cache
def _environment():
    from jinja2 import Environment, PackageLoader, StrictUndefined

    env = Environment(loader=PackageLoader("twistkit.reproduce", "templates"),
                      autoescape=True, undefined=StrictUndefined, keep_trailing_newline=True)
    env.filters["num"] = _fmt
    env.filters["percent"] = lambda a, b: f"{100.0 * a / b:.1f}" if b else "0.0"
    return env


def render_report(out: Path, *, mode, entries: dict, exps: list, claims: list[dict],
                  table_rows: list[dict] | None, info: dict, history: list[dict]) -> str:
    """The text of ``out/index.html`` (see :func:`write_report`)."""
    from markupsafe import Markup

    out = Path(out)
    figures = []
    for e in exps:
        if e.kind == "table":
            continue
        ent = entries.get(e.id, {})
        figures.append({
            "slug": e.slug, "id": e.id, "section": e.section, "caption": e.caption,
            "note": e.note, "missing": ent.get("missing"),
            "png": _rel(ent["png"], out) if ent.get("png") else None,
            "nc": _rel(ent["nc"], out) if ent.get("nc") else None,
        })
    errata = find_errata()
    return _environment().get_template(TEMPLATE).render(
        mode=mode, method=default_method(), info=info, claims=claims, table_rows=table_rows,
        simulation_claims=[x for x in claims if x.get("group", "simulation") == "simulation"],
        theory_claims=[x for x in claims if x.get("group") == "theory"],
        figures=figures, history=history,
        errata_name=errata.name if errata is not None else None,
        # the only value not escaped: HTML rendered by markdown-it with raw HTML disabled
        errata_html=Markup(markdown_to_html(errata.read_text())) if errata is not None
        else None,
    )


def write_report(out: Path, *, mode, entries: dict, exps: list, claims: list[dict],
                 table_rows: list[dict] | None, info: dict, history: list[dict]) -> Path:
    """Write ``out/index.html`` and return its path.

    Parameters
    ----------
    out : path
        The reproduction folder (image and data links are relative to it).
    mode : Mode
        The reproduction's mode (name, resolution, reductions).
    entries : dict
        ``{experiment id: {"png", "nc", "missing"}}`` of the figures.
    exps : list of Experiment
        The experiments, in report order.
    claims : list of dict
        The evaluated claims (``Claim.to_dict()``).
    table_rows : list of dict or None
        Table 1 rows, ``None`` without :mod:`twistkit.theory`.
    info : dict
        Counts, timings and provenance (the contents of ``timings.json``).
    history : list of dict
        Earlier reproductions into ``out``.

    Returns
    -------
    Path
        ``out/index.html``.

    Examples
    --------
    >>> from twistkit.reproduce import reproduce
    >>> reproduce("out", mode="smoke")["index"]  # doctest: +SKIP
    PosixPath('out/index.html')
    """
    path = Path(out) / "index.html"
    write_text_atomic(path, render_report(out, mode=mode, entries=entries, exps=exps,
                                          claims=claims, table_rows=table_rows, info=info,
                                          history=history))
    return path
