"""ltlcraft: LTL missions for two robots that carry one object without exchanging messages.

The public API (`ltlcraft.api`), loaded on first use so that `import ltlcraft` stays cheap for
the command line: `parse`, `translate`, `holds`, `accepts`, `load_mission`, `synthesize`,
`execute` (returns an `Execution` with `.verify()` and `.report(out)`), `verify_trace`.
Formulas may be given as text or as a parsed `Formula`.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time the same names load lazily
    from ltlcraft.api import (
        Buchi,
        Execution,
        Formula,
        LassoWord,
        RunOptions,
        VerifyResult,
        accepts,
        execute,
        formula,
        holds,
        load_mission,
        parse,
        synthesize,
        translate,
        verify_trace,
    )

__all__ = [
    "Buchi", "Execution", "Formula", "LassoWord", "RunOptions", "VerifyResult", "__version__", "accepts",
    "execute", "formula", "holds", "load_mission", "parse", "synthesize", "translate", "verify_trace",
]
_API = frozenset(__all__) - {"__version__"}


def __getattr__(name: str) -> Any:
    """Import the public API on first use (PEP 562)."""
    if name in _API:
        value = getattr(importlib.import_module("ltlcraft.api"), name)
        globals()[name] = value
        return value
    msg = f"module 'ltlcraft' has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
