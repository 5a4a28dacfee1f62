"""Before a run's first goal: wait for the `rosbag record` processes beside it (tb3_drl.py).

A recorder (a node named /record_<pid>_<time>) has to be subscribed and connected to the run's topics, and to the
simulator's topics that it records, before the first goal, or its bag misses the first episodes. `rosbag record -a`
looks for new topics once a second of ROS time, which under use_sim_time is the simulator's clock, and a lockstep
simulator's clock stands still until it is commanded. So the wait
- counts only recorders whose URI answers (getPid, with a short timeout): a recorder killed with SIGKILL stays
  registered on the master and must not hold the run up;
- calls `tick` (the node steps a lockstep simulator with a zero command; the run begins with a reset, so its
  episodes do not depend on it) while a live recorder has not subscribed yet, so that the recorder's clock runs to
  its next look at the master;
- checks the connections on the publishers' side (getBusInfo): a subscription the master lists may not be connected
  yet, and a message published meanwhile is not sent to it;
- gives up after `timeout` s with a warning naming what is still missing.
While a live recorder is connected, a lockstep run is paced (`Pacer`, tb3_drl.py's `recorder_rate`) so that the
recorder keeps up.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import rosgraph
import rospy

from turtlebot3_dqn.envs.ros_backend import node_proxy

RECORDER_PREFIX = "/record"  # `rosbag record` names itself /record_<pid>_<time>
SIMULATOR_TOPICS = ("/scan", "/odom", "/gazebo/markers", "/gazebo/model_states")  # what --import-bag reads
CALL_TIMEOUT = 1.0  # s for one XML-RPC call to a node
TICK_EVERY = 0.1    # s of wall time between two ticks


class RecorderWait:
    """What the live recorders still lack (`missing`); dead ones are said once (`log`) and left out."""

    def __init__(self, own_topics: Sequence[str], log: Callable[[str], None] = print,
                 call_timeout: float = CALL_TIMEOUT):
        self.me = rospy.get_name()
        self.master = rosgraph.Master(self.me)
        self.own = list(own_topics)
        self.log = log
        self.call_timeout = call_timeout
        self.dead: set[str] = set()
        self.live: list[str] = []

    def _uri(self, name: str) -> str | None:
        try:
            return self.master.lookupNode(name)
        except Exception:  # noqa: BLE001 - unregistered meanwhile, or the master is busy: not a node to wait for
            return None

    def _alive(self, name: str) -> bool:
        if name in self.dead:
            return False
        uri = self._uri(name)
        try:
            if uri is not None:
                node_proxy(uri, self.call_timeout).getPid(self.me)
                return True
        except Exception:  # noqa: BLE001 - refused, timed out, not a ROS node: dead
            pass
        self.dead.add(name)
        self.log(f"not waiting for recorder {name}: it is registered on the master but its URI ({uri}) does not "
                 f"answer (a dead node; `rosnode cleanup` removes it)")
        return False

    def _outbound(self, node: str) -> set[tuple[str, str]] | None:
        """(topic, subscriber) of each connection a publisher node has open; None when it does not answer."""
        uri = self._uri(node)
        if uri is None:
            return None
        try:
            answer: Any = node_proxy(uri, self.call_timeout).getBusInfo(self.me)
            code, _msg, info = answer
        except Exception:  # noqa: BLE001 - a dead publisher sends nothing: nothing to wait for
            return None
        if code != 1:
            return None
        return {(str(c[4]), str(c[1])) for c in info if len(c) > 4 and c[2] == "o"}

    def missing(self) -> tuple[list[str], bool]:
        """What is still missing (one phrase each), and whether a live recorder has not subscribed to a topic yet
        (which takes its ROS clock to run)."""
        pubs, subs, _srvs = self.master.getSystemState()
        subscribers = {topic: set(nodes) for topic, nodes in subs}
        publishers = {topic: set(nodes) for topic, nodes in pubs}
        recorders = sorted({n for nodes in subscribers.values() for n in nodes if n.startswith(RECORDER_PREFIX)})
        self.live = [r for r in recorders if self._alive(r)]
        out, unsubscribed = [], False
        links: dict[str, set[tuple[str, str]] | None] = {}
        for rec in self.live:
            topics = self.own + [t for t in SIMULATOR_TOPICS if rec in subscribers.get(t, ()) and t not in self.own]
            for topic in topics:
                if rec not in subscribers.get(topic, ()):
                    out.append(f"{rec} to subscribe to {topic}")
                    unsubscribed = True
                    continue
                for pub in sorted(publishers.get(topic, ())):
                    if pub not in links:
                        links[pub] = self._outbound(pub)
                    open_links = links[pub]
                    if open_links is not None and (topic, rec) not in open_links:
                        out.append(f"{rec} to connect to {topic} of {pub}")
        return out, unsubscribed


class RecorderWaitResult(NamedTuple):
    missing: list[str]  # what was still missing at the end (empty: all connected, or no recorder)
    live: list[str]     # the live recorders' node names


def wait_for_recorders(own_topics: Sequence[str], timeout: float, log: Callable[[str], None] = print,
                       tick: Callable[[], None] | None = None, poll: float = 0.05) -> RecorderWaitResult:
    """Wait (at most `timeout` s) until every live recorder is connected (see the module doc)."""
    wait = RecorderWait(own_topics, log)
    deadline = time.monotonic() + timeout
    left, unsubscribed = wait.missing()
    if left:
        log(f"waiting (at most {timeout:.0f} s) for {', '.join(wait.live)} to connect to this run's topics")
    ticked, next_tick = 0, 0.0
    while left and time.monotonic() < deadline and not rospy.is_shutdown():
        if unsubscribed and tick is not None and time.monotonic() >= next_tick:
            if not ticked:
                log("stepping the lockstep simulator with zero commands meanwhile, so that the recorders' sim-time "
                    "clock runs to their next look for new topics (the run begins with a reset)")
            tick()
            ticked += 1
            next_tick = time.monotonic() + TICK_EVERY
        time.sleep(poll)
        left, unsubscribed = wait.missing()
    if left:
        log(f"warning: after {timeout:.0f} s still waiting for {', '.join(left)}; a bag may miss the first episodes")
    elif wait.live:
        log(f"recorders connected: {', '.join(wait.live)}" + (f" (after {ticked} zero commands)" if ticked else ""))
    return RecorderWaitResult(left, list(wait.live))


class Pacer:
    """At most `rate` calls of `step()` per second of wall time (0: no limit). A `rosbag record` beside a lockstep
    simulator that runs as fast as it can falls behind on a loaded machine, and what its subscriber queues (100
    messages per topic; /odom comes 6 times a step) cannot hold is dropped without a word."""

    def __init__(self, rate: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.period = 1.0 / rate if rate > 0 else 0.0
        self.clock, self.sleep = clock, sleep
        self.next: float | None = None

    def step(self) -> None:
        if not self.period:
            return
        now = self.clock()
        if self.next is not None and now < self.next:
            self.sleep(self.next - now)
            now = self.next
        self.next = now + self.period
