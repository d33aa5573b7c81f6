"""`ltlcraft report TRACE [--out DIR] [--gif]`: figures and a self-contained HTML page for a trace."""
from __future__ import annotations

import argparse
from pathlib import Path

from ltlcraft.fsutil import check_folder


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `report` subcommand."""
    p = subparsers.add_parser(
        "report", help="draw a trace's figures and its self-contained HTML report",
        description="Draw snapshots.png (one panel per leadership leg, as the paper's Fig. 1), "
        "trajectory.png, forces.png, sync.png, timeline.png and limits.png from a trace, and report.html, one "
        "page with the figures embedded, the spec, the plans, the legs and the verifier's verdicts.",
        epilog="Exit codes: 0 report written, 2 bad input (unreadable or damaged trace, output not a folder).")
    p.add_argument("trace", type=Path, metavar="TRACE", help="a trace written by `ltlcraft run` (.jsonl or .jsonl.gz)")
    p.add_argument("-o", "--out", type=Path, metavar="DIR",
                   help="output folder (default: reports/<mission name>/)")
    p.add_argument("--gif", action="store_true", help="also write animation.gif (at most 200 frames)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the report into `--out` (default: where `ltlcraft run` writes) and print the page's path."""
    from ltlcraft.commands.run import default_out_dir  # the folder `ltlcraft run` writes to
    from ltlcraft.report.build import build_report
    from ltlcraft.report.data import load_run

    run = load_run(args.trace)
    out = check_folder(args.out if args.out is not None else default_out_dir(run.name))
    print(build_report(args.trace, out, gif=args.gif, run=run))
    return 0
