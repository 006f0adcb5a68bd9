"""Pass 1 for YAML: ``.yaml`` source -> :class:`~xcook.compiler.spec.Spec`, with line and column kept.

Every mapping gets its span (``__span__``) and its values' spans (``__spans__``), every string
remembers where it starts, so both YAML errors, schema errors and later semantic errors point into
the YAML file.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml
from pydantic import ValidationError

from xcook.compiler import spec as S
from xcook.compiler.parse import parse_fragment
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


class FragmentError(ValueError):
    """A syntax error inside a YAML string, with its exact position."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        super().__init__("; ".join(d.message for d in diagnostics))
        self.diagnostics = diagnostics


def _read_fragment(text: str, rule: str, span: Span | None) -> Any:
    """A literal or task call written as a string, read with the text grammar (see ``spec._from_text``)."""
    try:
        return parse_fragment(text, rule, span)
    except XcookError as err:
        raise FragmentError(err.diagnostics) from None


class SpannedStr(str):
    span: Span | None = None


def _span(path: str, node: yaml.Node) -> Span:
    m, e = node.start_mark, node.end_mark
    return Span(path, m.line + 1, m.column + 1, e.line + 1, e.column + 1)


MAX_DEPTH = 64  # nesting of YAML collections (a spec needs about 6)
MAX_INT_DIGITS = 30
MAX_VALUES = 500_000  # values of the document with every alias expanded (a 1 MB file without aliases has fewer)


def _expanded_size(node: yaml.Node, memo: dict[int, int]) -> int:
    """How many values ``node`` stands for once aliases (shared nodes) are expanded."""
    got = memo.get(id(node))
    if got is not None:
        return got
    if isinstance(node, yaml.SequenceNode):
        size = 1 + sum(_expanded_size(c, memo) for c in node.value)
    elif isinstance(node, yaml.MappingNode):
        size = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
    else:
        size = 1
    memo[id(node)] = size
    return size


class _Loader(yaml.SafeLoader):
    """The safe loader with spans, YAML 1.2 booleans (``yes``/``on`` are strings), bounded nesting and integers,
    duplicate keys refused (a ``<<`` merge may be overridden)."""

    path = "<string>"
    depth = 0
    unquoted: list[Diagnostic]  # ``[?a - agent]``: '?' made a mapping of what was meant as a string
    restore: dict[int, str] = {}  # stand-in -> the line separator it stands for (see :func:`_stand_ins`)

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def get_single_data(self) -> Any:
        node = self.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, {}) > MAX_VALUES:  # an alias bomb: few bytes, a huge document
            raise yaml.composer.ComposerError(None, None, f"the document expands to more than {MAX_VALUES:,} "
                                              "values through its aliases", node.start_mark)
        self.unquoted = []
        data = self.construct_document(node)
        if self.unquoted:
            raise XcookError(self.unquoted)
        return data

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, TypeError, OverflowError) as err:  # e.g. `!!float x`, `!!timestamp 2020-99-99`
            raise yaml.constructor.ConstructorError(None, None, f"cannot read {node.tag.rsplit(':', 1)[-1]} value "
                                                    f"{str(getattr(node, 'value', ''))[:40]!r}: {err}",
                                                    node.start_mark) from None

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        digits = sum(ch.isdigit() for ch in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(None, None, f"an integer of {digits} digits is out of range "
                                                    f"(at most {MAX_INT_DIGITS})", node.start_mark)
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:
        value = float(super().construct_yaml_float(node))
        if not math.isfinite(value):  # ``1e309``, ``.inf``: no field takes it, ``xcook fmt`` could not write it
            raise yaml.constructor.ConstructorError(None, None, f"the number {str(node.value)[:40]} is not finite",
                                                    node.start_mark)
        return value

    def construct_yaml_str(self, node: yaml.ScalarNode) -> SpannedStr:
        value = SpannedStr(str(self.construct_scalar(node)).translate(self.restore))
        span = _span(self.path, node)
        if node.style in ("'", '"'):  # the text starts after the quote
            span = Span(span.path, span.line, span.col + 1, span.end_line, span.end_col)
        value.span = span
        return value

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        self._question_key(node)
        seen: set[str] = set()
        for k, _ in node.value:  # the keys written here; merged keys (``<<``) may be overridden
            if isinstance(k, yaml.ScalarNode) and k.tag != "tag:yaml.org,2002:merge":
                if k.value in seen:
                    raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{k.value}'", k.start_mark)
                seen.add(k.value)
        mapping = super().construct_mapping(node, deep=True)  # flattens merges into node.value, own keys last
        spans = {str(k.value): _span(self.path, v) for k, v in node.value if isinstance(k, yaml.ScalarNode)}
        mapping["__span__"] = _span(self.path, node)
        mapping["__spans__"] = spans
        return mapping


    def _question_key(self, node: yaml.MappingNode) -> None:
        """A flow mapping written as ``?x ...`` is almost always a string that needed quotes."""
        mark = node.start_mark
        if not (node.flow_style and mark.buffer and mark.buffer[mark.pointer] == "?" and len(node.value) == 1):
            return
        k, v = node.value[0]
        if isinstance(k, yaml.ScalarNode) and isinstance(v, yaml.ScalarNode) and not v.value:
            text = "?" + str(k.value)
            self.unquoted.append(Diagnostic(Kind.YAML, f"'{text}' must be quoted: in YAML a value that starts with "
                                            f"'?' inside [...] or {{...}} begins a mapping key; write \"{text}\"",
                                            _span(self.path, node)))


_Loader.add_constructor("tag:yaml.org,2002:str", _Loader.construct_yaml_str)
_Loader.add_constructor("tag:yaml.org,2002:map", _Loader.construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _Loader.construct_yaml_float)
# YAML 1.2 booleans: only true/false; YAML 1.1's yes/no/on/off/y/n stay strings (so `speed: yes` is an error)
_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
# YAML 1.2 floats also without a dot: 1e20, 2E-3 (YAML 1.1 reads them as strings)
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$"),
                              list("-+0123456789"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))


