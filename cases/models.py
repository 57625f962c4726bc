"""The real models: where they are, how they are read, oriented and scaled.

The models folder is a setting: ``$CSGBENCH_MODELS`` if set, else ``<repo>/../shared/models``.
The files are read-only inputs of others; nothing here writes to them.

A model is named by its file name (``horse.ply``) or its stem (``horse``). Cases that take a
``model`` parameter also accept the name of a generated shape (:data:`SHAPES`), so they can run
without the models folder.
"""
from __future__ import annotations

import functools
import logging
import os
from pathlib import Path

import numpy as np

from . import shapes
from .mesh_files import read_mesh_file
from .skip import Skip

__all__ = ["models_dir", "find_model", "load_model", "oriented_model", "normalize", "read_mesh_file",
           "SHAPES", "operand_mesh", "MESH_EXTENSIONS"]

log = logging.getLogger("csgbench")

MESH_EXTENSIONS = (".obj", ".ply", ".off", ".stl")

#: Generated stand-ins for a model, by name: closed, outward, about 2 units across.
SHAPES = {
    "sphere": lambda: shapes.uv_sphere((0.0, 0.0, 0.0), 1.0, 32, 16),
    "icosphere": lambda: shapes.icosphere((0.0, 0.0, 0.0), 1.0, 3),
    "torus": lambda: shapes.torus((0.0, 0.0, 0.0), 1.0, 0.35, 48, 24),
    "box": lambda: shapes.box((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)),
    "cylinder": lambda: shapes.cylinder((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), 0.6, 48, 4),
}


def models_dir() -> Path:
    """The folder of the real models: ``$CSGBENCH_MODELS``, else ``<repo>/../shared/models``
    (``<repo>`` is the folder holding the ``cases`` package)."""
    env = os.environ.get("CSGBENCH_MODELS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent.parent / "shared" / "models"


def find_model(name: str) -> Path | None:
    """The file of model ``name`` in :func:`models_dir`, or None (a shape name, no file)."""
    if name in SHAPES or "/" in name or not name.strip():
        return None
    try:
        return _find(name, models_dir())
    except OSError:
        return None


def _find(name: str, folder: Path) -> Path | None:
    p = folder / name
    if p.suffix.lower() in MESH_EXTENSIONS and p.is_file():
        return p
    for ext in MESH_EXTENSIONS:
        q = folder / (name + ext)
        if q.is_file():
            return q
    return None


@functools.lru_cache(maxsize=16)
def _load_cached(path: str, mtime: float) -> tuple[np.ndarray, np.ndarray]:
    V, F = read_mesh_file(path)
    V.flags.writeable = False
    F.flags.writeable = False
    return V, F


def load_model(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The model ``name`` from :func:`models_dir`, as it is in its file (vertices merged).

    Raises
    ------
    Skip
        When the file is not in the models folder.

    Returns
    -------
    V : #V by 3 float64 (a fresh copy)
    F : #F by 3 int64 (a fresh copy)
    """
    folder = models_dir()
    path = _find(name, folder)
    if path is None:
        raise Skip(f"model {name!r} not found in {folder} (set CSGBENCH_MODELS)")
    V, F = _load_cached(str(path.resolve()), path.stat().st_mtime)
    return V.copy(), F.copy()


def oriented_model(name: str) -> tuple[np.ndarray, np.ndarray, str | None]:
    """:func:`load_model`, with a closed inside-out mesh flipped to face outward.

    Returns
    -------
    V, F : the mesh
    warning : str or None
        e.g. ``"horse.ply is inside-out (signed volume -0.000301); flipped"``.
    """
    from csgbench.harness.mesh import inspect_mesh
    V, F = load_model(name)
    rep = inspect_mesh(V, F)
    if rep.closed and rep.oriented and rep.volume < 0:
        fname = _find(name, models_dir()).name
        return V, shapes.flip(F), f"{fname} is inside-out (signed volume {rep.volume:.6g}); flipped"
    return V, F, None


def normalize(V: np.ndarray, size: float = 1.0) -> np.ndarray:
    """``V`` scaled and moved so its bounding box is centred at the origin with diagonal
    ``size``."""
    V = np.asarray(V, dtype=np.float64)
    lo, hi = V.min(axis=0), V.max(axis=0)
    diag = float(np.linalg.norm(hi - lo))
    if not diag > 0:
        raise ValueError("cannot normalize a mesh with an empty bounding box")
    return np.ascontiguousarray((V - 0.5 * (lo + hi)) * (size / diag))


def operand_mesh(name: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """A generated shape of :data:`SHAPES` or a real model, oriented outward.

    Returns ``(V, F, warnings)``; a flipped model's warning is also logged on the
    ``csgbench`` logger. Raises :class:`Skip` for a model that is not there.
    """
    if name in SHAPES:
        V, F = SHAPES[name]()
        return V, F, []
    V, F, warning = oriented_model(name)
    if warning:
        log.warning(warning)
        return V, F, [warning]
    return V, F, []
