"""The report template (Jinja2, package data) and its escaping."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from twistkit.reproduce import report
from twistkit.reproduce.claims import Claim
from twistkit.reproduce.experiments import MODES, experiments

ROOT = Path(__file__).resolve().parents[1]
EVIL = "<script>alert('x')</script> & \"q\""


def _info(agree: int, evaluated: int, total: int) -> dict:
    return {
        "claims": {"agree": agree, "evaluated": evaluated, "total": total,
                   "groups": {"simulation": {"agree": agree, "evaluated": evaluated},
                              "theory": {"agree": 0, "evaluated": 0}}},
        "timings": {"total_s": 1.25, "claims_s": 0.5},
        "workers": 2, "runs": {"total": 3, "computed": 1, "reused": 2, "run_cpu_s": 0.75},
        "figures": {"drawn": 0, "reused": 0}, "missing": [EVIL],
        "provenance": {"twistkit_version": EVIL}, "scheduler": "embedded", "cpu_count": 2,
    }


def _render(tmp_path: Path) -> str:
    claims = [
        Claim(id="c-ok", statement=EVIL, source="s", paper="1e-7", ours="2e-7", rule="r",
              agrees=True).to_dict(),
        Claim(id="c-bad", statement="t", source="s", paper="p", ours="o", rule="r",
              agrees=False, note=EVIL).to_dict(),
        Claim(id="c-na", statement="u", source="s", paper="p", ours="o", rule="r",
              agrees=None).to_dict(),
    ]
    rows = [{"quantity": EVIL, "kappa": 0.4, "q": 1, "published": 0.13722, "ours": 0.1372186,
             "abs_diff": 1.4e-6, "flagged": False, "note": None, "published_text": "0.13722"},
            {"quantity": "rho2", "kappa": 0.5, "q": 2, "published": -0.25, "ours": 0.25,
             "abs_diff": 0.5, "flagged": True, "note": "n", "published_text": None}]
    exps = experiments("smoke", with_b1_grids=False)
    entries = {exps[1].id: {"png": tmp_path / "figures" / "a.png", "nc": None, "missing": EVIL}}
    return report.render_report(tmp_path, mode=MODES["smoke"], entries=entries, exps=exps,
                                claims=claims, table_rows=rows, info=_info(1, 2, 3),
                                history=[{"created": "now", "mode": "smoke", "total_s": 1.0,
                                          "computed": 1, "reused": 2}])


def test_template_is_package_data():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = cfg["tool"]["setuptools"]["package-data"]["twistkit.reproduce"]
    tdir = Path(report.__file__).parent / "templates"
    assert any(list(tdir.glob(p.removeprefix("templates/"))) for p in patterns)
    assert (tdir / report.TEMPLATE).is_file()


def test_report_escapes_every_value_and_keeps_the_layout(tmp_path):
    page = _render(tmp_path)
    assert "<script>" not in page and "&lt;script&gt;" in page
    # statement, note (claims table and list of disagreements), Table 1, missing (run and
    # figure), provenance: every place the value was put
    assert page.count("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &#34;q&#34;") == 7
    # headline counts, verdict classes and the "not evaluated" count
    assert "<b>1 of 2 agree (50.0%)</b>, 1 not evaluated." in page
    verdicts = re.findall(r'<tr class="(\w+)" id="claim-([\w-]+)">', page)
    assert verdicts == [("ok", "c-ok"), ("bad", "c-bad"), ("na", "c-na")]
    assert '<a href="#claim-c-bad">c-bad</a>' in page  # the list of disagreeing claims
    # numbers: 6 significant digits, the printed published text wins, flagged rows are red
    assert '<td class="num">0.137219</td>' in page and '<td class="num">0.13722</td>' in page
    assert '<tr class="bad"><td>rho2</td>' in page and "differs" in page
    assert '<td class="num">1.25</td>' in page  # timings with two decimals
    assert f'src="{Path("figures/a.png").as_posix()}"' in page
    assert "http://" not in page and "https://" not in page


def test_markdown_tables_lists_and_escaped_raw_html():
    h = report.markdown_to_html("# T\n\n1. one\n2. *two* <i>\n\n```\na < b\n```\n")
    assert h.startswith("<h3>T</h3>")
    assert "<ol>" in h and "<em>two</em> &lt;i&gt;" in h
    assert "<pre><code>a &lt; b\n</code></pre>" in h
