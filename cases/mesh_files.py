"""Reading the user's mesh files: OBJ, OFF and STL by our own strict readers, PLY (and any
other format) through trimesh, then meshio.

A file that is not a valid triangle mesh raises :class:`~csgbench.harness.input_checks.InputFileError`
with one line naming the file and the defect (a line number where there is one), never a
library's internals: a face index out of range, 0 in an OBJ (whose indices start at 1), a
negative index reaching before the first vertex, an STL whose size does not match its
triangle count, an OFF whose header's counts do not match its body. Nothing is repaired.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from csgbench.harness.input_checks import InputFileError

from .shapes import merge_exact

__all__ = ["read_mesh_file", "read_obj", "read_off", "read_stl"]


def _fail(path: Path, what: str) -> InputFileError:
    return InputFileError(f"mesh file {str(path)!r}: {what}")


def _floats(path: Path, lineno: int, toks: list[str], what: str) -> list[float]:
    """The first three numbers of a line (NaN and inf are read: the input checks name them)."""
    if len(toks) >= 3:
        try:
            return [float(t) for t in toks[:3]]
        except ValueError:
            pass
    raise _fail(path, f"line {lineno}: {what} needs three numbers, got {' '.join(toks)[:80]!r}")


def _fan(poly: list[int]) -> list[list[int]]:
    """A polygon's fan of triangles (the polygon as given: no repair)."""
    return [[poly[0], poly[i], poly[i + 1]] for i in range(1, len(poly) - 1)]


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """``v`` and ``f`` lines of a Wavefront OBJ (polygons fanned); indices are 1-based, a
    negative one counts back from the last vertex read so far."""
    V: list[list[float]] = []
    F: list[list[int]] = []
    bad_first, bad_count = None, 0
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            line = raw.decode("utf-8", errors="replace").split("#", 1)[0]
            toks = line.split()
            if not toks:
                continue
            if toks[0] == "v":
                V.append(_floats(path, lineno, toks[1:], "a vertex"))
            elif toks[0] == "f":
                if len(toks) < 4:
                    raise _fail(path, f"line {lineno}: a face needs at least three vertices")
                poly = []
                for t in toks[1:]:
                    try:
                        i = int(t.split("/", 1)[0])
                    except ValueError:
                        raise _fail(path, f"line {lineno}: face vertex {t!r} is not an index") from None
                    if i == 0:
                        why = "index 0 (OBJ indices start at 1)"
                    elif i < 0 and len(V) + i < 0:
                        why = f"negative index {i} before the first vertex ({len(V)} read so far)"
                    else:
                        why = None
                    if why:
                        bad_count += 1
                        bad_first = bad_first or f"line {lineno}: {why}"
                        poly.append(-1)
                        continue
                    poly.append(i - 1 if i > 0 else len(V) + i)
                F.extend(_fan(poly))
    if bad_first:
        raise _fail(path, f"{bad_first} ({bad_count} bad face indices in all)")
    F_arr = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    over = F_arr >= len(V)
    if over.any():
        raise _fail(path, f"{int(over.sum())} face indices beyond the {len(V)} vertices "
                          f"(largest {int(F_arr.max()) + 1}; OBJ indices run 1..{len(V)})")
    return np.asarray(V, dtype=np.float64).reshape(-1, 3), F_arr


def _off_tokens(path: Path):
    """(line number, tokens) of the non-empty lines, comments dropped."""
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            toks = raw.decode("utf-8", errors="replace").split("#", 1)[0].split()
            if toks:
                yield lineno, toks


