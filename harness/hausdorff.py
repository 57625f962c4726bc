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


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each p[i] to the segment [a[i], b[i]] (a zero-length one: to a[i])."""
    ab, ap = b - a, p - a
    den = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(den > 0, np.einsum("ij,ij->i", ap, ab) / den, 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(ap - t[:, None] * ab, axis=1)


def _plane_and_inside(pa, pb, pc, n, nn):
    """Distance to the plane and whether the point projects inside, from the corners
    relative to the point and the normal ``n`` (length ``nn``)."""
    s1 = np.einsum("ij,ij->i", np.cross(pa, pb), n)
    s2 = np.einsum("ij,ij->i", np.cross(pb, pc), n)
    s3 = np.einsum("ij,ij->i", np.cross(pc, pa), n)
    inside = (s1 >= 0) & (s2 >= 0) & (s3 >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        plane = (np.abs(np.einsum("ij,ij->i", n, pa)) / nn).astype(np.float64)
    return plane, inside


def _point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from each point p[i] to triangle (a[i], b[i], c[i]) (vectorised).

    The nearest of the three edges, or the distance to the plane when the point projects
    inside the triangle. Unlike the closest-point-by-regions formulas (products of dot
    products that cancel), every term here stays accurate for needles and slivers, which
    exact evaluators produce: a region formula put a point lying on a sliver's plane 1.8e-9
    away from it (about 1e-9 of the box), a false identity failure.
    """
    d = np.minimum(np.minimum(_segment_distance(p, a, b), _segment_distance(p, b, c)),
                   _segment_distance(p, c, a))
    # The normal of a sliver is the small difference of large products, so rows whose
    # normal is short against its edges (needles, slivers) are redone in extended precision
    # (64-bit products): their direction stays accurate where doubles lose it.
    pa, pb, pc = a - p, b - p, c - p
    e1, e2 = pb - pa, pc - pa
    n = np.cross(e1, e2)
    nn = np.linalg.norm(n, axis=1)
    thin = nn < 1e-3 * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    plane, inside = _plane_and_inside(pa, pb, pc, n, nn)
    if thin.any():
        L = np.longdouble
        qa, qb, qc = a[thin].astype(L) - p[thin], b[thin].astype(L) - p[thin], c[thin].astype(L) - p[thin]
        m = np.cross(qb - qa, qc - qa)
        plane[thin], inside[thin] = _plane_and_inside(qa, qb, qc, m,
                                                      np.sqrt(np.einsum("ij,ij->i", m, m)))
    # (a row whose normal vanishes, in doubles or only in extended precision, is a segment:
    # its edges gave the distance, and its plane distance is 0 / 0)
    inside &= (nn > 0) & np.isfinite(plane)
    d[inside] = np.minimum(d[inside], plane[inside])
    return d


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
