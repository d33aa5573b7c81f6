"""Lasso words u·v^ω, and the shortest lasso that explains a finite word (`infer_lasso`).

`LassoWord` is the one representation of an ultimately periodic word: a plan's word, the lasso a
verdict is judged on, and the argument of `holds` / `accepts` (it unpacks as `prefix, loop`:
`holds(f, *word)`). Letters are whatever the caller's alphabet is: sets of true atoms for the
semantics, service names for the words robots provide (`letters()` converts).
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

L = TypeVar("L")
M = TypeVar("M")


@dataclass(frozen=True, slots=True)
class LassoWord(Generic[L]):
    """prefix · loop^ω, the loop non-empty."""

    prefix: tuple[L, ...]
    loop: tuple[L, ...]

    def __post_init__(self) -> None:
        if not self.loop:
            msg = "the loop of a lasso word must be non-empty"
            raise ValueError(msg)

    def __iter__(self) -> Iterator[tuple[L, ...]]:
        """`prefix, loop = word`, and `holds(f, *word)`."""
        return iter((self.prefix, self.loop))

    def letter(self, i: int) -> L:
        """Letter i (from 0) of prefix · loop^ω."""
        u, v = self.prefix, self.loop
        return u[i] if i < len(u) else v[(i - len(u)) % len(v)]

    def departure(self, word: Sequence[L]) -> int | None:
        """The first position where the finite `word` is not a prefix of this lasso, or None."""
        return next((i for i, s in enumerate(word) if s != self.letter(i)), None)

    def copies(self, word: Sequence[L]) -> int:
        """Full copies of the loop that `word` shows after the prefix (assuming it is a prefix)."""
        return max(0, (len(word) - len(self.prefix)) // len(self.loop))

    def map(self, f: Callable[[L], M]) -> LassoWord[M]:
        """The same lasso with every letter mapped by `f`."""
        return LassoWord(tuple(map(f, self.prefix)), tuple(map(f, self.loop)))


def letters(word: LassoWord[str]) -> LassoWord[frozenset[str]]:
    """A word of single names (one service per step) as a word of letters (sets of true atoms)."""
    return word.map(lambda s: frozenset({s}))


def infer_lasso(word: Sequence[L], min_cycles: int) -> LassoWord[L] | None:
    """The shortest lasso u·v^ω (least |u|+|v|, then least |u|) of which `word` is a prefix with
    at least `min_cycles` full copies of v; None when there is none."""
    w, n = tuple(word), len(word)
    for total in range(1, n + 1):
        for p in range(total):
            q = total - p
            if p + min_cycles * q <= n and w[p + q:] == w[p:n - q]:
                return LassoWord(w[:p], w[p:p + q])
    return None
