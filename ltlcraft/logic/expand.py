"""LTL (negation normal form) → TGBA by on-the-fly expansion, after Couvreur (FM'99) and Spot.

A state is a formula (the conjunction of obligations still to meet). Expanding it yields terms
`(cube, next obligations, promises)`: the cube must hold now, the obligations from the next
letter on, and each promise names an eventuality postponed by this step. An eventuality `g`
(from `f U g`, `F g`, `f M g` with g' = f & g) gets one acceptance set, marking the transitions
that do not postpone it; a run is accepting when none is postponed forever. `G F g` waits
for g's X-horizon before trying g again, so one occurrence of g is checked at a time.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ltlcraft.errors import InternalError
from ltlcraft.logic.buchi import Buchi, Edge, normalize, scc_map
from ltlcraft.logic.formula import FALSE, TRUE, And, Formula, Op, Or, X
from ltlcraft.logic.implies import implies
from ltlcraft.logic.letters import bit_indices
from ltlcraft.logic.wdba import is_safety

# A term: (pos, neg, next obligations, promised eventualities). Obligations and promises are
# bitmasks over the expander's formula index: formula i is bit 2i as an obligation and bit
# 2i + 1 as a promise, so that both sets of a term fit in one integer without overlapping.
Term = tuple[int, int, int, int]
PRUNE_CHEAP = 16  # pruning at most this many terms costs less than proving it useless
GROUP_ABOVE = 32  # `_prune` groups the kept terms of longer lists by one part
JOIN_INDEXED = 24  # products with at least this many right-hand terms find consistent pairs by index


@dataclass(frozen=True, slots=True)
class Alphabet:
    """The atoms (bit i = atoms[i]) and whether letters hold exactly one atom (`exclusive`)."""

    atoms: tuple[str, ...]
    exclusive: bool

    @property
    def full(self) -> int:
        """The bitmask with every atom."""
        return (1 << len(self.atoms)) - 1

    def cube(self, pos: int, neg: int) -> tuple[int, int] | None:
        """The canonical form of the cube `pos & !neg`, or None when no letter satisfies it.

        Under exclusivity a positive literal fixes the letter, so the negative ones are dropped;
        a purely negative cube needs some atom left un-negated.
        """
        if pos & neg:
            return None
        if not self.exclusive:
            return pos, neg
        if pos:
            return (pos, 0) if pos & (pos - 1) == 0 else None
        if neg == self.full:
            return None
        rest = self.full & ~neg
        return (rest, 0) if rest & (rest - 1) == 0 else (0, neg)


def _weight(t: Term) -> tuple[int, int]:
    """Obligations and promises, then literals: a term's dominators weigh no more."""
    return (t[2] | t[3]).bit_count(), (t[0] | t[1]).bit_count()


def _packed(t: Term, width: int) -> int:
    """The term as one integer (literals, then obligations and promises as bits), where
    domination is inclusion."""
    return t[0] | t[1] << width | (t[2] | t[3]) << 2 * width


def _prune(terms: list[Term], width: int) -> tuple[Term, ...]:
    """Drop duplicate and dominated terms (LTL2BA's transition simplification), keeping order.

    A dominator has strictly fewer obligations and promises, or as many and fewer literals, so
    after a stable sort on those counts (`_weight`) it always comes first. Domination is
    inclusion of both parts, the literals and the obligations with promises: for a few terms,
    of one integer packing both; for more, the kept terms are grouped by the part with fewer
    distinct values among the terms, so that a candidate is compared on the other part only
    within the groups that may dominate it (`(GFp1 | FGp2) & ...`: 2,900 kept terms with 127
    distinct cubes, where comparing with every kept term was quadratic). `width` is the
    number of atoms.
    """
    unique = list(dict.fromkeys(terms))
    if len(unique) < 2:
        return tuple(unique)
    # `_weight` inlined, sorting (weight, position) pairs: the same stable order
    order = sorted([((t[2] | t[3]).bit_count(), (t[0] | t[1]).bit_count(), i)
                    for i, t in enumerate(unique)])
    kept: list[Term] = []
    if len(unique) <= GROUP_ABOVE:  # few terms: each packed into one integer, compared in turn
        shift = 2 * width
        packed: list[int] = []
        for _, _, i in order:
            t = unique[i]
            key = t[0] | t[1] << width | (t[2] | t[3]) << shift
            outside = ~key
            for k in packed:  # a plain loop: this is the translator's innermost one
                if not k & outside:
                    break
            else:
                kept.append(t)
                packed.append(key)
        return tuple(kept)
    literals = [t[0] | t[1] << width for t in unique]
    dues = [t[2] | t[3] for t in unique]
    outer, inner = (dues, literals) if len(set(dues)) < len(set(literals)) else (literals, dues)
    groups: dict[int, list[int]] = {}  # kept terms: outer part -> their inner parts
    for _, _, i in order:
        out_missing, in_missing = ~outer[i], ~inner[i]
        for key, members in groups.items():
            if not key & out_missing:
                for member in members:
                    if not member & in_missing:
                        break
                else:
                    continue
                break
        else:
            kept.append(unique[i])
            groups.setdefault(outer[i], []).append(inner[i])
    return tuple(kept)


