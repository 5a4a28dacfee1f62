"""ROS 1 bag of a run -> run folder, with rosbags (no ROS needed).

Topics read (as published by tb3_drl.py and the simulator):
- `/tb3_drl/run_info` std_msgs/String: run.json as JSON (latched; at the start, and again with its finish time at
  the end: the last one is used). Optional.
- `/tb3_drl/goal` geometry_msgs/PointStamped: a new goal; the episode number is the integer at the end of
  `header.frame_id`, else `header.seq`.
- `/tb3_drl/result` std_msgs/String: {"episode", "goal_x", "goal_y", "travel_time", "succeeded", "outcome"}; ends it.
- `/odom` nav_msgs/Odometry: robot x, y; `header.stamp` gives the step time `t`.
- `/gazebo/model_states` gazebo_msgs/ModelStates: obstacle positions (the message nearest in bag time to each step).
- `/scan` sensor_msgs/LaserScan, optional: one step per scan, as tb3_drl.py steps. Without it: one step per odom
  message when odom was recorded once per step (median interval >= 0.1 s, as tb3_drl.py's own `~bag` writes it),
  else one step every `step_period` s of odom time (default 0.2 s, the scan period) plus the episode's last odom.
  Giving `step_period` always resamples.
The first step of an episode is the first odom after its goal message. Messages are read in the order they were
written (a `rosbag record` under use_sim_time records with sim time, which goes back at every reset, so bag time
does not order such a bag); where the record time goes back it is shifted to continue from the last one ("bag time"
below is that). A bag of `rosbag record` (the simulator's topics at their own rates) is read by header stamps
instead, because its record times are ordered only within a topic: an episode's steps are the run
of /scan messages (in recorded order) whose stamps go from the goal message's stamp (the sim time at its spawn) to
that plus the result's travel time; each step takes the robot pose and the tracked obstacle points from the
`/gazebo/markers` message of the same stamp (`robot` and label namespaces), else the robot from the /odom of that
stamp and the obstacles from the last /gazebo/model_states recorded before the scan. Goals and results are paired by
episode number when the goal's frame_id carries it (`episode N`, as tb3_drl.py sends it).
Obstacle label -> model: `world.tracked[i]` `model`/`offset` keys if present, else a model named like the label,
else the stage 2/3 body `obstacle` with the cylinder offsets of the reference (obstacle_1..4).
"""
from __future__ import annotations

import bisect
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from tb3_sim_bullet.transforms import yaw_from_quat
from turtlebot3_dqn.runs.format import (
    EPISODES_FILE,
    EPISODES_HEADER,
    FORMAT,
    OUTCOMES,
    RUN_JSON,
    default_outcome,
    episode_line,
    run_json_text,
    step_file_name,
    step_header,
    step_line,
)

from .geometry import BODY_MODEL, BODY_OFFSETS, label_models, tracked_specs

TOPIC_INFO = "/tb3_drl/run_info"
TOPIC_GOAL = "/tb3_drl/goal"
TOPIC_RESULT = "/tb3_drl/result"
TOPIC_ODOM = "/odom"
TOPIC_STATES = "/gazebo/model_states"
TOPIC_SCAN = "/scan"
TOPIC_MARKERS = "/gazebo/markers"  # the simulator's goal / tracked-obstacle markers, stamped with the scan time
DEFAULT_PERIOD = 0.2
PER_MESSAGE_DT = 0.1  # odom recorded at most this often (median interval) = one message per step (tb3_drl.py ~bag)
MODEL_STATES_MSG = """string[] name
geometry_msgs/Pose[] pose
geometry_msgs/Twist[] twist
"""


class BagImportError(ValueError):
    """The bag cannot be turned into a run folder; the message says why."""


@dataclass
class _Goal:
    bag_t: int
    number: int | None
    x: float
    y: float
    stamp: float | None = None
    numbered: bool = False  # the number comes from frame_id "episode N" (not from seq)


def _typestore(reader):
    # local, as in _read: rosbags (a PyPI package, not ROS) loads only when a bag is read, not with the CLI
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS1_NOETIC)
    for conn in reader.connections:
        if conn.msgtype not in store.types:
            text = conn.msgdef.data if conn.msgtype != "gazebo_msgs/msg/ModelStates" else MODEL_STATES_MSG
            try:
                store.register(get_types_from_msg(text, conn.msgtype))
            except Exception:  # noqa: BLE001 - a topic we do not read may have a definition we cannot parse
                pass
    return store


def _yaw(q) -> float:
    return yaw_from_quat((q.x, q.y, q.z, q.w))


