"""The reference `Env` over ROS: `/cmd_vel`, `/scan`, `/odom` and the `/gazebo/*` services (reference section 3).

    rospy.init_node(...); env = Env(load_task("stage_1")); state = env.reset(); state, reward, done = env.step(action)
    env = Env()                     # the reference's way: the stage preset of the /stage_number parameter

`RosBackend` implements the backend interface of env_core (docs/design.md) with persistent subscribers:
- `wait_observation()` returns the first `/scan` received after the last command (or reset) that is newer than it
  (by header.stamp and by arrival count), with the `/odom` pose whose stamp matches the scan's; after
  `scan_timeout` s without one it raises `SimulatorTimeout("no /scan from the simulator for N s")` instead of the
  reference's silent retry loop;
- integrity: a `/cmd_vel` message from another node, or `/scan` from two nodes (a second simulator), raises
  `SimulatorConflict` at the next observation instead of recording data the run did not produce;
- the goal marker goes through `respawnGoal.Respawn` (spawn/delete services, waits on /gazebo/model_states).
"""
from __future__ import annotations

import json
import threading
import time
import xmlrpc.client
from collections import deque
from typing import Any

import rosgraph
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from std_srvs.srv import Empty

from turtlebot3_dqn.envs import engine as env_core
from turtlebot3_dqn.envs.goal_marker import Respawn
from turtlebot3_dqn.tasks.preset import Task, load_task, reference_task
from turtlebot3_dqn.tasks.state import DEFAULT_RANGE_MIN, yaw_from_quaternion


class SimulatorTimeout(RuntimeError):
    pass


class SimulatorConflict(SimulatorTimeout):
    """Another node commands the robot, or a second simulator publishes: the run's data would be wrong."""


def _stamp(msg) -> float:
    return msg.header.stamp.to_sec()


def node_proxy(uri: str, timeout: float) -> xmlrpc.client.ServerProxy:
    """An XML-RPC proxy of a node's slave API whose calls give up after `timeout` s (a dead node's port may accept
    nothing, or never answer); the timeout is this proxy's, not the process-wide socket default."""
    class Transport(xmlrpc.client.Transport):
        def make_connection(self, host):
            conn = super().make_connection(host)
            conn.timeout = timeout
            return conn
    return xmlrpc.client.ServerProxy(uri, transport=Transport())


def _node_alive(master, name: str, timeout: float = 2.0) -> bool:
    """Whether a node the master lists answers (a node killed with SIGKILL stays registered until replaced)."""
    try:
        node_proxy(master.lookupNode(name), timeout).getPid("/tb3_check")
        return True
    except Exception:  # noqa: BLE001 - unreachable, refused, unknown: not a live publisher
        return False


