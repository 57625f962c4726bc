"""Is an output mesh exactly a known mesh? Triangle for triangle, bit-identical vertices.

Barki et al. 2015 (Table 2) ask of an exact method that P ∩ P and P ∪ P return P itself. A
Hausdorff distance of 0 at sampled points does not show that; this does: both meshes as
sets of oriented triangles, each triangle its three vertex coordinates (as raw doubles) in a
canonical cyclic order, so vertex numbering and face order do not matter, but one rounded
coordinate, a split triangle or a flipped one does.
"""
from __future__ import annotations

import numpy as np

__all__ = ["oriented_triangle_set", "same_triangles"]


def oriented_triangle_set(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``#F by 9`` rows of vertex coordinates, each rotated to start at its smallest vertex
    (lexicographic on the coordinates, orientation kept), rows sorted; degenerate rows kept."""
    V = np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    T = V[F]                                              # (#F, 3, 3)
    idx = np.arange(len(F))
    first = np.zeros(len(F), dtype=np.int64)              # corner to start at
    for k in (1, 2):
        first[_lex_less(T[:, k, :], T[idx, first])] = k
    rows = np.concatenate([T[idx, (first + j) % 3] for j in range(3)], axis=1)
    order = np.lexsort(rows.T[::-1])
    return rows[order]


def _lex_less(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise lexicographic a < b for #N by 3 arrays."""
    out = np.zeros(len(a), dtype=bool)
    undecided = np.ones(len(a), dtype=bool)
    for c in range(3):
        out |= undecided & (a[:, c] < b[:, c])
        undecided &= a[:, c] == b[:, c]
    return out


def same_triangles(VA, FA, VB, FB) -> tuple[bool, str]:
    """``(equal, why)``: whether (VA, FA) and (VB, FB) are the same oriented triangles."""
    A, B = oriented_triangle_set(VA, FA), oriented_triangle_set(VB, FB)
    if len(A) != len(B):
        return False, f"{len(A)} triangles, expected {len(B)}"
    diff = np.any(A.view(np.uint64) != B.view(np.uint64), axis=1)
    if diff.any():
        return False, f"{int(diff.sum())} of {len(A)} triangles differ"
    return True, f"all {len(A)} triangles identical"
