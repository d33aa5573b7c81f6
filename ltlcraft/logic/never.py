"""Spin never claims: the writer prints LTL2BA/Spin's layout, the reader takes Spin's, LTL2BA's and Spot's.

A never claim is a state-based Büchi automaton written in Promela: one label per state
(`T0_init` initial, `accept_*` accepting), a `do`/`if` block of `:: (guard) -> goto label`
options, `skip` for the accepting true-sink and `false;` for a dead state.
"""
from __future__ import annotations

import re

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.cubes import Expr, covers, to_cubes
from ltlcraft.logic.scanner import Scanner, Token, describe


def to_never(aut: Buchi) -> str:
    """The automaton as a Spin never claim (states in order, the initial one first).

    Raises ValueError unless acceptance is carried by states: `n_acc == 0` (every state
    accepts) or one set with the same marks on all edges leaving each state. Degeneralise a
    TGBA first (`translate(f, form="ba")`).
    """
    accepting = _accepting(aut)
    sinks = [
        s for s in range(aut.n_states)
        if s != aut.initial and accepting[s] and covers([(e.pos, e.neg) for e in aut.edges[s] if e.dst == s])
    ]
    names = [("accept_" if accepting[s] else "T0_") + f"S{s}" for s in range(aut.n_states)]
    if sinks:
        names[sinks[0]] = "accept_all"
    if aut.n_states:
        names[aut.initial] = "accept_init" if accepting[aut.initial] else "T0_init"
    comment = aut.name.replace("*/", "* /")
    lines = [f"never {{ /* {comment} */" if comment else "never {"]
    for s in [aut.initial, *(t for t in range(aut.n_states) if t != aut.initial)]:
        lines.append(f"{names[s]}:")
        if s in sinks:
            lines.append("\tskip")
        elif not aut.edges[s]:
            lines.append("\tfalse;")
        else:
            lines.append("\tdo")
            lines.extend(f"\t:: {_guard(aut, e)} -> goto {names[e.dst]}" for e in aut.edges[s])
            lines.append("\tod;")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _accepting(aut: Buchi) -> list[bool]:
    if aut.n_acc == 0:
        return [True] * aut.n_states
    state_based = aut.n_acc == 1 and aut.marks_on_states
    if not state_based:
        raise ValueError(
            "a never claim needs a state-based Büchi automaton (one acceptance set, marks on states); "
            "translate with form='ba'"
        )
    return [bool(aut.state_marks(s) & 1) for s in range(aut.n_states)]


def _guard(aut: Buchi, e: Edge) -> str:
    """A Promela guard in Spot's and Spin's style: `((a) && (!(b)))`, `(1)`."""
    lits = [
        f"({aut.atoms[i]})" if e.pos >> i & 1 else f"(!({aut.atoms[i]}))"
        for i in range(len(aut.atoms))
        if (e.pos | e.neg) >> i & 1
    ]
    return f"({' && '.join(lits)})" if lits else "(1)"


# --- reader -------------------------------------------------------------------------------------
_NEVER_TOKEN = re.compile(
    r"(?P<COLONS>::)|(?P<ARROW>->)|(?P<AND>&&)|(?P<OR>\|\|)"
    r"|(?P<IDENT>[A-Za-z_][A-Za-z0-9_.]*)|(?P<INT>[0-9]+)|(?P<PUNCT>[{}():;!])"
)
_KEYWORDS = frozenset({"never", "do", "od", "if", "fi", "goto", "skip", "atomic", "assert", "true", "false"})


