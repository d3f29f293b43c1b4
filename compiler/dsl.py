"""The ``.vlb`` DSL: a compact text syntax for exactly the task spec YAML describes.

One statement per line, ``#`` starts a comment, a trailing ``\\`` continues a line::

    version 1
    task pouring "Pour the water from the bottle into the mug."
    robot p1
    demo "pouring_demo.npz"

    object bottle "the water bottle" rigid centroid
    object mug "the red mug" rigid centroid oriented

    skill approach_bottle right SC on bottle
    skill pour both SI on mug segment 9.0 to 12.5

    tolerances reobserve_m 0.01 geometry_m 0.01
    interpolation_n 6
    compensation base_m 0.02 z_m 0.01

A dotted name (``object pouring.mug unoriented``) reuses a declaration of an included
spec (``include pouring "pouring.yaml"``), like ``use:`` in YAML. The text is parsed
(lark, LALR) into the same plain document the YAML loader builds, with the position of
every token, so :func:`vlbc.compiler.spec_loader.validate_document` validates both
syntaxes with the same located messages. :func:`format_dsl` writes a document back
as canonical DSL text (comments are not kept). The grammar is explained in
``docs/dsl.md``.
"""

from __future__ import annotations

import difflib
import functools
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from typing import Any, Final

import lark

from .errors import SourceLocation, SpecError
from .spec_document import Loc, SpecDocument
from .spec_limits import ValueCounter, check_string_length, check_text_size

DSL_SUFFIX: Final = ".vlb"
"""File suffix of specs written in the DSL."""

# --------------------------------------------------------------------------- grammar

_KIND_WORDS: Final = ("rigid", "articulated", "deformable")
_ANCHOR_WORDS: Final = ("centroid", "contact_point", "corner", "quantile")
_ARM_WORDS: Final = ("left", "right", "both", "either")
_TYPE_WORDS: Final = {"SI": "state_invariant", "SC": "state_conditioned"}
_PACE_WORDS: Final = ("optimal", "demonstrated")
_TOLERANCE_KEYS: Final = ("reobserve_m", "geometry_m")
_COMPENSATION_KEYS: Final = ("base_m", "z_m")

_KEYWORDS: Final = (
    "version",
    "task",
    "robot",
    "demo",
    "include",
    "object",
    "skill",
    "tolerances",
    "interpolation_n",
    "compensation",
    *_KIND_WORDS,
    *_ANCHOR_WORDS,
    "oriented",
    "unoriented",
    "part_of",
    "as",
    *_ARM_WORDS,
    *_TYPE_WORDS,
    "on",
    "after",
    "segment",
    "auto",
    "to",
    "pace",
    *_PACE_WORDS,
    *_TOLERANCE_KEYS,
    *_COMPENSATION_KEYS,
)

_WORD_CHAR = r"A-Za-z0-9_+\-"
NAME_PATTERN: Final = re.compile(rf"[A-Za-z_][{_WORD_CHAR}]*")
"""A bare word of the DSL (names that need no quotes)."""
REF_PATTERN: Final = re.compile(rf"[A-Za-z_][{_WORD_CHAR}]*\.[A-Za-z_][{_WORD_CHAR}]*")
"""A bare ``alias.name`` reference to an included declaration."""


def _kw(word: str) -> str:
    return "KW_" + word.upper()


def _words(words: Sequence[str]) -> str:
    return " | ".join(_kw(w) for w in words)


