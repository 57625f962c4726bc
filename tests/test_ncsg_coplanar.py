"""ncsg's general path: coplanar faces of different primitives and other degenerate contacts.

Boxes sharing whole faces or parts of faces (same or opposite orientation), boxes inside
boxes sharing 1-3 faces, three boxes sharing face planes, cube grids against copies
translated by half a cell or a whole cell, copies retriangulated differently on the shared
faces, and complements of all of these. Coordinates are dyadic, so the coplanarity is exact.
Reference: CGAL Nef polyhedra (exact): volume, Hausdorff distance, closed and oriented.
"""
from __future__ import annotations


import numpy as np
import pytest

from csgbench.harness.hausdorff import hausdorff
from csgbench.harness.mesh import inspect_mesh, signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union

pytest.importorskip("csgbench.evaluator._ncsg", reason="csgbench.evaluator._ncsg is not built")

from tests.test_ncsg_general import box, box_fan, ev, nef  # noqa: E402,F401  (fixtures)

REL = 1e-9


def area(V, F):
    V = np.asarray(V, float)
    F = np.asarray(F, np.int64)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()


def same_result(got, ref, haus):
    """Closed, oriented, same volume and surface area (a wall left inside, or a face missing,
    changes the area; a wrong side changes the volume); Hausdorff distance where asked (slow)."""
    assert got.unbounded == ref.unbounded
    if len(ref.F) == 0:
        assert len(got.F) == 0
        return
    rep = inspect_mesh(got.V, got.F)
    assert rep.closed and rep.oriented and rep.degenerate_faces == 0, rep
    vr = signed_volume(ref.V, ref.F)
    assert abs(rep.volume - vr) <= REL * max(1.0, abs(vr)), (rep.volume, vr)
    ar = area(ref.V, ref.F)
    assert abs(area(got.V, got.F) - ar) <= REL * max(1.0, ar), (area(got.V, got.F), ar)
    if haus:
        scale = 1 + max(np.abs(ref.V).max(), np.abs(got.V).max())
        assert hausdorff(got.V, got.F, ref.V, ref.F, n_face_samples=2000) <= 1e-9 * scale


def check(ev, nef, tree, general=True, ref_tree=None, haus=False):
    got = ev.evaluate(tree, threads=2)
    ref = nef.evaluate(ref_tree if ref_tree is not None else tree)
    if general:
        # the degenerate contacts go to the general path, unless trimming has already shown
        # that no part of them can matter (no candidate pair left to intersect)
        assert got.counters["general_path"] == 1 or got.counters["candidate_pairs"] == 0
    same_result(got, ref, haus)
    return got


def P(name, VF):
    return Primitive(name, *VF)


OPS = {
    "A+B": lambda A, B: Union(A, B),
    "A*B": lambda A, B: Intersection(A, B),
    "A-B": lambda A, B: Difference(A, B),
    "B-A": lambda A, B: Difference(B, A),
    "~(A+B)": lambda A, B: Complement(Union(A, B)),
    "~A+B": lambda A, B: Union(Complement(A), B),
    "A*~B": lambda A, B: Intersection(A, Complement(B)),
}
# the same sets written without complements where CGAL Nef reports an inconsistent polyhedron
REF_OPS = {"A*~B": lambda A, B: Difference(A, B)}

UNIT = ((0, 0, 0), (1, 1, 1))
PAIRS = {
    # whole face shared, touching from opposite sides
    "face": lambda: box((1, 0, 0), (2, 1, 1)),
    "face_other_diagonals": lambda: box((1, 0, 0), (2, 1, 1), diag=1),
    "face_fan": lambda: box_fan((1, 0, 0), (2, 1, 1)),
    # part of a face
    "part_of_face": lambda: box((1, 0.25, 0.25), (2, 0.75, 0.75)),
    "face_straddling": lambda: box((1, 0.5, 0.5), (2, 1.5, 1.5)),
    "face_strip": lambda: box((1, -0.5, 0.25), (2, 1.5, 0.75)),
    # inside, sharing 1, 2, 3 faces (same orientation)
    "inside_1_face": lambda: box((0, 0.25, 0.25), (0.5, 0.75, 0.75)),
    "inside_2_faces": lambda: box((0, 0, 0.25), (0.5, 0.5, 0.75)),
    "inside_3_faces": lambda: box((0, 0, 0), (0.5, 0.5, 0.5)),
    "inside_5_faces": lambda: box((0, 0, 0), (0.5, 1, 1), diag=1),
    # overlapping with shared face planes
    "overlap_shared_planes": lambda: box((0.5, 0, 0), (1.5, 1, 1)),
    "overlap_two_planes": lambda: box((0.5, 0.5, 0), (1.5, 1.5, 1), diag=1),
    # a taller copy triangulated differently on the five faces it shares
    "taller_retriangulated": lambda: box((0, 0, 0), (1, 1, 1.5), diag=1),
    "taller_fan": lambda: box_fan((0, 0, 0), (1, 1, 1.5)),
}


