"""One exception tree for every error a user can cause; the CLI maps it to exit code 2."""
from __future__ import annotations


class LtlcraftError(Exception):
    """Base of all user-facing errors: the message is complete and printed as is."""


class FormulaSyntaxError(LtlcraftError, ValueError):
    """An LTL formula (or a lasso word) that does not parse; carries the 1-based line and column."""

    def __init__(self, message: str, text: str, line: int, column: int, source: str | None = None) -> None:
        self.message = message
        self.text = text
        self.line = line
        self.column = column
        self.source = source
        super().__init__(self.render())

    def render(self) -> str:
        """Spot-style view: the offending line, a caret under the column, then the message."""
        lines = self.text.splitlines() or [""]
        shown = lines[min(self.line, len(lines)) - 1]
        where = f"{self.source}:{self.line}:{self.column}: " if self.source else ""
        caret = " " * (self.column - 1) + "^"
        return f"{where}{self.message}\n>>> {shown}\n    {caret}"


class SpecError(LtlcraftError):
    """A mission file that is malformed or inconsistent; the message names file:line:column."""


class UnsatisfiableError(LtlcraftError):
    """No plan can satisfy a goal: a negative result (exit 1), not bad input."""

    exit_code = 1


class TraceError(LtlcraftError):
    """A trace file that is truncated, corrupt or of the wrong format version."""


class InternalError(Exception):
    """A broken invariant inside ltlcraft (e.g. an uncertified plan): a bug, never a result."""
