"""The double-precision Hausdorff distance against analytic values and MeshLab's."""
import numpy as np
import pytest
import trimesh

from csgbench.harness.hausdorff import hausdorff, hausdorff_pymeshlab


def test_translated_copy_is_at_the_translation_distance():
    m = trimesh.creation.icosphere(2)
    d = hausdorff(m.vertices, m.faces, m.vertices + [0.3, 0, 0], m.faces)
    assert d == pytest.approx(0.3, rel=1e-12)


def test_same_surface_differently_triangulated_is_at_zero():
    # a unit square split along either diagonal, closed into a box
    box = trimesh.creation.box()
    sub = box.subdivide()
    assert hausdorff(box.vertices, box.faces, sub.vertices, sub.faces) < 1e-15


def test_empty_meshes():
    m = trimesh.creation.box()
    E = np.zeros((0, 3))
    Fe = np.zeros((0, 3), int)
    assert hausdorff(E, Fe, E, Fe) == 0.0
    assert hausdorff(m.vertices, m.faces, E, Fe) == float("inf")


def test_agrees_with_meshlab_at_single_precision():
    pytest.importorskip("pymeshlab")
    a, b = trimesh.creation.icosphere(3), trimesh.creation.icosphere(2)
    d = hausdorff(a.vertices, a.faces, b.vertices, b.faces)
    assert d == pytest.approx(hausdorff_pymeshlab(a.vertices, a.faces, b.vertices, b.faces), rel=1e-5)


def test_no_closest_triangle_is_missed_on_mixed_sizes():
    # a fine sphere beside coarse box faces: triangles of very different sizes, against a
    # brute-force distance to every triangle
    from csgbench.harness.hausdorff import _point_triangle_distance, point_mesh_distance
    s = trimesh.creation.uv_sphere(radius=1.0, count=[40, 20])
    b = trimesh.creation.box(extents=[1.7, 1.7, 1.9])
    b.apply_translation([0.4, 0.1, 0.3])
    m = trimesh.util.concatenate([s, b])
    P = np.random.default_rng(0).uniform(-2, 2, size=(300, 3))
    got = point_mesh_distance(P, m.vertices, m.faces)
    V, F = m.vertices, m.faces
    brute = np.array([_point_triangle_distance(np.repeat(p[None], len(F), 0), V[F[:, 0]],
                                               V[F[:, 1]], V[F[:, 2]]).min() for p in P])
    # long triangles are split before the search: the same surface, new midpoints rounded
    assert np.allclose(got, brute, rtol=1e-12, atol=1e-15)


def test_points_on_slivers_are_on_the_surface():
    """Exact evaluators output slivers (nearly collinear corners): points on them must be at
    distance ~0, not at the error of cancelling products (1e-9 of the box, a false fail)."""
    from csgbench.harness.hausdorff import _point_triangle_distance
    rng = np.random.default_rng(3)
    n = 5000
    a, c = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    b = a + (c - a) * rng.random(n)[:, None] + rng.normal(size=(n, 3)) * 1e-8
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    q = a + u[:, None] * (b - a) + v[:, None] * (c - a)
    assert _point_triangle_distance(q, a, b, c).max() < 1e-9
    # and off the surface the distance is the exact one (a point above a plain triangle)
    A, B, C = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[0.0, 1, 0]])
    assert _point_triangle_distance(np.array([[0.25, 0.25, 2.0]]), A, B, C)[0] == 2.0
    assert np.isclose(_point_triangle_distance(np.array([[2.0, 0, 0]]), A, B, C)[0], 1.0)


def test_two_triangulations_of_a_face_with_a_near_collinear_point_coincide():
    from csgbench.harness.hausdorff import hausdorff
    # a quad split two ways, one corner almost on the diagonal's line: a sliver either way
    V = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 1e-9, 0], [1.0, 1.0, 0]])
    F1 = np.array([[0, 1, 2], [0, 2, 3]])
    F2 = np.array([[0, 1, 3], [1, 2, 3]])
    assert hausdorff(V, F1, V, F2, n_face_samples=4000) < 1e-15


def test_a_triangle_collinear_in_extended_precision_has_its_edges_distance():
    """A needle whose double normal is nonzero but whose extended-precision one vanishes gave
    0 / 0 as its plane distance and a NaN Hausdorff distance (seen: an identity law's output,
    a sliver of two rotated boxes; this is its triangle and sample point)."""
    from csgbench.harness.hausdorff import _point_triangle_distance
    a = np.array([[0.7096865980678824, -0.06899993700065199, -0.7230725698135295]])
    b = np.array([[0.598456644581359, -0.3974862460695667, -0.8657247419023811]])
    c = np.array([[0.6540716213246207, -0.23324309153510933, -0.7943986558579553]])
    p = np.array([[0.6343302876985194, 0.11140400088488986, -0.09394331166327993]])
    d = _point_triangle_distance(p, a, b, c)
    assert np.isfinite(d).all()
    edges = min(_point_triangle_distance(p, x, y, y)[0] for x, y in ((a, b), (b, c), (c, a)))
    assert np.isclose(d[0], edges, rtol=1e-12)
