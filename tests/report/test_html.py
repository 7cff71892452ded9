"""report.html: self-contained, the same verdict, tables and figures, opened in a real browser."""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from ablate.report.build import make_report

# Injected into a copy of the report, not the report itself: reports carry no script.
PROBE = """<script>
window.addEventListener("load", () => {
  const out = document.createElement("pre");
  out.id = "ablate-probe";
  out.textContent = JSON.stringify({
    images: [...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight]),
    tables: document.querySelectorAll("table").length,
    rows: [...document.querySelectorAll("table")].map(t => t.rows.length),
    verdict: (document.getElementById("verdict") || {}).innerText || null,
    links: [...document.querySelectorAll("table.runs a")].map(a => a.getAttribute("href")),
    items: [...document.querySelectorAll("li")].map(li => li.innerText),
  });
  document.body.appendChild(out);
});
</script>"""


def _browser() -> str | None:
    for name in (os.environ.get("ABLATE_CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _list_lines(markdown: str) -> list[str]:
    """The lines of report.md that are list items."""
    return [line for line in markdown.splitlines() if line.startswith("- ")]


@pytest.fixture
def report(make_sweep) -> tuple[dict, Path]:
    records = make_sweep({"unified": [0.50, 0.55, 0.60], "per_branch": [0.70, 0.72, 0.80]})
    r = make_report(records, "critic_only", baseline="unified")
    return r, Path(r["out_dir"])


@pytest.mark.slow
def test_report_html_is_self_contained_with_the_markdowns_tables_and_figures(report) -> None:
    r, out = report
    text = (out / "report.html").read_text()
    markdown = (out / "report.md").read_text()
    assert text.startswith("<!DOCTYPE html>")
    # self-contained: every image a data URI, nothing fetched from anywhere
    sources = re.findall(r'<img\b[^>]*\bsrc="([^"]+)"', text)
    assert len(sources) == len(r["figures"]) >= 2
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r'(src|href)="(https?:)?//', text)
    # the same tables: one per Markdown table, plus the runs table
    md_tables = sum(line.startswith("|---") for line in markdown.splitlines())
    assert text.count("<table") == md_tables + 1
    for verdict in r["verdicts"]:
        assert html.escape(verdict, quote=False) in text
    for run in r["runs"]:
        assert f'href="../{run["run_id"]}/record.json"' in text
        assert f'href="../{run["run_id"]}/telemetry.mcap"' in text
    # every Markdown list is a list: each implied difference its own item, not a run-on line
    assert r["implied"]
    items = re.findall(r"<li>(.*?)</li>", text, re.S)
    for d in r["implied"]:
        assert sum(html.escape(d["what"], quote=False) in item for item in items) >= 1, d
    # and every other list (verdicts, caveats, design, conditions, numerics): one item per line
    assert len(items) == len(_list_lines(markdown)) >= 10


@pytest.mark.slow
def test_report_html_renders_in_headless_chromium(report, tmp_path: Path) -> None:
    browser = _browser()
    if browser is None:
        pytest.skip(
            "no chromium on PATH (Debian: apt-get install -y chromium; bootstrap does it as root)"
        )
    r, out = report
    probe = out / "probe.html"  # beside the report, so its relative links resolve the same
    probe.write_text((out / "report.html").read_text().replace("</body>", PROBE + "</body>"))
    done = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000"]
        + [f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", probe.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
    )
    found = re.search(r'<pre id="ablate-probe">(.*?)</pre>', done.stdout, re.S)
    assert found, f"the page did not load or run its probe: {done.stderr[-2000:]}"
    seen = json.loads(html.unescape(found.group(1)))
    # the figures decoded: every image complete with a real size
    assert len(seen["images"]) == len(r["figures"])
    assert all(complete and w > 0 and h > 0 for complete, w, h in seen["images"]), seen["images"]
    # the tables rendered as tables, with rows
    assert seen["tables"] == (out / "report.html").read_text().count("<table")
    assert all(rows >= 2 for rows in seen["rows"]), seen["rows"]
    # the verdict section, as the browser lays it out
    assert seen["verdict"] and "Verdict" in seen["verdict"]
    for verdict in r["verdicts"]:
        assert " ".join(verdict.split()[:6]) in " ".join(seen["verdict"].split())
    # the implied differences laid out as list items, one each
    for d in r["implied"]:
        assert any(d["what"] in item for item in seen["items"]), (d, seen["items"])
    # every Markdown list line of the report is one item on the page, none run into a paragraph
    assert len(seen["items"]) == len(_list_lines((out / "report.md").read_text()))
    # every run links to files that exist
    assert len(seen["links"]) == 4 * len(r["runs"])
    for href in seen["links"]:
        assert (out / href).resolve().is_file(), href
