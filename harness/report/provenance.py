"""Where the numbers come from: machines, library versions, commits, dates, commands."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from html import escape
from pathlib import Path


from .load import ReportData

__all__ = ["Provenance", "collect_provenance", "provenance_html", "provenance_markdown",
           "mixed_versions"]


@dataclass
class Provenance:
    """What the records say about how they were made.

    Attributes
    ----------
    machines : list of dict
        Each distinct ``machine`` of the records.
    libs : dict
        Library -> sorted distinct versions (from the records' ``libs``).
    evaluators : dict
        Evaluator -> sorted distinct ``evaluator_version``.
    commits : dict
        ``git_commit`` -> number of records.
    first, last : str or None
        Earliest and latest ``timestamp``.
    commands : list of str
        The commands that produced the results and the report (given by the caller).
    sources : dict
        Results file -> number of records read.
    """
    machines: list[dict] = field(default_factory=list)
    libs: dict[str, list[str]] = field(default_factory=dict)
    evaluators: dict[str, list[str]] = field(default_factory=dict)
    commits: dict[str, int] = field(default_factory=dict)
    first: str | None = None
    last: str | None = None
    commands: list[str] = field(default_factory=list)
    sources: dict[str, int] = field(default_factory=dict)


def collect_provenance(data: ReportData, commands: list[str] | None = None) -> Provenance:
    """Gather the provenance fields of every record (runs and identity tests)."""
    records = data.all_records
    prov = Provenance(commands=list(commands or []), sources=dict(data.n_records))
    if records.empty:
        return prov
    seen = set()
    for rec in records.to_dict("records"):
        m = rec.get("machine")
        if isinstance(m, dict):
            key = json.dumps(m, sort_keys=True, default=str)
            if key not in seen:
                seen.add(key)
                prov.machines.append(m)
        libs = rec.get("libs")
        if isinstance(libs, dict):
            for lib, ver in libs.items():
                prov.libs.setdefault(str(lib), [])
                if str(ver) not in prov.libs[str(lib)]:
                    prov.libs[str(lib)].append(str(ver))
        ev, ver = rec.get("evaluator"), rec.get("evaluator_version")
        if isinstance(ev, str) and isinstance(ver, str) and ver:
            prov.evaluators.setdefault(ev, [])
            if ver not in prov.evaluators[ev]:
                prov.evaluators[ev].append(ver)
        commit = rec.get("git_commit")
        if isinstance(commit, str) and commit:
            prov.commits[commit] = prov.commits.get(commit, 0) + 1
    if "timestamp" in records:
        stamps = sorted(str(t) for t in records["timestamp"] if isinstance(t, str) and t)
        if stamps:
            prov.first, prov.last = stamps[0], stamps[-1]
    prov.libs = {k: sorted(v) for k, v in sorted(prov.libs.items())}
    prov.evaluators = {k: sorted(v) for k, v in prov.evaluators.items()}
    return prov


def mixed_versions(prov: Provenance) -> dict[str, list[str]]:
    """Evaluator -> its versions, for each evaluator whose records come from more than one
    version of its library (a table mixing them compares different software)."""
    return {ev: vers for ev, vers in prov.evaluators.items() if len(vers) > 1}


def _version_warning(prov: Provenance) -> str | None:
    mixed = mixed_versions(prov)
    if not mixed:
        return None
    return ("The records come from more than one version of an evaluator's library: "
            + "; ".join(f"{ev} {', '.join(v)}" for ev, v in mixed.items())
            + ". Figures of different versions are not comparable.")


def _kv(items: list[tuple[str, str]]) -> str:
    return '<dl class="kv">' + "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>"
                                       for k, v in items) + "</dl>"


def _versions(versions: dict[str, list[str]]) -> str:
    return " · ".join(f"{k} {', '.join(v)}" for k, v in versions.items()) or "not recorded"


def provenance_html(prov: Provenance) -> str:
    """The header of the page."""
    machines = [", ".join(f"{k}: {v}" for k, v in m.items()) for m in prov.machines] or ["not recorded"]
    commits = [f"{c} ({n} records)" for c, n in prov.commits.items()] or ["not recorded"]
    items = [("Date", f"{prov.first} – {prov.last}" if prov.first else "not recorded")]
    items += [("Machine" if len(machines) == 1 else f"Machine {i + 1}", m)
              for i, m in enumerate(machines)]
    items += [("Commit", "; ".join(commits))]
    items += [("Results", "; ".join(f"{Path(p).name} ({n} records)" for p, n in prov.sources.items()))]
    items.append(("Evaluators", _versions(prov.evaluators)))
    items.append(("Libraries", _versions(prov.libs)))
    html = ["<div>", _kv(items)]
    if len(prov.machines) > 1 or len(prov.commits) > 1:
        html.append('<p class="caption"><b>The records come from more than one machine or '
                    'commit; compare within one only.</b></p>')
    warning = _version_warning(prov)
    if warning:
        html.append(f'<p class="caption warning"><b>Warning: {escape(warning)}</b></p>')
    html.append("<h3>Commands</h3>")
    html.append("<pre>" + escape("\n".join(prov.commands) or "not given") + "</pre>")
    html.append("</div>")
    return "\n".join(html)


def provenance_markdown(prov: Provenance) -> str:
    lines = [f"- Date: {prov.first} – {prov.last}" if prov.first else "- Date: not recorded"]
    for m in prov.machines or [{}]:
        lines.append("- Machine: " + (", ".join(f"{k}: {v}" for k, v in m.items()) or "not recorded"))
    lines.append("- Commit: " + ("; ".join(f"{c} ({n} records)" for c, n in prov.commits.items())
                                 or "not recorded"))
    lines.append("- Evaluators: " + _versions(prov.evaluators))
    lines.append("- Libraries: " + _versions(prov.libs))
    warning = _version_warning(prov)
    if warning:
        lines += ["", f"**Warning:** {warning}"]
    if prov.commands:
        lines += ["", "```", *prov.commands, "```"]
    return "\n".join(lines) + "\n"

