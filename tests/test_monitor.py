"""The online monitor against the offline oracles: its violation point is the bad prefix of the
word, and its laps recur on a lasso word that satisfies the goal."""
from __future__ import annotations

import random

import pytest
from hypothesis import given
from hypothesis import strategies as st
from oracles import bad_prefix
from strategies import formulas, random_formula

from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.translate import translate
from ltlcraft.monitor import Monitor
from ltlcraft.vocab import Verdict

ATOMS = ("a", "b", "c")


def _expected(k: int | None, n: int) -> list[str]:
    """Per step 1..n, the status a bad prefix of length k implies."""
    return [Verdict.VIOLATED if k is not None and i >= k else Verdict.INCONCLUSIVE for i in range(1, n + 1)]


def test_monitor_equals_bad_prefix_on_thousands_of_random_formulas_and_words() -> None:
    rng = random.Random(15)
    checked = 0
    for _ in range(600):
        f = random_formula(rng, ATOMS, rng.randint(2, 12))
        aut = translate(f, exclusive=True, atoms=ATOMS)
        for _ in range(8):
            # "d" is outside the alphabet: no run reads it, for the monitor as for bad_prefix
            word = [rng.choice("abcabcabcd") for _ in range(rng.randint(0, 12))]
            m = Monitor(f, services=ATOMS)
            statuses = [m.step(s).status for s in word]
            k = bad_prefix(aut, word)
            assert m.violated_at == k, (str(f), word)
            assert statuses == _expected(k, len(word)), (str(f), word)
            checked += 1
    assert checked == 4800


# Formulas are drawn as text: a Formula's repr is too large for Hypothesis to print.
@given(formulas(max_size=14).map(str), st.lists(st.sampled_from("abcd"), max_size=10))
def test_open_alphabet_reads_an_unnamed_service_as_any_other(f: str, word) -> None:
    """With no alphabet given, a service the goal does not name behaves as a fresh service would
    (the automata differ, so only the statuses are compared)."""
    open_, closed = Monitor(f), Monitor(f, services=("a", "b", "c", "d"))
    assert [open_.step(s).status for s in word] == [closed.step(s).status for s in word]
    assert open_.violated_at == closed.violated_at


def _periodic_part(m: Monitor, prefix: list[str], loop: list[str]) -> list[bool]:
    """Read prefix·loop^ω until the monitor's state at a loop boundary repeats; for each loop copy
    of the part that repeats from then on, whether a lap completed in it."""
    m.run(prefix)
    seen: dict[int, int] = {}
    laps: list[bool] = []
    while m.state not in seen:
        seen[m.state] = len(laps)
        verdicts = [m.step(s) for s in loop]  # the whole loop (`any` would stop at a lap)
        laps.append(any(v.lap for v in verdicts))
    return laps[seen[m.state]:]


@given(formulas(max_size=12).map(str), st.lists(st.sampled_from(ATOMS), max_size=4),
       st.lists(st.sampled_from(ATOMS), min_size=1, max_size=4))
def test_laps_recur_on_lassos_that_satisfy_the_goal(text: str, prefix, loop) -> None:
    """An accepting run visits every set infinitely often, so the monitor keeps reporting laps; the
    converse cannot hold for every goal (no deterministic Büchi automaton recognises FG a), but
    with no acceptance set to visit, surviving forever is acceptance."""
    f = parse(text)
    m = Monitor(f, services=ATOMS)
    accepted = holds(f, [frozenset({s}) for s in prefix], [frozenset({s}) for s in loop])
    laps = _periodic_part(m, prefix, loop)
    assert m.verdict.violated == (m.violated_at is not None)
    if accepted:
        assert not m.verdict.violated
        assert m.table.aut.n_acc == 0 or any(laps)
    elif m.table.aut.n_acc == 0:
        assert m.verdict.violated


def test_fg_reports_laps_without_satisfying_the_goal() -> None:
    """Why laps are progress, not acceptance: each `a` starts a fresh run into the accepting part."""
    m = Monitor("F G a", services=ATOMS)
    verdicts = [m.step(s) for s in ["a", "a", "b"] * 3]
    assert any(v.lap for v in verdicts) and not m.verdict.violated
    assert not holds(parse("F G a"), [], [frozenset({s}) for s in "aab"])


@pytest.mark.parametrize(("goal", "word", "at"), [
    ("G !c", "a b c a", 3),
    ("G(a -> X b)", "a b a c", 4),
    ("F a & G !a", "", 0),
    ("GF a & GF b", "c c c", None),
])
def test_violated_at_is_the_bad_prefix_length_and_violation_is_final(goal: str, word: str, at) -> None:
    m = Monitor(goal, services=ATOMS)
    verdicts = [m.step(s) for s in word.split()]
    assert m.violated_at == at
    if at is not None:
        assert m.verdict.violated and m.step("a").violated and m.violated_at == at
    else:
        assert not any(v.violated for v in verdicts)


def test_progress_counts_acceptance_sets_until_a_lap() -> None:
    m = Monitor("GF a & GF b", services=ATOMS)
    n = m.table.aut.n_acc
    seen = [m.step(s) for s in ["a", "c", "a", "b"]]
    assert [v.lap for v in seen] == [False, False, False, n > 0]
    assert len(seen[0].progress) == len(seen[2].progress) and 0 < len(seen[0].progress) < n
    assert seen[3].progress == frozenset(range(n))


def test_steps_reuse_the_cached_table() -> None:
    a, b = Monitor(parse("GF a & G(b -> X c)"), services=ATOMS), Monitor("GF a & G(b -> X c)", services=ATOMS)
    assert a.table is b.table
    a.run(["a", "b", "c"] * 50)
    size = len(a.table.keys)
    b.run(["a", "b", "c"] * 50)
    assert len(b.table.keys) == size and a.state == b.state
