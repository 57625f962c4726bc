"""The user's own meshes, combined by a tree in the text form."""
from __future__ import annotations

from harness.tree import Primitive, TreeSyntaxError, map_leaves, parse_tree

from .models import read_mesh_file
from .registry import Case, CaseInstance, register


def _tree_text(text: str) -> str:
    parse_tree(text)  # reject a bad tree when the spec is read
    return text


@register
class Files(Case):
    name = "files"
    description = ("The user's meshes combined by a tree in the text form, e.g. "
                   "tree=(a.obj + b.off) - c.stl; leaves are file paths (relative to the "
                   "working directory) read with trimesh (meshio as fallback), vertices with "
                   "identical positions merged, nothing repaired: bad input reaches the "
                   "harness's validation. A file named twice gives primitives 'x.obj' and "
                   "'x.obj@2'.")
    params = {"tree": ("", _tree_text, "tree in the text form; leaf names are mesh file paths "
                       "(quote a path with spaces: 'my part.obj')")}

    def build(self, tree: str = "") -> CaseInstance:
        if not tree.strip():
            raise ValueError("files: give the tree, e.g. files:tree=(a.obj + b.off) - c.stl")
        try:
            parsed = parse_tree(tree)
        except TreeSyntaxError as exc:
            raise ValueError(f"files: {exc}") from exc
        meshes: dict = {}
        seen: dict[str, int] = {}

        def leaf(p: Primitive) -> Primitive:
            if p.name not in meshes:   # a file named twice is read once
                meshes[p.name] = read_mesh_file(p.name)
            V, F = meshes[p.name]
            seen[p.name] = seen.get(p.name, 0) + 1
            # primitive names are unique in a tree: a repeated file's later uses get "@2", ...
            name = p.name if seen[p.name] == 1 else f"{p.name}@{seen[p.name]}"
            return Primitive(name, V.copy(), F.copy())

        return CaseInstance(self.name, {}, map_leaves(parsed, leaf), self.description)
