"""LTL → Büchi translation: language agrees with the lasso semantics, exclusivity, determinism."""
from __future__ import annotations

import os
import random
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from strategies import exclusive_lasso_words, formulas, random_formula, random_word

from ltlcraft.errors import FormulaSyntaxError
from ltlcraft.logic.buchi import Buchi, accepting_lasso, accepts, intersect, is_empty
from ltlcraft.logic.degen import degeneralize
from ltlcraft.logic.expand import Alphabet, expand
from ltlcraft.logic.firstmatch import first_match
from ltlcraft.logic.formula import FALSE, TRUE, And, F, Formula, G, M, Not, Or, R, U, W, X, ap
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.merge import merge_states
from ltlcraft.logic.parse import parse
from ltlcraft.logic.randltl import random_formulas
from ltlcraft.logic.recurrence import recurrence_dba, restarted
from ltlcraft.logic.rewrite import nnf, simplify
from ltlcraft.logic.sccfilter import scc_filter
from ltlcraft.logic.simreduce import reduce_direct_cosim, reduce_direct_sim
from ltlcraft.logic.suspend import suspend
from ltlcraft.logic.translate import clear_caches, translate
from ltlcraft.logic.wdba import minimal_wdba

ATOMS = ("a", "b", "c")
BENCH = Path(__file__).resolve().parent.parent / "bench" / "data" / "formulas"
PATTERN_SETS = ("dac", "eh", "sb", "hkrss", "p", "sejk")


def _bench(name: str) -> list[str]:
    return [line.replace("X[!]", "X") for line in (BENCH / f"{name}.ltl").read_text().splitlines()
            if line.strip()]


needs_bench = pytest.mark.skipif(not BENCH.is_dir(), reason="shared benchmark formulas absent")


@pytest.mark.parametrize("chunk", range(4))
def test_language_matches_lasso_semantics_on_random_formulas(chunk: int) -> None:
    """2,000 formulas in all, each as BA and TGBA, with and without exclusivity, on 20 words."""
    rng = random.Random(chunk)
    for _ in range(500):
        f = random_formula(rng, ATOMS, size=rng.randint(1, 20))
        for exclusive in (False, True):
            auts = [translate(f, form=form, exclusive=exclusive, atoms=ATOMS) for form in ("tgba", "ba")]
            assert auts[1].state_acc and auts[1].n_acc == 1
            for _ in range(20):
                prefix, loop = random_word(rng, ATOMS, exclusive=exclusive)
                truth = holds(f, prefix, loop)
                for aut in auts:
                    assert accepts(aut, prefix, loop) == truth, (str(f), exclusive, prefix, loop)


@settings(max_examples=150, deadline=None)
@given(formulas(ATOMS, max_size=16), exclusive_lasso_words(ATOMS))
def test_exclusive_automata_read_one_atom_per_edge(f, word) -> None:  # noqa: ANN001
    aut = translate(f, exclusive=True, atoms=ATOMS)
    assert all(e.neg == 0 and e.pos.bit_count() == 1 for out in aut.edges for e in out)
    assert accepts(aut, *word) == holds(f, *word)


def test_complement_products_are_empty_and_witnesses_satisfy_the_formula() -> None:
    rng = random.Random(11)
    for _ in range(400):
        f = random_formula(rng, ATOMS, size=rng.randint(1, 20))
        for form in ("tgba", "ba"):
            aut = translate(f, form=form)
            assert is_empty(intersect(aut, translate(Not(f), form=form)))
            found = accepting_lasso(aut)
            assert (found is None) == is_empty(aut)
            if found is not None:
                assert holds(f, *found)
        excl = accepting_lasso(translate(f, exclusive=True, atoms=ATOMS))
        if excl is not None:
            assert all(len(letter) == 1 for part in excl for letter in part) and holds(f, *excl)


def test_constants_and_free_atoms() -> None:
    for form in ("tgba", "ba"):
        assert is_empty(translate(FALSE, form=form))
        top = translate(TRUE, form=form)
        assert top.atoms == () and top.n_states == 1 and accepts(top, [], [frozenset()])
        free = translate(G(ap("a")), form=form, atoms=["z", "a"])
        assert free.atoms == ("z", "a")
        assert accepts(free, [], [frozenset({"a", "z"}), frozenset({"a"})])
        assert not accepts(free, [frozenset({"z"})], [frozenset({"a"})])
    # Under exclusivity with no atom at all, no letter exists.
    assert is_empty(translate(TRUE, exclusive=True))
    assert not is_empty(translate(TRUE, exclusive=True, atoms=["x"]))
    assert is_empty(translate(parse("F(a & b)"), exclusive=True))


