"""Parse LTL formulas (Spot and Spin syntax) and lasso words into hash-consed `Formula` objects.

A hand-written lexer reproduces Spot's scanner (`GFa` is `G(F(a))`, `X0` and `aUb` are atoms,
`(a)Ub` is `a U b`, `"..."` quotes anything, `F[2:5]` is one token), which no regular lexer can
do, and feeds a cached Lark LALR(1) parser whose grammar, `ltl.lark`, fixes Spot's precedence.
Inline callbacks build the formula while the parser reduces: no tree, no recursion, so any nesting
depth works. Every failure is a `FormulaSyntaxError` with a 1-based line/column and a message in
words, derived from the token Lark stopped at; no Lark exception gets out.
"""
from __future__ import annotations

import functools
import os
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import lark
from lark import Lark, Token
from lark.exceptions import UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from ltlcraft.errors import FormulaSyntaxError
from ltlcraft.logic.formula import (
    FALSE,
    TRUE,
    And,
    Equiv,
    F,
    Formula,
    G,
    Implies,
    M,
    Not,
    Op,
    Or,
    R,
    U,
    W,
    X,
    Xor,
    ap,
)
from ltlcraft.logic.lasso import truth_vector

# Spot's lexer (spot/parsetl/scantl.ll), rule for rule: at each position the longest lexeme wins,
# ties go to the rule listed first (keywords before atoms), and the atoms allowed depend on whether
# an operand was just read (flex start condition `not_prop`, scantl.ll:462-486).
# Punctuation, including Spot's UTF-8 operators (scantl.ll:71-83, 367-374, 404-417).
_PUNCT = {
    "||": "_OR", "|": "_OR", "+": "_OR", "\\/": "_OR", "∨": "_OR", "∪": "_OR",
    "&&": "_AND", "/\\": "_AND", "∧": "_AND", "∩": "_AND", "&": "_AND",
    "*": "_AND",  # Wring's `*` is an and in LTL formulas (parsetl.yy: `subformula OP_STAR subformula`)
    "^": "_XOR", "⊕": "_XOR",
    "->": "_IMPLIES", "-->": "_IMPLIES", "→": "_IMPLIES", "⟶": "_IMPLIES",
    "=>": "_IMPLIES", "⇒": "_IMPLIES", "⟹": "_IMPLIES",
    "<->": "_EQUIV", "<-->": "_EQUIV", "↔": "_EQUIV", "<=>": "_EQUIV", "⇔": "_EQUIV",
    "!": "_NOT", "~": "_NOT", "¬": "_NOT",
    "<>": "_EVENTUALLY", "◇": "_EVENTUALLY", "⋄": "_EVENTUALLY", "♢": "_EVENTUALLY",
    "[]": "_ALWAYS", "□": "_ALWAYS", "⬜": "_ALWAYS", "◻": "_ALWAYS",
    "()": "_NEXT", "○": "_NEXT", "◯": "_NEXT", "Ⓧ": "_NEXT",  # Ⓧ is X[!]: the same as X on infinite words
    "(": "_LPAR", ")": "_RPAR",
    "=0": "_POST_NEG", "\u0305": "_POST_NEG", "\u0304": "_POST_NEG", "=1": "_POST_POS",  # Wring's a=0, a=1
}
# PSL/SVA lexemes Spot knows but ltlcraft does not support (SEREs are not LTL): a clear error.
_SERE = (
    "[]->", "[]-->", "[]=>", "|->", "|-->", "|=>", "<>->", "<>-->", "<>=>", "↦", "⤇",
    "{", "}", ";", ":", "##", "[*", "[+]", "[:*", "[:+]", "[=", "[->",
)
_LEXEMES = frozenset([*_PUNCT, *_SERE])
_LEXEME_LENGTHS = sorted({len(x) for x in _LEXEMES}, reverse=True)
_LETTER_OPS = {
    "U": "_UNTIL", "R": "_RELEASE", "V": "_RELEASE", "W": "_WEAK", "M": "_STRONG",
    "F": "_EVENTUALLY", "G": "_ALWAYS", "X": "_NEXT",
}
_SPACE = frozenset(" \t\n\r")  # Spot skips exactly these (scantl.ll:456); \f or \v are errors
_AP_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
_NOT_FGX = _AP_CHARS - frozenset("FGX")
_AP_START = _AP_CHARS - frozenset("0123456789FGX")  # [a-zA-EH-WYZ_.]
_AP_START_AFTER_OPERAND = _AP_START - frozenset("MRUVW")  # [a-zA-EH-LN-QSTYZ_.]
_UNBOUNDED = 255  # fnode::unbounded() = UINT8_MAX (spot/tl/formula.hh); larger counts are errors
_BRACKET = re.compile(r"[FGX][ \t\n\r]*\[")
_UNARY = frozenset({"_NOT", "_NEXT", "_EVENTUALLY", "_ALWAYS", "XREP", "FREP", "GREP"})
_OPERAND_END = frozenset({"AP", "TRUE", "FALSE", "_RPAR", "_POST_NEG", "_POST_POS"})
_OPERAND_START = frozenset({"AP", "TRUE", "FALSE", "_LPAR"}) | _UNARY


