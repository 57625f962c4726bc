"""A comparison (:mod:`csgbench.harness.compare`) as a terminal table, Markdown or one HTML page.

The three share the same tables (:class:`csgbench.harness.report.table.Table`): status changes first,
then one row per (case, evaluator) with both medians, the ratio, its interval and the
verdict; above them what is compared and where the records come from, and the warnings.
"""
from __future__ import annotations

import textwrap
from html import escape

from csgbench.harness.compare import (CONFIDENCE, MIN_REPEATS, N_RESAMPLES, SEED, Comparison, Row)
from csgbench.harness.report.aggregate import NOT_MEASURED, format_number
from csgbench.harness.report.html import Section, render_page, table_fragment
from csgbench.harness.report.ratios import format_ratio
from csgbench.harness.report.table import Table, to_markdown

__all__ = ["render", "FORMATS", "comparison_tables", "method_text"]

FORMATS = ("text", "md", "html")


def method_text(cmp: Comparison) -> str:
    """What every output says first: the metric, the statistic and the verdict rule."""
    m, t = cmp.metric, cmp.threshold
    return (f"Metric: {m.key} = {m.label}, median over ok repeats. Ratio new / base of the "
            f"medians; interval: {CONFIDENCE:.0%} percentile bootstrap ({N_RESAMPLES:,} "
            f"resamples of each side, seed {SEED}). {m.regressed}: the interval lies above "
            f"{t:g}; {m.improved}: below {1 / t:.3g}; same: it meets [{1 / t:.3g}, {t:g}]; "
            f"few repeats: under {MIN_REPEATS} ok repeats on a side, no verdict.")


def _interval_text(row: Row) -> str:
    if row.interval is None:
        return NOT_MEASURED
    lo, hi = row.interval
    return f"{format_number(lo)}–{format_number(hi)}"


def comparison_tables(cmp: Comparison) -> list[Table]:
    m = cmp.metric
    tables = []
    if cmp.status_changes:
        tables.append(Table(
            name="status_changes", title="Status changes",
            columns=["Case", "Evaluator", "Base", "New", "Regression", "Reason (new)"],
            rows=[[c.spec, c.column, c.base, c.new, "yes" if c.regression else "no", c.reason]
                  for c in cmp.status_changes],
            caption="Each (case, evaluator) whose repeats' statuses differ between the runs; "
                    "a regression when the share of ok repeats dropped."))
    rows = [[r.spec, r.column, format_number(r.base_median), format_number(r.new_median),
             f"{r.n_base}/{r.n_new}",
             format_ratio(r.ratio) if r.ratio is not None else NOT_MEASURED,
             _interval_text(r), m.words(r.verdict)] for r in cmp.rows]
    tables.append(Table(
        name="comparison", title=f"new / base, {m.label}",
        columns=["Case", "Evaluator", f"Base ({m.unit})", f"New ({m.unit})", "Ok repeats",
                 "Ratio", f"{CONFIDENCE:.0%} interval", "Verdict"],
        rows=rows, align=["l", "l", "r", "r", "r", "r", "r", "l"],
        caption=method_text(cmp),
        empty_note="no (case, evaluator) with ok repeats in both runs"))
    return tables


def _not_compared(cmp: Comparison) -> list[str]:
    lines = []
    for what, keys in (("only in base", cmp.only_base), ("only in new", cmp.only_new)):
        if keys:
            shown = ", ".join(f"{s} / {c}" for s, c in keys[:6])
            more = f" and {len(keys) - 6} more" if len(keys) > 6 else ""
            lines.append(f"Not compared, {what}: {shown}{more}.")
    return lines


def _text_table(table: Table) -> str:
    cols = table.columns
    rows = table.rows or [[table.empty_note] + [""] * (len(cols) - 1)]
    widths = [max(len(str(x)) for x in [c] + [r[i] for r in rows]) for i, c in enumerate(cols)]
    right = [a.startswith("r") for a in table.alignment]

    def line(cells):
        return "  ".join((str(x).rjust(w) if r else str(x).ljust(w))
                         for x, w, r in zip(cells, widths, right)).rstrip()
    return "\n".join([table.title, line(cols), line("-" * w for w in widths)]
                     + [line(r) for r in rows])


def _text(cmp: Comparison) -> str:
    out = [f"base: {cmp.base_label}", f"new:  {cmp.new_label}"]
    out += [f"warning: {w}" for w in cmp.warnings]
    out += textwrap.wrap(method_text(cmp), 100)
    for table in comparison_tables(cmp):
        out += ["", _text_table(table)]
    out += [""] + _not_compared(cmp) + [f"Summary: {cmp.summary()}"]
    return "\n".join(out) + "\n"


def _markdown(cmp: Comparison) -> str:
    out = ["## csgbench compare", "", f"- base: {cmp.base_label}", f"- new: {cmp.new_label}"]
    out += [f"- **warning:** {w}" for w in cmp.warnings]
    out.append("")
    tables = comparison_tables(cmp)
    out += [to_markdown(t) for t in tables]
    out += [line + "\n" for line in _not_compared(cmp)]
    out.append(f"**Summary:** {cmp.summary()}")
    return "\n".join(out) + "\n"


def _html(cmp: Comparison) -> str:
    header = [f"<p>base: {escape(cmp.base_label)}<br>new: {escape(cmp.new_label)}</p>"]
    header += [f'<p class="caption warning"><b>Warning: {escape(w)}</b></p>' for w in cmp.warnings]
    body = [table_fragment(t) for t in comparison_tables(cmp)]
    body += [f'<p class="caption">{escape(line)}</p>' for line in _not_compared(cmp)]
    body.append(f"<p><b>Summary:</b> {escape(cmp.summary())}</p>")
    return render_page("csgbench compare", "\n".join(header),
                       [Section("comparison", "new / base", body)])


def render(cmp: Comparison, fmt: str = "text") -> str:
    """The comparison as ``text`` (a terminal table), ``md`` or ``html`` (one page)."""
    if fmt == "text":
        return _text(cmp)
    if fmt == "md":
        return _markdown(cmp)
    if fmt == "html":
        return _html(cmp)
    raise ValueError(f"unknown format {fmt!r} (choose from {', '.join(FORMATS)})")
