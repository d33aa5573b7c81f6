"""Robot logs: read rosbag2 (MCAP or SQLite), single .mcap and ROS 1 .bag files into the trace
model (`log.py`, through the topic map of `topics.py`), and write runs as MCAP (`export.py`).

Reading and writing bags needs the optional extra `ltlcraft[ros]` (the pure-Python `rosbags`);
`require_rosbags` says what to install when it is missing.
"""
from __future__ import annotations

from ltlcraft.errors import LtlcraftError


def require_rosbags() -> None:
    """Raise a user error (exit 2) naming the extra to install when `rosbags` is missing."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise LtlcraftError("reading or writing robot logs needs the optional extra: "
                            "pip install 'ltlcraft[ros]' (the pure-Python rosbags library)") from None
