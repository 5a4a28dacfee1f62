"""The simulator node through ROS: a real master, the real node, real service calls and the real CLI tools."""
import math
import subprocess
import threading
import time
import xmlrpc.client

import pytest
import yaml

from tb3_sim_bullet.harness import WORKSPACE, free_port, node_output, start_node, start_simulator, stop_process

GOAL_SDF = (WORKSPACE / "src" / "tb3_sim_bullet" / "models" / "goal_box" / "model.sdf").read_text()
SIM = ["rosrun", "tb3_sim_bullet", "gazebo_sim"]


class Collector:
    """Keeps every message of one topic; wait_for() has a deadline and names what it waited for."""

    def __init__(self, rospy, topic, msg_class):
        self.msgs = []
        self._cond = threading.Condition()
        self.topic = topic
        self.sub = rospy.Subscriber(topic, msg_class, self._on_msg, queue_size=1000, tcp_nodelay=True)

    def _on_msg(self, msg):
        with self._cond:
            self.msgs.append(msg)
            self._cond.notify_all()

    def wait_connected(self, timeout=30.0):
        deadline = time.monotonic() + timeout
        while self.sub.get_num_connections() == 0:
            if time.monotonic() > deadline:
                raise TimeoutError(f"waited {timeout} s for a publisher of {self.topic} to connect")
            time.sleep(0.02)

    def wait_for(self, pred, what, timeout=30.0):
        with self._cond:
            if not self._cond.wait_for(lambda: pred(self.msgs), timeout):
                raise TimeoutError(f"waited {timeout} s on {self.topic} for {what} (have {len(self.msgs)} messages)")
            return list(self.msgs)

    def clear(self):
        with self._cond:
            self.msgs.clear()

    def close(self):
        self.sub.unregister()


def stamp(msg):
    return msg.header.stamp.to_sec() if hasattr(msg, "header") else msg.clock.to_sec()


def wait_publisher_sees(pub, timeout=30.0):
    deadline = time.monotonic() + timeout
    while pub.get_num_connections() == 0:
        if time.monotonic() > deadline:
            raise TimeoutError(f"waited {timeout} s for a subscriber of {pub.name}")
        time.sleep(0.02)


def stop_sim(proc):
    alive = proc.poll() is None
    stop_process(proc)
    assert alive, f"the simulator died:\n{node_output(proc)[-3000:]}"


def run_cli(argv, env, timeout=30):
    return subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="class")
def lockstep_sim(ros_master, rospy_node):
    proc = start_simulator(ros_master, 4, seed=3, log_name="sim_lockstep")
    yield proc
    stop_sim(proc)


@pytest.fixture(scope="class")
def realtime_sim(ros_master, rospy_node):
    proc = start_simulator(ros_master, 3, lockstep=False, params={"real_time_factor": 4.0}, log_name="sim_realtime")
    yield proc
    stop_sim(proc)


def services(rospy):
    from gazebo_msgs.srv import SpawnModel, DeleteModel, SetModelState, GetModelState
    from std_srvs.srv import Empty
    S = rospy.ServiceProxy
    return {"reset": S("/gazebo/reset_simulation", Empty), "reset_world": S("/gazebo/reset_world", Empty),
            "pause": S("/gazebo/pause_physics", Empty), "unpause": S("/gazebo/unpause_physics", Empty),
            "spawn": S("/gazebo/spawn_sdf_model", SpawnModel), "delete": S("/gazebo/delete_model", DeleteModel),
            "set": S("/gazebo/set_model_state", SetModelState), "get": S("/gazebo/get_model_state", GetModelState)}


def pose_msg(x, y, yaw=0.0):
    from geometry_msgs.msg import Pose
    p = Pose()
    p.position.x, p.position.y = x, y
    p.orientation.z, p.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return p


