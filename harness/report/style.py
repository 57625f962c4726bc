"""One fixed colour, marker and order per evaluator, shared by every table and figure."""
from __future__ import annotations

import hashlib
from typing import Iterable

__all__ = ["EVALUATOR_COLORS", "EVALUATOR_MARKERS", "evaluator_order", "color_of",
           "marker_of", "base_evaluator"]

# The registry's evaluators (csgbench.harness.registry.EVALUATORS), in its column order.
KNOWN_EVALUATORS = ("ncsg", "manifold3d", "libigl", "libigl-nary", "cgal-nef", "cgal-corefine",
                    "kigumi", "meshlib", "trueform", "openscad")

EVALUATOR_COLORS = {
    "ncsg": "#d62728",          # red: the evaluator under test
    "manifold3d": "#1f77b4",
    "libigl": "#2ca02c",
    "libigl-nary": "#98df8a",
    "cgal-nef": "#9467bd",
    "cgal-corefine": "#ff7f0e",
    "kigumi": "#8c564b",
    "meshlib": "#17becf",
    "trueform": "#e377c2",
    "openscad": "#f0c808",
}
EVALUATOR_MARKERS = {
    "ncsg": "o",
    "manifold3d": "s",
    "libigl": "^",
    "libigl-nary": "v",
    "cgal-nef": "D",
    "cgal-corefine": "P",
    "kigumi": "X",
    "meshlib": "*",
    "trueform": "h",
    "openscad": "8",
}
# For evaluators outside the registry (plug-ins, test doubles): picked by a hash of the name
# so that a name keeps its colour from one report to the next.
_SPARE_COLORS = ("#7f7f7f", "#bcbd22", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173")
_SPARE_MARKERS = ("<", ">", "p", "d", "H", "8", "1")


def base_evaluator(column: str) -> str:
    """The registry name of a column label (``"ncsg[t=4]"`` -> ``"ncsg"``)."""
    return column.split("[", 1)[0]


def _spare_index(name: str, n: int) -> int:
    return int(hashlib.sha1(name.encode()).hexdigest(), 16) % n


def color_of(column: str) -> str:
    """The colour of an evaluator (or of a thread variant of one) in every figure."""
    name = base_evaluator(column)
    return EVALUATOR_COLORS.get(name) or _SPARE_COLORS[_spare_index(name, len(_SPARE_COLORS))]


def marker_of(column: str) -> str:
    """The marker of an evaluator in every figure."""
    name = base_evaluator(column)
    return EVALUATOR_MARKERS.get(name) or _SPARE_MARKERS[_spare_index(name, len(_SPARE_MARKERS))]


def _registry_order() -> tuple[str, ...]:
    try:
        from csgbench.harness.registry import evaluator_names
        return tuple(evaluator_names())
    except Exception:  # the report must build even where the registry cannot be imported
        return KNOWN_EVALUATORS


def evaluator_order(columns: Iterable[str]) -> list[str]:
    """Columns sorted as the registry orders evaluators, unknown ones after, by name."""
    order = {name: i for i, name in enumerate(_registry_order())}
    uniq = sorted(set(columns))
    return sorted(uniq, key=lambda c: (order.get(base_evaluator(c), len(order)),
                                       base_evaluator(c), c))
