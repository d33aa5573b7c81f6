"""The automaton type: transition-based generalized Büchi automata (TGBA), with state-based Büchi
automata (BA) as the special case `state_acc=True, n_acc=1`.

Letters are bitmasks over `atoms` (bit i set = atom i true). An edge label is a cube: a
conjunction of literals given by two disjoint bitmasks `pos` (must be true) and `neg` (must be
false); a Boolean label that is not a cube is written as several edges.
"""
from __future__ import annotations

import operator
from collections.abc import Callable, Iterable, Sequence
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
        """Number of states (states are 0 .. n_states - 1)."""
        return len(self.edges)

    @property
    def n_edges(self) -> int:
        """Number of edges over all states."""
        return sum(map(len, self.edges))

    @property
    def all_marks(self) -> int:
        """The bitmask with every acceptance set: a cycle is accepting when its marks cover it."""
        return (1 << self.n_acc) - 1

    @property
    def marks_on_states(self) -> bool:
        """Every edge leaving a state carries the same marks (acceptance can be read as state-based)."""
        return all(len({e.marks for e in out}) <= 1 for out in self.edges)

    def state_marks(self, s: int) -> int:
        """Marks of state `s` for a state-based automaton (those of its outgoing edges)."""
        out = self.edges[s]
        return out[0].marks if out else 0


# --------------------------------------------------------------------------------------------
# Graph utilities (iterative, so deep automata never hit Python's recursion limit)
# --------------------------------------------------------------------------------------------

def sccs(succ: Sequence[Sequence[int]]) -> list[list[int]]:
    """Strongly connected components of the graph `v -> succ[v]` (Tarjan, iterative).

    Components come in reverse topological order: every edge leaving a component goes to one
    listed earlier.
    """
    n = len(succ)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work = [(root, iter(succ[root]))]  # DFS path: each vertex with its unvisited successors
        while work:
            v, successors = work[-1]
            for w in successors:
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append((w, iter(succ[w])))
                    break
                if on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
            else:
                work.pop()
                if work:
                    u = work[-1][0]
                    if low[v] < low[u]:
                        low[u] = low[v]
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack[w] = False
                        comp.append(w)
                        if w == v:
                            break
                    out.append(comp)
    return out


def scc_map(succ: Sequence[Sequence[int]]) -> tuple[list[list[int]], list[int]]:
    """The components of `sccs(succ)` and, for each vertex, the index of its component."""
    comps = sccs(succ)
    comp_of = [0] * len(succ)
    for c, members in enumerate(comps):
        for v in members:
            comp_of[v] = c
    return comps, comp_of


def accepting_components(aut: Buchi) -> tuple[list[list[int]], list[int], list[bool]]:
    """SCCs of the automaton, each state's SCC, and whether each SCC holds an accepting cycle.

    An SCC is accepting when its internal edges exist and together carry every acceptance mark.
    """
    comps, comp_of = scc_map([[e.dst for e in out] for out in aut.edges])
    seen_marks = [-1] * len(comps)  # -1: no internal edge yet
    for s, out in enumerate(aut.edges):
        c = comp_of[s]
        for e in out:
            if comp_of[e.dst] == c:
                seen_marks[c] = (seen_marks[c] if seen_marks[c] >= 0 else 0) | e.marks
    full = aut.all_marks
    return comps, comp_of, [m >= 0 and m & full == full for m in seen_marks]


def reachable(aut: Buchi) -> list[int]:
    """States reachable from the initial state, in BFS order (edges visited in stored order)."""
    order = [aut.initial]
    seen = {aut.initial}
    for s in order:
        for e in aut.edges[s]:
            if e.dst not in seen:
                seen.add(e.dst)
                order.append(e.dst)
    return order


def normalize(aut: Buchi) -> Buchi:
    """Drop unreachable states, renumber the rest 0..n-1 in BFS order from the initial state,
    and sort and de-duplicate every state's edges, so equal automata print identically.

    Sorting by destination first keeps the numbering a BFS order of the sorted automaton.
    """
    order = reachable(aut)
    if order == list(range(aut.n_states)):  # numbered already (most calls): keep the edges
        edges = [_sorted_unique(out) for out in aut.edges]
    else:
        new = {s: i for i, s in enumerate(order)}
        edges = [_sorted_unique([Edge(new[e.dst], e.pos, e.neg, e.marks) for e in aut.edges[s]])
                 for s in order]
    return Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name, 0)


