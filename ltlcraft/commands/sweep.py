"""`ltlcraft sweep`: Monte Carlo over noise, parameters and faults, each run simulated and verified."""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from ltlcraft.commands.args import (
    engine_argument,
    non_negative_int,
    note_compile,
    positive_int,
    positive_seconds,
)
from ltlcraft.commands.run import default_out_dir
from ltlcraft.fsutil import check_writable
from ltlcraft.mission.examples import DEFAULT_SPEC, mission_file
from ltlcraft.mission.model import Mission
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import warm
from ltlcraft.sim.faults import KINDS, Fault, parse_fault
from ltlcraft.sweep.engine import (
    Task,
    default_workers,
    plans_for,
    run_mission,
    run_task,
    run_tasks,
)
from ltlcraft.sweep.measure import DEADLOCK_AFTER, deadlock_horizon
from ltlcraft.sweep.params import (
    SCALES,
    Range,
    SweepError,
    check_unique,
    parse_vary,
    run_seed,
    tunable_keys,
)
from ltlcraft.sweep.progress import SweepProgress
from ltlcraft.sweep.summary import RunRecord, format_table, summarize, write_json

CHECKPOINT = 60.0  # s between rewrites of summary.json while a sweep runs


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `sweep` subcommand."""
    p = sub.add_parser(
        "sweep",
        help="Monte Carlo runs over noise, parameters and faults, each verified",
        description="Run the mission N times, run i with the seed SeedSequence(SEED).spawn(N)[i]; "
        "each --vary parameter is drawn uniformly from its range and each --fault drawn from that "
        "same seed, so any run replays alone (--replay i). Each run is verified; the summary table "
        "goes to stdout, summary.json and success.png to DIR.",
        epilog="Exit codes: 0 the sweep ran (with --strict: and every run succeeded), "
        "1 a run failed under --strict or no plan exists, 2 bad input.",
    )
    p.add_argument("spec", nargs="?", metavar="SPEC",
                   help=f"mission file (default: {DEFAULT_SPEC} here, else the packaged paper example)")
    p.add_argument("--runs", type=positive_int, default=20, metavar="N", help="number of runs (default 20)")
    p.add_argument("--seed", type=non_negative_int, default=None, metavar="S",
                   help="sweep seed (default: the spec's simulation.seed)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=LOW:HIGH",
                   help="draw KEY uniformly from [LOW, HIGH] per run, e.g. simulation.noise.scale=1:3, "
                   "object.stiffness=150:350, protocol.w2=1:4 (repeatable; --list-keys shows all)")
    p.add_argument("--fault", action="append", default=[], metavar="KIND[:P=V,...]",
                   help=f"inject a fault in every run: {', '.join(KINDS)}, e.g. bias:force=0.3 or "
                   "delay:agent=G,delay=0.02 (repeatable)")
    engine_argument(p)
    p.add_argument("--workers", type=positive_int, default=None, metavar="W",
                   help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask cluster, e.g. tcp://host:8786 (pip install 'ltlcraft[dask]')")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output folder (default reports/<mission name>/sweep)")
    p.add_argument("--duration", type=positive_seconds, metavar="T",
                   help="simulated horizon per run, s (default: spec)")
    p.add_argument("--cycles", type=positive_int, metavar="K", help="suffix cycles to complete per run (default: spec)")
    p.add_argument("--deadlock-after", type=positive_seconds, default=None, metavar="T",
                   help="a run with no provide event for T s is a deadlock (default: the longest gap a "
                        f"working protocol can leave in this mission, one leg and its election, at least "
                        f"{DEADLOCK_AFTER:g} s; summary.json records it)")
    p.add_argument("--replay", type=non_negative_int, metavar="I",
                   help="run only run I of this sweep (same other options), keep its trace in DIR")
    p.add_argument("--strict", action="store_true", help="exit 1 unless every run succeeded")
    p.add_argument("--list-keys", action="store_true", help="print the keys --vary accepts and exit")
    p.set_defaults(func=run)


def _base_mission(args: argparse.Namespace) -> Mission:
    mission = load_mission(args.spec)
    sim = mission.simulation
    if args.duration is not None:
        sim = replace(sim, duration=args.duration)
    if args.cycles is not None:
        sim = replace(sim, cycles=args.cycles)
    return replace(mission, simulation=sim)


def replay_command(args: argparse.Namespace, seed: int) -> str:
    """The command that re-runs run `{index}` of this sweep alone (a template for str.format). It
    names --runs: without it a replay of run 20 or later was refused (the default is 20 runs)."""
    words = ["ltlcraft", "sweep", args.spec, "--runs", str(args.runs), "--seed", str(seed)]
    words += [w for v in args.vary for w in ("--vary", v)]
    words += [w for f in args.fault for w in ("--fault", f)]
    for flag, value in (("--duration", args.duration), ("--cycles", args.cycles)):
        if value is not None:
            words += [flag, f"{value:g}"]
    if args.deadlock_after is not None:
        words += ["--deadlock-after", f"{args.deadlock_after:g}"]
    if args.out is not None:
        words += ["--out", str(args.out)]
    return shlex.join(words).replace("{", "{{").replace("}", "}}") + " --replay {index}"


def rerun_command(args: argparse.Namespace) -> str | None:
    """`ltlcraft run SPEC --seed {seed} ...`, which reproduces a run when nothing is drawn or injected."""
    if args.vary or args.fault:
        return None
    words = ["ltlcraft", "run", args.spec]
    for flag, value in (("--duration", args.duration), ("--cycles", args.cycles)):
        if value is not None:
            words += [flag, f"{value:g}"]
    return shlex.join(words).replace("{", "{{").replace("}", "}}") + " --seed {seed}"


def run(args: argparse.Namespace) -> int:
    """List the keys, replay one run, or run the whole sweep; exit 1 under --strict when a run failed."""
    if args.list_keys:
        scaled = {k: f"factor on {', '.join(v)}" for k, v in SCALES.items()}
        for key, tp in tunable_keys().items():
            print(f"{key:<34} {scaled.get(key, tp.__name__)}")
        return 0
    if args.replay is not None and args.replay >= args.runs:
        raise SweepError(f"--replay {args.replay}: this sweep has runs 0-{args.runs - 1} (--runs {args.runs})")
    ranges = tuple(parse_vary(v) for v in args.vary)
    check_unique(ranges)
    faults = tuple(parse_fault(f) for f in args.fault)
    args.spec = str(mission_file(args.spec, "sweep", fallback=True))  # the replay lines name the file used
    mission = _base_mission(args)
    seed = mission.simulation.seed if args.seed is None else args.seed
    out = args.out if args.out is not None else default_out_dir(mission.name) / "sweep"
    check_writable(out)  # before any run, not after an hour of them
    plans = plans_for(mission, mission)  # fail fast on an unsatisfiable goal (exit 1) before any run starts
    horizon = args.deadlock_after if args.deadlock_after is not None else round(deadlock_horizon(mission, plans), 1)
    # Check the requests against this mission once (unknown fault agent, bad override) with run 0.
    run_mission(Task(mission, 0, run_seed(seed, 0), ranges, faults, engine=args.engine))
    note_compile(args.engine)
    warm(mission, plans, args.engine)      # compile once here, not in every worker
    if args.replay is not None:
        return _replay(mission, seed, ranges, faults, args, out, horizon)
    tasks = [Task(mission, i, run_seed(seed, i), ranges, faults, horizon, engine=args.engine) for i in range(args.runs)]
    workers = args.workers or default_workers()
    sink = _Sink(out / "summary.json", SweepProgress(len(tasks)), agents=[a.name for a in mission.agents],
                 request=_request(args, seed, ranges, workers, horizon),
                 replay=replay_command(args, seed), rerun=rerun_command(args))
    try:
        records = run_tasks(tasks, workers=workers, scheduler=args.scheduler, on_result=sink)
    except KeyboardInterrupt:
        if sink.records:
            sink.write(complete=False)
            print(f"ltlcraft sweep: interrupted; {len(sink.records)} finished runs kept in {sink.path}",
                  file=sys.stderr)
        raise
    finally:
        sink.progress.close()
    summary = sink.summary(complete=True, records=records)
    print(format_table(summary))  # first: the table is the result, even if the files cannot be saved
    elapsed = summary["timing"]["elapsed_s"]
    print(f"\n{len(records)} runs in {elapsed:.1f} s ({60 * len(records) / elapsed:.1f} runs/min)")
    write_json(sink.path, summary)
    from ltlcraft.sweep.plot import plot_success  # matplotlib only when a sweep has run

    plot = plot_success(records, ranges, out / "success.png")
    print(f"wrote {sink.path} and {plot}")
    return 1 if args.strict and summary["success"] < len(records) else 0


class _Sink:
    """Receives each finished run: advances the progress bar and rewrites summary.json (marked
    incomplete) every CHECKPOINT seconds, so a long sweep that is stopped keeps what it finished."""

    def __init__(self, path: Path, progress: SweepProgress, *, agents: list[str], request: dict[str, Any],
                 replay: str, rerun: str | None) -> None:
        self.path, self.progress, self.agents = path, progress, agents
        self.request, self.replay, self.rerun = request, replay, rerun
        self.records: list[RunRecord] = []
        self.start = self.saved = time.monotonic()

    def __call__(self, record: RunRecord) -> None:
        self.progress(record)
        self.records.append(record)
        if time.monotonic() - self.saved >= CHECKPOINT:
            self.write(complete=False)

    def summary(self, *, complete: bool, records: list[RunRecord] | None = None) -> dict[str, Any]:
        """The summary of `records` (default: those received so far), with the wall-clock timing."""
        records = self.records if records is None else records
        elapsed = max(time.monotonic() - self.start, 1e-9)
        return {"sweep": self.request, "complete": complete,
                **summarize(records, agents=self.agents, replay=self.replay, rerun=self.rerun),
                "timing": {"elapsed_s": round(elapsed, 3), "runs_per_minute": round(60 * len(records) / elapsed, 3)}}

    def write(self, *, complete: bool) -> None:
        """Write the summary of the runs received so far, atomically."""
        write_json(self.path, self.summary(complete=complete))
        self.saved = time.monotonic()


def _request(args: argparse.Namespace, seed: int, ranges: tuple[Range, ...], workers: int,
             horizon: float) -> dict[str, Any]:
    """The sweep's inputs as recorded in summary.json, so a reader can re-run it."""
    return {"spec": args.spec, "seed": seed, "runs": args.runs, "vary": [str(r) for r in ranges],
            "faults": list(args.fault), "duration": args.duration, "cycles": args.cycles,
            "deadlock_after": horizon,
            "engine": f"dask {args.scheduler}" if args.scheduler else f"{workers} local workers",
            "simulator": args.engine,
            "seeds": "run i has seed SeedSequence(seed).spawn(n)[i].generate_state(1)[0]; its draws use "
                     "spawn_key (1,) (parameters) and (2,) (faults) of that seed"}


