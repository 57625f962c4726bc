"""The libigl baseline, incremental: ``igl.copyleft.cgal.mesh_boolean`` pair by pair.

Each n-ary node is left-folded (``a + b + c`` -> ``(a + b) + c``; ``a - b - c`` ->
``(a - b) - c``). Every binary step is exact inside (CGAL's exact kernel: mesh arrangement,
winding numbers, Zhou et al. 2016) but its output is rounded to doubles before the next step,
so a deep tree accumulates one rounding per level. Complements are rewritten away first.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result, Unavailable
from csgbench.harness.program import count_primitives
from csgbench.harness.tree import Node

from ._tree_ops import bounded_tree, check_bound, fold_pairwise, package_version, require

__all__ = ["Libigl"]

_WHO = "libigl"
# fold_pairwise's operation names -> mesh_boolean's
_OPS = {"union": "union", "intersection": "intersect", "difference": "minus"}


@dataclass
class _Prepared:
    tree: Node
    counters: dict = field(default_factory=dict)


class Libigl(Evaluator):
    """libigl's ``mesh_boolean`` folded along the tree, two operands at a time."""

    name = "libigl"
    capabilities = Capabilities(nary=False, complement=False, exact=True, threads=False)
    description = ("libigl copyleft.cgal.mesh_boolean, binary and incremental (n-ary nodes "
                   "left-folded); exact arrangement per step, output rounded to double each step")

    def version(self) -> str:
        return package_version("libigl")

    def check_available(self) -> None:
        cg = require("igl.copyleft.cgal", _WHO)
        if not hasattr(cg, "mesh_boolean"):
            raise Unavailable(f"{_WHO}: igl.copyleft.cgal has no mesh_boolean")

    def prepare(self, tree: Node, threads: int | None = None) -> _Prepared:
        """Rewrite complements away (unbounded trees are Unsupported)."""
        require("igl.copyleft.cgal", _WHO)
        check_bound(tree, _WHO)
        tree = bounded_tree(tree, _WHO)
        # mesh_boolean takes each leaf's arrays as they are: nothing to convert per primitive
        return _Prepared(tree, {"primitives": count_primitives(tree)})

    def compute(self, prepared: _Prepared) -> tuple[np.ndarray, np.ndarray, dict]:
        cg = require("igl.copyleft.cgal", _WHO)

        def combine(op: str, a, b) -> tuple[np.ndarray, np.ndarray]:
            try:
                V, F, _ = cg.mesh_boolean(*a, *b, _OPS[op])
            except Exception as exc:  # libigl reports failures as exceptions
                raise EvaluationError(f"{_WHO}: mesh_boolean {_OPS[op]!r} failed: "
                                      f"{type(exc).__name__}: {exc}") from exc
            return (np.asarray(V, dtype=np.float64).reshape(-1, 3),
                    np.asarray(F, dtype=np.int64).reshape(-1, 3))

        (V, F), steps = fold_pairwise(prepared.tree, lambda p: (p.V, p.F), combine)
        return V, F, dict(prepared.counters, binary_booleans=steps)

    def finish(self, computed: tuple[np.ndarray, np.ndarray, dict]) -> Result:
        V, F, counters = computed
        return Result(V=V, F=F, unbounded=False, counters=counters, threads=None,
                      notes="exact CGAL arithmetic inside each binary step; output of every "
                            "step rounded to double")