def _stamp(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _episode_number(header) -> int | None:
    m = re.search(r"(\d+)\s*$", header.frame_id or "")
    if m:
        return int(m.group(1))
    return int(header.seq) if header.seq is not None else None


def _in_written_order(reader, connections):
    """(connection, bag time in ns, raw message) of `connections` in the order the recorder wrote them (chunk by
    chunk, offset by offset; rosbags' messages() orders by record time). The bag time never goes back: where the
    record time does (a sim-time recorder across a reset), it is shifted to continue from the last one."""
    from rosbags.rosbag1.reader import Header, RecordType, read_bytes, read_uint32  # local: see _read
    by_id = {c.id: c for c in connections}
    entries = sorted((e.chunk_pos, e.offset, e.time) for cid in by_id for e in reader.indexes[cid])
    current, data, last, shift = None, io.BytesIO(), None, 0
    for pos, offset, t in entries:
        if pos != current:
            chunk = reader.chunks[pos]
            reader.bio.seek(chunk.datapos)
            data, current = io.BytesIO(chunk.decompressor(read_bytes(reader.bio, chunk.datasize))), pos
        data.seek(offset)
        header = Header.read(data)
        while header.get_uint8("op") == RecordType.CONNECTION:  # a connection record written before the message
            data.seek(read_uint32(data), os.SEEK_CUR)
            header = Header.read(data)
        raw = read_bytes(data, read_uint32(data))
        if last is not None and t + shift < last:
            shift = last - t
        last = t + shift
        yield by_id[header.get_uint32("conn")], last, raw


def _read(bag: Path):
    from rosbags.rosbag1 import Reader  # local: rosbags loads only when a bag is read (see _typestore)
    data: dict[str, Any] = {"info": None, "goals": [], "results": [], "odom": [], "states": [], "scan": [],
                            "markers": []}
    try:
        reader_cm = Reader(bag)
        reader_cm.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises its own error types
        raise BagImportError(f"{bag}: cannot read the bag: {exc}") from None
    try:
        store = _typestore(reader_cm)
        topics = {c.topic for c in reader_cm.connections}
        for need in (TOPIC_ODOM, TOPIC_GOAL, TOPIC_RESULT):
            if need not in topics:
                raise BagImportError(f"{bag}: no {need} topic (found: {', '.join(sorted(topics)) or 'none'})")
        wanted = [c for c in reader_cm.connections if c.topic in
                  (TOPIC_INFO, TOPIC_GOAL, TOPIC_RESULT, TOPIC_ODOM, TOPIC_STATES, TOPIC_SCAN, TOPIC_MARKERS)]
        for conn, t, raw in _in_written_order(reader_cm, wanted):
            msg = store.deserialize_ros1(raw, conn.msgtype)
            if conn.topic == TOPIC_ODOM:
                p = msg.pose.pose.position
                data["odom"].append((t, _stamp(msg.header), p.x, p.y))
            elif conn.topic == TOPIC_STATES:
                data["states"].append((t, list(msg.name), [(p.position.x, p.position.y, _yaw(p.orientation))
                                                           for p in msg.pose]))
            elif conn.topic == TOPIC_MARKERS:
                pts = {m.ns: (m.pose.position.x, m.pose.position.y) for m in msg.markers if m.action == 0}
                if msg.markers:
                    data["markers"].append((t, _stamp(msg.markers[0].header), pts))
            elif conn.topic == TOPIC_SCAN:
                data["scan"].append((t, _stamp(msg.header)))
            elif conn.topic == TOPIC_GOAL:
                data["goals"].append(_Goal(t, _episode_number(msg.header), msg.point.x, msg.point.y,
                                           _stamp(msg.header), bool(re.search(r"\d+\s*$", msg.header.frame_id or ""))))
            elif conn.topic == TOPIC_RESULT:
                try:
                    data["results"].append((t, json.loads(msg.data)))
                except json.JSONDecodeError as exc:
                    raise BagImportError(f"{bag}: {TOPIC_RESULT} message is not JSON: {exc}") from None
            elif conn.topic == TOPIC_INFO:
                try:
                    data["info"] = json.loads(msg.data)
                except json.JSONDecodeError as exc:
                    raise BagImportError(f"{bag}: {TOPIC_INFO} message is not JSON: {exc}") from None
    finally:
        reader_cm.close()
    return data


class _Locator:
    """Obstacle label -> world position from a ModelStates sample."""

    def __init__(self, labels, world):
        self.labels = list(labels)
        self.spec = tracked_specs(world)

    def positions(self, names, poses) -> list[tuple[float, float]]:
        index = {n: i for i, n in enumerate(names)}
        out = []
        for lab in self.labels:
            if lab in self.spec:
                model, off = self.spec[lab]
            else:
                found = [(m, o) for m, o in label_models(lab) if m in index]
                if not found:
                    raise BagImportError(f"obstacle {lab!r}: no such model in {TOPIC_STATES} "
                                         f"(models: {', '.join(names)})")
                model, off = found[0]
            if model not in index:
                raise BagImportError(f"obstacle {lab!r}: model {model!r} not in {TOPIC_STATES}")
            x, y, yaw = poses[index[model]]
            c, s = math.cos(yaw), math.sin(yaw)
            out.append((x + c * off[0] - s * off[1], y + s * off[0] + c * off[1]))
        return out


def _default_labels(states) -> list[str]:
    if not states:
        return []
    names = states[0][1]
    if BODY_MODEL in names:
        return list(BODY_OFFSETS)
    return sorted(n for n in names if re.fullmatch(r"obstacle_\d+", n))


def _step_indices(odom_t, odom_stamp, lo, hi, scans, period):
    """Indices into odom of the steps of an episode whose odom messages are odom[lo:hi]."""
    if hi <= lo:
        return []
    idx = [lo]
    if scans == "odom":
        return list(range(lo, hi))
    if scans is not None:
        for st in scans:
            j = bisect.bisect_right(odom_t, st) - 1
            if lo <= j < hi and j > idx[-1]:
                idx.append(j)
        return idx
    t0 = odom_stamp[lo]
    next_t = t0 + period
    for j in range(lo + 1, hi):
        if odom_stamp[j] >= next_t - 1e-9:
            idx.append(j)
            next_t = t0 + period * (math.floor((odom_stamp[j] - t0) / period + 1e-9) + 1)
    if idx[-1] != hi - 1:
        idx.append(hi - 1)
    return idx


def _episode_scans(goal_stamp, travel, scans, start, period=DEFAULT_PERIOD):
    """Indices into `scans` (in recorded order, which is the simulator's order: one connection) of an episode that
    starts at sim time `goal_stamp` and lasts `travel` s: the first run from `start` on whose stamps go from the
    goal's stamp up to its end without going back (a reset). None when the bag has no such run."""
    end = goal_stamp + travel
    tol = 1e-6
    i = start
    while i < len(scans):
        if abs(scans[i][1] - goal_stamp) < tol:
            run = [i]
            j = i + 1
            while run and scans[run[-1]][1] < end - tol and j < len(scans):
                if scans[j][1] < scans[run[-1]][1] - tol or scans[j][1] > end + tol:
                    break  # a reset, or past the end: not this run
                if scans[j][1] > scans[run[-1]][1] + tol:
                    run.append(j)
                j += 1
            if abs(scans[run[-1]][1] - end) < tol:
                return run
        i += 1
    return None


def _stamp_matched_steps(goal, travel, scans, start, odom, odom_t, odom_stamp, markers, markers_t, span,
                         window=100):
    """[(x, y, stamp, scan bag time, odom index or None)] of an episode's steps by header stamp (see the module
    doc), and the index of its last scan; the robot pose from the simulator's `robot` marker of the scan's stamp,
    else from the odom of that stamp, either recorded within `span` (the bag times from the episode's goal to the
    next goal: sim time restarts at every reset, so the same stamps come again in other episodes and in the zero
    commands before the first goal). None when the bag lacks the episode's scans; BagImportError when it has a
    step's scan but neither of its poses (the recorder dropped messages)."""
    if goal is None or goal.stamp is None or not scans:
        return None
    idx = _episode_scans(goal.stamp, travel, scans, start)
    if idx is None:
        return None
    out = []
    for k, i in enumerate(idx):
        st, stamp = scans[i]
        robot = _marker_points(markers, markers_t, st, stamp, ["robot"], span)
        if robot is not None:
            out.append((robot[0][0], robot[0][1], stamp, st, None))
            continue
        c = bisect.bisect_right(odom_t, st)
        near = [j for j in range(max(0, c - window), min(len(odom_t), c + window))
                if abs(odom_stamp[j] - stamp) < 1e-6 and span[0] <= odom_t[j] < span[1]]
        if not near:
            raise BagImportError(
                f"episode {goal.number}: the bag has the /scan of step {k} (stamp {stamp:.4f} s) but neither its "
                f"{TOPIC_MARKERS} nor its {TOPIC_ODOM} message: the recorder dropped messages (a `rosbag record` "
                f"that falls behind drops what its queue of 100 messages per topic cannot hold; tb3_drl.py paces a "
                f"lockstep run for it with _recorder_rate:=, or writes its own bag with _bag:=true). Give a step "
                f"period (--step-period 0.2) to import the bag resampled instead")
        j = min(near, key=lambda j: abs(odom_t[j] - st))
        out.append((odom[j][2], odom[j][3], stamp, st, j))
    return out, idx[-1]


def _marker_points(markers, markers_t, scan_t, stamp, labels, span=(-math.inf, math.inf), window=50):
    """The tracked obstacle points of the /gazebo/markers message with the scan's stamp recorded within the bag
    times `span` (nearest in bag time), or None when there is none holding every label."""
    if not markers:
        return None
    c = bisect.bisect_right(markers_t, scan_t)
    near = [m for m in markers[max(0, c - window):c + window] if abs(m[1] - stamp) < 1e-6 and
            span[0] <= m[0] < span[1] and all(lab in m[2] for lab in labels)]
    if not near:
        return None
    best = min(near, key=lambda m: abs(m[0] - scan_t))
    return [best[2][lab] for lab in labels]


def _nearest(times, t) -> int:
    k = bisect.bisect_left(times, t)
    if k == 0:
        return 0
    if k == len(times):
        return k - 1
    return k if times[k] - t < t - times[k - 1] else k - 1


def import_bag(bag, out, step_period: float | None = None, label: str | None = None) -> Path:
    """Write the run folder `out` (must not hold a run already) from `bag`; returns its path."""
    bag, out = Path(bag), Path(out)
    _check_arguments(bag, out, step_period)
    d = _read(bag)
    info = _run_info(d, bag, label)
    labels = info["obstacles"]
    steps = _StepBuilder(bag, d, labels, _Locator(labels, info.get("world")), step_period)
    info["imported_from"]["steps"] = steps.how

    out.mkdir(parents=True, exist_ok=True)
    header = step_header(labels)
    ep_lines = [EPISODES_HEADER]
    goals = sorted(d["goals"], key=lambda g: g.bag_t)
    results = sorted(d["results"], key=lambda r: r[0])
    if not results:
        raise BagImportError(f"{bag}: no {TOPIC_RESULT} message, so no finished episode")
    for rt, res in results:
        goal = _goal_of(bag, goals, rt, res)
        number, gx, gy, travel, ok, outcome = _result_fields(bag, res, goal)
        lines = steps.episode_lines(goal, travel, rt)
        info["imported_from"]["steps"] = steps.how
        (out / step_file_name(number)).write_text(header + "\n" + "".join(s + "\n" for s in lines))
        ep_lines.append(episode_line(number, gx, gy, travel, ok, outcome))
    (out / EPISODES_FILE).write_text("\n".join(ep_lines) + "\n")
    (out / RUN_JSON).write_text(run_json_text(info))
    return out


def _check_arguments(bag: Path, out: Path, step_period: float | None) -> None:
    if not bag.is_file():
        raise BagImportError(f"{bag}: no such bag file")
    if (out / EPISODES_FILE).exists():
        raise BagImportError(f"{out}: already holds a run ({EPISODES_FILE}); choose another folder")
    if step_period is not None and not step_period > 0:
        raise BagImportError(f"step period must be > 0, got {step_period}")


def _run_info(d: dict, bag: Path, label: str | None) -> dict:
    """run.json: the bag's run info (or a minimal one), the label, the obstacle labels (from the model states when
    it names none) and where it was imported from."""
    info = dict(d["info"] or {})
    if not info:
        info = {"format": FORMAT, "label": bag.stem, "finished": None}
    info["format"] = info.get("format", FORMAT)
    if label:
        info["label"] = label
    info.setdefault("label", bag.stem)
    if info.get("obstacles") is None:
        info["obstacles"] = _default_labels(d["states"])
    info["imported_from"] = {"bag": str(bag.resolve())}
    return info


def _goal_of(bag: Path, goals: list, rt: int, res: dict) -> _Goal:
    """The goal of the result at bag time `rt`: the one of its episode number, else the last one sent before it."""
    started = [g for g in goals if g.bag_t <= rt]
    if not started:
        raise BagImportError(f"{bag}: a {TOPIC_RESULT} message at {rt} ns comes before any goal")
    goal = started[-1]
    same = [g for g in goals if g.numbered and g.number == res.get("episode")]
    if same:  # by number: the goal and result topics need not be ordered against each other in bag time
        goal = same[-1]
    return goal


def _result_fields(bag: Path, res: dict, goal: _Goal) -> tuple:
    """(episode number, goal x, goal y, travel time, succeeded, outcome) of a result message."""
    try:
        episode = res.get("episode", goal.number)
        if episode is None:
            raise TypeError("no episode number (not in the result, not at the end of its goal's frame_id)")
        number = int(episode)
        gx = float(res.get("goal_x", goal.x))
        gy = float(res.get("goal_y", goal.y))
        travel = float(res["travel_time"])
        ok = res["succeeded"]
        ok = ok.strip().lower() == "true" if isinstance(ok, str) else bool(ok)
        outcome = str(res.get("outcome", default_outcome(ok)))
        if outcome not in OUTCOMES:
            raise ValueError(f"outcome {outcome!r} is not one of {', '.join(OUTCOMES)}")
    except (KeyError, TypeError, ValueError) as exc:
        raise BagImportError(f"{bag}: {TOPIC_RESULT} message {res!r} lacks a field or has a bad one: {exc}") \
            from None
    return number, gx, gy, travel, ok, outcome


class _StepBuilder:
    """The step lines of each episode from the bag's messages: which messages are steps (`how`, chosen once per
    bag and refined by the first episode whose scans match by header stamp) and where the tracked obstacles were at
    each step. Episodes follow each other in the scan sequence."""

    def __init__(self, bag: Path, d: dict, labels, locator, step_period: float | None):
        self.bag, self.d, self.labels, self.locator = bag, d, labels, locator
        self.odom = d["odom"]
        self.odom_t = [o[0] for o in self.odom]
        self.odom_stamp = [o[1] for o in self.odom]
        self.states_t = [s[0] for s in d["states"]]
        self.markers_t = [m[0] for m in d["markers"]]
        self.period = step_period or DEFAULT_PERIOD
        # the steps: at the bag times of the /scan messages, one per /odom message, or (None) every `period`
        self.scans: list[int] | Literal["odom"] | None
        if step_period is not None:
            self.scans, self.how = None, f"every {self.period} s of /odom time"
        elif d["scan"]:
            self.scans, self.how = [s[0] for s in d["scan"]], "one per /scan"
        elif len(self.odom_stamp) > 1 and float(np.median(np.diff(self.odom_stamp))) >= PER_MESSAGE_DT:
            self.scans, self.how = "odom", "one per /odom message"
        else:
            self.scans, self.how = None, f"every {self.period} s of /odom time"
        self.scan_pos = 0

    def episode_lines(self, goal: _Goal, travel: float, rt: int) -> list[str]:
        """The step lines of the episode from `goal` to its result at bag time `rt`."""
        d, odom, odom_t = self.d, self.odom, self.odom_t
        lo = bisect.bisect_left(odom_t, goal.bag_t)
        hi = bisect.bisect_right(odom_t, rt)
        matched = _stamp_matched_steps(goal, travel, d["scan"], self.scan_pos, odom, odom_t, self.odom_stamp,
                                       d["markers"], self.markers_t, self._span(goal)) \
            if self.scans is not None and self.scans != "odom" else None
        steps = None
        if matched is not None:
            steps, self.scan_pos = matched
            self.how = f"one per /scan, poses by header stamp ({TOPIC_MARKERS} or {TOPIC_ODOM})"
        if steps is None:
            steps = [(odom[j][2], odom[j][3], odom[j][1], None, j)
                     for j in _step_indices(odom_t, self.odom_stamp, lo, hi, self.scans, self.period)]
        return [step_line((x, y), self._obstacles(stamp, scan_t, j), stamp) for x, y, stamp, scan_t, j in steps]

    def _span(self, goal: _Goal) -> tuple[float, float]:
        """The bag times of an episode's messages: from its goal message to the next goal message."""
        later = [g.bag_t for g in self.d["goals"] if g.bag_t > goal.bag_t]
        return goal.bag_t, min(later, default=math.inf)

    def _obstacles(self, stamp, scan_t, j) -> list:
        """The tracked obstacle points of one step: the simulator's markers of its scan (exact), else the last model
        states sent before the scan, else (no scan) the model states nearest in bag time to its odom."""
        if not self.labels:
            return []
        d = self.d
        stamped = None if scan_t is None else _marker_points(d["markers"], self.markers_t, scan_t, stamp, self.labels)
        if stamped is None and not self.states_t:
            raise BagImportError(f"{self.bag}: obstacles {self.labels} but no {TOPIC_STATES} messages")
        if stamped is not None:
            return stamped
        k = _nearest(self.states_t, self.odom_t[j]) if scan_t is None else \
            max(0, bisect.bisect_right(self.states_t, scan_t) - 1)
        _, names, poses = d["states"][k]
        return self.locator.positions(names, poses)
