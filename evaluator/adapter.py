"""The harness adapter of ``ncsg`` (our evaluator): flattens the tree, calls the C++ core.

The whole tree is evaluated in one call: the primitives (each a distinct mesh; a mesh used at
several leaves is passed once) and the tree as a postfix program of ``(op, arg)`` pairs:

====  ============================================
op    meaning
====  ============================================
0     push primitive ``arg``
1     union of the ``arg`` operands on the stack
2     intersection of ``arg`` operands
3     difference of ``arg`` operands (first minus the rest)
4     complement of the top operand
====  ============================================
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from harness.evaluator import (Capabilities, EvaluationError, Evaluator, InputRejected, Result,
                               Unavailable)
from harness.tree import Complement, Difference, Intersection, Node, Primitive, Union

__all__ = ["Ncsg", "NcsgStrict", "flatten", "self_intersection_defect", "OP_PUSH", "OP_UNION",
           "OP_INTERSECTION", "OP_DIFFERENCE",
           "OP_COMPLEMENT"]

OP_PUSH, OP_UNION, OP_INTERSECTION, OP_DIFFERENCE, OP_COMPLEMENT = 0, 1, 2, 3, 4


@dataclass
class Flat:
    """A tree flattened for the C++ core."""
    V: list = field(default_factory=list)      # (#V, 3) float64 per primitive
    F: list = field(default_factory=list)      # (#F, 3) int64 per primitive
    names: list = field(default_factory=list)
    ops: np.ndarray = None                    # (#ops, 2) int64
    threads: int = 0


def flatten(tree: Node) -> Flat:
    """Postfix program and distinct primitives of ``tree``.

    Leaves with identical meshes (the same object, or equal vertex and face arrays) become
    one primitive, so ``A - A`` is the empty set rather than a coplanar degeneracy.
    """
    flat = Flat()
    ops: list[tuple[int, int]] = []
    by_id: dict[int, int] = {}
    by_content: dict[tuple, list[int]] = {}

    def prim_index(p: Primitive) -> int:
        if id(p) in by_id:
            return by_id[id(p)]
        if p.V is None or p.F is None:
            raise ValueError(f"primitive {p.name!r} has no mesh (bind the tree to meshes first)")
        V = np.ascontiguousarray(p.V, dtype=np.float64)
        F = np.ascontiguousarray(p.F, dtype=np.int64)
        if V.ndim != 2 or V.shape[1] != 3:
            raise ValueError(f"primitive {len(flat.V)} {p.name!r}: vertices must be #V by 3, "
                             f"got shape {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3:
            raise ValueError(f"primitive {len(flat.V)} {p.name!r}: faces must be #F by 3, "
                             f"got shape {F.shape}")
        key = (V.shape, F.shape, hash(V.tobytes()), hash(F.tobytes()))
        for j in by_content.get(key, []):
            if np.array_equal(flat.V[j], V) and np.array_equal(flat.F[j], F):
                by_id[id(p)] = j
                return j
        j = len(flat.V)
        flat.V.append(V)
        flat.F.append(F)
        flat.names.append(p.name)
        by_content.setdefault(key, []).append(j)
        by_id[id(p)] = j
        return j

    def walk(n: Node) -> None:
        if isinstance(n, Primitive):
            ops.append((OP_PUSH, prim_index(n)))
        elif isinstance(n, Complement):
            walk(n.child)
            ops.append((OP_COMPLEMENT, 0))
        else:
            for c in n.children:
                walk(c)
            if isinstance(n, Union):
                code = OP_UNION
            elif isinstance(n, Intersection):
                code = OP_INTERSECTION
            elif isinstance(n, Difference):
                code = OP_DIFFERENCE
            else:
                raise TypeError(f"unknown tree node {type(n).__name__}")
            ops.append((code, len(n.children)))

    walk(tree)
    flat.ops = np.array(ops, dtype=np.int64).reshape(-1, 2)
    return flat


def _module():
    try:
        from evaluator import _ncsg  # type: ignore[attr-defined]
    except ImportError as exc:
        raise Unavailable(f"evaluator._ncsg is not built; run make build ({exc})") from exc
    return _ncsg


def self_intersection_defect(name: str, V: np.ndarray, F: np.ndarray) -> str | None:
    """ncsg's exact self-intersection test on one closed, oriented primitive (the harness's
    input check, :mod:`harness.input_checks`): the defect, e.g. ``"self-intersecting (faces 3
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
