"""``report.html``: the report people browse, beside ``report.md``, from the same text.

The HTML is rendered from ``report.md`` itself (Python-Markdown with its tables
extension), so it carries exactly the same verdict, tables and figures whatever the
Markdown says; then it is made self-contained: every figure is inlined as a
``data:image/png;base64`` URI, the style sheet is inline, and nothing is fetched from
anywhere. A last section links each run to its files in the sweep folder (relative
links from ``report/``: ``../<run_id>/record.json``, ``telemetry.mcap``, ``eval.json``,
``status.json``), which open wherever the sweep folder is copied with its report.
"""

from __future__ import annotations

import base64
import html
import re

from ablate.report.model import Report

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2rem auto;
       max-width: 78rem; padding: 0 1rem; color: #1a1a1a; line-height: 1.45; }
h1 { border-bottom: 2px solid #ccc; padding-bottom: .3rem; }
h2 { margin-top: 2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 1rem 0; font-size: .9rem; display: block;
        overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: .25rem .5rem; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
tr:nth-child(even) td { background: #fafafa; }
code { background: #f4f4f4; padding: 0 .2rem; border-radius: 3px; font-size: .9em; }
img { max-width: 100%; height: auto; border: 1px solid #eee; margin: .5rem 0; }
section#verdict { background: #f7fbff; border-left: 4px solid #3b7dd8; padding: .2rem 1rem; }
"""

_IMG_SRC = re.compile(r'(<img\b[^>]*?\bsrc=")([^"]+)(")')


def _inline_images(body: str, figures: dict[str, bytes]) -> str:
    """Replace ``src="name.png"`` of a figure this report drew by its data URI."""

    def swap(m: re.Match[str]) -> str:
        data = figures.get(html.unescape(m.group(2)))
        if data is None:
            return m.group(0)
        uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        return m.group(1) + uri + m.group(3)

    return _IMG_SRC.sub(swap, body)


def _mark_verdict(body: str) -> str:
    """Wrap the Verdict section (its h2 up to the next h2) in ``<section id="verdict">``."""
    start = body.find("<h2>Verdict</h2>")
    if start < 0:
        return body
    end = body.find("<h2>", start + 1)
    end = len(body) if end < 0 else end
    return body[:start] + '<section id="verdict">' + body[start:end] + "</section>\n" + body[end:]


def _runs_section(report: Report) -> str:
    files = ("record.json", "status.json", "telemetry.mcap", "eval.json")
    rows = []
    for run in report.runs:
        run_id = html.escape(str(run.run_id))
        links = " · ".join(f'<a href="../{run_id}/{name}">{name}</a>' for name in files)
        rows.append(
            f"<tr><td><code>{run_id}</code></td><td>{html.escape(str(run.arm))}</td>"
            f"<td>{html.escape(str(run.seed))}</td><td>{links}</td></tr>"
        )
    if not rows:
        return ""
    return (
        '<h2 id="runs">Runs and their files</h2>\n'
        "<p>Each run's record (the frozen, hashed config), status, training telemetry "
        "(MCAP, opens in Foxglove) and evaluation, relative to this report.</p>\n"
        '<table class="runs"><thead><tr><th>run</th><th>arm</th><th>seed</th><th>files</th>'
        "</tr></thead>\n<tbody>\n" + "\n".join(rows) + "\n</tbody></table>\n"
    )


def render_html(report: Report, markdown_text: str, figures: dict[str, bytes]) -> str:
    """The whole ``report.html``: ``markdown_text`` rendered, figures inlined, runs linked."""
    import markdown

    body = markdown.markdown(markdown_text, extensions=["tables"], output_format="html")
    body = _mark_verdict(_inline_images(body, figures))
    title = html.escape(f"Ablation report: {report.sweep}")
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        f"{body}\n{_runs_section(report)}</body>\n</html>\n"
    )
