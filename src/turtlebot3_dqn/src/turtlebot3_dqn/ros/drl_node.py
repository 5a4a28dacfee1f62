"""tb3_drl.py over ROS: the GoalRunner with the ROS backend, result topics and an optional bag (rosbags)."""
from __future__ import annotations

import json
import math
import os
import time
from io import BytesIO
from pathlib import Path

import rospy
from gazebo_msgs.msg import ModelStates
from gazebo_msgs.srv import GetModelState
from geometry_msgs.msg import PointStamped, Pose, Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from tb3_sim_bullet.world import WorldError, load_world
from turtlebot3_dqn.envs.goal_marker import Respawn, RespawnError
from turtlebot3_dqn.envs.ros_backend import RosBackend, SimulatorTimeout
from turtlebot3_dqn.learning.checkpoint import CheckpointError, read_checkpoint
from turtlebot3_dqn.ros.recorders import Pacer, wait_for_recorders
from turtlebot3_dqn.runs.folder import BAG_NAME, RunFolderError, read_episodes
from turtlebot3_dqn.runs.format import EPISODES_FILE, RUN_JSON, identity_diffs
from turtlebot3_dqn.runs.goal_runner import GoalRunner, summarize, tracked_positions
from turtlebot3_dqn.runs.options import RunOptions
from turtlebot3_dqn.runs.prepare import (
    RunSetupError,
    arena_warnings,
    asked_task,
    check_world,
    goal_env,
    prepare_run,
    run_guarded,
    run_task,
)
from turtlebot3_dqn.tasks.state import yaw_from_quaternion

GOAL_TOPIC, RESULT_TOPIC, INFO_TOPIC = "/tb3_drl/goal", "/tb3_drl/result", "/tb3_drl/run_info"


class BagRecorder:
    """Writes what the evaluation needs into a ROS 1 bag: per step /odom and /gazebo/model_states, and the
    run's /tb3_drl/* messages. Raw rospy serialisation with the classes' own definitions and md5sums.

    A bag file cannot be appended to in place: with `append`, the new bag is written beside it (`<bag>.tmp`), the
    old one's messages copied in first, and it replaces the old one only on close, so an interrupted resume
    leaves the old bag as it was."""

    def __init__(self, path: Path, append: bool = False):
        from rosbags.rosbag1 import Writer  # here, not at the top: rosbags is needed only for a run with a bag
        self.path = Path(path)
        self.tmp = self.path.with_name(self.path.name + ".tmp")
        self.tmp.unlink(missing_ok=True)  # left by an interrupted resume: the bag itself is intact
        self.writer = Writer(self.tmp)
        self.writer.open()
        self.conns = {}
        self._t = 0
        for topic, cls in (("/odom", Odometry), ("/gazebo/model_states", ModelStates), (GOAL_TOPIC, PointStamped),
                           (RESULT_TOPIC, String), (INFO_TOPIC, String)):
            pkg, name = cls._type.split("/")
            self.conns[topic] = self.writer.add_connection(topic, f"{pkg}/msg/{name}", msgdef=cls._full_text,
                                                           md5sum=cls._md5sum, callerid="/tb3_drl")
        self.last_episode = -1  # of the results copied from the old bag
        self.copied = self._copy(self.path) if append and self.path.exists() else 0

    def _copy(self, old: Path) -> int:
        from rosbags.rosbag1 import Reader  # as in __init__: only a run with a bag needs rosbags
        n = 0
        with Reader(old) as reader:
            for conn, t, raw in reader.messages():
                if conn.topic in self.conns:
                    self.writer.write(self.conns[conn.topic], t, raw)
                    self._t = max(self._t, t)
                    n += 1
                    if conn.topic == RESULT_TOPIC:
                        self.last_episode = max(self.last_episode, json.loads(raw[4:].decode())["episode"])
        return n

    def write(self, topic: str, msg) -> None:
        """Record time is wall time (strictly increasing, as `rosbag record` does): sim time goes back to 0 at
        every reset, so it cannot order a bag; the messages keep their sim-time header stamps."""
        buf = BytesIO()
        msg.serialize(buf)
        self._t = max(time.time_ns(), self._t + 1)
        self.writer.write(self.conns[topic], self._t, buf.getvalue())

    def close(self) -> None:
        self.writer.close()
        os.replace(self.tmp, self.path)


