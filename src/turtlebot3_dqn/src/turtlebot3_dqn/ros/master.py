"""Small rospy helpers shared by the nodes: a clear line instead of a hang when no master runs."""
from __future__ import annotations

import os
import signal
import sys
import xmlrpc.client
from typing import Any

import rosgraph


def require_master(node: str) -> None:
    """Exit with one line naming what is missing and how to start it, if no ROS master answers."""
    uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    if not rosgraph.is_master_online():
        print(f"{node}: no ROS master at {uri} (ROS_MASTER_URI); start one with `roscore` "
              f"(or use a launch file, which starts its own), then run this again", file=sys.stderr, flush=True)
        sys.exit(1)


END_LAUNCH_PARAM = "end_launch"


def end_parent_launch() -> bool:
    """Shut down the roslaunch that started this node (SIGINT, as Ctrl-C would), when the launch file asked for it
    with the private param `~end_launch`. A finished run then ends the whole launch cleanly; `required="true"`
    would do the same but prints a red "REQUIRED process has died" line even after a clean finish."""
    import rospy  # here, not at the top: rospy is slow to import, and the master checks run before it is needed
    try:
        wanted = bool(rospy.get_param("~" + END_LAUNCH_PARAM, False))
        if rospy.has_param("~" + END_LAUNCH_PARAM):
            rospy.delete_param("~" + END_LAUNCH_PARAM)
    except Exception:  # noqa: BLE001 - the master may be gone already
        return False
    ppid = os.getppid()
    try:
        with open(f"/proc/{ppid}/cmdline", "rb") as f:
            parent = f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return False
    if not wanted or "roslaunch" not in parent:
        return False
    os.kill(ppid, signal.SIGINT)
    return True


def _node_call(uri: str, method: str, *args: Any) -> tuple[int, str, Any]:
    """One call of the ROS slave API as caller /tb3_rosutil: its (status code, status message, value)."""
    code, msg, value = getattr(xmlrpc.client.ServerProxy(uri), method)("/tb3_rosutil", *args)
    return code, msg, value


def running_node(name: str) -> str | None:
    """'pid N' of a live node registered under `name` on the master, or None (a dead registration is ignored)."""
    try:
        uri = rosgraph.Master("/tb3_rosutil").lookupNode(name)
    except Exception:  # not registered (rosgraph raises MasterError) or master gone
        return None
    try:
        code, _msg, pid = _node_call(uri, "getPid")
    except (OSError, xmlrpc.client.Error):
        return None
    return f"pid {pid}" if code == 1 else None
