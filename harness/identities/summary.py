"""Summaries of identity records: pass-rate matrices and Barki's Table 5 topology table.

All functions take the records as a pandas DataFrame (``csgbench.harness.records.load_records``); rows
of other kinds (benchmark runs) are ignored.

* :func:`pass_rate_matrix` -- law x evaluator or family x evaluator:
  ``passes / (passes + fails + errors)``; ``unsupported`` (and ``skipped``) verdicts are not
  in the denominator and are counted separately (``counts=True`` shows them).
* :func:`topology_table` -- Barki 2015 Table 5's layout: one row per topology, one column per
  evaluator, derived from the families that test each topology
  (:attr:`~.operands.Family.topology`): ``YES`` every judged verdict passed; ``NO1`` the
  operands were accepted but a computation failed (a ``fail`` or ``error``); ``NO2`` the
  operands were rejected (``unsupported``) and nothing failed; empty when not tested. Laws
  that no evaluator without complements can express on any operands (``P ∪ P^c`` = E³, the
  De Morgan laws) are left out of it for such an evaluator: they say nothing of the
  operands.
"""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from .laws import LAWS
from csgbench.cases.operands import FAMILIES, TOPOLOGY_ROWS

__all__ = ["identity_records", "verdict_counts", "pass_rate_matrix", "topology_table",
           "topology_counts", "to_markdown", "format_summary", "write_summary"]

_V = ("pass", "fail", "error", "unsupported", "skipped")


def identity_records(df: pd.DataFrame) -> pd.DataFrame:
    if df is None or len(df) == 0:
        return pd.DataFrame(columns=["law", "family", "evaluator", "verdict"])
    if "kind" in df:
        df = df[df["kind"] == "identity"]
    return df


def _evaluator_order(names) -> list[str]:
    from csgbench.harness.registry import EVALUATORS
    names = list(dict.fromkeys(names))
    known = [e for e in EVALUATORS if e in names]
    return known + [e for e in names if e not in known]


def _row_order(by: str, values) -> list:
    values = list(dict.fromkeys(values))
    ref = {"law": list(LAWS), "family": list(FAMILIES), "topology": list(TOPOLOGY_ROWS)}.get(by)
    if ref is None:
        return sorted(values, key=str)
    return [v for v in ref if v in values] + sorted((v for v in values if v not in ref), key=str)


def verdict_counts(df: pd.DataFrame, by: str = "law") -> pd.DataFrame:
    """Long table: one row per (``by``, evaluator) with the count of each verdict, ``judged``
    (pass + fail + error) and ``pass_rate``."""
    df = identity_records(df)
    cols = [by, "evaluator", *_V, "judged", "pass_rate"]
    if len(df) == 0:
        return pd.DataFrame(columns=cols)
    g = df.groupby([by, "evaluator"])["verdict"].value_counts().unstack(fill_value=0)
    for v in _V:
        if v not in g:
            g[v] = 0
    g = g[list(_V)].reset_index()
    g["judged"] = g["pass"] + g["fail"] + g["error"]
    g["pass_rate"] = [p / j if j else math.nan for p, j in zip(g["pass"], g["judged"])]
    rows, evs = _row_order(by, g[by]), _evaluator_order(g["evaluator"])
    g["_r"] = g[by].map({v: i for i, v in enumerate(rows)})
    g["_e"] = g["evaluator"].map({v: i for i, v in enumerate(evs)})
    return g.sort_values(["_r", "_e"]).drop(columns=["_r", "_e"]).reset_index(drop=True)[cols]


def _cell(r) -> str:
    j = int(r["judged"])
    s = f"{r['pass_rate']:.2f} ({int(r['pass'])}/{j})" if j else "-"
    if r["unsupported"]:
        s += f" u{int(r['unsupported'])}"
    if r["skipped"]:
        s += f" s{int(r['skipped'])}"
    return s


def pass_rate_matrix(df: pd.DataFrame, by: str = "law", counts: bool = False) -> pd.DataFrame:
    """``by`` (``"law"`` or ``"family"``, or any record column) x evaluator.

    Cells are ``passes / (passes + fails + errors)`` as floats (NaN where nothing was
    judged); with ``counts=True`` strings such as ``"0.94 (15/16) u4"``: the rate, passes over
    judged verdicts, ``uN`` for N unsupported verdicts (never counted as passes) and ``sN``
    for N skipped ones (operands that could not be made).
    """
    c = verdict_counts(df, by)
    if len(c) == 0:
        return pd.DataFrame()
    c = c.assign(cell=[_cell(r) for _, r in c.iterrows()]) if counts else c
    m = c.pivot(index=by, columns="evaluator", values="cell" if counts else "pass_rate")
    m = m.reindex(index=_row_order(by, c[by]), columns=_evaluator_order(c["evaluator"]))
    if counts:
        m = m.fillna("")
    m.index.name, m.columns.name = by, None
    return m


def _with_topology(df: pd.DataFrame) -> pd.DataFrame:
    """The records of families that test a Table 5 topology, with a ``topology`` column,
    without the verdicts that say nothing of the operands: ``unsupported`` because a side of
    the law is unbounded whatever the operands (``P ∪ P^c``, De Morgan) for an evaluator
    without complements."""
    df = identity_records(df).copy()
    fam_topo = {f.name: f.topology for f in FAMILIES.values()}
    if "topology" in df:
        df["topology"] = df["topology"].where(df["topology"].notna(),
                                              df["family"].map(fam_topo))
    else:
        df["topology"] = df["family"].map(fam_topo)
    law_ub = {k: law.unbounded_on_bounded for k, law in LAWS.items()}
    ub = df["law"].map(law_ub).fillna(False).astype(bool)
    kind = df["unsupported_kind"] if "unsupported_kind" in df else pd.Series("tree", df.index)
    by_law = (df["verdict"] == "unsupported") & ub & (kind.fillna("tree") != "operands")
    return df[df["topology"].notna() & ~by_law]


