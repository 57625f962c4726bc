"""HTML: table fragments and the one self-contained page (images as data URIs, inline CSS,
no script, nothing fetched)."""
from __future__ import annotations

import base64
from dataclasses import dataclass, field
from html import escape
from pathlib import Path

from .table import Table

__all__ = ["table_fragment", "data_uri", "img_tag", "Section", "render_page"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;
 max-width:1400px;padding:0 1.2em 3em;color:#222;line-height:1.4}
h1{margin:.6em 0 .2em} h2{border-bottom:2px solid #ccc;margin-top:1.6em;padding-bottom:.2em}
h3{margin:1em 0 .3em;font-size:1.05em}
nav{background:#f4f4f4;padding:.4em .8em;border-radius:4px;font-size:.92em}
nav a{margin-right:1em;white-space:nowrap}
.pair{display:flex;flex-wrap:wrap;gap:1.2em;align-items:flex-start}
.tbl{overflow-x:auto;max-width:100%;margin:.4em 0 1em}
.tbl.published{background:#fbf8ef;border-left:4px solid #d9c27a;padding:.2em .6em}
table.report{border-collapse:collapse;font-size:.85em;font-variant-numeric:tabular-nums}
table.report caption{caption-side:top;text-align:left;font-weight:600;padding:.3em 0}
table.report th,table.report td{padding:.18em .5em;border-bottom:1px solid #e2e2e2;
 text-align:right}
table.report th{border-bottom:2px solid #888;background:#f7f7f7;white-space:normal;
 vertical-align:bottom;min-width:3.5em}
table.report td.l,table.report th.l{text-align:left}
table.report td.wrap{min-width:14em;max-width:30em}
table.report td.mark{color:#b00020;font-weight:600}
table.report td.notrun{color:#999}
p.caption,ul.notes{font-size:.82em;color:#555;margin:.2em 0}
.figure{margin:1em 0} .figure img{max-width:100%;border:1px solid #ddd}
.figure p{font-size:.85em;color:#444;margin:.2em 0}
table.thumbs{border-collapse:collapse;font-size:.8em}
table.thumbs td,table.thumbs th{border:1px solid #ddd;padding:3px;text-align:center;vertical-align:top}
table.thumbs img{width:160px;height:160px;display:block;margin:auto}
table.thumbs .missing{width:160px;min-height:40px;color:#999;display:flex;align-items:center;
 justify-content:center;word-break:break-all}
table.thumbs .mark{color:#b00020;font-weight:600}
pre{background:#f4f4f4;padding:.6em;overflow-x:auto;font-size:.85em}
dl.kv{display:grid;grid-template-columns:max-content auto;gap:.1em 1em;font-size:.9em}
dl.kv dt{font-weight:600} dl.kv dd{margin:0}
"""

# A cell that starts with one of these is a failure mark (shown in red).
_MARK_PREFIXES = ("TLE", "MLE", "Fail", "unsupported", "invalid input", "unavailable",
                  "skipped", "NO1", "NO2", "n/a (")


def _cell_class(text: str, col: int, table: Table) -> str:
    classes = []
    align = table.alignment[col] if col < len(table.alignment) else "r"
    if align.startswith("p"):
        classes.append("wrap l")
    elif align.startswith("l"):
        classes.append("l")
    if text.startswith(_MARK_PREFIXES):
        classes.append("mark")
    elif text == "—":
        classes.append("notrun")
    return " ".join(classes)


def _cell_html(text: str) -> str:
    """Escaped text that may break after a comma (case specs), copying unchanged."""
    return escape(text).replace(",", ",<wbr>")


def table_fragment(table: Table) -> str:
    """The table as an HTML ``<div>`` holding a ``<table>``, its caption and notes."""
    cls = "tbl published" if table.published else "tbl"
    out = [f'<div class="{cls}" id="tbl-{escape(table.name)}">',
           '<table class="report">', f"<caption>{escape(table.title)}</caption>", "<thead><tr>"]
    for i, c in enumerate(table.columns):
        klass = ' class="l"' if not table.alignment[i].startswith("r") else ""
        out.append(f"<th{klass}>{escape(c)}</th>")
    out.append("</tr></thead><tbody>")
    if table.rows:
        for row in table.rows:
            out.append("<tr>" + "".join(
                f'<td class="{_cell_class(str(v), i, table)}">{_cell_html(str(v))}</td>'
                for i, v in enumerate(row)) + "</tr>")
    else:
        out.append(f'<tr><td class="l notrun" colspan="{len(table.columns)}">'
                   f"{escape(table.empty_note)}</td></tr>")
    out.append("</tbody></table>")
    if table.caption:
        out.append(f'<p class="caption">{escape(table.caption)}</p>')
    if table.notes:
        out.append('<ul class="notes">' + "".join(f"<li>{escape(n)}</li>" for n in table.notes)
                   + "</ul>")
    out.append("</div>")
    return "\n".join(out) + "\n"


def data_uri(png: bytes | Path) -> str:
    """A PNG (bytes or a file) as a ``data:image/png;base64,...`` URI."""
    data = png.read_bytes() if isinstance(png, Path) else png
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def img_tag(png: bytes | Path, alt: str, extra: str = "") -> str:
    return f'<img src="{data_uri(png)}" alt="{escape(alt)}"{extra}>'


@dataclass
class Section:
    """A part of the page: a heading and its HTML body."""
    anchor: str
    heading: str
    body: list[str] = field(default_factory=list)


def render_page(title: str, header_html: str, sections: list[Section]) -> str:
    """The whole page: title, provenance header, a table of contents, the sections."""
    nav = " ".join(f'<a href="#{escape(s.anchor)}">{escape(s.heading)}</a>' for s in sections)
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{escape(title)}</title>", f"<style>{_CSS}</style>", "</head><body>",
             f"<h1>{escape(title)}</h1>", header_html, f"<nav>{nav}</nav>"]
    for s in sections:
        parts.append(f'<section id="{escape(s.anchor)}"><h2>{escape(s.heading)}</h2>')
        parts += s.body
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
