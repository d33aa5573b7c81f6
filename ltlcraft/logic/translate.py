"""LTL → Büchi automata: simplify, expand to a TGBA, prune, reduce by simulation, degeneralise.

The pipeline is `rewrite.simplify` (NNF, with syntactic implication) with `suspend`'s rules for
G F / F G and suspendable operands and `firstmatch`'s eventualities met at their trigger → `expand`
(Couvreur-style tableau, dominated transitions pruned) → `scc_filter` and `simreduce.reduce_direct_sim`
(direct-simulation quotient) until stable → the minimal weak DBA instead when it exists and is
no larger (`wdba`) → for `form="ba"`, `degeneralize` (in every order of few acceptance sets) and
the same reductions again. Both forms then get the state merges that the product with a
tableau of !f proves harmless (`merge`). Small junctions are also reduced by language
containment (`containment`). A `G F guarantee` also gets the deterministic automaton of `recurrence`,
kept when it is smaller. Every step keeps the language; results are memoised per (formula,
form, exclusive, atoms).
"""
from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence

from ltlcraft.logic.buchi import Buchi, Edge, intersect
from ltlcraft.logic.containment import entails, expander, on_two_letters, reduce_junctions
from ltlcraft.logic.degen import degeneralize
from ltlcraft.logic.exclusive import one_atom_edges, restrict
from ltlcraft.logic.expand import Alphabet, Expander, expand, expand_bounded
from ltlcraft.logic.firstmatch import first_match
from ltlcraft.logic.formula import F, Formula, Not, Op
from ltlcraft.logic.letters import merge_edges
from ltlcraft.logic.merge import merge_states
from ltlcraft.logic.parse import as_formula
from ltlcraft.logic.recurrence import recurrence_dba, recurrence_target, restarted
from ltlcraft.logic.rewrite import simplify
from ltlcraft.logic.sccfilter import scc_filter
from ltlcraft.logic.simreduce import MAX_STATES as SIM_MAX_STATES
from ltlcraft.logic.simreduce import reduce_direct_cosim, reduce_direct_sim, too_big_to_reduce
from ltlcraft.logic.suspend import suspend
from ltlcraft.logic.wdba import is_obligation, minimal_wdba

FORMS = ("tgba", "ba")
MAX_TABLEAU = 400  # a conjunction with a larger tableau is translated conjunct by conjunct
MAX_WDBA_INPUT = 200  # larger tableaux are not determinised,
MAX_WDBA_EDGES_PER_STATE = 6  # nor tableaux with more edges per state
MAX_ORDERS_ACC = 3  # TGBAs with at most this many acceptance sets
MAX_ORDERS_STATES = 60  # and states are degeneralised in every order of their sets
MAX_NEGATION = 100  # merges are checked against tableaux of !f with at most this many states


def _reduced(aut: Buchi, exclusive: bool) -> Buchi:
    """Spot's iterated simulations: SCC pruning, then direct simulation and co-simulation in
    turn until neither shrinks the automaton any more (each step after a change of the other).

    A step is not repeated on its own result: the quotient by a simulation is its own quotient
    (up to the marks `scc_filter` then drops), so once a step has shrunk the automaton, the
    other one failing to shrink it ends the loop.
    """
    aut = scc_filter(aut)
    steps = (reduce_direct_sim, reduce_direct_cosim)
    fruitless, i, needed = 0, 0, len(steps)
    while fruitless < needed:
        reduced = steps[i % len(steps)](aut, exclusive)
        i += 1
        if _size(reduced) < _size(aut):
            aut, fruitless, needed = scc_filter(reduced), 0, 1
        else:
            fruitless += 1
    return aut


def _size(aut: Buchi) -> tuple[int, int]:
    return aut.n_states, aut.n_edges


@functools.lru_cache(maxsize=4096)
def _prepared(f: Formula) -> Formula:
    return simplify(first_match(reduce_junctions(simplify(suspend(simplify(f))))))


def _raw_tableau(f: Formula, exclusive: bool, atoms: tuple[str, ...]) -> Buchi:
    """The tableau without its empty states, unreduced: enough for an emptiness check, where
    a product with it costs less than simulation-reducing it first."""
    return scc_filter(expand(_prepared(f), Alphabet(atoms, exclusive)))


@functools.lru_cache(maxsize=4096)
def _negation(f: Formula, exclusive: bool, atoms: tuple[str, ...]) -> Buchi | None:
    """`_raw_tableau` of !f, or None beyond MAX_NEGATION states."""
    raw = expand_bounded(simplify(Not(f)), Alphabet(atoms, exclusive), MAX_NEGATION)
    if raw is None:  # suspension and the other rewrites may still make it small
        raw = expand_bounded(_prepared(Not(f)), Alphabet(atoms, exclusive), MAX_NEGATION)
    return None if raw is None else scc_filter(raw)