class _Failure(Exception):
    """Internal: a syntax error located by character offset, turned into FormulaSyntaxError later."""

    def __init__(self, message: str, pos: int) -> None:
        super().__init__(message)
        self.message = message
        self.pos = pos


def _atom_length(text: str, pos: int, after_operand: bool) -> int:
    """Length of the bare atom Spot's lexer would read at `pos` (0 if none), scantl.ll:462-486.

    Normally `[a-zA-EH-WYZ_.][a-zA-Z0-9_.]*` or `[FGX][0-9][a-zA-Z0-9_.]*`; right after an operand
    an atom may not start with F G X M R U V W nor have F G X second, so `(a)Ub` is `a U b`.
    """
    n, c = len(text), text[pos]
    if after_operand:
        if c not in _AP_START_AFTER_OPERAND:
            return 0
        if pos + 1 >= n or text[pos + 1] not in _NOT_FGX:
            return 1
    elif c not in _AP_START and not (c in "FGX" and pos + 1 < n and text[pos + 1].isdigit()
                                     and text[pos + 1].isascii()):
        return 0
    end = pos + 1
    while end < n and text[end] in _AP_CHARS:
        end += 1
    return end - pos


def _keyword(text: str, pos: int) -> tuple[str, int, int] | None:
    """(kind, match length, consumed length) of the keyword rule matching at `pos`, if any."""
    c = text[pos]
    if c in "tT" and text[pos:pos + 4].lower() == "true":
        return "TRUE", 4, 4
    if c in "fF" and text[pos:pos + 5].lower() == "false":
        return "FALSE", 5, 5
    if text.startswith("xor", pos):
        return "_XOR", 3, 3
    if text.startswith("first_match", pos):
        return "SERE", 11, 11
    if c == "S":
        return "SINCE", 1, 1
    if c in _LETTER_OPS:
        m = _BRACKET.match(text, pos) if c in "FGX" else None
        if m is None:
            return _LETTER_OPS[c], 1, 1
        if text.startswith("]", m.end()):  # X[]f is X G f: Spot matches `X[]` but keeps only `X`
            return _LETTER_OPS[c], m.end() + 1 - pos, 1
        return c + "REP", m.end() - pos, m.end() - pos
    return None


_SQBKT = re.compile(r"[ \t\n\r]*(?:(?P<close>!?\])|(?P<num>[0-9]+)|(?P<sep>,|\.\.|:|to)|(?P<inf>\$|inf))")


