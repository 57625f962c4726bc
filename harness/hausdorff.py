"""Symmetric Hausdorff distance between two triangle meshes, in double precision.

Why not pymeshlab alone: MeshLab's filter computes in single precision (distances come back
as float32 values, e.g. 0.0010000000474974513 for 1e-3) and ignores distances beyond a
``maxdist`` cut-off, so it cannot confirm agreement at the 1e-9 (relative) level we ask of an
exact evaluator. Here samples of each mesh (all vertices, edge midpoints and seeded random
points on faces) are measured against the other mesh's triangles with an exact candidate
search: a k-d tree on triangle centroids and a search radius that cannot miss the closest
triangle. :func:`hausdorff_pymeshlab` is kept as an independent cross-check.
"""
from __future__ import annotations

import numpy as np

__all__ = ["hausdorff", "point_mesh_distance", "hausdorff_pymeshlab", "sample_surface"]


def sample_surface(V: np.ndarray, F: np.ndarray, n_face_samples: int, seed: int = 0) -> np.ndarray:
    """Vertices used by faces, edge midpoints, and ``n_face_samples`` area-weighted random points."""
    if len(F) == 0:
        return np.zeros((0, 3))
    used = V[np.unique(F)]
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    mids = 0.5 * (V[e[:, 0]] + V[e[:, 1]])
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    pts = [used, mids]
    if n_face_samples > 0 and area.sum() > 0:
        rng = np.random.default_rng(seed)
        idx = rng.choice(len(F), size=n_face_samples, p=area / area.sum())
        r1, r2 = rng.random(n_face_samples), rng.random(n_face_samples)
        flip = r1 + r2 > 1
        r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
        pts.append(a[idx] + r1[:, None] * (b[idx] - a[idx]) + r2[:, None] * (c[idx] - a[idx]))
    return np.concatenate(pts)


