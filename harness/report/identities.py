"""Pass rates of the Boolean-identity tests (Barki et al. Table 3 laws): law × evaluator and
family × evaluator."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import pandas as pd

from .aggregate import NOT_RUN
from .context import Context
from .published import published_table
from .style import evaluator_order
from .table import Table

__all__ = ["PassRate", "pass_rates", "identity_tables", "law_order"]


@dataclass(frozen=True)
class PassRate:
    """Verdict counts of one (law or family, evaluator)."""
    passed: int = 0
    failed: int = 0       # verdict fail
    errors: int = 0       # verdict error (a side could not be evaluated)
    unsupported: int = 0

    @property
    def decided(self) -> int:
        return self.passed + self.failed + self.errors

    @property
    def total(self) -> int:
        return self.decided + self.unsupported

    @property
    def rate(self) -> float | None:
        """Passed over the tests that were evaluated (unsupported ones excluded)."""
        return self.passed / self.decided if self.decided else None

    def text(self) -> str:
        if self.total == 0:
            return NOT_RUN
        if self.decided == 0:
            return f"unsupported ({self.unsupported})"
        text = f"{100 * self.rate:.0f}% ({self.passed}/{self.decided})"
        extras = []
        if self.errors:
            extras.append(f"{self.errors} error")
        if self.unsupported:
            extras.append(f"{self.unsupported} unsupported")
        return text + (f"; {', '.join(extras)}" if extras else "")


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def law_order(laws) -> list[str]:
    """Laws in the order of Barki Table 3, others after by name."""
    known = list(published_table("barki2015_table3_identities")["law"])
    rank = {law: i for i, law in enumerate(known)}
    return sorted(set(laws), key=lambda law: (rank.get(law, len(rank)), str(law)))


def pass_rates(identities: pd.DataFrame, by: str) -> dict[tuple[str, str], PassRate]:
    """``(law or family, evaluator) -> PassRate`` of the identity records."""
    out: dict[tuple[str, str], PassRate] = {}
    if identities.empty or by not in identities or "evaluator" not in identities:
        return out
    counts: dict[tuple[str, str], Counter] = {}
    for rec in identities.to_dict("records"):
        if _missing(rec.get(by)) or _missing(rec.get("evaluator")):
            continue
        key = (str(rec[by]), str(rec["evaluator"]))
        counts.setdefault(key, Counter())[str(rec.get("verdict"))] += 1
    for key, c in counts.items():
        out[key] = PassRate(c.get("pass", 0), c.get("fail", 0), c.get("error", 0),
                            c.get("unsupported", 0))
    return out


def _matrix(ctx: Context, by: str, name: str, title: str) -> Table:
    ids = ctx.data.identities
    rates = pass_rates(ids, by)
    evaluators = evaluator_order({ev for _, ev in rates})
    if by == "law":
        identity_text = dict(published_table("barki2015_table3_identities")
                             [["law", "identity"]].itertuples(index=False))
        keys = law_order({k for k, _ in rates})
        columns = ["Law", "Identity"] + evaluators
        rows = [[k, identity_text.get(k, "")] + [rates.get((k, ev), PassRate()).text()
                                                 for ev in evaluators] for k in keys]
    else:
        keys = sorted({k for k, _ in rates})
        columns = ["Family"] + evaluators
        rows = [[k] + [rates.get((k, ev), PassRate()).text() for ev in evaluators] for k in keys]
    return Table(name=name, title=title, columns=columns, rows=rows,
                 caption=("Share of identity tests passed among those evaluated "
                          "(pass / (pass + fail + error)); unsupported tests are counted apart. "
                          "A test passes when both sides of the law agree."),
                 notes=[f"{NOT_RUN} no test of that row for that evaluator."],
                 empty_note="no identity records in the results")


def identity_tables(ctx: Context) -> list[Table]:
    return [
        _matrix(ctx, "law", "identity_laws", "Boolean identities — pass rate by law"),
        _matrix(ctx, "family", "identity_families", "Boolean identities — pass rate by family"),
    ]
