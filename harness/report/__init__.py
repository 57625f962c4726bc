"""The benchmark report: tables (Markdown, LaTeX, HTML), figures (PNG, PDF), pictures of the
results and one self-contained page, all from the records of results files.

Every number shown comes from a record; what was not measured shows as missing (``—`` not
run, ``n/a`` not recorded) and every failed run shows its mark.

>>> from csgbench.harness.report import build_report
>>> written = build_report(["results/bench.jsonl"], "reports")    # doctest: +SKIP
>>> written["index.html"]                                          # doctest: +SKIP
PosixPath('reports/index.html')
"""
from __future__ import annotations

import os
from html import escape
from pathlib import Path
from typing import Iterable

from .context import Context
from .figures import Figure, build_figures
from .html import Section, img_tag, render_page, table_fragment
from .load import load_results
from .provenance import collect_provenance, provenance_html, provenance_markdown
from .table import Table, to_markdown
from .tables import build_tables, write_table
from .thumbnails import Thumbnail, build_thumbnails

__all__ = ["build_report", "SECTIONS"]

# Page layout: (anchor, heading, rows of table names shown side by side, figure names).
SECTIONS = [
    ("sheng1", "Sheng Table 1: large CSGs",
     [["sheng_table1"], ["sheng_table1_published"], ["sheng_table1_ratios"]],
     ["scene_times", "ncsg_phases"]),
    ("sheng2", "Sheng Table 2: Ring with n spheres",
     [["sheng_table2", "sheng_table2_published"], ["sheng_table2_ratios", "sheng_table2_slopes"]],
     ["ring_scaling"]),
    ("sheng3", "Sheng Table 3: triangles in the result",
     [["sheng_table3", "sheng_table3_published"], ["sheng_table3_ratios"]], ["tris_out"]),
    ("memory", "Sheng §7.3: peak memory",
     [["sheng_memory", "sheng_memory_published"]], ["scene_memory"]),
    ("barki1", "Barki Table 1: pairs of real models",
     [["barki_table1", "barki_table1_published"], ["barki_table1_ratios"]], []),
    ("barki2", "Barki Table 2: equivalent operands",
     [["barki_table2", "barki_table2_published"], ["barki_table2_ratios"]], []),
    ("barki4", "Barki Table 4: Hausdorff distance to the reference",
     [["barki_table4", "barki_table4_published"]], []),
    ("barki5", "Barki Table 5: topology",
     [["barki_table5", "barki_table5_published"], ["barki_table5_comparison"]], []),
    ("real", "Real scenes: CSG written by others (OpenSCAD, QuickCSG)",
     [["real_scenes"], ["real_scenes_published"]], []),
    ("perf", "Performance vs manifold3d (issue #16)",
     [["perf_targets"], ["perf_scenes"], ["perf_phases"]], []),
    ("identities", "Boolean identities (Barki Table 3 laws)",
     [["identity_laws"], ["identity_families"]], ["identity_pass_rates"]),
]


def _table_rows_html(rows: list[list[str]], tables: dict[str, Table]) -> list[str]:
    out = []
    for names in rows:
        frags = [table_fragment(tables[n]) for n in names if n in tables]
        out.append('<div class="pair">' + "".join(frags) + "</div>" if len(frags) > 1
                   else "".join(frags))
    return out


def _figure_html(fig: Figure) -> str:
    return (f'<div class="figure" id="fig-{escape(fig.name)}">'
            f"{img_tag(fig.png, fig.title)}<p><b>{escape(fig.title)}.</b> "
            f"{escape(fig.caption)} (PDF: figures/{escape(fig.pdf.name)})</p></div>")


