"""HOA v1 (Hanoi Omega-Automata, adl/hoaf) writer and reader for `Buchi` automata.

`to_hoa` prints what Spot's `autfilt` reads; `parse_hoa` reads what Spot's `ltl2tgba -H` and
LTL3BA's `-H` print. The tokenizer (`scanner`) and the label cubes (`cubes`) are shared with the
never-claim reader (`ltlcraft.logic.never`); both readers return `buchi.normalize`d automata.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace

from ltlcraft import __version__
from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.cubes import Expr, to_cubes
from ltlcraft.logic.properties import is_complete, is_deterministic
from ltlcraft.logic.scanner import Scanner, Token, describe
from ltlcraft.logic.sccfilter import empty_automaton


# --- writer -------------------------------------------------------------------------------------
def to_hoa(aut: Buchi, name: str | None = None) -> str:
    """The automaton in HOA v1, header in Spot's order; `name` overrides `aut.name`."""
    title = aut.name if name is None else name
    lines = ["HOA: v1"]
    if title:
        lines.append(f"name: {quote(title)}")
    lines.append(f"States: {aut.n_states}")
    if aut.n_states:
        lines.append(f"Start: {aut.initial}")
    lines.append(" ".join(["AP:", str(len(aut.atoms)), *map(quote, aut.atoms)]))
    lines.append(f"acc-name: {acc_name(aut.n_acc)}")
    lines.append(f"Acceptance: {aut.n_acc} {acceptance(aut.n_acc)}")
    props = ["trans-labels", "explicit-labels", "state-acc" if aut.state_acc else "trans-acc"]
    if is_complete(aut):
        props.append("complete")
    if is_deterministic(aut):
        props.append("deterministic")
    lines.append("properties: " + " ".join(props))
    lines.append(f'tool: "ltlcraft" {quote(__version__)}')
    lines.append("--BODY--")
    for s, out in enumerate(aut.edges):
        lines.append(f"State: {s}" + (_marks(aut.state_marks(s)) if aut.state_acc else ""))
        for e in out:
            lines.append(f"[{_label(e)}] {e.dst}" + ("" if aut.state_acc else _marks(e.marks)))
    lines.append("--END--")
    return "\n".join(lines) + "\n"


def acc_name(n_acc: int) -> str:
    """The HOA `acc-name:` of generalized Büchi acceptance with `n_acc` sets."""
    return {0: "all", 1: "Buchi"}.get(n_acc, f"generalized-Buchi {n_acc}")


def acceptance(n_acc: int) -> str:
    """`Inf(0)&...&Inf(n-1)`, or `t` when there is no set."""
    return "&".join(f"Inf({i})" for i in range(n_acc)) or "t"


def escape(text: str) -> str:
    """Text for inside a C-like double-quoted string (HOA, DOT)."""
    return text.replace("\\", "\\\\").replace('"', '\\"')


def quote(text: str) -> str:
    """A C-like double-quoted string."""
    return '"' + escape(text) + '"'


def _unquote(token: str) -> str:
    return re.sub(r"\\(.)", r"\1", token[1:-1], flags=re.DOTALL)


def _marks(marks: int) -> str:
    sets = [str(i) for i in range(marks.bit_length()) if marks >> i & 1]
    return " {" + " ".join(sets) + "}" if sets else ""


def _label(e: Edge) -> str:
    lits = [
        ("" if e.pos >> i & 1 else "!") + str(i)
        for i in range(max(e.pos, e.neg).bit_length())
        if (e.pos | e.neg) >> i & 1
    ]
    return "&".join(lits) or "t"


_HOA_TOKEN = re.compile(
    r"(?P<END>--END--)|(?P<BODY>--BODY--)|(?P<ABORT>--ABORT--)"
    r"|(?P<HEADER>[A-Za-z_][0-9A-Za-z_-]*:)"
    r'|(?P<STRING>"(?:\\.|[^\\"])*")'
    r"|(?P<ANAME>@[0-9A-Za-z_-]+)"
    r"|(?P<INT>[0-9]+)"
    r"|(?P<IDENT>[A-Za-z_][0-9A-Za-z_-]*)"
    r"|(?P<PUNCT>[\[\]{}()!&|])"
)
_ONCE = frozenset({"States", "AP", "Acceptance", "acc-name", "name", "tool"})


@dataclass(slots=True)
class _RawEdge:
    token: Token
    label: Expr | None
    dst: int
    marks: int