class RosBackend:
    def __init__(self, scan_timeout: float = 10.0, service_timeout: float = 10.0, respawn: Respawn | None = None):
        self.scan_timeout = float(scan_timeout)
        self.service_timeout = float(service_timeout)
        self._cond = threading.Condition()
        self._scan: tuple[int, float, Any] | None = None  # (arrival count, stamp, msg) of the newest scan
        self._scan_count = 0
        # (stamp, (x, y, yaw)) in arrival order
        self._odoms: deque[tuple[float, tuple[float, float, float]]] = deque(maxlen=300)
        self._after_count = 0  # wait_observation wants a scan with count > this ...
        # ... and stamp > this (None: after a reset, any stamp older than _reset_from)
        self._after_stamp: float | None = None
        self._reset_from: float | None = None
        self._last_stamp: float | None = None
        self.range_min = DEFAULT_RANGE_MIN
        self.respawn = respawn
        self.pub_cmd_vel = rospy.Publisher("cmd_vel", Twist, queue_size=5)
        self.sub_scan = rospy.Subscriber("scan", LaserScan, self._on_scan, queue_size=20)
        self.sub_odom = rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=100)
        self._conflict: str | None = None  # why the data can no longer be trusted (see SimulatorConflict)
        self._scan_sources: set[str] = set()  # callerids of the /scan publishers seen
        self._me = rospy.get_caller_id()
        self._wait_service("gazebo/reset_simulation")
        self.reset_proxy = rospy.ServiceProxy("gazebo/reset_simulation", Empty)
        self._wait_cmd_subscriber()
        # watching /cmd_vel for other publishers; created after the simulator's subscription is connected,
        # since this node's own subscription counts as a connection of the publisher too
        self.sub_cmd_watch = rospy.Subscriber("cmd_vel", Twist, self._on_cmd_seen, queue_size=100)
        self._wait_connected()
        self._check_cmd_publishers()

    # ---- connections
    def _wait_service(self, name: str) -> None:
        try:
            rospy.wait_for_service(name, timeout=self.service_timeout)
        except rospy.ROSException:
            raise SimulatorTimeout(f"service /{name.lstrip('/')} not available after {self.service_timeout:.0f} s; "
                                   f"is the simulator running?") from None

    def _wait_cmd_subscriber(self) -> None:
        """A command published before the simulator's subscription is connected is lost (and lockstep would stall)."""
        deadline = time.monotonic() + self.service_timeout
        while self.pub_cmd_vel.get_num_connections() == 0:
            if time.monotonic() > deadline or rospy.is_shutdown():
                raise SimulatorTimeout(f"nobody subscribes to /cmd_vel after {self.service_timeout:.0f} s")
            time.sleep(0.01)

    def _wait_connected(self) -> None:
        """The simulator publishes only to subscribers connected at that moment: an /odom or /scan connection
        still being set up when the first reset publishes would lose that observation (the cause of the old
        "no /odom for 2 s" flake on a loaded machine), so wait until both are connected: on this side, rospy
        lists a connection before its TCP handshake (so `get_num_connections` is not enough), and the
        publisher adds it to the ones it sends to just after the handshake (`_connected`)."""
        deadline = time.monotonic() + self.service_timeout
        subs = (("/scan", self.sub_scan), ("/odom", self.sub_odom))
        while not all(self._connected(sub) for _t, sub in subs):
            if time.monotonic() > deadline or rospy.is_shutdown():
                missing = [t for t, sub in subs if not self._connected(sub)]
                raise SimulatorTimeout(f"no publisher of {' and '.join(missing)} connected after "
                                       f"{self.service_timeout:.0f} s; is the simulator running?")
            time.sleep(0.01)

    def _connected(self, sub) -> bool:
        """Whether `sub` has a connection whose handshake is done (its local end is set once the publisher has
        answered) and that the publisher lists as its own (getBusInfo; a publisher that does not answer is
        taken at its handshake)."""
        done = [c for c in list(getattr(sub.impl, "connections", ()))
                if getattr(c, "local_endpoint", (None, None))[0] is not None]
        if not done:
            return False
        for conn in done:
            try:
                answer: Any = node_proxy(conn.endpoint_id, 2.0).getBusInfo(self._me)
                code, _msg, info = answer
            except Exception:  # noqa: BLE001 - not answering: the handshake is the best evidence there is
                return True
            if code != 1 or any(len(c) > 4 and c[2] == "o" and c[1] == self._me and c[4] == sub.resolved_name
                                for c in info):
                return True
        return False

    # ---- callbacks
    def _check_cmd_publishers(self) -> None:
        """Another node registered as a /cmd_vel publisher before this run began is a conflict at once: its first
        message may take a while to arrive (a new connection), and in lockstep episodes go by meanwhile."""
        topic = rospy.resolve_name("cmd_vel")
        try:
            master = rosgraph.Master(self._me)
            pubs, _subs, _srvs = master.getSystemState()
        except Exception:  # noqa: BLE001 - the master is checked elsewhere; the message-based check still runs
            return
        others = sorted(n for t, nodes in pubs if t == topic for n in nodes
                        if n != self._me and _node_alive(master, n))
        if others and self._conflict is None:
            self._conflict = (f"another node ({', '.join(others)}) publishes /cmd_vel: its commands move the robot "
                              f"too, so this run's data would be wrong; stop that node and run again")

    def _on_cmd_seen(self, msg) -> None:
        caller = msg._connection_header.get("callerid", "?")
        if caller != self._me and self._conflict is None:
            self._conflict = (f"another node ({caller}) publishes /cmd_vel: its commands move the robot too, so "
                              f"this run's data would be wrong; stop that node and run again")

    def _on_scan(self, msg) -> None:
        caller = msg._connection_header.get("callerid", "?")
        if caller not in self._scan_sources:
            self._scan_sources.add(caller)
            if len(self._scan_sources) > 1 and self._conflict is None:
                self._conflict = (f"/scan comes from {len(self._scan_sources)} nodes "
                                  f"({', '.join(sorted(self._scan_sources))}): a second simulator runs on this "
                                  f"master, so this run's data would be wrong; stop one of them and run again")
        with self._cond:
            self._scan_count += 1
            self._scan = (self._scan_count, _stamp(msg), msg)
            self._cond.notify_all()

    def _on_odom(self, msg) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        with self._cond:
            self._odoms.append((_stamp(msg), (p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))))
            self._cond.notify_all()

    # ---- backend interface
    def _mark(self, after_reset: bool) -> None:
        with self._cond:
            self._after_count = self._scan_count
            if after_reset:
                self._after_stamp, self._reset_from = None, self._last_stamp
                self._odoms.clear()  # time starts again at 0: old stamps would match new scans
                return
            # newer than the command: than the ROS time now (sim time under use_sim_time) and the last scan used;
            # right after a reset this process's clock may not have jumped back yet, so a clock beyond the
            # pre-reset time is not trusted
            now = -1.0 if rospy.rostime.is_wallclock() else rospy.get_rostime().to_sec()
            if self._reset_from is not None and now >= self._reset_from:
                now = -1.0
            else:
                self._reset_from = None
            self._after_stamp = max(now, self._last_stamp if self._last_stamp is not None else -1.0)

    def _fresh(self, scan) -> bool:
        count, stamp, _ = scan
        if count <= self._after_count:
            return False
        if self._after_stamp is not None:
            return stamp > self._after_stamp
        return self._reset_from is None or self._reset_from <= 1e-9 or stamp < self._reset_from

    def reset_simulation(self) -> None:
        self._mark(after_reset=True)
        try:
            self.reset_proxy()
        except rospy.ServiceException as exc:
            raise SimulatorTimeout(f"gazebo/reset_simulation failed: {exc}") from None

    def send_cmd(self, v: float, w: float) -> None:
        self._mark(after_reset=False)
        twist = Twist()
        twist.linear.x = float(v)
        twist.angular.z = float(w)
        self.pub_cmd_vel.publish(twist)

    def _pose_at(self, stamp: float):
        """(pose, final): the odom pose stamped `stamp`, else the newest one before it; final once it cannot change
        (an exact match, or a newer odom has arrived, so none will come for this stamp)."""
        newer = False
        for s, pose in reversed(self._odoms):
            if abs(s - stamp) < 1e-6:
                return pose, True
            if s < stamp:
                return pose, newer
            newer = True
        return None, False

    def check(self) -> None:
        if self._conflict:
            raise SimulatorConflict(self._conflict)

    def wait_observation(self):
        self.check()
        deadline = time.monotonic() + self.scan_timeout
        with self._cond:
            while self._scan is None or not self._fresh(self._scan):
                remaining = deadline - time.monotonic()
                if rospy.is_shutdown():
                    raise env_core.Shutdown("ROS is shutting down")
                if remaining <= 0:
                    raise SimulatorTimeout(f"no /scan from the simulator for {self.scan_timeout:.0f} s")
                self._cond.wait(min(remaining, 0.1))
            _, stamp, msg = self._scan
            # the odom of the scan's tick is published before the scan, but on another connection
            odom_deadline = time.monotonic() + self.scan_timeout
            pose, exact = self._pose_at(stamp)
            while not exact and time.monotonic() < odom_deadline and not rospy.is_shutdown():
                self._cond.wait(0.05)
                pose, exact = self._pose_at(stamp)
            if pose is None:
                raise SimulatorTimeout(f"no /odom from the simulator for {self.scan_timeout:.0f} s")
            self._last_stamp = stamp
            self._after_count = self._scan[0]
        self.check()
        if msg.range_min > 0:
            self.range_min = float(msg.range_min)
        return msg.ranges, pose, stamp

    def spawn_goal(self, x: float, y: float) -> None:
        self._goal_marker().spawn_goal(x, y)

    def delete_goal(self) -> None:
        self._goal_marker().delete_goal()

    def _goal_marker(self) -> Respawn:
        if self.respawn is None:
            raise RuntimeError("RosBackend: no goal marker (made without respawn=), so it cannot place a goal")
        return self.respawn

    def world_layout(self):
        """The running world's geometry and spawn point, from the simulator's latched /gazebo/world."""
        try:
            msg = rospy.wait_for_message("/gazebo/world", String, timeout=self.service_timeout)
        except rospy.ROSException:
            raise SimulatorTimeout(f"no /gazebo/world within {self.service_timeout:.0f} s: the wander task's "
                                            f"exploration points need the simulator's world") from None
        info = json.loads(msg.data)
        pose = info.get("robot", {}).get("pose", {})
        return info["geometry"], (float(pose.get("x", 0.0)), float(pose.get("y", 0.0)))


