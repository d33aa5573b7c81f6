"""Language-based simplification of conjunctions and disjunctions (Spot's automata-based
implication checks, `tls-impl`): an operand the others make redundant is dropped.

f ⇒ g is decided by the emptiness of the tableau of f & !g, for small operands only (bounded
tableau): this finds what syntactic rules miss, such as the tautology
`(X a U b) | X(!a R (!a | !b))`. Translator-oriented, like `suspend`: not part of `simplify`,
whose rules stay purely syntactic and cheap.
"""
from __future__ import annotations

import functools
import operator

from ltlcraft.logic.expand import Alphabet, Expander, bounded_empty
from ltlcraft.logic.formula import FALSE, TEMPORAL_BINARY, TRUE, And, Formula, Not, Op, Or, with_operands
from ltlcraft.logic.implies import implies
from ltlcraft.logic.rewrite import nnf, simplify

MAX_OPERANDS = 4      # junctions with more operands are left as they are
MAX_OPERAND_SIZE = 16  # and operands larger than this
MAX_STATES = 64       # tableaux of f & !g beyond this leave f ⇒ g unknown
MAX_MEMO = 20000      # formulas a shared expander keeps terms for
MAX_PAIR_ATOMS = 5    # pairs over more atoms are not tried on two-letter words


_CONSTANT = {Op.X: 0, Op.F: 0, Op.G: 0, Op.U: 1, Op.R: 1}  # operand kept on a constant word


@functools.lru_cache(maxsize=1 << 14)
def on_constant_words(f: Formula) -> Formula:
    """The Boolean formula true at the letters ℓ whose constant word ℓ^ω satisfies f (NNF):
    there every position looks alike, so X a = F a = G a = a, a U b = a R b = b,
    a W b = a | b and a M b = a & b."""
    if f.boolean:
        return f
    if f.op in _CONSTANT:
        return on_constant_words(f.args[_CONSTANT[f.op]])
    parts = tuple(on_constant_words(x) for x in f.args)
    if f.op in (Op.OR, Op.W):
        return Or(*parts)
    return And(*parts)  # AND, M


@functools.cache
def _pair_variables(k: int) -> tuple[int, ...]:
    """Truth tables of the 2k variables over letter pairs (a, ℓ), pair index a + ℓ * 2^k:
    variable j is atom j in a, variable k + j atom j in ℓ."""
    return tuple(sum(1 << pair for pair in range(1 << 2 * k) if pair >> j & 1) for j in range(2 * k))


@functools.lru_cache(maxsize=1 << 14)
def on_two_letters(f: Formula, atoms: tuple[str, ...]) -> tuple[int, int] | None:
    """The letter pairs (a, ℓ) over `atoms` (as `_pair_variables`) whose word a·ℓ^ω satisfies
    the NNF formula f, and those whose ℓ^ω does (a truth table each); None for a non-NNF
    operator. From position 1 on the word is constant, so X g, F g, G g there are g on ℓ^ω,
    and a U b at 0 is b, or a with b on ℓ^ω (R, W, M alike)."""
    k = len(atoms)
    op = f.op
    if op is Op.TRUE:
        full = (1 << (1 << 2 * k)) - 1
        return full, full
    if op is Op.FALSE:
        return 0, 0
    if op is Op.AP or op is Op.NOT and f.args[0].op is Op.AP:
        j = atoms.index((f.name if op is Op.AP else f.args[0].name) or "")
        tables = _pair_variables(k)
        now, later = tables[j], tables[k + j]
        if op is Op.NOT:
            full = (1 << (1 << 2 * k)) - 1
            return full & ~now, full & ~later
        return now, later
    got = [on_two_letters(x, atoms) for x in f.args]
    parts = [p for p in got if p is not None]
    if len(parts) < len(got):
        return None
    if op is Op.AND or op is Op.OR:
        join = operator.and_ if op is Op.AND else operator.or_
        return (functools.reduce(join, (p[0] for p in parts)),
                functools.reduce(join, (p[1] for p in parts)))
    if op in (Op.X, Op.F, Op.G):
        now, later = parts[0]
        return {Op.X: later, Op.F: now | later, Op.G: now & later}[op], later
    if op in TEMPORAL_BINARY:
        (now_a, later_a), (now_b, later_b) = parts
        if op is Op.U:
            return now_b | now_a & later_b, later_b
        if op is Op.R:
            return now_b & (now_a | later_b), later_b
        if op is Op.W:
            return now_b | now_a & (later_a | later_b), later_a | later_b
        return now_b & (now_a | later_a & later_b), later_a & later_b  # M
    return None


