"""Barki et al. 2015, §8.2 and Fig. 10: grids of unit cubes with non-manifold edges/vertices.

A grid is one primitive: the boundary of the union of the occupied cells of an
``nx`` by ``ny`` by ``nz`` lattice, each boundary cell face split into two triangles, vertices
on the lattice merged. Cells meeting along a face merge (no inner faces), cells meeting only
along an edge make that edge non-manifold (four faces, two each way), cells meeting only at a
corner make that vertex non-manifold. The mesh is closed and oriented (every directed edge
matched by its reverse) with positive volume.
"""
from __future__ import annotations

import numpy as np

from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union

from . import shapes
from .converters import choice, flag
from .registry import case

PATTERNS = ("checker", "edge", "vertex")
OPS = {"none": None, "union": Union, "intersection": Intersection, "difference": Difference}
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
        "xy": (1.0, 1.0, 0.0), "xyz": (1.0, 1.0, 1.0)}


def occupancy(nx: int, ny: int, nz: int, pattern: str) -> np.ndarray:
    """Boolean ``nx`` by ``ny`` by ``nz`` array of the occupied cells.

    * ``checker`` -- ``i + j + k`` even: cells meet along edges only (2x2x2 is Barki's
      Fig. 10(a): four cubes, 48 faces, six non-manifold edges);
    * ``edge`` -- ``i + j`` even, every layer: checkerboard columns meeting along vertical
      non-manifold edges only;
    * ``vertex`` -- ``i``, ``j``, ``k`` all even or all odd: cells meet at corners only
      (non-manifold vertices, no non-manifold edge); needs ``nz >= 2`` for any contact.
    """
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    if pattern == "checker":
        return (i + j + k) % 2 == 0
    if pattern == "edge":
        return (i + j) % 2 == 0
    if pattern == "vertex":
        return (i % 2 == j % 2) & (j % 2 == k % 2)
    raise ValueError(f"pattern must be one of {', '.join(PATTERNS)}")


def voxel_boundary(occ: np.ndarray, size: float = 1.0,
                   origin=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """The boundary of the union of the occupied cells, as an indexed triangle mesh.

    Parameters
    ----------
    occ : nx by ny by nz bool
    size : float
        Edge length of a cell.
    origin : 3-vector
        Position of the corner of cell (0, 0, 0).

    Returns
    -------
    V : #V by 3 float64 (lattice points used, exactly ``origin + size * index``)
    F : #F by 3 int64 (two triangles per exposed cell face, outward)
    """
    occ = np.asarray(occ, dtype=bool)
    if occ.ndim != 3 or not occ.any():
        raise ValueError("occupancy must be a non-empty 3-d array with an occupied cell")
    pad = np.pad(occ, 1)
    quads = []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3          # (u, v, axis) right-handed
        for side in (1, -1):
            nb = np.roll(pad, -side, axis=axis)
            cells = np.argwhere(pad & ~nb) - 1          # cells with this face exposed
            if len(cells) == 0:
                continue
            base = cells.copy()
            if side > 0:
                base[:, axis] += 1
            du, dv = np.zeros(3, int), np.zeros(3, int)
            du[u], dv[v] = 1, 1
            c0, c1, c2, c3 = base, base + du, base + du + dv, base + dv
            q = np.stack([c0, c1, c2, c3], 1) if side > 0 else np.stack([c0, c3, c2, c1], 1)
            quads.append(q)
    Q = np.concatenate(quads)                            # #Q by 4 by 3 lattice points
    pts, inv = np.unique(Q.reshape(-1, 3), axis=0, return_inverse=True)
    Qi = inv.reshape(-1, 4)
    F = np.concatenate([Qi[:, [0, 1, 2]], Qi[:, [0, 2, 3]]])
    V = np.asarray(origin, dtype=np.float64) + size * pts.astype(np.float64)
    return np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int64)


@case("cube_grid",
      "Barki 2015 §8.2/Fig. 10: one primitive made of unit cubes of a grid that meet only "
      "along edges (checker, edge) or only at corners (vertex): closed, oriented, "
      "non-manifold. With op, combined with a copy translated by shift cells along axis (and "
      "complemented if flip): shift=1 on a checker makes faces coincide fully (with opposite "
      "orientation), shift=0.5 partly, shift=0 gives an equivalent copy.",
      {"nx": (3, int, "cells along x"),
       "ny": (3, int, "cells along y"),
       "nz": (1, int, "cells along z"),
       "pattern": ("checker", choice(*PATTERNS), "checker (i+j+k even), edge (i+j even), "
                   "vertex (i, j, k of one parity)"),
       "op": ("none", choice(*OPS), "none (the grid alone), union, intersection or "
              "difference of the grid and its translated copy"),
       "shift": (1.0, float, "translation of the copy, in cells"),
       "axis": ("x", choice(*AXES), "direction of the translation: x, y, z, xy or xyz"),
       "flip": (0, flag, "1: use the complement of the copy (Barki's flipped operand)")})
def cube_grid(nx: int, ny: int, nz: int, pattern: str, op: str, shift: float, axis: str,
              flip: int):
    if min(nx, ny, nz) < 1 or nx * ny * nz > 100_000:
        raise ValueError("cube_grid: nx, ny, nz must be >= 1 (at most 100,000 cells)")
    if pattern == "vertex" and nz < 2:
        raise ValueError("cube_grid: pattern=vertex needs nz >= 2 (cubes meet at corners "
                         "only across layers)")
    V, F = voxel_boundary(occupancy(nx, ny, nz, pattern))
    grid = Primitive("grid", V, F)
    if OPS[op] is None:
        return grid
    t = shift * np.asarray(AXES[axis])
    copy = Primitive("grid_copy", shapes.transform(V, None, t), F.copy())
    return OPS[op](grid, Complement(copy) if flip else copy)
