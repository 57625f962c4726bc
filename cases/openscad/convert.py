"""A parsed flattened-CSG program as a csgbench tree.

* ``union``, ``group``, ``color``, ``render`` are unions; ``difference`` and ``intersection``
  as in OpenSCAD (an empty operand is skipped in a union, empties an intersection, and an
  empty first operand empties a difference).
* ``multmatrix`` is applied to the leaves below it (a mirroring matrix reverses their faces,
  so that they keep their outside).
* ``cube``, ``sphere``, ``cylinder`` are tessellated as OpenSCAD 2021.01 does
  (:mod:`.tessellate`); ``polyhedron`` faces are turned from OpenSCAD's clockwise convention
  to counter-clockwise; ``import`` of OFF/STL/OBJ reads the file relative to the program.
* A ``polyhedron`` or imported mesh is taken with the orientation it is given: a closed
  mesh of negative volume is inside-out and denotes the complement of the mesh with its faces
  reversed (as QuickCSG reads it), so it becomes ``~leaf``; evaluators without complements
  then get the tree rewritten without it, or ``unsupported`` when it denotes an unbounded set.
* Every other node (``hull``, ``minkowski``, ``linear_extrude``, ``rotate_extrude``,
  ``projection``, 2-D shapes, ``text``, ``surface``, DXF imports, ...) is rendered by the
  ``openscad`` program into one mesh leaf (:mod:`.render`), then transformed like any leaf.
* Modifiers: ``*`` (disabled) and ``%`` (background) subtrees are not part of the object,
  as in OpenSCAD's render; ``#`` and ``!`` change nothing here.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from csgbench.harness.mesh import signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Node, Primitive, Union

from . import tessellate
from .meshes import MESH_IMPORTS, read_import
from .parse import CsgNode, format_node

__all__ = ["to_tree", "Conversion", "CsgError"]

_UNIONS = {"union", "group", "color", "render"}
_FILE_ARGS = {"import": "file", "surface": "file"}


class CsgError(ValueError):
    """A node with arguments that make no solid (a wrong matrix, a polyhedron face naming a
    point that does not exist); the message names the node and its line."""


@dataclass
class Conversion:
    """The tree of a program and what was done to make it.

    tree : the csgbench tree, or None when the program's object is empty.
    n_rendered : leaves rendered by the openscad program.
    n_inverted : inside-out leaves, taken as the complement of their reversed mesh.
    rendered_kinds : the kinds of the rendered nodes, with their numbers.
    node_counts : how many nodes of each kind the program has.
    """
    tree: Node | None
    n_rendered: int = 0
    n_inverted: int = 0
    node_counts: dict[str, int] = field(default_factory=dict)
    rendered_kinds: dict[str, int] = field(default_factory=dict)
    #: 2-D nodes at the top of a 3-D object, left out as OpenSCAD does
    ignored_2d: list[str] = field(default_factory=list)


def _matrix(node: CsgNode) -> np.ndarray:
    m = node.arg("m", position=0)
    try:
        a = np.asarray(m, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape not in ((4, 4), (3, 4)) or not np.all(np.isfinite(a)):
        raise CsgError(f"multmatrix at {node.where}: {m!r} is not a 4x4 matrix of numbers")
    if a.shape == (3, 4):
        a = np.vstack([a, [0.0, 0.0, 0.0, 1.0]])
    return a


def _num(node: CsgNode, name: str, default: float, position: int | None = None) -> float:
    v = node.arg(name, default, position)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CsgError(f"{node.name} at {node.where}: {name} = {v!r} is not a number")
    return float(v)


class _Converter:
    def __init__(self, base_dir: Path, source: str, render: bool) -> None:
        self.base_dir = base_dir
        self.source = source
        self.render = render
        self.names: dict[str, int] = {}
        self.out = Conversion(None)

    # -- leaves
    def name(self, stem: str) -> str:
        k = self.names.get(stem, 0) + 1
        self.names[stem] = k
        return stem if k == 1 else f"{stem}@{k}"

    def leaf(self, stem: str, V: np.ndarray, F: np.ndarray, M: np.ndarray,
             take_orientation: bool) -> Node:
        V = V @ M[:3, :3].T + M[:3, 3]
        if np.linalg.det(M[:3, :3]) < 0:  # a mirror turns the faces inside-out: undo that
            F = F[:, ::-1]
        F = np.array(F)   # each leaf its own faces (tessellations are shared, see _tessellated)
        name = self.name(stem)
        if take_orientation and signed_volume(V, F) < 0:
            # An inside-out mesh bounds the complement of its reversed self.
            self.out.n_inverted += 1
            return Complement(Primitive(name, V, np.ascontiguousarray(F[:, ::-1])))
        return Primitive(name, V, F)

    # -- nodes
    def node(self, n: CsgNode, M: np.ndarray) -> Node | None:
        self.out.node_counts[n.name] = self.out.node_counts.get(n.name, 0) + 1
        if "*" in n.modifier or "%" in n.modifier:
            return None
        kind = n.name
        if kind in _UNIONS:
            return _union([self.node(c, M) for c in n.children])
        if kind == "multmatrix":
            M2 = M @ _matrix(n)
            return _union([self.node(c, M2) for c in n.children])
        if kind == "difference":
            kids = [self.node(c, M) for c in n.children]
            if not kids or kids[0] is None:
                return None
            rest = [k for k in kids[1:] if k is not None]
            return Difference(kids[0], *rest) if rest else kids[0]
        if kind == "intersection":
            kids = [self.node(c, M) for c in n.children]
            if not kids or any(k is None for k in kids):
                return None
            return kids[0] if len(kids) == 1 else Intersection(*kids)
        if kind == "cube":
            size = n.arg("size", 1.0, 0)
            mesh = _tessellated("cube", tuple(size) if isinstance(size, list) else size,
                                bool(n.arg("center", False, 1)))
            return None if mesh is None else self.leaf("cube", *mesh, M, take_orientation=False)
        if kind == "sphere":
            mesh = _tessellated("sphere", _num(n, "r", 1.0, 0), *self.resolution(n))
            return None if mesh is None else self.leaf("sphere", *mesh, M, take_orientation=False)
        if kind == "cylinder":
            h = _num(n, "h", 1.0, 0)
            r = n.arg("r", None)
            r1 = _num(n, "r1", 1.0 if r is None else float(r))
            r2 = _num(n, "r2", 1.0 if r is None else float(r))
            mesh = _tessellated("cylinder", h, r1, r2, bool(n.arg("center", False)),
                                *self.resolution(n))
            return None if mesh is None else self.leaf("cylinder", *mesh, M, take_orientation=False)
        if kind == "polyhedron":
            return self.polyhedron(n, M)
        if kind == "import" and Path(str(n.arg("file", "", 0))).suffix.lower() in MESH_IMPORTS:
            path = self.path(n)
            try:
                V, F = read_import(path)
            except (OSError, ValueError) as exc:
                raise CsgError(f"import at {n.where}: {exc}") from exc
            return self.leaf(path.name, V, F, M, take_orientation=True)
        return self.rendered(n, M)

    def resolution(self, n: CsgNode) -> tuple[float, float, float]:
        """``($fn, $fs, $fa)``, in the order of the tessellators' parameters."""
        return _num(n, "$fn", 0.0), _num(n, "$fs", 2.0), _num(n, "$fa", 12.0)

    def path(self, n: CsgNode) -> Path:
        p = Path(str(n.arg("file", "", 0)))
        return p if p.is_absolute() else self.base_dir / p

    def polyhedron(self, n: CsgNode, M: np.ndarray) -> Node | None:
        pts = n.arg("points", None, 0)
        faces = n.arg("faces", None, 1)
        if faces is None:
            faces = n.arg("triangles", None)
        try:
            P = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
            polys = [[int(i) for i in f] for f in faces]
        except (TypeError, ValueError) as exc:
            raise CsgError(f"polyhedron at {n.where}: points or faces are not lists of "
                           f"numbers ({exc})") from exc
        bad = [i for f in polys for i in f if not 0 <= i < len(P)]
        if bad:
            raise CsgError(f"polyhedron at {n.where}: a face names point {bad[0]}, "
                           f"it has {len(P)} points")
        # OpenSCAD lists faces clockwise seen from outside: reverse them to our convention.
        V, F = tessellate.polygons_to_mesh(P, [f[::-1] for f in polys if len(f) >= 3],
                                           drop_degenerate=False)
        if len(F) == 0:
            return None
        return self.leaf("polyhedron", V, F, M, take_orientation=True)

    def rendered(self, n: CsgNode, M: np.ndarray) -> Node | None:
        from .render import NotSolid, render_csg_text
        if not self.render:
            raise CsgError(f"{n.name} at {n.where} needs the openscad program to render it")
        replace, deps = {}, []
        for sub in _walk(n):
            arg = _FILE_ARGS.get(sub.name)
            if arg and sub.arg(arg, None, 0) is not None:
                p = self.path(sub)
                replace[(id(sub), arg if sub.arg(arg) is not None else "")] = str(p)
                if p.is_file():
                    deps.append(p)
        try:
            mesh = render_csg_text(format_node(n, replace) + "\n", deps)
        except NotSolid:
            # OpenSCAD ignores a 2-D object among 3-D ones ("mixing 2D and 3D objects")
            self.out.ignored_2d.append(f"{n.name} at {n.where}")
            return None
        self.out.n_rendered += 1
        self.out.rendered_kinds[n.name] = self.out.rendered_kinds.get(n.name, 0) + 1
        if mesh is None:
            return None
        return self.leaf(f"{n.name}", *mesh, M, take_orientation=False)


@functools.lru_cache(maxsize=4096)
def _tessellated(kind: str, *args):
    """A primitive's mesh, made once per distinct arguments (a program repeats its spheres
    thousands of times, transformed)."""
    return getattr(tessellate, kind)(*args)


def _walk(n: CsgNode):
    yield n
    for c in n.children:
        yield from _walk(c)


def _union(kids: list[Node | None]) -> Node | None:
    kids = [k for k in kids if k is not None]
    if not kids:
        return None
    return kids[0] if len(kids) == 1 else Union(*kids)


def to_tree(statements: list[CsgNode], base_dir: str | os.PathLike, source: str = "<csg>",
            render: bool = True) -> Conversion:
    """The tree of a program's top-level statements (an implicit union).

    Parameters
    ----------
    statements : the parsed program (:func:`.parse.parse_csg`).
    base_dir : the folder ``import()`` paths are relative to.
    source : the program's name, for messages.
    render : whether nodes we do not read may be rendered by the openscad program (when
        False they raise :class:`CsgError`).
    """
    conv = _Converter(Path(base_dir), source, render)
    conv.out.tree = _union([conv.node(s, np.eye(4)) for s in statements])
    return conv.out