@pytest.mark.usefixtures("lockstep_sim")
class TestLockstep:
    def setup_method(self):
        import rospy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan
        self.rospy = rospy
        self.srv = services(rospy)
        self.scan = Collector(rospy, "/scan", LaserScan)
        self.odom = Collector(rospy, "/odom", Odometry)
        self.clock = Collector(rospy, "/clock", Clock)
        self.cmd = rospy.Publisher("/cmd_vel", Twist, queue_size=10, tcp_nodelay=True)
        for c in (self.scan, self.odom, self.clock):
            c.wait_connected()
        wait_publisher_sees(self.cmd)

    def teardown_method(self):
        for c in (self.scan, self.odom, self.clock):
            c.close()
        self.cmd.unregister()

    def send(self, v, w=0.0):
        from geometry_msgs.msg import Twist
        t = Twist()
        t.linear.x, t.angular.z = v, w
        self.cmd.publish(t)

    def reset_and_first_scan(self):
        self.scan.clear()
        self.odom.clear()
        self.srv["reset"]()
        # a scan of the period before the reset may still be in flight: the reset's own is the one stamped 0, and
        # once it is here no older one can come (one connection keeps its order), so scans are counted from it
        msgs = self.scan.wait_for(lambda m: any(stamp(s) == 0.0 for s in m),
                                  "the scan stamped 0 published at once after reset_simulation")
        return next(s for s in msgs if stamp(s) == 0.0)

    def test_one_scan_period_per_cmd_vel(self):
        first = self.reset_and_first_scan()
        assert stamp(first) == 0.0 and first.header.frame_id == "base_scan" and len(first.ranges) == 24
        # the reset's /clock reads one tick, never 0: Gazebo's World::Reset sets the time to 0, and its next step
        # adds one physics step before gazebo_ros publishes /clock (a sim-time rosbag record dies on a time of 0)
        clocks = self.clock.wait_for(lambda m: any(abs(stamp(c) - 1 / 30) < 1e-9 for c in m), "the reset's /clock")
        assert all(stamp(c) > 0 for c in clocks)
        self.clock.clear()
        assert first.angle_max == pytest.approx(6.28319) and first.angle_increment == pytest.approx(6.28319 / 23)
        for k in (1, 2, 3):
            self.scan.clear()
            self.odom.clear()
            self.send(0.1)
            scans = self.scan.wait_for(lambda m: len(m) >= 1, f"the scan of period {k}")
            # odometry of an earlier period may still be in flight on its own connection: keep this period's
            in_period = lambda m: [o for o in m if stamp(o) > 0.2 * (k - 1) + 1e-9]  # noqa: E731
            odoms = in_period(self.odom.wait_for(lambda m: len(in_period(m)) >= 6, f"six odometry messages of period {k}"))
            assert stamp(scans[0]) == pytest.approx(0.2 * k, abs=1e-9)
            assert [round(stamp(o) * 30) for o in odoms] == list(range(6 * k - 5, 6 * k + 1))
            assert stamp(odoms[-1]) == stamp(scans[0])  # clients match scan and odom by stamp
            clocks = self.clock.wait_for(lambda m: any(abs(stamp(c) - 0.2 * k) < 1e-9 for c in m),
                                         f"/clock at the end of period {k}")
            # lockstep publishes /clock once per period, at its end (not at the five inner ticks); one tick is the
            # reset's (and what a subscriber connecting before the first command is sent)
            assert not [c for c in clocks if 0.2 * (k - 1) + 1e-9 < stamp(c) < 0.2 * k - 1e-9
                        and abs(stamp(c) - 1 / 30) > 1e-9]
        time.sleep(0.5)
        assert len(self.scan.msgs) == 1  # lockstep: nothing more until the next command
        o = self.odom.msgs[-1]
        assert o.header.frame_id == "odom" and o.child_frame_id == "base_footprint"
        assert o.pose.pose.position.x == pytest.approx(-0.7 + 0.1 * 0.6) and o.twist.twist.linear.x == 0.1
        assert o.pose.covariance[0] == 1e-5 and o.pose.covariance[35] == 1e-3 and o.pose.covariance[14] == 1e12
        assert stamp(self.clock.msgs[-1]) == pytest.approx(0.6)

    def test_a_new_clock_subscriber_gets_the_time_at_once(self, ros_master):
        """In lockstep /clock moves only with a command; a node that starts meanwhile (a use_sim_time rosbag record
        waits for its first /clock) is sent the current time when it connects."""
        self.reset_and_first_scan()
        for k in range(2):
            self.send(0.0)
            self.scan.wait_for(lambda m, t=0.2 * (k + 1): any(abs(stamp(s) - t) < 1e-9 for s in m),
                               f"the scan of period {k + 1}")
        r = run_cli(["rostopic", "echo", "-n", "1", "/clock"], ros_master.env, timeout=60)
        assert r.returncode == 0, r.stderr
        assert yaml.safe_load(r.stdout.split("---")[0])["clock"] == {"secs": 0, "nsecs": 400_000_000}

    def test_world_and_model_properties(self):
        """/gazebo/get_world_properties and /gazebo/get_model_properties, with Gazebo's service types (md5sums in
        test_workspace.py) and answers."""
        from gazebo_msgs.srv import GetModelProperties, GetWorldProperties
        from tb3_sim_bullet.simulator import Simulator
        world = self.rospy.ServiceProxy("/gazebo/get_world_properties", GetWorldProperties)
        model = self.rospy.ServiceProxy("/gazebo/get_model_properties", GetModelProperties)
        self.reset_and_first_scan()
        w = world()
        assert w.success and w.rendering_enabled and w.sim_time == 0.0  # the state's time: 0 after a reset
        with Simulator("stage_4") as core:
            assert w.model_names == core.model_names()  # load order, the robot last, as /gazebo/model_states
        self.send(0.0)
        self.scan.wait_for(lambda m: any(abs(stamp(s) - 0.2) < 1e-9 for s in m), "the scan of period 1")
        assert world().sim_time == pytest.approx(0.2)
        r = model("turtlebot3_burger")
        assert r.success and r.status_message == "GetModelProperties: got properties" and not r.is_static
        # the URDF as Gazebo makes a model of it: links fixed to their parent are merged into it
        assert r.body_names == ["base_footprint", "wheel_left_link", "wheel_right_link"]
        assert r.joint_names == ["wheel_left_joint", "wheel_right_joint"] and "base_link" in r.geom_names
        r = model("obstacle_1")
        assert r.success and not r.is_static and r.body_names == ["link"] and r.geom_names == ["cylinder"]
        r = model("turtlebot3_plaza")
        assert r.success and r.is_static and "Wall_0" in r.geom_names and r.joint_names == []
        assert r.parent_model_name == "" and r.child_model_names == [] and r.canonical_body_name == ""
        r = model("nope")
        assert not r.success and r.status_message == "GetModelProperties: model does not exist"
        assert self.srv["spawn"]("goal", GOAL_SDF, "", pose_msg(0.6, 0.0), "world").success
        try:
            assert world().model_names[-1] == "goal"  # spawn order
            r = model("goal")
            assert r.success and r.is_static and r.geom_names == []  # the marker has no collision
        finally:
            self.srv["delete"]("goal")

    def test_reset_semantics_and_reproducible_scans(self, request):
        first = self.reset_and_first_scan()
        r = self.srv["spawn"]("goal", GOAL_SDF, "robotos_name_space", pose_msg(0.6, 0.0), "world")
        assert r.success, r.status_message
        # the class's simulator is shared: a failure below must not leave the goal to the next test
        request.addfinalizer(lambda: self.srv["delete"]("goal"))
        runs = []
        for _ in range(2):
            self.scan.clear()
            for k in range(5):
                self.send(0.15, 0.75)
                self.scan.wait_for(lambda m, n=k + 1: len(m) >= n, f"scan {k + 1}")
            runs.append([tuple(s.ranges) for s in self.scan.msgs])
            robot = self.srv["get"]("turtlebot3_burger", "")
            assert robot.success and robot.pose.position.x != pytest.approx(-0.7)
            again = self.reset_and_first_scan()
            assert stamp(again) == 0.0 and tuple(again.ranges) == tuple(first.ranges)
            robot = self.srv["get"]("turtlebot3_burger", "")
            assert (robot.pose.position.x, robot.pose.position.y, robot.twist.angular.z) == (-0.7, 0.0, 0.0)
            ob = self.srv["get"]("obstacle_1", "")
            assert (ob.pose.position.x, ob.pose.position.y) == (2.0, 2.0)
            goal = self.srv["get"]("goal", "")
            assert goal.success and goal.pose.position.x == pytest.approx(0.6)  # spawned models stay
        assert runs[0] == runs[1]  # same seed, same commands -> same scans
        self.scan.clear()  # (the reset's own scan is still here: wait for the step this command makes)
        self.send(0.15, 0.75)
        self.scan.wait_for(lambda m: any(stamp(x) > 0.0 for x in m), "the scan of the step of (0.15, 0.75)")
        self.reset_and_first_scan()
        self.scan.clear()
        self.send(float("nan"))  # ignored, so the robot runs on the command left by the reset: zero
        self.scan.wait_for(lambda m: len(m) >= 1, "a scan")
        assert self.srv["get"]("turtlebot3_burger", "").pose.position.x == -0.7
        assert self.srv["delete"]("goal").success

    def test_spawn_delete_set_get_and_bad_requests(self, lockstep_sim):
        self.reset_and_first_scan()
        box = ("<sdf version='1.6'><model name='b'><static>1</static><link name='l'><collision name='c'><geometry>"
               "<box><size>0.2 0.2 0.5</size></box></geometry></collision></link></model></sdf>")
        assert self.srv["spawn"]("box", box, "", pose_msg(0.0, 0.0), "").success
        self.scan.clear()
        self.send(0.0)
        scan = self.scan.wait_for(lambda m: len(m) >= 1, "a scan with the box")[0]
        assert scan.ranges[0] == pytest.approx(-0.1 - (-0.732), abs=0.05)  # its face at x = -0.1, base_scan at -0.732
        for resp in (self.srv["spawn"]("box", box, "", pose_msg(1, 1), ""),
                     self.srv["spawn"]("bad", "<sdf><model", "", pose_msg(1, 1), ""),
                     self.srv["spawn"]("mesh", "<sdf><model name='m'><link name='l'><collision name='c'><geometry>"
                                       "<mesh><uri>x.dae</uri></mesh></geometry></collision></link></model></sdf>",
                                       "", pose_msg(1, 1), ""),
                     self.srv["delete"]("nothing"), self.srv["get"]("nothing", "")):
            assert resp.success is False and resp.status_message
        from gazebo_msgs.msg import ModelState
        ms = ModelState(model_name="nothing")
        assert self.srv["set"](ms).success is False
        ms = ModelState(model_name="obstacle_2", pose=pose_msg(-1.0, -1.5))
        ms.twist.linear.y = 0.5
        r = self.srv["set"](ms)
        assert r.success, r.status_message
        self.scan.clear()
        self.send(0.0)
        self.scan.wait_for(lambda m: len(m) >= 1, "a scan")
        ob = self.srv["get"]("obstacle_2", "")
        # set_model_state took the model over from its scripted loop; 0.5 m/s braked by ground friction (mu 1) stops
        # after v^2 / (2 mu g); x stays where it was set
        assert ob.pose.position.y == pytest.approx(-1.5 + 0.5 ** 2 / (2 * 9.81), rel=1e-9)
        assert ob.pose.position.x == pytest.approx(-1.0) and ob.twist.linear.y == 0.0
        rel = self.srv["get"]("obstacle_2", "box")
        assert rel.success and rel.pose.position.x == pytest.approx(ob.pose.position.x)
        # the topic form (as the reference mover nodes use it)
        pub = self.rospy.Publisher("/gazebo/set_model_state", ModelState, queue_size=1)
        wait_publisher_sees(pub)
        pub.publish(ModelState(model_name="box", pose=pose_msg(1.5, -2.0)))
        deadline = time.monotonic() + 5
        while self.srv["get"]("box", "").pose.position.x != 1.5:
            assert time.monotonic() < deadline, "waited 5 s for the set_model_state topic to move the box"
            time.sleep(0.02)
        pub.unregister()
        assert self.srv["delete"]("box").success
        assert lockstep_sim.poll() is None

    def test_nan_cmd_vel_is_ignored(self, lockstep_sim):
        self.reset_and_first_scan()
        self.scan.clear()
        self.send(float("nan"), 1.0)
        scan = self.scan.wait_for(lambda m: len(m) >= 1, "the scan after a NaN command (lockstep still steps)")[0]
        assert stamp(scan) == pytest.approx(0.2)
        robot = self.srv["get"]("turtlebot3_burger", "")
        assert (robot.pose.position.x, robot.pose.orientation.z) == (-0.7, 0.0)
        deadline = time.monotonic() + 5
        while "non-finite cmd_vel" not in node_output(lockstep_sim):
            assert time.monotonic() < deadline, "waited 5 s for the warning about the NaN command"
            time.sleep(0.05)

    def test_model_states_every_tick(self):
        from gazebo_msgs.msg import ModelStates
        states = Collector(self.rospy, "/gazebo/model_states", ModelStates)
        states.wait_connected()
        states.clear()
        self.reset_and_first_scan()
        # the reset publishes one model_states message of its own, on a connection of its own: let it arrive first
        states.wait_for(lambda m: len(m) >= 1, "the model_states message of the reset")
        states.clear()
        self.send(0.0)
        msgs = states.wait_for(lambda m: len(m) >= 6, "six model_states messages in one period")
        assert msgs[-1].name == ["ground_plane", "turtlebot3_plaza", "obstacle_1", "obstacle_2", "turtlebot3_burger"]
        assert msgs[-1].pose[2].position.x == pytest.approx(2.0 - 2 * 0.005)  # two loop steps in 0.2 s
        time.sleep(0.3)
        assert len(states.msgs) == 6
        states.clear()  # lockstep: a spawn is announced at once, without a command
        assert self.srv["spawn"]("goal", GOAL_SDF, "", pose_msg(0.5, 0.5), "").success
        msgs = states.wait_for(lambda m: len(m) >= 1, "model_states announcing the spawned goal")
        assert msgs[-1].name[-1] == "goal"
        assert self.srv["delete"]("goal").success
        states.wait_for(lambda m: len(m) >= 2 and "goal" not in m[-1].name, "model_states without the goal")
        states.close()


