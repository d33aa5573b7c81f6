"""`ltlcraft eval FORMULA --word WORD`: decide whether a lasso word satisfies an LTL formula."""
from __future__ import annotations

import argparse

from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse, parse_word


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `eval` subcommand."""
    p = sub.add_parser(
        "eval",
        help="evaluate an LTL formula on an ultimately periodic word",
        description="Print `true` if the infinite word prefix·cycle^ω satisfies FORMULA, else `false`. "
        "FORMULA uses Spot's syntax (Spin's is accepted too); WORD uses Spot's word syntax: "
        "letters separated by ';', the repeated part in cycle{...}, each letter a Boolean formula "
        "that fixes every atom it mentions, usually a conjunction of literals such as 'a & !b' or "
        "'1' (atoms a letter does not mention are false), e.g. 'a & !b; b; cycle{a; c}'.",
        epilog="Exit codes: 0 the word satisfies the formula, 1 it does not, 2 bad formula or word.",
    )
    p.add_argument("formula", metavar="FORMULA", help="LTL formula, e.g. 'G(a -> F b)'")
    p.add_argument("--word", "-w", required=True, metavar="WORD", help="lasso word, e.g. 'a; cycle{b; !b}'")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Exit 0 when the word satisfies the formula, 1 when it does not."""
    formula = parse(args.formula)
    prefix, loop = parse_word(args.word)
    verdict = holds(formula, prefix, loop)
    print("true" if verdict else "false")
    return 0 if verdict else 1
