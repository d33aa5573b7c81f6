"""`ltlcraft export TRACE OUT.mcap`: write a run as a rosbag2-compatible MCAP (Foxglove, ROS 2)."""
from __future__ import annotations

import argparse

from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import check_output


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `export` subcommand."""
    p = sub.add_parser(
        "export",
        help="write a trace as a rosbag2-compatible MCAP file (Foxglove, ROS 2)",
        description="Write TRACE as an MCAP file with ROS 2 messages: per agent /ID/pose "
        "(geometry_msgs/msg/PoseStamped) and /ID/ft (geometry_msgs/msg/WrenchStamped), the events on "
        "/mission/events (std_msgs/msg/String, JSON), the trace header on /ltlcraft/header, and a scene "
        "on /ltlcraft/scene (visualization_msgs/msg/MarkerArray: arena, regions with their services, "
        "both robots and the rod) that Foxglove's 3D panel shows. The topic map that reads it back "
        "(`ltlcraft verify OUT.mcap --topics OUT.topics.yaml --spec SPEC`) is written beside it. "
        "Needs the extra ltlcraft[ros].",
        epilog="Exit codes: 0 written, 2 bad input (a corrupt trace, an unwritable output, the extra missing).",
    )
    p.add_argument("trace", metavar="TRACE", help="trace file written by `ltlcraft run` (.jsonl or .jsonl.gz)")
    p.add_argument("out", metavar="OUT.mcap", help="the MCAP file to write (atomically; folders are created)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Export and say where."""
    from ltlcraft.ros import require_rosbags
    from ltlcraft.ros.export import export_trace

    require_rosbags()  # before reading anything
    if not str(args.out).endswith(".mcap"):
        raise LtlcraftError(f"{args.out}: the output must be named *.mcap")
    check_output(args.out, [args.trace])
    mcap, topics = export_trace(args.trace, args.out)
    print(f"wrote {mcap} and its topic map {topics}")
    return 0
