"""The harness adapter of ``ncsg`` (our evaluator): flattens the tree, calls the C++ core.

The whole tree is evaluated in one call: the distinct primitives and the tree as the postfix
program of :mod:`csgbench.harness.program` (its opcodes are the C++ core's; which leaves are one
primitive is that module's rule, the same for every evaluator). Two distinct primitives with
the same surface reach ncsg as two, and its exact equivalent-operand detection resolves them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from csgbench.harness.evaluator import (Capabilities, EvaluationError, Evaluator, InputRejected, Result,
                               Unavailable)
from csgbench.harness.program import (OP_COMPLEMENT, OP_DIFFERENCE, OP_INTERSECTION, OP_PUSH, OP_UNION,
                             compile_program)
from csgbench.harness.tree import Node

__all__ = ["Ncsg", "NcsgStrict", "flatten", "self_intersection_defect", "OP_PUSH", "OP_UNION",
           "OP_INTERSECTION", "OP_DIFFERENCE",
           "OP_COMPLEMENT"]


@dataclass
class Flat:
    """A tree flattened for the C++ core."""
    V: list = field(default_factory=list)      # (#V, 3) float64 per primitive
    F: list = field(default_factory=list)      # (#F, 3) int64 per primitive
    names: list = field(default_factory=list)
    ops: np.ndarray = None                    # (#ops, 2) int64
    threads: int = 0


def flatten(tree: Node) -> Flat:
    """The distinct primitives and postfix program of ``tree``
    (:func:`csgbench.harness.program.compile_program`), as arrays for the C++ core."""
    prog = compile_program(tree)
    arrays = prog.arrays()
    return Flat([V for V, _ in arrays], [F for _, F in arrays], prog.names, prog.ops_array())


def _module():
    try:
        from csgbench.evaluator import _ncsg  # type: ignore[attr-defined]
    except ImportError as exc:
        raise Unavailable(f"csgbench.evaluator._ncsg is not built; run make build ({exc})") from exc
    return _ncsg


def self_intersection_defect(name: str, V: np.ndarray, F: np.ndarray) -> str | None:
    """ncsg's exact self-intersection test on one closed, oriented primitive (the harness's
    input check, :mod:`csgbench.harness.input_checks`): the defect, e.g. ``"self-intersecting (faces 3
    and 17 intersect)"``, or None. Raises :class:`Unavailable` when ncsg is not built."""
    try:
        _module().validate([np.ascontiguousarray(V, dtype=np.float64)],
                           [np.ascontiguousarray(F, dtype=np.int64)], [name], threads=1)
    except ValueError as exc:
        msg = str(exc)
        head = f"primitive 0 {name!r}: "  # ncsg names it by its index in this one-primitive call
        return msg[len(head):] if msg.startswith(head) else msg
    return None


class Ncsg(Evaluator):
    """Exact non-incremental CSG evaluation of the whole tree (Sheng et al. 2018).

    ``validate=False`` skips the self-intersection check (the cheap input checks always run).
    A self-intersecting primitive denotes the set where its winding number is at least 1
    (at least 0 when inside-out; evaluator/README.md "Winding numbers"); ``strict=True``
    refuses it instead (the registry name ``ncsg-strict``).
    """
    name = "ncsg"
    capabilities = Capabilities(nary=True, complement=True, unbounded_input=True,
                                nonmanifold_input=True, self_intersecting_input=True,
                                exact=True, threads=True)
    description = ("ours: adaptive octree, exact implicit-point intersections, exact "
                   "constrained tessellation, two-level grouping with flood fill and rays")

    def __init__(self, validate: bool = True, strict: bool = False) -> None:
        self.validate = validate
        self.strict = strict

    def version(self) -> str:
        return str(_module().version())

    def check_available(self) -> None:
        _module()

    def prepare(self, tree: Node, threads: int | None = None) -> Flat:
        flat = flatten(tree)
        flat.threads = int(threads) if threads else 0
        return flat

    def compute(self, prepared: Flat) -> dict:
        m = _module()
        try:
            return m.evaluate(prepared.V, prepared.F, prepared.names, prepared.ops,
                              validate=self.validate, threads=prepared.threads,
                              strict=self.strict)
        except ValueError as exc:  # ncsg's input checks (InputError) refused a primitive
            raise InputRejected(f"ncsg: {exc}") from exc
        except RuntimeError as exc:
            raise EvaluationError(f"ncsg: {exc}") from exc

    def finish(self, computed: dict) -> Result:
        return Result(V=computed["V"], F=computed["F"], unbounded=bool(computed["unbounded"]),
                      phases=dict(computed["phases"]), counters=dict(computed["counters"]),
                      threads=int(computed["threads"]))


class NcsgStrict(Ncsg):
    """ncsg refusing self-intersecting primitives (``strict=True``): the behaviour before
    winding numbers, kept for inputs that must be clean. The name records the option."""
    name = "ncsg-strict"
    capabilities = Capabilities(nary=True, complement=True, unbounded_input=True,
                                nonmanifold_input=True, exact=True, threads=True)

    def __init__(self, validate: bool = True) -> None:
        super().__init__(validate=validate, strict=True)