def test_recurrence_of_a_bounded_formula_checks_one_occurrence_at_a_time() -> None:
    """GF(a <-> X^n a) needs 2n + 1 states (one pending occurrence), not 3^n; same language."""
    rng = random.Random(5)
    for n in range(1, 7):
        f = parse(f"GF(a <-> {'X' * n}a)")
        for form in ("tgba", "ba"):
            aut = translate(f, form=form)
            assert aut.n_states <= 2 * n + 1, (n, form, aut.n_states)
            assert is_empty(intersect(aut, translate(Not(f), form=form)))
            for _ in range(60):
                word = random_word(rng, ("a",), max_prefix=2 * n, max_loop=3 * n)
                assert accepts(aut, *word) == holds(f, *word), (n, form, word)


def test_recurrences_of_next_heavy_formulas_match_lasso_semantics() -> None:
    """G F of random formulas with X-chains (where restarts are delayed), alone or combined."""
    rng = random.Random(6)
    for _ in range(300):
        g = random_formula(rng, ATOMS, size=rng.randint(2, 8))
        for _ in range(rng.randint(1, 3)):
            g = rng.choice([And, Or])(g, X(X(random_formula(rng, ATOMS, size=rng.randint(1, 4)))))
        f = G(F(g))
        if rng.random() < 0.5:
            f = rng.choice([And, Or])(f, random_formula(rng, ATOMS, size=rng.randint(1, 8)))
        auts = [translate(f, form=form, atoms=ATOMS) for form in ("tgba", "ba")]
        for _ in range(20):
            word = random_word(rng, ATOMS, max_prefix=5, max_loop=6)
            truth = holds(f, *word)
            assert all(accepts(aut, *word) == truth for aut in auts), (str(f), word)

def _guarantee(rng: random.Random, size: int) -> Formula:
    """A random syntactic guarantee: literals under `& | X F U M` only."""
    if size <= 1:
        atom = ap(rng.choice(ATOMS))
        return atom if rng.random() < 0.6 else Not(atom)
    if rng.random() < 0.35:
        return rng.choice((X, F))(_guarantee(rng, size - 1))
    left = rng.randint(1, size - 1)
    op = rng.choice((And, Or, U, M))
    return op(_guarantee(rng, left), _guarantee(rng, max(1, size - 1 - left)))


def test_recurrences_of_guarantees_get_deterministic_automata_with_the_language() -> None:
    """G F φ for guarantees φ: the restarted weak DBA of F φ (`recurrence`), and what the
    translator keeps of it, accept exactly the words of G F φ; the former is deterministic."""
    rng = random.Random(17)
    checked = 0
    for _ in range(250):
        phi = _guarantee(rng, rng.randint(2, 9))
        f = G(F(phi))
        dba = minimal_wdba(translate(F(phi), atoms=ATOMS), None, False)
        gf = None if dba is None else recurrence_dba(dba)
        own = [] if gf is None else [gf, restarted(gf, False)]
        checked += bool(own)
        for aut in own:  # deterministic: overlapping cubes of a state lead to one target
            assert all(e1.pos & e2.neg or e1.neg & e2.pos or (e1.dst, e1.marks) == (e2.dst, e2.marks)
                       for out in aut.edges for i, e1 in enumerate(out) for e2 in out[i + 1:]), str(f)
        for exclusive in (False, True):
            auts = own * (not exclusive) + [
                translate(f, form=form, exclusive=exclusive, atoms=ATOMS) for form in ("tgba", "ba")]
            for _ in range(15):
                word = random_word(rng, ATOMS, max_prefix=5, max_loop=6, exclusive=exclusive)
                truth = holds(f, *word)
                assert all(accepts(aut, *word) == truth for aut in auts), (str(f), exclusive, word)
        for aut in own:
            assert is_empty(intersect(aut, translate(Not(f), atoms=ATOMS))), str(f)
    assert checked > 150  # most guarantees have a weak DBA within the bounds


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="form"):
        translate(ap("a"), form="dra")
    with pytest.raises(ValueError, match="missing"):
        translate(parse("a U b"), atoms=["a"])
    with pytest.raises(ValueError, match="duplicate"):
        translate(ap("a"), atoms=["a", "a"])


