"""Our parser of OpenSCAD's flattened CSG format and the tree it becomes (no openscad needed)."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

from csgbench.cases.openscad.convert import CsgError, to_tree
from csgbench.cases.openscad.parse import CsgSyntaxError, format_node, parse_csg
from csgbench.harness.mesh import signed_volume
from csgbench.harness.tree import Complement, Difference, Intersection, Primitive, Union, primitives

EVERY_NODE = textwrap.dedent("""\
    // a comment
    group() {
    \tdifference() {
    \t\tunion() {
    \t\t\tcube(size = [2, 3, 4], center = false);
    \t\t\tmultmatrix([[1, 0, 0, 10], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) {
    \t\t\t\tsphere($fn = 8, $fa = 12, $fs = 2, r = 1.5);
    \t\t\t}
    \t\t}
    \t\tcolor([1, 0, 0, 1]) {
    \t\t\trender(convexity = 2) {
    \t\t\t\tcylinder($fn = 0, $fa = 12, $fs = 2, h = 10, r1 = 1, r2 = 0.5, center = true);
    \t\t\t}
    \t\t}
    \t}
    \tintersection() {
    \t\tcube(size = [1, 1, 1], center = true);
    \t\tpolyhedron(points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], convexity = 1);
    \t}
    \t%cube(size = [9, 9, 9]);
    \t*sphere(r = 3);
    \tgroup();
    }
    """)


def test_parser_reads_every_node_kind_with_its_arguments():
    (root,) = parse_csg(EVERY_NODE)
    assert root.name == "group" and root.line == 2 and root.column == 1
    diff, inter, background, disabled, empty = root.children
    assert (diff.name, inter.name, empty.name) == ("difference", "intersection", "group")
    assert (background.modifier, disabled.modifier) == ("%", "*")
    union, color = diff.children
    cube, mm = union.children
    assert cube.arg("size") == [2.0, 3.0, 4.0] and cube.arg("center") is False
    assert mm.arg("m", position=0)[0] == [1.0, 0.0, 0.0, 10.0]
    sphere = mm.children[0]
    assert sphere.arg("$fn") == 8.0 and sphere.arg("r") == 1.5
    cyl = color.children[0].children[0]
    assert (cyl.name, cyl.arg("r2"), cyl.arg("center")) == ("cylinder", 0.5, True)
    assert color.arg("c", position=0) == [1.0, 0.0, 0.0, 1.0]
    poly = inter.children[1]
    assert len(poly.arg("points")) == 4 and poly.arg("faces")[1] == [0.0, 3.0, 1.0]


def test_every_node_kind_becomes_the_tree_openscad_means():
    conv = to_tree(parse_csg(EVERY_NODE), ".", render=False)
    tree = conv.tree
    # the background (%), disabled (*) and empty group() are not part of the object
    assert isinstance(tree, Union) and len(tree.children) == 2
    diff, inter = tree.children
    assert isinstance(diff, Difference) and isinstance(inter, Intersection)
    assert isinstance(diff.children[0], Union)
    names = [p.name for p in primitives(tree)]
    assert names == ["cube", "sphere", "cylinder", "cube@2", "polyhedron"]
    cube, sphere, cyl, cube2, poly = primitives(tree)
    assert signed_volume(cube.V, cube.F) == pytest.approx(24.0)
    np.testing.assert_allclose(cube.V.min(0), [0, 0, 0])
    np.testing.assert_allclose(cube2.V.min(0), [-0.5, -0.5, -0.5])
    # multmatrix moved the sphere by 10 in x; $fn=8 gives 4 rings of 8 points
    assert len(sphere.V) == 32 and sphere.V[:, 0].mean() == pytest.approx(10.0)
    # the centred cone spans z in [-5, 5]
    assert cyl.V[:, 2].min() == -5.0 and cyl.V[:, 2].max() == 5.0
    # OpenSCAD's polyhedron faces are clockwise from outside: this tetrahedron faces outward
    assert signed_volume(poly.V, poly.F) == pytest.approx(1 / 6)
    assert conv.n_rendered == 0 and conv.n_inverted == 0


def test_an_inside_out_polyhedron_is_the_complement_of_its_reversed_mesh():
    text = ("difference() { cube(size = [3, 3, 3]); polyhedron(points = [[0, 0, 0], [1, 0, 0], "
            "[0, 1, 0], [0, 0, 1]], faces = [[2, 1, 0], [1, 3, 0], [3, 2, 0], [2, 3, 1]]); }")
    conv = to_tree(parse_csg(text), ".", render=False)
    assert conv.n_inverted == 1
    sub = conv.tree.children[1]
    assert isinstance(sub, Complement) and isinstance(sub.child, Primitive)
    assert signed_volume(sub.child.V, sub.child.F) == pytest.approx(1 / 6)


def test_a_mirroring_matrix_keeps_leaves_facing_outward():
    text = "multmatrix([[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) { cube(size = 2); }"
    (leaf,) = primitives(to_tree(parse_csg(text), ".", render=False).tree)
    assert signed_volume(leaf.V, leaf.F) == pytest.approx(8.0)
    assert leaf.V[:, 0].max() == 0.0


def test_nodes_we_do_not_read_need_openscad():
    text = "hull() {\n  cube(size = 1);\n  sphere(r = 2);\n}"
    with pytest.raises(CsgError, match=r"hull at line 1, column 1 needs the openscad program"):
        to_tree(parse_csg(text), ".", render=False)


def test_a_subtree_is_written_back_as_it_was_read():
    text = "linear_extrude(height = 10, center = false, scale = [1, 1], $fn = 0) {\n\tsquare(size = [0.866025, 2], center = false);\n}"
    (node,) = parse_csg(text)
    assert format_node(node) == text
    again = parse_csg(format_node(node))[0]
    assert again.children[0].arg("size") == [0.866025, 2.0]


@pytest.mark.parametrize("text, where, what", [
    ("group() {\n  cube(size = 1);\n", "line 3, column 1", "expected '}'"),
    ("cube(size = [1, 2, 3);", "line 1, column 21", "expected ',' or ']'"),
    ("union() {\n  cube(size = 1)\n  sphere(r = 1);\n}", "line 3, column 3", "expected ';' or '{'"),
    ("union() {\n  cube(size = 1);\n  = 3;\n}", "line 3, column 3", "expected a module name"),
    ("cube(size = 1 2);", "line 1, column 15", "expected ',' or ')'"),
    ("cube(size = @);", "line 1, column 13", "unexpected character '@'"),
    ("sphere(r = \"a);", "line 1, column 12", "unexpected character"),
    ("cube(size = -true);", "line 1, column 13", "not a number"),
    ("/* open comment\ncube(size = 1);", "line 1, column 1", "unclosed comment"),
])
def test_malformed_text_is_refused_naming_the_line_and_column(text, where, what):
    with pytest.raises(CsgSyntaxError) as err:
        parse_csg(text, "scene.csg")
    msg = str(err.value)
    assert msg.startswith(f"scene.csg: {where}:"), msg
    assert what in msg, msg


@pytest.mark.parametrize("text, what", [
    ("multmatrix([[1, 0], [0, 1]]) { cube(size = 1); }", "multmatrix at line 1, column 1: .* is not a 4x4"),
    ("polyhedron(points = [[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces = [[0, 1, 7]]);",
     "polyhedron at line 1, column 1: a face names point 7, it has 3 points"),
    ("sphere(r = \"big\");", "sphere at line 1, column 1: r = 'big' is not a number"),
])
def test_nodes_with_bad_arguments_are_refused_naming_the_node_and_line(text, what):
    with pytest.raises(CsgError, match=what):
        to_tree(parse_csg(text), ".", render=False)
