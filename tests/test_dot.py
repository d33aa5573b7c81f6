"""Graphviz output in Spot's style: goldens, accepting states, marks, quoting."""
from __future__ import annotations

import pytest
from test_hoa import GOLDEN, HAND_BUILT

from ltlcraft.logic.buchi import Buchi, Edge
from ltlcraft.logic.dot import to_dot


@pytest.mark.parametrize("key", ["ga", "gfa", "gfa_ba", "gfa_gfb"])
def test_golden(key: str) -> None:
    assert to_dot(HAND_BUILT[key]) == (GOLDEN / f"{key}.dot").read_text(encoding="utf-8")


def test_state_based_accepting_states_have_two_peripheries_and_edges_no_marks() -> None:
    text = to_dot(HAND_BUILT["fga_ba"])
    assert '  0 [label="0"]\n' in text
    assert '  1 [label="1", peripheries=2]\n' in text
    assert '  1 -> 1 [label="a"]\n' in text
    assert "{0}" not in text


def test_state_based_generalized_marks_go_on_states() -> None:
    aut = Buchi(("a",), ((Edge(0, 1, 0, 3), Edge(0, 0, 1, 3)),), 2, True, "Ga")
    assert '  0 [label="0\\n{0,1}"]\n' in to_dot(aut)


def test_names_and_atoms_are_quoted() -> None:
    aut = Buchi(("F", "x y"), ((Edge(0, 1, 2, 1),),), 1, False, 'say "hi"')
    text = to_dot(aut, name=None)
    assert text.startswith('digraph "say \\"hi\\"" {\n')
    assert '  0 -> 0 [label="\\"F\\" & !\\"x y\\"\\n{0}"]\n' in text
    assert to_dot(aut, name="").startswith("digraph G {\n")
    assert to_dot(aut, name="other").startswith('digraph "other" {\n')


def test_initial_arrow_points_at_the_initial_state() -> None:
    aut = Buchi(("a",), ((Edge(1, 0, 0),), (Edge(0, 0, 0),)), 0, False, "", initial=1)
    assert "  I -> 1\n" in to_dot(aut)
