"""`ltlcraft compile [SPEC] [--json] [--out PLAN.json]`: certified cost-optimal plans for a mission."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ltlcraft.errors import SpecError
from ltlcraft.fsutil import check_output, write_atomic
from ltlcraft.mission.plan import plans_to_json, render
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import DEFAULT_SPEC, load_spec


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
    p.add_argument("spec", nargs="?", default=DEFAULT_SPEC, metavar="SPEC",
                   help=f"mission file (default: {DEFAULT_SPEC}, relative to the current directory)")
    p.add_argument("--json", action="store_true", help="print the plans as JSON instead of text")
    p.add_argument("--out", "-o", type=Path, metavar="PLAN.json",
                   help="also write the JSON plans to this file (atomically; missing folders are created)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan every agent; print text or JSON; write `--out` atomically."""
    path = Path(args.spec)
    if args.spec == DEFAULT_SPEC and not path.exists():
        raise SpecError(f"{path}: no such file; the default mission is looked up relative to the "
                        f"current directory ({Path.cwd()}): run from the project root or pass SPEC")
    if args.out is not None:
        check_output(args.out, [path])
    loaded = load_spec(path)
    for warning in loaded.warnings:
        print(f"ltlcraft compile: warning: {warning}", file=sys.stderr)
    mission = loaded.mission
    plans = synthesize(mission)
    doc = plans_to_json(mission.name, plans)
    if args.out is not None:
        write_atomic(args.out, json.dumps(doc, indent=2) + "\n")
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        for plan in plans.values():
            print(render(plan, mission.planner.suffix_weight))
    return 0
