"""Case specs: ``"name:key=value,key=value"``, the text that names a benchmark case.

Parsed and written here, apart from the cases themselves (:mod:`csgbench.cases.registry`), so that
what only reads records (the report) never needs the case library.
"""
from __future__ import annotations

from typing import Any

__all__ = ["parse_spec", "format_spec"]


def parse_spec(spec: str) -> tuple[str, dict[str, str]]:
    """``"ring_spheres:n=20,op=union"`` -> ``("ring_spheres", {"n": "20", "op": "union"})``."""
    name, _, rest = spec.partition(":")
    params: dict[str, str] = {}
    if rest.strip():
        for part in _split_params(rest):
            key, eq, val = part.partition("=")
            if not eq:
                raise ValueError(f"case spec {spec!r}: {part!r} is not key=value")
            params[key.strip()] = val.strip()
    return name.strip(), params


def _split_params(rest: str) -> list[str]:
    """Split on commas that are not inside parentheses or quotes (tree values contain both)."""
    parts, depth, quote, cur = [], 0, False, []
    for ch in rest:
        if ch == "'":
            quote = not quote
        elif not quote and ch == "(":
            depth += 1
        elif not quote and ch == ")":
            depth -= 1
        if ch == "," and depth == 0 and not quote:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p for p in parts if p.strip()]


def format_spec(name: str, params: dict[str, Any]) -> str:
    if not params:
        return name
    return name + ":" + ",".join(f"{k}={_fmt(v)}" for k, v in params.items())


def _fmt(v: Any) -> str:
    if isinstance(v, float) and v.is_integer():
        return repr(v)
    return str(v)
