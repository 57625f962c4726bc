"""The CGAL baselines' access to the C++ module ``csgbench.baselines._cgal``: the tree as the postfix
program of :mod:`csgbench.harness.program` (the module's opcodes equal its ``OP_*``), run by one call.

The module takes the program's distinct primitives ``[(V, F), ...]`` (``V`` C-contiguous #V
by 3 float64, ``F`` #F by 3 int64) and its ops ``[(opcode, arg), ...]``; a primitive used at
several leaves is converted once and pushed each time (which leaves are one primitive is
:mod:`csgbench.harness.program`'s rule, the same for every evaluator). This module does not import the
extension at import time, so the flattener can be used and tested without it;
:func:`load_module` and :func:`run` are the evaluators' shared access to it.
"""
from __future__ import annotations

from csgbench.harness.evaluator import EvaluationError, InputRejected
from csgbench.harness.program import (OP_COMPLEMENT, OP_DIFFERENCE, OP_INTERSECTION, OP_PUSH, OP_UNION,
                             Program, compile_program)
from csgbench.harness.tree import Complement, Node, Primitive

__all__ = ["OP_PUSH", "OP_UNION", "OP_INTERSECTION", "OP_DIFFERENCE", "OP_COMPLEMENT",
           "Program", "flatten", "has_complement", "name_primitive_in_message", "load_module",
           "run"]


def flatten(tree: Node) -> Program:
    """:func:`csgbench.harness.program.compile_program`, its refusals as :class:`EvaluationError`."""
    try:
        return compile_program(tree)
    except (ValueError, TypeError) as exc:
        raise EvaluationError(str(exc)) from exc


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
    """Import ``csgbench.baselines._cgal`` or raise :class:`Unavailable` saying why ``who`` cannot run."""
    import importlib

    from csgbench.harness.evaluator import Unavailable
    try:
        return importlib.import_module("csgbench.baselines._cgal")
    except Exception as exc:  # ImportError, or a broken extension module
        if not _cgal_headers_found():
            raise Unavailable(f"{who}: CGAL headers not found; install libcgal-dev "
                              f"(then `make build`)") from exc
        raise Unavailable(f"{who}: the CGAL module csgbench.baselines._cgal is not built or does not "
                          f"load; run `make build` ({type(exc).__name__}: {exc})") from exc


def run(fn, prog: Program, who: str, convert_phases: tuple[str, ...]):
    """Run ``fn`` (``_cgal.nef_evaluate`` or ``corefine_evaluate``) on ``prog``.

    Returns the module's dict with ``convert_s`` set to the sum of the ``convert_phases``
    (C++-measured conversion and input checks), which the harness moves from the evaluation
    time to the conversion time (:attr:`csgbench.harness.evaluator.Result.convert_s`). Errors become
    :class:`EvaluationError` naming the primitive by index and name.
    """
    try:
        out = fn(prog.arrays(), prog.ops)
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
    counters["primitives"] = len(prog.primitives)
    out["convert_s"] = float(sum(phases.get(k, 0.0) for k in convert_phases))
    out["phases"] = phases
    out["counters"] = counters
    return out


class CgalEvaluator:
    """What the two CGAL evaluators share: one C++ call that checks, converts, evaluates and
    converts back (mixed into :class:`csgbench.harness.evaluator.Evaluator` subclasses).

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
        from csgbench.harness.evaluator import Result
        return Result(V=computed["V"], F=computed["F"], unbounded=bool(computed["unbounded"]),
                      phases=computed["phases"], counters=computed["counters"], threads=1,
                      notes="vertices rounded to nearest double once, at output",
                      convert_s=computed["convert_s"])
