"""`ltlcraft cross`: differential testing of LTL translators, after Spot's `ltlcross`.

Each formula f (and !f) is translated by ltlcraft and by every `--tool`; the automata are read
back (HOA or never claim), and `logic.crosscheck` looks for a word some automaton gets wrong:
through the products P_i ⊗ N_j of all tools' automata of f and of !f, and on random lasso words,
with `lasso.holds` as the oracle. Sizes and times go out as CSV, one row per formula, negation
and tool; disagreements and tool failures go to stderr and make the exit code 1.
"""
from __future__ import annotations

import argparse
import csv
import io
import os
import random
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ltlcraft.commands.args import non_negative_int, positive_seconds
from ltlcraft.commands.translate import InputError, read_formulas
from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import check_output, write_atomic
from ltlcraft.logic.buchi import Buchi
from ltlcraft.logic.crosscheck import Finding, Translation, Word, cross_check, word_text
from ltlcraft.logic.formula import Formula, Not
from ltlcraft.logic.hoa import parse_hoa
from ltlcraft.logic.never import parse_never
from ltlcraft.logic.printers import to_lbt, to_spin
from ltlcraft.logic.randltl import random_formulas
from ltlcraft.logic.translate import translate
from ltlcraft.logic.words import LassoWord

BUILTIN = {"ltlcraft:tgba": "tgba", "ltlcraft:ba": "ba"}
_ESCAPE = re.compile(r"%(.)", re.DOTALL)
_FORMULA_ESCAPES = frozenset("fslFSL")
CSV_FIELDS = ("formula", "tool", "exit_status", "time_ms", "states", "edges", "acc_sets")


class ToolError(LtlcraftError):
    """An external tool failed on one formula (non-zero exit, unreadable output): a negative result."""

    exit_code = 1


@dataclass(frozen=True, slots=True)
class Tool:
    """A translator: built in (`form` set) or a shell command template with %-escapes."""

    name: str
    command: str = ""
    form: str | None = None


