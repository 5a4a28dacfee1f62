"""Stage 3 through ROS: the group's mean rate in lockstep (scripted kicks) and in real time under a mover node (ours,
and the reference's loop restated), the hand-over from the script to the mover, and a set twist braked by friction."""
import math
import sys
import time

import pytest

from tb3_sim_bullet.harness import WORKSPACE, node_output, start_node, start_simulator, stop_process
from tb3_sim_bullet.transforms import yaw_from_quat
from test_sim_ros import services, stop_sim, pose_msg

from tb3_sim_bullet import friction

G = 9.81


def yaw_of(pose):
    q = pose.orientation
    return yaw_from_quat((q.x, q.y, q.z, q.w))


def measure_rate(get, sim_seconds, wall_timeout):
    """Mean spin rate of `obstacle` over `sim_seconds` of sim time, from get_model_state (stamped) sampled often
    enough to unwrap; returns (rate, sim seconds covered)."""
    first = get("obstacle", "")
    t0 = prev_t = first.header.stamp.to_sec()
    prev, total = yaw_of(first.pose), 0.0
    deadline = time.monotonic() + wall_timeout
    while prev_t - t0 < sim_seconds:
        assert time.monotonic() < deadline, f"sim time advanced only {prev_t - t0:.1f} s in {wall_timeout} s of wall time"
        time.sleep(0.05)
        r = get("obstacle", "")
        y = yaw_of(r.pose)
        total += math.atan2(math.sin(y - prev), math.cos(y - prev))
        prev, prev_t = y, r.header.stamp.to_sec()
    return total / (prev_t - t0), prev_t - t0


def test_lockstep_scripted_kicks_turn_the_group_at_the_cores_rate(ros_master, rospy_node):
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import LaserScan
    sim = start_simulator(ros_master, 3, log_name="sim_stage3_lockstep")
    try:
        srv = services(rospy_node)
        srv["reset"]()
        scans = []
        sub = rospy_node.Subscriber("/scan", LaserScan, scans.append, queue_size=100)
        pub = rospy_node.Publisher("/cmd_vel", Twist, queue_size=1)
        deadline = time.monotonic() + 30
        while pub.get_num_connections() == 0 or sub.get_num_connections() == 0:
            assert time.monotonic() < deadline, "no connection to the simulator's /cmd_vel and /scan"
            time.sleep(0.02)
        periods = 150  # 30 s of sim time
        for i in range(periods):
            n = len(scans)
            pub.publish(Twist())
            while len(scans) == n:
                assert time.monotonic() < deadline + 120, f"no scan after command {i}"
                time.sleep(0.001)
        r = srv["get"]("obstacle", "")
        sub.unregister()
        pub.unregister()
    finally:
        stop_sim(sim)
    assert r.header.stamp.to_sec() == pytest.approx(30.0)
    from tb3_sim_bullet.simulator import Simulator
    with Simulator("stage_3") as core:
        core.advance(30 * 30)
        expect = core.get_model_state("obstacle")[0]
    assert (r.pose.orientation.z, r.pose.orientation.w) == pytest.approx((expect[5], expect[6]), abs=1e-12)
    assert 0.095 < yaw_of(r.pose) / 30.0 < 0.11


@pytest.mark.parametrize("mover", ["ours", "reference"])
def test_a_mover_node_takes_over_and_turns_the_group_as_in_gazebo(ros_master, rospy_node, mover):
    """Real time at factor 1, the world's script on (as a user who also starts the reference's mover has it): the
    mover takes the group over (one log line) and the two do not add up: ~0.10 rad/s of sim time, as in Gazebo
    (0.5^2 / (2 alpha T), alpha 9.1-11.8 rad/s^2, T ~0.115 s; more latency on a loaded machine means fewer kicks)."""
    sim = start_simulator(ros_master, 3, lockstep=False, params={"real_time_factor": 1.0},
                          log_name=f"sim_stage3_rt_{mover}")
    argv = (["rosrun", "turtlebot3_dqn", "moving_obstacle"] if mover == "ours"
            else [sys.executable, str(WORKSPACE / "tests" / "reference_style_mover.py")])
    node = start_node(argv, ros_master, log_name=f"mover_{mover}")
    try:
        get = services(rospy_node)["get"]
        deadline = time.monotonic() + 60
        while "now driven by set_model_state" not in node_output(sim):
            assert node.poll() is None, f"the mover died:\n{node_output(node)[-2000:]}"
            assert time.monotonic() < deadline, f"no hand-over logged:\n{node_output(sim)[-2000:]}"
            time.sleep(0.1)
        rate, covered = measure_rate(get, 12.0, wall_timeout=90)
    finally:
        stop_process(node)
        stop_sim(sim)
    assert node_output(sim).count("now driven by set_model_state") == 1
    lo = friction.kick_mean_rate(0.5, G * 1.2, 0.2)  # a kick every 0.2 s: a heavily loaded machine
    hi = friction.kick_mean_rate(0.5, G * 0.925, 0.1)  # every 0.1 s, cylinders on the axes: the fastest possible
    assert lo < rate < hi, f"{mover}: {rate:.3f} rad/s over {covered:.1f} s of sim time"


def test_set_twist_through_the_service_is_braked(ros_master, rospy_node):
    from gazebo_msgs.msg import ModelState
    from geometry_msgs.msg import Twist
    sim = start_simulator(ros_master, 3, params={"scripted_motion": False}, log_name="sim_stage3_twist")
    try:
        srv = services(rospy_node)
        srv["reset"]()
        ms = ModelState(model_name="obstacle", pose=pose_msg(0.0, 0.0))
        ms.twist.angular.z = 0.5
        assert srv["set"](ms).success
        pub = rospy_node.Publisher("/cmd_vel", Twist, queue_size=1)
        deadline = time.monotonic() + 30
        while pub.get_num_connections() == 0:
            assert time.monotonic() < deadline
            time.sleep(0.02)
        t_before = srv["get"]("obstacle", "").header.stamp.to_sec()
        pub.publish(Twist())  # one lockstep period, 0.2 s: the kick has died out after 42 ms
        while srv["get"]("obstacle", "").header.stamp.to_sec() < t_before + 0.2 - 1e-9:
            assert time.monotonic() < deadline + 30, "the lockstep period did not end"
            time.sleep(0.01)
        r = srv["get"]("obstacle", "")
        pub.unregister()
    finally:
        stop_sim(sim)
    assert r.twist.angular.z == 0.0
    assert yaw_of(r.pose) == pytest.approx(0.25 / (2 * G * 1.2), rel=1e-9)
    assert "now driven by" not in node_output(sim)  # nothing to hand over with scripted_motion false
