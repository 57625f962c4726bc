"""Checks on triangle meshes: topology (closed, oriented, edge-manifold) and volume (the
validation of a primitive before it is handed to an evaluator is :mod:`csgbench.harness.input_checks`).

All functions take ``V`` (#V by 3 float64) and ``F`` (#F by 3 integer) arrays.
"""
from __future__ import annotations

from dataclasses import dataclass, asdict

import numpy as np

__all__ = ["MeshReport", "inspect_mesh", "signed_volume", "volume_rounding", "bbox_diagonal",
           "merge_duplicate_vertices"]


@dataclass
class MeshReport:
    n_vertices: int
    n_faces: int
    boundary_edges: int          # undirected edges used by exactly one face
    unpaired_edges: int          # undirected edges whose two directions are used unequally often
    nonmanifold_edges: int       # undirected edges used by more than two faces
    degenerate_faces: int        # faces with a repeated vertex index
    closed: bool                 # no boundary edges
    oriented: bool               # every directed edge u->v matched by as many v->u
    manifold: bool               # every edge used by exactly two faces
    volume: float                # signed volume (negative: inside-out)

    def as_dict(self) -> dict:
        return asdict(self)


def _edge_counts(F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per undirected edge (u < v): the count of u->v uses and of v->u uses."""
    if len(F) == 0:
        z = np.zeros(0, dtype=np.int64)
        return z, z, z
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    fwd = e[:, 0] < e[:, 1]
    lo = np.where(fwd, e[:, 0], e[:, 1])
    hi = np.where(fwd, e[:, 1], e[:, 0])
    key = lo * (int(e.max()) + 1) + hi
    uniq, inv = np.unique(key, return_inverse=True)
    n_fwd = np.bincount(inv, weights=fwd, minlength=len(uniq)).astype(np.int64)
    n_all = np.bincount(inv, minlength=len(uniq)).astype(np.int64)
    return uniq, n_fwd, n_all - n_fwd


def _centred_corners(V: np.ndarray, F: np.ndarray):
    """The corners of every triangle relative to the bounding-box centre (three #F by 3):
    the volume's sum is then not dominated by cancellation."""
    o = 0.5 * (V.min(axis=0) + V.max(axis=0))
    return V[F[:, 0]] - o, V[F[:, 1]] - o, V[F[:, 2]] - o


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed volume by the divergence theorem (positive for outward-facing triangles)."""
    if len(F) == 0:
        return 0.0
    a, b, c = _centred_corners(V, F)
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def volume_rounding(V: np.ndarray, F: np.ndarray) -> float:
    """How far rounding the vertices ``V`` (#V by 3) of the triangles ``F`` (#F by 3) to
    doubles, and :func:`signed_volume`'s own floating-point sum, can move the signed volume:
    the volume within ``d = sqrt(3) 2^-53 max|x|`` (the move of a vertex whose coordinates
    were each rounded) of the surface, ``2 d A + (pi/2) d^2 P + (4/3) pi d^3 #F`` (Steiner's
    formula per triangle; area ``A``, perimeter ``P``: it holds the region such moves sweep),
    plus ``(8 + log2 #F) u / 6`` times the sum over triangles of the product of the centred
    corners' lengths (each triple product within 8u of it, the pairwise sum within log2 #F u)."""
    if len(F) == 0:
        return 0.0
    u = 2.0 ** -53
    d = np.sqrt(3.0) * u * float(np.abs(V[np.unique(F)]).max())
    a, b, c = _centred_corners(V, F)
    area = 0.5 * float(np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    perimeter = float((np.linalg.norm(b - a, axis=1) + np.linalg.norm(c - b, axis=1)
                       + np.linalg.norm(a - c, axis=1)).sum())
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    return (2 * d * area + 0.5 * np.pi * d * d * perimeter + 4 / 3 * np.pi * d ** 3 * len(F)
            + (8 + np.log2(len(F))) * u * float((la * lb * lc).sum()) / 6.0)


def bbox_diagonal(V: np.ndarray) -> float:
    if len(V) == 0:
        return 0.0
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def inspect_mesh(V: np.ndarray, F: np.ndarray) -> MeshReport:
    """Topology and volume of a mesh, on its indices as given (no vertex merging)."""
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    degenerate = int(np.count_nonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])))
    _, n_fwd, n_bwd = _edge_counts(F)
    total = n_fwd + n_bwd
    boundary = int(np.count_nonzero(total == 1))
    unpaired = int(np.count_nonzero(n_fwd != n_bwd))
    nonmanifold = int(np.count_nonzero(total > 2))
    ok_idx = len(F) == 0 or (F.min() >= 0 and F.max() < len(V))
    vol = signed_volume(V, F) if ok_idx and np.isfinite(V).all() else float("nan")
    return MeshReport(
        n_vertices=int(len(V)), n_faces=int(len(F)), boundary_edges=boundary,
        unpaired_edges=unpaired, nonmanifold_edges=nonmanifold, degenerate_faces=degenerate,
        closed=boundary == 0, oriented=unpaired == 0,
        manifold=bool(np.all(total == 2)) if len(total) else True, volume=vol,
    )


def merge_duplicate_vertices(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices with bit-identical coordinates; drop faces that become degenerate."""
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(V) == 0:
        return V, F
    uniq, inv = np.unique(V, axis=0, return_inverse=True)
    F2 = inv.reshape(-1)[F]
    keep = (F2[:, 0] != F2[:, 1]) & (F2[:, 1] != F2[:, 2]) & (F2[:, 2] != F2[:, 0])
    return uniq, F2[keep]