@needs_bench
@pytest.mark.parametrize("name", PATTERN_SETS)
def test_pattern_sets_translate_and_exclusive_is_never_larger(name: str) -> None:
    rng = random.Random(name)
    for text in _bench(name):
        f = parse(text)
        atoms = sorted(f.atoms())
        for form in ("tgba", "ba"):
            plain = translate(f, form=form)
            excl = translate(f, form=form, exclusive=True)
            assert excl.n_states <= plain.n_states, (text, form)
            for _ in range(3):
                word = random_word(rng, atoms, exclusive=True)
                assert accepts(excl, *word) == accepts(plain, *word) == holds(f, *word), text


def test_translating_again_from_cold_caches_gives_equal_automata() -> None:
    rng = random.Random(9)
    fs = [random_formula(rng, ATOMS, size=14) for _ in range(40)]
    first = [translate(f, form=form) for f in fs for form in ("tgba", "ba")]
    clear_caches()
    again = [translate(f, form=form) for f in fs for form in ("tgba", "ba")]
    assert again == first and not any(a is b for a, b in zip(again, first, strict=True))


_DUMP = """
import random, sys
sys.path.insert(0, "tests")
from strategies import random_formula
from ltlcraft.logic.translate import clear_caches, translate
rng = random.Random(3)
for _ in range(60):
    f = random_formula(rng, ("a", "b", "c"), size=14)
    for form in ("tgba", "ba"):
        print(repr(translate(f, form=form)))
"""


def test_output_does_not_depend_on_hash_seeds() -> None:
    root = Path(__file__).resolve().parent.parent
    outs = {
        subprocess.run([sys.executable, "-c", _DUMP], cwd=root, capture_output=True, text=True,
                       check=True, env={**os.environ, "PYTHONHASHSEED": seed}).stdout
        for seed in ("1", "2")
    }
    assert len(outs) == 1 and next(iter(outs)).count("Buchi(") == 120


def test_entry_points_accept_formula_text() -> None:
    """`translate("GF a")` is `translate(parse("GF a"))`; malformed text is a located syntax error."""
    for text in ("GF a", "a U (b & X c)", "G(a -> F b)"):
        assert translate(text) == translate(parse(text))
        assert translate(text, form="ba", exclusive=True) == translate(parse(text), form="ba", exclusive=True)
    with pytest.raises(FormulaSyntaxError):
        translate("a U")


def test_randltl_shaped_formulas_match_lasso_semantics() -> None:
    """Formulas shaped like Spot's randltl (4 atoms, sizes 5-30), each as BA and TGBA with and
    without exclusivity, on 12 random words each."""
    atoms = ("p0", "p1", "p2", "p3")
    rng = random.Random(17)
    for f in random_formulas(120, seed=17):
        for exclusive in (False, True):
            auts = [translate(f, form=form, exclusive=exclusive, atoms=atoms) for form in ("tgba", "ba")]
            for _ in range(12):
                word = random_word(rng, atoms, exclusive=exclusive)
                truth = holds(f, *word)
                assert all(accepts(aut, *word) == truth for aut in auts), (str(f), exclusive, word)


def test_each_simulation_reduction_keeps_the_language_and_never_grows() -> None:
    """Direct simulation and co-simulation, alone, on unreduced tableaux (TGBA) and their
    degeneralisations (state-based BA), compared on random words."""
    rng = random.Random(23)
    for _ in range(150):
        f = random_formula(rng, ATOMS, size=rng.randint(3, 14))
        tableau = expand(simplify(f), Alphabet(ATOMS, exclusive=False))
        for aut in (tableau, degeneralize(tableau)):
            for reduce in (reduce_direct_sim, reduce_direct_cosim):
                smaller = reduce(aut)
                assert smaller.n_states <= aut.n_states and smaller.state_acc == aut.state_acc
                for _ in range(10):
                    word = random_word(rng, ATOMS)
                    assert accepts(smaller, *word) == holds(f, *word), (str(f), reduce.__name__, word)


def test_merges_checked_against_the_negation_keep_the_language(monkeypatch) -> None:  # noqa: ANN001
    """State merges in the simulation order, each checked by the product with the negation's
    tableau, on reduced tableaux (TGBA) and degeneralised ones (BA), small ones included:
    never more states, state-based stays state-based, the language on random words; some
    merges happen (counted, so that the test keeps exercising them)."""
    import ltlcraft.logic.merge as merging

    monkeypatch.setattr(merging, "MIN_STATES", 2)
    rng = random.Random(37)
    alphabet = Alphabet(ATOMS, exclusive=False)
    merged = 0
    for _ in range(200):
        f = random_formula(rng, ATOMS, size=rng.randint(3, 14))
        tableau = scc_filter(expand(simplify(f), alphabet))
        def negation(f: Formula = f) -> Buchi:
            return scc_filter(expand(simplify(nnf(Not(f))), alphabet))
        for aut in (reduce_direct_sim(tableau), degeneralize(tableau)):
            smaller = merge_states(aut, negation, False, scc_filter)
            assert smaller.n_states <= aut.n_states and smaller.state_acc == aut.state_acc
            merged += smaller.n_states < aut.n_states
            for _ in range(10):
                word = random_word(rng, ATOMS)
                assert accepts(smaller, *word) == holds(f, *word), (str(f), aut.state_acc, word)
    assert merged >= 20


