"""The hot path of pass 1: a recursive-descent reader for the common shape of PDDL/HDDL files.

``pddl.lark`` stays the reference grammar. This reader accepts a subset of it - every construct the IPC
domains and problems use - and builds exactly the model the LALR parser and its transformer build
(the same objects, spans and offsets; ``tests/test_pddl_fastparse.py`` compares the two on every corpus
and fixture file). Whenever it meets anything else - a syntax error, an unknown section or property, a
name that is not a plain NAME/VARIABLE/KEYWORD token, a non-flat ``:init``, or input on which the
transformer would report a diagnostic - it gives up (:class:`Bail`) and the caller parses the text with
lark, which then produces the diagnostics. So errors and unusual files cost one extra, cheap attempt.

Why not lark alone: on the small IPC problems lark's lexer, LALR loop and tree transform cost 5-20 ms per
file (600-1,300 tokens), while the target (20x faster than unified-planning, which takes 60-150 ms on
them) leaves about 3 ms for the domain, the problem and the checks together.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any, TypeVar

from lark import Token

from xcook.compiler.grammar import Prop
from xcook.compiler.pddl import model as M
from xcook.diagnostics import Span

T = TypeVar("T")


class Bail(Exception):
    """The fast reader does not handle this input; parse it with the reference grammar."""


_WS = r"[ \t\f\r\n]"
# the same patterns as INIT_FAST / GOAL_FAST in pddl.lark, tried at every "("
_INIT_FAST = r"\(\s*:init(?=[\s();])(?:\s++|;[^\n]*+|\((?:[^();]++|\([^();]*+\))*+\))*+\)"
_GOAL_FAST = r"\(\s*:goal\s*\(\s*and(?=[\s();])(?:\s++|;[^\n]*+|\([^();]*+\))*+\)\s*\)"
_TOKEN = re.compile(rf"{_WS}++|;[^\n]*+|({_INIT_FAST})|({_GOAL_FAST})|([()])|([^ \t\f\r\n();]++)", re.I)
_NAME = re.compile(r"[a-z][a-z0-9_\-]*\Z", re.I)
_VARIABLE = re.compile(r"\?[a-z][a-z0-9_\-]*\Z", re.I)
_KEYWORD = re.compile(r":[a-z][a-z0-9_\-]*\Z", re.I)
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")
_COMPARE = {"<=", ">=", "<", ">", "="}
_INIT, _GOAL, _PUNCT = 1, 2, 3


class _Meta:
    """What the transformer reads from lark's ``meta``."""

    __slots__ = ("line", "column", "end_line", "end_column", "empty")

    def __init__(self, line: int, column: int, end_line: int, end_column: int) -> None:
        self.line, self.column, self.end_line, self.end_column = line, column, end_line, end_column
        self.empty = False


