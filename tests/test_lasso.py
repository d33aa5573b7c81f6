"""The lasso oracle: hand-checked cases, a definitional reference, and the classic semantic laws."""
from __future__ import annotations

import random
from collections.abc import Callable, Sequence

import pytest
from hypothesis import given, settings
from strategies import formulas, lasso_words, random_formula, random_word

from ltlcraft.logic.formula import (
    FALSE, TRUE, And, Equiv, F, Formula, G, Implies, M, Not, Op, Or, R, U, W, X, Xor, ap,
)
from ltlcraft.logic.lasso import holds, truth_vector
from ltlcraft.logic.parse import parse, parse_word

HAND = [
    ("GF a", "cycle{a; !a}", True),
    ("FG a", "cycle{a; !a}", False),
    ("FG a", "!a; !a; cycle{a}", True),
    ("G a", "a; cycle{a; !a}", False),
    ("X X a", "b; cycle{b; a}", True),
    ("X X a", "b; cycle{a; b}", False),
    ("X X a", "b; b; cycle{a}", True),
    ("X a", "a; cycle{!a}", False),
    ("X X X a", "cycle{a; !a}", False),
    ("X X X X a", "cycle{a; !a}", True),
    ("a U b", "a; a; cycle{b}", True),
    ("a U b", "a; !a; cycle{b}", False),
    ("a U b", "cycle{a; a; b}", True),
    ("a U b", "cycle{a}", False),
    ("a U b", "b; cycle{!a}", True),
    ("a R b", "cycle{b}", True),
    ("a R b", "b; a & b; cycle{!b}", True),
    ("a R b", "b; a; cycle{b}", False),
    ("a W b", "cycle{a}", True),
    ("a W b", "a; cycle{!a}", False),
    ("a M b", "cycle{b}", False),
    ("a M b", "b; cycle{a & b}", True),
    ("G(a -> F b)", "a; cycle{b; !b}", True),
    ("G(a -> F b)", "b; cycle{a}", False),
    ("G(a -> X b)", "cycle{a & b; b; a}", True),
    ("G(a -> X b)", "cycle{a & b; b; a; c}", False),
    ("F(a & X !a)", "a; cycle{a}", False),
    ("a xor b", "cycle{a & b}", False),
    ("a <-> b", "cycle{1}", True),
]


@pytest.mark.parametrize(("formula", "word", "expected"), HAND)
def test_hand_checked(formula: str, word: str, expected: bool) -> None:
    assert holds(parse(formula), *parse_word(word)) is expected


def test_truth_vector_marks_each_position() -> None:
    prefix, loop = parse_word("!a; a; cycle{!a; a}")
    assert truth_vector(parse("a"), prefix, loop) == 0b1010
    assert truth_vector(parse("X a"), prefix, loop) == 0b0101 | 0b0100  # position 3 wraps to 2
    assert truth_vector(parse("G F a"), prefix, loop) == 0b1111


def test_empty_loop_is_rejected() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        holds(ap("a"), [frozenset()], [])


