"""A recursive-descent parser of OpenSCAD's flattened CSG format (what ``openscad -o x.csg``
writes): statements ``name(args);`` or ``name(args) { statements }``.

The parser knows no node semantics: it gives every statement as a :class:`CsgNode` (name,
arguments, children, where it starts), and :mod:`.convert` decides what each node means.
Argument values keep their source text as well (``raw``), so that a subtree handed back to
``openscad`` is written exactly as it was read (:func:`format_node`).

Every error names the line and column of the offending character.
"""
from __future__ import annotations

import bisect
import json
import math
import re
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CsgNode", "CsgSyntaxError", "parse_csg", "format_node", "Arg"]


class CsgSyntaxError(ValueError):
    """A malformed flattened-CSG text; the message names the line and column."""


@dataclass
class Arg:
    """One argument: ``name`` (None when positional), the parsed ``value`` and its source text."""
    name: str | None
    value: Any
    raw: str


@dataclass
class CsgNode:
    """One statement of the CSG text.

    name : the module name (``cube``, ``multmatrix``, ``linear_extrude``...).
    args : the arguments in order.
    children : the statements between braces (empty for ``name(args);``).
    modifier : ``""`` or one of ``# % ! *`` written before the name.
    line, column : where the name starts (1-based), for messages.
    """
    name: str
    args: list[Arg] = field(default_factory=list)
    children: list["CsgNode"] = field(default_factory=list)
    modifier: str = ""
    line: int = 0
    column: int = 0

    def arg(self, name: str, default: Any = None, position: int | None = None) -> Any:
        """The value of the named argument, else of the positional one at ``position``."""
        for a in self.args:
            if a.name == name:
                return a.value
        if position is not None:
            positional = [a for a in self.args if a.name is None]
            if position < len(positional):
                return positional[position].value
        return default

    @property
    def where(self) -> str:
        return f"line {self.line}, column {self.column}"


_TOKEN = re.compile(r"""
    (?P<ws>\s+|//[^\n]*|/\*.*?\*/)
  | (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)
  | (?P<string>"(?:[^"\\]|\\.)*")
  | (?P<ident>\$?[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[(){}\[\],;=:\-+#%!*])
  | (?P<bad>.)
""", re.VERBOSE | re.DOTALL)

_WORDS = {"true": True, "false": False, "undef": None, "inf": math.inf, "nan": math.nan}


@dataclass
class _Tok:
    kind: str
    text: str
    pos: int