class FastReader:
    def __init__(self, text: str, path: str, model: Any) -> None:
        self.text, self.path, self.t = text, path, model  # model: parse._ToModel (its assembly methods)
        kinds: list[int] = []
        toks: list[str] = []
        starts: list[int] = []
        for m in _TOKEN.finditer(text):
            k = m.lastindex
            if k is None:
                continue
            kinds.append(k)
            toks.append(m.group(k))
            starts.append(m.start())
        self.kinds, self.toks, self.starts = kinds, toks, starts
        self.lower = [s.lower() for s in toks]
        self.i = 0
        self._line, self._off = 1, 0  # incremental line counting (tokens are mostly visited in order)

    # -- positions ----------------------------------------------------------------------------------
    def _pos(self, off: int) -> tuple[int, int]:
        text = self.text
        if off < self._off:
            self._line, self._off = 1, 0
        line = self._line + text.count("\n", self._off, off)
        self._line, self._off = line, off
        return line, off - text.rfind("\n", 0, off)

    def name(self, i: int) -> M.Name:
        s = self.toks[i]
        line, col = self._pos(self.starts[i])
        return M.Name(s, Span(self.path, line, col, line, col + len(s)))

    def meta(self, first: int, last: int) -> _Meta:
        line, col = self._pos(self.starts[first])
        end_line, end_col = self._pos(self.starts[last])
        return _Meta(line, col, end_line, end_col + len(self.toks[last]))

    def span(self, first: int, last: int) -> Span:
        line, col = self._pos(self.starts[first])
        end_line, end_col = self._pos(self.starts[last])
        return Span(self.path, line, col, end_line, end_col + len(self.toks[last]))

    def token(self, i: int, kind: str = "NAME") -> Token:
        line, col = self._pos(self.starts[i])
        s = self.toks[i]
        return Token(kind, s, self.starts[i], line, col, line, col + len(s), self.starts[i] + len(s))

    # -- tokens -------------------------------------------------------------------------------------
    def open(self) -> int:
        i = self.i
        if i >= len(self.toks) or self.toks[i] != "(" or self.kinds[i] != _PUNCT:
            raise Bail
        self.i = i + 1
        return i

    def close(self) -> int:
        i = self.i
        if i >= len(self.toks) or self.toks[i] != ")" or self.kinds[i] != _PUNCT:
            raise Bail
        self.i = i + 1
        return i

    def at_close(self) -> bool:
        i = self.i
        if i >= len(self.toks):
            raise Bail
        return self.toks[i] == ")" and self.kinds[i] == _PUNCT

    def word(self, pattern: re.Pattern[str]) -> int:
        i = self.i
        if i >= len(self.toks) or self.kinds[i] != 4 or pattern.match(self.toks[i]) is None:
            raise Bail
        self.i = i + 1
        return i

    def expect(self, lower: str) -> int:
        i = self.i
        if i >= len(self.toks) or self.kinds[i] != 4 or self.lower[i] != lower:
            raise Bail
        self.i = i + 1
        return i

    def is_word(self, k: int = 0) -> bool:
        j = self.i + k
        return j < len(self.toks) and self.kinds[j] == 4

    # -- file ---------------------------------------------------------------------------------------
    def file(self) -> M.Domain | M.Problem:
        first = self.open()
        self.expect("define")
        self.open()
        kind = self.lower[self.i] if self.is_word() else ""
        if kind not in ("domain", "problem"):
            raise Bail
        self.i += 1
        name = self.token(self.word(_NAME))
        self.close()
        items: list[Any] = []
        item = self.domain_item if kind == "domain" else self.problem_item
        while not self.at_close():
            items.append(item())
        last = self.close()
        if self.i != len(self.toks):
            raise Bail
        meta = self.meta(first, last)
        result: M.Domain | M.Problem = (self.t.domain if kind == "domain" else self.t.problem)(meta, [name, *items])
        return result

    def section(self) -> tuple[int, str]:
        first = self.open()
        if not self.is_word():
            raise Bail
        return first, self.lower[self.i]

    def domain_item(self) -> Any:
        first, kw = self.section()
        self.i += 1
        t = self.t
        if kw == ":requirements":
            reqs = []
            while not self.at_close():
                reqs.append(self.name(self.word(_KEYWORD)))
            last = self.close()
            return _prop(t, "requirements", tuple(reqs), self.span(first, last))
        if kw in (":types", ":constants"):
            typed = self.typed(_NAME)
            last = self.close()
            return _prop(t, kw[1:], typed, self.span(first, last))
        if kw in (":predicates", ":functions"):
            preds = []
            while not self.at_close():
                self.open()
                pname = self.name(self.word(_NAME))
                params = self.typed(_VARIABLE)
                self.close()
                if kw == ":functions" and self.is_word() and self.toks[self.i] == "-":
                    self.i += 1
                    self.word(_NAME)
                preds.append(M.Predicate(pname, params))
            last = self.close()
            return _prop(t, kw[1:], tuple(preds), self.span(first, last))
        if kw in (":action", ":task", ":method"):
            name = self.token(self.word(_NAME))
            props = []
            while not self.at_close():
                props.append(self.prop(kw))
            last = self.close()
            return getattr(t, kw[1:])(self.meta(first, last), [name, *props])
        raise Bail

    def prop(self, owner: str) -> Any:
        if not self.is_word():
            raise Bail
        first = self.i
        kw = self.lower[first]
        self.i += 1
        value: Any
        if kw == ":parameters":
            self.open()
            value = self.typed(_VARIABLE)
            self.close()
            key = "parameters"
        elif kw in (":precondition", ":effect", ":constraints") and owner != ":task":
            value = self.gd()
            key = kw[1:]
        elif owner in (":method", ":htn") and kw == ":task":
            value = self.call()
            key = "task"
        elif owner in (":method", ":htn") and kw in (":subtasks", ":tasks", ":ordered-subtasks", ":ordered-tasks"):
            value = self.tasklist()
            key = "ordered-subtasks" if kw.startswith(":ordered") else "subtasks"
        elif owner in (":method", ":htn") and kw == ":ordering":
            value = self.order_list()
            key = "ordering"
        elif owner == ":method" and kw == ":probability" and self.is_word() and \
                _NUMBER.match(self.toks[self.i]) is not None:
            value = (float(self.toks[self.i]), self.name(self.i).span)
            self.i += 1
            key = "probability"
        else:
            raise Bail
        if owner == ":action" and key not in ("parameters", "precondition", "effect"):
            raise Bail
        return _prop(self.t, key, value, self.span(first, self.i - 1))

    def typed(self, pattern: re.Pattern[str]) -> tuple[M.Typed, ...]:
        out: list[M.Typed] = []
        group: list[int] = []
        while self.is_word():
            if self.toks[self.i] == "-":
                if not group:
                    raise Bail
                self.i += 1
                types = self.type()
                out.extend(M.Typed(self.name(g), types) for g in group)
                group = []
            else:
                group.append(self.word(pattern))
        out.extend(M.Typed(self.name(g)) for g in group)
        return tuple(out)

    def type(self) -> tuple[M.Name, ...]:
        if self.is_word():
            return (self.name(self.word(_NAME)),)
        self.open()
        self.expect("either")
        names = [self.name(self.word(_NAME))]
        while not self.at_close():
            names.append(self.name(self.word(_NAME)))
        self.close()
        return tuple(names)

    # -- HDDL networks ------------------------------------------------------------------------------
    def call(self) -> M.Call:
        first = self.open()
        name = self.name(self.word(_NAME))
        args = []
        while not self.at_close():
            args.append(self.name(self.term()))
        last = self.close()
        return M.Call(name, tuple(args), self.span(first, last))

    def term(self) -> int:
        i = self.i
        if not self.is_word():
            raise Bail
        s = self.toks[i]
        if (_VARIABLE if s[0] == "?" else _NAME).match(s) is None:
            raise Bail
        self.i = i + 1
        return i

    def subtask(self) -> M.Subtask:
        if self.is_word(1) and self.kinds[self.i] == _PUNCT and self.toks[self.i + 2] == "(" \
                and self.kinds[self.i + 2] == _PUNCT:
            first = self.open()
            label = self.name(self.word(_NAME))
            c = self.call()
            last = self.close()
            return M.Subtask(label, c, self.span(first, last))
        c = self.call()
        return M.Subtask(None, c, c.span)

    def _conjunction(self, item: Callable[[], T]) -> tuple[T, ...]:
        """``()``, one item, or ``(and item ...)``."""
        if self.i + 1 >= len(self.toks):
            raise Bail
        nxt = self.i + 1
        if self.kinds[nxt] == _PUNCT and self.toks[nxt] == ")":
            self.i += 2
            return ()
        if self.kinds[nxt] == 4 and self.lower[nxt] == "and":
            self.i += 2
            out = []
            while not self.at_close():
                out.append(item())
            self.close()
            return tuple(out)
        return (item(),)

    def tasklist(self) -> tuple[M.Subtask, ...]:
        return self._conjunction(self.subtask)

    def order_list(self) -> tuple[M.Order, ...]:
        return self._conjunction(self.order)

    def order(self) -> M.Order:
        first = self.open()
        self.expect("<")
        before = self.name(self.word(_NAME))
        after = self.name(self.word(_NAME))
        last = self.close()
        return M.Order(before, after, self.span(first, last))

    # -- formulas -----------------------------------------------------------------------------------
    def gd(self) -> M.Formula:
        first = self.open()
        if self.at_close():
            return M.Compound("and", (), self.span(first, self.close()))
        if not self.is_word():
            raise Bail
        op = self.lower[self.i]
        if op in ("and", "or"):
            self.i += 1
            parts = []
            while not self.at_close():
                parts.append(self.gd())
            return M.Compound(op, tuple(parts), self.span(first, self.close()))
        if op in ("not", "imply", "when"):
            self.i += 1
            parts = [self.gd()]
            if op != "not":
                parts.append(self.gd())
            return M.Compound(op, tuple(parts), self.span(first, self.close()))
        if op in ("exists", "forall"):
            self.i += 1
            self.open()
            variables = self.typed(_VARIABLE)
            self.close()
            body = self.gd()
            return M.Quantified(op, variables, body, self.span(first, self.close()))
        if op == "sortof":
            self.i += 1
            var = self.name(self.word(_VARIABLE))
            if not (self.is_word() and self.toks[self.i] == "-"):
                raise Bail
            self.i += 1
            typ = self.name(self.word(_NAME))
            return M.Sortof(var, typ, self.span(first, self.close()))
        head = self.i
        if op in _COMPARE:
            self.i += 1
        else:
            self.word(_NAME)
        args: list[Any] = []
        plain = True
        while not self.at_close():
            a = self.arg()
            if not isinstance(a, int):
                plain = False
            args.append(a)
        last = self.close()
        span = self.span(first, last)
        if plain and (op not in _COMPARE or (op == "=" and len(args) == 2)):
            return M.Atom(self.name(head), tuple(self.name(a) for a in args), span)
        values = tuple(self.toks[a] if isinstance(a, int) else a for a in args)
        return M.Numeric(op, self.toks[head], values, span)

    def arg(self) -> int | float | tuple[Any, ...]:
        """A term (its token index), a number, or a function term ``(f a b)`` as a tuple of strings."""
        if self.is_word():
            s = self.toks[self.i]
            if _NUMBER.match(s) is not None:
                self.i += 1
                return float(s)
            return self.term()
        self.open()
        head = self.toks[self.word(_NAME)]
        parts: list[Any] = [head]
        while not self.at_close():
            a = self.arg()
            parts.append(self.toks[a] if isinstance(a, int) else a)
        self.close()
        return tuple(parts)

    # -- problem ------------------------------------------------------------------------------------
    def problem_item(self) -> Any:
        i = self.i
        if i < len(self.toks) and self.kinds[i] in (_INIT, _GOAL):
            tok = Token("INIT_FAST" if self.kinds[i] == _INIT else "GOAL_FAST", self.toks[i], self.starts[i])
            self.i += 1
            fast = self.t.init_fast if self.kinds[i] == _INIT else self.t.goal_fast
            return fast(None, [tok])
        first, kw = self.section()
        self.i += 1
        t = self.t
        if kw == ":domain":
            name = self.name(self.word(_NAME))
            return _prop(t, "domain_name", name, self.span(first, self.close()))
        if kw == ":requirements":
            reqs = []
            while not self.at_close():
                reqs.append(self.name(self.word(_KEYWORD)))
            return _prop(t, "requirements", tuple(reqs), self.span(first, self.close()))
        if kw == ":objects":
            typed = self.typed(_NAME)
            return _prop(t, "objects", typed, self.span(first, self.close()))
        if kw == ":htn":
            props = []
            while not self.at_close():
                props.append(self.prop(":htn"))
            return t.htn(self.meta(first, self.close()), props)
        if kw == ":goal":
            g = self.gd()
            return _prop(t, "goal", g, self.span(first, self.close()))
        if kw == ":metric":
            head = self.word(_NAME)
            value = self.arg()
            span = self.span(first, self.close())
            arg = self.toks[value] if isinstance(value, int) else value
            return _prop(t, "metric", M.Numeric(self.lower[head], self.toks[head], (arg,), span), span)
        raise Bail  # a non-flat :init, :metric, unknown sections: the reference grammar


def _prop(model: Any, key: str, value: Any, span: Span) -> Prop:
    return Prop(key, value, span)


def read_fast(text: str, path: str, model: Any) -> M.Domain | M.Problem:
    """Parse with the fast reader; raise :class:`Bail` when the reference grammar must decide.

    ``model`` is a fresh ``parse._ToModel`` whose diagnostics collector must stay empty (checked by the
    caller): any diagnostic the transformer logic reports sends the file to the reference path.
    """
    try:
        return FastReader(text, path, model).file()
    except IndexError:
        raise Bail from None