def _bag_target(bag_opt, out: Path, recorded: dict) -> Path | None:
    """The bag path `bag_opt` asks for (None: no bag); RunSetupError for a missing directory, or a path that holds
    a file other than this run's bag (`recorded`: run.json's "bag")."""
    text = str(bag_opt or "").strip()
    if text.lower() in ("", "false", "0", "no", "off"):
        return None
    own = out / BAG_NAME
    path = own if text.lower() in ("true", "1", "yes", "on") else Path(text).expanduser()
    is_own = path.resolve() in (own.resolve(), Path(recorded.get("path", own)).resolve())
    if not path.parent.is_dir() and path.parent.resolve() != out.resolve():  # the out folder itself is made
        raise RunSetupError(f"bag {path}: directory {path.parent} does not exist; nothing was recorded")
    if path.exists() and not is_own:
        raise RunSetupError(f"bag {path} already exists and is not this run's bag; nothing was changed: give a "
                            f"path that does not exist yet (or {own})")
    return path


def _no_bag_for_a_complete_run(out: Path, total: int) -> RunSetupError:
    return RunSetupError(f"{out} holds a complete run ({total} episodes) recorded without a bag; a bag now would "
                         f"hold no episode. Nothing was changed: run with overwrite to record the run again with a "
                         f"bag, or use a new out folder")


def check_bag(bag_opt, out, overwrite: bool, run_meta: dict) -> None:
    """bag_plan's refusals, made before the run folder is opened (prepare_run's before_folder), so that a refused
    bag leaves the out folder as it was (or not there): a path that holds another file, a missing directory, and a
    complete run recorded without a bag. The run the folder holds is read from its run.json and episodes.txt."""
    out = Path(out).expanduser()
    old = {}
    if not overwrite and (out / RUN_JSON).is_file():
        try:
            old = json.loads((out / RUN_JSON).read_text())
        except (OSError, ValueError):
            old = {}  # RunFolder reports it
    old = old if isinstance(old, dict) else {}
    path = _bag_target(bag_opt, out, old.get("bag") or {})
    if path is None or not old or identity_diffs(old, run_meta) or path.exists():
        return
    try:
        done = len(read_episodes(out / EPISODES_FILE)) if (out / EPISODES_FILE).exists() else 0
    except RunFolderError:
        return  # RunFolder reports it
    if done >= run_meta["goals"]["count"]:
        raise _no_bag_for_a_complete_run(out, run_meta["goals"]["count"])


def bag_plan(bag_opt, folder, total: int, log):
    """(path, append) of the bag to write, or None; refuses (RunSetupError) a path that holds another file, a
    missing directory, and a bag that would hold no episode (check_bag made the same checks before the folder was
    opened). Records which episodes the bag holds in run.json."""
    recorded = folder.meta.get("bag") or {}
    path = _bag_target(bag_opt, folder.path, recorded)
    if path is None:
        return None
    done = len(folder.done)
    if done >= total:
        if path.exists():
            log(f"bag: the run is complete; its bag {path} is kept as it is")
            return None
        raise _no_bag_for_a_complete_run(folder.path, total)
    append = path.exists() and done > 0
    if append:
        first = int(recorded.get("first_episode", 0))
        log(f"bag: appending episodes {done}..{total - 1} to {path} (it holds episodes {first}..{done - 1})")
    else:
        first = done
        if done:
            log(f"bag: {path} records episodes {done}..{total - 1} only; episodes 0..{done - 1} were run "
                f"without a bag (run with overwrite for a bag of the whole run)")
    folder.meta["bag"] = {"path": str(path.resolve()), "first_episode": first}
    return path, append


