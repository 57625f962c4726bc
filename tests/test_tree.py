"""The CSG tree model and its text form."""
import numpy as np
import pytest

from csgbench.harness.tree import (Complement, Difference, Intersection, Primitive, TreeSyntaxError, Union,
                          bind, format_tree, parse_tree, primitives, structure)

ROUND_TRIP = [
    "ring - (s0 + s1 + s2)", "a - b - c", "(a - b) - c", "a + b * c", "(a + b) * c",
    "~(a + b) * ~c", "a - b + c - d", "(a.obj + b.off) - c.stl", "stanford-bunny.obj * x",
    "'we ird name' + a", "~~a", "a * (b * c)", "a - (b - c)", "~(a - b)", "(a + b) + c",
]


@pytest.mark.parametrize("text", ROUND_TRIP)
def test_text_form_round_trips(text):
    tree = parse_tree(text)
    assert parse_tree(format_tree(tree)) == tree


def test_precedence_and_nary_chains():
    assert parse_tree("a + b + c") == Union(Primitive("a"), Primitive("b"), Primitive("c"))
    assert parse_tree("a - b - c") == Difference(Primitive("a"), Primitive("b"), Primitive("c"))
    assert parse_tree("a + b * c") == Union(Primitive("a"), Intersection(Primitive("b"), Primitive("c")))
    assert parse_tree("a - b + c") == Union(Difference(Primitive("a"), Primitive("b")), Primitive("c"))
    assert parse_tree("~a * b") == Intersection(Complement(Primitive("a")), Primitive("b"))
    # parenthesised chains stay separate nodes
    assert structure(parse_tree("(a - b) - c")) == ("Difference", (("Difference", ("a", "b")), "c"))


def test_hyphen_inside_a_name_is_part_of_it():
    assert [p.name for p in primitives(parse_tree("stanford-bunny.obj - cow.obj"))] == \
        ["stanford-bunny.obj", "cow.obj"]


@pytest.mark.parametrize("bad", ["a +", "(a + b", "a b", "+ a", "a + )", "'open"])
def test_syntax_errors_say_where(bad):
    with pytest.raises(TreeSyntaxError, match="column|quote"):
        parse_tree(bad)


def test_bind_attaches_meshes_and_names_the_missing_one():
    V = np.eye(3)
    F = np.array([[0, 1, 2]])
    t = bind(parse_tree("a + b"), {"a": (V, F), "b": (V + 1, F)})
    assert np.array_equal(primitives(t)[1].V, V + 1)
    with pytest.raises(KeyError, match="'c'"):
        bind(parse_tree("a + c"), {"a": (V, F)})


def test_equality_compares_meshes():
    V = np.eye(3)
    F = np.array([[0, 1, 2]])
    assert Primitive("a", V, F) == Primitive("a", V.copy(), F.copy())
    assert Primitive("a", V, F) != Primitive("a", V + 1, F)
