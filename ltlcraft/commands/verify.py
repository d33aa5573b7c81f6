"""`ltlcraft verify TRACE`: certify from a recorded trace what each robot provided (fit for CI)."""
from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ltlcraft.commands.args import positive_int
from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import check_output, write_atomic
from ltlcraft.mission.model import TOLERANCE_PROFILES, TOLERANCE_UNITS, Tolerances
from ltlcraft.vocab import Verdict

if TYPE_CHECKING:  # the verifier (numpy, the logic) and the XML writer are imported only when used
    import xml.etree.ElementTree as ET

    from ltlcraft.verify import AgentVerdict, Check, Lasso, VerifyResult

WORD_WIDTH = 36


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `verify` subcommand."""
    p = sub.add_parser(
        "verify",
        help="verify a recorded trace: validity, contact, protocol, LTL verdict per agent",
        description="Re-derive from a trace's samples and events whether each robot's provided "
        "services were valid and satisfy its goal, whether contact was kept and the protocol "
        "followed. Per agent the word of provided services is `violated` (no continuation "
        "satisfies the goal), `certified` (a prefix of a lasso satisfying the goal, with at least "
        "--min-cycles copies of its loop seen) or `inconclusive`.",
        epilog="Exit codes: 0 nothing violated (--strict: everything certified), 1 otherwise, "
        "2 bad input (truncated or corrupt trace or log, wrong version, spec not matching the trace, "
        "a log's topic missing or of the wrong type, unwritable --junit).",
    )
    p.add_argument("trace", metavar="TRACE", help="trace file written by `ltlcraft run` (.jsonl, .jsonl.gz or .npz), "
                   "or with --topics a robot log: a rosbag2 folder, a .mcap file or a ROS 1 .bag")
    p.add_argument("--spec", metavar="SPEC", help="mission file that must match the trace's own mission "
                   "(required for a robot log, which holds no mission)")
    p.add_argument("--topics", metavar="MAP", help="topic map (YAML) of a robot log: which topics hold the "
                   "poses, wrenches and events (needs the extra ltlcraft[ros])")
    p.add_argument("--min-cycles", type=positive_int, default=2, metavar="K",
                   help="full loop copies to observe before certifying (default 2)")
    p.add_argument("--infer", action="store_true",
                   help="judge each word on the shortest lasso that explains it, not on the recorded plan")
    p.add_argument("--strict", action="store_true", help="exit 1 unless every agent is certified and every "
                   "check passed (a check whose data is not recorded is `not checked`, a failure here)")
    p.add_argument("--allow-unchecked", action="append", default=[], metavar="CHECK",
                   help="with --strict, let CHECK (a check name, or a prefix such as `contact`) be not "
                   "checked; repeatable")
    p.add_argument("--json", action="store_true", help="print the full result as JSON instead of tables")
    p.add_argument("--profile", choices=sorted(TOLERANCE_PROFILES),
                   help="start from these tolerances instead of the mission's `verify:` section "
                   "(real-log: localisation noise and timestamp jitter of robot logs; the default with --topics)")
    p.add_argument("--tolerance", action="append", type=_tolerance, default=[], metavar="KEY=VALUE",
                   help="set one tolerance of the physical checks (repeatable); keys: "
                   + ", ".join(f"{k} ({u})" if u else k for k, u in TOLERANCE_UNITS.items()))
    p.add_argument("--junit", metavar="FILE", help="also write a JUnit XML report (one case per agent per "
                   "check; atomically, missing folders are created)")
    p.set_defaults(func=run)


def _tolerance(text: str) -> tuple[str, float]:
    """`KEY=VALUE` with KEY a field of `Tolerances` and VALUE a finite number >= 0."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or key not in TOLERANCE_UNITS:
        known = ", ".join(TOLERANCE_UNITS)
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE with KEY one of {known}, got {text!r}")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and number >= 0):
        raise argparse.ArgumentTypeError(f"tolerance {key}: expected a number >= 0, got {value!r}")
    return key, number


def tolerances(base: Tolerances, profile: str | None, overrides: Sequence[tuple[str, float]]) -> Tolerances:
    """The tolerances to apply: `base` (the mission's) or the named profile, then each override."""
    start = TOLERANCE_PROFILES[profile] if profile else base
    return dataclasses.replace(start, **dict(overrides))


