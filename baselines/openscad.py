"""The ``openscad`` program as an evaluator: what an OpenSCAD user would run instead.

The tree (of any case kind) is written as a flattened CSG file whose leaves are
``polyhedron`` s with the exact double coordinates of our meshes (printed with 17 significant
digits), and the evaluation is ``openscad -o out.stl in.csg``: OpenSCAD 2021.01 parses it,
converts every polyhedron to a CGAL Nef polyhedron and folds the n-ary nodes pair by pair in
exact arithmetic. The output comes back as binary STL (float32 vertices; OpenSCAD's text
exports print 6 significant digits). Complements are rewritten away first (unbounded trees
are unsupported: OpenSCAD has no complement). A primitive used at several leaves
(:mod:`csgbench.harness.program`) is written at each; OpenSCAD's geometry cache, keyed by a node's
text, converts it once.
"""
from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from csgbench.harness.evaluator import Capabilities, EvaluationError, Evaluator, Result, Unavailable
from csgbench.harness.program import count_primitives
from csgbench.harness.tree import Difference, Intersection, Node, Primitive, Union

from ._tree_ops import bounded_tree, check_bound

__all__ = ["Openscad", "tree_to_csg"]

_WHO = "openscad"
_OPS = {Union: "union", Intersection: "intersection", Difference: "difference"}


def _polyhedron(p: Primitive) -> str:
    pts = ",".join(f"[{x!r},{y!r},{z!r}]" for x, y, z in p.V.tolist())
    # OpenSCAD lists a face clockwise seen from outside: reverse our counter-clockwise ones.
    faces = ",".join(f"[{c},{b},{a}]" for a, b, c in p.F.tolist())
    return f"polyhedron(points=[{pts}], faces=[{faces}], convexity=10);"


def tree_to_csg(tree: Node) -> str:
    """A complement-free tree as OpenSCAD CSG text, leaves as polyhedra.

    Written with an explicit stack, not recursion: a user's tree may nest hundreds deep."""
    parts: list[str] = []
    stack: list[Node | str] = [tree]
    while stack:
        item = stack.pop()
        if isinstance(item, str):        # a closing brace, queued after the children
            parts.append(item)
        elif isinstance(item, Primitive):
            parts.append(_polyhedron(item) + "\n")
        elif type(item) in _OPS:
            parts.append(_OPS[type(item)] + "() {\n")
            stack.append("}\n")
            stack.extend(reversed(item.children))
        else:
            raise TypeError(f"{_WHO}: cannot write a {type(item).__name__} node")
    return "".join(parts).rstrip("\n")


def _stl_triangle_count(path: Path) -> int:
    """The triangle count a binary STL declares (bytes 80..84)."""
    with open(path, "rb") as fh:
        head = fh.read(84)
    return int.from_bytes(head[80:84], "little") if len(head) == 84 else 0


@dataclass
class _Job:
    folder: Path
    source: Path
    output: Path
    primitives: int   # distinct primitives of the tree (csgbench.harness.program)


class Openscad(Evaluator):
    """``openscad -o out.stl`` on the tree written as CSG with polyhedron leaves."""

    name = "openscad"
    capabilities = Capabilities(nary=True, complement=False, exact=True, threads=False)
    description = ("OpenSCAD 2021.01's own render (CGAL Nef polyhedra, exact), run as "
                   "`openscad -o out.stl` on the tree written as CSG with polyhedron leaves; "
                   "the time includes OpenSCAD parsing the file and converting the leaves")

    def version(self) -> str:
        from csgbench.cases.openscad.render import openscad_version
        return openscad_version()

    def check_available(self) -> None:
        from csgbench.cases.openscad.render import OpenscadMissing, openscad_binary
        try:
            openscad_binary()
        except OpenscadMissing as exc:
            raise Unavailable(f"{_WHO}: {exc}") from exc

    def prepare(self, tree: Node, threads: int | None = None) -> _Job:
        check_bound(tree, _WHO)
        tree = bounded_tree(tree, _WHO)
        text = tree_to_csg(tree)
        folder = Path(tempfile.mkdtemp(prefix="csgbench-openscad-"))
        source = folder / "tree.csg"
        source.write_text(text + "\n", encoding="utf-8")
        return _Job(folder, source, folder / "out.stl", count_primitives(tree))

    def compute(self, job: _Job) -> _Job:
        from csgbench.cases.openscad.render import OpenscadError, run_openscad
        try:
            run_openscad(["--export-format", "binstl", str(job.source)], job.output,
                         timeout_s=None)   # the harness's worker enforces the limit
        except OpenscadError as exc:
            if "top level object is empty" not in exc.output.lower():
                shutil.rmtree(job.folder, ignore_errors=True)
                raise EvaluationError(f"{_WHO}: {exc}") from exc
        return job

    def finish(self, job: _Job) -> Result:
        from csgbench.cases.models import read_mesh_file
        try:
            if job.output.is_file() and _stl_triangle_count(job.output) == 0:
                # openscad says "top level object is empty" (and writes nothing) when the
                # result is empty; a file of 0 triangles means its export lost a non-empty
                # result (seen with coordinates near 1e9: the float32 STL collapses it)
                raise EvaluationError(f"{_WHO}: exported 0 triangles, although it did not "
                                      "report an empty result (its export lost the geometry)")
            if job.output.is_file():
                V, F = read_mesh_file(job.output)
            else:   # openscad writes nothing for an empty object
                V, F = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
        finally:
            shutil.rmtree(job.folder, ignore_errors=True)
        return Result(V=V, F=F, unbounded=False, threads=1,
                      counters={"primitives": job.primitives},
                      notes="CGAL Nef inside openscad; output vertices rounded to float32 (STL)")