class _NeverReader:
    """Recursive-descent reader for one never claim; see `parse_never`."""

    def __init__(self, text: str, source: str | None) -> None:
        self.sc = Scanner(text, _NEVER_TOKEN, source, nested=False)
        self.names: dict[str, int] = {}
        self.accepting: list[bool] = []
        # Per state: None for `skip` (accepting true-sink), else (guard, target label token) options.
        self.options: list[list[tuple[Expr, Token | None]] | None] = []

    def word(self, value: str) -> Token:
        return self.sc.expect_value(value)

    def optional(self, value: str) -> None:
        if self.sc.peek().value == value:
            self.sc.next()

    def claim(self) -> None:
        self.word("never")
        self.word("{")
        while self.sc.peek().kind == "IDENT" and self.sc.peek().value not in _KEYWORDS:
            self.state()
        if not self.options:
            raise self.sc.error(f"expected a state label like T0_init:, got {describe(self.sc.peek())}", self.sc.peek())
        self.word("}")
        tail = self.sc.peek()
        if tail.kind != "EOF":
            raise self.sc.error("text after the end of the never claim", tail)

    def state(self) -> None:
        index, accepting = len(self.options), False
        while self.sc.peek().kind == "IDENT" and self.sc.peek().value not in _KEYWORDS:
            label = self.sc.next()
            if label.value in self.names:
                raise self.sc.error(f"label {label.value} is defined twice", label)
            self.names[label.value] = index
            accepting |= label.value.startswith("accept")
            self.word(":")
        tok = self.sc.next()
        if tok.value == "skip":
            self.optional(";")
            self.accepting.append(True)
            self.options.append(None)
            return
        self.accepting.append(accepting)
        if tok.value == "false":
            self.word(";")
            self.options.append([])
            return
        closing = {"do": "od", "if": "fi"}.get(tok.value)
        if closing is None:
            raise self.sc.error(f"expected do, if, skip or false; after the label, got {describe(tok)}", tok)
        options: list[tuple[Expr, Token | None]] = []
        while self.sc.peek().value == "::":
            self.sc.next()
            options.append(self.option())
        self.word(closing)
        self.optional(";")
        self.options.append(options)

    def option(self) -> tuple[Expr, Token | None]:
        if self.sc.peek().value == "atomic":  # Spin 6: `atomic { g -> assert(!(g)) }` accepts at once
            self.sc.next()
            self.word("{")
            guard = self.guard()
            self.word("->")
            self.word("assert")
            self.word("(")
            self.guard()
            self.word(")")
            self.optional(";")
            self.word("}")
            return guard, None
        guard = self.guard()
        self.word("->")
        self.word("goto")
        target = self.sc.expect("IDENT", "a state label")
        self.optional(";")
        return guard, target

    def guard(self) -> Expr:
        return self.sc.chain("||", "or", lambda: self.sc.chain("&&", "and", self.unary))

    def unary(self) -> Expr:
        tok = self.sc.next()
        if tok.value == "!":
            return ("not", self.unary())
        if tok.value == "(":
            inner = self.guard()
            self.word(")")
            return inner
        if tok.value in ("true", "1"):
            return ("t",)
        if tok.value in ("false", "0"):
            return ("f",)
        if tok.kind == "IDENT" and tok.value not in _KEYWORDS:
            return ("ap", tok.value, tok)
        raise self.sc.error(f"expected a proposition, true, false, 1, 0, '!' or '(', got {describe(tok)}", tok)

    def automaton(self, name: str) -> Buchi:
        names: set[str] = {leaf[1] for opts in self.options for g, _ in opts or () for leaf in _leaves(g)}  # type: ignore[misc]
        atoms = tuple(sorted(names))
        bit = {a: i for i, a in enumerate(atoms)}
        sink = len(self.options)
        table: list[list[Edge]] = []
        for opts, acc in zip(self.options, self.accepting, strict=True):
            out = [Edge(len(table), 0, 0)] if opts is None else []
            for guard, target in opts or ():
                dst = sink if target is None else self.target(target)
                out.extend(Edge(dst, p, n) for p, n in to_cubes(guard, lambda leaf: bit[str(leaf[1])]))
            table.append([Edge(e.dst, e.pos, e.neg, int(acc)) for e in out])
        table.append([Edge(sink, 0, 0, 1)])
        return normalize(Buchi(atoms, tuple(map(tuple, table)), 1, True, name))

    def target(self, tok: Token) -> int:
        if tok.value not in self.names:
            raise self.sc.error(f"goto {tok.value}: no such label", tok)
        return self.names[tok.value]


def _leaves(e: Expr) -> list[Expr]:
    if e[0] == "ap":
        return [e]
    return [leaf for child in e[1:] for leaf in _leaves(child)]  # type: ignore[arg-type]


def parse_never(text: str, *, source: str | None = None) -> Buchi:
    """Read a never claim into a `normalize`d state-based Büchi automaton with sorted atoms.

    The first labelled state is initial; a state is accepting when one of its labels starts
    with `accept`; `skip` reads as the accepting true-sink (tools print it last) and Spin's
    `atomic { g -> assert(...) }` as a `g`-edge to it. The `/* comment */` after `never {`
    becomes the name. Raises `AutomatonSyntaxError` (line:column) on anything else.
    """
    reader = _NeverReader(text, source)
    reader.claim()
    m = re.search(r"never\s*\{\s*/\*(.*?)\*/", text, re.DOTALL)
    return reader.automaton(m.group(1).strip() if m else "")