@pytest.mark.parametrize("kind", list(PAIRS))
@pytest.mark.parametrize("expr", list(OPS))
def test_two_boxes_coplanar_vs_nef(ev, nef, kind, expr):
    A = P("A", box(*UNIT))
    B = P("B", PAIRS[kind]())
    ref = REF_OPS[expr](A, B) if expr in REF_OPS else None
    check(ev, nef, OPS[expr](A, B), ref_tree=ref, haus=expr in ("A+B", "A-B"))


def test_touching_from_opposite_sides(ev, nef):
    A, B = P("A", box(*UNIT)), P("B", box((1, 0, 0), (2, 1, 1)))
    got = check(ev, nef, Union(A, B))
    assert inspect_mesh(got.V, got.F).volume == pytest.approx(2.0, rel=1e-15)
    # no wall left inside the union: every output vertex is on the boundary of [0,2]x[0,1]^2
    assert len(ev.evaluate(Intersection(A, B)).F) == 0


def test_box_minus_box_sharing_a_face_is_one_box(ev, nef):
    A, B = P("A", box((0, 0, 0), (2, 1, 1))), P("B", box((1, 0, 0), (2, 1, 1), diag=1))
    got = check(ev, nef, Difference(A, B))
    assert inspect_mesh(got.V, got.F).volume == pytest.approx(1.0, rel=1e-15)


THREE = {
    "A+B+C": lambda A, B, C: Union(A, B, C),
    "A*B*C": lambda A, B, C: Intersection(A, B, C),
    "(A+B)-C": lambda A, B, C: Difference(Union(A, B), C),
    "(A-B)+C": lambda A, B, C: Union(Difference(A, B), C),
    "A-(B+C)": lambda A, B, C: Difference(A, Union(B, C)),
    "~(A*B)+C": lambda A, B, C: Union(Complement(Intersection(A, B)), C),
}


@pytest.mark.parametrize("expr", list(THREE))
@pytest.mark.parametrize("layout", ["one_plane", "stacked", "side_by_side"])
def test_three_boxes_sharing_a_face_plane_vs_nef(ev, nef, expr, layout):
    if layout == "one_plane":   # all three bottoms on z = 0, overlapping in x/y
        boxes = [box((0, 0, 0), (1, 1, 1)), box((0.5, 0.25, 0), (1.5, 1.25, 0.5), diag=1),
                 box_fan((0.25, -0.25, 0), (0.75, 0.75, 2))]
    elif layout == "stacked":   # B on top of A, C through both sharing the side planes
        boxes = [box((0, 0, 0), (1, 1, 1)), box((0, 0, 1), (1, 1, 2), diag=1),
                 box((0, 0.25, 0.5), (0.5, 0.75, 1.5))]
    else:                       # three boxes in a row, each touching the next
        boxes = [box((0, 0, 0), (1, 1, 1)), box((1, 0, 0), (2, 1, 1), diag=1),
                 box((2, 0, 0), (3, 1, 1))]
    A, B, C = (P(n, b) for n, b in zip("ABC", boxes))
    check(ev, nef, THREE[expr](A, B, C))


# ---------------------------------------------------------------- cube grids, translated copies
def _grid(pattern, shift, axis):
    from csgbench.cases.cube_grid import AXES, occupancy, voxel_boundary
    nz = 2 if pattern == "vertex" else 1
    occ = occupancy(3, 3, nz, pattern)
    t = shift * np.asarray(AXES[axis])
    G = Primitive("grid", *voxel_boundary(occ))
    Gc = Primitive("grid_copy", *voxel_boundary(occ, origin=t))
    cells = list(zip(*np.nonzero(occ)))
    cubes = Union(*[Primitive(f"c{i}{j}{k}", *box((i, j, k), (i + 1, j + 1, k + 1)))
                    for i, j, k in cells])
    cubes_c = Union(*[Primitive(f"d{i}{j}{k}", *box(np.add((i, j, k), t), np.add((i + 1, j + 1, k + 1), t)))
                      for i, j, k in cells])
    return G, Gc, cubes, cubes_c