def _reference(f: Formula, prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> bool:
    """LTL straight from the definitions: from any position, n successors visit every reachable one."""
    letters = [*prefix, *loop]
    n, start = len(letters), len(prefix)

    def run(i: int) -> list[int]:
        out = []
        for _ in range(n):
            out.append(i)
            i = i + 1 if i + 1 < n else start
        return out

    def at(g: Formula, i: int) -> bool:
        op, args = g.op, g.args
        if op in (Op.TRUE, Op.FALSE):
            return op is Op.TRUE
        if op is Op.AP:
            return g.name in letters[i]
        if op is Op.NOT:
            return not at(args[0], i)
        if op is Op.AND:
            return all(at(x, i) for x in args)
        if op is Op.OR:
            return any(at(x, i) for x in args)
        if op is Op.XOR:
            return at(args[0], i) != at(args[1], i)
        if op is Op.IMPLIES:
            return not at(args[0], i) or at(args[1], i)
        if op is Op.EQUIV:
            return at(args[0], i) == at(args[1], i)
        if op is Op.X:
            return at(args[0], run(i)[1] if n > 1 else start)
        p = run(i)
        if op is Op.F:
            return any(at(args[0], k) for k in p)
        if op is Op.G:
            return all(at(args[0], k) for k in p)
        g1, g2 = args[0], args[1]
        until = any(at(g2, p[k]) and all(at(g1, p[j]) for j in range(k)) for k in range(n))
        always = all(at(g1, k) for k in p)
        release = all(at(g2, p[k]) or any(at(g1, p[j]) for j in range(k)) for k in range(n))
        strong = any(at(g1, p[k]) and at(g2, p[k]) and all(at(g2, p[j]) for j in range(k)) for k in range(n))
        return {Op.U: until, Op.W: until or always, Op.R: release, Op.M: strong}[op]

    return at(f, 0)


def test_agrees_with_the_definitional_reference() -> None:
    rng = random.Random(7)
    for _ in range(3000):
        f = random_formula(rng, ("a", "b"), rng.randint(1, 12))
        prefix, loop = random_word(rng, ("a", "b"), max_prefix=3, max_loop=3)
        assert holds(f, prefix, loop) == _reference(f, prefix, loop), (f, prefix, loop)


Law = Callable[[Formula, Formula], tuple[Formula, Formula]]
LAWS: dict[str, Law] = {
    "F f = 1 U f": lambda f, g: (F(f), U(TRUE, f)),
    "G f = !F!f": lambda f, g: (G(f), Not(F(Not(f)))),
    "f R g = !(!f U !g)": lambda f, g: (R(f, g), Not(U(Not(f), Not(g)))),
    "f W g = (f U g) | G f": lambda f, g: (W(f, g), Or(U(f, g), G(f))),
    "f M g = g U (f & g)": lambda f, g: (M(f, g), U(g, And(f, g))),
    "f U g = g | (f & X(f U g))": lambda f, g: (U(f, g), Or(g, And(f, X(U(f, g))))),
    "f R g = g & (f | X(f R g))": lambda f, g: (R(f, g), And(g, Or(f, X(R(f, g))))),
    "f W g = g | (f & X(f W g))": lambda f, g: (W(f, g), Or(g, And(f, X(W(f, g))))),
    "f M g = g & (f | X(f M g))": lambda f, g: (M(f, g), And(g, Or(f, X(M(f, g))))),
    "F f = f | X F f": lambda f, g: (F(f), Or(f, X(F(f)))),
    "G f = f & X G f": lambda f, g: (G(f), And(f, X(G(f)))),
    "!X f = X !f": lambda f, g: (Not(X(f)), X(Not(f))),
    "f U g = (f W g) & F g": lambda f, g: (U(f, g), And(W(f, g), F(g))),
    "f xor g = !(f <-> g)": lambda f, g: (Xor(f, g), Not(Equiv(f, g))),
    "f -> g = !f | g": lambda f, g: (Implies(f, g), Or(Not(f), g)),
    "G(f & g) = G f & G g": lambda f, g: (G(And(f, g)), And(G(f), G(g))),
    "X(f U g) = X f U X g": lambda f, g: (X(U(f, g)), U(X(f), X(g))),
    "0 R f = G f": lambda f, g: (R(FALSE, f), G(f)),
}


@pytest.mark.parametrize("name", list(LAWS))
def test_semantic_laws_on_random_pairs(name: str) -> None:
    rng = random.Random(name)
    law = LAWS[name]
    for _ in range(300):
        f = random_formula(rng, ("a", "b", "c"), rng.randint(1, 8))
        g = random_formula(rng, ("a", "b", "c"), rng.randint(1, 8))
        left, right = law(f, g)
        for _ in range(8):
            word = random_word(rng)
            assert holds(left, *word) == holds(right, *word), (name, f, g, word)


# --- A third evaluator, written independently of lasso.py, on raw (unsimplified) syntax trees. ---
# A raw tree is a tuple: ("ap", name), ("1",), ("0",), (op, child) for ! X F G, (op, left, right)
# for & | xor -> <-> U R W M, and ("X[n]", n, child) / ("F[n:m]" | "G[n:m]", n, m or None, child)
# for Spot's TSLF sugar (tl.tex "Syntactic Sugar"). Evaluating the tree *before* parsing checks the
# parser, the smart constructors' identities and `holds` together against the LTL definitions.
Tree = tuple
UNARY_OPS = ("!", "X", "F", "G")
BINARY_OPS = ("&", "|", "xor", "->", "<->", "U", "R", "W", "M")
ALIASES = {  # Spot's alternative spellings (scantl.ll) for the printer below
    "!": ("!", "~"), "X": ("X", "()"), "F": ("F", "<>"), "G": ("G", "[]"),
    "&": ("&", "&&", "/\\", "*"), "|": ("|", "||", "\\/", "+"), "xor": ("xor", "^"),
    "->": ("->", "=>", "-->"), "<->": ("<->", "<=>", "<-->"), "R": ("R", "V"),
    "U": ("U",), "W": ("W",), "M": ("M",),
}


def brute_force(tree: Tree, prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> bool:
    """u·v^ω ⊨ tree, by explicit fixpoint iteration over the |u|+|v| positions of the lasso graph:
    f U g = μZ. g ∨ (f ∧ XZ), f R g = νZ. g ∧ (f ∨ XZ), f W g = νZ. g ∨ (f ∧ XZ),
    f M g = μZ. g ∧ (f ∨ XZ), F f = μZ. f ∨ XZ, G f = νZ. f ∧ XZ."""
    letters = [*prefix, *loop]
    n = len(letters)
    succ = [i + 1 if i + 1 < n else len(prefix) for i in range(n)]

    def after(i: int, k: int) -> int:
        for _ in range(k):
            i = succ[i]
        return i

    def fixpoint(start: bool, step: Callable[[list[bool]], list[bool]]) -> list[bool]:
        z = [start] * n
        while (nxt := step(z)) != z:
            z = nxt
        return z

    def ev(t: Tree) -> list[bool]:
        k = t[0]
        if k == "ap":
            return [t[1] in letter for letter in letters]
        if k in ("0", "1"):
            return [k == "1"] * n
        if k == "X[n]":
            c = ev(t[2])
            return [c[after(i, t[1])] for i in range(n)]
        if k in ("F[n:m]", "G[n:m]"):
            c = ev(t[3])
            lo, hi = sorted((t[1], t[2])) if t[2] is not None else (t[1], t[1] + n)
            quantifier = any if k == "F[n:m]" else all
            return [quantifier(c[after(i, j)] for j in range(lo, hi + 1)) for i in range(n)]
        if k in UNARY_OPS:
            c = ev(t[1])
            if k == "!":
                return [not x for x in c]
            if k == "X":
                return [c[succ[i]] for i in range(n)]
            if k == "F":
                return fixpoint(False, lambda z: [c[i] or z[succ[i]] for i in range(n)])
            return fixpoint(True, lambda z: [c[i] and z[succ[i]] for i in range(n)])
        f, g = ev(t[1]), ev(t[2])
        pointwise = {
            "&": lambda x, y: x and y, "|": lambda x, y: x or y, "xor": lambda x, y: x != y,
            "->": lambda x, y: (not x) or y, "<->": lambda x, y: x == y,
        }
        if k in pointwise:
            return [pointwise[k](x, y) for x, y in zip(f, g)]
        if k == "U":
            return fixpoint(False, lambda z: [g[i] or (f[i] and z[succ[i]]) for i in range(n)])
        if k == "R":
            return fixpoint(True, lambda z: [g[i] and (f[i] or z[succ[i]]) for i in range(n)])
        if k == "W":
            return fixpoint(True, lambda z: [g[i] or (f[i] and z[succ[i]]) for i in range(n)])
        assert k == "M", k
        return fixpoint(False, lambda z: [g[i] and (f[i] or z[succ[i]]) for i in range(n)])

    return ev(tree)[0]


def random_tree(rng: random.Random, atoms: Sequence[str], size: int, *, sugar: bool = False) -> Tree:
    """A raw tree of about `size` nodes, leaning to deep nesting and to constants under operators
    (Spot's randltl prints `XX(0)`, `(...) M 1`, `!c W 0`: its constructors keep them)."""
    if size <= 1:
        roll = rng.random()
        return ("1",) if roll < 0.12 else ("0",) if roll < 0.24 else ("ap", rng.choice(atoms))
    if sugar and rng.random() < 0.08:
        op = rng.choice(("X[n]", "F[n:m]", "G[n:m]"))
        child = random_tree(rng, atoms, size - 1, sugar=sugar)
        if op == "X[n]":
            return (op, rng.randint(0, 3), child)
        return (op, rng.randint(0, 3), rng.choice((None, 0, 1, 2, 4)), child)
    if size == 2 or rng.random() < 0.35:
        return (rng.choice(UNARY_OPS), random_tree(rng, atoms, size - 1, sugar=sugar))
    left = rng.randint(1, size - 2)
    return (rng.choice(BINARY_OPS), random_tree(rng, atoms, left, sugar=sugar),
            random_tree(rng, atoms, size - 1 - left, sugar=sugar))


def spot_text(t: Tree, rng: random.Random, *, full: bool = False, top: bool = True) -> str:
    """Print a raw tree the way Spot's print_psl does (binary operands parenthesised, `X(0)`),
    with random aliases and whitespace, and with every operand parenthesised when `full` (`-p`)."""
    k = t[0]
    space = rng.choice((" ", " ", " ", "  ", "\t", "\n"))
    if k == "ap":
        text = t[1]
    elif k in ("0", "1"):
        text = rng.choice((k, k, {"0": "false", "1": "true"}[k], {"0": "FALSE", "1": "True"}[k]))
    elif k in UNARY_OPS or k in ("X[n]", "F[n:m]", "G[n:m]"):
        child = t[-1]
        inner = spot_text(child, rng, full=full, top=False)
        if child[0] in ("0", "1") or (len(child) == 3 and child[0] in BINARY_OPS) and not full:
            inner = f"({inner})"
        if k == "X[n]":
            symbol = f"X[{t[1]}]"
        elif k in ("F[n:m]", "G[n:m]"):
            symbol = f"{k[0]}[{t[1]}{rng.choice((':', '..', ','))}{'$' if t[2] is None else t[2]}]"
        else:
            symbol = rng.choice(ALIASES[k])
        text = symbol + rng.choice(("", "", space)) + inner
    else:
        left, right = (spot_text(x, rng, full=full, top=False) for x in t[1:])
        left, right = (f"({s})" if x[0] in BINARY_OPS and not full else s for s, x in zip((left, right), t[1:]))
        symbol = rng.choice(ALIASES[k])
        if symbol[0].isalpha():  # letter operators need a space before; after `)` or an atom the
            # one after U R V W M may go (scantl.ll:462-486, state not_prop: `(a)Ub` is `a U b`)
            after = space if len(symbol) > 1 or left[-1] not in "abcd)" or rng.random() < 0.7 else ""
            text = f"{left}{space}{symbol}{after}{right}"
        else:
            text = left + rng.choice((space, "")) + symbol + rng.choice((space, "")) + right
    return f"({text})" if full and not top else text


def spot_word(prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]], atoms: Sequence[str], rng: random.Random) -> str:
    """A lasso word as Spot prints one (`!a & b; cycle{a & !b}`), mentioning a random superset of
    each letter's true atoms (unmentioned atoms are false), `1` for the empty letter at times."""

    def letter(true: frozenset[str]) -> str:
        shown = [a for a in atoms if a in true or rng.random() < 0.5]
        if not shown:
            return rng.choice(("1", "true", "!" + rng.choice(list(atoms))))
        return " & ".join(a if a in true else "!" + a for a in shown)

    sep = rng.choice(("; ", ";", ";  "))
    return "".join(letter(x) + sep for x in prefix) + "cycle{" + sep.join(letter(x) for x in loop) + "}"


