"""Mesh files an OpenSCAD ``import()`` names: OFF read by our own reader (polygons split into
fans, as the engines of the thingiCSG collection do), STL and OBJ by :func:`read_mesh_file`."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from csgbench.cases.models import read_mesh_file

from .tessellate import polygons_to_mesh

__all__ = ["read_import", "read_off", "MESH_IMPORTS"]

#: import() extensions read as meshes here; any other import (DXF, SVG) is 2-D and goes to
#: the openscad CLI inside its parent node.
MESH_IMPORTS = (".off", ".stl", ".obj")


def read_off(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """An OFF file as triangles: each polygon a fan from its first corner, orientation as
    written, equal positions merged.

    Raises
    ------
    ValueError
        The file is not OFF, is truncated, or names a vertex that does not exist; the
        message names the file and the line.
    """
    path = Path(path)
    words: list[tuple[str, int]] = []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            line = line.split("#", 1)[0]
            words += [(w, lineno) for w in line.split()]
    if not words or not words[0][0].upper().endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file (no OFF header)")
    if words[0][0].upper() != "OFF":
        raise ValueError(f"{path}: {words[0][0]} files are not read (only plain OFF)")
    pos = 1

    def number(kind=float):
        nonlocal pos
        if pos >= len(words):
            raise ValueError(f"{path}: the file ends early (expected more numbers)")
        w, lineno = words[pos]
        pos += 1
        try:
            return kind(w)
        except ValueError:
            raise ValueError(f"{path}: line {lineno}: {w!r} is not a number") from None

    nv, nf = number(int), number(int)
    number(int)  # edge count, unused
    points = [(number(), number(), number()) for _ in range(nv)]
    polygons = []
    for _ in range(nf):
        lineno = words[pos][1] if pos < len(words) else "end"
        k = number(int)
        poly = [number(int) for _ in range(k)]
        bad = [i for i in poly if not 0 <= i < nv]
        if bad:
            raise ValueError(f"{path}: line {lineno}: face names vertex {bad[0]}, the file has {nv}")
        polygons.append(poly)
        # colour values may follow a face on its line: skip the rest of that line
        while pos < len(words) and words[pos][1] == lineno:
            pos += 1
    return polygons_to_mesh(points, polygons, drop_degenerate=False)


def read_import(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of an ``import(file=path)`` (OFF, STL or OBJ)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"import file {str(path)!r} not found")
    if path.suffix.lower() == ".off":
        return read_off(path)
    return read_mesh_file(path)
