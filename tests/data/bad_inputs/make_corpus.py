"""Write the corpus of bad and odd inputs (``python tests/data/bad_inputs/make_corpus.py``).

Every input is a ``files`` case: a tree over mesh files of this folder, with the outcome
expected of each evaluator, written to ``manifest.json``:

* ``error``: ``invalid_input`` whose message names the file (the primitive) and the defect;
* ``ok``: ``ok`` with the volume ``volume`` (when known analytically) or, else, the volume the
  exact evaluators agree on;
* ``unsupported``;
* a list of classes where more than one is right: ``["ok", "tle"]`` where an evaluator may
  or may not finish within the test's time limit, depending on the machine (the test checks
  outcomes, never time).

The expectations are written out by hand per capability, not derived from the checks: a
change of the checks that changes an outcome shows as a failing test. The files are plain
text (OBJ, OFF, PLY) or small binaries (STL), made by this script alone, deterministic.
"""
from __future__ import annotations

import json
import struct
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])

EVALUATORS = ("ncsg", "manifold3d", "libigl", "libigl-nary", "cgal-nef", "cgal-corefine",
              "kigumi", "meshlib", "openscad")
WINDING = ("ncsg", "libigl-nary")  # self_intersecting_input: solids by winding numbers
# ... and of those, the ones that also take an edge whose faces do not alternate in
# orientation (faces repeated over the same vertices, a two-sided fin); ncsg refuses such an
# edge with its own message (evaluator/README.md, "Winding numbers")
FOLDED_EDGES = ("libigl-nary",)
UNBOUNDED = ("ncsg", "kigumi")    # unbounded_input: an inside-out primitive is its complement
NONMANIFOLD = ("ncsg", "kigumi")  # nonmanifold_input
# Besides ok / error / unsupported / tle, an expectation may be "fail" (the evaluator fails
# with its own one-line reason) or "wrong" (it returns ok, closed, with a volume that is not
# the solid's: a library that rounds to float32 on the way).


def _ico(subdiv: int = 2):
    """An icosphere of radius 0.7 about (0.5, 0.5, 0.5): outward, closed, 320 faces."""
    t = (1 + 5 ** 0.5) / 2
    V = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    F = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    V = [np.array(v, float) / np.linalg.norm(v) for v in V]
    for _ in range(subdiv):
        mid: dict = {}
        out = []

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = V[a] + V[b]
                V.append(p / np.linalg.norm(p))
                mid[k] = len(V) - 1
            return mid[k]
        for a, b, c in F:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        F = out
    return np.array(V) * 0.7 + 0.5, np.array(F)


def box(lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return lo + CUBE_V * (hi - lo), CUBE_F.copy()


def obj_text(V, F, one_based=True) -> str:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(V, float).tolist()]
    k = 1 if one_based else 0
    lines += [f"f {a + k} {b + k} {c + k}" for a, b, c in np.asarray(F).tolist()]
    return "\n".join(lines) + "\n"


def write_obj(name, V, F, **kw):
    (HERE / name).write_text(obj_text(V, F, **kw), encoding="utf-8")
    return name


def write_raw(name, text):
    data = text if isinstance(text, bytes) else text.encode("utf-8")
    (HERE / name).write_bytes(data)
    return name


def binary_stl(V, F) -> bytes:
    out = [b"csgbench corpus".ljust(80, b" "), struct.pack("<I", len(F))]
    for f in F:
        out.append(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *V[i]) for i in f)
                   + b"\0\0")
    return b"".join(out)


def q(name: str) -> str:
    """A file name as a tree leaf (quoted unless it is a plain name)."""
    import re
    return name if re.fullmatch(r"[A-Za-z0-9_.]+", name) else f"'{name}'"


def expect(default: str, **over) -> dict:
    """``default`` for every evaluator, ``over`` (evaluator names with '-' as '_') for some."""
    out = {e: default for e in EVALUATORS}
    for k, v in over.items():
        out[k.replace("_", "-")] = v
    return out


def only(names, yes: str, no: str) -> dict:
    return {e: (yes if e in names else no) for e in EVALUATORS}


