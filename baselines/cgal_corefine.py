"""The CGAL corefinement baseline: ``Polygon_mesh_processing::corefine_and_compute_*`` on
``Surface_mesh`` over the exact Epeck kernel.

The tree runs in one C++ call (``baselines._cgal.corefine_evaluate``): primitives are checked
(closed 2-manifold, no degenerate or intersecting faces, bounds a volume) and converted to
surface meshes, each n-ary node is folded from the left into pairwise corefinements, and the
result's vertices are rounded once to doubles. Complements are rewritten away
(:func:`harness.complements.eliminate_complements`); an unbounded tree is
:class:`~harness.evaluator.Unsupported`. As for cgal-nef, the C++-measured conversion and
check times go to ``phases`` and ``counters["convert_s_inside"]``.
"""
from __future__ import annotations

from typing import Any

from harness.evaluator import Capabilities, Evaluator, Result, Unsupported
from harness.tree import Node

from ._cgal_program import Program, flatten, has_complement, load_module, run

__all__ = ["CgalCorefine"]

_WHO = "cgal-corefine"


def _without_complements(tree: Node) -> Node:
    if not has_complement(tree):
        return tree
    try:
        from harness.complements import eliminate_complements
    except ImportError:
        raise Unsupported(f"{_WHO}: complements are not supported") from None
    try:
        out = eliminate_complements(tree)
    except Unsupported as exc:
        raise Unsupported(f"{_WHO}: {exc}") from exc
    if has_complement(out):
        raise Unsupported(f"{_WHO}: complements are not supported")
    return out


class CgalCorefine(Evaluator):
    """CGAL PMP corefinement (Epeck kernel), pairwise, no complement."""

    name = "cgal-corefine"
    capabilities = Capabilities(nary=False, complement=False, unbounded_input=False,
                                nonmanifold_input=False, exact=True, threads=False)
    description = ("CGAL Polygon_mesh_processing corefine_and_compute_* on Surface_mesh "
                   "(Epeck kernel): exact, pairwise; complements rewritten away")

    def version(self) -> str:
        try:
            return load_module(_WHO).cgal_version()
        except Exception:
            return "unknown"

    def check_available(self) -> None:
        load_module(_WHO)

    def prepare(self, tree: Node, threads: int | None = None) -> Program:
        """Rewrite complements away and flatten the tree (the CGAL conversion runs in compute).

        Raises
        ------
        Unsupported
            The tree denotes an unbounded set.
        """
        return flatten(_without_complements(tree))

    def compute(self, prepared: Program) -> dict[str, Any]:
        """The one C++ call: checks, conversion in, pairwise corefinement, conversion out.

        Raises
        ------
        EvaluationError
            A primitive is refused (the message names it and its defect), a result would not
            be a 2-manifold, or CGAL failed.
        """
        m = load_module(_WHO)
        return run(m.corefine_evaluate, prepared, _WHO,
                   ("check_s", "convert_in_s", "convert_out_s"))

    def finish(self, computed: dict[str, Any]) -> Result:
        return Result(V=computed["V"], F=computed["F"], unbounded=False,
                      phases=computed["phases"], counters=computed["counters"], threads=1,
                      notes="vertices rounded to nearest double once, at output")
