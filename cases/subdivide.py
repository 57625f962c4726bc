"""Midpoint subdivision: each triangle into four, for real models at higher face counts.

The performance targets name a real-model pair of ~100K faces (horse ∪ cow); both of those
self-intersect, so exact evaluators refuse them. One midpoint subdivision of two clean models
(cheburashka, fandisk: 13K faces each) gives the same scale, 4× the faces, with the same
shape: new vertices are edge midpoints (rounded once), each shared by the edge's two faces,
so the mesh stays closed and consistently oriented.
"""
from __future__ import annotations

import numpy as np

__all__ = ["subdivide_midpoint"]


def subdivide_midpoint(V: np.ndarray, F: np.ndarray, levels: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` with every triangle split into four at its edge midpoints, ``levels`` times.

    Parameters
    ----------
    V : #V by 3 float array
    F : #F by 3 int array
    levels : int, >= 0

    Returns
    -------
    V2 : (#V + #E) by 3 (one level), the old vertices first
    F2 : 4 #F by 3, same orientation as ``F``
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    for _ in range(int(levels)):
        e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        und, inv = np.unique(np.sort(e, axis=1), axis=0, return_inverse=True)
        mid = len(V) + inv.reshape(3, -1).T          # midpoint of (0,1), (1,2), (2,0)
        V = np.concatenate([V, 0.5 * (V[und[:, 0]] + V[und[:, 1]])])
        a, b, c = F[:, 0], F[:, 1], F[:, 2]
        m01, m12, m20 = mid[:, 0], mid[:, 1], mid[:, 2]
        F = np.concatenate([np.stack([a, m01, m20], 1), np.stack([m01, b, m12], 1),
                            np.stack([m20, m12, c], 1), np.stack([m01, m12, m20], 1)])
    return V, F