@functools.lru_cache(maxsize=4096)
def _tableau(f: Formula, exclusive: bool, atoms: tuple[str, ...]) -> Buchi:
    """The reduced TGBA from the tableau, before any determinisation."""
    alphabet = Alphabet(atoms, exclusive)
    ex = Expander(alphabet)  # shared by every attempt: they expand the same subformulas
    bounded = _bounded_tableau(_prepared(f), ex)
    if bounded is None:
        return _reduced(expand(_prepared(f), alphabet, ex), exclusive)
    return bounded[0]


def _bounded_tableau(g: Formula, ex: Expander) -> tuple[Buchi, int] | None:
    """The reduced TGBA of the prepared `g` from tableaux of at most MAX_TABLEAU states each,
    and the states of the unreduced tableaux's product; or None.

    A conjunction whose tableau is larger is built compositionally when reduction pays: its
    conjuncts' reduced automata intersected one by one, smallest first, each product reduced
    before the next. The tableau's states are products of the conjuncts' unreduced states
    (3^6 for six `F(Gb | GFa)`), most of which simulation would merge again at great cost.
    When a (non-trivial) product does not shrink at all (`Fp1 & ... & Fp9`), or still exceeds
    the bound, it gives up: the tableau then, whose states see across conjuncts. A tableau
    within the bound but beyond what simulation reduces (`too_big_to_reduce`) is only used when
    the conjunction cannot be built compositionally.
    """
    # Beyond the simulations' state bound, a conjunction is better composed: no need to look.
    bound = MAX_TABLEAU if g.op is not Op.AND else min(MAX_TABLEAU, SIM_MAX_STATES)
    exclusive = ex.alphabet.exclusive
    whole = expand_bounded(g, ex.alphabet, bound, ex)
    if whole is not None and (g.op is not Op.AND or not too_big_to_reduce(whole)):
        return _reduced(whole, exclusive), whole.n_states
    composed = _composed(g, ex) if g.op is Op.AND else None
    if composed is None and whole is not None:
        return _reduced(whole, exclusive), whole.n_states
    return composed


def _composed(g: Formula, ex: Expander) -> tuple[Buchi, int] | None:
    """`_bounded_tableau`'s product of the conjunction g's reduced conjuncts, or None."""
    parts = []
    for c in g.args:
        part = _bounded_tableau(c, ex)
        if part is None:
            return None
        parts.append(part)
    autos = sorted((a for a, _ in parts), key=_size)
    aut = autos[0]
    for other in autos[1:]:
        product = intersect(aut, other)
        aut = _reduced(product, ex.alphabet.exclusive)
        if aut.n_states > MAX_TABLEAU or aut.n_states == product.n_states > 2 * other.n_states:
            return None
    return aut, math.prod(n for _, n in parts)


def _degeneralized(tgba: Buchi, exclusive: bool) -> Buchi:
    """The smallest reduced BA from degeneralising `tgba` with its acceptance sets in each
    order (all orders for at most MAX_ORDERS_ACC sets and MAX_ORDERS_STATES states, else the
    given one): the order decides which levels a cycle passes, and so how many copies of a
    state the BA needs."""
    if tgba.n_acc <= 1 and tgba.marks_on_states:
        return degeneralize(tgba)  # a BA already, with the same states
    n = tgba.n_acc
    small = n <= MAX_ORDERS_ACC and tgba.n_states <= MAX_ORDERS_STATES
    orders = itertools.permutations(range(n)) if small else (tuple(range(n)),)
    return min((_degeneralized_in(tgba, order, exclusive) for order in orders), key=_size)


def _degeneralized_in(tgba: Buchi, order: Sequence[int], exclusive: bool) -> Buchi:
    ba = merge_edges(degeneralize(_renumbered_sets(tgba, order)))
    if ba.n_states > tgba.n_states:  # else it is the reduced TGBA, state-based already
        ba = _reduced(ba, exclusive)
    return ba


def _renumbered_sets(aut: Buchi, order: Sequence[int]) -> Buchi:
    """`aut` with acceptance set order[k] renamed k."""
    if list(order) == list(range(aut.n_acc)):
        return aut
    def marks(m: int) -> int:
        return sum(1 << k for k, i in enumerate(order) if m >> i & 1)
    edges = tuple(tuple(Edge(e.dst, e.pos, e.neg, marks(e.marks)) for e in out) for out in aut.edges)
    return Buchi(aut.atoms, edges, aut.n_acc, aut.state_acc, aut.name, aut.initial)