def _point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from each point p[i] to triangle (a[i], b[i], c[i]) (vectorised, by regions)."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    closest = np.empty_like(p)
    done = np.zeros(len(p), dtype=bool)

    def put(mask, value):
        nonlocal done
        m = mask & ~done
        closest[m] = value[m] if value.ndim == 2 else value
        done |= m

    put((d1 <= 0) & (d2 <= 0), a)
    put((d3 >= 0) & (d4 <= d3), b)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = d1 / (d1 - d3)
        put((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + v[:, None] * ab)
        put((d6 >= 0) & (d5 <= d6), c)
        w = d2 / (d2 - d6)
        put((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + w[:, None] * ac)
        w2 = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        put((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), b + w2[:, None] * (c - b))
        denom = va + vb + vc
        vv, ww = vb / denom, vc / denom
        inner = a + vv[:, None] * ab + ww[:, None] * ac
    rest = ~done
    closest[rest] = inner[rest]
    # Degenerate triangles (zero area) can leave NaN: fall back to the nearest corner.
    bad = ~np.isfinite(closest).all(axis=1)
    if bad.any():
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        d = np.linalg.norm(corners - p[bad][:, None, :], axis=2)
        closest[bad] = corners[np.arange(bad.sum()), d.argmin(axis=1)]
    return np.linalg.norm(p - closest, axis=1)


def split_long_triangles(V: np.ndarray, F: np.ndarray, max_edge: float,
                         max_faces: int = 2_000_000) -> tuple[np.ndarray, np.ndarray]:
    """The same surface with every triangle longer than ``max_edge`` bisected on its longest
    edge (repeatedly). Distances to the surface do not change (up to the rounding of the new
    midpoints, an ulp), but long slivers (cylinder sides, caps with holes) stop being
    candidates of every query point."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    while len(F) < max_faces:
        e = np.stack([np.linalg.norm(V[F[:, (k + 1) % 3]] - V[F[:, k]], axis=1) for k in range(3)], axis=1)
        k = e.argmax(axis=1)
        long = e[np.arange(len(F)), k] > max_edge
        if not long.any():
            break
        T, kk = F[long], k[long]
        i0 = T[np.arange(len(T)), kk]
        i1 = T[np.arange(len(T)), (kk + 1) % 3]
        i2 = T[np.arange(len(T)), (kk + 2) % 3]
        mid = np.arange(len(V), len(V) + len(T))
        V = np.concatenate([V, 0.5 * (V[i0] + V[i1])])
        F = np.concatenate([F[~long], np.stack([i0, mid, i2], 1), np.stack([mid, i1, i2], 1)])
    return V, F


def point_mesh_distance(P: np.ndarray, V: np.ndarray, F: np.ndarray,
                        chunk: int = 4000) -> np.ndarray:
    """Unsigned distance from each point of ``P`` (#P by 3) to the surface (V, F).

    No candidate triangle is missed: a triangle can be closer than the current best only if
    its centroid lies within (best + its reach) of the point. Triangles are grouped in tiers
    of similar reach, each with its own k-d tree, because one radius set by the largest
    triangle would make every point a candidate of every triangle on a mesh mixing a few
    large triangles with many small ones (a model cut by a box).
    """
    from scipy.spatial import cKDTree

    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    if len(F):
        used = V[np.unique(F)]
        # Only triangles much longer than the mesh's typical edge are split: those are the
        # ones that would be candidates of every query point. A uniformly coarse mesh has
        # few triangles, so its queries are cheap without splitting.
        edges = np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2)
        typical = float(np.median(edges)) if edges.size else 0.0
        diag = float(np.linalg.norm(np.ptp(used, axis=0)))
        V, F = split_long_triangles(V, F, max(diag / 200.0, 4.0 * typical))
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    cen = (a + b + c) / 3.0
    reach = np.max(np.stack([np.linalg.norm(x - cen, axis=1) for x in (a, b, c)]), axis=0)
    # an upper bound for every point: the triangle of the nearest centroid
    _, i0 = cKDTree(cen).query(P, k=1)
    best = _point_triangle_distance(P, a[i0], b[i0], c[i0])
    # tiers: the smallest 90% of the triangles together, the others by powers of two
    base = max(float(np.quantile(reach, 0.9)), 1e-300)
    level = np.ceil(np.log2(np.maximum(reach, base) / base)).astype(np.int64)
    for lv in np.unique(level):
        idx = np.flatnonzero(level == lv)
        tree = cKDTree(cen[idx])
        rmax = float(reach[idx].max())
        for s in range(0, len(P), chunk):
            bq = best[s:s + chunk]
            # a triangle of this tier can beat bq only if its centroid is within bq + rmax
            dn, _ = tree.query(P[s:s + chunk], k=1)
            rows = np.flatnonzero(dn <= bq + rmax)
            if len(rows) == 0:
                continue
            Q = P[s:s + chunk][rows]
            cand = tree.query_ball_point(Q, bq[rows] + rmax)
            lens = np.fromiter((len(x) for x in cand), dtype=np.int64, count=len(cand))
            qi = np.repeat(np.arange(len(Q)), lens)
            ti = idx[np.fromiter((t for x in cand for t in x), dtype=np.int64,
                                 count=int(lens.sum()))]
            d = _point_triangle_distance(Q[qi], a[ti], b[ti], c[ti])
            sub = bq[rows]
            np.minimum.at(sub, qi, d)
            bq[rows] = sub
            best[s:s + chunk] = bq
    return best


def hausdorff(VA: np.ndarray, FA: np.ndarray, VB: np.ndarray, FB: np.ndarray,
              n_face_samples: int = 20000, seed: int = 0) -> float:
    """Symmetric Hausdorff distance (max of both one-sided distances, sampled).

    Two empty meshes are at distance 0; an empty and a non-empty one at infinity.
    """
    VA, VB = np.asarray(VA, float), np.asarray(VB, float)
    FA, FB = np.asarray(FA, np.int64), np.asarray(FB, np.int64)
    if len(FA) == 0 and len(FB) == 0:
        return 0.0
    if len(FA) == 0 or len(FB) == 0:
        return float("inf")
    dab = point_mesh_distance(sample_surface(VA, FA, n_face_samples, seed), VB, FB).max()
    dba = point_mesh_distance(sample_surface(VB, FB, n_face_samples, seed + 1), VA, FA).max()
    return float(max(dab, dba))


def hausdorff_pymeshlab(VA, FA, VB, FB, samples: int = 20000) -> float:
    """The same measure by MeshLab's filter (single precision), for cross-checks."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(VA, float), np.asarray(FA, np.int32)))
    ms.add_mesh(pymeshlab.Mesh(np.asarray(VB, float), np.asarray(FB, np.int32)))
    span = np.ptp(np.concatenate([VA, VB]), axis=0)
    big = pymeshlab.PureValue(float(10 * np.linalg.norm(span) + 1.0))  # no cut-off
    kw = dict(samplevert=True, sampleedge=True, sampleface=True, samplenum=samples, maxdist=big)
    d1 = ms.get_hausdorff_distance(sampledmesh=0, targetmesh=1, **kw)["max"]
    d2 = ms.get_hausdorff_distance(sampledmesh=1, targetmesh=0, **kw)["max"]
    return float(max(d1, d2))
