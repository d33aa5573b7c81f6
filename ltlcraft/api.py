"""The public entry points of `ltlcraft` (re-exported by the package): formulas given as text or
as a parsed `Formula`, missions from files, plans, runs and their verification.

    from ltlcraft import load_mission, synthesize, execute, RunOptions
    mission = load_mission("specs/paper.yaml")
    run = execute(mission, synthesize(mission), RunOptions(out=Path("trace.jsonl"), cycles=1))
    print(run.reason, run.verify(min_cycles=1).certified)
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

from ltlcraft.logic.buchi import Buchi
from ltlcraft.logic.buchi import accepts as _accepts
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.lasso import holds as _holds
from ltlcraft.logic.parse import as_formula, parse
from ltlcraft.logic.words import LassoWord
from ltlcraft.mission.spec import load_mission
from ltlcraft.nesting import synthesized as synthesize
from ltlcraft.nesting import translated
from ltlcraft.sim.backend import Execution, RunOptions, execute
from ltlcraft.verify import VerifyResult, verify_trace


def formula(f: str | Formula) -> Formula:
    """`f` parsed when it is text (FormulaSyntaxError on bad syntax), else `f` itself."""
    return as_formula(f)


def translate(f: str | Formula, *, form: str = "tgba", exclusive: bool = False,
              atoms: Sequence[str] | None = None) -> Buchi:
    """The TGBA (`form="tgba"`) or Büchi automaton (`"ba"`) of an LTL formula
    (`ltlcraft.logic.translate.translate`)."""
    return translated(formula(f), "formula", form=form, exclusive=exclusive, atoms=atoms)


def holds(f: str | Formula, word: LassoWord[frozenset[str]]) -> bool:
    """Does the lasso word prefix·loop^ω satisfy `f`? (exact lasso semantics, the oracle)."""
    return _holds(formula(f), *word)


def accepts(aut: Buchi, word: LassoWord[Iterable[str]]) -> bool:
    """Does the automaton accept the lasso word?"""
    return _accepts(aut, *word)


__all__ = [
    "Buchi", "Execution", "Formula", "LassoWord", "RunOptions", "VerifyResult", "accepts", "execute",
    "formula", "holds", "load_mission", "parse", "synthesize", "translate", "verify_trace",
]