def read_off(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An ASCII OFF file: header ``OFF``, counts ``#V #F #E``, the vertices, the faces
    (``n i1 .. in``, 0-based; polygons fanned). The counts must match the body."""
    lines = _off_tokens(path)
    try:
        lineno, toks = next(lines)
    except StopIteration:
        raise _fail(path, "empty file") from None
    if not toks[0].upper().endswith("OFF"):
        raise _fail(path, f"line {lineno}: not an OFF header ({toks[0][:20]!r})")
    if toks[0].upper() != "OFF":
        raise _fail(path, f"line {lineno}: {toks[0][:20]!r} OFF files are not supported, only plain OFF")
    toks = toks[1:]
    if not toks:
        try:
            lineno, toks = next(lines)
        except StopIteration:
            raise _fail(path, "no vertex and face counts after the header") from None
    try:
        nv, nf = int(toks[0]), int(toks[1])
    except (ValueError, IndexError):
        raise _fail(path, f"line {lineno}: expected the counts '#V #F #E', got {' '.join(toks)!r}") from None
    V, F = [], []
    for k in range(nv):
        try:
            lineno, toks = next(lines)
        except StopIteration:
            raise _fail(path, f"the header declares {nv} vertices and {nf} faces but the file "
                              f"ends after {k} vertices") from None
        V.append(_floats(path, lineno, toks, "a vertex"))
    for k in range(nf):
        try:
            lineno, toks = next(lines)
        except StopIteration:
            raise _fail(path, f"the header declares {nf} faces but the file ends after {k}") from None
        try:
            n = int(toks[0])
            poly = [int(t) for t in toks[1:1 + n]]
        except ValueError:
            raise _fail(path, f"line {lineno}: a face must be 'n i1 .. in', got {' '.join(toks)!r}") from None
        if n < 3 or len(poly) != n:
            raise _fail(path, f"line {lineno}: a face of {n} vertices lists {len(poly)}")
        bad = [i for i in poly if not 0 <= i < nv]
        if bad:
            raise _fail(path, f"line {lineno}: face index {bad[0]} out of range 0..{nv - 1}")
        F.extend(_fan(poly))
    rest = next(lines, None)
    if rest is not None:
        raise _fail(path, f"line {rest[0]}: data after the {nv} vertices and {nf} faces the "
                          "header declares (its counts are wrong)")
    return np.asarray(V, dtype=np.float64).reshape(-1, 3), np.asarray(F, dtype=np.int64).reshape(-1, 3)


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A binary or ASCII STL as a triangle soup (3 vertices per facet; merged later)."""
    data = path.read_bytes()
    if data.lstrip()[:5].lower() == b"solid" and b"facet" in data[:4096]:
        return _read_ascii_stl(path, data)
    size = len(data)
    if size < 84:
        raise _fail(path, f"not an STL file: {size} bytes, a binary STL has at least 84 "
                          "and an ASCII one starts with 'solid'")
    (n,) = struct.unpack_from("<I", data, 80)
    if size != 84 + 50 * n:
        raise _fail(path, f"not a valid binary STL: it declares {n} triangles "
                          f"({84 + 50 * n} bytes) but has {size} bytes (truncated or not an STL)")
    rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                              ("a", "<u2")]), count=n, offset=84)
    V = rec["v"].reshape(-1, 3).astype(np.float64)
    return V, np.arange(len(V), dtype=np.int64).reshape(-1, 3)


def _read_ascii_stl(path: Path, data: bytes) -> tuple[np.ndarray, np.ndarray]:
    V, facet = [], 0
    for lineno, raw in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        toks = raw.split()
        if not toks:
            continue
        if toks[0] == "vertex":
            V.append(_floats(path, lineno, toks[1:], "a vertex"))
            facet += 1
        elif toks[0] == "endfacet":
            if facet != 3:
                raise _fail(path, f"line {lineno}: a facet with {facet} vertices, not 3")
            facet = 0
    if facet:
        raise _fail(path, "truncated: the last facet is not ended")
    return np.asarray(V, dtype=np.float64).reshape(-1, 3), \
        np.arange(len(V), dtype=np.int64).reshape(-1, 3)


_OWN_READERS = {".obj": read_obj, ".off": read_off, ".stl": read_stl}


def _read_with_libraries(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """trimesh, then meshio; their failure becomes one line naming the file."""
    try:
        import trimesh
        m = trimesh.load(str(path), process=False, force="mesh")
        return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
    except Exception as exc:  # noqa: BLE001 - any reader failure is the file's defect
        first = exc
    try:
        import meshio
        mm = meshio.read(str(path))
        tris = [c.data for c in mm.cells if c.type == "triangle"]
        if not tris:
            raise _fail(path, "no triangles")
        return np.asarray(mm.points, dtype=np.float64)[:, :3], np.vstack(tris).astype(np.int64)
    except InputFileError:
        raise
    except (Exception, SystemExit):  # noqa: BLE001 - meshio exits on a file it cannot read
        pass
    what = str(first).strip().splitlines()[0][:200] if str(first).strip() else type(first).__name__
    kind = path.suffix.lstrip(".").upper() or "a mesh"
    raise _fail(path, f"cannot be read as {kind}: {what}")


def read_mesh_file(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read an OBJ/PLY/OFF/STL (or anything trimesh or meshio reads) as an indexed triangle
    mesh: vertices with bit-identical positions merged, faces as they are (no orientation fixing, no removal of degenerate or duplicate
    faces, so bad input stays visible to the input checks).

    Raises :class:`InputFileError` naming the file and its defect.

    Returns
    -------
    V : #V by 3 float64
    F : #F by 3 int64
    """
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "not found")
    reader = _OWN_READERS.get(path.suffix.lower(), _read_with_libraries)
    try:
        V, F = reader(path)
    except (OSError, UnicodeError, MemoryError) as exc:
        raise _fail(path, f"cannot be read: {exc}") from None
    if len(V) == 0:
        raise _fail(path, "no vertices")
    if len(F) == 0:
        raise _fail(path, f"no triangles ({len(V)} vertices only)")
    bad = (F < 0) | (F >= len(V))
    if bad.any():
        raise _fail(path, f"{int(bad.sum())} face indices out of range 0..{len(V) - 1}")
    # an STL shares no vertex and an OBJ with texture coordinates is split by them
    return merge_exact(V, F)