def test_a_merge_that_adds_words_is_refused(monkeypatch) -> None:  # noqa: ANN001
    """`F a`'s two states are in the simulation order (the accepting sink simulates the
    waiting state), but merging them would accept `!a` forever: the negation refutes it."""
    import ltlcraft.logic.merge as merging

    monkeypatch.setattr(merging, "MIN_STATES", 2)
    alphabet = Alphabet(("a",), exclusive=False)
    f = F(ap("a"))
    aut = scc_filter(expand(f, alphabet))
    assert aut.n_states == 2
    kept = merge_states(aut, lambda: scc_filter(expand(nnf(Not(f)), alphabet)), False, scc_filter)
    assert kept.n_states == 2 and not accepts(kept, [], [set()])


def test_conjunctions_built_conjunct_by_conjunct_keep_the_language(monkeypatch) -> None:  # noqa: ANN001
    """With a tiny tableau bound, conjunctions go through the compositional products (counted,
    so that the test keeps exercising them)."""
    import ltlcraft.logic.translate as translator

    products = []
    monkeypatch.setattr(translator, "MAX_TABLEAU", 4)
    monkeypatch.setattr(translator, "intersect", lambda a, b: products.append(f) or intersect(a, b))
    clear_caches()
    rng = random.Random(29)
    for _ in range(300):
        f = And(*(random_formula(rng, ATOMS, size=rng.randint(2, 6)) for _ in range(rng.randint(2, 4))))
        for exclusive in (False, True):
            auts = [translate(f, form=form, exclusive=exclusive, atoms=ATOMS) for form in ("tgba", "ba")]
            for _ in range(8):
                word = random_word(rng, ATOMS, exclusive=exclusive)
                truth = holds(f, *word)
                assert all(accepts(aut, *word) == truth for aut in auts), (str(f), exclusive, word)
    clear_caches()
    assert len(set(products)) >= 40


def test_states_with_eventualities_against_their_invariants_keep_the_language() -> None:
    """`X^k G p & F y` (and `U`, `G F` targets) where y may contradict p: such tableau states
    are dropped as empty (k = 0) or their eventualities bounded to k steps, which must never
    change the language."""
    rng = random.Random(31)
    makers = (F, lambda y: G(F(y)), lambda y: parse(f"({random_formula(rng, ATOMS, 2)}) U ({y})"))
    for _ in range(300):
        inv = random_formula(rng, ATOMS, size=rng.randint(1, 4))
        inv = inv if inv.boolean else ap("a")
        y = And(random_formula(rng, ATOMS, size=rng.randint(1, 3)),
                rng.choice([TRUE, F(ap("b")), X(ap("c"))]))
        always = G(inv)
        for _ in range(rng.choice((0, 0, 1, 2))):  # from position k on: eventualities bounded
            always = X(And(always, random_formula(rng, ATOMS, size=2)) if rng.random() < 0.3 else always)
        f = And(always, rng.choice(makers)(y), random_formula(rng, ATOMS, size=rng.randint(1, 6)))
        for form in ("tgba", "ba"):
            aut = translate(f, form=form, atoms=ATOMS)
            for _ in range(12):
                word = random_word(rng, ATOMS)
                assert accepts(aut, *word) == holds(f, *word), (str(f), form, word)


def _boolean(rng: random.Random) -> Formula:
    got = random_formula(rng, ATOMS, size=rng.randint(1, 4))
    return got if got.boolean else ap(rng.choice(ATOMS))


def _eventual(rng: random.Random) -> Formula:
    """A random purely eventual formula: F x, G F x, or `x U F y`-like shapes."""
    x = random_formula(rng, ATOMS, size=rng.randint(1, 5))
    return rng.choice((F(x), G(F(x)), F(And(_boolean(rng), F(x))), U(x, F(_boolean(rng)))))


