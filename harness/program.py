"""The flattened tree every evaluator is given: its distinct primitives and a postfix program.

**Which leaves are the same primitive.** Two leaves are one primitive when they hold the same
mesh object: the same vertex array and the same face array (``a.V is b.V and a.F is b.F``).
That is the case when one :class:`~csgbench.harness.tree.Primitive` is used at several leaves
(``A ∪ A`` built as ``Union(a, a)``), when several leaves are made from one ``(V, F)`` pair
(:func:`csgbench.harness.tree.bind` gives a name one object; a ``Primitive`` keeps arrays that are
already C-contiguous float64 / int64 #V by 3, and converts others into a copy of its own),
and after pickling or a :mod:`csgbench.harness.treeio` round trip, which keep shared objects shared.
Names play no part
(they are labels), and neither do array contents: a copy (``V.copy()``), or an equal mesh read
twice, is a second primitive, a coincident surface the evaluator must resolve (ncsg's exact
equivalent-operand detection, ``evaluator/src/equivalent.cpp``). So a case says what it means:
"the same mesh twice" holds one object twice, "an equivalent operand" a distinct mesh.

Why not equal contents (what ncsg's adapter did) or equal name and contents (what the
baselines did)? Both silently decide for the user that two operands are one, differently per
evaluator: Barki's Table 2 (P ∩ P_copy) timed ncsg on one primitive and CGAL on two. The
object rule is the one a Python user expects (``is``), costs no hashing of large arrays and is
the same for every evaluator: ncsg (:mod:`csgbench.evaluator.adapter`) and every baseline take their
primitives from :func:`distinct_primitives` or :func:`compile_program`, and each run record
carries ``primitives``, the number of distinct primitives the evaluator was given.

**The program** is a list of ``(op, arg)`` pairs run on a stack:

====  ===================================================================
op    meaning
====  ===================================================================
0     push primitive ``arg``
1     union of the ``arg`` top operands
2     intersection of the ``arg`` top operands
3     difference of the ``arg`` top operands (the deepest minus the others)
4     complement of the top operand (``arg`` is 0)
====  ===================================================================

A one-operand n-ary node denotes its operand and emits no op. This module imports only
:mod:`csgbench.harness.tree` and numpy (the core layer).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .tree import Complement, Difference, Intersection, Node, Primitive, Union, iter_nodes

__all__ = ["OP_PUSH", "OP_UNION", "OP_INTERSECTION", "OP_DIFFERENCE", "OP_COMPLEMENT",
           "same_primitive", "distinct_primitives", "count_primitives", "Program",
           "compile_program"]

OP_PUSH, OP_UNION, OP_INTERSECTION, OP_DIFFERENCE, OP_COMPLEMENT = 0, 1, 2, 3, 4

_NARY = {Union: OP_UNION, Intersection: OP_INTERSECTION, Difference: OP_DIFFERENCE}


def _mesh_key(p: Primitive) -> tuple:
    """What identifies a leaf's primitive: its mesh objects (an unbound leaf: itself)."""
    if p.V is None or p.F is None:
        return ("leaf", id(p))
    return ("mesh", id(p.V), id(p.F))


def same_primitive(a: Primitive, b: Primitive) -> bool:
    """Whether leaves ``a`` and ``b`` are one primitive (the module's rule: same mesh object)."""
    return a is b or _mesh_key(a) == _mesh_key(b)


def distinct_primitives(tree: Node) -> tuple[list[Primitive], dict[int, int]]:
    """The distinct primitives of ``tree`` in order of first use, and a map from ``id(leaf)``
    of every leaf to its primitive's index."""
    prims: list[Primitive] = []
    index: dict[int, int] = {}
    by_key: dict[tuple, int] = {}
    for n in iter_nodes(tree):
        if not isinstance(n, Primitive) or id(n) in index:
            continue
        k = by_key.setdefault(_mesh_key(n), len(prims))
        if k == len(prims):
            prims.append(n)
        index[id(n)] = k
    return prims, index


def count_primitives(tree: Node) -> int:
    """The number of distinct primitives of ``tree`` (the record's ``primitives``)."""
    return len(distinct_primitives(tree)[0])


@dataclass
class Program:
    """A flattened tree: the distinct primitives, the postfix ops, and each leaf's index."""
    primitives: list[Primitive] = field(default_factory=list)
    ops: list[tuple[int, int]] = field(default_factory=list)
    leaf_index: dict[int, int] = field(default_factory=dict)   # id(leaf) -> index

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.primitives]

    @property
    def n_faces(self) -> int:
        return int(sum(p.n_faces for p in self.primitives))

    def index(self, leaf: Primitive) -> int:
        """The index of ``leaf``'s primitive."""
        return self.leaf_index[id(leaf)]

    def arrays(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per primitive ``(V, F)``, C-contiguous float64 #V by 3 and int64 #F by 3."""
        return [(np.ascontiguousarray(p.V, dtype=np.float64),
                 np.ascontiguousarray(p.F, dtype=np.int64)) for p in self.primitives]

    def ops_array(self) -> np.ndarray:
        """The ops as a (#ops, 2) int64 array."""
        return np.array(self.ops, dtype=np.int64).reshape(-1, 2)


def _check_mesh(i: int, p: Primitive) -> None:
    who = f"primitive {i} {p.name!r}"
    if p.V is None or p.F is None:
        raise ValueError(f"{who} has no mesh (bind the tree to meshes first)")
    V, F = np.asarray(p.V), np.asarray(p.F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise ValueError(f"{who}: vertices must be #V by 3, got shape {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(f"{who}: faces must be #F by 3, got shape {F.shape}")
    if F.dtype.kind not in "iu":
        raise ValueError(f"{who}: faces must be integer indices, got {F.dtype}")


def compile_program(tree: Node) -> Program:
    """The distinct primitives of ``tree`` and its postfix program (iterative: any depth).

    Raises ``ValueError`` naming the primitive when a leaf has no mesh or a malformed one, and
    ``TypeError`` on a node that is not a CSG node.
    """
    prims, index = distinct_primitives(tree)
    for i, p in enumerate(prims):
        _check_mesh(i, p)
    prog = Program(prims, [], index)
    todo: list[tuple[Node, bool]] = [(tree, False)]   # (node, children already emitted?)
    while todo:
        node, expanded = todo.pop()
        if isinstance(node, Primitive):
            prog.ops.append((OP_PUSH, index[id(node)]))
        elif isinstance(node, Complement):
            if expanded:
                prog.ops.append((OP_COMPLEMENT, 0))
            else:
                todo.extend(((node, True), (node.child, False)))
        elif type(node) in _NARY:
            k = len(node.children)
            if k == 0:
                raise ValueError(f"{type(node).__name__} with no operands")
            if not expanded:
                todo.append((node, True))
                todo.extend((c, False) for c in reversed(node.children))
            elif k > 1:
                prog.ops.append((_NARY[type(node)], k))
        else:
            raise TypeError(f"not a CSG tree node: {type(node).__name__}")
    return prog
