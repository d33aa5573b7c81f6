"""Automaton algorithms: SCCs, normalization, lasso acceptance, emptiness, witnesses, products."""
from __future__ import annotations

import random

import networkx as nx
import pytest
from strategies import random_formula, random_word

from ltlcraft.logic.buchi import (
    Buchi, Edge, accepting_lasso, accepts, intersect, is_empty, nonempty_states, normalize, sccs,
)
from ltlcraft.logic.formula import And, Not
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.translate import translate

A, B = 1, 2  # bits of atoms "a", "b"
# GFa as a one-state TGBA; a U b as a BA; a two-set TGBA for GFa & GFb.
GFA = Buchi(("a",), ((Edge(0, A, 0, 1), Edge(0, 0, A, 0)),), 1)
A_U_B = Buchi(("a", "b"), ((Edge(0, A, B, 0), Edge(1, B, 0, 0)), (Edge(1, 0, 0, 1),)), 1, True)
GFA_GFB = Buchi(("a", "b"), ((Edge(0, A, 0, 1), Edge(0, B, 0, 2), Edge(0, 0, A | B, 0)),), 2)


def _letters(*names: str) -> frozenset[str]:
    return frozenset(names)


@pytest.mark.parametrize(("aut", "prefix", "loop", "expected"), [
    (GFA, [], [_letters("a")], True),
    (GFA, [_letters("a")], [_letters()], False),
    (GFA, [], [_letters(), _letters(), _letters("a")], True),
    (A_U_B, [_letters("a"), _letters("a")], [_letters("b")], True),
    (A_U_B, [_letters("a")], [_letters()], False),
    (A_U_B, [], [_letters("a")], False),
    (GFA_GFB, [], [_letters("a"), _letters("b")], True),
    (GFA_GFB, [], [_letters("a", "b")], True),
    (GFA_GFB, [_letters("b")], [_letters("a")], False),
])
def test_accepts_hand_built(aut: Buchi, prefix: list, loop: list, expected: bool) -> None:
    assert accepts(aut, prefix, loop) is expected


def test_accepts_ignores_unknown_atoms_and_rejects_empty_loop() -> None:
    assert accepts(GFA, [], [_letters("a", "zzz")])
    with pytest.raises(ValueError, match="loop"):
        accepts(GFA, [_letters("a")], [])


def test_sccs_match_networkx_and_come_in_reverse_topological_order() -> None:
    rng = random.Random(4)
    for _ in range(200):
        n = rng.randint(1, 30)
        succ = [[rng.randrange(n) for _ in range(rng.randint(0, 3))] for _ in range(n)]
        comps = sccs(succ)
        graph = nx.DiGraph()
        graph.add_nodes_from(range(n))
        graph.add_edges_from((v, w) for v in range(n) for w in succ[v])
        assert sorted(map(sorted, comps)) == sorted(map(sorted, nx.strongly_connected_components(graph)))
        position = {v: i for i, comp in enumerate(comps) for v in comp}
        assert all(position[w] <= position[v] for v in range(n) for w in succ[v])


def test_sccs_handle_deep_graphs_without_recursion() -> None:
    n = 100_000
    chain = [[v + 1] for v in range(n - 1)] + [[0]]
    assert len(sccs(chain)) == 1


def test_normalize_renumbers_in_bfs_order_and_drops_unreachable_states() -> None:
    # State 3 is unreachable; the initial state is 2.
    aut = Buchi(("a",), ((Edge(2, 0, 0, 1),), (Edge(0, A, 0), Edge(0, A, 0)),
                         (Edge(1, 0, 0), Edge(0, A, 0)), (Edge(0, 0, 0),)), 1, False, "", 2)
    out = normalize(aut)
    assert out.n_states == 3 and out.initial == 0
    assert out.edges == ((Edge(1, 0, 0), Edge(2, A, 0)), (Edge(2, A, 0),), (Edge(0, 0, 0, 1),))
    rng = random.Random(5)
    for _ in range(50):
        prefix, loop = random_word(rng, ("a",))
        assert accepts(out, prefix, loop) == accepts(aut, prefix, loop)


def test_emptiness_and_witnesses_on_hand_built_automata() -> None:
    dead_loop = Buchi(("a",), ((Edge(0, A, 0, 0), Edge(1, 0, A, 0)), (Edge(1, 0, 0, 0),)), 1)
    assert is_empty(dead_loop) and accepting_lasso(dead_loop) is None
    assert nonempty_states(dead_loop) == frozenset()
    for aut in (GFA, A_U_B, GFA_GFB):
        assert not is_empty(aut)
        prefix, loop = accepting_lasso(aut)
        assert loop and accepts(aut, prefix, loop)
    # Every infinite run accepts when there is no acceptance set, but a run must exist.
    assert not is_empty(Buchi((), ((Edge(0, 0, 0),),), 0))
    assert is_empty(Buchi((), ((),), 0))


def test_nonempty_states_agree_with_emptiness_from_each_state() -> None:
    rng = random.Random(6)
    for _ in range(150):
        aut = translate(random_formula(rng, size=12), form=rng.choice(["ba", "tgba"]))
        live = nonempty_states(aut)
        for s in range(aut.n_states):
            rooted = Buchi(aut.atoms, aut.edges, aut.n_acc, aut.state_acc, "", s)
            assert (s in live) == (not is_empty(rooted))


def test_witnesses_satisfy_their_formula_and_intersection_is_conjunction() -> None:
    rng = random.Random(7)
    for _ in range(300):
        f = random_formula(rng, size=rng.randint(1, 16))
        g = random_formula(rng, size=rng.randint(1, 10))
        af, ag = translate(f), translate(g, form="ba")
        found = accepting_lasso(af)
        assert (found is None) == is_empty(af)
        if found is not None:
            assert holds(f, *found)
        both = intersect(af, ag)
        assert both.atoms[:len(af.atoms)] == af.atoms
        assert set(both.atoms) == set(af.atoms) | set(ag.atoms)
        for _ in range(8):
            prefix, loop = random_word(rng)
            assert accepts(both, prefix, loop) == holds(And(f, g), prefix, loop)
        assert is_empty(intersect(af, translate(Not(f), form=rng.choice(["ba", "tgba"]))))
