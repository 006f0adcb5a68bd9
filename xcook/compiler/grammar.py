"""The LALR parsers of xcook's grammars (package data), and what their front ends share: spans of tokens,
keyword properties, syntax errors in the user's words.

The parsers are built once per process, their tables cached on disk.

Building a grammar's LALR tables takes about 0.1 s, more than the rest of ``xcook check`` on a small spec.
lark keeps them in a cache file whose first line is a hash of the grammar text, the options and lark's
and Python's versions; a file whose hash does not match (or that cannot be read) is ignored and rebuilt,
so later processes load the tables in a few milliseconds. The cache lives in ``$XCOOK_CACHE``, else ``~/.cache/xcook``
(where ``xcook data fetch`` keeps its downloads); where it cannot be written the parser is built each time.
lark stores the tables with pickle, so the folder should be writable by you alone (as ``~/.cache`` is).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable
from importlib.resources import files
from pathlib import Path
from typing import Any

import lark
from lark import Lark, Token, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from xcook.diagnostics import Diagnostics, Kind, Span, split_lines


def cache_dir() -> Path:
    """Where xcook keeps files it can rebuild at any time (parser tables)."""
    return Path(os.environ.get("XCOOK_CACHE") or Path.home() / ".cache" / "xcook")


def load_parser(package: str, name: str, **options: Any) -> Lark:
    """The LALR parser of the grammar file ``name`` in ``package``, from the cache when it is valid."""
    grammar = files(package).joinpath(name).read_text(encoding="utf-8")
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return Lark(grammar, parser="lalr", **options)
    py = f"{sys.version_info[0]}.{sys.version_info[1]}"
    cache = folder / f"{Path(name).stem}-lark{lark.__version__}-py{py}.cache"
    return Lark(grammar, parser="lalr", cache=str(cache), **options)


# What a terminal means, in words, for "expected ..." messages.
TERMINAL_WORDS = {
    "LPAR": "'('",
    "RPAR": "')'",
    "NAME": "a name",
    "VARIABLE": "a ?variable",
    "NUMBER": "a number",
    "STRING": 'a layout row in double quotes ("...")',
    "REQ": "a requirement such as :typing",
    "_DASH": "'-' and a type",
    "_DEFINE": "'define'",
    "_DOMAIN": "'domain'",
    "_PROBLEM": "'problem'",
    "_AND": "'and'",
    "_NOT": "'not'",
    "_EQ": "'='",
    "_LT": "'<'",
    "_OR": "'or'",
    "_IMPLY": "'imply'",
    "_EXISTS": "'exists'",
    "_FORALL": "'forall'",
    "_WHEN": "'when'",
    "_SORTOF": "'sortof'",
    "_EITHER": "'either'",
    "_DOMAIN_KW": "':domain'",
    "_SUBTASK_FLAG": "':subtask'",
    "KEYWORD": "a :keyword",
    "COMPARE": "a comparison (<, <=, =, >=, >)",
    "ANY": "a name or number",
    "$END": "the end of the file",
}


def _keyword_words(name: str) -> str:
    """A grammar terminal in the user's words (a section keyword ``_TYPES`` is ``:types``); never a token name."""
    if name.startswith("_") and name[1:].replace("_", "").isalpha() and name[1:].isupper():
        return ":" + name[1:].lower().replace("_", "-")
    return "something else"


def describe_expected(expected: Iterable[str]) -> str:
    words = sorted({TERMINAL_WORDS.get(t, _keyword_words(t)) for t in expected})
    if not words:
        return "something else"
    if len(words) > 6:
        words = words[:6] + ["..."]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " or " + words[-1]


def token_span(path: str, tok: Token) -> Span:
    return Span(path, tok.line or 0, tok.column or 0, tok.end_line or 0, tok.end_column or 0)


def meta_span(path: str, meta: Any) -> Span | None:
    if getattr(meta, "empty", True):
        return None
    return Span(path, meta.line, meta.column, meta.end_line, meta.end_column)


class Prop:
    """A section or keyword property (``:duration ...``) with its value and span: what the transformers'
    rules (and the fast HDDL reader) return for their owner to assemble."""

    __slots__ = ("key", "value", "span", "parts")

    def __init__(self, key: str, value: Any, span: Span | None, parts: dict[str, Span] | None = None) -> None:
        self.key, self.value, self.span = key, value, span
        self.parts = parts or {}  # spans of the property's pieces, e.g. "duration.human"


def _keyword(key: str) -> Any:
    """A transformer rule that returns its one child as the value of the keyword ``key``."""

    @v_args(meta=True)
    def rule(self: KeywordRules, meta: Any, c: list[Any]) -> Prop:
        return Prop(key, c[0], self._span(meta))

    return rule


