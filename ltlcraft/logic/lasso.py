"""Exact LTL semantics on ultimately periodic words u·v^ω: the independent oracle.

Positions 0..n-1 (n = |u|+|v|) stand for the whole infinite word, since position n-1 is followed
by |u|, the loop start. Each subformula gets a truth vector, a Python int with bit i set when it
holds at position i, computed bottom-up; every until-like operator is reduced to `U` by duality,
and `U` is solved bit-parallel on the word unrolled once more around the loop. Total work is
|φ| · O(log n) operations on n-bit integers, i.e. linear in |φ|·n for the word sizes used here.
This module shares no code with the translator on purpose.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ltlcraft.logic.formula import Formula, Op


@dataclass(frozen=True, slots=True)
class _Word:
    """Shape of the folded word: n positions, loop starting at `start`, `full` = all-ones mask."""

    n: int
    start: int
    full: int

    def next(self, v: int) -> int:
        """X: bit i of the result is bit succ(i) of v, where succ(n-1) = start."""
        shifted = v >> 1
        if (v >> self.start) & 1:
            shifted |= 1 << (self.n - 1)
        return shifted

    def until(self, g: int, h: int) -> int:
        """g U h, by doubling on the word unrolled to u·v·v (every reachable position appears
        within |u|+|v| steps of any position, so a witness never needs a third copy of v).

        After the round with shift k, `res` marks witnesses within 2k steps and `span` marks
        positions where g holds for the next 2k steps: O(log n) big-int operations.
        """
        n, s = self.n, self.start
        res = h | ((h >> s) << n)
        span = g | ((g >> s) << n)
        shift, length = 1, 2 * n - s
        while shift < length:
            res |= span & (res >> shift)
            span &= span >> shift
            shift <<= 1
        return res & self.full


def _word(prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> _Word:
    if not loop:
        msg = "the loop of a lasso word must be non-empty"
        raise ValueError(msg)
    n = len(prefix) + len(loop)
    return _Word(n, len(prefix), (1 << n) - 1)


def truth_vector(f: Formula, prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> int:
    """Bitset of the positions 0..|u|+|v|-1 of u·v^ω at which `f` holds."""
    w = _word(prefix, loop)
    letters = [*prefix, *loop]
    full = w.full
    val: dict[Formula, int] = {}
    for sub in f.subformulas():
        op, a = sub.op, [val[x] for x in sub.args]
        if op is Op.TRUE:
            v = full
        elif op is Op.FALSE:
            v = 0
        elif op is Op.AP:
            v = sum(1 << i for i, letter in enumerate(letters) if sub.name in letter)
        elif op is Op.NOT:
            v = full ^ a[0]
        elif op is Op.AND:
            v = full
            for x in a:
                v &= x
        elif op is Op.OR:
            v = 0
            for x in a:
                v |= x
        elif op is Op.XOR:
            v = a[0] ^ a[1]
        elif op is Op.IMPLIES:
            v = (full ^ a[0]) | a[1]
        elif op is Op.EQUIV:
            v = full ^ a[0] ^ a[1]
        elif op is Op.X:
            v = w.next(a[0])
        elif op is Op.F:
            v = w.until(full, a[0])
        elif op is Op.G:
            v = full ^ w.until(full, full ^ a[0])
        elif op is Op.U:
            v = w.until(a[0], a[1])
        elif op is Op.R:  # g R h = !(!g U !h)
            v = full ^ w.until(full ^ a[0], full ^ a[1])
        elif op is Op.W:  # g W h = !(!h U (!g & !h))
            v = full ^ w.until(full ^ a[1], full ^ (a[0] | a[1]))
        elif op is Op.M:  # g M h = h U (g & h)
            v = w.until(a[1], a[0] & a[1])
        else:  # pragma: no cover - Op is closed
            raise AssertionError(op)
        val[sub] = v
    return val[f]


def holds(f: Formula, prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> bool:
    """Decide u·v^ω ⊨ f for u = prefix, v = loop (letters list the true atoms); loop non-empty."""
    return bool(truth_vector(f, prefix, loop) & 1)