class Expander:
    """Memoised expansion of formulas into terms over one alphabet."""

    def __init__(self, alphabet: Alphabet) -> None:
        self.alphabet = alphabet
        self.width = len(alphabet.atoms)
        self.bit = {name: 1 << i for i, name in enumerate(alphabet.atoms)}
        self.memo: dict[Formula, tuple[Term, ...]] = {}
        self.packed_memo: dict[Formula, list[int]] = {}
        self.index: dict[Formula, int] = {}  # formula -> i (bits 2i, 2i + 1 of term masks)
        self.formulas: list[Formula] = []
        self.decoded: dict[int, tuple[Formula, ...]] = {}
        self.subsumed_memo: dict[tuple[Formula, Formula], bool] = {}
        self.state_memo: dict[int, Formula] = {}
        self.meet_memo: dict[tuple[Formula, Formula], bool] = {}
        self.literal_memo: dict[int, tuple[Sequence[Term], list[int], list[int]]] = {}

    def obligation(self, f: Formula) -> int:
        """The mask of obligation f (bit 2i for the formula's index i)."""
        i = self.index.get(f)
        if i is None:
            i = self.index[f] = len(self.formulas)
            self.formulas.append(f)
        return 1 << 2 * i

    def promise(self, g: Formula) -> int:
        """The mask of promise g (bit 2i + 1)."""
        return self.obligation(g) << 1

    def conjuncts(self, f: Formula) -> int:
        """The obligations of `f` as a mask of its conjuncts (`1` has none)."""
        if f is TRUE:
            return 0
        mask = 0
        for c in (f.args if f.op is Op.AND else (f,)):
            mask |= self.obligation(c)
        return mask

    def decode(self, mask: int) -> tuple[Formula, ...]:
        """The formulas whose bits (obligation or promise) are set in `mask`, by index."""
        got = self.decoded.get(mask)
        if got is None:
            out = []
            i, rest = 0, mask
            while rest:
                if rest & 3:
                    out.append(self.formulas[i])
                rest >>= 2
                i += 1
            got = self.decoded[mask] = tuple(out)
        return got

    def product(self, xs: Sequence[Term], ys: Sequence[Term]) -> tuple[Term, ...]:
        """The conjunction of two term lists: every consistent pair joined, dominated terms pruned.

        Lists of terms are pruned already; when the two share no literal, obligation or
        promise, a joined term dominates another only if both its parts do theirs, so no
        joined term is dominated and sorting them as `_prune` would is enough (`Fp1 & ... &
        Fp10`: 2^10 terms, not 4^10 comparisons). Short lists are pruned without looking.
        """
        if not self.alphabet.exclusive:  # the cube is the union of literals, if consistent
            if len(ys) >= JOIN_INDEXED:
                joined = self._indexed_join(xs, ys)
            else:
                joined = [(p1 | p2, n1 | n2, x1 | x2, r1 | r2) for p1, n1, x1, r1 in xs
                          for p2, n2, x2, r2 in ys if not (p1 | p2) & (n1 | n2)]
            if len(joined) > PRUNE_CHEAP and not self._support(xs) & self._support(ys):
                return tuple(sorted(joined, key=_weight))
            return _prune(joined, self.width)
        out = []
        cube = self.alphabet.cube
        for p1, n1, x1, r1 in xs:
            for p2, n2, x2, r2 in ys:
                c = cube(p1 | p2, n1 | n2)
                if c is not None:
                    out.append((c[0], c[1], x1 | x2, r1 | r2))
        return _prune(out, self.width)

    def _indexed_join(self, xs: Sequence[Term], ys: Sequence[Term]) -> list[Term]:
        """The consistent pairs of `product` joined, in the same order, finding each x's
        consistent ys through bitmasks over ys' positions (`_literal_index`) instead of
        testing every pair: a long list of an invariant's cubes meets most terms in a few."""
        positive, negative = self._literal_index(ys)
        every = (1 << len(ys)) - 1
        joined = []
        for p1, n1, x1, r1 in xs:
            clash, rest = 0, p1
            while rest:  # a term has few literals: bit by bit
                low = rest & -rest
                clash |= negative[low.bit_length() - 1]
                rest ^= low
            rest = n1
            while rest:
                low = rest & -rest
                clash |= positive[low.bit_length() - 1]
                rest ^= low
            for j in bit_indices(every & ~clash):
                p2, n2, x2, r2 = ys[j]
                joined.append((p1 | p2, n1 | n2, x1 | x2, r1 | r2))
        return joined

    def _literal_index(self, ys: Sequence[Term]) -> tuple[list[int], list[int]]:
        """For each atom i, the positions of the terms of `ys` with literal i, and with !i, as
        bitmasks (memoised per list: term lists are memoised, so they stay alive)."""
        got = self.literal_memo.get(id(ys))
        if got is not None and got[0] is ys:
            return got[1], got[2]
        positive, negative = [0] * self.width, [0] * self.width
        for j, (p2, n2, _, _) in enumerate(ys):
            for i in bit_indices(p2):
                positive[i] |= 1 << j
            for i in bit_indices(n2):
                negative[i] |= 1 << j
        self.literal_memo[id(ys)] = (ys, positive, negative)
        return positive, negative

    def _support(self, terms: Sequence[Term]) -> int:
        """The union of the `_packed` terms."""
        support = 0
        for t in terms:
            support |= _packed(t, self.width)
        return support

    def terms(self, f: Formula) -> tuple[Term, ...]:
        """The terms of `f`: a disjunction equivalent to it, one disjunct per transition."""
        got = self.memo.get(f)
        if got is None:
            got = self.memo[f] = self._expand(f)
        return got

    def covers(self, c: Formula, d: Formula) -> bool:
        """Every term of d is dominated by a term of c, so `c & d` expands exactly like d
        (compared `_packed`, where domination is inclusion)."""
        tc = self._packed_terms(c)
        for y in self._packed_terms(d):
            outside = ~y
            for x in tc:
                if not x & outside:
                    break
            else:
                return False
        return True

    def _packed_terms(self, f: Formula) -> list[int]:
        """`_packed` of each term of f (memoised like the terms)."""
        got = self.packed_memo.get(f)
        if got is None:
            got = self.packed_memo[f] = [_packed(t, self.width) for t in self.terms(f)]
        return got

    def state(self, nxt: int) -> Formula:
        """The state for the obligations of mask `nxt`, without conjuncts another one covers or
        makes redundant (`redundant`)."""
        got = self.state_memo.get(nxt)
        if got is not None:
            return got
        decoded = self.decode(nxt)
        if len(decoded) == 1:
            got = self.state_memo[nxt] = self._bounded(list(decoded))
            return got
        kept: list[Formula] = []
        memo, subsumed = self.subsumed_memo, self._subsumed
        for c in sorted(decoded, key=lambda g: g.sort_key, reverse=True):
            for d in kept:  # plain loops through the memo: the tableau's hottest test
                drop = memo.get((c, d))
                if drop or (drop is None and subsumed(c, d)):
                    break
            else:
                rest = []
                for d in kept:
                    drop = memo.get((d, c))
                    if not (drop or (drop is None and subsumed(d, c))):
                        rest.append(d)
                rest.append(c)
                kept = rest
        got = self.state_memo[nxt] = self._bounded(kept)
        return got

    def _subsumed(self, c: Formula, d: Formula) -> bool:
        """Whether a state keeping d may drop its conjunct c (`covers` or `_redundant`),
        memoised: states share most of their conjuncts."""
        key = (c, d)
        got = self.subsumed_memo.get(key)
        if got is None:
            got = self.subsumed_memo[key] = self.covers(c, d) or _redundant(c, d)
        return got

    def _bounded(self, conjuncts: list[Formula]) -> Formula:
        """The state `And(*conjuncts)`, with eventualities its invariants forbid bounded.

        A Boolean conjunct p of a `G` found under k `X`s (through `&`) holds at every position
        from k on. When an eventuality's target y cannot hold together with the invariants
        from position k on (no term of y is consistent with them: y's terms are a disjunction
        equivalent to y), y can only be met before k: `F y` becomes `y | X y | ... | X^(k-1) y`
        (`x U y` likewise), and `G F y` or k = 0 make the state empty (FALSE). Such states
        would otherwise be explored, with every combination of their other obligations, only
        to be found empty by the SCC filter: `XGc & G(!c | !d) & F(d & Fa)`. Likewise a state
        whose Boolean conjuncts due at some position (through `X` and `&`) contradict the
        invariants holding there is FALSE: parametric 134's tableau had 1,346 such states of its
        2,064 (134 live), each explored for nothing.
        """
        layers: dict[int, list[Formula]] = {}
        now: dict[int, list[Formula]] = {}  # k -> the Boolean conjuncts due at position k
        work = [(c, 0) for c in conjuncts]
        for c, depth in work:
            if c.op is Op.X:
                inner = c.args[0]
                work += [(x, depth + 1) for x in (inner.args if inner.op is Op.AND else (inner,))]
            elif c.op is Op.G:
                x = c.args[0]
                layers.setdefault(depth, []).extend(
                    p for p in (x.args if x.op is Op.AND else (x,)) if p.boolean)
            elif c.boolean:
                now.setdefault(depth, []).append(c)
        if not any(layers.values()):
            return And(*conjuncts)
        invariants = []  # (k, conjunction of the invariants holding from position k on)
        acc: list[Formula] = []
        for k in sorted(layers):
            acc += layers[k]
            if acc:
                invariants.append((k, And(*acc)))
        for k, due in now.items():
            # Boolean obligations due at k that the invariants holding at k forbid: no run
            # (`X(c & (a | b))` beside `G(!c | (!a & !b))`), found without the product of all
            # the state's terms, and before the state is explored.
            holding = [inv for j, inv in invariants if j <= k]
            if holding and self._contradicts(holding[-1], And(*due)):
                return FALSE
        out = []
        for c in conjuncts:
            target = _eventuality(c)
            bound = None if target is None else next(
                (k for k, inv in invariants if self._contradicts(inv, target)), None)
            if bound is None or target is None:
                out.append(c)
            elif bound == 0 or c.op in (Op.G, Op.M):
                return FALSE
            else:
                out.append(_within(c, target, bound))
        return And(*out)

    def _contradicts(self, inv: Formula, target: Formula) -> bool:
        key = (inv, target)
        got = self.meet_memo.get(key)
        if got is None:
            got = self.meet_memo[key] = not self.product(self.terms(inv), self.terms(target))
        return got

    def _literal(self, name: str | None, positive: bool) -> tuple[Term, ...]:
        b = self.bit[name or ""]
        c = self.alphabet.cube(b, 0) if positive else self.alphabet.cube(0, b)
        return () if c is None else ((c[0], c[1], 0, 0),)

    def _recurrence(self, f: Formula, g: Formula) -> tuple[Term, ...]:
        """The terms of `f = G F g`: meet g now and restart only after g's X-horizon d, or wait.

        Why the language is kept: G F g holds at i iff g holds at some j >= i and G F g holds
        at j + e, for any e >= 1 (G F g is suffix-invariant). So f ≡ (g & X^e f) | X f with
        e = max(d, 1): the meeting terms (g's terms, `X^(e-1) f` added to their obligations)
        promise nothing of g, the waiting term (obligation f) postpones g. A run that waits
        forever is rejected; an accepting run meets g, with all of g's obligations checked, at
        infinitely many positions; conversely a word with infinitely many g-positions has a
        run waiting for the next g-position after each restart, marked at each of them.
        Restarting only after the horizon tracks one occurrence of g at a time instead of
        every overlapping one: `GF(a <-> X^n a)` gets 2n + 1 states (as in Spot), not 3^n.
        """
        again: Formula = f
        for _ in range(_horizon(g) - 1):
            again = X(again)
        wait = (0, 0, self.obligation(f), self.promise(g))
        meet = self.product(self.terms(g), ((0, 0, self.obligation(again), 0),))
        return _prune([*meet, wait], self.width)

    def _expand(self, f: Formula) -> tuple[Term, ...]:  # noqa: PLR0911 - one case per operator
        op, args = f.op, f.args
        if op is Op.TRUE:
            c = self.alphabet.cube(0, 0)
            return () if c is None else ((c[0], c[1], 0, 0),)
        if op is Op.FALSE:
            return ()
        if op is Op.AP:
            return self._literal(f.name, True)
        if op is Op.NOT and args[0].op is Op.AP:
            return self._literal(args[0].name, False)
        if op is Op.AND:  # through the memoised prefix conjunction: states share prefixes
            return self.product(self.terms(And(*args[:-1])), self.terms(args[-1]))
        if op is Op.OR:
            return _prune([t for a in args for t in self.terms(a)], self.width)
        if op is Op.X:
            return ((0, 0, self.conjuncts(args[0]), 0),)
        stay = (0, 0, self.obligation(f), 0)
        if op is Op.F:
            return _prune([*self.terms(args[0]), (0, 0, self.obligation(f), self.promise(args[0]))],
                          self.width)
        if op is Op.G and args[0].op is Op.F:
            return self._recurrence(f, args[0].args[0])
        if op is Op.G:
            return self.product(self.terms(args[0]), (stay,))
        a, b = args
        if op is Op.U:
            wait = (0, 0, self.obligation(f), self.promise(b))
            return _prune([*self.terms(b), *self.product(self.terms(a), (wait,))], self.width)
        if op is Op.W:
            return _prune([*self.terms(b), *self.product(self.terms(a), (stay,))], self.width)
        if op is Op.R:
            both = self.product(self.terms(a), self.terms(b))
            return _prune([*both, *self.product(self.terms(b), (stay,))], self.width)
        if op is Op.M:
            wait = (0, 0, self.obligation(f), self.promise(And(a, b)))
            both = self.product(self.terms(a), self.terms(b))
            return _prune([*both, *self.product(self.terms(b), (wait,))], self.width)
        msg = f"expand: formula not in negation normal form: {f}"
        raise InternalError(msg)


