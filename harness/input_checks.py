"""The input checks: run once on every primitive before any evaluator sees the tree.

Each check has a name (:data:`CHECKS`); the first that fires gives a :class:`Defect` whose
message names the primitive (for a ``files`` case, its file) and the defect, and whose
``check`` goes into the record (``input_check``). Which checks apply depends on the
evaluator's declared :class:`~csgbench.harness.evaluator.Capabilities`: an inside-out primitive is a
valid (unbounded) set for an evaluator with ``unbounded_input``, a non-manifold edge is valid
for one with ``nonmanifold_input``, and a primitive that overlaps itself or covers space twice
(duplicated faces, self-intersections) is valid for one that defines the solid by winding
numbers (``self_intersecting_input``). The other checks apply to every evaluator.

The self-intersection test is exact: ncsg's own, handed in by the engine (see
:func:`check_tree`); without it the check is skipped and :func:`check_tree` says so.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .evaluator import Capabilities
from .mesh import inspect_mesh
from .program import distinct_primitives

__all__ = ["CHECKS", "Defect", "InputFileError", "COORD_ABS_MAX", "EXTENT_MIN", "check_primitive", "check_tree"]

class InputFileError(ValueError):
    """A mesh file that is not a valid triangle mesh: one line naming the file and the defect
    (raised by the case readers, recorded as ``invalid_input`` with check ``read``)."""


#: Every check, in the order it is applied, with what it refuses.
CHECKS = {
    "read": "a mesh file that cannot be read as a triangle mesh (raised by the readers)",
    "shape": "vertices not #V by 3 or faces not #F by 3",
    "finite": "a NaN or infinite coordinate",
    "no_faces": "a primitive without faces",
    "indices": "a face index outside 0..#V-1",
    "repeated_vertex": "a face naming one vertex twice (no area, no orientation)",
    "coordinate_range": f"a coordinate beyond ±{1e100:g}, or a primitive whose bounding box "
                        f"is under {1e-100:g} in every direction (volumes and distances of the harness and the "
                        "inexact evaluators' double arithmetic overflow or underflow)",
    "closed": "a boundary edge (an edge used by one face)",
    "oriented": "an edge used more often in one direction than in the other",
    "duplicate_faces": "two faces on the same three vertices, in the same or in opposite "
                       "orientation (space covered twice, or a sheet of no thickness); "
                       "allowed with self_intersecting_input",
    "manifold": "an edge used by more than two faces; allowed with nonmanifold_input or "
                "self_intersecting_input",
    "inside_out": "negative signed volume; allowed with unbounded_input",
    "zero_volume": "a closed surface enclosing no volume",
    "self_intersection": "faces that meet other than along shared edges and vertices "
                         "(exact test); allowed with self_intersecting_input",
}

# Cubes of the coordinates (volumes) and squares of the differences (distances) stay finite
# and normal in double within this range; 1e±300 inputs are outside it.
COORD_ABS_MAX = 1e100
EXTENT_MIN = 1e-100


@dataclass(frozen=True)
class Defect:
    """The first check a primitive fails: its name in :data:`CHECKS` and the message."""
    check: str
    message: str


def _duplicate_faces(F: np.ndarray) -> tuple[int, int]:
    """(faces repeating an earlier face, vertex sets carrying faces of both orientations)."""
    s = np.sort(F, axis=1)
    # a face is an even permutation of its sorted triple iff it is one of its 3 rotations
    even = np.zeros(len(F), dtype=np.int64)
    for r in range(3):
        even |= np.all(np.roll(F, r, axis=1) == s, axis=1)
    n = int(F.max()) + 1
    if n < 2 ** 20:   # one integer per vertex set: a 1-D sort, not a sort of rows
        key = (s[:, 0] * n + s[:, 1]) * n + s[:, 2]
    else:
        key = np.unique(s, axis=0, return_inverse=True)[1].reshape(-1)
    same = len(F) - len(np.unique(key * 2 + even))
    uniq, inv = np.unique(key, return_inverse=True)
    n_even = np.bincount(inv.reshape(-1), weights=even, minlength=len(uniq))
    n_all = np.bincount(inv.reshape(-1), minlength=len(uniq))
    opposite = int(np.count_nonzero((n_even > 0) & (n_even < n_all)))
    return int(same), opposite


def check_primitive(index: int, name: str, V, F, caps: Capabilities) -> Defect | None:
    """The first defect of primitive ``index`` ``name`` for an evaluator with ``caps``,
    or None. The exact self-intersection test is :func:`check_tree`'s (it needs ncsg)."""
    who = f"primitive {index} {name!r}"
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        return Defect("shape", f"{who}: vertices must be #V by 3, got shape {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3:
        return Defect("shape", f"{who}: faces must be #F by 3, got shape {F.shape}")
    V = V.astype(np.float64, copy=False)
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        return Defect("finite", f"{who}: {int(bad.sum())} vertices with non-finite coordinates "
                                f"(first: vertex {int(np.argmax(bad))})")
    if len(F) == 0:
        return Defect("no_faces", f"{who}: no faces" + (f" ({len(V)} vertices only)" if len(V) else ""))
    F = F.astype(np.int64, copy=False)
    oob = (F < 0) | (F >= len(V))
    if oob.any():
        f = int(np.argmax(oob.any(axis=1)))
        return Defect("indices", f"{who}: {int(oob.sum())} face indices out of range "
                                 f"0..{len(V) - 1} (first: face {f} {F[f].tolist()})")
    rep_v = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if rep_v.any():
        f = int(np.argmax(rep_v))
        return Defect("repeated_vertex", f"{who}: {int(rep_v.sum())} faces with a repeated "
                                         f"vertex (first: face {f} {F[f].tolist()})")
    used = V[np.bincount(F.reshape(-1), minlength=len(V)) > 0]
    amax = float(np.abs(used).max())
    extent = float((used.max(axis=0) - used.min(axis=0)).max())  # no squares: no overflow
    if amax > COORD_ABS_MAX or extent < EXTENT_MIN:
        return Defect("coordinate_range",
                      f"{who}: coordinates outside the supported range (largest |coordinate| "
                      f"{amax:.3g}, extent {extent:.3g}; supported: |coordinate| <= "
                      f"{COORD_ABS_MAX:g} and extent >= {EXTENT_MIN:g})")
    rep = inspect_mesh(V, F)
    if rep.boundary_edges:
        return Defect("closed", f"{who}: not closed, {rep.boundary_edges} boundary edges")
    if rep.unpaired_edges:
        return Defect("oriented", f"{who}: inconsistently oriented, {rep.unpaired_edges} edges "
                                  f"used more often in one direction than the other")
    if not caps.self_intersecting_input:
        same, opposite = _duplicate_faces(F)
        if same or opposite:
            parts = ([f"{same} duplicated faces"] if same else []) + \
                    ([f"{opposite} pairs of opposite faces"] if opposite else [])
            return Defect("duplicate_faces", f"{who}: {' and '.join(parts)} (covers space "
                                             "twice or has a sheet of no thickness)")
    # a winding-number evaluator takes any closed, oriented surface: an edge with four faces
    # (a doubly covered or self-touching solid) is no defect for it
    if rep.nonmanifold_edges and not (caps.nonmanifold_input or caps.self_intersecting_input):
        return Defect("manifold", f"{who}: not manifold, {rep.nonmanifold_edges} edges used by "
                                  f"more than two faces")
    if rep.volume < 0 and not caps.unbounded_input:
        return Defect("inside_out", f"{who}: inside-out (signed volume {rep.volume:.6g} < 0)")
    if abs(rep.volume) <= 1e-12 * extent ** 3:
        return Defect("zero_volume", f"{who}: encloses no volume (signed volume {rep.volume:.3g})")
    return None


def check_tree(tree, caps: Capabilities,
               exact_test: Callable[[str, np.ndarray, np.ndarray], str | None] | None = None
               ) -> tuple[Defect | None, list[str]]:
    """The first defect among the tree's distinct primitives (:mod:`csgbench.harness.program`) and the
    checks that could not run.

    ``exact_test(name, V, F)`` is the exact self-intersection test (ncsg's, passed in by the
    engine: the core imports no evaluator); it returns the defect's text after the
    primitive's name, or None. Without it, ``"self_intersection"`` is listed as skipped.
    """
    skipped: list[str] = []
    if caps.self_intersecting_input:
        exact_test = None
    elif exact_test is None:
        skipped.append("self_intersection")
    for i, p in enumerate(distinct_primitives(tree)[0]):   # numbered as the evaluators do
        d = check_primitive(i, p.name, p.V, p.F, caps)
        if d is None and exact_test is not None:
            what = exact_test(p.name, p.V, p.F)
            if what is not None:
                check = "zero_volume" if "zero volume" in what else "self_intersection"
                d = Defect(check, f"primitive {i} {p.name!r}: {what}")
        if d is not None:
            return d, skipped
    return None, skipped