def run(args: argparse.Namespace) -> int:
    """Verify, print, optionally write JUnit; the exit code is the verdict."""
    from ltlcraft.heap import reuse_freed_memory
    from ltlcraft.trace import read_trace
    from ltlcraft.verify import allowed, verify_trace
    from ltlcraft.vocab import CheckName

    reuse_freed_memory()   # the checks' temporaries: reused, not faulted in afresh (see ltlcraft.heap)

    if args.junit:
        check_output(args.junit, [args.trace, args.spec, args.topics])
    for name in args.allow_unchecked:  # before any work: a typo must not pass silently
        if not any(allowed(c, [name]) for c in CheckName):
            raise LtlcraftError(f"--allow-unchecked {name}: no such check; the checks are {', '.join(CheckName)}")
    if args.topics and not args.spec:
        raise LtlcraftError("a robot log holds no mission: give the mission file with --spec SPEC")
    if not args.spec:
        print("ltlcraft verify: warning: no --spec: the mission, its limits, tolerances and goals are the "
              "trace header's own; give the mission file with --spec to judge the trace independently of it",
              file=sys.stderr)
    mission = None
    if args.spec:   # (the YAML loader only when a spec is given: it is a tenth of a second of imports)
        from ltlcraft.mission.spec import load_mission

        mission = load_mission(args.spec)
    if args.topics and mission is not None:
        from ltlcraft.ros.log import log_trace
        from ltlcraft.ros.topics import load_topic_map

        trace = log_trace(args.trace, load_topic_map(args.topics, mission), mission)
    else:
        trace = read_trace(args.trace)
    # A robot log's values are measurements (noisy poses, a sensed wrench): it starts from the
    # real-log profile; a trace from the mission's `verify:` tolerances.
    profile = args.profile or ("real-log" if args.topics else None)
    tol = tolerances((mission or trace.header.mission).verify, profile, args.tolerance)
    result = verify_trace(trace, mission, min_cycles=args.min_cycles, infer=args.infer, tolerances=tol)
    if args.junit:
        write_junit(result, Path(args.junit), strict=args.strict, unchecked=args.allow_unchecked)
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(render(result, strict=args.strict, unchecked=args.allow_unchecked))
    return result.exit_code(args.strict, args.allow_unchecked)


# ------------------------------------------------------------------------------------------------
# Text
# ------------------------------------------------------------------------------------------------

def _shorten(items: Sequence[str], width: int = WORD_WIDTH) -> str:
    """Space-joined items, cut to `width` characters with a count of what was left out."""
    text = " ".join(items)
    if len(text) <= width:
        return text or "ε"
    shown: list[str] = []
    for item in items:
        if len(" ".join([*shown, item])) > width - 12:
            break
        shown.append(item)
    return f"{' '.join(shown)} … (+{len(items) - len(shown)})"


def lasso_text(lasso: Lasso | None) -> str:
    """`u (v)^ω`, or `-` when there is no lasso."""
    if lasso is None:
        return "-"
    u, v = lasso.prefix, lasso.loop
    return f"{_shorten(u, WORD_WIDTH // 2) + ' ' if u else ''}({_shorten(v, WORD_WIDTH // 2)})^ω"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Left-aligned columns; the last column is not padded."""
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header) - 1)]
    return "\n".join("  ".join([*(c.ljust(w) for c, w in zip(r, widths, strict=False)), r[-1]]).rstrip()
                     for r in (header, *rows))


def _time(t: float | None) -> str:
    return "" if t is None else f"{t:.3f}"


def _agent_row(a: AgentVerdict) -> list[str]:
    return [a.agent, a.verdict, _shorten(a.word), f"{lasso_text(a.lasso)}", a.reason]


def _number(v: float | None, unit: str = "") -> str:
    return "" if v is None else f"{v:.4g}{' ' + unit if unit else ''}"


def _check_row(c: Check) -> list[str]:
    result = "not checked" if c.ok is None else "ok" if c.ok else "FAIL"
    tol = "" if c.tolerance is None else f"+{c.tolerance:g}"
    return [c.name, c.agent or "run", result, str(c.count), _time(c.first), _time(c.last),
            _number(c.worst), _number(c.limit, c.unit), tol, c.detail]


def tolerance_text(tol: Tolerances) -> str:
    """`key=value unit` for every tolerance, in declaration order."""
    return ", ".join(f"{f.name}={getattr(tol, f.name):g} {TOLERANCE_UNITS[f.name]}" for f in dataclasses.fields(tol))


def header_text(result: VerifyResult) -> str:
    """What the trace's header itself widens or leaves out (empty when it states neither), as
    lines to print after the tolerances: these come from the trace, not from the checker."""
    lines = []
    if result.position_tolerance:
        lines.append(f"\nheader position_tolerance: {result.position_tolerance:g} m (widens every region in validity)")
    if result.unrecorded:
        lines.append(f"\nheader unrecorded: {', '.join(result.unrecorded)} (the checks needing them are not checked)")
    return "".join(lines)


def render(result: VerifyResult, strict: bool = False, unchecked: Sequence[str] = ()) -> str:
    """The human report: a line on the trace, the agents' verdicts, the checks, the outcome
    (`unchecked`: the checks --strict lets be not checked)."""
    t0, t1 = result.span
    head = (f"trace {result.trace}: mission {result.mission}, {result.samples} samples, {result.events} events, "
            f"t = {t0:.3f}–{t1:.3f} s, ended: {result.end_reason or '?'}")
    lasso = "lasso (inferred)" if result.infer else "lasso (plan)"
    agents = _table(["agent", "verdict", "word", lasso, "evidence"], [_agent_row(a) for a in result.agents])
    checks = _table(["check", "scope", "result", "count", "first s", "last s", "worst", "limit", "tol", "detail"],
                    [_check_row(c) for c in result.checks])
    tolerances = f"tolerances: {tolerance_text(result.tolerances)}" + header_text(result)
    return f"{head}\n\n{agents}\n\n{tolerances}\n{checks}\n\n{summary(result, strict, unchecked)}"


def summary(result: VerifyResult, strict: bool = False, unchecked: Sequence[str] = (), named: bool = False) -> str:
    """`n of m agents certified (min cycles k), f of c checks failed[, u not checked]: PASS|FAIL`
    (`unchecked`: the checks --strict lets be not checked), with `named` the failed checks' names."""
    n_cert = sum(a.verdict is Verdict.CERTIFIED for a in result.agents)
    failed = [c for c in result.checks if c.ok is False]
    n_unchecked = sum(c.ok is None for c in result.checks)
    code = result.exit_code(strict, unchecked)
    names = ", ".join(f"{c.name} ({c.agent or 'run'})" for c in failed)
    return (f"{n_cert} of {len(result.agents)} agents certified (min cycles {result.min_cycles}), "
            f"{len(failed)} of {len(result.checks)} checks failed"
            f"{f', {n_unchecked} not checked' if n_unchecked else ''}"
            f"{' (strict)' if strict else ''}: {'PASS' if code == 0 else 'FAIL'}"
            f"{f' ({names})' if named and failed else ''}")