def _redundant(c: Formula, d: Formula) -> bool:
    """Whether conjunct c may go from a state that keeps d, because d ⇒ c in a way the tableau
    still checks: c is a safety formula, whose truth the runs of d carry co-inductively.

    Equivalence alone is not enough: a run is judged by the eventualities its states carry,
    and `G((!a & XGa) | (a & XF!a))` implies `F!a` but, as a state, regenerates `F!a` at every
    step without ever promising it: dropping `F!a` would accept `a a a ...`. (Likewise beside
    `G(x W (b M XF y))`, whose regenerated M always promises the F y that drops it.)
    """
    return is_safety(c) and implies(d, c)


def _eventuality(f: Formula) -> Formula | None:
    """What `f` promises to meet some day (`F y`, `x U y`, `G F y`: y; `x M y`: x & y), if any."""
    if f.op is Op.F or f.op is Op.U:
        return f.args[-1]
    if f.op is Op.M:
        return And(*f.args)
    if f.op is Op.G and f.args[0].op is Op.F:
        return f.args[0].args[0]
    return None


def _within(f: Formula, target: Formula, k: int) -> Formula:
    """`F y` or `x U y` (f) with its target y met within the next k positions (k >= 1)."""
    keep = f.args[0] if f.op is Op.U else TRUE
    got = target
    for _ in range(k - 1):
        got = Or(target, And(keep, X(got)))
    return got