GRID_OPS = {
    "union": Union, "intersection": Intersection, "difference": Difference,
    "flip_union": lambda a, b: Union(a, Complement(b)),
    "flip_intersection": lambda a, b: Intersection(a, Complement(b)),
}


@pytest.mark.parametrize("op", list(GRID_OPS))
@pytest.mark.parametrize("shift,axis", [(0.5, "x"), (1.0, "x"), (0.5, "xy"), (1.0, "y"), (0.5, "xyz")])
@pytest.mark.parametrize("pattern", ["checker", "edge"])
def test_cube_grid_translated_copy_vs_nef(ev, nef, op, shift, axis, pattern):
    G, Gc, cubes, cubes_c = _grid(pattern, shift, axis)
    ours = ev.evaluate(GRID_OPS[op](G, Gc), threads=2)
    ref = nef.evaluate(GRID_OPS[op](cubes, cubes_c))
    same_result(ours, ref, haus=op == "union" and pattern == "checker")


def test_cube_grid_cases(ev):
    from csgbench.cases.registry import build_case
    for spec, vol in [("cube_grid:op=union,shift=1", 10.0), ("cube_grid:op=intersection,shift=1", 0.0),
                      ("cube_grid:op=difference,shift=1", 5.0), ("cube_grid:op=union,shift=0.5", 7.5)]:
        res = ev.evaluate(build_case(spec).tree, threads=2)
        assert res.counters["general_path"] == 1
        if vol == 0:
            assert len(res.F) == 0
            continue
        rep = inspect_mesh(res.V, res.F)
        assert rep.closed and rep.oriented
        assert rep.volume == pytest.approx(vol, rel=1e-12), spec


# ---------------------------------------------------------------- plumbing
def test_general_path_threads_bit_identical(ev):
    A, B = P("A", box(*UNIT)), P("B", box((0.5, 0.5, 0), (1.5, 1.5, 1), diag=1))
    r1 = ev.evaluate(Union(A, B), threads=1)
    r2 = ev.evaluate(Union(A, B), threads=2)
    assert np.array_equal(r1.V, r2.V) and np.array_equal(r1.F, r2.F)


def test_general_position_input_keeps_the_ordinary_path(ev):
    A, B = P("A", box(*UNIT)), P("B", box((0.5, 0.375, 0.625), (1.5, 1.375, 1.625)))
    res = ev.evaluate(Union(A, B))
    assert res.counters["general_path"] == 0


def test_bad_input_still_reported(ev):
    V, F = box(*UNIT)
    with pytest.raises(ValueError, match="primitive 1 'open'"):
        ev.evaluate(Union(P("A", box((1, 0, 0), (2, 1, 1))), Primitive("open", V, F[:-1])))


# ---------------------------------------------------------------- inside-out operands
@pytest.mark.parametrize("kind", ["face", "inside_5_faces", "overlap_two_planes"])
@pytest.mark.parametrize("expr", ["A+Bf", "A*Bf", "Bf-A"])
def test_inside_out_coplanar_vs_nef(ev, nef, kind, expr):
    from tests.test_ncsg_general import flipped
    Bb = PAIRS[kind]()
    A, B, Bf = P("A", box(*UNIT)), P("B", Bb), P("Bf", flipped(Bb))
    ours = {"A+Bf": Union(A, Bf), "A*Bf": Intersection(A, Bf), "Bf-A": Difference(Bf, A)}[expr]
    ref = {"A+Bf": Union(A, Complement(B)), "A*Bf": Difference(A, B),
           "Bf-A": Complement(Union(A, B))}[expr]
    check(ev, nef, ours, ref_tree=ref)


# ---------------------------------------------------------------- curves through vertices, along edges
def _octahedron(c, r):
    c = np.asarray(c, float)
    V = np.array([c + d for d in ([r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r])])
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]],
                 dtype=np.int64)
    return V, F


def _diamond_prism(c, r, z0, z1):
    """A box rotated by 45 degrees about z (square cross-section with corners on the axes)."""
    cx, cy = c
    ring = [(cx + r, cy), (cx, cy + r), (cx - r, cy), (cx, cy - r)]
    V = np.array([(x, y, z0) for x, y in ring] + [(x, y, z1) for x, y in ring], float)
    F = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7)]
    for i in range(4):
        j = (i + 1) % 4
        F += [(i, j, 4 + j), (i, 4 + j, 4 + i)]
    return V, np.array(F, dtype=np.int64)


