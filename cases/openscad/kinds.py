"""The case kinds ``csg:file=PATH`` (OpenSCAD's flattened CSG, read by our parser) and
``scad:file=PATH`` (an OpenSCAD program, flattened by ``openscad -o x.csg``, then as ``csg:``).

A path is relative to the working directory, except one starting with ``thingicsg/``, which
is relative to the thingiCSG folder (``$CSGBENCH_THINGICSG``, default ``../shared/thingicsg``).
"""
from __future__ import annotations

from pathlib import Path

from csgbench.harness.corpora import THINGICSG_PREFIX, thingicsg_dir
from csgbench.harness.input_checks import InputFileError
from csgbench.harness.tree import Complement, Primitive

from ..registry import Case, CaseInstance, Skip, register
from .convert import CsgError, to_tree
from .parse import CsgSyntaxError, parse_csg
from .render import OpenscadError, OpenscadMissing

__all__ = ["resolve_path", "CsgFile", "ScadFile"]


def resolve_path(text: str, suffix: str) -> Path:
    """The file a case names. Raises :class:`Skip` when it (or its corpus) is missing."""
    if text.startswith(THINGICSG_PREFIX) and not Path(text).exists():
        root = thingicsg_dir()
        if not root.is_dir():
            raise Skip(f"the thingiCSG folder {root} is missing (set CSGBENCH_THINGICSG)")
        path = root / text[len(THINGICSG_PREFIX):]
    else:
        path = Path(text)
    if not path.is_file():
        raise Skip(f"{suffix} file {str(path)!r} not found")
    return path.resolve()


def _instance(name: str, file: str, csg_text: str, source: Path, base_dir: Path,
              description: str, warnings: list[str]) -> CaseInstance:
    try:
        conv = to_tree(parse_csg(csg_text, str(source)), base_dir, str(source))
    except (CsgSyntaxError, CsgError) as exc:
        raise InputFileError(str(exc)) from exc
    except OpenscadMissing as exc:
        raise Skip(f"{source}: a node needs rendering by openscad: {exc}") from exc
    except OpenscadError as exc:
        raise InputFileError(f"{source}: openscad could not render a node: {exc}") from exc
    tree = conv.tree
    if tree is None:
        flat = f" (2-D: {', '.join(conv.ignored_2d)})" if conv.ignored_2d else ""
        said = f"; {'; '.join(warnings[:3])}" if warnings else ""
        raise Skip(f"{source}: the program's 3-D object is empty{flat}{said}")
    if isinstance(tree, Primitive) or (isinstance(tree, Complement)
                                       and isinstance(tree.child, Primitive)):
        what = "rendered by openscad" if conv.n_rendered else "a primitive"
        raise Skip(f"{source}: the program's object is a single leaf ({what}): nothing to combine")
    inst = CaseInstance(name, {"file": file}, tree, description, warnings=list(warnings))
    inst.facts = {"rendered_leaves": conv.n_rendered, "inverted_leaves": conv.n_inverted,
                  "rendered_kinds": dict(conv.rendered_kinds)}
    if conv.ignored_2d:
        inst.warnings.append(f"{source}: 2-D nodes left out of the 3-D object, as OpenSCAD "
                             f"does: {', '.join(conv.ignored_2d)}")
    if conv.n_inverted:
        inst.warnings.append(f"{source}: {conv.n_inverted} inside-out leaves taken as the "
                             f"complement of their reversed mesh")
    return inst


@register
class CsgFile(Case):
    name = "csg"
    description = ("An OpenSCAD flattened-CSG file (openscad -o x.csg), read by our own parser: "
                   "union/difference/intersection/group/multmatrix/color/render, cube/sphere/"
                   "cylinder tessellated as OpenSCAD 2021.01 does, polyhedron, import() of OFF/"
                   "STL/OBJ relative to the file (orientation as given: an inside-out mesh is "
                   "the complement of its reversed self); any other node rendered once by the "
                   "openscad program into a mesh leaf. A path starting with thingicsg/ is in "
                   "the thingiCSG folder ($CSGBENCH_THINGICSG).")
    params = {"file": ("", str, "path of the .csg file")}

    def build(self, file: str = "") -> CaseInstance:
        if not file:
            raise ValueError("csg: give the file, e.g. csg:file=scene.csg")
        path = resolve_path(file, ".csg")
        return _instance(self.name, file, path.read_text(encoding="utf-8", errors="replace"),
                         path, path.parent, self.description, [])


@register
class ScadFile(Case):
    name = "scad"
    description = ("An OpenSCAD program: flattened by `openscad -o x.csg` (cached under results/), "
                   "then read as a csg: case (imports relative to the program). A program "
                   "OpenSCAD rejects is invalid input with OpenSCAD's message; without the "
                   "openscad program the case is skipped.")
    params = {"file": ("", str, "path of the .scad file")}

    def build(self, file: str = "") -> CaseInstance:
        from .render import flatten_scad
        if not file:
            raise ValueError("scad: give the file, e.g. scad:file=part.scad")
        path = resolve_path(file, ".scad")
        try:
            text, log = flatten_scad(path)
        except OpenscadMissing as exc:
            raise Skip(str(exc)) from exc
        except OpenscadError as exc:
            raise InputFileError(f"openscad rejects {path}: {exc}") from exc
        warnings = [f"openscad: {ln.strip()}" for ln in log.splitlines()
                    if ln.strip().startswith("WARNING")]
        return _instance(self.name, file, text, path, path.parent, self.description, warnings)
