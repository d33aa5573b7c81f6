"""`ltlcraft compile [SPEC] [--json] [--out PLAN.json]`: certified cost-optimal plans for a mission."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ltlcraft.fsutil import check_output, write_atomic
from ltlcraft.mission.examples import DEFAULT_SPEC, mission_file
from ltlcraft.mission.plan import plans_to_json, render
from ltlcraft.mission.spec import load_spec
from ltlcraft.nesting import synthesized


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `compile` subcommand."""
    p = sub.add_parser(
        "compile",
        help="plan each agent's cost-optimal lasso for a mission file",
        description="Load a mission file (YAML, see `ltlcraft schema`), translate each agent's goal, "
        "and find the lasso plan (prefix, then a suffix repeated forever) that minimises "
        "prefix cost + suffix_weight × suffix cost; every plan is certified against its goal.",
        epilog="Exit codes: 0 plans found, 1 some goal has no plan, 2 bad mission file or unwritable --out.",
    )
    p.add_argument("spec", nargs="?", metavar="SPEC",
                   help=f"mission file (default: {DEFAULT_SPEC}, relative to the current directory)")
    p.add_argument("--json", action="store_true", help="print the plans as JSON instead of text")
    p.add_argument("--out", "-o", type=Path, metavar="PLAN.json",
                   help="also write the JSON plans to this file (atomically; missing folders are created)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan every agent; print text or JSON; write `--out` atomically."""
    path = mission_file(args.spec, "compile", fallback=False)
    if args.out is not None:
        check_output(args.out, [path])
    loaded = load_spec(path)
    for warning in loaded.warnings:
        print(f"ltlcraft compile: warning: {warning}", file=sys.stderr)
    mission = loaded.mission
    plans = synthesized(mission)
    doc = plans_to_json(mission.name, plans)
    if args.out is not None:
        write_atomic(args.out, json.dumps(doc, indent=2) + "\n")
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        for plan in plans.values():
            print(render(plan, mission.planner.suffix_weight))
    return 0
