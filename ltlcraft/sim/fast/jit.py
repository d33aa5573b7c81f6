"""`njit`: numba's compiler when numba is installed (the `fast` extra), else the identity, so the
fast path's functions still run (slowly) as plain Python and its tests can say why they skip."""
from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

#: Whether numba is installed (the compiled fast path is available).
AVAILABLE = numba is not None


def njit(fn: F) -> F:
    """Compile `fn` in nopython mode, cached on disk (no compile step at install, one per machine
    on first use), with Python's float semantics (no fast-math: the same bits as the reference)."""
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True)(fn)  # type: ignore[no-any-return]
