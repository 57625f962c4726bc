"""Saving a tree with its meshes to one ``.npz`` file and loading it back.

Used to hand a tree to a worker process, and to keep failing cases in hand
(``results/failures/<id>/tree.npz``).
"""
from __future__ import annotations

import os

import numpy as np

from .program import distinct_primitives
from .tree import Node, bind, format_tree, parse_tree, primitives

__all__ = ["save_tree", "load_tree", "save_mesh", "load_mesh"]


def save_tree(path: str | os.PathLike, tree: Node) -> None:
    """Write the text form, one ``V_k``/``F_k`` pair per distinct primitive
    (:mod:`csgbench.harness.program`) and, per name of the text form, its primitive's ``k``.

    The text form names leaves, so two distinct primitives must not share a name; several
    names of one primitive (one mesh object) are kept as one.
    """
    prims, index = distinct_primitives(tree)
    prim_of: dict[str, int] = {}
    for p in primitives(tree):
        k = prim_of.setdefault(p.name, index[id(p)])
        if k != index[id(p)]:
            raise ValueError(f"two distinct primitives are both named {p.name!r}")
    arrays: dict[str, np.ndarray] = {}
    for k, p in enumerate(prims):
        arrays[f"V_{k}"], arrays[f"F_{k}"] = p.V, p.F
    np.savez(path, tree=np.array(format_tree(tree)), names=np.array("\n".join(prim_of)),
             prim_of=np.array(list(prim_of.values()), dtype=np.int64), **arrays)


def load_tree(path: str | os.PathLike) -> Node:
    with np.load(path) as z:
        names = str(z["names"]).split("\n")
        # files written before prim_of held one primitive per name
        prim_of = z["prim_of"].tolist() if "prim_of" in z else list(range(len(names)))
        meshes = {k: (z[f"V_{k}"], z[f"F_{k}"]) for k in set(prim_of)}  # each read once
        return bind(parse_tree(str(z["tree"])), {n: meshes[k] for n, k in zip(names, prim_of)})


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