@functools.lru_cache(maxsize=4096)
def _translate(f: Formula, form: str, exclusive: bool, atoms: tuple[str, ...]) -> Buchi:
    """The usual automaton (`_usual`), or the recurrence construction's when it is smaller."""
    best = _usual(f, form, exclusive, atoms)
    recurrent = _recurrence(f, atoms)
    if recurrent is not None:
        if form == "ba":
            recurrent = _degeneralized(recurrent, False)
        if exclusive:
            recurrent = one_atom_edges(_reduced(restrict(recurrent), True))
        if _size(recurrent) < _size(best):
            best = recurrent
    return Buchi(best.atoms, best.edges, best.n_acc, best.state_acc, str(f), 0)


@functools.lru_cache(maxsize=4096)
def _usual(f: Formula, form: str, exclusive: bool, atoms: tuple[str, ...]) -> Buchi:
    """The reduced tableau, or its minimal weak DBA when it exists and is no larger;
    degeneralised for `form="ba"`."""
    negation = functools.partial(_negation, f, exclusive, atoms)
    if form == "ba":
        tgba = _usual(f, "tgba", exclusive, atoms)
        best = _degeneralized(tgba, exclusive)
        # A TGBA with at most one set on states is its own BA: its merges were all tried.
        tried = tgba.n_acc <= 1 and tgba.marks_on_states
    else:
        best, tried = _tableau(f, exclusive, atoms), False
        if (best.n_states <= MAX_WDBA_INPUT
                and best.n_edges <= MAX_WDBA_EDGES_PER_STATE * best.n_states):
            sure = is_obligation(_prepared(f))
            def complement() -> Buchi:
                return negation() or _raw_tableau(Not(f), exclusive, atoms)
            weak = minimal_wdba(best, None if sure else complement, exclusive, at_most=best.n_states)
            if weak is not None:
                best = weak
    if not tried:
        best = merge_states(best, negation, exclusive, functools.partial(_reduced, exclusive=exclusive))
    if exclusive:
        # Pruning letters early usually wins; restricting the general automaton never loses
        # states, so keep whichever is smaller: exclusivity never makes an automaton larger.
        restricted = _reduced(restrict(_usual(f, form, False, atoms)), True)
        best = one_atom_edges(min(best, restricted, key=_size))
    return best


@functools.lru_cache(maxsize=4096)
def _recurrence(f: Formula, atoms: tuple[str, ...]) -> Buchi | None:
    """The reduced deterministic TGBA of f = `G F φ` for a guarantee φ (`recurrence`), or None
    (other formulas, or when F φ has no small weak DBA)."""
    target = recurrence_target(_prepared(f))
    if target is None:
        return None
    guarantee = _tableau(F(target), False, atoms)
    if guarantee.n_states > MAX_WDBA_INPUT:
        return None
    dba = minimal_wdba(guarantee, None, False)  # a syntactic guarantee: right by construction
    gf = None if dba is None else recurrence_dba(dba)
    return None if gf is None else _reduced(restarted(gf, False), False)


def translate(
    f: Formula | str, *, form: str = "tgba", exclusive: bool = False,
    atoms: Sequence[str] | None = None,
) -> Buchi:
    """The automaton of `f`: a TGBA (`form="tgba"`) or a state-based Büchi automaton ("ba").

    `atoms` fixes the automaton's atom list and order (default: the sorted atoms of `f`; extra
    atoms are unconstrained). With `exclusive`, only letters holding exactly one atom of `atoms`
    exist (a robot provides one service per step), and every edge reads one atom. A string `f`
    is parsed first (Spot syntax; `FormulaSyntaxError` when it is malformed).
    """
    f = as_formula(f)
    if form not in FORMS:
        msg = f"unknown automaton form {form!r} (expected one of {', '.join(FORMS)})"
        raise ValueError(msg)
    used = f.atoms()
    names = tuple(sorted(used)) if atoms is None else tuple(atoms)
    missing = used - set(names)
    if missing or len(set(names)) != len(names):
        what = f"atoms {sorted(missing)} of the formula missing" if missing else "duplicate atoms"
        msg = f"translate: bad atom list {list(names)}: {what}"
        raise ValueError(msg)
    return _translate(f, form, exclusive, names)


def clear_caches() -> None:
    """Forget memoised translations (for benchmarks, or to bound a long-running process)."""
    for cached in (_translate, _usual, _recurrence, _tableau, _negation, _prepared, suspend,
                   first_match, is_obligation,
                   reduce_junctions, entails, expander, on_two_letters):
        cached.cache_clear()
