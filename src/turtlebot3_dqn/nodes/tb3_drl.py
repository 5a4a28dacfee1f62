#!/usr/bin/env python3
"""tb3_drl.py: drive a trained model to every goal of a goals file and write a run folder (as in [DQN-eval]).

    rosrun turtlebot3_dqn tb3_drl.py _model:=MODEL.pt _out:=runs/d3qn [_goals:=goals.txt] [_stage:=3]
    rosrun turtlebot3_dqn tb3_drl.py --model MODEL.pt --out runs/d3qn      (the same as flags)

Private params / flags: model, goals (default: the workspace's goals.txt), out, stage (default: the model's),
max_steps (500), reset_each_episode (false), bag (false; true writes <out>/run.bag, a string is a path),
overwrite (false), label (default: the model's algorithm), timeout (s to wait for the simulator, 30),
allow_world_mismatch (false: refuse a model whose stage's world is not the one the simulator announces).
Topics: /tb3_drl/goal (geometry_msgs/PointStamped, frame_id "episode <n>"), /tb3_drl/result (std_msgs/String,
one JSON line per finished episode), /tb3_drl/run_info (std_msgs/String, latched: run.json).
"""
import argparse
import sys

from turtlebot3_dqn.drl_run import RunSetupError
from turtlebot3_dqn.rosutil import require_master, running_node

PARAMS = {  # name: (type, default, help)
    "model": (str, "", "checkpoint .pt (its .json beside it)"),
    "goals": (str, "", "goals file; default: the workspace's goals.txt"),
    "out": (str, "", "run folder to write (created; resumed if it holds the same run)"),
    "stage": (int, 0, "stage 1-4; default: the model's stage"),
    "max_steps": (int, 500, "steps before a timeout (the reference's 500)"),
    "reset_each_episode": (bool, False, "reset the simulation before every goal, not only after a failure"),
    "bag": (str, "", "also write a ROS 1 bag: 'true' for <out>/run.bag, or a path"),
    "overwrite": (bool, False, "replace a run folder that holds a different run"),
    "label": (str, "", "name of the model in the evaluation (default: its algorithm)"),
    "timeout": (float, 30.0, "seconds to wait for the simulator's topics and services"),
    "allow_world_mismatch": (bool, False, "run even when the simulator's world is not the model's stage's"),
}


def _bool(text):
    if isinstance(text, bool):
        return text
    t = str(text).lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off", ""):
        return False
    raise ValueError(f"{text!r} is not a boolean (true / false)")


def _convert(name, typ, value, where):
    """A param or flag value of the declared type, or a ValueError naming it."""
    try:
        return _bool(value) if typ is bool else typ(value)
    except (TypeError, ValueError):
        kind = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}[typ]
        raise ValueError(f"{where} {value!r} is not {kind}") from None


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="tb3_drl.py", description=__doc__.split("\n")[0])
    for name, (typ, default, help_) in PARAMS.items():
        ap.add_argument("--" + name, type=str, default=None, help=f"{help_} (default {default!r})")
    return ap.parse_args(argv)


def read_options(args, get_param, has_param, delete_param):
    """Flags first, else private params; every private param of this node is deleted from the parameter server
    before any is checked (a bad one must not stay behind and poison the next run on the same master)."""
    raw = {}
    for name in PARAMS:
        if has_param("~" + name):
            raw[name] = get_param("~" + name)
            delete_param("~" + name)
    opts = {}
    for name, (typ, default, _) in PARAMS.items():
        flag = getattr(args, name)
        if flag is not None:
            opts[name] = _convert(name, typ, flag, f"--{name}")
        elif name in raw:
            opts[name] = _convert(name, typ, raw[name], f"_{name}:=")
        else:
            opts[name] = default
    return opts


def main():
    import rospy
    args = parse_args(rospy.myargv(sys.argv)[1:])
    require_master("tb3_drl.py")
    name = rospy.names.resolve_name(rospy.names.get_mappings().get("__name", "tb3_drl"))
    other = running_node(name if name.startswith("/") else "/" + name)
    if other:  # a second node of the same name would shut the first one down in the middle of its run
        print(f"tb3_drl.py: a node {name} ({other}) already runs on this master; two runs would share the "
              f"simulator. Wait for it to finish (or stop it) and run this again", file=sys.stderr, flush=True)
        return 2
    try:
        rospy.init_node("tb3_drl", disable_signals=True)
    except rospy.exceptions.ROSException as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    try:
        opts = read_options(args, rospy.get_param, rospy.has_param, rospy.delete_param)
    except ValueError as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    from turtlebot3_dqn.drl_ros import run_on_ros
    try:
        return run_on_ros(opts, log=lambda m: print(m, flush=True), command=" ".join(sys.argv))
    except RunSetupError as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:  # before the run loop took over the signals
        print("tb3_drl.py: interrupted before the first episode", file=sys.stderr, flush=True)
        return 130


def _main_then_end_launch():
    try:
        return main()
    finally:
        from turtlebot3_dqn.rosutil import end_parent_launch
        end_parent_launch()  # the infer launch files ask for it: the run is over, so is the launch


if __name__ == "__main__":
    sys.exit(_main_then_end_launch())