def _bracket(text: str, op: str, pos: int, start: int) -> tuple[str, int]:
    """Read the `[...]` of X[n], X[!], F[n:m], G[n:m] (parsetl.yy OP_XREP/FREP/GREP rules).

    Returns the range as `min:max` (`max` is `$` when unbounded) and the offset after `]`.
    """
    items: list[tuple[str, str, int]] = []
    while True:
        m = _SQBKT.match(text, pos)
        if m is None:
            rest = text[pos:].lstrip(" \t\n\r")
            if not rest:
                raise _Failure(f"missing closing bracket for {op}[...]", start)
            raise _Failure(f'unexpected "{rest[0]}" in {op}[...]', len(text) - len(rest))
        kind = m.lastgroup or ""
        at = m.start(kind)
        items.append((kind, m.group(kind), at))
        pos = m.end()
        if kind == "close":
            break
    for kind, value, at in items:
        if kind == "num" and int(value) >= _UNBOUNDED:
            raise _Failure(f"{value} exceeds maximum supported repetition ({_UNBOUNDED - 1})", at)
    shape = [k for k, _, _ in items[:-1]]
    nums = [int(v) for k, v, _ in items if k == "num"]
    if op == "X":
        if shape == []:
            if items[-1][1] == "!]":
                return "1:1", pos
        elif shape == ["num"]:
            return f"{nums[0]}:{nums[0]}", pos
        raise _Failure("X[...] expects one number, as in X[3] or X[!]", start)
    if shape == ["num", "sep", "num"]:
        return f"{nums[0]}:{nums[1]}", pos
    if shape in (["num", "sep"], ["num", "sep", "inf"]):
        return f"{nums[0]}:$", pos
    raise _Failure(f"{op}[n:m] expects two parameters, as in {op}[2:5] or {op}[2:$]", start)


def _comment_end(text: str, pos: int) -> int:
    """Offset after the (nestable) comment opened by `/*` at `pos`, as Spot's in_COMMENT rules scan it."""
    n, level, i = len(text), 1, pos + 1
    while i < n and text[i] == "*":
        i += 1
    while level:
        if i >= n:
            raise _Failure("unclosed comment", pos)
        if text.startswith("/*", i):
            level, i = level + 1, i + 2
            while i < n and text[i] == "*":
                i += 1
        elif text[i] == "*":
            while i < n and text[i] == "*":
                i += 1
            if text.startswith("/", i):
                level, i = level - 1, i + 1
        else:  # "/"[^*\n\r]* or any run of other characters
            i += 1
            while i < n and text[i] not in "*/\n\r":
                i += 1
    return i


def _string_end(text: str, pos: int) -> tuple[str, int]:
    """Name and end offset of the quoted atom at `pos`; `\\c` stands for `c`, newlines are allowed."""
    out, i, n = [], pos + 1, len(text)
    while i < n and text[i] != '"':
        if text[i] == "\\":
            if i + 1 >= n or text[i + 1] in "\n\r":
                raise _Failure("unclosed string", pos)
            i += 1
        out.append(text[i])
        i += 1
    if i >= n:
        raise _Failure("unclosed string", pos)
    name = "".join(out)
    if not name:
        raise _Failure("empty atomic proposition name", pos)
    if '"' in name:
        raise _Failure("atomic proposition names must not contain a double quote", pos)
    return name, i + 1


def _tokens(text: str) -> Iterator[Token]:
    """Split `text` into Lark tokens the way Spot's scanner does (see the comment above `_PUNCT`)."""
    line, line_start, pos, n = 1, 0, 0, len(text)
    after_operand = False

    def tok(kind: str, value: str, start: int, end: int) -> Token:
        return Token(kind, value, start, line, start - line_start + 1, line, end - line_start + 1, end)

    while pos < n:
        c = text[pos]
        if c in _SPACE or text.startswith("/*", pos):
            end = pos + 1 if c in _SPACE else _comment_end(text, pos)
            while end < n and text[end] in _SPACE:
                end += 1
            for i in range(pos, end):
                if text[i] == "\n":
                    line, line_start = line + 1, i + 1
            pos = end
            continue
        if c == '"':
            name, end = _string_end(text, pos)
            yield tok("AP", name, pos, end)
            line += text.count("\n", pos, end)
            if "\n" in text[pos:end]:
                line_start = text.rfind("\n", pos, end) + 1
            pos, after_operand = end, True
            continue
        if c in "01":
            yield tok("TRUE" if c == "1" else "FALSE", c, pos, pos + 1)
            pos, after_operand = pos + 1, False
            continue
        width = _atom_length(text, pos, after_operand)
        keyword = _keyword(text, pos)
        if keyword is not None and keyword[1] >= width:
            kind, _, used = keyword
            if kind == "SERE":
                raise _Failure('SERE operators such as "first_match" are not supported', pos)
            if kind == "SINCE":
                raise _Failure('the past-time operator "S" (since) is not supported', pos)
            if kind.endswith("REP"):
                value, end = _bracket(text, c, pos + used, pos)
                yield tok(kind, value, pos, end)
                pos = end
            else:
                yield tok(kind, text[pos:pos + used], pos, pos + used)
                pos += used
            after_operand = False
            continue
        if width:
            yield tok("AP", text[pos:pos + width], pos, pos + width)
            pos, after_operand = pos + width, True
            continue
        lexeme = next((text[pos:pos + k] for k in _LEXEME_LENGTHS if text[pos:pos + k] in _LEXEMES), None)
        if lexeme is None:
            if c.isdigit():
                raise _Failure(f'unexpected digit "{c}" (atoms must not start with a digit)', pos)
            shown = f'"{c}"' if c.isprintable() else f"U+{ord(c):04X}"
            raise _Failure(f"unknown character {shown}", pos)
        if lexeme in _SERE:
            raise _Failure(f'SERE/PSL operator "{lexeme}" is not supported (LTL only)', pos)
        kind = _PUNCT[lexeme]
        yield tok(kind, lexeme, pos, pos + len(lexeme))
        pos += len(lexeme)
        if kind == "_RPAR":
            after_operand = True
        elif kind not in ("_POST_NEG", "_POST_POS"):
            after_operand = False