@dataclass(slots=True)
class _RawState:
    token: Token
    label: Expr | None
    marks: int | None
    edges: list[_RawEdge]


class _HoaReader:
    """Recursive-descent reader for one automaton; see `parse_hoa`."""

    def __init__(self, text: str, source: str | None) -> None:
        self.sc = Scanner(text, _HOA_TOKEN, source, nested=True)
        self.n_states: int | None = None
        self.starts: list[int] = []
        self.atoms: tuple[str, ...] = ()
        self.aliases: dict[str, Expr] = {}
        self.n_sets = -1
        self.inf_sets: list[int] = []
        self.name = ""
        self.properties: set[str] = set()
        self.states: dict[int, _RawState] = {}

    def next(self) -> Token:
        tok = self.sc.next()
        if tok.kind == "ABORT":
            raise self.sc.error("the automaton was aborted (--ABORT--)", tok)
        return tok

    def peek(self) -> Token:
        tok = self.sc.peek()
        if tok.kind == "ABORT":
            raise self.sc.error("the automaton was aborted (--ABORT--)", tok)
        return tok

    def int_(self, what: str) -> tuple[int, Token]:
        tok = self.next()
        if tok.kind != "INT":
            raise self.sc.error(f"expected {what}, got {describe(tok)}", tok)
        return int(tok.value), tok

    # --- header ---
    def header(self) -> None:
        tok = self.next()
        if tok.value != "HOA:":
            raise self.sc.error(f"expected 'HOA:' at the start of the automaton, got {describe(tok)}", tok)
        version = self.next()
        if version.value != "v1":
            raise self.sc.error(f"unsupported HOA version {describe(version)} (only v1 is read)", version)
        seen: set[str] = set()
        while (tok := self.peek()).kind != "BODY":
            if tok.kind != "HEADER":
                raise self.sc.error(f"expected a header item or --BODY--, got {describe(tok)}", tok)
            self.next()
            item = tok.value[:-1]
            if item in _ONCE and item in seen:
                raise self.sc.error(f"'{tok.value}' given twice", tok)
            seen.add(item)
            self.header_item(item, tok)
        if "Acceptance" not in seen:
            raise self.sc.error("missing 'Acceptance:' header item", tok)

    def header_item(self, item: str, tok: Token) -> None:
        if item == "States":
            self.n_states = self.int_("a number of states")[0]
        elif item == "Start":
            start, start_tok = self.int_("an initial state number")
            if self.peek().value == "&":
                raise self.sc.error("universal branching (Start: 0&1) is not supported", self.peek())
            self.check_state(start, start_tok)
            self.starts.append(start)
        elif item == "AP":
            count, count_tok = self.int_("a number of atomic propositions")
            names = []
            while self.peek().kind == "STRING":
                names.append(_unquote(self.next().value))
            if len(names) != count:
                raise self.sc.error(f"'AP: {count}' announces {count} propositions but {len(names)} are listed",
                                    count_tok)
            if len(set(names)) != count:
                raise self.sc.error("atomic propositions must be distinct", count_tok)
            self.atoms = tuple(names)
        elif item == "Alias":
            alias = self.next()
            if alias.kind != "ANAME":
                raise self.sc.error(f"expected an alias name like @a, got {describe(alias)}", alias)
            if alias.value in self.aliases:
                raise self.sc.error(f"alias {alias.value} is defined twice", alias)
            self.aliases[alias.value] = self.label_expr()
        elif item == "Acceptance":
            self.acceptance()
        elif item in ("name", "tool"):
            value = self.sc.expect("STRING", "a double-quoted string")
            if item == "name":
                self.name = _unquote(value.value)
            if item == "tool" and self.peek().kind == "STRING":
                self.next()
        elif item == "properties":
            while self.peek().kind == "IDENT":
                self.properties.add(self.next().value)
        elif item[0].isupper():
            raise self.sc.error(f"unsupported header item '{item}:'", tok)
        else:  # lowercase items (acc-name, controllable-AP, ...) may be ignored, says the format
            while self.peek().kind in ("IDENT", "INT", "STRING"):
                self.next()

    def acceptance(self) -> None:
        self.n_sets = self.int_("a number of acceptance sets")[0]
        start = self.peek()
        cond = self.acc_or()
        terms = _conjuncts(cond)
        if terms is None:
            raise self.sc.error(
                f"unsupported acceptance condition {_acc_text(cond)}: ltlcraft reads generalized Büchi "
                "conditions only (Inf(0)&...&Inf(k-1), Inf(0), or t)",
                start,
            )
        for index, index_tok in terms:
            if index >= self.n_sets:
                raise self.sc.error(f"acceptance set {index} is not declared (Acceptance: {self.n_sets} ...)",
                                    index_tok)
        self.inf_sets = sorted({index for index, _ in terms})

    def acc_or(self) -> Expr:
        return self.sc.chain("|", "or", lambda: self.sc.chain("&", "and", self.acc_atom))

    def acc_atom(self) -> Expr:
        tok = self.next()
        if tok.value == "(":
            inner = self.acc_or()
            self.sc.expect_value(")")
            return inner
        if tok.value in ("t", "f"):
            return (tok.value,)
        if tok.value in ("Inf", "Fin"):
            self.sc.expect_value("(")
            negated = self.peek().value == "!"
            if negated:
                self.next()
            index, index_tok = self.int_("an acceptance set number")
            self.sc.expect_value(")")
            return (tok.value, index, index_tok, negated)
        raise self.sc.error(f"expected Inf(...), Fin(...), t, f or '(', got {describe(tok)}", tok)

    # --- labels ---
    def label_expr(self) -> Expr:
        return self.sc.chain("|", "or", lambda: self.sc.chain("&", "and", self.label_not))

    def label_not(self) -> Expr:
        tok = self.next()
        if tok.value == "!":
            return ("not", self.label_not())
        if tok.value == "(":
            inner = self.label_expr()
            self.sc.expect_value(")")
            return inner
        if tok.kind == "INT":
            return ("ap", int(tok.value), tok)
        if tok.kind == "ANAME":
            if tok.value not in self.aliases:
                raise self.sc.error(f"alias {tok.value} is used before it is defined", tok)
            return self.aliases[tok.value]
        if tok.value in ("t", "f") and tok.kind == "IDENT":
            return (tok.value,)
        raise self.sc.error(f"expected a label (proposition number, @alias, t, f, '!' or '('), got {describe(tok)}",
                            tok)

    def bracket_label(self) -> Expr:
        self.sc.expect_value("[")
        expr = self.label_expr()
        self.sc.expect_value("]")
        return expr

    def acc_sig(self) -> int:
        self.sc.expect_value("{")
        marks = 0
        while self.peek().kind == "INT":
            index, tok = self.int_("an acceptance set number")
            if index >= self.n_sets:
                raise self.sc.error(f"acceptance set {index} is not declared (Acceptance: {self.n_sets} ...)", tok)
            marks |= 1 << index
        self.sc.expect_value("}")
        return marks

    def check_state(self, number: int, tok: Token) -> None:
        if self.n_states is not None and number >= self.n_states:
            raise self.sc.error(f"state {number} is out of range (States: {self.n_states})", tok)

    # --- body ---
    def body(self) -> None:
        self.next()  # --BODY--
        while self.peek().value == "State:":
            head = self.next()
            label = self.bracket_label() if self.peek().value == "[" else None
            number, tok = self.int_("a state number")
            self.check_state(number, tok)
            if number in self.states:
                raise self.sc.error(f"state {number} is defined twice", tok)
            if self.peek().kind == "STRING":
                self.next()
            marks = self.acc_sig() if self.peek().value == "{" else None
            state = self.states[number] = _RawState(head, label, marks, [])
            self.edges(state)
        tok = self.next()
        if tok.kind != "END":
            raise self.sc.error(f"expected 'State:' or --END--, got {describe(tok)}", tok)
        tail = self.sc.peek()
        if tail.kind != "EOF":
            raise self.sc.error("text after --END-- (one automaton per input)", tail)

    def edges(self, state: _RawState) -> None:
        while (first := self.peek()).value == "[" or first.kind == "INT":
            label = self.bracket_label() if first.value == "[" else None
            if label is not None and state.label is not None:
                raise self.sc.error("a state with a label cannot have labelled edges", first)
            if state.edges and (label is None) != (state.edges[0].label is None):
                raise self.sc.error("a state mixes labelled and unlabelled edges", first)
            dst, tok = self.int_("a destination state")
            if self.peek().value == "&":
                raise self.sc.error("universal branching (0&1 destinations) is not supported", self.peek())
            self.check_state(dst, tok)
            marks = self.acc_sig() if self.peek().value == "{" else 0
            state.edges.append(_RawEdge(tok, label, dst, marks))

    # --- assembly ---
    def ap_index(self, leaf: Expr) -> int:
        index, tok = leaf[1], leaf[2]
        assert isinstance(index, int) and isinstance(tok, Token)
        if index >= len(self.atoms):
            raise self.sc.error(f"proposition {index} is not declared (AP: {len(self.atoms)} ...)", tok)
        return index

    def automaton(self) -> Buchi:
        position = {s: i for i, s in enumerate(self.inf_sets)}

        def acc(marks: int) -> int:
            return sum(1 << i for s, i in position.items() if marks >> s & 1)

        targets = (e.dst for st in self.states.values() for e in st.edges)
        size = max([*self.states, *self.starts, *targets], default=-1) + 1
        table: list[list[Edge]] = [[] for _ in range(size)]
        for number, st in self.states.items():
            table[number] = self.state_edges(st, acc)
        if not self.starts:  # no initial state: the empty language
            return empty_automaton(self.atoms, len(self.inf_sets), True, self.name)
        initial = self.starts[0]
        if len(self.starts) > 1:  # a fresh initial state with the union of the initial states' edges
            initial = len(table)
            fresh = [Edge(e.dst, e.pos, e.neg) for s in self.starts for e in table[s]]
            table.append(list(dict.fromkeys(fresh)))
        aut = normalize(Buchi(self.atoms, tuple(map(tuple, table)), len(self.inf_sets), False, self.name, initial))
        uniform = aut.marks_on_states
        if "trans-acc" in self.properties:
            state_acc = False
        elif "state-acc" in self.properties:
            state_acc = True
        else:
            state_acc = not any(e.marks for st in self.states.values() for e in st.edges)
        return replace(aut, state_acc=state_acc and uniform)

    def state_edges(self, st: _RawState, acc: Callable[[int], int]) -> list[Edge]:
        n = len(self.atoms)
        implicit = st.label is None and bool(st.edges) and st.edges[0].label is None
        if implicit and len(st.edges) != 1 << n:
            raise self.sc.error(
                f"state with implicit labels needs {1 << n} edges (one per letter), found {len(st.edges)}", st.token
            )
        full = (1 << n) - 1
        out: list[Edge] = []
        for i, e in enumerate(st.edges):
            label = st.label if st.label is not None else e.label
            cubes = [(i, full & ~i)] if label is None else to_cubes(label, self.ap_index)
            marks = acc(e.marks | (st.marks or 0))
            out.extend(Edge(e.dst, pos, neg, marks) for pos, neg in cubes)
        return out