# Keywords are regexes that refuse to end inside a longer word ("rigidly" is a name, not
# "rigid" + "ly"); the contextual lexer only tries the terminals a parser state accepts,
# so a keyword is still a valid name wherever a name is expected ("skill left left ...").
_GRAMMAR: Final = (
    rf"""
start: _line*
_line: _statement? _NL
_statement: version | task | robot | demo | include | object | skill
          | tolerances | interpolation | compensation

version: KW_VERSION NUMBER
task: KW_TASK word STRING?
robot: KW_ROBOT word
demo: KW_DEMO path
include: KW_INCLUDE word path
object: KW_OBJECT target object_prop*
skill: KW_SKILL target skill_prop*
tolerances: KW_TOLERANCES tolerance*
interpolation: KW_INTERPOLATION_N NUMBER
compensation: KW_COMPENSATION offset*

word: NAME | STRING
path: STRING | NAME | REF
target: NAME | REF | STRING
tolerance: ({_words(_TOLERANCE_KEYS)}) NUMBER
offset: ({_words(_COMPENSATION_KEYS)}) NUMBER

object_prop: STRING                           -> prompt
           | ({_words(_KIND_WORDS)})          -> kind
           | ({_words(_ANCHOR_WORDS)})        -> anchor
           | (KW_ORIENTED | KW_UNORIENTED)    -> orientation
           | KW_PART_OF word                  -> part_of
           | KW_AS word                       -> rename
skill_prop: ({_words(_ARM_WORDS)})            -> arm
          | ({_words(tuple(_TYPE_WORDS))})    -> type
          | KW_ON word                        -> on
          | KW_AFTER word ("," word)*         -> after
          | KW_SEGMENT KW_AUTO                -> segment_auto
          | KW_SEGMENT NUMBER KW_TO NUMBER    -> segment_span
          | KW_PACE ({_words(_PACE_WORDS)})    -> pace
          | KW_CORNER word                    -> corner
          | KW_QUANTILE NUMBER                -> quantile
          | KW_AS word                        -> rename

REF.2: /{REF_PATTERN.pattern}/
NAME.1: /{NAME_PATTERN.pattern}/
NUMBER: /[+-]?(\d[\d_]*(\.[\d_]*)?|\.\d[\d_]*)([eE][+-]?\d+)?(?![{_WORD_CHAR}.])/
STRING: /"([^"\\\n\r]|\\[^\n\r])*"/
_NL: /\r?\n/
COMMENT: /#[^\r\n]*/
%ignore COMMENT
%ignore /[ \t]+/
%ignore /\\[ \t]*\r?\n/
"""
    + "\n".join(f"{_kw(w)}.3: /{w}(?![{_WORD_CHAR}])/" for w in _KEYWORDS)
    + "\n"
)

# Readable names of the terminals, for "expected ..." in syntax errors.
_TERMINAL_WORDS: Final = {
    "NAME": "a name",
    "REF": "alias.name",
    "NUMBER": "a number",
    "STRING": 'a "quoted string"',
    "_NL": "the end of the line",
    "$END": "the end of the file",
    **{_kw(w): f"'{w}'" for w in _KEYWORDS},
}

_STATEMENT_KEYS: Final = {
    "version": "version",
    "task": "task",
    "robot": "robot",
    "demo": "demo",
    "interpolation": "interpolation_n",
}


_VALUE_TERMINALS: Final = ("NAME", "REF", "NUMBER", "STRING", *(_kw(w) for w in _KEYWORDS))
"""The tokens counted against :data:`~vlbc.compiler.spec_limits.MAX_SPEC_VALUES`: words, strings, numbers."""

_COUNTING: ContextVar[tuple[ValueCounter, str] | None] = ContextVar("vlbc_dsl_counting", default=None)
"""The counter and file name of the parse in progress (the cached parser's lexer calls :func:`_count`)."""


def _count(token: lark.Token) -> lark.Token:
    """Count one value token as the lexer reads it; the one past the limit stops the parse."""
    counting = _COUNTING.get()
    if counting is not None:
        counter, path = counting
        counter.add(lambda: SourceLocation(path, token.line or 1, token.column or 1))
    return token


@contextmanager
def _counting_values(path: str) -> Iterator[None]:
    handle = _COUNTING.set((ValueCounter(), path))
    try:
        yield
    finally:
        _COUNTING.reset(handle)


@functools.lru_cache(maxsize=1)
def _parser() -> lark.Lark:
    callbacks = dict.fromkeys(_VALUE_TERMINALS, _count)
    return lark.Lark(
        _GRAMMAR, parser="lalr", lexer="contextual", propagate_positions=False, lexer_callbacks=callbacks
    )


def grammar_text() -> str:
    """The lark grammar of the DSL (for documentation and tools)."""
    return _GRAMMAR


# --------------------------------------------------------------------------- parsing


def parse_dsl(text: str, path: str = "<string>") -> SpecDocument:
    """Parse DSL text into the plain spec document the YAML loader would build.

    Args:
        text: the DSL text.
        path: the name used in error locations.

    Returns:
        The document with the position of every value and field, not yet validated.

    Raises:
        SpecError: a syntax error (located, with the tokens expected there), a field
            given twice, or a text, string or value count over the limits of
            :mod:`vlbc.compiler.spec_limits` (values are counted as they are read).
    """
    check_text_size(text, path)
    source = text if text.endswith("\n") else text + "\n"
    try:
        with _counting_values(path):
            tree = _parser().parse(source)
    except lark.exceptions.UnexpectedInput as exc:
        raise _syntax_error(exc, source, path) from None
    builder = _Builder(path, source)
    for statement in tree.children:
        assert isinstance(statement, lark.Tree)
        builder.statement(statement)
    if not builder.root:
        raise SpecError(SourceLocation(path, 1, 1), "the spec file is empty", "the task spec statements")
    return builder.document()


