"""`ltlcraft monitor SPEC`: judge each agent's goal online from provide events on standard input."""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable
from typing import IO, TYPE_CHECKING, Any

from ltlcraft.errors import TraceError

if TYPE_CHECKING:
    from ltlcraft.logic.formula import Formula

SOURCE = "<stdin>"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `monitor` subcommand."""
    p = sub.add_parser(
        "monitor",
        help="monitor each agent's goal online from provide events (JSON Lines on stdin)",
        description="Read provide events as JSON Lines on standard input, one object per line: "
        '{"t": 12.3, "agent": "A", "service": "pA1"} (extra keys are ignored, and so are lines whose '
        '"event" is not "provide", so a trace\'s or a log\'s event stream can be piped in as it is). '
        "After each event the agent's goal is judged on its word so far: `violated` (no continuation "
        "satisfies it; final) or `inconclusive`, with `progress`, the acceptance sets of the goal's "
        "automaton visited since the last lap (a lap: every set visited). Prints one JSON line per "
        "change of an agent's verdict or progress (and each agent's initial verdict first), flushed "
        "at once, so it can sit at the end of a pipe or behind a ROS 2 node.",
        epilog="Exit codes: 0 no agent ends violated, 1 some agent does, 2 bad input (the spec, or a "
        "line that is not such an event: its line number is given; time must not go backwards).",
    )
    p.add_argument("spec", metavar="SPEC", help="mission file: its agents, services and goals")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Monitor standard input against the mission's goals; the exit code is the final verdict."""
    from ltlcraft.mission.spec import load_mission

    mission = load_mission(args.spec)
    return monitor_stream({a.name: (a.goal, a.service_names) for a in mission.agents}, sys.stdin, sys.stdout)


def monitor_stream(goals: dict[str, tuple[str | Formula, Iterable[str]]], lines: Iterable[str], out: IO[str]) -> int:
    """Monitor each agent (name -> (goal, services)) over the provide events in `lines`, writing a
    JSON line to `out` per verdict change; 1 if some agent ends violated, else 0."""
    from ltlcraft.monitor import Monitor

    monitors = {name: Monitor(goal, services) for name, (goal, services) in goals.items()}
    shown: dict[str, tuple[str, frozenset[int]]] = {}

    def report(t: float | None, name: str) -> None:
        m = monitors[name]
        v = m.verdict
        if shown.get(name) == (v.status, v.progress):
            return
        shown[name] = (v.status, v.progress)
        line = {"t": t, "agent": name, "step": m.steps, "verdict": v.status, "progress": sorted(v.progress),
                "sets": m.table.aut.n_acc, "lap": v.lap}
        if v.violated:
            line["bad_prefix"] = m.violated_at
        out.write(json.dumps(line) + "\n")
        out.flush()

    for name in monitors:
        report(None, name)
    last = -math.inf
    for lineno, line in enumerate(lines, 1):
        if not line.strip():
            continue
        event = _provide(line, lineno, monitors)
        if event is None:
            continue
        t, name, service = event
        if t < last:
            raise TraceError(f"{SOURCE}:{lineno}: time goes backwards ({t} after {last})")
        last = t
        monitors[name].step(service)
        report(t, name)
    return 1 if any(m.verdict.violated for m in monitors.values()) else 0


def _provide(line: str, lineno: int, agents: dict[str, Any]) -> tuple[float, str, str] | None:
    """(t, agent, service) of one input line, None for an event that is not a provide."""
    where = f"{SOURCE}:{lineno}"
    try:
        rec = json.loads(line)
    except json.JSONDecodeError as err:
        raise TraceError(f"{where}:{err.colno}: not valid JSON: {err.msg}") from None
    except (RecursionError, ValueError):
        raise TraceError(f"{where}: not a provide event (JSON too deep or a number too long)") from None
    if not isinstance(rec, dict):
        raise TraceError(f"{where}: expected a JSON object such as "
                         '{"t": 12.3, "agent": "A", "service": "pA1"}')
    if rec.get("event", "provide") != "provide":
        return None
    t, agent, service = rec.get("t"), rec.get("agent"), rec.get("service")
    if not isinstance(t, (int, float)) or isinstance(t, bool) or not math.isfinite(t):
        raise TraceError(f"{where}: expected a finite number 't' (seconds), got {json.dumps(t)}")
    if agent not in agents:
        raise TraceError(f"{where}: 'agent' is {json.dumps(agent)}, not one of the mission's {sorted(agents)}")
    if not isinstance(service, str):
        raise TraceError(f"{where}: expected a string 'service', got {json.dumps(service)}")
    return float(t), agent, service