def _sorted_unique(out: Sequence[Edge]) -> tuple[Edge, ...]:
    """The distinct edges by (destination, marks, pos, neg), keyed by plain tuples: hashing and
    comparing those costs less than hashing edges and sorting them through a key function."""
    if len(out) < 2:
        return tuple(out)
    keys = [(e.dst, e.marks, e.pos, e.neg) for e in out]
    if all(map(operator.lt, keys, keys[1:])):  # sorted and distinct already (most states)
        return tuple(out)
    keyed = dict(zip(keys, out, strict=True))
    return tuple(keyed[k] for k in sorted(keyed))


# --------------------------------------------------------------------------------------------
# Words, runs and emptiness
# --------------------------------------------------------------------------------------------


def letter_mask(aut: Buchi, letter: Iterable[str]) -> int:
    """The bitmask of `letter` over `aut.atoms`; atoms the automaton does not know are ignored."""
    mask = 0
    for i, name in enumerate(aut.atoms):
        if name in letter:
            mask |= 1 << i
    return mask


def cube_letter(aut: Buchi, edge: Edge) -> frozenset[str]:
    """A concrete letter read by `edge`: exactly the atoms its cube requires to be true."""
    return frozenset(name for i, name in enumerate(aut.atoms) if edge.pos >> i & 1)


def accepts(aut: Buchi, prefix: Sequence[Iterable[str]], loop: Sequence[Iterable[str]]) -> bool:
    """Does the automaton accept the lasso word prefix·loop^ω (letters: sets of true atoms)?"""
    return accepts_from(aut, (aut.initial,), prefix, loop)


def accepts_from(aut: Buchi, starts: Iterable[int], prefix: Sequence[Iterable[str]],
                 loop: Sequence[Iterable[str]]) -> bool:
    """Does a run of the automaton from one of the states `starts` accept prefix·loop^ω?

    Decided on the product of the automaton with the word's position graph, by looking for a
    reachable SCC whose internal edges carry every acceptance mark.
    """
    if not loop:
        msg = "the loop of a lasso word must not be empty"
        raise ValueError(msg)
    return accepts_masks(aut, starts, [letter_mask(aut, x) for x in (*prefix, *loop)], len(prefix))


def accepts_masks(aut: Buchi, starts: Iterable[int], letters: Sequence[int], back: int) -> bool:
    """`accepts_from` for the word letters[:back]·letters[back:]^ω given as bitmasks over
    `aut.atoms` (back < len(letters)): callers holding masks need not spell letters out."""
    length = len(letters)
    nodes = [q * length for q in dict.fromkeys(starts)]  # (state q, position i) as q * length + i
    index = {node: k for k, node in enumerate(nodes)}
    succ: list[list[tuple[int, int]]] = []
    for node in nodes:
        q, i = divmod(node, length)
        j = i + 1 if i + 1 < length else back
        out = []
        letter = letters[i]
        for e in aut.edges[q]:
            if letter & e.pos == e.pos and not letter & e.neg:  # e.matches(letter), inlined
                key = e.dst * length + j
                k = index.get(key)
                if k is None:
                    k = index[key] = len(nodes)
                    nodes.append(key)
                out.append((k, e.marks))
        succ.append(out)
    comps, comp_of = scc_map([[w for w, _ in out] for out in succ])
    seen = [-1] * len(comps)
    for v, out in enumerate(succ):
        c = comp_of[v]
        for w, marks in out:
            if comp_of[w] == c:
                seen[c] = max(seen[c], 0) | marks
    full = aut.all_marks
    return any(m >= 0 and m & full == full for m in seen)


def live_components(
    aut: Buchi, comps: list[list[int]], comp_of: list[int], good: list[bool]
) -> list[bool]:
    """For each SCC (as from `accepting_components`): can it reach an accepting one?"""
    live = [False] * len(comps)
    # Reverse topological order: successors' components are decided before their predecessors'.
    for c, members in enumerate(comps):
        live[c] = good[c] or any(live[comp_of[e.dst]] for s in members for e in aut.edges[s])
    return live


