"""The CGAL Nef polyhedra baseline: ``Nef_polyhedron_3`` over the exact Epeck kernel.

The whole tree runs in one C++ call (``baselines._cgal.nef_evaluate``): each primitive is
checked (closed 2-manifold, no degenerate or intersecting faces, bounds a volume), converted
to a Nef polyhedron, the tree is evaluated bottom-up with regularized operations (union,
intersection, difference, and the native complement, so unbounded sets are fine), and the
boundary of the result is triangulated, its vertices rounded once to doubles. The conversion
and check times measured in C++ are reported in ``phases`` and handed to the harness as
``counters["convert_s_inside"]`` (subtracted from the evaluation time).
"""
from __future__ import annotations

from typing import Any

from harness.evaluator import Capabilities, Evaluator, Result
from harness.tree import Node

from ._cgal_program import Program, flatten, load_module, run

__all__ = ["CgalNef"]

_WHO = "cgal-nef"


class CgalNef(Evaluator):
    """CGAL ``Nef_polyhedron_3<Epeck>``: pairwise regularized Booleans, native complement."""

    name = "cgal-nef"
    capabilities = Capabilities(nary=False, complement=True, unbounded_input=False,
                                nonmanifold_input=False, exact=True, threads=False)
    description = ("CGAL Nef_polyhedron_3 (Epeck kernel): exact, regularized pairwise "
                   "Booleans with a native complement; primitives via Surface_mesh")

    def version(self) -> str:
        try:
            return load_module(_WHO).cgal_version()
        except Exception:
            return "unknown"

    def check_available(self) -> None:
        load_module(_WHO)

    def prepare(self, tree: Node, threads: int | None = None) -> Program:
        """Flatten the tree into the postfix program (the CGAL conversion runs in compute)."""
        return flatten(tree)

    def compute(self, prepared: Program) -> dict[str, Any]:
        """The one C++ call: checks, conversion in, evaluation, conversion out.

        Raises
        ------
        EvaluationError
            A primitive is refused (the message names it and its defect) or CGAL failed.
        """
        m = load_module(_WHO)
        return run(m.nef_evaluate, prepared, _WHO, ("check_s", "to_nef_s", "convert_out_s"))

    def finish(self, computed: dict[str, Any]) -> Result:
        return Result(V=computed["V"], F=computed["F"], unbounded=bool(computed["unbounded"]),
                      phases=computed["phases"], counters=computed["counters"], threads=1,
                      notes="vertices rounded to nearest double once, at output")