def _range(token: Token) -> tuple[int, int | None]:
    """(min, max) of an `n:m` / `n:$` range token; reversed bounds are swapped, as Spot does."""
    low, high = str(token).split(":")
    if high == "$":
        return int(low), None
    return min(int(low), int(high)), max(int(low), int(high))


def _nested(
    token: Token, f: Formula, join: Callable[[Formula, Formula], Formula], closure: Callable[[Formula], Formula],
) -> Formula:
    """Spot's fnode::nested_unop_range: F[n:m] f = X^n (f | X(f | ... X f)), F[n:$] f = X^n F f."""
    low, high = _range(token)
    out = closure(f) if high is None else f
    for _ in range(low, low if high is None else high):
        out = join(f, X(out))
    for _ in range(low):
        out = X(out)
    return out


# Inline callbacks of the grammar's rule aliases: each builds its formula from the rule's children
# (`_` terminals already dropped) when the LALR parser reduces, so no tree is built and nothing
# recurses: nesting depth is bounded by memory only.
_OPERATORS: dict[str, Callable[..., Formula]] = {
    "implies": Implies, "equiv": Equiv, "or_": Or, "xor": Xor, "and_": And,
    "until": U, "release": R, "weak": W, "strong": M, "not_": Not, "next_": X, "eventually": F, "always": G,
}
def _apply(op: Callable[..., Formula]) -> Callable[[list[Any]], Formula]:
    return lambda kids: op(*kids)


_CALLBACKS: dict[str, Callable[[list[Any]], Formula]] = {
    **{name: _apply(op) for name, op in _OPERATORS.items()},
    "next_range": lambda kids: _nested(kids[0], kids[1], Or, F),  # X[n]: low == high, so no join happens
    "eventually_range": lambda kids: _nested(kids[0], kids[1], Or, F),
    "always_range": lambda kids: _nested(kids[0], kids[1], And, G),
    "atom": lambda kids: ap(str(kids[0])),
    "negated_atom": lambda kids: Not(ap(str(kids[0]))),
    "true": lambda kids: TRUE,
    "false": lambda kids: FALSE,
}


class _SpotLexer(Lexer):
    """Lark's custom lexer: hands the LALR parser the tokens of `_tokens` (Spot's scanner)."""

    def __init__(self, lexer_conf: object) -> None:
        """Lark passes its lexer configuration; Spot's scanner needs none."""

    def lex(self, data: str) -> Iterator[Token]:  # type: ignore[override]
        """The tokens of `data`, read lazily: a lexical error surfaces when the parser gets there."""
        return _tokens(data)


