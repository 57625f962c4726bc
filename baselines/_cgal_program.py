"""Flattening a CSG tree into the postfix program the C++ module ``baselines._cgal`` runs.

A program is a list of primitives ``[(V, F), ...]`` (``V`` C-contiguous #V by 3 float64, ``F``
#F by 3 int64) and a list of ops ``[(opcode, arg), ...]`` run on a stack:

* ``(OP_PUSH, i)`` pushes primitive ``i``;
* ``(OP_UNION, k)``, ``(OP_INTERSECTION, k)`` replace the ``k`` top entries by their union or
  intersection; ``(OP_DIFFERENCE, k)`` by the deepest of them minus all the others;
* ``(OP_COMPLEMENT, 0)`` replaces the top entry by its complement.

A primitive that occurs several times in the tree (the same object, or the same name with an
equal mesh, as :func:`baselines._tree_ops.unique_primitives` decides for every baseline) is
stored and converted once and pushed each time. One-operand n-ary nodes
denote their operand and emit no op. This module does not import the extension at import
time, so the flattener can be used and tested without it; the opcodes equal the module's
``OP_*``. :func:`load_module` and :func:`run` are the two evaluators' shared access to it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from harness.evaluator import EvaluationError, InputRejected
from harness.tree import Complement, Difference, Intersection, Node, Primitive, Union

from ._tree_ops import unique_primitives

__all__ = ["OP_PUSH", "OP_UNION", "OP_INTERSECTION", "OP_DIFFERENCE", "OP_COMPLEMENT",
           "Program", "flatten", "has_complement", "name_primitive_in_message", "load_module",
           "run"]

OP_PUSH = 0
OP_UNION = 1
OP_INTERSECTION = 2
OP_DIFFERENCE = 3
OP_COMPLEMENT = 4

_NARY = {Union: OP_UNION, Intersection: OP_INTERSECTION, Difference: OP_DIFFERENCE}


@dataclass
class Program:
    """A flattened tree: the primitives (arrays ready for C++), their names, the ops."""
    prims: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    ops: list[tuple[int, int]] = field(default_factory=list)

    @property
    def n_faces(self) -> int:
        return int(sum(len(F) for _, F in self.prims))


def _arrays(index: int, p: Primitive) -> tuple[np.ndarray, np.ndarray]:
    who = f"primitive {index} {p.name!r}"
    if p.V is None or p.F is None:
        raise EvaluationError(f"{who}: no mesh bound to it")
    V = np.ascontiguousarray(p.V, dtype=np.float64)
    F = np.asarray(p.F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise EvaluationError(f"{who}: vertices must be #V by 3, got shape {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3:
        raise EvaluationError(f"{who}: faces must be #F by 3, got shape {F.shape}")
    if F.dtype.kind not in "iu":
        raise EvaluationError(f"{who}: faces must be integer indices, got {F.dtype}")
    return V, np.ascontiguousarray(F, dtype=np.int64)


def flatten(tree: Node) -> Program:
    """The postfix program of ``tree`` (iterative, so deep trees do not hit the recursion limit)."""
    prog = Program()
    prims, index = unique_primitives(tree)  # id(leaf) -> index in prims
    for i, p in enumerate(prims):
        prog.prims.append(_arrays(i, p))
        prog.names.append(p.name)
    # Each stack item: (node, expanded?); a node is emitted after its children.
    todo: list[tuple[Node, bool]] = [(tree, False)]
    while todo:
        node, expanded = todo.pop()
        if isinstance(node, Primitive):
            prog.ops.append((OP_PUSH, index[id(node)]))
        elif isinstance(node, Complement):
            if expanded:
                prog.ops.append((OP_COMPLEMENT, 0))
            else:
                todo.append((node, True))
                todo.append((node.child, False))
        elif type(node) in _NARY:
            k = len(node.children)
            if k == 0:
                raise EvaluationError(f"{type(node).__name__} with no operands")
            if expanded:
                if k > 1:
                    prog.ops.append((_NARY[type(node)], k))
            else:
                todo.append((node, True))
                for c in reversed(node.children):
                    todo.append((c, False))
        else:
            raise EvaluationError(f"not a CSG tree node: {type(node).__name__}")
    return prog


def has_complement(tree: Node) -> bool:
    todo = [tree]
    while todo:
        n = todo.pop()
        if isinstance(n, Complement):
            return True
        if not isinstance(n, Primitive):
            todo.extend(n.children)
    return False


def name_primitive_in_message(message: str, names: list[str]) -> str:
    """Add the primitive's name to a C++ message that starts with ``primitive <i>:``."""
    prefix = "primitive "
    if message.startswith(prefix):
        head, sep, rest = message[len(prefix):].partition(":")
        if sep and head.isdigit() and int(head) < len(names):
            return f"{prefix}{head} {names[int(head)]!r}:{rest}"
    return message


