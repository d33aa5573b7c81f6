"""`ltlcraft run [SPEC]`: compile the plans, co-simulate the mission, write trace and plans, report."""
from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TextIO

import numpy as np

from ltlcraft.commands.args import (
    engine_argument,
    non_negative_int,
    note_compile,
    positive_int,
    positive_seconds,
)
from ltlcraft.commands.verify import summary
from ltlcraft.fsutil import check_folder, write_atomic
from ltlcraft.mission.examples import DEFAULT_SPEC, mission_file
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan, plans_to_json
from ltlcraft.mission.spec import load_mission
from ltlcraft.nesting import synthesized
from ltlcraft.report.data import Leg, RunData, extract_legs, run_data, violation_count
from ltlcraft.sim.backend import BACKENDS, RunOptions
from ltlcraft.sim.backend import run as run_backend
from ltlcraft.sim.outcome import Outcome
from ltlcraft.sweep.measure import DEADLOCK_AFTER, deadlock_horizon
from ltlcraft.trace import Event, Lead, Provide, read_trace
from ltlcraft.verify import VerifyResult, verify_trace
from ltlcraft.vocab import EndReason

PLANS, MCAP = "plan.json", "trace.mcap"
#: The trace's file name in the output folder for each --trace-format.
TRACES = {"jsonl": "trace.jsonl", "jsonl.gz": "trace.jsonl.gz", "npz": "trace.npz"}
TRACE = TRACES["jsonl"]
FAILED = {EndReason.CONTACT_LOST: "the object fell: contact lost", EndReason.CRUSHED: "the object was crushed"}


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `run` subcommand."""
    p = sub.add_parser(
        "run", help="compile the plans and co-simulate the mission",
        description="Synthesize both agents' plans, then execute them in the co-simulation of two "
        "unicycles carrying one compliant object, which talk only through the forces in it. Runs "
        "until each agent completed K suffix cycles or the horizon ends; writes trace.jsonl and "
        "plan.json to DIR, prints one line per leadership leg and the verifier's summary (verified from "
        "the trace in memory, with the mission's verify: tolerances and K as --min-cycles), then builds "
        "the report.",
        epilog="Exit codes: 0 the run ended normally, 1 no plan or the object was lost/crushed, 2 bad input.")
    p.add_argument("spec", nargs="?", metavar="SPEC",
                   help=f"mission file (default: {DEFAULT_SPEC} here, else the packaged paper example)")
    p.add_argument("-o", "--out", type=Path, metavar="DIR",
                   help="output folder (default: reports/<mission name>/)")
    p.add_argument("--seed", type=non_negative_int,
                   help="noise seed, a non-negative integer (default: simulation.seed)")
    p.add_argument("--cycles", type=positive_int, metavar="K",
                   help="suffix cycles each agent must complete (default: simulation.cycles)")
    p.add_argument("--duration", type=positive_seconds, metavar="T",
                   help="simulated horizon in seconds (default: simulation.duration)")
    p.add_argument("--backend", default="cosim", choices=sorted(BACKENDS), help="executor (default: cosim)")
    engine_argument(p)
    p.add_argument("--trace-format", choices=sorted(TRACES), default="jsonl",
                   help="trace.jsonl (default, the interchange format), trace.jsonl.gz, or trace.npz "
                   "(columnar: read many times faster; `ltlcraft convert` converts between them)")
    p.add_argument("--no-report", action="store_true", help="do not build the HTML report")
    p.add_argument("--mcap", action="store_true", help="also write the run as trace.mcap (and its topic map "
                   "trace.topics.yaml) for Foxglove and ROS 2 tools (see `ltlcraft export`; needs ltlcraft[ros])")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Exit 0 on a normal end (cycles done or horizon), 1 when the contact failed."""
    if args.mcap:
        from ltlcraft.ros import require_rosbags

        require_rosbags()  # before the run, not after it
    spec = mission_file(args.spec, "run", fallback=True)
    mission = load_mission(spec)
    plans = synthesized(mission)
    out = check_folder(args.out if args.out is not None else default_out_dir(mission.name))
    write_atomic(out / PLANS, json.dumps(plans_to_json(str(spec), plans), indent=2) + "\n")
    duration = args.duration if args.duration is not None else mission.simulation.duration
    cycles = args.cycles if args.cycles is not None else mission.simulation.cycles
    tty = sys.stderr.isatty()
    bar = ProgressBar(sys.stderr, duration, legs_needed(plans, cycles)) if tty else None
    live = LiveLegs(mission, sys.stdout, bar)
    if args.engine == "fast":
        note_compile(args.engine)
    trace_path = out / TRACES[args.trace_format]
    options = RunOptions(trace_path, seed=args.seed, cycles=args.cycles,
                         duration=args.duration, progress=bar, backend=args.backend, on_event=live, keep=True,
                         engine=args.engine)
    try:
        result = run_backend(mission, plans, options)
    finally:
        if bar is not None:
            bar.clear()
    # The trace as written, from memory: legs, verification and report share it (no reading back).
    trace = result.trace if result.trace is not None else read_trace(trace_path)
    data = run_data(trace)
    live.finish(data, result)
    stalled = stall_note(data, result, deadlock_horizon(mission, plans))
    if stalled:
        print(f"ltlcraft run: {stalled}", file=sys.stderr)
    verdict = verify_trace(trace, min_cycles=cycles)
    print(f"verify: {summary(verdict, named=True)}", file=sys.stdout)
    if not args.no_report:
        make_report(data, out, verdict, FigureProgress(sys.stderr) if tty else None)
    if args.mcap:
        from ltlcraft.ros.export import export_run

        print("wrote {} and its topic map {}".format(*export_run(data.trace, out / MCAP)))
    if result.reason in FAILED:
        print(f"ltlcraft run: {FAILED[result.reason]} at t = {result.t:.3f} s", file=sys.stderr)
        return 1
    return 0


