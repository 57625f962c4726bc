"""Tests of the case generators (cases/): validity of every primitive, the face counts the
papers state, determinism, spec parsing, the models folder, and reading the user's files."""
from __future__ import annotations

import logging
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from csgbench import cases
from csgbench.cases import Skip, build_case, shapes
from csgbench.cases.models import load_model, models_dir, normalize, oriented_model
from csgbench.cases.degenerate import (disjoint_components, inject_zero_area, nested_shells,
                              open_combinatorially, rotated_copy)
from csgbench.cases.cube_grid import occupancy, voxel_boundary
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.mesh import inspect_mesh
from csgbench.harness.tree import (Complement, Difference, Intersection, Primitive, Union, parse_tree,
                          primitives, structure)

HAVE_MODELS = (models_dir() / "cow.obj").is_file()
needs_models = pytest.mark.skipif(not HAVE_MODELS, reason=f"no models in {models_dir()}")

# Every case at a small size, without the models folder (generated shapes stand in).
SMALL = [
    "ring_spheres:n=6",
    "ring_spheres:n=6,op=union",
    "ring_spheres:n=6,op=intersection",
    "ring_spheres:n=6,op=alternate",
    "bigcylinder:n=3",
    "cube_sphere_sphere:res=6",
    "equivalent:model=sphere",
    "equivalent:model=torus,op=union",
    "equivalent:model=box",
    "complementary:model=sphere",
    "complementary:model=box,op=intersection",
    "pair:a=sphere,b=torus",
    "pair:a=torus,b=torus,op=difference",
    "cube_grid",
    "cube_grid:nx=2,ny=2,nz=2,op=union,shift=1",
    "cube_grid:nx=2,ny=2,nz=2,pattern=vertex,op=difference,shift=0.5,axis=xy,flip=1",
    "opened:model=sphere",
    "opened:model=sphere,reference=1",
    "zero_area:model=sphere,count=10",
    "rotated_copy:model=torus,angle=2",
    "hollow_sphere:res=6",
    "hollow_sphere:op=none",
    "disjoint:n=3,res=6",
]
# Cases whose primitives are deliberately not plain closed manifolds (checked separately).
SPECIAL = ("cube_grid", "opened", "zero_area", "hollow_sphere", "disjoint")


