"""csgbench.harness.program: the one rule for which leaves are the same primitive, the flattened tree,
and that every evaluator, the record and the cases follow it."""
from __future__ import annotations

import pickle

import numpy as np
import pytest

from csgbench.cases import build_case, shapes
from csgbench.harness.exact_match import same_triangles
from csgbench.harness.program import (OP_COMPLEMENT, OP_DIFFERENCE, OP_INTERSECTION, OP_PUSH, OP_UNION,
                             compile_program, count_primitives, distinct_primitives,
                             same_primitive)
from csgbench.harness.registry import evaluator_names, get_evaluator
from csgbench.harness.tree import (Complement, Difference, Intersection, Primitive, Union, bind,
                          parse_tree, primitives)
from csgbench.harness.treeio import load_tree, save_tree


def _box(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0)):
    return shapes.box(lo, hi)


# ---------------------------------------------------------------- the rule
def test_same_object_twice_is_one_primitive():
    a = Primitive("a", *_box())
    assert count_primitives(Union(a, a)) == 1


def test_leaves_made_from_one_mesh_are_one_primitive_whatever_their_names():
    V, F = _box()
    a, b = Primitive("a", V, F), Primitive("b", V, F)
    assert a.V is V and a.F is F  # already float64 / int64 rows: kept, not re-viewed
    assert same_primitive(a, b)
    assert count_primitives(Intersection(a, b)) == 1


def test_a_copy_is_a_second_primitive_even_with_the_same_name():
    V, F = _box()
    a, copy = Primitive("a", V, F), Primitive("a", V.copy(), F.copy())
    assert a == copy                      # structurally equal ...
    assert not same_primitive(a, copy)    # ... but another mesh: an equivalent operand
    prims, index = distinct_primitives(Union(a, Difference(copy, a)))
    assert [p is a for p in prims] == [True, False]
    assert index[id(a)] == 0 and index[id(copy)] == 1


def test_meshes_sharing_only_faces_are_distinct():
    V, F = _box()
    a, b = Primitive("a", V, F), Primitive("b", V + 2.0, F)
    assert count_primitives(Union(a, b)) == 2


def test_bind_gives_a_name_one_object():
    t = bind(parse_tree("A + A * B"), {"A": _box(), "B": _box((0.5,) * 3, (2.0,) * 3)})
    leaves = primitives(t)
    assert leaves[0] is leaves[1] and count_primitives(t) == 2


def test_pickle_and_treeio_keep_the_primitives(tmp_path):
    V, F = _box()
    a, b, copy = Primitive("a", V, F), Primitive("b", V, F), Primitive("c", V.copy(), F.copy())
    tree = Union(a, b, Complement(copy))
    assert count_primitives(pickle.loads(pickle.dumps(tree))) == 2
    save_tree(tmp_path / "t.npz", tree)
    back = load_tree(tmp_path / "t.npz")
    assert count_primitives(back) == 2
    assert [p.name for p in distinct_primitives(back)[0]] == ["a", "c"]


def test_two_distinct_primitives_of_one_name_cannot_be_saved(tmp_path):
    V, F = _box()
    with pytest.raises(ValueError, match="both named 'a'"):
        save_tree(tmp_path / "t.npz", Union(Primitive("a", V, F), Primitive("a", V.copy(), F)))


# ---------------------------------------------------------------- the program
def test_program_postfix_and_shared_primitive():
    A, B = Primitive("A", *_box()), Primitive("B", *_box((0.5,) * 3, (2.0,) * 3))
    prog = compile_program(Union(A, Difference(B, A), Complement(B), Intersection(A)))
    assert prog.names == ["A", "B"]
    assert prog.ops == [(OP_PUSH, 0), (OP_PUSH, 1), (OP_PUSH, 0), (OP_DIFFERENCE, 2),
                        (OP_PUSH, 1), (OP_COMPLEMENT, 0), (OP_PUSH, 0), (OP_UNION, 4)]
    assert prog.ops_array().shape == (8, 2) and prog.ops_array().dtype == np.int64
    assert prog.index(A) == 0 and prog.n_faces == 24
    assert OP_INTERSECTION not in [op for op, _ in prog.ops]  # a one-operand node emits nothing


def test_program_of_a_deep_tree_needs_no_recursion():
    a = Primitive("a", *_box())
    t = a
    for _ in range(5000):
        t = Union(t, a)
    prog = compile_program(t)
    assert len(prog.primitives) == 1 and len(prog.ops) == 10001