@pytest.mark.usefixtures("realtime_sim")
class TestRealTime:
    def test_topic_rates_in_sim_time(self, rospy_node):
        from gazebo_msgs.msg import ModelStates
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import LaserScan
        from tf2_msgs.msg import TFMessage
        cs = {n: Collector(rospy_node, t, c) for n, t, c in (("clock", "/clock", Clock), ("odom", "/odom", Odometry),
                                                             ("scan", "/scan", LaserScan), ("tf", "/tf", TFMessage),
                                                             ("states", "/gazebo/model_states", ModelStates))}
        for c in cs.values():
            c.wait_connected()
        for c in cs.values():
            c.clear()
        # a window of 8 s of sim time (2 s of wall time at real_time_factor 4), however long a loaded machine takes
        t0 = time.monotonic()
        cs["clock"].wait_for(lambda m: len(m) >= 2 and stamp(m[-1]) - stamp(m[0]) >= 8.0, "8 s of sim time",
                             timeout=240.0)
        wall = time.monotonic() - t0
        got = {n: list(c.msgs) for n, c in cs.items()}
        for c in cs.values():
            c.close()
        odom = [round(stamp(m) * 30) for m in got["odom"]]
        assert len(odom) > 200 and odom == list(range(odom[0], odom[0] + len(odom)))  # 30 Hz, none skipped
        scans = [stamp(m) for m in got["scan"]]
        assert len(scans) >= 35 and all(abs(b - a - 0.2) < 1e-6 for a, b in zip(scans, scans[1:]))  # 5 Hz
        sim_span = stamp(got["clock"][-1]) - stamp(got["clock"][0])
        # real_time_factor 4 is a ceiling: the loop never runs ahead of it. There is no floor: a busy machine slows
        # it (it fell to 2.3x beside stress-ng --cpu 2), and then it restarts its pacing instead of rushing on
        assert sim_span / wall < 1.3 * 4.0
        assert abs(len(got["states"]) - len(got["odom"])) <= 3 and abs(len(got["clock"]) - len(odom)) <= 3
        tf = got["tf"][-1].transforms
        assert [(t.header.frame_id, t.child_frame_id) for t in tf] == [("odom", "base_footprint"),
                                                                       ("base_footprint", "base_scan")]
        assert tf[1].transform.translation.x == -0.032 and tf[1].transform.translation.z == pytest.approx(0.182)

    def test_pause_stops_clock(self, rospy_node):
        from rosgraph_msgs.msg import Clock
        srv = services(rospy_node)
        clock = Collector(rospy_node, "/clock", Clock)
        clock.wait_connected()
        try:
            srv["pause"]()
            time.sleep(0.2)
            n = len(clock.msgs)
            time.sleep(0.5)
            assert len(clock.msgs) == n
            srv["unpause"]()
            clock.wait_for(lambda m: len(m) > n + 5, "/clock to run again after unpause_physics")
        finally:
            srv["unpause"]()
            clock.close()

    def test_cli_tools(self, ros_master):
        env = ros_master.env
        r = run_cli(["rosservice", "call", "/gazebo/reset_simulation"], env)
        assert r.returncode == 0, r.stderr
        r = run_cli(["rostopic", "echo", "-n1", "/scan"], env)
        assert r.returncode == 0 and 'frame_id: "base_scan"' in r.stdout and "ranges: [" in r.stdout, r.stderr
        r = run_cli(["rosservice", "call", "/gazebo/spawn_sdf_model",
                     "{model_name: goal, model_xml: '" + GOAL_SDF.replace("'", '"') + "', "
                     "initial_pose: {position: {x: 0.5, y: -1.0}}, reference_frame: world}"], env)
        assert r.returncode == 0 and "success: True" in r.stdout, r.stdout + r.stderr
        r = run_cli(["rosservice", "call", "/gazebo/get_model_state", "{model_name: goal}"], env)
        assert "success: True" in r.stdout and "x: 0.5" in r.stdout, r.stdout + r.stderr
        r = run_cli(["rosservice", "call", "/gazebo/delete_model", "{model_name: goal}"], env)
        assert "success: True" in r.stdout, r.stdout + r.stderr
        r = run_cli(["rosservice", "call", "/gazebo/delete_model", "{model_name: goal}"], env)
        assert "success: False" in r.stdout and "no model named 'goal'" in r.stdout, r.stdout + r.stderr


