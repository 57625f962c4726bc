"""Mesh checks and the validation of primitives."""
import numpy as np
import pytest

from csgbench.harness.evaluator import Capabilities
from csgbench.harness.input_checks import check_primitive
from csgbench.harness.mesh import inspect_mesh, signed_volume


def _defect(index, name, V, F, **caps):
    d = check_primitive(index, name, V, F, Capabilities(**caps))
    return None if d is None else d.message

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                   [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def test_cube_is_closed_oriented_manifold_with_unit_volume():
    rep = inspect_mesh(CUBE_V, CUBE_F)
    assert rep.closed and rep.oriented and rep.manifold
    assert rep.volume == pytest.approx(1.0, abs=1e-15)


def test_open_mesh_counts_boundary_edges():
    rep = inspect_mesh(CUBE_V, CUBE_F[1:])
    assert not rep.closed and rep.boundary_edges == 3
    assert _defect(3, "cow", CUBE_V, CUBE_F[1:]) == "primitive 3 'cow': not closed, 3 boundary edges"


def test_flipped_face_is_inconsistent_orientation():
    F = CUBE_F.copy()
    F[0] = F[0][::-1]
    rep = inspect_mesh(CUBE_V, F)
    assert rep.closed and not rep.oriented
    assert "inconsistently oriented" in _defect(0, "c", CUBE_V, F)


def test_inside_out_is_refused_unless_allowed():
    F = CUBE_F[:, ::-1]
    assert signed_volume(CUBE_V, F) == pytest.approx(-1.0)
    assert "inside-out" in _defect(1, "c", CUBE_V, F)
    assert _defect(1, "c", CUBE_V, F, unbounded_input=True) is None


def test_non_finite_and_out_of_range():
    V = CUBE_V.copy()
    V[2, 1] = np.nan
    assert "non-finite" in _defect(0, "c", V, CUBE_F)
    F = CUBE_F.copy()
    F[0, 0] = 8
    assert "out of range" in _defect(0, "c", CUBE_V, F)


def test_two_cubes_sharing_an_edge_are_closed_but_not_manifold():
    V2 = np.concatenate([CUBE_V, CUBE_V + [1, 1, 0]])
    F2 = np.concatenate([CUBE_F, CUBE_F + 8])
    # merge the shared edge: vertices (1,1,0),(1,1,1) of cube 1 are (0,0,0),(0,0,1) of cube 2
    remap = np.arange(16)
    remap[8], remap[12] = 2, 6
    rep = inspect_mesh(V2, remap[F2])
    assert rep.closed and rep.oriented and not rep.manifold and rep.nonmanifold_edges == 1
