"""A table of text cells, and its Markdown form (LaTeX in :mod:`.latex`, HTML in :mod:`.html`)."""
from __future__ import annotations

import re
from dataclasses import dataclass, field

__all__ = ["Table", "to_markdown"]

_LONG_TEXT = 60
_WRAP = "p{6cm}"
# A cell that reads as a number, a bound, a ratio or a mark: right-aligned columns hold these.
_NUMERIC = re.compile(r"^(>\s*)?[-+]?(\d|\.\d)|^(TLE|MLE|Fail|unsupported|invalid input|"
                      r"unavailable|skipped|n/a|YES|NO\d?)")


@dataclass
class Table:
    """A rendered table: every cell is already the text the reader sees.

    Attributes
    ----------
    name : str
        File stem (``sheng_table1``).
    title : str
        One-line title.
    columns : list of str
        Column headers.
    rows : list of list of str
        Cells, one list per row.
    caption : str
        What the numbers are and where they come from.
    notes : list of str
        Footnotes (marks, unmatched cases, ...).
    align : list of str, optional
        LaTeX column types (``l``, ``r``, ``p{4cm}``); by default a column is right-aligned
        when at least half of its cells are numbers or marks, wrapped (``p{6cm}``) when a
        cell is longer than 60 characters, left-aligned otherwise.
    published : bool
        True for a table reproduced from a paper (shown as published).
    empty_note : str
        The text shown instead of rows when there are none.
    """
    name: str
    title: str
    columns: list[str]
    rows: list[list[str]] = field(default_factory=list)
    caption: str = ""
    notes: list[str] = field(default_factory=list)
    align: list[str] | None = None
    published: bool = False
    empty_note: str = "no records for this table in the results"

    def __post_init__(self) -> None:
        width = len(self.columns)
        for row in self.rows:
            if len(row) != width:
                raise ValueError(f"table {self.name}: row {row!r} has {len(row)} cells, "
                                 f"the header {width}")

    @property
    def alignment(self) -> list[str]:
        if self.align is not None:
            return self.align
        out = []
        for i in range(len(self.columns)):
            cells = [str(row[i]) for row in self.rows if str(row[i]).strip() not in ("", "—")]
            numeric = sum(bool(_NUMERIC.match(c)) for c in cells)
            if cells and max(len(c) for c in cells) > _LONG_TEXT:
                out.append(_WRAP)
            else:
                out.append("r" if cells and numeric * 2 >= len(cells) else "l")
        return out

    def column(self, header: str) -> list[str]:
        i = self.columns.index(header)
        return [row[i] for row in self.rows]


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def to_markdown(table: Table) -> str:
    """The table as a GitHub-flavoured Markdown pipe table with its title and notes."""
    lines = [f"**{table.title}**", ""]
    if table.caption:
        lines += [table.caption, ""]
    align = {"l": ":---", "r": "---:", "c": ":---:"}
    lines.append("| " + " | ".join(_md_cell(c) for c in table.columns) + " |")
    lines.append("|" + "|".join(align.get(a[0], ":---") for a in table.alignment) + "|")
    if table.rows:
        for row in table.rows:
            lines.append("| " + " | ".join(_md_cell(c) for c in row) + " |")
    else:
        lines.append("| " + " | ".join([_md_cell(table.empty_note)] +
                                       [""] * (len(table.columns) - 1)) + " |")
    if table.notes:
        lines.append("")
        lines += [f"- {n}" for n in table.notes]
    return "\n".join(lines) + "\n"
