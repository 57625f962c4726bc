"""The readers of the user's mesh files: one line naming the file and the defect."""
import struct

import numpy as np
import pytest

from csgbench.cases.mesh_files import read_mesh_file
from csgbench.harness.input_checks import InputFileError

CUBE_OBJ_V = "\n".join(f"v {x} {y} {z}" for x in (0, 1) for y in (0, 1) for z in (0, 1))


def _obj(tmp_path, faces, name="m.obj"):
    p = tmp_path / name
    p.write_text(CUBE_OBJ_V + "\n" + "\n".join(faces) + "\n")
    return p


def _fails(path, *words):
    with pytest.raises(InputFileError) as e:
        read_mesh_file(path)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"mesh file {str(path)!r}: "), msg
    for w in words:
        assert w in msg, msg
    return msg


def test_obj_indices_one_based_negative_relative(tmp_path):
    V, F = read_mesh_file(_obj(tmp_path, ["f 1 2 3", "f -1 -2 -3", "f 1/1/1 2//2 3 4"]))
    assert V.shape == (8, 3)
    assert F.tolist() == [[0, 1, 2], [7, 6, 5], [0, 1, 2], [0, 2, 3]]


def test_obj_index_errors(tmp_path):
    _fails(_obj(tmp_path, ["f 1 2 3", "f 1 2 99"]), "beyond the 8 vertices", "largest 99")
    _fails(_obj(tmp_path, ["f 0 1 2"]), "line 9: index 0 (OBJ indices start at 1)")
    _fails(_obj(tmp_path, ["f -1 -2 -30"]), "negative index -30 before the first vertex")
    _fails(_obj(tmp_path, ["f 1 2 x"]), "line 9: face vertex 'x' is not an index")
    _fails(_obj(tmp_path, ["f 1 2"]), "at least three vertices")


def test_empty_and_vertices_only(tmp_path):
    (tmp_path / "e.obj").write_text("")
    _fails(tmp_path / "e.obj", "no vertices")
    _fails(_obj(tmp_path, []), "no triangles (8 vertices only)")


def test_stl_garbage_and_truncated(tmp_path):
    (tmp_path / "g.stl").write_bytes(b"\x00\xffgarbage" * 3)
    _fails(tmp_path / "g.stl", "not an STL file: 27 bytes")
    good = b"\0" * 80 + struct.pack("<I", 2) + b"\0" * 100
    (tmp_path / "ok.stl").write_bytes(good)
    V, F = read_mesh_file(tmp_path / "ok.stl")
    assert F.shape == (2, 3)
    (tmp_path / "t.stl").write_bytes(good[:-30])
    _fails(tmp_path / "t.stl", "declares 2 triangles (184 bytes) but has 154 bytes")
    (tmp_path / "a.stl").write_text("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                                    "vertex 1 0 0\nendloop\nendfacet\nendsolid\n")
    _fails(tmp_path / "a.stl", "a facet with 2 vertices")


def test_off_counts_must_match(tmp_path):
    body = ["0 0 0", "1 0 0", "0 1 0", "0 0 1", "3 0 2 1", "3 0 1 3", "3 0 3 2", "3 1 2 3"]
    (tmp_path / "ok.off").write_text("OFF\n4 4 6\n" + "\n".join(body) + "\n")
    V, F = read_mesh_file(tmp_path / "ok.off")
    assert V.shape == (4, 3) and F.shape == (4, 3)
    (tmp_path / "more.off").write_text("OFF\n4 6 6\n" + "\n".join(body) + "\n")
    _fails(tmp_path / "more.off", "declares 6 faces but the file ends after 4")
    (tmp_path / "less.off").write_text("OFF\n4 3 6\n" + "\n".join(body) + "\n")
    _fails(tmp_path / "less.off", "line 10: data after the 4 vertices and 3 faces")
    (tmp_path / "bad.off").write_text("OFF\n4 4 6\n" + "\n".join(body[:4] + ["3 0 2 9"] + body[5:]))
    _fails(tmp_path / "bad.off", "face index 9 out of range 0..3")


def test_ply_and_odd_paths(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box()
    d = tmp_path / "dossier à espaces"
    d.mkdir()
    box.export(d / "boîte 1.ply")
    V, F = read_mesh_file(d / "boîte 1.ply")
    assert len(F) == 12 and np.isclose(abs(trimesh.Trimesh(V, F).volume), 1.0)
    (tmp_path / "junk.ply").write_bytes(b"ply\nformat nonsense\n\xff\xfe")
    msg = _fails(tmp_path / "junk.ply", "cannot be read as PLY")
    assert "Traceback" not in msg
    _fails(tmp_path / "missing.obj", "not found")