class RosModelPoses:
    """Poses of the tracked obstacle models, by get_model_state on a persistent connection (exact in lockstep:
    nothing moves between the scan and the next command)."""

    def __init__(self, timeout: float):
        rospy.wait_for_service("/gazebo/get_model_state", timeout=timeout)
        self.proxy = rospy.ServiceProxy("/gazebo/get_model_state", GetModelState, persistent=True)
        self.last: dict[str, tuple[Pose, Twist]] = {}  # model name -> its pose and twist when last asked

    def pose(self, name: str):
        try:
            r = self.proxy(name, "world")
        except rospy.ServiceException:  # a persistent connection dropped: reconnect once
            self.proxy = rospy.ServiceProxy("/gazebo/get_model_state", GetModelState, persistent=True)
            r = self.proxy(name, "world")
        if not r.success:
            raise SimulatorTimeout(f"get_model_state {name!r}: {r.status_message}")
        p, q = r.pose.position, r.pose.orientation
        self.last[name] = r.pose, r.twist
        return p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)


def simulator_settings() -> dict:
    """The simulator's timing and sensor settings, read from the `gazebo` node's parameters."""
    lockstep = bool(rospy.get_param("/gazebo/lockstep", False))
    return {"mode": "ros-lockstep" if lockstep else "ros-realtime", "lockstep": lockstep,
            "real_time_factor": float(rospy.get_param("/gazebo/real_time_factor", 1.0)),
            "seed": int(rospy.get_param("/gazebo/seed", 0)),
            "lidar_beams": int(rospy.get_param("/gazebo/lidar_beams", 24)),
            "robot": str(rospy.get_param("/gazebo/robot_model", "burger")),
            "noise_seeding": str(rospy.get_param("/gazebo/noise_seeding", "fixed"))}  # kept for wander runs only


def announced_world(timeout: float):
    """The simulator's latched /gazebo/world (dict), or None when it announces none within `timeout` s."""
    try:
        msg = rospy.wait_for_message("/gazebo/world", String, timeout=timeout)
        return json.loads(msg.data)
    except (rospy.ROSException, ValueError):
        return None


def _check_task_world(opts: RunOptions, announced, log):
    """Refuse a run whose task's world is not the one running (unless allow_world_mismatch)."""
    try:
        asked = asked_task(opts)
        _meta, _sd, model_task = read_checkpoint(Path(opts.model).expanduser(), task=asked)
        task = run_task(opts, model_task, asked)
        world = load_world(task.world)
    except (CheckpointError, RunSetupError, WorldError, ValueError, KeyError, TypeError):
        return  # prepare_run reports these with the file named
    for w in check_world(task, world, announced, opts.allow_world_mismatch):
        log("warning: " + w)


def run_on_ros(opts: RunOptions, log=print, command: str = "") -> int:
    """The whole tb3_drl run; returns the exit code (0 done, 130 / 143 stopped by SIGINT / SIGTERM, 1 shut
    down by ROS). Setup problems and faults are RunSetupError (one line; the finished episodes are kept)."""
    timeout = opts.timeout
    try:
        rospy.wait_for_service("/gazebo/reset_simulation", timeout=timeout)
    except rospy.ROSException:
        raise RunSetupError(f"no simulator: /gazebo/reset_simulation not advertised within {timeout:.0f} s "
                            f"(start one, e.g. roslaunch tb3_sim_bullet turtlebot3_stage_3.launch)") from None
    settings = simulator_settings()
    announced = announced_world(min(timeout, 5.0))
    _check_task_world(opts, announced, log)

    def before_folder(task, meta):  # refusals that must leave the out folder as it was
        _check_simulator_fits(task, meta["goals"]["count"], settings)
        check_bag(opts.bag, opts.out, opts.overwrite, meta)
    prep = prepare_run(opts, settings, command, announced_world=announced, before_folder=before_folder)
    reason: list[str] = []  # why ROS shut the node down
    rospy.core.add_preshutdown_hook(reason.append)
    return run_guarded(prep, "tb3_drl.py", log, lambda intr: _run(prep, opts, settings, timeout, intr, log, reason))


