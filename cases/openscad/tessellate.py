"""OpenSCAD's primitives as triangle meshes, tessellated by the rules of OpenSCAD 2021.01.

The rules (from OpenSCAD's manual, "Circle resolution: $fa, $fs, and $fn", and its
primitive generators), written here in our own code:

* fragments of a circle of radius ``r``: 3 when ``r`` is below the grid (2^-20); else
  ``max(floor($fn), 3)`` when ``$fn > 0``; else ``ceil(max(min(360 / $fa, 2 pi r / $fs), 5))``.
* a circle's points are at angles ``360 i / n`` degrees, ``i = 0..n-1``, starting on +x.
* a sphere has ``(n + 1) // 2`` rings, ring ``i`` at polar angle ``180 (i + 0.5) / rings``
  (so no vertex sits on a pole); its top and bottom rings are closed by n-gons.
* a cylinder has one circle at each end (of ``r1`` below, ``r2`` above) with the fragments of
  ``max(r1, r2)``; ``z`` from 0 to ``h``, or ``-h/2`` to ``h/2`` when centred; a zero radius
  is an apex.
* a cube spans ``[0, s]`` per axis, or ``[-s/2, s/2]`` when centred.

Angles go through :func:`sin_degrees` / :func:`cos_degrees`, which, as OpenSCAD's do, return
exact values at multiples of 30 and 45 degrees (so a 4-gon has exact corners).

A degenerate primitive (a non-positive size, both radii zero) is empty: ``None``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["fragments", "sin_degrees", "cos_degrees", "cube", "sphere", "cylinder",
           "polygons_to_mesh", "GRID_FINE"]

#: OpenSCAD's finest grid: radii below it get the minimal 3 fragments.
GRID_FINE = 2.0 ** -20


def fragments(r: float, fn: float = 0.0, fs: float = 2.0, fa: float = 12.0) -> int:
    """The number of fragments OpenSCAD 2021.01 gives a circle of radius ``r``."""
    if r < GRID_FINE or not math.isfinite(fn):
        return 3
    if fn > 0.0:
        return int(fn) if fn >= 3 else 3
    return int(math.ceil(max(min(360.0 / fa, r * 2.0 * math.pi / fs), 5.0)))


def sin_degrees(x: float) -> float:
    """``sin`` of ``x`` degrees, exact at multiples of 30 and 45 degrees."""
    x = math.fmod(x, 360.0)
    if x < 0:
        x += 360.0
    negate = x >= 180.0
    if negate:
        x -= 180.0
    if x > 90.0:
        x = 180.0 - x
    if x == 0.0:
        s = 0.0
    elif x == 30.0:
        s = 0.5
    elif x == 45.0:
        s = math.sqrt(0.5)
    elif x == 60.0:
        s = math.sqrt(3.0) / 2.0
    elif x == 90.0:
        s = 1.0
    else:
        s = math.sin(math.radians(x))
    return -s if negate else s


def cos_degrees(x: float) -> float:
    """``cos`` of ``x`` degrees, exact at multiples of 30 and 45 degrees."""
    return sin_degrees(x + 90.0)


def _circle(r: float, n: int) -> list[tuple[float, float]]:
    return [(r * cos_degrees(360.0 * i / n), r * sin_degrees(360.0 * i / n)) for i in range(n)]


def polygons_to_mesh(points, polygons, drop_degenerate: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate polygons (lists of indices into ``points``) and merge vertices with
    equal coordinates (an apex written once per fragment becomes one vertex). With
    ``drop_degenerate``, triangles whose corners merge into fewer than three vertices are
    dropped (a generated apex); a file's faces are kept as written."""
    from csgbench.cases.shapes import merge_exact
    tris = [(poly[0], poly[a], poly[a + 1]) for poly in polygons for a in range(1, len(poly) - 1)]
    V, F = merge_exact(np.asarray(points, dtype=np.float64).reshape(-1, 3),
                       np.asarray(tris, dtype=np.int64).reshape(-1, 3))
    if drop_degenerate:
        F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 0] != F[:, 2])]
    used, renum = np.unique(F.reshape(-1), return_inverse=True)
    return V[used], renum.reshape(-1, 3).astype(np.int64)


def _outward(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The generators below wind every face the same way; flip all if that way is inward."""
    from csgbench.harness.mesh import signed_volume
    return (V, F[:, ::-1].copy()) if signed_volume(V, F) < 0 else (V, F)


def cube(size, center: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """OpenSCAD's ``cube(size, center)``: 8 corners, 6 quads split in two."""
    s = np.broadcast_to(np.asarray(size, dtype=np.float64).reshape(-1), (3,)).copy() \
        if np.size(size) in (1, 3) else None
    if s is None:
        raise ValueError(f"cube: size {size!r} is neither a number nor a 3-vector")
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        return None
    lo = -s / 2 if center else np.zeros(3)
    hi = s / 2 if center else s
    pts = [(x, y, z) for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    # corner k = x + 2 y + 4 z (bits); each quad counter-clockwise seen from outside
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return _outward(*polygons_to_mesh(pts, quads))


def sphere(r: float, fn: float = 0.0, fs: float = 2.0, fa: float = 12.0) \
        -> tuple[np.ndarray, np.ndarray] | None:
    """OpenSCAD's ``sphere(r)``: rings of ``fragments(r)`` points, capped by two n-gons."""
    if not math.isfinite(r) or r <= 0:
        return None
    n = fragments(r, fn, fs, fa)
    rings = (n + 1) // 2
    pts: list[tuple[float, float, float]] = []
    for i in range(rings):
        phi = 180.0 * (i + 0.5) / rings
        rr, z = r * sin_degrees(phi), r * cos_degrees(phi)
        pts += [(x, y, z) for x, y in _circle(rr, n)]
    polys = [list(range(n))]                             # top cap, facing +z
    for i in range(rings - 1):
        a, b = i * n, (i + 1) * n
        for j in range(n):
            k = (j + 1) % n
            polys += [[a + j, b + j, b + k], [a + j, b + k, a + k]]
    polys.append([(rings - 1) * n + j for j in range(n)][::-1])  # bottom cap, facing -z
    return _outward(*polygons_to_mesh(pts, polys))


def cylinder(h: float, r1: float, r2: float, center: bool = False, fn: float = 0.0,
             fs: float = 2.0, fa: float = 12.0) -> tuple[np.ndarray, np.ndarray] | None:
    """OpenSCAD's ``cylinder(h, r1, r2, center)``: two circles of ``fragments(max(r1, r2))``
    points; the sides are quads when ``r1 == r2``, triangles otherwise."""
    if not all(map(math.isfinite, (h, r1, r2))) or h <= 0 or r1 < 0 or r2 < 0 \
            or (r1 <= 0 and r2 <= 0):
        return None
    n = fragments(max(r1, r2), fn, fs, fa)
    z1, z2 = (-h / 2.0, h / 2.0) if center else (0.0, h)
    pts = [(x, y, z1) for x, y in _circle(r1, n)] + [(x, y, z2) for x, y in _circle(r2, n)]
    polys: list[list[int]] = []
    for i in range(n):
        j = (i + 1) % n
        if r1 == r2:
            polys.append([i, j, n + j, n + i])
        else:
            if r1 > 0:
                polys.append([i, j, n + i])
            if r2 > 0:
                polys.append([n + i, j, n + j])
    if r1 > 0:
        polys.append(list(range(n))[::-1])
    if r2 > 0:
        polys.append(list(range(n, 2 * n)))
    return _outward(*polygons_to_mesh(pts, polys))
