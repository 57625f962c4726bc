"""Closed, outward-oriented triangle meshes of simple solids, and rigid transforms.

Every generator returns ``(V, F)``: ``V`` #V by 3 float64 vertex positions, ``F`` #F by 3
int64 triangles, counter-clockwise seen from outside (positive signed volume), indexed (a
position appears once), without degenerate or duplicate faces. numpy only.
"""
from __future__ import annotations

import numpy as np

__all__ = ["uv_sphere", "icosphere", "box", "box_subdivided", "cylinder", "torus",
           "transform", "random_rotation", "rotation_about", "merge_exact", "concatenate",
           "flip"]


def _vec3(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64).reshape(-1)
    if a.shape == (1,):
        a = np.repeat(a, 3)
    if a.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got {x!r}")
    return a


def _out(V, F) -> tuple[np.ndarray, np.ndarray]:
    return (np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3),
            np.ascontiguousarray(F, dtype=np.int64).reshape(-1, 3))


def uv_sphere(center=(0.0, 0.0, 0.0), radius: float = 1.0, slices: int = 10,
              stacks: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Latitude-longitude sphere.

    Parameters
    ----------
    center : 3-vector
    radius : float
    slices : int
        Meridians (>= 3).
    stacks : int
        Latitude bands from pole to pole (>= 2).

    Returns
    -------
    V : #V by 3 float64, ``#V = 2 + slices * (stacks - 1)``
    F : #F by 3 int64, ``#F = 2 * slices * (stacks - 1)`` (180 for 10 by 10, as Sheng's
        Ring scene)
    """
    if slices < 3 or stacks < 2:
        raise ValueError(f"uv_sphere needs slices >= 3 and stacks >= 2, got {slices}, {stacks}")
    c = _vec3(center, "center")
    theta = np.pi * np.arange(1, stacks) / stacks          # polar angle of the inner rings
    phi = 2.0 * np.pi * np.arange(slices) / slices
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), st * np.sin(phi), np.repeat(ct, slices, axis=1)], axis=-1)
    V = np.vstack([[0.0, 0.0, 1.0], ring.reshape(-1, 3), [0.0, 0.0, -1.0]]) * radius + c
    top, bottom = 0, 1 + slices * (stacks - 1)
    j = np.arange(slices)
    jn = (j + 1) % slices
    faces = [np.stack([np.full(slices, top), 1 + j, 1 + jn], axis=1)]
    for i in range(stacks - 2):
        a, b = 1 + i * slices, 1 + (i + 1) * slices
        faces.append(np.stack([a + j, b + j, b + jn], axis=1))
        faces.append(np.stack([a + j, b + jn, a + jn], axis=1))
    last = 1 + (stacks - 2) * slices
    faces.append(np.stack([np.full(slices, bottom), last + jn, last + j], axis=1))
    return _out(V, np.vstack(faces))


def icosphere(center=(0.0, 0.0, 0.0), radius: float = 1.0,
              subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Geodesic sphere: an icosahedron with each triangle split in four ``subdivisions``
    times, vertices projected on the sphere.

    Returns
    -------
    V : #V by 3 float64, ``#V = 10 * 4**subdivisions + 2``
    F : #F by 3 int64, ``#F = 20 * 4**subdivisions``
    """
    if subdivisions < 0:
        raise ValueError("subdivisions must be >= 0")
    t = (1.0 + 5.0 ** 0.5) / 2.0
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0],
                  [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
                  [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                  [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                  [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    for _ in range(subdivisions):
        # one new vertex per undirected edge, shared by the two faces of the edge
        e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        key = np.sort(e, axis=1)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        mid = len(V) + inv.reshape(3, -1).T              # per face: m01, m12, m20
        V = np.vstack([V, 0.5 * (V[uniq[:, 0]] + V[uniq[:, 1]])])
        a, b, c = F.T
        m01, m12, m20 = mid.T
        F = np.vstack([np.stack([a, m01, m20], 1), np.stack([b, m12, m01], 1),
                       np.stack([c, m20, m12], 1), np.stack([m01, m12, m20], 1)])
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    return _out(V * radius + _vec3(center, "center"), F)


def box(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box ``[lo, hi]``: 8 vertices, 12 faces."""
    return box_subdivided(lo, hi, 1)


def box_subdivided(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0),
                   n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box with each side an ``n`` by ``n`` grid of squares.

    Returns
    -------
    V : #V by 3 float64 (``6 n**2 + 2``)
    F : #F by 3 int64 (``12 n**2``)
    """
    lo, hi = _vec3(lo, "lo"), _vec3(hi, "hi")
    if not np.all(hi > lo):
        raise ValueError(f"box needs lo < hi, got {lo}, {hi}")
    n = int(n)
    if n < 1:
        raise ValueError("n must be >= 1")
    # one coordinate array per axis, so a vertex shared by two sides is bit-identical
    ticks = [lo[k] + (hi[k] - lo[k]) * (np.arange(n + 1) / n) for k in range(3)]
    for k in range(3):
        ticks[k][-1] = hi[k]
    Vs, Fs, base = [], [], 0
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3           # (u, v, axis) is right-handed
        for side, w in ((1, hi[axis]), (-1, lo[axis])):
            uu, vv = np.meshgrid(ticks[u], ticks[v], indexing="ij")
            P = np.empty(uu.shape + (3,))
            P[..., u], P[..., v], P[..., axis] = uu, vv, w
            idx = base + np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
            a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
            c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
            if side > 0:   # normal +axis: counter-clockwise in the (u, v) plane
                f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
            else:
                f = np.concatenate([np.stack([a, c, b], 1), np.stack([a, d, c], 1)])
            Vs.append(P.reshape(-1, 3))
            Fs.append(f)
            base += (n + 1) ** 2
    return merge_exact(np.vstack(Vs), np.vstack(Fs))


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors making a right-handed orthonormal frame ``(e1, e2, axis/|axis|)``."""
    w = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(helper, w)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(w, e1)


def cylinder(p0=(0.0, 0.0, -1.0), p1=(0.0, 0.0, 1.0), radius: float = 1.0,
             segments: int = 32, rings: int = 1,
             phase: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder from ``p0`` to ``p1``: the side split in ``rings`` bands of
    ``segments`` quads (two triangles each), the caps fans around a centre vertex.

    Parameters
    ----------
    p0, p1 : 3-vectors
        Centres of the two caps.
    radius : float
    segments : int
        Vertices around (>= 3).
    rings : int
        Bands along the axis (>= 1).
    phase : float
        Angle (radians) of the first vertex around the axis.

    Returns
    -------
    V : #V by 3 float64 (``segments * (rings + 1) + 2``)
    F : #F by 3 int64 (``2 * segments * (rings + 1)``)
    """
    if segments < 3 or rings < 1:
        raise ValueError(f"cylinder needs segments >= 3 and rings >= 1, got {segments}, {rings}")
    p0, p1 = _vec3(p0, "p0"), _vec3(p1, "p1")
    axis = p1 - p0
    if not np.linalg.norm(axis) > 0:
        raise ValueError("cylinder needs p0 != p1")
    e1, e2 = _frame(axis)
    phi = phase + 2.0 * np.pi * np.arange(segments) / segments
    circle = radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    s = np.arange(rings + 1) / rings
    along = p0 + s[:, None] * axis
    along[-1] = p1
    V = np.vstack([(along[:, None, :] + circle[None, :, :]).reshape(-1, 3), p0, p1])
    c0, c1 = len(V) - 2, len(V) - 1
    j = np.arange(segments)
    jn = (j + 1) % segments
    faces = []
    for i in range(rings):
        a, b = i * segments, (i + 1) * segments
        faces.append(np.stack([a + j, a + jn, b + jn], 1))
        faces.append(np.stack([a + j, b + jn, b + j], 1))
    top = rings * segments
    faces.append(np.stack([np.full(segments, c0), jn, j], 1))
    faces.append(np.stack([np.full(segments, c1), top + j, top + jn], 1))
    return _out(V, np.vstack(faces))


def torus(center=(0.0, 0.0, 0.0), R: float = 1.0, r: float = 0.25, major: int = 40,
          minor: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Torus around the z axis through ``center``.

    Parameters
    ----------
    R : float
        Radius of the core circle.
    r : float
        Tube radius (``0 < r < R``).
    major, minor : int
        Segments around the core circle and around the tube.

    Returns
    -------
    V : #V by 3 float64 (``major * minor``)
    F : #F by 3 int64 (``2 * major * minor``; 1600 for Sheng's 40 by 20 ring)
    """
    if not 0 < r < R:
        raise ValueError(f"torus needs 0 < r < R, got r={r}, R={R}")
    if major < 3 or minor < 3:
        raise ValueError("torus needs major >= 3 and minor >= 3")
    u = 2.0 * np.pi * np.arange(major) / major
    v = 2.0 * np.pi * np.arange(minor) / minor
    uu, vv = np.meshgrid(u, v, indexing="ij")
    rho = R + r * np.cos(vv)
    V = np.stack([rho * np.cos(uu), rho * np.sin(uu), r * np.sin(vv)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(major), np.arange(minor), indexing="ij")
    i, j = i.ravel(), j.ravel()
    a = i * minor + j
    b = ((i + 1) % major) * minor + j
    c = ((i + 1) % major) * minor + (j + 1) % minor
    d = i * minor + (j + 1) % minor
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return _out(V + _vec3(center, "center"), F)


# ---------------------------------------------------------------- transforms and helpers
def transform(V: np.ndarray, R: np.ndarray | None = None, t=None,
              scale: float = 1.0) -> np.ndarray:
    """``scale * V @ R.T + t``: scale, then rotate, then translate.

    Parameters
    ----------
    V : #V by 3 float64
    R : 3 by 3 rotation matrix or None (identity)
    t : 3-vector or None (zero)
    scale : float
    """
    W = np.asarray(V, dtype=np.float64).reshape(-1, 3) * float(scale)
    if R is not None:
        W = W @ np.asarray(R, dtype=np.float64).T
    if t is not None:
        W = W + _vec3(t, "t")
    return np.ascontiguousarray(W)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly distributed rotation matrix (from a normalized Gaussian quaternion)."""
    q = rng.standard_normal(4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotation_about(axis, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` radians about ``axis`` (Rodrigues' formula)."""
    k = _vec3(axis, "axis")
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def merge_exact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices with bit-identical positions (faces are kept as they are, even if they
    become degenerate). The merged vertices are ordered by first use in ``V``."""
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if len(V) == 0:
        return _out(V, F)
    V = V + 0.0  # -0.0 and 0.0 are one position
    _, first, inv = np.unique(V, axis=0, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(first)                      # keep the original order of first uses
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return _out(V[first[order]], rank[inv][F])


def concatenate(meshes) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of several ``(V, F)`` (indices offset; no merging)."""
    Vs, Fs, base = [], [], 0
    for V, F in meshes:
        Vs.append(np.asarray(V, dtype=np.float64).reshape(-1, 3))
        Fs.append(np.asarray(F, dtype=np.int64).reshape(-1, 3) + base)
        base += len(Vs[-1])
    return _out(np.vstack(Vs), np.vstack(Fs))


def flip(F: np.ndarray) -> np.ndarray:
    """Faces with reversed orientation (inside-out)."""
    return np.ascontiguousarray(np.asarray(F, dtype=np.int64)[:, ::-1])


def reordered(V: np.ndarray, F: np.ndarray, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The same oriented triangles as another mesh: vertices and faces in a seeded random
    order, each face's corners rotated by a random 0-2 steps (orientation kept).

    An *equivalent operand* of ``(V, F)``: the same surface point for point and triangle for
    triangle, but a distinct mesh, so an evaluator must find the coincidence itself (rather
    than being handed one primitive twice, see :mod:`csgbench.harness.program`).
    """
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(V))           # new vertex i is old vertex order[i]
    new_index = np.empty_like(order)
    new_index[order] = np.arange(len(V))
    F2 = new_index[F][rng.permutation(len(F))]
    shift = rng.integers(0, 3, len(F2))
    F2 = np.take_along_axis(F2, (np.arange(3) + shift[:, None]) % 3, axis=1)
    return _out(V[order], F2)