def _syntax_error(exc: lark.exceptions.UnexpectedInput, text: str, path: str) -> SpecError:
    expected: set[str] = set()
    if isinstance(exc, lark.exceptions.UnexpectedToken):
        token = exc.token
        expected = set(exc.expected)
        if token.type == "$END":
            where = SourceLocation(path, *_end_position(text))
            found = "the end of the file"
        else:
            where = SourceLocation(path, token.line or 1, token.column or 1)
            found = _describe_token(token)
    elif isinstance(exc, lark.exceptions.UnexpectedCharacters):
        expected = set(exc.allowed or ())
        where = SourceLocation(path, exc.line, exc.column)
        pos = exc.pos_in_stream or 0
        char = text[pos] if 0 <= pos < len(text) else ""
        found = f"character {char!r}"
        if char == '"':
            found += " (a string that does not end on its line?)"
        elif char == "\\":
            found += " (a '\\' continues a line only at its end)"
    else:  # pragma: no cover - lark's only other case is UnexpectedEOF of non-LALR parsers
        where = SourceLocation(path, exc.line or 1, exc.column or 1)
        found = "input"
    words = sorted({_TERMINAL_WORDS.get(t, t.lower()) for t in expected if not t.startswith("__")})
    words.sort(key=lambda w: (not w.startswith("'"), w))  # keywords first, then token kinds
    problem = f"syntax error: unexpected {found}" + _did_you_mean(found, expected)
    return SpecError(where, problem, _one_of(words))


def _one_of(words: Sequence[str]) -> str:
    if len(words) <= 1:
        return "".join(words)
    return ", ".join(words[:-1]) + " or " + words[-1]


# Words of the YAML syntax that have a DSL keyword of their own.
_YAML_WORDS: Final = {"state_conditioned": "SC", "state_invariant": "SI", "true": "oriented"}


def _did_you_mean(found: str, expected: set[str]) -> str:
    """A hint for a misspelled keyword: ``found`` is ``name 'rigidd'`` and the like."""
    match = re.fullmatch(r"name '(.*)'", found)
    if match is None:
        return ""
    word = match.group(1)
    keywords = [t.removeprefix("KW_").lower() for t in expected if t.startswith("KW_")]
    spelled = {w.lower(): w for w in _KEYWORDS}
    candidates = [spelled[k] for k in keywords if k in spelled]
    close = difflib.get_close_matches(word, candidates, n=1, cutoff=0.7)
    suggestion = _YAML_WORDS.get(word) if _YAML_WORDS.get(word) in candidates else None
    suggestion = suggestion or (close[0] if close else None)
    return f"; did you mean '{suggestion}'?" if suggestion else ""


def _describe_token(token: lark.Token) -> str:
    if token.type == "_NL":
        return "end of line"
    kind = _TERMINAL_WORDS.get(token.type, "token")
    if token.type.startswith("KW_"):
        kind = "keyword"
    value = str(token)
    return f"{kind.removeprefix('a ').removeprefix('an ')} {value[:40]!r}"


def _end_position(text: str) -> tuple[int, int]:
    body = text.rstrip("\n")
    line = body.count("\n") + 1
    return line, len(body) - (body.rfind("\n") + 1) + 1


@dataclass(frozen=True)
class _Field:
    """One field taken from the text, with the tokens where its key and value were written."""

    key: str
    value: object
    key_at: lark.Token
    value_at: lark.Token