def _run(prep, opts, settings, timeout, intr, log, reason) -> int:
    _warn_about_run(prep, settings, log)
    plan = bag_plan(opts.bag, prep.folder, len(prep.goals), log)
    if plan is None and len(prep.folder.done) == len(prep.goals):
        log(f"the run in {prep.folder.path} is complete ({len(prep.goals)} episodes); nothing to do")
        log("summary: " + summarize(prep.folder.done).line())
        return 0
    prep.folder.write_meta()
    topics = RunTopics(prep.folder.meta)
    link = _connect(timeout)
    recorders = wait_for_recorders((GOAL_TOPIC, RESULT_TOPIC), min(timeout, 10.0), log,
                                   tick=_clock_ticker(settings, link))
    pace = opts.recorder_rate if recorders.live and settings["lockstep"] else 0.0
    if pace:
        log(f"at most {pace:g} steps per second of wall time while {', '.join(recorders.live)} records, so that it "
            f"keeps up (recorder_rate; 0: no limit)")
    topics.bag = _open_bag(plan, topics.info, len(prep.folder.done), log)
    try:
        _drive(prep, opts, timeout, intr, log, topics, link, Pacer(pace))
        if len(prep.folder.done) == len(prep.goals):
            prep.folder.mark_finished()
            topics.publish_info(prep.folder.meta)  # the bag's run.json ends with the finish time, as the folder's
    finally:
        if topics.bag is not None:
            topics.bag.close()
        log(f"run folder: {prep.folder.path}" + (f" (bag {topics.bag.path})" if topics.bag is not None else ""))
    if len(prep.folder.done) < len(prep.goals):
        log(f"tb3_drl.py: ROS shut this node down ({'; '.join(map(str, reason)) or 'no reason given'}) after "
            f"{len(prep.folder.done)} of {len(prep.goals)} episodes; run again to resume")
        return 1
    return 0


def _check_simulator_fits(task, episodes: int, settings) -> None:
    """Refuse a simulator whose robot or lidar is not the task's, or whose fixed noise would repeat every wander
    episode (RunSetupError)."""
    if settings.get("robot") and settings["robot"] != task.robot:
        raise RunSetupError(f"the simulator runs a {settings['robot']} but task {task.name} is for a "
                            f"{task.robot}; start the simulator with model:={task.robot} (or unset "
                            f"TURTLEBOT3_MODEL)")
    if settings["lidar_beams"] != task.lidar.beams:
        raise RunSetupError(f"the simulator's lidar has {settings['lidar_beams']} beams but task {task.name} "
                            f"states hold {task.lidar.beams}; start the simulator with "
                            f"lidar_beams:={task.lidar.beams}")
    if not task.has_goal and episodes > 1 and settings.get("noise_seeding") == "fixed":
        raise RunSetupError(f"task {task.name} wanders: its {episodes} episodes all start at the spawn "
                            f"pose, and the simulator reseeds its lidar noise identically at every reset "
                            f"(noise_seeding fixed), so every episode would repeat the first; start the simulator "
                            f"with noise_seeding:=per_reset (as evaluate does for wander runs)")


def _warn_about_run(prep, settings, log) -> None:
    """Goals outside the arena, a real-time resume."""
    for w in arena_warnings(prep.goals, prep.world):
        log("warning: " + w)
    if prep.folder.done and not settings["lockstep"]:
        log("warning: resuming in real-time mode: the finished episodes are replayed, which only reproduces "
            "them in lockstep")


class RunTopics:
    """The run's /tb3_drl/* publishers (run_info latched, published at once and again with the finish time at the
    end; the goal latched, so that a subscriber that connects late still gets the goal being driven to); with `bag`
    set, every goal and result message, and the final run_info, is written to it too."""

    def __init__(self, meta: dict):
        self.goal = rospy.Publisher(GOAL_TOPIC, PointStamped, queue_size=10, latch=True)
        self.result = rospy.Publisher(RESULT_TOPIC, String, queue_size=10)
        self._info = rospy.Publisher(INFO_TOPIC, String, queue_size=1, latch=True)
        self.info = String(data=json.dumps(meta, sort_keys=True))
        self._info.publish(self.info)
        self.bag = None

    def on_goal(self, ep, x, y, t) -> None:
        msg = PointStamped()
        msg.header.stamp = rospy.Time.from_sec(t)
        msg.header.frame_id = f"episode {ep}"
        msg.point.x, msg.point.y = x, y
        self.goal.publish(msg)
        if self.bag is not None:
            self.bag.write(GOAL_TOPIC, msg)

    def publish_info(self, meta: dict) -> None:
        self.info = String(data=json.dumps(meta, sort_keys=True))
        self._info.publish(self.info)
        if self.bag is not None:
            self.bag.write(INFO_TOPIC, self.info)

    def on_result(self, r) -> None:
        msg = String(data=json.dumps({"episode": r.episode, "goal_x": r.goal_x, "goal_y": r.goal_y,
                                      "travel_time": round(r.travel_time, 3), "succeeded": r.succeeded,
                                      "outcome": r.outcome}))
        self.result.publish(msg)
        if self.bag is not None:
            self.bag.write(RESULT_TOPIC, msg)


