"""All tables of a report, and writing each as Markdown, LaTeX and an HTML fragment."""
from __future__ import annotations

from pathlib import Path

from csgbench.harness.records import end_to_end_s

from .aggregate import NOT_MEASURED, WRONG_MARK, Cell, format_count, format_number
from .barki import barki_tables
from .common import MARK_LEGEND
from .context import Context
from .html import table_fragment
from .identities import identity_tables
from .latex import to_latex
from .perf import perf_tables
from .real_scenes import real_scene_tables
from .sheng import sheng_tables
from .table import Table, to_markdown

__all__ = ["build_tables", "summary_table", "write_table", "status_text"]


def status_text(cell: Cell) -> str:
    """``ok``, ``TLE``, or the mix of the repeats (``ok 2/3, TLE 1/3``)."""
    counts = cell.status_counts
    n = cell.n_repeats
    ok = "ok" + (WRONG_MARK if cell.wrong else "")
    if counts.get("ok", 0) == n:
        return ok
    parts = [f"{ok} {counts['ok']}/{n}"] if counts.get("ok") else []
    fail = cell.failure_text()
    return ", ".join(parts + [fail]) if fail else ", ".join(parts)


def _threads_text(cell: Cell) -> str:
    vals = sorted({int(r["threads"]) for r in cell.records
                   if isinstance(r.get("threads"), (int, float))})
    return ",".join(str(v) for v in vals) or NOT_MEASURED


def summary_table(ctx: Context) -> Table:
    """One row per (case, evaluator): status, times, memory, output, distance, reason."""
    rows = []
    for ref, col, cell in ctx.run_cells():
        rows.append([
            ref.spec, col, status_text(cell),
            format_number(cell.median(end_to_end_s)) if cell.ok else NOT_MEASURED,
            format_number(cell.median("wall_s")) if cell.ok else NOT_MEASURED,
            format_number(cell.minimum("wall_s")) if cell.ok else NOT_MEASURED,
            str(cell.n_repeats),
            format_number(cell.median("convert_s")) if cell.ok else NOT_MEASURED,
            format_number(cell.median("peak_mem_mb")) if cell.ok else NOT_MEASURED,
            format_count(cell.median("tris_out")) if cell.ok else NOT_MEASURED,
            format_number(cell.median("hausdorff_rel")) if cell.ok else NOT_MEASURED,
            _threads_text(cell),
            "; ".join(cell.reasons),
        ])
    return Table(
        name="summary", title="All runs",
        columns=["Case", "Evaluator", "Status", "Median end to end (s)",
                 "Median compute (s)", "Min compute (s)", "Repeats",
                 "Convert (s)", "Memory (MB)", "Triangles out",
                 "Hausdorff rel.", "Threads", "Reason"],
        rows=rows, align=["l", "l", "l"] + ["r"] * 9 + ["p{6cm}"],
        caption=("Medians and minimum over the ok repeats; the status counts every repeat; "
                 "the reason is each distinct message of the repeats that did not succeed. "
                 "End to end (the headline: what a user waits for, arrays in and out): the "
                 "median of convert_s + wall_s per repeat; compute: compute only (wall_s, "
                 "the evaluation alone); convert: convert_s (into and out of the library's "
                 "structures)."),
        notes=[MARK_LEGEND], empty_note="no run records in the results")


def build_tables(ctx: Context) -> list[Table]:
    """Every table of the report, in the order of the page."""
    return (sheng_tables(ctx) + barki_tables(ctx) + real_scene_tables(ctx) + perf_tables(ctx)
            + identity_tables(ctx) + [summary_table(ctx)])


def write_table(table: Table, out_dir: Path) -> dict[str, Path]:
    """Write ``<name>.md``, ``<name>.tex`` and ``<name>.html`` into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for ext, text in (("md", to_markdown(table)), ("tex", to_latex(table)),
                      ("html", table_fragment(table))):
        path = out_dir / f"{table.name}.{ext}"
        path.write_text(text, encoding="utf-8")
        written[f"tables/{table.name}.{ext}"] = path
    return written