@dataclass(frozen=True, slots=True)
class ToolRun:
    """What one tool produced for one formula: the automaton (None on failure) and why not."""

    automaton: Buchi | None
    status: str  # "ok", "error" or "timeout"
    seconds: float
    reason: str = ""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `cross` subcommand."""
    p = sub.add_parser(
        "cross",
        help="cross-check ltlcraft's automata against other LTL translators",
        description="Translate each formula and its negation with ltlcraft and with every --tool, then "
        "check that the automaton of each tool for f times the automaton of each tool for !f is empty, "
        "and that every automaton agrees with the LTL semantics on random lasso words. Prints CSV "
        "(formula, tool, exit_status, time_ms, states, edges, acc_sets) with one row per formula, "
        "negation and tool; a disagreement prints the formula, the wrong tool and a witness word.",
        epilog="Tool commands (ltlcross's escapes): %%f, %%s, %%l put the formula in Spot, Spin or LBT "
        "syntax (shell-quoted), %%F, %%S, %%L name a file holding it, %%O names the file the tool "
        "writes its automaton to (HOA or never claim; without %%O its standard output is read), %%%% "
        "is a %%; a leading {NAME} names the tool. 'ltlcraft:ba' and 'ltlcraft:tgba' are built in. "
        "Exit codes: 0 all agree, 1 a disagreement or a failing tool, 2 bad input.",
    )
    p.add_argument("formula", nargs="?", metavar="FORMULA", help="LTL formula, e.g. 'G(a -> F b)'")
    p.add_argument("-F", "--file", metavar="FILE",
                   help="check each line of FILE ('-' for standard input); blank and '#' lines are skipped")
    p.add_argument("--random", type=non_negative_int, metavar="N",
                   help="also check N random formulas shaped like Spot's randltl (4 atoms, sizes 5-30)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of --random formulas and random words (0)")
    p.add_argument("--tool", "-t", action="append", default=[], metavar="CMD",
                   help="a translator to compare, e.g. '{spin}spin -f %%s > %%O' or 'ltlcraft:ba'; repeatable")
    form = p.add_mutually_exclusive_group()
    form.add_argument("--tgba", dest="form", action="store_const", const="tgba",
                      help="ltlcraft's own automata are TGBAs (default)")
    form.add_argument("--ba", dest="form", action="store_const", const="ba",
                      help="ltlcraft's own automata are state-based Büchi automata")
    p.set_defaults(form="tgba")
    p.add_argument("--exclusive", action="store_true",
                   help="letters hold exactly one atom: ltlcraft translates so, other tools' automata are "
                   "restricted to such letters, and random words have one atom per letter")
    p.add_argument("--words", type=non_negative_int, default=20, metavar="K",
                   help="random lasso words per formula checked against the LTL semantics (20)")
    p.add_argument("--timeout", type=positive_seconds, default=30.0, metavar="S",
                   help="seconds per tool run; a run that exceeds it is reported as a timeout (30)")
    p.add_argument("--csv", metavar="FILE", help="write the CSV to FILE (atomically) instead of standard output")
    p.set_defaults(func=run)


def parse_tool(spec: str) -> Tool:
    """A `--tool` argument as a `Tool`; InputError for an empty command or an unknown %-escape."""
    if spec in BUILTIN:
        return Tool(spec, form=BUILTIN[spec])
    name, command = spec, spec
    m = re.match(r"\{([^}]*)\}(.*)", spec, re.DOTALL)
    if m:
        name, command = m.group(1) or m.group(2), m.group(2)
    if not command.strip():
        raise InputError(f"--tool {spec!r}: empty command")
    escapes = set(_ESCAPE.findall(command))
    unknown = escapes - _FORMULA_ESCAPES - {"O", "%"}
    if unknown or command.replace("%%", "").endswith("%"):
        bad = "%" + (min(unknown) if unknown else "")
        raise InputError(f"--tool {spec!r}: unknown escape {bad!r} (formula: %f %s %l or files %F %S %L; "
                         "output file: %O; a percent sign: %%)")
    if not escapes & _FORMULA_ESCAPES:
        raise InputError(f"--tool {spec!r}: the command never receives the formula (use %f, %s, %l, %F, %S or %L)")
    return Tool(name, command)


def run(args: argparse.Namespace) -> int:
    """Check every formula; CSV to stdout (or --csv), findings to stderr; 1 if any."""
    tools = [Tool("ltlcraft", form=args.form), *(parse_tool(spec) for spec in args.tool)]
    if len({t.name for t in tools}) != len(tools):
        raise InputError("two tools have the same name: name them with a {NAME} prefix")
    formulas: list[Formula] = []
    if args.formula is not None or args.file is not None:
        formulas = read_formulas(args.formula, args.file)
    if args.random:
        formulas += random_formulas(args.random, args.seed)
    if not formulas:
        raise InputError("no formula: give FORMULA, -F FILE or --random N")
    if args.csv:
        check_output(args.csv, [args.file])
    rng = random.Random(args.seed)
    rows: list[dict[str, object]] = []
    problems = 0
    with tempfile.TemporaryDirectory(prefix="ltlcraft-cross-") as scratch:
        for f in formulas:
            translations = []
            for tool in tools:
                pos, neg = (_translate(tool, g, args.exclusive, args.timeout, Path(scratch)) for g in (f, Not(f)))
                rows += [_row(g, tool, out) for g, out in ((f, pos), (Not(f), neg))]
                for g, out in ((f, pos), (Not(f), neg)):
                    if out.status == "error":
                        problems += 1
                        print(f"ltlcraft cross: {tool.name} failed on {g}: {out.reason}", file=sys.stderr)
                    elif out.status == "timeout":
                        print(f"ltlcraft cross: {tool.name} timed out on {g}", file=sys.stderr)
                if pos.automaton is not None and neg.automaton is not None:
                    translations.append(Translation(tool.name, pos.automaton, neg.automaton))
            findings = cross_check(f, translations, _words(rng, f, args.words, args.exclusive),
                                   exclusive=args.exclusive)
            for finding in findings:
                problems += 1
                print(_describe(f, finding), file=sys.stderr)
    text = _csv(rows)
    if args.csv:
        write_atomic(args.csv, text)
    else:
        sys.stdout.write(text)
    print(f"ltlcraft cross: {len(formulas)} formulas, {len(tools)} tools, {problems} problems",
          file=sys.stderr)
    return 1 if problems else 0


def _translate(tool: Tool, f: Formula, exclusive: bool, timeout: float, scratch: Path) -> ToolRun:
    start = time.perf_counter()
    if tool.form is not None:
        aut = translate(f, form=tool.form, exclusive=exclusive)
        return ToolRun(aut, "ok", time.perf_counter() - start)
    try:
        return _external(tool, f, timeout, scratch, start)
    except ToolError as err:
        return ToolRun(None, "error", time.perf_counter() - start, str(err))


def _external(tool: Tool, f: Formula, timeout: float, scratch: Path, start: float) -> ToolRun:
    """Run a command template on `f` and read the automaton it writes."""
    out_file = scratch / "out"
    out_file.unlink(missing_ok=True)
    texts: dict[str, Callable[[], str]] = {"f": lambda: str(f), "s": lambda: to_spin(f), "l": lambda: to_lbt(f)}

    def expand(m: re.Match[str]) -> str:
        key = m.group(1)
        if key == "%":
            return "%"
        if key == "O":
            return shlex.quote(str(out_file))
        try:
            text = texts[key.lower()]()
        except ValueError as err:  # e.g. an atom Spin's syntax cannot name
            raise ToolError(str(err)) from None
        if key.islower():
            return shlex.quote(text)
        path = scratch / f"formula.{key}"
        path.write_text(text + "\n", encoding="utf-8")
        return shlex.quote(str(path))

    command = _ESCAPE.sub(expand, tool.command)
    proc = subprocess.Popen(command, shell=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return ToolRun(None, "timeout", time.perf_counter() - start)
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        first = stderr.decode(errors="replace").strip().splitlines()[:1] or ["no message"]
        raise ToolError(f"exit code {proc.returncode} ({first[0]})")
    uses_file = "%O" in tool.command.replace("%%", "")
    if uses_file and not out_file.exists():
        raise ToolError("the command wrote no output file (%O)")
    text = out_file.read_text(encoding="utf-8", errors="replace") if uses_file else stdout.decode(errors="replace")
    return ToolRun(_read_automaton(text, tool.name), "ok", seconds)


def _read_automaton(text: str, source: str) -> Buchi:
    """A tool's output: HOA when it starts with `HOA:`, else a never claim."""
    try:
        if text.lstrip().startswith("HOA:"):
            return parse_hoa(text, source=source)
        if re.search(r"\bnever\b", text):
            return parse_never(text, source=source)
    except LtlcraftError as err:
        raise ToolError(f"unreadable output: {err}") from None
    raise ToolError("the output is neither an HOA automaton nor a never claim")


