"""The trueform baseline: one ``CsgGraph`` (the arrangement of all primitives) per tree.

trueform builds the arrangement of N meshes once and answers a Boolean expression over them
(``tf.op(i)`` leaves, ``|`` ``&`` ``-`` ``~``) as a query on it, so the whole tree — n-ary
nodes and complements included — is one pass. With ``tolerance=0`` (its default) no input
vertex moves: its documentation calls the Booleans exact; the output coordinates are
doubles. trueform's licence (PolyForm Noncommercial 1.0.0) is not ours: it is an optional
extra (``pip install -e '.[trueform]'``), and this evaluator is ``unavailable`` without it.

The result mesh of an unbounded expression is the inward-facing boundary of its bounded
complement, and all of space is an empty mesh; whether the set is unbounded follows from the
tree alone, since every primitive is a bounded solid (:func:`csgbench.harness.complements.is_unbounded`).
trueform runs on a TBB pool with no thread setting in its Python API; it is sized by the
CPUs the worker may use.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from csgbench.harness.complements import is_unbounded
from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result, Unavailable
from csgbench.harness.program import distinct_primitives
from csgbench.harness.tree import Complement, Difference, Intersection, Node, Primitive, Union

from ._tree_ops import (check_bound, package_version, remove_unreferenced, require,
                        require_attributes, worker_cpus)

__all__ = ["Trueform", "expression"]

_WHO = "trueform"


@dataclass
class _Prepared:
    graph_input: list[Any]                 # one tf.Mesh per distinct primitive
    expr: Any                              # the tf.Expr of the tree
    unbounded: bool
    counters: dict = field(default_factory=dict)


def expression(tf: Any, tree: Node, index: dict[int, int]) -> Any:
    """The trueform expression of ``tree``; ``index`` maps ``id(leaf)`` to its operand."""
    if isinstance(tree, Primitive):
        return tf.op(index[id(tree)])
    if isinstance(tree, Complement):
        return ~expression(tf, tree.child, index)
    kids = [expression(tf, c, index) for c in tree.children]
    acc = kids[0]
    for k in kids[1:]:
        if isinstance(tree, Union):
            acc = acc | k
        elif isinstance(tree, Intersection):
            acc = acc & k
        elif isinstance(tree, Difference):
            acc = acc - k
        else:
            raise TypeError(f"not a tree node: {type(tree).__name__}")
    return acc


class Trueform(Evaluator):
    """trueform's ``CsgGraph``: the arrangement of every primitive, queried with the tree."""

    name = "trueform"
    # Measured (tests/test_baselines_peers.py): a primitive with a non-manifold edge gives the
    # right union and intersection; an inside-out primitive is not read as the unbounded set
    # it denotes (trueform takes "closed meshes" as solids), so unbounded_input is False.
    capabilities = Capabilities(nary=True, complement=True, unbounded_input=False,
                                nonmanifold_input=True, exact=True, threads=False)
    description = ("trueform CsgGraph: one arrangement of all primitives, the tree as one "
                   "expression (complements native); exact, doubles out (non-commercial "
                   "licence, optional extra)")

    def version(self) -> str:
        return package_version("trueform")

    def check_available(self) -> None:
        try:
            require_attributes("trueform", ("CsgGraph", "Mesh", "op"), _WHO, "trueform")
        except Unavailable as exc:
            raise Unavailable(f"{exc}; trueform is an optional extra (non-commercial "
                              f"licence): `make build TRUEFORM=1` installs it") from exc

    def prepare(self, tree: Node, threads: int | None = None) -> _Prepared:
        """One ``tf.Mesh`` per distinct primitive and the expression of the tree."""
        tf = require("trueform", _WHO)
        check_bound(tree, _WHO)
        prims, index = distinct_primitives(tree)
        meshes = []
        for k, p in enumerate(prims):
            try:
                meshes.append(tf.Mesh(np.ascontiguousarray(p.F, dtype=np.int64),
                                      np.ascontiguousarray(p.V, dtype=np.float64)))
            except Exception as exc:
                raise EvaluationError(f"{_WHO}: primitive {k} {p.name!r} rejected: "
                                      f"{type(exc).__name__}: {exc}") from exc
        return _Prepared(meshes, expression(tf, tree, index), is_unbounded(tree),
                         {"primitives": len(prims)})

    def compute(self, prepared: _Prepared) -> tuple[np.ndarray, np.ndarray, _Prepared]:
        tf = require("trueform", _WHO)
        try:
            graph = tf.CsgGraph(prepared.graph_input)
            F, V = graph.mesh(prepared.expr)
        except MemoryError:
            raise
        except Exception as exc:  # trueform raises ValueError / RuntimeError with its reason
            raise EvaluationError(f"{_WHO}: {type(exc).__name__}: {exc}") from exc
        return np.asarray(V), np.asarray(F), prepared

    def finish(self, computed: tuple[np.ndarray, np.ndarray, _Prepared]) -> Result:
        V, F, prepared = computed
        V, F = remove_unreferenced(V, F)
        return Result(V=V, F=F, unbounded=prepared.unbounded, counters=prepared.counters,
                      threads=worker_cpus(),
                      notes="one arrangement for the whole tree; TBB pool sized by the "
                            "worker's CPUs")