def topology_counts(df: pd.DataFrame) -> pd.DataFrame:
    """:func:`verdict_counts` by Table 5 topology, with the derived ``cell`` value."""
    c = verdict_counts(_with_topology(df), "topology")
    c["cell"] = [_topology_cell(r) for _, r in c.iterrows()]
    return c


def _topology_cell(r) -> str:
    if r["fail"] + r["error"] > 0:
        return "NO1"
    if r["unsupported"] > 0:
        return "NO2"
    if r["pass"] > 0:
        return "YES"
    return ""


def topology_table(df: pd.DataFrame) -> pd.DataFrame:
    """Barki 2015 Table 5 layout: the 8 topology rows x evaluators, cells YES / NO1 / NO2
    (empty: not tested). NO1 -- accepted but a computation failed (a fail or an error);
    NO2 -- rejected (unsupported) and none failed; YES -- every verdict passed."""
    c = topology_counts(df)
    evs = _evaluator_order(c["evaluator"]) if len(c) else []
    t = pd.DataFrame("", index=list(TOPOLOGY_ROWS), columns=evs)
    for _, r in c.iterrows():
        t.loc[r["topology"], r["evaluator"]] = r["cell"]
    t.index.name = "topology"
    return t


# ---------------------------------------------------------------- text and files
def to_markdown(t: pd.DataFrame, float_format: str = "{:.3f}") -> str:
    """A GitHub-style pipe table (no dependency on ``tabulate``)."""
    def fmt(v) -> str:
        if isinstance(v, float):
            return "" if math.isnan(v) else float_format.format(v)
        return str(v)
    head = [t.index.name or ""] + [str(c) for c in t.columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] * len(head)) + "|"]
    for idx, row in t.iterrows():
        lines.append("| " + " | ".join([str(idx)] + [fmt(v) for v in row]) + " |")
    return "\n".join(lines)


def _totals(df: pd.DataFrame) -> str:
    df = identity_records(df)
    if len(df) == 0:
        return "no identity verdicts"
    vc = df["verdict"].value_counts()
    return ", ".join(f"{int(vc.get(v, 0))} {v}" for v in _V if vc.get(v, 0)) + \
        f" ({len(df)} verdicts)"


def format_summary(df: pd.DataFrame) -> str:
    """The matrices and the topology table as text, for the terminal."""
    df = identity_records(df)
    if len(df) == 0:
        return "no identity verdicts"
    parts = [f"Identity verdicts: {_totals(df)}",
             "cells: pass rate (passes/judged); uN = N unsupported, sN = N skipped (neither "
             "counted)", ""]
    def short(t: pd.DataFrame) -> pd.DataFrame:
        # an evaluator named by path (tests.wrong_evaluators:DropFace) shown by its class
        return t.rename(columns=lambda c: str(c).rsplit(":", 1)[-1])

    with pd.option_context("display.width", 200, "display.max_columns", 50,
                           "display.max_rows", 200):
        for by in ("law", "family"):
            parts += [f"Pass rate, {by} x evaluator:",
                      short(pass_rate_matrix(df, by, counts=True)).to_string(), ""]
        topo = topology_table(df)
        parts.append("Topology (Barki 2015 Table 5 layout; YES, NO1 accepted but failed, "
                     "NO2 rejected):")
        parts.append(short(topo).to_string() if len(topo.columns)
                     else "  (no family of Table 5 in these verdicts)")
    return "\n".join(parts)


def write_summary(df: pd.DataFrame, out: str | Path) -> dict[str, Path]:
    """Write the tables next to the results file ``out``: ``<stem>.pass_rate_law.csv``,
    ``<stem>.pass_rate_family.csv``, ``<stem>.topology.csv``, ``<stem>.verdict_counts.csv``
    and all of them in ``<stem>.summary.md``. Returns the paths by kind."""
    out = Path(out)
    stem = out.with_suffix("")
    df = identity_records(df)
    written: dict[str, Path] = {}
    md = [f"# Boolean identities: {out.name}", "", _totals(df), "",
          "Cells: pass rate = passes / (passes + fails + errors); (passes/judged); uN = N "
          "unsupported verdicts, never counted as passes.", ""]
    for by in ("law", "family"):
        p = Path(f"{stem}.pass_rate_{by}.csv")
        pass_rate_matrix(df, by).to_csv(p)
        written[f"pass_rate_{by}"] = p
        md += [f"## Pass rate, {by} x evaluator", "",
               to_markdown(pass_rate_matrix(df, by, counts=True)), ""]
    t = topology_table(df)
    p = Path(f"{stem}.topology.csv")
    t.to_csv(p)
    written["topology"] = p
    md += ["## Topology (Barki 2015 Table 5 layout)", "",
           "YES: every verdict passed; NO1: operands accepted but a computation failed; "
           "NO2: operands rejected (unsupported).", "", to_markdown(t), ""]
    p = Path(f"{stem}.verdict_counts.csv")
    pd.concat([verdict_counts(df, "law").assign(by="law").rename(columns={"law": "key"}),
               verdict_counts(df, "family").assign(by="family").rename(columns={"family": "key"}),
               topology_counts(df).assign(by="topology").rename(columns={"topology": "key"})],
              ignore_index=True).to_csv(p, index=False)
    written["verdict_counts"] = p
    p = Path(f"{stem}.summary.md")
    p.write_text("\n".join(md) + "\n")
    written["markdown"] = p
    return written