def _cache_file() -> str | bool:
    """Where Lark keeps the analysed grammar between processes: the user's own cache folder
    (`$XDG_CACHE_HOME/ltlcraft`, else ~/.cache/ltlcraft; not a shared temporary folder, since Lark
    unpickles it), or False (no cache) when that folder cannot be made. Lark stores the grammar's
    hash in the file and rebuilds it when the grammar or Lark changes; it saves ~60 ms per process."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ltlcraft"
    try:
        base.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return str(base / f"ltl-lark-{lark.__version__}.cache")


@functools.cache
def _parser() -> Lark:
    """The LALR(1) parser of `ltl.lark` (package data next to this module), built once per process."""
    return Lark.open_from_package(
        __package__, "ltl.lark", parser="lalr", lexer=_SpotLexer,
        transformer=SimpleNamespace(**_CALLBACKS), cache=_cache_file(),
    )


def _at(token: Token) -> int:
    """A token's character offset (the scanner gives every token one)."""
    return token.start_pos if token.start_pos is not None else 0


def _describe(text: str, before: list[Token], bad: Token) -> tuple[str, int]:
    """Turn the LALR failure at token `bad` (read after the tokens `before`) into (message,
    character offset) in Spot's words."""
    end = len(text.rstrip())
    if bad.type == "$END" and not before:
        return "empty formula", 0
    prev = before[-1] if before else None
    prev_kind = prev.type if prev else None
    prev_text = f'"{text[_at(prev):prev.end_pos]}"' if prev is not None else ""
    if bad.type in ("_POST_NEG", "_POST_POS"):
        return f'"{bad}" may only follow an atomic proposition', _at(bad)
    if prev is not None and prev_kind in _UNARY:
        return f"missing operand for {prev_text}", _at(prev)
    if prev is not None and prev_kind not in _OPERAND_END and prev_kind != "_LPAR":
        return f"missing right operand for {prev_text}", _at(prev)
    if bad.type == "$END" or bad.type == "_RPAR":
        opens: list[Token] = []
        for t in before:
            if t.type == "_LPAR":
                opens.append(t)
            elif t.type == "_RPAR" and opens:
                opens.pop()
        if bad.type == "_RPAR" and prev_kind == "_LPAR":
            return "empty parentheses", _at(prev) if prev else _at(bad)
        if bad.type == "_RPAR":
            return 'unexpected ")" without matching "("', _at(bad)
        return "missing closing parenthesis", _at(opens[-1]) if opens else end
    if bad.type in _OPERAND_START:
        return f'missing operator before "{bad}"', _at(bad)
    return f'missing left operand for "{bad}"', _at(bad)


def _tokens_before(text: str, bad: Token) -> list[Token]:
    """The tokens the parser read before `bad` (all of them at `$END`). The scanner is
    deterministic and lazy, so stopping at `bad` never meets a lexical error beyond it."""
    before: list[Token] = []
    for token in _tokens(text):
        if bad.type != "$END" and _at(token) >= _at(bad):
            break
        before.append(token)
    return before


def _parse_raw(text: str) -> Formula:
    """Parse or raise `_Failure` (offsets relative to `text`); no Lark exception gets out."""
    if not text.strip():
        raise _Failure("empty formula", 0)
    try:
        formula: Formula = _parser().parse(text)  # type: ignore[assignment]  # the callbacks build Formulas
        return formula
    except UnexpectedInput as err:  # LALR raises UnexpectedToken, at the end with a `$END` token
        bad = err.token if isinstance(err, UnexpectedToken) else Token("$END", "")
        message, pos = _describe(text, _tokens_before(text, bad), bad)
        raise _Failure(message, pos) from None


@functools.lru_cache(maxsize=8192)
def _parse_cached(text: str) -> Formula:
    """`_parse_raw`, memoised: specs and tools parse the same formulas (and letters) many times."""
    return _parse_raw(text)


def _error(message: str, text: str, pos: int, source: str | None, line_offset: int,
           col_offset: int) -> FormulaSyntaxError:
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


def as_formula(f: Formula | str) -> Formula:
    """`f` itself, or the formula the text `f` denotes (`parse`): what API entry points accept."""
    return parse(f) if isinstance(f, str) else f


Letter = frozenset[str]

_CYCLE = re.compile(r"cycle[ \t\n\r]*\{")
_MAX_LETTER_ATOMS = 12  # a letter that is not a conjunction of literals is decided by truth table


def _located(message: str, text: str, pos: int) -> FormulaSyntaxError:
    """The error at offset `pos` of a word `text` given on its own (no enclosing file)."""
    return _error(message, text, pos, None, 0, 0)


