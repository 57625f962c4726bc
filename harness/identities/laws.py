"""The 16 Boolean identities of Barki et al. 2015, Table 3, as pairs of CSG trees.

Each :class:`Law` has an id (the ``law`` column of
``shared/papers/published/barki2015_table3_identities.csv``), the identity as printed, and two
sides built over the operands ``P``, ``Q``, ``R``. A side is a tree, or for the complement
laws a constant: ``E3`` (all of space, an empty mesh with ``unbounded=True``) or ``EMPTY``
(the empty set, an empty mesh with ``unbounded=False``).

The sides are built by functions of the operand *nodes*, so an operand may itself be a
complement (a flipped operand): ``P^c`` of a flipped ``P`` is ``~~P``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from csgbench.harness.names import select_names
from csgbench.harness.tree import Complement, Intersection, Node, Union

__all__ = ["Law", "LAWS", "law_ids", "select_laws", "E3", "EMPTY", "CONSTANTS"]

E3 = "E3"
EMPTY = "EMPTY"
#: How a constant side is written in messages and records.
CONSTANTS = {E3: "E³", EMPTY: "∅"}

_U, _I, _C = Union, Intersection, Complement

Side = Callable[..., Node] | str


@dataclass(frozen=True)
class Law:
    """One identity ``lhs = rhs``.

    id : the law id of Table 3's CSV (e.g. ``idempotent_union``).
    identity : the identity as printed (``P ∪ P = P``).
    group : the row of Table 3 (``idempotent``, ``complement``, ...).
    lhs, rhs : a function of the operand nodes ``(P, Q, R)`` giving the tree, or one of the
        constants :data:`E3` / :data:`EMPTY`.
    operands : the operands the law uses (``("P",)``, ``("P", "Q")``, ``("P", "Q", "R")``).
    """
    id: str
    identity: str
    group: str
    lhs: Side
    rhs: Side
    operands: tuple[str, ...]

    def side(self, which: str, nodes: Mapping[str, Node]) -> Node | str:
        """The tree (or constant) of side ``"lhs"`` or ``"rhs"`` over ``nodes[name]``."""
        s = self.lhs if which == "lhs" else self.rhs
        if isinstance(s, str):
            return s
        return s(*(nodes[n] for n in ("P", "Q", "R")[:_arity(s)]))

    @property
    def has_complement(self) -> bool:
        """Whether the law itself (not its operands) uses a complement or a constant."""
        return self.group in ("complement", "de_morgan", "simplification")

    @property
    def unbounded_on_bounded(self) -> bool:
        """Whether a side denotes an unbounded set even when every operand is bounded
        (``P ∪ P^c``, both De Morgan laws): an evaluator without complement support cannot
        express such a law on any operands, so its verdict says nothing of the operands."""
        from csgbench.harness.complements import is_unbounded
        from csgbench.harness.tree import Primitive
        nodes = {n: Primitive(n) for n in ("P", "Q", "R")}
        for w in ("lhs", "rhs"):
            t = self.side(w, nodes)
            if (t == E3) if isinstance(t, str) else is_unbounded(t):
                return True
        return False


def _arity(fn: Callable) -> int:
    return fn.__code__.co_argcount


def _law(id: str, identity: str, lhs: Side, rhs: Side) -> Law:
    used = set()
    for s in (lhs, rhs):
        if callable(s):
            used |= set(("P", "Q", "R")[:_arity(s)])
    group = id.rsplit("_", 1)[0]
    return Law(id, identity, group, lhs, rhs, tuple(n for n in ("P", "Q", "R") if n in used))


_ALL = [
    _law("idempotent_union", "P ∪ P = P", lambda P: _U(P, P), lambda P: P),
    _law("idempotent_intersection", "P ∩ P = P", lambda P: _I(P, P), lambda P: P),
    _law("complement_union", "P ∪ P^c = E^3", lambda P: _U(P, _C(P)), E3),
    _law("complement_intersection", "P ∩ P^c = ∅", lambda P: _I(P, _C(P)), EMPTY),
    _law("commutative_union", "P ∪ Q = Q ∪ P", lambda P, Q: _U(P, Q), lambda P, Q: _U(Q, P)),
    _law("commutative_intersection", "P ∩ Q = Q ∩ P", lambda P, Q: _I(P, Q),
         lambda P, Q: _I(Q, P)),
    _law("associative_union", "P ∪ (Q ∪ R) = (P ∪ Q) ∪ R", lambda P, Q, R: _U(P, _U(Q, R)),
         lambda P, Q, R: _U(_U(P, Q), R)),
    _law("associative_intersection", "P ∩ (Q ∩ R) = (P ∩ Q) ∩ R",
         lambda P, Q, R: _I(P, _I(Q, R)), lambda P, Q, R: _I(_I(P, Q), R)),
    _law("distributive_union", "P ∪ (Q ∩ R) = (P ∪ Q) ∩ (P ∪ R)",
         lambda P, Q, R: _U(P, _I(Q, R)), lambda P, Q, R: _I(_U(P, Q), _U(P, R))),
    _law("distributive_intersection", "P ∩ (Q ∪ R) = (P ∩ Q) ∪ (P ∩ R)",
         lambda P, Q, R: _I(P, _U(Q, R)), lambda P, Q, R: _U(_I(P, Q), _I(P, R))),
    _law("de_morgan_union", "(P ∪ Q)^c = P^c ∩ Q^c", lambda P, Q: _C(_U(P, Q)),
         lambda P, Q: _I(_C(P), _C(Q))),
    _law("de_morgan_intersection", "(P ∩ Q)^c = P^c ∪ Q^c", lambda P, Q: _C(_I(P, Q)),
         lambda P, Q: _U(_C(P), _C(Q))),
    _law("absorption_union", "P ∪ (P ∩ Q) = P", lambda P, Q: _U(P, _I(P, Q)),
         lambda P, Q: P),
    _law("absorption_intersection", "P ∩ (P ∪ Q) = P", lambda P, Q: _I(P, _U(P, Q)),
         lambda P, Q: P),
    _law("simplification_union", "P ∪ (P^c ∩ Q) = P ∪ Q", lambda P, Q: _U(P, _I(_C(P), Q)),
         lambda P, Q: _U(P, Q)),
    _law("simplification_intersection", "P ∩ (P^c ∪ Q) = P ∩ Q",
         lambda P, Q: _I(P, _U(_C(P), Q)), lambda P, Q: _I(P, Q)),
]

#: The laws by id, in the order of Table 3.
LAWS: dict[str, Law] = {law.id: law for law in _ALL}


def law_ids() -> list[str]:
    return list(LAWS)


def select_laws(spec: str | list[str] | None) -> list[str]:
    """Law ids from ``"all"``, ``"id,id"`` or a list of such strings (order of Table 3).

    A group name (``de_morgan``) selects both of its laws. Raises ``KeyError`` for an unknown
    name, listing the known ones.
    """
    groups: dict[str, list[str]] = {}
    for law in _ALL:
        groups.setdefault(law.group, []).append(law.id)
    return select_names(spec, LAWS, "law", groups)
