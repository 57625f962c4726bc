"""Real models at lower resolutions: quadric edge-collapse decimation (pymeshlab), checked.

The identity sweeps need real geometry in thousands of cases; at full resolution (13K–97K
faces) a single CGAL Nef side takes minutes, so the sweeps also draw each model decimated to
a few thousand faces. A decimated mesh is only used when it is still closed, consistently
oriented and free of self-intersections (decided exactly by the ``self_intersection_test``
the caller passes in, ncsg's validation in the identity sweeps), so it stays inside the class
of inputs the laws are about (the ``self_intersecting`` identity family passes none: closed
and oriented is enough there). Results are cached on disk (``cache_dir``), keyed by the
source file's content and the target, because a sweep's batch workers are separate processes
and decimating the horse takes seconds.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Callable

import numpy as np

from csgbench.harness.atomic import atomic_write

__all__ = ["decimate", "decimated_model", "check_operand", "DecimationError", "SelfIntersectionTest"]

#: ``test(name, V, F)``: the defect of a closed, oriented mesh that intersects itself (its
#: text), or None (:func:`csgbench.evaluator.adapter.self_intersection_defect` is one)
SelfIntersectionTest = Callable[[str, np.ndarray, np.ndarray], "str | None"]


class DecimationError(ValueError):
    """The decimated mesh is not a valid operand (open, misoriented, self-intersecting)."""


def decimate(V: np.ndarray, F: np.ndarray, target_faces: int,
             self_intersection_test: SelfIntersectionTest | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """``(V, F)`` decimated to about ``target_faces`` triangles, topology preserved.

    Parameters
    ----------
    V : (#V, 3) float array
    F : (#F, 3) int array
    target_faces : int
    self_intersection_test : refuse a result it finds intersecting itself (None: accept it
        if closed and oriented)

    Raises
    ------
    DecimationError
        pymeshlab is missing, or the result is not closed and oriented, or it intersects
        itself.
    """
    try:
        import pymeshlab
    except ImportError as exc:
        raise DecimationError(f"pymeshlab is not installed: {exc}") from exc
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(V, np.float64), np.asarray(F, np.int32)))
    ms.meshing_decimation_quadric_edge_collapse(
        targetfacenum=int(target_faces), preservenormal=True, preservetopology=True,
        qualitythr=0.5, optimalplacement=True, planarquadric=True)
    ms.meshing_remove_unreferenced_vertices()
    m = ms.current_mesh()
    V2 = np.ascontiguousarray(m.vertex_matrix(), dtype=np.float64)
    F2 = np.ascontiguousarray(m.face_matrix(), dtype=np.int64)
    check_operand(V2, F2, self_intersection_test)
    return V2, F2


def check_operand(V: np.ndarray, F: np.ndarray,
                  self_intersection_test: SelfIntersectionTest | None = None) -> None:
    """Raise :class:`DecimationError` unless the mesh is closed, oriented and (when a
    ``self_intersection_test`` is given) free of self-intersections."""
    from csgbench.harness.mesh import inspect_mesh
    rep = inspect_mesh(V, F)
    if not (rep.closed and rep.oriented):
        raise DecimationError(f"decimated mesh not closed and oriented "
                              f"({rep.boundary_edges} boundary edges)")
    defect = self_intersection_test("decimated", V, F) if self_intersection_test else None
    if defect:
        raise DecimationError(f"decimated mesh rejected: {defect}")


def decimated_model(path: str | os.PathLike, target_faces: int,
                    cache_dir: str | os.PathLike | None = None,
                    self_intersection_test: SelfIntersectionTest | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The model file at ``path`` decimated to ``target_faces`` (cached in ``cache_dir``,
    separately for the two checks).

    A failed check is cached too (as the error text), so it is not retried by every worker.
    """
    from csgbench.cases.models import read_mesh_file
    path = Path(path)
    cached = None
    if cache_dir is not None:
        st = path.stat()  # (the file's identity without reading it: name, size, mtime)
        key = hashlib.sha1(f"{path.resolve()}:{st.st_size}:{st.st_mtime_ns}".encode()).hexdigest()[:16]
        check = ".si" if self_intersection_test is None else ""  # (not checked for them)
        cached = Path(cache_dir) / f"{path.stem}.{key}.{int(target_faces)}{check}.npz"
        if cached.exists():
            try:
                with np.load(cached) as z:
                    error = str(z["error"]) if "error" in z else None
                    V, F = (None, None) if error else (z["V"], z["F"])
            except (OSError, ValueError, KeyError):
                pass  # unreadable (a killed run's file): decimate again
            else:
                if error:
                    raise DecimationError(error)
                return V, F
    V, F = read_mesh_file(path)
    try:
        out = decimate(V, F, target_faces, self_intersection_test)
    except DecimationError as exc:
        _save(cached, error=np.array(str(exc)))
        raise
    _save(cached, V=out[0], F=out[1])
    return out


def _save(cached: Path | None, **arrays) -> None:
    if cached is None:
        return
    atomic_write(cached, lambda tmp: np.savez(tmp, **arrays))
