"""Rewriting CSG trees without complements, for evaluators that only take bounded solids.

A complement ``~X`` is unbounded, but it often appears where the whole tree is bounded:
``A * ~B`` is ``A - B``, ``A - ~B`` is ``A * B``, ``A * ~(B + ~C)`` is ``A * C - B``.
:func:`eliminate_complements` finds such an equivalent complement-free tree, and raises
:class:`~csgbench.harness.evaluator.Unsupported` when the tree denotes an unbounded set (then no
complement-free tree over bounded primitives can denote it).

How: every subtree is normalised bottom-up into a *signed* complement-free tree, ``(+, T)``
meaning the subtree equals ``T`` or ``(-, T)`` meaning it equals ``~T``. Complement flips the
sign; De Morgan and ``X * ~Y = X - Y`` combine the children's signs:

* ``Union(+P.., -N..)``        = ``-(Intersection(N..) - P..)``          (``+`` if no ``N``)
* ``Intersection(+P.., -N..)`` = ``+(Intersection(P..) - N..)``          (``-Union(N..)`` if no ``P``)
* ``Difference(a, rest)``      = ``a * ~r1 * ~r2 ...``, an intersection.

The root's sign is the answer to :func:`is_unbounded`: a complement-free tree over bounded
primitives is bounded, and the complement of a bounded set is unbounded. This decides the
question structurally, i.e. it treats every primitive as a non-empty bounded solid and does
not look at the geometry (``A * ~A`` is empty but "bounded", ``A + ~A`` is all of space and
"unbounded").
"""
from __future__ import annotations

from .evaluator import Unsupported
from .tree import (Complement, Difference, Intersection, Node, Primitive, Union, format_tree,
                   iter_nodes)

__all__ = ["eliminate_complements", "is_unbounded", "has_complement"]


def has_complement(tree: Node) -> bool:
    """Whether any node of ``tree`` is a :class:`~csgbench.harness.tree.Complement`."""
    return any(isinstance(n, Complement) for n in iter_nodes(tree))


def is_unbounded(tree: Node) -> bool:
    """Whether the set ``tree`` denotes is unbounded, decided by the structure alone.

    Primitives are bounded; a complement flips; a union is unbounded if any operand is, an
    intersection if all are; ``Difference(a, r1, ..)`` (= ``a * ~r1 * ..``) if ``a`` is
    unbounded and every ``ri`` is bounded.

    Parameters
    ----------
    tree : Node
        The CSG tree (meshes need not be bound).

    Returns
    -------
    bool
    """
    if isinstance(tree, Primitive):
        return False
    if isinstance(tree, Complement):
        return not is_unbounded(tree.child)
    flags = [is_unbounded(c) for c in tree.children]
    if isinstance(tree, Union):
        return any(flags)
    if isinstance(tree, Intersection):
        return all(flags)
    if isinstance(tree, Difference):
        return flags[0] and not any(flags[1:])
    raise TypeError(f"not a tree node: {tree!r}")


def eliminate_complements(tree: Node) -> Node:
    """An equivalent tree without complement nodes.

    A tree with no complement is returned as is (the same object). Otherwise a new tree is
    built whose leaves are the original :class:`~csgbench.harness.tree.Primitive` objects.

    Parameters
    ----------
    tree : Node
        The CSG tree.

    Returns
    -------
    Node
        A complement-free tree denoting the same set.

    Raises
    ------
    Unsupported
        When the tree denotes an unbounded set; the message names the node responsible.
    """
    if not has_complement(tree):
        return tree
    negated, out = _signed(tree)
    if negated:
        raise Unsupported(f"the tree denotes an unbounded set, which needs complement support: "
                          f"{_why_unbounded(tree)}")
    return out


# ---------------------------------------------------------------- internals
def _make(cls: type, children: list[Node]) -> Node:
    # Operands of the same associative kind are spliced in (``a * (b * c)`` -> ``a * b * c``)
    # so that the rewrite does not add nesting an n-ary evaluator would have to undo.
    flat: list[Node] = []
    for c in children:
        flat.extend(c.children if type(c) is cls else [c])
    # A one-operand n-ary node denotes its operand; do not build it.
    return flat[0] if len(flat) == 1 else cls(*flat)


def _minus(head: list[Node], subtrahends: list[Node]) -> Node:
    """``Intersection(head) - subtrahends`` (``head`` non-empty)."""
    h = _make(Intersection, head)
    return Difference(h, *subtrahends) if subtrahends else h


def _intersect_signed(parts: list[tuple[bool, Node]]) -> tuple[bool, Node]:
    """The signed form of the intersection of signed complement-free trees."""
    pos = [t for neg, t in parts if not neg]
    negs = [t for neg, t in parts if neg]
    if pos:
        # X * ~B * ~C = X - B - C: bounded.
        return False, _minus(pos, negs)
    # ~B * ~C = ~(B + C): unbounded.
    return True, _make(Union, negs)


def _signed(tree: Node) -> tuple[bool, Node]:
    """``(negated, T)``: ``tree`` equals ``~T`` if ``negated`` else ``T``; ``T`` complement-free."""
    if isinstance(tree, Primitive) or not has_complement(tree):
        return False, tree
    if isinstance(tree, Complement):
        neg, t = _signed(tree.child)
        return not neg, t  # ~~A = A
    parts = [_signed(c) for c in tree.children]
    if isinstance(tree, Intersection):
        return _intersect_signed(parts)
    if isinstance(tree, Union):
        pos = [t for neg, t in parts if not neg]
        negs = [t for neg, t in parts if neg]
        if not negs:
            return False, _make(Union, pos)
        # P + ~N1 + ~N2 = ~(N1 * N2 * ~P) = ~(N1 * N2 - P): unbounded.
        return True, _minus(negs, pos)
    if isinstance(tree, Difference):
        # a - r1 - r2 = a * ~r1 * ~r2; A - ~B = A * B.
        head, rest = parts[0], parts[1:]
        return _intersect_signed([head] + [(not neg, t) for neg, t in rest])
    raise TypeError(f"not a tree node: {tree!r}")


def _text(tree: Node, limit: int = 80) -> str:
    try:
        s = format_tree(tree)
    except ValueError:
        s = "<unprintable>"
    return s if len(s) <= limit else s[:limit - 3] + "..."


def _why_unbounded(tree: Node) -> str:
    """Name the nodes that make ``tree`` (known to be unbounded) unbounded.

    Walks down from the root along the unbounded operands that decide the root's
    unboundedness, to the complement where it starts.
    """
    path = []
    node = tree
    while True:
        path.append(node)
        if isinstance(node, Complement):
            break  # the complement of a bounded operand: the origin.
        if isinstance(node, Union):
            node = next(c for c in node.children if is_unbounded(c))
        elif isinstance(node, (Intersection, Difference)):
            # Intersection: all operands are unbounded; Difference: its first one is.
            node = node.children[0]
        else:  # pragma: no cover - a primitive is never unbounded
            break
    origin = path[-1]
    msg = f"complement node `{_text(origin)}`"
    if len(path) > 1:
        top = path[0]
        msg += (f" makes the {type(top).__name__.lower()} node `{_text(top)}` at the root "
                f"unbounded")
    else:
        msg += " at the root is unbounded"
    if len(path) > 1 and isinstance(path[0], Union):
        msg += " (a union with an unbounded operand is unbounded)"
    return msg
