"""`njit`: numba's compiler when numba is installed (the `fast` extra), else the identity, so the
fast path's functions still run (slowly) as plain Python and its tests can say why they skip;
`objmode`, numba's escape back into Python from compiled code (the leader's planner), else a
context that does nothing."""
from __future__ import annotations

import contextlib
import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

numba: Any
try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None



def _libm_pow() -> int | None:
    """The address of the C library's `pow`, which CPython's float `**` calls (`pymath.square`
    calls it from compiled code), or None where it cannot be found (ctypes cannot open the
    process's own symbols on Windows)."""
    import ctypes

    try:
        return ctypes.cast(ctypes.CDLL(None).pow, ctypes.c_void_p).value
    except (OSError, AttributeError, TypeError):
        return None


#: The C library's `pow` (None: not found, or numba absent).
LIBM_POW = _libm_pow() if numba is not None else None
#: Whether the compiled fast path is available: numba installed, and the C library's `pow` found
#: (without it the kernels could not square as CPython does, so the trace could differ).
AVAILABLE = LIBM_POW is not None


def _no_objmode(**types: str) -> contextlib.nullcontext[None]:
    """Without numba everything already runs in the interpreter."""
    return contextlib.nullcontext()


#: numba's `objmode(**types)` (the block runs in the interpreter, its results typed by `types`);
#: it must be numba's own object for the compiler to see it.
objmode: Callable[..., Any] = _no_objmode if numba is None else numba.objmode


def _source_digest() -> str:
    """A digest of every source the compiled code is built from: the simulator's modules (the
    kernels inline each other and the reference's constants) and the model they read."""
    root = Path(__file__).resolve().parents[2]
    files = sorted((root / "sim").rglob("*.py")) + [root / "mission" / "model.py", root / "vocab.py"]
    h = hashlib.sha1()
    for f in files:
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def cache_dir() -> str:
    """Where the compiled kernels are cached: one directory per source digest. numba checks only
    the stamp of a function's own file, so a kernel that inlines another module's code or
    constants would otherwise be loaded stale after that module changed (a changed state layout
    in drive.py kept world.py's cached loop reading the old one)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "ltlcraft")
    return os.path.join(base, f"numba-{_source_digest()}")


def cold() -> bool:
    """Whether the kernels still have to be compiled (numba installed, the loop not cached for
    this version of the sources)."""
    return numba is not None and not any(Path(cache_dir()).rglob("*run_chunk*.nbi"))


def njit(fn: F) -> F:
    """Compile `fn` in nopython mode, cached on disk under `cache_dir` (no compile step at
    install, one per machine and version on first use), with Python's float semantics (no
    fast-math: the same bits as the reference), and without numba's reference counting: the
    kernels allocate nothing, they work on the arrays their Python caller holds, and counting
    each array's use in and out was a tenth of the loop's instructions (callgrind: 40 calls of
    NRT_incref/NRT_decref a robot and tick)."""
    return _compiled(fn, "never", nrt=False)


def inline(fn: F) -> F:
    """`njit`, and inlined into each compiled caller (numba's IR inlining). For the functions
    that take an agent's tuple of arrays: a call passes the tuple as ~100 scalars on the stack,
    which cost more than most of their bodies."""
    return _compiled(fn, "always", nrt=False)


def with_python(fn: F) -> F:
    """`njit` with numba's runtime, for a kernel holding an `objmode` block (lifting one into
    the interpreter needs it)."""
    return _compiled(fn, "never", nrt=True)


def _compiled(fn: F, how: str, *, nrt: bool) -> F:
    if numba is None:
        return fn
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = cache_dir()        # read once, when the dispatcher makes its cache
    try:
        return numba.njit(cache=True, inline=how, _nrt=nrt)(fn)
    finally:
        numba.config.CACHE_DIR = saved