def test_program_refuses_an_unbound_leaf_naming_it():
    with pytest.raises(ValueError, match="primitive 1 'B' has no mesh"):
        compile_program(Union(Primitive("A", *_box()), Primitive("B")))


# ---------------------------------------------------------------- every evaluator
def _available():
    out = []
    for name in evaluator_names():
        ev = get_evaluator(name)
        try:
            ev.check_available()
        except Exception:
            continue
        out.append(name)
    return out


@pytest.mark.parametrize("name", _available())
def test_every_evaluator_is_given_the_rules_primitives(name):
    """A mesh used by two leaves of different names (the old baseline rule saw two primitives)
    and a copy with the same name (the old baseline rule saw one): two primitives for all."""
    ev = get_evaluator(name)
    V, F = shapes.icosphere((0.0, 0.0, 0.0), 1.0, 1)
    A = Primitive("A", V, F)
    A_again = Primitive("A_again", V, F)                         # the same mesh
    B = Primitive("B", *_box((0.3, 0.2, 0.1), (1.5, 1.4, 1.3)))
    tree = Union(Difference(A, B), Intersection(A_again, B))     # = A, two primitives
    assert count_primitives(tree) == 2
    res = ev.evaluate(tree)
    assert res.counters["primitives"] == 2, res.counters


def test_the_record_carries_the_primitives():
    from csgbench.harness.measure import evaluate_job
    rec = evaluate_job({"case": "equivalent:model=sphere,op=intersection"}, "ncsg", warmup=0)
    assert rec["status"] == "ok", rec.get("error")
    assert rec["n_primitives"] == 2 and rec["primitives"] == 2   # ncsg was given two
    # ncsg's equivalent path ran and merged them (its counter counts after that merge)
    assert rec["counters"]["equivalent_operands"] == 1 and rec["counters"]["primitives"] == 1


# ---------------------------------------------------------------- cases
@pytest.mark.parametrize("spec", ["equivalent:model=sphere", "complementary:model=sphere"])
def test_equivalent_cases_hold_a_distinct_mesh_with_the_same_triangles(spec):
    tree = build_case(spec).tree
    p, q = primitives(tree)
    assert count_primitives(tree) == 2
    assert not np.array_equal(p.F, q.F)              # another order, not a copy
    assert same_triangles(p.V, p.F, q.V, q.F)[0]     # the same oriented triangles


def test_reordered_keeps_the_triangles_and_changes_the_order():
    V, F = shapes.icosphere((0.0, 0.0, 0.0), 1.0, 2)
    W, G = shapes.reordered(V, F, seed=3)
    assert same_triangles(V, F, W, G)[0]
    assert not np.array_equal(V, W) and not np.array_equal(F, G)
    assert np.array_equal(shapes.reordered(V, F, seed=3)[1], G)   # seeded


@pytest.mark.parametrize("family", ["equivalent", "complementary"])
def test_identity_families_give_q_as_a_distinct_mesh(family, tmp_path):
    from csgbench.cases.operands import GenContext, generate
    opset = generate(family, 1, GenContext(scratch=str(tmp_path)))
    P, Q = opset.operands["P"], opset.operands["Q"]
    assert not np.array_equal(P.F, Q.F)
    assert same_triangles(P.V, P.F, Q.V, Q.F)[0]
    assert (Q.flip == "node") == (family == "complementary")
    nodes = opset.nodes()
    assert count_primitives(Union(nodes["P"], nodes["Q"])) == 2


@pytest.mark.parametrize("family,law,counter", [
    ("equivalent", "commutative_union", "equivalent_operands"),
    # Q = ~P': ncsg finds P' equivalent to P (complementary_operands counts an inside-out P')
    ("complementary", "commutative_intersection", "equivalent_operands"),
    ("complementary", "commutative_union", "equivalent_operands")])
def test_identity_families_reach_ncsgs_equivalent_path(family, law, counter, tmp_path):
    from csgbench.harness.identities.laws import LAWS
    from csgbench.cases.operands import GenContext, generate
    opset = generate(family, 1, GenContext(scratch=str(tmp_path)))
    nodes = opset.nodes()
    side = LAWS[law].side("lhs", nodes)
    res = get_evaluator("ncsg").evaluate(side)
    assert res.counters[counter] == 1, res.counters
