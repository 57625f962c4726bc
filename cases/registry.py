"""Cases as plug-in components: a name, typed parameters with defaults, and ``build``.

A case spec on the command line is ``name:key=value,key=value`` (``name`` alone takes the
defaults). A case that cannot be built here (a missing model file, say) raises :class:`Skip`
with the reason; the harness records it as skipped and goes on.

To add a case, write a module in ``cases/`` with a subclass of :class:`Case` decorated with
:func:`register`, and import the module in ``cases/__init__.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from csgbench.harness.case_spec import format_spec, parse_spec  # noqa: F401 (the cases' names)
from csgbench.harness.tree import Node, format_tree, primitives

from .models import find_model
from .skip import Skip

__all__ = ["Case", "CaseInstance", "Skip", "register", "CASES", "build_case", "parse_spec",
           "format_spec", "case_names"]


@dataclass
class CaseInstance:
    """A built case: the tree with its meshes, and what Sheng's Table 1 reports of it."""
    name: str
    params: dict[str, Any]
    tree: Node
    description: str = ""
    warnings: list[str] = field(default_factory=list)
    #: the known exact result ``(V, F)``, when the case has one (P op P is P itself): runs
    #: are then checked against it triangle for triangle (``exact_match`` in the record)
    exact_result: tuple | None = None
    #: facts about the built case recorded beside its params but not part of its spec
    #: (e.g. how many leaves of an OpenSCAD program the openscad program rendered)
    facts: dict[str, Any] = field(default_factory=dict)

    @property
    def spec(self) -> str:
        return format_spec(self.name, self.params)

    @property
    def stats(self) -> dict[str, int]:
        faces = [p.n_faces for p in primitives(self.tree)]
        return {
            "n_primitives": len(faces),
            "faces_total": int(sum(faces)),
            "faces_min": int(min(faces)) if faces else 0,
            "faces_max": int(max(faces)) if faces else 0,
        }

    @property
    def tree_text(self) -> str:
        return format_tree(self.tree)


class Case:
    """Base class for a case.

    ``params`` maps each parameter name to ``(default, converter, help)``; the converter turns
    the text of the spec into the value (``int``, ``float``, ``str``...).
    """
    name: str = "?"
    description: str = ""
    params: dict[str, tuple[Any, Callable[[str], Any], str]] = {}
    #: whether built instances carry ``exact_result`` (so the runner builds the case in the
    #: parent to check each output against it; other cases are only built in workers)
    has_exact_result: bool = False

    def build(self, **params: Any) -> CaseInstance:
        raise NotImplementedError

    def input_files(self, **params: Any) -> list[Path]:
        """The files a build with ``params`` reads (their contents are part of the resume
        key): by default the real models named by string parameters."""
        found = (find_model(v) for v in params.values() if isinstance(v, str) and v)
        return [p for p in found if p is not None]

    def resolve(self, given: dict[str, str]) -> dict[str, Any]:
        unknown = set(given) - set(self.params)
        if unknown:
            raise ValueError(f"case {self.name!r} has no parameter(s) {', '.join(sorted(unknown))}; "
                             f"it takes {', '.join(self.params) or 'none'}")
        out = {}
        for key, (default, conv, _) in self.params.items():
            if key in given:
                try:
                    out[key] = conv(given[key])
                except Exception as exc:
                    raise ValueError(f"case {self.name!r}: bad value {given[key]!r} for {key}: {exc}") from exc
            else:
                out[key] = default
        return out


CASES: dict[str, Case] = {}


def register(cls: type[Case]) -> type[Case]:
    CASES[cls.name] = cls()
    return cls


def case_names() -> list[str]:
    return list(CASES)


def case_has_exact_result(spec: str) -> bool:
    """Whether the case of ``spec`` knows its exact result (see :attr:`Case.has_exact_result`)."""
    name, _ = parse_spec(spec)
    return bool(name in CASES and CASES[name].has_exact_result)


def case_input_files(spec: str) -> list[Path]:
    """The files the case of ``spec`` reads (see :meth:`Case.input_files`)."""
    name, given = parse_spec(spec)
    case = CASES[name]
    return case.input_files(**case.resolve(given))


def build_case(spec: str) -> CaseInstance:
    """Build a case from its spec. Raises KeyError (unknown case), ValueError (bad parameter)
    or :class:`Skip`."""
    name, given = parse_spec(spec)
    if name not in CASES:
        raise KeyError(f"unknown case {name!r}; known: {', '.join(CASES)}")
    case = CASES[name]
    params = case.resolve(given)
    inst = case.build(**params)
    inst.name, inst.params = name, params
    return inst


def as_float64(V) -> np.ndarray:
    return np.ascontiguousarray(V, dtype=np.float64)