def test_without_master_one_clear_line(ros_master):
    env = dict(ros_master.env, ROS_MASTER_URI=f"http://127.0.0.1:{free_port()}")
    r = subprocess.run(SIM, env=env, capture_output=True, text=True, timeout=120)  # rospy alone would wait for ever
    assert r.returncode != 0
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "no ROS master" in lines[0] and "roscore" in lines[0], r.stderr


def test_bad_world_parameter_fails_clearly(ros_master):
    proc = start_node(SIM + ["_world:=stage_9", "__name:=gazebo_bad_world"], ros_master, log_name="sim_bad_world")
    try:
        assert proc.wait(30) != 0
        assert "stage_9: no such world" in node_output(proc)
    finally:
        stop_process(proc)
        try:
            xmlrpc.client.ServerProxy(ros_master.uri).deleteParam("/pytest", "/gazebo_bad_world")
        except Exception:
            pass


def test_stage_launch_file(fresh_master):
    proc = start_simulator(fresh_master, 4, seed=2, launch=True, timeout=40, log_name="launch_stage_4")
    try:
        assert fresh_master.get_param("/use_sim_time") is True
        assert fresh_master.get_param("/gazebo/lockstep") is True and fresh_master.get_param("/gazebo/seed") == 2
        r = run_cli(["rosservice", "call", "/gazebo/get_model_state", "{model_name: turtlebot3_burger}"],
                    fresh_master.env)
        assert "success: True" in r.stdout and "x: -0.7" in r.stdout, r.stdout + r.stderr
        deadline = time.monotonic() + 30  # one line at the start says how time runs and how to change it
        while "lockstep:=false (launch files)" not in node_output(proc):
            assert time.monotonic() < deadline, node_output(proc)[-2000:]
            time.sleep(0.1)
        assert "each /cmd_vel message advances the simulation by one 0.2 s scan period" in node_output(proc)
    finally:
        stop_process(proc)