def default_out_dir(name: str) -> Path:
    """`reports/<mission name>/` (made safe as a folder name), where `ltlcraft report` writes too."""
    return Path("reports") / (re.sub(r"[^\w.-]+", "_", name).strip("._") or "mission")


def make_report(data: RunData, out: Path, verdict: VerifyResult | None = None,
                progress: FigureProgress | None = None) -> None:
    """The report hook: figures and report.html next to the trace (showing `verdict` if given),
    with a line per figure drawn."""
    from ltlcraft.report.build import build_report

    try:
        page = build_report(data.source, out, run=data, verify_result=verdict, progress=progress)
    finally:
        if progress is not None:
            progress.clear()
    print(page)


def legs_needed(plans: Mapping[str, Plan], cycles: int) -> int:
    """Arrivals until every agent has done its prefix and `cycles` suffix cycles: each arrival
    provides one waypoint of one plan, so this is the run's real end when nothing goes wrong."""
    return sum(len(p.prefix) + cycles * len(p.suffix) for p in plans.values())


class ProgressBar:
    """`[#####-----]  leg 7/25  t = 123.4 s (horizon 900 s)` on one terminal line, redrawn in place:
    the bar fills toward whichever end comes first, the legs the cycles need or the horizon."""

    def __init__(self, stream: TextIO, duration: float, legs: int, width: int = 30) -> None:
        self.stream, self.duration, self.legs, self.width = stream, duration, max(1, legs), width
        self.line = ""

    def __call__(self, t: float, legs: int) -> None:
        """Redraw the bar for simulated time `t` and `legs` arrivals so far."""
        done = min(1.0, max(t / self.duration, legs / self.legs))
        filled = int(self.width * done)
        self.line = (f"[{'#' * filled}{'-' * (self.width - filled)}] {100 * done:3.0f} %  leg {legs}/{self.legs}  "
                     f"t = {t:6.1f} s (horizon {self.duration:g} s)")
        self.redraw()

    def redraw(self) -> None:
        """Show the current line again (after something else was printed)."""
        if self.line:
            self.stream.write("\r\033[K" + self.line)
            self.stream.flush()

    def clear(self) -> None:
        """Erase the bar, so the terminal shows only what was printed."""
        self.stream.write("\r\033[K")
        self.stream.flush()


