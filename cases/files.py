"""The user's own meshes, combined by a tree in the text form."""
from __future__ import annotations

import os
from pathlib import Path

from csgbench.harness.tree import TreeSyntaxError, bind, parse_tree, primitives

from .models import read_mesh_file
from .registry import case


def _tree_text(text: str) -> str:
    """Reject a bad tree or a missing file when the spec is read, before any work."""
    for p in primitives(parse_tree(text)):
        if not Path(p.name).is_file():
            raise ValueError(f"mesh file {p.name!r} not found (in {os.getcwd()})")
    return text


def tree_files(tree: str) -> list[Path]:
    """The mesh files the tree names (the files a ``files:`` case reads)."""
    return [Path(p.name) for p in primitives(parse_tree(tree))] if tree.strip() else []


@case("files",
      "The user's meshes combined by a tree in the text form, e.g. tree=(a.obj + b.off) - "
      "c.stl; leaves are file paths (relative to the working directory) read with trimesh "
      "(meshio as fallback), vertices with identical positions merged, nothing repaired: bad "
      "input reaches the harness's validation. A file named twice is the same primitive twice "
      "(a - a is empty).",
      {"tree": ("", _tree_text, "tree in the text form; leaf names are mesh file paths "
                "(quote a path with spaces: 'my part.obj')")},
      files_read=tree_files)
def files(tree: str):
    if not tree.strip():
        raise ValueError("files: give the tree, e.g. files:tree=(a.obj + b.off) - c.stl")
    try:
        parsed = parse_tree(tree)
    except TreeSyntaxError as exc:
        raise ValueError(f"files: {exc}") from exc
    # a file named twice is read once and is the same primitive twice (csgbench.harness.program)
    meshes: dict = {}
    for p in primitives(parsed):
        if p.name not in meshes:
            meshes[p.name] = read_mesh_file(p.name)
    return bind(parsed, meshes)
