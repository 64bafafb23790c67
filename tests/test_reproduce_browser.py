"""The reproduction report opened in headless Chromium: images load, console is clean."""

from __future__ import annotations

from pathlib import Path

import pytest

from _reproduce_smoke import smoke_report  # noqa: F401  (fixture)
from twistkit.reproduce.browser import check_report, find_chromium

CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed and could not be installed (.ci/install-chromium.sh): "
    "the browser check of the report was skipped",
)


@needs_chromium
def test_report_loads_in_chromium_without_errors(smoke_report):  # noqa: F811
    out, _ = smoke_report
    res = check_report(out / "index.html", chromium=CHROMIUM)
    assert res["images"], "the report shows no images"
    broken = [i["src"] for i in res["images"] if i["naturalWidth"] <= 0]
    assert not broken, f"images that did not load: {broken}"
    assert not res["errors"], f"console errors: {res['errors']}"
    assert res["ok"]
    shot = Path(res["screenshot"])
    assert shot.parent == out and shot.stat().st_size > 10_000


@needs_chromium
def test_checker_catches_a_broken_image_and_a_console_error(tmp_path):
    page = tmp_path / "index.html"
    page.write_text("<!DOCTYPE html><html><head></head><body><img src='nope.png'>"
                    "<script>console.error('boom')</script></body></html>")
    res = check_report(page, chromium=CHROMIUM, screenshot=False)
    assert not res["ok"]
    assert [i["naturalWidth"] for i in res["images"]] == [0]
    kinds = {e["kind"] for e in res["errors"]}
    assert {"console.error", "resource"} <= kinds
