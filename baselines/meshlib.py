"""The MeshLib baseline: ``meshlib.mrmeshpy.boolean`` pair by pair.

MeshLib's Boolean is binary and floating point: meshes are stored in single precision
(``Vector3f``), so every input coordinate is rounded to float32 when the mesh is built; the
cut's decisions are exact predicates with simulation of simplicity on those coordinates
snapped to a 32-bit integer grid over the operands' bounding box (MeshLib's
``getToIntConverter``) — robust, but not exact for double input. Each n-ary node is
left-folded (:func:`csgbench.baselines._tree_ops.fold_pairwise`); complements are rewritten away and an
unbounded tree is :class:`~csgbench.harness.evaluator.Unsupported`.

MeshLib's half-edge mesh cannot hold a non-manifold edge: its builder drops the faces that
would make one. A primitive that loses faces this way is refused with the count, rather
than computed on a silently different mesh. MeshLib runs on a TBB pool with no thread setting
in its Python API; it is sized by the CPUs the worker may use.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result
from csgbench.harness.program import distinct_primitives
from csgbench.harness.tree import Node, Primitive

from ._tree_ops import (bounded_tree, check_bound, fold_pairwise, package_version,
                        remove_unreferenced, require, require_attributes, worker_cpus)

__all__ = ["Meshlib"]

_WHO = "meshlib"
_MODULE = "meshlib.mrmeshpy"
_NUMPY_MODULE = "meshlib.mrmeshnumpy"
_OPS = {"union": "Union", "intersection": "Intersection", "difference": "DifferenceAB"}


@dataclass
class _Prepared:
    tree: Node
    leaves: dict[int, Any]                 # id(leaf) -> mrmeshpy.Mesh
    counters: dict = field(default_factory=dict)


def _build_mesh(mn: Any, p: Primitive, k: int) -> Any:
    """One MeshLib mesh for primitive ``k``, or EvaluationError when MeshLib's builder did not
    keep every face (non-manifold edges, repeated indices)."""
    F = np.ascontiguousarray(p.F, dtype=np.int32)
    V = np.ascontiguousarray(p.V, dtype=np.float64)
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        raise EvaluationError(f"{_WHO}: primitive {k} {p.name!r}: face index out of range "
                              f"[0, {len(V)})")
    try:
        mesh = mn.meshFromFacesVerts(F, V)
    except Exception as exc:  # MeshLib raises its own RuntimeError subclasses
        raise EvaluationError(f"{_WHO}: primitive {k} {p.name!r} rejected: "
                              f"{type(exc).__name__}: {exc}") from exc
    kept = int(mesh.topology.numValidFaces())
    if kept != len(F):
        raise EvaluationError(f"{_WHO}: primitive {k} {p.name!r} rejected: MeshLib's mesh "
                              f"builder kept {kept} of {len(F)} faces (its half-edge mesh "
                              f"cannot hold non-manifold edges or repeated indices)")
    return mesh


class Meshlib(Evaluator):
    """MeshLib's ``boolean`` folded along the tree, two operands at a time."""

    name = "meshlib"
    # Measured, not assumed (tests/test_baselines_peers.py): with a primitive that has a
    # non-manifold edge the Boolean fails ("Bad contour on ... faces"), so nonmanifold_input
    # is False; MeshLib's documentation asks for closed meshes without self-intersections.
    capabilities = Capabilities(nary=False, complement=False, unbounded_input=False,
                                nonmanifold_input=False, exact=False, threads=False)
    description = ("MeshLib mrmeshpy.boolean, binary (n-ary nodes left-folded); float32 "
                   "coordinates, robust floating point; complements rewritten away")

    def version(self) -> str:
        return package_version("meshlib")

    def check_available(self) -> None:
        require_attributes(_MODULE, ("boolean", "BooleanOperation", "Mesh"), _WHO, "meshlib")
        require_attributes(_NUMPY_MODULE, ("meshFromFacesVerts", "getNumpyFaces",
                                           "getNumpyVerts"), _WHO, "meshlib")

    def prepare(self, tree: Node, threads: int | None = None) -> _Prepared:
        """Rewrite complements away and build one MeshLib mesh per distinct primitive.

        Raises
        ------
        Unsupported
            The tree is unbounded.
        EvaluationError
            MeshLib's builder did not keep every face of a primitive.
        """
        mn = require(_NUMPY_MODULE, _WHO)
        check_bound(tree, _WHO)
        tree = bounded_tree(tree, _WHO)
        prims, index = distinct_primitives(tree)
        built = [_build_mesh(mn, p, k) for k, p in enumerate(prims)]
        return _Prepared(tree, {lid: built[k] for lid, k in index.items()},
                         {"primitives": len(prims)})

    def compute(self, prepared: _Prepared) -> tuple[Any, dict]:
        m = require(_MODULE, _WHO)

        def combine(op: str, a: Any, b: Any) -> Any:
            res = m.boolean(a, b, getattr(m.BooleanOperation, _OPS[op]))
            if not res.valid():
                raise EvaluationError(f"{_WHO}: boolean {op} failed: {res.errorString}")
            return res.mesh

        out, steps = fold_pairwise(prepared.tree, lambda p: prepared.leaves[id(p)], combine)
        return out, dict(prepared.counters, binary_booleans=steps)

    def finish(self, computed: tuple[Any, dict]) -> Result:
        mesh, counters = computed
        mn = require(_NUMPY_MODULE, _WHO)
        # A Boolean's result keeps deleted faces and vertices in its id space (getNumpyFaces
        # returns them as [0, 0, 0] rows): compact it first.
        mesh.pack()
        F = np.asarray(mn.getNumpyFaces(mesh.topology), dtype=np.int64).reshape(-1, 3)
        V = np.asarray(mn.getNumpyVerts(mesh), dtype=np.float64).reshape(-1, 3)
        V, F = remove_unreferenced(V, F)
        return Result(V=V, F=F, unbounded=False, counters=counters, threads=worker_cpus(),
                      notes="input rounded to float32 (MeshLib's Vector3f); TBB pool sized "
                            "by the worker's CPUs")
