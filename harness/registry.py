"""The registry of evaluators, by name.

Each entry is a ``"module:Class"`` path imported only when the evaluator is asked for, so a
missing library is a reported state, never an import crash. Any ``"module:Class"`` string is
also accepted as a name, which is how tests plug in deliberately bad evaluators.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

from .evaluator import Evaluator, Unavailable

__all__ = ["EVALUATORS", "VARIANTS", "get_evaluator", "evaluator_names", "EvaluatorInfo", "describe"]

# Order matters: it is the order of columns in tables, and the reference preference follows
# csgbench.harness.reference.REFERENCE_ORDER.
EVALUATORS: dict[str, str] = {
    "ncsg": "csgbench.evaluator.adapter:Ncsg",
    "manifold3d": "csgbench.baselines.manifold:Manifold3d",
    "libigl": "csgbench.baselines.libigl:Libigl",
    "libigl-nary": "csgbench.baselines.libigl_nary:LibiglNary",
    "cgal-nef": "csgbench.baselines.cgal_nef:CgalNef",
    "cgal-corefine": "csgbench.baselines.cgal_corefine:CgalCorefine",
    "kigumi": "csgbench.baselines.kigumi:Kigumi",
    "meshlib": "csgbench.baselines.meshlib:Meshlib",
    "trueform": "csgbench.baselines.trueform:Trueform",
    "openscad": "csgbench.baselines.openscad:Openscad",
}

# Variants of a registered evaluator with an option set (named by the record's evaluator
# field): accepted by name, but not columns of their own and not part of "all".
VARIANTS: dict[str, str] = {
    "ncsg-strict": "csgbench.evaluator.adapter:NcsgStrict",  # refuses self-intersecting primitives
    "ncsg-1t": "csgbench.evaluator.single_thread:NcsgOneThread",  # threads=1 whatever --threads says
}


def evaluator_names() -> list[str]:
    return list(EVALUATORS)


def _load(path: str) -> type[Evaluator]:
    mod, _, cls = path.partition(":")
    if not cls:
        raise KeyError(f"unknown evaluator {path!r}; known: {', '.join(EVALUATORS)}")
    return getattr(importlib.import_module(mod), cls)


def get_evaluator(name: str) -> Evaluator:
    """An evaluator instance by registry name or ``module:Class`` path.

    Raises KeyError for an unknown name; :class:`Unavailable` when its module cannot be
    imported (the library itself is checked by ``check_available``).
    """
    path = EVALUATORS.get(name) or VARIANTS.get(name, name)
    try:
        cls = _load(path)
    except KeyError:
        raise
    except Exception as exc:  # ImportError, or a broken extension module
        raise Unavailable(f"{name}: cannot import {path}: {type(exc).__name__}: {exc}") from exc
    ev = cls()
    if name not in EVALUATORS:
        ev.name = getattr(ev, "name", name) or name
    return ev


@dataclass
class EvaluatorInfo:
    name: str
    available: bool
    reason: str
    version: str
    capabilities: dict
    description: str


def describe(name: str) -> EvaluatorInfo:
    """Availability, version and capabilities of one evaluator, never raising."""
    try:
        ev = get_evaluator(name)
        ev.check_available()
        return EvaluatorInfo(name, True, "", ev.version(), ev.capabilities.as_dict(), ev.description)
    except Unavailable as exc:
        caps: dict = {}
        try:
            caps = _load(EVALUATORS.get(name, name)).capabilities.as_dict()
        except Exception:
            pass
        return EvaluatorInfo(name, False, str(exc), "", caps, "")


def describe_all() -> list[dict]:
    """:func:`describe` for every registered evaluator, as dicts (run in a worker by the CLI)."""
    from dataclasses import asdict
    return [asdict(describe(n)) for n in EVALUATORS]