def triangle_areas(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def assert_valid_primitive(p: Primitive, manifold: bool = True, nondegenerate: bool = True):
    assert p.V.dtype == np.float64 and p.F.dtype == np.int64, p.name
    assert p.V.ndim == 2 and p.V.shape[1] == 3 and p.F.shape[1] == 3
    assert np.isfinite(p.V).all()
    assert p.F.min() >= 0 and p.F.max() < len(p.V)
    r = inspect_mesh(p.V, p.F)
    assert r.closed, f"{p.name}: {r.boundary_edges} boundary edges"
    assert r.oriented, f"{p.name}: {r.unpaired_edges} unpaired edges"
    assert r.volume > 0, f"{p.name}: volume {r.volume}"
    assert r.degenerate_faces == 0
    if manifold:
        assert r.manifold, p.name
    if nondegenerate:
        assert triangle_areas(p.V, p.F).min() > 0, f"{p.name} has a zero-area face"
    # no duplicate faces (in any rotation or orientation), no duplicate positions
    assert len(np.unique(np.sort(p.F, axis=1), axis=0)) == len(p.F), p.name
    assert len(np.unique(p.V, axis=0)) == len(p.V), f"{p.name}: vertices not shared"
    assert np.unique(p.F).size == len(p.V), f"{p.name}: unused vertices"


def nonmanifold_vertices(F: np.ndarray) -> int:
    """Vertices whose incident faces do not form a single fan (connected through edges)."""
    count = 0
    for v in np.unique(F):
        faces = F[(F == v).any(axis=1)]
        # link edges: the opposite edge of each incident face
        links = [tuple(int(x) for x in f if x != v) for f in faces]
        parent = {}

        def find(a):
            while parent.setdefault(a, a) != a:
                a = parent[a]
            return a
        for a, b in links:
            parent[find(a)] = find(b)
        roots = {find(a) for e in links for a in e}
        count += len(roots) > 1
    return count


# ---------------------------------------------------------------- building and validity
def test_all_cases_registered():
    assert set(cases.case_names()) >= {
        "ring_spheres", "bigcylinder", "cube_sphere_sphere", "equivalent", "complementary",
        "pair", "files", "cube_grid", "opened", "zero_area", "rotated_copy", "hollow_sphere",
        "disjoint"}
    for name, case in cases.CASES.items():
        assert case.description, name
        for key, (default, conv, help_) in case.params.items():
            assert callable(conv) and help_, (name, key)


@pytest.mark.parametrize("spec", SMALL)
def test_small_case_builds(spec):
    inst = build_case(spec)
    prims = primitives(inst.tree)
    assert prims and all(p.V is not None for p in prims)
    names = [p.name for p in prims]
    assert len(set(names)) == len(names), "primitive names must be unique"
    # the text form reads back to the same structure
    assert structure(parse_tree(inst.tree_text)) == structure(inst.tree)
    assert build_case(inst.spec).spec == inst.spec
    if inst.name not in SPECIAL:
        for p in prims:
            assert_valid_primitive(p)


@pytest.mark.parametrize("spec", SMALL)
def test_deterministic(spec):
    a, b = build_case(spec), build_case(spec)
    assert a.tree == b.tree  # structural equality compares names and arrays exactly


@pytest.mark.parametrize("spec", ["ring_spheres:n=4", "pair:a=sphere,b=torus",
                                  "opened:model=sphere", "cube_sphere_sphere:res=5"])
def test_seed_changes_the_scene(spec):
    assert build_case(spec + ",seed=1").tree != build_case(spec + ",seed=2").tree


# ---------------------------------------------------------------- stated face counts
def test_sheng_face_counts():
    V, F = shapes.uv_sphere((0, 0, 0), 1.0, 10, 10)
    assert len(F) == 180
    inst = build_case("ring_spheres:n=20")
    ring, *spheres = primitives(inst.tree)
    assert ring.name == "ring" and abs(ring.n_faces - 1600) <= 160
    assert {s.n_faces for s in spheres} == {180} and len(spheres) == 20
    assert build_case("ring_spheres").stats == {"n_primitives": 201, "faces_total": 37600,
                                                "faces_min": 180, "faces_max": 1600}


def test_bigcylinder_face_counts():
    inst = build_case("bigcylinder")
    big, *small = primitives(inst.tree)
    assert len(small) == 28
    assert abs(inst.stats["faces_total"] - 36000) <= 3600
    assert abs(big.n_faces - 2400) <= 240
    counts = [s.n_faces for s in small]
    assert min(counts) >= 800 and max(counts) <= 1200 and len(set(counts)) > 1


def test_bigcylinder_geometry():
    big, *small = primitives(build_case("bigcylinder").tree)
    zlo, zhi = big.V[:, 2].min(), big.V[:, 2].max()
    axes, radii = [], []
    for s in small:
        assert s.V[:, 2].min() < zlo and s.V[:, 2].max() > zhi  # through both caps
        c = 0.5 * (s.V[:, :2].min(axis=0) + s.V[:, :2].max(axis=0))
        axes.append(c)
        radii.append(np.linalg.norm(s.V[:, :2] - c, axis=1).max())
        assert np.linalg.norm(c) + radii[-1] < 0.95  # inside the big wall
    axes, radii = np.array(axes), np.array(radii)
    gap = np.linalg.norm(axes[:, None] - axes[None], axis=2) - radii[:, None] - radii[None]
    np.fill_diagonal(gap, np.inf)
    assert gap.min() > 0.05  # no two drills touch


def test_ring_spheres_geometry():
    from csgbench.cases.ring_spheres import RING_R, SPHERE_R, TUBE_R
    for n in (1, 7, 30, 200):
        ring, *spheres = primitives(build_case(f"ring_spheres:n={n}").tree)
        C = np.array([s.V.mean(axis=0) for s in spheres])
        r = np.array([np.linalg.norm(s.V - c, axis=1).max() for s, c in zip(spheres, C)])
        assert np.allclose(r, SPHERE_R) and SPHERE_R > TUBE_R
        core = np.hypot(np.hypot(C[:, 0], C[:, 1]) - RING_R, C[:, 2])
        # each sphere cuts the tube surface: nearest surface point inside, core outside
        assert np.all(core - SPHERE_R < TUBE_R) and np.all(core > SPHERE_R)
        if n > 1:  # every sphere overlaps a neighbour, none nearly coincides with one
            D = np.linalg.norm(C[:, None] - C[None], axis=2)
            np.fill_diagonal(D, np.inf)
            assert D.min(axis=1).max() < 2 * SPHERE_R
            assert D.min() > 0.02


def test_ring_spheres_trees():
    t = build_case("ring_spheres:n=3").tree
    assert isinstance(t, Difference) and len(t.children) == 4
    t = build_case("ring_spheres:n=3,op=intersection").tree
    assert isinstance(t, Intersection) and isinstance(t.children[1], Union)
    assert build_case("ring_spheres:n=4,op=alternate").tree_text == "ring + s0 - s1 + s2 - s3"
    assert (build_case("ring_spheres:n=5,op=alternate,run=2").tree_text
            == "ring + s0 + s1 - s2 - s3 + s4")
    with pytest.raises(ValueError, match="run="):
        build_case("ring_spheres:n=800,op=alternate")
    with pytest.raises(ValueError):
        build_case("ring_spheres:n=801")


def test_cube_sphere_sphere_tree():
    inst = build_case("cube_sphere_sphere")
    assert inst.tree_text == "cube + sphere1 * sphere2"
    assert 2000 <= inst.stats["faces_total"] <= 6000
    assert "precedence" in inst.description


# ---------------------------------------------------------------- spec parsing
def test_declared_case_builds_from_its_parameters(monkeypatch):
    from csgbench.cases.converters import in_range
    from csgbench.cases.registry import CASES, built, case
    monkeypatch.setattr("csgbench.cases.registry.CASES", dict(CASES))
    from csgbench.cases import registry

    @case("tmp_box", "a box of side s", {"s": (2.0, float, "side"),
                                          "k": (1, in_range(int, 1, 3), "copies, 1..3")})
    def tmp_box(s, k):
        prims = [Primitive(f"b{i}", *shapes.box((i, 0, 0), (i + s, s, s))) for i in range(k)]
        return built(Union(*prims), [f"{k} copies"]) if k > 1 else prims[0]

    assert "tmp_box" in registry.CASES and "tmp_box" not in CASES
    one = registry.build_case("tmp_box")
    assert (one.name, one.params, one.spec) == ("tmp_box", {"s": 2.0, "k": 1}, "tmp_box:s=2.0,k=1")
    assert one.description == "a box of side s" and one.warnings == []
    three = registry.build_case("tmp_box:k=3")
    assert three.tree_text == "b0 + b1 + b2" and three.warnings == ["3 copies"]
    assert three.description == "a box of side s"
    with pytest.raises(ValueError, match="for k: must be in 1..3"):
        registry.build_case("tmp_box:k=4")
    with pytest.raises(ValueError, match="registered twice"):
        case("tmp_box", "again")(tmp_box)


def test_spec_defaults_and_errors():
    inst = build_case("bigcylinder:n=2")
    assert inst.params == {"n": 2} and inst.spec == "bigcylinder:n=2"
    assert build_case("ring_spheres:n=2").params == {
        "n": 2, "op": "difference", "run": 1, "seed": 0, "columns": 24}
    with pytest.raises(ValueError, match="no parameter"):
        build_case("ring_spheres:n=2,radius=3")
    with pytest.raises(ValueError, match="bad value"):
        build_case("ring_spheres:n=two")
    with pytest.raises(ValueError, match="bad value"):
        build_case("ring_spheres:n=2,op=xor")
    with pytest.raises(KeyError):
        build_case("no_such_case")
    with pytest.raises(ValueError):
        build_case("cube_grid:pattern=vertex")  # needs nz >= 2


# ---------------------------------------------------------------- models folder
MODEL_SPECS = ["equivalent", "complementary", "pair", "opened", "zero_area", "rotated_copy",
               "equivalent:model=horse", "pair:a=sphere,b=cow"]


@pytest.mark.parametrize("spec", MODEL_SPECS)
def test_model_cases_skip_without_models(spec, tmp_path, monkeypatch):
    monkeypatch.setenv("CSGBENCH_MODELS", str(tmp_path))
    with pytest.raises(Skip, match="not found in .*set CSGBENCH_MODELS"):
        build_case(spec)


def test_models_dir_setting(monkeypatch, tmp_path):
    monkeypatch.setenv("CSGBENCH_MODELS", str(tmp_path))
    assert models_dir() == tmp_path
    monkeypatch.delenv("CSGBENCH_MODELS")
    repo = Path(cases.__file__).resolve().parent.parent
    assert models_dir() == repo.parent / "shared" / "models"


def test_model_loaded_from_setting(tmp_path, monkeypatch):
    V, F = shapes.box((0, 0, 0), (1, 2, 3))
    _write_obj(tmp_path / "thing.obj", V, F)
    monkeypatch.setenv("CSGBENCH_MODELS", str(tmp_path))
    inst = build_case("equivalent:model=thing")
    p, q = primitives(inst.tree)
    assert (p.name, q.name) == ("P", "P_copy") and p.V is not q.V
    assert np.array_equal(p.V, V) and np.array_equal(p.F, F)
    assert same_triangles(p.V, p.F, q.V, q.F)[0]   # P's triangles, in another order
    # copies: changing a returned array does not change the cache
    W, _ = load_model("thing.obj")
    W[:] = 0
    assert np.array_equal(load_model("thing")[0], V)


@needs_models
def test_horse_is_flipped_with_warning(caplog):
    V, F, warning = oriented_model("horse")
    assert warning.startswith("horse.ply is inside-out (signed volume -") and "flipped" in warning
    assert inspect_mesh(V, F).volume > 0
    with caplog.at_level(logging.WARNING, logger="csgbench"):
        inst = build_case("pair:a=horse,b=cow,op=intersection")
    assert inst.warnings == [warning]
    assert any("horse.ply is inside-out" in r.message for r in caplog.records)
    a, b = primitives(inst.tree)
    for p in (a, b):
        assert_valid_primitive(p, nondegenerate=False)
    assert (a.name, b.name) == ("horse", "cow")
    assert np.isclose(np.linalg.norm(a.V.max(0) - a.V.min(0)), 1.0)
    # b is the cow at the same size, moved rigidly (distances kept)
    cow = normalize(load_model("cow")[0], 1.0)
    assert np.allclose(np.linalg.norm(b.V - b.V[0], axis=1), np.linalg.norm(cow - cow[0], axis=1))
    assert oriented_model("cow")[2] is None


@needs_models
def test_bunny_is_loaded_open():
    V, F = load_model("stanford-bunny")
    r = inspect_mesh(V, F)
    assert r.boundary_edges == 223 and not r.closed and V.dtype == np.float64
    # not repaired by oriented_model either: it stays open for the bad-input tests
    assert inspect_mesh(*oriented_model("stanford-bunny.obj")[:2]).boundary_edges == 223


@needs_models
def test_model_cases_with_real_models():
    V, F = load_model("cow")
    assert len(F) == 5804 and len(np.unique(V, axis=0)) == len(V)
    for spec in ("equivalent", "complementary:op=intersection", "rotated_copy"):
        for p in primitives(build_case(spec).tree):
            assert_valid_primitive(p, nondegenerate=False)


def test_normalize():
    V = shapes.transform(shapes.uv_sphere((3, 4, 5), 2.0, 8, 5)[0], scale=7.0)
    W = normalize(V, 2.5)
    assert np.isclose(np.linalg.norm(W.max(0) - W.min(0)), 2.5)
    assert np.allclose(W.max(0) + W.min(0), 0.0)


# ---------------------------------------------------------------- files
def _r(x) -> str:
    return repr(float(x))  # shortest text that reads back to the same double


def _write_obj(path, V, F):
    with open(path, "w") as f:
        f.writelines(f"v {_r(x)} {_r(y)} {_r(z)}\n" for x, y, z in V)
        f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F)


