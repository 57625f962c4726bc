"""Selections of names from the command line: ``"all"``, ``"a,b"`` or a list of such strings."""
from __future__ import annotations

from typing import Iterable

__all__ = ["split_names", "select_names"]


def split_names(spec: str | Iterable[str]) -> list[str]:
    """The names of a comma-separated string, or of a list of such strings, in order, stripped,
    empty ones dropped (``"all"`` is returned as a name; the caller expands it)."""
    parts = [spec] if isinstance(spec, str) else list(spec)
    return [n.strip() for part in parts for n in str(part).split(",") if n.strip()]


def select_names(spec: str | Iterable[str] | None, known: Iterable[str], what: str,
                 groups: dict[str, list[str]] | None = None) -> list[str]:
    """The names of ``spec`` among ``known``, in ``known``'s order (``None`` or ``"all"``:
    every one); a name of ``groups`` selects its members. Raises ``KeyError`` for an unknown
    name, listing the known ones."""
    known = list(known)
    if spec is None:
        return known
    groups = groups or {}
    want: set[str] = set()
    for name in split_names(spec):
        if name == "all":
            want |= set(known)
        elif name in known:
            want.add(name)
        elif name in groups:
            want |= set(groups[name])
        else:
            also = f" (or a group: {', '.join(groups)}, or all)" if groups else " (or all)"
            raise KeyError(f"unknown {what} {name!r}; known: {', '.join(known)}{also}")
    return [n for n in known if n in want]