def main() -> int:
    for p in [*HERE.iterdir(), *(HERE / "many").glob("*")]:  # regenerate from nothing
        if p.name not in ("make_corpus.py", "__pycache__") and p.is_file():
            p.unlink()
    BV, BF = _ico(2)
    write_obj("ball.obj", BV, BF)
    write_obj("box.obj", *box([-2, -2, -2], [3, 3, 3]))
    write_obj("cube.obj", CUBE_V, CUBE_F)
    ball_volume = None   # polyhedral: the exact evaluators' answer is the reference
    inputs: list[dict] = []

    def add(name, tree, expected, volume=None, defect=None, note=""):
        inputs.append({"name": name, "tree": tree, "expected": expected, "volume": volume,
                       "defect": defect, "note": note})

    # --- unreadable files: a clear error for everyone, naming the file
    write_raw("empty.obj", "")
    add("empty", "empty.obj * box.obj", expect("error"), defect="no vertices")
    write_raw("vertices_only.obj", "\n".join(f"v {x} {y} {z}" for x, y, z in CUBE_V) + "\n")
    add("vertices_only", "vertices_only.obj * box.obj", expect("error"), defect="no triangles")
    F98 = CUBE_F.copy()
    F98[5, 2] = 97
    write_obj("index_out_of_range.obj", CUBE_V, F98)
    add("index_out_of_range", "index_out_of_range.obj * box.obj", expect("error"),
        defect="beyond the 8 vertices")
    write_obj("index_zero_based.obj", CUBE_V, CUBE_F, one_based=False)
    add("index_zero_based", "index_zero_based.obj * box.obj", expect("error"),
        defect="OBJ indices start at 1")
    write_raw("index_bad_negative.obj", obj_text(CUBE_V, CUBE_F) + "f -1 -2 -9\n")
    add("index_bad_negative", "index_bad_negative.obj * box.obj", expect("error"),
        defect="negative index -9")
    write_raw("garbage.stl", bytes(range(256)) * 3)
    add("garbage_stl", "garbage.stl * box.obj", expect("error"), defect="not a valid binary STL")
    write_raw("truncated.stl", binary_stl(CUBE_V, CUBE_F)[:-70])
    add("truncated_stl", "truncated.stl * box.obj", expect("error"), defect="truncated")
    off = ["OFF", "8 14 0"] + [f"{x} {y} {z}" for x, y, z in CUBE_V] + \
          [f"3 {a} {b} {c}" for a, b, c in CUBE_F]
    write_raw("lying_header.off", "\n".join(off) + "\n")
    add("lying_off_header", "lying_header.off * box.obj", expect("error"),
        defect="declares 14 faces but the file ends after 12")

    # --- readable, but not a valid solid (the harness's checks)
    V = CUBE_V.copy()
    V[3, 1] = np.nan
    write_obj("nan.obj", V, CUBE_F)
    add("nan", "nan.obj * box.obj", expect("error"), defect="non-finite")
    V = CUBE_V.copy()
    V[6, 2] = np.inf
    write_obj("inf.obj", V, CUBE_F)
    add("inf", "inf.obj * box.obj", expect("error"), defect="non-finite")
    write_obj("scaled_1e300.obj", CUBE_V * 1e300, CUBE_F)
    write_obj("box_1e300.obj", *box([-2e300] * 3, [3e300] * 3))
    add("scaled_1e300", "scaled_1e300.obj * box_1e300.obj", expect("error"),
        defect="outside the supported range")
    write_obj("scaled_1e-300.obj", CUBE_V * 1e-300, CUBE_F)
    write_obj("box_1e-300.obj", *box([-2e-300] * 3, [3e-300] * 3))
    add("scaled_1e-300", "scaled_1e-300.obj * box_1e-300.obj", expect("error"),
        defect="outside the supported range")
    write_raw("repeated_vertex.obj", obj_text(CUBE_V, CUBE_F) + "f 1 1 2\n")
    add("repeated_vertex_face", "repeated_vertex.obj * box.obj", expect("error"),
        defect="repeated vertex")
    write_obj("all_vertices_equal.obj", np.zeros((8, 3)), CUBE_F)
    add("all_vertices_equal", "all_vertices_equal.obj * box.obj", expect("error"),
        defect="repeated vertex")
    write_obj("duplicate_faces.obj", CUBE_V, np.vstack([CUBE_F, CUBE_F]))
    add("duplicate_faces", "duplicate_faces.obj * box.obj", only(FOLDED_EDGES, "ok", "error"),
        volume=1.0, defect="duplicated faces", note="winding number 2 inside: the cube")
    sheet_V = np.vstack([CUBE_V, [[0.2, 0.2, 0.5], [0.8, 0.2, 0.5], [0.5, 0.8, 0.5]]])
    write_obj("opposite_faces.obj", sheet_V, np.vstack([CUBE_F, [[8, 9, 10], [8, 10, 9]]]))
    add("opposite_faces", "opposite_faces.obj * box.obj", only(WINDING, "ok", "error"),
        volume=1.0, defect="opposite faces", note="a sheet of no thickness inside the cube")
    write_obj("flipped.obj", CUBE_V, CUBE_F[:, ::-1])
    add("flipped", "flipped.obj * box.obj", only(UNBOUNDED, "ok", "error"), volume=124.0,
        defect="inside-out", note="inside-out: ncsg takes it as the cube's complement")
    write_obj("open.obj", CUBE_V, CUBE_F[1:])
    add("open", "open.obj * box.obj", expect("error"), defect="not closed")
    F1 = CUBE_F.copy()
    F1[4] = F1[4][::-1]
    write_obj("one_face_flipped.obj", CUBE_V, F1)
    add("one_face_flipped", "one_face_flipped.obj * box.obj", expect("error"),
        defect="inconsistently oriented")
    fin_V = np.vstack([CUBE_V, [[2.0, 1.5, 0.5]]])
    write_obj("nonmanifold_fin.obj", fin_V, np.vstack([CUBE_F, [[1, 2, 8], [2, 1, 8]]]))
    add("nonmanifold_fin", "nonmanifold_fin.obj * box.obj", only(FOLDED_EDGES, "ok", "error"),
        volume=1.0, defect="opposite faces",
        note="a two-sided fin on an edge: opposite faces, a non-manifold edge; winding "
             "numbers see the cube")
    V2 = np.vstack([CUBE_V, CUBE_V + [1, 1, 0]])
    F2 = np.vstack([CUBE_F, CUBE_F + 8])
    remap = np.arange(16)
    remap[8], remap[12] = 2, 6        # the second cube's (1,1,0), (1,1,1) are the first's
    keep = np.setdiff1d(np.arange(16), [8, 12])
    new = np.full(16, -1)
    new[keep] = np.arange(len(keep))
    write_obj("nonmanifold_edge.obj", V2[keep], new[remap[F2]])
    add("nonmanifold_edge", "nonmanifold_edge.obj * box.obj",
        only(NONMANIFOLD + WINDING, "ok", "error"), volume=2.0, defect="not manifold",
        note="two cubes sharing an edge: a valid solid for ncsg (nonmanifold_input) and by "
             "winding numbers")
    write_obj("self_intersecting.obj", np.vstack([CUBE_V, CUBE_V + 0.5]),
              np.vstack([CUBE_F, CUBE_F + 8]))
    add("self_intersecting", "self_intersecting.obj * box.obj", only(WINDING, "ok", "error"),
        volume=1.875, defect="self-intersecting",
        note="two overlapping cubes in one mesh: their union by winding numbers")
    flat_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.25, 0.25, 0]], float)
    write_obj("zero_volume.obj", flat_V, [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    add("zero_volume", "zero_volume.obj * box.obj", expect("error"), defect="volume",
        note="closed, oriented, manifold, but flat")

    # --- odd but valid: ok for everyone, with the exact evaluators' volume
    import trimesh
    trimesh.Trimesh(CUBE_V, CUBE_F, process=False).export(HERE / "cube.ply", encoding="ascii")
    add("ply", "cube.ply * ball.obj", expect("ok"))
    write_obj("my cube.obj", CUBE_V, CUBE_F)
    add("path_with_spaces", f"{q('my cube.obj')} * ball.obj", expect("ok"))
    write_obj("würfel.obj", CUBE_V, CUBE_F)
    add("path_non_ascii", f"{q('würfel.obj')} * ball.obj", expect("ok"))
    add("one_primitive", "ball.obj", expect("ok"))
    # 500 disjoint tetrahedra, one file each (the same file twice would be coplanar copies)
    (HERE / "many").mkdir(exist_ok=True)
    tet_V = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]])
    tet_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    leaves = []
    for k in range(500):
        leaves.append(write_obj(f"many/t{k:03d}.obj", tet_V + [k % 25, k // 25, 0], tet_F))
    tets = 500 * 0.5 ** 3 / 6
    add("deep_500", "(" * 499 + leaves[0] + "".join(f" + {t})" for t in leaves[1:]),
        expect("ok", cgal_nef=["ok", "tle"], openscad=["ok", "tle"]), volume=tets,
        note="500 levels of binary unions of disjoint tetrahedra; cgal-nef's 499 pairwise Nef "
             "unions take about the test's time limit (ok on a quiet machine, tle on a "
             "loaded one); openscad's Nef render of the 500 nested unions takes longer")
    add("wide_500", " + ".join(leaves), expect("ok", cgal_nef=["ok", "tle"],
                                               openscad=["ok", "tle"]), volume=tets,
        note="one union of 500 disjoint tetrahedra (cgal-nef, openscad: as deep_500)")
    write_obj("ball_offset_1e9.obj", BV + 1e9, BF)
    write_obj("cube_offset_1e9.obj", CUBE_V + 1e9, CUBE_F)
    add("offset_1e9", "ball_offset_1e9.obj * cube_offset_1e9.obj",
        expect("ok", meshlib="wrong", openscad="fail"),
        note="a unit-size scene 1e9 away from the origin: meshlib's float32 coordinates lose "
             "it (ok, volume 0); openscad computes it but its export writes 0 triangles")
    (HERE / "manifest.json").write_text(json.dumps({"inputs": inputs}, indent=1,
                                                   ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"{len(inputs)} inputs written to {HERE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
