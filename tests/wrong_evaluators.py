"""Deliberately wrong evaluators, for testing that the identity sweeps catch them.

Each is the correct libigl-nary baseline (exact arrangement, complements supported) with one
fault, chosen so that a known law trips a known check of :func:`csgbench.harness.identities.verdict.judge`.
Named by path wherever an evaluator name is taken (``tests.wrong_evaluators:DropFace``);
workers need the repository on ``PYTHONPATH`` to import them.

========================  ==========================================  =======================
evaluator                 fault                                       caught by (law: check)
========================  ==========================================  =======================
DropFace                  drops the last triangle of every result     idempotent_union: closed
SwapNestedUnion           unions below the root computed as           associative_union:
                          intersections                               hausdorff, volume
IgnoreComplement          ``~X`` evaluated as ``X``                   complement_union:
                                                                      unbounded, emptiness
LoseUnboundedFlag         every result reported bounded               complement_union:
                                                                      unbounded (E³ seen as ∅)
DoubleUnion               a union's triangles written twice           idempotent_union: volume
                          (closed, oriented, same surface)            (Hausdorff 0)
ShiftIntersection         an intersection moved by 1e-6 of its size   idempotent_intersection:
                                                                      hausdorff (same volume)
========================  ==========================================  =======================

Note that swapping union and intersection *everywhere* is invisible to every law without a
constant side: each law's dual is a law too. Only the complement laws see it.
"""
from __future__ import annotations

import numpy as np

from csgbench.baselines.libigl_nary import LibiglNary
from csgbench.harness.evaluator import Result
from csgbench.harness.tree import Complement, Intersection, Node, Primitive, Union

__all__ = ["DropFace", "SwapNestedUnion", "IgnoreComplement", "LoseUnboundedFlag",
           "DoubleUnion", "ShiftIntersection", "SwapUnionIntersection"]


class _Wrong(LibiglNary):
    """libigl-nary with a rewrite of the tree before and an alteration of the result after."""

    def version(self) -> str:
        return "test-wrong"

    def rewrite(self, tree: Node) -> Node:
        return tree

    def alter(self, tree: Node, res: Result) -> Result:
        return res

    def prepare(self, tree: Node, threads: int | None = None):
        self._tree = tree
        return super().prepare(self.rewrite(tree), threads)

    def finish(self, computed) -> Result:
        return self.alter(self._tree, super().finish(computed))


def _rebuild(tree: Node, fn) -> Node:
    """Bottom-up copy of ``tree`` with ``fn(node, children, depth)`` building each inner node."""
    def walk(n: Node, depth: int) -> Node:
        if isinstance(n, Primitive):
            return n
        kids = [walk(c, depth + 1) for c in n.children]
        return fn(n, kids, depth)
    return walk(tree, 0)


class DropFace(_Wrong):
    """Drops the last triangle of every non-empty result: the output is not closed."""
    name = "drop-face"

    def alter(self, tree, res):
        if len(res.F):
            res.F = res.F[:-1]
        return res


class SwapNestedUnion(_Wrong):
    """Computes every union that is not at the root as an intersection."""
    name = "swap-nested-union"

    def rewrite(self, tree):
        def fn(n, kids, depth):
            if isinstance(n, Complement):
                return Complement(kids[0])
            cls = Intersection if (type(n) is Union and depth > 0) else type(n)
            return cls(*kids)
        return _rebuild(tree, fn)


class SwapUnionIntersection(_Wrong):
    """Swaps union and intersection everywhere (seen only by the complement laws)."""
    name = "swap-union-intersection"

    def rewrite(self, tree):
        swap = {Union: Intersection, Intersection: Union}

        def fn(n, kids, depth):
            if isinstance(n, Complement):
                return Complement(kids[0])
            return swap.get(type(n), type(n))(*kids)
        return _rebuild(tree, fn)


class IgnoreComplement(_Wrong):
    """Evaluates ``~X`` as ``X``."""
    name = "ignore-complement"

    def rewrite(self, tree):
        def fn(n, kids, depth):
            return kids[0] if isinstance(n, Complement) else type(n)(*kids)
        return _rebuild(tree, fn)


class LoseUnboundedFlag(_Wrong):
    """Reports every result as bounded (so E³ comes out as ∅)."""
    name = "lose-unbounded-flag"

    def alter(self, tree, res):
        res.unbounded = False
        return res


class DoubleUnion(_Wrong):
    """Writes every triangle of a union's result twice: still closed and oriented, the same
    surface (Hausdorff distance 0), twice the volume."""
    name = "double-union"

    def alter(self, tree, res):
        if isinstance(tree, Union) and len(res.F):
            res.F = np.vstack([res.F, res.F])
        return res


class ShiftIntersection(_Wrong):
    """Moves an intersection's result by 1e-6 of its bounding-box diagonal along x: the same
    volume, a Hausdorff distance of 1e-6 of the diagonal."""
    name = "shift-intersection"

    def alter(self, tree, res):
        if isinstance(tree, Intersection) and len(res.V):
            diag = float(np.linalg.norm(res.V.max(axis=0) - res.V.min(axis=0)))
            res.V = res.V + np.array([1e-6 * diag, 0.0, 0.0])
        return res
