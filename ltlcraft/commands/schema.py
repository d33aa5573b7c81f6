"""`ltlcraft schema [--topics]`: print the JSON Schema of mission files (or of log topic maps)."""
from __future__ import annotations

import argparse
import json

from ltlcraft.mission.schema import mission_schema


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `schema` subcommand."""
    p = sub.add_parser("schema", help="print the JSON Schema of mission files",
                       description="Print the JSON Schema (draft 2020-12) of the mission file format, version 1, "
                       "with each defaulted field's default value.",
                       epilog="Exit codes: 0 success.")
    p.add_argument("--topics", action="store_true", help="the schema of the topic map of robot logs instead")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the schema."""
    if args.topics:
        from ltlcraft.ros.topics import topic_map_schema

        print(json.dumps(topic_map_schema(), indent=2))
    else:
        print(json.dumps(mission_schema(), indent=2))
    return 0
