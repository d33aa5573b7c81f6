"""The product search is exact: its optimum equals a brute force over product lassos, on
hand-built automata (TGBA and BA), with and without the bound-and-prune path."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from ltlcraft.logic.buchi import Buchi, Edge
from ltlcraft.logic.parse import parse
from ltlcraft.logic.translate import translate
from ltlcraft.mission import product
from ltlcraft.mission.product import optimal_lasso, quotient

A, B, C = 1, 2, 4  # letters over atoms (a, b, c); 0 is the empty letter
ATOMS = ("a", "b", "c")

# GF a & GF b: one state, one acceptance set per atom (a TGBA).
GF_AB_TGBA = Buchi(ATOMS, ((Edge(0, A, 0, 1), Edge(0, B, 0, 2), Edge(0, 0, A | B, 0)),), 2)
# The same language as ltl2ba would write it: wait for a, then for b, accept (state-based BA).
GF_AB_BA = Buchi(ATOMS, (
    (Edge(1, A, 0, 0), Edge(0, 0, A, 0)),
    (Edge(2, B, 0, 0), Edge(1, 0, B, 0)),
    (Edge(1, A, 0, 1), Edge(0, 0, A, 1)),
), 1, state_acc=True)
# G !c & GF a.
SAFE = Buchi(ATOMS, ((Edge(0, A, C, 1), Edge(0, 0, A | C, 0)),), 1)
# a U (G b): a finite prefix of a, then b forever (no acceptance sets: every run accepts).
A_UNTIL_GB = Buchi(ATOMS, ((Edge(0, A, 0, 0), Edge(1, B, 0, 0)), (Edge(1, B, 0, 0),)), 0)
# F(b & X c) & GF a, as a TGBA with the acceptance mark on a later state only.
SEQ = Buchi(ATOMS, (
    (Edge(0, 0, 0, 0), Edge(1, B, 0, 0)),
    (Edge(2, C, 0, 0), Edge(0, 0, C, 0), Edge(1, B, 0, 0)),
    (Edge(2, A, 0, 1), Edge(2, 0, A, 0)),
), 1)
AUTOMATA = {"gf_ab_tgba": GF_AB_TGBA, "gf_ab_ba": GF_AB_BA, "safe": SAFE, "until": A_UNTIL_GB, "seq": SEQ}


def steps(aut: Buchi, states: set[tuple[int, int]], letter: int) -> set[tuple[int, int]]:
    return {(e.dst, m | e.marks) for q, m in states for e in aut.edges[q] if e.matches(letter)}


def brute(aut: Buchi, start: np.ndarray, xy: np.ndarray, letters: list[int], beta: float,
          max_prefix: int = 3, max_cycle: int = 4) -> float:
    """Min over product lassos (prefix p1..pk ending at the cycle's entry x = pk = cm) of
    |start p1| + Σ|p p'| + β·Σ|c c'|, by enumeration of slot sequences."""
    n = len(xy)
    d = lambda i, j: math.dist(xy[i], xy[j])  # noqa: E731
    best = math.inf
    full = aut.all_marks
    for k in range(1, max_prefix + 1):
        for pre in itertools.product(range(n), repeat=k):
            states = {(aut.initial, 0)}
            for s in pre:
                states = steps(aut, states, letters[s])
            if not states:
                continue
            pcost = math.dist(start, xy[pre[0]]) + sum(d(a, b) for a, b in zip(pre, pre[1:]))
            for m in range(0, max_cycle):
                for mid in itertools.product(range(n), repeat=m):
                    cyc = (*mid, pre[-1])
                    ccost = sum(d(a, b) for a, b in zip((pre[-1], *cyc), cyc))
                    if pcost + beta * ccost >= best:
                        continue
                    for q in {q for q, _ in states}:
                        run = {(q, 0)}
                        for s in cyc:
                            run = steps(aut, run, letters[s])
                        if (q, full) in run:
                            best = pcost + beta * ccost
                            break
    return best


def instance(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, list[int], float]:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 5, size=(n, 2))
    start = rng.uniform(0, 5, size=2)
    letters = [int(x) for x in rng.choice([A, B, C, 0], size=n)]
    beta = float(rng.choice([0.5, 1.0, 10.0]))
    return start, xy, letters, beta


@pytest.mark.parametrize("name", sorted(AUTOMATA))
@pytest.mark.parametrize("seed", range(4))
def test_optimum_equals_brute_force(name: str, seed: int) -> None:
    aut = AUTOMATA[name]
    start, xy, letters, beta = instance(seed, 4)
    expected = brute(aut, start, xy, letters, beta)
    found = optimal_lasso(aut, tuple(start), xy, np.array(letters), beta)
    if math.isinf(expected):
        assert found is None
        return
    assert found is not None
    assert found.cost == pytest.approx(expected, rel=1e-12)
    # The lasso is what it claims: the prefix ends at the cycle's entry and the cost adds up.
    assert found.prefix[-1] == found.cycle[-1]
    route = [tuple(start), *(tuple(xy[i]) for i in found.prefix)]
    cyc = [xy[found.prefix[-1]], *(xy[i] for i in found.cycle)]
    cost = sum(math.dist(a, b) for a, b in zip(route, route[1:])) + beta * sum(
        math.dist(a, b) for a, b in zip(cyc, cyc[1:]))
    assert cost == pytest.approx(found.cost, rel=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_pruned_path_agrees_with_brute_force(monkeypatch: pytest.MonkeyPatch, seed: int) -> None:
    """With a tiny first solve, the bound/prune path runs and must not lose the optimum."""
    monkeypatch.setattr(product, "_NEAREST_FIRST", 2)
    start, xy, letters, beta = instance(100 + seed, 5)
    letters[:3] = [A, B, 0]  # make it feasible for GF a & GF b
    found = optimal_lasso(GF_AB_TGBA, tuple(start), xy, np.array(letters), beta)
    assert found is not None
    assert found.cost == pytest.approx(brute(GF_AB_TGBA, start, xy, letters, beta, 2, 4), rel=1e-12)


def test_free_entry_beats_entering_at_an_accepting_state() -> None:
    """The prefix joins the cycle wherever is cheapest, not at the BA's accepting state."""
    xy = np.array([[1.0, 0.0], [5.0, 0.0]])
    letters = np.array([A, B])
    found = optimal_lasso(GF_AB_BA, (0.0, 0.0), xy, letters, 10.0)
    assert found is not None
    assert found.cost == pytest.approx(1.0 + 10 * 8.0)
    assert found.prefix == (0,)


def test_the_one_state_tgba_is_never_worse_than_the_ba() -> None:
    """Same language; the TGBA's product sees every lasso, the BA's may need an extra round."""
    worse = 0
    for seed in range(8):
        start, xy, letters, beta = instance(200 + seed, 6)
        t = optimal_lasso(GF_AB_TGBA, tuple(start), xy, np.array(letters), beta)
        b = optimal_lasso(GF_AB_BA, tuple(start), xy, np.array(letters), beta)
        assert (t is None) == (b is None)
        if t is not None and b is not None:
            assert b.cost >= t.cost * (1 - 1e-12)
            worse += b.cost > t.cost * (1 + 1e-9)
    assert worse < 8


def test_no_lasso_when_a_mark_is_unreachable() -> None:
    xy = np.array([[1.0, 0.0], [2.0, 0.0]])
    assert optimal_lasso(GF_AB_TGBA, (0.0, 0.0), xy, np.array([A, C]), 1.0) is None
    assert optimal_lasso(SAFE, (0.0, 0.0), xy, np.array([C, B]), 1.0) is None


def test_quotient_merges_bisimilar_states_and_keeps_the_optimum() -> None:
    aut = translate(parse("GF a & GF b & G !c"), exclusive=True, atoms=["a", "b", "c", "n"])
    small = quotient(aut)
    assert small.n_states <= aut.n_states
    assert quotient(small).n_states == small.n_states
    for seed in range(3):
        start, xy, letters, beta = instance(300 + seed, 6)
        letters = [8 if x == 0 else x for x in letters]  # the empty letter is the fresh atom n
        one = optimal_lasso(aut, tuple(start), xy, np.array(letters), beta)
        two = optimal_lasso(small, tuple(start), xy, np.array(letters), beta)
        assert (one is None) == (two is None)
        if one is not None and two is not None:
            assert one.cost == pytest.approx(two.cost, rel=1e-12)
