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


def running_node(name: str) -> str | None:
    """'pid N' of a live node registered under `name` on the master, or None (a dead registration is ignored)."""
    import xmlrpc.client
    import rosgraph
    try:
        uri = rosgraph.Master("/tb3_rosutil").lookupNode(name)
    except Exception:  # not registered (rosgraph raises MasterError) or master gone
        return None
    try:
        code, _msg, pid = xmlrpc.client.ServerProxy(uri).getPid("/tb3_rosutil")
    except (OSError, xmlrpc.client.Error):
        return None
    return f"pid {pid}" if code == 1 else None