def _horizon(f: Formula) -> int:
    """The deepest nesting of `X` in `f` through Boolean operators only (not under F, G, U...)."""
    if f.op is Op.X:
        return 1 + _horizon(f.args[0])
    if f.op in (Op.AND, Op.OR):
        return max(_horizon(a) for a in f.args)
    return 0


def _merge_cubes(cubes: set[tuple[int, int]]) -> list[tuple[int, int]]:
    """A smaller equivalent set of cubes: drop subsumed ones, join `c & x` with `c & !x`."""
    if len(cubes) == 1:  # most (target, marks) groups
        return list(cubes)
    work = set(cubes)
    changed = True
    while changed:
        changed = False
        items = sorted(work)
        for i, (p1, n1) in enumerate(items):
            for p2, n2 in items[i + 1:]:
                if p1 & ~p2 == 0 and n1 & ~n2 == 0:
                    work.discard((p2, n2))
                    changed = True
                elif p2 & ~p1 == 0 and n2 & ~n1 == 0:
                    work.discard((p1, n1))
                    changed = True
                else:
                    diff = (p1 ^ p2) | (n1 ^ n2)
                    if diff & (diff - 1) == 0 and (p1 | n1) == (p2 | n2):
                        work.discard((p1, n1))
                        work.discard((p2, n2))
                        work.add((p1 & ~diff, n1 & ~diff))
                        changed = True
                if changed:
                    break
            if changed:
                break
    return sorted(work)


