"""Parse LTL formulas (Spot and Spin syntax) and lasso words into hash-consed `Formula` objects.

A small hand-written lexer implements Spot's atomic-proposition rules (`GFa` is `G(F(a))`, `X0`
and `aUb` are atoms, `"..."` quotes anything), which no regular lexer can do, and feeds tokens to
a cached Lark LALR parser whose grammar (`ltl.lark`) fixes Spot's precedence. Every failure is a
`FormulaSyntaxError` with a 1-based line/column and a message in words; Lark errors never escape.
"""
from __future__ import annotations

import functools
import re
from collections.abc import Iterator
from pathlib import Path

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from ltlcraft.errors import FormulaSyntaxError
from ltlcraft.logic.formula import (
    FALSE, TRUE, And, Equiv, F, Formula, G, Implies, M, Not, Op, Or, R, U, W, X, Xor, ap,
)

# Punctuation lexemes and their terminals; the scanner tries longer ones first (`<->` before `<>`).
_PUNCT = {
    "<-->": "_EQUIV", "<->": "_EQUIV", "<=>": "_EQUIV",
    "-->": "_IMPLIES", "->": "_IMPLIES", "=>": "_IMPLIES",
    "&&": "_AND", "&": "_AND", "/\\": "_AND",
    "||": "_OR", "|": "_OR", "\\/": "_OR", "+": "_OR",
    "^": "_XOR", "!": "_NOT", "~": "_NOT",
    "[]": "_ALWAYS", "<>": "_EVENTUALLY", "()": "_NEXT", "(": "_LPAR", ")": "_RPAR",
    "X[!]": "_NEXT",  # Spot's strong next: the same as X on infinite words
}
_KEYWORDS = {
    "U": "_UNTIL", "R": "_RELEASE", "V": "_RELEASE", "W": "_WEAK", "M": "_STRONG", "xor": "_XOR",
}
_PREFIX_OPS = {"F": "_EVENTUALLY", "G": "_ALWAYS", "X": "_NEXT"}
_SCANNER = re.compile(
    r"(?P<space>\s+)"
    r'|(?P<quoted>"[^"\n]*"?)'
    r"|(?P<punct>" + "|".join(re.escape(p) for p in sorted(_PUNCT, key=len, reverse=True)) + ")"
    r"|(?P<word>[a-zA-Z_.][a-zA-Z0-9_.]*)"
    r"|(?P<number>[0-9])"
    r"|(?P<other>.)",
    re.DOTALL,
)
_UNARY = frozenset({"_NOT", "_NEXT", "_EVENTUALLY", "_ALWAYS"})
_OPERAND_END = frozenset({"AP", "TRUE", "FALSE", "_RPAR"})
_OPERAND_START = frozenset({"AP", "TRUE", "FALSE", "_LPAR"}) | _UNARY


class _Failure(Exception):
    """Internal: a syntax error located by character offset, turned into FormulaSyntaxError later."""

    def __init__(self, message: str, pos: int) -> None:
        super().__init__(message)
        self.message = message
        self.pos = pos


def _tokens(text: str) -> Iterator[Token]:
    """Split `text` into Lark tokens, folding aliases and splitting `FGa` into `F`, `G`, `a`."""
    line, line_start = 1, 0
    pos = 0

    def tok(kind: str, value: str, start: int, end: int) -> Token:
        return Token(kind, value, start, line, start - line_start + 1, line, end - line_start + 1, end)

    while pos < len(text):
        m = _SCANNER.match(text, pos)
        assert m is not None  # the `other` branch matches any character
        kind, lexeme = m.lastgroup, m.group()
        if kind == "space":
            for i, ch in enumerate(lexeme):
                if ch == "\n":
                    line, line_start = line + 1, pos + i + 1
            pos = m.end()
        elif kind == "quoted":
            if len(lexeme) < 2 or not lexeme.endswith('"'):
                raise _Failure("missing closing quote", pos)
            if lexeme == '""':
                raise _Failure("empty atomic proposition name", pos)
            yield tok("AP", lexeme[1:-1], pos, m.end())
            pos = m.end()
        elif kind == "word":
            if lexeme in _KEYWORDS:
                yield tok(_KEYWORDS[lexeme], lexeme, pos, m.end())
                pos = m.end()
            elif lexeme.lower() in ("true", "false"):
                yield tok(lexeme.upper(), lexeme, pos, m.end())
                pos = m.end()
            elif lexeme[0] in _PREFIX_OPS and not lexeme[1:2].isdigit():
                # An atom cannot start with F, G or X unless a digit follows: `FGa` is F(G(a)).
                yield tok(_PREFIX_OPS[lexeme[0]], lexeme[0], pos, pos + 1)
                pos += 1
            else:
                yield tok("AP", lexeme, pos, m.end())
                pos = m.end()
        elif kind == "number":  # one digit, as in Spot: `1U a` is `1 U a`
            if lexeme not in ("0", "1"):
                raise _Failure(f'unexpected digit "{lexeme}" (atoms must not start with a digit)', pos)
            yield tok("TRUE" if lexeme == "1" else "FALSE", lexeme, pos, m.end())
            pos = m.end()
        elif kind == "punct":
            yield tok(_PUNCT[lexeme], lexeme, pos, m.end())
            pos = m.end()
        else:
            raise _Failure(f'unknown character "{lexeme}"', pos)


