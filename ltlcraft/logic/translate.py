"""LTL → Büchi automata: simplify, expand to a TGBA, prune, reduce by simulation, degeneralise.

The pipeline is `rewrite.simplify` (NNF) → `expand` (Couvreur-style tableau, dominated
transitions pruned) → `scc_filter` → `simulation.reduce` (direct-simulation quotient) → for
`form="ba"`, `degeneralize` and the same reductions again. Every step keeps the language.
"""
from __future__ import annotations

import functools
from collections.abc import Sequence

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.degen import degeneralize
from ltlcraft.logic.expand import Alphabet, expand
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.rewrite import simplify
from ltlcraft.logic.sccfilter import scc_filter
from ltlcraft.logic.simulation import reduce

FORMS = ("tgba", "ba")


def _one_atom_edges(aut: Buchi) -> Buchi:
    """Under exclusivity, one edge per satisfying atom (`pos` = that atom): labels are letters."""
    n = len(aut.atoms)
    edges = []
    for out in aut.edges:
        new = []
        for e in out:
            choices = [e.pos] if e.pos else [1 << i for i in range(n) if not e.neg >> i & 1]
            new += [Edge(e.dst, bit, 0, e.marks) for bit in choices]
        edges.append(tuple(new))
    return normalize(Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name,
                           aut.initial))


def _reduced(aut: Buchi, exclusive: bool) -> Buchi:
    """Alternate SCC pruning and simulation reduction until the size stops shrinking."""
    aut = scc_filter(aut)
    while True:
        smaller = scc_filter(reduce(aut, exclusive))
        if (smaller.n_states, smaller.n_edges) >= (aut.n_states, aut.n_edges):
            return aut
        aut = smaller


@functools.lru_cache(maxsize=4096)
def _translate(f: Formula, form: str, exclusive: bool, atoms: tuple[str, ...]) -> Buchi:
    aut = _reduced(expand(simplify(f), Alphabet(atoms, exclusive)), exclusive)
    if form == "ba":
        aut = _reduced(degeneralize(aut), exclusive)
    if exclusive:
        aut = _one_atom_edges(aut)
    return Buchi(aut.atoms, aut.edges, aut.n_acc, aut.state_acc, str(f), 0)


def translate(
    f: Formula, *, form: str = "tgba", exclusive: bool = False,
    atoms: Sequence[str] | None = None,
) -> Buchi:
    """The automaton of `f`: a TGBA (`form="tgba"`) or a state-based Büchi automaton ("ba").

    `atoms` fixes the automaton's atom list and order (default: the sorted atoms of `f`; extra
    atoms are unconstrained). With `exclusive`, only letters holding exactly one atom of `atoms`
    exist (a robot provides one service per step), and every edge reads one atom.
    """
    if form not in FORMS:
        msg = f"unknown automaton form {form!r} (expected one of {', '.join(FORMS)})"
        raise ValueError(msg)
    names = tuple(sorted(f.atoms())) if atoms is None else tuple(atoms)
    missing = f.atoms() - set(names)
    if missing or len(set(names)) != len(names):
        what = f"atoms {sorted(missing)} of the formula missing" if missing else "duplicate atoms"
        msg = f"translate: bad atom list {list(names)}: {what}"
        raise ValueError(msg)
    return _translate(f, form, exclusive, names)