SEPARATORS = "\x85\u2028\u2029"  # PyYAML (YAML 1.1) breaks lines at these; YAML 1.2 and xcook do not


def _stand_ins(text: str) -> tuple[str, dict[int, str]]:
    """``text`` with each of :data:`SEPARATORS` replaced by a private-use character it does not
    contain, and the map back: PyYAML then neither ends a comment nor counts a line at them (a spec
    with U+2028 in a comment failed lines later, every position after one was a line off), and a
    string keeps them as they were written."""
    if not any(c in text for c in SEPARATORS):
        return text, {}
    free = (chr(c) for c in range(0xE000, 0xF900) if chr(c) not in text)
    stand = {sep: next(free) for sep in SEPARATORS}
    return text.translate({ord(k): v for k, v in stand.items()}), {ord(v): k for k, v in stand.items()}


def load_yaml(text: str, path: str) -> Any:
    text, restore = _stand_ins(text)
    try:
        loader = _Loader(text)  # the reader checks every character of a str here
    except yaml.reader.ReaderError as err:
        raise XcookError([Diagnostic(Kind.YAML, f"character U+{err.character:04X} is not allowed in YAML",
                                     _offset_span(text, path, err.position))]) from None
    loader.path = path
    loader.restore = restore
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        span = Span(path, mark.line + 1, mark.column + 1) if mark else Span(path, 1, 1)
        message = " ".join(str(x) for x in (err.context, err.problem) if x)
        raise XcookError([Diagnostic(Kind.YAML, message or "invalid YAML", span)]) from None
    except yaml.YAMLError as err:
        raise XcookError([Diagnostic(Kind.YAML, str(err), Span(path, 1, 1))]) from None
    finally:
        loader.dispose()


def _offset_span(text: str, path: str, offset: int) -> Span:
    line = text.count("\n", 0, offset) + 1
    return Span(path, line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _locate(data: Any, loc: tuple[int | str, ...], path: str) -> Span:
    """The span of the value at a pydantic error location (the nearest one that has a span)."""
    best = data.get("__span__") if isinstance(data, dict) else None
    current = data
    for part in loc:
        if isinstance(current, dict) and isinstance(part, str):
            best = current.get("__spans__", {}).get(part, best)
            current = current.get(part)
        elif isinstance(current, list) and isinstance(part, int) and 0 <= part < len(current):
            current = current[part]
            best = current.get("__span__", best) if isinstance(current, dict) else getattr(current, "span", best)
        else:
            break
    return best or Span(path, 1, 1)


def _schema_message(err: dict[str, Any]) -> str:
    field = ".".join(str(p) for p in err["loc"] if not str(p).startswith("function-")) or "spec"
    if err["type"] == "extra_forbidden":
        return f"unknown field '{err['loc'][-1]}'"
    if err["type"] == "missing":
        return f"missing field '{field}'"
    return f"{field}: {str(err['msg']).removeprefix('Value error, ')}"


def parse_yaml(text: str, path: str = "<string>") -> S.Spec:
    data = load_yaml(text, path)
    if not isinstance(data, dict):
        raise XcookError([Diagnostic(Kind.SCHEMA, "a YAML spec is a mapping with 'domain' and 'problem'",
                                     Span(path, 1, 1))])
    try:
        return S.Spec.model_validate(data, context={"fragment": _read_fragment})
    except ValidationError as exc:
        diags = Diagnostics()
        for err in exc.errors():
            cause = (err.get("ctx") or {}).get("error")
            if isinstance(cause, FragmentError):
                diags.extend(cause.diagnostics)
                continue
            loc = tuple(p for p in err["loc"] if not str(p).startswith("function-"))
            diags.error(Kind.SCHEMA, _schema_message({**err, "loc": loc}), _locate(data, loc, path))
        diags.check()
        raise  # pragma: no cover - check() raised
