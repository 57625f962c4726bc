"""The libigl baseline, non-incremental: one mesh arrangement for the whole tree.

This is the route of Zhou et al. 2016 ("Mesh arrangements for solid geometry"), the
"LibiGL" column of Sheng et al. 2018's tables, built from libigl's pieces:

1. concatenate all primitives, remembering each face's primitive;
2. ``remesh_self_intersections`` (exact, CGAL) with ``stitch_all`` so the arrangement's
   vertices are shared between primitives;
3. ``extract_cells``: for every face the cell on its positive side (where its normal points)
   and on its negative side; cell 0 is the unbounded outer cell;
4. winding numbers per cell, one per primitive, by breadth-first propagation from cell 0
   (all zeros): crossing a face of primitive ``k`` from its negative side to its positive side
   decreases ``w_k`` by one, i.e. ``w_k(neg) = w_k(pos) + 1``;
5. the tree's Boolean function per cell with "inside primitive k" = ``w_k > 0`` (complements
   are native: NOT), and the faces between an inside and an outside cell, turned so the
   inside cell is behind them; coincident faces are resolved as libigl's
   ``resolve_duplicated_faces`` does (opposite pairs cancel, one of the rest is kept).

The arrangement is exact inside libigl, but the Python binding hands back double
coordinates, so ``extract_cells`` orders faces on the rounded vertices; rounding can in rare
cases change the arrangement (reported as an inconsistent winding number).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result, Unavailable
from csgbench.harness.program import distinct_primitives
from csgbench.harness.tree import Complement, Difference, Intersection, Node, Union, fold

from ._tree_ops import check_bound, package_version, remove_unreferenced, require

__all__ = ["LibiglNary", "cell_winding_numbers", "tree_membership", "boundary_faces"]

_WHO = "libigl-nary"


@dataclass
class _Prepared:
    tree: Node
    leaf: dict[int, int]     # id(leaf) -> primitive index
    V: np.ndarray            # all primitives' vertices, concatenated
    F: np.ndarray            # all primitives' faces, renumbered into V
    label: np.ndarray        # #F primitive index of each face
    n_prims: int


@dataclass
class _Computed:
    V: np.ndarray
    F: np.ndarray
    unbounded: bool
    phases: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)


class LibiglNary(Evaluator):
    """libigl mesh arrangement of all primitives at once, with the tree's Boolean function
    evaluated per cell."""

    name = "libigl-nary"
    capabilities = Capabilities(nary=True, complement=True, exact=True, threads=False,
                                self_intersecting_input=True)
    description = ("libigl mesh arrangement (Zhou et al. 2016) of all primitives at once: "
                   "remesh_self_intersections + extract_cells + per-cell winding numbers; "
                   "exact arrangement, output rounded to double")

    def version(self) -> str:
        return package_version("libigl")

    def check_available(self) -> None:
        cg = require("igl.copyleft.cgal", _WHO)
        for fn in ("remesh_self_intersections", "extract_cells"):
            if not hasattr(cg, fn):
                raise Unavailable(f"{_WHO}: igl.copyleft.cgal has no {fn}")

    def prepare(self, tree: Node, threads: int | None = None) -> _Prepared:
        """Concatenate the distinct primitives into one mesh with a per-face label."""
        require("igl.copyleft.cgal", _WHO)
        check_bound(tree, _WHO)
        prims, leaf = distinct_primitives(tree)
        Vs, Fs, labels, off = [], [], [], 0
        for k, p in enumerate(prims):
            Vs.append(p.V)
            Fs.append(p.F + off)
            labels.append(np.full(len(p.F), k, dtype=np.int64))
            off += len(p.V)
        return _Prepared(tree, leaf, np.concatenate(Vs), np.concatenate(Fs),
                         np.concatenate(labels), len(prims))

    def compute(self, prep: _Prepared) -> _Computed:
        cg = require("igl.copyleft.cgal", _WHO)
        phases: dict[str, float] = {}
        t = time.perf_counter()
        try:
            VV, FF, IF, J, IM = cg.remesh_self_intersections(prep.V, prep.F, stitch_all=True)
        except Exception as exc:
            raise EvaluationError(f"{_WHO}: remesh_self_intersections failed: "
                                  f"{type(exc).__name__}: {exc}") from exc
        VV = np.asarray(VV, dtype=np.float64).reshape(-1, 3)
        # IM maps every vertex to its unique representative (identity with stitch_all).
        FF = np.asarray(IM, dtype=np.int64)[np.asarray(FF, dtype=np.int64)].reshape(-1, 3)
        label = prep.label[np.asarray(J, dtype=np.int64)]
        # Distinct exact vertices may round to the same double: merge them, so the topology
        # extract_cells sees matches the coordinates it orders faces by. A face collapsing to
        # an edge had zero area; dropping it keeps the surface closed.
        VV, FF, label, collapsed = _merge_rounded(VV, FF, label)
        phases["remesh"] = time.perf_counter() - t

        t = time.perf_counter()
        if len(FF):
            try:
                n_cells, cells = cg.extract_cells(VV, FF)
            except Exception as exc:
                raise EvaluationError(f"{_WHO}: extract_cells failed: "
                                      f"{type(exc).__name__}: {exc}") from exc
            cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        else:
            n_cells, cells = 1, np.zeros((0, 2), dtype=np.int64)
        phases["cells"] = time.perf_counter() - t

        t = time.perf_counter()
        W = cell_winding_numbers(int(n_cells), cells, label, prep.n_prims)
        phases["winding"] = time.perf_counter() - t

        t = time.perf_counter()
        inside = tree_membership(prep.tree, prep.leaf, W > 0)
        G, cancelled = boundary_faces(FF, cells, inside)
        V_out, F_out = remove_unreferenced(VV, G)
        phases["extract"] = time.perf_counter() - t

        counters = {
            "primitives": prep.n_prims,
            "input_faces": int(len(prep.F)),
            "intersecting_pairs": int(np.asarray(IF).reshape(-1, 2).shape[0]),
            "arrangement_vertices": int(len(VV)),
            "arrangement_faces": int(len(FF)),
            "cells": int(n_cells),
            "inside_cells": int(np.count_nonzero(inside)),
            "rounding_collapsed_faces": collapsed,
            "cancelled_coincident_faces": cancelled,
        }
        return _Computed(V_out, F_out, bool(inside[0]), phases, counters)

    def finish(self, computed: _Computed) -> Result:
        return Result(V=computed.V, F=computed.F, unbounded=computed.unbounded,
                      phases=computed.phases, counters=computed.counters, threads=None,
                      notes="exact arrangement (CGAL) rounded once to double; cells ordered "
                            "on the rounded coordinates")


# ---------------------------------------------------------------- the steps, testable alone
def _merge_rounded(V: np.ndarray, F: np.ndarray, label: np.ndarray):
    if len(V) == 0:
        return V, F, label, 0
    uniq, inv = np.unique(V, axis=0, return_inverse=True)
    if len(uniq) == len(V):
        return V, F, label, 0
    F2 = inv.reshape(-1)[F]
    keep = (F2[:, 0] != F2[:, 1]) & (F2[:, 1] != F2[:, 2]) & (F2[:, 2] != F2[:, 0])
    return uniq, F2[keep], label[keep], int(np.count_nonzero(~keep))


def cell_winding_numbers(n_cells: int, cells: np.ndarray, label: np.ndarray,
                         n_prims: int) -> np.ndarray:
    """Winding number of every primitive in every cell.

    Parameters
    ----------
    n_cells : int
        Number of cells; cell 0 is the unbounded one.
    cells : (#F, 2) int array
        Per face, the cell on its positive side and on its negative side.
    label : (#F,) int array
        Per face, its primitive.
    n_prims : int

    Returns
    -------
    (n_cells, n_prims) int64 array
        ``W[c, k]``: winding number of primitive ``k`` in cell ``c``.

    Raises
    ------
    EvaluationError
        A cell is not reached from cell 0, or two paths give different numbers (the
        arrangement is not that of closed, consistently oriented primitives).
    """
    W = np.zeros((n_cells, n_prims), dtype=np.int64)
    if len(cells) == 0:
        return W
    pos, neg = cells[:, 0], cells[:, 1]
    # Many faces separate the same two cells for the same primitive: propagate over distinct
    # (pos, neg, primitive) triples only, then check every face at the end.
    trip = np.unique(np.stack([pos, neg, label], axis=1), axis=0)
    adj: list[list[tuple[int, int, int]]] = [[] for _ in range(n_cells)]
    for p, n, k in trip.tolist():
        adj[p].append((n, k, +1))   # positive side -> negative side: w_k grows by one
        adj[n].append((p, k, -1))
    seen = np.zeros(n_cells, dtype=bool)
    seen[0] = True
    queue = [0]
    while queue:
        c = queue.pop()
        for d, k, s in adj[c]:
            if not seen[d]:
                W[d] = W[c]
                W[d, k] += s
                seen[d] = True
                queue.append(d)
    if not seen.all():
        raise EvaluationError(f"{_WHO}: {int((~seen).sum())} cells not connected to the outer "
                              f"cell")
    D = W[neg] - W[pos]
    D[np.arange(len(label)), label] -= 1
    bad = np.flatnonzero(np.any(D != 0, axis=1))
    if len(bad):
        raise EvaluationError(f"{_WHO}: inconsistent winding numbers across {len(bad)} "
                              f"arrangement faces (first: face {int(bad[0])}); the input is not "
                              f"closed and oriented, or rounding changed the arrangement")
    return W


def tree_membership(tree: Node, leaf: dict[int, int], inside: np.ndarray) -> np.ndarray:
    """The tree's Boolean function per cell, given ``inside[c, k]`` per primitive ``k``
    (bottom-up without recursion: any depth)."""
    def node(n: Node, vals: list) -> np.ndarray:
        if isinstance(n, Complement):
            return ~vals[0]
        if isinstance(n, Union):
            return np.logical_or.reduce(vals)
        if isinstance(n, Intersection):
            return np.logical_and.reduce(vals)
        if isinstance(n, Difference):
            head = vals[0]
            return head & ~np.logical_or.reduce(vals[1:]) if len(vals) > 1 else head
        raise TypeError(f"not a tree node: {n!r}")
    return fold(tree, lambda p: inside[:, leaf[id(p)]], node)


def boundary_faces(F: np.ndarray, cells: np.ndarray,
                   member: np.ndarray) -> tuple[np.ndarray, int]:
    """Faces between a member cell and a non-member cell, the member cell behind each.

    Coincident faces (same three vertices, from different primitives) are resolved like
    libigl's ``resolve_duplicated_faces``: each selected face counts +1 or -1 by its
    orientation relative to the sorted vertex triple; a group whose sum is zero vanishes
    (two walls of zero thickness facing each other), otherwise one face is kept, turned by the
    sign of the sum.

    Returns
    -------
    G : (#G, 3) int64 array
        The selected, oriented, de-duplicated faces.
    cancelled : int
        How many selected faces were removed as coincident.
    """
    if len(F) == 0:
        return np.zeros((0, 3), dtype=np.int64), 0
    pos_in = member[cells[:, 0]]
    neg_in = member[cells[:, 1]]
    sel = pos_in != neg_in
    G = F[sel].copy()
    flip = pos_in[sel]              # the member cell is in front: turn the face round
    G[flip] = G[flip][:, ::-1]
    if len(G) == 0:
        return G, 0
    key = np.sort(G, axis=1)
    a, b, c = G[:, 0], G[:, 1], G[:, 2]
    even = ((a < b) & (b < c)) | ((b < c) & (c < a)) | ((c < a) & (a < b))
    sign = np.where(even, 1, -1)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    net = np.bincount(inv, weights=sign, minlength=len(first)).astype(np.int64)
    if len(first) == len(G):
        return G, 0
    keep = first[net != 0]
    out = G[keep].copy()
    wrong = sign[keep] != np.sign(net[net != 0])
    out[wrong] = out[wrong][:, ::-1]
    return out, int(len(G) - len(out))
