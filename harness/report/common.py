"""Pieces shared by the table builders: the legend of marks, evaluator cells, published tables."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .aggregate import NOT_MEASURED, NOT_RUN, WRONG_MARK, WRONG_RESULT_TOLERANCE, format_number
from .context import Context
from .published import PAPERS, published_table
from .table import Table

__all__ = ["MARK_LEGEND", "evaluator_cells", "Transcribed", "PublishedTables", "hardware_note",
           "HEADER_LABELS", "ours_hardware_note"]

MARK_LEGEND = (
    "Median over the repeats that succeeded; TLE over the time limit, MLE out of memory, "
    "Fail no result or an error, unsupported the evaluator cannot express the case, "
    f"{NOT_RUN} not run, {NOT_MEASURED} not recorded by the run; \"(TLE 1/3)\" marks repeats "
    f"that did not succeed; {WRONG_MARK} the result differs from the reference "
    f"(relative Hausdorff distance or volume difference over {WRONG_RESULT_TOLERANCE:g})."
)

# Published column -> header shown.
HEADER_LABELS = {
    "example": "Example", "figure": "Fig.", "faces_total": "Faces total",
    "faces_min": "Faces min", "faces_max": "Faces max", "primitives": "Primitives",
    "cgal_nef_s": "CGAL Nef (s)", "maya_s": "Maya (s)", "campen_kobbelt_s": "Campen–Kobbelt (s)",
    "feito_s": "Feito (s)", "quickcsg_s": "QuickCSG (s)", "libigl_s": "LibiGL (s)",
    "ours_total_s": "Sheng total (s)", "ours_phase1_s": "Sheng phase 1 (s)",
    "ours_phase2_s": "Sheng phase 2 (s)", "ours_phase3_s": "Sheng phase 3 (s)",
    "spheres": "Spheres", "ours_s": "Ours (s)", "scene": "Scene", "cgal_nef": "CGAL Nef",
    "maya": "Maya", "campen_kobbelt": "Campen–Kobbelt", "feito": "Feito",
    "quickcsg": "QuickCSG", "libigl": "LibiGL", "ours": "Ours", "p": "P", "q": "Q",
    "prep_pct": "Pre-proc. %", "tri_sp_arr_pct": "Tri. inters. + arr. %",
    "cls_br_pct": "Classif. %", "union_ktris": "∪ ktris", "inters_ktris": "∩ ktris",
    "nef_s": "Nef (s)", "pgbt": "PGBT", "operand": "Operand", "law": "Law",
    "identity": "Identity", "ours_union": "Ours ∪", "ours_inters": "Ours ∩",
    "maya_union": "Maya ∪", "maya_inters": "Maya ∩", "pgbt_union": "PGBT ∪",
    "pgbt_inters": "PGBT ∩", "topology": "Topology", "nef": "Nef",
    "system": "System", "relation": "Relation", "memory_mb": "Memory (MB)", "quote": "Text",
}


def hardware_note(paper_key: str, times: bool = True) -> str:
    """Where a published table comes from, and (for times) what can be compared."""
    paper = PAPERS[paper_key]
    note = f"As published in {paper.citation}; their hardware: {paper.hardware}."
    if times:
        note += " Absolute times are not comparable with ours; the ratios between systems are."
    return note


def ours_hardware_note(ctx: Context) -> str:
    """The machine(s) the records were measured on, in one phrase."""
    cpus = set()
    records = ctx.data.runs.to_dict("records") if not ctx.data.runs.empty else []
    for rec in records:
        m = rec.get("machine")
        if isinstance(m, dict):
            cpus.add(f"{m.get('cpu', '?')}, {m.get('n_cpus', '?')} CPUs, {m.get('mem_gb', '?')} GB")
    if not cpus:
        return "Measured here (machine not recorded)."
    return "Measured here on " + "; ".join(sorted(cpus)) + "."


def evaluator_cells(ctx: Context, spec: str, key: str | Callable, fmt=format_number,
                    flag_wrong: bool = True) -> list[str]:
    """One cell per evaluator column for a case."""
    return [ctx.cell(spec, col).text(key, fmt, flag_wrong) for col in ctx.columns]


@dataclass(frozen=True)
class Transcribed:
    """How the report shows one published table: its ``title`` and ``legend``; ``times``: it
    holds times (the hardware note and what the paper's times include); ``transcription``:
    the transcription's name when not ``<paper_key>_<table>``; ``row_labels`` maps the
    transcription's ids in the first column to the paper's wording."""
    title: str
    legend: str | None = None
    times: bool = True
    transcription: str | None = None
    row_labels: dict[str, str] | None = None


@dataclass(frozen=True)
class PublishedTables:
    """One paper's published tables as the report shows them: ``<prefix>_<table>_published``
    from the transcription of each of ``tables``, every cell as printed (blank stays blank)."""
    prefix: str                     # of our table names: "barki"
    paper_key: str                  # of the transcriptions and PAPERS: "barki2015"
    times_include: str              # what the paper's times include, under each table of times
    tables: dict[str, Transcribed]  # by the table's short name: "table1"

    def table(self, key: str) -> Table:
        how = self.tables[key]
        frame = published_table(how.transcription or f"{self.paper_key}_{key}")
        headers = [HEADER_LABELS.get(c, c) for c in frame.columns]
        rows = [[str(v) for v in row] for row in frame.itertuples(index=False)]
        for row in rows:
            row[0] = (how.row_labels or {}).get(row[0], row[0])
        notes = ([how.legend] if how.legend else []) + ([self.times_include] if how.times else [])
        return Table(name=f"{self.prefix}_{key}_published", title=how.title, columns=headers,
                     rows=rows, caption=hardware_note(self.paper_key, how.times), notes=notes,
                     published=True)
