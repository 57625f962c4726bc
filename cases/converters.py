"""Parameter converters for case specs (the ``converter`` of ``Case.params``)."""
from __future__ import annotations

from typing import Callable

__all__ = ["choice", "flag"]


def choice(*allowed: str) -> Callable[[str], str]:
    """A converter accepting only the words ``allowed``."""
    def conv(text: str) -> str:
        if text not in allowed:
            raise ValueError(f"must be one of {', '.join(allowed)}")
        return text
    conv.__name__ = "choice"
    return conv


def flag(text: str) -> int:
    """``1/true/yes/on`` -> 1, ``0/false/no/off`` -> 0 (an int, so specs read ``flip=1``)."""
    t = str(text).strip().lower()
    if t in ("1", "true", "yes", "on"):
        return 1
    if t in ("0", "false", "no", "off"):
        return 0
    raise ValueError("must be 0 or 1")