# ------------------------------------------------------------ the extension, shared by both
_HEADER_DIRS = ("/usr/include", "/usr/local/include", "/opt/homebrew/include")


def _cgal_headers_found() -> bool:
    import os
    dirs = list(_HEADER_DIRS)
    for var in ("CPATH", "CPLUS_INCLUDE_PATH", "C_INCLUDE_PATH"):
        dirs += [d for d in os.environ.get(var, "").split(os.pathsep) if d]
    for var in ("CONDA_PREFIX", "CGAL_DIR"):
        if os.environ.get(var):
            dirs.append(os.path.join(os.environ[var], "include"))
    return any(os.path.exists(os.path.join(d, "CGAL", "Nef_polyhedron_3.h")) for d in dirs)


def load_module(who: str):
    """Import ``baselines._cgal`` or raise :class:`Unavailable` saying why ``who`` cannot run."""
    import importlib

    from harness.evaluator import Unavailable
    try:
        return importlib.import_module("baselines._cgal")
    except Exception as exc:  # ImportError, or a broken extension module
        if not _cgal_headers_found():
            raise Unavailable(f"{who}: CGAL headers not found; install libcgal-dev "
                              f"(then `make build`)") from exc
        raise Unavailable(f"{who}: the CGAL module baselines._cgal is not built or does not "
                          f"load; run `make build` ({type(exc).__name__}: {exc})") from exc


def run(fn, prog: Program, who: str, convert_phases: tuple[str, ...]):
    """Run ``fn`` (``_cgal.nef_evaluate`` or ``corefine_evaluate``) on ``prog``.

    Returns the module's dict with ``convert_s`` set to the sum of the ``convert_phases``
    (C++-measured conversion and input checks), which the harness moves from the evaluation
    time to the conversion time (:attr:`harness.evaluator.Result.convert_s`). Errors become :class:`EvaluationError`
    naming the primitive by index and name.
    """
    try:
        out = fn(prog.prims, prog.ops)
    except MemoryError:
        raise
    except (ValueError, RuntimeError) as exc:
        msg = name_primitive_in_message(str(exc), prog.names)
        msg = msg if msg.startswith(f"{who}:") else f"{who}: {msg}"
        # std::invalid_argument (ValueError) is the module's refusal of the input (a
        # primitive); one about the program is our bug, not the user's input
        rejected = isinstance(exc, ValueError) and "program: " not in msg
        raise (InputRejected if rejected else EvaluationError)(msg) from exc
    phases = {k: float(v) for k, v in out["phases"].items()}
    counters = dict(out["counters"])
    counters["primitives"] = len(prog.prims)
    out["convert_s"] = float(sum(phases.get(k, 0.0) for k in convert_phases))
    out["phases"] = phases
    out["counters"] = counters
    return out


class CgalEvaluator:
    """What the two CGAL evaluators share: one C++ call that checks, converts, evaluates and
    converts back (mixed into :class:`harness.evaluator.Evaluator` subclasses).

    Subclasses set ``name``, ``capabilities``, ``_function`` (the module function) and
    ``_convert_phases`` (which of its phases are conversion time).
    """
    _function: str = ""
    _convert_phases: tuple[str, ...] = ()

    def version(self) -> str:
        try:
            return load_module(self.name).cgal_version()
        except Exception:
            return "unknown"

    def check_available(self) -> None:
        load_module(self.name)

    def compute(self, prepared: "Program") -> dict:
        """The one C++ call. Raises EvaluationError naming a refused primitive and its defect,
        or CGAL's own failure."""
        m = load_module(self.name)
        return run(getattr(m, self._function), prepared, self.name, self._convert_phases)

    def finish(self, computed: dict):
        from harness.evaluator import Result
        return Result(V=computed["V"], F=computed["F"], unbounded=bool(computed["unbounded"]),
                      phases=computed["phases"], counters=computed["counters"], threads=1,
                      notes="vertices rounded to nearest double once, at output",
                      convert_s=computed["convert_s"])
