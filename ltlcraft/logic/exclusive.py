"""Exclusive alphabets: letters that hold exactly one atom (a robot provides one service per step).

`restrict` keeps of an automaton only what it reads on such letters; `one_atom_edges` then
writes every edge as one edge per atom it admits, so labels are letters; `on_atoms` moves an
automaton onto a larger or reordered atom list, so that automata from different tools (which
may drop atoms a formula does not need) share one alphabet.
"""
from __future__ import annotations

from collections.abc import Sequence

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.expand import Alphabet


def on_atoms(aut: Buchi, atoms: Sequence[str]) -> Buchi:
    """The automaton over `atoms` (which must contain all of `aut.atoms`), same language on them."""
    where = {x: i for i, x in enumerate(atoms)}
    missing = [x for x in aut.atoms if x not in where]
    if missing:
        msg = f"on_atoms: atoms {missing} of the automaton are not in {list(atoms)}"
        raise ValueError(msg)
    bits = [1 << where[x] for x in aut.atoms]

    def lift(mask: int) -> int:
        return sum(bit for i, bit in enumerate(bits) if mask >> i & 1)

    edges = tuple(tuple(Edge(e.dst, lift(e.pos), lift(e.neg), e.marks) for e in out)
                  for out in aut.edges)
    return Buchi(tuple(atoms), edges, aut.n_acc, aut.state_acc, aut.name, aut.initial)


def restrict(aut: Buchi) -> Buchi:
    """The automaton restricted to letters holding exactly one atom of `aut.atoms`."""
    alphabet = Alphabet(aut.atoms, exclusive=True)
    edges = tuple(tuple(Edge(e.dst, *cube, e.marks) for e in out
                        if (cube := alphabet.cube(e.pos, e.neg)) is not None)
                  for out in aut.edges)
    return Buchi(aut.atoms, edges, aut.n_acc, aut.state_acc, aut.name, aut.initial)


def one_atom_edges(aut: Buchi) -> Buchi:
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
