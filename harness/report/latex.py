"""Tables as LaTeX: a booktabs ``tabular`` ready to ``\\input`` (needs ``\\usepackage{booktabs}``).

The title, caption and notes go in comments above the tabular so that the paper's own
``table`` environment sets the caption; nothing beyond LaTeX's base and booktabs is used.
"""
from __future__ import annotations

import re

from .table import Table

__all__ = ["to_latex", "latex_escape"]

_SPECIAL = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
    "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
}
_UNICODE = {
    "∪": r"$\cup$", "∩": r"$\cap$", "−": r"$-$", "×": r"$\times$", "≥": r"$\geq$",
    "≤": r"$\leq$", "∅": r"$\emptyset$", "‡": r"\ddag{}", "†": r"\dag{}", "—": "---",
    "–": "--", "·": r"$\cdot$", "³": r"$^3$", "²": r"$^2$", "µ": r"$\mu$", "…": r"\ldots{}",
    "→": r"$\rightarrow$", "≈": r"$\approx$", "±": r"$\pm$", "⁻": r"$^{-}$",
    "’": "'", "‘": "`", "“": "``", "”": "''", "\u2009": r"\,", "\u00a0": "~",
}


def latex_escape(text: str) -> str:
    """Text safe for a LaTeX cell: specials escaped, the papers' symbols as math.

    ``P^c`` and ``E^3`` become superscripts; any other character outside ASCII that has no
    translation becomes ``?`` so the table always compiles with pdflatex.
    """
    out = []
    text = str(text)
    i = 0
    while i < len(text):
        ch = text[i]
        if ch == "^":
            m = re.match(r"\^(\{[^}]*\}|\w+)", text[i:])
            if m:
                sup = m.group(1).strip("{}")
                out.append("$^{" + "".join(_SPECIAL.get(c, c) for c in sup) + "}$")
                i += len(m.group(0))
                continue
            out.append(r"\textasciicircum{}")
        elif ch in _SPECIAL:
            out.append(_SPECIAL[ch])
        elif ch in _UNICODE:
            out.append(_UNICODE[ch])
        elif ch == "<":
            out.append(r"$<$")
        elif ch == ">":
            out.append(r"$>$")
        elif ord(ch) > 127:
            out.append("?")
        else:
            out.append(ch)
        i += 1
    return "".join(out)


def _comment(text: str) -> list[str]:
    return ["% " + line for line in str(text).splitlines() if line.strip()]


def to_latex(table: Table) -> str:
    """The table as a booktabs ``tabular`` with its title, caption and notes as comments."""
    lines = _comment(table.title) + _comment(table.caption)
    lines += _comment("\n".join(table.notes))
    lines.append("% needs \\usepackage{booktabs}")
    spec = "".join(table.alignment)
    lines.append(f"\\begin{{tabular}}{{{spec}}}")
    lines.append(r"\toprule")
    lines.append(" & ".join(latex_escape(c) for c in table.columns) + r" \\")
    lines.append(r"\midrule")
    if table.rows:
        for row in table.rows:
            lines.append(" & ".join(latex_escape(c) for c in row) + r" \\")
    else:
        lines.append(f"\\multicolumn{{{len(table.columns)}}}{{l}}"
                     f"{{{latex_escape(table.empty_note)}}} \\\\")
    lines.append(r"\bottomrule")
    lines.append(r"\end{tabular}")
    return "\n".join(lines) + "\n"