DEGENERATE = {
    # an octahedron vertex exactly on the top face, its edges crossing it: a curve through a vertex
    "vertex_on_face": lambda: _octahedron((0.5, 0.5, 1.25), 0.25),
    # an octahedron vertex exactly on an edge of the box
    "vertex_on_edge": lambda: _octahedron((0.5, 1.25, 1.0), 0.25),
    # a rotated box whose vertical edges lie in the faces x = 1 and y = 1: curves along edges
    "edges_in_faces": lambda: _diamond_prism((1.0, 1.0), 0.5, 0.25, 0.75),
    # a rotated box with a vertical edge on the box's vertical edge x = y = 1
    "edge_on_edge": lambda: _diamond_prism((1.5, 1.5), 0.5, 0.25, 1.5),
}


@pytest.mark.parametrize("kind", list(DEGENERATE))
@pytest.mark.parametrize("expr", ["A+B", "A*B", "A-B", "B-A"])
def test_degenerate_curves_vs_nef(ev, nef, kind, expr):
    A, B = P("A", box(*UNIT)), P("B", DEGENERATE[kind]())
    check(ev, nef, OPS[expr](A, B), general=False, haus=expr == "A-B")


# ---------------------------------------------------------------- almost the same surface
def _moved_copy(diag):
    """The unit box retriangulated (diag) with one corner moved outwards by 2^-40: it shares
    most of its faces with the box exactly, so equivalent.cpp does not merge it."""
    V, F = box(*UNIT, diag=diag)
    V = V.copy()
    V[7] = [1.0, 1.0, 1.0 + 2.0 ** -40]
    return V, F


@pytest.mark.parametrize("diag", [0, 1])
@pytest.mark.parametrize("expr", ["A+B", "A*B", "A-B", "B-A", "~A+B"])
def test_almost_equal_copy_vs_nef(ev, nef, diag, expr):
    A, B = P("A", box(*UNIT)), P("B", _moved_copy(diag))
    got = check(ev, nef, OPS[expr](A, B))
    assert got.counters["equivalent_operands"] == 0


# ------------------------------------------- CAD scenes: fan caps, notched discs, flush bars
# Cap fans of slivers lying in one plane, boxes flush with a disc's caps, bars flush with a
# cube's faces: the coplanar pieces along the inner edges of a flat patch are not
# constraints (general_flat_patch_pieces) and groups extend across face edges no other
# surface lies on, so far fewer rays than touched faces are shot.

def _disc(segments, r=10.0, centre=(0.0, 0.0), phase=0.0):
    from csgbench.cases.shapes import cylinder
    V, F = cylinder((0, 0, 0), (0, 0, 1), r, segments, phase=phase)
    V[:, 2] = np.where(V[:, 2] > 0.5, 1.0, 0.0)  # caps exactly at z = 0 and 1
    V[:, 0] += centre[0]
    V[:, 1] += centre[1]
    return V, F


def _tooth(angle):
    V, F = box((9.0, -0.5, 0.0), (11.0, 0.5, 1.0))
    c, s = np.cos(angle), np.sin(angle)
    W = V.copy()
    W[:, 0], W[:, 1] = c * V[:, 0] - s * V[:, 1], s * V[:, 0] + c * V[:, 1]
    return W, F


def _few_rays(got):
    c = got.counters
    assert c["general_flat_patch_pieces"] > 0
    assert 4 * c["general_rays"] < c["general_touched_faces"], c


@pytest.mark.parametrize("kind", ["A+B", "A*B", "A-B", "~A+B"])
def test_two_discs_with_coplanar_fan_caps_vs_nef(ev, nef, kind):
    A = P("A", _disc(24))
    B = P("B", _disc(24, centre=(3.0, 2.0), phase=0.2))
    tree = OPS[kind](A, B)
    got = check(ev, nef, tree, haus=kind == "A-B")
    _few_rays(got)


def test_gear_with_teeth_flush_with_the_caps_vs_nef(ev, nef):
    teeth = [P(f"t{i}", _tooth(2 * np.pi * i / 8)) for i in range(8)]
    tree = Difference(P("disc", _disc(32)), Union(*teeth))
    got = check(ev, nef, tree, haus=True)
    assert got.counters["general_flat_patch_pieces"] > 0