def nonempty_states(aut: Buchi) -> frozenset[int]:
    """States whose language is non-empty: those that can reach an accepting SCC."""
    comps, comp_of, good = accepting_components(aut)
    live = live_components(aut, comps, comp_of, good)
    return frozenset(s for s in range(aut.n_states) if live[comp_of[s]])


def is_empty(aut: Buchi) -> bool:
    """True when the automaton accepts no word."""
    return aut.initial not in nonempty_states(aut)


def _bfs_path(
    aut: Buchi, start: int, inside: Callable[[int], bool], goal: Callable[[Edge], bool]
) -> list[Edge]:
    """Shortest edge sequence from `start`, through states satisfying `inside`, ending with an
    edge satisfying `goal`; [] only if there is none (callers guarantee there is)."""
    parent: dict[int, tuple[int, Edge] | None] = {start: None}
    queue = [start]
    for s in queue:
        for e in aut.edges[s]:
            if not inside(e.dst):
                continue
            if goal(e):
                path = [e]
                node = s
                while parent[node] is not None:
                    prev, edge = parent[node]  # type: ignore[misc]
                    path.append(edge)
                    node = prev
                return path[::-1]
            if e.dst not in parent:
                parent[e.dst] = (s, e)
                queue.append(e.dst)
    return []


def accepting_lasso(
    aut: Buchi,
) -> tuple[tuple[frozenset[str], ...], tuple[frozenset[str], ...]] | None:
    """A lasso word (prefix, loop) accepted by the automaton, or None when it is empty.

    The prefix leads by a shortest path to an accepting SCC; the loop cycles inside it through
    one edge of every acceptance set.
    """
    comps, comp_of, good = accepting_components(aut)
    live_states = [s for s in reachable(aut) if good[comp_of[s]]]
    if not live_states:
        return None
    target = live_states[0]
    comp = comp_of[target]
    prefix = [] if target == aut.initial else _bfs_path(
        aut, aut.initial, lambda s: True, lambda e: e.dst == target
    )
    loop: list[Edge] = []
    cur, need = target, aut.all_marks
    in_comp = lambda s: comp_of[s] == comp  # noqa: E731 - a one-line predicate
    while need:
        step = _bfs_path(aut, cur, in_comp, lambda e: bool(e.marks & need))  # noqa: B023 - called within this iteration
        for e in step:
            need &= ~e.marks
        loop += step
        cur = step[-1].dst
    loop += _bfs_path(aut, cur, in_comp, lambda e: e.dst == target)
    return (
        tuple(cube_letter(aut, e) for e in prefix),
        tuple(cube_letter(aut, e) for e in loop),
    )


def intersect(a: Buchi, b: Buchi) -> Buchi:
    """The product automaton accepting L(a) ∩ L(b).

    Atoms are `a.atoms` followed by b's other atoms; acceptance sets are a's, then b's
    (`Inf` of all of them); reachable pairs only, normalized.
    """
    atoms = a.atoms + tuple(x for x in b.atoms if x not in a.atoms)
    where = {x: i for i, x in enumerate(atoms)}
    remap = [1 << where[x] for x in b.atoms]

    def lift(mask: int) -> int:
        out = 0
        for i, bit in enumerate(remap):
            if mask >> i & 1:
                out |= bit
        return out

    b_edges = [[Edge(e.dst, lift(e.pos), lift(e.neg), e.marks << a.n_acc) for e in out]
               for out in b.edges]
    index = {(a.initial, b.initial): 0}
    pairs = [(a.initial, b.initial)]
    edges: list[tuple[Edge, ...]] = []
    for p, q in pairs:
        out = []
        for e in a.edges[p]:
            for f in b_edges[q]:
                pos, neg = e.pos | f.pos, e.neg | f.neg
                if pos & neg:
                    continue
                key = (e.dst, f.dst)
                k = index.get(key)
                if k is None:
                    k = index[key] = len(pairs)
                    pairs.append(key)
                out.append(Edge(k, pos, neg, e.marks | f.marks))
        edges.append(tuple(out))
    name = f"({a.name}) & ({b.name})" if a.name or b.name else ""
    return normalize(Buchi(atoms, tuple(edges), a.n_acc + b.n_acc,
                           a.state_acc and b.state_acc, name, 0))
