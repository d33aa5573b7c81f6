"""The automaton type: transition-based generalized Büchi automata (TGBA), with state-based Büchi
automata (BA) as the special case `state_acc=True, n_acc=1`.

Letters are bitmasks over `atoms` (bit i set = atom i true). An edge label is a cube: a
conjunction of literals given by two disjoint bitmasks `pos` (must be true) and `neg` (must be
false); a Boolean label that is not a cube is written as several edges.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Edge:
    """One transition `src --[pos & !neg]--> dst` carrying acceptance marks (a bitmask of sets)."""

    dst: int
    pos: int
    neg: int
    marks: int = 0

    def matches(self, letter: int) -> bool:
        """Does the letter (bitmask of true atoms) satisfy this edge's cube?"""
        return (letter & self.pos) == self.pos and not (letter & self.neg)


@dataclass(frozen=True, slots=True)
class Buchi:
    """A TGBA: states 0..n-1 in BFS order from the initial state 0; `edges[s]` leaves state s.

    Acceptance is `Inf(0) & ... & Inf(n_acc-1)` over edge marks (`n_acc == 0`: every infinite run
    accepts). With `state_acc`, every edge leaving a state carries the same marks: the state's.
    """

    atoms: tuple[str, ...]
    edges: tuple[tuple[Edge, ...], ...]
    n_acc: int
    state_acc: bool = False
    name: str = ""
    initial: int = 0

    @property
    def n_states(self) -> int:
        return len(self.edges)

    @property
    def n_edges(self) -> int:
        return sum(len(out) for out in self.edges)

    @property
    def all_marks(self) -> int:
        return (1 << self.n_acc) - 1

    def state_marks(self, s: int) -> int:
        """Marks of state `s` for a state-based automaton (those of its outgoing edges)."""
        out = self.edges[s]
        return out[0].marks if out else 0

    def successors(self, s: int, letter: int) -> list[Edge]:
        """Edges leaving `s` that read `letter`."""
        return [e for e in self.edges[s] if e.matches(letter)]