class _Builder:
    """Turns the parse tree into the plain document and its position tables."""

    def __init__(self, path: str, text: str) -> None:
        self.path = path
        self.root: dict[str, object] = {}
        self.starts: dict[Loc, SourceLocation] = {(): SourceLocation(path, 1, 1)}
        self.keys: dict[Loc, SourceLocation] = {}
        self.ends: dict[Loc, tuple[int, int]] = {(): (text.count("\n") + 1, 1)}

    def document(self) -> SpecDocument:
        return SpecDocument(self.path, self.root, self.starts, self.keys, self.ends)

    def at(self, token: lark.Token) -> SourceLocation:
        return SourceLocation(self.path, token.line or 1, token.column or 1)

    def statement(self, tree: lark.Tree) -> None:
        kind = str(tree.data)
        keyword, *parts = tree.children
        keyword = _token(keyword)
        if kind in ("object", "skill"):
            self.entry(kind, keyword, parts)
        elif kind == "include":
            self.include(keyword, _word(parts[0]), _word(parts[1]))
        elif kind in ("tolerances", "compensation"):
            self.settings(kind, keyword, parts)
        else:
            value = _word(parts[0])
            self.put(self.root, (), _Field(_STATEMENT_KEYS[kind], self.value(value), keyword, value))
            if len(parts) > 1:  # the task's description
                text = _token(parts[1])
                self.put(self.root, (), _Field("description", self.value(text), text, text))

    def put(self, target: dict[str, object], parent: Loc, item: _Field, what: str = "") -> None:
        """Set one field of the mapping at ``parent``, refusing a field given twice."""
        loc = (*parent, item.key)
        if item.key in target:
            first = self.keys[loc]
            what = what or f"'{item.key}'"
            raise SpecError(
                self.at(item.key_at),
                f"{what} given twice (first written at line {first.line}, column {first.column})",
                f"{what} at most once",
            )
        target[item.key] = item.value
        self.keys[loc] = self.at(item.key_at)
        self.starts[loc] = self.at(item.value_at)
        self.ends[loc] = _token_end(item.value_at)

    def mapping(self, parent: Loc, key: str, keyword: lark.Token) -> dict[str, object]:
        """The mapping ``key`` of the root, created at its first statement."""
        existing = self.root.get(key)
        if isinstance(existing, dict):
            return existing
        created: dict[str, object] = {}
        self.put(self.root, parent, _Field(key, created, keyword, keyword))
        return created

    def include(self, keyword: lark.Token, alias: lark.Token, target: lark.Token) -> None:
        includes = self.mapping((), "include", keyword)
        name = self.value(alias)
        assert isinstance(name, str)
        self.put(includes, ("include",), _Field(name, self.value(target), alias, target), f"include '{name}'")
        self.ends[("include",)] = _token_end(target)

    def entry(self, kind: str, keyword: lark.Token, parts: Sequence[object]) -> None:
        section = "objects" if kind == "object" else "skills"
        entries = self.root.get(section)
        if not isinstance(entries, list):
            entries = []
            self.put(self.root, (), _Field(section, entries, keyword, keyword))
        loc: Loc = (section, len(entries))
        fields: dict[str, object] = {}
        entries.append(fields)
        self.starts[loc] = self.at(keyword)
        target = _word(parts[0])
        key = "name" if target.type == "NAME" else "use"
        self.put(fields, loc, _Field(key, self.value(target), target, target))
        last = target
        for prop in parts[1:]:
            assert isinstance(prop, lark.Tree)
            tokens = [_token(t) for t in prop.scan_values(_is_token)]
            self.property(fields, loc, str(prop.data), tokens, f"{kind} property")
            last = tokens[-1]
        self.ends[loc] = _token_end(last)
        self.ends[(section,)] = _token_end(last)

    def property(
        self, fields: dict[str, object], loc: Loc, kind: str, tokens: list[lark.Token], what: str
    ) -> None:
        first = tokens[0]
        if kind == "after":  # one name, or a comma-separated list
            names = [self.value(t) for t in tokens[1:]]
            value: object = names[0] if len(names) == 1 else names
            self.put(fields, loc, _Field("after", value, first, tokens[1]), f"{what} 'after'")
            for j, token in enumerate(tokens[1:]):
                self.starts[(*loc, "after", j)] = self.at(token)
            self.ends[(*loc, "after")] = _token_end(tokens[-1])
            return
        if kind == "segment_span":
            span: dict[str, object] = {}
            self.put(fields, loc, _Field("segment", span, first, tokens[1]), f"{what} 'segment'")
            for key, number in (("start_s", tokens[1]), ("end_s", tokens[3])):
                self.put(span, (*loc, "segment"), _Field(key, self.value(number), number, number))
            self.ends[(*loc, "segment")] = _token_end(tokens[3])
            return
        item = self.field(kind, tokens)
        self.put(fields, loc, item, f"{what} '{item.key}'")

    def field(self, kind: str, tokens: list[lark.Token]) -> _Field:
        first = tokens[0]
        word = str(first)
        if kind == "prompt":
            return _Field("prompt", self.value(first), first, first)
        if kind in ("kind", "anchor", "arm"):
            return _Field(kind, word, first, first)
        if kind == "type":
            return _Field("type", _TYPE_WORDS[word], first, first)
        if kind == "orientation":
            return _Field("orientation", word == "oriented", first, first)
        if kind == "segment_auto":
            return _Field("segment", "auto", first, tokens[1])
        if kind == "pace":
            return _Field("pace", str(tokens[1]), first, tokens[1])
        key = {"rename": "name", "part_of": "part_of", "corner": "corner", "quantile": "quantile"}.get(
            kind, "object"
        )
        return _Field(key, self.value(tokens[1]), first, tokens[1])

    def settings(self, kind: str, keyword: lark.Token, parts: Sequence[object]) -> None:
        values: dict[str, object] = {}
        self.put(self.root, (), _Field(kind, values, keyword, keyword))
        last = keyword
        for setting in parts:
            assert isinstance(setting, lark.Tree)
            key, number = (_token(c) for c in setting.children)
            self.put(values, (kind,), _Field(str(key), self.value(number), key, number))
            last = number
        self.ends[(kind,)] = _token_end(last)

    def value(self, token: lark.Token) -> object:
        """The value a NAME, REF, STRING or NUMBER token stands for."""
        if token.type == "NUMBER":
            return _number(token, self.path)
        text = _string(token, self.path) if token.type == "STRING" else str(token)
        check_string_length(text, self.at(token))
        return text


