"""The one interface every CSG evaluator implements (our ``ncsg`` and every baseline).

An evaluator converts the tree into its library's own structures (:meth:`Evaluator.prepare`),
evaluates it (:meth:`Evaluator.compute`) and converts the result back
(:meth:`Evaluator.finish`). The harness times the three separately: ``compute`` is the
evaluation time, ``prepare`` + ``finish`` the conversion time.

A library that cannot be imported or built makes :meth:`Evaluator.check_available` raise
:class:`Unavailable`; the harness lists the evaluator as unavailable with that reason and never
crashes. A tree the evaluator cannot express (e.g. a complement for manifold3d) raises
:class:`Unsupported`.
"""
from __future__ import annotations

from dataclasses import dataclass, field, asdict
from typing import Any

import numpy as np

from .tree import Node

__all__ = ["Capabilities", "Result", "Evaluator", "Unavailable", "Unsupported", "EvaluationError",
           "InputRejected"]


class Unavailable(RuntimeError):
    """The evaluator's library cannot be imported or was not built; the message says why."""


class Unsupported(RuntimeError):
    """The evaluator cannot express this tree (a node type or an operand kind)."""


class EvaluationError(RuntimeError):
    """The library reported a failure (a status code, an exception of its own)."""


class InputRejected(EvaluationError, ValueError):
    """The library refused the input itself (its own checks); the message names the primitive
    and the defect. Recorded as ``invalid_input``, not ``fail``. (Also a ValueError: what a
    library's own input checks raise.)"""


@dataclass(frozen=True)
class Capabilities:
    """What an evaluator can take and give.

    nary : evaluates n-ary nodes (or the whole tree) in one pass, not pair by pair.
    complement : complement nodes and unbounded results are supported.
    unbounded_input : an inside-out closed primitive is accepted as the unbounded set it denotes.
    nonmanifold_input : primitives with non-manifold edges or vertices are accepted.
    self_intersecting_input : a closed primitive that overlaps itself or covers space more than once is accepted as the solid where its winding number is positive.
    exact : every decision is exact for double input (output vertices may be rounded once).
    threads : the number of threads can be set (others run as the library decides;
        the harness still limits the CPUs of the worker process).
    """
    nary: bool = False
    complement: bool = False
    unbounded_input: bool = False
    nonmanifold_input: bool = False
    self_intersecting_input: bool = False
    exact: bool = False
    threads: bool = False

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class Result:
    """The output of one evaluation.

    V : (#V, 3) float64 vertices.
    F : (#F, 3) int64 triangles, oriented outward (toward the complement of the set).
    unbounded : True when the set is unbounded (its outside is inside, e.g. a complement):
        the faces then bound the complement of a bounded set. An empty mesh with
        ``unbounded=False`` is the empty set; with ``unbounded=True`` all of space.
    phases : optional phase timings in seconds (e.g. ``{"octree": .., "intersect": ..}``).
    counters : optional counters (critical cells, intersecting pairs, ...).
    threads : threads the evaluation used, when known.
    convert_s : seconds of ``compute`` spent converting into and out of the library's
        structures, for a library that converts inside its one call (the CGAL modules);
        the harness moves them from the evaluation time to the conversion time.
    """
    V: np.ndarray
    F: np.ndarray
    unbounded: bool = False
    phases: dict[str, float] = field(default_factory=dict)
    counters: dict[str, Any] = field(default_factory=dict)
    threads: int | None = None
    notes: str = ""
    convert_s: float = 0.0

    def __post_init__(self) -> None:
        self.V = np.ascontiguousarray(self.V, dtype=np.float64).reshape(-1, 3)
        self.F = np.ascontiguousarray(self.F, dtype=np.int64).reshape(-1, 3)


class Evaluator:
    """Base class. Subclasses set :attr:`name` and :attr:`capabilities` and implement
    :meth:`version`, :meth:`check_available`, :meth:`prepare`, :meth:`compute`, :meth:`finish`.

    Import the library inside the methods, not at module level, so that a missing optional
    dependency only matters when this evaluator is used.
    """
    name: str = "?"
    capabilities: Capabilities = Capabilities()
    description: str = ""

    def version(self) -> str:
        return "unknown"

    def check_available(self) -> None:
        """Raise :class:`Unavailable` with the reason when the library cannot be used."""

    def prepare(self, tree: Node, threads: int | None = None) -> Any:
        """Convert ``tree`` into the library's structures (timed as conversion)."""
        return tree

    def compute(self, prepared: Any) -> Any:
        """Evaluate (timed as the evaluation)."""
        raise NotImplementedError

    def finish(self, computed: Any) -> Result:
        """Convert the library's result into a :class:`Result` (timed as conversion)."""
        return computed

    def evaluate(self, tree: Node, threads: int | None = None) -> Result:
        return self.finish(self.compute(self.prepare(tree, threads)))
