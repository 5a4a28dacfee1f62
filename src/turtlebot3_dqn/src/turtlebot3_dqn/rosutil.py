"""Small rospy helpers shared by the nodes: a clear line instead of a hang when no master runs."""
from __future__ import annotations

import os
import sys


def require_master(node: str) -> None:
    """Exit with one line naming what is missing and how to start it, if no ROS master answers."""
    import rosgraph
    uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    if not rosgraph.is_master_online():
        print(f"{node}: no ROS master at {uri} (ROS_MASTER_URI); start one with `roscore` "
              f"(or use a launch file, which starts its own), then run this again", file=sys.stderr, flush=True)
        sys.exit(1)