def _is_token(value: object) -> bool:
    return isinstance(value, lark.Token)


def _token(value: object) -> lark.Token:
    assert isinstance(value, lark.Token)
    return value


def _leaf(value: object) -> object:
    """The token of a one-token rule (``word``, ``path``, ``target``) or the token itself."""
    if isinstance(value, lark.Tree):
        return value.children[0]
    return value


def _word(value: object) -> lark.Token:
    return _token(_leaf(value))


def _token_end(token: lark.Token) -> tuple[int, int]:
    return (token.end_line or token.line or 1, token.end_column or token.column or 1)


def _number(token: lark.Token, path: str) -> int | float:
    text = str(token).replace("_", "")
    try:
        if re.fullmatch(r"[+-]?\d+", text):
            return int(text)
        return float(text)
    except ValueError:  # an integer beyond Python's digit limit
        raise SpecError(
            SourceLocation(path, token.line or 1, token.column or 1), "the number is too long", "a number"
        ) from None


_ESCAPES: Final = {'"': '"', "\\": "\\", "n": "\n", "t": "\t", "r": "\r", "0": "\0"}
_ESCAPE = re.compile(r"\\(u[0-9A-Fa-f]{4}|U[0-9A-Fa-f]{8}|.)", re.DOTALL)


def _string(token: lark.Token, path: str) -> str:
    body = str(token)[1:-1]

    def unescape(match: re.Match[str]) -> str:
        code = match.group(1)
        if code in _ESCAPES:
            return _ESCAPES[code]
        if code[0] in "uU" and len(code) > 1 and int(code[1:], 16) <= 0x10FFFF:
            return chr(int(code[1:], 16))
        column = (token.column or 1) + 1 + match.start()
        raise SpecError(
            SourceLocation(path, token.line or 1, column),
            f"invalid escape '\\{code}' in a string",
            'one of \\" \\\\ \\n \\t \\r \\0 \\uXXXX \\UXXXXXXXX',
        )

    return _ESCAPE.sub(unescape, body)


# --------------------------------------------------------------------------- writing


def format_dsl(document: Mapping[str, Any]) -> str:
    """Canonical DSL text of a plain spec document (see :func:`vlbc.compiler.fmt.canonical_document`).

    Args:
        document: the fields as written, with validated values, in canonical order.

    Returns:
        The DSL text: header, includes, objects, skills and settings, one blank line
        between the groups.
    """
    header: list[str] = []
    if "version" in document:
        header.append(f"version {number_text(document['version'])}")
    if "task" in document:
        task = f"task {_bare_or_quoted(document['task'])}"
        if "description" in document:
            task += f" {quote(str(document['description']))}"
        header.append(task)
    if "robot" in document:
        header.append(f"robot {_bare_or_quoted(document['robot'])}")
    if "demo" in document:
        header.append(f"demo {quote(str(document['demo']))}")
    includes = [
        f"include {_bare_or_quoted(a)} {quote(str(p))}" for a, p in document.get("include", {}).items()
    ]
    objects = [_object_line(o) for o in document.get("objects", [])]
    skills = [_skill_line(s) for s in document.get("skills", [])]
    settings: list[str] = []
    for key in ("tolerances", "interpolation_n", "compensation"):
        if key not in document:
            continue
        value = document[key]
        if isinstance(value, Mapping):
            settings.append(key + "".join(f" {k} {number_text(v)}" for k, v in value.items()))
        else:
            settings.append(f"{key} {number_text(value)}")
    groups = [header, includes, objects, skills, settings]
    return "\n\n".join("\n".join(group) for group in groups if group) + "\n"


