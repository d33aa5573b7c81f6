"""Keep freed memory in the process for the next NumPy temporary instead of handing it back.

A vectorised check over a long trace makes many short-lived arrays of a few MB. glibc's malloc
maps each one fresh (above its mmap threshold) or trims the heap after it is freed, so every
temporary is faulted in again page by page: on this machine kind ~3.6 µs per 4 KiB page, i.e.
~2.6 ms for a 365,000-sample column whose arithmetic takes 0.1 ms (measured: `x - c·rint(x/c)`
over 365,000 floats, 5.0 ms with the defaults, 0.45 ms with the settings here). Raising both
thresholds lets freed blocks be reused. Only for a command's own process (the CLI calls it; the
library never changes the allocator of its caller); a no-op where malloc is not glibc's.
"""
from __future__ import annotations

import ctypes
import sys

#: mallopt parameters (glibc malloc.h) and the values set: blocks up to 32 MiB (glibc's maximum
#: on 64-bit) come from the heap, and the heap is not trimmed below 512 MiB of free top memory.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD = 32 * 1024 * 1024
TRIM_THRESHOLD = 512 * 1024 * 1024


def reuse_freed_memory() -> bool:
    """Set glibc's mmap and trim thresholds so freed arrays are reused; True if they were set."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):   # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