def expand(f: Formula, alphabet: Alphabet, expander: Expander | None = None) -> Buchi:
    """The TGBA of the NNF formula `f` (states reachable from `f`, normalized).

    Acceptance sets are the eventualities met while exploring, ordered by `sort_key`. An
    `expander` over the same alphabet is reused with what it has memoised (a translation's
    bounded attempts and its conjuncts' tableaux share their subformulas' terms and states).
    """
    aut = expand_bounded(f, alphabet, None, expander)
    if aut is None:
        raise InternalError("expand: unbounded exploration gave up")
    return aut


def _explore(f: Formula, alphabet: Alphabet, max_states: int | None, expander: Expander | None,
             ) -> tuple[Expander, list[list[tuple[int, int, int, int]]]] | None:
    """The tableau's states reachable from f, each with its transitions (target, pos, neg,
    promises); None as soon as there would be more than `max_states` states."""
    ex = Expander(alphabet) if expander is None else expander
    index = {f: 0}
    states = [f]
    raw: list[list[tuple[int, int, int, int]]] = []
    known = ex.state_memo
    for s in states:
        out = []
        for pos, neg, nxt, prom in ex.terms(s):
            dst = known.get(nxt)  # `ex.state(nxt)`, its memo looked up here: most are known
            if dst is None:
                dst = ex.state(nxt)
            if dst is FALSE:
                continue
            k = index.get(dst)
            if k is None:
                if max_states is not None and len(states) >= max_states:
                    return None
                k = index[dst] = len(states)
                states.append(dst)
            out.append((k, pos, neg, prom))
        raw.append(out)
    return ex, raw