def test_cube_minus_bars_flush_with_its_faces_vs_nef(ev, nef):
    bars = [P(f"bar{k}", box(tuple(0.0 if j == k else 1.0 for j in range(3)),
                              tuple(3.0 if j == k else 2.0 for j in range(3)))) for k in range(3)]
    tree = Difference(P("cube", box((0, 0, 0), (3, 3, 3))), Union(*bars))
    got = check(ev, nef, tree, haus=True)
    assert got.counters["general_flat_patch_pieces"] > 0


# ------------------------------------------- pieces along face edges
# Bars crossing on one base plane (thingiCSG's 20x20): the two triangles of a bar's cap split
# the piece another bar's wall leaves along a face edge where their diagonal meets it. That
# end is no constraint's and no crossing's, so the face's tessellation leaves it out; had it
# gone in, the first tessellation would hold a point the output does not need, and the face
# would be tessellated a second time (general_retessellated_faces).
def _crossing_bars():
    ys = [P(f"y{i}", box((2 * i, 0, 0), (2 * i + 1, 9, 1))) for i in range(3)]
    xs = [P(f"x{j}", box((0, 2 * j + 1, 0), (5, 2 * j + 2, 1))) for j in range(3)]
    return ys, xs


@pytest.mark.parametrize("op", ["union", "difference"])
def test_ends_of_pieces_along_face_edges_do_not_force_a_second_tessellation_vs_nef(ev, nef, op):
    ys, xs = _crossing_bars()
    tree = Union(*ys, *xs) if op == "union" else Difference(Union(*ys), Union(*xs))
    got = check(ev, nef, tree, haus=True)
    assert got.counters["general_retessellated_faces"] == 0, got.counters


# ------------------------------------------- exposed faces: cutters flush with what they cut
# A cutter's face in the plane of a face of the box it cuts, every other primitive near it
# behind that plane, separates nothing in a difference (in front: outside everything; behind:
# inside the cutter, so outside the result): it is dead before any piece is made
# (mark_exposed_faces, trim.hpp). A primitive lying in front of it keeps it live, and so does
# a tree the cutter does not fix (a union outputs such faces). The results must stay exact.
SLAB = ((0, 0, 0), (4, 4, 1))
THROUGH = ((1, -1, 0), (2, 5, 1))  # caps in the slab's top and bottom planes, ends outside it
NOTCH = ((3, 3, 0.5), (4, 4, 1))   # flush with three of the slab's faces
ON_TOP = ((1, 1, 1), (2, 2, 2))    # in front of THROUGH's top cap


def _flush_prims():
    """The slab, the through-bar, the notch and the box on top, in that order."""
    return [P(n, box(*b)) for n, b in (("slab", SLAB), ("through", THROUGH), ("notch", NOTCH),
                                       ("on_top", ON_TOP))]


def _flush_trees():
    A, T, N, E = _flush_prims()
    return {  # tree, its reference for CGAL Nef (None: the tree), its volume, exposed faces?
        "A-T": (Difference(A, T), None, 12.0, True),
        "A-(T+N)": (Difference(A, Union(T, N)), None, 11.5, True),
        "A*~T": (Intersection(A, Complement(T)), Difference(A, T), 12.0, True),
        "A-T-E": (Difference(A, T, E), None, 12.0, True),
        "A+T": (Union(A, T), None, 18.0, False),
        "(A-T)+E": (Union(Difference(A, T), E), None, 13.0, False),
    }


@pytest.mark.parametrize("name", list(_flush_trees()))
def test_flush_cutters_exposed_faces_vs_nef(ev, nef, name):
    tree, ref, volume, exposed = _flush_trees()[name]
    got = check(ev, nef, tree, ref_tree=ref, haus=True)
    assert inspect_mesh(got.V, got.F).volume == pytest.approx(volume, rel=1e-12)
    assert (got.counters["general_exposed_faces"] > 0) == exposed, got.counters


def test_a_primitive_in_front_keeps_a_flush_cap_live(ev):
    A, T, _, E = _flush_prims()
    alone = ev.evaluate(Difference(A, T), threads=2).counters["general_exposed_faces"]
    beside = ev.evaluate(Difference(A, T, E), threads=2).counters["general_exposed_faces"]
    # T's two caps (4 triangles; its ends outside the slab are dead by trimming already)
    assert alone == 4
    # E, subtracted too, lies in front of T's top cap: only the bottom cap is exposed
    assert beside == 2