class _LtlLexer(Lexer):
    """Adapter giving Lark the tokens of `_tokens`."""

    def __init__(self, lexer_conf: object) -> None:
        pass

    def lex(self, data: str) -> Iterator[Token]:  # type: ignore[override]
        return _tokens(data)


# Grammar rule alias -> smart constructor applied to the rule's operands.
_CONSTRUCTORS = {
    "not_": Not, "next_": X, "eventually": F, "always": G, "and_": And, "or_": Or, "xor": Xor,
    "implies": Implies, "equiv": Equiv, "until": U, "release": R, "weak": W, "strong": M,
    "true": lambda _token: TRUE, "false": lambda _token: FALSE, "ap": lambda token: ap(str(token)),
}


class _Build(Transformer):
    """Build formulas with the smart constructors while Lark reduces (no parse tree is kept)."""

    def __default__(self, data: str, children: list, meta: object) -> Formula:
        return _CONSTRUCTORS[data](*children)


@functools.cache
def _parser() -> Lark:
    """The LALR parser, built once (grammar shipped next to this module as package data)."""
    grammar = (Path(__file__).with_name("ltl.lark")).read_text(encoding="utf-8")
    return Lark(
        grammar, parser="lalr", lexer=_LtlLexer, transformer=_Build(),
        propagate_positions=True, maybe_placeholders=False,
    )


def _describe(tokens: list[Token], bad: Token, end: int) -> tuple[str, int]:
    """Turn the LALR failure at token `bad` into (message, character offset) in Spot's words."""
    before = [t for t in tokens if t.end_pos <= (bad.start_pos if bad.type != "$END" else end)]
    prev = before[-1] if before else None
    prev_kind = prev.type if prev else None
    prev_text = f'"{prev}"' if prev is not None else ""
    if prev is not None and prev_kind in _UNARY:
        return f"missing operand for {prev_text}", prev.start_pos
    if prev is not None and prev_kind not in _OPERAND_END and prev_kind != "_LPAR":
        return f"missing right operand for {prev_text}", prev.start_pos
    if bad.type == "$END" or bad.type == "_RPAR":
        opens: list[Token] = []
        for t in before:
            if t.type == "_LPAR":
                opens.append(t)
            elif t.type == "_RPAR" and opens:
                opens.pop()
        if bad.type == "_RPAR" and prev_kind == "_LPAR":
            return "empty parentheses", prev.start_pos if prev else bad.start_pos
        if bad.type == "_RPAR":
            return 'unexpected ")" without matching "("', bad.start_pos
        return "missing closing parenthesis", opens[-1].start_pos if opens else end
    if bad.type in _OPERAND_START:
        return f'missing operator before "{bad}"', bad.start_pos
    return f'missing left operand for "{bad}"', bad.start_pos


def _parse_raw(text: str) -> Formula:
    """Parse or raise `_Failure` (offsets relative to `text`)."""
    if not text.strip():
        raise _Failure("empty formula", 0)
    try:
        return _parser().parse(text)
    except UnexpectedToken as err:
        tokens = list(_tokens(text))
        message, pos = _describe(tokens, err.token, len(text.rstrip()))
        raise _Failure(message, pos) from None
    except UnexpectedInput as err:  # never seen (EOF arrives as a `$END` token); keeps Lark inside
        raise _Failure(f"syntax error: {err}", 0) from None