def expand_bounded(f: Formula, alphabet: Alphabet, max_states: int | None,
                   expander: Expander | None = None) -> Buchi | None:
    """`expand(f, alphabet, expander)`, or None as soon as it would have more than `max_states`
    states."""
    explored = _explore(f, alphabet, max_states, expander)
    if explored is None:
        return None
    ex, raw = explored
    promised = 0
    for out in raw:
        for *_, prom in out:
            promised |= prom
    events = sorted(ex.decode(promised), key=lambda g: g.sort_key)
    bit = {ex.promise(g): 1 << i for i, g in enumerate(events)}
    full = (1 << len(events)) - 1
    marks_of: dict[int, int] = {}
    edges = []
    for out in raw:
        groups: dict[tuple[int, int], set[tuple[int, int]]] = {}
        for target, pos, neg, prom in out:
            marks = marks_of.get(prom)
            if marks is None:
                postponed, rest = 0, prom
                while rest:
                    low = rest & -rest
                    postponed |= bit[low]
                    rest ^= low
                marks = marks_of[prom] = full & ~postponed
            groups.setdefault((target, marks), set()).add((pos, neg))
        edges.append(tuple(Edge(target, p, n, marks) for (target, marks), cubes in groups.items()
                           for p, n in _merge_cubes(cubes)))
    return normalize(Buchi(alphabet.atoms, tuple(edges), len(events), False, str(f), 0))


def bounded_empty(f: Formula, alphabet: Alphabet, max_states: int,
                  expander: Expander | None = None) -> bool | None:
    """Whether the tableau of the NNF formula f accepts no word; None when it has more than
    `max_states` states (explored with `expander` when given, as `expand_bounded`).

    Decided on the explored transitions, without building the automaton: every state is
    reachable, so the language is empty unless some SCC has internal transitions that
    together postpone no eventuality forever (the AND of their promises is 0).
    """
    explored = _explore(f, alphabet, max_states, expander)
    if explored is None:
        return None
    raw = explored[1]
    _, comp_of = scc_map([[t[0] for t in out] for out in raw])
    postponed: dict[int, int] = {}  # SCC -> promises of all its internal transitions
    for s, out in enumerate(raw):
        c = comp_of[s]
        for target, _, _, prom in out:
            if comp_of[target] == c:
                postponed[c] = postponed.get(c, prom) & prom
    return all(postponed.values())
