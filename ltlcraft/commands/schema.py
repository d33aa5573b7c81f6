"""`ltlcraft schema`: print the JSON Schema of mission files."""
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the schema."""
    print(json.dumps(mission_schema(), indent=2))
    return 0