@functools.lru_cache(maxsize=8192)
def _parse_cached(text: str) -> Formula:
    return _parse_raw(text)


def _error(message: str, text: str, pos: int, source: str | None, line_offset: int, col_offset: int) -> FormulaSyntaxError:
    """Locate offset `pos` of `text` as a 1-based line/column, shifted into an enclosing file."""
    line = text.count("\n", 0, pos) + 1
    column = pos - (text.rfind("\n", 0, pos) + 1) + 1
    if line == 1:
        column += col_offset
    # Pad the shown text so the rendered `>>>` line and caret sit where the file has them.
    shown = "\n" * line_offset + " " * col_offset + text
    return FormulaSyntaxError(message, shown, line + line_offset, column, source)


def parse(text: str, *, source: str | None = None, line_offset: int = 0, col_offset: int = 0) -> Formula:
    """Parse an LTL formula in Spot (or Spin) syntax; `source`/offsets locate errors inside a file."""
    try:
        return _parse_cached(text)
    except _Failure as err:
        raise _error(err.message, text, err.pos, source, line_offset, col_offset) from None


Letter = frozenset[str]

_CYCLE = re.compile(r"cycle\s*\{")


def _letter(piece: str, start: int, text: str) -> Letter:
    """One letter: `1`/`true` or a conjunction of literals; returns the atoms it makes true."""
    line = text.count("\n", 0, start)
    col = start - (text.rfind("\n", 0, start) + 1)
    if not piece.strip():
        raise _error("empty letter", text, start, None, 0, 0)
    try:
        f = parse(piece, line_offset=line, col_offset=col)
    except FormulaSyntaxError as err:
        raise FormulaSyntaxError(err.message, text, err.line, err.column) from None
    literals = f.args if f.op is Op.AND else (f,)
    true_atoms, false_atoms = set(), set()
    for lit in literals:
        if lit.op is Op.AP:
            true_atoms.add(lit.name)
        elif lit.op is Op.NOT and lit.args[0].op is Op.AP:
            false_atoms.add(lit.args[0].name)
        elif lit.op is not Op.TRUE:
            first = len(piece) - len(piece.lstrip())
            raise _error(f'a letter must be a conjunction of literals, not "{f}"', text, start + first, None, 0, 0)
    clash = true_atoms & false_atoms
    if clash:
        raise _error(f'contradictory letter: "{min(clash)}" is both true and false', text, start, None, 0, 0)
    return frozenset(n for n in true_atoms if n is not None)


def _letters(text: str, start: int, end: int) -> list[Letter]:
    """Letters separated by `;` in text[start:end]."""
    out, pos = [], start
    for piece in text[start:end].split(";"):
        out.append(_letter(piece, pos, text))
        pos += len(piece) + 1
    return out


def parse_word(text: str) -> tuple[tuple[Letter, ...], tuple[Letter, ...]]:
    """Parse a lasso word in Spot's syntax, `a & !b; b; cycle{a; !a & c}`, into (prefix, loop).

    Each letter lists the atoms that are true; atoms a letter does not mention are false.
    """
    if not text.strip():
        raise _error("empty word", text, 0, None, 0, 0)
    m = _CYCLE.search(text)
    if m is None:
        raise _error('missing "cycle{...}"', text, len(text.rstrip()), None, 0, 0)
    close = text.find("}", m.end())
    if close < 0:
        raise _error('missing closing "}"', text, m.start(), None, 0, 0)
    if text[close + 1:].strip():
        trailing = close + 1 + (len(text[close + 1:]) - len(text[close + 1:].lstrip()))
        raise _error('unexpected text after "cycle{...}"', text, trailing, None, 0, 0)
    if not text[m.end():close].strip():
        raise _error("empty cycle", text, m.start(), None, 0, 0)
    head = text[:m.start()]
    prefix: list[Letter] = []
    if head.strip():
        last = head.rfind(";")
        if head[last + 1:].strip():
            raise _error('missing ";" before "cycle{...}"', text, m.start(), None, 0, 0)
        prefix = _letters(text, 0, last)
    return tuple(prefix), tuple(_letters(text, m.end(), close))
