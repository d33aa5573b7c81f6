"""`ltlcraft translate`: LTL formulas to Büchi automata, printed as HOA, a never claim, DOT or statistics."""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ltlcraft.errors import LtlcraftError
from ltlcraft.logic.buchi import Buchi
from ltlcraft.logic.dot import to_dot
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.hoa import to_hoa
from ltlcraft.logic.never import to_never
from ltlcraft.logic.parse import parse
from ltlcraft.nesting import translated

_WRITERS: dict[str, Callable[[Buchi], str]] = {"hoa": to_hoa, "never": to_never, "dot": to_dot}


class InputError(LtlcraftError):
    """No formula was given, or the formula file cannot be read."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `translate` subcommand."""
    p = sub.add_parser(
        "translate",
        help="translate LTL formulas to Büchi automata",
        description="Translate each LTL formula (Spot syntax; Spin's is accepted too) to a transition-based "
        "generalized Büchi automaton (default) or a state-based Büchi automaton, and print it. "
        "All formulas are read before anything is printed, so a bad line leaves no partial output.",
        epilog="Exit codes: 0 success, 2 bad formula, unreadable file or missing input.",
    )
    p.add_argument("formula", nargs="?", metavar="FORMULA", help="LTL formula, e.g. 'G(a -> F b)'")
    p.add_argument(
        "-F", "--file", metavar="FILE",
        help="translate each line of FILE ('-' for standard input); blank lines and lines starting "
        "with '#' are skipped; errors name FILE:line:column",
    )
    form = p.add_mutually_exclusive_group()
    form.add_argument("--tgba", dest="form", action="store_const", const="tgba",
                      help="transition-based generalized Büchi automaton (default)")
    form.add_argument("--ba", dest="form", action="store_const", const="ba",
                      help="state-based Büchi automaton (degeneralised)")
    p.set_defaults(form="tgba")
    p.add_argument("--exclusive", action="store_true",
                   help="letters hold exactly one atom (a robot provides one service per step)")
    p.add_argument(
        "--format", choices=("hoa", "never", "dot", "stats"), default="hoa",
        help="hoa: HOA v1 (default); never: Spin never claim, which implies --ba (a TGBA is "
        "degeneralised automatically); dot: Graphviz; stats: one JSON object per formula with "
        "formula, states, edges, acceptance_sets, time_ms",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print one automaton (or statistics line) per formula, in input order."""
    formulas = read_located(args.formula, args.file)
    form = "ba" if args.format == "never" else args.form
    chunks = []
    for where, f in formulas:
        start = time.perf_counter()
        aut = translated(f, where, form=form, exclusive=args.exclusive)
        elapsed_ms = (time.perf_counter() - start) * 1000
        if args.format == "stats":
            stats = {"formula": str(f), "states": aut.n_states, "edges": aut.n_edges,
                     "acceptance_sets": aut.n_acc, "time_ms": round(elapsed_ms, 3)}
            chunks.append(json.dumps(stats) + "\n")
        else:
            chunks.append(_WRITERS[args.format](aut))
    sys.stdout.write("".join(chunks))
    return 0


def read_formulas(formula: str | None, file: str | None) -> list[Formula]:
    """FORMULA first, then the formulas of FILE; all parsed before any is translated."""
    return [f for _, f in read_located(formula, file)]


def read_located(formula: str | None, file: str | None) -> list[tuple[str, Formula]]:
    """`read_formulas`, each with where it came from: FORMULA, or FILE:line."""
    if formula is None and file is None:
        raise InputError("no formula: give FORMULA or -F FILE")
    out = [] if formula is None else [("FORMULA", parse(formula))]
    if file is not None:
        text = _read(file)
        for number, line in enumerate(text.splitlines(), start=1):
            if line.strip() and not line.lstrip().startswith("#"):
                out.append((f"{file}:{number}", parse(line, source=file, line_offset=number - 1)))
    return out


def _read(file: str) -> str:
    if file == "-":
        return sys.stdin.read()
    try:
        return Path(file).read_text(encoding="utf-8-sig")  # a BOM some editors add is not text
    except OSError as err:
        raise InputError(f"cannot read {file}: {err.strerror or err}") from err
    except UnicodeDecodeError as err:
        raise InputError(f"cannot read {file}: not UTF-8 text") from err