def _delimiter(text: str, pos: int) -> int:
    """Offset of the next `;` or `}` outside double quotes, or -1 (Spot's skip_next_formula)."""
    quoted, i = False, pos
    while i < len(text):
        c = text[i]
        if not quoted and c in ";}":
            return i
        if c == '"':
            quoted = not quoted
        elif quoted and c == "\\":
            i += 1
        i += 1
    return -1


def _valuation(f: Formula) -> list[Letter]:
    """The valuations of f's atoms (as sets of true atoms) that satisfy the Boolean formula f."""
    literals = f.args if f.op is Op.AND else (f,)
    if all(x.op in (Op.AP, Op.TRUE) or (x.op is Op.NOT and x.args[0].op is Op.AP) for x in literals):
        true_atoms = frozenset(x.name for x in literals if x.name is not None)
        clash = any(x.op is Op.NOT and x.args[0].name in true_atoms for x in literals)
        return [] if clash else [true_atoms]
    names = sorted(f.atoms())
    if len(names) > _MAX_LETTER_ATOMS:
        return [frozenset(), frozenset()]  # too many atoms to decide: reported as ambiguous
    table = [frozenset(a for j, a in enumerate(names) if k >> j & 1) for k in range(1 << len(names))]
    hits = truth_vector(f, (), table)
    return [table[k] for k in range(len(table)) if hits >> k & 1]


def _letter(text: str, start: int, end: int) -> Letter:
    """The letter written in text[start:end]: a Boolean formula that must fix every atom it
    mentions (`a & !b`, `!(a | b)`, `1`); atoms it does not mention are false."""
    piece = text[start:end]
    first = start + len(piece) - len(piece.lstrip())
    if not piece.strip():
        raise _located("empty letter", text, start)
    line = text.count("\n", 0, start)
    col = start - (text.rfind("\n", 0, start) + 1)
    try:
        f = parse(piece, line_offset=line, col_offset=col)
    except FormulaSyntaxError as err:
        raise FormulaSyntaxError(err.message, text, err.line, err.column) from None
    if not f.is_boolean:
        raise _located(f'a letter must be a Boolean formula, not "{f}"', text, first)
    models = _valuation(f)
    if not models:
        raise _located(f'contradictory letter "{f}": no valuation of its atoms satisfies it', text, first)
    if len(models) > 1:
        raise _located(
            f'ambiguous letter "{f}": it must fix every atom it mentions (write a conjunction of '
            "literals such as a & !b); unmentioned atoms are false", text, first,
        )
    return models[0]


def parse_word(text: str) -> tuple[tuple[Letter, ...], tuple[Letter, ...]]:
    """Parse a lasso word in Spot's syntax (spot/twaalgos/word.cc), `a & !b; b; cycle{a; !a & c}`,
    into (prefix, loop). Each letter lists the atoms that are true; unmentioned atoms are false.
    """
    if not text.strip():
        raise _located("empty word", text, 0)
    prefix: list[Letter] = []
    pos = len(text) - len(text.lstrip())
    while (cycle := _CYCLE.match(text, pos)) is None:
        ind = _delimiter(text, pos)
        if ind < 0:
            raise _located('missing "cycle{...}"', text, len(text.rstrip()))
        if text[ind] == "}":
            late = _CYCLE.search(text, pos, ind)
            if late is not None:
                raise _located('missing ";" before "cycle{...}"', text, late.start())
            raise _located('expected ";" between letters ("}" only closes cycle{...})', text, ind)
        prefix.append(_letter(text, pos, ind))
        pos = ind + 1
        pos += len(text[pos:]) - len(text[pos:].lstrip())
    loop: list[Letter] = []
    pos = cycle.end()
    while True:
        ind = _delimiter(text, pos)
        if ind < 0:
            raise _located('missing closing "}"', text, cycle.start())
        if text[ind] == "}" and not loop and not text[pos:ind].strip():
            raise _located("empty cycle", text, cycle.start())
        loop.append(_letter(text, pos, ind))
        pos = ind + 1
        if text[ind] == "}":
            break
    if text[pos:].strip():
        raise _located('unexpected text after "cycle{...}"', text, pos + len(text[pos:]) - len(text[pos:].lstrip()))
    return tuple(prefix), tuple(loop)