class _Parser:
    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.lines = [0] + [m.end() for m in re.finditer("\n", text)]  # offsets of line starts
        self.toks: list[_Tok] = []
        for m in _TOKEN.finditer(text):
            kind = m.lastgroup
            if kind == "bad":
                pos = m.start()
                what = ("unclosed comment" if text.startswith("/*", pos)
                        else f"unexpected character {text[pos]!r}")
                raise self.error(pos, what)
            if kind != "ws":
                self.toks.append(_Tok(kind, m.group(), m.start()))
        self.toks.append(_Tok("end", "", len(text)))
        self.i = 0

    # -- positions and errors
    def line_col(self, pos: int) -> tuple[int, int]:
        line = bisect.bisect_right(self.lines, pos)
        return line, pos - self.lines[line - 1] + 1

    def error(self, pos: int, what: str) -> CsgSyntaxError:
        line, col = self.line_col(pos)
        return CsgSyntaxError(f"{self.source}: line {line}, column {col}: {what}")

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, text: str, what: str) -> _Tok:
        t = self.peek()
        if t.text != text or t.kind not in ("punct",):
            raise self.error(t.pos, f"expected {what}, found {_found(t)}")
        return self.take()

    # -- grammar
    def statements(self, closing: str | None) -> list[CsgNode]:
        out = []
        while True:
            t = self.peek()
            if closing is None and t.kind == "end":
                return out
            if closing is not None and t.text == closing and t.kind == "punct":
                self.take()
                return out
            if t.kind == "end":
                raise self.error(t.pos, f"expected {closing!r} to close the block, found end of text")
            if t.text == ";" and t.kind == "punct":   # an empty statement
                self.take()
                continue
            node = self.statement()
            if node is not None:
                out.append(node)

    def statement(self) -> CsgNode | None:
        modifier = ""
        while self.peek().kind == "punct" and self.peek().text in "#%!*":
            modifier += self.take().text
        t = self.peek()
        if t.kind != "ident" or t.text.startswith("$"):
            raise self.error(t.pos, f"expected a module name, found {_found(t)}")
        self.take()
        line, col = self.line_col(t.pos)
        node = CsgNode(t.text, modifier=modifier, line=line, column=col)
        self.expect("(", f"'(' after {t.text!r}")
        node.args = self.arguments()
        nxt = self.peek()
        if nxt.kind == "punct" and nxt.text == ";":
            self.take()
        elif nxt.kind == "punct" and nxt.text == "{":
            self.take()
            node.children = self.statements("}")
        else:
            raise self.error(nxt.pos, f"expected ';' or '{{' after {t.text}(...), found {_found(nxt)}")
        return node

    def arguments(self) -> list[Arg]:
        args: list[Arg] = []
        if self.peek().text == ")" and self.peek().kind == "punct":
            self.take()
            return args
        while True:
            name = None
            t = self.peek()
            if (t.kind == "ident" and self.toks[self.i + 1].text == "="
                    and self.toks[self.i + 1].kind == "punct"):
                name = t.text
                self.i += 2
            start = self.peek().pos
            value = self.value()
            end = self.toks[self.i - 1]
            args.append(Arg(name, value, self.text[start:end.pos + len(end.text)]))
            t = self.take()
            if t.kind == "punct" and t.text == ")":
                return args
            if not (t.kind == "punct" and t.text == ","):
                raise self.error(t.pos, f"expected ',' or ')' in the arguments, found {_found(t)}")

    def value(self) -> Any:
        t = self.take()
        if t.kind == "number":
            return float(t.text)
        if t.kind == "string":
            try:
                return json.loads(t.text)
            except ValueError:
                return t.text[1:-1]
        if t.kind == "ident" and t.text in _WORDS:
            return _WORDS[t.text]
        if t.kind == "punct" and t.text in "-+":
            v = self.value()
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise self.error(t.pos, f"{t.text!r} before a value that is not a number")
            return -v if t.text == "-" else v
        if t.kind == "punct" and t.text == "[":
            items: list[Any] = []
            if self.peek().kind == "punct" and self.peek().text == "]":
                self.take()
                return items
            while True:
                items.append(self.value())
                sep = self.take()
                if sep.kind == "punct" and sep.text == "]":
                    return items
                if sep.kind == "punct" and sep.text == ":":   # a range [a:b] or [a:s:b]
                    continue
                if not (sep.kind == "punct" and sep.text == ","):
                    raise self.error(sep.pos, f"expected ',' or ']' in a vector, found {_found(sep)}")
        raise self.error(t.pos, f"expected a value, found {_found(t)}")


def _found(t: _Tok) -> str:
    return "end of text" if t.kind == "end" else repr(t.text)


def parse_csg(text: str, source: str = "<csg>") -> list[CsgNode]:
    """The top-level statements of a flattened-CSG text.

    Parameters
    ----------
    text : str
        The file's contents.
    source : str
        The name used in error messages (the file's path).

    Raises
    ------
    CsgSyntaxError
        The text is malformed; the message names the line and column.
    """
    p = _Parser(text, source)
    return p.statements(None)


def _fmt_value(v: Any) -> str:
    if v is None:
        return "undef"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "inf" if v == math.inf else "-inf" if v == -math.inf else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_fmt_value(x) for x in v) + "]"
    return str(v)


def format_node(node: CsgNode, replace: dict[tuple[int, str], Any] | None = None,
                indent: int = 0) -> str:
    """The CSG text of ``node`` and its subtree, each argument as written in the source
    unless ``replace[(id(node), arg_name)]`` gives a new value (an import path made absolute)."""
    replace = replace or {}
    parts = []
    for a in node.args:
        key = (id(node), a.name or "")
        text = _fmt_value(replace[key]) if key in replace else a.raw
        parts.append(f"{a.name} = {text}" if a.name else text)
    head = "\t" * indent + node.modifier + f"{node.name}({', '.join(parts)})"
    if not node.children:
        return head + ";"
    body = "\n".join(format_node(c, replace, indent + 1) for c in node.children)
    return head + " {\n" + body + "\n" + "\t" * indent + "}"
