"""Graphviz DOT drawings of `Buchi` automata in the layout of Spot's `--dot` (plain, non-HTML labels)."""
from __future__ import annotations

from ltlcraft.logic.buchi import Buchi, Edge
from ltlcraft.logic.formula import quote_needed
from ltlcraft.logic.hoa import acceptance, escape

_ACC_NAME = {0: "all", 1: "Büchi"}


def to_dot(aut: Buchi, name: str | None = None) -> str:
    """A left-to-right digraph: invisible arrow into the initial state, edge labels as Spot formulas.

    State-based Büchi accepting states get `peripheries=2`; otherwise marks are printed as
    `{0,1}` on a second line of the edge label (or of the state label for state-based
    generalized acceptance). `name` overrides `aut.name` as the graph's name.
    """
    title = aut.name if name is None else name
    kind = _ACC_NAME.get(aut.n_acc, f"gen. Büchi {aut.n_acc}")
    lines = [
        f'digraph "{escape(title)}" {{' if title else "digraph G {",
        "  rankdir=LR",
        f'  label="{acceptance(aut.n_acc)}\\n[{kind}]"',
        '  labelloc="t"',
        '  node [shape="circle"]',
        '  I [label="", style=invis, width=0]',
    ]
    if aut.n_states:
        lines.append(f"  I -> {aut.initial}")
    for s, out in enumerate(aut.edges):
        marks = aut.state_marks(s) if aut.state_acc else 0
        if aut.n_acc == 1 and marks:
            lines.append(f'  {s} [label="{s}", peripheries=2]')
        else:
            lines.append(f'  {s} [label="{s}{_marks(marks)}"]')
        for e in out:
            text = escape(_formula(aut, e)) + ("" if aut.state_acc else _marks(e.marks))
            lines.append(f'  {s} -> {e.dst} [label="{text}"]')
    lines.append("}")
    return "\n".join(lines) + "\n"


def _formula(aut: Buchi, e: Edge) -> str:
    """The cube as a Spot Boolean formula: `a & !b`, `1`."""
    lits = [
        ("" if e.pos >> i & 1 else "!") + (f'"{a}"' if quote_needed(a) else a)
        for i, a in enumerate(aut.atoms)
        if (e.pos | e.neg) >> i & 1
    ]
    return " & ".join(lits) or "1"


def _marks(marks: int) -> str:
    """`\\n{0,1}` (a DOT line break, then the sets), or nothing without marks."""
    sets = [str(i) for i in range(marks.bit_length()) if marks >> i & 1]
    return "\\n{" + ",".join(sets) + "}" if sets else ""
