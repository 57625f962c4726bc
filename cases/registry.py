"""Cases as plug-in components: a name, typed parameters with defaults, and ``build``.

A case spec on the command line is ``name:key=value,key=value`` (``name`` alone takes the
defaults). A case that cannot be built here (a missing model file, say) raises :class:`Skip`
with the reason; the harness records it as skipped and goes on.

To add a case, write a module in ``cases/`` with its builder decorated with :func:`case`
(the case's name, description and parameters), and import the module in ``cases/__init__.py``.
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

__all__ = ["Case", "CaseInstance", "Skip", "case", "built", "CASES", "build_case", "parse_spec",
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


def built(tree: Node, warnings=(), **extra: Any) -> CaseInstance:
    """What a builder returns when it has more to say than its tree: ``warnings`` and
    :class:`CaseInstance`'s other fields (``exact_result``, ``facts``, a ``description`` of
    its own); the case fills in its name, parameters and (by default) description."""
    return CaseInstance("", {}, tree, warnings=list(warnings), **extra)


#: a parameter: ``(default, converter, help)``; the converter turns the text of the spec into
#: the value (``int``, ``float``, ``str``, :mod:`.converters`) and refuses bad ones
Param = tuple[Any, Callable[[str], Any], str]


@dataclass(frozen=True)
class Case:
    """A registered case: its name, description, parameters and the builder that turns the
    resolved parameters (as keyword arguments) into its tree or a :func:`built` instance."""
    name: str
    description: str
    params: dict[str, Param]
    builder: Callable[..., Node | CaseInstance]
    #: whether built instances carry ``exact_result`` (so the runner builds the case in the
    #: parent to check each output against it; other cases are only built in workers)
    has_exact_result: bool = False
    #: the files a build with given parameters reads, when not just the real models named by
    #: its string parameters (their contents are part of the resume key)
    files_read: Callable[..., list[Path]] | None = None

    def build(self, **params: Any) -> CaseInstance:
        out = self.builder(**params)
        inst = out if isinstance(out, CaseInstance) else CaseInstance(self.name, {}, out)
        inst.name, inst.params = self.name, dict(params)
        inst.description = inst.description or self.description
        return inst

    def input_files(self, **params: Any) -> list[Path]:
        """The files a build with ``params`` reads: by default the real models named by string
        parameters."""
        if self.files_read is not None:
            return self.files_read(**params)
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


def case(name: str, description: str, params: dict[str, Param] | None = None, *,
         has_exact_result: bool = False,
         files_read: Callable[..., list[Path]] | None = None) -> Callable:
    """Register the decorated builder as the case ``name`` (see :class:`Case`)."""
    def register(builder: Callable[..., Node | CaseInstance]) -> Callable:
        if name in CASES:
            raise ValueError(f"case {name!r} is registered twice")
        CASES[name] = Case(name, description, dict(params or {}), builder, has_exact_result,
                           files_read)
        return builder
    return register


def case_names() -> list[str]:
    return list(CASES)


def case_has_exact_result(spec: str) -> bool:
    """Whether the case of ``spec`` knows its exact result (see :attr:`Case.has_exact_result`)."""
    name, _ = parse_spec(spec)
    return bool(name in CASES and CASES[name].has_exact_result)


def case_input_files(spec: str) -> list[Path]:
    """The files the case of ``spec`` reads (see :meth:`Case.input_files`)."""
    name, given = parse_spec(spec)
    known = CASES[name]
    return known.input_files(**known.resolve(given))


def build_case(spec: str) -> CaseInstance:
    """Build a case from its spec. Raises KeyError (unknown case), ValueError (bad parameter)
    or :class:`Skip`."""
    name, given = parse_spec(spec)
    if name not in CASES:
        raise KeyError(f"unknown case {name!r}; known: {', '.join(CASES)}")
    known = CASES[name]
    return known.build(**known.resolve(given))


def as_float64(V) -> np.ndarray:
    return np.ascontiguousarray(V, dtype=np.float64)