class Env(env_core.Env):
    """env_core.Env over ROS. `task` defaults to the reference preset stage_<N> of the `/stage_number` parameter
    (as respawnGoal did): this class is an edge, where a reference script comes in without a Task."""

    def __init__(self, task: Task | None = None, seed: int = 0, sampler=None, scan_timeout: float = 10.0, **kw):
        if task is None:
            task = reference_task(rospy.get_param('/stage_number', 1))
        self.respawn = Respawn(timeout=scan_timeout)
        backend = RosBackend(scan_timeout=scan_timeout, respawn=self.respawn)
        super().__init__(task, backend, seed=seed, sampler=sampler, **kw)
        self.pub_cmd_vel = backend.pub_cmd_vel  # reference attribute names
        self.reset_proxy = backend.reset_proxy


def stage_env_class(preset: str) -> type:
    """The reference's `environment_stage_N.Env(action_size)`: `Env` on one stage preset (the shims' one body; the
    preset is resolved here, once, when the shim is imported)."""
    task = load_task(preset)

    class StageEnv(Env):
        def __init__(self, action_size=None, **kw):
            if action_size is not None and action_size != task.action_size:
                raise ValueError(f"task {task.name} has {task.action_size} actions, got action_size={action_size}")
            super().__init__(task=task, **kw)

    StageEnv.__name__ = StageEnv.__qualname__ = "Env"
    return StageEnv
