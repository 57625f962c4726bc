"""Parameter converters for case specs (the ``converter`` of ``Case.params``)."""
from __future__ import annotations

from typing import Callable

__all__ = ["choice", "flag", "in_range"]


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


def in_range(conv: Callable[[str], float], lo: float, hi: float | None = None
             ) -> Callable[[str], float]:
    """``conv`` (``int``, ``float``) accepting only values from ``lo`` to ``hi`` (inclusive;
    ``hi`` None: no upper bound)."""
    def ranged(text: str) -> float:
        value = conv(text)
        if value < lo or (hi is not None and value > hi):
            raise ValueError(f"must be in {lo}..{hi}" if hi is not None else f"must be >= {lo}")
        return value
    ranged.__name__ = f"{conv.__name__}_in_range"
    return ranged