def _open_bag(plan, info, done: int, log):
    """The BagRecorder of `bag_plan`'s plan (None: no bag); a new bag starts with run_info."""
    if plan is None:
        return None
    bag = BagRecorder(*plan)
    if not bag.copied:
        bag.write(INFO_TOPIC, info)
    elif bag.last_episode != done - 1:  # e.g. a kill -9 lost the bag of a later session
        log(f"warning: bag {bag.path} holds episodes up to {bag.last_episode}; episodes "
            f"{bag.last_episode + 1}..{done - 1} of the run folder are not in it")
    return bag


class SimulatorLink:
    """The node's connections to the simulator: the ROS backend (with the goal marker) and the model poses."""

    def __init__(self, timeout: float):
        self.backend = RosBackend(scan_timeout=timeout, service_timeout=timeout,
                                  respawn=Respawn(timeout=timeout, quiet_period=0.02))
        self.poses = RosModelPoses(timeout)


def _connect(timeout: float) -> SimulatorLink:
    """Connect to the simulator; one that does not answer is a RunSetupError."""
    try:
        return SimulatorLink(timeout)
    except (RespawnError, SimulatorTimeout, rospy.ROSException) as e:
        raise RunSetupError(f"simulator not answering: {e}") from None


def _clock_ticker(settings: dict, link: SimulatorLink):
    """What advances the ROS clock while recorders are waited for: under use_sim_time a lockstep simulator's clock
    moves only with a command, so one zero command (0.2 s); None when the clock runs by itself. The run begins
    with a reset, so this does not change its episodes."""
    if not settings["lockstep"] or not rospy.get_param("/use_sim_time", False):
        return None

    def tick():
        try:
            link.backend.send_cmd(0.0, 0.0)
            link.backend.wait_observation()
        except SimulatorTimeout as e:
            raise RunSetupError(f"simulator not answering: {e}") from None
    return tick


def _drive(prep, opts, timeout, intr, log, topics: RunTopics, link: SimulatorLink, pacer: Pacer) -> None:
    """Run the episodes not done yet (each step's probe waits for `pacer` first); a lost simulator is a
    RunSetupError."""
    backend, poses = link.backend, link.poses

    def obstacles(_pose, _t):
        pacer.step()
        return tracked_positions(prep.tracked, poses.pose)
    if topics.bag is not None:
        obstacles = _recording(obstacles, poses, topics.bag)
    env = goal_env(prep, backend, backend.range_min)
    runner = GoalRunner(env, prep.agent.greedy_action, obstacles, prep.folder,
                        reset_each_episode=opts.reset_each_episode, log=log, on_goal=topics.on_goal,
                        on_result=topics.on_result, stop_requested=rospy.is_shutdown, deferred=intr.deferred)
    try:
        runner.run(prep.goals)
    except (SimulatorTimeout, RespawnError) as e:
        raise RunSetupError(f"{e}; stopped after {len(prep.folder.done)} finished episodes (kept in "
                            f"{prep.folder.path}/episodes.txt; run again to resume)") from None


def _recording(obstacles, poses, bag):
    """Wrap the obstacle probe so that each step also writes the step's odom pose and model states to the bag."""

    def probe(robot_pose, t):
        pts = obstacles(robot_pose, t)
        odom = Odometry()
        odom.header.stamp = rospy.Time.from_sec(t)
        odom.header.frame_id, odom.child_frame_id = "odom", "base_footprint"
        x, y, yaw = robot_pose
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        bag.write("/odom", odom)
        states = ModelStates()
        for name, (pose, twist) in poses.last.items():
            states.name.append(name)
            states.pose.append(pose)
            states.twist.append(twist)
        bag.write("/gazebo/model_states", states)
        return pts
    return probe
