"""Saving a tree with its meshes to one ``.npz`` file and loading it back.

Used to hand a tree to a worker process, and to keep failing cases in hand
(``results/failures/<id>/tree.npz``).
"""
from __future__ import annotations

import os

import numpy as np

from .tree import Node, bind, format_tree, parse_tree, primitives

__all__ = ["save_tree", "load_tree", "save_mesh", "load_mesh"]


def save_tree(path: str | os.PathLike, tree: Node) -> None:
    """Write the text form and one ``V_i``/``F_i`` pair per distinct primitive name.

    Two leaves with one name must carry the same mesh (the text form names them alike).
    """
    names: list[str] = []
    arrays: dict[str, np.ndarray] = {}
    for p in primitives(tree):
        if p.name in names:
            k = names.index(p.name)
            if not (np.array_equal(arrays[f"V_{k}"], p.V) and np.array_equal(arrays[f"F_{k}"], p.F)):
                raise ValueError(f"two different meshes are both named {p.name!r}")
            continue
        k = len(names)
        names.append(p.name)
        arrays[f"V_{k}"], arrays[f"F_{k}"] = p.V, p.F
    np.savez(path, tree=np.array(format_tree(tree)), names=np.array("\n".join(names)), **arrays)


def load_tree(path: str | os.PathLike) -> Node:
    with np.load(path) as z:
        names = str(z["names"]).split("\n")
        meshes = {n: (z[f"V_{k}"], z[f"F_{k}"]) for k, n in enumerate(names)}
        return bind(parse_tree(str(z["tree"])), meshes)


def save_mesh(path: str | os.PathLike, V: np.ndarray, F: np.ndarray, unbounded: bool = False) -> None:
    np.savez_compressed(path, V=np.asarray(V, np.float64), F=np.asarray(F, np.int64),
                        unbounded=np.array(bool(unbounded)))


def load_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, bool]:
    with np.load(path) as z:
        return z["V"], z["F"], bool(z["unbounded"]) if "unbounded" in z else False


def write_obj(path: str | os.PathLike, V, F) -> None:
    """A plain OBJ (vertices with 17 significant digits: doubles round-trip exactly), for
    failure folders read by other tools."""
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    with open(path, "w") as fh:
        fh.write(f"# csgbench: {len(V)} vertices, {len(F)} triangles\n")
        if len(V):
            np.savetxt(fh, V, fmt="v %.17g %.17g %.17g")
        if len(F):
            np.savetxt(fh, F + 1, fmt="f %d %d %d")