# ------------------------------------------- boxes turned about one axis, caps in two planes
# Every box's caps lie in the planes z = 0 and z = 1 (nasty_gear_0, multi_rot_cube of
# thingiCSG): each cap triangle holds the arrangement of all the other caps. Where a group of
# a face lies on a face of a primitive before it, its decision is "discard" whatever its
# labels (of coincident copies the lowest is output), so it is decided without a ray
# (general_covered_groups). Across a piece where only one other surface crosses the face,
# transversally (the walls crossing each other), a group's labels are carried to its
# neighbour with that primitive's label toggled, without a ray (general_carried_groups).

def _turned_box(angle, shift=(0.0, 0.0)):
    V, F = box((-1.0, -1.0, 0.0), (1.0, 1.0, 1.0))
    c, s = np.cos(angle), np.sin(angle)
    W = V.copy()
    W[:, 0] = c * V[:, 0] - s * V[:, 1] + shift[0]
    W[:, 1] = s * V[:, 0] + c * V[:, 1] + shift[1]
    return W, F


@pytest.mark.parametrize("kind", ["union", "intersection", "difference"])
def test_turned_boxes_sharing_cap_planes_vs_nef(ev, nef, kind):
    boxes = [P(f"b{i}", _turned_box(0.3 * i, (0.05 * i, -0.03 * i))) for i in range(5)]
    tree = {"union": lambda: Union(*boxes), "intersection": lambda: Intersection(*boxes),
            "difference": lambda: Difference(boxes[0], Union(*boxes[1:]))}[kind]()
    got = check(ev, nef, tree, haus=kind == "union")
    c = got.counters
    if kind == "difference":
        # the subtrahends' caps lie in the first box's cap planes, every box behind them:
        # exposed faces (4 boxes, 2 caps of 2 triangles), dead before any piece is made
        assert c["general_exposed_faces"] == 16, c
    else:
        assert c["general_exposed_faces"] == 0, c
        # a group covered by a lower primitive's face shoots no ray
        assert c["general_covered_groups"] > 0, c
        # the later caps' pieces inside the earlier caps are not constraints
        assert c["general_covered_parts"] > 0, c
    # a group labelled across a simple piece shoots no ray
    assert c["general_carried_groups"] > 0, c
    assert (c["general_covered_groups"] + c["general_carried_groups"] + c["general_rays"]
            <= c["general_groups"]), c


# ------------------------------------------------- points of axis-parallel planes and lines
# Bars like thingiCSG's 20x20 (coordinates k / 6, not dyadic): where three axis-parallel
# planes meet, or an axis-parallel edge meets an axis-parallel plane, the point's exact
# coordinates are input doubles (PointTable::axis_point); the output then has exactly those
# coordinates, not an approximation one ulp off.

def test_points_of_axis_parallel_planes_are_output_exactly_vs_nef(ev, nef):
    n, d = 6, 1.0 / 6
    xbars = [P(f"x{i}", box((i * d, 0.0, 0.0), (i * d + 0.5 * d, 1.0, 0.5 * d))) for i in range(n)]
    ybars = [P(f"y{i}", box((0.0, i * d, 0.0), (1.0, i * d + 0.5 * d, 0.5 * d))) for i in range(n)]
    tree = Difference(Union(*xbars), Union(*ybars))
    got = check(ev, nef, tree)
    coords = [np.unique(np.concatenate([b.V[:, k] for b in xbars + ybars])) for k in range(3)]
    near = exact = 0
    for v in np.asarray(got.V, float):
        nearest = [c[np.argmin(np.abs(c - x))] for c, x in zip(coords, v)]
        if np.all(np.abs(np.array(nearest) - v) <= 1e-12):
            near += 1
            exact += bool(np.all(np.array(nearest) == v))
    assert near > 0
    assert exact == near, f"{near - exact} of {near} lattice vertices are off their exact coordinates"


# ------------------------------------------ one point built many ways, rays from exact origins
# Turned boxes whose caps share the planes z = 0 and z = 1 build each corner of the caps'
# arrangement several ways: an edge of one cap crossing another box's wall, the crossing of two
# walls' cuts on a third cap, two coplanar cap edges crossing. A point's construction names
# three planes meeting in it alone, so copies with the same three planes are one point, built
# once, with no exact equality test (general_merged_by_planes). A ray from a group on a cap starts at a point
# with double coordinates in the cap's plane (general_explicit_rays): its predicates are
# input-point ones. Neither may change the result.