# ------------------------------------------------------------------------------------------------
# JUnit XML
# ------------------------------------------------------------------------------------------------

def junit_tree(result: VerifyResult, strict: bool = False, unchecked: Sequence[str] = ()) -> ET.ElementTree:
    """One <testcase> per agent per check (classname MISSION.AGENT, run-level checks under
    MISSION.run) plus an `ltl` case per agent; inconclusive and not checked are skipped, or a
    failure with strict (not checked: unless `unchecked` allows it)."""
    import xml.etree.ElementTree as ET

    from ltlcraft.verify import allowed

    suite = ET.Element("testsuite", name=f"ltlcraft verify {result.mission}")
    props = ET.SubElement(suite, "properties")
    for key in ("trace", "min_cycles", "infer"):
        ET.SubElement(props, "property", name=key, value=str(getattr(result, key)))
    failures = skipped = 0
    groups: list[tuple[str | None, AgentVerdict | None]] = [(a.agent, a) for a in result.agents]
    for scope, verdict in [*groups, (None, None)]:
        classname = f"{result.mission}.{scope or 'run'}"
        if verdict is not None:
            case = ET.SubElement(suite, "testcase", classname=classname, name="ltl", time="0")
            text = f"word: {' '.join(verdict.word) or 'ε'}\nlasso: {lasso_text(verdict.lasso)}\n{verdict.reason}"
            if verdict.verdict is Verdict.VIOLATED or (strict and verdict.verdict is Verdict.INCONCLUSIVE):
                failures += 1
                ET.SubElement(case, "failure", message=f"{verdict.verdict}: {verdict.reason}",
                              type=verdict.verdict).text = text
            elif verdict.verdict is Verdict.INCONCLUSIVE:
                skipped += 1
                ET.SubElement(case, "skipped", message=f"inconclusive: {verdict.reason}")
            else:
                ET.SubElement(case, "system-out").text = text
        for c in result.checks:
            if c.agent != scope:
                continue
            case = ET.SubElement(suite, "testcase", classname=classname, name=c.name, time="0")
            if c.ok is None and (not strict or allowed(c.name, unchecked)):
                skipped += 1
                ET.SubElement(case, "skipped", message=f"not checked: {c.detail}")
            elif c.ok is None:
                failures += 1
                ET.SubElement(case, "failure", message=f"not checked (--strict): {c.detail}",
                              type="not_checked").text = c.detail
            elif not c.ok:
                failures += 1
                where = f"{c.count} violation(s), t = {_time(c.first)}–{_time(c.last)} s"
                ET.SubElement(case, "failure", message=c.detail, type="check").text = f"{where}\n{c.detail}"
    suite.set("tests", str(len(result.agents) + len(result.checks)))
    suite.set("failures", str(failures))
    suite.set("errors", "0")
    suite.set("skipped", str(skipped))
    root = ET.Element("testsuites", name="ltlcraft verify", tests=suite.get("tests", "0"),
                      failures=str(failures), errors="0", skipped=str(skipped))
    root.append(suite)
    ET.indent(root)
    return ET.ElementTree(root)


def write_junit(result: VerifyResult, path: Path, strict: bool = False, unchecked: Sequence[str] = ()) -> None:
    """Write the JUnit report atomically: complete or absent, never partial."""
    buf = io.BytesIO()
    junit_tree(result, strict, unchecked).write(buf, encoding="utf-8", xml_declaration=True)
    write_atomic(path, buf.getvalue())
