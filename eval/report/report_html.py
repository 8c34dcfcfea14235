"""report.html: the run's report.md as one self-contained static page.

The page is the markdown of :func:`eval.report.report_md.report_text` rendered with
markdown-it-py (CommonMark and its table rule), wrapped in inline CSS and a small inline
script that sorts a table by the column whose header is clicked (numbers by value, the
leading number of a "mean [low, high]" cell; text alphabetically; a second click reverses).
The plots and GIFs stay files beside it (``plots/``, ``gifs/``, relative links): no server,
no network, no CDN.  Written atomically (:mod:`eval.report.files`).
"""
from __future__ import annotations

import html
from pathlib import Path

from .files import write_text

__all__ = ["CSS", "SORT_JS", "render", "write_html"]

CSS = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto; max-width: 1400px;
       padding: 0 1.5em; color: #1d232a; background: #fff; }
h1 { font-size: 1.7em; border-bottom: 2px solid #d0d7de; padding-bottom: .3em; }
h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #d0d7de; padding-bottom: .2em; }
table { border-collapse: collapse; margin: .8em 0 1.4em; font-size: 13px; display: block; overflow-x: auto; }
th, td { border: 1px solid #d0d7de; padding: 3px 7px; text-align: left; vertical-align: top; white-space: nowrap; }
th { background: #f3f5f7; cursor: pointer; user-select: none; position: sticky; top: 0; }
th:hover { background: #e4e9ee; }
th.sorted-asc::after { content: " \\25B2"; font-size: .75em; }
th.sorted-desc::after { content: " \\25BC"; font-size: .75em; }
tr:nth-child(even) td { background: #fafbfc; }
img { max-width: 100%; height: auto; margin: .3em .3em .3em 0; vertical-align: top; }
code { background: #f3f5f7; padding: 0 .25em; border-radius: 3px; font-size: .92em; }
.verdict { background: #eef6ee; border-left: 4px solid #3a8a3a; padding: .6em 1em; }
"""

SORT_JS = """
(function () {
  function key(text) {
    var m = text.replace(/[*\\u00d7]/g, '').trim().match(/^-?\\d+(\\.\\d+)?(e[-+]?\\d+)?/i);
    return m ? parseFloat(m[0]) : null;
  }
  function sortBy(table, col, th) {
    var body = table.tBodies[0];
    if (!body) { return; }
    var rows = Array.prototype.slice.call(body.rows);
    var desc = th.classList.contains('sorted-asc');
    rows.sort(function (a, b) {
      var x = a.cells[col] ? a.cells[col].textContent : '', y = b.cells[col] ? b.cells[col].textContent : '';
      var kx = key(x), ky = key(y), r;
      if (kx !== null && ky !== null) { r = kx - ky; }
      else if (kx !== null) { r = -1; } else if (ky !== null) { r = 1; }
      else { r = x.localeCompare(y); }
      return desc ? -r : r;
    });
    rows.forEach(function (row) { body.appendChild(row); });
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (c) {
      c.classList.remove('sorted-asc', 'sorted-desc');
    });
    th.classList.add(desc ? 'sorted-desc' : 'sorted-asc');
  }
  document.querySelectorAll('table').forEach(function (table) {
    if (!table.tHead) { return; }
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, col) {
      th.title = 'sort by this column';
      th.addEventListener('click', function () { sortBy(table, col, th); });
    });
  });
})();
"""


def render(markdown_text: str, title: str) -> str:
    """The page: ``markdown_text`` as HTML in a self-contained document (inline CSS and script)."""
    from markdown_it import MarkdownIt
    body = MarkdownIt("commonmark", {"html": False}).enable("table").render(markdown_text)
    # the generated verdict (the paragraph after the "Who wins" heading) is set off
    body = body.replace('<h2>Who wins</h2>\n<p>', '<h2>Who wins</h2>\n<p class="verdict">', 1)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            "<link rel=\"icon\" href=\"data:,\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}\n"
            f"<script>{SORT_JS}</script>\n</body>\n</html>\n")


def write_html(out: Path, markdown_text: str, title: str) -> Path:
    """Write ``out/report.html`` (atomically); return its path."""
    return write_text(Path(out) / "report.html", render(markdown_text, title))