class KeywordRules:
    """The transformer rules both grammars share: a section or property that holds one value (a list, a
    formula, a task network), returned as a :class:`Prop` at the rule's span; and the assembly of a
    declaration's properties and of a domain's or problem's sections."""

    _span: Callable[[Any], Span | None]  # the transformer's: the span of a rule's meta
    diags: Diagnostics

    parameters = _keyword("parameters")
    precondition = _keyword("precondition")
    effect = _keyword("effect")
    method_task = _keyword("task")
    subtasks = _keyword("subtasks")
    ordered_subtasks = _keyword("ordered-subtasks")
    ordering = _keyword("ordering")
    types = _keyword("types")
    constants = _keyword("constants")
    objects = _keyword("objects")
    goal = _keyword("goal")

    def _props(self, owner: str, props: list[Prop], allowed: set[str]) -> tuple[dict[str, Any], dict[str, Span],
                                                                                 list[Any]]:
        """A declaration's properties: each allowed one once (else an error at it) with its span and its
        parts' spans, and the values of the unknown ones the grammar kept (key ``?``: HDDL's unsupported)."""
        values: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        unknown: list[Any] = []
        for p in props:
            if p.key == "?":
                unknown.append(p.value)
            elif p.key not in allowed:
                self.diags.error(Kind.SYNTAX, f"':{p.key}' is not allowed in {owner}", p.span)
            elif p.key in values:
                self.diags.error(Kind.DUPLICATE, f"':{p.key}' given twice in {owner}", p.span)
            else:
                values[p.key] = p.value
                if p.span is not None:
                    spans[p.key] = p.span
                spans.update(p.parts)
        return values, spans, unknown

    def _sections(self, items: list[Any], fields: dict[str, Any], spans: dict[str, Span],
                  kinds: dict[type, str]) -> None:
        """Sections (a :class:`Prop` each, once) into ``fields`` and their (and their parts') ``spans``;
        declarations appended to the list of their kind."""
        for item in items:
            if isinstance(item, Prop):
                if item.key in fields:
                    self.diags.error(Kind.DUPLICATE, f"section ':{item.key}' given twice", item.span)
                    continue
                fields[item.key] = item.value
                if item.span is not None:
                    spans[item.key] = item.span
                spans.update(item.parts)
            else:
                fields[kinds[type(item)]].append(item)


def syntax_diagnostic(path: str, text: str, err: UnexpectedInput) -> tuple[Kind, str, Span]:
    line, col = err.line or 0, err.column or 0
    if isinstance(err, UnexpectedToken):
        tok = err.token
        if tok.type == "$END":
            found = "end of the file"
            line, col = end_position(text)
        else:
            found = f"'{tok}'"
        message = f"unexpected {found}; expected {describe_expected(err.accepts or err.expected)}"
        expected = set(err.accepts or err.expected)
        closed = _closed_early(text, tok) if tok.type != "$END" and expected == {"_DEFINE"} else None
        if closed is not None:  # an extra ')' closed a define: point at that ')' and name what follows
            message = (f"this ')' closes the '(define' of line {closed[2]}, but '({tok}' follows at line {line}: "
                       "is there an extra ')' here or just before?")
            line, col = closed[0], closed[1]
    elif isinstance(err, UnexpectedCharacters):
        pos = err.pos_in_stream or 0
        ch = text[pos] if pos < len(text) else "?"
        message = f"unexpected character {ch!r}"
        if err.allowed:
            message += f"; expected {describe_expected(err.allowed)}"
    elif isinstance(err, UnexpectedEOF):
        line, col = end_position(text)
        message = f"unexpected end of the file; expected {describe_expected([str(t) for t in err.expected])}"
    else:  # pragma: no cover - lark has no other kinds
        message = str(err)
    return Kind.SYNTAX, message, Span(path, max(line, 1), max(col, 1))


def _closed_early(text: str, tok: Token) -> tuple[int, int, int] | None:
    """When ``tok`` (not 'define') follows a '(' at the top level, after a define was closed: the (line, col)
    of the ')' that closed that define, and the define's line; else None."""
    depth, line, col = 0, 1, 0
    opened = closed = None
    i, end = 0, tok.start_pos or 0
    while i < end:
        ch = text[i]
        col += 1
        if ch == "\n":
            line, col = line + 1, 0
        elif ch == ";":
            while i + 1 < end and text[i + 1] != "\n":
                i += 1
        elif ch == '"':
            while i + 1 < end and text[i + 1] not in '"\n':
                i, col = i + 1, col + 1
            i, col = i + 1, col + 1
        elif ch == "(":
            if depth == 0:
                opened = line
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0 and opened is not None:
                closed = (line, col, opened)
        i += 1
    return closed if depth == 1 else None


def end_position(text: str) -> tuple[int, int]:
    lines = split_lines(text.rstrip()) or [""]
    return len(lines), len(lines[-1]) + 1
