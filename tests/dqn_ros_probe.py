"""A ROS client process for the turtlebot3_dqn ROS tests (run against a test master; prints one JSON line).

    python tests/dqn_ros_probe.py episode --stage 3 --seed 0 --actions 2,2,0,... [--scan-timeout 5]
        runs environment.Env (the real ROS Env) with the action sequence, resetting after each done; prints
        {"states": [...], "rewards": [...], "dones": [...], "events": [...], "goals": [...], "stamps": [...]}
    python tests/dqn_ros_probe.py poses --models obstacle_1,obstacle --seconds 3
        samples /gazebo/get_model_state of the models every 0.5 s of sim time; prints {"poses": {name: [[t, x, y, yaw]]}}
"""
import argparse
import json
import sys
import time


def episode(args):
    import rospy
    from turtlebot3_dqn.envs.ros_backend import Env
    from turtlebot3_dqn.tasks.preset import load_task
    rospy.init_node("dqn_ros_probe", disable_signals=True)
    env = Env(task=load_task(f"stage_{args.stage}"), seed=args.seed, scan_timeout=args.scan_timeout)
    out = {}
    try:
        record_run(env, [int(x) for x in args.actions.split(",") if x], out)
    except Exception as exc:  # report, so the test can assert on the message
        out["error"] = f"{type(exc).__name__}: {exc}"
    print(json.dumps(out), flush=True)
    return 0


def record_run(env, actions, out=None):
    """Drive an Env (ROS or in-process) through `actions`, resetting after each done; what both sides of the
    equivalence test record. `out` fills in place, so a failure part-way still reports what came before."""
    out = {} if out is None else out
    out.update(states=[], rewards=[], dones=[], events=[], goals=[], stamps=[])
    out["states"].append(env.reset().tolist())
    for a in actions:
        s, r, d = env.step(a)
        out["states"].append(s.tolist())
        out["rewards"].append(r)
        out["dones"].append(bool(d))
        out["events"].append(env.last_event)
        out["goals"].append([env.goal_x, env.goal_y])
        out["stamps"].append(env.stamp)
        if d:
            out["states"].append(env.reset().tolist())
    return out


def poses(args):
    import rospy
    from gazebo_msgs.srv import GetModelState
    from turtlebot3_dqn.tasks.state import yaw_from_quaternion
    rospy.init_node("dqn_ros_probe", disable_signals=True)
    rospy.wait_for_service("gazebo/get_model_state", timeout=20)
    get = rospy.ServiceProxy("gazebo/get_model_state", GetModelState)
    names = args.models.split(",")
    out = {n: [] for n in names}
    deadline = time.monotonic() + args.seconds * 10 + 20
    while rospy.get_time() == 0.0 and time.monotonic() < deadline:  # until /clock arrives
        time.sleep(0.05)
    t0 = rospy.get_time()
    while rospy.get_time() - t0 < args.seconds and time.monotonic() < deadline:
        for n in names:
            r = get(n, "")
            p, q = r.pose.position, r.pose.orientation
            out[n].append([rospy.get_time(), p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w)])
        time.sleep(0.1)
    print(json.dumps({"poses": out}), flush=True)
    return 0


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("episode")
    e.add_argument("--stage", type=int, default=1)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--actions", default="")
    e.add_argument("--scan-timeout", type=float, default=10.0)
    p = sub.add_parser("poses")
    p.add_argument("--models", required=True)
    p.add_argument("--seconds", type=float, default=3.0)
    args = ap.parse_args()
    return episode(args) if args.cmd == "episode" else poses(args)


if __name__ == "__main__":
    sys.exit(main())
