"""The CSG tree model shared by cases, evaluators, the harness and the reports.

A tree is made of

* :class:`Primitive` -- a named triangle mesh (``V`` #V by 3 float64, ``F`` #F by 3 int64),
* :class:`Union` and :class:`Intersection` -- n-ary,
* :class:`Difference` -- the first operand minus all the others,
* :class:`Complement` -- everything outside its operand (an unbounded set).

The text form used by the CLI and in logs has ``+`` union, ``*`` intersection, ``-`` difference,
prefix ``~`` complement and parentheses; ``*`` binds tighter than ``+`` and ``-``, which are
left-associative and of equal precedence, so ``ring - (s0 + s1) * c`` is
``Difference(ring, Intersection(Union(s0, s1), c))``.  Chains of one operator collapse into one
n-ary node: ``a + b + c`` is ``Union(a, b, c)``; ``a - b - c`` is ``Difference(a, b, c)``.
:func:`format_tree` writes the form that :func:`parse_tree` reads back to an equal tree.

Names are runs of letters, digits and ``_ . / : @`` with ``-`` allowed inside a name (so
``stanford-bunny.obj`` is one name and ``a - b`` a difference: put spaces around an operator);
any other name is written in single quotes.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping, Union as _U

import numpy as np

__all__ = [
    "Primitive", "Union", "Intersection", "Difference", "Complement", "Node",
    "parse_tree", "format_tree", "primitives", "bind", "map_leaves", "structure",
    "iter_nodes", "node_label", "TreeSyntaxError",
]


@dataclass(eq=False)
class Primitive:
    """A leaf: a named triangle mesh.

    Parameters
    ----------
    name : str
        Name used in the text form and in error messages.
    V : (#V, 3) float64 array or None
        Vertex positions. ``None`` for a tree parsed from text and not yet bound to meshes.
    F : (#F, 3) int64 array or None
        Triangles as vertex indices, counter-clockwise seen from outside.
    """

    name: str
    V: np.ndarray | None = None
    F: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.V is not None:
            self.V = np.ascontiguousarray(self.V, dtype=np.float64).reshape(-1, 3)
        if self.F is not None:
            self.F = np.ascontiguousarray(self.F, dtype=np.int64).reshape(-1, 3)

    def __eq__(self, other: object) -> bool:  # structural: same name, same mesh
        if not isinstance(other, Primitive) or other.name != self.name:
            return False
        for a, b in ((self.V, other.V), (self.F, other.F)):
            if (a is None) != (b is None):
                return False
            if a is not None and not np.array_equal(a, b):
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    @property
    def n_faces(self) -> int:
        return 0 if self.F is None else int(len(self.F))


@dataclass(eq=True)
class _Nary:
    children: list = field(default_factory=list)

    def __init__(self, *children: "Node") -> None:
        if len(children) == 1 and isinstance(children[0], (list, tuple)):
            children = tuple(children[0])
        if len(children) < 1:
            raise ValueError(f"{type(self).__name__} needs at least one operand")
        self.children = list(children)


class Union(_Nary):
    """n-ary union."""
    symbol = "+"


class Intersection(_Nary):
    """n-ary intersection."""
    symbol = "*"


class Difference(_Nary):
    """``children[0]`` minus the union of ``children[1:]``."""
    symbol = "-"


@dataclass(eq=True)
class Complement:
    """Everything outside ``child``: an unbounded set when ``child`` is bounded."""
    child: "Node"

    @property
    def children(self) -> list:
        return [self.child]


Node = _U[Primitive, Union, Intersection, Difference, Complement]


def primitives(tree: Node) -> list[Primitive]:
    """The leaves in left-to-right order (a primitive used twice appears twice)."""
    out: list[Primitive] = []

    def walk(n: Node) -> None:
        if isinstance(n, Primitive):
            out.append(n)
        else:
            for c in n.children:
                walk(c)

    walk(tree)
    return out


def map_leaves(tree: Node, fn: Callable[[Primitive], Node]) -> Node:
    """A copy of ``tree`` with every leaf replaced by ``fn(leaf)``."""
    if isinstance(tree, Primitive):
        return fn(tree)
    if isinstance(tree, Complement):
        return Complement(map_leaves(tree.child, fn))
    return type(tree)(*[map_leaves(c, fn) for c in tree.children])


def bind(tree: Node, meshes: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> Node:
    """Attach meshes to the leaves of a parsed tree by name (``meshes[name] = (V, F)``)."""
    def leaf(p: Primitive) -> Primitive:
        if p.name not in meshes:
            raise KeyError(f"tree names primitive {p.name!r} but no mesh is given for it")
        V, F = meshes[p.name]
        return Primitive(p.name, V, F)
    return map_leaves(tree, leaf)


# ---------------------------------------------------------------- text form
_NAME = re.compile(r"[A-Za-z0-9_./:@](?:[A-Za-z0-9_./:@\-]*[A-Za-z0-9_./:@])?")
_PLAIN = re.compile(r"\A" + _NAME.pattern + r"\Z")


class TreeSyntaxError(ValueError):
    """Raised by :func:`parse_tree` with the position of the problem."""


def _tokens(text: str) -> Iterator[tuple[str, str, int]]:
    i = 0
    while i < len(text):
        ch = text[i]
        if ch.isspace():
            i += 1
        elif ch in "+*-~()":
            yield ("op", ch, i)
            i += 1
        elif ch == "'":
            j = text.find("'", i + 1)
            if j < 0:
                raise TreeSyntaxError(f"unclosed quote at column {i} in {text!r}")
            yield ("name", text[i + 1:j], i)
            i = j + 1
        else:
            m = _NAME.match(text, i)
            if not m:
                raise TreeSyntaxError(f"unexpected {ch!r} at column {i} in {text!r}")
            yield ("name", m.group(0), i)
            i = m.end()
    yield ("end", "", len(text))


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = list(_tokens(text))
        self.i = 0

    def peek(self) -> tuple[str, str, int]:
        return self.toks[self.i]

    def take(self) -> tuple[str, str, int]:
        t = self.toks[self.i]
        self.i += 1
        return t

    def fail(self, what: str) -> TreeSyntaxError:
        kind, val, pos = self.peek()
        found = "end of text" if kind == "end" else repr(val)
        return TreeSyntaxError(f"expected {what} at column {pos}, found {found}, in {self.text!r}")

    # expr := term (('+'|'-') term)*
    def expr(self) -> Node:
        node = self.term()
        while self.peek()[:2] in (("op", "+"), ("op", "-")):
            op = self.take()[1]
            rhs = self.term()
            cls = Union if op == "+" else Difference
            # a chain of one operator collapses; Difference only extends along its first operand
            if isinstance(node, cls) and getattr(node, "_open", False):
                node.children.append(rhs)
            else:
                node = cls(_close(node), rhs)
                node._open = True  # type: ignore[attr-defined]
        return _close(node)

    # term := unary ('*' unary)*
    def term(self) -> Node:
        node = self.unary()
        parts = [node]
        while self.peek()[:2] == ("op", "*"):
            self.take()
            parts.append(self.unary())
        return parts[0] if len(parts) == 1 else Intersection(*parts)

    def unary(self) -> Node:
        if self.peek()[:2] == ("op", "~"):
            self.take()
            return Complement(self.unary())
        return self.atom()

    def atom(self) -> Node:
        kind, val, _ = self.peek()
        if kind == "name":
            self.take()
            return Primitive(val)
        if (kind, val) == ("op", "("):
            self.take()
            node = self.expr()
            if self.peek()[:2] != ("op", ")"):
                raise self.fail("')'")
            self.take()
            return node
        raise self.fail("a name, '~' or '('")


def _close(node: Node) -> Node:
    if hasattr(node, "_open"):
        del node._open  # type: ignore[attr-defined]
    return node


def parse_tree(text: str) -> Node:
    """Parse the text form into a tree whose leaves are unbound :class:`Primitive` s."""
    p = _Parser(text)
    node = p.expr()
    if p.peek()[0] != "end":
        raise p.fail("an operator or end of text")
    return node


def _name(n: str) -> str:
    if _PLAIN.match(n):
        return n
    if "'" in n:
        raise ValueError(f"primitive name {n!r} contains a quote and cannot be written")
    return f"'{n}'"


_PREC = {Union: 1, Difference: 1, Intersection: 2}


def format_tree(tree: Node) -> str:
    """The text form of ``tree``; :func:`parse_tree` reads it back to an equal tree."""
    if isinstance(tree, Primitive):
        return _name(tree.name)
    if isinstance(tree, Complement):
        c = tree.child
        inner = format_tree(c)
        return "~" + (inner if isinstance(c, (Primitive, Complement)) else f"({inner})")
    prec = _PREC[type(tree)]
    parts = []
    for k, c in enumerate(tree.children):
        s = format_tree(c)
        # A child needs parentheses if it binds looser, or if it is the same kind of node
        # (it would otherwise merge into this one); the first operand of a difference may be
        # a difference only if written in parentheses, for the same reason.
        if isinstance(c, (Union, Intersection, Difference)):
            cp = _PREC[type(c)]
            if cp < prec or (cp == prec and (k > 0 or type(c) is type(tree))):
                s = f"({s})"
        parts.append(s)
    if len(parts) == 1:
        # A one-operand n-ary node has no infix form; it denotes its operand.
        return parts[0]
    return f" {tree.symbol} ".join(parts)


def node_label(tree: Node) -> str:
    """Short human label of a node, for messages."""
    if isinstance(tree, Primitive):
        return f"primitive {tree.name!r}"
    return type(tree).__name__.lower()



def structure(tree: Node) -> object:
    """A hashable nested tuple of the tree's structure and primitive names (no meshes)."""
    if isinstance(tree, Primitive):
        return tree.name
    return (type(tree).__name__, tuple(structure(c) for c in tree.children))


def iter_nodes(tree: Node) -> Iterator[Node]:
    yield tree
    for c in getattr(tree, "children", []) if not isinstance(tree, Primitive) else []:
        yield from iter_nodes(c)

