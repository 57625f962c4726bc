"""The CGAL Nef polyhedra baseline: ``Nef_polyhedron_3`` over the exact Epeck kernel.

The whole tree runs in one C++ call (``csgbench.baselines._cgal.nef_evaluate``): each primitive is
checked (closed 2-manifold, no degenerate or intersecting faces, bounds a volume), converted
to a Nef polyhedron, the tree is evaluated bottom-up with regularized operations (union,
intersection, difference, and the native complement, so unbounded sets are fine), and the
boundary of the result is triangulated, its vertices rounded once to doubles. The conversion
and check times measured in C++ are reported in ``phases`` and handed to the harness as
``Result.convert_s`` (subtracted from the evaluation time).
"""
from __future__ import annotations

from csgbench.harness.evaluator import Capabilities, Evaluator
from csgbench.harness.tree import Node

from ._cgal_program import CgalEvaluator, Program, flatten

__all__ = ["CgalNef"]


class CgalNef(CgalEvaluator, Evaluator):
    """CGAL ``Nef_polyhedron_3<Epeck>``: pairwise regularized Booleans, native complement."""

    name = "cgal-nef"
    capabilities = Capabilities(nary=False, complement=True, unbounded_input=False,
                                nonmanifold_input=False, exact=True, threads=False)
    description = ("CGAL Nef_polyhedron_3 (Epeck kernel): exact, regularized pairwise "
                   "Booleans with a native complement; primitives via Surface_mesh")
    _function = "nef_evaluate"
    _convert_phases = ("check_s", "to_nef_s", "convert_out_s")

    def prepare(self, tree: Node, threads: int | None = None) -> Program:
        """Flatten the tree into the postfix program (the CGAL conversion runs in compute)."""
        return flatten(tree)