def _object_line(entry: Mapping[str, Any]) -> str:
    parts = ["object", _target(entry)]
    if "use" in entry and "name" in entry:
        parts.append(f"as {_bare_or_quoted(entry['name'])}")
    if "prompt" in entry:
        parts.append(quote(str(entry["prompt"])))
    parts.extend(str(entry[key]) for key in ("kind", "anchor") if key in entry)
    if "orientation" in entry:
        parts.append("oriented" if entry["orientation"] else "unoriented")
    if "part_of" in entry:
        parts.append(f"part_of {_bare_or_quoted(entry['part_of'])}")
    return " ".join(parts)


def _skill_line(entry: Mapping[str, Any]) -> str:
    parts = ["skill", _target(entry)]
    if "use" in entry and "name" in entry:
        parts.append(f"as {_bare_or_quoted(entry['name'])}")
    if "arm" in entry:
        parts.append(str(entry["arm"]))
    if "type" in entry:
        parts.append({v: k for k, v in _TYPE_WORDS.items()}[entry["type"]])
    if "object" in entry:
        parts.append(f"on {_bare_or_quoted(entry['object'])}")
    if "segment" in entry:
        segment = entry["segment"]
        if isinstance(segment, Mapping):
            parts.append(f"segment {number_text(segment['start_s'])} to {number_text(segment['end_s'])}")
        else:
            parts.append("segment auto")
    after = entry.get("after") or []  # an empty list is the default: not written
    names = [after] if isinstance(after, str) else list(after)
    if names:
        parts.append("after " + ", ".join(_bare_or_quoted(n) for n in names))
    if entry.get("pace", "optimal") != "optimal":  # the default is not written
        parts.append(f"pace {entry['pace']}")
    if entry.get("corner") is not None:
        parts.append(f"corner {_bare_or_quoted(entry['corner'])}")
    if entry.get("quantile") is not None:
        parts.append(f"quantile {entry['quantile']}")
    return " ".join(parts)


def _target(entry: Mapping[str, Any]) -> str:
    if "use" in entry:
        ref = str(entry["use"])
        return ref if REF_PATTERN.fullmatch(ref) else quote(ref)
    return _bare_or_quoted(entry["name"])


def _bare_or_quoted(value: object) -> str:
    text = str(value)
    return text if NAME_PATTERN.fullmatch(text) else quote(text)


def number_text(value: object) -> str:
    """A number as both the DSL and YAML read it back exactly (``1e-05`` -> ``1.0e-05``).

    Args:
        value: an int or a finite float.

    Returns:
        The shortest text that round-trips; floats always have a ``.``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"not a number: {value!r}")
    if isinstance(value, int):
        return str(value)
    text = repr(value)
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return mantissa + (e + exponent if e else "")


_QUOTE_ESCAPES: Final = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}


def quote(text: str) -> str:
    """``text`` as a double-quoted string that the DSL and YAML both read back exactly.

    Characters that are not printable (or are line breaks) are written as ``\\uXXXX``
    or ``\\UXXXXXXXX``; the other escapes are ``\\"``, ``\\\\``, ``\\n``, ``\\t``, ``\\r``.
    """
    out: list[str] = []
    for char in text:
        if char in _QUOTE_ESCAPES:
            out.append(_QUOTE_ESCAPES[char])
        elif is_printable(char):
            out.append(char)
        elif ord(char) <= 0xFFFF:
            out.append(f"\\u{ord(char):04X}")
        else:
            out.append(f"\\U{ord(char):08X}")
    return '"' + "".join(out) + '"'


def is_printable(char: str) -> bool:
    """Whether YAML allows ``char`` unescaped in a one-line scalar (no tab, no line break)."""
    code = ord(char)
    return (
        0x20 <= code <= 0x7E
        or (0xA0 <= code <= 0xD7FF and code not in (0x2028, 0x2029))
        or (0xE000 <= code <= 0xFFFD and code != 0xFEFF)
        or 0x10000 <= code <= 0x10FFFF
    )
