"""Tests of csgbench.harness.complements: the rewritten tree denotes the same set, checked by point
membership against random axis-aligned boxes (a tiny evaluator written here)."""
from __future__ import annotations

import numpy as np
import pytest

from csgbench.harness.complements import eliminate_complements, has_complement, is_unbounded
from csgbench.harness.evaluator import Unsupported
from csgbench.harness.tree import (Complement, Difference, Intersection, Primitive, Union, format_tree,
                          iter_nodes, parse_tree)


# ---------------------------------------------------------------- a point-membership evaluator
def member(tree, boxes, P):
    """Membership of points ``P`` (#P by 3) in ``tree`` whose leaves name boxes (lo, hi)."""
    if isinstance(tree, Primitive):
        lo, hi = boxes[tree.name]
        return np.all((P > lo) & (P < hi), axis=1)
    if isinstance(tree, Complement):
        return ~member(tree.child, boxes, P)
    vals = [member(c, boxes, P) for c in tree.children]
    if isinstance(tree, Union):
        return np.logical_or.reduce(vals)
    if isinstance(tree, Intersection):
        return np.logical_and.reduce(vals)
    if isinstance(tree, Difference):
        return vals[0] & ~np.logical_or.reduce(vals[1:]) if len(vals) > 1 else vals[0]
    raise TypeError(tree)


def random_boxes(rng, names):
    out = {}
    for n in names:
        lo = rng.uniform(-1, 0.5, 3)
        out[n] = (lo, lo + rng.uniform(0.2, 1.2, 3))
    return out


def random_tree(rng, names, depth):
    if depth == 0 or rng.random() < 0.25:
        node = Primitive(str(rng.choice(names)))
    else:
        kind = rng.choice(["union", "inter", "diff"])
        k = int(rng.integers(1, 4))
        kids = [random_tree(rng, names, depth - 1) for _ in range(k)]
        node = {"union": Union, "inter": Intersection, "diff": Difference}[kind](*kids)
    # complements anywhere, sometimes doubled
    while rng.random() < 0.3:
        node = Complement(node)
    return node


NAMES = ["a", "b", "c", "d"]
FAR = np.array([[100.0, -100.0, 50.0]])  # outside every box


@pytest.mark.parametrize("seed", range(400))
def test_random_trees_same_set(seed):
    rng = np.random.default_rng(seed)
    tree = random_tree(rng, NAMES, depth=int(rng.integers(1, 5)))
    boxes = random_boxes(rng, NAMES)
    P = rng.uniform(-1.2, 1.9, (3000, 3))
    # is_unbounded agrees with membership of a point outside every primitive: exactly the
    # Boolean function at "all outside".
    assert is_unbounded(tree) == bool(member(tree, boxes, FAR)[0])
    if is_unbounded(tree):
        with pytest.raises(Unsupported):
            eliminate_complements(tree)
        return
    out = eliminate_complements(tree)
    assert not has_complement(out), format_tree(out)
    assert not is_unbounded(out)
    np.testing.assert_array_equal(member(out, boxes, P), member(tree, boxes, P),
                                  err_msg=f"{format_tree(tree)} -> {format_tree(out)}")
    # The leaves are the original primitive objects (their meshes are not copied).
    orig = {id(p) for p in iter_nodes(tree) if isinstance(p, Primitive)}
    assert {id(p) for p in iter_nodes(out) if isinstance(p, Primitive)} <= orig


def test_enough_random_trees_exercise_both_paths():
    # Guard against a generator that never produces one of the two outcomes.
    kinds = set()
    for seed in range(400):
        rng = np.random.default_rng(seed)
        t = random_tree(rng, NAMES, depth=int(rng.integers(1, 5)))
        kinds.add((has_complement(t), is_unbounded(t)))
    assert kinds == {(False, False), (True, False), (True, True)}


@pytest.mark.parametrize("text, expect", [
    ("a * ~b", "a - b"),
    ("a * ~b * ~c", "a - b - c"),
    ("~b * a * c * ~d", "a * c - b - d"),
    ("a - ~b", "a * b"),
    ("a - ~b - c", "a * b - c"),
    ("~~a", "a"),
    ("a * ~(b + c)", "a - (b + c)"),
    ("a * ~(b * c)", "a - b * c"),
    ("a * ~(b - c)", "a - (b - c)"),
    ("a * ~(~b + ~c)", "a * b * c"),
    ("a * (b + ~c)", "a - (c - b)"),
])
def test_rules(text, expect):
    out = eliminate_complements(parse_tree(text))
    assert format_tree(out) == expect


def test_no_complement_is_identity():
    t = parse_tree("(a + b) - c * d")
    assert eliminate_complements(t) is t


@pytest.mark.parametrize("text", ["a + ~b", "~a", "~(a * b)", "~a * ~b", "~a - b", "a + ~a",
                                  "(~a + b) * ~c"])
def test_unbounded_raises_naming_node(text):
    t = parse_tree(text)
    assert is_unbounded(t)
    with pytest.raises(Unsupported, match="unbounded") as exc:
        eliminate_complements(t)
    assert "complement node `~" in str(exc.value)


@pytest.mark.parametrize("text, unb", [
    ("a", False), ("~a", True), ("a + b", False), ("a + ~b", True), ("~a * ~b", True),
    ("~a * b", False), ("~a - b", True), ("~a - ~b", False), ("a - b", False),
    ("~~a", False), ("~(a - b)", True),
])
def test_is_unbounded_table(text, unb):
    assert is_unbounded(parse_tree(text)) is unb