def _words(rng: random.Random, f: Formula, count: int, exclusive: bool) -> list[Word]:
    """Random lasso words over the atoms of `f`: prefix 0-4 letters, loop 1-4 letters."""
    atoms = sorted(f.atoms())
    if exclusive and not atoms:
        return []  # no letter exists

    def letter() -> frozenset[str]:
        if exclusive:
            return frozenset({rng.choice(atoms)})
        return frozenset(a for a in atoms if rng.random() < 0.5)

    def letters(low: int) -> tuple[frozenset[str], ...]:
        return tuple(letter() for _ in range(rng.randint(low, 4)))

    return [LassoWord(letters(0), letters(1)) for _ in range(count)]


def _describe(f: Formula, finding: Finding) -> str:
    which = f"!({f})" if finding.negated else str(f)
    verdict = "accepts" if finding.accepted else "rejects"
    truth = "violates" if finding.accepted else "satisfies"
    word = word_text(finding.word, sorted(f.atoms()))
    return (f"ltlcraft cross: disagreement on {f}: {finding.tool}'s automaton of {which} {verdict} the word "
            f"{word}, which {truth} {which} (found by {finding.evidence})")


def _row(f: Formula, tool: Tool, out: ToolRun) -> dict[str, object]:
    aut = out.automaton
    return {"formula": str(f), "tool": tool.name, "exit_status": out.status,
            "time_ms": f"{out.seconds * 1000:.3f}",
            "states": "" if aut is None else aut.n_states, "edges": "" if aut is None else aut.n_edges,
            "acc_sets": "" if aut is None else aut.n_acc}


def _csv(rows: Sequence[dict[str, object]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()