@pytest.mark.parametrize("stage,x", [(1, 0.0), (2, 0.0), (3, 0.0), (4, -0.7)])
def test_launch_file_parameters(ros_master, stage, x):
    r = run_cli(["roslaunch", "--dump-params", "tb3_sim_bullet", f"turtlebot3_stage_{stage}.launch",
                 "real_time_factor:=10", "gui:=false"], ros_master.env)
    assert r.returncode == 0, r.stderr
    params = yaml.safe_load(r.stdout)
    assert params["/use_sim_time"] is True and params["/gazebo/world"] == f"stage_{stage}"
    # lockstep by default (as the README says), real time with lockstep:=false
    assert params["/gazebo/x_pos"] == x and params["/gazebo/y_pos"] == 0.0 and params["/gazebo/lockstep"] is True
    assert params["/gazebo/real_time_factor"] == 10.0 and params["/gazebo/scripted_motion"] is True
    # the robot's URDF is loaded (as ROBOTIS' launch files do) and robot_state_publisher publishes base_scan's tf
    assert "turtlebot3_burger" in params["/robot_description"] and params["/gazebo/publish_scan_tf"] is False
    r = run_cli(["roslaunch", "--dump-params", "tb3_sim_bullet", f"turtlebot3_stage_{stage}.launch", "lockstep:=false",
                 "robot_description:=false"], ros_master.env)
    params = yaml.safe_load(r.stdout)
    assert params["/gazebo/lockstep"] is False and "/robot_description" not in params
    assert params["/gazebo/publish_scan_tf"] is True  # then the simulator publishes base_footprint -> base_scan
    r = run_cli(["roslaunch", "--nodes", "tb3_sim_bullet", f"turtlebot3_stage_{stage}.launch"], ros_master.env)
    assert r.stdout.split() == ["/gazebo", "/robot_state_publisher"], r.stdout + r.stderr
