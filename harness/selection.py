"""Reading the user's selections from the command line, once, before any work: names
(``"all"``, ``"a,b"`` or a list of such), evaluator names and output paths (case specs are
checked by :func:`csgbench.harness.runner.canonical_case_spec`, which raises the same error).

Every reader raises :class:`UsageError` with one line saying what is wrong and what is
accepted; the CLI prints it and exits with code 2.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

from .names import split_names

__all__ = ["UsageError", "split_names", "select_evaluators", "check_out_path"]


class UsageError(ValueError):
    """A user error in the command line (a name, a spec, a path): one line, exit code 2."""


def select_evaluators(spec: str | Iterable[str] | None, what: str = "evaluator") -> list[str]:
    """The evaluator names of ``spec`` (``None`` or ``"all"``: every registered one), in order,
    without repeats. A name is a registry name, a variant's (``ncsg-1t``; never in "all") or
    a ``module:Class`` path (tests plug in
    evaluators so). Raises :class:`UsageError` for an unknown name or an empty selection."""
    from .registry import VARIANTS, evaluator_names
    known = evaluator_names()
    out: list[str] = []
    for part in split_names(["all"] if spec is None else spec):
        if part == "all":
            names = known
        elif part in known or part in VARIANTS or (":" in part and all(part.partition(":")[::2])):
            names = [part]
        else:
            raise UsageError(f"unknown {what} {part!r}; known: {', '.join(known)} (or 'all')")
        out.extend(n for n in names if n not in out)
    if not out:
        raise UsageError(f"no {what} given; known: {', '.join(known)}")
    return out


def check_out_path(path: str | os.PathLike) -> Path:
    """``path`` as a results file that can be appended to (its folder is created), or
    :class:`UsageError` saying why not."""
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"--out {str(p)!r} is a folder, not a results file")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with open(p, "a", encoding="utf-8"):
            pass
    except OSError as exc:
        raise UsageError(f"--out {str(p)!r} cannot be written: {exc.strerror or exc}") from None
    return p
