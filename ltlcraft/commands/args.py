"""The argument types every command shares, so a bad number is refused the same way everywhere:
argparse prints `ltlcraft CMD: error: argument --seed: expected a non-negative integer, got '-1'`
and exits 2, before anything runs."""
from __future__ import annotations

import argparse
import math


def _int_at_least(text: str, low: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = low - 1
    if value < low:
        msg = f"expected {what}, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (counts: --runs, --cycles, --workers, --min-cycles)."""
    return _int_at_least(text, 1, "a positive integer")


def non_negative_int(text: str) -> int:
    """An integer >= 0 (seeds, run indices)."""
    return _int_at_least(text, 0, "a non-negative integer")


def positive_seconds(text: str) -> float:
    """A finite number of seconds > 0 (--duration, --deadlock-after)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        msg = f"expected a positive number of seconds, got {text!r}"
        raise argparse.ArgumentTypeError(msg)
    return value


def engine_argument(p: argparse.ArgumentParser) -> None:
    """`--engine`, the co-simulation's loop (`ltlcraft.sim.backend.ENGINES`): run and sweep share it."""
    from ltlcraft.sim.backend import ENGINES

    p.add_argument("--engine", choices=ENGINES, default="auto",
                   help="the co-simulation's loop: 'python' (the reference), 'fast' (compiled, the same trace; "
                   "needs numba: pip install 'ltlcraft[fast]') or 'auto' (default: fast where numba is installed and "
                   "its kernels are compiled, which a sweep does first, else python)")


def note_compile(engine: str) -> None:
    """One line on stderr before the fast engine compiles its kernels (the first use of this
    version: about a minute of CPU, silent otherwise): `run --engine fast`, and a sweep."""
    import sys

    from ltlcraft.sim.backend import compiles
    from ltlcraft.sim.fast.jit import cache_dir

    if compiles(engine):
        print(f"ltlcraft: compiling the fast engine (first use of this version, about a minute; cached in "
              f"{cache_dir()})", file=sys.stderr)