def _rewriting_agrees(rng: random.Random, f: Formula, rewritten: Formula) -> None:
    """f and its rewriting agree on 12 random words, and so do f's translations (TGBA, BA)."""
    auts = [translate(f, form=form, atoms=ATOMS) for form in ("tgba", "ba")]
    for _ in range(12):
        word = random_word(rng, ATOMS)
        truth = holds(f, *word)
        assert holds(rewritten, *word) == truth, (str(f), str(rewritten), word)
        assert all(accepts(aut, *word) == truth for aut in auts), (str(f), word)


def test_first_occurrence_rewriting_keeps_truth() -> None:
    """`F(b & e) = !b U (b & e)` and `x U (b & e) = (x & !b) U (b & e)` (Boolean b, eventual e),
    applied everywhere by `first_match`, nested and beside `G !b` (which `simplify` then folds
    into `W`), on random words; and the translations of such formulas."""
    rng = random.Random(37)
    for _ in range(300):
        b, e = _boolean(rng), _eventual(rng)
        target = And(b, e)
        x = random_formula(rng, ATOMS, size=rng.randint(1, 4))
        core = rng.choice((F(target), U(x, target), Or(G(Not(b)), F(target))))
        f = rng.choice((core, G(Or(_boolean(rng), X(core))), And(core, random_formula(rng, ATOMS, 4))))
        _rewriting_agrees(rng, f, first_match(nnf(f)))


def test_partial_marks_dropped_only_where_full_marks_decide() -> None:
    """`scc_filter` on unreduced tableaux with several acceptance sets: where it strips marks
    from partially marked edges, the language must stay the same."""
    rng = random.Random(41)
    stripped = 0
    for _ in range(400):
        f = random_formula(rng, ATOMS, size=rng.randint(4, 14))
        tableau = expand(simplify(f), Alphabet(ATOMS, exclusive=False))
        if tableau.n_acc < 2:
            continue
        filtered = scc_filter(tableau)
        stripped += filtered.n_acc < tableau.n_acc
        for _ in range(12):
            word = random_word(rng, ATOMS)
            assert accepts(filtered, *word) == holds(f, *word), (str(f), word)
    assert stripped >= 20


def test_translator_rewrites_of_suspendable_operands_keep_truth() -> None:
    """`suspend`'s rules (G F / F G splitting, s U b = b | (s & F b), s R b = b & (s | G b),
    G(a | s) = G a | s, F(a & s) = F a & s for suspendable s) on formulas built around G F / F G
    operands, on random words; and their translations."""
    rng = random.Random(43)
    for _ in range(300):
        x, y = (random_formula(rng, ATOMS, size=rng.randint(1, 6)) for _ in range(2))
        s = rng.choice((G(F(x)), F(G(x)), And(G(F(x)), F(G(y)))))
        core = rng.choice((U(s, y), R(s, y), G(Or(y, U(s, X(y)))), F(And(y, R(s, F(y)))),
                           G(Or(x, s, X(y))), F(And(X(x), s, y))))
        _rewriting_agrees(rng, core, suspend(nnf(core)))


def test_states_drop_only_implied_safety_conjuncts() -> None:
    """Tableau states drop a conjunct another one implies only when it is a safety formula: an
    implied eventuality that a G keeps regenerating would never be promised (the two formulas
    below were accepted wrongly when it was dropped). Random G-heavy shapes with safety and
    eventual parts, on random words."""
    assert is_empty(translate("G(a xor GXa)"))
    rng = random.Random(47)
    shapes = (
        lambda x, y, z: G(Or(And(x, X(G(y))), And(Not(x), X(F(z))))),
        lambda x, y, z: G(W(x, M(y, F(X(z))))),
        lambda x, y, z: And(G(Or(x, X(G(y)))), G(Or(y, X(z)))),
        lambda x, y, z: G(Or(x, X(R(y, z)))),
    )
    for _ in range(250):
        x, y, z = (random_formula(rng, ATOMS, size=rng.randint(1, 4)) for _ in range(3))
        f = rng.choice(shapes)(x, y, z)
        auts = [translate(f, form=form, atoms=ATOMS) for form in ("tgba", "ba")]
        for _ in range(12):
            word = random_word(rng, ATOMS)
            truth = holds(f, *word)
            assert all(accepts(aut, *word) == truth for aut in auts), (str(f), word)
    f = parse("G((c xor Gb) W (b M FX(c <-> Fa)))")
    aut = translate(f, atoms=ATOMS)
    for _ in range(300):
        word = random_word(rng, ATOMS)
        assert accepts(aut, *word) == holds(f, *word), word