class FigureProgress:
    """`drawing sync.png (3/5) …` on one terminal line while the report is drawn, then erased."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def __call__(self, file: str, done: int, total: int) -> None:
        """Say which figure is being drawn."""
        self.stream.write(f"\r\033[Kdrawing the report: {file} ({done + 1}/{total}) …")
        self.stream.flush()

    def clear(self) -> None:
        """Erase the line."""
        self.stream.write("\r\033[K")
        self.stream.flush()


class LiveLegs:
    """Prints each leg's line as soon as the leg is over (the next leader's `lead` event), from the
    events the backend reports as they happen, cut into legs by the report's own `extract_legs`;
    `finish` prints the rest from the trace and the end line."""

    def __init__(self, mission: Mission, stream: TextIO, bar: ProgressBar | None) -> None:
        self.agents = sorted(a.name for a in mission.agents)
        self.first = next(a.name for a in mission.agents if a.leader)
        self.stream, self.bar = stream, bar
        self.events: list[Event] = []
        self.printed = 0

    def __call__(self, event: Event) -> None:
        """Hear one event; a `lead` ends the leg before it, whose line is printed now."""
        self.events.append(event)
        if isinstance(event, Lead):
            legs = extract_legs(self.events, np.array([0.0, event.t]), self.first)
            self._print(legs[:-1])

    def _print(self, legs: tuple[Leg, ...]) -> None:
        fresh = legs[self.printed:]
        if not fresh:
            return
        if self.bar is not None:
            self.bar.clear()
        if self.printed == 0:
            print(leg_header(self.agents), file=self.stream)
        for leg in fresh:
            print(leg_line(leg, self.agents), file=self.stream, flush=True)
        self.printed += len(fresh)
        if self.bar is not None:
            self.bar.redraw()

    def finish(self, data: RunData, result: Outcome) -> None:
        """The legs not printed yet (as the trace has them) and how the run ended."""
        self._print(data.legs)
        print(f"end: {result.reason} at t = {result.t:.2f} s, {result.legs} legs, "
              f"{violation_count(data)} funnel violations (trace samples; as `ltlcraft verify` counts them)",
              file=self.stream)


def stall_note(data: RunData, result: Outcome, after: float = DEADLOCK_AFTER) -> str | None:
    """When the horizon ended a run in which nothing was provided for `after` s or more (the
    mission's deadlock horizon, `sweep.measure.deadlock_horizon`), the sentence that says so
    (None otherwise)."""
    if result.reason is not EndReason.DURATION:
        return None
    provides = [e.t for e in data.events if isinstance(e, Provide)]
    since = provides[-1] if provides else float(data.t[0])
    gap = result.t - since
    if gap < after:
        return None
    what = f"since t = {since:.1f} s" if provides else "in the whole run"
    return (f"the horizon ({result.t:g} s) ended the run before the cycles were done, and no service was "
            f"provided {what} ({gap:.0f} s): the robots look stuck (see the report's timeline)")


def _num(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def leg_header(agents: list[str]) -> str:
    """The column heads of the legs table."""
    head = f"{'leg':>3}  {'leader':<6}  {'waypoint':<8}  {'service':<8}  {'arrival/s':>9}  {'sync err/ms':>11}"
    return head + "".join(f"  {'C_' + a + '/s':>7}" for a in agents) + "  next"


def leg_line(leg: Leg, agents: list[str]) -> str:
    """One leg: leader, waypoint, service, arrival, sync error and each agent's C_i."""
    err = None if leg.sync_error is None else 1000.0 * leg.sync_error
    cs = "".join(f"  {_num(leg.criteria[a].value if a in leg.criteria else None, '7.2f'):>7}" for a in agents)
    return (f"{leg.index:>3}  {leg.leader:<6}  {leg.goal or '-':<8}  {leg.service or '-':<8}  "
            f"{_num(leg.arrival, '9.2f'):>9}  {_num(err, '+11.0f'):>11}{cs}  {leg.winner or '-'}")