def _thumbnails_html(ctx: Context, thumbs: list[Thumbnail]) -> str:
    if not thumbs:
        return '<p class="caption">No run records, so no results to picture.</p>'
    by_key = {(t.spec, t.column): t for t in thumbs}
    pictured = {t.spec for t in thumbs if t.png is not None}
    specs = [s for s in dict.fromkeys(t.spec for t in thumbs) if s in pictured]
    cols = [c for c in ctx.columns if any(t.column == c and t.spec in pictured for t in thumbs)]
    unpictured = [s for s in dict.fromkeys(t.spec for t in thumbs) if s not in pictured]
    html = []
    if not specs:
        html.append('<p class="caption">No result mesh was kept for any run.</p>')
    html += ['<div class="tbl"><table class="thumbs"><thead><tr><th>Case</th>']
    html += [f"<th>{escape(c)}</th>" for c in cols]
    html.append("</tr></thead><tbody>")
    for spec in specs:
        html.append(f'<tr><th class="l">{escape(spec)}</th>')
        for c in cols:
            t = by_key.get((spec, c))
            if t is None:
                html.append('<td><div class="missing">—</div></td>')
                continue
            status = "" if t.status == "ok" else f'<div class="mark">{escape(t.status)}</div>'
            if t.png is not None:
                note = f"<div>{escape(t.note)}</div>" if t.note else ""
                html.append(f"<td>{img_tag(t.png, f'{spec} {c}')}{status}{note}</td>")
            else:
                html.append(f'<td><div class="missing">{escape(t.note)}</div>{status}</td>')
        html.append("</tr>")
    html.append("</tbody></table></div>")
    if unpictured:
        html.append('<p class="caption">No mesh kept by any evaluator for: '
                    + escape(", ".join(unpictured)) + ".</p>")
    html.append('<p class="caption">Each evaluator\'s result (an ok repeat\'s mesh where one '
                "was kept). Faces turned away from the eye are red: an inside-out or open "
                "result shows as red patches. Unbounded results are lilac.</p>")
    return "\n".join(html)


def build_report(result_paths: Iterable[str | os.PathLike], out_dir: str | os.PathLike,
                 commands: list[str] | None = None,
                 title: str = "csgbench report") -> dict[str, Path]:
    """Build the report of results files.

    Parameters
    ----------
    result_paths : iterable of path-like
        JSON Lines results files (run and identity records).
    out_dir : path-like
        Folder to write into: ``index.html``, ``report.md``, ``tables/``, ``figures/``,
        ``thumbnails/``.
    commands : list of str, optional
        The commands that produced the results and the report, shown on the page.
    title : str
        Title of the page.

    Returns
    -------
    dict
        Path relative to ``out_dir`` (``"tables/sheng_table1.tex"``) -> written file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = load_results(result_paths)
    ctx = Context.from_data(data)
    prov = collect_provenance(data, commands)
    written: dict[str, Path] = {}

    tables = {t.name: t for t in build_tables(ctx)}
    for t in tables.values():
        written.update(write_table(t, out / "tables"))

    figures = {f.name: f for f in build_figures(ctx, out / "figures")}
    for f in figures.values():
        written[f"figures/{f.png.name}"] = f.png
        written[f"figures/{f.pdf.name}"] = f.pdf

    thumbs = build_thumbnails(ctx, out / "thumbnails")
    for t in thumbs:
        if t.png is not None:
            written[f"thumbnails/{t.png.name}"] = t.png

    sections = []
    for anchor, heading, rows, figs in SECTIONS:
        body = _table_rows_html(rows, tables) + [_figure_html(figures[f]) for f in figs if f in figures]
        sections.append(Section(anchor, heading, body))
    sections.append(Section("pictures", "Pictures of the results", [_thumbnails_html(ctx, thumbs)]))
    sections.append(Section("summary", "All runs", [table_fragment(tables["summary"])]))
    page = render_page(title, provenance_html(prov), sections)
    (out / "index.html").write_text(page, encoding="utf-8")
    written["index.html"] = out / "index.html"

    md = [f"# {title}", "", provenance_markdown(prov)]
    for _, heading, rows, figs in SECTIONS:
        md += [f"## {heading}", ""]
        md += [to_markdown(tables[n]) for names in rows for n in names if n in tables]
        md += [f"![{figures[f].title}](figures/{figures[f].png.name})\n" for f in figs if f in figures]
    md += ["## All runs", "", to_markdown(tables["summary"])]
    missing = [t for t in thumbs if t.png is None]
    if missing:
        md += ["## Results without a picture", ""]
        md += [f"- {t.spec} / {t.column}: {t.note}" for t in missing]
    (out / "report.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    written["report.md"] = out / "report.md"
    return written
