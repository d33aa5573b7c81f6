"""`ltlcraft run [SPEC]`: compile the plans, co-simulate the mission, write trace and plans, report."""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import TextIO

from ltlcraft.commands.args import non_negative_int, positive_int, positive_seconds
from ltlcraft.fsutil import check_folder, write_atomic
from ltlcraft.mission.plan import plans_to_json
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import DEFAULT_SPEC, load_mission
from ltlcraft.report.data import RunData, load_run
from ltlcraft.sim.backend import BACKENDS, RunOptions
from ltlcraft.sim.backend import run as run_backend
from ltlcraft.sim.outcome import Outcome
from ltlcraft.vocab import EndReason

TRACE, PLANS, MCAP = "trace.jsonl", "plan.json", "trace.mcap"
FAILED = {EndReason.CONTACT_LOST: "the object fell: contact lost", EndReason.CRUSHED: "the object was crushed"}


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `run` subcommand."""
    p = sub.add_parser(
        "run", help="compile the plans and co-simulate the mission",
        description="Synthesize both agents' plans, then execute them in the co-simulation of two "
        "unicycles carrying one compliant object, which talk only through the forces in it. Runs "
        "until each agent completed K suffix cycles or the horizon ends; writes trace.jsonl and "
        "plan.json to DIR, prints one line per leadership leg, then builds the report.",
        epilog="Exit codes: 0 the run ended normally, 1 no plan or the object was lost/crushed, 2 bad input.")
    p.add_argument("spec", nargs="?", default=DEFAULT_SPEC, metavar="SPEC",
                   help=f"mission file (default: {DEFAULT_SPEC})")
    p.add_argument("-o", "--out", type=Path, metavar="DIR",
                   help="output folder (default: reports/<mission name>/)")
    p.add_argument("--seed", type=non_negative_int,
                   help="noise seed, a non-negative integer (default: simulation.seed)")
    p.add_argument("--cycles", type=positive_int, metavar="K",
                   help="suffix cycles each agent must complete (default: simulation.cycles)")
    p.add_argument("--duration", type=positive_seconds, metavar="T",
                   help="simulated horizon in seconds (default: simulation.duration)")
    p.add_argument("--backend", default="cosim", choices=sorted(BACKENDS), help="executor (default: cosim)")
    p.add_argument("--no-report", action="store_true", help="do not build the HTML report")
    p.add_argument("--mcap", action="store_true", help="also write the run as trace.mcap (and its topic map "
                   "trace.topics.yaml) for Foxglove and ROS 2 tools (see `ltlcraft export`; needs ltlcraft[ros])")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Exit 0 on a normal end (cycles done or horizon), 1 when the contact failed."""
    spec = Path(args.spec)
    if args.mcap:
        from ltlcraft.ros import require_rosbags

        require_rosbags()  # before the run, not after it
    mission = load_mission(spec)
    plans = synthesize(mission)
    out = check_folder(args.out if args.out is not None else default_out_dir(mission.name))
    write_atomic(out / PLANS, json.dumps(plans_to_json(str(spec), plans), indent=2) + "\n")
    duration = args.duration if args.duration is not None else mission.simulation.duration
    bar = ProgressBar(sys.stderr, duration) if sys.stderr.isatty() else None
    options = RunOptions(out / TRACE, seed=args.seed, cycles=args.cycles, duration=args.duration,
                         progress=bar, backend=args.backend)
    try:
        result = run_backend(mission, plans, options)
    finally:
        if bar is not None:
            bar.done()
    data = load_run(options.out)  # read the trace once, for the legs and the report
    print_legs(data, result, sys.stdout)
    if not args.no_report:
        make_report(data, out)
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


def make_report(data: RunData, out: Path) -> None:
    """The report hook: figures and report.html next to the trace."""
    from ltlcraft.report.build import build_report

    print(build_report(data.source, out, run=data))


class ProgressBar:
    """`[#####-----]  t = 123.4 / 900 s  legs 7` on one terminal line, redrawn in place."""

    def __init__(self, stream: TextIO, duration: float, width: int = 30) -> None:
        self.stream, self.duration, self.width = stream, duration, width

    def __call__(self, t: float, legs: int) -> None:
        """Redraw the bar for simulated time `t` and `legs` legs so far."""
        filled = min(self.width, int(self.width * t / self.duration))
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r[{bar}]  t = {t:7.1f} / {self.duration:g} s  legs {legs}")
        self.stream.flush()

    def done(self) -> None:
        """End the bar's line, so what is printed next starts on a fresh one."""
        self.stream.write("\n")
        self.stream.flush()


def _num(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def print_legs(data: RunData, result: Outcome, stream: TextIO) -> None:
    """One line per leg: leader, waypoint, service, arrival, sync error and each agent's C_i."""
    agents = sorted(data.agents)
    head = f"{'leg':>3}  {'leader':<6}  {'waypoint':<8}  {'service':<8}  {'arrival/s':>9}  {'sync err/ms':>11}"
    print(head + "".join(f"  {'C_' + a + '/s':>7}" for a in agents) + "  next", file=stream)
    for leg in data.legs:
        err = None if leg.sync_error is None else 1000.0 * leg.sync_error
        cs = "".join(f"  {_num(leg.criteria[a].value if a in leg.criteria else None, '7.2f'):>7}" for a in agents)
        print(f"{leg.index:>3}  {leg.leader:<6}  {leg.goal or '-':<8}  {leg.service or '-':<8}  "
              f"{_num(leg.arrival, '9.2f'):>9}  {_num(err, '+11.0f'):>11}{cs}  {leg.winner or '-'}", file=stream)
    print(f"end: {result.reason} at t = {result.t:.2f} s, {result.legs} legs, "
          f"{result.violations} funnel violations", file=stream)