def test_brute_force_agrees_with_holds_on_spot_printed_formulas() -> None:
    # 4,000 raw formulas × 5 words = 20,000 (formula, word) pairs, plain `random`, fixed seed.
    rng = random.Random(2026)
    atoms = ("a", "b", "c", "d")
    pairs = 0
    for i in range(4000):
        tree = random_tree(rng, atoms, rng.randint(1, 25), sugar=i % 4 == 0)
        text = spot_text(tree, rng, full=i % 5 == 0)
        f = parse(text)
        for _ in range(5):
            prefix, loop = random_word(rng, atoms, max_prefix=3, max_loop=4)
            word = spot_word(prefix, loop, atoms, rng)
            assert parse_word(word) == (prefix, loop), word
            assert holds(f, prefix, loop) == brute_force(tree, prefix, loop), (text, word)
            pairs += 1
    assert pairs == 20000


@settings(max_examples=300, deadline=None)
@given(formulas(atoms=("a", "b")), lasso_words(atoms=("a", "b"), max_prefix=3, max_loop=3))
def test_brute_force_agrees_with_holds_on_formulas(f: Formula, word: tuple) -> None:
    assert holds(f, *word) == brute_force(_tree(f), *word)


def _tree(f: Formula) -> Tree:
    """The raw tree of an interned formula (n-ary &/| as nested binary nodes)."""
    if f.op is Op.AP:
        return ("ap", f.name)
    if f.op in (Op.TRUE, Op.FALSE):
        return ("1",) if f.op is Op.TRUE else ("0",)
    symbol = {Op.NOT: "!", Op.X: "X", Op.F: "F", Op.G: "G", Op.AND: "&", Op.OR: "|", Op.XOR: "xor",
              Op.IMPLIES: "->", Op.EQUIV: "<->", Op.U: "U", Op.R: "R", Op.W: "W", Op.M: "M"}[f.op]
    kids = [_tree(x) for x in f.args]
    out = kids[0]
    if len(kids) == 1:
        return (symbol, out)
    for k in kids[1:]:
        out = (symbol, out, k)
    return out


def test_deep_nesting_has_no_recursion_error() -> None:
    # 2,000 nested X: X^2000 a holds on cycle{a; !a} (2000 is even) and fails one step later.
    deep_x = parse("X " * 2000 + "a")
    assert holds(deep_x, [], [frozenset("a"), frozenset()])
    assert not holds(deep_x, [frozenset("a")], [frozenset("a"), frozenset()])
    # p0 U (p1 U (... U a)): holds where a holds at once, fails where every letter is empty.
    deep_u = parse("".join(f"p{i} U (" for i in range(2000)) + "a" + ")" * 2000)
    assert holds(deep_u, [], [frozenset("a")]) and not holds(deep_u, [], [frozenset()])
    for f in (deep_x, deep_u):
        assert f.depth > 2000 and parse(str(f)) is f