def _replay(mission: Mission, seed: int, ranges: tuple[Range, ...], faults: tuple[Fault, ...],
            args: argparse.Namespace, out: Path, horizon: float) -> int:
    i = args.replay
    trace = out / f"run-{i}.jsonl.gz"
    out.mkdir(parents=True, exist_ok=True)
    rec = run_task(Task(mission, i, run_seed(seed, i), ranges, faults, horizon,
                        trace=str(trace), raise_errors=args.debug, engine=args.engine))
    print(_describe(rec))
    if rec.outcome != "error":
        print(f"trace: {trace}")
    return 0 if rec.success else 1


def _describe(rec: RunRecord) -> str:
    lines = [f"run {rec.index}: seed {rec.seed}, {rec.outcome} at t = {rec.mission_time:.2f} s"
             + ("" if rec.success else "  (not a success)")]
    if rec.overrides:
        lines.append("  parameters: " + ", ".join(f"{k}={v:.6g}" for k, v in rec.overrides.items()))
    for f in rec.faults:
        lines.append("  fault: " + ", ".join(f"{k} {_value(v)}" for k, v in f.items()))
    if rec.verdicts:
        lines.append("  verdicts: " + ", ".join(f"{a} {v}" for a, v in rec.verdicts.items()))
    lines.append(f"  provides {_per_agent(rec.provides)}; leads {_per_agent(rec.leads)}; "
                 f"longest gap without a provide {rec.max_gap:.1f} s")
    lines.append(f"  sync missed/false {rec.sync_missed}/{rec.sync_false}, claims missed/false "
                 f"{rec.claims_missed}/{rec.claims_false}, fallback rules fired {rec.recoveries}, "
                 f"funnel violations {rec.funnel_violations}")
    if rec.checks_failed:
        lines.append("  failed checks: " + ", ".join(f"{k} ({v})" for k, v in rec.checks_failed.items()))
    if rec.error:
        lines.append(f"  error: {rec.error}")
    return "\n".join(lines)



def _per_agent(counts: dict[str, int]) -> str:
    """`A 3, G 2` (not a dict's repr)."""
    return ", ".join(f"{a} {n}" for a, n in counts.items()) or "none"


def _value(v: Any) -> str:
    """A fault parameter as text: numbers to 6 significant digits, lists spaced, never a repr."""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(map(_value, v)) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} {_value(x)}" for k, x in v.items()) + "}"
    return str(v)
