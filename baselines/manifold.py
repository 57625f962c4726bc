"""The manifold3d baseline: ``Manifold.batch_boolean`` once per n-ary node.

manifold3d takes bounded, closed, oriented 2-manifolds only, so trees with complements are
first rewritten by :func:`csgbench.harness.complements.eliminate_complements` (unbounded trees are
:class:`~csgbench.harness.evaluator.Unsupported`). Input goes through ``Mesh64`` so coordinates are not
rounded to float32 (manifold 3.x computes in double precision). The library is robust
rather than exact: it decides with an epsilon tolerance and symbolic perturbation.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from csgbench.harness.evaluator import (Capabilities, EvaluationError, Evaluator, InputRejected, Result,
                               Unavailable)
from csgbench.harness.program import distinct_primitives
from csgbench.harness.tree import Difference, Intersection, Node, Union, fold

from ._tree_ops import bounded_tree, check_bound, package_version, require

__all__ = ["Manifold3d"]

_WHO = "manifold3d"


@dataclass
class _Prepared:
    tree: Node
    leaves: dict[int, Any]                 # id(leaf) -> manifold3d.Manifold
    counters: dict = field(default_factory=dict)


def _build_manifold(m: Any, mesh: Any, k: int, name: str) -> Any:
    """One ``Manifold`` from ``mesh``, or :class:`InputRejected` naming primitive ``k``.

    manifold3d 3.x returns a Manifold whose ``status()`` says why it is empty; 4.x raises
    ``ManifoldError`` from the constructor instead. Both become the same message, so the
    record does not depend on which release is installed.
    """
    rejected = getattr(m, "ManifoldError", None)
    try:
        man = m.Manifold(mesh)
    except Exception as exc:
        if rejected is None or not isinstance(exc, rejected):
            raise
        raise InputRejected(f"{_WHO}: primitive {k} {name!r} rejected: "
                            f"{_defect(str(exc))}") from exc
    st = man.status()
    if st != m.Error.NoError:
        raise InputRejected(f"{_WHO}: primitive {k} {name!r} rejected: status {st.name}")
    return man


def _defect(message: str) -> str:
    """4.x's exception text ("Not manifold") in 3.x's status vocabulary ("NotManifold")."""
    words = message.strip().rstrip(".").split()
    return "status " + "".join(w[:1].upper() + w[1:] for w in words) if words else "rejected"


class Manifold3d(Evaluator):
    """manifold3d, n-ary by ``batch_boolean`` (Union -> Add, Intersection -> Intersect,
    Difference -> Subtract of the tail from the head)."""

    name = "manifold3d"
    capabilities = Capabilities(nary=True, complement=False, exact=False, threads=False)
    description = ("manifold3d (Manifold library): batch_boolean per n-ary node; float "
                   "tolerance-based, double precision via Mesh64; complements rewritten away")

    def version(self) -> str:
        return package_version("manifold3d")

    def check_available(self) -> None:
        m = require("manifold3d", _WHO)
        for attr in ("Manifold", "Mesh64", "OpType", "Error"):
            if not hasattr(m, attr):
                raise Unavailable(f"{_WHO}: manifold3d {self.version()} has no {attr} "
                                  f"(need manifold3d >= 3.0)")

    def prepare(self, tree: Node, threads: int | None = None) -> _Prepared:
        """Rewrite complements away and build one ``Manifold`` per distinct primitive.

        Raises
        ------
        Unsupported
            The tree is unbounded.
        EvaluationError
            manifold3d rejects a primitive (its status is not ``NoError``, or, from 4.0,
            the constructor raises ``ManifoldError``).
        """
        m = require("manifold3d", _WHO)
        check_bound(tree, _WHO)
        tree = bounded_tree(tree, _WHO)
        prims, index = distinct_primitives(tree)
        built = []
        for k, p in enumerate(prims):
            mesh = m.Mesh64(vert_properties=np.ascontiguousarray(p.V, dtype=np.float64),
                            tri_verts=np.ascontiguousarray(p.F, dtype=np.uint64))
            built.append(_build_manifold(m, mesh, k, p.name))
        leaves = {lid: built[k] for lid, k in index.items()}
        return _Prepared(tree, leaves, {"primitives": len(prims)})

    def compute(self, prepared: _Prepared) -> tuple[Any, dict]:
        m = require("manifold3d", _WHO)
        ops = {Union: m.OpType.Add, Intersection: m.OpType.Intersect,
               Difference: m.OpType.Subtract}
        n_batches = 0

        def node(n: Node, kids: list):
            nonlocal n_batches
            if len(kids) == 1:
                return kids[0]
            n_batches += 1
            return m.Manifold.batch_boolean(kids, ops[type(n)])

        rejected = getattr(m, "ManifoldError", ())
        try:
            # bottom-up without recursion: any depth
            out = fold(prepared.tree, lambda p: prepared.leaves[id(p)], node)
            # Booleans are lazy in manifold: force the evaluation here, inside the timed phase.
            st = out.status()
            out.num_tri()
        except rejected as exc:      # 4.x raises where 3.x set a status
            raise EvaluationError(f"{_WHO}: boolean failed: {_defect(str(exc))}") from exc
        counters = dict(prepared.counters, batch_booleans=n_batches)
        if st != m.Error.NoError:
            raise EvaluationError(f"{_WHO}: boolean failed with status {st.name}")
        return out, counters

    def finish(self, computed: tuple[Any, dict]) -> Result:
        out, counters = computed
        # An empty manifold with NoError is a valid (empty) result.
        mesh = out.to_mesh64()
        V = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
        F = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
        return Result(V=V, F=F, unbounded=False, counters=counters, threads=None,
                      notes="input via Mesh64 (double precision, no float32 rounding)")