def _refuted_on_two_letters(f: Formula, g: Formula) -> bool:
    """Whether some word a·ℓ^ω satisfies f but not g (NNF, over at most MAX_PAIR_ATOMS atoms):
    then f ⇏ g, with no tableau (`p & X!p` ⇏ `G p`)."""
    atoms = tuple(sorted(f.atoms() | g.atoms()))
    if len(atoms) > MAX_PAIR_ATOMS:
        return False
    tf, tg = on_two_letters(f, atoms), on_two_letters(g, atoms)
    return tf is not None and tg is not None and bool(tf[0] & ~tg[0])


@functools.lru_cache(maxsize=1 << 14)
def entails(f: Formula, g: Formula) -> bool:
    """f ⇒ g proved syntactically or by an empty tableau of f & !g (both in NNF).

    Pairs over disjoint atoms are not tried (only constants imply across them), nor pairs a
    constant word ℓ^ω or a word a·ℓ^ω refutes: those are most of the pairs, at no tableau's
    cost (in the benchmark's median formulas, 199 of the 201 tableaux built were not empty
    before the two-letter words were tried).
    """
    if implies(f, g):
        return True
    if f.boolean and g.boolean or not f.atoms() & g.atoms():
        return False  # `implies` decides Boolean pairs over few atoms exactly
    if not implies(on_constant_words(f), on_constant_words(g)):
        return False  # `implies` is exact on Boolean formulas over few atoms
    if _refuted_on_two_letters(f, g):
        return False
    h = simplify(And(f, nnf(Not(g))))
    if h is FALSE:
        return True
    atoms = tuple(sorted(h.atoms()))
    ex = expander(atoms)
    if len(ex.memo) > MAX_MEMO:  # a long run without `clear_caches`: start afresh
        expander.cache_clear()
        ex = expander(atoms)
    return bool(bounded_empty(h, ex.alphabet, MAX_STATES, ex))


@functools.lru_cache(maxsize=16)
def expander(atoms: tuple[str, ...]) -> Expander:
    """The tableau expander that the implication checks over `atoms` share: the pairs tried
    in a formula's junctions combine the same operands, whose terms it keeps (a fresh one per
    check recomputed them). What it memoised never changes its results."""
    return Expander(Alphabet(atoms, exclusive=False))


def _reduced(args: tuple[Formula, ...], conj: bool) -> Formula:
    """The junction of `args` without operands another one makes redundant."""
    kept: list[Formula] = []
    for x in args:
        if conj:
            if any(entails(y, x) for y in kept):
                continue
            if any(entails(y, nnf(Not(x))) for y in kept):
                return FALSE
            kept = [y for y in kept if not entails(x, y)]
        else:
            if any(entails(x, y) for y in kept):
                continue
            if any(entails(nnf(Not(y)), x) for y in kept):
                return TRUE
            kept = [y for y in kept if not entails(y, x)]
        kept.append(x)
    return (And if conj else Or)(*kept)


@functools.lru_cache(maxsize=1 << 14)
def reduce_junctions(f: Formula) -> Formula:
    """An equivalent NNF formula where every small enough `&` and `|` (bottom-up) has no
    operand implied by (for `&`) or implying (for `|`) another one."""
    if not f.args or f.depth > 60:
        return f
    node = with_operands(f, tuple(reduce_junctions(x) for x in f.args))
    if (node.op in (Op.AND, Op.OR) and len(node.args) <= MAX_OPERANDS
            and all(x.size <= MAX_OPERAND_SIZE for x in node.args)):
        return simplify(_reduced(node.args, node.op is Op.AND))
    return node
