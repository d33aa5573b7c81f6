"""The tokenizer shared by the automaton readers (HOA in `hoa`, never claims in `never`), after
Spot's `parseaut` scanner: named-group regex tokens with 1-based line/column, `/* */` comments,
and errors located as `source:line:column`.
"""
from __future__ import annotations

import bisect
import re
from collections.abc import Callable
from dataclasses import dataclass

from ltlcraft.errors import FormulaSyntaxError
from ltlcraft.logic.cubes import Expr


class AutomatonSyntaxError(FormulaSyntaxError):
    """An automaton text (HOA or never claim) that is malformed or uses an unsupported feature.

    A `FormulaSyntaxError` subclass so it renders the same way: `source:line:column: message`
    over the offending line and a caret.
    """


@dataclass(frozen=True, slots=True)
class Token:
    """One lexeme with its 1-based position."""

    kind: str
    value: str
    line: int
    column: int


class Scanner:
    """Splits `text` into tokens of a named-group regex, skipping blanks and `/* */` comments.

    HOA comments nest (`/*a/*b*/c*/` is one comment); Promela's do not, and `nested=False`
    reads them the C way.
    """

    def __init__(self, text: str, pattern: re.Pattern[str], source: str | None, *, nested: bool) -> None:
        self.text = text
        self.source = source
        self._line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
        self.tokens = self._scan(pattern, nested)
        self.index = 0

    def error(self, message: str, offset_or_token: int | Token) -> AutomatonSyntaxError:
        """A syntax error at a token or text offset, with its line and column, for the caller to raise."""
        if isinstance(offset_or_token, Token):
            line, column = offset_or_token.line, offset_or_token.column
        else:
            line, column = self._position(offset_or_token)
        return AutomatonSyntaxError(message, self.text, line, column, self.source)

    def _position(self, offset: int) -> tuple[int, int]:
        line = bisect.bisect_right(self._line_starts, offset)
        return line, offset - self._line_starts[line - 1] + 1

    def _scan(self, pattern: re.Pattern[str], nested: bool) -> list[Token]:
        text, pos, out = self.text, 0, []
        blank = re.compile(r"[ \t\r\n\f]+")
        while pos < len(text):
            m = blank.match(text, pos)
            if m:
                pos = m.end()
                continue
            if text.startswith("/*", pos):
                pos = self._skip_comment(pos, nested)
                continue
            m = pattern.match(text, pos)
            if not m or m.lastgroup is None:
                raise self.error(f"unexpected character {text[pos]!r}", pos)
            out.append(Token(m.lastgroup, m.group(), *self._position(pos)))
            pos = m.end()
        out.append(Token("EOF", "", *self._position(pos)))
        return out

    def _skip_comment(self, start: int, nested: bool) -> int:
        depth, pos = 0, start
        while pos < len(self.text):
            if self.text.startswith("/*", pos) and (nested or depth == 0):
                depth, pos = depth + 1, pos + 2
            elif self.text.startswith("*/", pos):
                depth, pos = depth - 1, pos + 2
                if depth == 0:
                    return pos
            else:
                pos += 1
        raise self.error("unterminated comment", start)

    # --- cursor -------------------------------------------------------------------------------
    def peek(self) -> Token:
        """The current token, not consumed."""
        return self.tokens[self.index]

    def next(self) -> Token:
        """Consume and return the current token (EOF is never consumed)."""
        tok = self.tokens[self.index]
        if tok.kind != "EOF":
            self.index += 1
        return tok

    def chain(self, symbol: str, node: str, operand: Callable[[], Expr]) -> Expr:
        """`operand (symbol operand)*`, folded left into `(node, left, right)` trees."""
        left = operand()
        while self.peek().value == symbol:
            self.next()
            left = (node, left, operand())
        return left

    def expect(self, kind: str, what: str) -> Token:
        """Consume a token of `kind`, or fail naming `what` was expected."""
        tok = self.next()
        if tok.kind != kind:
            raise self.error(f"expected {what}, got {describe(tok)}", tok)
        return tok

    def expect_value(self, value: str) -> Token:
        """Consume the token `value`, or fail naming it."""
        tok = self.next()
        if tok.value != value or tok.kind == "STRING":
            raise self.error(f"expected '{value}', got {describe(tok)}", tok)
        return tok


def describe(tok: Token) -> str:
    """How an error message names a token."""
    return "end of input" if tok.kind == "EOF" else f"'{tok.value}'"
