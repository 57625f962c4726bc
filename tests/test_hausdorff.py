"""The double-precision Hausdorff distance against analytic values and MeshLab's."""
import numpy as np
import pytest
import trimesh

from harness.hausdorff import hausdorff, hausdorff_pymeshlab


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