@pytest.mark.parametrize("kind", ["union", "intersection", "difference"])
def test_points_built_several_ways_are_merged_by_their_planes_vs_nef(ev, nef, kind):
    boxes = [P(f"b{i}", _turned_box(0.45 * i + 0.1, (0.07 * i, -0.05 * i))) for i in range(6)]
    tree = {"union": lambda: Union(*boxes), "intersection": lambda: Intersection(*boxes),
            "difference": lambda: Difference(boxes[0], Union(*boxes[1:]))}[kind]()
    got = check(ev, nef, tree, haus=kind == "difference")
    c = got.counters
    # (the walls' crossings on the caps are the copies: most copies are never constructed,
    # fewer need an exact equality test)
    assert c["general_merged_by_planes"] > c["general_merged_points"] >= 0, c


def test_rays_from_axis_parallel_caps_start_at_exact_double_points_vs_nef(ev, nef):
    boxes = [P(f"b{i}", _turned_box(0.45 * i + 0.1, (0.07 * i, -0.05 * i))) for i in range(6)]
    got = check(ev, nef, Difference(Union(*boxes[:3]), Union(*boxes[3:])), haus=True)
    c = got.counters
    assert 0 < c["general_explicit_rays"] < c["general_rays"], c


def test_merged_points_and_exact_origins_keep_threads_bit_identical(ev):
    boxes = [P(f"b{i}", _turned_box(0.45 * i + 0.1, (0.07 * i, -0.05 * i))) for i in range(6)]
    tree = Difference(Union(*boxes[:3]), Union(*boxes[3:]))
    one, two = ev.evaluate(tree, threads=1), ev.evaluate(tree, threads=2)
    assert np.array_equal(np.asarray(one.V), np.asarray(two.V))
    assert np.array_equal(np.asarray(one.F), np.asarray(two.F))


# ------------------------------------------ pieces along an edge whose surface stays on one side
# A turned box's wall meets a cap plane z = 1 it shares with other boxes along the edge of its
# own cap: on a cap of another box that piece changes the wall's primitive's membership below
# the cap only. Below a cap of a box in a union, that box is inside, the union too, whatever
# the others are: the piece separates nothing the cap's decision depends on and is dropped
# (general_one_sided_pieces), with the labels the tree ignores there made canonical. Where
# the side the surface stays on is not fixed by the box (an intersection, lids on the caps,
# a box cutting the union's caps from outside the union), the piece stays.

def _turned_prism(angle, half, z0, z1, shift=(0.0, 0.0)):
    V, F = box((-half, -half, z0), (half, half, z1))
    c, s = np.cos(angle), np.sin(angle)
    W = V.copy()
    W[:, 0] = c * V[:, 0] - s * V[:, 1] + shift[0]
    W[:, 1] = s * V[:, 0] + c * V[:, 1] + shift[1]
    return W, F


def _star(n, half=1.0, z0=0.0, z1=1.0, tag="b"):
    return [P(f"{tag}{i}", _turned_prism(0.37 * i + 0.05, half, z0, z1, (0.03 * i, -0.02 * i)))
            for i in range(n)]


ONE_SIDED = {
    # the walls of every box stay below the shared top caps and above the bottom ones
    "union": lambda: Union(*_star(5)),
    # the same box at two leaves (deduplicated: one primitive, two leaves)
    "nested_unions_one_box_twice": lambda: (lambda b: Union(Union(*b[:3]), Union(b[1], *b[3:])))(_star(5)),
    # a slab sharing the cap planes, outside the union: its edges on the caps stay
    "union_in_intersection": lambda: Intersection(Union(*_star(4)), P("slab", box((-0.8, -0.8, 0.0), (0.8, 0.8, 1.0)))),
    # the union subtracted from a slab sharing its cap planes: below a box's cap the box is
    # inside, so the difference is empty there whatever the slab and the other boxes are
    "slab_minus_union": lambda: Difference(P("slab", box((-1.2, -1.2, 0.0), (1.2, 1.2, 1.0))), Union(*_star(4))),
    # lids standing on the caps (walls above them, where the box is outside)
    "union_minus_lids": lambda: Difference(Union(*_star(4)), Union(*_star(2, 0.6, 1.0, 2.0, "lid"))),
    "union_with_lids": lambda: Union(*_star(3), *_star(2, 0.6, 1.0, 2.0, "lid")),
    "intersection": lambda: Intersection(*_star(4)),
}


