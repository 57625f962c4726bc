"""Reading a selection of names from the command line: ``"all"``, ``"a,b"`` or a list of such."""
from __future__ import annotations

from typing import Iterable

__all__ = ["split_names"]


def split_names(spec: str | Iterable[str]) -> list[str]:
    """The names of a comma-separated string, or of a list of such strings, in order, stripped,
    empty ones dropped (``"all"`` is returned as a name; the caller expands it)."""
    parts = [spec] if isinstance(spec, str) else list(spec)
    return [n.strip() for part in parts for n in str(part).split(",") if n.strip()]
