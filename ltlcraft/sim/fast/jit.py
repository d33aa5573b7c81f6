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


def _borrow_identity(a: Any) -> Any:
    return a


if numba is None:
    borrow: Callable[[Any], Any] = _borrow_identity
else:
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def _borrow(typingctx: Any, arr: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            src = context.make_array(arr)(context, builder, value=args[0])
            out = context.make_array(arr)(context, builder)
            for name in ("nitems", "itemsize", "data", "shape", "strides"):
                setattr(out, name, getattr(src, name))
            out.meminfo = cgutils.get_null_value(out.meminfo.type)
            out.parent = cgutils.get_null_value(out.parent.type)
            return out._getvalue()

        return arr(arr), codegen

    borrow = _borrow

borrow.__doc__ = """A view of an array without its reference count (compiled code only): the
loop's arrays live as long as its caller holds them, and counting each use atomically cost half
the compiled step (numba's NRT_incref/NRT_decref: 14 % of a run's samples under perf)."""
