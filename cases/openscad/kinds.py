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

from ..registry import CaseInstance, Skip, built, case
from .convert import CsgError, to_tree
from .parse import CsgSyntaxError, parse_csg
from .render import OpenscadError, OpenscadMissing

__all__ = ["resolve_path"]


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


def _instance(csg_text: str, warnings: list[str], source: Path) -> CaseInstance:
    """The case of a flattened-CSG text read from ``source`` (imports relative to its
    folder), with ``warnings`` so far."""
    try:
        conv = to_tree(parse_csg(csg_text, str(source)), source.parent, str(source))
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
    inst = built(tree, warnings,
                 facts={"rendered_leaves": conv.n_rendered, "inverted_leaves": conv.n_inverted,
                        "rendered_kinds": dict(conv.rendered_kinds)})
    if conv.ignored_2d:
        inst.warnings.append(f"{source}: 2-D nodes left out of the 3-D object, as OpenSCAD "
                             f"does: {', '.join(conv.ignored_2d)}")
    if conv.n_inverted:
        inst.warnings.append(f"{source}: {conv.n_inverted} inside-out leaves taken as the "
                             f"complement of their reversed mesh")
    return inst


def _program_case(name: str, description: str, read) -> None:
    """Register the case ``name``: the file ``file`` (``.<name>``), read by ``read(path)``
    into flattened-CSG text and the warnings so far, then converted by :func:`_instance`."""
    suffix = f".{name}"

    @case(name, description, {"file": ("", str, f"path of the {suffix} file")})
    def build(file: str) -> CaseInstance:
        if not file:
            raise ValueError(f"{name}: give the file, e.g. {name}:file=part{suffix}")
        path = resolve_path(file, suffix)
        return _instance(*read(path), path)


def _read_csg(path: Path) -> tuple[str, list[str]]:
    return path.read_text(encoding="utf-8", errors="replace"), []


def _read_scad(path: Path) -> tuple[str, list[str]]:
    """The program flattened by openscad (Skip without it) and openscad's warnings."""
    from .render import flatten_scad
    try:
        text, log = flatten_scad(path)
    except OpenscadMissing as exc:
        raise Skip(str(exc)) from exc
    except OpenscadError as exc:
        raise InputFileError(f"openscad rejects {path}: {exc}") from exc
    return text, [f"openscad: {ln.strip()}" for ln in log.splitlines()
                  if ln.strip().startswith("WARNING")]


_program_case(
    "csg",
    "An OpenSCAD flattened-CSG file (openscad -o x.csg), read by our own parser: "
    "union/difference/intersection/group/multmatrix/color/render, cube/sphere/cylinder "
    "tessellated as OpenSCAD 2021.01 does, polyhedron, import() of OFF/STL/OBJ relative to "
    "the file (orientation as given: an inside-out mesh is the complement of its reversed "
    "self); any other node rendered once by the openscad program into a mesh leaf. A path "
    "starting with thingicsg/ is in the thingiCSG folder ($CSGBENCH_THINGICSG).",
    _read_csg)
_program_case(
    "scad",
    "An OpenSCAD program: flattened by `openscad -o x.csg` (cached under results/), then "
    "read as a csg: case (imports relative to the program). A program OpenSCAD rejects is "
    "invalid input with OpenSCAD's message; without the openscad program the case is "
    "skipped.",
    _read_scad)
