"""The CGAL corefinement baseline: ``Polygon_mesh_processing::corefine_and_compute_*`` on
``Surface_mesh`` over the exact Epeck kernel.

The tree runs in one C++ call (``csgbench.baselines._cgal.corefine_evaluate``): primitives are checked
(closed 2-manifold, no degenerate or intersecting faces, bounds a volume) and converted to
surface meshes, each n-ary node is folded from the left into pairwise corefinements, and the
result's vertices are rounded once to doubles. Complements are rewritten away
(:func:`csgbench.harness.complements.eliminate_complements`); an unbounded tree is
:class:`~csgbench.harness.evaluator.Unsupported`. As for cgal-nef, the C++-measured conversion and
check times go to ``phases`` and ``Result.convert_s``.
"""
from __future__ import annotations

from csgbench.harness.evaluator import Capabilities, Evaluator, Unsupported
from csgbench.harness.tree import Node

from ._cgal_program import CgalEvaluator, Program, flatten, has_complement

__all__ = ["CgalCorefine"]

_WHO = "cgal-corefine"


def _without_complements(tree: Node) -> Node:
    if not has_complement(tree):
        return tree
    try:
        from csgbench.harness.complements import eliminate_complements
    except ImportError:
        raise Unsupported(f"{_WHO}: complements are not supported") from None
    try:
        out = eliminate_complements(tree)
    except Unsupported as exc:
        raise Unsupported(f"{_WHO}: {exc}") from exc
    if has_complement(out):
        raise Unsupported(f"{_WHO}: complements are not supported")
    return out


class CgalCorefine(CgalEvaluator, Evaluator):
    """CGAL PMP corefinement (Epeck kernel), pairwise, no complement."""

    name = "cgal-corefine"
    capabilities = Capabilities(nary=False, complement=False, unbounded_input=False,
                                nonmanifold_input=False, exact=True, threads=False)
    description = ("CGAL Polygon_mesh_processing corefine_and_compute_* on Surface_mesh "
                   "(Epeck kernel): exact, pairwise; complements rewritten away")
    _function = "corefine_evaluate"
    _convert_phases = ("check_s", "convert_in_s", "convert_out_s")

    def prepare(self, tree: Node, threads: int | None = None) -> Program:
        """Rewrite complements away and flatten the tree (the CGAL conversion runs in compute).

        Raises
        ------
        Unsupported
            The tree denotes an unbounded set.
        """
        return flatten(_without_complements(tree))