def _conjuncts(cond: Expr) -> list[tuple[int, Token]] | None:
    """The sets of a conjunction of plain `Inf(i)` atoms (`t` is the empty one); None otherwise."""
    if cond[0] == "t":
        return []
    if cond[0] == "Inf" and not cond[3]:
        return [(cond[1], cond[2])]  # type: ignore[list-item]
    if cond[0] == "and":
        left, right = _conjuncts(cond[1]), _conjuncts(cond[2])  # type: ignore[arg-type]
        return None if left is None or right is None else left + right
    return None


def _acc_text(cond: Expr) -> str:
    if cond[0] in ("t", "f"):
        return str(cond[0])
    if cond[0] in ("Inf", "Fin"):
        return f"{cond[0]}({'!' if cond[3] else ''}{cond[1]})"
    sym = "&" if cond[0] == "and" else "|"
    return f"({_acc_text(cond[1])}{sym}{_acc_text(cond[2])})"  # type: ignore[arg-type]


def parse_hoa(text: str, *, source: str | None = None) -> Buchi:
    """Read one HOA v1 automaton (generalized Büchi, non-alternating) into a BFS-numbered `Buchi`.

    Labels may be any Boolean expression (written as one edge per DNF cube), aliases are
    expanded, implicit and state labels are made explicit, state marks move to outgoing edges.
    Several `Start:` states get a fresh initial state carrying the union of their edges; no
    `Start:` gives a one-state automaton with no edge (the empty language). The result is
    `normalize`d (unreachable states dropped, BFS numbering, sorted edges). Raises
    `AutomatonSyntaxError` (line:column) otherwise.
    """
    reader = _HoaReader(text, source)
    reader.header()
    reader.body()
    return reader.automaton()
