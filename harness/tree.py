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
    "iter_nodes", "node_label", "TreeSyntaxError", "fold",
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
        # An array already in the right form is kept as the same object: the object is what
        # says two leaves are one primitive (csgbench.harness.program), so converting must not copy
        # or re-view it needlessly.
        if self.V is not None:
            self.V = _as_rows(self.V, np.float64)
        if self.F is not None:
            self.F = _as_rows(self.F, np.int64)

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


def _as_rows(a, dtype) -> np.ndarray:
    """``a`` as a C-contiguous (n, 3) array of ``dtype``: ``a`` itself when it already is one."""
    a = np.ascontiguousarray(a, dtype=dtype)
    return a if a.ndim == 2 and a.shape[1] == 3 else a.reshape(-1, 3)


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
    return [n for n in iter_nodes(tree) if isinstance(n, Primitive)]


def fold(tree: Node, leaf: Callable[[Primitive], object],
         node: Callable[[Node, list], object]) -> object:
    """Bottom-up: ``leaf(p)`` of every leaf, ``node(n, results of n's children)`` of every
    other node, iteratively (any depth: a 500-deep tree needs no recursion)."""
    stack: list[tuple[Node, bool]] = [(tree, False)]
    out: list = []
    while stack:
        n, children_done = stack.pop()
        if isinstance(n, Primitive):
            out.append(leaf(n))
        elif children_done:
            k = len(n.children)
            args = out[len(out) - k:]
            del out[len(out) - k:]
            out.append(node(n, args))
        else:
            stack.append((n, True))
            stack.extend((c, False) for c in reversed(n.children))
    return out[0]


def map_leaves(tree: Node, fn: Callable[[Primitive], Node]) -> Node:
    """A copy of ``tree`` with every leaf replaced by ``fn(leaf)``."""
    return fold(tree, fn, lambda n, cs: Complement(cs[0]) if isinstance(n, Complement)
                else type(n)(*cs))


def bind(tree: Node, meshes: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> Node:
    """Attach meshes to the leaves of a parsed tree by name (``meshes[name] = (V, F)``).

    The leaves of one name become one :class:`Primitive` object: a name used twice is the
    same primitive twice (:mod:`csgbench.harness.program`)."""
    bound: dict[str, Primitive] = {}

    def leaf(p: Primitive) -> Primitive:
        if p.name not in bound:
            if p.name not in meshes:
                raise KeyError(f"tree names primitive {p.name!r} but no mesh is given for it")
            bound[p.name] = Primitive(p.name, *meshes[p.name])
        return bound[p.name]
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


class _Level:
    """The state of one parenthesis level of :func:`parse_tree`: the additive node built so far
    (``expr``, extended in place while it is the top of a chain of one operator), the pending
    additive operator, the operands of the current ``*`` term and the pending ``~`` s."""
    __slots__ = ("expr", "open", "op", "parts", "nots")

    def __init__(self, nots: int = 0) -> None:
        self.expr: Node | None = None
        self.open = False
        self.op = ""
        self.parts: list[Node] = []
        self.nots = nots  # the '~' s in front of this level's '(' (applied when it closes)

    def end_term(self) -> None:
        term = self.parts[0] if len(self.parts) == 1 else Intersection(*self.parts)
        self.parts = []
        if self.expr is None:
            self.expr = term
            return
        cls = Union if self.op == "+" else Difference
        # a chain of one operator collapses; Difference only extends along its first operand
        if isinstance(self.expr, cls) and self.open:
            self.expr.children.append(term)
        else:
            self.expr, self.open = cls(self.expr, term), True

    def result(self) -> Node:
        self.end_term()
        return self.expr


def _fail_at(text: str, tok: tuple[str, str, int], what: str) -> TreeSyntaxError:
    kind, val, pos = tok
    found = "end of text" if kind == "end" else repr(val)
    return TreeSyntaxError(f"expected {what} at column {pos}, found {found}, in {text!r}")


def parse_tree(text: str) -> Node:
    """Parse the text form into a tree whose leaves are unbound :class:`Primitive` s.

    Iterative (a stack of parenthesis levels, no recursion), so any depth parses. The grammar:
    expr := term (('+'|'-') term)*, term := unary ('*' unary)*, unary := '~'* atom,
    atom := name | '(' expr ')'.
    """
    levels = [_Level()]
    nots = 0              # '~' s before the next operand
    want_operand = True
    for tok in _tokens(text):
        kind, val, _ = tok
        lv = levels[-1]
        if want_operand:
            if (kind, val) == ("op", "~"):
                nots += 1
            elif (kind, val) == ("op", "("):
                levels.append(_Level(nots))
                nots = 0
            elif kind == "name":
                node: Node = Primitive(val)
                for _ in range(nots):
                    node = Complement(node)
                nots = 0
                lv.parts.append(node)
                want_operand = False
            else:
                raise _fail_at(text, tok, "a name, '~' or '('")
            continue
        if (kind, val) == ("op", "*"):
            want_operand = True
        elif kind == "op" and val in "+-":
            lv.end_term()
            lv.op = val
            want_operand = True
        elif (kind, val) == ("op", ")") and len(levels) > 1:
            node = levels.pop().result()
            for _ in range(lv.nots):
                node = Complement(node)
            levels[-1].parts.append(node)
        elif kind == "end" and len(levels) == 1:
            return lv.result()
        else:
            raise _fail_at(text, tok, "')'" if len(levels) > 1 else "an operator or end of text")
    raise AssertionError("the token stream always ends with 'end'")


def _name(n: str) -> str:
    if _PLAIN.match(n):
        return n
    if "'" in n:
        raise ValueError(f"primitive name {n!r} contains a quote and cannot be written")
    return f"'{n}'"


_PREC = {Union: 1, Difference: 1, Intersection: 2}


def format_tree(tree: Node) -> str:
    """The text form of ``tree``; :func:`parse_tree` reads it back to an equal tree."""
    return fold(tree, lambda p: _name(p.name), _format_node)


def _format_node(tree: Node, texts: list[str]) -> str:
    if isinstance(tree, Complement):
        c = tree.child
        return "~" + (texts[0] if isinstance(c, (Primitive, Complement)) else f"({texts[0]})")
    prec = _PREC[type(tree)]
    parts = []
    for k, (c, s) in enumerate(zip(tree.children, texts)):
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
    return fold(tree, lambda p: p.name, lambda n, cs: (type(n).__name__, tuple(cs)))


def iter_nodes(tree: Node) -> Iterator[Node]:
    """Every node, parents before children, left to right (iterative: any depth)."""
    stack = [tree]
    while stack:
        n = stack.pop()
        yield n
        if not isinstance(n, Primitive):
            stack.extend(reversed(n.children))

