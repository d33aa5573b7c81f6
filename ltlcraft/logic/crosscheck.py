"""Differential checks between translators, after Spot's `ltlcross`: given, for one formula f,
each tool's automata of f and of !f, find words on which some automaton is wrong.

Two kinds of evidence, both decided by the independent oracle `lasso.holds`: a word accepted by
the product P_i ⊗ N_j of tool i's automaton of f and tool j's automaton of !f (one of the two
is wrong: the oracle says which), and a random lasso word on which an automaton's verdict differs
from the oracle's. Under exclusivity (letters hold exactly one atom) every automaton is first
restricted to such letters, so tools that know nothing of exclusivity compare fairly.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ltlcraft.logic.buchi import Buchi, accepting_lasso, accepts, intersect
from ltlcraft.logic.exclusive import on_atoms, one_atom_edges, restrict
from ltlcraft.logic.formula import Formula, ap
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.words import LassoWord

Letter = frozenset[str]
Word = LassoWord[Letter]


@dataclass(frozen=True, slots=True)
class Translation:
    """One tool's automata of a formula f (`positive`) and of its negation (`negative`)."""

    tool: str
    positive: Buchi
    negative: Buchi


@dataclass(frozen=True, slots=True)
class Finding:
    """An automaton that is wrong on `word`: `tool`'s automaton of f (`negated` False) or of !f
    accepts it although it does not satisfy that formula, or rejects it although it does.
    `evidence` says how the word was found (a product of two tools' automata, or a random word)."""

    tool: str
    negated: bool
    word: Word
    accepted: bool
    evidence: str


def common_atoms(f: Formula, automata: Sequence[Buchi]) -> tuple[str, ...]:
    """The sorted atoms of `f` and of every automaton (tools may drop atoms or add none)."""
    names = set(f.atoms())
    for aut in automata:
        names.update(aut.atoms)
    return tuple(sorted(names))


def _prepared(aut: Buchi, atoms: tuple[str, ...], exclusive: bool) -> Buchi:
    aut = on_atoms(aut, atoms)
    return restrict(aut) if exclusive else aut


def _product_word(a: Buchi, b: Buchi, exclusive: bool) -> Word | None:
    both = intersect(a, b)
    found = accepting_lasso(one_atom_edges(restrict(both)) if exclusive else both)
    return None if found is None else LassoWord(*found)


def cross_check(f: Formula, translations: Sequence[Translation], words: Sequence[Word], *,
                exclusive: bool = False) -> list[Finding]:
    """Every wrong automaton found for `f`: by the products P_i ⊗ N_j over all ordered pairs of
    tools (i = j included), then by the `words` (over the atoms of `f`; one atom per letter when
    `exclusive`). At most one finding per automaton, the first evidence met."""
    atoms = common_atoms(f, [aut for t in translations for aut in (t.positive, t.negative)])
    ready = [(t.tool, _prepared(t.positive, atoms, exclusive), _prepared(t.negative, atoms, exclusive))
             for t in translations]
    found: dict[tuple[str, bool], Finding] = {}

    def blame(tool: str, negated: bool, word: Word, accepted: bool, evidence: str) -> None:
        found.setdefault((tool, negated), Finding(tool, negated, word, accepted, evidence))

    for name_p, pos, _ in ready:
        for name_n, _, neg in ready:
            word = _product_word(pos, neg, exclusive)
            if word is None:
                continue
            evidence = f"the product of {name_p}'s automaton of the formula and {name_n}'s of its negation"
            if holds(f, *word):
                blame(name_n, True, word, True, evidence)
            else:
                blame(name_p, False, word, True, evidence)
    for word in words:
        truth = holds(f, *word)
        for name, pos, neg in ready:
            for negated, aut, expected in ((False, pos, truth), (True, neg, not truth)):
                verdict = accepts(aut, *word)
                if verdict != expected:
                    blame(name, negated, word, verdict, "a random word")
    return list(found.values())


def word_text(word: Word, atoms: Sequence[str]) -> str:
    """The word in Spot's syntax (`parse_word` reads it back): each letter a full conjunction of
    literals over `atoms`, e.g. `a & !b; cycle{!a & b}` (`1` when there is no atom)."""
    def letter(x: Letter) -> str:
        return " & ".join(("" if a in x else "!") + str(ap(a)) for a in atoms) or "1"

    prefix, loop = word.prefix, word.loop
    return "".join(f"{letter(x)}; " for x in prefix) + "cycle{" + "; ".join(map(letter, loop)) + "}"