@pytest.mark.parametrize("kind", sorted(ONE_SIDED))
def test_one_sided_pieces_dropped_only_where_the_tree_ignores_them_vs_nef(ev, nef, kind):
    got = check(ev, nef, ONE_SIDED[kind](), haus=kind in ("union", "union_in_intersection"))
    c = got.counters
    if kind in ("union", "nested_unions_one_box_twice", "union_with_lids"):
        assert c["general_one_sided_pieces"] > 0, c
    if kind == "slab_minus_union":
        # the boxes' caps, in the slab's cap planes with everything behind them, are exposed:
        # dead before their pieces (one-sided or not) are made
        assert c["general_exposed_faces"] > 0, c
    if kind == "intersection":
        # (in front of a cap the box is outside, the intersection too; the walls are behind)
        assert c["general_one_sided_pieces"] == 0, c


def test_one_sided_pieces_of_inside_out_operands_vs_nef(ev, nef):
    from tests.test_ncsg_general import flipped
    b = _star(3)
    lid = _turned_prism(0.2, 0.6, 1.0, 2.0)
    # an inside-out lid: its complement's walls rise from the caps where the boxes are inside
    ours = Union(*b, P("lid_f", flipped(lid)))
    ref = Union(*b, Complement(P("lid", lid)))
    check(ev, nef, ours, ref_tree=ref)
    ours = Intersection(Union(*b), P("lid_f", flipped(lid)))
    check(ev, nef, ours, ref_tree=Difference(Union(*b), P("lid", lid)))


def test_groups_holding_both_sides_of_a_dropped_piece_get_one_label_set_vs_nef(ev, nef):
    # (identity sweep, coplanar family, seed 50: two boxes with 2 x 2 grids on their sides
    # overlapping flush with the plane z = 1.) On the shared cap the later box's edges are
    # dropped from the earlier one's triangles; a group then spans the part on the later
    # box's cap and the part beside it, and its labels must not depend on where it was
    # sampled, or carrying them across a wall meets a group labelled from the other part
    from csgbench.cases.shapes import box_subdivided
    A = P("P", box_subdivided(np.array([-0.875, -0.5, -0.625]), np.array([0.625, 0.25, 1.0]), 2))
    B = P("Q", box_subdivided(np.array([-0.875, -0.375, -0.375]), np.array([0.625, 0.75, 1.0]), 2))
    for tree in (Union(A, B), Union(B, A)):
        got = check(ev, nef, tree, haus=True)
        assert got.counters["general_one_sided_pieces"] > 0, got.counters


def rim_fan_prism(radius, z0, z1, segments=64):
    """A prism over a regular polygon whose caps are fans from one rim vertex, as OpenSCAD
    triangulates a cylinder's caps: long thin triangles across the whole cap."""
    phi = 2 * np.pi * np.arange(segments) / segments
    ring = np.stack([radius * np.cos(phi), radius * np.sin(phi)], axis=1)
    V = np.vstack([np.column_stack([ring, np.full(segments, z0)]),
                   np.column_stack([ring, np.full(segments, z1)])])
    n = segments
    F = []
    for i in range(n):
        j = (i + 1) % n
        F += [(i, j, n + j), (i, n + j, n + i)]
    for i in range(1, n - 1):
        F += [(0, i + 1, i), (n, n + i, n + i + 1)]
    return V, np.array(F, dtype=np.int64)


def test_a_later_cap_over_a_dead_fan_triangle_of_a_lower_cap_is_output_vs_nef(ev, nef):
    # (thingiCSG Presentation/14_LightSaber.scad, reduced.) A slot cut from a cylinder leaves
    # some of its cap's long fan triangles wholly where the cylinder does not matter: the grid
    # makes them dead. A smaller cylinder's cap, coplanar, fills the slot back: over a dead
    # triangle its copy is the one output, over the live triangles beside it the cylinder's.
    # Its groups must not span both sides of the edge between a live and a dead triangle
    # (seen: one group, discarded whole as covered by the live lower copy: an open result).
    big = P("big", rim_fan_prism(34.5, -62.5, 62.5, 128))
    slot = P("slot", box((-15.25, -3.8125, -38.5), (45.75, 3.8125, 86.5)))
    ring = P("ring", rim_fan_prism(30.5, 56.5, 62.5, 128))
    half = P("half", box((-200.0, -100.0, -125.0), (0.0, 100.0, 125.0)))
    got = check(ev, nef, Difference(Union(Difference(big, slot), ring), half))
    assert got.counters["cell_trim_dead"] > 0, got.counters