def _write_off(path, V, F):
    with open(path, "w") as f:
        f.write(f"OFF\n{len(V)} {len(F)} 0\n")
        f.writelines(f"{_r(x)} {_r(y)} {_r(z)}\n" for x, y, z in V)
        f.writelines(f"3 {a} {b} {c}\n" for a, b, c in F)


def _write_stl(path, V, F):  # ASCII STL: one triangle soup, nothing shared
    with open(path, "w") as f:
        f.write("solid s\n")
        for tri in V[F]:
            f.write(" facet normal 0 0 0\n  outer loop\n")
            f.writelines(f"   vertex {_r(x)} {_r(y)} {_r(z)}\n" for x, y, z in tri)
            f.write("  endloop\n endfacet\n")
        f.write("endsolid s\n")


def _write_ply(path, V, F):
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(V)}\nproperty double x\n"
                f"property double y\nproperty double z\nelement face {len(F)}\n"
                "property list uchar int vertex_indices\nend_header\n")
        f.writelines(f"{_r(x)} {_r(y)} {_r(z)}\n" for x, y, z in V)
        f.writelines(f"3 {a} {b} {c}\n" for a, b, c in F)


def test_files_reads_all_formats(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # dyadic coordinates: exact in float32 (STL) and in text
    meshes = {
        "a.obj": shapes.box((0, 0, 0), (1, 1, 1)),
        "b.off": shapes.box_subdivided((0.5, 0.25, 0.25), (1.5, 0.75, 0.75), 2),
        "c.stl": shapes.box((0.25, -0.5, -0.5), (0.75, 1.5, 1.5)),
        "sub/d.ply": shapes.box((-1, -1, -1), (0.5, 0.5, 0.5)),
    }
    (tmp_path / "sub").mkdir()
    writers = {".obj": _write_obj, ".off": _write_off, ".stl": _write_stl, ".ply": _write_ply}
    for name, (V, F) in meshes.items():
        writers[Path(name).suffix](tmp_path / name, V, F)
    inst = build_case("files:tree=(a.obj + b.off) - c.stl * sub/d.ply")
    assert isinstance(inst.tree, Difference)
    assert structure(inst.tree) == ("Difference", (("Union", ("a.obj", "b.off")),
                                                   ("Intersection", ("c.stl", "sub/d.ply"))))
    for p in primitives(inst.tree):
        V, F = meshes[p.name]
        assert len(p.F) == len(F) and len(p.V) == len(V), p.name  # STL vertices merged
        assert np.isclose(inspect_mesh(p.V, p.F).volume, inspect_mesh(V, F).volume)
        assert_valid_primitive(p)
        assert np.array_equal(np.unique(p.V, axis=0), np.unique(V, axis=0))
    assert inst.spec == "files:tree=(a.obj + b.off) - c.stl * sub/d.ply"


def test_files_does_not_repair(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    V, F = shapes.box((0, 0, 0), (1, 1, 1))
    _write_obj(tmp_path / "inside_out.obj", V, shapes.flip(F))
    _write_obj(tmp_path / "open.obj", V, F[:-1])
    inst = build_case("files:tree=inside_out.obj + open.obj + ~open.obj")
    a, b, c = primitives(inst.tree)
    assert inspect_mesh(a.V, a.F).volume < 0
    assert inspect_mesh(b.V, b.F).boundary_edges == 3
    assert isinstance(inst.tree.children[2], Complement)
    assert c is b  # a file named twice is the same primitive twice (csgbench.harness.program)


def test_files_errors(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _write_obj(tmp_path / "a.obj", *shapes.box())
    with pytest.raises(ValueError, match="missing.stl"):
        build_case("files:tree=a.obj - missing.stl")
    with pytest.raises(ValueError):
        build_case("files:tree=(a.obj +")
    with pytest.raises(ValueError):
        build_case("files")


# ---------------------------------------------------------------- shapes
def test_shape_counts():
    assert len(shapes.uv_sphere((0, 0, 0), 1, 7, 5)[1]) == 2 * 7 * 4
    assert len(shapes.torus((0, 0, 0), 1, 0.25, 40, 20)[1]) == 1600
    assert len(shapes.box()[1]) == 12
    assert len(shapes.box_subdivided(n=3)[1]) == 12 * 9
    assert len(shapes.cylinder((0, 0, 0), (1, 2, 3), 0.5, 11, 4)[1]) == 2 * 11 * 4 + 2 * 11
    assert len(shapes.icosphere(subdivisions=2)[1]) == 320
    for V, F in (shapes.uv_sphere((1, 2, 3), 2, 7, 5), shapes.torus((0, 0, 1), 2, 0.5, 9, 5),
                 shapes.box((0, 0, 0), (1, 2, 3)), shapes.box_subdivided(n=3),
                 shapes.cylinder((0, 0, 0), (1, 2, 3), 0.5, 11, 4), shapes.icosphere(),
                 nested_shells(1.0, 0.5, 8, 4)):
        assert_valid_primitive(Primitive("x", V, F))
    V, F = shapes.cylinder((0, 0, 0), (0, 0, 2), 1.0, 256, 3)
    assert np.isclose(inspect_mesh(V, F).volume, 2 * np.pi, rtol=1e-3)
    R = shapes.random_rotation(np.random.default_rng(0))
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)


# ---------------------------------------------------------------- non-manifold and degenerate
def test_cube_grid_barki_fig10a():
    grid = build_case("cube_grid:nx=2,ny=2,nz=2").tree
    r = inspect_mesh(grid.V, grid.F)
    assert (r.n_faces, r.nonmanifold_edges, r.closed, r.oriented) == (48, 6, True, True)
    assert np.isclose(r.volume, 4.0) and not r.manifold
    assert len(np.unique(grid.V, axis=0)) == len(grid.V)


def test_cube_grid_patterns():
    for pattern, nz, nm_edges in (("checker", 1, 4), ("edge", 2, 8), ("vertex", 2, 0)):
        V, F = voxel_boundary(occupancy(3, 3, nz, pattern))
        r = inspect_mesh(V, F)
        assert r.closed and r.oriented and r.volume > 0 and r.degenerate_faces == 0
        assert r.nonmanifold_edges == nm_edges, pattern
        assert triangle_areas(V, F).min() > 0
    V, F = voxel_boundary(occupancy(2, 2, 2, "vertex"))
    assert nonmanifold_vertices(F) == 1 and inspect_mesh(V, F).manifold
    V, F = voxel_boundary(occupancy(3, 3, 1, "checker"))
    assert nonmanifold_vertices(F) == 0  # edge contacts only (the edge ends are fans)


def test_cube_grid_shifted_copies():
    t = build_case("cube_grid:nx=2,ny=2,nz=2,op=union,shift=1").tree
    assert isinstance(t, Union) and [p.name for p in primitives(t)] == ["grid", "grid_copy"]
    g, c = primitives(t)
    assert np.array_equal(c.V - g.V, np.broadcast_to([1.0, 0, 0], g.V.shape))
    t = build_case("cube_grid:nx=2,ny=2,nz=2,op=difference,shift=0.5,axis=xyz,flip=1").tree
    assert isinstance(t, Difference) and isinstance(t.children[1], Complement)


def test_open_combinatorially():
    V, F = shapes.uv_sphere((0, 0, 0), 1.0, 16, 8)
    V2, F2 = open_combinatorially(V, F, 0.1, np.random.default_rng(0))
    k = len(V2) - len(V)
    assert k > 5 and len(F2) == len(F) + k and np.array_equal(V2[:len(V)], V)
    r = inspect_mesh(V2, F2)
    assert r.boundary_edges == 3 * k and r.degenerate_faces == 0  # combinatorially open
    assert np.isclose(r.volume, inspect_mesh(V, F).volume, rtol=0, atol=1e-12)
    # geometrically closed: every new vertex is exactly the midpoint of an original edge
    E = {tuple(sorted(e)) for f in F for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    for m in V2[len(V):]:
        assert any(all(Fraction(a) + Fraction(b) == 2 * Fraction(c)
                       for a, b, c in zip(V[i], V[j], m)) for i, j in E)
    # the opened case: both operands opened, reference without
    opened = primitives(build_case("opened:model=sphere").tree)
    ref = primitives(build_case("opened:model=sphere,reference=1").tree)
    for p, q in zip(opened, ref):
        assert inspect_mesh(p.V, p.F).boundary_edges > 0
        assert np.array_equal(p.V[:len(q.V)], q.V)
        assert_valid_primitive(q)


def test_inject_zero_area():
    V, F = shapes.icosphere(subdivisions=2)
    V2, F2 = inject_zero_area(V, F, 12, np.random.default_rng(3))
    k = len(V2) - len(V)
    assert k == 12 and len(F2) == len(F) + 2 * k
    r = inspect_mesh(V2, F2)
    assert r.closed and r.oriented and r.manifold and r.degenerate_faces == 0
    assert np.isclose(r.volume, inspect_mesh(V, F).volume, rtol=0, atol=1e-12)
    zero = [f for f in F2 if f.max() >= len(V) and
            # exactly collinear: cross product of the exact rationals is zero
            all(x == 0 for x in _cross_exact(*(V2[i] for i in f)))]
    assert len(zero) == k
    inst = build_case("zero_area:model=sphere,count=10")
    for p in primitives(inst.tree):
        assert_valid_primitive(p, nondegenerate=False)
        assert (triangle_areas(p.V, p.F) < 1e-15).sum() >= 10


def _cross_exact(a, b, c):
    u = [Fraction(x) - Fraction(y) for x, y in zip(b, a)]
    v = [Fraction(x) - Fraction(y) for x, y in zip(c, a)]
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def test_rotated_copy_and_components():
    V, F = shapes.torus((1, 2, 3), 1.0, 0.3, 12, 6)
    W, G = rotated_copy(V, F, 1.0)
    assert np.array_equal(F, G) and not np.array_equal(V, W)
    assert np.allclose(np.linalg.norm(W - W.mean(0), axis=1), np.linalg.norm(V - V.mean(0), axis=1))
    shell = primitives(build_case("hollow_sphere:op=none").tree)[0]
    assert_valid_primitive(shell)
    assert np.isclose(inspect_mesh(shell.V, shell.F).volume, 4 / 3 * np.pi * (1 - 0.6 ** 3),
                      rtol=0.05)
    parts, bar = primitives(build_case("disjoint:n=3").tree)
    assert_valid_primitive(parts) and assert_valid_primitive(bar)
    Vd, Fd = disjoint_components([shapes.box(), shapes.box((2, 2, 2), (3, 3, 3))])
    assert len(Fd) == 24 and inspect_mesh(Vd, Fd).closed


# ---------------------------------------------------------------- decimated models
def test_decimation_keeps_a_valid_operand_and_is_cached(tmp_path):
    pytest.importorskip("pymeshlab")
    from csgbench.cases import shapes
    from csgbench.cases.decimate import decimated_model
    from csgbench.harness.mesh import inspect_mesh
    V, F = shapes.uv_sphere((0, 0, 0), 1.0, 48, 24)
    src = tmp_path / "ball.obj"
    src.write_text("".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in V)
                   + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in F))
    V2, F2 = decimated_model(src, 300, tmp_path / "cache")
    rep = inspect_mesh(V2, F2)
    assert rep.closed and rep.oriented and rep.volume > 3.0 and len(F2) <= 310
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 1
    V3, F3 = decimated_model(src, 300, tmp_path / "cache")   # from the cache
    assert np.array_equal(V2, V3) and np.array_equal(F2, F3)


def test_decimation_refuses_an_open_result():
    from csgbench.cases.decimate import DecimationError, check_operand
    from csgbench.cases import shapes
    V, F = shapes.box((0, 0, 0), (1, 1, 1))
    with pytest.raises(DecimationError, match="not closed"):
        check_operand(V, F[:-1])


def test_decimation_refuses_what_the_given_self_intersection_test_finds():
    from csgbench.cases.decimate import DecimationError, check_operand
    from csgbench.cases import shapes
    V, F = shapes.box((0, 0, 0), (1, 1, 1))
    check_operand(V, F, lambda name, V, F: None)
    with pytest.raises(DecimationError, match="faces 1 and 7 intersect"):
        check_operand(V, F, lambda name, V, F: "self-intersecting (faces 1 and 7 intersect)")


def test_midpoint_subdivision_keeps_the_surface():
    from csgbench.cases.subdivide import subdivide_midpoint
    from csgbench.harness.mesh import inspect_mesh
    V, F = shapes.icosphere((0, 0, 0), 1.0, 2)
    V2, F2 = subdivide_midpoint(V, F, 2)
    assert len(F2) == 16 * len(F)
    a, b = inspect_mesh(V, F), inspect_mesh(V2, F2)
    assert b.closed and b.oriented and abs(b.volume - a.volume) <= 1e-12 * a.volume
    assert np.array_equal(V2[:len(V)], V)          # old vertices kept, bit for bit


def test_pair_and_equivalent_take_subdivisions():
    inst = build_case("equivalent:model=icosphere,subdiv=1")
    V, F = inst.exact_result
    assert len(F) == 4 * len(shapes.icosphere((0, 0, 0), 1.0, 3)[1])
    with pytest.raises(ValueError, match="subdiv"):
        build_case("pair:a=sphere,b=torus,subdiv=7")
