"""How deeply a formula nests, and the located error when it is deeper than the translator goes.

The parser takes any depth (no recursion); the translator's passes recurse on the formula, so a
goal nested a few hundred levels deep exhausts Python's call stack. The commands and the API
call the translator through `translated`/`synthesized`, which turn that into one message naming
the formula's place, its depth and the limit, instead of "nested too deeply".
"""
from __future__ import annotations

import sys
from collections.abc import Sequence

from ltlcraft.errors import SpecError
from ltlcraft.logic.buchi import Buchi
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.translate import translate
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan

# The nesting the translator handles whatever the operators (measured: 253 levels of `a & !(…)`,
# 625 of `X`, on Python's default limit of 1000 frames); deeper formulas may still work.
TRANSLATOR_DEPTH = 250


def depth(f: Formula) -> int:
    """The number of operators on the longest path from `f` down to an atom (an atom is 0),
    computed without recursion."""
    best, stack = 0, [(f, 0)]
    seen: set[tuple[int, int]] = set()
    while stack:
        g, d = stack.pop()
        if (id(g), d) in seen:  # hash-consed: a shared subformula is visited once per depth
            continue
        seen.add((id(g), d))
        best = max(best, d)
        stack.extend((a, d + 1) for a in g.args)
    return best


def too_deep(where: str, f: Formula) -> SpecError:
    """The error for formula `f` at `where` (a file:line, a spec path) that the translator could not take."""
    return SpecError(f"{where}: formula nested {depth(f)} levels deep; the translator handles formulas nested "
                     f"up to about {TRANSLATOR_DEPTH} levels (it recurses, within Python's limit of "
                     f"{sys.getrecursionlimit()} calls): simplify or split the formula")


def translated(f: Formula, where: str, *, form: str = "tgba", exclusive: bool = False,
               atoms: Sequence[str] | None = None) -> Buchi:
    """`translate(f, ...)`, with a located error (exit 2) when `f` nests too deeply."""
    try:
        return translate(f, form=form, exclusive=exclusive, atoms=atoms)
    except RecursionError:
        raise too_deep(where, f) from None


def synthesized(mission: Mission) -> dict[str, Plan]:
    """`synthesize(mission)`, with a located error naming the deepest goal when one nests too deeply."""
    from ltlcraft.mission.product import synthesize

    try:
        return synthesize(mission)
    except RecursionError:
        agent = max(mission.agents, key=lambda a: depth(a.goal))
        raise too_deep(f"{mission.source or mission.name}: agents.{agent.name}.goal", agent.goal) from None
