"""`njit`: numba's compiler when numba is installed (the `fast` extra), else the identity, so the
fast path's functions still run (slowly) as plain Python and its tests can say why they skip;
`objmode`, numba's escape back into Python from compiled code (the leader's planner), else a
context that does nothing."""
from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

#: Whether numba is installed (the compiled fast path is available).
AVAILABLE = numba is not None


def _no_objmode(**types: str) -> contextlib.nullcontext[None]:
    """Without numba everything already runs in the interpreter."""
    return contextlib.nullcontext()


#: numba's `objmode(**types)` (the block runs in the interpreter, its results typed by `types`);
#: it must be numba's own object for the compiler to see it.
objmode: Callable[..., Any] = _no_objmode if numba is None else numba.objmode


def njit(fn: F) -> F:
    """Compile `fn` in nopython mode, cached on disk (no compile step at install, one per machine
    on first use), with Python's float semantics (no fast-math: the same bits as the reference)."""
    if numba is None:
        return fn
    return numba.njit(cache=True)(fn)  # type: ignore[no-any-return]
