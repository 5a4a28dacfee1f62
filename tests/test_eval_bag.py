"""tb3_eval_gui.bag_import: a ROS 1 bag written here with rosbags' Writer -> run folder -> reader and metrics."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

import evalfixtures as fx
from tb3_eval_gui import analysis
from tb3_eval_gui.bag_import import BagImportError, MODEL_STATES_MSG, import_bag
from tb3_eval_gui.run_reader import read_run

STORE = get_typestore(Stores.ROS1_NOETIC)
STORE.register(get_types_from_msg(MODEL_STATES_MSG, "gazebo_msgs/msg/ModelStates"))
T = STORE.types
NS = 1_000_000_000
ODOM_HZ = 30
# two episodes: straight east 0.15 m/s for 2 s (goal), then north for 1 s (collision)
EPISODES = [dict(goal=(0.5, 0.0), v=(0.15, 0.0), dur=2.0, ok=True, outcome="goal"),
            dict(goal=(0.0, 1.0), v=(0.0, 0.15), dur=1.0, ok=False, outcome="collision")]
ROT = 0.5  # rad/s of the stage-3 body


def header(seq, t, frame=""):
    return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(
        round((t - int(t)) * 1e9))), frame_id=frame)


def pose(x, y, yaw=0.0):
    P = T["geometry_msgs/msg/Pose"]
    return P(position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
             orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))


def twist():
    V = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/Twist"](linear=V(x=0.0, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.0))


def odom(seq, t, x, y):
    cov = np.zeros(36)
    return T["nav_msgs/msg/Odometry"](
        header=header(seq, t, "odom"), child_frame_id="base_footprint",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(x, y), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist(), covariance=cov))


def scan(seq, t):
    return T["sensor_msgs/msg/LaserScan"](header=header(seq, t, "base_scan"), angle_min=0.0, angle_max=6.28,
                                          angle_increment=0.26, time_increment=0.0, scan_time=0.2, range_min=0.12,
                                          range_max=3.5, ranges=np.ones(24, np.float32),
                                          intensities=np.zeros(0, np.float32))


def write_bag(path, with_scan=True, with_info=True, frame_episode=True, odom_hz=ODOM_HZ):
    """Odom and model states at `odom_hz` (30 = the simulator's rate as `rosbag record` sees it; 5 = one per step
    as tb3_drl.py's own ~bag writes them), scans at 5 Hz."""
    info = {"format": "tb3_run/1", "label": "bagged", "stage": 3, "obstacles": list(fx.LABELS),
            "world": fx.stage2_geometry()}
    with Writer(path) as w:
        c = {}

        def conn(topic, typ, **kw):
            if topic not in c:
                c[topic] = w.add_connection(topic, typ, typestore=STORE, **kw)
            return c[topic]

        def put(topic, typ, msg, t):
            w.write(conn(topic, typ), int(round(t * NS)), STORE.serialize_ros1(msg, typ))

        if with_info:
            put("/tb3_drl/run_info", "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(info)), 0.001)
        t, seq = 0.01, 0
        for ep, e in enumerate(EPISODES):
            frame = f"episode {ep}" if frame_episode else ""
            put("/tb3_drl/goal", "geometry_msgs/msg/PointStamped", T["geometry_msgs/msg/PointStamped"](
                header=header(ep if not frame_episode else 7, t, frame),
                point=T["geometry_msgs/msg/Point"](x=e["goal"][0], y=e["goal"][1], z=0.0)), t)
            t_start = t + 1.0 / odom_hz
            n = int(round(e["dur"] * odom_hz))
            for k in range(n + 1):
                tk = t_start + k / odom_hz
                seq += 1
                x, y = e["v"][0] * k / odom_hz, e["v"][1] * k / odom_hz
                put("/odom", "nav_msgs/msg/Odometry", odom(seq, tk, x, y), tk)
                put("/gazebo/model_states", "gazebo_msgs/msg/ModelStates", T["gazebo_msgs/msg/ModelStates"](
                    name=["ground_plane", "obstacle", "turtlebot3_burger"],
                    pose=[pose(0, 0), pose(0, 0, ROT * tk), pose(x, y)], twist=[twist()] * 3), tk + 0.0001)
                if with_scan and k % (odom_hz // 5) == 0 and k > 0:
                    put("/scan", "sensor_msgs/msg/LaserScan", scan(seq, tk), tk + 0.0002)
            t = t_start + n / odom_hz + 0.001
            res = {"episode": ep, "goal_x": e["goal"][0], "goal_y": e["goal"][1], "travel_time": e["dur"],
                   "succeeded": e["ok"], "outcome": e["outcome"]}
            put("/tb3_drl/result", "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(res)), t)
            t += 0.5
    return path


@pytest.mark.parametrize("with_scan,odom_hz", [(True, ODOM_HZ), (False, ODOM_HZ), (False, 5)])
def test_round_trip(tmp_path, with_scan, odom_hz):
    bag = write_bag(tmp_path / "run.bag", with_scan=with_scan, odom_hz=odom_hz)
    out = import_bag(bag, tmp_path / "run")
    run = read_run(out)
    assert run.label == "bagged" and run.stage == 3 and run.world is not None
    assert [(e.number, e.succeeded, e.outcome, e.travel_time) for e in run.episodes] == [
        (0, True, "goal", 2.0), (1, False, "collision", 1.0)]
    s0 = run.steps(0)
    assert s0.labels == fx.LABELS
    # one step at the goal's spawn and then one per 0.2 s (per scan, or resampled odom): 2 s -> 11 steps
    assert len(s0) == 11
    assert np.allclose(np.diff(s0.t), 0.2, atol=1e-3)
    assert s0.robot[0] == pytest.approx([0, 0]) and s0.robot[-1] == pytest.approx([0.3, 0.0], abs=1e-3)
    # obstacle_4 is the cylinder at (+0.6, +0.6) of the rotating body
    a = ROT * (s0.t[5] + 0.0)
    c, s = math.cos(a), math.sin(a)
    assert s0.obstacles[5, 3] == pytest.approx([0.6 * c - 0.6 * s, 0.6 * s + 0.6 * c], abs=2e-3)
    m = analysis.measure(run)
    assert m.metrics[0].path_length == pytest.approx(0.3, abs=1e-3)
    assert m.metrics[1].path_length == pytest.approx(0.15, abs=1e-3)
    assert m.metrics[0].path_curvature == pytest.approx(0.0, abs=1e-6)
    assert m.metrics[0].mean_speed == pytest.approx(0.15, abs=1e-3)
    how = run.info["imported_from"]["steps"]
    assert how == ("one per /scan" if with_scan else "one per /odom message" if odom_hz == 5 else
                   "every 0.2 s of /odom time")


def test_without_run_info_and_episode_from_seq(tmp_path):
    bag = write_bag(tmp_path / "plain.bag", with_info=False, frame_episode=False)
    run = read_run(import_bag(bag, tmp_path / "plain", label="mine"))
    assert run.label == "mine" and run.obstacle_labels == fx.LABELS  # from the `obstacle` body
    assert [e.number for e in run.episodes] == [0, 1]


def test_refuses_to_overwrite_and_bad_bags(tmp_path):
    bag = write_bag(tmp_path / "run.bag")
    import_bag(bag, tmp_path / "run")
    with pytest.raises(BagImportError, match="already holds a run"):
        import_bag(bag, tmp_path / "run")
    with pytest.raises(BagImportError, match="no such bag"):
        import_bag(tmp_path / "none.bag", tmp_path / "x")
    (tmp_path / "junk.bag").write_bytes(b"not a bag")
    with pytest.raises(BagImportError, match="cannot read the bag"):
        import_bag(tmp_path / "junk.bag", tmp_path / "y")
    with Writer(tmp_path / "empty.bag") as w:
        w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=STORE)
    with pytest.raises(BagImportError, match="no /tb3_drl/goal topic"):
        import_bag(tmp_path / "empty.bag", tmp_path / "z")


def test_cli_import_bag(tmp_path):
    bag = write_bag(tmp_path / "run.bag")
    from tb3_eval_gui import cli
    assert cli.main(["--import-bag", str(bag), str(tmp_path / "cli_run")]) == 0
    assert (tmp_path / "cli_run" / "1.txt").exists()
    r = subprocess.run([sys.executable, "-m", "tb3_eval_gui", "--import-bag", str(tmp_path / "nope.bag"),
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=60,
                       env={"PYTHONPATH": ":".join(sys.path), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 2 and "no such bag file" in r.stderr


def write_sim_time_bag(path, drop_odom_of=None):
    """A bag as a plain `rosbag record -a` under use_sim_time writes it beside a lockstep tb3_drl.py run with a
    reset before each episode: zero-command ticks at (0, 0) before the first goal, then two episodes whose sim time
    (and so the stamps and the record times) starts again at the same tick. `drop_odom_of=(episode, step)` leaves
    that step's /odom out, as a recorder that fell behind drops it."""
    info = {"format": "tb3_run/1", "label": "sim_time", "stage": 1, "obstacles": []}
    tick, step = 1 / 30, 0.2
    with Writer(path) as w:
        c = {}

        def put(topic, typ, msg, t):
            if topic not in c:
                c[topic] = w.add_connection(topic, typ, typestore=STORE)
            w.write(c[topic], int(round(t * NS)), STORE.serialize_ros1(msg, typ))

        seq = 0
        for k in range(6):  # the recorder wait's zero commands: the same stamps as the episodes' steps
            seq += 1
            put("/odom", "nav_msgs/msg/Odometry", odom(seq, tick + k * step, 0.0, 0.0), tick + k * step)
            put("/scan", "sensor_msgs/msg/LaserScan", scan(seq, tick + k * step), tick + k * step + 1e-4)
        put("/tb3_drl/run_info", "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(info)), 1.1)
        for ep, (vx, vy) in enumerate([(0.1, 0.0), (0.0, 0.1)]):
            put("/tb3_drl/goal", "geometry_msgs/msg/PointStamped", T["geometry_msgs/msg/PointStamped"](
                header=header(ep, tick, f"episode {ep}"), point=T["geometry_msgs/msg/Point"](x=1.0, y=1.0, z=0.0)),
                tick)
            for k in range(5):
                t = tick + k * step
                seq += 1
                if drop_odom_of != (ep, k):
                    put("/odom", "nav_msgs/msg/Odometry", odom(seq, t, vx * k * step, vy * k * step), t)
                put("/scan", "sensor_msgs/msg/LaserScan", scan(seq, t), t + 1e-4)
            res = {"episode": ep, "goal_x": 1.0, "goal_y": 1.0, "travel_time": 4 * step, "succeeded": False,
                   "outcome": "collision"}
            put("/tb3_drl/result", "std_msgs/msg/String", T["std_msgs/msg/String"](data=json.dumps(res)),
                tick + 4 * step + 2e-4)
    return path


def test_a_sim_time_bag_takes_each_step_from_its_own_episode(tmp_path):
    run = read_run(import_bag(write_sim_time_bag(tmp_path / "all.bag"), tmp_path / "run"))
    assert "poses by header stamp" in run.info["imported_from"]["steps"]
    for ep, axis in ((0, 0), (1, 1)):
        robot = run.steps(ep).robot
        assert len(robot) == 5
        assert robot[:, axis] == pytest.approx([0.1 * 0.2 * k for k in range(5)], abs=1e-9), ep


def test_a_step_the_recorder_dropped_is_an_error_not_a_pose_of_another_episode(tmp_path):
    """Before: the step took the odom of the same stamp from the zero commands before the first goal ((0, 0))."""
    bag = write_sim_time_bag(tmp_path / "dropped.bag", drop_odom_of=(0, 3))
    with pytest.raises(BagImportError, match=r"episode 0: the bag has the /scan of step 3 .* the recorder dropped"):
        import_bag(bag, tmp_path / "run")
    assert not (tmp_path / "run" / "episodes.txt").exists()
